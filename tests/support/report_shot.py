"""The run report as a person sees it: report.html of a run folder opened in a headless browser
(Debian's chromium-headless-shell), its screenshot checked to hold drawn figures, not a blank
or broken page. Usage: python3 tests/support/report_shot.py OUT_DIR [SHOT.png]
Needs the `vtk` wheel (its PNG reader) and chromium-headless-shell (.ci/run installs both)."""

import shutil
import subprocess
import sys
from pathlib import Path

import vtk
from vtk.util.numpy_support import vtk_to_numpy

out = Path(sys.argv[1]).resolve()
shot = Path(sys.argv[2] if len(sys.argv) > 2 else out / "report-screenshot.png").resolve()
page = out / "report.html"
assert page.exists(), f"{page} was not written"
browser = shutil.which("chromium-headless-shell") or shutil.which("chromium")
assert browser, "no headless browser: apt-get install chromium-headless-shell"
subprocess.run(
    [browser, "--no-sandbox", "--disable-gpu", "--hide-scrollbars", "--window-size=1320,3600",
     f"--screenshot={shot}", page.as_uri()],
    check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=120,
)
r = vtk.vtkPNGReader()
r.SetFileName(str(shot))
r.Update()
img = r.GetOutput()
w, h, _ = img.GetDimensions()
px = vtk_to_numpy(img.GetPointData().GetScalars())[:, :3].astype(int)
assert (w, h) == (1320, 3600), f"screenshot {w} × {h}"
ink = (px.min(axis=1) < 235).mean()          # not white or near-white
colours = len({tuple(p) for p in px[:: 7]})   # distinct colours in a sample
# the viridis map of the crack and event maps, and the lines' palette
blue_green = ((px[:, 1] > px[:, 0] + 40) & (px[:, 2] > 60)).mean()
print(f"report screenshot {shot}: {ink:.1%} of the pixels drawn, {colours} colours, "
      f"{blue_green:.2%} in the maps' blue-greens")
assert ink > 0.05, "the page is nearly blank: the figures did not draw"
assert colours > 200, "too few colours for plots with colour maps"
assert blue_green > 0.005, "no colour-mapped figure is visible"
