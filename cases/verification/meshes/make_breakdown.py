"""Makes the borehole meshes of the `breakdown` case and the `breakdown-cube` study.

Run with `python3 make_breakdown.py` (needs `pip install gmsh`, 4.15); the meshes are committed.
- breakdown.msh: a square plate 1 × 1 m, 0.02 m thick (axis z), with a borehole of radius
  a = 0.05 m at its centre; joints' volume "near" r < 0.2 m. 4 mm at the wall growing by 0.2 per
  metre of radius to 6 cm.
- cube_borehole.msh: a cube 0.2 m on a side (0 <= z <= 0.2) with a vertical borehole of radius
  a = 0.02 m through it; "near" r < 0.06 m. 5 mm at the wall growing by 0.3 per metre to 2.5 cm.
Volumes "near" (where the joints go) and "far", the borehole wall the physical surface "hole";
MSH 4.1 binary.
"""
import gmsh


def borehole(out, half, height, a, rn, hw, grow, hmax):
    """A box 2·half × 2·half × height around a borehole of radius a along z, written to out."""
    gmsh.initialize()
    gmsh.option.setNumber("General.Terminal", 0)
    occ = gmsh.model.occ
    box = occ.addBox(-half, -half, 0, 2 * half, 2 * half, height)
    ring_out = occ.addCylinder(0, 0, 0, 0, 0, height, rn)
    occ.cut([(3, box)], [(3, ring_out)], removeTool=False)
    hole = occ.addCylinder(0, 0, 0, 0, 0, height, a)
    occ.cut([(3, ring_out)], [(3, hole)])
    occ.removeAllDuplicates()
    occ.synchronize()
    inner, outer = [], []
    for dim, tag in gmsh.model.getEntities(3):
        bb = gmsh.model.getBoundingBox(dim, tag)
        (inner if bb[3] - bb[0] < 2 * rn + 1e-6 else outer).append(tag)
    wall = []
    for dim, tag in gmsh.model.getEntities(2):
        bb = gmsh.model.getBoundingBox(dim, tag)
        if abs((bb[3] - bb[0]) - 2 * a) < 1e-6 and bb[5] - bb[2] > 0.5 * height:
            wall.append(tag)
    gmsh.model.addPhysicalGroup(3, inner, name="near")
    gmsh.model.addPhysicalGroup(3, outer, name="far")
    gmsh.model.addPhysicalGroup(2, wall, name="hole")
    f = gmsh.model.mesh.field.add("MathEval")
    gmsh.model.mesh.field.setString(f, "F", f"min({hmax}, {hw} + {grow} * (sqrt(x*x + y*y) - {a}))")
    gmsh.model.mesh.field.setAsBackgroundMesh(f)
    gmsh.option.setNumber("Mesh.MeshSizeFromPoints", 0)
    gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 0)
    gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 0)
    gmsh.model.mesh.generate(3)
    gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
    gmsh.option.setNumber("Mesh.Binary", 1)
    gmsh.write(out)
    _, tags, _ = gmsh.model.mesh.getElements(3)
    print(out, sum(len(t) for t in tags), "tetrahedra")
    gmsh.finalize()


borehole("breakdown.msh", 0.5, 0.02, 0.05, 0.2, 0.004, 0.2, 0.06)
borehole("cube_borehole.msh", 0.1, 0.2, 0.02, 0.06, 0.005, 0.3, 0.025)
