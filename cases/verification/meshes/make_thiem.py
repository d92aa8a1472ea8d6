"""Makes the borehole meshes of the `thiem` verification case.

Run with `python3 make_thiem.py` (needs `pip install gmsh`, 4.15); the meshes are committed.
An annulus between a borehole of radius 0.1 m and an outer radius of 1 m, 0.1 m thick (axis z),
graded towards the borehole (element size proportional to the radius); physical surfaces "well"
(r = 0.1) and "outer" (r = 1), volume "rock"; MSH 4.1 binary at three resolutions.
"""
import gmsh

RW, RO, T = 0.1, 1.0, 0.1
for name, f in [("coarse", 0.4), ("medium", 0.25), ("fine", 0.16)]:
    gmsh.initialize()
    gmsh.option.setNumber("General.Terminal", 0)
    gmsh.model.add("thiem")
    occ = gmsh.model.occ
    outer = occ.addCylinder(0, 0, 0, 0, 0, T, RO)
    inner = occ.addCylinder(0, 0, 0, 0, 0, T, RW)
    ring, _ = occ.cut([(3, outer)], [(3, inner)])
    occ.synchronize()
    well, out = [], []
    for dim, tag in gmsh.model.getEntities(2):
        bb = gmsh.model.getBoundingBox(dim, tag)
        r = 0.5 * (bb[3] - bb[0])
        if bb[5] - bb[2] < 0.5 * T:
            continue  # top or bottom
        (well if r < 0.5 else out).append(tag)
    gmsh.model.addPhysicalGroup(3, [ring[0][1]], name="rock")
    gmsh.model.addPhysicalGroup(2, well, name="well")
    gmsh.model.addPhysicalGroup(2, out, name="outer")
    field = gmsh.model.mesh.field.add("MathEval")
    gmsh.model.mesh.field.setString(field, "F", f"{f} * sqrt(x*x + y*y) + 0.01")
    gmsh.model.mesh.field.setAsBackgroundMesh(field)
    gmsh.option.setNumber("Mesh.MeshSizeFromPoints", 0)
    gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 0)
    gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 0)
    gmsh.model.mesh.generate(3)
    gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
    gmsh.option.setNumber("Mesh.Binary", 1)
    gmsh.write(f"thiem_{name}.msh")
    gmsh.finalize()
