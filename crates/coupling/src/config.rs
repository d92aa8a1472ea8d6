//! What a model is built from: one configuration struct per module, assembled by the caller
//! (`hfdem-scene` from a scene file, or a program directly).

use hfdem_joint::JointLaw;
use hfdem_mech::{Constraint, Damping, FaceLoad, Material, StrainMeasure};

use crate::FractureFlowConfig;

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
    /// Planes of symmetry on the boundary with joints on them (a fracture on the plane, the rock
    /// beyond it this one's mirror image): per plane its name and its boundary faces (mesh
    /// vertices).
    pub mirrors: Vec<(String, Vec<[u32; 3]>)>,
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

/// Which contact a model runs.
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
