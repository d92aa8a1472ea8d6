"""Draws the README's picture of the default scene: the crack surfaces at the end of the run,
coloured by the fluid pressure, with the outline of the block.

Usage: python3 docs/img/default_scene_figure.py OUT_DIR [PNG]
       (OUT_DIR from `hfdem run --output OUT_DIR`; PNG defaults to docs/img/default-scene.png)
Needs the `vtk` and `matplotlib` Python packages (pip install vtk matplotlib).
"""
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # noqa: E402
import vtk  # noqa: E402
from vtk.util.numpy_support import vtk_to_numpy  # noqa: E402

out = Path(sys.argv[1])
png = Path(sys.argv[2]) if len(sys.argv) > 2 else Path(__file__).with_name("default-scene.png")
entries = ET.parse(out / "run.pvd").getroot().findall("./Collection/DataSet")
cracks = [e for e in entries if e.get("file").startswith("cracks_")]
last = cracks[-1]
r = vtk.vtkXMLUnstructuredGridReader()
r.SetFileName(str(out / last.get("file")))
r.Update()
g = r.GetOutput()
pts = vtk_to_numpy(g.GetPoints().GetData())
disp = vtk_to_numpy(g.GetPointData().GetArray("displacement"))
p = vtk_to_numpy(g.GetPointData().GetArray("fluid_pressure"))
broken = vtk_to_numpy(g.GetCellData().GetArray("broken"))
tris, colour = [], []
for c in range(g.GetNumberOfCells()):
    if broken[c] < 0.5:
        continue
    ids = [g.GetCell(c).GetPointId(k) for k in range(3)]
    tris.append([pts[i] + disp[i] for i in ids])
    colour.append(sum(p[i] for i in ids) / 3.0 / 1e6)

fig = plt.figure(figsize=(7.5, 6))
ax = fig.add_subplot(projection="3d")
cmap = plt.get_cmap("viridis")
lo, hi = min(colour), max(colour)
faces = Poly3DCollection(
    tris,
    facecolors=[cmap((v - lo) / (hi - lo + 1e-30)) for v in colour],
    edgecolors="k",
    linewidths=0.1,
)
ax.add_collection3d(faces)
# the block's outline
for a in (-0.5, 0.5):
    for b in (-0.5, 0.5):
        ax.plot([-0.5, 0.5], [a, a], [b, b], "k-", lw=0.5)
        ax.plot([a, a], [-0.5, 0.5], [b, b], "k-", lw=0.5)
        ax.plot([a, a], [b, b], [-0.5, 0.5], "k-", lw=0.5)
ax.set_xlim(-0.5, 0.5)
ax.set_ylim(-0.5, 0.5)
ax.set_zlim(-0.5, 0.5)
ax.set_box_aspect((1, 1, 1))
ax.set_xlabel("x (m)")
ax.set_ylabel("y (m)")
ax.set_zlabel("z (m)")
ax.view_init(elev=24, azim=-58)
sm = plt.cm.ScalarMappable(cmap=cmap, norm=plt.Normalize(lo, hi))
fig.colorbar(sm, ax=ax, shrink=0.6, label="fluid pressure (MPa)")
ax.set_title(
    f"default scene at t = {float(last.get('timestep')):.2f} s: {len(tris)} broken crack faces\n"
    "hydraulic fracture (z = 0, normal to σ_min) captured by the natural fracture (x = 0.25 m)",
    fontsize=9,
)
fig.tight_layout()
fig.savefig(png, dpi=110)
print(png)
