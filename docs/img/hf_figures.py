"""Figures of a hydraulic-fracturing run: the crack surfaces at the end (broken joints, coloured
by the fluid pressure, in the deformed position, with the block's outline) and the time series
of the run (injection pressure, fracture volume, wetted area, leak-off volume, break events).

Usage: python3 docs/img/hf_figures.py OUT_DIR PREFIX [TITLE]
       writes PREFIX.png (crack surfaces) and PREFIX-series.png (time series); OUT_DIR is the
       run's output folder (`hfdem run SCENE --output OUT_DIR`).
Needs the `vtk` and `matplotlib` Python packages (pip install vtk matplotlib).
"""
import csv
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # noqa: E402
import vtk  # noqa: E402
from vtk.util.numpy_support import vtk_to_numpy  # noqa: E402


def read(path):
    r = vtk.vtkXMLUnstructuredGridReader()
    r.SetFileName(str(path))
    r.Update()
    return r.GetOutput()


def last_cracks(out):
    """The grid of the last crack snapshot, its time, and the model's bounds (from the first
    fields snapshot; the cracks' own extent when the run wrote none)."""
    entries = ET.parse(out / "run.pvd").getroot().findall("./Collection/DataSet")
    last = [e for e in entries if e.get("file").startswith("cracks_")][-1]
    g = read(out / last.get("file"))
    fields = [e for e in entries if e.get("file").startswith("fields_")]
    b = (read(out / fields[0].get("file")) if fields else g).GetBounds()
    return g, float(last.get("timestep")), ((b[0], b[2], b[4]), (b[1], b[3], b[5]))


def draw_cracks(out, png, title):
    g, t, (lo_xyz, hi_xyz) = last_cracks(out)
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
    ax.add_collection3d(
        Poly3DCollection(
            tris,
            facecolors=[cmap((v - lo) / (hi - lo + 1e-30)) for v in colour],
            edgecolors="k",
            linewidths=0.1,
        )
    )
    # the model's outline
    (x0, y0, z0), (x1, y1, z1) = lo_xyz, hi_xyz
    for a in (y0, y1):
        for b in (z0, z1):
            ax.plot([x0, x1], [a, a], [b, b], "k-", lw=0.5)
    for a in (x0, x1):
        for b in (z0, z1):
            ax.plot([a, a], [y0, y1], [b, b], "k-", lw=0.5)
        for b in (y0, y1):
            ax.plot([a, a], [b, b], [z0, z1], "k-", lw=0.5)
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_zlim(z0, z1)
    ax.set_box_aspect((x1 - x0, y1 - y0, z1 - z0))
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.view_init(elev=24, azim=-58)
    sm = plt.cm.ScalarMappable(cmap=cmap, norm=plt.Normalize(lo, hi))
    fig.colorbar(sm, ax=ax, shrink=0.6, label="fluid pressure (MPa)")
    ax.set_title(f"t = {t:.2f} s: {len(tris)} broken crack faces\n{title}", fontsize=9)
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    plt.close(fig)
    print(png)


def draw_series(out, png):
    rows = list(csv.DictReader(open(out / "series.csv")))
    t = [float(r["time"]) for r in rows]
    col = lambda k, s=1.0: [float(r[k]) * s for r in rows]  # noqa: E731
    panels = [
        ("injection pressure (MPa)", col("injection_pressure", 1e-6)),
        ("fracture volume (L)", col("fracture_volume", 1e3)),
        ("wetted area (m²)", col("wetted_area")),
        ("leak-off volume (L)", col("leakoff_volume", 1e3)),
        ("broken joints", col("broken_joints")),
    ]
    fig, axes = plt.subplots(len(panels), 1, figsize=(6.5, 8), sharex=True)
    for ax, (label, y) in zip(axes, panels):
        ax.plot(t, y, "o-", ms=3, lw=1)
        ax.set_ylabel(label, fontsize=8)
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("t (s)")
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    plt.close(fig)
    print(png)


if __name__ == "__main__":
    out = Path(sys.argv[1])
    prefix = sys.argv[2]
    title = sys.argv[3] if len(sys.argv) > 3 else ""
    draw_cracks(out, f"{prefix}.png", title)
    draw_series(out, f"{prefix}-series.png")
