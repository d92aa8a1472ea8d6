//! # hfdem-contact — broad- and narrow-phase contact between fragments
//!
//! This crate owns general contact (docs/design.md §3.3): fragments that separate and meet faces they were
//! never joined to. Broad phase: a parry3d BVH (`partitioning::Bvh`) over the bounding boxes of the
//! candidate tetrahedra (those that touch the free surface or a broken joint — by a face, an edge
//! or a vertex — not intact interiors), each inflated by a buffer; a Verlet list of (surface node,
//! tetrahedron) pairs is taken from it and kept until some node has moved half the buffer since
//! (then the candidates, the tree and the list are rebuilt). Narrow phase: a surface node found
//! inside a nearby tetrahedron of another body, and behind the nearest surface triangle of those
//! tetrahedra, is pushed to that triangle's closest point by F = ½ k_n A_n d (k_n the normal
//! stiffness per unit area, Pa/m; d the distance to that point; A_n the node's surface seen along
//! the face it meets, fixed when the contact begins; the half because both surfaces' nodes are tested,
//! two passes, so that face-to-face contact has the stiffness k_n). The closest point on a
//! polyhedral surface moves continuously, so F is the gradient of the potential ¼ k_n A_n d² and
//! elastic impacts conserve energy up to the time step; the reaction goes to the triangle's nodes
//! with the weights of the closest point, so momentum is conserved exactly. An optional normal
//! dashpot (a fraction of critical, never pulling). Coulomb friction: a tangential penalty spring
//! of the same stiffness on the relative tangential displacement, capped at μ F_n, its force kept
//! per node in contact (slip history). The narrow phase tests the candidate nodes in parallel
//! (rayon, above 2 048 of them) and adds their forces in node order: the same bits on any number of
//! threads.
//!
//! Candidates: a tetrahedron touching the surface only at a vertex is a candidate too (else a node
//! pressed in just there loses its contact for a step); a node inside a tetrahedron only within
//! the inside test's round-off tolerance but in front of the surface is not pulled in (no
//! adhesion); a node's pressing area is its share of the face it meets, not of its whole surface
//! (side faces would stiffen a block's edges).
//!
//! Why a node-to-surface penalty rather than Munjiza's potential overlap integral: the force
//! depends continuously on the overlap, derives from a potential, needs no polygon clipping, and
//! the depth is exactly what the penalty estimate F/(k_n A) of the verification predicts. Pushing
//! nodes out through the nearest face of the containing tetrahedron does not conserve energy: that
//! face changes discontinuously from one tetrahedron to the next. The inside test takes a
//! round-off tolerance, since a node on an edge of the other mesh (matching meshes) would
//! otherwise enter unopposed. How each of these was found: `docs/notes/contact.md`.
//!
//! It does not own the small-sliding contact of broken joints (`hfdem-joint` keeps the two faces
//! of a broken joint paired) nor decide which faces are candidates: the caller
//! (`hfdem-coupling`) passes the surface triangles. Pairs whose node sits at a vertex of the
//! tetrahedron (its own tetrahedron and the neighbours that share that vertex) are excluded: the
//! joint or the continuum holds them.
//!
//! Main types: [`ContactSet`], [`ContactParams`], [`ContactStats`].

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
    /// Normal contact damping ξ, a fraction of the critical damping of each node's contact
    /// spring (0: elastic impact; 1: no rebound).
    #[serde(default)]
    pub normal_damping: f64,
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
        if !(self.normal_damping >= 0.0 && self.normal_damping.is_finite()) {
            return Err(ContactError::Params(format!(
                "normal damping {} must be ≥ 0 (a fraction of critical)",
                self.normal_damping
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
    /// The elastic energy of the contact springs in the last step, Σ ¼ k_n A d² (J).
    #[serde(default)]
    pub potential: f64,
}

/// The contact module: candidates, search state, friction history.
#[derive(Debug, serde::Serialize, serde::Deserialize)]
pub struct ContactSet {
    pub params: ContactParams,
    /// Node indices of every tetrahedron, and the geometric vertex of every node.
    tets: Vec<[u32; 4]>,
    node_vertex: Vec<u32>,
    /// Candidate tetrahedra and surface nodes, with each node's whole share of the surface (m²,
    /// for the stable step).
    cand_tets: Vec<u32>,
    /// Per tetrahedron: which of its local faces (opposite vertex i) lie on the contact surface.
    surface_face: Vec<[bool; 4]>,
    cand_nodes: Vec<u32>,
    node_area: Vec<f64>,
    /// The node's share of each of its surface triangles as a vector along the outward normal
    /// (a third of the area), candidate node k's from `share_start[k]` to `share_start[k + 1]`.
    share_start: Vec<u32>,
    share: Vec<V3>,
    /// Verlet list: (index into cand_nodes, tetrahedron).
    pairs: Vec<(u32, u32)>,
    /// Positions of the candidate nodes and of all nodes at the last rebuild.
    at_rebuild: Vec<[f64; 3]>,
    /// Per node: its tangential force (N) and the area it presses with (m², fixed when the
    /// contact began; 0: not in contact), and the pass that last wrote it.
    history: Vec<([f64; 3], f64)>,
    written: Vec<u64>,
    /// The nodes with a history, and the number of passes so far.
    in_contact: Vec<u32>,
    passes: u64,
    /// Where each candidate node's pairs start in `pairs` (one more entry than nodes).
    #[serde(default)]
    group_start: Vec<u32>,
    /// The contacts found by the last pass (a buffer kept between steps).
    #[serde(skip)]
    hits: Vec<Option<Hit>>,
    pub stats: ContactStats,
    /// The contact forces' work on the solid so far (J; negative: the springs store what it
    /// takes and friction and the dashpot dissipate it), booked by [`ContactSet::book_work`].
    pub work: f64,
    /// The power of the last pass's forces at the velocities before the step (W).
    #[serde(skip)]
    power_before: f64,
}

use hfdem_geom::V3;

/// One node in contact: the node, the triangle it meets (nodes and the closest point's weights),
/// the force on the node (N; the triangle takes −w f), its tangential part and pressing area (the
/// history), and the depth and spring stiffness for the statistics.
#[derive(Clone, Copy, Debug)]
struct Hit {
    node: u32,
    tri: [u32; 3],
    w: [f64; 3],
    f: V3,
    ft: V3,
    area: f64,
    depth: f64,
    k_node: f64,
}

/// Below this many candidate nodes the narrow phase runs on one thread (the pool's start-up
/// costs more than it saves).
const PARALLEL_NODES: usize = 2048;

/// The nearest surface triangle of a node: distance, closest point, tetrahedron, the triangle's
/// local vertices and the point's weights on them.
type Nearest = (f64, V3, u32, [usize; 3], [f64; 3]);

use hfdem_geom::{dot, sub};

mod check;
mod geometry;
use geometry::{barycentric, closest_on_triangle, face_opposite, outward_normal};

/// How far outside a tetrahedron (in barycentric coordinates, a fraction of its height) a node
/// still counts as inside it.
const INSIDE_TOL: f64 = 1e-9;

/// Where each of `nodes` candidate nodes' pairs start in `pairs` (sorted by node), one more
/// entry than nodes.
fn group_starts(pairs: &[(u32, u32)], nodes: usize) -> Vec<u32> {
    let mut start = vec![0u32; nodes + 1];
    for &(k, _) in pairs {
        start[k as usize + 1] += 1;
    }
    for k in 0..nodes {
        start[k + 1] += start[k];
    }
    start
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
        let n_nodes = node_vertex.len();
        Ok(ContactSet {
            params,
            tets,
            node_vertex,
            cand_tets: Vec::new(),
            surface_face: Vec::new(),
            cand_nodes: Vec::new(),
            node_area: Vec::new(),
            share_start: Vec::new(),
            share: Vec::new(),
            pairs: Vec::new(),
            at_rebuild: Vec::new(),
            history: vec![([0.0; 3], 0.0); n_nodes],
            written: vec![0; n_nodes],
            in_contact: Vec::new(),
            passes: 0,
            group_start: Vec::new(),
            hits: Vec::new(),
            stats: ContactStats::default(),
            work: 0.0,
            power_before: 0.0,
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
            self.surface_face[*t as usize][face_opposite(q, f)] = true;
            let p = f.map(|i| x[i as usize]);
            let c = outward_normal(p, x[q[face_opposite(q, f)] as usize]);
            let a = 0.5 * dot(c, c).sqrt();
            for &i in f {
                area[i as usize] += a / 3.0;
            }
            tet_flag[*t as usize] = true;
        }
        // a tetrahedron that touches the surface only at a vertex or an edge is a candidate
        // too: a node pressed into the surface just there lies inside it, and leaving it out
        // would switch the contact off (and back on, harder, a step later), pumping energy into
        // a resting body
        let n_vertices = self
            .node_vertex
            .iter()
            .map(|&v| v as usize + 1)
            .max()
            .unwrap_or(0);
        let mut on_surface = vec![false; n_vertices];
        for (i, a) in area.iter().enumerate() {
            if *a > 0.0 {
                on_surface[self.node_vertex[i] as usize] = true;
            }
        }
        for (t, q) in self.tets.iter().enumerate() {
            if q.iter()
                .any(|&i| on_surface[self.node_vertex[i as usize] as usize])
            {
                tet_flag[t] = true;
            }
        }
        self.cand_nodes = (0..n_nodes as u32)
            .filter(|&i| area[i as usize] > 0.0)
            .collect();
        self.node_area = self.cand_nodes.iter().map(|&i| area[i as usize]).collect();
        // each node's share of each of its surface triangles, as a vector along the outward
        // normal (a third of the triangle's area)
        let mut shares: Vec<Vec<V3>> = vec![Vec::new(); n_nodes];
        for (f, t) in surface {
            let q = self.tets[*t as usize];
            let p = f.map(|i| x[i as usize]);
            let c = outward_normal(p, x[q[face_opposite(q, f)] as usize]);
            for &i in f {
                shares[i as usize].push(c.map(|v| v / 6.0));
            }
        }
        self.share_start = Vec::with_capacity(self.cand_nodes.len() + 1);
        self.share.clear();
        for &i in &self.cand_nodes {
            self.share_start.push(self.share.len() as u32);
            self.share.extend_from_slice(&shares[i as usize]);
        }
        self.share_start.push(self.share.len() as u32);
        self.cand_tets = (0..self.tets.len() as u32)
            .filter(|&t| tet_flag[t as usize])
            .collect();
        let bvh = Bvh::from_iter(BvhBuildStrategy::Binned, self.candidate_boxes(x));
        self.find_pairs(x, &bvh);
        self.pairs.sort_unstable();
        self.group_start = group_starts(&self.pairs, self.cand_nodes.len());
        self.at_rebuild = x.to_vec();
        self.stats.rebuilds += 1;
        self.stats.pairs = self.pairs.len();
        self.stats.tets = self.cand_tets.len();
        self.stats.nodes = self.cand_nodes.len();
    }

    /// The candidate tetrahedra's boxes, each grown by the buffer.
    fn candidate_boxes(&self, x: &[V3]) -> Vec<(usize, Aabb)> {
        let b = self.params.buffer;
        self.cand_tets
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
            .collect()
    }

    /// The (candidate node, tetrahedron) pairs within a buffer of each other, a node never
    /// paired with a tetrahedron it belongs to (by mesh vertex: split nodes included).
    fn find_pairs(&mut self, x: &[V3], bvh: &Bvh) {
        let b = self.params.buffer;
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
    /// slip increment) to `force`. Returns the number of pairs in contact. The nodes are tested
    /// in parallel (each reads only the positions, velocities and its own history) and their
    /// forces added in node order, so the result is the same on any number of threads.
    pub fn add_forces(
        &mut self,
        x: &[V3],
        v: &[V3],
        mass: &[f64],
        dt: f64,
        force: &mut [V3],
    ) -> usize {
        use rayon::prelude::*;
        let mut hits = std::mem::take(&mut self.hits);
        let nodes = self.cand_nodes.len();
        if self.group_start.len() != nodes + 1 {
            // a set restored from an older checkpoint: the groups from the sorted pairs
            self.group_start = group_starts(&self.pairs, nodes);
        }
        if nodes >= PARALLEL_NODES {
            (0..nodes)
                .into_par_iter()
                .map(|k| self.hit(k, x, v, mass, dt))
                .collect_into_vec(&mut hits);
        } else {
            hits.clear();
            hits.extend((0..nodes).map(|k| self.hit(k, x, v, mass, dt)));
        }
        self.passes += 1;
        let pass = self.passes;
        let (mut active, mut max_depth, mut overlap, mut contact_area, mut pot) =
            (0, 0.0f64, 0.0, 0.0, 0.0);
        let mut now_in = std::mem::take(&mut self.in_contact);
        for h in hits.iter().flatten() {
            let n = h.node as usize;
            for c in 0..3 {
                force[n][c] += h.f[c];
            }
            for a in 0..3 {
                for c in 0..3 {
                    force[h.tri[a] as usize][c] -= h.w[a] * h.f[c];
                }
            }
            if self.history[n].1 == 0.0 {
                now_in.push(h.node);
            }
            self.history[n] = (h.ft, h.area);
            self.written[n] = pass;
            active += 1;
            max_depth = max_depth.max(h.depth);
            overlap += h.area * h.depth;
            pot += 0.5 * h.k_node * h.depth * h.depth;
            contact_area += h.area;
        }
        // nodes out of contact forget their friction and their area
        now_in.retain(|&n| {
            let kept = self.written[n as usize] == pass;
            if !kept {
                self.history[n as usize] = ([0.0; 3], 0.0);
            }
            kept
        });
        self.in_contact = now_in;
        self.hits = hits;
        self.power_before = self.power(v);
        self.stats.active = active;
        self.stats.max_depth = max_depth;
        self.stats.overlap_volume = overlap;
        self.stats.active_area = contact_area;
        self.stats.potential = pot;
        active
    }

    /// The power of the last pass's forces at the velocities `v` (W): each node's force against
    /// its velocity relative to the point of the triangle it meets.
    fn power(&self, v: &[V3]) -> f64 {
        self.hits
            .iter()
            .flatten()
            .map(|h| {
                let vn = v[h.node as usize];
                let [a, b, c] = h.tri.map(|t| v[t as usize]);
                (0..3)
                    .map(|k| h.f[k] * (vn[k] - h.w[0] * a[k] - h.w[1] * b[k] - h.w[2] * c[k]))
                    .sum::<f64>()
            })
            .sum()
    }

    /// Books the last pass's work once the solid has stepped to the velocities `v`: dt times the
    /// forces' power at the mean of the velocities before and after, as the integrator books its
    /// loads (so that the model's energy account closes the same way).
    pub fn book_work(&mut self, v: &[V3], dt: f64) {
        self.work += 0.5 * dt * (self.power_before + self.power(v));
        self.power_before = 0.0;
    }

    /// The contact of candidate node `k` at positions `x`, if it is in one.
    fn hit(&self, k: usize, x: &[V3], v: &[V3], mass: &[f64], dt: f64) -> Option<Hit> {
        let kn = self.params.penalty;
        let mu = self.params.friction;
        let group = &self.pairs[self.group_start[k] as usize..self.group_start[k + 1] as usize];
        if group.is_empty() {
            return None;
        }
        let n = self.cand_nodes[k];
        let p = x[n as usize];
        // inside some nearby tetrahedron of another body? (with a round-off tolerance: a node
        // on an edge or a face of the other mesh, as on matching meshes, is inside; missing it
        // would let it in unopposed and kick it out later, pumping energy)
        let inside = group.iter().any(|&(_, t)| {
            let xt = self.tets[t as usize].map(|i| x[i as usize]);
            barycentric(xt, p).is_some_and(|l| l.iter().all(|&v| v >= -INSIDE_TOL))
        });
        if !inside {
            return None;
        }
        // the depth: the distance to the nearest surface triangle of the nearby tetrahedra
        // (the closest point on a polyhedral surface moves continuously, so the potential
        // ¼ k_n A d² is continuous and its forces conserve energy)
        let (best, best_behind) = self.nearest_surface(group, x, p);
        // in front of the nearest triangle: a gap admitted by the round-off tolerance of the
        // inside test, not an overlap (a force would pull the bodies together)
        if !best_behind {
            return None;
        }
        let (depth, q, t, local, w) = best?;
        if depth <= 0.0 || depth > self.params.buffer {
            return None;
        }
        let tet = self.tets[t as usize];
        let tri_nodes = local.map(|j| tet[j]);
        let out = sub(q, p).map(|c| c / depth); // towards the surface: the way out
        // keyed by the node (one contact each): a node that passes from one tetrahedron of the
        // other body into the next keeps its friction and its area
        let (old, held_area) = self.history[n as usize];
        let area = if held_area > 0.0 {
            held_area
        } else {
            let tri = tri_nodes.map(|j| x[j as usize]);
            let nt = outward_normal(tri, x[tet[(local[0] + 3) % 4] as usize]);
            self.pressing_area(k, nt)
        };
        // two passes (each surface's nodes against the other's tetrahedra): each carries half
        // the stiffness, so that face-to-face contact has the stated k_n
        let k_node = 0.5 * kn * area;
        let vp = v[n as usize];
        let mut vb = [0.0; 3];
        for a in 0..3 {
            for c in 0..3 {
                vb[c] += w[a] * v[tri_nodes[a] as usize][c];
            }
        }
        let rel = sub(vp, vb);
        let rn = dot(rel, out);
        // the normal force: the spring and a dashpot on the approach speed (−rn), never a pull.
        // The dashpot's critical value is that of the spring between the node and the point of
        // the triangle (reduced mass m m_q / (m + m_q), m_q the weighted mass of the triangle's
        // nodes): no larger than either side can take in an explicit step.
        let m_q: f64 = (0..3).map(|a| w[a] * mass[tri_nodes[a] as usize]).sum();
        let m_n = mass[n as usize];
        let m_red = if m_n + m_q > 0.0 {
            m_n * m_q / (m_n + m_q)
        } else {
            0.0
        };
        let c_node = 2.0 * self.params.normal_damping * (k_node * m_red).sqrt();
        let fn_mag = (k_node * depth - c_node * rn).max(0.0);
        // friction: the tangential spring on the relative tangential displacement increment,
        // capped at μ F_n
        let du: V3 = std::array::from_fn(|c| (rel[c] - rn * out[c]) * dt);
        let on = dot(old, out);
        let mut ft: V3 = std::array::from_fn(|c| old[c] - on * out[c] - k_node * du[c]);
        let ftm = dot(ft, ft).sqrt();
        let cap = mu * fn_mag;
        if ftm > cap {
            ft = ft.map(|c| if ftm > 0.0 { c * cap / ftm } else { 0.0 });
        }
        Some(Hit {
            node: n,
            tri: tri_nodes,
            w,
            f: std::array::from_fn(|c| fn_mag * out[c] + ft[c]),
            ft,
            area,
            depth,
            k_node,
        })
    }

    /// The surface triangle of the tetrahedra of `group` nearest `p`, and whether `p` lies behind
    /// its plane.
    #[inline]
    fn nearest_surface(&self, group: &[(u32, u32)], x: &[V3], p: V3) -> (Option<Nearest>, bool) {
        let mut best: Option<Nearest> = None;
        let mut best_behind = false;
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
                let nt = outward_normal(tri, x[tet[i] as usize]);
                // behind the triangle's plane: the way out has a part along its outward
                // normal (also when q lies on an edge or a vertex it shares)
                let behind = dot(sub(q, p), nt) > 0.0;
                if best.is_none_or(|b| dist < b.0) {
                    best = Some((dist, q, t, local, w));
                    best_behind = behind;
                }
            }
        }
        (best, best_behind)
    }

    /// The area candidate node `k` presses with on a face of outward normal `n` (any length):
    /// its shares of its surface triangles projected along `n`, those facing it only. Flat on
    /// flat this is the node's share of the contact face alone — its share of a side face
    /// counts nothing — so the interface has the stiffness k_n per unit area it is given (with
    /// the whole share, a block's edge nodes count their side faces too and the block sits
    /// 20 % too high, measured). It is fixed when the contact begins (at a depth of ~0, so no
    /// energy jumps) and kept while it lasts, so that the force stays the gradient of
    /// ¼ k_n A d²: an area that followed the contact direction step by step would jump where
    /// the nearest face changes (bottom to side at a block's edge) and rattled a resting block
    /// off its support, measured. A node whose surface faces away from the face (< 1 %
    /// projected) keeps its whole share.
    fn pressing_area(&self, k: usize, n: V3) -> f64 {
        let m = dot(n, n).sqrt();
        let whole = self.node_area[k];
        if m <= 0.0 {
            return whole;
        }
        let (a, b) = (
            self.share_start[k] as usize,
            self.share_start[k + 1] as usize,
        );
        let projected: f64 = self.share[a..b]
            .iter()
            .map(|s| (-dot(*s, n) / m).max(0.0))
            .sum();
        if projected > 0.01 * whole {
            projected
        } else {
            whole
        }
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
            normal_damping: 0.0,
        };
        let mut c = ContactSet::new(params, t.clone(), (0..8).collect()).unwrap();
        c.rebuild(&x, &surface(&t));
        assert!(c.stats.pairs > 0);
        let mut f = vec![[0.0; 3]; 8];
        let v = vec![[0.0; 3]; 8];
        assert_eq!(c.add_forces(&x, &v, &[1.0; 8], 1e-6, &mut f), 1);
        // the apex is pushed along the outward normal (1,1,1)/√3 of the face, by ½ k A d with A
        // the apex's surface seen along that normal: a third of each of its three faces (area
        // √3/2, outward normals (−1,1,−1)/√3 and its turns), each at cos = 1/3 to it
        let area = 1.0 / (2.0 * 3.0f64.sqrt());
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
        let (mut c, x) = searched_pair(1e-3);
        // the apex slides along the face at 1 m/s: the tangential force grows, then caps at μ F_n
        let mut v = vec![[0.0; 3]; 8];
        v[4] = [1.0 / 2f64.sqrt(), -1.0 / 2f64.sqrt(), 0.0];
        let mut f = vec![[0.0; 3]; 8];
        // ½ k A Δu per step = 5e5 A against μ F_n = 2.5e8 A: it slides after ~500 steps (A the
        // apex's surface seen along the contact, as in the test above)
        let mut below = false;
        for step in 0..1000 {
            f.iter_mut().for_each(|q| *q = [0.0; 3]);
            if step == 100 {
                // stuck: the spring force is k A (slip so far), 100 steps of 1 µm
                let spring = 0.5 * 1e12 / (2.0 * 3.0f64.sqrt()) * 100.0 * 1e-6;
                let ft = c.history[4].0;
                below = (dot(ft, ft).sqrt() / spring - 1.0).abs() < 1e-9;
            }
            c.add_forces(&x, &v, &[1.0; 8], 1e-6, &mut f);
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

    /// The pair of `pair(depth)` in a contact set (penalty 1e12, μ = 0.5), searched.
    fn searched_pair(depth: f64) -> (ContactSet, Vec<V3>) {
        let (t, x) = pair(depth);
        let params = ContactParams {
            penalty: 1e12,
            friction: 0.5,
            buffer: 0.1,
            normal_damping: 0.0,
        };
        let mut c = ContactSet::new(params, t.clone(), (0..8).collect()).unwrap();
        c.rebuild(&x, &surface(&t));
        (c, x)
    }

    #[test]
    fn a_node_just_in_front_of_a_face_is_not_pulled_in() {
        // 1e-12 m outside the face: inside by the round-off tolerance of the inside test, but a
        // gap — before the check it was pulled towards the face (adhesion)
        let (mut c, x) = searched_pair(-1e-12);
        let mut f = vec![[0.0; 3]; 8];
        assert_eq!(c.add_forces(&x, &[[0.0; 3]; 8], &[1.0; 8], 1e-6, &mut f), 0);
        assert!(f.iter().all(|q| *q == [0.0; 3]));
    }

    /// Node 4 (1 kg) flies at 1 m/s at the face x + y + z = 1 of a fixed tetrahedron (penalty
    /// 1e9, frictionless, normal damping `xi`) for 20 ms: its velocity after, and the smallest
    /// normal force it felt (negative: a pull).
    fn bounce(xi: f64) -> (V3, f64) {
        let s = 1.0 / 3.0f64.sqrt();
        let (t, mut x) = pair(-1e-3);
        let surface = surface(&t);
        let params = ContactParams {
            penalty: 1e9,
            friction: 0.0,
            buffer: 0.1,
            normal_damping: xi,
        };
        let mut c = ContactSet::new(params, t, (0..8).collect()).unwrap();
        c.rebuild(&x, &surface);
        let mut v = vec![[0.0; 3]; 8];
        v[4] = [-s, -s, -s]; // 1 m/s towards the face
        let dt = 1e-6;
        let mut least = f64::INFINITY;
        for _ in 0..20_000 {
            let mut f = vec![[0.0; 3]; 8];
            c.add_forces(&x, &v, &[1.0; 8], dt, &mut f);
            least = least.min(dot(f[4], [s, s, s]));
            for k in 0..3 {
                v[4][k] += f[4][k] * dt; // m = 1
                x[4][k] += v[4][k] * dt;
            }
        }
        (v[4], least)
    }

    #[test]
    fn the_normal_dashpot_takes_energy_from_a_bounce_and_never_pulls() {
        let s = 1.0 / 3.0f64.sqrt();
        let (v, least) = bounce(0.5);
        assert!(least >= 0.0, "a pull of {least} N");
        // the dashpot is critical-relative for the reduced mass ½ (both sides 1 kg), while the
        // node that moves has 1 kg: ξ = 0.5 √½ for it. A linear spring–dashpot rebounds at
        // e = exp(−π ξ / √(1 − ξ²)) = 0.30; cutting the pull at the end of the rebound gives
        // back more than that (measured 0.40), never all
        let xi = 0.5 * 0.5f64.sqrt();
        let e_linear = (-std::f64::consts::PI * xi / (1.0 - xi * xi).sqrt()).exp();
        let back = dot(v, [s, s, s]);
        assert!(back > e_linear && back < 0.6, "{back} against {e_linear}");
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
            normal_damping: 0.0,
        };
        let mut c = ContactSet::new(params, t.clone(), nv).unwrap();
        c.rebuild(&x, &surface(&t));
        let mut f = vec![[0.0; 3]; 8];
        assert_eq!(c.add_forces(&x, &[[0.0; 3]; 8], &[1.0; 8], 1e-6, &mut f), 0);
    }

    #[test]
    fn bad_parameters_are_refused() {
        let p = ContactParams {
            penalty: 0.0,
            friction: 0.5,
            buffer: 0.1,
            normal_damping: 0.0,
        };
        let e = ContactSet::new(p, Vec::new(), Vec::new()).unwrap_err();
        assert!(e.to_string().contains("penalty"));
    }

    #[test]
    fn a_point_mass_bounces_off_a_face_at_its_approach_speed() {
        let s = 1.0 / 3.0f64.sqrt();
        let (v, _) = bounce(0.0);
        let speed = dot(v, v).sqrt();
        assert!((speed - 1.0).abs() < 1e-3, "{speed}");
        assert!(dot(v, [s, s, s]) > 0.0, "it bounced back");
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
            normal_damping: 0.0,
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
            c.add_forces(&x, &v, &[1.0; 8], dt, &mut f);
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
