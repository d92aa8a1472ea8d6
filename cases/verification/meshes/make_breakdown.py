"""Makes the borehole meshes of the `breakdown` cases and the `breakdown-cube` study.

Run with `python3 make_breakdown.py` (needs `pip install gmsh`, 4.15); the meshes are committed.
- breakdown.msh: a square plate 1 × 1 m, 0.02 m thick (axis z), with a borehole of radius
  a = 0.05 m at its centre; joints' volume "near" r < 0.2 m. 4 mm at the wall growing by 0.2 per
  metre of radius to 6 cm. The mesh of `breakdown` until 2026-12-17 (kept so that the history in
  its header can be reproduced).
- cube_borehole.msh: a cube 0.2 m on a side (0 <= z <= 0.2) with a vertical borehole of radius
  a = 0.02 m through it; "near" r < 0.06 m. 5 mm at the wall growing by 0.3 per metre to 2.5 cm.
- breakdown_slab.msh: the plate's square and borehole as a slab one element thick (0.002 m: a
  triangulation extruded by one layer, each prism split into three tetrahedra, so every vertex lies
  on zmin or zmax and rollers there make it exactly plane strain), 2 mm at the wall growing by 0.2
  per metre to 6 cm: both `breakdown` cases (the permeable one's effective hoop stress falls
  from the wall over ≈ 0.2 a and needs the finer wall; stiff joints need it in both).
Volumes "near" (where the joints go) and "far", the borehole wall the physical surface "hole";
MSH 4.1 binary.
"""
import gmsh


def size_field(a, hw, grow, hmax):
    """Cells of hw at the wall growing by `grow` per metre of radius to hmax."""
    f = gmsh.model.mesh.field.add("MathEval")
    gmsh.model.mesh.field.setString(f, "F", f"min({hmax}, {hw} + {grow} * (sqrt(x*x + y*y) - {a}))")
    gmsh.model.mesh.field.setAsBackgroundMesh(f)
    gmsh.option.setNumber("Mesh.MeshSizeFromPoints", 0)
    gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 0)
    gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 0)


def groups(a, rn, height):
    """The physical groups: volumes "near" (r < rn) and "far", the wall surface "hole"."""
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


def write(out):
    """Meshes in 3D and writes MSH 4.1 binary."""
    gmsh.model.mesh.generate(3)
    gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
    gmsh.option.setNumber("Mesh.Binary", 1)
    gmsh.write(out)
    _, tags, _ = gmsh.model.mesh.getElements(3)
    print(out, sum(len(t) for t in tags), "tetrahedra")
    gmsh.finalize()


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
    groups(a, rn, height)
    size_field(a, hw, grow, hmax)
    write(out)


def slab(out, half, a, rn, hw, grow, hmax, thick):
    """The square 2·half × 2·half less a disc of radius a, extruded by one layer of `thick`."""
    gmsh.initialize()
    gmsh.option.setNumber("General.Terminal", 0)
    occ = gmsh.model.occ
    square = occ.addRectangle(-half, -half, 0, 2 * half, 2 * half)
    ring = occ.addDisk(0, 0, 0, rn, rn)
    hole = occ.addDisk(0, 0, 0, a, a)
    occ.cut([(2, square)], [(2, ring)], removeTool=False)
    occ.cut([(2, ring)], [(2, hole)])
    occ.removeAllDuplicates()
    occ.synchronize()
    faces = gmsh.model.getEntities(2)
    size_field(a, hw, grow, hmax)
    occ.extrude(faces, 0, 0, thick, numElements=[1])
    occ.synchronize()
    groups(a, rn, thick)
    write(out)


borehole("breakdown.msh", 0.5, 0.02, 0.05, 0.2, 0.004, 0.2, 0.06)
borehole("cube_borehole.msh", 0.1, 0.2, 0.02, 0.06, 0.005, 0.3, 0.025)
slab("breakdown_slab.msh", 0.5, 0.05, 0.2, 0.002, 0.2, 0.06, 0.002)
