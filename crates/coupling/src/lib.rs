//! # hfdem-coupling — the Model and the explicit step sequence
//!
//! This crate owns the [`Model`]: the physics modules a scene needs, assembled over one mesh, and the
//! order in which they act in one explicit step. It is the only crate that knows the physics
//! modules work together. Today a model holds the mechanical module (`hfdem-mech`) and, when the
//! scene has fracturable regions, region interfaces or pre-existing fractures, the joints
//! (`hfdem-joint`) over the FDEM split of the mesh, and matrix seepage (`hfdem-porous`) when the
//! scene has a pore fluid (in a rigid rock, or coupled to the solid by Biot's terms), and flow in
//! the fracture network (`hfdem-fracflow`, [`FractureModule`]) over the broken and pre-existing
//! joints, with injection, leak-off to the matrix and the fluid pressure on the crack faces;
//! contact joins here as its crate lands. Each is built only when the scene asks for it
//! ([`Model::modules`] lists what was built).
//!
//! It does not parse scenes (`hfdem-scene` builds a [`ModelConfig`]) and does not write files
//! (`hfdem-io`); the run driver in the `hfdem` crate connects the three.
//!
//! One step (DESIGN §3.6; contact still to come):
//! 1. clear the nodal forces;
//! 2. add the tetrahedron forces (elastic + prestress), the joint forces (damage, breaks and their
//!    events), the Biot pore-pressure forces (and, with `pore_pressure_on_joints`, the pore
//!    pressure on the faces of the joints outside the network), the fracture pressure on the crack
//!    faces, then face loads and gravity;
//! 3. central-difference update of velocities and positions with damping and constraints;
//! 4. with fracture flow: new broken joints (and sealed pre-existing ones whose faces have
//!    parted) join the network, apertures from the new positions,
//!    the fracture-flow step, then the matrix with the leak-off between them; without it, seepage:
//!    the held pressures at the new time, then one implicit step (factorised once in
//!    [`Model::new`]) or explicit substeps.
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

mod fracture;

pub use fracture::{
    Control, FractureFlowConfig, FractureModule, Injection, LeakOff, NetworkRule, Site,
};
pub use hfdem_contact::ContactParams;
pub use hfdem_fracflow::FlowParams;
use hfdem_joint::{Joint, JointError, JointLaw, JointSet};
use hfdem_mech::{
    Constraint, Damping, ElasticTets, FaceLoad, Integrator, Material, MechError, NodalState,
    StrainMeasure,
};
use hfdem_mesh::fdem::{FdemMesh, split};
use hfdem_mesh::{TetMesh, Topology};

/// Errors raised while assembling a model.
#[derive(Debug, thiserror::Error)]
pub enum CouplingError {
    #[error(transparent)]
    Mech(#[from] MechError),
    #[error("time-step factor {0} is outside (0, 1]: a factor above 1 exceeds the stable limit")]
    StepFactor(f64),
    #[error("mass scaling {0} must be a finite factor ≥ 1 (1: none)")]
    MassScaling(f64),
    #[error(transparent)]
    Joint(#[from] JointError),
    #[error(transparent)]
    Porous(#[from] hfdem_porous::PorousError),
    #[error("{0}")]
    Boundary(String),
    #[error("{0}")]
    PreExisting(String),
}

/// A pre-existing fracture: joints born broken, with an initial hydraulic aperture (m). A
/// `sealed` one stays out of the fracture flow until its faces part by more than the flow's
/// `aperture_min` (a closed natural fracture that takes fluid only once it opens); otherwise its
/// faces are in the network from the start.
#[derive(Clone, Debug, PartialEq)]
pub enum PreExisting {
    /// The joints on a disc (`center`, unit `normal`, `radius`; vertices within `tolerance` of the
    /// plane), in m.
    Disc {
        center: [f64; 3],
        normal: [f64; 3],
        radius: f64,
        tolerance: f64,
        aperture: f64,
        sealed: bool,
    },
    /// The joints on a planar polygon (`corners` in order, m; vertices within `tolerance` of its
    /// plane, centroid inside).
    Polygon {
        corners: Vec<[f64; 3]>,
        tolerance: f64,
        aperture: f64,
        sealed: bool,
    },
    /// The joints on a named surface of the mesh (index into `TetMesh::surfaces`).
    Surface {
        surface: u32,
        aperture: f64,
        sealed: bool,
    },
}

impl PreExisting {
    /// One line naming it, for messages.
    pub fn describe(&self) -> String {
        match self {
            PreExisting::Disc {
                center,
                normal,
                radius,
                ..
            } => format!(
                "a disc of radius {radius} m at ({}, {}, {}) with normal ({}, {}, {})",
                center[0], center[1], center[2], normal[0], normal[1], normal[2]
            ),
            PreExisting::Polygon { corners, .. } => {
                format!(
                    "a polygon of {} corners from {:?}",
                    corners.len(),
                    corners[0]
                )
            }
            PreExisting::Surface { surface, .. } => format!("mesh surface {surface}"),
        }
    }
}

/// What the joint module needs.
#[derive(Clone, Debug)]
pub struct JointsConfig {
    /// Per region: whether it is fracturable (own nodes per tetrahedron, joints on every face).
    pub fracturable: Vec<bool>,
    /// Joints on the faces between regions too.
    pub interfaces: bool,
    /// The law of every joint that no entry of `region_laws` claims.
    pub law: JointLaw,
    /// Per entry: which regions (indexed as `TetMesh::regions`) it covers and its law; a joint
    /// takes the first entry that covers both of its tetrahedra's regions.
    pub region_laws: Vec<(Vec<bool>, JointLaw)>,
    pub pre_existing: Vec<PreExisting>,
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
    /// Constraints on every node of a region (index into `TetMesh::regions`), e.g. a block driven
    /// as a rigid platen; their `nodes` are filled in by the model.
    pub region_constraints: Vec<(u32, Constraint)>,
    /// Force-controlled rigid platens (on mesh vertices, carried to split nodes like constraints).
    pub platens: Vec<hfdem_mech::Platen>,
    pub face_loads: Vec<FaceLoad>,
    pub gravity: Option<[f64; 3]>,
    /// Safety factor on the computed stable step, in (0, 1].
    pub dt_factor: f64,
    /// Density (mass) scaling factor s ≥ 1 for quasi-static problems: the rock's density is taken
    /// s times larger in the mechanics (waves √s slower, the stable step √s longer; masses and
    /// kinetic energy × s) while gravity still weighs the true mass. 1: none.
    pub mass_scaling: f64,
    /// Initial velocity of every node of a region (index into `TetMesh::regions`), m/s.
    pub initial_velocity: Vec<(u32, [f64; 3])>,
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
            region_constraints: Vec::new(),
            platens: Vec::new(),
            face_loads: Vec::new(),
            gravity: None,
            dt_factor: 0.5,
            mass_scaling: 1.0,
            initial_velocity: Vec::new(),
        }
    }
}

/// What the matrix-seepage module needs (on the mesh vertices, not the split nodes).
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct SeepageConfig {
    /// One medium per tetrahedron.
    pub media: Vec<hfdem_porous::Medium>,
    /// ρ_f g (N/m³), or none.
    pub gravity: Option<[f64; 3]>,
    pub initial_pressure: f64,
    /// Held pressures: (name, mesh vertices, value in Pa, amplitude).
    pub pressure: Vec<(String, Vec<u32>, f64, hfdem_mech::Amplitude)>,
    /// Prescribed inflows: (outward faces of mesh vertices, m/s).
    pub flux: Vec<(Vec<[u32; 3]>, f64)>,
    pub implicit: bool,
    /// The solid is not stepped: the model advances by the seepage step alone.
    pub rigid: bool,
    /// The seepage step for a rigid solid with the implicit solver (s).
    pub dt: Option<f64>,
    /// Biot coefficient α per tetrahedron (used when the solid is coupled).
    pub biot: Vec<f64>,
    /// Point sources: (mesh vertex, m³/s; negative for a sink).
    pub sources: Vec<(u32, f64)>,
    /// The pore pressure (α p) also pushes apart the faces of every joint outside the fracture
    /// network (coupled solid with joints): the joints carry the effective traction.
    #[serde(default)]
    pub pore_pressure_on_joints: bool,
}

/// The matrix-seepage module of a model.
#[derive(Debug, serde::Serialize, serde::Deserialize)]
pub struct SeepageModule {
    pub solver: hfdem_porous::Seepage,
    pub config: SeepageConfig,
    /// The explicit stable step (s).
    pub stable_dt: f64,
    /// Substeps taken by the explicit solver so far.
    pub substeps: u64,
    /// The first failure of the implicit solve, if any (reported by `Model::check`).
    pub failure: Option<String>,
    /// The sources of the boundary fluxes (m³/s); the Biot source is added to them each step.
    base_source: Vec<f64>,
    /// Leak-off from the fracture into each vertex for the coming step (m³/s), cleared by it.
    pub(crate) leak_source: Vec<f64>,
    /// Vertices the scene holds at a pressure (the fracture does not take them over).
    user_held: Vec<bool>,
    /// The sources while a step runs with the leak-off added.
    stash: Vec<f64>,
    /// Volumetric strain of each tetrahedron at the last step.
    strain_v: Vec<f64>,
    /// α p̄ of each tetrahedron this step (Pa), p̄ the mean of its four vertices' pressures.
    #[serde(skip)]
    tet_pressure: Vec<f64>,
}

impl SeepageModule {
    /// Advances the matrix by `dt` (implicit, or explicit substeps) with the leak-off of the
    /// fracture added to the sources for this step.
    pub(crate) fn advance(&mut self, dt: f64) {
        let leak = self.leak_source.iter().any(|&q| q != 0.0);
        if leak {
            self.stash.clone_from(&self.solver.source);
            for (s, q) in self.solver.source.iter_mut().zip(&self.leak_source) {
                *s += q;
            }
        }
        if self.config.implicit {
            // factorised in `Model::new` for this step (again when the held vertices change): a
            // failure here is kept for `check`
            if let Err(e) = self.solver.step_implicit(dt) {
                self.failure.get_or_insert_with(|| e.to_string());
            }
        } else {
            self.substeps += self.solver.advance_explicit(dt, 1.0) as u64;
        }
        if leak {
            std::mem::swap(&mut self.solver.source, &mut self.stash);
            self.leak_source.iter_mut().for_each(|q| *q = 0.0);
        }
    }

    /// Whether the scene holds vertex `v` at a pressure.
    pub(crate) fn user_held(&self, v: u32) -> bool {
        self.user_held[v as usize]
    }
}

/// Which contact a model runs (DESIGN §3.3).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ContactMode {
    /// No contact beyond what the joints do.
    None,
    /// Only broken joints act as contact (their faces stay paired; this is what joints do).
    BrokenJoints,
    /// General contact between every free surface and broken face and the candidate tetrahedra.
    Full(hfdem_contact::ContactParams),
}

/// Everything a model is built from.
#[derive(Clone, Debug)]
pub struct ModelConfig {
    pub mechanics: MechanicsConfig,
    /// Joints, when the scene has fracturable regions, interfaces or pre-existing fractures.
    pub joints: Option<JointsConfig>,
    /// Matrix seepage, when the scene has a pore fluid.
    pub seepage: Option<SeepageConfig>,
    /// Flow in the fracture network, when the scene has a fracture fluid (needs joints).
    pub fracture: Option<FractureFlowConfig>,
    /// General contact; `None` (or `BrokenJoints`) builds no contact module.
    pub contact: ContactMode,
}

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
    pub contact: Option<hfdem_contact::ContactSet>,
    /// The free-surface triangles (split nodes, with their tetrahedron) for the contact search.
    boundary_faces: Vec<([u32; 3], u32)>,
    pub tets: ElasticTets,
    pub state: NodalState,
    pub integrator: Integrator,
    stable_dt: f64,
    omega_fundamental: f64,
    modules: Vec<String>,
    /// Things the user should know that do not stop the run (e.g. a joint law that snaps back).
    pub warnings: Vec<String>,
    /// The density scaling of the mechanics (1: none); see [`MechanicsConfig::mass_scaling`].
    pub mass_scaling: f64,
    /// Wall time spent in each module's part of the steps so far (not state: not checkpointed).
    #[serde(skip)]
    pub profile: StepProfile,
}

/// Wall time (s) of the steps so far, by module, as `Model::step` spends it: where a run's time
/// goes (printed in the run summary). Reading the clock costs ≈ 20 ns, eight times a step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepProfile {
    /// Tetrahedron forces, external loads and the integrator.
    pub mechanics: f64,
    /// The joint force pass, break detection and the crack-face pressure forces.
    pub joints: f64,
    /// Broad and narrow phase.
    pub contact: f64,
    /// Biot forces and sources, and the matrix flow.
    pub matrix_flow: f64,
    /// Growth of the network, its geometry, the fracture flow and the leak-off.
    pub fracture_flow: f64,
}

impl StepProfile {
    /// The total and each module's share of it, in step order, for modules that took time.
    pub fn shares(&self) -> (f64, Vec<(&'static str, f64)>) {
        let parts = [
            ("mechanics", self.mechanics),
            ("joints", self.joints),
            ("contact", self.contact),
            ("matrix flow", self.matrix_flow),
            ("fracture flow", self.fracture_flow),
        ];
        let total: f64 = parts.iter().map(|p| p.1).sum();
        let shares = parts
            .iter()
            .filter(|p| p.1 > 0.0)
            .map(|&(n, t)| (n, if total > 0.0 { t / total } else { 0.0 }))
            .collect();
        (total, shares)
    }

    /// The shares as one line, e.g. "mechanics 25 %, joints 57 %" (`decimals` after the point).
    pub fn shares_line(&self, decimals: usize) -> String {
        self.shares()
            .1
            .iter()
            .map(|(n, s)| format!("{n} {:.*} %", decimals, 100.0 * s))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// Adds the time since `*t` to `slot` and restarts `*t`.
fn lap(slot: &mut f64, t: &mut std::time::Instant) {
    let now = std::time::Instant::now();
    *slot += (now - *t).as_secs_f64();
    *t = now;
}

/// The fluid account of a model (m³ at the reference density): what the fracture and the matrix
/// gained, against what entered through sources and boundaries. Leak-off moves fluid between them
/// and cancels (it is reported for the time series).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FluidBalance {
    /// Fluid gained by the fracture network since the start.
    pub fracture_stored: f64,
    /// Fluid gained by the matrix since the start.
    pub matrix_stored: f64,
    /// Entered by injection, sources and held pressures (fracture and matrix), less what left the
    /// model.
    pub entered: f64,
    /// Moved from the fracture into the matrix (leak-off).
    pub leaked: f64,
    /// The fluid the fracture network held at the start (sets the scale of the error when little
    /// moves).
    pub fracture_initial: f64,
}

impl FluidBalance {
    /// |stored − entered| / the largest of them and the initial fracture fluid: 0 when mass is
    /// conserved.
    pub fn relative_error(&self) -> f64 {
        let stored = self.fracture_stored + self.matrix_stored;
        let scale = stored
            .abs()
            .max(self.entered.abs())
            .max(self.fracture_stored.abs())
            .max(self.leaked.abs())
            .max(self.fracture_initial.abs());
        if scale == 0.0 {
            0.0
        } else {
            (stored - self.entered).abs() / scale
        }
    }
}

/// The largest relative fluid-balance error [`Model::check`] accepts: the fluid modules conserve
/// mass to round-off by construction (1e-15 to 1e-12 in the verification cases), so anything
/// above this is a fault, not an approximation.
pub const FLUID_BALANCE_LIMIT: f64 = 1e-6;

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
    ///
    /// With joints, the mesh is split (DESIGN §3.2) and boundary conditions given on mesh vertices
    /// and boundary faces are carried over to the split nodes.
    pub fn new(mesh: TetMesh, cfg: ModelConfig) -> Result<Model, CouplingError> {
        let m = cfg.mechanics;
        if !(m.dt_factor > 0.0 && m.dt_factor <= 1.0) {
            return Err(CouplingError::StepFactor(m.dt_factor));
        }
        if !(m.mass_scaling >= 1.0 && m.mass_scaling.is_finite()) {
            return Err(CouplingError::MassScaling(m.mass_scaling));
        }
        let scaled: Vec<Material> = m
            .materials
            .iter()
            .map(|mt| Material {
                density: mt.density * m.mass_scaling,
                ..*mt
            })
            .collect();
        let mut modules = vec!["mechanics"];
        let mut overstressed = 0usize;
        let mut platens = m.platens;
        // per injection: the wall faces its pressure loads, on split nodes
        let mut wall_nodes: Vec<Vec<[u32; 3]>> = Vec::new();
        let (nodes, tet_nodes, fdem, joints, constraints, face_loads) = match &cfg.joints {
            None => (
                mesh.vertices.clone(),
                mesh.tets.clone(),
                None,
                None,
                m.constraints,
                m.face_loads,
            ),
            Some(jc) => {
                let topo = Topology::build(&mesh);
                let fdem = split(&mesh, &topo, &jc.fracturable, jc.interfaces);
                let list: Vec<Joint> = fdem
                    .joints
                    .iter()
                    .map(|j| {
                        let p = j.a.map(|i| fdem.nodes[i as usize]);
                        let e = |u: usize, v: usize| {
                            ((0..3).map(|k| (p[u][k] - p[v][k]).powi(2)).sum::<f64>()).sqrt()
                        };
                        Joint {
                            a: j.a,
                            b: j.b,
                            h: e(0, 1).min(e(1, 2)).min(e(2, 0)),
                        }
                    })
                    .collect();
                let region = |t: u32| mesh.tet_region[t as usize] as usize;
                let law_of: Vec<u16> = fdem
                    .joints
                    .iter()
                    .map(|jf| {
                        let (ra, rb) = (region(jf.tet_a), region(jf.tet_b));
                        jc.region_laws
                            .iter()
                            .position(|(covers, _)| covers[ra] && covers[rb])
                            .map_or(0, |k| k as u16 + 1)
                    })
                    .collect();
                let laws = std::iter::once(jc.law)
                    .chain(jc.region_laws.iter().map(|(_, l)| *l))
                    .collect();
                let mut set = JointSet::new(list, laws, law_of)?;
                for (k, pre) in jc.pre_existing.iter().enumerate() {
                    let (ids, aperture, sealed) = match pre {
                        PreExisting::Disc {
                            center,
                            normal,
                            radius,
                            tolerance,
                            aperture,
                            sealed,
                        } => (
                            fdem.joints_on_disc(*center, *normal, *radius, *tolerance),
                            *aperture,
                            *sealed,
                        ),
                        PreExisting::Polygon {
                            corners,
                            tolerance,
                            aperture,
                            sealed,
                        } => (
                            fdem.joints_on_polygon(corners, *tolerance),
                            *aperture,
                            *sealed,
                        ),
                        PreExisting::Surface {
                            surface,
                            aperture,
                            sealed,
                        } => (fdem.joints_on_surface(&mesh, *surface), *aperture, *sealed),
                    };
                    if ids.is_empty() {
                        // asked for and silently absent would be worse than refused
                        return Err(CouplingError::PreExisting(format!(
                            "pre-existing fracture {} ({}) lies on no joint face: joints exist only \
                             on the faces of fracturable regions and, with `interfaces`, between \
                             regions; make a region it crosses fracturable, or mesh a layer or a \
                             surface where it lies",
                            k + 1,
                            pre.describe()
                        )));
                    }
                    for j in ids {
                        set.set_pre_existing(j, aperture);
                        if sealed {
                            set.seal(j);
                        }
                    }
                }
                // In-situ stress: every joint starts carrying σ₀·n, so the body starts in
                // equilibrium (DESIGN §3.1).
                if let Some(pre) = &m.prestress {
                    for (j, jf) in fdem.joints.iter().enumerate() {
                        let s = pre[jf.tet_a as usize];
                        let (n, _, _, _) = hfdem_joint::kinematics(&set.joints[j], &fdem.nodes);
                        let t = [
                            s[0] * n[0] + s[5] * n[1] + s[4] * n[2],
                            s[5] * n[0] + s[1] * n[1] + s[3] * n[2],
                            s[4] * n[0] + s[3] * n[1] + s[2] * n[2],
                        ];
                        if !set.set_initial_traction(j, n, t) {
                            overstressed += 1;
                        }
                    }
                }
                let (constraints, face_loads) =
                    carry_boundaries(&mesh, &topo, &fdem, m.constraints, m.face_loads)?;
                // platens hold every split node of their vertices, like constraints
                let as_constraints = platens
                    .iter()
                    .map(|p| Constraint {
                        name: p.name.clone(),
                        nodes: p.nodes.clone(),
                        axes: [false; 3],
                        velocity: [0.0; 3],
                        gradient: None,
                        amplitude: p.amplitude.clone(),
                    })
                    .collect();
                let (carried, _) =
                    carry_boundaries(&mesh, &topo, &fdem, as_constraints, Vec::new())?;
                for (p, c) in platens.iter_mut().zip(carried) {
                    p.nodes = c.nodes;
                }
                // the walls the injections' pressures load, on the split nodes like face loads
                if let Some(fc) = &cfg.fracture {
                    let walls = fc
                        .injections
                        .iter()
                        .map(|inj| {
                            FaceLoad::new(
                                inj.name.clone(),
                                inj.wall.clone(),
                                hfdem_mech::FaceLoadKind::Pressure(0.0),
                                hfdem_mech::Amplitude::Constant,
                                &mesh.vertices,
                            )
                        })
                        .collect();
                    let (_, walls) = carry_boundaries(&mesh, &topo, &fdem, Vec::new(), walls)?;
                    wall_nodes = walls.into_iter().map(|w| w.faces).collect();
                }
                modules.push("joints");
                (
                    fdem.nodes.clone(),
                    fdem.tets.clone(),
                    Some(fdem),
                    Some(set),
                    constraints,
                    face_loads,
                )
            }
        };
        let mut constraints = constraints;
        for (r, mut c) in m.region_constraints {
            let mut held: Vec<u32> = tet_nodes
                .iter()
                .zip(&mesh.tet_region)
                .filter(|(_, tr)| **tr == r)
                .flat_map(|(n, _)| *n)
                .collect();
            held.sort_unstable();
            held.dedup();
            c.nodes = held;
            constraints.push(c);
        }
        let tets = ElasticTets::new(&nodes, &tet_nodes, &scaled, m.strain, m.prestress)?;
        let mut state = NodalState::new(nodes, &tets);
        for &(r, v) in &m.initial_velocity {
            for (t, tn) in tet_nodes.iter().enumerate() {
                if mesh.tet_region[t] == r {
                    for &n in tn {
                        state.velocity[n as usize] = v;
                    }
                }
            }
        }
        // contact: the free surface of the mesh on the (split) nodes, and the module
        let (contact, boundary_faces) = match cfg.contact {
            ContactMode::Full(params) => {
                let topo = Topology::build(&mesh);
                let faces: Vec<([u32; 3], u32)> = topo
                    .faces
                    .iter()
                    .filter(|f| f.is_boundary())
                    .map(|f| {
                        let (t, lf) = f.tet;
                        let local = hfdem_mesh::LOCAL_FACES[lf as usize];
                        (
                            [local[0], local[1], local[2]].map(|k| tet_nodes[t as usize][k]),
                            t,
                        )
                    })
                    .collect();
                let node_vertex = fdem.as_ref().map_or_else(
                    || (0..state.len() as u32).collect(),
                    |f| f.node_vertex.clone(),
                );
                let set = hfdem_contact::ContactSet::new(params, tet_nodes.clone(), node_vertex)
                    .map_err(|e| CouplingError::Boundary(e.to_string()))?;
                modules.push("contact");
                (Some(set), faces)
            }
            _ => (None, Vec::new()),
        };
        let mut contact = contact;
        // Fundamental-mode estimate for fraction-of-critical damping: ω₁ ≈ π c_s / L with L the
        // largest extent of the body (a half wavelength of the slowest shear wave across it).
        let (lo, hi) = mesh.bounding_box();
        let extent = (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max);
        let cs = scaled
            .iter()
            .map(|x| x.s_wave_speed())
            .fold(f64::INFINITY, f64::min);
        let omega_fundamental = std::f64::consts::PI * cs / extent;
        let damping = m.damping.nodal_rates(&tets, &state.mass, omega_fundamental);
        let alpha_max = damping.iter().cloned().fold(0.0, f64::max);
        // λ_max(M⁻¹(K_t + K_j)) ≤ λ_max(M⁻¹K_t) + λ_max(M⁻¹K_j): both bounds are rigorous.
        // A pore fluid coupled to the solid stiffens it by the undrained α²M = α²/S, which the
        // explicit step must resolve.
        let undrained: Option<Vec<f64>> = match &cfg.seepage {
            Some(sc) if !sc.rigid => {
                let mut extra = Vec::with_capacity(sc.media.len());
                for (e, (md, a)) in sc.media.iter().zip(&sc.biot).enumerate() {
                    if md.storage.is_nan() || md.storage <= 0.0 {
                        return Err(CouplingError::Boundary(format!(
                            "tetrahedron {e}: seepage coupled to the solid needs a storage > 0 (finite fluid bulk modulus)"
                        )));
                    }
                    extra.push(a * a / md.storage);
                }
                Some(extra)
            }
            _ => None,
        };
        let w_tets = tets
            .element_max_frequency_with_bulk(undrained.as_deref())
            .into_iter()
            .fold(0.0, f64::max);
        let w2_joints = joints.as_ref().map_or(0.0, |j| {
            j.max_frequency_squared(&state.reference, &state.mass)
        });
        let w2_contact = match contact.as_mut() {
            Some(c) => {
                let surface = contact_surface(&boundary_faces, joints.as_ref(), fdem.as_ref());
                c.rebuild(&state.position, &surface);
                c.max_frequency_squared(&state.mass)
            }
            None => 0.0,
        };
        let w2_joints = w2_joints + w2_contact;
        let stable_dt =
            hfdem_mech::stable_time_step((w_tets * w_tets + w2_joints).sqrt(), alpha_max);
        let integrator = Integrator::new(
            state.len(),
            m.dt_factor * stable_dt,
            damping,
            constraints,
            face_loads,
            // weight is the true mass's: m_scaled · g/s
            m.gravity.map(|g| g.map(|c| c / m.mass_scaling)),
        )
        .with_platens(platens);
        let mut warnings = joints.as_ref().map_or_else(Vec::new, snap_back_warnings);
        if overstressed > 0 {
            warnings.push(format!(
                "{overstressed} joints carry an in-situ traction at or beyond their strength (tension above f_t, shear above f_s, or a broken joint's shear above friction): they will fail or slide at the first step"
            ));
        }
        let seepage = match cfg.seepage {
            None => None,
            Some(sc) => {
                let mut solver =
                    hfdem_porous::Seepage::new(&mesh.vertices, &mesh.tets, &sc.media, sc.gravity)?;
                solver
                    .pressure
                    .iter_mut()
                    .for_each(|p| *p = sc.initial_pressure);
                for (_, vertices, value, amp) in &sc.pressure {
                    solver.set_pressure_boundary(vertices, value * amp.at(0.0));
                }
                for (faces, flux) in &sc.flux {
                    solver.add_flux_boundary(&mesh.vertices, faces, *flux);
                }
                for &(v, rate) in &sc.sources {
                    solver.source[v as usize] += rate;
                }
                let stable = solver.stable_step();
                if sc.rigid && sc.implicit && sc.dt.is_none() {
                    return Err(CouplingError::Boundary(
                        "a rigid solid with the implicit seepage solver needs `seepage.dt`".into(),
                    ));
                }
                modules.push("seepage");
                let base_source = solver.source.clone();
                let mut user_held = vec![false; mesh.vertices.len()];
                for (_, vertices, _, _) in &sc.pressure {
                    for &v in vertices {
                        user_held[v as usize] = true;
                    }
                }
                Some(SeepageModule {
                    solver,
                    config: sc,
                    stable_dt: stable,
                    substeps: 0,
                    failure: None,
                    base_source,
                    leak_source: vec![0.0; mesh.vertices.len()],
                    tet_pressure: Vec::new(),
                    user_held,
                    stash: Vec::new(),
                    strain_v: vec![0.0; mesh.tets.len()],
                })
            }
        };
        let fracture = match cfg.fracture {
            None => None,
            Some(fc) => {
                let (Some(fd), Some(js)) = (fdem.as_ref(), joints.as_ref()) else {
                    return Err(CouplingError::Boundary(
                        "fracture flow needs joints: add a `joints` section with pre-existing fractures or fracturable regions".into(),
                    ));
                };
                if let Some(s) = &seepage
                    && s.config.rigid != fc.rigid
                {
                    return Err(CouplingError::Boundary(format!(
                        "seepage.solid and fracture_flow.solid disagree ({} and {}): the solid is either stepped or not",
                        if s.config.rigid { "Rigid" } else { "Coupled" },
                        if fc.rigid { "Rigid" } else { "Coupled" }
                    )));
                }
                if fc.rigid && fc.implicit && fc.dt.is_none() {
                    return Err(CouplingError::Boundary(
                        "a rigid solid with the implicit fracture-flow solver needs `fracture_flow.dt`".into(),
                    ));
                }
                let module = FractureModule::new(
                    fc,
                    fd,
                    js,
                    &state.position,
                    &mesh.vertices,
                    seepage.is_some(),
                    wall_nodes,
                )?;
                modules.push("fracture-flow");
                Some(module)
            }
        };
        let mut integrator = integrator;
        if let Some(f) = fracture.as_ref().filter(|f| f.config.rigid) {
            // the solid is not stepped: the model's step is the fluid step
            modules.retain(|m| *m != "mechanics");
            let stable = f.flow.stable_step();
            integrator.dt = match (f.config.implicit, f.config.dt) {
                (true, dt) => dt.unwrap_or(stable),
                (false, Some(dt)) => dt,
                (false, None) => m.dt_factor * stable,
            };
            if !integrator.dt.is_finite() {
                return Err(CouplingError::Boundary(
                    "the fracture network has no flow to set a step by: give `fracture_flow.dt`"
                        .into(),
                ));
            }
        } else if let Some(s) = seepage.as_ref().filter(|s| s.config.rigid) {
            // the solid is not stepped: the model's step is the seepage step
            modules.retain(|m| *m != "mechanics");
            integrator.dt = match (s.config.implicit, s.config.dt) {
                (true, dt) => dt.unwrap_or(s.stable_dt),
                (false, Some(dt)) => {
                    if dt > s.stable_dt {
                        warnings.push(format!(
                            "seepage dt {dt:.4e} s exceeds the explicit stable step {:.4e} s: each step is taken in {} explicit substeps (the implicit solver needs none)",
                            s.stable_dt,
                            (dt / s.stable_dt).ceil()
                        ));
                    }
                    dt
                }
                (false, None) => m.dt_factor * s.stable_dt,
            };
        }
        if let Some(f) = fracture.as_ref().filter(|f| !f.config.implicit) {
            let limit = f.flow.stable_step();
            if limit < integrator.dt {
                warnings.push(format!(
                    "the explicit fracture-flow step {limit:.4e} s is below the model step {:.4e} s: it is subcycled about {} times per step (the implicit solver needs none)",
                    integrator.dt,
                    (integrator.dt / limit).ceil()
                ));
            }
        }
        if let Some(s) = seepage
            .as_ref()
            .filter(|s| !s.config.rigid && !s.config.implicit && s.stable_dt < integrator.dt)
        {
            warnings.push(format!(
                "the explicit seepage step {:.4e} s is below the mechanical step: it is subcycled",
                s.stable_dt
            ));
        }
        let mut fracture = fracture;
        if let (Some(f), Some(js)) = (fracture.as_mut(), joints.as_ref())
            && !f.config.rigid
        {
            // the room the step leaves: the central-difference limit ω² = (4 − 2α Δt)/Δt² at the
            // step taken, less the solid's bound
            let dt = integrator.dt;
            let allowed = (4.0 - 2.0 * alpha_max * dt) / (dt * dt);
            let solid = w_tets * w_tets + w2_joints;
            let n = f.set_spare((allowed - solid).max(0.0), js, &state.position, &state.mass);
            if n > 0 {
                warnings.push(format!(
                    "the fluid in {n} fracture vertices is stiffer than the mechanical step resolves (K_f A²/(V m) above the room ω² the step leaves): their fluid bulk modulus is scaled down (down to {:.2e} of K_f) so the coupling stays stable, the volume balance exact; lower time.safety or raise aperture_min to need less",
                    f.min_bulk_ratio
                ));
            }
        }
        let mut seepage = seepage;
        if let Some(s) = seepage.as_mut().filter(|s| s.config.implicit) {
            s.solver.prefactor(integrator.dt)?;
        }
        Ok(Model {
            mesh,
            fdem,
            joints,
            seepage,
            fracture,
            contact,
            boundary_faces,
            tets,
            state,
            integrator,
            stable_dt,
            omega_fundamental,
            modules: modules.into_iter().map(String::from).collect(),
            profile: StepProfile::default(),
            mass_scaling: m.mass_scaling,
            warnings,
        })
    }

    /// The modules this model built, in step order.
    pub fn modules(&self) -> &[String] {
        &self.modules
    }

    /// The time step in use (s).
    pub fn dt(&self) -> f64 {
        self.integrator.dt
    }

    /// The bytes one mechanical step must move between memory and the cores (tetrahedra, joints
    /// and the integrator; fluid and contact not included): the layout's floor on the step time is
    /// this over the memory bandwidth. See DESIGN §5 and `cargo xtask bench`.
    pub fn step_bytes(&self) -> usize {
        let nodes = self.state.len();
        self.tets.step_bytes()
            + self.joints.as_ref().map_or(0, |j| j.step_bytes(nodes))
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

    /// One explicit step (DESIGN §3.6).
    pub fn step(&mut self) {
        let rigid = self.rigid();
        let mut clock = std::time::Instant::now();
        let mut prof = self.profile;
        if !rigid {
            // the first pass overwrites the forces of the last step (no separate clearing)
            self.tets
                .set_forces(&self.state.position, &mut self.state.force);
            lap(&mut prof.mechanics, &mut clock);
            if let Some(j) = &mut self.joints {
                j.add_forces(
                    &self.state.position,
                    &mut self.state.force,
                    self.integrator.time,
                );
                if let Some(f) = &self.fracture {
                    f.add_pressure_forces(j, &self.state.position, &mut self.state.force);
                }
                lap(&mut prof.joints, &mut clock);
            }
            if let Some(c) = &mut self.contact {
                // broad phase when a node has used up the buffer, then the narrow phase
                if c.needs_rebuild(&self.state.position) {
                    let surface = contact_surface(
                        &self.boundary_faces,
                        self.joints.as_ref(),
                        self.fdem.as_ref(),
                    );
                    c.rebuild(&self.state.position, &surface);
                }
                c.add_forces(
                    &self.state.position,
                    &self.state.velocity,
                    &self.state.mass,
                    self.integrator.dt,
                    &mut self.state.force,
                );
                lap(&mut prof.contact, &mut clock);
            }
            if let Some(s) = &mut self.seepage {
                tet_biot_pressure(
                    &self.mesh.tets,
                    &s.config.biot,
                    &s.solver.pressure,
                    &mut s.tet_pressure,
                );
                add_biot_forces(&self.tets, &s.tet_pressure, &mut self.state.force);
                if let (true, Some(js), Some(fdem)) =
                    (s.config.pore_pressure_on_joints, &self.joints, &self.fdem)
                {
                    add_joint_pore_pressure(
                        js,
                        fdem,
                        &s.tet_pressure,
                        self.fracture.as_ref().map(|f| f.in_network()),
                        &self.state.position,
                        &mut self.state.force,
                    );
                }
                lap(&mut prof.matrix_flow, &mut clock);
            }
            self.integrator.add_external_forces(&mut self.state);
            self.integrator.advance(&mut self.state);
            lap(&mut prof.mechanics, &mut clock);
        } else {
            self.integrator.time += self.integrator.dt;
            self.integrator.steps += 1;
        }
        let dt = self.integrator.dt;
        let t = self.integrator.time;
        if let Some(s) = &mut self.seepage {
            for (_, vertices, value, amp) in &s.config.pressure {
                s.solver.set_pressure_boundary(vertices, value * amp.at(t));
            }
            if !rigid {
                // Biot source: −α ∂ε_v/∂t over each tetrahedron, a quarter to each vertex
                s.solver.source.copy_from_slice(&s.base_source);
                for e in 0..self.tets.len() {
                    let f = self.tets.deformation_gradient(&self.state.position, e);
                    let ev = f[0][0] + f[1][1] + f[2][2] - 3.0;
                    let rate = (ev - s.strain_v[e]) / dt;
                    s.strain_v[e] = ev;
                    let q = -s.config.biot[e] * rate * self.tets.volume[e] / 4.0;
                    for &v in &self.mesh.tets[e] {
                        s.solver.source[v as usize] += q;
                    }
                }
            }
        }
        if self.seepage.is_some() {
            lap(&mut prof.matrix_flow, &mut clock);
        }
        match (&mut self.fracture, &self.joints, &self.fdem) {
            (Some(f), Some(j), Some(fd)) => {
                // new fracture faces join, then fracture flow and matrix flow with the leak-off
                f.grow(fd, j, &self.state.position);
                f.step(
                    j,
                    &self.state.position,
                    &self.state.mass,
                    t,
                    dt,
                    self.seepage.as_mut(),
                );
                // the matrix flow runs inside, with the leak-off: counted here
                lap(&mut prof.fracture_flow, &mut clock);
            }
            _ => {
                if let Some(s) = &mut self.seepage {
                    s.advance(dt);
                    lap(&mut prof.matrix_flow, &mut clock);
                }
            }
        }
        self.profile = prof;
    }

    /// Notes on the run so far: what happened that a user would not expect and should know
    /// (not errors: the run is sound). Today: a fracture that never filled because the leak-off
    /// outpaces the injection; broken joints whose faces slid or turned so far that their pairing
    /// was released while the scene has no general contact.
    pub fn notes(&self) -> Vec<String> {
        let mut notes: Vec<String> = self.fracture.iter().filter_map(|f| f.note()).collect();
        if let Some(j) = &self.joints {
            let n = j.released_count();
            if n > 0 && self.contact.is_none() {
                notes.push(format!(
                    "{n} points of broken joints slid by more than half their joint's size, or their faces turned by more than 10° against each other, and were released (their node pairing no longer describes the contact); the scene has no general contact, so the faces they leave can pass through each other: add `contact: Contact(mode: Full, …)` where fragments move this far"
                ));
            }
        }
        notes
    }

    /// The fluid account of the whole model (fracture and matrix together), when it has a fluid.
    pub fn fluid_balance(&self) -> Option<FluidBalance> {
        if self.seepage.is_none() && self.fracture.is_none() {
            return None;
        }
        let mut b = FluidBalance::default();
        if let Some(s) = &self.seepage {
            let m = s.solver.balance;
            b.matrix_stored = m.stored;
            b.entered += m.injected + m.boundary;
        }
        if let Some(f) = &self.fracture {
            let fb = f.flow.balance;
            b.fracture_stored = fb.stored - fb.initial;
            b.fracture_initial = fb.initial;
            b.entered += fb.injected + fb.held;
            b.leaked = fb.leaked;
            // what leaks off enters the matrix (counted there as a source or a held-vertex
            // inflow) or leaves the model: either way it is not an external inflow
            b.entered -= fb.leaked;
        }
        Some(b)
    }

    /// Checks the state for what cannot be continued: a failed solve, non-finite pressures,
    /// positions or velocities, an inverted tetrahedron, a kinetic-energy blow-up (a node faster
    /// than the P-wave speed) and a fluid mass imbalance above [`FLUID_BALANCE_LIMIT`]. The
    /// message names the node or element and its place, the likely cause and the fix.
    pub fn check(&self) -> Result<(), Instability> {
        let bad = |what: String| Instability {
            time: self.time(),
            step: self.integrator.steps,
            what,
        };
        if let Some(f) = self.seepage.as_ref().and_then(|s| s.failure.as_ref()) {
            return Err(bad(format!("the implicit seepage solve failed: {f}")));
        }
        if let Some(f) = self.fracture.as_ref().and_then(|s| s.failure.as_ref()) {
            return Err(bad(format!("the implicit fracture-flow solve failed: {f}")));
        }
        if let Some(f) = &self.fracture
            && let Some(d) = f.flow.pressure.iter().position(|p| !p.is_finite())
        {
            return Err(bad(format!(
                "fracture vertex {} has a non-finite pressure (likely cause: an explicit fracture-flow step above its limit)",
                f.flow.dof_vertex[d]
            )));
        }
        if let Some(s) = &self.seepage
            && let Some(i) = s.solver.pressure.iter().position(|p| !p.is_finite())
        {
            return Err(bad(format!(
                "vertex {i} has a non-finite pore pressure (likely cause: an explicit seepage step above its limit)"
            )));
        }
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
        // A kinetic-energy blow-up: a node faster than the fastest wave of the rock moves at a
        // strain of order one per wave transit, which no elastic state of the mesh produces; it is
        // what an unstable step looks like before it overflows.
        let c_p = self
            .tets
            .lame
            .iter()
            .zip(&self.tets.density)
            .map(|(l, rho)| (l[0] + 2.0 * l[1]) / rho)
            .fold(0.0_f64, f64::max)
            .sqrt();
        let (i, v2) = self
            .state
            .velocity
            .iter()
            .map(|v| v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
            .enumerate()
            .fold(
                (0, 0.0_f64),
                |a, (i, v2)| if v2 > a.1 { (i, v2) } else { a },
            );
        if v2 > c_p * c_p {
            let x = self.state.position[i];
            return Err(bad(format!(
                "kinetic-energy blow-up (kinetic energy {:.3e} J): node {i} at ({:.4e}, {:.4e}, {:.4e}) m moves at {:.3e} m/s, faster than the P-wave speed of the rock ({c_p:.3e} m/s) (likely cause: a stiffness the stable step does not see, such as a contact or joint penalty or a stiff fluid, or a step above the stable limit; fix: lower time.safety, lower the penalty, or add damping)",
                self.kinetic_energy(),
                x[0],
                x[1],
                x[2],
                v2.sqrt()
            )));
        }
        let (e, j) = self.tets.min_jacobian(&self.state.position);
        if j.is_nan() || j <= 0.0 {
            let c = self.tets.nodes[e].iter().fold([0.0; 3], |c, &n| {
                let x = self.state.position[n as usize];
                [c[0] + x[0] / 4.0, c[1] + x[1] / 4.0, c[2] + x[2] / 4.0]
            });
            return Err(bad(format!(
                "tetrahedron {e} near ({:.4e}, {:.4e}, {:.4e}) m inverted (volume ratio {j:.3e}; likely cause: a load too large or too sudden for the mesh, or a step too large; fix: ramp the load (amplitude), lower time.safety or add damping)",
                c[0], c[1], c[2]
            )));
        }
        if let Some(b) = self.fluid_balance() {
            let err = b.relative_error();
            if err.is_nan() || err > FLUID_BALANCE_LIMIT {
                return Err(bad(format!(
                    "the fluid mass balance is off by {err:.3e} (relative; at most {FLUID_BALANCE_LIMIT:.0e} is round-off): stored {:.6e} m³ against {:.6e} m³ entered (likely cause: a fluid step above its limit or a failed solve; fix: use the implicit solver (`implicit: true`) or lower time.safety)",
                    b.fracture_stored + b.matrix_stored,
                    b.entered
                )));
            }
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

    /// Work done on the joints so far (J): stored in intact ones, dissipated by breaking and
    /// friction. Zero without joints.
    pub fn joint_work(&self) -> f64 {
        self.joints.as_ref().map_or(0.0, |j| j.work())
    }
}

/// The contact surface: the free faces of the mesh and both faces of every broken joint, on the
/// split nodes, each with its tetrahedron.
fn contact_surface(
    boundary: &[([u32; 3], u32)],
    joints: Option<&JointSet>,
    fdem: Option<&FdemMesh>,
) -> Vec<([u32; 3], u32)> {
    let mut out = boundary.to_vec();
    if let (Some(j), Some(f)) = (joints, fdem) {
        for (k, jf) in f.joints.iter().enumerate() {
            if j.broken[k] {
                out.push((jf.a, jf.tet_a));
                out.push((jf.b, jf.tet_b));
            }
        }
    }
    out
}

/// α p̄ of each tetrahedron into `out`, p̄ the mean pore pressure of its four vertices (P1
/// pressure, constant-strain element): the value its Biot forces and its joints' pore pressure use.
fn tet_biot_pressure(vertices_of: &[[u32; 4]], biot: &[f64], pressure: &[f64], out: &mut Vec<f64>) {
    out.clear();
    out.extend(
        vertices_of
            .iter()
            .zip(biot)
            .map(|(vs, a)| a * 0.25 * vs.iter().map(|&v| pressure[v as usize]).sum::<f64>()),
    );
}

/// Biot's total stress σ = σ' − αpI: each tetrahedron adds α p̄ V ∇N_a to its nodes (`tet_pressure`
/// from [`tet_biot_pressure`]; DESIGN §3.4) — as if α p̄ pushed every face out, A/3 at each corner.
fn add_biot_forces(tets: &ElasticTets, tet_pressure: &[f64], force: &mut [[f64; 3]]) {
    for e in 0..tets.len() {
        let w = tets.volume[e] * tet_pressure[e];
        if w == 0.0 {
            continue;
        }
        let d = &tets.dm_inv[e];
        let n = tets.nodes[e];
        for k in 0..3 {
            // ∇N_1..3 are the rows of D_m⁻¹; ∇N_0 = −Σ
            let g = [d[0][k], d[1][k], d[2][k]];
            force[n[0] as usize][k] -= w * (g[0] + g[1] + g[2]);
            force[n[1] as usize][k] += w * g[0];
            force[n[2] as usize][k] += w * g[1];
            force[n[3] as usize][k] += w * g[2];
        }
    }
}

/// The pore pressure on the joints (effective stress). Biot's −αpI in the tetrahedra presses on
/// the joints between them by αp, so that without this a joint carries the total traction σ·n and
/// a rise of the pore pressure closes it. Here each joint outside the fracture network (`skip`)
/// gets the pore pressure back on its two faces, pushing them apart, and then carries the
/// effective traction σ'·n = σ·n + αp n: it softens and breaks by the effective stress, as the
/// Haimson–Fairhurst breakdown of a permeable wall assumes. The pressure is uniform over the
/// joint, (α_a p̄_a + α_b p̄_b)/2 from its two tetrahedra, p̄ the mean of a tetrahedron's four
/// vertices — the same P0 value the tetrahedra's Biot forces use (`add_biot_forces`: α p̄ A/3 out
/// through each face corner), so that a pressure uniform over the two cancels exactly and a
/// gradient leaves the seepage force α∇p. The consistent P1 face pressure tried first did not
/// match the tetrahedra's P0 forces vertex by vertex: a pressure raised at one vertex then
/// squeezed the tetrahedra around it, whose volumetric strain raised it further (Biot), and on the
/// permeable breakdown case the pore pressure beside the wall's edges grew to twice the well's.
/// Network joints carry the fracture fluid's pressure instead (`FractureModule`).
fn add_joint_pore_pressure(
    joints: &JointSet,
    fdem: &FdemMesh,
    tet_pressure: &[f64],
    skip: Option<&[bool]>,
    x: &[[f64; 3]],
    force: &mut [[f64; 3]],
) {
    for (j, (jt, face)) in joints.joints.iter().zip(&fdem.joints).enumerate() {
        if skip.is_some_and(|s| s[j]) {
            continue;
        }
        let p = 0.5 * (tet_pressure[face.tet_a as usize] + tet_pressure[face.tet_b as usize]);
        fracture::push_faces_apart(jt, x, [p; 3], force);
    }
}

/// Snap-back check of the joint law: the elastic energy per area stored at the peak (⅔ f_t o_p in
/// opening, ⅔ c s_p in slip, both growing with the joint size h) must stay below G_I (G_II), or the
/// softening cannot be followed stably. Reports the largest joint and the fix.
fn snap_back_warnings(set: &JointSet) -> Vec<String> {
    let h = set.joints.iter().map(|j| j.h).fold(0.0, f64::max);
    let mut out = Vec::new();
    for law in &set.laws {
        let (p, ft, c) = (law.penalty(), law.tensile_strength(), law.cohesion());
        let e_i = law.peak_energy(h);
        if e_i >= law.g_i() {
            out.push(format!(
                "joint law snaps back in mode I: at h = {h:.3e} m the elastic energy at peak ⅔ f_t o_p = {e_i:.3e} J/m² exceeds G_I = {:.3e} J/m²; raise the penalty above {:.3e} Pa or refine joints below h = {:.3e} m",
                law.g_i(),
                4.0 * h * ft * ft / (3.0 * law.g_i()),
                3.0 * p * law.g_i() / (4.0 * ft * ft)
            ));
        }
        let e_ii = 2.0 / 3.0 * c * (2.0 * h * c / p);
        if e_ii >= law.g_ii() {
            out.push(format!(
                "joint law snaps back in mode II: at h = {h:.3e} m the elastic energy at peak ⅔ c s_p = {e_ii:.3e} J/m² exceeds G_II = {:.3e} J/m²; raise the penalty above {:.3e} Pa or refine joints below h = {:.3e} m",
                law.g_ii(),
                4.0 * h * c * c / (3.0 * law.g_ii()),
                3.0 * p * law.g_ii() / (4.0 * c * c)
            ));
        }
    }
    out
}

/// Carries constraints (on mesh vertices) and face loads (on outward boundary faces of mesh
/// vertices) over to the split nodes: a vertex's constraint holds all its nodes; a boundary face
/// acts on the nodes of its one tetrahedron.
fn carry_boundaries(
    mesh: &TetMesh,
    topo: &Topology,
    fdem: &FdemMesh,
    constraints: Vec<Constraint>,
    loads: Vec<FaceLoad>,
) -> Result<(Vec<Constraint>, Vec<FaceLoad>), CouplingError> {
    let nv = mesh.vertices.len();
    let mut offsets = vec![0usize; nv + 1];
    for &v in &fdem.node_vertex {
        offsets[v as usize + 1] += 1;
    }
    for v in 0..nv {
        offsets[v + 1] += offsets[v];
    }
    let mut fill = offsets.clone();
    let mut of_vertex = vec![0u32; fdem.node_vertex.len()];
    for (node, &v) in fdem.node_vertex.iter().enumerate() {
        of_vertex[fill[v as usize]] = node as u32;
        fill[v as usize] += 1;
    }
    let constraints = constraints
        .into_iter()
        .map(|mut c| {
            c.nodes = c
                .nodes
                .iter()
                .flat_map(|&v| {
                    of_vertex[offsets[v as usize]..offsets[v as usize + 1]]
                        .iter()
                        .copied()
                })
                .collect();
            c
        })
        .collect();
    let mut out = Vec::with_capacity(loads.len());
    for l in loads {
        let mut faces = Vec::with_capacity(l.faces.len());
        for f in &l.faces {
            let mut key = *f;
            key.sort_unstable();
            let face = topo
                .faces
                .binary_search_by(|g| g.vertices.cmp(&key))
                .ok()
                .map(|i| topo.faces[i])
                .filter(|g| g.is_boundary())
                .ok_or_else(|| {
                    CouplingError::Boundary(format!(
                        "load {:?} acts on face {f:?}, which is not on the boundary of the mesh",
                        l.name
                    ))
                })?;
            let tet = face.tet.0 as usize;
            faces.push(f.map(|v| {
                let k = mesh.tets[tet].iter().position(|&w| w == v).unwrap_or(0);
                fdem.tets[tet][k]
            }));
        }
        out.push(FaceLoad::new(
            l.name.clone(),
            faces,
            l.kind,
            l.amplitude.clone(),
            &fdem.nodes,
        ));
    }
    Ok((constraints, out))
}
