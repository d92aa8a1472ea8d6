"""Makes the borehole mesh of the `breakdown` verification case.

Run with `python3 make_breakdown.py` (needs `pip install gmsh`, 4.15); the mesh is committed.
A square plate 1 × 1 m, 0.02 m thick (axis z), with a borehole of radius a = 0.05 m at its
centre; volumes "near" (r < 0.2 m, where the joints go) and "far", the borehole wall the physical
surface "hole". Element size 4 mm at the wall growing by 0.2 per metre of radius to 6 cm; MSH 4.1
binary.
"""
import gmsh

A, L, T, RN = 0.05, 0.5, 0.02, 0.2
hw, grow, hmax = 0.004, 0.2, 0.06
gmsh.initialize()
gmsh.option.setNumber("General.Terminal", 0)
occ = gmsh.model.occ
box = occ.addBox(-L, -L, 0, 2 * L, 2 * L, T)
ring_out = occ.addCylinder(0, 0, 0, 0, 0, T, RN)
far, _ = occ.cut([(3, box)], [(3, ring_out)], removeTool=False)
hole = occ.addCylinder(0, 0, 0, 0, 0, T, A)
near, _ = occ.cut([(3, ring_out)], [(3, hole)])
occ.removeAllDuplicates()
occ.synchronize()
vols = gmsh.model.getEntities(3)
inner, outer = [], []
for dim, tag in vols:
    bb = gmsh.model.getBoundingBox(dim, tag)
    (inner if bb[3] - bb[0] < 2 * RN + 1e-6 else outer).append(tag)
wall = []
for dim, tag in gmsh.model.getEntities(2):
    bb = gmsh.model.getBoundingBox(dim, tag)
    if abs((bb[3] - bb[0]) - 2 * A) < 1e-6 and bb[5] - bb[2] > 0.5 * T:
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
gmsh.write("breakdown.msh")
_, tags, _ = gmsh.model.mesh.getElements(3)
print("breakdown.msh", sum(len(t) for t in tags), "tetrahedra")
gmsh.finalize()
