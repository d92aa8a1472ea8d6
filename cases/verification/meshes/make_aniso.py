"""Makes the meshes of the `aniso` verification case.

Run with `python3 make_aniso.py` (needs `pip install gmsh`, 4.15); the meshes are committed.
A cube 2 m on a side centred at the origin with a spherical cavity of radius 0.15 m (the "small
spherical source"), element size growing with the distance from the centre; physical surfaces
"cavity" and "outer" (the six faces), volume "rock"; MSH 4.1 binary at three resolutions.
"""
import gmsh

for name, f in [("coarse", 0.3), ("medium", 0.2), ("fine", 0.14)]:
    gmsh.initialize()
    gmsh.option.setNumber("General.Terminal", 0)
    gmsh.model.add("aniso")
    occ = gmsh.model.occ
    box = occ.addBox(-1, -1, -1, 2, 2, 2)
    ball = occ.addSphere(0, 0, 0, 0.15)
    body, _ = occ.cut([(3, box)], [(3, ball)])
    occ.synchronize()
    cavity, outer = [], []
    for dim, tag in gmsh.model.getEntities(2):
        bb = gmsh.model.getBoundingBox(dim, tag)
        (cavity if max(abs(v) for v in bb) < 0.5 else outer).append(tag)
    gmsh.model.addPhysicalGroup(3, [body[0][1]], name="rock")
    gmsh.model.addPhysicalGroup(2, cavity, name="cavity")
    gmsh.model.addPhysicalGroup(2, outer, name="outer")
    field = gmsh.model.mesh.field.add("MathEval")
    gmsh.model.mesh.field.setString(field, "F", f"{f} * sqrt(x*x + y*y + z*z)")
    gmsh.model.mesh.field.setAsBackgroundMesh(field)
    gmsh.option.setNumber("Mesh.MeshSizeFromPoints", 0)
    gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 0)
    gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 0)
    gmsh.model.mesh.generate(3)
    gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
    gmsh.option.setNumber("Mesh.Binary", 1)
    gmsh.write(f"aniso_{name}.msh")
    gmsh.finalize()
