//! From a parsed [`Scene`] to a mesh and a [`ModelConfig`]: `mesh.rs` loads or generates the
//! mesh and finds its surfaces, `solid.rs` the materials, stresses and contact, `boundary.rs`
//! the mechanical boundary conditions, and `joints.rs`, `seepage.rs`, `fracture.rs` the
//! configurations of those modules. Every error names the scene file, the line and the column
//! of what it is about.

mod boundary;
mod fracture;
mod joints;
mod mesh;
mod seepage;
mod solid;

use std::path::Path;

use crate::spans::locate_path;

use hfdem_coupling::{MechanicsConfig, ModelConfig};
use hfdem_mech::{Amplitude, StrainMeasure};
use hfdem_mesh::{TetMesh, Topology};

use crate::{AmplitudeSpec, Limits, MeshOrder, MeshSource, OutputSpec, Scene, SceneError, Strain};

pub use mesh::load_mesh;

/// A scene made ready to run.
#[derive(Debug)]
pub struct Built {
    pub mesh: TetMesh,
    pub config: ModelConfig,
    /// End time (s), if given.
    pub end: Option<f64>,
    /// Step count, if given.
    pub steps: Option<u64>,
    pub output: OutputSpec,
    /// For each tetrahedron of `mesh`, its number in the mesh file or generator (a mesh file is
    /// renumbered for locality by default; see [`MeshOrder`]).
    pub source_tet: Vec<u32>,
}

/// The box faces a boundary condition may name on any mesh.
pub const BOX_FACES: [&str; 6] = ["xmin", "xmax", "ymin", "ymax", "zmin", "zmax"];

/// The error for the part of the scene at `at`, a scene path such as `boundary[3].on` (see
/// [`crate::spans`]): its file, line and column, and the message.
fn invalid(path: &Path, text: &str, at: &str, message: String) -> SceneError {
    let (line, col) = locate_path(text, at);
    SceneError::Invalid {
        path: path.to_path_buf(),
        line,
        col,
        message,
    }
}

/// The entry for `region` and its index: the one naming it, else the one for `"*"`.
fn for_region<'a, T>(
    items: &'a [T],
    region: &str,
    name: impl Fn(&T) -> &str,
) -> Option<(usize, &'a T)> {
    let mut all = items.iter().enumerate();
    all.clone()
        .find(|(_, m)| name(m) == region)
        .or_else(|| all.find(|(_, m)| name(m) == "*"))
}

fn amplitude(a: &AmplitudeSpec) -> Amplitude {
    match a {
        AmplitudeSpec::Constant => Amplitude::Constant,
        AmplitudeSpec::Ramp { duration } => Amplitude::Ramp {
            duration: duration.0,
        },
        AmplitudeSpec::SmoothRamp { duration } => Amplitude::SmoothRamp {
            duration: duration.0,
        },
        AmplitudeSpec::Hann { duration } => Amplitude::Hann {
            duration: duration.0,
        },
        AmplitudeSpec::Table(t) => Amplitude::Table(t.clone()),
    }
}

/// Renumbers a mesh file's tetrahedra for locality unless the scene says otherwise: for each
/// tetrahedron, its number in the source.
fn source_order(scene: &Scene, mesh: &mut TetMesh) -> Vec<u32> {
    let renumber = match scene.mesh_order {
        MeshOrder::Auto => matches!(scene.mesh, MeshSource::File { .. }),
        MeshOrder::Hilbert => true,
        MeshOrder::AsGiven => false,
    };
    if renumber {
        mesh.renumber_along_hilbert()
    } else {
        (0..mesh.tets.len() as u32).collect()
    }
}

/// Builds the mesh and the model configuration of `scene` within this machine's [`Limits`].
/// `text` is the scene's source (for the line and column of errors) and `path` its file (for
/// errors and relative mesh paths).
pub fn build(scene: &Scene, text: &str, path: &Path) -> Result<Built, SceneError> {
    build_within(scene, text, path, &Limits::default())
}

/// [`build`] within the given limits (the mesh's size is checked before it is generated).
pub fn build_within(
    scene: &Scene,
    text: &str,
    path: &Path,
    limits: &Limits,
) -> Result<Built, SceneError> {
    if scene.time.end.is_none() && scene.time.steps.is_none() {
        return Err(invalid(
            path,
            text,
            "time",
            "time needs `end` (s) or `steps` (or both)".into(),
        ));
    }
    for (k, name) in scene.output.fields.iter().flatten().enumerate() {
        if !crate::FIELD_NAMES.contains(&name.as_str()) {
            return Err(invalid(
                path,
                text,
                &format!("output.fields[{k}]"),
                format!(
                    "there is no field {name:?} to write; fields: {}",
                    crate::FIELD_NAMES.join(", ")
                ),
            ));
        }
    }
    if let Some(js) = &scene.joints
        && let Some((k, b)) = scene
            .boundary
            .iter()
            .enumerate()
            .find(|(_, b)| js.mirror.iter().any(|m| m == b.on()))
    {
        return Err(invalid(
            path,
            text,
            &format!("boundary[{k}]"),
            format!(
                "{:?} is a mirror plane of the joints: its nodes follow the fracture on it, so no other condition may hold them; remove this one (the mirror already keeps the body symmetric there)",
                b.on()
            ),
        ));
    }
    let mut mesh = load_mesh(scene, text, path, limits)?;
    let source_tet = source_order(scene, &mut mesh);
    let topo = Topology::build(&mesh);
    let materials = solid::tet_materials(scene, &mesh, text, path)?;
    let prestress = solid::prestress(scene, &mesh, text, path)?;
    let held = boundary::conditions(scene, &mesh, &topo, text, path)?;
    let initial_velocity = solid::initial_velocities(scene, &mesh, text, path)?;
    let mechanics = MechanicsConfig {
        materials,
        strain: match scene.strain {
            Strain::GreenLagrange => StrainMeasure::GreenLagrange,
            Strain::Small => StrainMeasure::Small,
        },
        prestress,
        damping: solid::damping(scene),
        constraints: held.constraints,
        region_constraints: held.region_constraints,
        platens: held.platens,
        face_loads: held.face_loads,
        gravity: scene.gravity,
        dt_factor: scene.time.safety.0,
        mass_scaling: solid::mass_scaling(scene),
        initial_velocity,
    };
    let config = ModelConfig {
        mechanics,
        joints: match &scene.joints {
            None => None,
            Some(js) => Some(joints::config(js, &mesh, &topo, text, path)?),
        },
        seepage: match &scene.seepage {
            None => None,
            Some(sp) => Some(seepage::config(sp, scene, &mesh, &topo, text, path)?),
        },
        fracture: match &scene.fracture_flow {
            None => None,
            Some(fs) => Some(fracture::config(fs, scene, &mesh, &topo, text, path)?),
        },
        contact: solid::contact_mode(scene, &mesh),
    };
    Ok(Built {
        mesh,
        config,
        end: scene.time.end.map(|e| e.0),
        steps: scene.time.steps,
        output: scene.output.clone(),
        source_tet,
    })
}
