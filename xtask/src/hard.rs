//! `cargo xtask verify --hard`: the hard cases of `cases/hard/` (docs/design.md §4 and the issues): scenes
//! built to stress the numerics. Each must run stably (its invariants are recorded: the fluid
//! balance, the fastest node against the P-wave speed, the step against the stable one), or be
//! refused at input, or stop itself with a diagnostic, or run stably and report something in
//! the model's notes — whichever the case expects. A panic, a run past its wall-time limit, or a
//! non-finite state without a diagnostic fails.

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
    /// The scene; read again from its own text by `hfdem::run::prepare`, so that a scene the
    /// program must refuse is refused by the program, with its file and line.
    #[serde(rename = "scene")]
    _scene: serde::de::IgnoredAny,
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

/// Prepares and steps the scene, checking the model every twentieth of the run and stopping a
/// run past `limit` s as hung.
fn exercise(hard: &Hard, scene_src: &str, file: &Path, start: Instant, limit: f64) -> Ran {
    let (built, mut model) = match hfdem::run::prepare(scene_src, file) {
        Ok(p) => p,
        Err(e) => return Ran::ended("refused", e.to_string()),
    };
    let steps = hard
        .steps
        .unwrap_or_else(|| hfdem::run::planned_steps(&built, model.dt()));
    let (p0, p_scale) = momentum(&model);
    let e0 = model.kinetic_energy() + model.strain_energy();
    let every = (steps / 20).max(1);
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
    let notes = model.notes();
    let text: Vec<String> = notes.iter().map(|n| n.to_string()).collect();
    Ran {
        outcome: "stable",
        message: text.join("; "),
        metrics: m,
        notes: notes.iter().map(|n| n.kind()).collect(),
    }
}

fn run_one(name: &str, text: &str, file: &Path) -> Result<HardRecord> {
    let hard: Hard = crate::verify::case::ron_options()
        .from_str(text)
        .map_err(|e| anyhow::anyhow!("{}:{}: {}", file.display(), e.span.start, e.code))?;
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
    let within = hard
        .bounds
        .iter()
        .all(|(k, b)| ran.metrics.get(k).is_some_and(|v| v.is_finite() && v <= b));
    let pass = match &hard.expect {
        Expect::Stable => ran.outcome == "stable" && within,
        Expect::Reported { note } => {
            ran.outcome == "stable" && within && ran.notes.iter().any(|k| k == note)
        }
        Expect::Refused { contains } => ran.outcome == "refused" && ran.message.contains(contains),
        Expect::Stopped { contains } => ran.outcome == "stopped" && ran.message.contains(contains),
    };
    Ok(HardRecord {
        case: name.into(),
        description: hard.description.clone(),
        outcome: ran.outcome.into(),
        message: ran.message,
        metrics: ran.metrics,
        wall_s: start.elapsed().as_secs_f64(),
        pass,
    })
}

/// Runs the hard cases (all, or the one named), writes `hard.json` beside the results and
/// redraws the report; fails when a case did not do what it expects.
pub fn run(root: &Path, only: Option<&str>, out: &Path) -> Result<Vec<HardRecord>> {
    let dir = root.join("cases").join("hard");
    let files = crate::verify::case::ron_files(&dir)?;
    let mut records = Vec::new();
    for file in &files {
        let name = crate::verify::case::stem(file);
        if only.is_some_and(|o| o != name) {
            continue;
        }
        let text = std::fs::read_to_string(file)?;
        let rec = run_one(&name, &text, file)?;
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
