//! The assembled model: its mesh, modules and state, and what can be read off it.

use hfdem_contact::ContactSet;
use hfdem_joint::JointSet;
use hfdem_mech::{ElasticTets, Integrator, NodalState};
use hfdem_mesh::TetMesh;
use hfdem_mesh::fdem::FdemMesh;

use crate::contribution::ForceContribution;
use crate::{FractureModule, SeepageModule, StepProfile, Warning};

/// The assembled model: mesh, modules, state, time stepping.
#[derive(Debug, serde::Serialize, serde::Deserialize)]
pub struct Model {
    pub mesh: TetMesh,
    /// The FDEM split, when the model has joints (nodes are then split nodes).
    pub fdem: Option<FdemMesh>,
    pub joints: Option<JointSet>,
    pub seepage: Option<SeepageModule>,
    pub fracture: Option<FractureModule>,
    /// General contact, when the scene asks for it.
    pub contact: Option<ContactSet>,
    /// The free-surface triangles (split nodes, with their tetrahedron) for the contact search.
    pub(crate) boundary_faces: Vec<([u32; 3], u32)>,
    pub tets: ElasticTets,
    pub state: NodalState,
    pub integrator: Integrator,
    pub(crate) stable_dt: f64,
    pub(crate) omega_fundamental: f64,
    pub(crate) modules: Vec<String>,
    /// Things the user should know that do not stop the run (e.g. a joint law that snaps back).
    pub warnings: Vec<Warning>,
    /// The density scaling of the mechanics (1: none); see [`MechanicsConfig::mass_scaling`].
    pub mass_scaling: f64,
    /// Wall time spent in each module's part of the steps so far (not state: not checkpointed).
    #[serde(skip)]
    pub profile: StepProfile,
}

impl Model {
    /// The modules this model built, in step order.
    pub fn modules(&self) -> &[String] {
        &self.modules
    }

    /// The time step in use (s).
    pub fn dt(&self) -> f64 {
        self.integrator.dt
    }

    /// The bytes one mechanical step must move between memory and the cores (the force
    /// contributions and the integrator; fluids and contact not included): the layout's floor on
    /// the step time is this over the memory bandwidth (`cargo xtask bench`).
    pub fn step_bytes(&self) -> usize {
        let nodes = self.state.len();
        ForceContribution::step_bytes(&self.tets, nodes)
            + self
                .joints
                .as_ref()
                .map_or(0, |j| ForceContribution::step_bytes(j, nodes))
            + self.integrator.step_bytes(nodes)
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

    /// Whether the solid is held still (flow in a rigid rock).
    pub fn rigid(&self) -> bool {
        self.seepage.as_ref().is_some_and(|s| s.config.rigid)
            || self.fracture.as_ref().is_some_and(|f| f.config.rigid)
    }

    /// Kinetic energy (J).
    pub fn kinetic_energy(&self) -> f64 {
        self.state.kinetic_energy()
    }

    /// Elastic strain energy (J).
    pub fn strain_energy(&self) -> f64 {
        self.tets.strain_energy(&self.state.position)
    }

    /// The rock's in-situ prestress's part of its stored energy (J; S₀:E over the tetrahedra,
    /// `ElasticTets::prestress_energy`): with [`Self::strain_energy`], what the loads' work went
    /// into; negative where the prestressed rock expands against its compression. 0 without an
    /// in-situ stress.
    pub fn prestress_energy(&self) -> f64 {
        self.tets.prestress_energy(&self.state.position)
    }

    /// The fracture fluid's work on the solid so far (J): its pressure on the crack faces and
    /// the injection walls. 0 without fracture flow.
    pub fn fluid_work(&self) -> f64 {
        self.fracture.as_ref().map_or(0.0, |f| f.fluid_work)
    }

    /// Work done on the joints so far (J): stored in intact ones, dissipated by breaking and
    /// friction. Zero without joints.
    pub fn joint_work(&self) -> f64 {
        self.joints.as_ref().map_or(0.0, |j| j.work())
    }
}
