"""Makes the seed inputs of the fuzz corpus (fuzz/corpus/{scene,gmsh}); run from the repository root
with `python3 fuzz/make_seeds.py` (needs `pip install gmsh`, 4.15). Seeds are small on purpose: a
fuzzer mutates them thousands of times a second.

gmsh: a unit cube with an embedded square crack, at a coarse size, in MSH 2.2 ASCII, 4.1 ASCII and
4.1 binary, plus two hand-written two-tetrahedron files. scene: the demo scenes and the scene of
every verification case (the part inside `scene: Scene(...)`), meshes made by the generator.
"""
import pathlib
import re

import gmsh

root = pathlib.Path(__file__).resolve().parent.parent
out = root / "fuzz" / "corpus"
(out / "gmsh").mkdir(parents=True, exist_ok=True)
(out / "scene").mkdir(parents=True, exist_ok=True)

gmsh.initialize()
gmsh.option.setNumber("General.Terminal", 0)
gmsh.model.add("seed")
occ = gmsh.model.occ
box = occ.addBox(0, 0, 0, 1, 1, 1)
pts = [occ.addPoint(x, y, 0.5) for x, y in [(0.25, 0.25), (0.75, 0.25), (0.75, 0.75), (0.25, 0.75)]]
lines = [occ.addLine(pts[i], pts[(i + 1) % 4]) for i in range(4)]
crack = occ.addPlaneSurface([occ.addCurveLoop(lines)])
_, pieces = occ.fragment([(3, box)], [(2, crack)])
occ.synchronize()
gmsh.model.addPhysicalGroup(3, [t for d, t in pieces[0] if d == 3], name="rock")
gmsh.model.addPhysicalGroup(2, [t for d, t in pieces[1] if d == 2], name="crack")
bottom = [t for d, t in gmsh.model.getEntities(2) if abs(gmsh.model.occ.getCenterOfMass(d, t)[2]) < 1e-9]
gmsh.model.addPhysicalGroup(2, bottom, name="bottom")
gmsh.option.setNumber("Mesh.MeshSizeMax", 0.5)
gmsh.model.mesh.generate(3)
for name, version, binary in [("cube_v22.msh", 2.2, 0), ("cube_v41.msh", 4.1, 0), ("cube_v41_bin.msh", 4.1, 1)]:
    gmsh.option.setNumber("Mesh.MshFileVersion", version)
    gmsh.option.setNumber("Mesh.Binary", binary)
    gmsh.write(str(out / "gmsh" / name))
gmsh.finalize()

two = "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$PhysicalNames\n1\n3 1 \"rock\"\n$EndPhysicalNames\n$Nodes\n5\n1 0 0 0\n2 1 0 0\n3 0 1 0\n4 0 0 1\n5 1 1 1\n$EndNodes\n$Elements\n3\n1 4 2 1 1 1 2 3 4\n2 4 2 1 1 2 3 4 5\n3 2 2 2 2 1 2 3\n$EndElements\n"
(out / "gmsh" / "two_tets_v22.msh").write_text(two)
(out / "gmsh" / "flat_v22.msh").write_text(two.replace("5 1 1 1", "5 1 1 0"))

for f in sorted((root / "cases" / "demos").glob("*.ron")):
    (out / "scene" / f"demo-{f.name}").write_text(f.read_text())
for f in sorted((root / "cases" / "verification").glob("*.ron")):
    text = f.read_text()
    m = re.search(r"scene: (Scene\(.*\)),\s*\)\s*$", text, re.S)
    if m and "File(" not in m.group(1):
        (out / "scene" / f"case-{f.name}").write_text(m.group(1) + "\n")
