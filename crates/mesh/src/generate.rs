//! Built-in mesh generators: boxes of hexahedra split into six tetrahedra each (Kuhn's
//! triangulation, conforming across cells), optionally jittered (unstructured) and graded towards a
//! plane or a disc.
//!
//! Box faces are tagged as the surfaces `xmin`, `xmax`, `ymin`, `ymax`, `zmin`, `zmax`; all
//! tetrahedra are in the region `rock`.

use crate::{MeshError, TaggedFace, TetMesh, Topology};

/// Where a graded box concentrates its cells.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Focus {
    /// The plane `x[axis] = at`: cells shrink towards it along `axis` only.
    Plane { axis: usize, at: f64 },
    /// A disc of `radius` about `center` with normal along `axis`: cells shrink towards its plane
    /// along `axis`, and are uniform inside the disc's extent (and grow outside it) along the other
    /// two axes.
    Disc {
        axis: usize,
        center: [f64; 3],
        radius: f64,
    },
}

/// Grading of a box: cell sizes grow by `ratio` per cell away from the focus.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grading {
    pub focus: Focus,
    /// Growth ratio of neighbouring cells, ≥ 1 (1 means uniform).
    pub ratio: f64,
}

/// A box of `cells[0] × cells[1] × cells[2]` hexahedra between `min` and `max` (m).
#[derive(Clone, Debug, PartialEq)]
pub struct BoxSpec {
    pub min: [f64; 3],
    pub max: [f64; 3],
    pub cells: [usize; 3],
    /// Random displacement of vertices as a fraction of the local cell size, in [0, 0.4].
    /// Vertices on the box faces move only within their face, so the faces stay planar; so do the
    /// vertices on a layer interface.
    pub jitter: f64,
    /// Seed of the jitter (the same seed gives the same mesh on every machine).
    pub seed: u64,
    pub grading: Option<Grading>,
    /// Two regions split by a plane, instead of the single region `rock`.
    pub layer: Option<Layer>,
}

/// Splits a box into two regions at the plane x[axis] = at: tetrahedra whose centroid lies below
/// go to `names[0]`, the others to `names[1]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Layer {
    pub axis: usize,
    pub at: f64,
    pub names: [String; 2],
}

impl Default for BoxSpec {
    fn default() -> Self {
        BoxSpec {
            min: [0.0; 3],
            max: [1.0; 3],
            cells: [4, 4, 4],
            jitter: 0.0,
            seed: 1,
            grading: None,
            layer: None,
        }
    }
}

/// A small deterministic generator (SplitMix64) for jitter.
struct SplitMix(u64);
impl SplitMix {
    fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Node coordinates along one axis: uniform, or graded towards `[f0, f1]` (a point when equal).
fn axis_nodes(lo: f64, hi: f64, n: usize, focus: Option<(f64, f64)>, ratio: f64) -> Vec<f64> {
    let uniform = || {
        (0..=n)
            .map(|i| lo + (hi - lo) * i as f64 / n as f64)
            .collect()
    };
    let Some((f0, f1)) = focus else {
        return uniform();
    };
    if ratio <= 1.0 + 1e-12 || n < 2 {
        return uniform();
    }
    let f0 = f0.clamp(lo, hi);
    let f1 = f1.clamp(f0, hi);
    // Cells of one side of length `len` starting at size h0 and growing by `ratio`.
    let side = |len: f64, h0: f64| -> Vec<f64> {
        let mut sizes = Vec::new();
        let mut sum = 0.0;
        let mut h = h0;
        while sum < len * (1.0 - 1e-9) {
            sizes.push(h);
            sum += h;
            h *= ratio;
        }
        if sizes.len() > 1 && sum - len > 0.5 * sizes[sizes.len() - 1] {
            let last = sizes.pop().unwrap_or(0.0);
            sum -= last;
        }
        let s = if sum > 0.0 { len / sum } else { 1.0 };
        sizes.iter().map(|x| x * s).collect()
    };
    let build = |h0: f64| -> Vec<f64> {
        let mid = if f1 > f0 {
            let m = ((f1 - f0) / h0).round().max(1.0) as usize;
            vec![(f1 - f0) / m as f64; m]
        } else {
            Vec::new()
        };
        let left = side(f0 - lo, h0);
        let right = side(hi - f1, h0);
        let mut x = vec![lo];
        let mut c = lo;
        for h in left.iter().rev().chain(mid.iter()).chain(right.iter()) {
            c += h;
            x.push(c);
        }
        if let Some(last) = x.last_mut() {
            *last = hi;
        }
        x
    };
    // Bisect the finest size so that the count of cells is n.
    let (mut a, mut b) = ((hi - lo) * 1e-6, hi - lo);
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if build(m).len() - 1 > n { a = m } else { b = m }
    }
    let mut x = build(b);
    // The count moves in steps of two when both sides grow alike: split the largest cell, or merge
    // the smallest into a neighbour, until there are exactly n.
    while x.len() - 1 < n {
        let i = (0..x.len() - 1)
            .max_by(|&i, &j| (x[i + 1] - x[i]).total_cmp(&(x[j + 1] - x[j])))
            .unwrap_or(0);
        x.insert(i + 1, 0.5 * (x[i] + x[i + 1]));
    }
    // (more cells than asked only when n is below the focus's own minimum of three; the planes at
    // the focus stay)
    while x.len() - 1 > n {
        let Some(i) = (1..x.len() - 1)
            .filter(|&i| (x[i] - f0).abs().min((x[i] - f1).abs()) > 1e-9 * (hi - lo))
            .min_by(|&i, &j| (x[i + 1] - x[i - 1]).total_cmp(&(x[j + 1] - x[j - 1])))
        else {
            break;
        };
        x.remove(i);
    }
    x
}

/// The spec's sizes and jitter in range.
fn check_spec(spec: &BoxSpec) -> Result<(), MeshError> {
    if spec.cells.contains(&0) {
        return Err(MeshError::Generator(format!(
            "box cells must be at least 1 along each axis, got {:?}",
            spec.cells
        )));
    }
    for k in 0..3 {
        if spec.max[k].partial_cmp(&spec.min[k]) != Some(std::cmp::Ordering::Greater) {
            return Err(MeshError::Generator(format!(
                "box max must exceed min along each axis, got min {:?}, max {:?}",
                spec.min, spec.max
            )));
        }
    }
    if !(0.0..=0.4).contains(&spec.jitter) {
        return Err(MeshError::Generator(format!(
            "box jitter must be within [0, 0.4] of the cell size, got {}",
            spec.jitter
        )));
    }
    Ok(())
}

/// The node planes along each axis, graded towards the spec's focus.
fn graded_axes(spec: &BoxSpec) -> Result<Vec<Vec<f64>>, MeshError> {
    let mut axes: Vec<Vec<f64>> = Vec::with_capacity(3);
    for k in 0..3 {
        let (focus, ratio) = match spec.grading {
            None => (None, 1.0),
            Some(g) => {
                if !(g.ratio >= 1.0 && g.ratio.is_finite()) {
                    return Err(MeshError::Generator(format!(
                        "grading ratio must be ≥ 1, got {}",
                        g.ratio
                    )));
                }
                let f = match g.focus {
                    Focus::Plane { axis, at } => (axis == k).then_some((at, at)),
                    Focus::Disc {
                        axis,
                        center,
                        radius,
                    } => Some(if axis == k {
                        (center[k], center[k])
                    } else {
                        (center[k] - radius, center[k] + radius)
                    }),
                };
                (f, g.ratio)
            }
        };
        axes.push(axis_nodes(
            spec.min[k],
            spec.max[k],
            spec.cells[k],
            focus,
            ratio,
        ));
    }
    for (k, a) in axes.iter().enumerate() {
        if a.len() != spec.cells[k] + 1 {
            return Err(MeshError::Generator(format!(
                "grading towards a disc needs at least 3 cells along {} (one inside, one each side), got {}",
                ["x", "y", "z"][k],
                spec.cells[k]
            )));
        }
    }
    Ok(axes)
}

/// The grid's vertices, x fastest, each interior one moved by up to `jitter` of its smaller
/// neighbouring cell (a node plane on the layer interface stays planar: its joints lie on it).
fn grid_vertices(spec: &BoxSpec, axes: &[Vec<f64>]) -> Vec<[f64; 3]> {
    let [nx, ny, nz] = spec.cells;
    let (ax, ay, az) = (&axes[0], &axes[1], &axes[2]);
    let mut rng = SplitMix(spec.seed);
    let mut vertices = Vec::with_capacity((nx + 1) * (ny + 1) * (nz + 1));
    let local = |a: &Vec<f64>, i: usize| {
        let l = if i > 0 {
            a[i] - a[i - 1]
        } else {
            f64::INFINITY
        };
        let r = if i + 1 < a.len() {
            a[i + 1] - a[i]
        } else {
            f64::INFINITY
        };
        l.min(r)
    };
    for k in 0..=nz {
        for j in 0..=ny {
            for i in 0..=nx {
                let mut p = [ax[i], ay[j], az[k]];
                if spec.jitter > 0.0 {
                    let idx = [(i, nx, ax), (j, ny, ay), (k, nz, az)];
                    for (c, &(ii, n, a)) in idx.iter().enumerate() {
                        let r = rng.next_f64() - 0.5;
                        let on_layer = spec.layer.as_ref().is_some_and(|l| {
                            l.axis == c && (a[ii] - l.at).abs() <= 1e-12 * (a[n] - a[0]).abs()
                        });
                        if ii > 0 && ii < n && !on_layer {
                            p[c] += spec.jitter * r * local(a, ii);
                        }
                    }
                }
                vertices.push(p);
            }
        }
    }
    vertices
}

/// Kuhn triangulation of the grid: in each cell, the six paths from corner (0,0,0) to (1,1,1)
/// along the axes.
fn kuhn_tets(cells: [usize; 3]) -> Vec<[u32; 4]> {
    const PERMS: [[usize; 3]; 6] = [
        [0, 1, 2],
        [0, 2, 1],
        [1, 0, 2],
        [1, 2, 0],
        [2, 0, 1],
        [2, 1, 0],
    ];
    let [nx, ny, nz] = cells;
    let id = |i: usize, j: usize, k: usize| (i + (nx + 1) * (j + (ny + 1) * k)) as u32;
    let mut tets = Vec::with_capacity(6 * nx * ny * nz);
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                for p in PERMS {
                    let mut c = [i, j, k];
                    let mut t = [id(c[0], c[1], c[2]), 0, 0, 0];
                    for (s, &axis) in p.iter().enumerate() {
                        c[axis] += 1;
                        t[s + 1] = id(c[0], c[1], c[2]);
                    }
                    tets.push(t);
                }
            }
        }
    }
    tets
}

/// Two regions either side of the layer's plane, by the tetrahedra's centroids.
fn assign_layer(mesh: &mut TetMesh, layer: &Layer) -> Result<(), MeshError> {
    if layer.axis > 2 || layer.names[0] == layer.names[1] {
        return Err(MeshError::Generator(
            "a layer needs an axis 0..2 and two different region names".into(),
        ));
    }
    mesh.regions = layer.names.to_vec();
    for t in 0..mesh.tets.len() {
        let c: f64 = mesh
            .tet_vertices(t)
            .iter()
            .map(|v| v[layer.axis])
            .sum::<f64>()
            / 4.0;
        mesh.tet_region[t] = u32::from(c >= layer.at);
    }
    Ok(())
}

/// Tags the boundary triangles by the box face their three vertices lie on (grid indices,
/// exact).
fn tag_box_faces(mesh: &mut TetMesh, cells: [usize; 3]) {
    let [nx, ny, _] = cells;
    let ijk = |v: u32| {
        let v = v as usize;
        [
            v % (nx + 1),
            (v / (nx + 1)) % (ny + 1),
            v / ((nx + 1) * (ny + 1)),
        ]
    };
    let topo = Topology::build(mesh);
    for f in topo.boundary_faces() {
        let g = f.vertices.map(ijk);
        for axis in 0..3 {
            for (side, at) in [(0usize, 0usize), (1, cells[axis])] {
                if g.iter().all(|c| c[axis] == at) {
                    let oriented = Topology::oriented_face(mesh, f.tet.0, f.tet.1);
                    mesh.faces.push(TaggedFace {
                        vertices: oriented,
                        surface: (2 * axis + side) as u32,
                    });
                }
            }
        }
    }
}

/// Builds the box mesh of `spec`.
pub fn box_mesh(spec: &BoxSpec) -> Result<TetMesh, MeshError> {
    check_spec(spec)?;
    let axes = graded_axes(spec)?;
    let vertices = grid_vertices(spec, &axes);
    let tets = kuhn_tets(spec.cells);
    let ntets = tets.len();
    let mut mesh = TetMesh {
        vertices,
        tets,
        tet_region: vec![0; ntets],
        regions: vec!["rock".into()],
        faces: Vec::new(),
        surfaces: ["xmin", "xmax", "ymin", "ymax", "zmin", "zmax"]
            .iter()
            .map(|s| s.to_string())
            .collect(),
    };
    mesh.validate(true)?;
    if let Some(layer) = &spec.layer {
        assign_layer(&mut mesh, layer)?;
    }
    tag_box_faces(&mut mesh, spec.cells);
    Ok(mesh)
}

/// Several meshes as one, their vertices kept apart (separate bodies that meet only by contact).
/// Each part is `(name, mesh)`: a part with one region gives the region `name`, one with several
/// gives `name_region`; its surfaces become `name_surface` (so `xmin` … `zmax` still name the
/// faces of the whole bounding box).
pub fn merge(parts: Vec<(String, TetMesh)>) -> TetMesh {
    let mut out = TetMesh::default();
    for (name, m) in parts {
        let v0 = out.vertices.len() as u32;
        let r0 = out.regions.len() as u32;
        let s0 = out.surfaces.len() as u32;
        if m.regions.len() <= 1 {
            out.regions.push(name.clone());
        } else {
            out.regions
                .extend(m.regions.iter().map(|r| format!("{name}_{r}")));
        }
        out.surfaces
            .extend(m.surfaces.iter().map(|s| format!("{name}_{s}")));
        out.vertices.extend_from_slice(&m.vertices);
        out.tets.extend(m.tets.iter().map(|t| t.map(|v| v + v0)));
        out.tet_region.extend(
            m.tet_region
                .iter()
                .map(|&r| if m.regions.len() <= 1 { r0 } else { r0 + r }),
        );
        out.faces.extend(m.faces.iter().map(|f| crate::TaggedFace {
            vertices: f.vertices.map(|v| v + v0),
            surface: f.surface + s0,
        }));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_graded_axis_has_the_cells_asked_for_even_or_odd() {
        // found by the scene fuzzer: 11 cells graded towards the middle came out as 10
        for n in 2..40 {
            for focus in [(0.0, 0.0), (-0.1, 0.2), (0.5, 0.5), (-0.5, -0.5)] {
                let x = axis_nodes(-0.5, 0.5, n, Some(focus), 1.1);
                // a disc's interval needs a node at both ends: at least three cells
                let want = if focus.0 < focus.1 && n < 3 { 3 } else { n };
                assert_eq!(x.len(), want + 1, "{n} cells, focus {focus:?}");
                let near = |f: f64| x.iter().any(|&v| (v - f).abs() < 1e-9);
                assert!(
                    near(focus.0) && near(focus.1),
                    "{n} cells, focus {focus:?}: {x:?}"
                );
                assert!(x.windows(2).all(|w| w[1] > w[0]), "{x:?}");
                assert_eq!((x[0], x[want]), (-0.5, 0.5));
            }
        }
    }

    #[test]
    fn box_volume_and_face_areas_are_exact() {
        let spec = BoxSpec {
            min: [0.0, -1.0, 2.0],
            max: [2.0, 1.0, 5.0],
            cells: [3, 4, 5],
            jitter: 0.3,
            seed: 7,
            grading: None,
            layer: None,
        };
        let m = box_mesh(&spec).unwrap();
        assert!((m.total_volume() - 12.0).abs() < 1e-12);
        let mut area = [0.0; 6];
        for f in &m.faces {
            let [a, b, c] = f.vertices.map(|v| m.vertices[v as usize]);
            let n = crate::tetmesh::cross(crate::tetmesh::sub(b, a), crate::tetmesh::sub(c, a));
            area[f.surface as usize] += 0.5 * crate::tetmesh::norm(n);
        }
        let expect = [6.0, 6.0, 6.0, 6.0, 4.0, 4.0];
        for k in 0..6 {
            assert!((area[k] - expect[k]).abs() < 1e-12, "{k}: {area:?}");
        }
    }

    #[test]
    fn jitter_is_deterministic_and_seed_dependent() {
        let s = BoxSpec {
            jitter: 0.3,
            ..BoxSpec::default()
        };
        let a = box_mesh(&s).unwrap();
        let b = box_mesh(&s).unwrap();
        let c = box_mesh(&BoxSpec { seed: 2, ..s }).unwrap();
        assert_eq!(a.vertices, b.vertices);
        assert_ne!(a.vertices, c.vertices);
    }

    #[test]
    fn graded_box_is_finest_at_the_plane() {
        let s = BoxSpec {
            cells: [2, 2, 20],
            grading: Some(Grading {
                focus: Focus::Plane { axis: 2, at: 0.5 },
                ratio: 1.2,
            }),
            ..BoxSpec::default()
        };
        let m = box_mesh(&s).unwrap();
        let mut z: Vec<f64> = m.vertices.iter().map(|v| v[2]).collect();
        z.sort_by(f64::total_cmp);
        z.dedup();
        assert_eq!(z.len(), 21);
        let h: Vec<f64> = z.windows(2).map(|w| w[1] - w[0]).collect();
        let hmin = h.iter().cloned().fold(f64::INFINITY, f64::min);
        let hmax = h.iter().cloned().fold(0.0, f64::max);
        assert!(hmax / hmin > 3.0, "{h:?}");
        // the finest cells touch z = 0.5
        let near = h
            .iter()
            .zip(z.iter())
            .find(|(_, zz)| (**zz - 0.5).abs() < 1e-9)
            .unwrap();
        assert!((near.0 - hmin).abs() < 1e-9 * hmax + 1e-12 || (near.0 / hmin) < 1.01);
        assert!((m.total_volume() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn bad_generator_input_is_refused() {
        let e = box_mesh(&BoxSpec {
            cells: [0, 1, 1],
            ..BoxSpec::default()
        })
        .unwrap_err();
        assert!(e.to_string().contains("at least 1"));
        let e = box_mesh(&BoxSpec {
            cells: [2, 4, 4],
            grading: Some(Grading {
                focus: Focus::Disc {
                    axis: 2,
                    center: [0.5, 0.5, 0.5],
                    radius: 0.2,
                },
                ratio: 1.2,
            }),
            ..BoxSpec::default()
        })
        .unwrap_err();
        assert!(e.to_string().contains("at least 3 cells along x"), "{e}");
        let e = box_mesh(&BoxSpec {
            jitter: 0.9,
            ..BoxSpec::default()
        })
        .unwrap_err();
        assert!(e.to_string().contains("jitter"));
    }
}
