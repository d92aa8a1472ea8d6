//! # hfdem-coupling — the Model and the explicit step sequence
//!
//! This crate owns the [`Model`]: the physics modules a scene needs, assembled over one mesh, and
//! the order in which they act in one explicit step. It is the only crate that knows the physics
//! modules work together:
//!
//! - the solid (`hfdem-mech`), always, unless the rock is held rigid;
//! - the joints (`hfdem-joint`) over the FDEM split of the mesh, when the scene has fracturable
//!   regions, region interfaces or pre-existing fractures;
//! - general contact between free surfaces and broken faces (`hfdem-contact`), when asked for;
//! - matrix seepage (`hfdem-porous`, [`SeepageModule`]) when the scene has a pore fluid, in a rigid
//!   rock or coupled to the solid by Biot's terms;
//! - flow in the fracture network (`hfdem-fracflow`, [`FractureModule`]) over the broken and
//!   pre-existing joints, with injection, leak-off to the matrix and the fluid pressure on the
//!   crack faces.
//!
//! Each is built only when the configuration asks for it ([`Model::modules`] lists what was
//! built). The crate is laid out by stage: `config.rs` (what a model is built from), `build.rs`
//! ([`Model::new`]; `jointed.rs`: the split, the joints, pre-existing fractures, in-situ tractions
//! and mirror planes), `step.rs` ([`Model::step`], its named stages and the [`StepProfile`]),
//! `contribution.rs` (the [`ForceContribution`] trait every force term implements, and the stable
//! step as the sum of their bounds), `boundary.rs` (boundaries carried to the split nodes),
//! `seepage.rs` (the matrix and its Biot coupling), `fracture.rs` (the fracture network) and
//! `diagnostics.rs` (the instability check, the fluid account, [`Warning`] and [`Note`]);
//! `model.rs` also holds the energy account ([`EnergyAccount`]) and `ledger.rs` the work of the
//! forces the integrator does not apply itself.
//!
//! It does not parse scenes (`hfdem-scene` builds a [`ModelConfig`]) and does not write files
//! (`hfdem-io`); the run driver in the `hfdem` crate connects the three. The physics of each
//! module (laws, solvers) is its own crate's.
//!
//! ```
//! use hfdem_coupling::{MechanicsConfig, Model, ModelConfig};
//! use hfdem_mech::{Damping, Material, StrainMeasure};
//! use hfdem_mesh::generate::{box_mesh, BoxSpec};
//! let mesh = box_mesh(&BoxSpec::default()).unwrap();
//! let rock = Material::new(2700.0, 20e9, 0.25).unwrap();
//! let cfg = ModelConfig {
//!     mechanics: MechanicsConfig::elastic(vec![rock; mesh.tets.len()]),
//!     joints: None,  // an elastic scene builds no joints
//!     seepage: None, // and a dry one no seepage
//!     fracture: None, // nor fracture flow
//!     contact: hfdem_coupling::ContactMode::None, // nor contact
//! };
//! let mut model = Model::new(mesh, cfg).unwrap();
//! model.step();
//! assert_eq!(model.modules(), &["mechanics"]);
//! assert!(model.dt() > 0.0 && model.dt() <= model.stable_dt());
//! ```

mod boundary;
mod build;
mod config;
mod contribution;
mod diagnostics;
mod extent;
mod fracture;
mod jointed;
mod ledger;
mod model;
mod seepage;
mod step;

pub use config::{
    ContactMode, JointsConfig, MechanicsConfig, ModelConfig, PreExisting, SeepageConfig,
};
pub use contribution::{BoundInput, ForceContribution, stable_omega_squared};
pub use diagnostics::{
    ENERGY_BALANCE_LIMIT, FLUID_BALANCE_LIMIT, FluidBalance, Instability, Note, Warning,
};
pub use extent::FractureExtent;
pub use fracture::{
    Control, FractureFlowConfig, FractureModule, Injection, LeakOff, NetworkRule, Site,
};
pub use hfdem_contact::ContactParams;
pub use hfdem_fracflow::FlowParams;
pub use model::{EnergyAccount, EnergyWatch, Model};
pub use seepage::SeepageModule;
pub use step::StepProfile;

/// Errors raised while assembling a model: each says what is wrong and, where it can, the fix.
#[derive(Debug, thiserror::Error)]
pub enum CouplingError {
    #[error(transparent)]
    Mech(#[from] hfdem_mech::MechError),
    #[error("time-step factor {0} is outside (0, 1]: a factor above 1 exceeds the stable limit")]
    StepFactor(f64),
    #[error("mass scaling {0} must be a finite factor ≥ 1 (1: none)")]
    MassScaling(f64),
    #[error("the mesh has no tetrahedra")]
    EmptyMesh,
    #[error(
        "the time step is {dt:e} s (the solid's stable limit {stable:e} s): not a positive finite number, so no step can be taken; a density, modulus or permeability far out of range gives this (check the materials)"
    )]
    TimeStep { dt: f64, stable: f64 },
    #[error(transparent)]
    Joint(#[from] hfdem_joint::JointError),
    #[error(transparent)]
    Porous(#[from] hfdem_porous::PorousError),
    #[error(transparent)]
    Flow(#[from] hfdem_fracflow::FlowError),
    #[error(transparent)]
    Contact(#[from] hfdem_contact::ContactError),
    #[error("load {load:?} acts on face {face:?}, which is not on the boundary of the mesh")]
    NotOnBoundary { load: String, face: [u32; 3] },
    #[error(
        "pre-existing fracture {index} ({what}) lies on no joint face: joints exist only on the faces of fracturable regions and, with `interfaces`, between regions; make a region it crosses fracturable, or mesh a layer or a surface where it lies"
    )]
    PreExistingOnNoJoint { index: usize, what: String },
    #[error(
        "tetrahedron {tet}: seepage coupled to the solid needs a storage > 0 (finite fluid bulk modulus)"
    )]
    Storage { tet: usize },
    #[error("a rigid solid with the implicit {module} solver needs `{field}`")]
    MissingStep {
        module: &'static str,
        field: &'static str,
    },
    #[error("the fracture network has no flow to set a step by: give `fracture_flow.dt`")]
    NoFlowStep,
    #[error(
        "fracture flow needs joints: add a `joints` section with pre-existing fractures or fracturable regions"
    )]
    FractureFlowWithoutJoints,
    #[error(
        "seepage.solid and fracture_flow.solid disagree ({} and {}): the solid is either stepped or not",
        if *seepage_rigid { "Rigid" } else { "Coupled" },
        if *seepage_rigid { "Coupled" } else { "Rigid" }
    )]
    SolidModesDisagree { seepage_rigid: bool },
    #[error(
        "fracture leak-off by pressure continuity needs matrix seepage: add a `seepage` section or set `leak_off: None`"
    )]
    ContinuityWithoutMatrix,
    #[error(
        "injection {name:?}: the model has no pre-existing fracture to inject into; add one at {at:?} or give the injection a cavity volume{hint}"
    )]
    NoFractureToInject {
        name: String,
        at: [f64; 3],
        hint: &'static str,
    },
    #[error("injection {name:?} has no vertex")]
    InjectionWithoutVertex { name: String },
    #[error(
        "injection {name:?} at mesh vertex {vertex} touches no pre-existing fracture: add one there or give the injection a cavity volume{hint}"
    )]
    InjectionOffNetwork {
        name: String,
        vertex: u32,
        hint: &'static str,
    },
    #[error("mirror plane {name:?}: {reason}")]
    Mirror { name: String, reason: String },
    #[error("injection vertex {0} is not in the fracture network")]
    InjectionVertexNotInNetwork(u32),
}
