//! The scene schema, version 1. Documented field by field in `docs/scene.md`.
//!
//! Values with a range are newtypes whose deserialisation checks the range, so that a bad value is
//! reported at its line and column in the file.

use serde::{Deserialize, Deserializer, de::Error as _};

use crate::finite::{box_cells, finite, table};

mod fluids;
pub use fluids::*;

macro_rules! checked {
    ($(#[$doc:meta])* $name:ident, |$v:ident| $ok:expr, $what:expr) => {
        $(#[$doc])*
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct $name(pub f64);
        impl<'de> Deserialize<'de> for $name {
            fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                let $v = f64::deserialize(d)?;
                if $ok { Ok($name($v)) } else { Err(D::Error::custom(format!("{} {} is not allowed: {}", stringify!($name), $v, $what))) }
            }
        }
    };
}

checked!(
    /// A strictly positive finite number.
    Positive, |v| v > 0.0 && v.is_finite(), "it must be a finite number > 0");
checked!(
    /// A non-negative finite number.
    NonNegative, |v| v >= 0.0 && v.is_finite(), "it must be a finite number ≥ 0");
checked!(
    /// Poisson's ratio, −1 < ν < 0.5.
    PoissonRatio, |v| v > -1.0 && v < 0.5, "Poisson's ratio must lie in (-1, 0.5)");
checked!(
    /// The safety factor on the stable time step, 0 < f ≤ 1.
    StepFactor, |v| v > 0.0 && v <= 1.0, "the time-step factor must lie in (0, 1]; above 1 the explicit scheme is unstable");
checked!(
    /// A fraction of critical damping, 0 ≤ ξ ≤ 10.
    DampingFraction, |v| (0.0..=10.0).contains(&v), "the damping fraction must lie in [0, 10]");
checked!(
    /// Mesh jitter as a fraction of the cell size, in [0, 0.4].
    Jitter, |v| (0.0..=0.4).contains(&v), "jitter must lie in [0, 0.4] of the cell size");
checked!(
    /// An angle in degrees, 0 ≤ φ < 90.
    Degrees, |v| (0.0..90.0).contains(&v), "the angle must lie in [0, 90) degrees");
checked!(
    /// A density scaling factor ≥ 1 (1: none).
    MassScaling, |v| v >= 1.0 && v.is_finite(), "the mass scaling multiplies the density: it must be a finite factor ≥ 1 (1: none)");
checked!(
    /// A grading ratio ≥ 1.
    Ratio, |v| (1.0..=10.0).contains(&v), "the grading ratio must lie in [1, 10]");

fn one() -> u32 {
    1
}
fn half() -> StepFactor {
    StepFactor(0.5)
}
fn unit_min() -> [f64; 3] {
    [0.0; 3]
}
fn unit_max() -> [f64; 3] {
    [1.0; 3]
}
fn default_cells() -> [usize; 3] {
    [8, 8, 8]
}
fn default_seed() -> u64 {
    1
}
fn yes() -> bool {
    true
}
fn out_dir() -> String {
    "out".into()
}

/// A scene: what to simulate and what to write.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Schema version; this hfdem reads 1.
    #[serde(default = "one")]
    pub version: u32,
    #[serde(default)]
    pub title: String,
    pub mesh: MeshSource,
    /// The order of the mesh's tetrahedra and vertices in memory: `Auto` (default) renumbers a
    /// mesh file along a Hilbert curve and keeps the box generator's order (already local);
    /// `Hilbert` renumbers any mesh (the results are the same up to the order of floating-point
    /// sums; the VTU's `source_element` field gives each cell's number in the source);
    /// `AsGiven` keeps the file's or the generator's order.
    #[serde(default)]
    pub mesh_order: MeshOrder,
    pub materials: Vec<MaterialSpec>,
    #[serde(default)]
    pub strain: Strain,
    #[serde(default)]
    pub damping: DampingSpec,
    #[serde(default)]
    pub in_situ: Vec<InSitu>,
    #[serde(default)]
    pub boundary: Vec<Boundary>,
    /// Joint elements (FDEM): fracturable regions, interfaces, pre-existing fractures. None by
    /// default: an elastic scene builds no joints.
    #[serde(default)]
    pub joints: Option<JointsSpec>,
    /// Darcy flow in the rock matrix. None by default: a dry rock runs no seepage.
    #[serde(default)]
    pub seepage: Option<SeepageSpec>,
    /// Cubic-law flow in the fracture network (broken and pre-existing joints), injection and
    /// leak-off. None by default.
    #[serde(default)]
    pub fracture_flow: Option<FractureFlowSpec>,
    /// General contact between fragments (parry3d broad phase, penalty, friction). None by
    /// default.
    #[serde(default)]
    pub contact: Option<ContactSpec>,
    /// Initial velocity of regions (m/s).
    #[serde(default)]
    pub initial_velocity: Vec<InitialVelocity>,
    /// Gravity acceleration (m/s²), e.g. (0, 0, -9.81); none by default.
    #[serde(default)]
    #[serde(deserialize_with = "finite")]
    pub gravity: Option<[f64; 3]>,
    pub time: TimeSpec,
    #[serde(default)]
    pub output: OutputSpec,
}

/// The order of a mesh's elements and vertices in memory (see [`Scene::mesh_order`]).
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, Default)]
pub enum MeshOrder {
    /// `Hilbert` for a mesh file, `AsGiven` for the box generator, whose lexicographic order
    /// steps as fast as the renumbered one (`cargo bench --bench mech -- mesh-order`).
    #[default]
    Auto,
    /// Renumbered along a Hilbert curve through the element centroids.
    Hilbert,
    /// The order of the mesh file or of the box generator.
    AsGiven,
}

/// Where the mesh comes from.
#[derive(Clone, Debug, Deserialize, PartialEq)]
pub enum MeshSource {
    /// A Gmsh `.msh` file (4.1 ASCII/binary or 2.2 ASCII), relative to the scene file.
    File { path: String },
    /// The built-in box generator.
    Box(BoxMesh),
    /// Several boxes as separate bodies (their vertices apart; they meet only by contact). Each
    /// box's `name` names its region (default `box0`, `box1`, …) and prefixes its surfaces.
    Boxes(Vec<BoxMesh>),
}

/// A box of hexahedra split into six tetrahedra each.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, rename = "Box")]
pub struct BoxMesh {
    #[serde(default = "unit_min")]
    #[serde(deserialize_with = "finite")]
    pub min: [f64; 3],
    #[serde(default = "unit_max")]
    #[serde(deserialize_with = "finite")]
    pub max: [f64; 3],
    #[serde(default = "default_cells", deserialize_with = "box_cells")]
    pub cells: [usize; 3],
    #[serde(default = "zero_jitter")]
    pub jitter: Jitter,
    #[serde(default = "default_seed")]
    pub seed: u64,
    #[serde(default)]
    pub grading: Option<GradingSpec>,
    /// Two regions split by a plane (instead of the one region `rock`).
    #[serde(default)]
    pub layer: Option<LayerSpec>,
    /// The region name of this box in `Boxes`.
    #[serde(default)]
    pub name: Option<String>,
}

/// `Layer(axis: "z", at: 0.5, below: "lower", above: "upper")`: tetrahedra whose centroid lies below
/// the plane x[axis] = at form region `below`, the others region `above`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, rename = "Layer")]
pub struct LayerSpec {
    pub axis: Axis,
    #[serde(deserialize_with = "finite")]
    pub at: f64,
    pub below: String,
    pub above: String,
}

/// The joints of a scene.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, rename = "Joints")]
pub struct JointsSpec {
    /// Fracturable regions ("*" for all): own nodes per tetrahedron and a joint on every face.
    #[serde(default)]
    pub fracturable: Vec<String>,
    /// Joints on the faces between two regions too (default false).
    #[serde(default)]
    pub interfaces: bool,
    /// The law of every joint that no `region_laws` entry claims.
    pub law: JointLawSpec,
    /// Laws for the joints within and between named regions (a stronger layer, a weaker bed, a
    /// fracture path of its own toughness): a joint takes the first entry whose `regions` hold
    /// both of its tetrahedra's regions; default none.
    #[serde(default)]
    pub region_laws: Vec<RegionLawSpec>,
    /// Pre-existing fractures: joints born broken.
    #[serde(default)]
    pub pre_existing: Vec<PreExistingSpec>,
    /// Boundary planes of symmetry with a fracture on them (surface names or box faces, e.g.
    /// `["zmin"]`): the rock beyond the plane is taken as this one's mirror image, and every face
    /// of the plane carries a joint against that image, so a fracture on a plane of symmetry is
    /// modelled on one side — half the tetrahedra. The plane must be x, y or z = const, and the
    /// scene symmetric about it (no in-situ shear on it, no gravity across it, no leak-off into a
    /// matrix). Default none.
    #[serde(default)]
    pub mirror: Vec<String>,
}

/// A joint law for the joints whose two tetrahedra both lie in `regions`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, rename = "RegionLaw")]
pub struct RegionLawSpec {
    /// Region names (Gmsh physical volumes), at least one.
    pub regions: Vec<String>,
    pub law: JointLawSpec,
}

/// The joint law (docs/design.md §3.2).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, rename = "JointLaw")]
pub struct JointLawSpec {
    /// Penalty p (Pa), typically 10–100 E.
    pub penalty: Positive,
    /// Tensile strength f_t (Pa).
    pub tensile_strength: Positive,
    /// Cohesion c (Pa).
    pub cohesion: Positive,
    /// Friction angle φ of the intact joint (degrees).
    pub friction: Degrees,
    /// Mode I fracture energy G_I (J/m²).
    pub g_i: Positive,
    /// Mode II fracture energy G_II (J/m²).
    pub g_ii: Positive,
    /// Residual friction angle φ_r of broken joints (degrees).
    pub residual_friction: Degrees,
}

/// A pre-existing fracture: joints born broken (frictional, no strength). Unless `sealed`, its
/// faces are in the fracture network from the start.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(rename = "PreExisting")]
pub enum PreExistingSpec {
    /// Joints on a disc: `center` (m), `normal` (any length), `radius` (m); faces whose vertices are
    /// within `tolerance` (m, default 1e-6 of the mesh size) of the plane and whose centroid lies
    /// within the radius. `aperture`: initial hydraulic aperture (m, default 0).
    Disc {
        #[serde(deserialize_with = "finite")]
        center: [f64; 3],
        #[serde(deserialize_with = "finite")]
        normal: [f64; 3],
        radius: Positive,
        #[serde(default)]
        tolerance: Option<Positive>,
        #[serde(default = "zero_aperture")]
        aperture: NonNegative,
        /// Kept out of the fracture flow until its faces part by more than `aperture_min`
        /// (default false: in the network from the start).
        #[serde(default)]
        sealed: bool,
    },
    /// Joints on a planar polygon: `corners` in order (m, at least 3); faces whose vertices are
    /// within `tolerance` (m, default 1e-6 of the mesh size) of its plane and whose centroid lies
    /// inside it.
    Polygon {
        #[serde(deserialize_with = "finite")]
        corners: Vec<[f64; 3]>,
        #[serde(default)]
        tolerance: Option<Positive>,
        #[serde(default = "zero_aperture")]
        aperture: NonNegative,
        /// Kept out of the fracture flow until its faces part by more than `aperture_min`
        /// (default false: in the network from the start).
        #[serde(default)]
        sealed: bool,
    },
    /// Joints on a named surface of the mesh (a Gmsh physical surface).
    Surface {
        name: String,
        #[serde(default = "zero_aperture")]
        aperture: NonNegative,
        /// Kept out of the fracture flow until its faces part by more than `aperture_min`
        /// (default false: in the network from the start).
        #[serde(default)]
        sealed: bool,
    },
}

fn zero_aperture() -> NonNegative {
    NonNegative(0.0)
}

fn zero_jitter() -> Jitter {
    Jitter(0.0)
}

/// Grading of a box towards a plane or a disc.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(rename = "Grading")]
pub enum GradingSpec {
    /// Towards the plane x[axis] = at; axis is "x", "y" or "z".
    Plane {
        axis: Axis,
        #[serde(deserialize_with = "finite")]
        at: f64,
        ratio: Ratio,
    },
    /// Towards a disc of `radius` about `center` with normal along `axis`.
    Disc {
        axis: Axis,
        #[serde(deserialize_with = "finite")]
        center: [f64; 3],
        radius: Positive,
        ratio: Ratio,
    },
}

/// A coordinate axis, written "x", "y" or "z".
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(try_from = "String")]
pub enum Axis {
    X,
    Y,
    Z,
}

impl TryFrom<String> for Axis {
    type Error = String;
    fn try_from(s: String) -> Result<Axis, String> {
        match s.as_str() {
            "x" => Ok(Axis::X),
            "y" => Ok(Axis::Y),
            "z" => Ok(Axis::Z),
            _ => Err(format!(
                "axis {s:?} is not allowed: use \"x\", \"y\" or \"z\""
            )),
        }
    }
}

impl Axis {
    pub fn index(self) -> usize {
        match self {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        }
    }
}

/// An isotropic elastic material for a region ("*" for every region not named elsewhere).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, rename = "Material")]
pub struct MaterialSpec {
    pub region: String,
    /// kg/m³
    pub density: Positive,
    /// Young's modulus, Pa
    pub young: Positive,
    pub poisson: PoissonRatio,
}

/// Strain measure of the tetrahedra.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, Default)]
pub enum Strain {
    /// Green–Lagrange with St Venant–Kirchhoff (rotation-correct; default).
    #[default]
    GreenLagrange,
    /// Infinitesimal strain (linear elasticity; for verification).
    Small,
}

/// Damping of the nodal equation M ẍ + C ẋ = F.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Default)]
#[serde(rename = "Damping")]
pub enum DampingSpec {
    /// No damping (dynamics). Default.
    #[default]
    None,
    /// The seed paper's critical damping μ = 2h√(ρE) per element (dynamic relaxation).
    Seed,
    /// A fraction of critical damping of the fundamental mode (1 is the fastest relaxation).
    Critical(DampingFraction),
    /// A mass-proportional rate α (1/s): C = αM.
    Rate(NonNegative),
}

/// An initial (in-situ) stress in a region, tension positive (Pa), in Voigt order
/// (xx, yy, zz, yz, xz, xy). Compression is negative: e.g. (-10e6, -10e6, -20e6, 0, 0, 0).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct InSitu {
    pub region: String,
    #[serde(deserialize_with = "finite")]
    pub stress: [f64; 6],
}

/// A time amplitude a(t): the applied value is value·a(t).
#[derive(Clone, Debug, Deserialize, PartialEq, Default)]
#[serde(rename = "Amplitude")]
pub enum AmplitudeSpec {
    #[default]
    Constant,
    Ramp {
        duration: Positive,
    },
    SmoothRamp {
        duration: Positive,
    },
    Hann {
        duration: Positive,
    },
    Table(#[serde(deserialize_with = "table")] Vec<(f64, f64)>),
}

/// A boundary condition on a named surface or a box face (`xmin` … `zmax` of the mesh's bounding
/// box when the mesh has no surface of that name).
#[derive(Clone, Debug, Deserialize, PartialEq)]
pub enum Boundary {
    /// Zero velocity on the listed axes, e.g. axes: "xyz" or "z".
    Fixed { on: String, axes: String },
    /// Prescribed velocity (m/s) on the listed axes: (value + gradient·X)·a(t), with X the
    /// reference position of the node and `gradient` an optional velocity gradient (1/s).
    Velocity {
        on: String,
        axes: String,
        #[serde(default)]
        #[serde(deserialize_with = "finite")]
        value: [f64; 3],
        #[serde(default)]
        #[serde(deserialize_with = "finite")]
        gradient: Option<[[f64; 3]; 3]>,
        #[serde(default)]
        amplitude: AmplitudeSpec,
    },
    /// A traction vector (Pa) per unit reference area.
    Traction {
        on: String,
        #[serde(deserialize_with = "finite")]
        value: [f64; 3],
        #[serde(default)]
        amplitude: AmplitudeSpec,
    },
    /// A rigid frictionless platen on the surface: its nodes move together along `axis` ("x", "y"
    /// or "z"), pushed by the total `force` (N, along +axis), free across it.
    Platen {
        on: String,
        axis: Axis,
        #[serde(deserialize_with = "finite")]
        force: f64,
        #[serde(default)]
        amplitude: AmplitudeSpec,
    },
    /// A normal pressure (Pa, positive pushes into the body), following the deformed surface.
    Pressure {
        on: String,
        #[serde(deserialize_with = "finite")]
        value: f64,
        #[serde(default)]
        amplitude: AmplitudeSpec,
    },
}

impl Boundary {
    pub fn on(&self) -> &str {
        match self {
            Boundary::Fixed { on, .. }
            | Boundary::Velocity { on, .. }
            | Boundary::Traction { on, .. }
            | Boundary::Platen { on, .. }
            | Boundary::Pressure { on, .. } => on,
        }
    }
}

/// How long to run and how big a step to take.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, rename = "Time")]
pub struct TimeSpec {
    /// End time (s). Give `end` or `steps` (or both: the first reached stops the run).
    #[serde(default)]
    pub end: Option<Positive>,
    /// Number of steps.
    #[serde(default)]
    pub steps: Option<u64>,
    /// Safety factor on the computed stable step, in (0, 1]; default 0.5.
    #[serde(default = "half")]
    pub safety: StepFactor,
    /// Density scaling s ≥ 1 for quasi-static problems (default 1: none): the mechanics uses
    /// s × the rock density, so waves travel √s slower and the stable step is √s longer, while
    /// gravity weighs the true mass. Right when the loading (a fracture tip, a platen) moves far
    /// slower than the scaled wave speed.
    #[serde(default)]
    pub mass_scaling: Option<MassScaling>,
}

/// What to write and how often.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, rename = "Output")]
pub struct OutputSpec {
    /// Output folder, relative to the working directory (created if needed).
    #[serde(default = "out_dir")]
    pub dir: String,
    /// Write every `interval` seconds of simulated time…
    #[serde(default)]
    pub interval: Option<Positive>,
    /// …or every `every` steps. With neither, 20 outputs over the run.
    #[serde(default)]
    pub every: Option<u64>,
    /// The series' rows every `series_interval` seconds of simulated time…
    #[serde(default)]
    pub series_interval: Option<Positive>,
    /// …or every `series_every` steps. With neither, a row with every snapshot.
    #[serde(default)]
    pub series_every: Option<u64>,
    /// Write VTU/PVD fields.
    #[serde(default = "yes")]
    pub vtu: bool,
    /// The arrays of the field snapshots (`fields_NNNNN.vtu`), by name ([`FIELD_NAMES`]); all
    /// when absent; `[]` writes no field snapshots, only the crack surfaces.
    #[serde(default)]
    pub fields: Option<Vec<String>>,
    /// Write the CSV time series.
    #[serde(default = "yes")]
    pub series: bool,
}

/// The arrays a field snapshot can hold (`output.fields`): on the nodes `displacement`,
/// `velocity` and (with seepage) `pore_pressure`; on the tetrahedra `stress`, `von_mises`,
/// `region`, `source_element` and (with seepage) `darcy_velocity`.
pub const FIELD_NAMES: [&str; 8] = [
    "displacement",
    "velocity",
    "pore_pressure",
    "stress",
    "von_mises",
    "region",
    "source_element",
    "darcy_velocity",
];

impl Default for OutputSpec {
    fn default() -> Self {
        OutputSpec {
            dir: out_dir(),
            interval: None,
            every: None,
            series_interval: None,
            series_every: None,
            vtu: true,
            fields: None,
            series: true,
        }
    }
}

fn full() -> ContactModeSpec {
    ContactModeSpec::Full
}

/// General contact (docs/design.md §3.3).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, rename = "Contact")]
pub struct ContactSpec {
    /// `Full` (default) or `BrokenJoints` (only the joints' own contact).
    #[serde(default = "full", deserialize_with = "contact_mode")]
    pub mode: ContactModeSpec,
    /// Normal stiffness per unit area k_n (Pa/m): F = k_n A d; about 10 E / h.
    pub penalty: Positive,
    /// Friction angle (degrees), default 0.
    #[serde(default)]
    pub friction: Option<Degrees>,
    /// Verlet buffer (m); default a quarter of the shortest edge.
    #[serde(default)]
    pub buffer: Option<Positive>,
    /// Normal contact damping, a fraction of the critical damping of each contact spring
    /// (default 0: elastic impacts; 0.5–1 lets a body that lands come to rest on its support
    /// instead of rattling on the penalty springs).
    #[serde(default)]
    pub normal_damping: Option<DampingFraction>,
}

/// Which contact a scene runs. Broken joints always keep their own small-sliding contact (it is
/// part of the joint law), so there is no mode without contact.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ContactModeSpec {
    BrokenJoints,
    Full,
}

/// A contact mode; `None` is refused with the reason, as it cannot turn the joints' contact off.
fn contact_mode<'de, D: Deserializer<'de>>(d: D) -> Result<ContactModeSpec, D::Error> {
    #[derive(Deserialize)]
    enum Mode {
        None,
        BrokenJoints,
        Full,
    }
    match Mode::deserialize(d)? {
        Mode::BrokenJoints => Ok(ContactModeSpec::BrokenJoints),
        Mode::Full => Ok(ContactModeSpec::Full),
        Mode::None => Err(D::Error::custom(
            "contact mode None is not offered: broken joints always keep their own contact (part of the joint law); leave `contact` out or write BrokenJoints for that alone, or Full for contact between bodies and fragments too",
        )),
    }
}

/// An initial velocity (m/s) of every node of a region.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, rename = "InitialVelocity")]
pub struct InitialVelocity {
    pub region: String,
    #[serde(deserialize_with = "finite")]
    pub value: [f64; 3],
}
