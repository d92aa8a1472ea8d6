"""Tests of the Python package against the simulator's own outputs: what `hfdem.read` returns
must be what VTK's reader and the CSV files hold, bit for bit, and a run driven from Python must
keep the invariants the Rust tests check (the fluid conserved, every break catalogued)."""

import csv
import json
import os

import numpy as np
import pytest
import vtk
from vtk.util.numpy_support import vtk_to_numpy

import hfdem

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
INJECTION = os.path.join(ROOT, "cases", "demos", "fracture-injection.ron")


@pytest.fixture(scope="module")
def injection_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("injection")
    statuses = []
    path = hfdem.run(INJECTION, output=out, progress=statuses.append, force=True)
    return path, statuses


def test_check_describes_the_model_the_run_steps(injection_run):
    info = hfdem.check(INJECTION)
    path, _ = injection_run
    rec = hfdem.read(path).record
    assert info["tetrahedra"] == rec["model"]["tetrahedra"] > 0
    assert info["steps"] == rec["model"]["steps"]
    assert info["dt"] == rec["model"]["dt"] <= info["stable_dt"]
    assert abs(info["steps"] * info["dt"] - info["end_time"]) <= 1e-12 * info["end_time"]
    assert "fracture-flow" in info["modules"]


def test_progress_reaches_the_end_in_order(injection_run):
    _, statuses = injection_run
    assert statuses, "the callback was never called"
    assert statuses[-1]["done"] and statuses[-1]["step"] == statuses[-1]["total"]
    steps = [s["step"] for s in statuses]
    assert steps == sorted(steps)
    assert all(not s["done"] for s in statuses[:-1])


def test_series_and_events_are_the_files(injection_run):
    path, _ = injection_run
    r = hfdem.read(path)
    with open(os.path.join(path, "series.csv")) as f:
        rows = list(csv.DictReader(f))
    assert len(r.series["time"]) == len(rows)
    for name in ("time", "injection_pressure", "fracture_volume", "total_balance_rel"):
        np.testing.assert_array_equal(r.series[name], [float(x[name]) for x in rows])
    assert np.all(np.diff(r.series["time"]) > 0)
    # the fluid of the whole model is conserved (the run's own balance)
    assert np.max(np.abs(r.series["total_balance_rel"])) < 1e-9
    # every break is in events.csv, and the record counts the same
    assert r.record["status"] == "finished"
    n = r.record["summary"]["break_events"]
    assert len(r.events.get("time", [])) == n
    if n:
        assert set(r.events["mode"]) <= {"I", "II", "mixed"}


def _vtk(path):
    rd = vtk.vtkXMLUnstructuredGridReader()
    rd.SetFileName(path)
    rd.Update()
    return rd.GetOutput()


def test_snapshots_read_as_vtk_reads_them(injection_run):
    path, _ = injection_run
    r = hfdem.read(path)
    assert len(r.times("cracks")) >= 2
    for grid, kind in ((r.cracks(-1), "cracks"), (r.fields(0), "fields")):
        f = [e[1] for e in r.snapshots if e[1].startswith(kind + "_")]
        g = _vtk(os.path.join(path, f[-1] if kind == "cracks" else f[0]))
        np.testing.assert_array_equal(grid.points, vtk_to_numpy(g.GetPoints().GetData()))
        assert grid.cells.shape == (g.GetNumberOfCells(), 3 if kind == "cracks" else 4)
        ids = vtk_to_numpy(g.GetCells().GetConnectivityArray())
        np.testing.assert_array_equal(grid.cells.ravel(), ids)
        for data, vdata in ((grid.point_data, g.GetPointData()), (grid.cell_data, g.GetCellData())):
            assert set(data) == {vdata.GetArrayName(i) for i in range(vdata.GetNumberOfArrays())}
            for name, a in data.items():
                np.testing.assert_array_equal(a, vtk_to_numpy(vdata.GetArray(name)))


def test_a_callback_can_stop_the_run_and_its_outputs_stay(tmp_path):
    with pytest.raises(hfdem.StoppedError, match="stopped at step"):
        hfdem.run(INJECTION, output=tmp_path, progress=lambda s: False)
    r = hfdem.read(tmp_path)
    assert r.record["status"] == "stopped"
    assert 0 < r.record["summary"]["steps"] < r.record["model"]["steps"]
    assert r.series["step"][-1] == r.record["summary"]["steps"]
    assert os.path.exists(os.path.join(tmp_path, "report.html"))


def test_an_exception_in_the_callback_is_raised_again(tmp_path):
    def boom(s):
        raise KeyError("from the callback")

    with pytest.raises(KeyError, match="from the callback"):
        hfdem.run(INJECTION, output=tmp_path, progress=boom, report=False)


def test_bad_input_is_a_clear_error():
    with pytest.raises(ValueError, match=r"<scene text>:1:\d+: .*MeshSource"):
        hfdem.check("Scene(mesh: Nope)")
    with pytest.raises(OSError, match="cannot read scene file"):
        hfdem.check("no/such/scene.ron")
    with pytest.raises(FileNotFoundError):
        hfdem.read("no/such/run/folder")


def test_scene_text_takes_its_mesh_from_base():
    with open(os.path.join(ROOT, "cases", "demos", "borehole-breakdown.ron")) as f:
        text = f.read()
    info = hfdem.check(text, base=os.path.join(ROOT, "cases", "demos"))
    assert info["tetrahedra"] > 0
    with pytest.raises(ValueError, match="cube_borehole.msh"):
        hfdem.check(text, base=ROOT)


def test_report_is_written_with_its_figures(injection_run):
    path, _ = injection_run
    page = hfdem.report(path, png=False)
    html = open(page).read()
    assert html.count("<svg") >= 6
    assert "Injection pressure against time" in html
