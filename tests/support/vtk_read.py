"""Opens an hfdem run's PVD with VTK's own XML readers and checks what ParaView would see.

Usage: python3 tests/support/vtk_read.py OUT_DIR
Exits non-zero if the collection or any of its VTU files does not open or lacks its arrays:
`fields_*.vtu` (tetrahedra: displacement, velocity; stress, von_mises, region) and, for runs with
joints, `cracks_*.vtu` (triangles: displacement; damage, broken, opening, slip, mode, break_time,
initial_aperture). Needs the `vtk` Python package (`pip install vtk`), which `.ci/run` installs.
"""
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import vtk

KINDS = {
    "fields_": (vtk.VTK_TETRA, ("displacement", "velocity"), ("stress", "von_mises", "region")),
    "cracks_": (vtk.VTK_TRIANGLE, ("displacement",), ("damage", "broken", "opening", "slip", "mode", "break_time", "initial_aperture")),
}

out = Path(sys.argv[1])
pvd = out / "run.pvd"
entries = ET.parse(pvd).getroot().findall("./Collection/DataSet")
assert entries, f"{pvd}: no datasets"
cracks = 0
for ds in entries:
    f = out / ds.get("file")
    kind = next(k for k in KINDS if f.name.startswith(k))
    cell_type, point_arrays, cell_arrays = KINDS[kind]
    r = vtk.vtkXMLUnstructuredGridReader()
    r.SetFileName(str(f))
    r.Update()
    assert r.GetErrorCode() == 0, f"{f}: VTK reader error {r.GetErrorCode()}"
    g = r.GetOutput()
    if kind == "fields_":
        assert g.GetNumberOfCells() > 0, f"{f}: no cells"
    else:
        cracks = max(cracks, g.GetNumberOfCells())
    if g.GetNumberOfCells() > 0:
        assert g.GetCellType(0) == cell_type, f"{f}: cell type {g.GetCellType(0)}"
        for name in point_arrays:
            a = g.GetPointData().GetArray(name)
            assert a is not None and a.GetNumberOfTuples() == g.GetNumberOfPoints(), f"{f}: {name}"
        for name in cell_arrays:
            a = g.GetCellData().GetArray(name)
            assert a is not None and a.GetNumberOfTuples() == g.GetNumberOfCells(), f"{f}: {name}"
print(f"vtk {vtk.vtkVersion.GetVTKVersion()}: {len(entries)} datasets open in {out}; most crack triangles in one file: {cracks}")
