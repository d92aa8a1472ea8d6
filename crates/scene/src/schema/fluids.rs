//! The fluids of a scene: matrix seepage (`Seepage`, its media and boundaries) and the fracture
//! flow (`FractureFlow`, its injections and boundaries).

use serde::{Deserialize, Deserializer, de::Error as _};

use super::{AmplitudeSpec, NonNegative, Positive};
use crate::finite::finite;

/// Matrix seepage (docs/design.md §3.4).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, rename = "Seepage")]
pub struct SeepageSpec {
    pub fluid: FluidSpec,
    /// Hydraulic properties by region ("*" for every region not named elsewhere).
    pub media: Vec<MediumSpec>,
    /// Initial pore pressure (Pa), default 0.
    #[serde(default)]
    #[serde(deserialize_with = "finite")]
    pub initial_pressure: f64,
    #[serde(default)]
    pub boundary: Vec<SeepageBoundary>,
    /// `Implicit` (default) or `Explicit`.
    #[serde(default)]
    pub solver: SeepageSolver,
    /// `Rigid` (default): the solid is not stepped and the model advances by the seepage step alone
    /// (flow in a rigid rock). `Coupled`: Biot coupling, seepage advances with every mechanical step
    /// (pore pressure loads the tetrahedra, their volumetric strain rate is a source).
    #[serde(default)]
    pub solid: SolidMode,
    /// Seepage step (s) for a rigid solid: required with the implicit solver; with the explicit
    /// solver optional (default `time.safety` × its computed stable step), and subcycled when it
    /// exceeds the stable step.
    #[serde(default)]
    pub dt: Option<Positive>,
    /// With `solid: Coupled` and joints: the pore pressure also acts on the two faces of every
    /// joint outside the fracture network (α p, α the mean of its two tetrahedra's), so that an
    /// intact joint carries the effective traction σ'·n and softens by it. Off by default: the
    /// joints then carry the total traction, Biot's −αpI in the tetrahedra pressing on them.
    #[serde(default)]
    pub pore_pressure_on_joints: bool,
}

/// The pore fluid.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, rename = "Fluid")]
pub struct FluidSpec {
    /// Pa·s
    pub viscosity: Positive,
    /// kg/m³ (for gravity)
    pub density: Positive,
    /// Pa
    pub bulk_modulus: Positive,
}

/// Porous medium of a region. Its own rules (porosity below 1, Biot coefficient in (φ, 1],
/// permeabilities > 0, orthonormal axes) are checked as it is read, so that a bad value is
/// refused at the entry's place in the file.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(try_from = "MediumRaw")]
pub struct MediumSpec {
    pub region: String,
    /// φ in (0, 1)
    pub porosity: Positive,
    /// Principal permeabilities (m²).
    #[serde(deserialize_with = "finite")]
    pub permeability: [f64; 3],
    /// Principal axes (rows, orthonormal); default the coordinate axes.
    #[serde(default)]
    #[serde(deserialize_with = "finite")]
    pub axes: Option<[[f64; 3]; 3]>,
    /// Biot coefficient α in (φ, 1], default 1.
    #[serde(default)]
    pub biot: Option<Positive>,
    /// Bulk modulus of the solid grains K_s (Pa); default infinite (incompressible grains).
    #[serde(default)]
    pub solid_bulk_modulus: Option<Positive>,
}

/// A `Medium(…)` as written, before its rules are checked.
#[derive(Deserialize)]
#[serde(deny_unknown_fields, rename = "Medium")]
struct MediumRaw {
    region: String,
    /// φ in (0, 1)
    porosity: Positive,
    /// Principal permeabilities (m²).
    #[serde(deserialize_with = "finite")]
    permeability: [f64; 3],
    /// Principal axes (rows, orthonormal); default the coordinate axes.
    #[serde(default)]
    #[serde(deserialize_with = "finite")]
    axes: Option<[[f64; 3]; 3]>,
    /// Biot coefficient α in (φ, 1], default 1.
    #[serde(default)]
    biot: Option<Positive>,
    /// Bulk modulus of the solid grains K_s (Pa); default infinite (incompressible grains).
    #[serde(default)]
    solid_bulk_modulus: Option<Positive>,
}

impl TryFrom<MediumRaw> for MediumSpec {
    type Error = String;

    fn try_from(m: MediumRaw) -> Result<Self, String> {
        let (r, phi) = (&m.region, m.porosity.0);
        if phi >= 1.0 {
            return Err(format!("porosity {phi} of medium {r:?} must be below 1"));
        }
        let alpha = m.biot.map_or(1.0, |a| a.0);
        if !(alpha > phi && alpha <= 1.0) {
            return Err(format!(
                "Biot coefficient {alpha} of medium {r:?} must lie in (φ = {phi}, 1]"
            ));
        }
        if let Some(k) = m.permeability.iter().find(|&&k| k <= 0.0) {
            return Err(format!(
                "permeability {k} m² of medium {r:?}: permeabilities must be > 0 (a practically impermeable rock: 1e-21 m²)"
            ));
        }
        if let Some(a) = m.axes {
            let dot = |i: usize, j: usize| (0..3).map(|k| a[i][k] * a[j][k]).sum::<f64>();
            let off = (0..3)
                .flat_map(|i| (0..3).map(move |j| (i, j)))
                .any(|(i, j)| (dot(i, j) - if i == j { 1.0 } else { 0.0 }).abs() > 1e-9);
            if off {
                return Err(format!(
                    "the axes of medium {r:?} must be orthonormal rows (unit length, at right angles)"
                ));
            }
        }
        Ok(MediumSpec {
            region: m.region,
            porosity: m.porosity,
            permeability: m.permeability,
            axes: m.axes,
            biot: m.biot,
            solid_bulk_modulus: m.solid_bulk_modulus,
        })
    }
}

/// Seepage boundary conditions on named surfaces or box faces.
#[derive(Clone, Debug, Deserialize, PartialEq)]
pub enum SeepageBoundary {
    /// Prescribed pore pressure (Pa), scaled by `amplitude`.
    Pressure {
        on: String,
        #[serde(deserialize_with = "finite")]
        value: f64,
        #[serde(default)]
        amplitude: AmplitudeSpec,
    },
    /// Prescribed inflow (m/s, positive into the body).
    Flux {
        on: String,
        #[serde(deserialize_with = "finite")]
        value: f64,
    },
    /// A point source (m³/s, positive injects; negative is a sink) at the vertex nearest `at` (m).
    Source {
        #[serde(deserialize_with = "finite")]
        at: [f64; 3],
        #[serde(deserialize_with = "finite")]
        rate: f64,
    },
}

/// Time integration of the seepage.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, Default)]
pub enum SeepageSolver {
    #[default]
    Implicit,
    Explicit,
}

/// Whether the solid moves with the seepage.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, Default)]
pub enum SolidMode {
    Coupled,
    #[default]
    Rigid,
}

fn coupled() -> SolidMode {
    SolidMode::Coupled
}
fn default_a_min() -> Positive {
    Positive(1e-6)
}
fn default_a_max() -> Positive {
    Positive(1e-2)
}
fn well() -> String {
    "well".into()
}
fn zero_volume() -> NonNegative {
    NonNegative(0.0)
}

/// Flow in the fracture network (docs/design.md §3.5).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, rename = "FractureFlow")]
pub struct FractureFlowSpec {
    /// The fracture fluid; default the `seepage` fluid.
    #[serde(default)]
    pub fluid: Option<FluidSpec>,
    /// Smallest hydraulic aperture (m), default 1e-6: closed faces keep it.
    #[serde(default = "default_a_min")]
    pub aperture_min: Positive,
    /// Largest hydraulic aperture (m), default 1e-2.
    #[serde(default = "default_a_max")]
    pub aperture_max: Positive,
    /// The pressure never falls below this (Pa), default 0; partly filled fracture carries it.
    #[serde(default)]
    #[serde(deserialize_with = "finite")]
    pub cavitation_pressure: f64,
    /// The pre-existing fractures start full at this pressure (Pa); default: they start dry.
    #[serde(default)]
    #[serde(deserialize_with = "finite")]
    pub initial_pressure: Option<f64>,
    #[serde(default)]
    pub injection: Vec<InjectionSpec>,
    #[serde(default)]
    pub boundary: Vec<FractureBoundary>,
    /// `Continuity` (default with `seepage`), `WallLayer` (continuity through a resolved wall),
    /// `Exchange(λ)` (m/(Pa·s)) or `None` (default without).
    /// (Not an `Option`: with implicit `Some`, `leak_off: None` would read as "not given" and
    /// turn into the default, `Continuity`, with a matrix.)
    #[serde(default)]
    pub leak_off: LeakOffSpec,
    /// When a joint joins the network: `Damaged` (default: once it begins to soften, so the fluid
    /// loads the process zone), `Broken` (once fully broken; the process zone stays dry) or
    /// `SoftenedPoints` (as `Damaged`, the fluid reaching only the points that have softened).
    #[serde(default)]
    pub network: NetworkSpec,
    /// `Implicit` (default) or `Explicit` (subcycled to its stable step).
    #[serde(default)]
    pub solver: SeepageSolver,
    /// `Coupled` (default): apertures from the moving solid, pressure loads the crack faces.
    /// `Rigid`: the solid is not stepped, apertures stay at their initial values.
    #[serde(default = "coupled")]
    pub solid: SolidMode,
    /// Most active-set iterations of an implicit step (≥ 1, default 50); a step that reaches it
    /// with the filled set still changing is reported at the end of the run.
    #[serde(default = "active_set_iterations", deserialize_with = "at_least_one")]
    pub active_set_iterations: usize,
    /// Fluid step (s) for a rigid solid (required with the implicit solver).
    #[serde(default)]
    pub dt: Option<Positive>,
}

/// When a joint joins the fracture network.
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq)]
#[serde(rename = "Network")]
pub enum NetworkSpec {
    #[default]
    Damaged,
    Broken,
    SoftenedPoints,
}

/// Leak-off from the fracture into the matrix.
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq)]
#[serde(rename = "LeakOff")]
pub enum LeakOffSpec {
    /// Not given: `Continuity` with a `seepage` section, else `None`.
    #[default]
    Auto,
    None,
    /// The matrix takes the fracture pressure where the fracture is full.
    Continuity,
    /// Continuity, each wet vertex first through a 1D layer across its wall.
    WallLayer,
    /// q = λ (p_f − p_m) per unit area of each face, λ in m/(Pa·s).
    Exchange(Positive),
}

/// An injection: `rate` (m³/s) or `pressure` (Pa), times `amplitude`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, rename = "Injection")]
pub struct InjectionSpec {
    #[serde(default = "well")]
    pub name: String,
    pub at: SiteSpec,
    /// Extra volume of the injection point (m³): a cavity or the wellbore; default 0.
    #[serde(default = "zero_volume")]
    pub cavity: NonNegative,
    #[serde(default)]
    #[serde(deserialize_with = "finite")]
    pub rate: Option<f64>,
    #[serde(default)]
    #[serde(deserialize_with = "finite")]
    pub pressure: Option<f64>,
    #[serde(default)]
    pub amplitude: AmplitudeSpec,
}

/// Where an injection enters the fracture network.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(rename = "Site")]
pub enum SiteSpec {
    /// The network vertex nearest the point (m).
    Point(#[serde(deserialize_with = "finite")] [f64; 3]),
    /// Every mesh vertex within `radius` (m) of the segment `from`–`to`, lumped into one pressure.
    Borehole {
        #[serde(deserialize_with = "finite")]
        from: [f64; 3],
        #[serde(deserialize_with = "finite")]
        to: [f64; 3],
        radius: Positive,
    },
    /// The vertices of a named surface (or a box face), lumped into one pressure.
    Surface(String),
}

/// A boundary condition of the fracture flow.
#[derive(Clone, Debug, Deserialize, PartialEq)]
pub enum FractureBoundary {
    /// Holds the fracture vertices on a named surface or box face (or `"fractures"`: every
    /// fracture vertex) at `value` (Pa) times `amplitude`.
    Pressure {
        on: String,
        #[serde(deserialize_with = "finite")]
        value: f64,
        #[serde(default)]
        amplitude: AmplitudeSpec,
    },
}

fn active_set_iterations() -> usize {
    50
}

/// A count of at least one.
fn at_least_one<'de, D: Deserializer<'de>>(d: D) -> Result<usize, D::Error> {
    let n = usize::deserialize(d)?;
    if n >= 1 {
        Ok(n)
    } else {
        Err(D::Error::custom("this count must be at least 1"))
    }
}
