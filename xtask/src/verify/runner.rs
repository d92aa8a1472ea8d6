//! The runner: builds a resolution's model, steps it, asks `Model::check` whether it stayed
//! sound, and lets the case's check measure it. A check never steps a model itself; it sees the
//! model before the first step, after each step and at the end.

use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;

use anyhow::Result;
use hfdem::coupling::Model;
use hfdem::scene::Scene;

use super::case::{Case, Resolution};
use crate::report::{Curve, Record};

/// What a check measured: its metrics (by name) and the curves the report draws.
#[derive(Default)]
pub struct Outcome {
    pub metrics: BTreeMap<String, f64>,
    pub curves: Vec<Curve>,
}

impl Outcome {
    pub fn put(&mut self, metric: impl Into<String>, value: f64) {
        self.metrics.insert(metric.into(), value);
    }
}

/// After a step: go on, or stop stepping (the check has seen what it waits for).
#[derive(PartialEq, Eq, Debug)]
pub enum Next {
    Continue,
    Stop,
}

/// One comparison with a closed form. The runner calls, for each model the check runs (one,
/// or one per scene of [`Measure::scenes`]): `budget`, `start`, then `sample` after every step
/// until the budget is spent or `sample` says stop, then `Model::check`, then `finish`; after
/// the last model, `conclude`.
pub trait Measure {
    /// The scenes to run, from the resolution's scene: by default that one.
    fn scenes(&self, scene: &Scene) -> Vec<Scene> {
        vec![scene.clone()]
    }
    /// How many steps to take at most, given the steps the scene's end time plans.
    fn budget(&mut self, planned: u64) -> u64 {
        planned
    }
    /// Before the first step (of the `variant`-th scene): read what the check needs from the
    /// model, or set what the case holds.
    fn start(&mut self, _model: &mut Model, _variant: usize) -> Result<()> {
        Ok(())
    }
    /// After step `step` (counted from 1).
    fn sample(&mut self, _model: &Model, _step: u64) -> Result<Next> {
        Ok(Next::Continue)
    }
    /// After the stepping, the model checked sound: the metrics and curves of this model.
    fn finish(&mut self, model: &Model, out: &mut Outcome) -> Result<()>;
    /// After the last model: what the check reports over all of them.
    fn conclude(&mut self, _out: &mut Outcome) -> Result<()> {
        Ok(())
    }
}

/// Where a case's scene comes from (its errors quote the text, its mesh files are relative to
/// the file).
pub struct Source<'a> {
    pub text: &'a str,
    pub file: &'a Path,
}

/// Builds the model of `scene`, as the scene file would.
pub fn build_model(name: &str, scene: &Scene, src: &Source) -> Result<(Model, u64)> {
    let built = hfdem::scene::build(scene, src.text, src.file)?;
    let model = Model::new(built.mesh.clone(), built.config.clone())
        .map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
    let planned = hfdem::run::planned_steps(&built, model.dt());
    Ok((model, planned))
}

/// Runs one resolution of a case through `check`: the record of what it measured, its
/// tolerances applied.
pub fn run(
    name: &str,
    case: &Case,
    res: &Resolution,
    scene: &Scene,
    src: &Source,
    check: &mut dyn Measure,
) -> Result<Record> {
    let clock = Instant::now();
    let mut out = Outcome::default();
    // the first model's size stands for the resolution; the steps are those of every model
    let mut size: Option<(usize, usize, f64)> = None;
    let mut steps = 0u64;
    for (variant, sc) in check.scenes(scene).iter().enumerate() {
        let (mut model, planned) = build_model(name, sc, src)?;
        let budget = check.budget(planned);
        check.start(&mut model, variant)?;
        let mut s = 0;
        while s < budget {
            model.step();
            s += 1;
            if check.sample(&model, s)? == Next::Stop {
                break;
            }
        }
        model.check().map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
        check.finish(&model, &mut out)?;
        steps += model.integrator.steps;
        size.get_or_insert((
            model.tets.len(),
            model.joints.as_ref().map_or(0, |j| j.len()),
            mean_shortest_edge(&model.mesh),
        ));
    }
    check.conclude(&mut out)?;
    let wall_s = clock.elapsed().as_secs_f64();
    let (elements, joints, element_size) = size.unwrap_or((0, 0, 0.0));
    let tolerance = case.tolerance_of(res);
    let pass = within_tolerance(&out.metrics, &tolerance);
    Ok(Record {
        case: name.to_string(),
        resolution: res.name.clone(),
        elements,
        joints,
        element_size,
        steps,
        wall_s,
        threads: hfdem::mech::threads(),
        metrics: out.metrics,
        tolerance,
        pass,
        curves: out.curves,
    })
}

/// Whether every toleranced metric was reported, finite and within its tolerance: a metric the
/// check does not report (a misspelt name) fails.
pub fn within_tolerance(
    metrics: &BTreeMap<String, f64>,
    tolerance: &BTreeMap<String, f64>,
) -> bool {
    tolerance
        .iter()
        .all(|(k, tol)| metrics.get(k).is_some_and(|v| v.is_finite() && v <= tol))
}

/// Whether a metric falls from each resolution to the next: every resolution must report it (a
/// misspelt or missing metric fails rather than being skipped), and there must be two to compare.
pub fn falls_with_resolution(values: &[Option<f64>]) -> bool {
    values.len() >= 2
        && values.windows(2).all(|w| match (w[0], w[1]) {
            (Some(a), Some(b)) => b < a,
            _ => false,
        })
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_decreasing_metric_must_be_reported_by_every_resolution_and_fall() {
        assert!(falls_with_resolution(&[Some(3.0), Some(2.0), Some(1.0)]));
        assert!(!falls_with_resolution(&[Some(3.0), Some(3.0), Some(1.0)]));
        // a misspelt name reports nothing anywhere: that fails, it is not vacuously true
        assert!(!falls_with_resolution(&[None, None, None]));
        assert!(!falls_with_resolution(&[Some(3.0), None, Some(1.0)]));
        assert!(!falls_with_resolution(&[Some(3.0)]));
    }

    #[test]
    fn a_tolerance_on_a_metric_the_check_does_not_report_fails() {
        let metrics = BTreeMap::from([("pressure_l2_rel".to_string(), 0.01)]);
        let tol = |k: &str, v: f64| BTreeMap::from([(k.to_string(), v)]);
        assert!(within_tolerance(&metrics, &tol("pressure_l2_rel", 0.02)));
        assert!(!within_tolerance(&metrics, &tol("pressure_l2_rel", 0.005)));
        assert!(!within_tolerance(&metrics, &tol("presure_l2_rel", 0.02)));
        let nan = BTreeMap::from([("pressure_l2_rel".to_string(), f64::NAN)]);
        assert!(!within_tolerance(&nan, &tol("pressure_l2_rel", 0.02)));
    }
}
