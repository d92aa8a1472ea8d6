//! The `hfdem` command line: `run`, `resume`, `report`, `check`, `mesh-info`.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context;
use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "hfdem",
    version,
    about = "3D hydraulic fracturing by the coupled hydro-mechanical FDEM"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// How large a run may be; the defaults fit this machine.
#[derive(clap::Args, Clone, Copy)]
struct LimitArgs {
    /// Most tetrahedra a mesh may have (default: the machine's memory at ≈ 4 kB each).
    #[arg(long, value_name = "N")]
    max_elements: Option<u64>,
    /// Most steps a run may take (default 10⁸).
    #[arg(long, value_name = "N")]
    max_steps: Option<u64>,
    /// Most snapshots a run may write (default 5000).
    #[arg(long, value_name = "N")]
    max_outputs: Option<u64>,
    /// Most rows a run's series.csv may have (default 10⁶).
    #[arg(long, value_name = "N")]
    max_rows: Option<u64>,
}

impl LimitArgs {
    fn limits(self) -> hfdem::scene::Limits {
        let d = hfdem::scene::Limits::default();
        hfdem::scene::Limits {
            max_elements: self.max_elements.unwrap_or(d.max_elements),
            max_steps: self.max_steps.unwrap_or(d.max_steps),
            max_outputs: self.max_outputs.unwrap_or(d.max_outputs),
            max_rows: self.max_rows.unwrap_or(d.max_rows),
        }
    }
}

#[derive(Subcommand)]
enum Command {
    /// Run a scene (the built-in default scene when none is given).
    Run {
        /// Scene file (RON). See docs/scene.md.
        scene: Option<PathBuf>,
        /// Output folder (overrides the scene's).
        #[arg(long)]
        output: Option<PathBuf>,
        /// No live status line.
        #[arg(long)]
        quiet: bool,
        /// No report.html at the end.
        #[arg(long)]
        no_report: bool,
        /// Write a checkpoint every T seconds of simulated time (`hfdem resume` continues it).
        #[arg(long, value_name = "T")]
        checkpoint_every: Option<f64>,
        #[command(flatten)]
        limits: LimitArgs,
        /// Clear an output folder that holds another scene's outputs instead of refusing it.
        #[arg(long)]
        force: bool,
    },
    /// Continue a run from the checkpoint in its output folder, to the same result as had it
    /// not stopped.
    Resume {
        /// The output folder of the stopped run (holds checkpoint.ron).
        dir: PathBuf,
        /// No live status line.
        #[arg(long)]
        quiet: bool,
        /// No report.html at the end.
        #[arg(long)]
        no_report: bool,
        /// Checkpoint interval (s of simulated time) from here on; the stopped run's by default.
        #[arg(long, value_name = "T")]
        checkpoint_every: Option<f64>,
    },
    /// Write report.html (and report/*.png) for a run's output folder: its pressure, volumes,
    /// fracture area and extent, break events, energy and fluid balances, profile. Works on a run
    /// that stopped or was killed, from the files it left.
    Report {
        /// The run's output folder.
        dir: PathBuf,
        /// Only the page, no PNG files.
        #[arg(long)]
        no_png: bool,
    },
    /// Validate a scene and print the model size, the modules built and the stable step.
    Check {
        /// Scene file (RON); the built-in default scene when omitted.
        scene: Option<PathBuf>,
        #[command(flatten)]
        limits: LimitArgs,
    },
    /// Read a mesh file and print its size, groups and quality.
    MeshInfo {
        /// Gmsh .msh file.
        file: PathBuf,
    },
}

fn scene_text(scene: &Option<PathBuf>) -> anyhow::Result<(String, PathBuf)> {
    match scene {
        Some(p) => Ok((
            std::fs::read_to_string(p)
                .with_context(|| format!("cannot read scene file {}", p.display()))?,
            p.clone(),
        )),
        None => Ok((
            hfdem::DEFAULT_SCENE.to_string(),
            PathBuf::from("<built-in default scene>"),
        )),
    }
}

fn main() -> ExitCode {
    match real_main() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", message(&e));
            ExitCode::FAILURE
        }
    }
}

/// The error and its causes, each cause once ([`hfdem::error_message`]).
fn message(e: &anyhow::Error) -> String {
    hfdem::error_message(e.as_ref())
}

fn real_main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::Run {
            scene,
            output,
            quiet,
            no_report,
            checkpoint_every,
            limits,
            force,
        } => {
            let (text, path) = scene_text(&scene)?;
            let opts = hfdem::run::RunOptions {
                output_dir: output,
                quiet,
                checkpoint_every,
                limits: limits.limits(),
                force,
            };
            let result = hfdem::run::run_scene_text(&text, &path, &opts);
            finish(result, no_report, quiet)?;
        }
        Command::Resume {
            dir,
            quiet,
            no_report,
            checkpoint_every,
        } => {
            let opts = hfdem::run::RunOptions {
                output_dir: None,
                quiet,
                checkpoint_every,
                ..Default::default()
            };
            let result = hfdem::run::resume(&dir, &opts);
            finish(result, no_report, quiet)?;
        }
        Command::Report { dir, no_png } => {
            let opts = hfdem::report::Options {
                png: !no_png,
                ..Default::default()
            };
            let r = hfdem::report::write_report(&dir, &opts)?;
            print_report(&r);
        }
        Command::Check { scene, limits } => check(&scene, &limits.limits())?,
        Command::MeshInfo { file } => {
            let mesh = hfdem::mesh::gmsh::read_msh(Path::new(&file))?;
            let (lo, hi) = mesh.bounding_box();
            println!("file:        {}", file.display());
            println!("vertices:    {}", mesh.vertices.len());
            println!("bounds:      {lo:?} .. {hi:?} m");
            println!("regions:     {}", mesh.regions.join(", "));
            println!("surfaces:    {}", mesh.surfaces.join(", "));
            println!(
                "{}",
                hfdem::mesh::quality::report(&mesh, hfdem::mesh::quality::SLIVER_DIHEDRAL_DEG)
            );
        }
    }
    Ok(())
}

/// The end of `run` and `resume`: the summary, and the report of what was written — also when
/// the run stopped unstable, whose outputs are what a person needs to see.
fn finish(
    result: Result<hfdem::run::RunSummary, hfdem::run::RunError>,
    no_report: bool,
    quiet: bool,
) -> anyhow::Result<()> {
    let dir = match &result {
        Ok(s) => Some(s.output_dir.clone()),
        Err(hfdem::run::RunError::Unstable(_, d) | hfdem::run::RunError::Stopped(_, d)) => {
            Some(d.clone())
        }
        Err(_) => None,
    };
    if let Ok(s) = &result {
        println!("{s}");
    }
    if let (Some(dir), false) = (dir, no_report) {
        match hfdem::report::write_report(&dir, &hfdem::report::Options::default()) {
            Ok(r) if !quiet => print_report(&r),
            Ok(_) => {}
            Err(e) => eprintln!("warning: no report: {e}"),
        }
    }
    result.map(|_| ()).map_err(Into::into)
}

fn print_report(r: &hfdem::report::Report) {
    println!(
        "report:   {} ({} figures; PNG files in {})",
        r.html.display(),
        r.figures.len(),
        r.html.with_file_name("report").display()
    );
    for p in &r.problems {
        println!("          not in the report: {p}");
    }
}

/// `hfdem check`: the model a scene builds, its modules, steps and mesh quality, and its
/// warnings.
fn check(scene: &Option<PathBuf>, limits: &hfdem::scene::Limits) -> anyhow::Result<()> {
    let (text, path) = scene_text(scene)?;
    let (built, model) = hfdem::run::prepare_within(&text, &path, limits)?;
    let mut q =
        hfdem::mesh::quality::report(&model.mesh, hfdem::mesh::quality::SLIVER_DIHEDRAL_DEG);
    // name the slivers by their number in the mesh file, not the renumbered one
    for s in &mut q.slivers {
        s.0 = built.source_tet.get(s.0).map_or(s.0, |&t| t as usize);
    }
    q.slivers.sort_by_key(|s| s.0);
    println!("scene:       {}", path.display());
    let joints = model.joints.as_ref();
    println!(
        "model:       {} nodes, {} tetrahedra, {} joints ({} pre-existing)",
        model.state.len(),
        model.tets.len(),
        joints.map_or(0, |j| j.len()),
        joints.map_or(0, |j| j.broken_count())
    );
    if let Some(j) = joints.filter(|j| j.laws().len() > 1) {
        let mut count = vec![0usize; j.laws().len()];
        for &l in j.law_of() {
            count[l as usize] += 1;
        }
        let per: Vec<String> = count
            .iter()
            .enumerate()
            .map(|(k, n)| match k {
                0 => format!("{n} on `law`"),
                _ => format!("{n} on region law {k}"),
            })
            .collect();
        println!("joint laws:  {}", per.join(", "));
    }
    for m in &model.integrator.mirrors {
        println!(
            "mirror:      {} (plane {} = {}): {} ghost nodes; the rock beyond is this one's image",
            m.name,
            ["x", "y", "z"][m.axis.min(2)],
            m.at,
            m.pairs.len()
        );
    }
    println!("regions:     {}", model.mesh.regions.join(", "));
    println!("modules:     {}", model.modules().join(", "));
    println!(
        "stable Δt:   {:.4e} s (tetrahedra and joints, damping included)",
        model.stable_dt()
    );
    print_modules(&model);
    if model.mass_scaling > 1.0 {
        println!(
            "mass scaling: density × {:.4e} in the mechanics (waves and stable step × {:.3e} slower / longer; quasi-static only)",
            model.mass_scaling,
            model.mass_scaling.sqrt()
        );
    }
    println!("Δt in use:   {:.4e} s", model.dt());
    println!(
        "steps:       {}",
        hfdem::run::planned_steps(&built, model.dt())
    );
    println!(
        "dihedral    {:.2}° .. {:.2}°, max aspect {:.2}, slivers (a dihedral > {}°): {}, flat (< {}°, well-shaped): {}",
        q.min_dihedral_deg,
        q.max_dihedral_deg,
        q.max_aspect,
        q.sliver_threshold_deg,
        q.slivers.len(),
        hfdem::mesh::quality::FLAT_DIHEDRAL_DEG,
        q.flat
    );
    for w in &model.warnings {
        println!("warning:     {w}");
    }
    println!("ok");
    Ok(())
}

/// The contact, seepage and fracture-flow modules of a model, one line each.
fn print_modules(model: &hfdem::coupling::Model) {
    if let Some(c) = &model.contact {
        let p = &c.params;
        println!(
            "contact:     full (parry3d broad phase + node-to-surface penalty): k_n {:.3e} Pa/m, μ {:.3}, normal damping {} of critical, buffer {:.3e} m; {} candidate tetrahedra, {} surface nodes, {} pairs",
            p.penalty,
            p.friction,
            p.normal_damping,
            p.buffer,
            c.stats.tets,
            c.stats.nodes,
            c.stats.pairs
        );
    }
    if let Some(s) = &model.seepage {
        println!(
            "seepage:     {} vertices, explicit stable Δt {:.4e} s, solver {}",
            s.solver.len(),
            s.stable_dt,
            if s.config.implicit {
                "implicit (factorised once)"
            } else {
                "explicit"
            }
        );
    }
    if let Some(f) = &model.fracture {
        let limit = f.flow.stable_step();
        println!(
            "fracture:    {} faces, {} vertices, explicit stable Δt {}, solver {}, leak-off {:?}",
            f.flow.face_count(),
            f.flow.len(),
            if limit.is_finite() {
                format!("{limit:.4e} s")
            } else {
                "none (no flow yet)".into()
            },
            if f.config.implicit {
                "implicit (active set, sparse Cholesky per step)".to_string()
            } else {
                format!(
                    "explicit ({} substeps per step)",
                    (model.dt() / limit).ceil().max(1.0)
                )
            },
            f.config.leak_off
        );
    }
}
