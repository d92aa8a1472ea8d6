//! Checks of contact between bodies: a block on an incline, an impact, a stack at rest, pieces
//! falling onto a base.

use anyhow::{Context, Result, bail};
use hfdem::coupling::Model;
use hfdem::scene::Scene;

use super::{mean_velocity, region_nodes};
use crate::verify::runner::{Measure, Next, Outcome};

const G: f64 = 9.81;

/// The contact penalty (Pa/m) of a scene and the magnitude of its vertical gravity (m/s²).
fn penalty_and_gravity(scene: &Scene, what: &str) -> Result<(f64, f64)> {
    let c = scene
        .contact
        .as_ref()
        .with_context(|| format!("{what} needs contact"))?;
    Ok((c.penalty.0, scene.gravity.map_or(0.0, |g| g[2].abs())))
}

/// A block on a plane tilted (through gravity) at each of `angles` (degrees) with friction
/// angle `friction`: the least-squares slope of its mean velocity over the second half of each
/// run against g (sin θ − μ cos θ) where it slides, against 0 where it holds.
pub struct Incline {
    block: String,
    angles: Vec<f64>,
    /// μ = tan φ.
    mu: f64,
    /// This run's angle, its planned steps and the block's nodes.
    angle: f64,
    steps: u64,
    nodes: Vec<u32>,
    /// Σt, Σv, Σt², Σtv and the count over the fitted steps.
    sums: [f64; 5],
    worst_slide: f64,
    worst_rest: f64,
}

impl Incline {
    pub fn new(block: &str, angles: &[f64], friction: f64) -> Result<Self> {
        if angles.is_empty() {
            bail!("incline: `angles` is empty, so nothing would be measured");
        }
        Ok(Self {
            block: block.into(),
            angles: angles.to_vec(),
            mu: friction.to_radians().tan(),
            angle: 0.0,
            steps: 0,
            nodes: Vec::new(),
            sums: [0.0; 5],
            worst_slide: 0.0,
            worst_rest: 0.0,
        })
    }
}

impl Measure for Incline {
    fn scenes(&self, scene: &Scene) -> Vec<Scene> {
        self.angles
            .iter()
            .map(|deg| {
                let th = deg.to_radians();
                let mut sc = scene.clone();
                sc.gravity = Some([G * th.sin(), 0.0, -G * th.cos()]);
                sc
            })
            .collect()
    }

    fn budget(&mut self, planned: u64) -> u64 {
        self.steps = planned;
        planned
    }

    fn start(&mut self, model: &mut Model, variant: usize) -> Result<()> {
        self.angle = self.angles[variant];
        self.nodes = region_nodes(model, &self.block)?;
        self.sums = [0.0; 5];
        Ok(())
    }

    fn sample(&mut self, model: &Model, step: u64) -> Result<Next> {
        // the fit over the second half averages out the normal contact's vibration
        if step > self.steps / 2 {
            let (t, v) = (model.time(), mean_velocity(model, &self.nodes)[0]);
            let [st, sv, stt, stv, cnt] = &mut self.sums;
            *st += t;
            *sv += v;
            *stt += t * t;
            *stv += t * v;
            *cnt += 1.0;
        }
        Ok(Next::Continue)
    }

    fn finish(&mut self, _: &Model, out: &mut Outcome) -> Result<()> {
        let [st, sv, stt, stv, cnt] = self.sums;
        let a = (cnt * stv - st * sv) / (cnt * stt - st * st);
        let (deg, th) = (self.angle, self.angle.to_radians());
        if th.tan() > self.mu {
            let exact = G * (th.sin() - self.mu * th.cos());
            self.worst_slide = self.worst_slide.max((a / exact - 1.0).abs());
        } else {
            self.worst_rest = self.worst_rest.max(a.abs() / G);
        }
        out.put(format!("accel_{deg}deg"), a);
        Ok(())
    }

    fn conclude(&mut self, out: &mut Outcome) -> Result<()> {
        out.put("accel_rel", self.worst_slide);
        out.put("rest_accel_over_g", self.worst_rest);
        Ok(())
    }
}

/// Two bodies colliding: the worst drift of the total momentum, the kinetic energy after
/// separation, and the total energy left as vibration.
pub struct Impact {
    name: String,
    left: String,
    right: String,
    /// The initial momentum, its norm and the initial kinetic energy.
    p0: [f64; 3],
    p0n: f64,
    ke0: f64,
    drift: f64,
}

fn momentum(m: &Model) -> [f64; 3] {
    let mut p = [0.0; 3];
    for (mass, v) in m.state.mass.iter().zip(&m.state.velocity) {
        for k in 0..3 {
            p[k] += mass * v[k];
        }
    }
    p
}

impl Impact {
    pub fn new(name: &str, left: &str, right: &str) -> Self {
        Self {
            name: name.into(),
            left: left.into(),
            right: right.into(),
            p0: [0.0; 3],
            p0n: 0.0,
            ke0: 0.0,
            drift: 0.0,
        }
    }
}

impl Measure for Impact {
    fn start(&mut self, model: &mut Model, _: usize) -> Result<()> {
        self.p0 = momentum(model);
        self.p0n = self.p0.iter().map(|c| c * c).sum::<f64>().sqrt();
        self.ke0 = model.kinetic_energy();
        Ok(())
    }

    fn sample(&mut self, model: &Model, _: u64) -> Result<Next> {
        let p = momentum(model);
        let d = (0..3)
            .map(|k| (p[k] - self.p0[k]).powi(2))
            .sum::<f64>()
            .sqrt();
        self.drift = self.drift.max(d / self.p0n);
        Ok(Next::Continue)
    }

    fn finish(&mut self, model: &Model, out: &mut Outcome) -> Result<()> {
        let c = model.contact.as_ref().context("contact module")?;
        if c.stats.active > 0 {
            bail!(
                "{}: the bodies are still in contact at the end; run longer",
                self.name
            );
        }
        let (vl, vr) = (
            mean_velocity(model, &region_nodes(model, &self.left)?)[0],
            mean_velocity(model, &region_nodes(model, &self.right)?)[0],
        );
        let ke0 = self.ke0;
        out.put("momentum_rel", self.drift);
        out.put(
            "kinetic_energy_loss_rel",
            (1.0 - model.kinetic_energy() / ke0).abs(),
        );
        // what the impact did not give back as motion stays as vibration: the total (kinetic +
        // strain) energy after separation against the initial kinetic energy
        out.put(
            "energy_drift_rel",
            ((model.kinetic_energy() + model.strain_energy()) / ke0 - 1.0).abs(),
        );
        out.put("v_left", vl);
        out.put("v_right", vr);
        out.put("contact_rebuilds", c.stats.rebuilds as f64);
        Ok(())
    }
}

/// Blocks stacked on a fixed base (bottom first): the penetration of each interface after the
/// planned steps against the penalty estimate (the weight above over penalty × footprint), its
/// drift over `steps_after` more steps, and the kinetic energy left against the springs' energy.
pub struct Stack {
    base: String,
    blocks: Vec<String>,
    steps_after: u64,
    penalty: f64,
    g: f64,
    planned: u64,
    /// Each block's weight and the penalty estimate of its interface's penetration.
    weights: Vec<f64>,
    estimates: Vec<f64>,
    /// The penetrations after the planned steps.
    settled: Vec<f64>,
}

impl Stack {
    pub fn new(scene: &Scene, base: &str, blocks: &[String], steps_after: u64) -> Result<Self> {
        if blocks.is_empty() {
            bail!("stack: `blocks` is empty, so no interface would be measured");
        }
        let (penalty, g) = penalty_and_gravity(scene, "stack")?;
        Ok(Self {
            base: base.into(),
            blocks: blocks.to_vec(),
            steps_after,
            penalty,
            g,
            planned: 0,
            weights: Vec::new(),
            estimates: Vec::new(),
            settled: Vec::new(),
        })
    }

    /// The penetration of each interface as a user sees it: the mean height of the support's
    /// top face under the block less the mean height of the block's bottom face
    /// (area-weighted over their triangles), whatever the contact algorithm's own bookkeeping.
    fn depths(&self, m: &Model) -> Result<Vec<f64>> {
        let supports: Vec<&String> = std::iter::once(&self.base)
            .chain(self.blocks.iter())
            .collect();
        let mut d = Vec::new();
        for (i, b) in self.blocks.iter().enumerate() {
            let footprint = region_footprint(m, b)?;
            let bottom = face_mean_height(m, b, false, footprint)?;
            let top = face_mean_height(m, supports[i], true, footprint)?;
            d.push(top - bottom);
        }
        Ok(d)
    }
}

impl Measure for Stack {
    fn budget(&mut self, planned: u64) -> u64 {
        self.planned = planned;
        planned + self.steps_after
    }

    fn start(&mut self, model: &mut Model, _: usize) -> Result<()> {
        let mut areas = Vec::new();
        for b in &self.blocks {
            let (w, a) = region_weight_and_base(model, b, self.g)?;
            self.weights.push(w);
            areas.push(a);
        }
        // interface i (under block i, of its footprint) carries the blocks from i up
        self.estimates = (0..self.weights.len())
            .map(|i| self.weights[i..].iter().sum::<f64>() / (self.penalty * areas[i]))
            .collect();
        if self.planned == 0 {
            self.settled = self.depths(model)?;
        }
        Ok(())
    }

    fn sample(&mut self, model: &Model, step: u64) -> Result<Next> {
        if step == self.planned {
            self.settled = self.depths(model)?;
        }
        Ok(Next::Continue)
    }

    fn finish(&mut self, model: &Model, out: &mut Outcome) -> Result<()> {
        let (d1, d2) = (&self.settled, self.depths(model)?);
        let (n, est) = (self.blocks.len(), &self.estimates);
        // the worst interface, not their mean (errors of opposite sign would cancel)
        let worst = |f: &dyn Fn(usize) -> f64| (0..n).map(f).fold(0.0, f64::max);
        out.put("penetration_rel", worst(&|i| (d1[i] / est[i] - 1.0).abs()));
        out.put("drift_rel", worst(&|i| (d2[i] / d1[i] - 1.0).abs()));
        for (i, b) in self.blocks.iter().enumerate() {
            out.put(format!("depth_{b}"), d1[i]);
        }
        // what is left moving, against the elastic energy stored in the contact springs (½ W d
        // per interface): a chatter that damping does not remove shows here
        let stored: f64 = (0..n)
            .map(|i| 0.5 * self.weights[i..].iter().sum::<f64>() * est[i])
            .sum();
        out.put(
            "kinetic_over_contact_energy",
            model.kinetic_energy() / stored,
        );
        Ok(())
    }
}

/// Eight pieces falling onto a base in two layers: the deepest penetration seen every `every`
/// steps against a tenth of the element size `element`, and the settled mean penetration (from
/// the overlap volume) against the static estimate.
pub struct Fragments {
    every: u64,
    element: f64,
    penalty: f64,
    g: f64,
    steps: u64,
    worst: f64,
}

impl Fragments {
    pub fn new(scene: &Scene, every: u64, element: f64) -> Result<Self> {
        if every == 0 {
            bail!("fragments: `every` is a number of steps, at least 1");
        }
        let (penalty, g) = penalty_and_gravity(scene, "fragments")?;
        Ok(Self {
            every,
            element,
            penalty,
            g,
            steps: 0,
            worst: 0.0,
        })
    }
}

impl Measure for Fragments {
    fn budget(&mut self, planned: u64) -> u64 {
        self.steps = planned;
        planned
    }

    fn sample(&mut self, model: &Model, step: u64) -> Result<Next> {
        if step.is_multiple_of(self.every) || step == self.steps {
            let st = model.contact.as_ref().context("contact module")?.stats;
            self.worst = self.worst.max(st.max_depth);
        }
        Ok(Next::Continue)
    }

    fn finish(&mut self, model: &Model, out: &mut Outcome) -> Result<()> {
        // the static estimate: the lower pieces carry all eight, the upper ones their own
        let (w, a) = region_weight_and_base(model, "p000", self.g)?;
        let estimate = (8.0 * w / (4.0 * a) + 4.0 * w / (4.0 * a)) / (2.0 * self.penalty);
        let st = model.contact.as_ref().context("contact module")?.stats;
        // both surfaces of the two layers of contact, each of area 4a
        let settled = st.overlap_volume / (2.0 * 2.0 * 4.0 * a);
        out.put(
            "max_depth_over_tolerance",
            self.worst / (0.1 * self.element),
        );
        out.put("settled_penetration_rel", (settled / estimate - 1.0).abs());
        out.put("contact_rebuilds", st.rebuilds as f64);
        Ok(())
    }
}

/// The weight m g (N) of a region and the area of its footprint (its bounding box in x–y, m²).
fn region_weight_and_base(model: &Model, region: &str, g: f64) -> Result<(f64, f64)> {
    let nodes = region_nodes(model, region)?;
    let mass: f64 = nodes.iter().map(|&n| model.state.mass[n as usize]).sum();
    let (lo, hi) = region_footprint(model, region)?;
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
