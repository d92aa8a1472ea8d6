"""Draws the README's picture of the default scene: the crack surfaces at the end of the run,
coloured by the fluid pressure, with the outline of the block (see hf_figures.py).

Usage: python3 docs/img/default_scene_figure.py OUT_DIR [PNG]
       (OUT_DIR from `hfdem run --output OUT_DIR`; PNG defaults to docs/img/default-scene.png)
Needs the `vtk` and `matplotlib` Python packages (pip install vtk matplotlib).
"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from hf_figures import draw_cracks  # noqa: E402

out = Path(sys.argv[1])
png = Path(sys.argv[2]) if len(sys.argv) > 2 else Path(__file__).with_name("default-scene.png")
draw_cracks(
    out,
    png,
    "default scene: hydraulic fracture (z = 0, normal to σ_min) captured by the natural fracture (x = 0.25 m)",
)
