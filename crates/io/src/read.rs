//! Reading back what the writers of this crate write: the CSV series and catalogues, the `.pvd`
//! collection and the base64-binary `.vtu` grids. These are for a run's own outputs (the report,
//! the Python package), not a general VTK reader: a file in another of VTK's encodings is refused
//! with what it holds, and anything malformed is an error naming the file and what is wrong —
//! never a panic. A CSV line whose field count is not the header's (the last line of a file cut
//! short by a killed writer) is skipped and counted, not fatal.

use std::path::{Path, PathBuf};

/// Errors of the readers: which file and what is wrong with it.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    #[error("cannot read {path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: {what}")]
    Format { path: PathBuf, what: String },
}

fn read_text(path: &Path) -> Result<String, ReadError> {
    std::fs::read_to_string(path).map_err(|source| ReadError::Io {
        path: path.to_path_buf(),
        source,
    })
}

fn format_error(path: &Path, what: impl Into<String>) -> ReadError {
    ReadError::Format {
        path: path.to_path_buf(),
        what: what.into(),
    }
}

/// A CSV file with a header line: its fields as text, by row.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Csv {
    pub header: Vec<String>,
    pub rows: Vec<Vec<String>>,
    /// Lines (1-based) skipped because their field count was not the header's.
    pub skipped: Vec<usize>,
}

impl Csv {
    /// Parses CSV text (no quoting: hfdem writes none).
    pub fn parse(text: &str) -> Csv {
        let mut lines = text.lines();
        let header: Vec<String> = lines
            .next()
            .map(|h| h.split(',').map(|s| s.trim().to_string()).collect())
            .unwrap_or_default();
        let mut rows = Vec::new();
        let mut skipped = Vec::new();
        for (k, line) in lines.enumerate() {
            if line.trim().is_empty() {
                continue;
            }
            let fields: Vec<String> = line.split(',').map(|s| s.trim().to_string()).collect();
            if fields.len() == header.len() {
                rows.push(fields);
            } else {
                skipped.push(k + 2);
            }
        }
        Csv {
            header,
            rows,
            skipped,
        }
    }

    /// Reads a CSV file.
    pub fn read(path: impl AsRef<Path>) -> Result<Csv, ReadError> {
        Ok(Csv::parse(&read_text(path.as_ref())?))
    }

    /// The index of a column.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h == name)
    }

    /// A column as numbers (NaN where a field is not a number); `None` if there is no such column.
    pub fn numbers(&self, name: &str) -> Option<Vec<f64>> {
        let c = self.column(name)?;
        Some(
            self.rows
                .iter()
                .map(|r| r[c].parse::<f64>().unwrap_or(f64::NAN))
                .collect(),
        )
    }

    /// A column as text; `None` if there is no such column.
    pub fn texts(&self, name: &str) -> Option<Vec<String>> {
        let c = self.column(name)?;
        Some(self.rows.iter().map(|r| r[c].clone()).collect())
    }
}

/// The value of `name="…"` in an XML start tag's text.
fn attribute<'a>(tag: &'a str, name: &str) -> Option<&'a str> {
    let key = format!(" {name}=\"");
    let start = tag.find(&key)? + key.len();
    let len = tag[start..].find('"')?;
    Some(&tag[start..start + len])
}

fn xml_unescape(s: &str) -> String {
    s.replace("&quot;", "\"")
        .replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&amp;", "&")
}

/// Reads a `.pvd` collection: its `(time, file, part)` entries in file order.
pub fn read_pvd(path: impl AsRef<Path>) -> Result<crate::Pvd, ReadError> {
    let path = path.as_ref();
    let text = read_text(path)?;
    if !text.contains("type=\"Collection\"") {
        return Err(format_error(path, "not a VTK collection (.pvd) file"));
    }
    let mut pvd = crate::Pvd::default();
    for (k, piece) in text.split("<DataSet").skip(1).enumerate() {
        let tag = piece.split('>').next().unwrap_or("");
        let bad = |what: &str| format_error(path, format!("data set {}: {what}", k + 1));
        let time = attribute(tag, "timestep")
            .ok_or_else(|| bad("no timestep"))?
            .parse::<f64>()
            .map_err(|_| bad("timestep is not a number"))?;
        let file = attribute(tag, "file").ok_or_else(|| bad("no file"))?;
        let part = attribute(tag, "part")
            .unwrap_or("0")
            .parse::<u32>()
            .map_err(|_| bad("part is not a whole number"))?;
        pvd.add(time, xml_unescape(file), part);
    }
    Ok(pvd)
}

/// Decodes standard base64 (RFC 4648, padded); `None` on a character outside the alphabet or a
/// length that is not a whole number of quads. Whitespace is ignored.
pub fn base64_decode(text: &str) -> Option<Vec<u8>> {
    fn value(c: u8) -> Option<u32> {
        Some(match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' => 62,
            b'/' => 63,
            _ => return None,
        } as u32)
    }
    let chars: Vec<u8> = text.bytes().filter(|c| !c.is_ascii_whitespace()).collect();
    if !chars.len().is_multiple_of(4) {
        return None;
    }
    let mut out = Vec::with_capacity(chars.len() / 4 * 3);
    for (q, quad) in chars.chunks(4).enumerate() {
        let last = q + 1 == chars.len() / 4;
        let pad = quad.iter().rev().take_while(|&&c| c == b'=').count();
        if pad > 2 || (pad > 0 && !last) {
            return None;
        }
        let mut n = 0u32;
        for &c in &quad[..4 - pad] {
            n = (n << 6) | value(c)?;
        }
        n <<= 6 * pad as u32;
        let bytes = [(n >> 16) as u8, (n >> 8) as u8, n as u8];
        out.extend_from_slice(&bytes[..3 - pad]);
    }
    Some(out)
}

/// A grid read back from a `.vtu`: points, cells (VTK's connectivity, offsets and types), and the
/// point and cell arrays (Float64 arrays as `F64`, every integer type as `I32` where it fits).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct VtuGrid {
    pub points: Vec<[f64; 3]>,
    pub connectivity: Vec<i64>,
    pub offsets: Vec<i64>,
    pub types: Vec<u8>,
    pub point_data: Vec<crate::DataArray>,
    pub cell_data: Vec<crate::DataArray>,
}

impl VtuGrid {
    /// The nodes of each cell (all of one size: hfdem writes tetrahedra or triangles).
    pub fn cells<const N: usize>(&self) -> Option<Vec<[u32; N]>> {
        let mut out = Vec::with_capacity(self.offsets.len());
        let mut start = 0usize;
        for &end in &self.offsets {
            let end = usize::try_from(end).ok()?;
            if end < start || end - start != N || end > self.connectivity.len() {
                return None;
            }
            let mut c = [0u32; N];
            for (k, v) in self.connectivity[start..end].iter().enumerate() {
                c[k] = u32::try_from(*v).ok()?;
            }
            out.push(c);
            start = end;
        }
        Some(out)
    }

    /// A point or cell array by name.
    pub fn array(&self, name: &str) -> Option<&crate::DataArray> {
        self.point_data
            .iter()
            .chain(&self.cell_data)
            .find(|a| a.name == name)
    }
}

/// One decoded `<DataArray>`: its attributes and raw bytes.
struct RawArray {
    name: String,
    ty: String,
    components: usize,
    bytes: Vec<u8>,
}

fn raw_arrays(path: &Path, section: &str) -> Result<Vec<RawArray>, ReadError> {
    let mut out = Vec::new();
    for piece in section.split("<DataArray").skip(1) {
        let (tag, rest) = piece
            .split_once('>')
            .ok_or_else(|| format_error(path, "a DataArray tag is not closed"))?;
        let name = xml_unescape(attribute(tag, "Name").unwrap_or(""));
        let bad = |what: &str| format_error(path, format!("data array {name:?}: {what}"));
        let format = attribute(tag, "format").unwrap_or("ascii");
        if format != "binary" {
            return Err(bad(&format!(
                "format {format:?}: only the inline base64 binary arrays hfdem writes are read"
            )));
        }
        let ty = attribute(tag, "type")
            .ok_or_else(|| bad("no type"))?
            .to_string();
        let components = attribute(tag, "NumberOfComponents")
            .unwrap_or("1")
            .parse::<usize>()
            .map_err(|_| bad("NumberOfComponents is not a whole number"))?
            .max(1);
        let body = rest
            .split("</DataArray>")
            .next()
            .ok_or_else(|| bad("not closed"))?;
        let block = base64_decode(body).ok_or_else(|| bad("its data is not base64"))?;
        if block.len() < 8 {
            return Err(bad("its data has no byte-count header"));
        }
        let (head, data) = block.split_at(8);
        let count = u64::from_le_bytes(head.try_into().unwrap_or([0; 8]));
        if count != data.len() as u64 {
            return Err(bad(&format!(
                "its header counts {count} bytes, the data has {}",
                data.len()
            )));
        }
        out.push(RawArray {
            name,
            ty,
            components,
            bytes: data.to_vec(),
        });
    }
    Ok(out)
}

fn element_size(ty: &str) -> Option<usize> {
    Some(match ty {
        "Float64" | "Int64" | "UInt64" => 8,
        "Float32" | "Int32" | "UInt32" => 4,
        "Int16" | "UInt16" => 2,
        "Int8" | "UInt8" => 1,
        _ => return None,
    })
}

impl RawArray {
    fn check(&self, path: &Path) -> Result<usize, ReadError> {
        let size = element_size(&self.ty).ok_or_else(|| {
            format_error(
                path,
                format!("data array {:?}: unknown type {:?}", self.name, self.ty),
            )
        })?;
        if !self.bytes.len().is_multiple_of(size) {
            return Err(format_error(
                path,
                format!(
                    "data array {:?}: {} bytes are not whole values",
                    self.name,
                    self.bytes.len()
                ),
            ));
        }
        Ok(size)
    }

    fn f64s(&self, path: &Path) -> Result<Vec<f64>, ReadError> {
        let size = self.check(path)?;
        let c = self.bytes.chunks_exact(size);
        Ok(match self.ty.as_str() {
            "Float64" => c
                .map(|b| f64::from_le_bytes(b.try_into().unwrap_or([0; 8])))
                .collect(),
            "Float32" => c
                .map(|b| f32::from_le_bytes(b.try_into().unwrap_or([0; 4])) as f64)
                .collect(),
            _ => self.i64s(path)?.into_iter().map(|v| v as f64).collect(),
        })
    }

    fn i64s(&self, path: &Path) -> Result<Vec<i64>, ReadError> {
        let size = self.check(path)?;
        let c = self.bytes.chunks_exact(size);
        let not_integer = || {
            format_error(
                path,
                format!(
                    "data array {:?}: {} is not an integer type",
                    self.name, self.ty
                ),
            )
        };
        Ok(match self.ty.as_str() {
            "Int64" => c
                .map(|b| i64::from_le_bytes(b.try_into().unwrap_or([0; 8])))
                .collect(),
            "UInt64" => c
                .map(|b| u64::from_le_bytes(b.try_into().unwrap_or([0; 8])) as i64)
                .collect(),
            "Int32" => c
                .map(|b| i32::from_le_bytes(b.try_into().unwrap_or([0; 4])) as i64)
                .collect(),
            "UInt32" => c
                .map(|b| u32::from_le_bytes(b.try_into().unwrap_or([0; 4])) as i64)
                .collect(),
            "Int16" => c
                .map(|b| i16::from_le_bytes(b.try_into().unwrap_or([0; 2])) as i64)
                .collect(),
            "UInt16" => c
                .map(|b| u16::from_le_bytes(b.try_into().unwrap_or([0; 2])) as i64)
                .collect(),
            "Int8" => c.map(|b| b[0] as i8 as i64).collect(),
            "UInt8" => c.map(|b| b[0] as i64).collect(),
            _ => return Err(not_integer()),
        })
    }

    fn data_array(&self, path: &Path) -> Result<crate::DataArray, ReadError> {
        let values = if self.ty.starts_with("Float") {
            crate::Values::F64(self.f64s(path)?)
        } else {
            let v = self.i64s(path)?;
            match v.iter().map(|&x| i32::try_from(x)).collect() {
                Ok(v) => crate::Values::I32(v),
                Err(_) => crate::Values::F64(v.into_iter().map(|x| x as f64).collect()),
            }
        };
        Ok(crate::DataArray {
            name: self.name.clone(),
            components: self.components,
            values,
        })
    }
}

/// The text between `<name>` and `</name>` (empty when the section is absent or empty).
fn section<'a>(text: &'a str, name: &str) -> &'a str {
    let open = format!("<{name}>");
    let close = format!("</{name}>");
    text.find(&open)
        .and_then(|s| {
            let body = &text[s + open.len()..];
            body.find(&close).map(|e| &body[..e])
        })
        .unwrap_or("")
}

/// Reads a `.vtu` written by [`crate::write_vtu`] (one piece, inline base64, UInt64 headers).
pub fn read_vtu(path: impl AsRef<Path>) -> Result<VtuGrid, ReadError> {
    let path = path.as_ref();
    let text = read_text(path)?;
    parse_vtu(path, &text)
}

/// Parses the text of a `.vtu` (`path` names it in errors).
pub fn parse_vtu(path: &Path, text: &str) -> Result<VtuGrid, ReadError> {
    if !text.contains("type=\"UnstructuredGrid\"") {
        return Err(format_error(path, "not a VTK UnstructuredGrid (.vtu) file"));
    }
    if text.contains("header_type=\"UInt32\"") || text.contains("compressor=") {
        return Err(format_error(
            path,
            "UInt32 headers or compression: only the uncompressed UInt64-header files hfdem writes are read",
        ));
    }
    let piece = text
        .split("<Piece")
        .nth(1)
        .ok_or_else(|| format_error(path, "no Piece"))?;
    let tag = piece.split('>').next().unwrap_or("");
    let count = |name: &str| -> Result<usize, ReadError> {
        attribute(tag, name)
            .and_then(|v| v.parse().ok())
            .ok_or_else(|| format_error(path, format!("the Piece has no valid {name}")))
    };
    let (np, nc) = (count("NumberOfPoints")?, count("NumberOfCells")?);
    let arrays = |name: &str| -> Result<Vec<crate::DataArray>, ReadError> {
        raw_arrays(path, section(piece, name))?
            .iter()
            .map(|a| a.data_array(path))
            .collect()
    };
    let (point_data, cell_data) = (arrays("PointData")?, arrays("CellData")?);
    for (list, n, what) in [(&point_data, np, "point"), (&cell_data, nc, "cell")] {
        for a in list.iter() {
            let len = match &a.values {
                crate::Values::F64(v) => v.len(),
                crate::Values::I32(v) => v.len(),
            };
            if len != n * a.components {
                return Err(format_error(
                    path,
                    format!(
                        "{what} array {:?} has {len} values, expected {} ({n} × {})",
                        a.name,
                        n * a.components,
                        a.components
                    ),
                ));
            }
        }
    }
    let pts = raw_arrays(path, section(piece, "Points"))?;
    let coords = match pts.first() {
        Some(p) => p.f64s(path)?,
        None if np == 0 => Vec::new(),
        None => return Err(format_error(path, "no Points array")),
    };
    if coords.len() != 3 * np {
        return Err(format_error(
            path,
            format!("{} point coordinates, expected {}", coords.len(), 3 * np),
        ));
    }
    let points = coords.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
    let cells = raw_arrays(path, section(piece, "Cells"))?;
    let find = |name: &str| cells.iter().find(|a| a.name == name);
    let connectivity = match find("connectivity") {
        Some(a) => a.i64s(path)?,
        None => Vec::new(),
    };
    let offsets = match find("offsets") {
        Some(a) => a.i64s(path)?,
        None => Vec::new(),
    };
    let types = match find("types") {
        Some(a) => a.i64s(path)?.into_iter().map(|t| t as u8).collect(),
        None => Vec::new(),
    };
    if offsets.len() != nc || types.len() != nc {
        return Err(format_error(
            path,
            format!(
                "{nc} cells, but {} offsets and {} types",
                offsets.len(),
                types.len()
            ),
        ));
    }
    if offsets
        .last()
        .is_some_and(|&o| o as usize != connectivity.len())
        || offsets.windows(2).any(|w| w[1] < w[0])
    {
        return Err(format_error(
            path,
            "cell offsets do not match the connectivity",
        ));
    }
    if connectivity.iter().any(|&i| i < 0 || i as usize >= np) {
        return Err(format_error(
            path,
            "a cell names a point the grid does not have",
        ));
    }
    Ok(VtuGrid {
        points,
        connectivity,
        offsets,
        types,
        point_data,
        cell_data,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Cells, DataArray, Grid, Values, vtu_string};

    #[test]
    fn base64_round_trips() {
        for n in 0..40usize {
            let bytes: Vec<u8> = (0..n).map(|i| (i * 37 + 11) as u8).collect();
            assert_eq!(
                base64_decode(&crate::base64(&bytes)).as_deref(),
                Some(&bytes[..])
            );
        }
        assert_eq!(base64_decode("Zm9v\nYmFy"), Some(b"foobar".to_vec()));
        assert_eq!(base64_decode("Zm9"), None);
        assert_eq!(base64_decode("Zm9*"), None);
        assert_eq!(base64_decode("Zg==Zm9v"), None);
    }

    #[test]
    fn a_written_grid_reads_back_bitwise() {
        let points = [
            [0.0, 0.1, -2.5e-9],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.3, 0.3, 1.0],
        ];
        let grid = Grid {
            points: &points,
            cells: Cells::Triangle(&[[0, 1, 2], [1, 3, 2]]),
            point_data: vec![DataArray::f64(
                "u",
                3,
                (0..12).map(|i| i as f64 / 7.0).collect(),
            )],
            cell_data: vec![
                DataArray::i32("broken", 1, vec![1, -4]),
                DataArray::f64("damage", 3, vec![0.5, f64::NAN, 1e300, 0.0, -0.0, 1.0]),
            ],
        };
        let back = parse_vtu(Path::new("t.vtu"), &vtu_string(&grid).unwrap()).unwrap();
        assert_eq!(back.points, points);
        assert_eq!(back.cells::<3>(), Some(vec![[0, 1, 2], [1, 3, 2]]));
        assert_eq!(back.types, vec![5, 5]);
        assert_eq!(back.point_data, grid.point_data);
        assert_eq!(back.cell_data[0], grid.cell_data[0]);
        let (Values::F64(a), Values::F64(b)) =
            (&back.cell_data[1].values, &grid.cell_data[1].values)
        else {
            panic!("damage is not Float64")
        };
        assert!(a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits()));
        assert!(back.cells::<4>().is_none());
    }

    #[test]
    fn a_damaged_grid_is_an_error_not_a_panic() {
        let points = [[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let grid = Grid {
            points: &points,
            cells: Cells::Tetra(&[[0, 1, 2, 3]]),
            point_data: vec![DataArray::f64("u", 3, vec![0.0; 12])],
            cell_data: vec![],
        };
        let text = vtu_string(&grid).unwrap();
        // every cut of the file, and every byte changed in turn, reads or errs, never panics
        for cut in (0..text.len()).step_by(7) {
            let _ = parse_vtu(Path::new("cut.vtu"), &text[..cut]);
        }
        let bytes = text.as_bytes();
        for k in (0..bytes.len()).step_by(3) {
            let mut b = bytes.to_vec();
            b[k] = if b[k] == b'A' { b'/' } else { b'A' };
            if let Ok(s) = std::str::from_utf8(&b) {
                let _ = parse_vtu(Path::new("bad.vtu"), s);
            }
        }
        let e = parse_vtu(Path::new("half.vtu"), &text[..text.len() / 2]).unwrap_err();
        assert!(e.to_string().starts_with("half.vtu: "), "{e}");
        let ascii = text.replace("format=\"binary\"", "format=\"ascii\"");
        let e = parse_vtu(Path::new("a.vtu"), &ascii)
            .unwrap_err()
            .to_string();
        assert!(e.contains("only the inline base64 binary"), "{e}");
    }

    #[test]
    fn csv_skips_a_cut_last_line_and_reads_columns() {
        let c = Csv::parse("time,mode,e\n0.0e0,I,1.5\n1.0e0,II,NaN\n2.0e0,I\n");
        assert_eq!(c.rows.len(), 2);
        assert_eq!(c.skipped, vec![4]);
        assert_eq!(c.numbers("time"), Some(vec![0.0, 1.0]));
        assert_eq!(
            c.texts("mode"),
            Some(vec!["I".to_string(), "II".to_string()])
        );
        assert!(c.numbers("e").unwrap()[1].is_nan());
        assert_eq!(c.numbers("none"), None);
        assert_eq!(Csv::parse(""), Csv::default());
    }

    #[test]
    fn a_written_collection_reads_back() {
        let dir = std::env::temp_dir().join(format!("hfdem-io-pvd-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut p = crate::Pvd::default();
        p.add(0.0, "fields_00000.vtu", 0);
        p.add(1.25e-3, "cracks_&_00001.vtu", 1);
        p.write(dir.join("run.pvd")).unwrap();
        let back = read_pvd(dir.join("run.pvd")).unwrap();
        assert_eq!(back.entries, p.entries);
        std::fs::write(
            dir.join("x.pvd"),
            "<VTKFile type=\"Collection\"><DataSet file=\"a\"/>",
        )
        .unwrap();
        let e = read_pvd(dir.join("x.pvd")).unwrap_err().to_string();
        assert!(e.contains("data set 1: no timestep"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
