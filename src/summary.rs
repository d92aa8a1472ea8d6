//! What a finished run reports: [`RunSummary`], printed at the end of `hfdem run` and written
//! into the run's record (`run.json`).

use std::path::PathBuf;

/// What a finished run reports.
#[derive(Clone, Debug)]
pub struct RunSummary {
    pub steps: u64,
    pub time: f64,
    pub dt: f64,
    pub stable_dt: f64,
    pub wall_s: f64,
    pub outputs: usize,
    pub output_dir: PathBuf,
    pub tets: usize,
    pub nodes: usize,
    pub joints: usize,
    pub broken_joints: usize,
    pub break_events: usize,
    pub joint_work: f64,
    /// Fluid mass balance of the seepage, when the model has it.
    pub fluid: Option<hfdem_porous::MassBalance>,
    /// The fracture fluid: (injected m³, fracture volume m³, wetted area m², leak-off m³, network
    /// faces), when the model has fracture flow.
    pub fracture: Option<(f64, f64, f64, f64, usize)>,
    /// The fluid balance of the whole model (fracture and matrix), when it has a fluid.
    pub fluid_total: Option<hfdem_coupling::FluidBalance>,
    pub kinetic_energy: f64,
    pub strain_energy: f64,
    /// The in-situ prestress's part of the stored energy (J; `Model::prestress_energy`).
    pub prestress_energy: f64,
    pub external_work: f64,
    /// The fracture fluid's work on the solid (J; `Model::fluid_work`).
    pub fluid_work: f64,
    /// The pore fluid's work on the solid (J; `Model::pore_fluid_work`).
    pub pore_fluid_work: f64,
    /// The contact forces' work on the solid (J; `Model::contact_work`, ≤ 0).
    pub contact_work: f64,
    pub damping_dissipation: f64,
    /// Where the step time went, by module.
    pub profile: hfdem_coupling::StepProfile,
    /// The model's notes at the end (`Model::notes`).
    pub notes: Vec<hfdem_coupling::Note>,
}

impl std::fmt::Display for RunSummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "finished: {} steps to t = {:.6e} s in {:.2} s wall",
            self.steps, self.time, self.wall_s
        )?;
        writeln!(
            f,
            "model:    {} tetrahedra, {} nodes; Δt = {:.4e} s (stable limit {:.4e} s)",
            self.tets, self.nodes, self.dt, self.stable_dt
        )?;
        writeln!(
            f,
            "energy:   kinetic {:.4e} J, strain {:.4e} J, prestress {:.4e} J, damped {:.4e} J, joints {:.4e} J, external work {:.4e} J, fluid's work {:.4e} J",
            self.kinetic_energy,
            self.strain_energy,
            self.prestress_energy,
            self.damping_dissipation,
            self.joint_work,
            self.external_work,
            self.fluid_work
        )?;
        if self.pore_fluid_work != 0.0 || self.contact_work != 0.0 {
            writeln!(
                f,
                "          pore fluid's work {:.4e} J, contact's work {:.4e} J",
                self.pore_fluid_work, self.contact_work
            )?;
        }
        if let Some(b) = &self.fluid {
            // the Biot source of a deforming solid is not an injection: a consolidation
            // without a well injects nothing
            let solid = if b.from_solid == 0.0 {
                String::new()
            } else {
                format!(
                    ", released by the solid's deformation {:.4e} m³",
                    b.from_solid
                )
            };
            writeln!(
                f,
                "fluid:    stored {:.4e} m³, injected {:.4e} m³{solid}, through held boundaries {:.4e} m³ (balance error {:.1e})",
                b.stored,
                b.injected - b.from_solid,
                b.boundary,
                b.relative_error()
            )?;
        }
        if let Some((inj, vol, area, leak, faces)) = self.fracture {
            writeln!(
                f,
                "fracture: {faces} faces in the network, injected {inj:.4e} m³, fracture volume {vol:.4e} m³, wetted area {area:.4e} m², leak-off {leak:.4e} m³"
            )?;
        }
        if let Some(b) = &self.fluid_total {
            writeln!(
                f,
                "balance:  fluid of the whole model conserved to {:.1e} (relative)",
                b.relative_error()
            )?;
        }
        if self.joints > 0 {
            writeln!(
                f,
                "joints:   {} ({} broken, {} break events; see events.csv)",
                self.joints, self.broken_joints, self.break_events
            )?;
        }
        for n in &self.notes {
            writeln!(f, "note:     {n}")?;
        }
        let (total, _) = self.profile.shares();
        if total > 0.0 {
            writeln!(
                f,
                "time:     {total:.2} s in the steps: {}",
                self.profile.shares_line(0)
            )?;
        }
        write!(
            f,
            "output:   {} snapshots in {} (open run.pvd in ParaView)",
            self.outputs,
            self.output_dir.display()
        )
    }
}
