//! `cargo xtask stability` (and every full `cargo xtask verify --hard`): the stability map. A
//! small jointed hydraulic-fracture scene is run over a grid of the time-step factor, the joint
//! penalty and the density scaling; each run is watched as the hard cases are (`crate::hard`:
//! the model's own checks and the energy account at every watch) and marked stable or not. The
//! factors up to 1 are what a scene may ask for; those above 1 are set on the built model past
//! the scene's refusal, to find where the scheme really goes unstable: a run at a factor ≤ 1 that
//! fails means the computed stable step is wrong.

use std::path::Path;
use std::time::Instant;

use anyhow::Result;
use serde::{Deserialize, Serialize};

/// The time-step factors of the map (Δt over the computed stable step).
pub const FACTORS: [f64; 8] = [0.5, 0.7, 0.9, 1.0, 1.05, 1.1, 1.25, 1.5];
/// The joint penalties, in units of the rock's Young's modulus.
pub const PENALTIES: [f64; 3] = [10.0, 100.0, 1000.0];
/// The density scalings.
pub const SCALINGS: [f64; 3] = [1.0, 1e2, 1e4];
/// Each run lasts this many stable steps (s: the same time at every factor, so that the factors
/// compare the same physics); the injection pressure ramps over the first third.
const STABLE_STEPS: f64 = 3000.0;
/// Watches over each run.
const WATCHES: u64 = 30;
/// The rock's Young's modulus in the scene (Pa).
const YOUNG: f64 = 20e9;

/// The map's scene: a fully jointed 0.6 m block under (5, 5, 3) MPa with a horizontal flaw whose
/// pressure is raised to 8 MPa over the first third of the run (the flaw opens and a fracture
/// grows from it), then held. `PENALTY`, `SCALING`, `FACTOR`, `END` and `RAMP` are filled in.
const SCENE: &str = include_str!("stability-scene.ron");

/// One run of the map.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct MapPoint {
    /// Δt over the computed stable step.
    pub factor: f64,
    /// The joint penalty over E.
    pub penalty: f64,
    pub mass_scaling: f64,
    /// `stable`, `unstable` (the model's check stopped it) or `energy` (the account's residual
    /// passed its bound).
    pub outcome: String,
    /// The step at which it stopped, if it did.
    pub step: Option<u64>,
    /// The energy account's worst residual over the run's largest term (signed).
    pub energy_balance_worst: f64,
    /// The computed stable step (s), the step taken and the steps run.
    pub stable_dt: f64,
    pub dt: f64,
    pub steps: u64,
    /// Joints broken at the end (or the stop).
    pub broken: usize,
    pub wall_s: f64,
}

fn scene(penalty: f64, scaling: f64, factor: f64, end: f64) -> String {
    SCENE
        .replace("PENALTY", &format!("{:e}", penalty * YOUNG))
        .replace("SCALING", &format!("{scaling:e}"))
        .replace("FACTOR", &format!("{}", factor.min(1.0)))
        .replace("END", &format!("{end:e}"))
        .replace("RAMP", &format!("{:e}", end / 3.0))
}

/// Runs one point of the map.
fn point(penalty: f64, scaling: f64, factor: f64) -> Result<MapPoint> {
    let start = Instant::now();
    let file = Path::new("stability-map.ron");
    // the stable step first, for the run's duration
    let (_, probe) = hfdem::run::prepare(&scene(penalty, scaling, 1.0, 1.0), file)?;
    let end = probe.stable_dt() * STABLE_STEPS;
    let (_, mut model) = hfdem::run::prepare(&scene(penalty, scaling, factor, end), file)?;
    if factor > 1.0 {
        // past what a scene may ask for: the study's own setting
        model.integrator.dt = factor * model.stable_dt();
    }
    let steps = (end / model.dt()).ceil() as u64;
    let every = (steps / WATCHES).max(1);
    let mut stop = None;
    for s in 1..=steps {
        model.step();
        if s.is_multiple_of(every) || s == steps {
            if model.check().is_err() {
                stop = Some(s);
                break;
            }
            model.watch_energy();
        }
    }
    let balance = model.energy_watch.relative();
    let outcome = match stop {
        Some(_) => "unstable",
        None if balance.is_nan() || balance.abs() > hfdem::coupling::ENERGY_BALANCE_LIMIT => {
            "energy"
        }
        None => "stable",
    };
    Ok(MapPoint {
        factor,
        penalty,
        mass_scaling: scaling,
        outcome: outcome.into(),
        step: stop,
        energy_balance_worst: balance,
        stable_dt: model.stable_dt(),
        dt: model.dt(),
        steps,
        broken: model.joints.as_ref().map_or(0, |j| j.broken_count()),
        wall_s: start.elapsed().as_secs_f64(),
    })
}

/// Runs the whole map, prints it, writes `stability.json` into `out`; fails when a run at a
/// factor ≤ 1 is not stable (the computed bound would be wrong).
pub fn run(out: &Path) -> Result<Vec<MapPoint>> {
    let mut points = Vec::new();
    for &penalty in &PENALTIES {
        for &scaling in &SCALINGS {
            let mut line = format!("penalty {penalty:>5} E, density × {scaling:<6e}:");
            for &factor in &FACTORS {
                let p = point(penalty, scaling, factor)?;
                line.push_str(&format!(
                    " {factor}: {}",
                    match p.step {
                        Some(s) => format!("unstable at {s}"),
                        None => format!("{} ({:+.1e})", p.outcome, p.energy_balance_worst),
                    }
                ));
                points.push(p);
            }
            println!("{line}");
        }
    }
    hfdem::io::write_atomic(
        out.join("stability.json"),
        serde_json::to_string_pretty(&points)?.as_bytes(),
    )?;
    let wrong: Vec<String> = points
        .iter()
        .filter(|p| p.factor <= 1.0 && p.outcome != "stable")
        .map(|p| {
            format!(
                "factor {} at penalty {} E and density × {:e}: {}",
                p.factor, p.penalty, p.mass_scaling, p.outcome
            )
        })
        .collect();
    if !wrong.is_empty() {
        anyhow::bail!(
            "the stable-step bound is wrong: runs within it are not stable: {}",
            wrong.join("; ")
        );
    }
    Ok(points)
}
