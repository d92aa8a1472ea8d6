//! # hfdem-coupling — the Model and the explicit step sequence
//!
//! This crate owns the [`Model`]: the physics modules a scene needs, assembled over one mesh, and the
//! order in which they act in one explicit step. It is the only crate that knows the physics
//! modules work together. Today a model holds the mechanical module (`hfdem-mech`); joints,
//! contact, matrix and fracture flow join here as their crates land, each built only when the
//! scene asks for it ([`Model::modules`] lists what was built).
//!
//! It does not parse scenes (`hfdem-scene` builds a [`ModelConfig`]) and does not write files
//! (`hfdem-io`); the run driver in the `hfdem` crate connects the three.
//!
//! One step (DESIGN §3.6, mechanics only for now):
//! 1. clear the nodal forces;
//! 2. add the tetrahedron forces (elastic + prestress), then face loads and gravity;
//! 3. central-difference update of velocities and positions with damping and constraints.
//!
//! ```
//! use hfdem_coupling::{MechanicsConfig, Model, ModelConfig};
//! use hfdem_mech::{Damping, Material, StrainMeasure};
//! use hfdem_mesh::generate::{box_mesh, BoxSpec};
//! let mesh = box_mesh(&BoxSpec::default()).unwrap();
//! let rock = Material::new(2700.0, 20e9, 0.25).unwrap();
//! let cfg = ModelConfig {
//!     mechanics: MechanicsConfig::elastic(vec![rock; mesh.tets.len()]),
//! };
//! let mut model = Model::new(mesh, cfg).unwrap();
//! model.step();
//! assert_eq!(model.modules(), &["mechanics"]);
//! assert!(model.dt() > 0.0 && model.dt() <= model.stable_dt());
//! ```

use hfdem_mech::{
    Constraint, Damping, ElasticTets, FaceLoad, Integrator, Material, MechError, NodalState,
    StrainMeasure,
};
use hfdem_mesh::TetMesh;

/// Errors raised while assembling a model.
#[derive(Debug, thiserror::Error)]
pub enum CouplingError {
    #[error(transparent)]
    Mech(#[from] MechError),
    #[error("time-step factor {0} is outside (0, 1]: a factor above 1 exceeds the stable limit")]
    StepFactor(f64),
}

/// What the mechanical module needs, per tetrahedron and per boundary.
#[derive(Clone, Debug)]
pub struct MechanicsConfig {
    /// One material per tetrahedron.
    pub materials: Vec<Material>,
    pub strain: StrainMeasure,
    /// In-situ stress per tetrahedron (Voigt xx, yy, zz, yz, xz, xy; Pa), or none.
    pub prestress: Option<Vec<[f64; 6]>>,
    pub damping: Damping,
    pub constraints: Vec<Constraint>,
    pub face_loads: Vec<FaceLoad>,
    pub gravity: Option<[f64; 3]>,
    /// Safety factor on the computed stable step, in (0, 1].
    pub dt_factor: f64,
}

impl MechanicsConfig {
    /// An elastic body with no loads, no damping and a step factor of 0.5.
    pub fn elastic(materials: Vec<Material>) -> MechanicsConfig {
        MechanicsConfig {
            materials,
            strain: StrainMeasure::GreenLagrange,
            prestress: None,
            damping: Damping::None,
            constraints: Vec::new(),
            face_loads: Vec::new(),
            gravity: None,
            dt_factor: 0.5,
        }
    }
}

/// Everything a model is built from.
#[derive(Clone, Debug)]
pub struct ModelConfig {
    pub mechanics: MechanicsConfig,
}

/// The assembled model: mesh, modules, state, time stepping.
#[derive(Debug)]
pub struct Model {
    pub mesh: TetMesh,
    pub tets: ElasticTets,
    pub state: NodalState,
    pub integrator: Integrator,
    stable_dt: f64,
    omega_fundamental: f64,
    modules: Vec<&'static str>,
}

/// A one-line description of a state that cannot be continued.
#[derive(Clone, Debug, PartialEq)]
pub struct Instability {
    pub time: f64,
    pub step: u64,
    pub what: String,
}

impl std::fmt::Display for Instability {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "run unstable at t = {:.6e} s (step {}): {}",
            self.time, self.step, self.what
        )
    }
}

impl Model {
    /// Builds the modules the configuration needs and computes the stable step.
    pub fn new(mesh: TetMesh, cfg: ModelConfig) -> Result<Model, CouplingError> {
        let m = cfg.mechanics;
        if !(m.dt_factor > 0.0 && m.dt_factor <= 1.0) {
            return Err(CouplingError::StepFactor(m.dt_factor));
        }
        let tets = ElasticTets::new(
            &mesh.vertices,
            &mesh.tets,
            &m.materials,
            m.strain,
            m.prestress,
        )?;
        let state = NodalState::new(mesh.vertices.clone(), &tets);
        // Fundamental-mode estimate for fraction-of-critical damping: ω₁ ≈ π c_s / L with L the
        // largest extent of the body (a half wavelength of the slowest shear wave across it).
        let (lo, hi) = mesh.bounding_box();
        let extent = (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max);
        let cs = m
            .materials
            .iter()
            .map(|x| x.s_wave_speed())
            .fold(f64::INFINITY, f64::min);
        let omega_fundamental = std::f64::consts::PI * cs / extent;
        let damping = m.damping.nodal_rates(&tets, &state.mass, omega_fundamental);
        let alpha_max = damping.iter().cloned().fold(0.0, f64::max);
        let stable_dt = tets.stable_time_step(alpha_max);
        let integrator = Integrator::new(
            state.len(),
            m.dt_factor * stable_dt,
            damping,
            m.constraints,
            m.face_loads,
            m.gravity,
        );
        Ok(Model {
            mesh,
            tets,
            state,
            integrator,
            stable_dt,
            omega_fundamental,
            modules: vec!["mechanics"],
        })
    }

    /// The modules this model built, in step order.
    pub fn modules(&self) -> &[&'static str] {
        &self.modules
    }

    /// The time step in use (s).
    pub fn dt(&self) -> f64 {
        self.integrator.dt
    }

    /// The computed stable limit of the time step (s), damping included.
    pub fn stable_dt(&self) -> f64 {
        self.stable_dt
    }

    /// The fundamental-frequency estimate used by fraction-of-critical damping (rad/s).
    pub fn omega_fundamental(&self) -> f64 {
        self.omega_fundamental
    }

    /// Current time (s).
    pub fn time(&self) -> f64 {
        self.integrator.time
    }

    /// One explicit step.
    pub fn step(&mut self) {
        self.state.clear_forces();
        self.tets
            .add_forces(&self.state.position, &mut self.state.force);
        self.integrator.add_external_forces(&mut self.state);
        self.integrator.advance(&mut self.state);
    }

    /// Checks the state for what cannot be continued: non-finite positions or velocities and
    /// inverted tetrahedra. Names the node or element.
    pub fn check(&self) -> Result<(), Instability> {
        let bad = |what: String| Instability {
            time: self.time(),
            step: self.integrator.steps,
            what,
        };
        for (i, (x, v)) in self
            .state
            .position
            .iter()
            .zip(&self.state.velocity)
            .enumerate()
        {
            if !x.iter().chain(v.iter()).all(|c| c.is_finite()) {
                return Err(bad(format!(
                    "node {i} has a non-finite position or velocity (likely cause: time step above the stable limit or a load that is too sudden; lower the step factor or add damping)"
                )));
            }
        }
        let (e, j) = self.tets.min_jacobian(&self.state.position);
        if j.is_nan() || j <= 0.0 {
            return Err(bad(format!(
                "tetrahedron {e} inverted (volume ratio {j:.3e}; likely cause: excessive load or a step too large)"
            )));
        }
        Ok(())
    }

    /// Kinetic energy (J).
    pub fn kinetic_energy(&self) -> f64 {
        self.state.kinetic_energy()
    }

    /// Elastic strain energy (J).
    pub fn strain_energy(&self) -> f64 {
        self.tets.strain_energy(&self.state.position)
    }
}
