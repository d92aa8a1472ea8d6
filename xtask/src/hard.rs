//! `cargo xtask verify --hard`: the hard cases of `cases/hard/` (docs/hard-cases.md): scenes
//! built to stress the numerics. Each must run stably, or be refused at input, or stop itself
//! with a diagnostic, or run stably and report something in the model's notes — whichever the
//! case expects. A stable run is long (at least [`MIN_STEPS`] steps or [`MIN_PERIODS`] periods
//! of its slowest mode) and watched [`WATCHES`] times: the model's checks, the fastest node
//! against the P-wave speed and the energy account, whose worst residual is bounded. A panic, a
//! run past its wall-time limit, a non-finite state without a diagnostic or a bound passed fails.

use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;

use anyhow::Result;
use serde::Deserialize;

use crate::report::HardRecord;

/// A hard-case file.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Hard {
    /// What makes it hard, one paragraph.
    description: String,
    /// What a correct program does with it.
    expect: Expect,
    /// Steps to run (default: the scene's end time).
    #[serde(default)]
    steps: Option<u64>,
    /// Wall-time limit (s) after which the run counts as hung (default 120).
    #[serde(default)]
    limit_s: Option<f64>,
    /// Invariants to record besides the defaults: "momentum" (the change of the total momentum
    /// over the run, against the initial Σ m |v|; for free bodies) and "energy" (kinetic +
    /// strain at the end against the initial; for unloaded bodies).
    #[serde(default)]
    invariants: Vec<String>,
    /// Largest values allowed for recorded metrics (a stable run above one fails).
    #[serde(default)]
    bounds: BTreeMap<String, f64>,
    /// Whether `--quick` runs it (`false`: full runs only, for a case too long for CI).
    #[serde(default = "yes")]
    quick: bool,
    /// A second run to measure the case against: the scene with the text `.0` replaced by `.1`
    /// (e.g. a smaller density scaling), run to the same time; the relative differences of the
    /// end states are recorded (`*_vs_reference`).
    #[serde(default)]
    reference: Option<(String, String)>,
    /// The scene; read again from its own text by `hfdem::run::prepare`, so that a scene the
    /// program must refuse is refused by the program, with its file and line.
    #[serde(rename = "scene")]
    _scene: serde::de::IgnoredAny,
}

fn yes() -> bool {
    true
}

#[derive(Deserialize)]
enum Expect {
    /// Runs to the end; `check` passes at every check.
    Stable,
    /// Refused before running, with a message containing `contains`.
    Refused { contains: String },
    /// Stopped by the run's own checks with a message containing `contains`.
    Stopped { contains: String },
    /// Runs to the end like `Stable`, and the model's notes (`Model::notes`, which the run
    /// summary prints) include one of the kind `note` (a `hfdem::coupling::Note` variant's name,
    /// e.g. `"FractureNeverFilled"`).
    Reported { note: String },
}

/// The scene text of a hard-case file (what `scene:` holds), preceded by as many blank lines
/// as the file has before it, so that a refusal names the line of the file.
fn scene_text(text: &str) -> String {
    let start = text
        .find("scene: Scene(")
        .map_or(0, |i| i + "scene: ".len());
    let end = text.rfind(')').unwrap_or(text.len());
    let lines = text[..start].matches('\n').count();
    format!(
        "{}{}",
        "\n".repeat(lines),
        text[start..end].trim_end().trim_end_matches(',')
    )
}

/// What a hard case's run came to: its outcome, its message, the measured invariants and the
/// kinds of the notes the model gave.
struct Ran {
    outcome: &'static str,
    message: String,
    metrics: BTreeMap<String, f64>,
    notes: Vec<&'static str>,
}

impl Ran {
    fn ended(outcome: &'static str, message: String) -> Self {
        Self {
            outcome,
            message,
            metrics: BTreeMap::new(),
            notes: Vec::new(),
        }
    }
}

/// Total momentum and the sum of |m v| (the scale a change is measured against).
fn momentum(m: &hfdem::coupling::Model) -> ([f64; 3], f64) {
    let mut p = [0.0; 3];
    let mut scale = 0.0;
    for (mass, v) in m.state.mass.iter().zip(&m.state.velocity) {
        for k in 0..3 {
            p[k] += mass * v[k];
        }
        scale += mass * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    }
    (p, scale)
}

/// The fewest steps a stable hard case runs: an explicit scheme's instabilities and an energy
/// leak grow over thousands of steps.
const MIN_STEPS: u64 = 10_000;

/// How many times the model's slowest mechanical period (2π/ω₁, the fundamental-mode estimate
/// damping uses) a stable hard case runs at the least.
const MIN_PERIODS: f64 = 3.0;

/// How many times a run is watched (evenly spaced, the last at its end): the energy account
/// (`Model::watch_energy`: its worst residual over the run's largest term is bounded by
/// `hfdem::coupling::ENERGY_BALANCE_LIMIT` unless the case sets `energy_balance_worst`), the
/// fastest node and the model's own checks at each.
const WATCHES: u64 = 100;

/// The steps a stable case must run at the least: [`MIN_STEPS`], or [`MIN_PERIODS`] slowest
/// periods when that is more (a rigid rock has no mechanical period).
fn min_steps(model: &hfdem::coupling::Model) -> u64 {
    let w = model.omega_fundamental();
    let periods = if model.rigid() || w.is_nan() || w <= 0.0 {
        0.0
    } else {
        MIN_PERIODS * std::f64::consts::TAU / w / model.dt()
    };
    MIN_STEPS.max(periods.ceil() as u64)
}

/// What a run ends with, for the comparison with a reference run: the fracture's wetted area
/// (m²; its volume is the volume injected where nothing leaks off, the same in any run), the
/// pressure at the first injection (Pa) — its mean over the run, which a pressure that rings
/// about its quasi-static value does not bias —, the joints' work (J) and the broken joints.
fn end_state(model: &hfdem::coupling::Model) -> Vec<(&'static str, f64)> {
    let mut v = Vec::new();
    if let Some(f) = &model.fracture {
        v.push(("wetted_area", f.flow.wetted_area()));
        if model.time() > 0.0 {
            v.push((
                "injection_pressure",
                f.injection_pressure_integral() / model.time(),
            ));
        }
    }
    if let Some(j) = &model.joints {
        v.push(("joint_work", model.joint_work()));
        v.push(("broken_joints", j.broken_count() as f64));
    }
    v
}

/// Runs the reference scene to its end and records, for each end-state quantity, its relative
/// difference from the case's run (`*_vs_reference`), into `m`.
fn compare_to_reference(
    src: &str,
    file: &Path,
    model: &hfdem::coupling::Model,
    m: &mut BTreeMap<String, f64>,
) -> Result<(), String> {
    let (built, mut reference) = hfdem::run::prepare(src, file).map_err(|e| e.to_string())?;
    let steps = hfdem::run::planned_steps(&built, reference.dt());
    for _ in 0..steps {
        reference.step();
    }
    reference
        .check()
        .map_err(|e| format!("the reference run: {e}"))?;
    m.insert("reference_steps".into(), steps as f64);
    for ((name, a), (_, b)) in end_state(model).into_iter().zip(end_state(&reference)) {
        if b != 0.0 {
            m.insert(format!("{name}_vs_reference"), (a - b).abs() / b.abs());
        }
    }
    Ok(())
}

/// Prepares and steps the scene, watching it [`WATCHES`] times (the energy balance, the fastest
/// node, the model's own checks) and stopping a run past `limit` s as hung.
fn exercise(hard: &Hard, scene_src: &str, file: &Path, start: Instant, limit: f64) -> Ran {
    let (built, mut model) = match hfdem::run::prepare(scene_src, file) {
        Ok(p) => p,
        Err(e) => return Ran::ended("refused", e.to_string()),
    };
    let steps = hard
        .steps
        .unwrap_or_else(|| hfdem::run::planned_steps(&built, model.dt()));
    let least = min_steps(&model);
    if steps < least {
        return Ran::ended(
            "FAILED",
            format!(
                "the case runs {steps} steps: a hard case runs at least {least} ({MIN_STEPS} steps, or {MIN_PERIODS} periods of its slowest mode at Δt {:.3e} s); lengthen its time",
                model.dt()
            ),
        );
    }
    let (p0, p_scale) = momentum(&model);
    let e0 = model.kinetic_energy() + model.strain_energy();
    let every = (steps / WATCHES).max(1);
    let mut fastest: f64 = 0.0;
    for s in 1..=steps {
        model.step();
        if s.is_multiple_of(every) || s == steps {
            if let Err(e) = model.check() {
                return Ran::ended("stopped", e.to_string());
            }
            fastest = fastest.max(
                model
                    .state
                    .velocity
                    .iter()
                    .map(|v| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt())
                    .fold(0.0, f64::max),
            );
            model.watch_energy();
            if start.elapsed().as_secs_f64() > limit {
                return Ran::ended(
                    "FAILED",
                    format!("still running after {limit} s (step {s} of {steps}): hung"),
                );
            }
        }
    }
    let mut m = BTreeMap::new();
    m.insert("steps".to_string(), steps as f64);
    if let Some((from, to)) = &hard.reference {
        if !scene_src.contains(from.as_str()) {
            return Ran::ended(
                "FAILED",
                format!("the reference's text {from:?} is not in the scene"),
            );
        }
        let src = scene_src.replace(from.as_str(), to);
        if let Err(e) = compare_to_reference(&src, file, &model, &mut m) {
            return Ran::ended("FAILED", e);
        }
    }
    // (an implicit seepage scene steps far above the mechanical limit: left out)
    let ratio = model.dt() / model.stable_dt();
    if ratio <= 1.0 {
        m.insert("dt_over_stable".to_string(), ratio);
    }
    if hard.invariants.iter().any(|i| i == "momentum") && p_scale > 0.0 {
        let (p, _) = momentum(&model);
        let d = ((p[0] - p0[0]).powi(2) + (p[1] - p0[1]).powi(2) + (p[2] - p0[2]).powi(2)).sqrt();
        m.insert("momentum_change_rel".to_string(), d / p_scale);
    }
    if hard.invariants.iter().any(|i| i == "energy") && e0 > 0.0 {
        let e = model.kinetic_energy() + model.strain_energy();
        // signed: a loss is negative, a gain positive
        m.insert("energy_change_rel".to_string(), e / e0 - 1.0);
    }
    // against the slowest P-wave speed of the scene's materials
    let c = built
        .config
        .mechanics
        .materials
        .iter()
        .map(|m| m.p_wave_speed())
        .fold(f64::INFINITY, f64::min);
    if c.is_finite() && c > 0.0 {
        m.insert("speed_over_wave".to_string(), fastest / c);
    }
    if let Some(b) = model.fluid_balance() {
        m.insert("fluid_balance_rel".to_string(), b.relative_error());
    }
    m.insert("kinetic_energy".to_string(), model.kinetic_energy());
    if !model.rigid() && model.energy_watch.scale > 0.0 {
        m.insert(
            "energy_balance_worst".to_string(),
            model.energy_watch.relative(),
        );
    }
    let notes = model.notes();
    let text: Vec<String> = notes.iter().map(|n| n.to_string()).collect();
    Ran {
        outcome: "stable",
        message: text.join("; "),
        metrics: m,
        notes: notes.iter().map(|n| n.kind()).collect(),
    }
}

/// Runs one hard case; `None` for a full-runs-only case left out of a quick run (`skip_long`).
fn run_one(name: &str, text: &str, file: &Path, skip_long: bool) -> Result<Option<HardRecord>> {
    let hard: Hard = crate::verify::case::ron_options()
        .from_str(text)
        .map_err(|e| anyhow::anyhow!("{}:{}: {}", file.display(), e.span.start, e.code))?;
    if skip_long && !hard.quick {
        return Ok(None);
    }
    if let Some(bad) = hard
        .invariants
        .iter()
        .find(|i| !["momentum", "energy"].contains(&i.as_str()))
    {
        anyhow::bail!(
            "{}: unknown invariant {bad:?} (known: \"momentum\", \"energy\")",
            file.display()
        );
    }
    let start = Instant::now();
    let limit = hard.limit_s.unwrap_or(120.0);
    // the scene is parsed again from its own text, as `hfdem run` would, so that refusals
    // carry their file and line
    let scene_src = scene_text(text);
    let ran = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        exercise(&hard, &scene_src, file, start, limit)
    }))
    .unwrap_or_else(|p| {
        Ran::ended(
            "FAILED",
            format!(
                "panicked: {}",
                p.downcast_ref::<String>()
                    .map(String::as_str)
                    .or_else(|| p.downcast_ref::<&str>().copied())
                    .unwrap_or("?")
            ),
        )
    });
    // the energy balance is bounded in magnitude (a gain and a loss both fail), by the case's
    // own bound or the model's limit — but for a case whose run must end with the model's note
    // that it was not (the note is what a correct program does there)
    let energy = match &hard.expect {
        Expect::Reported { note } if note == "EnergyUnbalanced" => f64::INFINITY,
        _ => hard
            .bounds
            .get("energy_balance_worst")
            .copied()
            .unwrap_or(hfdem::coupling::ENERGY_BALANCE_LIMIT),
    };
    let within = hard
        .bounds
        .iter()
        .filter(|(k, _)| k.as_str() != "energy_balance_worst")
        .all(|(k, b)| ran.metrics.get(k).is_some_and(|v| v.is_finite() && v <= b))
        && ran
            .metrics
            .get("energy_balance_worst")
            .is_none_or(|v| v.is_finite() && v.abs() <= energy);
    let pass = match &hard.expect {
        Expect::Stable => ran.outcome == "stable" && within,
        Expect::Reported { note } => {
            ran.outcome == "stable" && within && ran.notes.iter().any(|k| k == note)
        }
        Expect::Refused { contains } => ran.outcome == "refused" && ran.message.contains(contains),
        Expect::Stopped { contains } => ran.outcome == "stopped" && ran.message.contains(contains),
    };
    Ok(Some(HardRecord {
        case: name.into(),
        description: hard.description.clone(),
        outcome: ran.outcome.into(),
        message: ran.message,
        metrics: ran.metrics,
        wall_s: start.elapsed().as_secs_f64(),
        pass,
    }))
}

/// Runs the hard cases (all, or the one named), writes `hard.json` beside the results and
/// redraws the report; fails when a case did not do what it expects.
pub fn run(root: &Path, only: Option<&str>, quick: bool, out: &Path) -> Result<Vec<HardRecord>> {
    let dir = root.join("cases").join("hard");
    let files = crate::verify::case::ron_files(&dir)?;
    let mut records = Vec::new();
    for file in &files {
        let name = crate::verify::case::stem(file);
        if only.is_some_and(|o| o != name) {
            continue;
        }
        let text = std::fs::read_to_string(file)?;
        let Some(rec) = run_one(&name, &text, file, quick && only.is_none())? else {
            println!("{name:<22} left out of the quick run (full runs only)");
            continue;
        };
        let detail = if rec.message.is_empty() || rec.outcome == "stable" {
            let metrics = rec
                .metrics
                .iter()
                .map(|(k, v)| format!("{k} = {v:.3e}"))
                .collect::<Vec<_>>()
                .join(", ");
            if rec.message.is_empty() {
                metrics
            } else {
                format!("{metrics}; note: {}", rec.message)
            }
        } else {
            rec.message.lines().next().unwrap_or("").to_string()
        };
        println!(
            "{:<22} {:<8} {:>7.2} s  {}  [{}]",
            rec.case,
            rec.outcome,
            rec.wall_s,
            detail,
            if rec.pass { "as expected" } else { "FAIL" }
        );
        records.push(rec);
    }
    if records.is_empty() {
        anyhow::bail!(
            "no hard case named {:?} in {}",
            only.unwrap_or(""),
            dir.display()
        );
    }
    hfdem::io::write_atomic(
        out.join("hard.json"),
        serde_json::to_string_pretty(&records)?.as_bytes(),
    )?;
    Ok(records)
}
