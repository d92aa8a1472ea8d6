//! The run driver: scene → model → steps → VTU/PVD/CSV output, with a summary at the end.

use std::path::{Path, PathBuf};
use std::time::Instant;

use hfdem_coupling::{FractureExtent, Instability, Model};
use hfdem_io::{Cells, CsvSeries, DataArray, Grid, IoError, Pvd, write_vtu};

pub use crate::grids::{cracks_grid, events_csv, fields_grid};
pub use crate::progress::Status;
use crate::schedule::Schedule;
pub use crate::summary::RunSummary;
use hfdem_io::record::RunRecord;
use hfdem_scene::{Built, Limits, SceneError};

/// Errors of a run: the scene, the model, the output, or an instability.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error(transparent)]
    Scene(#[from] SceneError),
    #[error(transparent)]
    Io(#[from] IoError),
    #[error("{0}; outputs written so far are kept in {1}")]
    Unstable(Instability, PathBuf),
    #[error("the run was stopped at step {0}; outputs written up to there are kept in {1}")]
    Stopped(u64, PathBuf),
    #[error(transparent)]
    Checkpoint(#[from] crate::checkpoint::CheckpointError),
    #[error(
        "{path}: the run takes {figure} {what}, more than the limit of {limit}: {hint}, or raise the limit with {option}"
    )]
    Limit {
        path: PathBuf,
        what: &'static str,
        figure: u64,
        limit: u64,
        hint: String,
        option: &'static str,
    },
    #[error(
        "output folder {dir} is in use by another hfdem (process {pid}, scene {scene}): wait for it to end, or write to another folder (--output); if no hfdem runs there, remove {dir}/.hfdem.lock"
    )]
    FolderInUse {
        dir: PathBuf,
        pid: u32,
        scene: String,
    },
    #[error(
        "output folder {dir} holds the outputs or the checkpoint of another scene (or of this one with another mesh): write to another folder (--output), or give --force to clear them first"
    )]
    FolderHoldsAnotherRun { dir: PathBuf },
    #[error(
        "{path}: one time step, {dt:e} s, is longer than the whole run ({end:e} s): nothing between its start and its end would be computed; a mass scaling or a material far out of range gives this"
    )]
    StepBeyondEnd { path: PathBuf, dt: f64, end: f64 },
}

/// Options of a run that are not part of the scene.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// Override of the scene's output folder.
    pub output_dir: Option<PathBuf>,
    /// Show no live status line.
    pub quiet: bool,
    /// Write a checkpoint (`checkpoint.ron` in the output folder) every this much simulated
    /// time (s); `hfdem resume` continues from the last one.
    pub checkpoint_every: Option<f64>,
    /// How large a run may be (mesh, steps, snapshots).
    pub limits: Limits,
    /// Clear a folder holding another scene's outputs instead of refusing it.
    pub force: bool,
}

/// Parses and builds a scene from text; `path` names it in errors and anchors relative paths.
pub fn prepare(text: &str, path: &Path) -> Result<(Built, Model), RunError> {
    prepare_within(text, path, &Limits::default())
}

/// [`prepare`] within `limits`: a mesh, a step count or a snapshot count beyond them, or a time
/// step longer than the run, is refused before anything is written.
pub fn prepare_within(
    text: &str,
    path: &Path,
    limits: &Limits,
) -> Result<(Built, Model), RunError> {
    let scene = hfdem_scene::parse(text, path)?;
    let built = hfdem_scene::build_within(&scene, text, path, limits)?;
    let mut model = Model::new(built.mesh.clone(), built.config.clone()).map_err(|source| {
        SceneError::Model {
            path: path.to_path_buf(),
            source,
        }
    })?;
    if let Some(duration) = built.end.or(built.steps.map(|n| n as f64 * model.dt())) {
        model.warn_for_duration(duration);
    }
    check_limits(&built, &model, limits, path)?;
    Ok((built, model))
}

/// The run's steps and snapshots within `limits`, and its step no longer than the run.
fn check_limits(
    built: &Built,
    model: &Model,
    limits: &Limits,
    path: &Path,
) -> Result<(), RunError> {
    let dt = model.dt();
    if let Some(end) = built.end
        && dt > end
    {
        return Err(RunError::StepBeyondEnd {
            path: path.to_path_buf(),
            dt,
            end,
        });
    }
    let steps = planned_steps(built, dt);
    if steps > limits.max_steps {
        return Err(RunError::Limit {
            path: path.to_path_buf(),
            what: "steps",
            figure: steps,
            limit: limits.max_steps,
            hint: format!(
                "at Δt = {dt:e} s; shorten the run (time.end, time.steps) or check the materials that set the step"
            ),
            option: "--max-steps",
        });
    }
    let (snapshots, rows) = schedules(built, dt, steps);
    let outputs = snapshots.count(steps);
    if outputs > limits.max_outputs {
        return Err(RunError::Limit {
            path: path.to_path_buf(),
            what: "snapshots",
            figure: outputs,
            limit: limits.max_outputs,
            hint: "write fewer (a longer output.interval or a larger output.every)".into(),
            option: "--max-outputs",
        });
    }
    let row_count = rows.count(steps);
    if built.output.series && row_count > limits.max_rows {
        return Err(RunError::Limit {
            path: path.to_path_buf(),
            what: "series rows",
            figure: row_count,
            limit: limits.max_rows,
            hint: "write fewer (a longer output.series_interval or a larger output.series_every)"
                .into(),
            option: "--max-rows",
        });
    }
    Ok(())
}

/// When a run of `total` steps at the step `dt` writes its snapshots (the scene's `every` or
/// `interval`, else 20 over the run) and the rows of its series (`series_every` or
/// `series_interval`, else with the snapshots).
fn schedules(built: &Built, dt: f64, total: u64) -> (Schedule, Schedule) {
    let o = &built.output;
    let snapshots = Schedule::new(o.every, o.interval.map(|i| i.0), dt, total);
    let rows = match (o.series_every, o.series_interval) {
        (None, None) => snapshots,
        (every, interval) => Schedule::new(every, interval.map(|i| i.0), dt, total),
    };
    (snapshots, rows)
}

/// Reads a scene file and runs it.
pub fn run_scene_file(path: &Path, opts: &RunOptions) -> Result<RunSummary, RunError> {
    let text = std::fs::read_to_string(path).map_err(|source| SceneError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    run_scene_text(&text, path, opts)
}

/// Runs scene text (e.g. the built-in default scene).
pub fn run_scene_text(text: &str, path: &Path, opts: &RunOptions) -> Result<RunSummary, RunError> {
    run_scene_text_with(text, path, opts, None)
}

/// Runs scene text, handing `hook` the run's [`Status`] about every half second (see
/// [`Runner::run_with`]); with no hook, the terminal's status line unless `opts.quiet`.
pub fn run_scene_text_with(
    text: &str,
    path: &Path,
    opts: &RunOptions,
    hook: Option<&mut dyn FnMut(&Status) -> bool>,
) -> Result<RunSummary, RunError> {
    let (built, model) = prepare_within(text, path, &opts.limits)?;
    for w in &model.warnings {
        eprintln!("warning: {w}");
    }
    let dir = opts
        .output_dir
        .clone()
        .unwrap_or_else(|| PathBuf::from(&built.output.dir));
    let print = crate::folder::fingerprint(text, &built.mesh);
    let mut runner = Runner::new(model, &built, dir.clone());
    runner.set_checkpoint_every(opts.checkpoint_every)?;
    runner.progress.fingerprint = print;
    runner.progress.scene = path.display().to_string();
    // the folder is this run's (writable, locked, no other scene's files) before any step
    let _claim =
        crate::folder::claim_for_run(&dir, &path.display().to_string(), print, opts.force)?;
    match hook {
        Some(h) => runner.run_with(h),
        None => runner.run(!opts.quiet),
    }
}

/// Continues the run whose checkpoint is in `dir` (see [`crate::checkpoint`]): the outputs after
/// the checkpoint are written again, and the end result is the same, bit for bit, as that of the
/// run had it not stopped. `opts.checkpoint_every` replaces the interval of the stopped run.
pub fn resume(dir: &Path, opts: &RunOptions) -> Result<RunSummary, RunError> {
    let (model, progress) = crate::checkpoint::load(dir)?;
    let dir = opts.output_dir.clone().unwrap_or_else(|| dir.to_path_buf());
    let _claim = crate::folder::claim_for_resume(&dir, progress.fingerprint)?;
    let mut runner = Runner {
        model,
        dir,
        progress,
    };
    if opts.checkpoint_every.is_some() {
        runner.set_checkpoint_every(opts.checkpoint_every)?;
    }
    runner.run(!opts.quiet)
}

/// The number of steps a run takes, from the end time and/or the step count.
pub fn planned_steps(built: &Built, dt: f64) -> u64 {
    let by_time = built.end.map(|e| (e / dt - 1e-9).ceil().max(1.0) as u64);
    match (by_time, built.steps) {
        (Some(a), Some(b)) => a.min(b),
        (Some(a), None) => a,
        (None, Some(b)) => b,
        (None, None) => 0,
    }
}

/// Steps a model and writes its outputs.
pub struct Runner {
    pub model: Model,
    dir: PathBuf,
    pub(crate) progress: Progress,
}

/// What a run has done besides the model state: its plan and the outputs written so far (kept in
/// a checkpoint, so that a resumed run writes the same files).
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Progress {
    /// Steps of the whole run; when its snapshots and its series' rows are written.
    pub total: u64,
    pub snapshots: Schedule,
    pub rows: Schedule,
    /// Checkpoint every this many steps (0: none).
    pub checkpoint_every: u64,
    pub vtu: bool,
    /// The arrays the field snapshots hold (all when `None`; none, and no field file, when
    /// empty).
    pub fields: Option<Vec<String>>,
    pub series_on: bool,
    pub pvd: Pvd,
    pub series: CsvSeries,
    pub outputs: usize,
    pub events_written: usize,
    /// Each tetrahedron's number in the mesh file (written as the `source_element` cell field).
    #[serde(default)]
    pub source_element: Vec<u32>,
    /// The fingerprint of the scene and mesh (`crate::folder::fingerprint`; 0: not known).
    #[serde(default)]
    pub fingerprint: u64,
    /// The mesh vertex of the first point injection, where the series' `well_opening` is.
    pub well: Option<u32>,
    /// The time and the injection's pressure integral at the last row: where the next row's
    /// `injection_pressure_mean` starts.
    #[serde(default)]
    pub pressure_mark: [f64; 2],
    /// The scene's name in the run's record (`run.json`): its file, or what stands for it.
    #[serde(default)]
    pub scene: String,
}

impl Runner {
    pub fn new(model: Model, built: &Built, dir: PathBuf) -> Runner {
        let dt = model.dt();
        let total = planned_steps(built, dt);
        let (snapshots, rows) = schedules(built, dt, total);
        let well = model.well_vertex();
        let mut header: Vec<String> = [
            "time",
            "step",
            "kinetic_energy",
            "strain_energy",
            "prestress_energy",
            "external_work",
            "fluid_work",
            "pore_fluid_work",
            "contact_work",
            "damping_dissipation",
            "joint_work",
            "broken_joints",
            "breaks_in_interval",
            "break_energy_in_interval",
            "fluid_stored",
            "fluid_injected",
            "fluid_from_solid",
            "fluid_boundary_inflow",
            "fluid_balance_rel",
            "injection_pressure",
            "injection_pressure_mean",
            "injected_volume",
            "fracture_volume",
            "wetted_area",
            "broken_area",
            "softened_area",
            "well_opening",
            "leakoff_volume",
            "leakoff_rate",
            "network_faces",
            "total_balance_rel",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        // the second and further injections' pressures (the first is `injection_pressure`)
        let injections = model.fracture.as_ref().map_or(0, |f| f.injection_dof.len());
        for k in 2..=injections {
            header.push(format!("injection_pressure_{k}"));
        }
        for c in &model.integrator.constraints {
            for ax in ["x", "y", "z"] {
                header.push(format!("reaction_{}_{ax}", c.name));
            }
        }
        Runner {
            model,
            dir,
            progress: Progress {
                total,
                snapshots,
                rows,
                checkpoint_every: 0,
                vtu: built.output.vtu,
                fields: built.output.fields.clone(),
                series_on: built.output.series,
                pvd: Pvd::default(),
                series: CsvSeries::new(header),
                outputs: 0,
                events_written: 0,
                source_element: built.source_tet.clone(),
                fingerprint: 0,
                well,
                pressure_mark: [0.0; 2],
                scene: "<scene>".into(),
            },
        }
    }

    /// Sets the checkpoint interval (simulated seconds; `None` for none).
    pub fn set_checkpoint_every(&mut self, every: Option<f64>) -> Result<(), RunError> {
        self.progress.checkpoint_every = match every {
            None => 0,
            Some(t) if t > 0.0 && t.is_finite() => ((t / self.model.dt()).round() as u64).max(1),
            Some(t) => {
                return Err(crate::checkpoint::CheckpointError::Interval(t).into());
            }
        };
        Ok(())
    }

    /// Adds the series' row of the current state (written with the next snapshot).
    fn push_row(&mut self) {
        // the energy account is watched at every row, written or not (its note at the end); the
        // row takes its terms from it rather than passing over the tetrahedra again
        let a = self.model.watch_energy();
        let m = &self.model;
        let p = &mut self.progress;
        if p.series_on {
            let mut row = vec![
                m.time(),
                m.integrator.steps as f64,
                a.kinetic,
                a.strain,
                a.prestress,
                a.external,
                a.fluid,
                a.pore_fluid,
                a.contact,
                a.damped,
                a.joints,
            ];
            let (broken, events) = m
                .joints
                .as_ref()
                .map_or((0, &[][..]), |j| (j.broken_count(), j.events()));
            let new = &events[p.events_written.min(events.len())..];
            row.extend_from_slice(&[
                broken as f64,
                new.len() as f64,
                new.iter().map(|e| e.energy).sum(),
            ]);
            let b = m
                .seepage
                .as_ref()
                .map(|s| s.solver.balance())
                .unwrap_or_default();
            row.extend_from_slice(&[
                b.stored,
                b.injected,
                b.from_solid,
                b.boundary,
                b.relative_error(),
            ]);
            // (the opening is NaN where no joint point is at the well, or there is no well)
            let extent = m.fracture_extent(p.well).unwrap_or(FractureExtent {
                well_opening: f64::NAN,
                ..FractureExtent::default()
            });
            let (broken, softened) = (extent.broken_area, extent.softened_area);
            let well = extent.well_opening;
            match &m.fracture {
                Some(f) => row.extend_from_slice(&[
                    f.injection_pressure(),
                    {
                        // the mean since the last row (the first row: the pressure itself)
                        let (t, i) = (m.time(), f.injection_pressure_integral());
                        let [t0, i0] = p.pressure_mark;
                        p.pressure_mark = [t, i];
                        if t > t0 && !f.injection_dof.is_empty() {
                            (i - i0) / (t - t0)
                        } else {
                            f.injection_pressure()
                        }
                    },
                    f.injected_volume(),
                    f.flow.fracture_volume(),
                    f.flow.wetted_area(),
                    broken,
                    softened,
                    well,
                    f.flow.balance().leaked,
                    f.leak_rate,
                    f.flow.face_count() as f64,
                ]),
                None => row.extend_from_slice(&[
                    f64::NAN,
                    f64::NAN,
                    0.0,
                    0.0,
                    0.0,
                    broken,
                    softened,
                    well,
                    0.0,
                    0.0,
                    0.0,
                ]),
            }
            row.push(m.fluid_balance().map_or(0.0, |b| b.relative_error()));
            if let Some(f) = &m.fracture {
                row.extend(
                    f.injection_dof
                        .iter()
                        .skip(1)
                        .map(|&d| f.flow.pressure[d as usize]),
                );
            }
            for r in &m.integrator.reactions {
                row.extend_from_slice(r);
            }
            p.series.push(row);
            p.events_written = events.len();
        }
    }

    /// Writes a snapshot of the current state, and the series and events so far.
    fn write_snapshot(&mut self) -> Result<(), IoError> {
        let m = &self.model;
        let p = &mut self.progress;
        if p.series_on {
            p.series.write(self.dir.join("series.csv"))?;
            if let Some(j) = &m.joints {
                let events = j.events();
                hfdem_io::write_atomic(self.dir.join("events.csv"), events_csv(events).as_bytes())?;
            }
        }
        let fields = p.fields.as_ref().is_none_or(|f| !f.is_empty());
        if p.vtu && fields {
            let file = format!("fields_{:05}.vtu", p.outputs);
            let mut grid = fields_grid(m);
            if p.source_element.len() == m.mesh.tets.len() {
                grid.cell_data.push(DataArray::i32(
                    "source_element",
                    1,
                    p.source_element.iter().map(|&t| t as i32).collect(),
                ));
            }
            if let Some(keep) = &p.fields {
                grid.point_data.retain(|a| keep.contains(&a.name));
                grid.cell_data.retain(|a| keep.contains(&a.name));
            }
            write_vtu(self.dir.join(&file), &grid)?;
            p.pvd.add(m.time(), file, 0);
        }
        if p.vtu {
            if m.joints.is_some() {
                let file = format!("cracks_{:05}.vtu", p.outputs);
                let (points, tris, grid) = cracks_grid(m);
                write_vtu(
                    self.dir.join(&file),
                    &Grid {
                        points: &points,
                        cells: Cells::Triangle(&tris),
                        ..grid
                    },
                )?;
                p.pvd.add(m.time(), file, 1);
            }
            p.pvd.write(self.dir.join("run.pvd"))?;
        }
        p.outputs += 1;
        Ok(())
    }

    /// Runs all steps, writing a row and a snapshot at their schedules and at the end; with
    /// `progress`, a live status line on the terminal (none when stderr is not one).
    pub fn run(self, progress: bool) -> Result<RunSummary, RunError> {
        let line = if progress {
            crate::progress::TerminalLine::new()
        } else {
            None
        };
        let result = self.run_with(&mut |s| {
            if let Some(l) = &line {
                l.show(s);
            }
            true
        });
        if let Some(l) = &line {
            match result {
                Ok(_) => l.finish(),
                Err(_) => l.abandon(),
            }
        }
        result
    }

    /// Runs all steps as [`Runner::run`] does, handing `hook` the run's [`Status`] about every
    /// half second and at the end; a hook that returns `false` stops the run there
    /// ([`RunError::Stopped`]) with its outputs written up to that step.
    pub fn run_with(
        mut self,
        hook: &mut dyn FnMut(&Status) -> bool,
    ) -> Result<RunSummary, RunError> {
        let start = Instant::now();
        let (total, snapshots, rows, ck) = (
            self.progress.total,
            self.progress.snapshots,
            self.progress.rows,
            self.progress.checkpoint_every,
        );
        let first = self.model.integrator.steps;
        let mut clock = crate::progress::Clock::new(first);
        let mut record = RunRecord::read(&self.dir)
            .filter(|_| first > 0)
            .unwrap_or_else(|| crate::record::start(&self.progress.scene, &self.model, total));
        record.status = "running".into();
        record.error = None;
        record.summary = None;
        record.write(&self.dir)?;
        if first == 0 {
            self.push_row();
            self.write_snapshot()?;
        }
        let mut stop: Option<(&str, Option<Instability>)> = None;
        let mut snapshot_at = first;
        for s in first + 1..=total {
            self.model.step();
            let snapshot = snapshots.due(s) || s == total;
            let row = rows.due(s) || s == total;
            if row {
                self.push_row();
            }
            if snapshot {
                if let Err(e) = self.model.check() {
                    stop = Some(("unstable", Some(e)));
                    break;
                }
                self.write_snapshot()?;
                snapshot_at = s;
            }
            // (a snapshot step was checked just above)
            if ck > 0 && s % ck == 0 && s < total {
                if !snapshot && let Err(e) = self.model.check() {
                    stop = Some(("unstable", Some(e)));
                    break;
                }
                crate::checkpoint::save(&self.dir, &self.model, &self.progress)?;
            }
            if s < total && clock.due() && !hook(&clock.status(&self.model, total, false)) {
                stop = Some(("stopped", None));
                break;
            }
        }
        let summary = self.summary(start);
        match stop {
            None => {
                hook(&clock.status(&self.model, total, true));
                crate::record::end(&mut record, "finished", None, &summary);
                record.write(&self.dir)?;
                Ok(summary)
            }
            Some((status, e)) => {
                // keep what was written and add the state where it stopped (unless this step's
                // snapshot is already that state), for diagnosis
                let s = self.model.integrator.steps;
                if !(rows.due(s) || s == total) {
                    self.push_row();
                }
                if snapshot_at != s {
                    let _ = self.write_snapshot();
                }
                crate::record::end(
                    &mut record,
                    status,
                    e.as_ref().map(|e| e.to_string()),
                    &summary,
                );
                let _ = record.write(&self.dir);
                Err(match e {
                    Some(e) => RunError::Unstable(e, self.dir.clone()),
                    None => RunError::Stopped(s, self.dir.clone()),
                })
            }
        }
    }

    fn summary(&self, start: Instant) -> RunSummary {
        let m = &self.model;
        RunSummary {
            steps: m.integrator.steps,
            time: m.time(),
            dt: m.dt(),
            stable_dt: m.stable_dt(),
            wall_s: start.elapsed().as_secs_f64(),
            outputs: self.progress.outputs,
            output_dir: self.dir.clone(),
            tets: m.tets.len(),
            joints: m.joints.as_ref().map_or(0, |j| j.len()),
            broken_joints: m.joints.as_ref().map_or(0, |j| j.broken_count()),
            break_events: m.joints.as_ref().map_or(0, |j| j.events().len()),
            joint_work: m.joint_work(),
            fluid: m.seepage.as_ref().map(|s| s.solver.balance()),
            fracture: m.fracture.as_ref().map(|f| {
                (
                    f.injected_volume(),
                    f.flow.fracture_volume(),
                    f.flow.wetted_area(),
                    f.flow.balance().leaked,
                    f.flow.face_count(),
                )
            }),
            fluid_total: m.fluid_balance(),
            nodes: m.state.len(),
            kinetic_energy: m.kinetic_energy(),
            strain_energy: m.strain_energy(),
            prestress_energy: m.prestress_energy(),
            external_work: m.integrator.energy.external_work,
            fluid_work: m.fluid_work(),
            pore_fluid_work: m.pore_fluid_work(),
            contact_work: m.contact_work(),
            damping_dissipation: m.integrator.energy.damping_dissipation,
            profile: m.profile,
            notes: m.notes(),
        }
    }
}
