//! # hfdem-porous — Darcy seepage in the rock matrix
//!
//! This crate owns real 3D porous flow in the tetrahedra (docs/design.md §3.4): the pore pressure on the
//! geometric (unsplit) vertices, P1 finite elements with lumped storage, a full (anisotropic)
//! permeability tensor per element, fluid viscosity and gravity, sources, prescribed-pressure and
//! prescribed-flux boundaries, and two time integrators: explicit (forward Euler with its computed
//! stable step, subcycled over a longer step) and implicit (backward Euler with faer's sparse
//! Cholesky: symbolic factorisation once, numeric again only when the step changes). It keeps the
//! fluid mass balance (stored, injected, through the boundaries).
//!
//! It does not own the solid or the fracture flow: the Biot terms (pore pressure on the solid, the
//! volumetric strain rate as a source) and the leak-off exchange are wired by `hfdem-coupling`, which
//! passes them in as nodal sources. Verified on its own (steady P1 patch test, transient 1D
//! seepage against the series solution, explicit against implicit, mass balance, rotated
//! anisotropy) and through `cargo xtask verify` (seep-1d, thiem, aniso, and terzaghi with the Biot
//! terms that `hfdem-coupling` adds).
//!
//! Units: SI. Pressure in Pa (compression positive), permeability in m², viscosity in Pa·s, storage
//! in 1/Pa, sources in m³/s.
//!
//! ```
//! use hfdem_porous::{Medium, Seepage};
//! // one tetrahedron, isotropic, one vertex held at 1 MPa: the others rise towards it
//! let x = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
//! let medium = Medium::isotropic(1e-15, 1e-3, 1e-9).unwrap();
//! let mut s = Seepage::new(&x, &[[0, 1, 2, 3]], &[medium], None).unwrap();
//! s.set_pressure_boundary(&[0], 1e6);
//! let dt = s.stable_step();
//! for _ in 0..1000 { s.step_explicit(dt); }
//! assert!((s.pressure[3] - 1e6).abs() < 1e3);
//! ```

use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Llt, SymbolicLlt};
use faer::sparse::{SparseColMat, Triplet};

/// Errors of the seepage module.
#[derive(Debug, thiserror::Error)]
pub enum PorousError {
    #[error("invalid porous medium: {0}")]
    Medium(String),
    #[error("tetrahedron {0} has non-positive volume")]
    Degenerate(usize),
    #[error("{what} has {got} entries but the mesh has {want}")]
    Length {
        what: &'static str,
        got: usize,
        want: usize,
    },
    #[error(
        "sparse Cholesky failed: {0} (the conductance matrix must be positive definite: hold the pressure somewhere or keep a storage > 0)"
    )]
    Factor(#[source] Box<dyn std::error::Error + Send + Sync>),
}

/// Hydraulic properties of the rock and fluid in one element.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Medium {
    /// Permeability tensor k (m²), Voigt order (xx, yy, zz, yz, xz, xy).
    pub permeability: [f64; 6],
    /// Fluid viscosity μ (Pa·s).
    pub viscosity: f64,
    /// Specific storage S (1/Pa), e.g. φ/K_f + (α−φ)/K_s.
    pub storage: f64,
}

impl Medium {
    /// An isotropic medium: k (m²), μ (Pa·s), S (1/Pa).
    pub fn isotropic(k: f64, viscosity: f64, storage: f64) -> Result<Medium, PorousError> {
        Medium::anisotropic(
            [k, k, k],
            [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            viscosity,
            storage,
        )
    }

    /// An anisotropic medium with principal permeabilities `principal` (m²) along the rows of
    /// `axes` (unit, orthogonal): k = Σ k_a e_a ⊗ e_a.
    pub fn anisotropic(
        principal: [f64; 3],
        axes: [[f64; 3]; 3],
        viscosity: f64,
        storage: f64,
    ) -> Result<Medium, PorousError> {
        if principal.iter().any(|&k| !(k > 0.0 && k.is_finite())) {
            return Err(PorousError::Medium(format!(
                "permeabilities must be > 0 m², got {principal:?}"
            )));
        }
        if !(viscosity > 0.0 && viscosity.is_finite()) {
            return Err(PorousError::Medium(format!(
                "viscosity must be > 0 Pa·s, got {viscosity}"
            )));
        }
        if !(storage >= 0.0 && storage.is_finite()) {
            return Err(PorousError::Medium(format!(
                "storage must be ≥ 0 1/Pa, got {storage}"
            )));
        }
        for a in 0..3 {
            for b in 0..3 {
                let d: f64 = (0..3).map(|i| axes[a][i] * axes[b][i]).sum();
                let want = if a == b { 1.0 } else { 0.0 };
                if (d - want).abs() > 1e-9 {
                    return Err(PorousError::Medium(format!(
                        "permeability axes must be orthonormal rows, got {axes:?}"
                    )));
                }
            }
        }
        let k = |i: usize, j: usize| {
            (0..3)
                .map(|a| principal[a] * axes[a][i] * axes[a][j])
                .sum::<f64>()
        };
        Ok(Medium {
            permeability: [k(0, 0), k(1, 1), k(2, 2), k(1, 2), k(0, 2), k(0, 1)],
            viscosity,
            storage,
        })
    }
}

/// The seepage problem on a tetrahedral mesh: conductance matrix, lumped storage, state.
#[derive(Debug, serde::Serialize, serde::Deserialize)]
pub struct Seepage {
    /// Pore pressure per vertex (Pa).
    pub pressure: Vec<f64>,
    /// Nodal sources (m³/s), e.g. wells, leak-off, Biot terms; added every step.
    pub source: Vec<f64>,
    /// Lumped storage Σ_e S_e V_e/4 per vertex (m³/Pa).
    pub storage: Vec<f64>,
    /// Conductance matrix K (m³/(Pa·s)) in compressed rows: `cols[rows[i]..rows[i+1]]`, `vals`.
    rows: Vec<usize>,
    cols: Vec<u32>,
    vals: Vec<f64>,
    /// Gravity term b_i = Σ_e V_e ∇N_iᵀ (k/μ) ρ_f g (m³/s), constant.
    gravity: Vec<f64>,
    /// Prescribed pressure per vertex (NaN where free).
    fixed: Vec<f64>,
    /// Mass account (m³ of fluid at the reference density), kept by this module's own steps
    /// ([`Seepage::balance`]).
    balance: MassBalance,
    /// Fluid that entered each held vertex to keep its pressure since the caller last cleared it
    /// (m³; 0 where free): the leak-off from a fracture that holds the matrix at its pressure.
    pub held_volume: Vec<f64>,
    /// The factorised operator: a cache, rebuilt on the next implicit step after a restore.
    #[serde(skip)]
    implicit: Option<Implicit>,
    /// Reused per step (no allocation in the step).
    scratch: Vec<f64>,
}

/// The fluid mass account of a run (volumes in m³).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MassBalance {
    /// Σ S_i (p_i − p_i⁰): fluid stored by compression.
    pub stored: f64,
    /// Injected by the sources.
    pub injected: f64,
    /// Entered through the prescribed-pressure vertices (negative when leaving).
    pub boundary: f64,
    /// Of `injected`, what a coupled solid's deformation gave the pores (Biot's −α ∂ε_v/∂t V, a
    /// compaction's squeeze), booked by whoever adds that source ([`Seepage::book_from_solid`]):
    /// a consolidation without a well injects nothing but this.
    pub from_solid: f64,
}

impl MassBalance {
    /// |stored − injected − boundary| / max(|injected| + |boundary|, |stored|): 0 when conserved.
    pub fn relative_error(&self) -> f64 {
        let scale = (self.injected.abs() + self.boundary.abs()).max(self.stored.abs());
        if scale == 0.0 {
            0.0
        } else {
            (self.stored - self.injected - self.boundary).abs() / scale
        }
    }
}

/// The factorised implicit operator for one step size.
struct Implicit {
    dt: f64,
    /// free vertex → row of the reduced system (u32::MAX for prescribed ones)
    map: Vec<u32>,
    llt: Llt<usize, f64>,
    /// The right-hand side, reused.
    rhs: faer::Mat<f64>,
}

impl std::fmt::Debug for Implicit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Implicit")
            .field("dt", &self.dt)
            .field(
                "unknowns",
                &self.map.iter().filter(|&&m| m != u32::MAX).count(),
            )
            .finish()
    }
}

/// Shape-function gradients ∇N_a of a tetrahedron and its volume.
fn gradients(x: [[f64; 3]; 4]) -> Option<([[f64; 3]; 4], f64)> {
    let e = |a: usize| [x[a][0] - x[0][0], x[a][1] - x[0][1], x[a][2] - x[0][2]];
    let (a, b, c) = (e(1), e(2), e(3));
    use hfdem_geom::cross;
    let bc = cross(b, c);
    let det = a[0] * bc[0] + a[1] * bc[1] + a[2] * bc[2];
    if det.is_nan() || det <= 0.0 {
        return None;
    }
    // rows of the inverse edge matrix are ∇N_1..3
    let g1 = bc.map(|v| v / det);
    let g2 = cross(c, a).map(|v| v / det);
    let g3 = cross(a, b).map(|v| v / det);
    let g0 = [
        -(g1[0] + g2[0] + g3[0]),
        -(g1[1] + g2[1] + g3[1]),
        -(g1[2] + g2[2] + g3[2]),
    ];
    Some(([g0, g1, g2, g3], det / 6.0))
}

impl Seepage {
    /// Whether the per-vertex arrays agree and the conductance's rows and columns name only its
    /// vertices: what a solver read back (a checkpoint) must satisfy before a step.
    pub fn check_sizes(&self, vertices: usize) -> Result<(), String> {
        let n = self.pressure.len();
        let lens = [
            self.source.len(),
            self.storage.len(),
            self.gravity.len(),
            self.fixed.len(),
            self.held_volume.len(),
        ];
        if n != vertices || lens.iter().any(|&l| l != n) {
            return Err(format!(
                "the seepage arrays have {n} and {lens:?} entries for {vertices} vertices"
            ));
        }
        let monotone = self.rows.windows(2).all(|w| w[0] <= w[1]);
        if self.rows.len() != n + 1
            || !monotone
            || self.rows.last().is_none_or(|&r| r != self.cols.len())
            || self.vals.len() != self.cols.len()
            || self.cols.iter().any(|&c| c as usize >= n)
        {
            return Err("the conductance's compressed rows do not fit the vertices".into());
        }
        Ok(())
    }

    /// Assembles K_ij = Σ_e V_e ∇N_iᵀ (k/μ) ∇N_j and the lumped storage; `gravity` is ρ_f g
    /// (N/m³ as a vector), or none.
    pub fn new(
        vertices: &[[f64; 3]],
        tets: &[[u32; 4]],
        media: &[Medium],
        gravity: Option<[f64; 3]>,
    ) -> Result<Seepage, PorousError> {
        if media.len() != tets.len() {
            return Err(PorousError::Length {
                what: "media",
                got: media.len(),
                want: tets.len(),
            });
        }
        let n = vertices.len();
        let mut entries: Vec<(u32, u32, f64)> = Vec::with_capacity(tets.len() * 16);
        let mut storage = vec![0.0; n];
        let mut grav = vec![0.0; n];
        for (e, (t, m)) in tets.iter().zip(media).enumerate() {
            let x = t.map(|i| vertices[i as usize]);
            let (g, v) = gradients(x).ok_or(PorousError::Degenerate(e))?;
            let k = m.permeability;
            let kt = [[k[0], k[5], k[4]], [k[5], k[1], k[3]], [k[4], k[3], k[2]]];
            let kg: [[f64; 3]; 4] = std::array::from_fn(|a| {
                std::array::from_fn(|i| {
                    (0..3).map(|j| kt[i][j] * g[a][j]).sum::<f64>() / m.viscosity
                })
            });
            for a in 0..4 {
                for b in 0..4 {
                    let kab = v * (0..3).map(|i| kg[a][i] * g[b][i]).sum::<f64>();
                    entries.push((t[a], t[b], kab));
                }
                storage[t[a] as usize] += 0.25 * m.storage * v;
                if let Some(rg) = gravity {
                    grav[t[a] as usize] += v * (0..3).map(|i| kg[a][i] * rg[i]).sum::<f64>();
                }
            }
        }
        entries.sort_unstable_by_key(|&(i, j, _)| (i, j));
        let mut rows = vec![0usize; n + 1];
        let mut cols = Vec::new();
        let mut vals: Vec<f64> = Vec::new();
        let mut last = (u32::MAX, u32::MAX);
        for (i, j, v) in entries {
            if (i, j) == last {
                if let Some(x) = vals.last_mut() {
                    *x += v;
                }
            } else {
                cols.push(j);
                vals.push(v);
                rows[i as usize + 1] = cols.len();
                last = (i, j);
            }
        }
        for i in 0..n {
            rows[i + 1] = rows[i + 1].max(rows[i]);
        }
        Ok(Seepage {
            pressure: vec![0.0; n],
            source: vec![0.0; n],
            storage,
            rows,
            cols,
            vals,
            gravity: grav,
            fixed: vec![f64::NAN; n],
            balance: MassBalance::default(),
            held_volume: vec![0.0; n],
            implicit: None,
            scratch: vec![0.0; n],
        })
    }

    /// Number of vertices.
    pub fn len(&self) -> usize {
        self.pressure.len()
    }

    /// Whether there are no vertices.
    pub fn is_empty(&self) -> bool {
        self.pressure.is_empty()
    }

    /// Holds `vertices` at pressure `value` (Pa) and sets them to it now. Changing the value of
    /// vertices already held keeps the implicit factor; holding new ones refactors. The fluid the
    /// vertex's own storage takes to reach the value, S_i Δp, enters through it: it is counted as
    /// stored, as boundary inflow and in [`Seepage::held_volume`].
    pub fn set_pressure_boundary(&mut self, vertices: &[u32], value: f64) {
        for &v in vertices {
            let i = v as usize;
            if self.fixed[i].is_nan() {
                self.implicit = None; // the set of unknowns changed
            }
            let dv = self.storage[i] * (value - self.pressure[i]);
            self.balance.stored += dv;
            self.balance.boundary += dv;
            self.held_volume[i] += dv;
            self.fixed[i] = value;
            self.pressure[i] = value;
        }
    }

    /// Frees `vertices` held by [`Seepage::set_pressure_boundary`] (they keep their pressure as
    /// the initial value of the free problem).
    pub fn release_pressure_boundary(&mut self, vertices: &[u32]) {
        for &v in vertices {
            if !self.fixed[v as usize].is_nan() {
                self.implicit = None;
                self.fixed[v as usize] = f64::NAN;
                self.held_volume[v as usize] = 0.0;
            }
        }
    }

    /// Whether vertex `v` is held at a pressure.
    pub fn is_held(&self, v: u32) -> bool {
        !self.fixed[v as usize].is_nan()
    }

    /// The fluid account so far.
    pub fn balance(&self) -> MassBalance {
        self.balance
    }

    /// Books `volume` (m³) of the sources a step just applied as the solid's (see
    /// [`MassBalance::from_solid`]); the account's sums are unchanged.
    pub fn book_from_solid(&mut self, volume: f64) {
        self.balance.from_solid += volume;
    }

    /// Lowers held vertex `v`'s pressure by `dp` (Pa) and books the fluid its storage gives back
    /// (S_v dp) as having left through the hold: what a caller that moves a held vertex's inflow
    /// elsewhere returns.
    pub fn lower_held(&mut self, v: usize, dp: f64) {
        let kept = self.storage[v] * dp;
        self.pressure[v] -= dp;
        self.balance.stored -= kept;
        self.balance.boundary -= kept;
    }

    /// Starts counting afresh what enters held vertex `v` ([`Seepage::held_volume`]).
    pub fn clear_held_volume(&mut self, v: usize) {
        self.held_volume[v] = 0.0;
    }

    /// Adds a prescribed inflow `flux` (m/s, positive into the body) on outward triangles `faces`
    /// of `vertices` to the nodal sources (a third of each face's inflow to each of its vertices).
    pub fn add_flux_boundary(&mut self, vertices: &[[f64; 3]], faces: &[[u32; 3]], flux: f64) {
        for f in faces {
            let p = f.map(|i| vertices[i as usize]);
            let c = hfdem_geom::area_vector(p[0], p[1], p[2]);
            let area = 0.5 * (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
            for &i in f {
                self.source[i as usize] += flux * area / 3.0;
            }
        }
    }

    /// (K p)_i.
    #[inline]
    fn kp(&self, i: usize, p: &[f64]) -> f64 {
        (self.rows[i]..self.rows[i + 1])
            .map(|k| self.vals[k] * p[self.cols[k] as usize])
            .sum()
    }

    /// The explicit stable step: min over free vertices of S_i / Σ_j |K_ij| (s). Within it the
    /// update is a convex combination (no overshoot, positivity kept); the stability limit proper
    /// is twice this.
    pub fn stable_step(&self) -> f64 {
        let mut dt = f64::INFINITY;
        for i in 0..self.len() {
            if !self.fixed[i].is_nan() {
                continue;
            }
            let sum: f64 = (self.rows[i]..self.rows[i + 1])
                .map(|k| self.vals[k].abs())
                .sum();
            if sum > 0.0 {
                dt = dt.min(self.storage[i] / sum);
            }
        }
        dt
    }

    /// One forward-Euler step of S ṗ = q + b − K p: p += dt/S (q + b − K p) on free vertices.
    /// `dt` must not exceed [`Seepage::stable_step`]; see [`Seepage::advance_explicit`] for
    /// subcycling.
    pub fn step_explicit(&mut self, dt: f64) {
        let n = self.len();
        let mut next = std::mem::take(&mut self.scratch);
        next.copy_from_slice(&self.pressure);
        let mut stored = 0.0;
        let mut boundary = 0.0;
        for i in 0..n {
            let r = self.source[i] + self.gravity[i] - self.kp(i, &self.pressure);
            if self.fixed[i].is_nan() {
                next[i] += dt * r / self.storage[i];
                stored += self.storage[i] * (next[i] - self.pressure[i]);
            } else {
                // what enters through a held vertex to keep its pressure: −r (per unit time)
                boundary -= dt * r;
                self.held_volume[i] -= dt * r;
            }
        }
        self.balance.stored += stored;
        // every source counts as injected, a held vertex's too: its boundary inflow above is
        // net of it
        self.balance.injected += dt * self.source.iter().sum::<f64>();
        self.balance.boundary += boundary;
        self.scratch = std::mem::replace(&mut self.pressure, next);
    }

    /// Advances by `dt` in explicit substeps of at most `factor` × the stable step (0 < factor ≤ 1).
    /// Returns the number of substeps.
    pub fn advance_explicit(&mut self, dt: f64, factor: f64) -> usize {
        let h = factor.clamp(f64::MIN_POSITIVE, 1.0) * self.stable_step();
        let n = (dt / h).ceil().max(1.0) as usize;
        for _ in 0..n {
            self.step_explicit(dt / n as f64);
        }
        n
    }

    /// One backward-Euler step of S ṗ = q + b − K p: (S/dt + K) p⁺ = S/dt p + q + b on the free
    /// vertices, the held ones moved to the right-hand side. The sparse Cholesky factor is kept and
    /// reused while `dt` and the held vertices stay the same.
    pub fn step_implicit(&mut self, dt: f64) -> Result<(), PorousError> {
        let n = self.len();
        if self.implicit.as_ref().is_none_or(|im| im.dt != dt) {
            self.implicit = Some(self.factor(dt)?);
        }
        let Some(mut im) = self.implicit.take() else {
            return Err(PorousError::Factor("no factor was made".into()));
        };
        let rhs = &mut im.rhs;
        for i in 0..n {
            let r = im.map[i];
            if r == u32::MAX {
                continue;
            }
            let mut b = self.storage[i] / dt * self.pressure[i] + self.source[i] + self.gravity[i];
            for k in self.rows[i]..self.rows[i + 1] {
                let j = self.cols[k] as usize;
                if im.map[j] == u32::MAX {
                    b -= self.vals[k] * self.fixed[j];
                }
            }
            rhs[(r as usize, 0)] = b;
        }
        im.llt.solve_in_place(rhs.as_mut());
        let mut old = std::mem::take(&mut self.scratch);
        old.copy_from_slice(&self.pressure);
        for i in 0..n {
            if im.map[i] != u32::MAX {
                self.pressure[i] = rhs[(im.map[i] as usize, 0)];
            }
        }
        // mass account with the new pressures
        let mut boundary = 0.0;
        for i in 0..n {
            if im.map[i] == u32::MAX {
                let r = self.source[i] + self.gravity[i] - self.kp(i, &self.pressure);
                boundary -= dt * r;
                self.held_volume[i] -= dt * r;
            }
        }
        self.balance.stored += (0..n)
            .filter(|&i| im.map[i] != u32::MAX)
            .map(|i| self.storage[i] * (self.pressure[i] - old[i]))
            .sum::<f64>();
        self.balance.injected += dt * self.source.iter().sum::<f64>();
        self.balance.boundary += boundary;
        self.scratch = old;
        self.implicit = Some(im);
        Ok(())
    }

    /// Factorises the implicit operator for step `dt` now (so that a later failure cannot surprise
    /// a run in progress).
    pub fn prefactor(&mut self, dt: f64) -> Result<(), PorousError> {
        self.implicit = Some(self.factor(dt)?);
        Ok(())
    }

    /// Symbolic and numeric Cholesky of S/dt + K on the free vertices.
    fn factor(&self, dt: f64) -> Result<Implicit, PorousError> {
        let n = self.len();
        let mut map = vec![u32::MAX; n];
        let mut m = 0u32;
        for i in 0..n {
            if self.fixed[i].is_nan() {
                map[i] = m;
                m += 1;
            }
        }
        let mut trip = Vec::with_capacity(self.vals.len());
        for i in 0..n {
            let r = map[i];
            if r == u32::MAX {
                continue;
            }
            for k in self.rows[i]..self.rows[i + 1] {
                let j = self.cols[k] as usize;
                let c = map[j];
                // the lower triangle is enough for the factorisation
                if c != u32::MAX && c <= r {
                    let v = self.vals[k] + if i == j { self.storage[i] / dt } else { 0.0 };
                    trip.push(Triplet::new(r as usize, c as usize, v));
                }
            }
        }
        let a = SparseColMat::<usize, f64>::try_new_from_triplets(m as usize, m as usize, &trip)
            .map_err(|e| PorousError::Factor(Box::new(e)))?;
        let symbolic = SymbolicLlt::try_new(a.symbolic(), faer::Side::Lower)
            .map_err(|e| PorousError::Factor(Box::new(e)))?;
        let llt = Llt::try_new_with_symbolic(symbolic, a.as_ref(), faer::Side::Lower)
            .map_err(|e| PorousError::Factor(Box::new(e)))?;
        Ok(Implicit {
            dt,
            map,
            llt,
            rhs: faer::Mat::zeros(m as usize, 1),
        })
    }

    /// Darcy velocity q = −(k/μ)(∇p − ρ_f g) per tetrahedron (m/s).
    pub fn darcy_velocity(
        &self,
        vertices: &[[f64; 3]],
        tets: &[[u32; 4]],
        media: &[Medium],
        gravity: Option<[f64; 3]>,
    ) -> Vec<[f64; 3]> {
        tets.iter()
            .zip(media)
            .map(|(t, m)| {
                let x = t.map(|i| vertices[i as usize]);
                let Some((g, _)) = gradients(x) else {
                    return [f64::NAN; 3];
                };
                let mut grad = [0.0; 3];
                for a in 0..4 {
                    for i in 0..3 {
                        grad[i] += g[a][i] * self.pressure[t[a] as usize];
                    }
                }
                let rg = gravity.unwrap_or([0.0; 3]);
                let d = [grad[0] - rg[0], grad[1] - rg[1], grad[2] - rg[2]];
                let k = m.permeability;
                let kt = [[k[0], k[5], k[4]], [k[5], k[1], k[3]], [k[4], k[3], k[2]]];
                std::array::from_fn(|i| -(0..3).map(|j| kt[i][j] * d[j]).sum::<f64>() / m.viscosity)
            })
            .collect()
    }
}
