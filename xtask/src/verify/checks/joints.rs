//! Checks of the joint law in a solid: a joint layer driven to failure, a bar pulled apart, the
//! Brazilian disc, friction on a broken interface.

use anyhow::{Context, Result, bail};
use hfdem::coupling::Model;
use hfdem::joint::{JointFrame, JointLaw, PointState, kinematics};
use hfdem::scene::{AmplitudeSpec, Boundary, Scene};

use super::constraint;
use crate::report::Curve;
use crate::verify::case::DriveMode;
use crate::verify::runner::{Measure, Next, Outcome};

/// The constraint on `on`, or an error naming the case and the surface.
fn constraint_of(name: &str, model: &Model, on: &str) -> Result<usize> {
    constraint(model, on).with_context(|| format!("{name}: no constraint on {on:?}"))
}

/// The tensile strength f_t of a scene's joint law.
fn tensile_strength(scene: &Scene, what: &str) -> Result<f64> {
    Ok(scene
        .joints
        .as_ref()
        .with_context(|| format!("{what} needs joints"))?
        .law
        .tensile_strength
        .0)
}

/// One layer of joints driven by the prescribed block `top` until every joint has broken: the
/// traction the joints put on the block against the mean opening and slip; in a pure mode the
/// softening branch's work against G and the peak against the strength, in mixed mode the
/// work against the law's own along the measured path.
pub struct JointDrive {
    name: String,
    top: String,
    mode: DriveMode,
    /// (constraint of `top`, the law, the joints' thickness h) once the model is built.
    setup: Option<(usize, JointLaw, f64)>,
    /// (opening, slip magnitude, σ, τ) per step, area-weighted over the joint layer.
    hist: Vec<[f64; 4]>,
    /// The step index (from 0) at which the last joint broke.
    broke_at: Option<usize>,
    steps: u64,
}

impl JointDrive {
    pub fn new(name: &str, top: &str, mode: DriveMode) -> Self {
        Self {
            name: name.into(),
            top: top.into(),
            mode,
            setup: None,
            hist: Vec::new(),
            broke_at: None,
            steps: 0,
        }
    }

    /// The work of the traction along the path from row `from` on.
    fn work(h: &[[f64; 4]], from: usize) -> f64 {
        (from + 1..h.len())
            .map(|i| {
                0.5 * (h[i][2] + h[i - 1][2]) * (h[i][0] - h[i - 1][0])
                    + 0.5 * (h[i][3] + h[i - 1][3]) * (h[i][1] - h[i - 1][1])
            })
            .sum()
    }

    /// The reaction curve: the traction against the opening (slip for the shear drive), and the
    /// law's own traction along the measured path.
    fn curve(&self, h: &[[f64; 4]], law: &JointLaw, hj: f64) -> Curve {
        let (col_x, col_y, x_label, y_label) = match self.mode {
            DriveMode::Slip => (1, 3, "mean slip (m)", "shear traction τ (Pa)"),
            _ => (0, 2, "mean opening (m)", "normal traction σ (Pa)"),
        };
        let mut st = PointState::default();
        let stride = (h.len() / 400).max(1);
        let (mut numeric, mut exact) = (Vec::new(), Vec::new());
        for (i, r) in h.iter().enumerate() {
            let t = law.traction(r[0], [r[1], 0.0, 0.0], hj, &mut st);
            if i % stride == 0 || i + 1 == h.len() {
                numeric.push([r[col_x], r[col_y]]);
                exact.push([r[col_x], if col_y == 2 { t.normal } else { t.shear[0] }]);
            }
        }
        Curve {
            name: "reaction curve of the joint layer".into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            numeric,
            exact,
        }
    }
}

impl Measure for JointDrive {
    fn budget(&mut self, planned: u64) -> u64 {
        self.steps = planned;
        planned
    }

    fn start(&mut self, model: &mut Model, _: usize) -> Result<()> {
        let c = constraint_of(&self.name, model, &self.top)?;
        // the law the model built from the scene (one law for all joints)
        let set = model.joints.as_ref().context("joint case needs joints")?;
        let law = set.laws()[0];
        let hj = set.joints().first().map_or(1.0, |j| j.h);
        self.setup = Some((c, law, hj));
        self.hist = Vec::with_capacity(self.steps as usize);
        Ok(())
    }

    fn sample(&mut self, model: &Model, step: u64) -> Result<Next> {
        let (c, _, _) = self.setup.context("started")?;
        let set = model.joints.as_ref().context("joints")?;
        let (mut area, mut o, mut sl, mut sx) = (0.0, 0.0, 0.0, 0.0);
        for j in set.joints() {
            let JointFrame {
                area: a,
                points: pts,
                ..
            } = kinematics(j, &model.state.position);
            for p in &pts {
                o += a / 3.0 * p.opening;
                sl += a / 3.0
                    * (p.slip[0] * p.slip[0] + p.slip[1] * p.slip[1] + p.slip[2] * p.slip[2])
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
        self.hist.push([o / area, sl / area, sigma, tau]);
        if self.broke_at.is_none() && set.broken().iter().all(|&b| b) {
            self.broke_at = Some(step as usize - 1);
        }
        Ok(Next::Continue)
    }

    fn finish(&mut self, _: &Model, out: &mut Outcome) -> Result<()> {
        let (_, law, hj) = self.setup.context("started")?;
        let end = self.broke_at.with_context(|| {
            format!(
                "{}: the joint did not break within {} steps",
                self.name, self.steps
            )
        })?;
        let h = &self.hist[..=end];
        let argmax = |k: usize| {
            (0..h.len())
                .max_by(|&a, &b| h[a][k].total_cmp(&h[b][k]))
                .unwrap_or(0)
        };
        out.curves.push(self.curve(h, &law, hj));
        // pure modes: the softening branch from the peak dissipates G, the peak is the strength
        let pure = match self.mode {
            DriveMode::Opening => Some((2, law.g_i(), law.tensile_strength())),
            DriveMode::Slip => Some((3, law.g_ii(), law.cohesion())),
            DriveMode::Mixed => None,
        };
        match pure {
            Some((column, energy, strength)) => {
                let peak = argmax(column);
                out.put("energy_rel", (Self::work(h, peak) - energy).abs() / energy);
                out.put("peak_rel", (h[peak][column] - strength).abs() / strength);
            }
            None => {
                // the law's own work along the measured path, from an undamaged point
                let mut st = PointState::default();
                let mut prev = (0.0, 0.0, 0.0, 0.0);
                let mut expect = 0.0;
                for r in h {
                    let t = law.traction(r[0], [r[1], 0.0, 0.0], hj, &mut st);
                    expect += 0.5 * (t.normal + prev.2) * (r[0] - prev.0)
                        + 0.5 * (t.shear[0] + prev.3) * (r[1] - prev.1);
                    prev = (r[0], r[1], t.normal, t.shear[0]);
                }
                out.put("energy_rel", (Self::work(h, 0) - expect).abs() / expect);
            }
        }
        Ok(())
    }
}

/// A bar pulled by `top` to failure: the peak reaction stress against f_t, and the number of
/// cracks (one crack leaves two fragments).
pub struct Tension {
    name: String,
    top: String,
    ft: f64,
    /// (constraint of `top`, the bar's cross-section) once the model is built.
    setup: Option<(usize, f64)>,
    every: u64,
    peak: f64,
    /// (top displacement, reaction stress), sampled.
    reaction: Vec<[f64; 2]>,
}

impl Tension {
    pub fn new(name: &str, scene: &Scene, top: &str) -> Result<Self> {
        Ok(Self {
            name: name.into(),
            top: top.into(),
            ft: tensile_strength(scene, "tension")?,
            setup: None,
            every: 1,
            peak: 0.0,
            reaction: Vec::new(),
        })
    }
}

impl Measure for Tension {
    fn budget(&mut self, planned: u64) -> u64 {
        self.every = (planned / 400).max(1);
        planned
    }

    fn start(&mut self, model: &mut Model, _: usize) -> Result<()> {
        let c = constraint_of(&self.name, model, &self.top)?;
        let (lo, hi) = model.mesh.bounding_box();
        self.setup = Some((c, (hi[0] - lo[0]) * (hi[1] - lo[1])));
        Ok(())
    }

    fn sample(&mut self, model: &Model, step: u64) -> Result<Next> {
        let (c, area) = self.setup.context("started")?;
        let r = model.integrator.reactions[c][2] / area;
        self.peak = self.peak.max(r);
        if (step - 1).is_multiple_of(self.every) {
            let uz = model.integrator.constraints[c]
                .nodes
                .first()
                .map_or(0.0, |&i| model.state.displacement(i as usize)[2]);
            self.reaction.push([uz, r]);
        }
        Ok(Next::Continue)
    }

    fn finish(&mut self, model: &Model, out: &mut Outcome) -> Result<()> {
        let ft = self.ft;
        let u_end = self.reaction.last().map_or(0.0, |p| p[0]);
        out.curves.push(Curve {
            name: "reaction stress of the pulled bar against the tensile strength".into(),
            x_label: "top displacement (m)".into(),
            y_label: "reaction / area (Pa)".into(),
            numeric: std::mem::take(&mut self.reaction),
            exact: vec![[0.0, ft], [u_end, ft]],
        });
        out.put("peak_rel", (self.peak - ft).abs() / ft);
        // none (1 fragment) or more than one crack (3, …) both count as a miss
        out.put("extra_cracks", (fragments(model) as f64 - 2.0).abs());
        Ok(())
    }
}

/// A Brazilian disc under a pressure ramp on two opposite rim strips: the Hondros centre stress
/// of the load at which a joint within D/10 of the centre breaks (the splitting crack) against
/// f_t.
pub struct Brazilian {
    diameter: f64,
    half_angle: f64,
    /// The strip pressure p(t) = p_max · min(t / ramp, 1).
    p_max: f64,
    ramp: f64,
    ft: f64,
    every: u64,
    /// Break events seen so far.
    seen: usize,
    cracked_at: Option<f64>,
    /// (t, Hondros centre stress of the load applied so far), sampled.
    load: Vec<[f64; 2]>,
}

impl Brazilian {
    pub fn new(
        name: &str,
        scene: &Scene,
        top: &str,
        diameter: f64,
        half_angle: f64,
    ) -> Result<Self> {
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
        Ok(Self {
            diameter,
            half_angle,
            p_max,
            ramp,
            ft: tensile_strength(scene, "brazilian")?,
            every: 1,
            seen: 0,
            cracked_at: None,
            load: Vec::new(),
        })
    }

    fn centre_stress(&self, t: f64) -> f64 {
        let p = self.p_max * (t / self.ramp).min(1.0);
        hfdem::analytic::hondros_centre_stress(p, self.half_angle.to_radians())
    }
}

impl Measure for Brazilian {
    fn budget(&mut self, planned: u64) -> u64 {
        self.every = (planned / 300).max(1);
        planned
    }

    fn sample(&mut self, model: &Model, step: u64) -> Result<Next> {
        if (step - 1).is_multiple_of(self.every) {
            self.load
                .push([model.time(), self.centre_stress(model.time())]);
        }
        let Some(set) = model.joints.as_ref() else {
            return Ok(Next::Continue);
        };
        let new = &set.events()[self.seen..];
        self.seen += new.len();
        let near_centre = new.iter().any(|e| {
            let JointFrame { centroid: c, .. } =
                kinematics(&set.joints()[e.joint as usize], &model.state.reference);
            (c[0] * c[0] + c[1] * c[1]).sqrt() < 0.1 * self.diameter
        });
        if near_centre {
            self.cracked_at = Some(model.time());
            return Ok(Next::Stop);
        }
        Ok(Next::Continue)
    }

    fn finish(&mut self, _: &Model, out: &mut Outcome) -> Result<()> {
        let ft = self.ft;
        let t_end = self.load.last().map_or(0.0, |p| p[0]);
        out.curves.push(Curve {
            name: "centre stress of the applied load until the splitting crack, against the tensile strength".into(),
            x_label: "t (s)".into(),
            y_label: "Hondros centre tension (Pa)".into(),
            numeric: std::mem::take(&mut self.load),
            exact: vec![[0.0, ft], [t_end, ft]],
        });
        match self.cracked_at {
            Some(t) => {
                out.put("peak_rel", (self.centre_stress(t) - ft).abs() / ft);
                out.put("centre_miss", 0.0);
            }
            // no splitting crack within the run
            None => {
                out.put("peak_rel", f64::INFINITY);
                out.put("centre_miss", 1.0);
            }
        }
        Ok(())
    }
}

/// A pre-broken interface under a normal pressure, sheared along x: the mean shear traction on
/// the held block over the last 30 % of the run against σ_n tan φ_r, σ_n the normal stress the
/// interface actually carries.
pub struct ShearSlide {
    name: String,
    held: String,
    normal_stress: f64,
    /// tan φ_r.
    friction: f64,
    /// (constraint of `held`, the interface's area) once the model is built.
    setup: Option<(usize, f64)>,
    /// (τ, σ) per step.
    tau: Vec<(f64, f64)>,
}

impl ShearSlide {
    pub fn new(name: &str, scene: &Scene, held: &str, normal_stress: f64) -> Result<Self> {
        let phi = scene
            .joints
            .as_ref()
            .context("joints")?
            .law
            .residual_friction
            .0
            .to_radians();
        Ok(Self {
            name: name.into(),
            held: held.into(),
            normal_stress,
            friction: phi.tan(),
            setup: None,
            tau: Vec::new(),
        })
    }
}

impl Measure for ShearSlide {
    fn budget(&mut self, planned: u64) -> u64 {
        self.tau = Vec::with_capacity(planned as usize);
        planned
    }

    fn start(&mut self, model: &mut Model, _: usize) -> Result<()> {
        let c = constraint_of(&self.name, model, &self.held)?;
        let set = model.joints.as_ref().context("joints")?;
        let area: f64 = set
            .joints()
            .iter()
            .map(|j| kinematics(j, &model.state.reference).area)
            .sum();
        self.setup = Some((c, area));
        Ok(())
    }

    fn sample(&mut self, model: &Model, _: u64) -> Result<Next> {
        let (c, area) = self.setup.context("started")?;
        // the held block is rigid: its nodal forces are the joints' alone
        let held = &model.integrator.constraints[c].nodes;
        let fx: f64 = held.iter().map(|&i| model.state.force[i as usize][0]).sum();
        let fz: f64 = held.iter().map(|&i| model.state.force[i as usize][2]).sum();
        self.tau.push((fx / area, -fz / area));
        Ok(Next::Continue)
    }

    fn finish(&mut self, _: &Model, out: &mut Outcome) -> Result<()> {
        // steady sliding over the last 30 % of the run (the slab rocks by a few % about the
        // applied `normal_stress`)
        let tail = &self.tau[self.tau.len() * 7 / 10..];
        let mean_tau = tail.iter().map(|t| t.0).sum::<f64>() / tail.len() as f64;
        let mean_sigma = tail.iter().map(|t| t.1).sum::<f64>() / tail.len() as f64;
        let applied = self.normal_stress;
        if (mean_sigma - applied).abs() > 0.05 * applied {
            bail!(
                "{}: the interface carries {mean_sigma:.4e} Pa, not the applied {applied:.4e} Pa",
                self.name
            );
        }
        let expect = mean_sigma * self.friction;
        out.put("slip_onset_rel", (mean_tau - expect).abs() / expect);
        Ok(())
    }
}

/// Number of fragments: tetrahedra connected through unbroken joints or shared nodes.
fn fragments(model: &Model) -> usize {
    let piece = pieces(model);
    (0..piece.len()).filter(|&t| piece[t] == t).count()
}

/// The fragment of each tetrahedron (pieces connected through unbroken joints or shared nodes),
/// named by one of its tetrahedra.
pub(super) fn pieces(model: &Model) -> Vec<usize> {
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
    (0..n).map(|i| find(&mut parent, i)).collect()
}
