//! The run's record (`run.json`, [`hfdem_io::record`]) from a model and its summary.

use hfdem_coupling::Model;
use hfdem_io::record::{ModelRecord, RunRecord, SummaryRecord};

use crate::run::RunSummary;

/// The record of a run about to step `model` for `total_steps`.
pub fn start(scene: &str, model: &Model, total_steps: u64) -> RunRecord {
    RunRecord {
        scene: scene.to_string(),
        model: ModelRecord {
            tetrahedra: model.tets.len(),
            nodes: model.state.len(),
            joints: model.joints.as_ref().map_or(0, |j| j.len()),
            pre_broken: model.joints.as_ref().map_or(0, |j| j.broken_count()),
            modules: model.modules().to_vec(),
            dt: model.dt(),
            stable_dt: model.stable_dt(),
            mass_scaling: model.mass_scaling,
            steps: total_steps,
            end_time: total_steps as f64 * model.dt(),
            injections: model.fracture.as_ref().map_or(0, |f| f.injection_dof.len()),
        },
        warnings: model.warnings.iter().map(|w| w.to_string()).collect(),
        status: "running".into(),
        error: None,
        summary: None,
    }
}

/// Records a run's end.
pub fn end(record: &mut RunRecord, status: &str, error: Option<String>, s: &RunSummary) {
    record.status = status.into();
    record.error = error;
    let (total, shares) = s.profile.shares();
    record.summary = Some(SummaryRecord {
        steps: s.steps,
        time: s.time,
        wall_s: s.wall_s,
        broken_joints: s.broken_joints,
        break_events: s.break_events,
        kinetic_energy: s.kinetic_energy,
        strain_energy: s.strain_energy,
        prestress_energy: s.prestress_energy,
        damping_dissipation: s.damping_dissipation,
        joint_work: s.joint_work,
        external_work: s.external_work,
        fluid_work: s.fluid_work,
        pore_fluid_work: s.pore_fluid_work,
        contact_work: s.contact_work,
        fluid_balance_rel: s.fluid_total.map(|b| b.relative_error()),
        profile: shares
            .into_iter()
            .map(|(n, f)| (n.to_string(), f * total))
            .collect(),
        notes: s.notes.iter().map(|n| n.to_string()).collect(),
    });
}
