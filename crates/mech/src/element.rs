//! The constant-strain tetrahedron: precomputed constants, internal forces, stress, energy and the
//! element eigenvalue bound on the stable time step.

use rayon::prelude::*;

use crate::{Material, MechError};

/// Strain measure of the tetrahedra.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum StrainMeasure {
    /// Green–Lagrange strain E = ½(FᵀF − I) with the St Venant–Kirchhoff law S = λ tr(E) I + 2G E:
    /// exact under rigid rotation, so rotating fragments carry no spurious stress.
    #[default]
    GreenLagrange,
    /// Infinitesimal strain ε = sym(F) − I with σ = λ tr(ε) I + 2G ε (not rotation-invariant; for
    /// verification against linear elasticity).
    Small,
}

/// Below this many elements the kernels run sequentially: thread hand-off costs more than it saves.
const PAR_MIN: usize = 4096;

type M3 = [[f64; 3]; 3];

#[inline(always)]
fn matmul(a: &M3, b: &M3) -> M3 {
    let mut c = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            c[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
        }
    }
    c
}

fn invert(m: &M3) -> Option<(M3, f64)> {
    let det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
        - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let inv = 1.0 / det;
    Some((
        [
            [
                (m[1][1] * m[2][2] - m[1][2] * m[2][1]) * inv,
                (m[0][2] * m[2][1] - m[0][1] * m[2][2]) * inv,
                (m[0][1] * m[1][2] - m[0][2] * m[1][1]) * inv,
            ],
            [
                (m[1][2] * m[2][0] - m[1][0] * m[2][2]) * inv,
                (m[0][0] * m[2][2] - m[0][2] * m[2][0]) * inv,
                (m[0][2] * m[1][0] - m[0][0] * m[1][2]) * inv,
            ],
            [
                (m[1][0] * m[2][1] - m[1][1] * m[2][0]) * inv,
                (m[0][1] * m[2][0] - m[0][0] * m[2][1]) * inv,
                (m[0][0] * m[1][1] - m[0][1] * m[1][0]) * inv,
            ],
        ],
        det,
    ))
}

/// Edge matrix [x₁−x₀, x₂−x₀, x₃−x₀] (edges as columns).
#[inline(always)]
fn edge_matrix(x: &[[f64; 3]], n: &[u32; 4]) -> M3 {
    let p0 = x[n[0] as usize];
    let p1 = x[n[1] as usize];
    let p2 = x[n[2] as usize];
    let p3 = x[n[3] as usize];
    let mut d = [[0.0; 3]; 3];
    for k in 0..3 {
        d[k][0] = p1[k] - p0[k];
        d[k][1] = p2[k] - p0[k];
        d[k][2] = p3[k] - p0[k];
    }
    d
}

/// Symmetric tensor in Voigt order (xx, yy, zz, yz, xz, xy).
pub type Sym6 = [f64; 6];

#[inline(always)]
fn sym_to_m3(s: &Sym6) -> M3 {
    [[s[0], s[5], s[4]], [s[5], s[1], s[3]], [s[4], s[3], s[2]]]
}

/// Constant-strain tetrahedra with their precomputed constants (structure of arrays).
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct ElasticTets {
    /// Node indices of each tetrahedron (positively oriented in the reference state).
    pub nodes: Vec<[u32; 4]>,
    /// D_m⁻¹, the inverse reference edge matrix, row-major.
    pub dm_inv: Vec<M3>,
    /// Reference volume V₀ (m³).
    pub volume: Vec<f64>,
    /// Lamé λ and G per element (Pa).
    pub lame: Vec<[f64; 2]>,
    /// Density per element (kg/m³).
    pub density: Vec<f64>,
    /// In-situ (initial) stress per element, Voigt order (Pa), tension positive.
    pub prestress: Option<Vec<Sym6>>,
    pub strain: StrainMeasure,
    /// Every tetrahedron owns its nodes, numbered 4·e + local (the FDEM split of a fully
    /// fracturable mesh): forces go straight to the nodes, with no buffer and no gather.
    own_nodes: bool,
    /// `gather[offsets[i]..offsets[i+1]]` are the slots (4·tet + local) that act on node i.
    offsets: Vec<u32>,
    gather: Vec<u32>,
    /// Per-slot force buffer, reused every step (no allocation in the step).
    scratch: Vec<[f64; 3]>,
}

impl ElasticTets {
    /// Whether the arrays agree in length and index only `nodes` nodes: what a state read back
    /// (a checkpoint) must satisfy before a force pass. The reason otherwise.
    pub fn check_sizes(&self, nodes: usize) -> Result<(), String> {
        let m = self.nodes.len();
        let lens = [
            ("dm_inv", self.dm_inv.len()),
            ("volume", self.volume.len()),
            ("lame", self.lame.len()),
            ("density", self.density.len()),
        ];
        if let Some((name, n)) = lens.iter().find(|(_, n)| *n != m) {
            return Err(format!("{name} has {n} entries for {m} tetrahedra"));
        }
        if let Some(p) = &self.prestress
            && p.len() != m
        {
            return Err(format!(
                "prestress has {} entries for {m} tetrahedra",
                p.len()
            ));
        }
        if let Some((e, t)) = self
            .nodes
            .iter()
            .enumerate()
            .find(|(_, t)| t.iter().any(|&i| i as usize >= nodes))
        {
            return Err(format!(
                "tetrahedron {e} has nodes {t:?}, beyond the {nodes} nodes"
            ));
        }
        if self.own_nodes {
            if nodes != 4 * m {
                return Err(format!(
                    "{m} tetrahedra owning their nodes, but {nodes} nodes"
                ));
            }
            return Ok(());
        }
        let slots = 4 * m;
        let monotone = self.offsets.windows(2).all(|w| w[0] <= w[1]);
        if self.offsets.len() != nodes + 1
            || !monotone
            || self
                .offsets
                .last()
                .is_none_or(|&l| l as usize != self.gather.len())
            || self.gather.iter().any(|&g| g as usize >= slots)
            || self.scratch.len() != slots
        {
            return Err("the node-to-element gather lists do not fit the mesh".into());
        }
        Ok(())
    }

    /// The bytes one force pass must move (reads plus writes): per tetrahedron its constants
    /// (nodes, D_m⁻¹, V₀, Lamé, prestress) and its four positions read and forces written; with
    /// shared nodes, also the slot buffer read back, the gather lists read, and the nodal force
    /// written.
    pub fn step_bytes(&self) -> usize {
        use std::mem::size_of;
        let constants = size_of::<[u32; 4]>()
            + size_of::<M3>()
            + size_of::<f64>()
            + size_of::<[f64; 2]>()
            + self.prestress.as_ref().map_or(0, |_| size_of::<Sym6>());
        let own = self.len() * (constants + 2 * 4 * size_of::<[f64; 3]>());
        if self.own_nodes {
            own
        } else {
            // the slots written (counted above as the forces) are read back with their index
            own + self.len() * 4 * (size_of::<[f64; 3]>() + size_of::<u32>())
                + self.node_count() * (size_of::<u32>() + size_of::<[f64; 3]>())
        }
    }

    /// Precomputes D_m⁻¹, V₀, the Lamé constants and the node → element gather lists.
    ///
    /// `reference` are the node positions in the stress-free (or in-situ) reference state;
    /// `materials` has one entry per tetrahedron; `prestress` optionally one Voigt stress per
    /// tetrahedron.
    pub fn new(
        reference: &[[f64; 3]],
        tets: &[[u32; 4]],
        materials: &[Material],
        strain: StrainMeasure,
        prestress: Option<Vec<Sym6>>,
    ) -> Result<ElasticTets, MechError> {
        if materials.len() != tets.len() {
            return Err(MechError::Length {
                what: "materials",
                got: materials.len(),
                want: tets.len(),
            });
        }
        if let Some(p) = &prestress
            && p.len() != tets.len()
        {
            return Err(MechError::Length {
                what: "prestress",
                got: p.len(),
                want: tets.len(),
            });
        }
        let mut dm_inv = Vec::with_capacity(tets.len());
        let mut volume = Vec::with_capacity(tets.len());
        for (e, n) in tets.iter().enumerate() {
            let d = edge_matrix(reference, n);
            match invert(&d) {
                Some((inv, det)) if det > 0.0 => {
                    dm_inv.push(inv);
                    volume.push(det / 6.0);
                }
                other => {
                    return Err(MechError::Degenerate {
                        element: e,
                        volume: other.map(|(_, d)| d / 6.0).unwrap_or(0.0),
                    });
                }
            }
        }
        let nn = reference.len();
        let own_nodes = nn == 4 * tets.len()
            && tets
                .iter()
                .enumerate()
                .all(|(e, n)| (0..4).all(|l| n[l] as usize == 4 * e + l));
        let mut offsets = vec![0u32; nn + 1];
        for n in tets {
            for &i in n {
                offsets[i as usize + 1] += 1;
            }
        }
        for i in 0..nn {
            offsets[i + 1] += offsets[i];
        }
        let mut fill = offsets.clone();
        let mut gather = vec![0u32; tets.len() * 4];
        for (e, n) in tets.iter().enumerate() {
            for (l, &i) in n.iter().enumerate() {
                gather[fill[i as usize] as usize] = (4 * e + l) as u32;
                fill[i as usize] += 1;
            }
        }
        Ok(ElasticTets {
            nodes: tets.to_vec(),
            dm_inv,
            volume,
            lame: materials.iter().map(|m| [m.lambda(), m.shear()]).collect(),
            density: materials.iter().map(|m| m.density).collect(),
            prestress,
            strain,
            own_nodes,
            offsets: if own_nodes { Vec::new() } else { offsets },
            gather: if own_nodes { Vec::new() } else { gather },
            scratch: if own_nodes {
                Vec::new()
            } else {
                vec![[0.0; 3]; tets.len() * 4]
            },
        })
    }

    /// Number of tetrahedra.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Whether there are no tetrahedra.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// Number of nodes the elements were built for.
    pub fn node_count(&self) -> usize {
        if self.own_nodes {
            4 * self.len()
        } else {
            self.offsets.len() - 1
        }
    }

    /// Lumped nodal masses ρV₀/4 (kg).
    pub fn lumped_mass(&self) -> Vec<f64> {
        let mut m = vec![0.0; self.node_count()];
        for (e, n) in self.nodes.iter().enumerate() {
            let share = 0.25 * self.density[e] * self.volume[e];
            for &i in n {
                m[i as usize] += share;
            }
        }
        m
    }

    /// Deformation gradient F = D_s D_m⁻¹ of element `e` at positions `x`.
    #[inline(always)]
    pub fn deformation_gradient(&self, x: &[[f64; 3]], e: usize) -> M3 {
        matmul(&edge_matrix(x, &self.nodes[e]), &self.dm_inv[e])
    }

    /// First Piola–Kirchhoff stress P and the strain energy density ψ of element `e` for F.
    #[inline(always)]
    fn piola(&self, e: usize, f: &M3) -> (M3, f64) {
        let [lam, g] = self.lame[e];
        let s0 = self.prestress.as_ref().map(|p| sym_to_m3(&p[e]));
        match self.strain {
            StrainMeasure::GreenLagrange => {
                // E = ½(FᵀF − I)
                let mut ee = [[0.0; 3]; 3];
                for i in 0..3 {
                    for j in 0..3 {
                        ee[i][j] =
                            0.5 * (f[0][i] * f[0][j] + f[1][i] * f[1][j] + f[2][i] * f[2][j]);
                    }
                    ee[i][i] -= 0.5;
                }
                let tr = ee[0][0] + ee[1][1] + ee[2][2];
                let mut s = [[0.0; 3]; 3];
                let mut ee2 = 0.0;
                for i in 0..3 {
                    for j in 0..3 {
                        s[i][j] = 2.0 * g * ee[i][j];
                        ee2 += ee[i][j] * ee[i][j];
                    }
                    s[i][i] += lam * tr;
                }
                let psi = 0.5 * lam * tr * tr + g * ee2;
                if let Some(s0) = s0 {
                    for i in 0..3 {
                        for j in 0..3 {
                            s[i][j] += s0[i][j];
                        }
                    }
                }
                (matmul(f, &s), psi)
            }
            StrainMeasure::Small => {
                let mut eps = [[0.0; 3]; 3];
                for i in 0..3 {
                    for j in 0..3 {
                        eps[i][j] = 0.5 * (f[i][j] + f[j][i]);
                    }
                    eps[i][i] -= 1.0;
                }
                let tr = eps[0][0] + eps[1][1] + eps[2][2];
                let mut s = [[0.0; 3]; 3];
                let mut e2 = 0.0;
                for i in 0..3 {
                    for j in 0..3 {
                        s[i][j] = 2.0 * g * eps[i][j] + s0.map_or(0.0, |s0| s0[i][j]);
                        e2 += eps[i][j] * eps[i][j];
                    }
                    s[i][i] += lam * tr;
                }
                (s, 0.5 * lam * tr * tr + g * e2)
            }
        }
    }

    /// Nodal forces of element `e`: f_a = −V₀ P ∇N_a, i.e. H = −V₀ P D_m⁻ᵀ for nodes 1..3 and
    /// f₀ = −(f₁+f₂+f₃). (Standard constant-strain element; e.g. Bonet & Wood, Nonlinear Continuum
    /// Mechanics for Finite Element Analysis, ch. 9.)
    #[inline(always)]
    fn element_forces(&self, x: &[[f64; 3]], e: usize) -> [[f64; 3]; 4] {
        let f = self.deformation_gradient(x, e);
        let (p, _) = self.piola(e, &f);
        let dinv = &self.dm_inv[e];
        let v = self.volume[e];
        let mut out = [[0.0; 3]; 4];
        for a in 0..3 {
            // column a of P D_m⁻ᵀ: Σ_k P[i][k] D_m⁻¹[a][k]
            for i in 0..3 {
                let h = -v * (p[i][0] * dinv[a][0] + p[i][1] * dinv[a][1] + p[i][2] * dinv[a][2]);
                out[a + 1][i] = h;
                out[0][i] -= h;
            }
        }
        out
    }

    /// Adds the internal forces of all elements at positions `x` into `force`.
    ///
    /// Elements write into their own slots in parallel, then each node sums its slots in a fixed
    /// order: the result does not depend on the number of threads. No allocation.
    pub fn add_forces(&mut self, x: &[[f64; 3]], force: &mut [[f64; 3]]) {
        self.forces(x, force, false);
    }

    /// Sets `force` to the internal forces (overwriting it, so it needs no clearing first): the
    /// first force pass of a step. Bitwise the same as clearing and [`Self::add_forces`].
    pub fn set_forces(&mut self, x: &[[f64; 3]], force: &mut [[f64; 3]]) {
        self.forces(x, force, true);
    }

    fn forces(&mut self, x: &[[f64; 3]], force: &mut [[f64; 3]], overwrite: bool) {
        let par = self.len() >= PAR_MIN;
        if self.own_nodes {
            let this = &*self;
            // 0.0 + g, not g: the same bits as accumulating into a cleared array (−0 becomes +0)
            let kernel = |(e, chunk): (usize, &mut [[f64; 3]])| {
                let g = this.element_forces(x, e);
                for (fi, gi) in chunk.iter_mut().zip(&g) {
                    let base = if overwrite { [0.0; 3] } else { *fi };
                    *fi = [base[0] + gi[0], base[1] + gi[1], base[2] + gi[2]];
                }
            };
            let force = &mut force[..4 * this.len()];
            if par {
                force.par_chunks_mut(4).enumerate().for_each(kernel);
            } else {
                force.chunks_mut(4).enumerate().for_each(kernel);
            }
            return;
        }
        let mut slots = std::mem::take(&mut self.scratch);
        let this = &*self;
        let kernel = |(e, chunk): (usize, &mut [[f64; 3]])| {
            chunk.copy_from_slice(&this.element_forces(x, e));
        };
        if par {
            slots.par_chunks_mut(4).enumerate().for_each(kernel);
        } else {
            slots.chunks_mut(4).enumerate().for_each(kernel);
        }
        let read = &slots;
        let gather = |(i, fi): (usize, &mut [f64; 3])| {
            let (a, b) = (this.offsets[i] as usize, this.offsets[i + 1] as usize);
            let mut sum = if overwrite { [0.0; 3] } else { *fi };
            for &s in &this.gather[a..b] {
                let g = read[s as usize];
                sum[0] += g[0];
                sum[1] += g[1];
                sum[2] += g[2];
            }
            *fi = sum;
        };
        if par {
            force.par_iter_mut().enumerate().for_each(gather);
        } else {
            force.iter_mut().enumerate().for_each(gather);
        }
        self.scratch = slots;
    }

    /// Cauchy stress σ = J⁻¹ P Fᵀ of every element (Voigt order, Pa), prestress included.
    pub fn cauchy_stress(&self, x: &[[f64; 3]]) -> Vec<Sym6> {
        (0..self.len())
            .map(|e| {
                let f = self.deformation_gradient(x, e);
                let (p, _) = self.piola(e, &f);
                let s = match self.strain {
                    StrainMeasure::Small => p,
                    StrainMeasure::GreenLagrange => {
                        let j = invert(&f).map(|(_, d)| d).unwrap_or(f64::NAN);
                        let mut s = [[0.0; 3]; 3];
                        for i in 0..3 {
                            for k in 0..3 {
                                s[i][k] =
                                    (p[i][0] * f[k][0] + p[i][1] * f[k][1] + p[i][2] * f[k][2]) / j;
                            }
                        }
                        s
                    }
                };
                [s[0][0], s[1][1], s[2][2], s[1][2], s[0][2], s[0][1]]
            })
            .collect()
    }

    /// Elastic strain energy Σ V₀ ψ (J); the prestress does no elastic work here.
    pub fn strain_energy(&self, x: &[[f64; 3]]) -> f64 {
        (0..self.len())
            .map(|e| {
                let f = self.deformation_gradient(x, e);
                self.volume[e] * self.piola(e, &f).1
            })
            .sum()
    }

    /// The element with the smallest Jacobian det F (the first NaN one, if any): ≤ 0 means an
    /// inverted element.
    pub fn min_jacobian(&self, x: &[[f64; 3]]) -> (usize, f64) {
        let mut worst = (0, f64::INFINITY);
        for e in 0..self.len() {
            let d = edge_matrix(x, &self.nodes[e]);
            let det = d[0][0] * (d[1][1] * d[2][2] - d[1][2] * d[2][1])
                - d[0][1] * (d[1][0] * d[2][2] - d[1][2] * d[2][0])
                + d[0][2] * (d[1][0] * d[2][1] - d[1][1] * d[2][0]);
            let j = det / (6.0 * self.volume[e]);
            if j.is_nan() {
                return (e, j);
            }
            if j < worst.1 {
                worst = (e, j);
            }
        }
        worst
    }

    /// The largest element eigenfrequency ω_max,e = √(4 λ_max(BᵀDB)/ρ) (rad/s) of each element.
    ///
    /// With lumped masses the global ω_max is bounded by the largest element ω_max (the element
    /// eigenvalue inequality; Belytschko, Liu & Moran, Nonlinear Finite Elements, §6.3), so the
    /// bound below is rigorous for the small-strain stiffness. The nonzero eigenvalues of the
    /// 12×12 BᵀDB equal those of the 6×6 Lᵀ(BBᵀ)L with D = LLᵀ.
    pub fn element_max_frequency(&self) -> Vec<f64> {
        self.element_max_frequency_with_bulk(None)
    }

    /// [`ElasticTets::element_max_frequency`] with an extra bulk stiffness per element added to λ
    /// (Pa), e.g. the undrained α²M of a pore fluid coupled explicitly.
    pub fn element_max_frequency_with_bulk(&self, extra_lambda: Option<&[f64]>) -> Vec<f64> {
        (0..self.len())
            .map(|e| {
                let [lam, g] = self.lame[e];
                let lam = lam + extra_lambda.map_or(0.0, |x| x[e]);
                let mut d = nalgebra::Matrix6::<f64>::zeros();
                for i in 0..3 {
                    for j in 0..3 {
                        d[(i, j)] = lam;
                    }
                    d[(i, i)] = lam + 2.0 * g;
                    d[(i + 3, i + 3)] = g;
                }
                // Shape-function gradients ∇N_a (a = 1..3 rows of D_m⁻¹; ∇N_0 = −Σ).
                let dinv = &self.dm_inv[e];
                let mut grads = [[0.0; 3]; 4];
                for a in 0..3 {
                    grads[a + 1] = dinv[a];
                    for k in 0..3 {
                        grads[0][k] -= dinv[a][k];
                    }
                }
                let mut bbt = nalgebra::Matrix6::<f64>::zeros();
                for gr in grads {
                    let [x, y, z] = gr;
                    let b = nalgebra::Matrix6x3::<f64>::new(
                        x, 0.0, 0.0, 0.0, y, 0.0, 0.0, 0.0, z, 0.0, z, y, z, 0.0, x, y, x, 0.0,
                    );
                    bbt += b * b.transpose();
                }
                let l = match nalgebra::Cholesky::new(d) {
                    Some(c) => c.l(),
                    None => return f64::INFINITY,
                };
                let a = l.transpose() * bbt * l;
                let lmax = a.symmetric_eigenvalues().max();
                (4.0 * lmax / self.density[e]).sqrt()
            })
            .collect()
    }

    /// The stable time step of the tetrahedra: see [`stable_time_step`].
    pub fn stable_time_step(&self, max_damping_rate: f64) -> f64 {
        let w = self.element_max_frequency().into_iter().fold(0.0, f64::max);
        stable_time_step(w, max_damping_rate)
    }
}

/// Critical step of the damped central-difference scheme for a highest frequency ω (rad/s) and a
/// mass-proportional damping rate α = c/m (1/s): Δt = (2/ω)(√(1+ξ²) − ξ), ξ = α/(2ω)
/// (Belytschko, Liu & Moran, eq. 6.2.30).
pub fn stable_time_step(omega_max: f64, damping_rate: f64) -> f64 {
    if omega_max <= 0.0 {
        return f64::INFINITY;
    }
    let xi = damping_rate / (2.0 * omega_max);
    (2.0 / omega_max) * ((1.0 + xi * xi).sqrt() - xi)
}

#[cfg(test)]
mod tests {
    use super::*;
    use hfdem_mesh::generate::{BoxSpec, box_mesh};

    fn block(strain: StrainMeasure) -> (hfdem_mesh::TetMesh, ElasticTets) {
        let mesh = box_mesh(&BoxSpec {
            cells: [3, 3, 3],
            jitter: 0.3,
            ..BoxSpec::default()
        })
        .unwrap();
        let m = Material::new(2500.0, 10e9, 0.3).unwrap();
        let t = ElasticTets::new(
            &mesh.vertices,
            &mesh.tets,
            &vec![m; mesh.tets.len()],
            strain,
            None,
        )
        .unwrap();
        (mesh, t)
    }

    fn rotate(x: &[[f64; 3]]) -> Vec<[f64; 3]> {
        let (c, s) = (0.6f64, 0.8f64); // 53.13° about z, then about x
        x.iter()
            .map(|p| {
                let q = [c * p[0] - s * p[1], s * p[0] + c * p[1], p[2]];
                [q[0], c * q[1] - s * q[2], s * q[1] + c * q[2]]
            })
            .collect()
    }

    #[test]
    fn rigid_rotation_carries_no_stress_with_green_lagrange() {
        let (mesh, mut t) = block(StrainMeasure::GreenLagrange);
        let x = rotate(&mesh.vertices);
        let mut f = vec![[0.0; 3]; x.len()];
        t.add_forces(&x, &mut f);
        let fmax = f.iter().flatten().fold(0.0f64, |a, b| a.max(b.abs()));
        // force scale E h² = 1e10 · 0.1: the rotation leaves round-off only
        assert!(fmax < 1e-6 * 10e9 * 0.1, "{fmax}");
        assert!(t.strain_energy(&x).abs() < 1e-12 * 10e9);
    }

    #[test]
    fn small_strain_is_not_rotation_invariant() {
        // The documented reason to prefer Green–Lagrange for fragments.
        let (mesh, t) = block(StrainMeasure::Small);
        let x = rotate(&mesh.vertices);
        assert!(t.strain_energy(&x) > 1.0);
    }

    #[test]
    fn uniform_strain_gives_exact_stress_and_balanced_interior_forces() {
        let (mesh, mut t) = block(StrainMeasure::Small);
        let eps = 1e-4;
        let x: Vec<[f64; 3]> = mesh
            .vertices
            .iter()
            .map(|p| [p[0] * (1.0 + eps), p[1], p[2]])
            .collect();
        let s = t.cauchy_stress(&x);
        let m = Material::new(2500.0, 10e9, 0.3).unwrap();
        for si in &s {
            assert!((si[0] - m.p_modulus() * eps).abs() < 1e-9 * m.p_modulus() * eps);
            assert!((si[1] - m.lambda() * eps).abs() < 1e-9 * m.p_modulus() * eps);
        }
        let mut f = vec![[0.0; 3]; x.len()];
        t.add_forces(&x, &mut f);
        let topo = hfdem_mesh::Topology::build(&mesh);
        let mut on_boundary = vec![false; x.len()];
        for fc in topo.boundary_faces() {
            for v in fc.vertices {
                on_boundary[v as usize] = true;
            }
        }
        let scale = m.p_modulus() * eps * 0.1;
        for (i, fi) in f.iter().enumerate() {
            if !on_boundary[i] {
                assert!(
                    fi.iter().all(|c| c.abs() < 1e-9 * scale),
                    "node {i}: {fi:?}"
                );
            }
        }
    }

    #[test]
    fn forces_are_the_gradient_of_the_strain_energy() {
        let (mesh, mut t) = block(StrainMeasure::GreenLagrange);
        let mut x: Vec<[f64; 3]> = mesh
            .vertices
            .iter()
            .map(|p| [p[0] * 1.01, p[1] - 0.02 * p[0], p[2] * 0.99])
            .collect();
        let mut f = vec![[0.0; 3]; x.len()];
        t.add_forces(&x, &mut f);
        let h = 1e-7;
        for (i, k) in [(5usize, 0usize), (17, 1), (30, 2)] {
            x[i][k] += h;
            let ep = t.strain_energy(&x);
            x[i][k] -= 2.0 * h;
            let em = t.strain_energy(&x);
            x[i][k] += h;
            let g = -(ep - em) / (2.0 * h);
            assert!(
                (g - f[i][k]).abs() < 1e-5 * f[i][k].abs().max(1e5),
                "{i},{k}: {g} vs {}",
                f[i][k]
            );
        }
    }

    #[test]
    fn element_frequency_of_a_single_tet_matches_the_full_eigenproblem_bound() {
        // For a single element, ω_max is exactly the global one: check against the
        // stability of the undamped central-difference scheme run at 0.99 and 1.05 of the limit.
        let x = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
        ];
        let m = Material::new(1000.0, 1e6, 0.25).unwrap();
        let mut t =
            ElasticTets::new(&x, &[[0, 1, 2, 3]], &[m], StrainMeasure::Small, None).unwrap();
        let dt = t.stable_time_step(0.0);
        let mass = t.lumped_mass();
        let mut run = |factor: f64| {
            let mut p = x.clone();
            p[3][2] += 1e-3;
            p[1][0] += 0.7e-3;
            let mut v = [[0.0; 3]; 4];
            let mut growth: f64 = 0.0;
            for _ in 0..20000 {
                let mut f = vec![[0.0; 3]; 4];
                t.add_forces(&p, &mut f);
                for i in 0..4 {
                    for k in 0..3 {
                        v[i][k] += factor * dt * f[i][k] / mass[i];
                        p[i][k] += factor * dt * v[i][k];
                    }
                }
                let dev = (0..4)
                    .map(|i| {
                        (0..3)
                            .map(|k| (p[i][k] - x[i][k]).abs())
                            .fold(0.0, f64::max)
                    })
                    .fold(0.0, f64::max);
                growth = growth.max(dev);
            }
            growth
        };
        assert!(run(0.99) < 0.1, "stable at 0.99");
        assert!(run(1.05) > 1.0, "unstable at 1.05: the bound is tight");
    }
}
