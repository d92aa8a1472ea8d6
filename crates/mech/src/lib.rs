//! # hfdem-mech — explicit dynamics of constant-strain tetrahedra
//!
//! This crate owns the solid: the nodal state ([`NodalState`], structure of arrays: positions,
//! velocities, forces, lumped masses), the constant-strain tetrahedron ([`ElasticTets`]: precomputed
//! element constants, a rotation-correct St Venant–Kirchhoff law or a small-strain option, in-situ
//! prestress), damping (seed eqs. 2–3, a fraction of critical, or none; [`Damping`]), boundary
//! conditions ([`Constraint`], [`FaceLoad`], gravity, and [`Mirror`]: a plane of symmetry with a
//! fracture on it) and the central-difference integrator with its stable time step computed from
//! the element eigenvalues ([`stable_time_step`]).
//!
//! It does not own joints, contact or fluids: those crates add their forces into
//! [`NodalState::force`] before [`Integrator::advance`], and only `hfdem-coupling` sequences them.
//! The nodes here may be the mesh vertices (continuum) or the split FDEM nodes: the crate only
//! sees node indices per tetrahedron.
//!
//! Units: SI (m, kg, s, Pa, N). Stress is tension-positive.
//!
//! ```
//! use hfdem_mesh::generate::{box_mesh, BoxSpec};
//! use hfdem_mech::{ElasticTets, Material, NodalState, StrainMeasure};
//! let mesh = box_mesh(&BoxSpec::default()).unwrap();
//! let rock = Material::new(2700.0, 20e9, 0.25).unwrap();
//! let mut tets = ElasticTets::new(&mesh.vertices, &mesh.tets, &vec![rock; mesh.tets.len()],
//!                             StrainMeasure::GreenLagrange, None).unwrap();
//! let mut state = NodalState::new(mesh.vertices.clone(), &tets);
//! // stretch the block by 0.1 % in x: internal forces pull it back, and they sum to zero
//! for x in state.position.iter_mut() { x[0] *= 1.001; }
//! tets.add_forces(&state.position, &mut state.force);
//! let net: f64 = state.force.iter().map(|f| f[0]).sum();
//! assert!(net.abs() < 1e-3);
//! assert!(tets.stable_time_step(0.0) > 0.0);
//! ```

mod bc;
mod cst;
mod element;
mod integrator;
mod material;
mod state;

pub use bc::{Amplitude, Constraint, FaceLoad, FaceLoadKind, Mirror, Platen};
pub use element::{ElasticTets, StrainMeasure, stable_time_step};
pub use integrator::{Damping, EnergyLedger, Integrator};
pub use material::Material;
pub use state::NodalState;

/// Errors of the mechanical solver. Each names what is wrong and where.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum MechError {
    #[error("invalid material: {0}")]
    Material(String),
    #[error("tetrahedron {element} has non-positive reference volume {volume:.3e} m³")]
    Degenerate { element: usize, volume: f64 },
    #[error("tetrahedron {element} has nodes {nodes:?}, but there are only {count} nodes")]
    NodeIndex {
        element: usize,
        nodes: [u32; 4],
        count: usize,
    },
    #[error(
        "{tets} tetrahedra are more than one model holds (their 4 force slots each must number below 2³¹)"
    )]
    TooLarge { tets: usize },
    #[error("{what} has {got} entries but the model has {want}")]
    Length {
        what: &'static str,
        got: usize,
        want: usize,
    },
    #[error(
        "time step {dt:.4e} s exceeds the stable limit {limit:.4e} s (factor {factor:.3} > 1): lower the step factor or the penalty"
    )]
    Unstable { dt: f64, limit: f64, factor: f64 },
}

/// Number of threads the element kernels use (rayon's global pool).
pub fn threads() -> usize {
    rayon::current_num_threads()
}
