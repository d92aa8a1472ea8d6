//! # hfdem-fracflow — cubic-law flow in the fracture network
//!
//! This crate owns fluid flow in the fracture network (docs/design.md §3.5): the network of fracture faces
//! (broken and pre-existing joints) as it grows, the hydraulic aperture a = clamp(a₀ + s, a_min,
//! a_max) with s the faces' separation (given by the caller), the cubic law q = −(a³/12μ)∇p with P1
//! (linear) pressure on the fracture vertices and a constant transmissivity per triangle,
//! compressible storage (bulk modulus K_f) together with the volume change of the opening, fluid
//! lag (new faces are dry; a partly filled vertex carries the cavitation pressure and a saturation
//! until it is full), rate- or pressure-controlled injection, an exchange sink for leak-off, and
//! the fluid mass balance. Two integrators: explicit (forward Euler with its computed stable step,
//! subcycled) and implicit (backward Euler with an active set for the filled vertices, sparse
//! Cholesky from faer).
//!
//! It does not own the solid, the joints or the matrix flow: `hfdem-coupling` tells it which joint
//! faces belong to the network and their current geometry ([`FaceGeometry`]), reads the pressures
//! back to load the crack faces, and moves leak-off to and from `hfdem-porous`.
//!
//! Main types: [`FractureFlow`] (network and state), [`FlowParams`], [`FaceGeometry`],
//! [`FlowBalance`].
//!
//! The state is the fluid volume v_i of each degree of freedom (at the reference density,
//! linearised: ρ = ρ₀(1 + p/K_f)), so mass is conserved to round-off by construction:
//! - full (v ≥ V(1 + p_c/K_f)): p = K_f (v/V − 1), saturation 1;
//! - partly filled: p = p_c (the cavitation pressure), saturation v / (V(1 + p_c/K_f)).
//!
//! A degree of freedom is a mesh vertex, or a cavity: several vertices lumped into one pressure with
//! an extra volume (a borehole section). Units: SI (Pa, m, m³/s, Pa·s).
//!
//! ```
//! use hfdem_fracflow::{FaceGeometry, FlowParams, FractureFlow};
//! // one square of two triangles, a = 0.1 mm, held at 1 MPa on the left and 0 on the right
//! let x = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]];
//! let mut flow = FractureFlow::new(FlowParams::water()).unwrap();
//! for (tag, t) in [[0u32, 1, 2], [0, 2, 3]].iter().enumerate() {
//!     let g = FaceGeometry { corners: t.map(|v| x[v as usize]), aperture: [1e-4; 3], pressed: [0.0; 3] };
//!     flow.add_face(tag as u32, *t, g);
//! }
//! flow.fill(0.0);
//! flow.hold(&[0, 3], 1e6);
//! flow.hold(&[1, 2], 0.0);
//! flow.step_implicit(1.0).unwrap();
//! // cubic law: Q = a³/(12 μ) Δp/L · W
//! let q = 1e-12 / (12.0 * 1e-3) * 1e6;
//! assert!((flow.held_inflow(&[0, 3]) - q).abs() < 1e-9 * q);
//! ```

use std::collections::HashMap;

mod explicit;
mod geometry;
mod implicit;

use geometry::in_plane_gradient;

/// Errors of the fracture-flow module.
#[derive(Debug, thiserror::Error)]
pub enum FlowError {
    #[error("invalid fracture-flow parameter: {0}")]
    Params(String),
    #[error(
        "sparse Cholesky of the fracture-flow system failed: {0} (every degree of freedom needs a volume > 0: keep a_min > 0)"
    )]
    Factor(#[source] Box<dyn std::error::Error + Send + Sync>),
}

/// Fluid and aperture parameters of the fracture flow.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FlowParams {
    /// Dynamic viscosity μ (Pa·s).
    pub viscosity: f64,
    /// Fluid bulk modulus K_f (Pa).
    pub bulk_modulus: f64,
    /// Smallest hydraulic aperture a_min (m): closed faces keep this aperture (and storage).
    pub aperture_min: f64,
    /// Largest hydraulic aperture a_max (m).
    pub aperture_max: f64,
    /// Cavitation pressure p_c (Pa): the pressure never falls below it; a partly filled vertex
    /// carries it.
    pub cavitation: f64,
}

impl FlowParams {
    /// Water at 20 °C (μ = 1 mPa·s, K_f = 2.2 GPa), a_min = 1 µm, a_max = 10 mm, p_c = 0.
    pub fn water() -> FlowParams {
        FlowParams {
            viscosity: 1e-3,
            bulk_modulus: 2.2e9,
            aperture_min: 1e-6,
            aperture_max: 1e-2,
            cavitation: 0.0,
        }
    }

    fn validate(&self) -> Result<(), FlowError> {
        let pos = |v: f64| v > 0.0 && v.is_finite();
        if !pos(self.viscosity) {
            return Err(FlowError::Params(format!(
                "viscosity {} Pa·s must be > 0",
                self.viscosity
            )));
        }
        if !pos(self.bulk_modulus) {
            return Err(FlowError::Params(format!(
                "fluid bulk modulus {} Pa must be > 0",
                self.bulk_modulus
            )));
        }
        if !pos(self.aperture_min)
            || self.aperture_max.is_nan()
            || self.aperture_max < self.aperture_min
        {
            return Err(FlowError::Params(format!(
                "apertures need 0 < a_min ({}) ≤ a_max ({}) m",
                self.aperture_min, self.aperture_max
            )));
        }
        if !self.cavitation.is_finite() || self.cavitation <= -self.bulk_modulus {
            return Err(FlowError::Params(format!(
                "cavitation pressure {} Pa must be finite and above −K_f",
                self.cavitation
            )));
        }
        Ok(())
    }

    /// Hydraulic aperture clamp(a, a_min, a_max).
    pub fn clamp(&self, a: f64) -> f64 {
        a.clamp(self.aperture_min, self.aperture_max)
    }
}

/// The current geometry of one network face: the corners of the joint's mid-surface (m), the
/// mechanical aperture at each corner (m, before clamping: a₀ plus the faces' opening past their
/// contact, ≥ a₀) and how far pressed faces have closed it (m, ≤ 0; the signed separation's
/// negative part, `hfdem_joint::JointSet::separation`).
///
/// The storage takes the aperture closed by `pressed`, the conductance does not: the fluid's
/// volume must answer every motion of the faces its pressure does work on (else the coupling
/// makes energy), while a conductance ∝ a³ taken from the penalty's overlap would make the flow
/// in a closed fracture depend on a numerical parameter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FaceGeometry {
    pub corners: [[f64; 3]; 3],
    pub aperture: [f64; 3],
    pub pressed: [f64; 3],
}

/// One triangle of the network.
#[derive(Clone, Copy, Debug, serde::Serialize, serde::Deserialize)]
struct Face {
    /// The caller's tag (the joint index).
    tag: u32,
    /// The mesh vertices of the corners, in the caller's order.
    vertices: [u32; 3],
    dof: [u32; 3],
    area: f64,
    /// Clamped aperture at each corner (m), for storage: the pressed faces' closure counted.
    aperture: [f64; 3],
    /// Hydraulic aperture of the face (m): clamp of the mean corner aperture.
    hydraulic: f64,
    /// Transmissibilities of the edges (0,1), (1,2), (2,0) (m³/(Pa·s)): the flow from b to a is
    /// t_ab (p_b − p_a). P1: t_ab = −c e_a·e_b/(4A) with c = a³/12μ and e_a the edge opposite a.
    trans: [f64; 3],
}

const PAIRS: [(usize, usize); 3] = [(0, 1), (1, 2), (2, 0)];

impl Face {
    /// The volume of the face attached to its corner `k`: ∫ N_k w dA = A (2w_k + w_l + w_m)/12
    /// for the linear aperture w (the consistent volume, whose gradient with respect to the
    /// corner openings is the consistent nodal force of a linear pressure: the pressure forces on
    /// the crack faces then do exactly the work p dV, and the coupling conserves energy).
    fn share(&self, k: usize) -> f64 {
        let w = self.aperture;
        self.area / 12.0 * (2.0 * w[k] + w[(k + 1) % 3] + w[(k + 2) % 3])
    }
}

/// The fluid account of the network (m³ at the reference density).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FlowBalance {
    /// Σ v: the fluid in the network now.
    pub stored: f64,
    /// Σ v at the start (the initial fill).
    pub initial: f64,
    /// Injected by rate-controlled sources.
    pub injected: f64,
    /// Entered through pressure-held degrees of freedom (negative when leaving).
    pub held: f64,
    /// Left into the matrix (leak-off, exchange and withdrawn).
    pub leaked: f64,
}

impl FlowBalance {
    /// |stored − initial − injected − held + leaked| / the largest of the terms: 0 when conserved.
    pub fn relative_error(&self) -> f64 {
        let scale = self
            .stored
            .abs()
            .max(self.initial.abs())
            .max(self.injected.abs() + self.held.abs() + self.leaked.abs());
        if scale == 0.0 {
            0.0
        } else {
            (self.stored - self.initial - self.injected - self.held + self.leaked).abs() / scale
        }
    }
}

/// The fracture network and its fluid.
#[derive(Debug, serde::Serialize, serde::Deserialize)]
pub struct FractureFlow {
    pub params: FlowParams,
    faces: Vec<Face>,
    /// Mesh vertex → degree of freedom.
    dof_of_vertex: HashMap<u32, u32>,
    /// The first mesh vertex of each degree of freedom (for output).
    pub dof_vertex: Vec<u32>,
    /// Extra volume of each degree of freedom (a cavity; m³), 0 for plain vertices.
    cavity: Vec<f64>,
    /// Fracture volume per degree of freedom now and at the start of the step (m³).
    volume: Vec<f64>,
    volume_old: Vec<f64>,
    /// Scratch: the end-of-step volumes while an explicit advance interpolates.
    volume_end: Vec<f64>,
    /// Fluid volume per degree of freedom (m³ at the reference density).
    fluid: Vec<f64>,
    /// Bulk modulus of the fluid at each degree of freedom (Pa): K_f, or less where the caller
    /// scales it down (a fluid-compressibility scaling for a stable explicit coupling).
    bulk: Vec<f64>,
    /// Pressure per degree of freedom (Pa).
    pub pressure: Vec<f64>,
    /// Held pressure per degree of freedom (NaN where free).
    held: Vec<f64>,
    /// Rate-controlled injection per degree of freedom (m³/s): set through
    /// [`FractureFlow::clear_sources`] and [`FractureFlow::add_source`].
    source: Vec<f64>,
    /// Leak-off exchange: conductance G_i (m³/(Pa·s)) to a matrix at pressure `matrix_pressure`
    /// ([`FractureFlow::set_exchange`]).
    exchange: Vec<f64>,
    matrix_pressure: Vec<f64>,
    /// What left each degree of freedom through the exchange in the last step (m³).
    pub exchanged: Vec<f64>,
    /// What entered each held degree of freedom in the last step (m³).
    held_last: Vec<f64>,
    /// The fluid account, kept by this module's own steps ([`FractureFlow::balance`]).
    balance: FlowBalance,
    /// Active-set iterations of the last implicit step.
    pub last_iterations: usize,
    /// Most active-set iterations an implicit step takes ([`FractureFlow::set_active_set_limit`]).
    #[serde(default = "default_active_set_limit")]
    active_set_limit: usize,
    /// Implicit steps whose filled set still changed at the limit: their pressures are those of
    /// the last iteration, a reported approximation ([`FractureFlow::unsettled_steps`]).
    #[serde(default)]
    unsettled_steps: u64,
    /// Substeps of the last explicit advance.
    pub last_substeps: usize,
    /// The length of the last step (s).
    pub last_dt: f64,
    scratch: Vec<f64>,
}

/// The default limit of the implicit step's active-set iterations.
pub const ACTIVE_SET_LIMIT: usize = 50;

fn default_active_set_limit() -> usize {
    ACTIVE_SET_LIMIT
}

impl FractureFlow {
    /// An empty network.
    pub fn new(params: FlowParams) -> Result<FractureFlow, FlowError> {
        params.validate()?;
        Ok(FractureFlow {
            params,
            faces: Vec::new(),
            dof_of_vertex: HashMap::new(),
            dof_vertex: Vec::new(),
            cavity: Vec::new(),
            volume: Vec::new(),
            volume_old: Vec::new(),
            volume_end: Vec::new(),
            fluid: Vec::new(),
            bulk: Vec::new(),
            pressure: Vec::new(),
            held: Vec::new(),
            source: Vec::new(),
            exchange: Vec::new(),
            matrix_pressure: Vec::new(),
            exchanged: Vec::new(),
            held_last: Vec::new(),
            balance: FlowBalance::default(),
            last_iterations: 0,
            active_set_limit: ACTIVE_SET_LIMIT,
            unsettled_steps: 0,
            last_substeps: 0,
            last_dt: f64::NAN,
            scratch: Vec::new(),
        })
    }

    /// Whether the per-degree-of-freedom arrays agree and the faces name only existing degrees
    /// of freedom: what a network read back (a checkpoint) must satisfy before a step.
    pub fn check_sizes(&self) -> Result<(), String> {
        let n = self.dof_vertex.len();
        let lens = [
            self.cavity.len(),
            self.volume.len(),
            self.volume_old.len(),
            self.fluid.len(),
            self.bulk.len(),
            self.pressure.len(),
            self.held.len(),
            self.source.len(),
            self.exchange.len(),
            self.matrix_pressure.len(),
            self.exchanged.len(),
            self.held_last.len(),
        ];
        // (`volume_end` is empty until an explicit advance has set it)
        let end = self.volume_end.len();
        if lens.iter().any(|&l| l != n) || !(end == 0 || end == n) {
            return Err(format!(
                "the network's arrays have {lens:?} and {end} entries for {n} degrees of freedom"
            ));
        }
        if self
            .faces
            .iter()
            .any(|f| f.dof.iter().any(|&d| d as usize >= n))
        {
            return Err("a network face names a degree of freedom that does not exist".into());
        }
        if self.dof_of_vertex.values().any(|&d| d as usize >= n) {
            return Err("a vertex maps to a degree of freedom that does not exist".into());
        }
        Ok(())
    }

    /// Sets the most active-set iterations of an implicit step (at least 1; default
    /// [`ACTIVE_SET_LIMIT`]).
    pub fn set_active_set_limit(&mut self, n: usize) {
        self.active_set_limit = n.max(1);
    }

    /// Implicit steps that ended with the filled set still changing (see
    /// [`FractureFlow::step_implicit`]).
    pub fn unsettled_steps(&self) -> u64 {
        self.unsettled_steps
    }

    fn push_dof(&mut self, vertex: u32, cavity: f64) -> u32 {
        let d = self.dof_vertex.len() as u32;
        self.dof_vertex.push(vertex);
        self.cavity.push(cavity);
        self.volume.push(cavity);
        self.volume_old.push(cavity);
        self.fluid.push(0.0);
        self.bulk.push(self.params.bulk_modulus);
        self.pressure.push(self.params.cavitation);
        self.held.push(f64::NAN);
        self.source.push(0.0);
        self.exchange.push(0.0);
        self.matrix_pressure.push(0.0);
        self.exchanged.push(0.0);
        self.held_last.push(0.0);
        self.scratch.push(0.0);
        d
    }

    /// The degree of freedom of `vertex`, made (dry) when it has none.
    fn dof_or_new(&mut self, vertex: u32) -> u32 {
        if let Some(&d) = self.dof_of_vertex.get(&vertex) {
            return d;
        }
        let d = self.push_dof(vertex, 0.0);
        self.dof_of_vertex.insert(vertex, d);
        d
    }

    /// Lumps `vertices` into one degree of freedom with an extra `volume` (m³; a borehole section
    /// or an injection cavity) and returns it. Vertices already in the network keep their own.
    pub fn add_cavity(&mut self, vertices: &[u32], volume: f64) -> u32 {
        let d = self.push_dof(vertices.first().copied().unwrap_or(u32::MAX), volume);
        for &v in vertices {
            self.dof_of_vertex.entry(v).or_insert(d);
        }
        d
    }

    /// Adds face `tag` with mesh `vertices` and its geometry to the network. Vertices new to the
    /// network join dry (no fluid: fluid lag); the face's volume is added to its vertices now.
    pub fn add_face(&mut self, tag: u32, vertices: [u32; 3], geometry: FaceGeometry) {
        let dof = vertices.map(|v| self.dof_or_new(v));
        let mut face = Face {
            tag,
            vertices,
            dof,
            area: 0.0,
            aperture: [0.0; 3],
            hydraulic: 0.0,
            trans: [0.0; 3],
        };
        self.shape_face(&mut face, &geometry);
        for k in 0..3 {
            let dv = face.share(k);
            self.volume[dof[k] as usize] += dv;
            self.volume_old[dof[k] as usize] += dv;
        }
        self.faces.push(face);
        // only this face's corners changed volume
        for d in dof {
            let i = d as usize;
            if self.held[i].is_nan() {
                self.pressure[i] = self.pressure_of(i, self.fluid[i], self.volume[i]);
            }
        }
    }

    /// Number of degrees of freedom.
    pub fn len(&self) -> usize {
        self.dof_vertex.len()
    }

    /// Whether the network has no degree of freedom.
    pub fn is_empty(&self) -> bool {
        self.dof_vertex.is_empty()
    }

    /// Number of faces.
    pub fn face_count(&self) -> usize {
        self.faces.len()
    }

    /// The degree of freedom of mesh vertex `v`, if it is in the network.
    pub fn dof(&self, v: u32) -> Option<u32> {
        self.dof_of_vertex.get(&v).copied()
    }

    /// The tags (joint indices) of the faces, in network order.
    pub fn face_tags(&self) -> impl Iterator<Item = u32> + '_ {
        self.faces.iter().map(|f| f.tag)
    }

    /// Fills every degree of freedom with fluid at pressure `p` (Pa): the initial state of a
    /// pre-existing, saturated network.
    pub fn fill(&mut self, p: f64) {
        let p = p.max(self.params.cavitation);
        for i in 0..self.len() {
            self.fluid[i] = self.fluid_at(i, p, self.volume[i]);
        }
        self.refresh_pressure();
        self.balance.initial = self.fluid.iter().sum();
        self.balance.stored = self.balance.initial;
    }

    /// Holds the degrees of freedom of mesh `vertices` at pressure `p` (Pa); vertices not in the
    /// network are ignored. Returns how many were held.
    pub fn hold(&mut self, vertices: &[u32], p: f64) -> usize {
        let mut n = 0;
        for v in vertices {
            if let Some(&d) = self.dof_of_vertex.get(v) {
                self.held[d as usize] = p;
                n += 1;
            }
        }
        self.settle_held();
        n
    }

    /// Holds degree of freedom `d` at `p` (Pa).
    pub fn hold_dof(&mut self, d: u32, p: f64) {
        self.held[d as usize] = p;
        self.settle_held();
    }

    /// Releases every held degree of freedom.
    pub fn release_all(&mut self) {
        self.held.iter_mut().for_each(|h| *h = f64::NAN);
    }

    /// Whether degree of freedom `d` is held.
    pub fn is_held(&self, d: u32) -> bool {
        !self.held[d as usize].is_nan()
    }

    /// The volume held degrees of freedom of `vertices` took in over the last step, as a rate over
    /// the step that produced it: Σ inflow (m³/s) — see [`FractureFlow::last_dt`].
    pub fn held_inflow(&self, vertices: &[u32]) -> f64 {
        let mut seen: Vec<u32> = vertices.iter().filter_map(|v| self.dof(*v)).collect();
        seen.sort_unstable();
        seen.dedup();
        seen.iter()
            .map(|&d| self.held_last[d as usize])
            .sum::<f64>()
            / self.last_dt
    }

    /// Brings held degrees of freedom to their pressure now (the fluid that takes counts as entered
    /// through them).
    fn settle_held(&mut self) {
        for i in 0..self.len() {
            let h = self.held[i];
            if h.is_nan() {
                continue;
            }
            let target = self.fluid_at(i, h, self.volume[i]);
            self.balance.held += target - self.fluid[i];
            self.fluid[i] = target;
            self.pressure[i] = h;
        }
        self.balance.stored = self.fluid.iter().sum();
    }

    /// Pressure of degree of freedom `i` holding fluid volume `v` in fracture volume `vol`.
    #[inline]
    fn pressure_of(&self, i: usize, v: f64, vol: f64) -> f64 {
        let pc = self.params.cavitation;
        if vol <= 0.0 {
            return pc;
        }
        if v >= self.fluid_at(i, pc, vol) {
            self.bulk[i] * (v / vol - 1.0)
        } else {
            pc
        }
    }

    /// The fluid volume of degree of freedom `i` at pressure `p` in fracture volume `vol`:
    /// v = V (1 + p/K_i), the linearised state.
    #[inline]
    fn fluid_at(&self, i: usize, p: f64, vol: f64) -> f64 {
        vol * (1.0 + p / self.bulk[i])
    }

    /// Sets the fluid bulk modulus of degree of freedom `d` to `k` (Pa). The pressure follows the
    /// state law p = K (v/V − 1) with the new modulus: a caller that makes K a function of the
    /// vertex's own volume V keeps the pressure a function of the state (no energy is made on a
    /// closed path of the crack faces).
    pub fn set_bulk(&mut self, d: u32, k: f64) {
        self.bulk[d as usize] = k;
    }

    /// The fluid bulk modulus in use at each degree of freedom (Pa).
    pub fn bulk(&self) -> &[f64] {
        &self.bulk
    }

    fn refresh_pressure(&mut self) {
        for i in 0..self.len() {
            if self.held[i].is_nan() {
                self.pressure[i] = self.pressure_of(i, self.fluid[i], self.volume[i]);
            }
        }
    }

    /// Saturation of each degree of freedom in [0, 1].
    pub fn saturation(&self) -> Vec<f64> {
        let pc = self.params.cavitation;
        (0..self.len())
            .map(|i| {
                let full = self.fluid_at(i, pc, self.volume[i]);
                if full > 0.0 {
                    (self.fluid[i] / full).clamp(0.0, 1.0)
                } else {
                    0.0
                }
            })
            .collect()
    }

    /// Fracture volume per degree of freedom (m³).
    pub fn volumes(&self) -> &[f64] {
        &self.volume
    }

    /// Fluid volume per degree of freedom (m³ at the reference density).
    pub fn fluid(&self) -> &[f64] {
        &self.fluid
    }

    /// Total fracture volume (m³), cavities included.
    pub fn fracture_volume(&self) -> f64 {
        self.volume.iter().sum()
    }

    /// Area of the faces whose three corners are full (m², one side).
    pub fn wetted_area(&self) -> f64 {
        let s = self.saturation();
        self.faces
            .iter()
            .filter(|f| f.dof.iter().all(|&d| s[d as usize] >= 1.0))
            .map(|f| f.area)
            .sum::<f64>()
            + 0.0 // an empty sum is −0
    }

    /// Per face (network order): the corner pressures (Pa).
    pub fn face_pressures(&self) -> impl Iterator<Item = (u32, [u32; 3], [f64; 3])> + '_ {
        self.faces
            .iter()
            .map(|f| (f.tag, f.vertices, f.dof.map(|d| self.pressure[d as usize])))
    }

    /// Per face (network order): tag, area (m²), hydraulic aperture (m) and the Darcy flux q
    /// (m²/s: volume per time per width, a vector in the face plane) = −(a³/12μ)∇p.
    pub fn face_fields(
        &self,
        corners: impl Fn(u32) -> [[f64; 3]; 3],
    ) -> Vec<(u32, f64, f64, [f64; 3])> {
        let mu = self.params.viscosity;
        self.faces
            .iter()
            .map(|f| {
                let x = corners(f.tag);
                let p = f.dof.map(|d| self.pressure[d as usize]);
                let g = in_plane_gradient(x, p);
                let c = f.hydraulic.powi(3) / (12.0 * mu);
                (f.tag, f.area, f.hydraulic, g.map(|v| -c * v))
            })
            .collect()
    }

    /// The area attached to each degree of freedom (m², one side): Σ A/3 over its faces.
    pub fn dof_area(&self) -> Vec<f64> {
        let mut a = Vec::new();
        self.dof_area_into(&mut a);
        a
    }

    /// [`FractureFlow::dof_area`] into a buffer (no allocation once it is large enough).
    pub fn dof_area_into(&self, a: &mut Vec<f64>) {
        a.clear();
        a.resize(self.len(), 0.0);
        for f in &self.faces {
            for &d in &f.dof {
                a[d as usize] += f.area / 3.0;
            }
        }
    }

    /// Whether degree of freedom `d` is full (saturation 1).
    pub fn is_full(&self, d: u32) -> bool {
        let i = d as usize;
        let full = self.fluid_at(i, self.params.cavitation, self.volume[i]);
        full > 0.0 && self.fluid[i] >= full
    }

    /// The fluid account of the network so far.
    pub fn balance(&self) -> FlowBalance {
        self.balance
    }

    /// Starts the account afresh from the fluid held now: what is in the network is its initial
    /// fluid, nothing has entered yet.
    pub fn restart_balance(&mut self) {
        self.balance.initial = self.fluid.iter().sum();
        self.balance.stored = self.balance.initial;
        self.balance.held = 0.0;
    }

    /// Sets every injection rate to zero.
    pub fn clear_sources(&mut self) {
        self.source.iter_mut().for_each(|q| *q = 0.0);
    }

    /// Adds `rate` (m³/s) to the injection into degree of freedom `d`.
    pub fn add_source(&mut self, d: u32, rate: f64) {
        self.source[d as usize] += rate;
    }

    /// The leak-off exchange of degree of freedom `d` for the coming step: conductance
    /// `conductance` (m³/(Pa·s)) to a matrix at `matrix_pressure` (Pa).
    pub fn set_exchange(&mut self, d: usize, conductance: f64, matrix_pressure: f64) {
        self.exchange[d] = conductance;
        self.matrix_pressure[d] = matrix_pressure;
    }

    /// Takes `volume` (m³) of fluid out of degree of freedom `d` into the matrix (continuity
    /// leak-off, moved by the caller after the matrix step).
    pub fn withdraw(&mut self, d: u32, volume: f64) {
        let i = d as usize;
        self.fluid[i] -= volume;
        self.balance.leaked += volume;
        self.balance.stored -= volume;
        if self.held[i].is_nan() {
            self.pressure[i] = self.pressure_of(i, self.fluid[i], self.volume[i]);
        }
    }
}

#[cfg(test)]
mod tests;
