"""Makes the mesh of the `breakdown-cube` study (the in-situ stress study on a cubic specimen).

Run with `python3 make_cube_borehole.py` (needs `pip install gmsh`, 4.15); the mesh is committed.
A cube 0.2 m on a side (0 <= z <= 0.2, centred on the z axis) with a vertical borehole of radius
a = 0.02 m through it; volumes "near" (r < 0.06 m, where the joints go) and "far", the borehole
wall the physical surface "hole". Element size 5 mm at the wall growing by 0.3 per metre of
radius to 2.5 cm; MSH 4.1 binary.
"""
import gmsh

L, A, RN = 0.2, 0.02, 0.06
hw, grow, hmax = 0.005, 0.3, 0.025
gmsh.initialize()
gmsh.option.setNumber("General.Terminal", 0)
occ = gmsh.model.occ
box = occ.addBox(-L / 2, -L / 2, 0, L, L, L)
ring = occ.addCylinder(0, 0, 0, 0, 0, L, RN)
occ.cut([(3, box)], [(3, ring)], removeTool=False)
hole = occ.addCylinder(0, 0, 0, 0, 0, L, A)
occ.cut([(3, ring)], [(3, hole)])
occ.removeAllDuplicates()
occ.synchronize()
inner, outer = [], []
for dim, tag in gmsh.model.getEntities(3):
    bb = gmsh.model.getBoundingBox(dim, tag)
    (inner if bb[3] - bb[0] < 2 * RN + 1e-6 else outer).append(tag)
wall = []
for dim, tag in gmsh.model.getEntities(2):
    bb = gmsh.model.getBoundingBox(dim, tag)
    if abs((bb[3] - bb[0]) - 2 * A) < 1e-6 and bb[5] - bb[2] > 0.5 * L:
        wall.append(tag)
gmsh.model.addPhysicalGroup(3, inner, name="near")
gmsh.model.addPhysicalGroup(3, outer, name="far")
gmsh.model.addPhysicalGroup(2, wall, name="hole")
f = gmsh.model.mesh.field.add("MathEval")
gmsh.model.mesh.field.setString(f, "F", f"min({hmax}, {hw} + {grow} * (sqrt(x*x + y*y) - {A}))")
gmsh.model.mesh.field.setAsBackgroundMesh(f)
gmsh.option.setNumber("Mesh.MeshSizeFromPoints", 0)
gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 0)
gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 0)
gmsh.model.mesh.generate(3)
gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
gmsh.option.setNumber("Mesh.Binary", 1)
gmsh.write("cube_borehole.msh")
_, tags, _ = gmsh.model.mesh.getElements(3)
print("cube_borehole.msh", sum(len(t) for t in tags), "tetrahedra")
gmsh.finalize()
