//! # hfdem-io — output files for hfdem
//!
//! This crate owns the file formats: VTK XML unstructured grids ([`write_vtu`], tetrahedra or
//! triangles with point and cell data, base64 binary), ParaView collections ([`Pvd`]) that play a run
//! as a time series, and CSV time series ([`CsvSeries`]). Every file is written whole: to a temporary
//! file beside it, then renamed ([`write_atomic`]), so a reader never sees half a file and a crash
//! never leaves one. [`read`] reads them back (the run report and the Python package read a run
//! folder through it); [`record`] is the run's own record, `run.json`.
//!
//! It knows nothing of the physics: callers hand it slices of points, cells and named arrays.
//!
//! ```
//! use hfdem_io::{write_vtu, Cells, DataArray, Grid};
//! let dir = std::env::temp_dir().join("hfdem-io-doc");
//! std::fs::create_dir_all(&dir).unwrap();
//! let points = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
//! let grid = Grid {
//!     points: &points,
//!     cells: Cells::Tetra(&[[0, 1, 2, 3]]),
//!     point_data: vec![DataArray::f64("displacement", 3, vec![0.0; 12])],
//!     cell_data: vec![DataArray::i32("region", 1, vec![0])],
//! };
//! write_vtu(dir.join("one.vtu"), &grid).unwrap();
//! ```

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

pub mod read;
pub mod record;
pub use read::{Csv, ReadError, VtuGrid, read_pvd, read_vtu};

/// Errors of the writers: which file and why.
#[derive(Debug, thiserror::Error)]
pub enum IoError {
    #[error("cannot write {path}: {source}")]
    Write {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("output folder {path} cannot be written: {source}")]
    Folder {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("data array {name:?} has {got} values, expected {want}")]
    Shape {
        name: String,
        got: usize,
        want: usize,
    },
}

/// Writes `bytes` to `path` whole: into a temporary file beside it, then renamed over `path`.
pub fn write_atomic(path: impl AsRef<Path>, bytes: &[u8]) -> Result<(), IoError> {
    write_whole(path.as_ref(), bytes, false)
}

/// Like [`write_atomic`], and the file's bytes (and then the rename, by syncing the folder) reach
/// the disk before it returns: for checkpoints, which must survive a crash of the machine, not
/// only of the process.
pub fn write_durable(path: impl AsRef<Path>, bytes: &[u8]) -> Result<(), IoError> {
    write_whole(path.as_ref(), bytes, true)
}

/// A fresh temporary file beside `path`: `.NAME.PID-N-R.tmp`, created exclusively (an existing
/// file or a planted symbolic link of that name is never opened, let alone followed), its name
/// not guessable in advance (the process, a counter and the clock's nanoseconds).
fn create_temp(path: &Path) -> std::io::Result<(PathBuf, std::fs::File)> {
    use std::sync::atomic::{AtomicU64, Ordering};
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let dir = path.parent().unwrap_or(Path::new(""));
    let name = path
        .file_name()
        .map_or("out".into(), |n| n.to_string_lossy());
    let mut last = None;
    for _ in 0..16 {
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.subsec_nanos());
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let tmp = dir.join(format!(
            ".{name}.{}-{n}-{nanos:08x}.tmp",
            std::process::id()
        ));
        match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)
        {
            Ok(f) => return Ok((tmp, f)),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => last = Some(e),
            Err(e) => return Err(e),
        }
    }
    Err(last.unwrap_or_else(|| std::io::Error::other("no free temporary name")))
}

/// A temporary file, then renamed over `path`; with `durable`, synced before the rename and the
/// folder after it. On any error the temporary file is removed.
fn write_whole(path: &Path, bytes: &[u8], durable: bool) -> Result<(), IoError> {
    use std::io::Write;
    let err = |source| IoError::Write {
        path: path.to_path_buf(),
        source,
    };
    let (tmp, mut f) = create_temp(path).map_err(err)?;
    let written = f
        .write_all(bytes)
        .and_then(|()| if durable { f.sync_all() } else { Ok(()) });
    drop(f);
    if let Err(e) = written.and_then(|()| std::fs::rename(&tmp, path)) {
        let _ = std::fs::remove_file(&tmp);
        return Err(err(e));
    }
    if durable && let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        // best effort: not every platform can open a folder to sync it
        if let Ok(d) = std::fs::File::open(dir) {
            let _ = d.sync_all();
        }
    }
    Ok(())
}

/// Creates `dir` and proves it writable by creating and removing a probe file (exclusively, under
/// a fresh name), so that a run can refuse an unwritable folder before it starts.
pub fn ensure_writable_dir(dir: impl AsRef<Path>) -> Result<(), IoError> {
    let dir = dir.as_ref();
    let err = |source| IoError::Folder {
        path: dir.to_path_buf(),
        source,
    };
    std::fs::create_dir_all(dir).map_err(err)?;
    let (probe, f) = create_temp(&dir.join("hfdem-write-probe")).map_err(err)?;
    drop(f);
    std::fs::remove_file(&probe).map_err(err)
}

/// The values of a data array.
#[derive(Clone, Debug, PartialEq)]
pub enum Values {
    F64(Vec<f64>),
    I32(Vec<i32>),
}

/// A named array of `components` values per point or cell.
#[derive(Clone, Debug, PartialEq)]
pub struct DataArray {
    pub name: String,
    pub components: usize,
    pub values: Values,
}

impl DataArray {
    pub fn f64(name: &str, components: usize, values: Vec<f64>) -> DataArray {
        DataArray {
            name: name.into(),
            components,
            values: Values::F64(values),
        }
    }
    pub fn i32(name: &str, components: usize, values: Vec<i32>) -> DataArray {
        DataArray {
            name: name.into(),
            components,
            values: Values::I32(values),
        }
    }
    fn len(&self) -> usize {
        match &self.values {
            Values::F64(v) => v.len(),
            Values::I32(v) => v.len(),
        }
    }
}

/// Cells of a grid.
#[derive(Clone, Copy, Debug)]
pub enum Cells<'a> {
    Tetra(&'a [[u32; 4]]),
    Triangle(&'a [[u32; 3]]),
}

/// An unstructured grid to write.
#[derive(Clone, Debug)]
pub struct Grid<'a> {
    pub points: &'a [[f64; 3]],
    pub cells: Cells<'a>,
    pub point_data: Vec<DataArray>,
    pub cell_data: Vec<DataArray>,
}

const B64: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

/// Standard base64 (RFC 4648) with padding.
pub fn base64(bytes: &[u8]) -> String {
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            *chunk.get(1).unwrap_or(&0),
            *chunk.get(2).unwrap_or(&0),
        ];
        let n = ((b[0] as u32) << 16) | ((b[1] as u32) << 8) | b[2] as u32;
        for i in 0..4 {
            if i <= chunk.len() {
                out.push(B64[((n >> (18 - 6 * i)) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

/// A VTK binary block: a UInt64 byte count followed by the data, base64 encoded as one.
fn binary_block(data: &[u8]) -> String {
    let mut buf = Vec::with_capacity(8 + data.len());
    buf.extend_from_slice(&(data.len() as u64).to_le_bytes());
    buf.extend_from_slice(data);
    base64(&buf)
}

fn f64_bytes(v: &[f64]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}
fn i32_bytes(v: &[i32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}
fn i64_bytes(v: impl Iterator<Item = i64>) -> Vec<u8> {
    v.flat_map(|x| x.to_le_bytes()).collect()
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('"', "&quot;")
}

fn data_array(out: &mut String, a: &DataArray) {
    let (ty, body) = match &a.values {
        Values::F64(v) => ("Float64", binary_block(&f64_bytes(v))),
        Values::I32(v) => ("Int32", binary_block(&i32_bytes(v))),
    };
    let _ = writeln!(
        out,
        "        <DataArray type=\"{ty}\" Name=\"{}\" NumberOfComponents=\"{}\" format=\"binary\">\n{body}\n        </DataArray>",
        xml_escape(&a.name),
        a.components
    );
}

/// Renders a grid as a VTK XML UnstructuredGrid document (binary, little endian, UInt64 headers).
pub fn vtu_string(grid: &Grid) -> Result<String, IoError> {
    let np = grid.points.len();
    let (nc, per, vtk_type, conn): (usize, usize, u8, Vec<i64>) = match grid.cells {
        Cells::Tetra(c) => (
            c.len(),
            4,
            10,
            c.iter().flatten().map(|&i| i as i64).collect(),
        ),
        Cells::Triangle(c) => (
            c.len(),
            3,
            5,
            c.iter().flatten().map(|&i| i as i64).collect(),
        ),
    };
    for (arrays, count) in [(&grid.point_data, np), (&grid.cell_data, nc)] {
        for a in arrays {
            if a.len() != count * a.components {
                return Err(IoError::Shape {
                    name: a.name.clone(),
                    got: a.len(),
                    want: count * a.components,
                });
            }
        }
    }
    let mut s = String::new();
    s.push_str("<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n  <UnstructuredGrid>\n");
    let _ = writeln!(
        s,
        "    <Piece NumberOfPoints=\"{np}\" NumberOfCells=\"{nc}\">"
    );
    s.push_str("      <PointData>\n");
    for a in &grid.point_data {
        data_array(&mut s, a);
    }
    s.push_str("      </PointData>\n      <CellData>\n");
    for a in &grid.cell_data {
        data_array(&mut s, a);
    }
    s.push_str("      </CellData>\n      <Points>\n");
    let pts: Vec<f64> = grid.points.iter().flatten().copied().collect();
    data_array(&mut s, &DataArray::f64("Points", 3, pts));
    s.push_str("      </Points>\n      <Cells>\n");
    let _ = writeln!(
        s,
        "        <DataArray type=\"Int64\" Name=\"connectivity\" format=\"binary\">\n{}\n        </DataArray>",
        binary_block(&i64_bytes(conn.into_iter()))
    );
    let _ = writeln!(
        s,
        "        <DataArray type=\"Int64\" Name=\"offsets\" format=\"binary\">\n{}\n        </DataArray>",
        binary_block(&i64_bytes((1..=nc).map(|i| (i * per) as i64)))
    );
    let types = vec![vtk_type; nc];
    let _ = writeln!(
        s,
        "        <DataArray type=\"UInt8\" Name=\"types\" format=\"binary\">\n{}\n        </DataArray>",
        binary_block(&types)
    );
    s.push_str("      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n</VTKFile>\n");
    Ok(s)
}

/// Writes a grid to a `.vtu` file (whole).
pub fn write_vtu(path: impl AsRef<Path>, grid: &Grid) -> Result<(), IoError> {
    write_atomic(path, vtu_string(grid)?.as_bytes())
}

/// A ParaView collection: `(time, file, part)` entries in a `.pvd` that plays them as a series.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct Pvd {
    pub entries: Vec<(f64, String, u32)>,
}

impl Pvd {
    /// Adds a dataset (a file name relative to the `.pvd`) at `time` as part `part`.
    pub fn add(&mut self, time: f64, file: impl Into<String>, part: u32) {
        self.entries.push((time, file.into(), part));
    }

    /// Writes the collection (whole).
    pub fn write(&self, path: impl AsRef<Path>) -> Result<(), IoError> {
        let mut s = String::from(
            "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n",
        );
        for (t, f, p) in &self.entries {
            let _ = writeln!(
                s,
                "    <DataSet timestep=\"{t:e}\" group=\"\" part=\"{p}\" file=\"{}\"/>",
                xml_escape(f)
            );
        }
        s.push_str("  </Collection>\n</VTKFile>\n");
        write_atomic(path, s.as_bytes())
    }
}

/// A CSV time series held in memory and written whole at each flush.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct CsvSeries {
    pub header: Vec<String>,
    pub rows: Vec<Vec<f64>>,
}

impl CsvSeries {
    pub fn new(header: Vec<String>) -> CsvSeries {
        CsvSeries {
            header,
            rows: Vec::new(),
        }
    }

    /// Appends a row (its length must match the header).
    pub fn push(&mut self, row: Vec<f64>) {
        debug_assert_eq!(row.len(), self.header.len());
        self.rows.push(row);
    }

    /// The CSV text.
    pub fn render(&self) -> String {
        let mut s = self.header.join(",");
        s.push('\n');
        for r in &self.rows {
            let line: Vec<String> = r.iter().map(|x| format!("{x:.10e}")).collect();
            s.push_str(&line.join(","));
            s.push('\n');
        }
        s
    }

    /// Writes the whole series to `path`.
    pub fn write(&self, path: impl AsRef<Path>) -> Result<(), IoError> {
        write_atomic(path, self.render().as_bytes())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_rfc4648_vectors() {
        assert_eq!(base64(b""), "");
        assert_eq!(base64(b"f"), "Zg==");
        assert_eq!(base64(b"fo"), "Zm8=");
        assert_eq!(base64(b"foo"), "Zm9v");
        assert_eq!(base64(b"foobar"), "Zm9vYmFy");
    }

    #[test]
    fn shape_mismatch_is_refused() {
        let p = [[0.0; 3]; 4];
        let g = Grid {
            points: &p,
            cells: Cells::Tetra(&[[0, 1, 2, 3]]),
            point_data: vec![DataArray::f64("u", 3, vec![0.0; 5])],
            cell_data: vec![],
        };
        assert!(
            vtu_string(&g)
                .unwrap_err()
                .to_string()
                .contains("\"u\" has 5 values, expected 12")
        );
    }

    #[test]
    fn a_planted_link_or_file_is_never_written_through() {
        let dir = std::env::temp_dir().join(format!("hfdem-io-link-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let victim = dir.join("victim.txt");
        std::fs::write(&victim, b"keep").unwrap();
        // the name a writer of `path.tmp` would have used
        #[cfg(unix)]
        std::os::unix::fs::symlink(&victim, dir.join("run.pvd.tmp")).unwrap();
        write_atomic(dir.join("run.pvd"), b"new").unwrap();
        assert_eq!(std::fs::read(&victim).unwrap(), b"keep");
        assert_eq!(std::fs::read(dir.join("run.pvd")).unwrap(), b"new");
        // temporary names are fresh each time and created exclusively
        let (a, fa) = create_temp(&dir.join("x")).unwrap();
        let (b, fb) = create_temp(&dir.join("x")).unwrap();
        assert_ne!(a, b);
        drop((fa, fb));
        assert!(
            std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&a)
                .is_err()
        );
        // nothing of the writer's is left behind
        let left: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| n.starts_with(".run.pvd."))
            .collect();
        assert!(left.is_empty(), "{left:?}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn unwritable_folder_is_reported() {
        let e = ensure_writable_dir("/proc/hfdem-cannot-exist").unwrap_err();
        assert!(
            e.to_string()
                .starts_with("output folder /proc/hfdem-cannot-exist cannot be written"),
            "{e}"
        );
    }

    #[test]
    fn atomic_write_leaves_no_temporary() {
        let dir = std::env::temp_dir().join(format!("hfdem-io-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut s = CsvSeries::new(vec!["t".into(), "e".into()]);
        s.push(vec![0.0, 1.5]);
        s.write(dir.join("a.csv")).unwrap();
        assert_eq!(
            std::fs::read_to_string(dir.join("a.csv")).unwrap(),
            "t,e\n0.0000000000e0,1.5000000000e0\n"
        );
        assert!(!dir.join("a.csv.tmp").exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
