"""hfdem from Python: check and run scenes, and read a run's outputs as numpy arrays.

    import hfdem
    info = hfdem.check("cases/demos/fracture-injection.ron")   # the model a scene builds
    out = hfdem.run("cases/demos/fracture-injection.ron", output="out/inj",
                    progress=lambda s: print(s["time"], s["broken_joints"]))
    r = hfdem.read(out)
    r.series["time"], r.series["injection_pressure"]             # numpy arrays
    r.events["x"], r.events["mode"]                              # one entry per break
    c = r.cracks(-1)                                             # the last crack surfaces
    c.points, c.cells, c.point_data["fluid_pressure"]

A scene is a path to a RON scene file, scene text itself (starting with ``Scene(``), or None
for the built-in default scene (docs/scene.md describes the format). Units are SI throughout:
m, s, Pa, kg, J. The simulator itself is the ``hfdem`` Rust crate; this package drives it in
the same process (its steps run on all cores, outside the Python interpreter's lock).
"""

import json
import os
from dataclasses import dataclass, field
from typing import Callable, Dict, List, Optional, Union

import numpy as np

from . import _native
from ._native import StoppedError, UnstableError

__version__ = _native.__version__
__all__ = [
    "check",
    "run",
    "read",
    "report",
    "Run",
    "Grid",
    "UnstableError",
    "StoppedError",
]

Scene = Union[str, "os.PathLike[str]", None]


def _scene(scene: Scene) -> Optional[str]:
    return None if scene is None else os.fspath(scene)


def _base(base):
    return None if base is None else os.fspath(base)


def check(scene: Scene = None, base=None) -> dict:
    """Build a scene without running it: the model's size, modules, time step, planned steps
    and warnings, as a dict. Raises ValueError with the file, line and reason on a bad scene.
    base: the folder that relative paths in scene text (a mesh file) are taken from (the
    working directory by default; a scene file's own folder for a file)."""
    rec = json.loads(_native.check(_scene(scene), _base(base)))
    out = dict(rec["model"])
    out["scene"] = rec["scene"]
    out["warnings"] = rec["warnings"]
    return out


def run(
    scene: Scene = None,
    output: Union[str, "os.PathLike[str]", None] = None,
    progress: Optional[Callable[[dict], Optional[bool]]] = None,
    force: bool = False,
    report: bool = True,
    checkpoint_every: Optional[float] = None,
    base=None,
) -> str:
    """Run a scene to its end and return its output folder.

    output: the folder (the scene's ``output.dir`` by default); a folder holding another scene's
    outputs is refused unless ``force``. progress: called about every half second with a dict
    (step, total, time, end_time, wall_s, steps_per_s, eta_s, injection_pressure, broken_joints,
    done); returning False stops the run (StoppedError), and an exception it raises stops the
    run and is raised here. Ctrl-C stops it too. report: write report.html at the end.
    Raises UnstableError when the run becomes unstable (its outputs up to there are kept, with
    the report), ValueError on a bad scene. base: as for check."""
    out = None if output is None else os.fspath(output)
    return _native.run(
        _scene(scene), out, progress, force, report, checkpoint_every, _base(base)
    )


def report(dir: Union[str, "os.PathLike[str]"], png: bool = True) -> str:
    """Write report.html (and report/*.png) for a run folder; return the page's path."""
    return _native.report(os.fspath(dir), png)


def _array(bytes_, dtype, components):
    a = np.frombuffer(bytes_, dtype=np.dtype(dtype)).copy()
    if components > 1:
        a = a.reshape(-1, components)
    return a


@dataclass
class Grid:
    """One snapshot: points (n × 3), cells (m × nodes: 4 for tetrahedra, 3 for crack
    triangles), VTK cell types (m), and the named point and cell arrays."""

    points: np.ndarray
    cells: np.ndarray
    types: np.ndarray
    point_data: Dict[str, np.ndarray] = field(default_factory=dict)
    cell_data: Dict[str, np.ndarray] = field(default_factory=dict)
    time: float = float("nan")

    @staticmethod
    def read(path: Union[str, "os.PathLike[str]"], time: float = float("nan")) -> "Grid":
        d = _native.read_vtu(os.fspath(path))
        pts = np.frombuffer(d["points"], dtype="<f8").reshape(-1, 3).copy()
        conn = np.frombuffer(d["connectivity"], dtype="<i8")
        offs = np.frombuffer(d["offsets"], dtype="<i8")
        per = np.diff(np.concatenate(([0], offs)))
        if len(per) and np.all(per == per[0]):
            cells = conn.reshape(-1, int(per[0])).copy()
        else:
            cells = np.split(conn.copy(), offs[:-1]) if len(offs) else np.zeros((0, 0), "<i8")
        return Grid(
            points=pts,
            cells=cells,
            types=np.frombuffer(d["types"], dtype=np.uint8).copy(),
            point_data={k: _array(*v) for k, v in d["point_data"].items()},
            cell_data={k: _array(*v) for k, v in d["cell_data"].items()},
            time=time,
        )


class Run:
    """A run folder read back: ``series`` (series.csv, a dict of numpy columns), ``events``
    (events.csv: time, joint, x, y, z, area, energy as numpy columns and mode as a list of
    "I", "II", "mixed"), ``record`` (run.json: the scene, the model, how it ended, its
    summary), ``snapshots`` (run.pvd's (time, file, part) entries), and ``fields(i)`` and
    ``cracks(i)``: the i-th field and crack-surface snapshots (negative i from the end).
    What a run killed early did not write is empty, not an error."""

    def __init__(self, dir: Union[str, "os.PathLike[str]"]):
        self.dir = os.fspath(dir)
        if not os.path.isdir(self.dir):
            raise FileNotFoundError(f"{self.dir}: no such run folder")
        self.series = self._csv("series.csv")
        self.events = self._csv("events.csv")
        rec = _native.read_record(self.dir)
        self.record = json.loads(rec) if rec is not None else None
        pvd = os.path.join(self.dir, "run.pvd")
        self.snapshots = _native.read_pvd(pvd) if os.path.exists(pvd) else []

    def _csv(self, name) -> Dict[str, Union[np.ndarray, List[str]]]:
        path = os.path.join(self.dir, name)
        if not os.path.exists(path):
            return {}
        d = _native.read_csv(path)
        header = d["header"]
        data = np.frombuffer(d["data"], dtype="<f8").reshape(d["rows"], len(header))
        out = {h: data[:, k].copy() for k, h in enumerate(header)}
        out.update(d["text"])
        return out

    def _part(self, prefix: str) -> list:
        return [(t, f) for (t, f, _) in self.snapshots if f.startswith(prefix)]

    def times(self, kind: str = "cracks") -> np.ndarray:
        """The times of the "cracks" or "fields" snapshots."""
        return np.array([t for t, _ in self._part(kind + "_")])

    def cracks(self, i: int = -1) -> Grid:
        """The i-th crack-surface snapshot (triangles, one per joint)."""
        t, f = self._part("cracks_")[i]
        return Grid.read(os.path.join(self.dir, f), t)

    def fields(self, i: int = -1) -> Grid:
        """The i-th field snapshot (the tetrahedra)."""
        t, f = self._part("fields_")[i]
        return Grid.read(os.path.join(self.dir, f), t)

    def __repr__(self):
        status = self.record["status"] if self.record else "unknown"
        n = len(next(iter(self.series.values()))) if self.series else 0
        return f"hfdem.Run({self.dir!r}: {status}, {n} series rows, {len(self.snapshots)} snapshots)"


def read(dir: Union[str, "os.PathLike[str]"]) -> Run:
    """Read a run folder (see Run)."""
    return Run(dir)
