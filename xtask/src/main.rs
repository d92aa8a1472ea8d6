//! `cargo xtask` — project tasks for hfdem.
//!
//! `cargo xtask verify [--quick] [--case NAME] [--json PATH] [--compare REV-or-FILE]
//! [--mesh-order hilbert|as-given]` runs the verification cases of `cases/verification/` (docs/design.md
//! §4): each case is a scene at several resolutions compared with a closed form from
//! `hfdem-analytic` (`--mesh-order` overrides every scene's memory order of the mesh). It writes
//! `target/verify/results.json` (one record per case and resolution: error metrics, tolerances,
//! wall time, elements, steps, threads, and the solution curves), `cases.json`, the report
//! (`report.md`, `report.html`, `plots/*.svg`; see `report.rs`), appends to `history.jsonl`, and
//! exits non-zero when a case misses its tolerance. Tolerances live in the case files, not here.
//! `--quick` runs each case's first resolution, except cases marked `quick: false` (studies too
//! long for CI), which it names and leaves out.
//! `--hard` runs the hard cases of `cases/hard/` too (`hard.rs`), into the same report.

mod bench;
mod hard;
mod report;

use report::{CaseInfo, Curve, HardRecord, Record};

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use hfdem::coupling::Model;
use hfdem::scene::{
    AmplitudeSpec, Boundary, MeshSource, PreExistingSpec, Scene, SolidMode, Strain,
};
use serde::Deserialize;

/// A verification case file.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Case {
    /// The problem in one paragraph.
    description: String,
    /// The closed form and its source.
    closed_form: String,
    /// Which comparison to make.
    check: Check,
    /// Resolutions, coarsest first; each overrides the box mesh cells.
    resolutions: Vec<Resolution>,
    /// Tolerance of each metric (relative), for every resolution unless it gives its own.
    tolerance: BTreeMap<String, f64>,
    scene: Scene,
    /// A metric that must fall from each resolution to the next (checked on full runs).
    #[serde(default)]
    decreasing: Option<String>,
    /// Whether `--quick` runs the case (its first resolution); `false` for a study too long for
    /// CI, which only full runs do (the quick run says it left it out).
    #[serde(default = "yes")]
    quick: bool,
}

fn yes() -> bool {
    true
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Resolution {
    name: String,
    cells: [usize; 3],
    #[serde(default)]
    tolerance: Option<BTreeMap<String, f64>>,
    /// Override of the joint penalty (Pa).
    #[serde(default)]
    penalty: Option<f64>,
    /// Override of the density scaling (`time.mass_scaling`).
    #[serde(default)]
    mass_scaling: Option<f64>,
    /// A mesh file for this resolution (relative to the case file), for cases meshed by Gmsh;
    /// `cells` is then ignored.
    #[serde(default)]
    mesh: Option<String>,
    /// Override of the principal in-situ stresses (σ_xx, σ_yy, σ_zz; Pa, tension positive) of
    /// the first `in_situ` entry, and of the pressures held on the faces `xmax`, `ymax` and `zmax`
    /// (−σ_xx, −σ_yy, −σ_zz) that keep them: one stress state per resolution.
    #[serde(default)]
    stress: Option<[f64; 3]>,
}

#[derive(Deserialize, Clone)]
enum Check {
    /// Uniform strain imposed on the boundary: every element's stress against the exact one.
    Patch,
    /// Arrival of a pulse at the plane x = station (m) against L/c_p.
    Wave { station: f64 },
    /// Uniaxial compression: E and ν from the reaction on `top` and the strains.
    Uniaxial { top: String, lateral: String },
    /// One layer of joints (the interface of two blocks) driven by the prescribed `top` until it
    /// breaks: traction from the reaction over the joint area against opening and slip.
    JointDrive { top: String, mode: DriveMode },
    /// A bar pulled by `top` to failure: peak stress against f_t and the number of cracks.
    Tension { top: String },
    /// Transient seepage in a column 0 ≤ x ≤ `length` from a pressure step at x = 0 (no flow at
    /// the far end): L2 pressure error at the end time against the series solution.
    SeepColumn { length: f64 },
    /// Steady radial flow between a borehole (pressure on `well`, radius `well_radius`) and an
    /// outer boundary (`outer`, `outer_radius`): L2 pressure error against Thiem's profile.
    Thiem {
        well: String,
        outer: String,
        well_radius: f64,
        outer_radius: f64,
    },
    /// Steady flow around a small spherical cavity at the centre of a box, its wall and the
    /// box's faces held at the closed form of a point source of `rate` (m³/s) at the centre: L2
    /// pressure error over the vertices.
    Aniso { rate: f64 },
    /// Terzaghi consolidation of a column under `load` (Pa) on `top` (drained, z = H; the base
    /// impermeable and fixed): pore pressure and settlement at `times` (s, measured from the middle
    /// of the load's smooth ramp of `ramp` s) against the series.
    Terzaghi {
        top: String,
        load: f64,
        ramp: f64,
        times: Vec<f64>,
    },
    /// Mandel's problem on a quarter specimen (x from the centre to the drained edge at `a`): a
    /// force `force` per unit length on the half-width through a rigid platen; pore pressure at
    /// `times` (s, from the middle of the load ramp of `ramp` s) against the series.
    Mandel {
        a: f64,
        force: f64,
        ramp: f64,
        times: Vec<f64>,
    },
    /// A Brazilian disc under a pressure ramp on two opposite rim strips of half-angle
    /// `half_angle` (degrees): the tensile strength from the pressure at which the centre cracks.
    Brazilian {
        top: String,
        diameter: f64,
        half_angle: f64,
    },
    /// A pre-broken interface under a normal pressure, sheared along x; the friction is the force
    /// of the joints on the `held` block.
    ShearSlide { held: String, normal_stress: f64 },
    /// Steady flow in a rigid fracture of `length` × `width` between held edges at x = 0 and
    /// x = `length`: the inflow against the cubic law and the pressure against the linear profile.
    Plates { length: f64, width: f64 },
    /// A pressure step at x = 0 of a rigid fracture of `length` (no flow at the far end): L2
    /// pressure error against the series solution.
    PlatesTransient { length: f64 },
    /// A fracture held at a pressure leaking into the matrix on both faces: the leak-off rate of
    /// each step against the half-space solution, from time `from` (s) to the end.
    Leakoff { from: f64 },
    /// A pressurised pre-existing penny crack of `radius` centred at the origin on z = 0: the
    /// opening at the crack vertices against Sneddon's profile.
    Sneddon { radius: f64 },
    /// A block on a plane tilted (through gravity) at each of `angles` (degrees) with friction
    /// angle `friction`: its acceleration along the slope.
    Incline {
        block: String,
        angles: Vec<f64>,
        friction: f64,
    },
    /// Two bodies colliding: momentum drift and kinetic energy after separation.
    Impact { left: String, right: String },
    /// Blocks stacked on a fixed base (bottom first): mean penetration against the penalty
    /// estimate, and its drift over `steps_after` more steps.
    Stack {
        base: String,
        blocks: Vec<String>,
        steps_after: u64,
    },
    /// Pieces falling onto a base: the deepest penetration at every `every` steps against a tenth
    /// of the element size `element`, and the settled mean penetration.
    Fragments { every: u64, element: f64 },
    /// Breakdown of a borehole (vertical, along z; its wall the surface the first injection names)
    /// pressurised by a rate-controlled injection under σ_h = −σ_xx and σ_H = −σ_yy of the scene's
    /// in-situ stress: the peak injection pressure against Hubbert–Willis, P_b = 3σ_h − σ_H + T
    /// (T = the joints' f_t, no pore pressure), or Haimson–Fairhurst where the matrix is
    /// Biot-coupled; the pressure at the first break (`initiation_*`) and where that joint lies
    /// (its depth behind the wall, its azimuth from σ_H); and the orientation of the broken
    /// joints: the angle between the σ_h axis and the principal direction of Σ A n⊗n over them
    /// (0 when the fracture runs along σ_H).
    Breakdown,
    /// A hydraulic fracture on z = 0 growing along x into a pre-existing frictional interface on
    /// the plane x = `interface_x` (normal x): whether it crosses (a joint on z = 0 beyond the
    /// interface, by more than `beyond` m, breaks) against the Renshaw–Pollard criterion with
    /// σ_H = −σ_xx across the interface, σ_h = −σ_zz across the fracture, T₀ = f_t and the
    /// interface's friction μ = tan(residual friction).
    Crossing { interface_x: f64, beyond: f64 },
    /// A hydraulic fracture on the plane z = 0 driven by the scene's first injection (rate
    /// control), against the vertex solution of its `regime`: its size, the opening at the
    /// injection point and (K-vertex) the net pressure at `samples` times over the second half of
    /// the injection.
    HydraulicFracture {
        geometry: Geometry,
        samples: usize,
        #[serde(default)]
        regime: Regime,
    },
}

/// Which limit of hydraulic-fracture propagation a case is compared with.
#[derive(Deserialize, Clone, Copy, PartialEq, Default)]
enum Regime {
    /// Toughness-dominated (the K-vertex: zero viscosity).
    #[default]
    Toughness,
    /// Viscosity-dominated (the M-vertex: zero toughness; radial only).
    Viscosity,
}

/// The shape of a hydraulic-fracture case.
#[derive(Deserialize, Clone, Copy, PartialEq)]
enum Geometry {
    /// Plane strain: a slab `thickness` thick with rollers on its faces, half symmetry about
    /// x = 0 (the model holds one wing: Q = 2 × rate / thickness per unit height).
    Kgd { thickness: f64 },
    /// Penny-shaped about the z axis, quarter symmetry about x = 0 and y = 0 (Q = 4 × rate).
    Radial,
}

#[derive(Deserialize, Clone, Copy, PartialEq)]
enum DriveMode {
    Opening,
    Slip,
    Mixed,
}

/// The `.ron` files of a folder, sorted.
fn ron_files(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("cannot list {}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "ron"))
        .collect();
    files.sort();
    Ok(files)
}

/// A file's name without its extension.
fn stem(file: &Path) -> String {
    file.file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("?")
        .to_string()
}

/// The RON options of the case files (as the scene files: implicit `Some`, unwrapped newtypes).
fn ron_options() -> ron::Options {
    ron::Options::default().with_default_extension(
        ron::extensions::Extensions::IMPLICIT_SOME
            | ron::extensions::Extensions::UNWRAP_VARIANT_NEWTYPES,
    )
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default()
}

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("verify") => verify(&args[1..]),
        Some("bench") => bench::bench(&root(), &args[1..]),
        Some("report") => redraw_report(),
        _ => {
            eprintln!(
                "usage: cargo xtask verify [--quick] [--hard] [--case NAME] [--json PATH] [--compare REV-or-FILE] [--mesh-order hilbert|as-given]\n       cargo xtask report       (redraw target/verify/report.* from its JSON files)\n       cargo xtask bench [--no-run]"
            );
            bail!("unknown or missing task")
        }
    }
}

/// Redraws the report from `results.json`, `cases.json` and `hard.json` in `target/verify`.
fn redraw_report() -> Result<()> {
    let out = root().join("target").join("verify");
    let read = |f: &str| -> Result<Option<String>> {
        let p = out.join(f);
        if p.is_file() {
            Ok(Some(
                std::fs::read_to_string(&p)
                    .with_context(|| format!("cannot read {}", p.display()))?,
            ))
        } else {
            Ok(None)
        }
    };
    let records: Vec<Record> = match read("results.json")? {
        Some(t) => serde_json::from_str(&t).context("results.json is not a list of records")?,
        None => bail!(
            "no {} — run `cargo xtask verify` first",
            out.join("results.json").display()
        ),
    };
    let infos: Vec<CaseInfo> = match read("cases.json")? {
        Some(t) => serde_json::from_str(&t).context("cases.json is not a list of cases")?,
        None => Vec::new(),
    };
    let hard: Vec<HardRecord> = match read("hard.json")? {
        Some(t) => serde_json::from_str(&t).context("hard.json is not a list of hard cases")?,
        None => Vec::new(),
    };
    let plots = report::write(&infos, &records, &hard, &out)?;
    println!(
        "report: {} ({} plots)",
        out.join("report.html").display(),
        plots.len()
    );
    Ok(())
}

fn verify(args: &[String]) -> Result<()> {
    let mut quick = false;
    let mut hard = false;
    let mut only: Option<String> = None;
    let mut json: Option<PathBuf> = None;
    let mut against: Option<String> = None;
    let mut order: Option<hfdem::scene::MeshOrder> = None;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--quick" => quick = true,
            "--hard" => hard = true,
            "--case" => only = Some(it.next().context("--case needs a name")?.clone()),
            "--json" => json = Some(PathBuf::from(it.next().context("--json needs a path")?)),
            "--compare" => {
                against = Some(
                    it.next()
                        .context("--compare needs a commit or a file")?
                        .clone(),
                )
            }
            "--mesh-order" => {
                order = Some(match it.next().map(String::as_str) {
                    Some("hilbert") => hfdem::scene::MeshOrder::Hilbert,
                    Some("as-given") => hfdem::scene::MeshOrder::AsGiven,
                    other => bail!("--mesh-order needs `hilbert` or `as-given`, not {other:?}"),
                })
            }
            other => bail!(
                "unknown option {other:?} (allowed: --quick, --hard, --case NAME, --json PATH, --compare REV-or-FILE, --mesh-order hilbert|as-given)"
            ),
        }
    }
    let out = root().join("target").join("verify");
    std::fs::create_dir_all(&out)?;
    // `--hard --case NAME` with NAME a hard case runs that one alone
    let hard_only = hard
        && only.as_ref().is_some_and(|o| {
            root()
                .join("cases")
                .join("hard")
                .join(format!("{o}.ron"))
                .is_file()
        });
    // the run to compare with, looked up before the cases run (a wrong name fails at once)
    let history = out.join("history.jsonl");
    let baseline = against
        .as_deref()
        .map(|spec| report::baseline(spec, &history))
        .transpose()?;
    let dir = root().join("cases").join("verification");
    let files = ron_files(&dir)?;
    let mut records = Vec::new();
    let mut infos = Vec::new();
    let mut found = false;
    for file in &files {
        let name = stem(file);
        if hard_only || only.as_ref().is_some_and(|o| *o != name) {
            continue;
        }
        found = true;
        let text = std::fs::read_to_string(file)?;
        let case: Case = ron_options()
            .from_str(&text)
            .map_err(|e| anyhow::anyhow!("{}:{}: {}", file.display(), e.span.start, e.code))?;
        let mut info = CaseInfo {
            name: name.clone(),
            description: case.description.clone(),
            closed_form: case.closed_form.clone(),
            notes: Vec::new(),
        };
        if quick && !case.quick {
            println!(
                "{name:<10} left out of --quick (a full-run study: cargo xtask verify --case {name})"
            );
            continue;
        }
        let resolutions: Vec<&Resolution> = if quick {
            case.resolutions.iter().take(1).collect()
        } else {
            case.resolutions.iter().collect()
        };
        for res in resolutions {
            let rec = run_case(&name, &case, res, &text, file, order)?;
            let fmt = |m: &BTreeMap<String, f64>| {
                m.iter()
                    .map(|(k, v)| format!("{k} = {v:.3e}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            println!(
                "{:<10} {:<8} {:>7} tets {:>7} steps {:>8.2} s  {}  [{}]",
                rec.case,
                rec.resolution,
                rec.elements,
                rec.steps,
                rec.wall_s,
                fmt(&rec.metrics),
                if rec.pass { "pass" } else { "FAIL" }
            );
            records.push(rec);
        }
        if let (Some(metric), false) = (&case.decreasing, quick) {
            // every resolution must report the metric (a misspelt name fails, it is not
            // skipped), and there must be two to compare
            let values: Vec<Option<f64>> = records
                .iter()
                .filter(|r| r.case == name)
                .map(|r| r.metrics.get(metric).copied())
                .collect();
            let falls = falls_with_resolution(&values);
            info.notes.push(format!(
                "{metric} falls with each resolution: {}",
                if falls { "yes" } else { "NO" }
            ));
            println!(
                "{name:<10} {metric} falls with each resolution: {}",
                if falls { "yes" } else { "NO" }
            );
            if !falls {
                for r in records.iter_mut().filter(|r| r.case == name) {
                    r.pass = false;
                }
            }
        }
        infos.push(info);
    }
    if !found && !hard_only {
        bail!(
            "no verification case named {:?} in {}{}",
            only.unwrap_or_default(),
            dir.display(),
            if hard {
                " nor a hard case in cases/hard"
            } else {
                ""
            }
        );
    }
    let json_path = json.unwrap_or_else(|| out.join("results.json"));
    hfdem::io::write_atomic(
        &json_path,
        serde_json::to_string_pretty(&records)?.as_bytes(),
    )?;
    hfdem::io::write_atomic(
        out.join("cases.json"),
        serde_json::to_string_pretty(&infos)?.as_bytes(),
    )?;
    // the hard cases of this run, or those of the last run that had them
    let hard_records: Vec<HardRecord> = if hard {
        let only_hard = if hard_only { only.as_deref() } else { None };
        hard::run(&root(), only_hard, &out)?
    } else {
        std::fs::read_to_string(out.join("hard.json"))
            .ok()
            .and_then(|t| serde_json::from_str(&t).ok())
            .unwrap_or_default()
    };
    let plots = report::write(&infos, &records, &hard_records, &out)?;
    report::append_history(&out, &report::commit_id(&root()), &records)?;
    if let (Some(spec), Some(before)) = (&against, &baseline) {
        println!("compared with {spec}:");
        for line in report::compare(&records, before) {
            println!("  {line}");
        }
    }
    let failed: Vec<String> = records
        .iter()
        .filter(|r| !r.pass)
        .map(|r| format!("{}/{}", r.case, r.resolution))
        .collect();
    println!(
        "results: {}  report: {} (and report.html, {} plots)  history: {}",
        json_path.display(),
        out.join("report.md").display(),
        plots.len(),
        history.display()
    );
    let passed = records.len() - failed.len();
    println!("verify: {passed} passed, {} failed", failed.len());
    let mut problems = Vec::new();
    if !failed.is_empty() {
        problems.push(format!(
            "cases missed their tolerance: {}",
            failed.join(", ")
        ));
    }
    if hard {
        let odd: Vec<&str> = hard_records
            .iter()
            .filter(|r| !r.pass)
            .map(|r| r.case.as_str())
            .collect();
        println!(
            "hard: {} as expected, {} not",
            hard_records.len() - odd.len(),
            odd.len()
        );
        if !odd.is_empty() {
            problems.push(format!("hard cases not as expected: {}", odd.join(", ")));
        }
    }
    if !problems.is_empty() {
        bail!("{}", problems.join("; "));
    }
    Ok(())
}

/// Whether a metric falls from each resolution to the next: every resolution must report it (a
/// misspelt or missing metric fails rather than being skipped), and there must be two to compare.
fn falls_with_resolution(values: &[Option<f64>]) -> bool {
    values.len() >= 2
        && values.windows(2).all(|w| match (w[0], w[1]) {
            (Some(a), Some(b)) => b < a,
            _ => false,
        })
}

/// Runs one resolution of a case; `order` replaces the scene's `mesh_order` (to time a case with
/// and without the renumbering).
fn run_case(
    name: &str,
    case: &Case,
    res: &Resolution,
    text: &str,
    file: &Path,
    order: Option<hfdem::scene::MeshOrder>,
) -> Result<Record> {
    let mut scene = case.scene.clone();
    if let Some(o) = order {
        scene.mesh_order = o;
    }
    match (&mut scene.mesh, &res.mesh) {
        (MeshSource::File { path }, Some(file)) => *path = file.clone(),
        (MeshSource::Box(b), None) => b.cells = res.cells,
        (MeshSource::Boxes(_), None) => {}
        _ => bail!(
            "{name}/{}: a resolution sets `mesh` for a File scene, or `cells` for a Box scene",
            res.name
        ),
    }
    if let (Some(p), Some(j)) = (res.penalty, scene.joints.as_mut()) {
        j.law.penalty = hfdem::scene::Positive(p);
    }
    if let (Some(p), Some(c)) = (res.penalty, scene.contact.as_mut()) {
        c.penalty = hfdem::scene::Positive(p);
    }
    if let Some(s) = res.mass_scaling {
        scene.time.mass_scaling = Some(hfdem::scene::Positive(s));
    }
    if let Some(st) = res.stress {
        let situ = scene
            .in_situ
            .first_mut()
            .with_context(|| format!("{name}/{}: `stress` needs an in_situ entry", res.name))?;
        situ.stress[..3].copy_from_slice(&st);
        for b in &mut scene.boundary {
            if let Boundary::Pressure { on, value, .. } = b {
                match on.as_str() {
                    "xmax" => *value = -st[0],
                    "ymax" => *value = -st[1],
                    "zmax" => *value = -st[2],
                    _ => {}
                }
            }
        }
    }
    let start = Instant::now();
    let built = hfdem::scene::build(&scene, text, file)?;
    let mut model = Model::new(built.mesh.clone(), built.config.clone())
        .map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
    let steps = hfdem::run::planned_steps(&built, model.dt());
    let mat = &scene.materials[0];
    let (young, poisson, density) = (mat.young.0, mat.poisson.0, mat.density.0);
    let mut metrics = BTreeMap::new();
    // steps of models run beside `model` (one per angle of the incline)
    let mut side_steps = 0u64;
    let mut curves: Vec<Curve> = Vec::new();
    let joint_metrics = joint_check(name, &case.check, &scene, &mut model, steps, &mut curves)?;
    match &case.check {
        Check::JointDrive { .. }
        | Check::Tension { .. }
        | Check::ShearSlide { .. }
        | Check::Brazilian { .. }
        | Check::SeepColumn { .. }
        | Check::Thiem { .. }
        | Check::Aniso { .. }
        | Check::Terzaghi { .. }
        | Check::Mandel { .. } => {}
        Check::Crossing {
            interface_x,
            beyond,
        } => {
            let st = scene
                .in_situ
                .first()
                .context("crossing needs an in-situ stress")?
                .stress;
            // T₀ and μ are the scene's `law`: the rock beyond the interface and the interface (a
            // region law may give the approaching path its own)
            let law = &scene.joints.as_ref().context("crossing needs joints")?.law;
            let (sigma_hh, sigma_h, t0) = (-st[0], -st[2], law.tensile_strength.0);
            let mu = law.residual_friction.0.to_radians().tan();
            // Renshaw & Pollard 1995 (Int. J. Rock Mech. 32:237): an orthogonal frictional
            // interface is crossed when −σ_xx/(T₀ − σ_zz) > (0.35 + 0.35/μ)/1.06 (tension positive)
            let threshold = (0.35 + 0.35 / mu) / 1.06;
            let ratio = sigma_hh / (t0 + sigma_h);
            for _ in 0..steps {
                model.step();
            }
            model.check().map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
            let joints = model.joints.as_ref().context("joints")?;
            let (mut crossed, mut reach) = (false, f64::NEG_INFINITY);
            for (j, jt) in joints.joints().iter().enumerate() {
                if joints.broken()[j] && !joints.is_pre_existing(j) {
                    let hfdem::joint::JointFrame {
                        normal: n,
                        centroid: c,
                        ..
                    } = hfdem::joint::kinematics(jt, &model.state.position);
                    // the fracture plane's joints (normal along z)
                    if n[2].abs() > 0.9 {
                        reach = reach.max(c[0]);
                        crossed |= c[0] > interface_x + beyond;
                    }
                }
            }
            let predicted = ratio > threshold;
            metrics.insert("stress_ratio_over_threshold".into(), ratio / threshold);
            metrics.insert("crossed".into(), f64::from(u8::from(crossed)));
            metrics.insert("predicted".into(), f64::from(u8::from(predicted)));
            metrics.insert(
                "disagreement".into(),
                f64::from(u8::from(crossed != predicted)),
            );
            metrics.insert("reach".into(), reach);
            metrics.insert("mass_balance_rel".into(), fluid_balance_rel(&model));
        }
        Check::Breakdown => {
            breakdown(name, &scene, &mut model, steps, &mut metrics, &mut curves)?;
        }
        Check::HydraulicFracture {
            geometry,
            samples,
            regime,
        } => {
            hydraulic_fracture(
                name,
                &scene,
                &mut model,
                steps,
                (*geometry, *regime),
                *samples,
                &mut metrics,
                &mut curves,
            )?;
        }
        Check::Plates { length, width } => {
            let ff = scene
                .fracture_flow
                .as_ref()
                .context("plates needs fracture_flow")?;
            let fluid = ff.fluid.as_ref().context("plates needs a fracture fluid")?;
            let (dp, a0) = (held_fracture_pressure(ff, "xmin")?, pre_aperture(&scene)?);
            for _ in 0..steps {
                model.step();
            }
            model.check().map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
            let f = model.fracture.as_ref().context("fracture module")?;
            let inlet: Vec<u32> = (0..model.mesh.vertices.len() as u32)
                .filter(|&v| model.mesh.vertices[v as usize][0].abs() < 1e-9)
                .collect();
            let q = f.flow.held_inflow(&inlet);
            let exact = hfdem::analytic::cubic_law_flux(a0, fluid.viscosity.0, dp, *length) * width;
            metrics.insert("flux_rel".into(), (q / exact - 1.0).abs());
            let (pv, xv) = fracture_profile(&model)?;
            let err = pressure_l2_rel(&xv, &pv, 0.0, |x| dp * (1.0 - x[0] / length));
            metrics.insert("pressure_l2_rel".into(), err);
            metrics.insert("mass_balance_rel".into(), fluid_balance_rel(&model));
        }
        Check::PlatesTransient { length } => {
            let ff = scene
                .fracture_flow
                .as_ref()
                .context("plates needs fracture_flow")?;
            let fluid = ff.fluid.as_ref().context("plates needs a fracture fluid")?;
            let (p0, a0) = (held_fracture_pressure(ff, "xmin")?, pre_aperture(&scene)?);
            let d =
                hfdem::analytic::fracture_diffusivity(a0, fluid.bulk_modulus.0, fluid.viscosity.0);
            for _ in 0..steps {
                model.step();
            }
            model.check().map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
            let t = model.time();
            let (pv, xv) = fracture_profile(&model)?;
            let err = pressure_l2_rel(&xv, &pv, 0.0, |x| {
                hfdem::analytic::seepage_column(x[0], t, *length, d, p0)
            });
            metrics.insert("pressure_l2_rel".into(), err);
            metrics.insert("mass_balance_rel".into(), fluid_balance_rel(&model));
            let f = model.fracture.as_ref().context("fracture module")?;
            metrics.insert("substeps_per_step".into(), f.substeps as f64 / steps as f64);
        }
        Check::Sneddon { radius } => {
            let ff = scene
                .fracture_flow
                .as_ref()
                .context("sneddon needs fracture_flow")?;
            let p = held_fracture_pressure(ff, "fractures")?;
            for _ in 0..steps {
                model.step();
            }
            model.check().map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
            let f = model.fracture.as_ref().context("fracture module")?;
            let (joints, fdem) = (
                model.joints.as_ref().context("joints")?,
                model.fdem.as_ref().context("split")?,
            );
            // opening at each crack vertex, from any network joint that has it
            let mut opening: BTreeMap<u32, f64> = BTreeMap::new();
            for j in f.flow.face_tags() {
                let jt = &joints.joints()[j as usize];
                let hfdem::joint::JointFrame { points: pts, .. } =
                    hfdem::joint::kinematics(jt, &model.state.position);
                for i in 0..3 {
                    opening.insert(fdem.node_vertex[jt.a[i] as usize], pts[i].opening);
                }
            }
            let (mut e2, mut r2, mut centre) = (0.0, 0.0, f64::NAN);
            for (&v, &w) in &opening {
                let x = model.mesh.vertices[v as usize];
                let r = x[0].hypot(x[1]);
                let exact = hfdem::analytic::sneddon_opening(r, *radius, p, young, poisson);
                if r < 1e-9 {
                    centre = w;
                }
                if r < 0.9 * radius {
                    e2 += (w - exact).powi(2);
                    r2 += exact * exact;
                }
            }
            let w0 = hfdem::analytic::sneddon_opening(0.0, *radius, p, young, poisson);
            let numeric: Vec<[f64; 2]> = opening
                .iter()
                .map(|(&v, &w)| {
                    let x = model.mesh.vertices[v as usize];
                    [x[0].hypot(x[1]), w]
                })
                .collect();
            curves.push(profile(
                "opening of the pressurised crack",
                "r (m)",
                "opening w (m)",
                numeric,
                (0.0, *radius),
                |r| hfdem::analytic::sneddon_opening(r, *radius, p, young, poisson),
            ));
            metrics.insert("opening_l2_rel".into(), (e2 / r2).sqrt());
            metrics.insert("max_opening_rel".into(), (centre / w0 - 1.0).abs());
            metrics.insert("crack_vertices".into(), opening.len() as f64);
            metrics.insert("mass_balance_rel".into(), fluid_balance_rel(&model));
        }
        Check::Incline {
            block,
            angles,
            friction,
        } => {
            let mu = friction.to_radians().tan();
            let (mut worst_slide, mut worst_rest) = (0.0f64, 0.0f64);
            for &deg in angles {
                let th = deg.to_radians();
                let g = 9.81;
                let mut sc = scene.clone();
                sc.gravity = Some([g * th.sin(), 0.0, -g * th.cos()]);
                let built = hfdem::scene::build(&sc, text, file)?;
                let mut m = Model::new(built.mesh.clone(), built.config.clone())
                    .map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
                let n = hfdem::run::planned_steps(&built, m.dt());
                let nodes = region_nodes(&m, block)?;
                // least-squares slope of the mean velocity over the second half (the normal
                // contact vibrates; the fit averages it out)
                let (mut st, mut sv, mut stt, mut stv, mut cnt) = (0.0, 0.0, 0.0, 0.0, 0.0);
                for s in 1..=n {
                    m.step();
                    if s > n / 2 {
                        let (t, v) = (m.time(), mean_velocity(&m, &nodes)[0]);
                        st += t;
                        sv += v;
                        stt += t * t;
                        stv += t * v;
                        cnt += 1.0;
                    }
                }
                m.check().map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
                side_steps += m.integrator.steps;
                let a = (cnt * stv - st * sv) / (cnt * stt - st * st);
                if th.tan() > mu {
                    let exact = g * (th.sin() - mu * th.cos());
                    worst_slide = worst_slide.max((a / exact - 1.0).abs());
                } else {
                    worst_rest = worst_rest.max(a.abs() / g);
                }
                metrics.insert(format!("accel_{deg}deg"), a);
            }
            metrics.insert("accel_rel".into(), worst_slide);
            metrics.insert("rest_accel_over_g".into(), worst_rest);
        }
        Check::Impact { left, right } => {
            let momentum = |m: &Model| -> [f64; 3] {
                let mut p = [0.0; 3];
                for (mass, v) in m.state.mass.iter().zip(&m.state.velocity) {
                    for k in 0..3 {
                        p[k] += mass * v[k];
                    }
                }
                p
            };
            let p0 = momentum(&model);
            let p0n = p0.iter().map(|c| c * c).sum::<f64>().sqrt();
            let ke0 = model.kinetic_energy();
            let mut drift: f64 = 0.0;
            for _ in 0..steps {
                model.step();
                let p = momentum(&model);
                let d = (0..3).map(|k| (p[k] - p0[k]).powi(2)).sum::<f64>().sqrt();
                drift = drift.max(d / p0n);
            }
            model.check().map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
            let c = model.contact.as_ref().context("contact module")?;
            if c.stats.active > 0 {
                bail!("{name}: the bodies are still in contact at the end; run longer");
            }
            let (vl, vr) = (
                mean_velocity(&model, &region_nodes(&model, left)?)[0],
                mean_velocity(&model, &region_nodes(&model, right)?)[0],
            );
            metrics.insert("momentum_rel".into(), drift);
            metrics.insert(
                "kinetic_energy_loss_rel".into(),
                (1.0 - model.kinetic_energy() / ke0).abs(),
            );
            // what the impact did not give back as motion stays as vibration: the total
            // (kinetic + strain) energy after separation against the initial kinetic energy
            metrics.insert(
                "energy_drift_rel".into(),
                ((model.kinetic_energy() + model.strain_energy()) / ke0 - 1.0).abs(),
            );
            metrics.insert("v_left".into(), vl);
            metrics.insert("v_right".into(), vr);
            metrics.insert("contact_rebuilds".into(), c.stats.rebuilds as f64);
        }
        Check::Stack {
            base,
            blocks,
            steps_after,
        } => {
            let c = scene.contact.as_ref().context("stack needs contact")?;
            let g = scene.gravity.map_or(0.0, |g| g[2].abs());
            let mut weights = Vec::new();
            let mut areas = Vec::new();
            for b in blocks {
                let (w, a) = region_weight_and_base(&model, b, g)?;
                weights.push(w);
                areas.push(a);
            }
            // interface i (under block i, of its footprint) carries the blocks from i up
            let estimates: Vec<f64> = (0..weights.len())
                .map(|i| weights[i..].iter().sum::<f64>() / (c.penalty.0 * areas[i]))
                .collect();
            for _ in 0..steps {
                model.step();
            }
            // the penetration of each interface as a user sees it: the mean height of the
            // support's top face under the block minus the mean height of the block's bottom
            // face (area-weighted over their triangles), whatever the contact algorithm's own
            // bookkeeping; the mean over the interfaces
            let supports: Vec<&String> = std::iter::once(base).chain(blocks.iter()).collect();
            let depths = |m: &Model| -> Result<Vec<f64>> {
                let mut d = Vec::new();
                for (i, b) in blocks.iter().enumerate() {
                    let footprint = region_footprint(m, b)?;
                    let bottom = face_mean_height(m, b, false, footprint)?;
                    let top = face_mean_height(m, supports[i], true, footprint)?;
                    d.push(top - bottom);
                }
                Ok(d)
            };
            let d1 = depths(&model)?;
            for _ in 0..*steps_after {
                model.step();
            }
            model.check().map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
            let d2 = depths(&model)?;
            // the worst interface, not their mean (errors of opposite sign would cancel)
            let worst = |f: &dyn Fn(usize) -> f64| (0..blocks.len()).map(f).fold(0.0, f64::max);
            metrics.insert(
                "penetration_rel".into(),
                worst(&|i| (d1[i] / estimates[i] - 1.0).abs()),
            );
            metrics.insert("drift_rel".into(), worst(&|i| (d2[i] / d1[i] - 1.0).abs()));
            for (i, b) in blocks.iter().enumerate() {
                metrics.insert(format!("depth_{b}"), d1[i]);
            }
            // what is left moving, against the elastic energy stored in the contact springs
            // (½ W d per interface): a chatter that damping does not remove shows here
            let stored: f64 = (0..blocks.len())
                .map(|i| 0.5 * weights[i..].iter().sum::<f64>() * estimates[i])
                .sum();
            metrics.insert(
                "kinetic_over_contact_energy".into(),
                model.kinetic_energy() / stored,
            );
        }
        Check::Fragments { every, element } => {
            let c = scene.contact.as_ref().context("fragments needs contact")?;
            let g = scene.gravity.map_or(0.0, |g| g[2].abs());
            let mut worst: f64 = 0.0;
            for s in 1..=steps {
                model.step();
                if s % every == 0 || s == steps {
                    let st = model.contact.as_ref().context("contact module")?.stats;
                    worst = worst.max(st.max_depth);
                }
            }
            model.check().map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
            // the static estimate: the lower pieces carry all eight, the upper ones their own
            let (w, a) = region_weight_and_base(&model, "p000", g)?;
            let estimate = (8.0 * w / (4.0 * a) + 4.0 * w / (4.0 * a)) / (2.0 * c.penalty.0);
            let st = model.contact.as_ref().context("contact module")?.stats;
            // both surfaces of the two layers of contact, each of area 4a
            let settled = st.overlap_volume / (2.0 * 2.0 * 4.0 * a);
            metrics.insert("max_depth_over_tolerance".into(), worst / (0.1 * element));
            metrics.insert(
                "settled_penetration_rel".into(),
                (settled / estimate - 1.0).abs(),
            );
            metrics.insert("contact_rebuilds".into(), st.rebuilds as f64);
        }
        Check::Leakoff { from } => {
            let ff = scene
                .fracture_flow
                .as_ref()
                .context("leakoff needs fracture_flow")?;
            let sp = scene.seepage.as_ref().context("leakoff needs seepage")?;
            let dp = held_fracture_pressure(ff, "fractures")?;
            let m = &sp.media[0];
            let (_, storage) = biot_storage(sp);
            let (k, mu) = (m.permeability[2], sp.fluid.viscosity.0);
            let c = k / (mu * storage);
            let area = {
                let f = model.fracture.as_ref().context("fracture module")?;
                f.flow.dof_area().iter().sum::<f64>()
            };
            let dt = model.dt();
            let mut worst: f64 = 0.0;
            let mut worst_balance: f64 = 0.0;
            for _ in 0..steps {
                model.step();
                let t = model.time();
                worst_balance = worst_balance.max(fluid_balance_rel(&model));
                if t < *from - 1e-12 {
                    continue;
                }
                let f = model.fracture.as_ref().context("fracture module")?;
                // the closed form averaged over the step: ∫ q dt / Δt, q ∝ t^(-1/2)
                let avg = 2.0
                    * area
                    * hfdem::analytic::step_leakoff_flux(k, mu, dp, c, 1.0)
                    * 2.0
                    * (t.sqrt() - (t - dt).max(0.0).sqrt())
                    / dt;
                worst = worst.max((f.leak_rate / avg - 1.0).abs());
            }
            model.check().map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
            metrics.insert("leakoff_rel".into(), worst);
            metrics.insert("mass_balance_rel".into(), worst_balance);
        }
        Check::Patch => {
            for _ in 0..steps {
                model.step();
            }
            model.check().map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
            // The applied gradient: u = s·G·X on the boundary; s from the node farthest from the
            // origin (a boundary corner, prescribed, not solved for).
            let g = scene
                .boundary
                .iter()
                .find_map(|b| match b {
                    Boundary::Velocity {
                        gradient: Some(g), ..
                    } => Some(*g),
                    _ => None,
                })
                .context("patch needs a Velocity boundary with a gradient")?;
            let far = (0..model.state.len())
                .max_by(|&a, &b| {
                    let n = |i: usize| model.state.reference[i].iter().map(|c| c * c).sum::<f64>();
                    n(a).total_cmp(&n(b))
                })
                .unwrap_or(0);
            let x = model.state.reference[far];
            let gx: Vec<f64> = (0..3)
                .map(|k| (0..3).map(|j| g[k][j] * x[j]).sum())
                .collect();
            let u = model.state.displacement(far);
            let s =
                (0..3).map(|k| u[k] * gx[k]).sum::<f64>() / gx.iter().map(|v| v * v).sum::<f64>();
            let grad: [[f64; 3]; 3] = std::array::from_fn(|i| std::array::from_fn(|j| s * g[i][j]));
            let exact = match scene.strain {
                Strain::Small => hfdem::analytic::linear_stress(&grad, young, poisson),
                Strain::GreenLagrange => {
                    let f: [[f64; 3]; 3] = std::array::from_fn(|i| {
                        std::array::from_fn(|j| grad[i][j] + if i == j { 1.0 } else { 0.0 })
                    });
                    hfdem::analytic::svk_cauchy_stress(&f, young, poisson)
                }
            };
            let scale = exact.iter().fold(0.0f64, |a, b| a.max(b.abs()));
            let err = model
                .tets
                .cauchy_stress(&model.state.position)
                .iter()
                .map(|s| (0..6).map(|k| (s[k] - exact[k]).abs()).fold(0.0, f64::max))
                .fold(0.0, f64::max);
            metrics.insert("stress_max_rel".into(), err / scale);
            // Effective stiffness: the volume-averaged stress projected on the exact one.
            let stress = model.tets.cauchy_stress(&model.state.position);
            let vol: f64 = model.tets.volume.iter().sum();
            let mean: Vec<f64> = (0..6)
                .map(|k| {
                    stress
                        .iter()
                        .zip(&model.tets.volume)
                        .map(|(s, v)| s[k] * v)
                        .sum::<f64>()
                        / vol
                })
                .collect();
            let w = [1.0, 1.0, 1.0, 2.0, 2.0, 2.0];
            let dot = |a: &[f64], b: &[f64]| (0..6).map(|k| w[k] * a[k] * b[k]).sum::<f64>();
            metrics.insert(
                "modulus_rel".into(),
                (dot(&mean, &exact) / dot(&exact, &exact) - 1.0).abs(),
            );
        }
        Check::Wave { station } => {
            let at: Vec<usize> = (0..model.state.len())
                .filter(|&i| (model.state.reference[i][0] - station).abs() < 1e-9)
                .collect();
            if at.is_empty() {
                bail!(
                    "{name}/{}: no nodes on the station plane x = {station}",
                    res.name
                );
            }
            let duration = scene
                .boundary
                .iter()
                .find_map(|b| match b {
                    Boundary::Pressure {
                        amplitude: AmplitudeSpec::Hann { duration },
                        ..
                    }
                    | Boundary::Traction {
                        amplitude: AmplitudeSpec::Hann { duration },
                        ..
                    } => Some(duration.0),
                    _ => None,
                })
                .context("wave needs a Pressure or Traction with a Hann pulse")?;
            let (mut sum_tv, mut sum_v) = (0.0, 0.0);
            for _ in 0..steps {
                model.step();
                let t_half = model.time() - 0.5 * model.dt();
                let v: f64 =
                    at.iter().map(|&i| model.state.velocity[i][0]).sum::<f64>() / at.len() as f64;
                sum_tv += t_half * v;
                sum_v += v;
            }
            model.check().map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
            let (lo, _) = model.mesh.bounding_box();
            let expected =
                (station - lo[0]) / hfdem::analytic::p_wave_speed(density, young, poisson);
            // Centroid of the velocity pulse at the station, less the centroid of the Hann input (T/2).
            let arrival = sum_tv / sum_v - 0.5 * duration;
            metrics.insert("arrival_rel".into(), (arrival - expected).abs() / expected);
        }
        Check::Uniaxial { top, lateral } => {
            for _ in 0..steps {
                model.step();
            }
            model.check().map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
            let c = model
                .integrator
                .constraints
                .iter()
                .position(|c| &c.name == top)
                .context("uniaxial: no constraint on the top surface")?;
            let (lo, hi) = model.mesh.bounding_box();
            let area = (hi[0] - lo[0]) * (hi[1] - lo[1]);
            let sigma = model.integrator.reactions[c][2] / area;
            let top_nodes = &model.integrator.constraints[c].nodes;
            let uz = top_nodes
                .iter()
                .map(|&i| model.state.displacement(i as usize)[2])
                .sum::<f64>()
                / top_nodes.len() as f64;
            let lat: Vec<usize> = (0..model.state.len())
                .filter(|&i| (model.state.reference[i][0] - hi[0]).abs() < 1e-9 * (hi[0] - lo[0]))
                .collect();
            if lat.is_empty() || lateral != "xmax" {
                bail!("uniaxial: lateral must be \"xmax\"");
            }
            let ux = lat
                .iter()
                .map(|&i| model.state.displacement(i)[0])
                .sum::<f64>()
                / lat.len() as f64;
            let (e, nu) =
                hfdem::analytic::uniaxial_moduli(sigma, uz / (hi[2] - lo[2]), ux / (hi[0] - lo[0]));
            metrics.insert("modulus_rel".into(), (e - young).abs() / young);
            metrics.insert("poisson_rel".into(), (nu - poisson).abs() / poisson);
        }
    }
    let wall_s = start.elapsed().as_secs_f64();
    metrics.extend(joint_metrics);
    let tolerance = res
        .tolerance
        .clone()
        .unwrap_or_else(|| case.tolerance.clone());
    let mut pass = true;
    for (k, tol) in &tolerance {
        match metrics.get(k) {
            Some(v) if v.is_finite() && v <= tol => {}
            _ => pass = false,
        }
    }
    Ok(Record {
        case: name.to_string(),
        resolution: res.name.clone(),
        elements: model.tets.len(),
        joints: model.joints.as_ref().map_or(0, |j| j.len()),
        element_size: mean_shortest_edge(&model.mesh),
        steps: model.integrator.steps + side_steps,
        wall_s,
        threads: hfdem::mech::threads(),
        metrics,
        tolerance,
        pass,
        curves,
    })
}

/// The joint-case checks: they run the model themselves and return their metrics.
fn joint_check(
    name: &str,
    check: &Check,
    scene: &Scene,
    model: &mut Model,
    steps: u64,
    curves: &mut Vec<Curve>,
) -> Result<BTreeMap<String, f64>> {
    let mut metrics = BTreeMap::new();
    let top_of = |model: &Model, top: &str| {
        model
            .integrator
            .constraints
            .iter()
            .position(|c| c.name == top)
            .with_context(|| format!("{name}: no constraint on {top:?}"))
    };
    match check {
        Check::JointDrive { top, mode } => {
            let c = top_of(model, top)?;
            // the law the model built from the scene (one law for all joints)
            let law = model
                .joints
                .as_ref()
                .context("joint case needs joints")?
                .laws()[0];
            // (opening, slip magnitude, σ, τ) per step, area-weighted over the joint layer
            let mut hist: Vec<[f64; 4]> = Vec::with_capacity(steps as usize);
            let mut broke_at = None;
            for s in 0..steps {
                model.step();
                let set = model.joints.as_ref().context("joints")?;
                let (mut area, mut o, mut sl, mut sx) = (0.0, 0.0, 0.0, 0.0);
                for j in set.joints() {
                    let hfdem::joint::JointFrame {
                        area: a,
                        points: pts,
                        ..
                    } = hfdem::joint::kinematics(j, &model.state.position);
                    for p in &pts {
                        o += a / 3.0 * p.opening;
                        sl += a / 3.0
                            * (p.slip[0] * p.slip[0]
                                + p.slip[1] * p.slip[1]
                                + p.slip[2] * p.slip[2])
                                .sqrt();
                        sx += a / 3.0 * p.slip[0];
                    }
                    area += a;
                }
                // The force the joints put on the driven block (its elastic forces vanish in rigid
                // motion): the platen reaction less the block's inertia and damping.
                let mut r = [0.0; 3];
                for &i in &model.integrator.constraints[c].nodes {
                    for k in 0..3 {
                        r[k] -= model.state.force[i as usize][k];
                    }
                }
                let sigma = r[2] / area;
                let tau = r[0] / area * sx.signum();
                hist.push([o / area, sl / area, sigma, tau]);
                if broke_at.is_none() && set.broken().iter().all(|&b| b) {
                    broke_at = Some(s as usize);
                }
            }
            let end = broke_at
                .with_context(|| format!("{name}: the joint did not break within {steps} steps"))?;
            let h = &hist[..=end];
            let work = |from: usize| -> f64 {
                (from + 1..h.len())
                    .map(|i| {
                        0.5 * (h[i][2] + h[i - 1][2]) * (h[i][0] - h[i - 1][0])
                            + 0.5 * (h[i][3] + h[i - 1][3]) * (h[i][1] - h[i - 1][1])
                    })
                    .sum()
            };
            let argmax = |k: usize| {
                (0..h.len())
                    .max_by(|&a, &b| h[a][k].total_cmp(&h[b][k]))
                    .unwrap_or(0)
            };
            // the reaction curve: the traction the joints put on the block against the opening
            // (slip for the shear drive), and the law's own traction along the measured path
            {
                let (col_x, col_y, x_label, y_label) = match mode {
                    DriveMode::Slip => (1, 3, "mean slip (m)", "shear traction τ (Pa)"),
                    _ => (0, 2, "mean opening (m)", "normal traction σ (Pa)"),
                };
                let hj = model
                    .joints
                    .as_ref()
                    .map(|j| j.joints()[0].h)
                    .unwrap_or(1.0);
                let mut st = hfdem::joint::PointState::default();
                let stride = (h.len() / 400).max(1);
                let (mut numeric, mut exact) = (Vec::new(), Vec::new());
                for (i, r) in h.iter().enumerate() {
                    let t = law.traction(r[0], [r[1], 0.0, 0.0], hj, &mut st);
                    if i % stride == 0 || i + 1 == h.len() {
                        numeric.push([r[col_x], r[col_y]]);
                        exact.push([r[col_x], if col_y == 2 { t.normal } else { t.shear[0] }]);
                    }
                }
                curves.push(Curve {
                    name: "reaction curve of the joint layer".into(),
                    x_label: x_label.into(),
                    y_label: y_label.into(),
                    numeric,
                    exact,
                });
            }
            // pure modes: the softening branch from the peak dissipates G, the peak is the strength
            let pure = match mode {
                DriveMode::Opening => Some((2, law.g_i(), law.tensile_strength())),
                DriveMode::Slip => Some((3, law.g_ii(), law.cohesion())),
                DriveMode::Mixed => None,
            };
            match pure {
                Some((column, energy, strength)) => {
                    let peak = argmax(column);
                    metrics.insert("energy_rel".into(), (work(peak) - energy).abs() / energy);
                    metrics.insert(
                        "peak_rel".into(),
                        (h[peak][column] - strength).abs() / strength,
                    );
                }
                None => {
                    // The law's own work along the measured path, from an undamaged point.
                    let mut st = hfdem::joint::PointState::default();
                    let hj = model
                        .joints
                        .as_ref()
                        .map(|j| j.joints()[0].h)
                        .unwrap_or(1.0);
                    let mut prev = (0.0, 0.0, 0.0, 0.0);
                    let mut expect = 0.0;
                    for r in h {
                        let t = law.traction(r[0], [r[1], 0.0, 0.0], hj, &mut st);
                        expect += 0.5 * (t.normal + prev.2) * (r[0] - prev.0)
                            + 0.5 * (t.shear[0] + prev.3) * (r[1] - prev.1);
                        prev = (r[0], r[1], t.normal, t.shear[0]);
                    }
                    metrics.insert("energy_rel".into(), (work(0) - expect).abs() / expect);
                }
            }
        }
        Check::Brazilian {
            top,
            diameter,
            half_angle,
        } => {
            // the pressure ramp on the top strip: p(t) = value · a(t)
            let (p_max, amp) = scene
                .boundary
                .iter()
                .find_map(|b| match b {
                    Boundary::Pressure {
                        on,
                        value,
                        amplitude,
                    } if on == top => Some((*value, amplitude.clone())),
                    _ => None,
                })
                .with_context(|| format!("{name}: needs a Pressure on {top:?}"))?;
            let ramp = match amp {
                AmplitudeSpec::Ramp { duration } => duration.0,
                _ => bail!("{name}: the strip pressure must be a Ramp"),
            };
            // run until a joint within D/10 of the centre breaks: the splitting crack
            let near_centre = |model: &Model, j: usize| {
                model.joints.as_ref().is_some_and(|s| {
                    let hfdem::joint::JointFrame { centroid: c, .. } =
                        hfdem::joint::kinematics(&s.joints()[j], &model.state.reference);
                    (c[0] * c[0] + c[1] * c[1]).sqrt() < 0.1 * diameter
                })
            };
            let mut seen = 0;
            let mut cracked_at = None;
            // the Hondros centre stress of the load applied so far, against time
            let every = (steps / 300).max(1);
            let mut load = Vec::new();
            for s in 0..steps {
                model.step();
                if s % every == 0 {
                    let p = p_max * (model.time() / ramp).min(1.0);
                    let sc = hfdem::analytic::hondros_centre_stress(p, half_angle.to_radians());
                    load.push([model.time(), sc]);
                }
                let events: Vec<usize> = model.joints.as_ref().map_or(Vec::new(), |s| {
                    s.events()[seen..]
                        .iter()
                        .map(|e| e.joint as usize)
                        .collect()
                });
                seen += events.len();
                if events.iter().any(|&j| near_centre(model, j)) {
                    cracked_at = Some(model.time());
                    break;
                }
            }
            let ft = scene
                .joints
                .as_ref()
                .context("brazilian needs joints")?
                .law
                .tensile_strength
                .0;
            let t_end = load.last().map_or(0.0, |p| p[0]);
            curves.push(Curve {
                name: "centre stress of the applied load until the splitting crack, against the tensile strength".into(),
                x_label: "t (s)".into(),
                y_label: "Hondros centre tension (Pa)".into(),
                numeric: load,
                exact: vec![[0.0, ft], [t_end, ft]],
            });
            match cracked_at {
                Some(t) => {
                    let p = p_max * (t / ramp).min(1.0);
                    let strength =
                        hfdem::analytic::hondros_centre_stress(p, half_angle.to_radians());
                    metrics.insert("peak_rel".into(), (strength - ft).abs() / ft);
                    metrics.insert("centre_miss".into(), 0.0);
                }
                None => {
                    model
                        .check()
                        .map_err(|e| anyhow::anyhow!("{name}: no splitting crack; {e}"))?;
                    metrics.insert("peak_rel".into(), f64::INFINITY);
                    metrics.insert("centre_miss".into(), 1.0);
                }
            }
        }
        Check::SeepColumn { length } => {
            let sp = scene.seepage.as_ref().context("seep case needs seepage")?;
            let m = &sp.media[0];
            let (_, storage) = biot_storage(sp);
            let c = m.permeability[0] / (sp.fluid.viscosity.0 * storage);
            let p0 = sp
                .boundary
                .iter()
                .find_map(|b| match b {
                    hfdem::scene::SeepageBoundary::Pressure { value, .. } => Some(*value),
                    _ => None,
                })
                .context("seep case needs a pressure boundary")?;
            for _ in 0..steps {
                model.step();
            }
            model.check().map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
            let s = model.seepage.as_ref().context("seepage module")?;
            let t = model.time();
            let err = pressure_l2_rel(&model.mesh.vertices, &s.solver.pressure, 0.0, |x| {
                hfdem::analytic::seepage_column(x[0], t, *length, c, p0)
            });
            curves.push(profile(
                &format!("pressure along the column at t = {t:.3e} s"),
                "x (m)",
                "p (Pa)",
                vertex_values(&model.mesh.vertices, &s.solver.pressure, |x| x[0]),
                (0.0, *length),
                |x| hfdem::analytic::seepage_column(x, t, *length, c, p0),
            ));
            metrics.insert("pressure_l2_rel".into(), err);
            metrics.insert(
                "mass_balance_rel".into(),
                s.solver.balance().relative_error(),
            );
        }
        Check::Thiem {
            well,
            outer,
            well_radius,
            outer_radius,
        } => {
            let sp = scene.seepage.as_ref().context("thiem needs seepage")?;
            let held = |on: &str| {
                sp.boundary.iter().find_map(|b| match b {
                    hfdem::scene::SeepageBoundary::Pressure { on: o, value, .. } if o == on => {
                        Some(*value)
                    }
                    _ => None,
                })
            };
            let pw = held(well).with_context(|| format!("{name}: no pressure on {well:?}"))?;
            let po = held(outer).with_context(|| format!("{name}: no pressure on {outer:?}"))?;
            for _ in 0..steps {
                model.step();
            }
            model.check().map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
            let s = model.seepage.as_ref().context("seepage module")?;
            let err = pressure_l2_rel(&model.mesh.vertices, &s.solver.pressure, po, |x| {
                let r = (x[0] * x[0] + x[1] * x[1]).sqrt();
                hfdem::analytic::thiem_pressure(r, *well_radius, *outer_radius, pw, po)
            });
            curves.push(profile(
                "steady pressure around the well",
                "r (m)",
                "p (Pa)",
                vertex_values(&model.mesh.vertices, &s.solver.pressure, |x| {
                    x[0].hypot(x[1])
                }),
                (*well_radius, *outer_radius),
                |r| hfdem::analytic::thiem_pressure(r, *well_radius, *outer_radius, pw, po),
            ));
            metrics.insert("pressure_l2_rel".into(), err);
        }
        Check::Aniso { rate } => {
            let sp = scene.seepage.as_ref().context("aniso needs seepage")?;
            let mu = sp.fluid.viscosity.0;
            let s = model.seepage.as_mut().context("seepage module")?;
            let kv = s.config.media[0].permeability;
            let k = [
                [kv[0], kv[5], kv[4]],
                [kv[5], kv[1], kv[3]],
                [kv[4], kv[3], kv[2]],
            ];
            let (lo, hi) = model.mesh.bounding_box();
            let centre: [f64; 3] = std::array::from_fn(|i| 0.5 * (lo[i] + hi[i]));
            let rel = |x: &[f64; 3]| -> [f64; 3] { std::array::from_fn(|i| x[i] - centre[i]) };
            // the cavity wall and the outer faces held at the closed form (the test's data)
            let mut held = vec![false; model.mesh.vertices.len()];
            for (_, verts, _, _) in &s.config.pressure {
                for &v in verts {
                    held[v as usize] = true;
                }
            }
            for (v, x) in model.mesh.vertices.iter().enumerate() {
                if held[v] {
                    s.solver.set_pressure_boundary(
                        &[v as u32],
                        hfdem::analytic::anisotropic_point_source(rel(x), k, mu, *rate),
                    );
                }
            }
            // the scene's placeholder values must not come back at each step
            s.config.pressure.clear();
            for _ in 0..steps {
                model.step();
            }
            model.check().map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
            let s = model.seepage.as_ref().context("seepage module")?;
            let err = pressure_l2_rel(&model.mesh.vertices, &s.solver.pressure, 0.0, |x| {
                hfdem::analytic::anisotropic_point_source(rel(x), k, mu, *rate)
            });
            metrics.insert("pressure_l2_rel".into(), err);
        }
        Check::Terzaghi {
            top,
            load,
            ramp,
            times,
        } => {
            let sp = scene.seepage.as_ref().context("terzaghi needs seepage")?;
            let md = &sp.media[0];
            let (alpha, storage) = biot_storage(sp);
            let mat = &scene.materials[0];
            let (lame_l, lame_g) = hfdem::analytic::lame(mat.young.0, mat.poisson.0);
            let kv = lame_l + 2.0 * lame_g; // oedometric modulus
            let p0 = alpha * load / (alpha * alpha + storage * kv);
            let cv =
                md.permeability[0] * kv / (sp.fluid.viscosity.0 * (alpha * alpha + storage * kv));
            let (lo, hi) = model.mesh.bounding_box();
            let h = hi[2] - lo[2];
            let top_nodes: Vec<u32> = {
                let c = model
                    .integrator
                    .constraints
                    .iter()
                    .position(|c| &c.name == top);
                match c {
                    Some(c) => model.integrator.constraints[c].nodes.clone(),
                    None => (0..model.state.len() as u32)
                        .filter(|&i| {
                            (model.state.reference[i as usize][2] - hi[2]).abs() < 1e-9 * h
                        })
                        .collect(),
                }
            };
            let (mut worst_p, mut worst_s): (f64, f64) = (0.0, 0.0);
            for &t_obs in times {
                while model.time() < t_obs + 0.5 * ramp {
                    model.step();
                }
                model.check().map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
                let t = model.time() - 0.5 * ramp;
                let s = model.seepage.as_ref().context("seepage module")?;
                let err = pressure_l2_rel(&model.mesh.vertices, &s.solver.pressure, 0.0, |x| {
                    hfdem::analytic::terzaghi_pressure(hi[2] - x[2], t, h, cv, p0)
                });
                worst_p = worst_p.max(err);
                curves.push(profile(
                    &format!("pore pressure against depth at t = {t:.3e} s"),
                    "depth below the drained top (m)",
                    "p (Pa)",
                    vertex_values(&model.mesh.vertices, &s.solver.pressure, |x| hi[2] - x[2]),
                    (0.0, h),
                    |z| hfdem::analytic::terzaghi_pressure(z, t, h, cv, p0),
                ));
                let pm = hfdem::analytic::terzaghi_mean_pressure(t, h, cv, p0);
                let settle_exact = -(load - alpha * pm) * h / kv;
                let settle = top_nodes
                    .iter()
                    .map(|&i| model.state.displacement(i as usize)[2])
                    .sum::<f64>()
                    / top_nodes.len() as f64;
                worst_s = worst_s.max((settle - settle_exact).abs() / settle_exact.abs());
            }
            metrics.insert("pressure_l2_rel".into(), worst_p);
            metrics.insert("settlement_rel".into(), worst_s);
        }
        Check::Mandel {
            a,
            force,
            ramp,
            times,
        } => {
            let sp = scene.seepage.as_ref().context("mandel needs seepage")?;
            let md = &sp.media[0];
            let (alpha, storage) = biot_storage(sp);
            let mat = &scene.materials[0];
            let (lam, g) = hfdem::analytic::lame(mat.young.0, mat.poisson.0);
            let kd = lam + 2.0 * g / 3.0;
            let mobility = md.permeability[0] / sp.fluid.viscosity.0;
            let (b, nu, nu_u, c) =
                hfdem::analytic::mandel_constants(kd, g, alpha, 1.0 / storage, mobility);
            let mandel = hfdem::analytic::Mandel {
                a: *a,
                force: *force,
                b,
                nu_u,
                c,
                roots: hfdem::analytic::mandel_roots(nu, nu_u, 400),
            };
            let p0 = mandel.initial_pressure();
            let centre = (0..model.mesh.vertices.len())
                .min_by(|&i, &j| {
                    let d = |v: usize| {
                        model.mesh.vertices[v][0].powi(2) + model.mesh.vertices[v][2].powi(2)
                    };
                    d(i).total_cmp(&d(j))
                })
                .context("empty mesh")?;
            let mut cryer = None;
            let mut worst: f64 = 0.0;
            for &t_obs in times {
                while model.time() < t_obs + 0.5 * ramp {
                    model.step();
                }
                model.check().map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
                let t = model.time() - 0.5 * ramp;
                let s = model.seepage.as_ref().context("seepage module")?;
                let err = pressure_l2_rel(&model.mesh.vertices, &s.solver.pressure, 0.0, |x| {
                    mandel.pressure(x[0], t)
                });
                worst = worst.max(err);
                // the Mandel–Cryer effect: at the first time the centre is above p₀
                cryer.get_or_insert(s.solver.pressure[centre] > p0);
            }
            metrics.insert("pressure_l2_rel".into(), worst);
            metrics.insert(
                "cryer_miss".into(),
                if cryer == Some(true) { 0.0 } else { 1.0 },
            );
        }
        Check::Tension { top } => {
            let c = top_of(model, top)?;
            let (lo, hi) = model.mesh.bounding_box();
            let area = (hi[0] - lo[0]) * (hi[1] - lo[1]);
            let mut peak: f64 = 0.0;
            let every = (steps / 400).max(1);
            let mut reaction = Vec::new();
            for s in 0..steps {
                model.step();
                let r = model.integrator.reactions[c][2] / area;
                peak = peak.max(r);
                if s % every == 0 {
                    let top_nodes = &model.integrator.constraints[c].nodes;
                    let uz = top_nodes
                        .first()
                        .map_or(0.0, |&i| model.state.displacement(i as usize)[2]);
                    reaction.push([uz, r]);
                }
            }
            model.check().map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
            let ft = scene
                .joints
                .as_ref()
                .context("tension needs joints")?
                .law
                .tensile_strength
                .0;
            let u_end = reaction.last().map_or(0.0, |p| p[0]);
            curves.push(Curve {
                name: "reaction stress of the pulled bar against the tensile strength".into(),
                x_label: "top displacement (m)".into(),
                y_label: "reaction / area (Pa)".into(),
                numeric: reaction,
                exact: vec![[0.0, ft], [u_end, ft]],
            });
            metrics.insert("peak_rel".into(), (peak - ft).abs() / ft);
            // one crack leaves two fragments; none (1) or more (3, …) both count as a miss
            let pieces = fragments(model);
            metrics.insert("extra_cracks".into(), (pieces as f64 - 2.0).abs());
        }
        Check::ShearSlide {
            held,
            normal_stress,
        } => {
            let c = top_of(model, held)?;
            let set = model.joints.as_ref().context("joints")?;
            let area: f64 = set
                .joints()
                .iter()
                .map(|j| hfdem::joint::kinematics(j, &model.state.reference).area)
                .sum();
            let mut tau: Vec<(f64, f64)> = Vec::with_capacity(steps as usize);
            for _ in 0..steps {
                model.step();
                // the held block is rigid: its nodal forces are the joints' alone
                let held = &model.integrator.constraints[c].nodes;
                let fx: f64 = held.iter().map(|&i| model.state.force[i as usize][0]).sum();
                let fz: f64 = held.iter().map(|&i| model.state.force[i as usize][2]).sum();
                tau.push((fx / area, -fz / area));
            }
            model.check().map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
            let phi = scene
                .joints
                .as_ref()
                .context("joints")?
                .law
                .residual_friction
                .0
                .to_radians();
            // Steady sliding over the last 30 % of the run: τ against σ_n tan φ_r with σ_n the
            // normal stress the interface actually carries (the slab rocks by a few % about the
            // applied `normal_stress`).
            let tail = &tau[tau.len() * 7 / 10..];
            let mean_tau = tail.iter().map(|t| t.0).sum::<f64>() / tail.len() as f64;
            let mean_sigma = tail.iter().map(|t| t.1).sum::<f64>() / tail.len() as f64;
            if (mean_sigma - normal_stress).abs() > 0.05 * normal_stress {
                bail!(
                    "{name}: the interface carries {mean_sigma:.4e} Pa, not the applied {normal_stress:.4e} Pa"
                );
            }
            let expect = mean_sigma * phi.tan();
            metrics.insert("slip_onset_rel".into(), (mean_tau - expect).abs() / expect);
        }
        _ => {}
    }
    Ok(metrics)
}

/// Number of fragments: tetrahedra connected through unbroken joints or shared nodes.
fn fragments(model: &Model) -> usize {
    let n = model.tets.len();
    let mut parent: Vec<usize> = (0..n).collect();
    fn find(p: &mut [usize], mut i: usize) -> usize {
        while p[i] != i {
            p[i] = p[p[i]];
            i = p[i];
        }
        i
    }
    let union = |p: &mut Vec<usize>, a: usize, b: usize| {
        let (ra, rb) = (find(p, a), find(p, b));
        if ra != rb {
            p[ra] = rb;
        }
    };
    if let (Some(fdem), Some(set)) = (&model.fdem, &model.joints) {
        for (j, jf) in fdem.joints.iter().enumerate() {
            if !set.broken()[j] {
                union(&mut parent, jf.tet_a as usize, jf.tet_b as usize);
            }
        }
    }
    // shared nodes (continuum regions) connect their tetrahedra
    let mut owner = vec![usize::MAX; model.state.len()];
    for (t, nodes) in model.tets.nodes.iter().enumerate() {
        for &i in nodes {
            if owner[i as usize] == usize::MAX {
                owner[i as usize] = t;
            } else {
                union(&mut parent, owner[i as usize], t);
            }
        }
    }
    (0..n).filter(|&i| find(&mut parent, i) == i).count()
}

/// Mean over the tetrahedra of their shortest edge (m): the element size of a resolution.
fn mean_shortest_edge(mesh: &hfdem::mesh::TetMesh) -> f64 {
    let total: f64 = (0..mesh.tets.len())
        .map(|t| {
            let x = mesh.tet_vertices(t);
            let mut h = f64::INFINITY;
            for a in 0..4 {
                for b in a + 1..4 {
                    h = h.min(
                        (0..3)
                            .map(|k| (x[a][k] - x[b][k]).powi(2))
                            .sum::<f64>()
                            .sqrt(),
                    );
                }
            }
            h
        })
        .sum();
    total / mesh.tets.len().max(1) as f64
}

/// The Biot coefficient and the storage S = φ/K_f + (α − φ)/K_s of the first medium of a scene,
/// computed from the scene itself (independently of the model) for the closed forms.
fn biot_storage(sp: &hfdem::scene::SeepageSpec) -> (f64, f64) {
    let m = &sp.media[0];
    let phi = m.porosity.0;
    let alpha = m.biot.map_or(1.0, |a| a.0);
    (
        alpha,
        phi / sp.fluid.bulk_modulus.0 + m.solid_bulk_modulus.map_or(0.0, |ks| (alpha - phi) / ks.0),
    )
}

/// Relative L2 error over the vertices of a pressure field against a closed form:
/// ‖p − p_exact‖ / ‖p_exact − reference‖ (`reference` the level the norm is taken from, e.g. a
/// held outer pressure).
/// The nodes of the tetrahedra of a region.
fn region_nodes(model: &Model, region: &str) -> Result<Vec<u32>> {
    let r = model
        .mesh
        .region_index(region)
        .with_context(|| format!("no region {region:?}"))?;
    let mut n: Vec<u32> = model
        .tets
        .nodes
        .iter()
        .zip(&model.mesh.tet_region)
        .filter(|(_, tr)| **tr == r)
        .flat_map(|(t, _)| *t)
        .collect();
    n.sort_unstable();
    n.dedup();
    Ok(n)
}

/// Mass-weighted mean velocity of `nodes`.
fn mean_velocity(model: &Model, nodes: &[u32]) -> [f64; 3] {
    let mut p = [0.0; 3];
    let mut m = 0.0;
    for &n in nodes {
        let (mass, v) = (
            model.state.mass[n as usize],
            model.state.velocity[n as usize],
        );
        m += mass;
        for k in 0..3 {
            p[k] += mass * v[k];
        }
    }
    p.map(|c| c / m)
}

/// The weight m g (N) of a region and the area of its footprint (its bounding box in x–y, m²).
fn region_weight_and_base(model: &Model, region: &str, g: f64) -> Result<(f64, f64)> {
    let nodes = region_nodes(model, region)?;
    let mass: f64 = nodes.iter().map(|&n| model.state.mass[n as usize]).sum();
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for &n in &nodes {
        let x = model.state.reference[n as usize];
        for k in 0..2 {
            lo[k] = lo[k].min(x[k]);
            hi[k] = hi[k].max(x[k]);
        }
    }
    Ok((mass * g, (hi[0] - lo[0]) * (hi[1] - lo[1])))
}

/// The horizontal box (x, y bounds) of a region's reference nodes.
fn region_footprint(model: &Model, region: &str) -> Result<([f64; 2], [f64; 2])> {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for n in region_nodes(model, region)? {
        let x = model.state.reference[n as usize];
        for k in 0..2 {
            lo[k] = lo[k].min(x[k]);
            hi[k] = hi[k].max(x[k]);
        }
    }
    Ok((lo, hi))
}

/// The area-weighted mean current height of a region's top (or bottom) face: the faces of its
/// tetrahedra that lie, in the reference, in the plane of its highest (lowest) nodes, with
/// their centroid inside `footprint`.
fn face_mean_height(
    model: &Model,
    region: &str,
    top: bool,
    footprint: ([f64; 2], [f64; 2]),
) -> Result<f64> {
    let r = model
        .mesh
        .region_index(region)
        .with_context(|| format!("no region {region:?}"))?;
    let nodes = region_nodes(model, region)?;
    let z = |n: u32| model.state.reference[n as usize][2];
    let level = nodes
        .iter()
        .map(|&n| if top { z(n) } else { -z(n) })
        .fold(f64::NEG_INFINITY, f64::max);
    let level = if top { level } else { -level };
    let (lo, hi) = footprint;
    let (mut sum, mut total) = (0.0, 0.0);
    for (t, _) in model
        .tets
        .nodes
        .iter()
        .zip(&model.mesh.tet_region)
        .filter(|(_, tr)| **tr == r)
    {
        for skip in 0..4 {
            let f: Vec<u32> = (0..4).filter(|&i| i != skip).map(|i| t[i]).collect();
            if f.iter().any(|&n| (z(n) - level).abs() > 1e-9) {
                continue;
            }
            let p: Vec<[f64; 3]> = f
                .iter()
                .map(|&n| model.state.reference[n as usize])
                .collect();
            let c = [0, 1].map(|k| (p[0][k] + p[1][k] + p[2][k]) / 3.0);
            if (0..2).any(|k| c[k] < lo[k] || c[k] > hi[k]) {
                continue;
            }
            let a = 0.5
                * ((p[1][0] - p[0][0]) * (p[2][1] - p[0][1])
                    - (p[2][0] - p[0][0]) * (p[1][1] - p[0][1]))
                    .abs();
            let h: f64 = f
                .iter()
                .map(|&n| model.state.position[n as usize][2])
                .sum::<f64>()
                / 3.0;
            sum += a * h;
            total += a;
        }
    }
    if total <= 0.0 {
        bail!("region {region:?} has no horizontal face at z = {level} under the block");
    }
    Ok(sum / total)
}

/// The held pressure of a fracture-flow boundary on `on`.
fn held_fracture_pressure(ff: &hfdem::scene::FractureFlowSpec, on: &str) -> Result<f64> {
    ff.boundary
        .iter()
        .map(|b| match b {
            hfdem::scene::FractureBoundary::Pressure { on: o, value, .. } => (o, *value),
        })
        .find(|(o, _)| *o == on)
        .map(|(_, v)| v)
        .with_context(|| format!("no fracture pressure held on {on:?}"))
}

/// The initial aperture of the first pre-existing fracture of a scene.
fn pre_aperture(scene: &Scene) -> Result<f64> {
    let j = scene.joints.as_ref().context("no joints")?;
    match j.pre_existing.first().context("no pre-existing fracture")? {
        PreExistingSpec::Disc { aperture, .. }
        | PreExistingSpec::Polygon { aperture, .. }
        | PreExistingSpec::Surface { aperture, .. } => Ok(aperture.0),
    }
}

/// Fracture pressure and position of every network degree of freedom.
fn fracture_profile(model: &Model) -> Result<(Vec<f64>, Vec<[f64; 3]>)> {
    let f = model.fracture.as_ref().context("fracture module")?;
    let x = f
        .flow
        .dof_vertex
        .iter()
        .map(|&v| model.mesh.vertices[v as usize])
        .collect();
    Ok((f.flow.pressure.clone(), x))
}

/// The relative fluid-mass error of the whole model (fracture and matrix).
fn fluid_balance_rel(model: &Model) -> f64 {
    model.fluid_balance().map_or(0.0, |b| b.relative_error())
}

/// Runs a borehole breakdown (`Check::Breakdown`): the peak of the injection pressure (the first
/// one followed by a fall of 5 % after a joint broke, else the largest) against Hubbert–Willis (Haimson–Fairhurst
/// where the matrix is Biot-coupled), the pressure at the first break and the largest pressure
/// (reported), and the orientation of the broken joints at the end.
fn breakdown(
    name: &str,
    scene: &Scene,
    model: &mut Model,
    steps: u64,
    metrics: &mut BTreeMap<String, f64>,
    curves: &mut Vec<Curve>,
) -> Result<()> {
    let st = scene
        .in_situ
        .first()
        .context("breakdown needs an in-situ stress")?
        .stress;
    let (sigma_h, sigma_hh) = (-st[0], -st[1]);
    let t = scene
        .joints
        .as_ref()
        .context("breakdown needs joints")?
        .law
        .tensile_strength
        .0;
    let hubbert_willis = hfdem::analytic::hubbert_willis(sigma_h, sigma_hh, t);
    // the borehole's axis (x₀, y₀) and radius a: the mean of its wall's vertices and their distance
    let wall = match scene
        .fracture_flow
        .as_ref()
        .and_then(|f| f.injection.first())
    {
        Some(hfdem::scene::InjectionSpec {
            at: hfdem::scene::SiteSpec::Surface(s),
            ..
        }) => model
            .mesh
            .surface_index(s)
            .map(|i| model.mesh.surface_vertices(i))
            .with_context(|| format!("{name}: no surface `{s}` in the mesh"))?,
        _ => bail!("{name}: the breakdown's injection must be at the borehole's Surface"),
    };
    let (x0, y0) = wall.iter().fold((0.0, 0.0), |(x, y), &v| {
        let p = model.mesh.vertices[v as usize];
        (x + p[0] / wall.len() as f64, y + p[1] / wall.len() as f64)
    });
    let radius = |c: [f64; 3]| (c[0] - x0).hypot(c[1] - y0);
    let a = wall
        .iter()
        .map(|&v| radius(model.mesh.vertices[v as usize]) / wall.len() as f64)
        .sum::<f64>();
    // a coupled permeable rock: the wall leaks into the matrix, Haimson–Fairhurst
    let permeable = scene
        .seepage
        .as_ref()
        .filter(|s| s.solid == SolidMode::Coupled);
    let closed_form = match permeable {
        Some(sp) => {
            let alpha = sp.media.first().and_then(|m| m.biot).map_or(1.0, |b| b.0);
            let nu = scene.materials[0].poisson.0;
            let hf = hfdem::analytic::haimson_fairhurst(
                sigma_h,
                sigma_hh,
                t,
                sp.initial_pressure,
                alpha,
                nu,
            );
            metrics.insert("haimson_fairhurst".into(), hf);
            hf
        }
        None => hubbert_willis,
    };
    // The breakdown is the peak after which the borehole pressure first falls by a twentieth
    // once a joint has broken (the fracture runs off; a fall before any break, the start's
    // transient, does not count): a fracture that then stops, at the edge of the jointed zone,
    // lets the pressure rise again above it (measured on the cube). Without such a fall (stable
    // growth) it is the largest pressure of the run, reported as `peak_pressure` in any case.
    const FALL: f64 = 0.05;
    let (mut peak, mut peak_t) = (f64::NEG_INFINITY, 0.0);
    let mut fell = false;
    let mut largest = f64::NEG_INFINITY;
    // the injection pressure when the first joint breaks (the fracture's initiation)
    let mut initiation: Option<f64> = None;
    let every = (steps / 200).max(1);
    let mut series = Vec::new();
    for s in 1..=steps {
        model.step();
        let p = model
            .fracture
            .as_ref()
            .context("fracture module")?
            .injection_pressure();
        largest = largest.max(p);
        if !fell {
            if p > peak {
                (peak, peak_t) = (p, model.time());
            } else if initiation.is_some() && p < (1.0 - FALL) * peak {
                fell = true;
            }
        }
        if initiation.is_none()
            && model
                .joints
                .as_ref()
                .is_some_and(|j| !j.events().is_empty())
        {
            initiation = Some(p);
        }
        if s % every == 0 {
            series.push([model.time(), p]);
        }
    }
    model.check().map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
    // the orientation tensor of the broken joints in the plane of the borehole's cross-section
    let joints = model.joints.as_ref().context("joints")?;
    let (mut nxx, mut nyy, mut nxy, mut area) = (0.0, 0.0, 0.0, 0.0);
    for (j, jt) in joints.joints().iter().enumerate() {
        if joints.broken()[j] && !joints.is_pre_existing(j) {
            let hfdem::joint::JointFrame {
                normal: n, area: a, ..
            } = hfdem::joint::kinematics(jt, &model.state.position);
            nxx += a * n[0] * n[0];
            nyy += a * n[1] * n[1];
            nxy += a * n[0] * n[1];
            area += a;
        }
    }
    // principal direction of [[nxx, nxy], [nxy, nyy]] with the larger eigenvalue
    let angle = 0.5 * (2.0 * nxy).atan2(nxx - nyy);
    metrics.insert("breakdown_rel".into(), (peak / closed_form - 1.0).abs());
    metrics.insert("breakdown_pressure".into(), peak);
    metrics.insert("hubbert_willis".into(), hubbert_willis);
    metrics.insert("breakdown_time".into(), peak_t);
    metrics.insert("peak_pressure".into(), largest);
    metrics.insert("pressure_fell".into(), if fell { 1.0 } else { 0.0 });
    if let Some(p) = initiation {
        // where the fracture grows stably after it initiates, the peak is above this
        metrics.insert("initiation_pressure".into(), p);
        metrics.insert("initiation_rel".into(), (p / closed_form - 1.0).abs());
        // where the first joint broke: its depth behind the wall (m) and its azimuth from the
        // σ_H axis (y), folded into [0°, 90°]
        if let Some(first) = joints.events().first() {
            let c = first.centroid;
            metrics.insert("initiation_depth".into(), radius(c) - a);
            let azimuth = (c[0] - x0).abs().atan2((c[1] - y0).abs());
            metrics.insert("initiation_azimuth_deg".into(), azimuth.to_degrees());
        }
    }
    metrics.insert("mass_balance_rel".into(), fluid_balance_rel(model));
    metrics.insert("broken_area".into(), area);
    if area > 0.0 {
        metrics.insert("normal_angle_deg".into(), angle.to_degrees().abs());
    }
    let end = model.time();
    curves.push(profile(
        if permeable.is_some() {
            "injection pressure against Haimson–Fairhurst's breakdown pressure"
        } else {
            "injection pressure against Hubbert–Willis's breakdown pressure"
        },
        "t (s)",
        "p (Pa)",
        series,
        (0.0, end),
        |_| closed_form,
    ));
    Ok(())
}

/// Runs a hydraulic fracture (`Check::HydraulicFracture`) and measures it against the K-vertex
/// (toughness regime) or the M-vertex (viscosity regime, radial). K' from G_I = K_Ic²/E', μ' =
/// 12μ; the dimensionless toughness K (at the end of the injection) is reported, so a case shows
/// it is in its regime. The fracture is measured from the joint points
/// (each a third of its joint's area): the broken area (D = 1) and the area of the process zone's
/// front (D > 0) give a broken size and a front size (KGD: area / thickness; radial: the radius of
/// the quarter disc of that area); the size compared is the middle of the process zone between
/// them (the tip of the equivalent LEFM crack lies inside the cohesive zone); both ends and the
/// zone's length relative to the size are reported. The opening is that of the joint points at
/// the mesh vertex nearest the injection point; the net pressure is the injection pressure less
/// the normal in-situ stress on the plane.
#[allow(clippy::too_many_arguments)]
fn hydraulic_fracture(
    name: &str,
    scene: &Scene,
    model: &mut Model,
    steps: u64,
    (geometry, regime): (Geometry, Regime),
    samples: usize,
    metrics: &mut BTreeMap<String, f64>,
    curves: &mut Vec<Curve>,
) -> Result<()> {
    let ff = scene
        .fracture_flow
        .as_ref()
        .context("a hydraulic fracture needs fracture_flow")?;
    let inj = ff
        .injection
        .first()
        .context("a hydraulic fracture needs an injection")?;
    let rate = inj
        .rate
        .context("the hydraulic-fracture case needs a rate-controlled injection")?;
    let hfdem::scene::SiteSpec::Point(at) = inj.at else {
        bail!("{name}: the injection must be at a Point");
    };
    let law = &scene.joints.as_ref().context("joints")?.law;
    let mat = &scene.materials[0];
    let ep = hfdem::analytic::plane_strain_modulus(mat.young.0, mat.poisson.0);
    let k_ic = (law.g_i.0 * ep).sqrt();
    let kp = hfdem::analytic::toughness_scale(k_ic);
    let sigma0 = scene.in_situ.first().map_or(0.0, |s| -s.stress[2]);
    let end = scene.time.end.context("the case needs time.end")?.0;
    if let (Geometry::Kgd { .. }, Regime::Viscosity) = (geometry, regime) {
        bail!("{name}: the viscosity regime is implemented for the radial geometry only");
    }
    let mu_prime = 12.0
        * ff.fluid
            .as_ref()
            .or(scene.seepage.as_ref().map(|s| &s.fluid))
            .context("a hydraulic fracture needs a fluid")?
            .viscosity
            .0;
    let q = match geometry {
        Geometry::Kgd { thickness } => 2.0 * rate / thickness,
        Geometry::Radial => 4.0 * rate,
    };
    let exact = |t: f64| match (geometry, regime) {
        (Geometry::Kgd { .. }, Regime::Toughness) => hfdem::analytic::kgd_k_vertex(ep, kp, q, t),
        (Geometry::Radial, Regime::Toughness) => hfdem::analytic::radial_k_vertex(ep, kp, q, t),
        // (KGD with viscosity was refused above)
        (_, Regime::Viscosity) => hfdem::analytic::radial_m_vertex(ep, mu_prime, q, t),
    };
    metrics.insert(
        "dimensionless_toughness".into(),
        match geometry {
            Geometry::Kgd { .. } => {
                hfdem::analytic::kgd_dimensionless_toughness(ep, kp, mu_prime, q)
            }
            Geometry::Radial => {
                hfdem::analytic::radial_dimensionless_toughness(ep, kp, mu_prime, q, end)
            }
        },
    );
    let size_of = |area: f64| match geometry {
        Geometry::Kgd { thickness } => area / thickness,
        Geometry::Radial => (4.0 * area / std::f64::consts::PI).sqrt(),
    };
    let well = (0..model.mesh.vertices.len())
        .min_by(|&a, &b| {
            let d = |v: usize| {
                let x = model.mesh.vertices[v];
                (0..3).map(|k| (x[k] - at[k]).powi(2)).sum::<f64>()
            };
            d(a).total_cmp(&d(b))
        })
        .context("an empty mesh")? as u32;
    // what one sample measures: (broken size, front size, opening at the well, net pressure)
    let measure = |model: &Model| -> Result<[f64; 4]> {
        let joints = model.joints.as_ref().context("joints")?;
        let fdem = model.fdem.as_ref().context("split")?;
        let (mut broken, mut front, mut w, mut nw) = (0.0, 0.0, 0.0, 0usize);
        for (j, jt) in joints.joints().iter().enumerate() {
            let hfdem::joint::JointFrame {
                area, points: pts, ..
            } = hfdem::joint::kinematics(jt, &model.state.position);
            for (i, st) in joints.states()[j].iter().enumerate() {
                if st.damage >= 1.0 {
                    broken += area / 3.0;
                }
                if st.damage > 0.0 {
                    front += area / 3.0;
                }
                if fdem.node_vertex[jt.a[i] as usize] == well {
                    w += pts[i].opening;
                    nw += 1;
                }
            }
        }
        let f = model.fracture.as_ref().context("fracture module")?;
        Ok([
            size_of(broken),
            size_of(front),
            w / nw.max(1) as f64,
            f.injection_pressure() - sigma0,
        ])
    };
    let total = samples.max(1) * 2;
    let mut next = 1usize;
    let mut series: Vec<(f64, [f64; 4])> = Vec::new();
    for _ in 0..steps {
        model.step();
        if next <= total && model.time() >= end * next as f64 / total as f64 - 1e-12 {
            series.push((model.time(), measure(model)?));
            next += 1;
        }
    }
    model.check().map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
    let mut worst = [0.0f64; 5];
    for &(t, [b, fr, w, p]) in series.iter().filter(|(t, _)| *t >= 0.5 * end - 1e-12) {
        let k = exact(t);
        let mid = 0.5 * (b + fr);
        let errs = [
            mid / k.size - 1.0,
            w / k.opening - 1.0,
            p / k.net_pressure - 1.0,
            b / k.size - 1.0,
            fr / k.size - 1.0,
        ];
        for (e, v) in worst.iter_mut().zip(errs) {
            if v.abs() > e.abs() {
                *e = v;
            }
        }
    }
    let size = match geometry {
        Geometry::Kgd { .. } => "half_length",
        Geometry::Radial => "radius",
    };
    metrics.insert(format!("{size}_rel"), worst[0].abs());
    metrics.insert("opening_rel".into(), worst[1].abs());
    match regime {
        Regime::Toughness => {
            metrics.insert("pressure_rel".into(), worst[2].abs());
        }
        // the M-vertex's inlet pressure is singular: the net pressure at the well over the scale
        // E'ε at the end is reported, not compared
        Regime::Viscosity => {
            if let Some(&(t, [_, _, _, p])) = series.last() {
                metrics.insert("net_pressure_over_scale".into(), p / exact(t).net_pressure);
            }
        }
    }
    // signed: where the broken crack and the process zone's front lie against the K-vertex
    metrics.insert(format!("broken_{size}_err"), worst[3]);
    metrics.insert(format!("front_{size}_err"), worst[4]);
    if let Some(&(t, [b, fr, _, _])) = series.last() {
        metrics.insert("process_zone_over_size".into(), (fr - b) / exact(t).size);
    }
    metrics.insert("mass_balance_rel".into(), fluid_balance_rel(model));
    let label = match geometry {
        Geometry::Kgd { .. } => "half-length ℓ (m)",
        Geometry::Radial => "radius R (m)",
    };
    let lo = end / total as f64;
    let vertex = match regime {
        Regime::Toughness => "K-vertex",
        Regime::Viscosity => "M-vertex",
    };
    let curve = |title: &str,
                 y: &str,
                 pick: fn(&[f64; 4]) -> f64,
                 of: fn(&hfdem::analytic::FractureVertex) -> f64| {
        profile(
            title,
            "t (s)",
            y,
            series.iter().map(|(t, m)| [*t, pick(m)]).collect(),
            (lo, end),
            |t| of(&exact(t)),
        )
    };
    curves.push(curve(
        &format!("fracture size (middle of the process zone) against the {vertex}"),
        label,
        |m| 0.5 * (m[0] + m[1]),
        |k| k.size,
    ));
    curves.push(curve(
        &format!("opening at the injection point against the {vertex}"),
        "w₀ (m)",
        |m| m[2],
        |k| k.opening,
    ));
    curves.push(curve(
        &match regime {
            Regime::Toughness => "net pressure at the injection point against the K-vertex".into(),
            Regime::Viscosity => {
                "net pressure at the injection point against the M-vertex's scale E'ε".to_string()
            }
        },
        "p − σ₀ (Pa)",
        |m| m[3],
        |k| k.net_pressure,
    ));
    Ok(())
}

/// A computed profile (`numeric`, x and value) against the closed form `exact` sampled at 101
/// points over `range`.
fn profile(
    name: &str,
    x_label: &str,
    y_label: &str,
    mut numeric: Vec<[f64; 2]>,
    range: (f64, f64),
    exact: impl Fn(f64) -> f64,
) -> Curve {
    numeric.sort_by(|a, b| a[0].total_cmp(&b[0]));
    let exact = (0..=100)
        .map(|i| {
            let x = range.0 + (range.1 - range.0) * i as f64 / 100.0;
            [x, exact(x)]
        })
        .collect();
    Curve {
        name: name.into(),
        x_label: x_label.into(),
        y_label: y_label.into(),
        numeric,
        exact,
    }
}

/// (coordinate, value) of every vertex, the coordinate given by `at`.
fn vertex_values(
    vertices: &[[f64; 3]],
    values: &[f64],
    at: impl Fn(&[f64; 3]) -> f64,
) -> Vec<[f64; 2]> {
    vertices
        .iter()
        .zip(values)
        .map(|(x, v)| [at(x), *v])
        .collect()
}

fn pressure_l2_rel(
    vertices: &[[f64; 3]],
    pressure: &[f64],
    reference: f64,
    exact: impl Fn(&[f64; 3]) -> f64,
) -> f64 {
    let (mut e2, mut r2) = (0.0, 0.0);
    for (x, p) in vertices.iter().zip(pressure) {
        let q = exact(x);
        e2 += (p - q).powi(2);
        r2 += (q - reference).powi(2);
    }
    (e2 / r2).sqrt()
}

#[cfg(test)]
mod tests {
    use super::falls_with_resolution;

    #[test]
    fn a_decreasing_metric_must_be_reported_by_every_resolution_and_fall() {
        assert!(falls_with_resolution(&[Some(3.0), Some(2.0), Some(1.0)]));
        assert!(!falls_with_resolution(&[Some(3.0), Some(3.0), Some(1.0)]));
        // a misspelt name reports nothing anywhere: that fails, it is not vacuously true
        assert!(!falls_with_resolution(&[None, None, None]));
        assert!(!falls_with_resolution(&[Some(3.0), None, Some(1.0)]));
        assert!(!falls_with_resolution(&[Some(3.0)]));
    }
}
