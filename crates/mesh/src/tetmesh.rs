//! The mesh container and its validation.

use std::path::PathBuf;

/// Errors raised while building, reading or checking a mesh. Each names what is wrong and where.
#[derive(Debug, thiserror::Error)]
pub enum MeshError {
    #[error("cannot read mesh file {path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}:{line}: {message}")]
    Parse {
        path: PathBuf,
        line: usize,
        message: String,
    },
    #[error(
        "{path}: unsupported Gmsh format version {version} (supported: 4.1 ASCII and binary, 2.2 ASCII)"
    )]
    UnsupportedVersion { path: PathBuf, version: String },
    #[error("the mesh has no tetrahedra (Gmsh element type 4){hint}")]
    NoTetrahedra { hint: String },
    #[error("tetrahedron {element} refers to vertex {vertex}, but the mesh has {count} vertices")]
    VertexOutOfRange {
        element: usize,
        vertex: usize,
        count: usize,
    },
    #[error(
        "tetrahedron {element} is degenerate: volume {volume:.3e} m³ (mean {mean:.3e} m³); vertices {vertices:?}"
    )]
    Degenerate {
        element: usize,
        volume: f64,
        mean: f64,
        vertices: [u32; 4],
    },
    #[error(
        "tetrahedron {element} is inverted (volume {volume:.3e} m³) and orientation fixing was not allowed"
    )]
    Inverted { element: usize, volume: f64 },
    #[error(
        "vertices {first} and {second} coincide at {coords:?} m within one body: duplicated nodes cut the mesh there; merge them (Gmsh: Coherence Mesh), or declare a crack as a pre-existing fracture surface"
    )]
    Duplicated {
        first: usize,
        second: usize,
        coords: [f64; 3],
    },
    #[error(
        "node tag {tag} is defined twice, at {first:?} and at {second:?} m: each node needs its own tag"
    )]
    DuplicateTag {
        tag: u64,
        first: [f64; 3],
        second: [f64; 3],
    },
    #[error("vertex {vertex} has a non-finite coordinate {coords:?}")]
    NonFinite { vertex: usize, coords: [f64; 3] },
    /// A fault of the mesh read from a file, with the file.
    #[error("{path}: {inner}")]
    InFile {
        path: PathBuf,
        inner: Box<MeshError>,
    },
    #[error("invalid mesh generator input: {0}")]
    Generator(String),
}

/// Vertices of one body closer than this times the mesh size are duplicated nodes.
pub const DUPLICATE_RELATIVE_DISTANCE: f64 = 1e-9;

/// A boundary (or internal) triangle tagged with a named surface.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct TaggedFace {
    /// The three vertices of the triangle.
    pub vertices: [u32; 3],
    /// Index into [`TetMesh::surfaces`].
    pub surface: u32,
}

/// A tetrahedral mesh: vertices, positively oriented tetrahedra, region tags, named surfaces.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct TetMesh {
    /// Vertex coordinates (m).
    pub vertices: Vec<[f64; 3]>,
    /// Four vertex indices per tetrahedron, ordered so that the signed volume is positive.
    pub tets: Vec<[u32; 4]>,
    /// Region index of each tetrahedron, into [`TetMesh::regions`].
    pub tet_region: Vec<u32>,
    /// Region names (Gmsh physical volumes, or generator names).
    pub regions: Vec<String>,
    /// Triangles tagged with a named surface (Gmsh physical surfaces, or box faces).
    pub faces: Vec<TaggedFace>,
    /// Surface names, indexed by [`TaggedFace::surface`].
    pub surfaces: Vec<String>,
}

/// Signed volume of the tetrahedron (a, b, c, d): positive when (b−a, c−a, d−a) is right-handed.
#[inline]
pub fn tet_volume(a: [f64; 3], b: [f64; 3], c: [f64; 3], d: [f64; 3]) -> f64 {
    let u = sub(b, a);
    let v = sub(c, a);
    let w = sub(d, a);
    dot(u, cross(v, w)) / 6.0
}

pub(crate) use hfdem_geom::{cross, dot, norm, sub};

/// Relative volume below which a tetrahedron counts as degenerate (zero volume), relative to the
/// mean element volume.
pub const DEGENERATE_RELATIVE_VOLUME: f64 = 1e-12;

impl TetMesh {
    /// Vertices of tetrahedron `t`.
    #[inline]
    pub fn tet_vertices(&self, t: usize) -> [[f64; 3]; 4] {
        let n = self.tets[t];
        [
            self.vertices[n[0] as usize],
            self.vertices[n[1] as usize],
            self.vertices[n[2] as usize],
            self.vertices[n[3] as usize],
        ]
    }

    /// Signed volume of tetrahedron `t` (m³).
    pub fn volume(&self, t: usize) -> f64 {
        let [a, b, c, d] = self.tet_vertices(t);
        tet_volume(a, b, c, d)
    }

    /// Sum of the element volumes (m³).
    pub fn total_volume(&self) -> f64 {
        (0..self.tets.len()).map(|t| self.volume(t)).sum()
    }

    /// Axis-aligned bounding box of the vertices, `(min, max)`.
    pub fn bounding_box(&self) -> ([f64; 3], [f64; 3]) {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for v in &self.vertices {
            for k in 0..3 {
                lo[k] = lo[k].min(v[k]);
                hi[k] = hi[k].max(v[k]);
            }
        }
        (lo, hi)
    }

    /// Index of the region called `name`.
    pub fn region_index(&self, name: &str) -> Option<u32> {
        self.regions
            .iter()
            .position(|r| r == name)
            .map(|i| i as u32)
    }

    /// Index of the surface called `name`.
    pub fn surface_index(&self, name: &str) -> Option<u32> {
        self.surfaces
            .iter()
            .position(|r| r == name)
            .map(|i| i as u32)
    }

    /// Sorted, de-duplicated vertices of the triangles tagged with surface `surface`.
    pub fn surface_vertices(&self, surface: u32) -> Vec<u32> {
        let mut v: Vec<u32> = self
            .faces
            .iter()
            .filter(|f| f.surface == surface)
            .flat_map(|f| f.vertices)
            .collect();
        v.sort_unstable();
        v.dedup();
        v
    }

    /// Two vertices of one body (one connected set of tetrahedra) closer than
    /// [`DUPLICATE_RELATIVE_DISTANCE`] times the size of the mesh, if any: duplicated nodes. Bodies
    /// that only touch (parts of [`crate::generate::merge`]) keep their coincident vertices.
    pub fn duplicated_vertices(&self) -> Option<(usize, usize)> {
        let n = self.vertices.len();
        // connected bodies by union–find over the tetrahedra
        let mut parent: Vec<u32> = (0..n as u32).collect();
        fn root(p: &mut [u32], mut i: u32) -> u32 {
            while p[i as usize] != i {
                p[i as usize] = p[p[i as usize] as usize];
                i = p[i as usize];
            }
            i
        }
        let mut used = vec![false; n];
        for t in &self.tets {
            for &v in t {
                used[v as usize] = true;
            }
            let r0 = root(&mut parent, t[0]);
            for &v in &t[1..] {
                let r = root(&mut parent, v);
                if r != r0 {
                    parent[r as usize] = r0;
                }
            }
        }
        let (lo, hi) = self.bounding_box();
        let size = (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max);
        let tol = DUPLICATE_RELATIVE_DISTANCE * size;
        if tol <= 0.0 {
            return None;
        }
        let cell = |x: [f64; 3]| -> [i64; 3] {
            std::array::from_fn(|k| ((x[k] - lo[k]) / tol).floor() as i64)
        };
        let mut grid: std::collections::HashMap<[i64; 3], Vec<u32>> =
            std::collections::HashMap::with_capacity(n);
        for (i, &x) in self.vertices.iter().enumerate() {
            if used[i] {
                grid.entry(cell(x)).or_default().push(i as u32);
            }
        }
        let mut found: Option<(usize, usize)> = None;
        for (i, &x) in self.vertices.iter().enumerate() {
            if !used[i] {
                continue;
            }
            let c = cell(x);
            for d in 0..27 {
                let key = [c[0] + d % 3 - 1, c[1] + (d / 3) % 3 - 1, c[2] + d / 9 - 1];
                for &j in grid.get(&key).map_or(&[][..], |v| &v[..]) {
                    let j = j as usize;
                    if j <= i {
                        continue;
                    }
                    let y = self.vertices[j];
                    let d2: f64 = (0..3).map(|k| (x[k] - y[k]).powi(2)).sum();
                    if d2 <= tol * tol
                        && root(&mut parent, i as u32) == root(&mut parent, j as u32)
                        && found.is_none_or(|f| (i, j) < f)
                    {
                        found = Some((i, j));
                    }
                }
            }
        }
        found
    }

    /// Checks indices and coordinates, and orients every tetrahedron positively.
    ///
    /// With `fix_orientation` an inverted tetrahedron (negative volume) is repaired by swapping its
    /// last two vertices; without it, it is refused. A tetrahedron whose volume is below
    /// [`DEGENERATE_RELATIVE_VOLUME`] times the mean is refused either way, with its number.
    /// Returns the number of tetrahedra that were reordered.
    pub fn validate(&mut self, fix_orientation: bool) -> Result<usize, MeshError> {
        if self.tets.is_empty() {
            return Err(MeshError::NoTetrahedra {
                hint: String::new(),
            });
        }
        for (i, v) in self.vertices.iter().enumerate() {
            if !v.iter().all(|c| c.is_finite()) {
                return Err(MeshError::NonFinite {
                    vertex: i,
                    coords: *v,
                });
            }
        }
        let nv = self.vertices.len();
        for (e, t) in self.tets.iter().enumerate() {
            for &n in t {
                if n as usize >= nv {
                    return Err(MeshError::VertexOutOfRange {
                        element: e,
                        vertex: n as usize,
                        count: nv,
                    });
                }
            }
        }
        let vols: Vec<f64> = (0..self.tets.len()).map(|t| self.volume(t)).collect();
        let mean = vols.iter().map(|v| v.abs()).sum::<f64>() / vols.len() as f64;
        let mut fixed = 0;
        for (e, &vol) in vols.iter().enumerate() {
            if vol.abs().partial_cmp(&(DEGENERATE_RELATIVE_VOLUME * mean))
                != Some(std::cmp::Ordering::Greater)
            {
                return Err(MeshError::Degenerate {
                    element: e,
                    volume: vol,
                    mean,
                    vertices: self.tets[e],
                });
            }
            if vol < 0.0 {
                if !fix_orientation {
                    return Err(MeshError::Inverted {
                        element: e,
                        volume: vol,
                    });
                }
                self.tets[e].swap(2, 3);
                fixed += 1;
            }
        }
        if let Some((first, second)) = self.duplicated_vertices() {
            return Err(MeshError::Duplicated {
                first,
                second,
                coords: self.vertices[first],
            });
        }
        if self.tet_region.len() != self.tets.len() {
            self.tet_region.resize(self.tets.len(), 0);
        }
        if self.regions.is_empty() {
            self.regions.push("rock".to_string());
        }
        Ok(fixed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_tet() -> TetMesh {
        TetMesh {
            vertices: vec![[0., 0., 0.], [1., 0., 0.], [0., 1., 0.], [0., 0., 1.]],
            tets: vec![[0, 1, 2, 3]],
            ..Default::default()
        }
    }

    #[test]
    fn duplicated_nodes_within_a_body_are_refused_and_touching_bodies_are_not() {
        // two tetrahedra sharing a face, the shared vertex 1 duplicated as vertex 4 in the second
        let mut m = TetMesh {
            vertices: vec![
                [0., 0., 0.],
                [1., 0., 0.],
                [0., 1., 0.],
                [0., 0., 1.],
                [1., 0., 0.],
                [1., 1., 1.],
            ],
            tets: vec![[0, 1, 2, 3], [4, 2, 3, 5]],
            ..Default::default()
        };
        // 2 and 3 are shared, so both tetrahedra are one body
        let e = m.validate(true).unwrap_err().to_string();
        assert!(
            e.contains("vertices 1 and 4 coincide at [1.0, 0.0, 0.0]"),
            "{e}"
        );
        // a second body that only touches the first at a vertex keeps its own copy
        let mut m = TetMesh {
            vertices: vec![
                [0., 0., 0.],
                [1., 0., 0.],
                [0., 1., 0.],
                [0., 0., 1.],
                [1., 0., 0.],
                [2., 0., 0.],
                [1., 1., 0.],
                [1., 0., 1.],
            ],
            tets: vec![[0, 1, 2, 3], [4, 5, 6, 7]],
            ..Default::default()
        };
        m.validate(true).unwrap();
    }

    #[test]
    fn volume_of_unit_tet_is_one_sixth() {
        let m = unit_tet();
        assert!((m.volume(0) - 1.0 / 6.0).abs() < 1e-15);
    }

    #[test]
    fn inverted_tet_is_fixed_or_refused() {
        let mut m = unit_tet();
        m.tets[0] = [0, 2, 1, 3];
        let err = m.clone().validate(false).unwrap_err();
        assert!(
            err.to_string().contains("tetrahedron 0 is inverted"),
            "{err}"
        );
        assert_eq!(m.validate(true).unwrap(), 1);
        assert!(m.volume(0) > 0.0);
    }

    #[test]
    fn zero_volume_tet_is_refused_with_its_number() {
        let mut m = unit_tet();
        m.vertices.push([0.5, 0.5, 0.0]);
        m.tets.push([0, 1, 2, 4]); // flat: all four in z = 0
        let err = m.validate(true).unwrap_err();
        assert!(
            err.to_string().contains("tetrahedron 1 is degenerate"),
            "{err}"
        );
    }

    #[test]
    fn out_of_range_vertex_is_refused() {
        let mut m = unit_tet();
        m.tets[0][3] = 9;
        let err = m.validate(true).unwrap_err();
        assert!(err.to_string().contains("vertex 9"), "{err}");
    }
}
