//! The run's record, `run.json` in its output folder: what was run (the scene, the model's size and
//! modules, its steps and warnings), written before the first step, and how it ended (finished,
//! unstable, stopped) with its summary, written at the end. A run killed in between leaves the
//! record with `status: "running"`, which a reader takes as "did not finish". Its producer is the
//! run driver (`hfdem::run`); its readers the report and the Python package.

use std::path::Path;

use serde::{Deserialize, Serialize};

/// The model a run steps.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct ModelRecord {
    pub tetrahedra: usize,
    pub nodes: usize,
    pub joints: usize,
    /// Joints broken before the first step (pre-existing fractures).
    pub pre_broken: usize,
    pub modules: Vec<String>,
    #[serde(deserialize_with = "f64_or_nan")]
    pub dt: f64,
    #[serde(deserialize_with = "f64_or_nan")]
    pub stable_dt: f64,
    #[serde(deserialize_with = "f64_or_nan")]
    pub mass_scaling: f64,
    pub steps: u64,
    #[serde(deserialize_with = "f64_or_nan")]
    pub end_time: f64,
    /// Injection points of the fracture flow.
    pub injections: usize,
}

/// `run.json`.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct RunRecord {
    /// The scene file (or `<built-in default scene>`).
    pub scene: String,
    pub model: ModelRecord,
    pub warnings: Vec<String>,
    /// `running`, `finished`, `unstable` or `stopped`.
    pub status: String,
    /// Why it did not finish (the instability's message).
    #[serde(default)]
    pub error: Option<String>,
    /// Filled at the end.
    #[serde(default)]
    pub summary: Option<SummaryRecord>,
}

/// The end of a run, as `RunSummary` prints it.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct SummaryRecord {
    pub steps: u64,
    #[serde(deserialize_with = "f64_or_nan")]
    pub time: f64,
    #[serde(deserialize_with = "f64_or_nan")]
    pub wall_s: f64,
    pub broken_joints: usize,
    pub break_events: usize,
    #[serde(deserialize_with = "f64_or_nan")]
    pub kinetic_energy: f64,
    #[serde(deserialize_with = "f64_or_nan")]
    pub strain_energy: f64,
    /// The in-situ prestress's part of the stored energy (S₀:E over the rock; 0 in a record
    /// that predates it).
    #[serde(default, deserialize_with = "f64_or_nan")]
    pub prestress_energy: f64,
    #[serde(deserialize_with = "f64_or_nan")]
    pub damping_dissipation: f64,
    #[serde(deserialize_with = "f64_or_nan")]
    pub joint_work: f64,
    #[serde(deserialize_with = "f64_or_nan")]
    pub external_work: f64,
    /// The fracture fluid's work on the solid (0 in a record that predates it).
    #[serde(default, deserialize_with = "f64_or_nan")]
    pub fluid_work: f64,
    /// The pore fluid's work on the solid (Biot; 0 in a record that predates it).
    #[serde(default, deserialize_with = "f64_or_nan")]
    pub pore_fluid_work: f64,
    /// The contact forces' work on the solid (≤ 0; 0 in a record that predates it).
    #[serde(default, deserialize_with = "f64_or_nan")]
    pub contact_work: f64,
    /// The whole model's fluid balance error (relative), with a fluid.
    pub fluid_balance_rel: Option<f64>,
    /// Seconds spent in each module's share of the steps, in step order.
    pub profile: Vec<(String, f64)>,
    pub notes: Vec<String>,
}

/// A number as JSON holds it: serde_json writes a non-finite number (an unstable run's energy)
/// as `null`, read back as NaN.
fn f64_or_nan<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Option::<f64>::deserialize(d).map(|v| v.unwrap_or(f64::NAN))
}

impl RunRecord {
    /// Reads a run folder's record; `None` when it has none or it does not parse.
    pub fn read(dir: &Path) -> Option<RunRecord> {
        let text = std::fs::read_to_string(dir.join("run.json")).ok()?;
        serde_json::from_str(&text).ok()
    }

    /// Its JSON text.
    pub fn to_json(&self) -> Result<String, serde_json::Error> {
        serde_json::to_string_pretty(self)
    }

    /// Writes it (whole) into a run folder.
    pub fn write(&self, dir: &Path) -> Result<(), crate::IoError> {
        let text = self.to_json().unwrap_or_default();
        crate::write_atomic(dir.join("run.json"), text.as_bytes())
    }
}
