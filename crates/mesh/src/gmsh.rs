//! Reader for Gmsh `.msh` files: format 4.1 (ASCII and binary, body parsed by the `mshio` crate;
//! what it cannot take as it is dealt with first, `msh41.rs`) and
//! format 2.2 (ASCII, parsed here). `$PhysicalNames` is parsed here for both, since `mshio` drops it.
//!
//! Tetrahedra (element type 4) become the mesh, grouped into regions by their physical volume;
//! triangles (type 2) on a physical surface become [`TaggedFace`]s of that surface. Other elements
//! (points, lines, higher order) are ignored. Vertices used by no tetrahedron are dropped.
//! Reference: Gmsh reference manual, §10 "Gmsh file formats" (MSH 4.1 and legacy 2.2).

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use crate::{MeshError, TaggedFace, TetMesh};

/// Gmsh element type numbers used here.
const TRI3: i64 = 2;
const TET4: i64 = 4;

/// Reads a Gmsh mesh file, orients its tetrahedra (reordering inverted ones) and refuses
/// degenerate elements with their number.
pub fn read_msh(path: impl AsRef<Path>) -> Result<TetMesh, MeshError> {
    let path = path.as_ref();
    let bytes = std::fs::read(path).map_err(|source| MeshError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    parse_msh(&bytes, path)
}

/// Parses the bytes of a `.msh` file; `path` is used in error messages only.
pub fn parse_msh(bytes: &[u8], path: &Path) -> Result<TetMesh, MeshError> {
    let perr = |line: usize, message: String| MeshError::Parse {
        path: path.to_path_buf(),
        line,
        message,
    };
    let fmt_at = find(bytes, b"$MeshFormat").ok_or_else(|| {
        perr(
            1,
            "no $MeshFormat section: this is not a Gmsh .msh file".into(),
        )
    })?;
    let header_line = line_after(bytes, fmt_at).ok_or_else(|| {
        perr(
            line_of(bytes, fmt_at),
            "$MeshFormat has no version line".into(),
        )
    })?;
    let mut words = header_line.split_whitespace();
    let version = words.next().unwrap_or("").to_string();
    let file_type = words.next().unwrap_or("0");
    let names = physical_names(bytes, path)?;
    let raw = if version.starts_with("4.1") {
        // Gmsh writes 0 (ASCII) or 1 (binary) and its size_t, 8 (or 4 on 32-bit builds); the
        // MSH 4.1 parser (mshio) has no answer but a panic for other sizes
        let data_size = words.next().unwrap_or("");
        if !matches!(file_type, "0" | "1") || !matches!(data_size, "4" | "8") {
            return Err(perr(
                line_of(bytes, fmt_at) + 1,
                format!(
                    "the $MeshFormat line {:?} must read \"4.1 0 8\" (ASCII) or \"4.1 1 8\" (binary): file type 0 or 1, data size 4 or 8",
                    header_line.trim()
                ),
            ));
        }
        let (binary, size_t) = (file_type == "1", if data_size == "4" { 4 } else { 8 });
        // headers the parser would overflow on, refused first
        for (name, what) in [(&b"$Nodes"[..], "nodes"), (&b"$Elements"[..], "elements")] {
            if let Some([_, n, lo, hi]) = crate::msh41::section_header(bytes, name, binary, size_t)
                && (n == 0 || hi < lo)
            {
                let at = find(bytes, name).unwrap_or(0);
                return Err(perr(
                    line_of(bytes, at) + 1,
                    format!(
                        "{} announces {n} {what} with tags from {lo} to {hi}: a mesh needs at least one, and the largest tag cannot be below the smallest",
                        String::from_utf8_lossy(name)
                    ),
                ));
            }
        }
        // parametric node blocks made plain first (the parser reads only plain ones)
        let plain = crate::msh41::plain_nodes(bytes, binary, size_t);
        parse_v41(plain.as_deref().unwrap_or(bytes), path)?
    } else if version.starts_with("2.2") {
        if file_type != "0" {
            return Err(MeshError::UnsupportedVersion {
                path: path.to_path_buf(),
                version: format!("{version} binary"),
            });
        }
        parse_v22(bytes, path)?
    } else {
        return Err(MeshError::UnsupportedVersion {
            path: path.to_path_buf(),
            version,
        });
    };
    assemble(raw, &names, path)
}

/// Tag-level content of a file before it is turned into a [`TetMesh`].
struct RawMesh {
    /// (node tag, coordinates)
    nodes: Vec<(u64, [f64; 3])>,
    /// (physical tag or 0, node tags)
    tets: Vec<(i64, [u64; 4], u64)>,
    tris: Vec<(i64, [u64; 3])>,
}

/// The offset of the first occurrence of `needle` in `hay`.
pub(crate) fn find(hay: &[u8], needle: &[u8]) -> Option<usize> {
    hay.windows(needle.len()).position(|w| w == needle)
}

fn line_of(bytes: &[u8], offset: usize) -> usize {
    bytes[..offset.min(bytes.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

fn line_after(bytes: &[u8], at: usize) -> Option<&str> {
    let start = at + bytes[at..].iter().position(|&b| b == b'\n')? + 1;
    let end = start
        + bytes[start..]
            .iter()
            .position(|&b| b == b'\n')
            .unwrap_or(bytes.len() - start);
    std::str::from_utf8(&bytes[start..end]).ok().map(str::trim)
}

/// `$PhysicalNames`: `(dimension, tag) → name`. The section is ASCII in every format.
fn physical_names(bytes: &[u8], path: &Path) -> Result<HashMap<(i64, i64), String>, MeshError> {
    let mut names = HashMap::new();
    let Some(at) = find(bytes, b"$PhysicalNames") else {
        return Ok(names);
    };
    let end = find(&bytes[at..], b"$EndPhysicalNames")
        .map(|e| at + e)
        .ok_or_else(|| MeshError::Parse {
            path: path.to_path_buf(),
            line: line_of(bytes, at),
            message: "$PhysicalNames is not closed by $EndPhysicalNames".into(),
        })?;
    let first_line = line_of(bytes, at);
    let text = String::from_utf8_lossy(&bytes[at..end]);
    let mut lines = text.lines().enumerate().skip(1);
    let count: usize = match lines.next() {
        Some((_, l)) => l.trim().parse().map_err(|_| MeshError::Parse {
            path: path.to_path_buf(),
            line: first_line + 1,
            message: format!("expected the number of physical names, found {l:?}"),
        })?,
        None => 0,
    };
    for (i, l) in lines.take(count) {
        let bad = || MeshError::Parse {
            path: path.to_path_buf(),
            line: first_line + i,
            message: format!("expected `dimension tag \"name\"`, found {l:?}"),
        };
        let mut it = l.splitn(3, char::is_whitespace);
        let dim: i64 = it.next().and_then(|s| s.parse().ok()).ok_or_else(bad)?;
        let tag: i64 = it
            .next()
            .and_then(|s| s.trim().parse().ok())
            .ok_or_else(bad)?;
        let name = it
            .next()
            .ok_or_else(bad)?
            .trim()
            .trim_matches('"')
            .to_string();
        names.insert((dim, tag), name);
    }
    Ok(names)
}

fn parse_v41(bytes: &[u8], path: &Path) -> Result<RawMesh, MeshError> {
    let msh = mshio::parse_msh_bytes(bytes).map_err(|e| {
        let offset = e
            .backtrace
            .first()
            .map(|(rest, _)| bytes.len() - rest.len())
            .unwrap_or(0);
        let what: Vec<String> = e.filter_msh_errors().map(|(_, k)| k.to_string()).collect();
        MeshError::Parse {
            path: path.to_path_buf(),
            line: line_of(bytes, offset),
            message: format!(
                "malformed or truncated MSH 4.1 data (byte {offset}): {}",
                if what.is_empty() {
                    "unexpected content".to_string()
                } else {
                    what.join("; ")
                }
            ),
        }
    })?;
    let mut volume_phys: HashMap<i64, i64> = HashMap::new();
    let mut surface_phys: HashMap<i64, i64> = HashMap::new();
    if let Some(ent) = &msh.data.entities {
        for v in &ent.volumes {
            volume_phys.insert(
                v.tag as i64,
                v.physical_tags.first().copied().unwrap_or(0) as i64,
            );
        }
        for s in &ent.surfaces {
            surface_phys.insert(
                s.tag as i64,
                s.physical_tags.first().copied().unwrap_or(0) as i64,
            );
        }
    }
    let mut raw = RawMesh {
        nodes: Vec::new(),
        tets: Vec::new(),
        tris: Vec::new(),
    };
    if let Some(nodes) = &msh.data.nodes {
        let mut next = nodes.min_node_tag;
        for block in &nodes.node_blocks {
            match &block.node_tags {
                Some(map) => {
                    let mut inv = vec![0u64; block.nodes.len()];
                    for (&tag, &i) in map {
                        if i < inv.len() {
                            inv[i] = tag;
                        }
                    }
                    for (i, n) in block.nodes.iter().enumerate() {
                        raw.nodes.push((inv[i], [n.x, n.y, n.z]));
                    }
                }
                None => {
                    for n in &block.nodes {
                        raw.nodes.push((next, [n.x, n.y, n.z]));
                        next += 1;
                    }
                }
            }
        }
    }
    if let Some(elements) = &msh.data.elements {
        for block in &elements.element_blocks {
            let ty = block.element_type as i64;
            let etag = block.entity_tag as i64;
            if ty == TET4 && block.entity_dim == 3 {
                let phys = volume_phys.get(&etag).copied().unwrap_or(0);
                for e in &block.elements {
                    if e.nodes.len() == 4 {
                        raw.tets.push((
                            phys,
                            [e.nodes[0], e.nodes[1], e.nodes[2], e.nodes[3]],
                            e.element_tag,
                        ));
                    }
                }
            } else if ty == TRI3 && block.entity_dim == 2 {
                let phys = surface_phys.get(&etag).copied().unwrap_or(0);
                for e in &block.elements {
                    if e.nodes.len() == 3 {
                        raw.tris.push((phys, [e.nodes[0], e.nodes[1], e.nodes[2]]));
                    }
                }
            }
        }
    }
    Ok(raw)
}

/// The body of a legacy 2.2 ASCII file: `$Nodes` (`id x y z`) and `$Elements`
/// (`id type ntags tags… nodes…`, the first tag being the physical group).
fn parse_v22(bytes: &[u8], path: &Path) -> Result<RawMesh, MeshError> {
    let text = String::from_utf8_lossy(bytes);
    let lines: Vec<&str> = text.lines().collect();
    let perr = |i: usize, m: String| MeshError::Parse {
        path: path.to_path_buf(),
        line: i + 1,
        message: m,
    };
    let section = |name: &str| lines.iter().position(|l| l.trim() == name);
    let mut raw = RawMesh {
        nodes: Vec::new(),
        tets: Vec::new(),
        tris: Vec::new(),
    };
    let at = section("$Nodes").ok_or_else(|| perr(lines.len(), "no $Nodes section".into()))?;
    let count_line = lines
        .get(at + 1)
        .ok_or_else(|| perr(at + 1, "truncated after $Nodes".into()))?;
    let n: usize = count_line.trim().parse().map_err(|_| {
        perr(
            at + 1,
            format!("expected the number of nodes, found {count_line:?}"),
        )
    })?;
    let left = lines.len().saturating_sub(at + 2);
    if n > left {
        return Err(perr(
            at + 1,
            format!("$Nodes announces {n} nodes, but the file has only {left} lines after it"),
        ));
    }
    for i in at + 2..at + 2 + n {
        let l = lines
            .get(i)
            .ok_or_else(|| perr(i, format!("truncated $Nodes: expected {n} nodes")))?;
        let v: Vec<&str> = l.split_whitespace().collect();
        let parsed = (v.len() == 4)
            .then(|| {
                Some((
                    v[0].parse::<u64>().ok()?,
                    [v[1].parse().ok()?, v[2].parse().ok()?, v[3].parse().ok()?],
                ))
            })
            .flatten();
        raw.nodes
            .push(parsed.ok_or_else(|| perr(i, format!("expected `id x y z`, found {l:?}")))?);
    }
    if lines.get(at + 2 + n).map(|l| l.trim()) != Some("$EndNodes") {
        return Err(perr(at + 2 + n, "expected $EndNodes".into()));
    }
    let at =
        section("$Elements").ok_or_else(|| perr(lines.len(), "no $Elements section".into()))?;
    let count_line = lines
        .get(at + 1)
        .ok_or_else(|| perr(at + 1, "truncated after $Elements".into()))?;
    let n: usize = count_line.trim().parse().map_err(|_| {
        perr(
            at + 1,
            format!("expected the number of elements, found {count_line:?}"),
        )
    })?;
    let left = lines.len().saturating_sub(at + 2);
    if n > left {
        return Err(perr(
            at + 1,
            format!(
                "$Elements announces {n} elements, but the file has only {left} lines after it"
            ),
        ));
    }
    for i in at + 2..at + 2 + n {
        let l = lines
            .get(i)
            .ok_or_else(|| perr(i, format!("truncated $Elements: expected {n} elements")))?;
        let v: Result<Vec<i64>, _> = l.split_whitespace().map(str::parse::<i64>).collect();
        let v = v.map_err(|_| perr(i, format!("expected integers, found {l:?}")))?;
        if v.len() < 3 || v.len() < 3 + v[2].max(0) as usize {
            return Err(perr(i, format!("element line too short: {l:?}")));
        }
        let (id, ty, ntags) = (v[0], v[1], v[2] as usize);
        let phys = if ntags > 0 { v[3] } else { 0 };
        let nodes = &v[3 + ntags..];
        let want = match ty {
            TET4 => 4,
            TRI3 => 3,
            _ => continue,
        };
        if nodes.len() != want || nodes.iter().any(|&x| x <= 0) {
            return Err(perr(
                i,
                format!("element {id} of type {ty} needs {want} positive node tags: {l:?}"),
            ));
        }
        let t = |k: usize| nodes[k] as u64;
        if ty == TET4 {
            raw.tets.push((phys, [t(0), t(1), t(2), t(3)], id as u64));
        } else {
            raw.tris.push((phys, [t(0), t(1), t(2)]));
        }
    }
    Ok(raw)
}

fn assemble(
    raw: RawMesh,
    names: &HashMap<(i64, i64), String>,
    path: &Path,
) -> Result<TetMesh, MeshError> {
    if raw.tets.is_empty() {
        return Err(MeshError::NoTetrahedra {
            hint: format!(
                " in {}: mesh the volume in 3D (gmsh -3) and, if physical groups are defined, put the volume in one",
                path.display()
            ),
        });
    }
    // a node tag defined twice would leave the mesh to whichever definition came last
    let mut tag_index: HashMap<u64, usize> = HashMap::with_capacity(raw.nodes.len());
    for (i, (t, x)) in raw.nodes.iter().enumerate() {
        if let Some(first) = tag_index.insert(*t, i) {
            return Err(MeshError::InFile {
                path: path.to_path_buf(),
                inner: Box::new(MeshError::DuplicateTag {
                    tag: *t,
                    first: raw.nodes[first].1,
                    second: *x,
                }),
            });
        }
    }
    // Keep only the vertices that tetrahedra use, in order of first use.
    let mut new_index = vec![u32::MAX; raw.nodes.len()];
    let mut vertices = Vec::new();
    let mut tets = Vec::with_capacity(raw.tets.len());
    let mut tet_region = Vec::with_capacity(raw.tets.len());
    let mut regions: Vec<String> = Vec::new();
    let mut region_of: HashMap<i64, u32> = HashMap::new();
    for (phys, nodes, id) in &raw.tets {
        let mut t = [0u32; 4];
        for (k, tag) in nodes.iter().enumerate() {
            let i = *tag_index.get(tag).ok_or_else(|| MeshError::Parse {
                path: path.to_path_buf(),
                line: 0,
                message: format!("tetrahedron {id} refers to node {tag}, which is not in $Nodes"),
            })?;
            if new_index[i] == u32::MAX {
                new_index[i] = vertices.len() as u32;
                vertices.push(raw.nodes[i].1);
            }
            t[k] = new_index[i];
        }
        tets.push(t);
        let r = *region_of.entry(*phys).or_insert_with(|| {
            regions.push(match names.get(&(3, *phys)) {
                Some(n) => n.clone(),
                None if *phys == 0 => "rock".to_string(),
                None => format!("physical_{phys}"),
            });
            (regions.len() - 1) as u32
        });
        tet_region.push(r);
    }
    let mut surfaces: Vec<String> = Vec::new();
    // by name: physical groups that share a name are one surface
    let mut surface_of: HashMap<String, u32> = HashMap::new();
    let mut faces = Vec::new();
    for (phys, nodes) in &raw.tris {
        if *phys == 0 {
            continue;
        }
        let mut f = [0u32; 3];
        let mut ok = true;
        for (k, tag) in nodes.iter().enumerate() {
            match tag_index.get(tag).map(|&i| new_index[i]) {
                Some(v) if v != u32::MAX => f[k] = v,
                _ => ok = false,
            }
        }
        if !ok {
            continue; // a surface triangle not on any tetrahedron (e.g. of another volume)
        }
        let name = names
            .get(&(2, *phys))
            .cloned()
            .unwrap_or_else(|| format!("physical_{phys}"));
        let s = *surface_of.entry(name.clone()).or_insert_with(|| {
            surfaces.push(name);
            (surfaces.len() - 1) as u32
        });
        faces.push(TaggedFace {
            vertices: f,
            surface: s,
        });
    }
    let mut mesh = TetMesh {
        vertices,
        tets,
        tet_region,
        regions,
        faces,
        surfaces,
    };
    mesh.validate(true).map_err(|e| MeshError::InFile {
        path: path.to_path_buf(),
        inner: Box::new(e),
    })?;
    Ok(mesh)
}

/// Path of the fixture directory (for tests of downstream crates).
pub fn fixture_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests")
        .join("fixtures")
}
