//! # hfdem-contact — broad- and narrow-phase contact between fragments
//!
//! This crate owns general contact (DESIGN §3.3): fragments that separate and meet faces they were
//! never joined to. Broad phase: a parry3d BVH (`partitioning::Bvh`) over the bounding boxes of the
//! candidate tetrahedra (those with a face on the free surface or on a broken joint, not intact
//! interiors), each inflated by a buffer; a Verlet list of (surface node, tetrahedron) pairs is
//! taken from it and kept until some node has moved half the buffer since (then the candidates,
//! the tree and the list are rebuilt). Narrow phase: a surface node found inside a nearby
//! tetrahedron of another body is pushed to the closest point of the nearest surface triangle of
//! those tetrahedra by F = ½ k_n A_n d (k_n the normal stiffness per unit area, Pa/m; A_n the
//! node's share of the surface; d the distance to that point; the half because both surfaces'
//! nodes are tested, two passes, so that face-to-face contact has the stiffness k_n). The closest
//! point on a polyhedral surface moves continuously, so F is the gradient of the potential
//! ¼ k_n A_n d² and elastic impacts conserve energy up to the time step; the reaction goes to the
//! triangle's nodes with the weights of the closest point, so momentum is conserved exactly.
//! Coulomb friction: a tangential penalty spring of the same stiffness on the relative tangential
//! displacement, capped at μ F_n, its force kept per node in contact (slip history).
//!
//! Why a node-to-surface penalty rather than Munjiza's potential overlap integral: the force
//! depends continuously on the overlap, derives from a potential, needs no polygon clipping, and
//! the depth is exactly what the penalty estimate F/(k_n A) of the verification predicts. (A
//! first version pushed nodes out through the nearest face of the containing tetrahedron: that
//! face changes discontinuously from one tetrahedron to the next and the impact test gained up to
//! 230 % energy; the inside test also takes a round-off tolerance, since a node on an edge of the
//! other mesh — matching meshes — would otherwise enter unopposed.)
//!
//! It does not own the small-sliding contact of broken joints (`hfdem-joint` keeps the two faces
//! of a broken joint paired) nor decide which faces are candidates: the caller
//! (`hfdem-coupling`) passes the surface triangles. Pairs whose node sits at a vertex of the
//! tetrahedron (its own tetrahedron and the neighbours that share that vertex) are excluded: the
//! joint or the continuum holds them.
//!
//! Main types: [`ContactSet`], [`ContactParams`], [`ContactStats`].

use std::collections::HashMap;

use parry3d_f64::bounding_volume::Aabb;
use parry3d_f64::math::Vector;
use parry3d_f64::partitioning::{Bvh, BvhBuildStrategy};

/// Errors of the contact module.
#[derive(Debug, thiserror::Error)]
pub enum ContactError {
    #[error("invalid contact parameter: {0}")]
    Params(String),
}

/// Contact law and search parameters.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ContactParams {
    /// Normal stiffness per unit area k_n (Pa/m): F = k_n A d.
    pub penalty: f64,
    /// Coulomb friction coefficient μ = tan φ.
    pub friction: f64,
    /// Verlet buffer (m): the search is redone when a node has moved this far since the last.
    pub buffer: f64,
}

impl ContactParams {
    fn validate(&self) -> Result<(), ContactError> {
        if !(self.penalty > 0.0 && self.penalty.is_finite()) {
            return Err(ContactError::Params(format!(
                "penalty {} Pa/m must be > 0",
                self.penalty
            )));
        }
        if !(self.friction >= 0.0 && self.friction.is_finite()) {
            return Err(ContactError::Params(format!(
                "friction coefficient {} must be ≥ 0",
                self.friction
            )));
        }
        if !(self.buffer > 0.0 && self.buffer.is_finite()) {
            return Err(ContactError::Params(format!(
                "buffer {} m must be > 0",
                self.buffer
            )));
        }
        Ok(())
    }
}

/// What the search did (cumulative) and what it found (last step).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ContactStats {
    /// Rebuilds of the candidate set, the tree and the pair list.
    pub rebuilds: u64,
    /// Candidate (node, tetrahedron) pairs in the Verlet list.
    pub pairs: usize,
    /// Pairs in contact in the last step.
    pub active: usize,
    /// Candidate tetrahedra and surface nodes at the last rebuild.
    pub tets: usize,
    pub nodes: usize,
    /// Deepest penetration in the last step (m), the penetration volume Σ A_n d (m³) and the
    /// surface in contact Σ A_n (m²): their ratio is the mean depth.
    pub max_depth: f64,
    pub overlap_volume: f64,
    pub active_area: f64,
}

/// The contact module: candidates, search state, friction history.
#[derive(Debug, serde::Serialize, serde::Deserialize)]
pub struct ContactSet {
    pub params: ContactParams,
    /// Node indices of every tetrahedron, and the geometric vertex of every node.
    tets: Vec<[u32; 4]>,
    node_vertex: Vec<u32>,
    /// Candidate tetrahedra and surface nodes (with their share of the surface, m²).
    cand_tets: Vec<u32>,
    /// Per tetrahedron: which of its local faces (opposite vertex i) lie on the contact surface.
    surface_face: Vec<[bool; 4]>,
    cand_nodes: Vec<u32>,
    node_area: Vec<f64>,
    /// Verlet list: (index into cand_nodes, tetrahedron).
    pairs: Vec<(u32, u32)>,
    /// Positions of the candidate nodes and of all nodes at the last rebuild.
    at_rebuild: Vec<[f64; 3]>,
    /// Tangential force of each node in contact ((node, 0) → N).
    history: HashMap<(u32, u32), [f64; 3]>,
    pub stats: ContactStats,
    /// The nodes in contact in the last pass (a buffer kept between steps).
    seen: Vec<(u32, u32)>,
}

type V3 = [f64; 3];

/// The nearest surface triangle of a node: distance, closest point, tetrahedron, the triangle's
/// local vertices and the point's weights on them.
type Nearest = (f64, V3, u32, [usize; 3], [f64; 3]);

fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Barycentric coordinates of `p` in the tetrahedron `x` (none for a degenerate one).
fn barycentric(x: [V3; 4], p: V3) -> Option<[f64; 4]> {
    let (a, b, c) = (sub(x[1], x[0]), sub(x[2], x[0]), sub(x[3], x[0]));
    let det = dot(a, cross(b, c));
    if det.abs() <= f64::MIN_POSITIVE {
        return None;
    }
    // the rows of the inverse edge matrix are ∇λ_1..3
    let r = sub(p, x[0]);
    let l1 = dot(cross(b, c), r) / det;
    let l2 = dot(cross(c, a), r) / det;
    let l3 = dot(cross(a, b), r) / det;
    Some([1.0 - l1 - l2 - l3, l1, l2, l3])
}

/// The point of triangle `t` closest to `p` and its barycentric weights (Ericson, Real-Time
/// Collision Detection, §5.1.5).
fn closest_on_triangle(p: V3, t: [V3; 3]) -> (V3, [f64; 3]) {
    let (a, b, c) = (t[0], t[1], t[2]);
    let ab = sub(b, a);
    let ac = sub(c, a);
    let ap = sub(p, a);
    let d1 = dot(ab, ap);
    let d2 = dot(ac, ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return (a, [1.0, 0.0, 0.0]);
    }
    let bp = sub(p, b);
    let d3 = dot(ab, bp);
    let d4 = dot(ac, bp);
    if d3 >= 0.0 && d4 <= d3 {
        return (b, [0.0, 1.0, 0.0]);
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return (std::array::from_fn(|k| a[k] + v * ab[k]), [1.0 - v, v, 0.0]);
    }
    let cp = sub(p, c);
    let d5 = dot(ab, cp);
    let d6 = dot(ac, cp);
    if d6 >= 0.0 && d5 <= d6 {
        return (c, [0.0, 0.0, 1.0]);
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return (std::array::from_fn(|k| a[k] + w * ac[k]), [1.0 - w, 0.0, w]);
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        let bc = sub(c, b);
        return (std::array::from_fn(|k| b[k] + w * bc[k]), [0.0, 1.0 - w, w]);
    }
    let denom = 1.0 / (va + vb + vc);
    let v = vb * denom;
    let w = vc * denom;
    (
        std::array::from_fn(|k| a[k] + ab[k] * v + ac[k] * w),
        [1.0 - v - w, v, w],
    )
}

impl ContactSet {
    /// A contact module over the tetrahedra `tets` (node indices) whose nodes belong to the
    /// geometric vertices `node_vertex`.
    pub fn new(
        params: ContactParams,
        tets: Vec<[u32; 4]>,
        node_vertex: Vec<u32>,
    ) -> Result<ContactSet, ContactError> {
        params.validate()?;
        Ok(ContactSet {
            params,
            tets,
            node_vertex,
            cand_tets: Vec::new(),
            surface_face: Vec::new(),
            cand_nodes: Vec::new(),
            node_area: Vec::new(),
            pairs: Vec::new(),
            at_rebuild: Vec::new(),
            history: HashMap::new(),
            stats: ContactStats::default(),
            seen: Vec::new(),
        })
    }

    /// Rebuilds the candidates from the surface triangles `surface` (node indices, each with the
    /// tetrahedron it belongs to), the tree and the Verlet list, at positions `x`.
    pub fn rebuild(&mut self, x: &[V3], surface: &[([u32; 3], u32)]) {
        let n_nodes = x.len();
        let mut area = vec![0.0; n_nodes];
        let mut tet_flag = vec![false; self.tets.len()];
        self.surface_face = vec![[false; 4]; self.tets.len()];
        for (f, t) in surface {
            // the local face of `t` opposite the vertex not in `f`
            let q = self.tets[*t as usize];
            if let Some(i) = (0..4).find(|&i| !f.contains(&q[i])) {
                self.surface_face[*t as usize][i] = true;
            }
            let p = f.map(|i| x[i as usize]);
            let c = cross(sub(p[1], p[0]), sub(p[2], p[0]));
            let a = 0.5 * dot(c, c).sqrt();
            for &i in f {
                area[i as usize] += a / 3.0;
            }
            tet_flag[*t as usize] = true;
        }
        self.cand_nodes = (0..n_nodes as u32)
            .filter(|&i| area[i as usize] > 0.0)
            .collect();
        self.node_area = self.cand_nodes.iter().map(|&i| area[i as usize]).collect();
        self.cand_tets = (0..self.tets.len() as u32)
            .filter(|&t| tet_flag[t as usize])
            .collect();
        let b = self.params.buffer;
        let boxes: Vec<(usize, Aabb)> = self
            .cand_tets
            .iter()
            .enumerate()
            .map(|(k, &t)| {
                let p = self.tets[t as usize].map(|i| x[i as usize]);
                let mut lo = p[0];
                let mut hi = p[0];
                for q in &p[1..] {
                    for c in 0..3 {
                        lo[c] = lo[c].min(q[c]);
                        hi[c] = hi[c].max(q[c]);
                    }
                }
                (
                    k,
                    Aabb::new(
                        Vector::new(lo[0] - b, lo[1] - b, lo[2] - b),
                        Vector::new(hi[0] + b, hi[1] + b, hi[2] + b),
                    ),
                )
            })
            .collect();
        let bvh = Bvh::from_iter(BvhBuildStrategy::Binned, boxes);
        self.pairs.clear();
        for (k, &n) in self.cand_nodes.iter().enumerate() {
            let p = x[n as usize];
            // a node within the buffer of a tetrahedron's box (both may move by up to a buffer)
            let q = Aabb::new(
                Vector::new(p[0] - b, p[1] - b, p[2] - b),
                Vector::new(p[0] + b, p[1] + b, p[2] + b),
            );
            let v = self.node_vertex[n as usize];
            for leaf in bvh.intersect_aabb(&q) {
                let t = self.cand_tets[leaf as usize];
                let tv = self.tets[t as usize].map(|i| self.node_vertex[i as usize]);
                if !tv.contains(&v) {
                    self.pairs.push((k as u32, t));
                }
            }
        }
        self.pairs.sort_unstable();
        self.at_rebuild = x.to_vec();
        self.stats.rebuilds += 1;
        self.stats.pairs = self.pairs.len();
        self.stats.tets = self.cand_tets.len();
        self.stats.nodes = self.cand_nodes.len();
    }

    /// Whether some node has moved more than half the buffer since the last rebuild (a node and
    /// a tetrahedron moving towards each other close the buffer together).
    pub fn needs_rebuild(&self, x: &[V3]) -> bool {
        if self.at_rebuild.len() != x.len() {
            return true;
        }
        let lim = 0.25 * self.params.buffer * self.params.buffer;
        x.iter().zip(&self.at_rebuild).any(|(p, q)| {
            let d = sub(*p, *q);
            dot(d, d) > lim
        })
    }

    /// Adds the contact forces at positions `x` (velocities `v`, step `dt` for the tangential
    /// slip increment) to `force`. Returns the number of pairs in contact.
    pub fn add_forces(&mut self, x: &[V3], v: &[V3], dt: f64, force: &mut [V3]) -> usize {
        let kn = self.params.penalty;
        let mu = self.params.friction;
        let mut active = 0;
        let mut max_depth: f64 = 0.0;
        let mut overlap = 0.0;
        let mut contact_area = 0.0;
        let mut seen = std::mem::take(&mut self.seen);
        seen.clear();
        let mut start = 0;
        while start < self.pairs.len() {
            // the pairs of one node (the list is sorted by node)
            let k = self.pairs[start].0;
            let mut end = start;
            while end < self.pairs.len() && self.pairs[end].0 == k {
                end += 1;
            }
            let group = &self.pairs[start..end];
            start = end;
            let n = self.cand_nodes[k as usize];
            let p = x[n as usize];
            // inside some nearby tetrahedron of another body? (with a round-off tolerance: a node
            // on an edge or a face of the other mesh, as on matching meshes, is inside; missing it
            // would let it in unopposed and kick it out later, pumping energy)
            let inside = group.iter().any(|&(_, t)| {
                let xt = self.tets[t as usize].map(|i| x[i as usize]);
                barycentric(xt, p).is_some_and(|l| l.iter().all(|&v| v >= -1e-9))
            });
            if !inside {
                continue;
            }
            // the depth: the distance to the nearest surface triangle of the nearby tetrahedra
            // (the closest point on a polyhedral surface moves continuously, so the potential
            // ¼ k_n A d² is continuous and its forces conserve energy)
            let mut best: Option<Nearest> = None;
            for &(_, t) in group {
                let tet = self.tets[t as usize];
                for i in 0..4 {
                    if !self.surface_face[t as usize][i] {
                        continue;
                    }
                    let local = [(i + 1) % 4, (i + 2) % 4, (i + 3) % 4];
                    let tri = local.map(|j| x[tet[j] as usize]);
                    let (q, w) = closest_on_triangle(p, tri);
                    let d = sub(p, q);
                    let dist = dot(d, d).sqrt();
                    if best.is_none_or(|b| dist < b.0) {
                        best = Some((dist, q, t, local, w));
                    }
                }
            }
            let Some((depth, q, t, local, w)) = best else {
                continue;
            };
            if depth <= 0.0 || depth > self.params.buffer {
                continue;
            }
            let tet = self.tets[t as usize];
            let out = sub(q, p).map(|c| c / depth); // towards the surface: the way out
            // two passes (each surface's nodes against the other's tetrahedra): each carries half
            // the stiffness, so that face-to-face contact has the stated k_n
            let area = self.node_area[k as usize];
            let fn_mag = 0.5 * kn * area * depth;
            // friction: tangential relative displacement increment
            let vp = v[n as usize];
            let mut vb = [0.0; 3];
            for a in 0..3 {
                for c in 0..3 {
                    vb[c] += w[a] * v[tet[local[a]] as usize][c];
                }
            }
            let rel = sub(vp, vb);
            let rn = dot(rel, out);
            let du: V3 = std::array::from_fn(|c| (rel[c] - rn * out[c]) * dt);
            // keyed by the node (one contact each): a node that passes from one tetrahedron of
            // the other body into the next keeps its friction
            let key = (n, 0);
            let old = self.history.get(&key).copied().unwrap_or([0.0; 3]);
            let on = dot(old, out);
            let mut ft: V3 =
                std::array::from_fn(|c| old[c] - on * out[c] - 0.5 * kn * area * du[c]);
            let ftm = dot(ft, ft).sqrt();
            let cap = mu * fn_mag;
            if ftm > cap {
                ft = ft.map(|c| if ftm > 0.0 { c * cap / ftm } else { 0.0 });
            }
            seen.push(key);
            self.history.insert(key, ft);
            let f: V3 = std::array::from_fn(|c| fn_mag * out[c] + ft[c]);
            for c in 0..3 {
                force[n as usize][c] += f[c];
            }
            for a in 0..3 {
                for c in 0..3 {
                    force[tet[local[a]] as usize][c] -= w[a] * f[c];
                }
            }
            active += 1;
            max_depth = max_depth.max(depth);
            overlap += area * depth;
            contact_area += area;
        }
        // pairs out of contact forget their friction
        if self.history.len() > seen.len() {
            seen.sort_unstable();
            self.history.retain(|k, _| seen.binary_search(k).is_ok());
        }
        self.seen = seen;
        self.stats.active = active;
        self.stats.max_depth = max_depth;
        self.stats.overlap_volume = overlap;
        self.stats.active_area = contact_area;
        active
    }

    /// A bound on the largest eigenvalue the contact springs add to M⁻¹K (rad²/s²): each surface
    /// node against the lightest node of the candidates, k = k_n A_n, Gershgorin as for joints.
    pub fn max_frequency_squared(&self, mass: &[f64]) -> f64 {
        let m_min = self
            .cand_nodes
            .iter()
            .map(|&n| mass[n as usize])
            .fold(f64::INFINITY, f64::min);
        self.cand_nodes
            .iter()
            .zip(&self.node_area)
            .map(|(&n, &a)| {
                let k = 0.5 * self.params.penalty * a;
                2.0 * k / mass[n as usize] + 2.0 * k / (mass[n as usize] * m_min).sqrt()
            })
            .fold(0.0, f64::max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two unit tetrahedra: one at the origin, one with its apex pushed `depth` into the first's
    /// face x + y + z = 1 from outside.
    fn pair(depth: f64) -> (Vec<[u32; 4]>, Vec<V3>) {
        let s = 1.0 / 3.0f64.sqrt();
        let apex = [
            1.0 / 3.0 - depth * s,
            1.0 / 3.0 - depth * s,
            1.0 / 3.0 - depth * s,
        ];
        let x = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            apex,
            [apex[0] + 1.0, apex[1] + 1.0, apex[2]],
            [apex[0], apex[1] + 1.0, apex[2] + 1.0],
            [apex[0] + 1.0, apex[1], apex[2] + 1.0],
        ];
        (vec![[0, 1, 2, 3], [4, 5, 6, 7]], x)
    }

    fn surface(t: &[[u32; 4]]) -> Vec<([u32; 3], u32)> {
        let mut s = Vec::new();
        for (k, q) in t.iter().enumerate() {
            for f in [[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]] {
                s.push((f.map(|i| q[i]), k as u32));
            }
        }
        s
    }

    #[test]
    fn a_node_inside_is_pushed_out_through_the_nearest_face_with_equal_and_opposite_forces() {
        let (t, x) = pair(1e-3);
        let params = ContactParams {
            penalty: 1e12,
            friction: 0.0,
            buffer: 0.1,
        };
        let mut c = ContactSet::new(params, t.clone(), (0..8).collect()).unwrap();
        c.rebuild(&x, &surface(&t));
        assert!(c.stats.pairs > 0);
        let mut f = vec![[0.0; 3]; 8];
        let v = vec![[0.0; 3]; 8];
        assert_eq!(c.add_forces(&x, &v, 1e-6, &mut f), 1);
        // the apex is pushed along the outward normal (1,1,1)/√3 of the face, by k A d
        let area = c.node_area[c.cand_nodes.iter().position(|&n| n == 4).unwrap()];
        let expect = 0.5 * 1e12 * area * 1e-3;
        let s = 1.0 / 3.0f64.sqrt();
        for k in 0..3 {
            assert!((f[4][k] - expect * s).abs() < 1e-6 * expect);
        }
        // momentum: the forces sum to zero
        for k in 0..3 {
            let total: f64 = f.iter().map(|q| q[k]).sum();
            assert!(total.abs() < 1e-9 * expect);
        }
        assert!((c.stats.max_depth - 1e-3).abs() < 1e-12);
    }

    #[test]
    fn friction_holds_below_mu_and_slides_at_mu() {
        let (t, x) = pair(1e-3);
        let params = ContactParams {
            penalty: 1e12,
            friction: 0.5,
            buffer: 0.1,
        };
        let mut c = ContactSet::new(params, t.clone(), (0..8).collect()).unwrap();
        c.rebuild(&x, &surface(&t));
        // the apex slides along the face at 1 m/s: the tangential force grows, then caps at μ F_n
        let mut v = vec![[0.0; 3]; 8];
        v[4] = [1.0 / 2f64.sqrt(), -1.0 / 2f64.sqrt(), 0.0];
        let mut f = vec![[0.0; 3]; 8];
        // ½ k A Δu per step = 5e5 A against μ F_n = 2.5e8 A: it slides after ~500 steps
        let mut below = false;
        for step in 0..1000 {
            f.iter_mut().for_each(|q| *q = [0.0; 3]);
            if step == 100 {
                // stuck: the spring force is k A (slip so far), 100 steps of 1 µm
                let k4 = c.cand_nodes.iter().position(|&n| n == 4).unwrap();
                let spring = 0.5 * 1e12 * c.node_area[k4] * 100.0 * 1e-6;
                let ft = c.history.values().next().copied().unwrap_or([0.0; 3]);
                below = (dot(ft, ft).sqrt() / spring - 1.0).abs() < 1e-9;
            }
            c.add_forces(&x, &v, 1e-6, &mut f);
        }
        let s = 1.0 / 3.0f64.sqrt();
        let fnorm = (f[4][0] + f[4][1] + f[4][2]) * s;
        let ft: V3 = std::array::from_fn(|k| f[4][k] - fnorm * s);
        let ftm = dot(ft, ft).sqrt();
        assert!((ftm / fnorm - 0.5).abs() < 1e-9, "{}", ftm / fnorm);
        // opposing the slip, and it held (stuck, elastic) while below the cap
        assert!(dot(ft, v[4]) < 0.0);
        assert!(below);
    }

    #[test]
    fn nodes_at_the_vertices_of_a_tetrahedron_are_not_its_contacts() {
        let (t, x) = pair(1e-3);
        // the second tetrahedron's apex node is the same geometric vertex as node 0 of the first
        let mut nv: Vec<u32> = (0..8).collect();
        nv[4] = 1;
        let params = ContactParams {
            penalty: 1e12,
            friction: 0.0,
            buffer: 0.1,
        };
        let mut c = ContactSet::new(params, t.clone(), nv).unwrap();
        c.rebuild(&x, &surface(&t));
        let mut f = vec![[0.0; 3]; 8];
        assert_eq!(c.add_forces(&x, &[[0.0; 3]; 8], 1e-6, &mut f), 0);
    }

    #[test]
    fn bad_parameters_are_refused() {
        let p = ContactParams {
            penalty: 0.0,
            friction: 0.5,
            buffer: 0.1,
        };
        let e = ContactSet::new(p, Vec::new(), Vec::new()).unwrap_err();
        assert!(e.to_string().contains("penalty"));
    }

    #[test]
    fn a_point_mass_bounces_off_a_face_at_its_approach_speed() {
        // node 4 (1 kg) flies at the face x + y + z = 1 of a fixed tetrahedron and bounces
        let s = 1.0 / 3.0f64.sqrt();
        let (t, mut x) = pair(-1e-3);
        let surface = surface(&t);
        let params = ContactParams {
            penalty: 1e9,
            friction: 0.0,
            buffer: 0.1,
        };
        let mut c = ContactSet::new(params, t, (0..8).collect()).unwrap();
        c.rebuild(&x, &surface);
        let mut v = vec![[0.0; 3]; 8];
        v[4] = [-s, -s, -s]; // 1 m/s towards the face
        let dt = 1e-6;
        for _ in 0..20_000 {
            let mut f = vec![[0.0; 3]; 8];
            c.add_forces(&x, &v, dt, &mut f);
            for k in 0..3 {
                v[4][k] += f[4][k] * dt; // m = 1
                x[4][k] += v[4][k] * dt;
            }
        }
        let speed = dot(v[4], v[4]).sqrt();
        assert!((speed - 1.0).abs() < 1e-3, "{speed}");
        assert!(dot(v[4], [s, s, s]) > 0.0, "it bounced back");
    }

    #[test]
    fn a_stuck_point_mass_oscillates_on_the_friction_spring_without_gaining_energy() {
        // node 4 (1 kg) pressed 0.1 mm into the face x + y + z = 1, moving along the face: held
        // by friction (μ = 100), it oscillates on the tangential spring at a constant amplitude
        let (t, mut x) = pair(1e-4);
        let surface = surface(&t);
        let params = ContactParams {
            penalty: 1e9,
            friction: 100.0,
            buffer: 0.1,
        };
        let mut c = ContactSet::new(params, t, (0..8).collect()).unwrap();
        c.rebuild(&x, &surface);
        let mut v = vec![[0.0; 3]; 8];
        // only the tangential part of the force moves the node (the normal depth is held)
        let tang = [1.0 / 2f64.sqrt(), -1.0 / 2f64.sqrt(), 0.0];
        v[4] = tang.map(|c| 1e-3 * c);
        let dt = 1e-7;
        let mut vmax: f64 = 0.0;
        for _ in 0..200_000 {
            let mut f = vec![[0.0; 3]; 8];
            c.add_forces(&x, &v, dt, &mut f);
            let ft = dot(f[4], tang);
            for k in 0..3 {
                v[4][k] += ft * tang[k] * dt;
                x[4][k] += v[4][k] * dt;
            }
            vmax = vmax.max(dot(v[4], v[4]).sqrt());
        }
        assert!((vmax / 1e-3 - 1.0).abs() < 1e-3, "{vmax}");
    }
}
