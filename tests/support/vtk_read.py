"""Opens an hfdem run's PVD with VTK's own XML readers and checks what ParaView would see.

Usage: python3 tests/support/vtk_read.py OUT_DIR
Exits non-zero if the collection or any of its VTU files does not open, or has no cells.
Needs the `vtk` Python package (`pip install vtk`), which `.ci/run` installs.
"""
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import vtk

out = Path(sys.argv[1])
pvd = out / "run.pvd"
entries = ET.parse(pvd).getroot().findall("./Collection/DataSet")
assert entries, f"{pvd}: no datasets"
for ds in entries:
    f = out / ds.get("file")
    r = vtk.vtkXMLUnstructuredGridReader()
    r.SetFileName(str(f))
    r.Update()
    g = r.GetOutput()
    assert g.GetNumberOfCells() > 0, f"{f}: no cells"
    assert g.GetCellType(0) == vtk.VTK_TETRA, f"{f}: cell type {g.GetCellType(0)}"
    for name in ("displacement", "velocity"):
        a = g.GetPointData().GetArray(name)
        assert a is not None and a.GetNumberOfTuples() == g.GetNumberOfPoints(), f"{f}: {name}"
    for name in ("stress", "von_mises", "region"):
        a = g.GetCellData().GetArray(name)
        assert a is not None and a.GetNumberOfTuples() == g.GetNumberOfCells(), f"{f}: {name}"
last = out / entries[-1].get("file")
r = vtk.vtkXMLUnstructuredGridReader()
r.SetFileName(str(last))
r.Update()
uz = r.GetOutput().GetPointData().GetArray("displacement").GetRange(2)
print(f"vtk {vtk.vtkVersion.GetVTKVersion()}: {len(entries)} datasets open; last u_z range {uz}")
