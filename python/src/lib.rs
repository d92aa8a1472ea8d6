//! `hfdem._native`: the Rust side of the Python package. It runs and checks scenes through the
//! `hfdem` crate and reads a run folder through `hfdem-io`'s readers, handing Python plain
//! values — JSON text for records, little-endian bytes with a shape for arrays — which the
//! package's Python layer (`hfdem/__init__.py`) turns into dicts and numpy arrays. So this
//! module needs no numpy at build time and its wheel is one abi3 build for every CPython ≥ 3.9.

use std::path::{Path, PathBuf};
use std::sync::Mutex;

use pyo3::exceptions::{PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList};

use hfdem::io::{Csv, DataArray, Values};

pyo3::create_exception!(
    _native,
    UnstableError,
    PyRuntimeError,
    "The run became unstable; its outputs up to there are kept."
);
pyo3::create_exception!(
    _native,
    StoppedError,
    PyRuntimeError,
    "The progress callback stopped the run; its outputs up to there are kept."
);

/// The error chain as one line, as the command line prints it.
fn message(e: &(dyn std::error::Error + 'static)) -> String {
    hfdem::error_message(e)
}

/// The scene's text and the path that names it: `None` for the built-in default scene, a path
/// to a file, or scene text itself (what starts with `Scene(` after comments and space).
fn scene_source(scene: Option<&str>, base: Option<&Path>) -> PyResult<(String, PathBuf)> {
    let Some(s) = scene else {
        return Ok((
            hfdem::DEFAULT_SCENE.to_string(),
            PathBuf::from("<built-in default scene>"),
        ));
    };
    let body: String = s
        .lines()
        .filter(|l| !l.trim_start().starts_with("//"))
        .collect::<Vec<_>>()
        .join("\n");
    if body.trim_start().starts_with("Scene(") {
        // the name's folder anchors the scene's relative paths (meshes)
        let name = base.map_or_else(|| PathBuf::from("<scene text>"), |b| b.join("<scene text>"));
        return Ok((s.to_string(), name));
    }
    let p = PathBuf::from(s);
    match std::fs::read_to_string(&p) {
        Ok(text) => Ok((text, p)),
        Err(e) => Err(PyOSError::new_err(format!(
            "cannot read scene file {}: {e} (pass a path to a .ron file, scene text starting with `Scene(`, or None for the default scene)",
            p.display()
        ))),
    }
}

/// Builds a scene and describes its model as JSON (`hfdem.check`).
#[pyfunction]
#[pyo3(signature = (scene=None, base=None))]
fn check(py: Python<'_>, scene: Option<&str>, base: Option<PathBuf>) -> PyResult<String> {
    let (text, path) = scene_source(scene, base.as_deref())?;
    py.detach(|| {
        let (built, model) = hfdem::run::prepare(&text, &path).map_err(|e| message(&e))?;
        let total = hfdem::run::planned_steps(&built, model.dt());
        let record = hfdem::record::start(&path.display().to_string(), &model, total);
        serde_json_string(&record)
    })
    .map_err(PyValueError::new_err)
}

fn serde_json_string(r: &hfdem::io::record::RunRecord) -> Result<String, String> {
    r.to_json().map_err(|e| e.to_string())
}

/// The status handed to the progress callback, as a dict.
fn status_dict<'py>(py: Python<'py>, s: &hfdem::run::Status) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("step", s.step)?;
    d.set_item("total", s.total)?;
    d.set_item("time", s.time)?;
    d.set_item("end_time", s.end_time)?;
    d.set_item("wall_s", s.wall_s)?;
    d.set_item("steps_per_s", s.steps_per_s)?;
    d.set_item("eta_s", s.eta_s)?;
    d.set_item("injection_pressure", s.injection_pressure)?;
    d.set_item("broken_joints", s.broken_joints)?;
    d.set_item("done", s.done)?;
    Ok(d)
}

/// Runs a scene (`hfdem.run`); returns the output folder. The progress callback gets a status
/// dict about every half second and at the end; returning `False` stops the run, and an
/// exception it raises (Ctrl-C's KeyboardInterrupt included) stops it and is raised again here.
#[pyfunction]
#[pyo3(signature = (scene=None, output=None, progress=None, force=false, report=true, checkpoint_every=None, base=None))]
#[allow(clippy::too_many_arguments)]
fn run(
    py: Python<'_>,
    scene: Option<&str>,
    output: Option<PathBuf>,
    progress: Option<Py<PyAny>>,
    force: bool,
    report: bool,
    checkpoint_every: Option<f64>,
    base: Option<PathBuf>,
) -> PyResult<String> {
    let (text, path) = scene_source(scene, base.as_deref())?;
    let opts = hfdem::run::RunOptions {
        output_dir: output,
        quiet: true,
        checkpoint_every,
        force,
        ..Default::default()
    };
    let raised: Mutex<Option<PyErr>> = Mutex::new(None);
    let result = py.detach(|| {
        let mut hook = |s: &hfdem::run::Status| -> bool {
            Python::attach(|py| {
                if let Err(e) = py.check_signals() {
                    *raised.lock().unwrap_or_else(|p| p.into_inner()) = Some(e);
                    return false;
                }
                let Some(cb) = &progress else { return true };
                let r = status_dict(py, s).and_then(|d| cb.call1(py, (d,)));
                match r {
                    // only an explicit False stops (None, the usual return, goes on)
                    Ok(v) => !matches!(v.extract::<bool>(py), Ok(false)),
                    Err(e) => {
                        *raised.lock().unwrap_or_else(|p| p.into_inner()) = Some(e);
                        false
                    }
                }
            })
        };
        hfdem::run::run_scene_text_with(&text, &path, &opts, Some(&mut hook))
    });
    let dir = match &result {
        Ok(s) => Some(s.output_dir.clone()),
        Err(hfdem::run::RunError::Unstable(_, d) | hfdem::run::RunError::Stopped(_, d)) => {
            Some(d.clone())
        }
        Err(_) => None,
    };
    if let (Some(d), true) = (&dir, report) {
        let d = d.clone();
        // a report that cannot be written does not hide the run's own result
        let _ =
            py.detach(move || hfdem::report::write_report(&d, &hfdem::report::Options::default()));
    }
    if let Some(e) = raised.lock().unwrap_or_else(|p| p.into_inner()).take() {
        return Err(e);
    }
    match result {
        Ok(s) => Ok(s.output_dir.display().to_string()),
        Err(e @ hfdem::run::RunError::Unstable(..)) => Err(UnstableError::new_err(message(&e))),
        Err(e @ hfdem::run::RunError::Stopped(..)) => Err(StoppedError::new_err(message(&e))),
        Err(e) => Err(PyValueError::new_err(message(&e))),
    }
}

/// Writes `report.html` (and `report/*.png`) for a run folder; returns the page's path.
#[pyfunction]
#[pyo3(signature = (dir, png=true))]
fn report(py: Python<'_>, dir: PathBuf, png: bool) -> PyResult<String> {
    py.detach(|| {
        let opts = hfdem::report::Options {
            png,
            ..Default::default()
        };
        hfdem::report::write_report(&dir, &opts)
            .map(|r| r.html.display().to_string())
            .map_err(|e| message(&e))
    })
    .map_err(PyValueError::new_err)
}

fn f64_bytes(v: impl Iterator<Item = f64>) -> Vec<u8> {
    v.flat_map(|x| x.to_le_bytes()).collect()
}

/// A CSV file's numeric columns: (header, float64 bytes in row-major order, rows, skipped
/// lines); text columns are NaN there and given whole in the dict's `text`.
#[pyfunction]
fn read_csv<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyDict>> {
    let csv = Csv::read(&path).map_err(|e| PyOSError::new_err(message(&e)))?;
    let d = PyDict::new(py);
    let cols: Vec<Vec<f64>> = csv
        .header
        .iter()
        .map(|h| csv.numbers(h).unwrap_or_default())
        .collect();
    let rows = csv.rows.len();
    let bytes = f64_bytes((0..rows).flat_map(|r| cols.iter().map(move |c| c[r])));
    d.set_item("header", PyList::new(py, &csv.header)?)?;
    d.set_item("data", PyBytes::new(py, &bytes))?;
    d.set_item("rows", rows)?;
    d.set_item("skipped", PyList::new(py, &csv.skipped)?)?;
    // text columns: those with a field that is not a number
    let text = PyDict::new(py);
    for (k, h) in csv.header.iter().enumerate() {
        if csv.rows.iter().any(|r| r[k].parse::<f64>().is_err()) {
            text.set_item(h, PyList::new(py, csv.texts(h).unwrap_or_default())?)?;
        }
    }
    d.set_item("text", text)?;
    Ok(d)
}

/// A `.pvd`'s entries: a list of (time, file, part).
#[pyfunction]
fn read_pvd(path: PathBuf) -> PyResult<Vec<(f64, String, u32)>> {
    hfdem::io::read_pvd(&path)
        .map(|p| p.entries)
        .map_err(|e| PyOSError::new_err(message(&e)))
}

fn array_dict<'py>(py: Python<'py>, arrays: &[DataArray]) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for a in arrays {
        let (bytes, dtype): (Vec<u8>, &str) = match &a.values {
            Values::F64(v) => (f64_bytes(v.iter().copied()), "<f8"),
            Values::I32(v) => (v.iter().flat_map(|x| x.to_le_bytes()).collect(), "<i4"),
        };
        d.set_item(&a.name, (PyBytes::new(py, &bytes), dtype, a.components))?;
    }
    Ok(d)
}

/// A `.vtu` written by hfdem: points (float64 bytes, n × 3), connectivity and offsets (int64
/// bytes), types (uint8 bytes), and the point and cell arrays as (bytes, dtype, components).
#[pyfunction]
fn read_vtu<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyDict>> {
    let g = hfdem::io::read_vtu(&path).map_err(|e| PyOSError::new_err(message(&e)))?;
    let d = PyDict::new(py);
    d.set_item(
        "points",
        PyBytes::new(py, &f64_bytes(g.points.iter().flatten().copied())),
    )?;
    let i64_bytes = |v: &[i64]| -> Vec<u8> { v.iter().flat_map(|x| x.to_le_bytes()).collect() };
    d.set_item(
        "connectivity",
        PyBytes::new(py, &i64_bytes(&g.connectivity)),
    )?;
    d.set_item("offsets", PyBytes::new(py, &i64_bytes(&g.offsets)))?;
    d.set_item("types", PyBytes::new(py, &g.types))?;
    d.set_item("point_data", array_dict(py, &g.point_data)?)?;
    d.set_item("cell_data", array_dict(py, &g.cell_data)?)?;
    Ok(d)
}

/// A run folder's record (`run.json`) as JSON text, or None.
#[pyfunction]
fn read_record(dir: PathBuf) -> Option<String> {
    hfdem::io::record::RunRecord::read(Path::new(&dir)).and_then(|r| r.to_json().ok())
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(check, m)?)?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(report, m)?)?;
    m.add_function(wrap_pyfunction!(read_csv, m)?)?;
    m.add_function(wrap_pyfunction!(read_pvd, m)?)?;
    m.add_function(wrap_pyfunction!(read_vtu, m)?)?;
    m.add_function(wrap_pyfunction!(read_record, m)?)?;
    m.add("UnstableError", m.py().get_type::<UnstableError>())?;
    m.add("StoppedError", m.py().get_type::<StoppedError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
