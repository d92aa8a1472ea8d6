//! Checks of hydraulic fracturing: a borehole's breakdown, a fracture meeting a frictional
//! interface, and a fracture's growth against the propagation vertices.

use anyhow::{Context, Result, bail};
use hfdem::analytic::{self as exact, FractureVertex};
use hfdem::coupling::Model;
use hfdem::joint::{JointFrame, kinematics};
use hfdem::scene::{InjectionSpec, Scene, SiteSpec, SolidMode};

use super::joints::pieces;
use super::{fluid_balance_rel, profile};
use crate::verify::case::{Geometry, Regime};
use crate::verify::runner::{Measure, Next, Outcome};

/// The first in-situ stress of a scene (Pa, tension positive: xx, yy, zz, yz, xz, xy).
fn in_situ(scene: &Scene, what: &str) -> Result<[f64; 6]> {
    Ok(scene
        .in_situ
        .first()
        .with_context(|| format!("{what} needs an in-situ stress"))?
        .stress)
}

/// The borehole's breakdown once a joint has broken: the peak after which the injection
/// pressure first falls by this fraction (a fall before any break, the start's transient, does
/// not count). A fracture that then stops at the edge of the jointed zone lets the pressure
/// rise again above it; without such a fall (stable growth) the breakdown is the largest
/// pressure of the run, reported as `peak_pressure` in any case.
const FALL: f64 = 0.05;

/// Breakdown of a vertical borehole (its wall the surface the first injection names) under
/// σ_h = −σ_xx and σ_H = −σ_yy: the peak injection pressure against Hubbert–Willis, P_b = 3σ_h
/// − σ_H + T (T the joints' f_t), or Haimson–Fairhurst where the matrix is Biot-coupled; the
/// pressure at the first break and where that joint lies (depth behind the wall, azimuth from
/// σ_H); the orientation of the broken joints (the angle between the σ_h axis and the
/// principal direction of Σ A n⊗n over them; 0 when the fracture runs along σ_H).
pub struct Breakdown {
    name: String,
    /// The injection's surface: the borehole's wall.
    wall: String,
    hubbert_willis: f64,
    /// Haimson–Fairhurst where the rock is permeable and coupled.
    haimson_fairhurst: Option<f64>,
    /// The borehole's axis (x₀, y₀) and radius, once the model is built.
    axis: [f64; 2],
    radius: f64,
    /// Per mesh vertex, whether it lies on the wall.
    on_wall: Vec<bool>,
    every: u64,
    peak: f64,
    peak_t: f64,
    fell: bool,
    largest: f64,
    /// The injection pressure when the first joint broke.
    initiation: Option<f64>,
    /// (t, injection pressure), sampled.
    series: Vec<[f64; 2]>,
}

impl Breakdown {
    pub fn new(name: &str, scene: &Scene) -> Result<Self> {
        let st = in_situ(scene, "breakdown")?;
        let (sigma_h, sigma_hh) = (-st[0], -st[1]);
        let t = scene
            .joints
            .as_ref()
            .context("breakdown needs joints")?
            .law
            .tensile_strength
            .0;
        let wall = match scene
            .fracture_flow
            .as_ref()
            .and_then(|f| f.injection.first())
        {
            Some(InjectionSpec {
                at: SiteSpec::Surface(s),
                ..
            }) => s.clone(),
            _ => bail!("{name}: the breakdown's injection must be at the borehole's Surface"),
        };
        // a coupled permeable rock: the wall leaks into the matrix, Haimson–Fairhurst
        let haimson_fairhurst = scene
            .seepage
            .as_ref()
            .filter(|s| s.solid == SolidMode::Coupled)
            .map(|sp| {
                let alpha = sp.media.first().and_then(|m| m.biot).map_or(1.0, |b| b.0);
                let nu = scene.materials[0].poisson.0;
                exact::haimson_fairhurst(sigma_h, sigma_hh, t, sp.initial_pressure, alpha, nu)
            });
        Ok(Self {
            name: name.into(),
            wall,
            hubbert_willis: exact::hubbert_willis(sigma_h, sigma_hh, t),
            haimson_fairhurst,
            axis: [0.0; 2],
            radius: 0.0,
            on_wall: Vec::new(),
            every: 1,
            peak: f64::NEG_INFINITY,
            peak_t: 0.0,
            fell: false,
            largest: f64::NEG_INFINITY,
            initiation: None,
            series: Vec::new(),
        })
    }

    fn closed_form(&self) -> f64 {
        self.haimson_fairhurst.unwrap_or(self.hubbert_willis)
    }

    /// The distance of `c` from the borehole's axis.
    fn off_axis(&self, c: [f64; 3]) -> f64 {
        (c[0] - self.axis[0]).hypot(c[1] - self.axis[1])
    }

    /// The pressure at the first break, and where that joint lies.
    fn initiation(&self, model: &Model, out: &mut Outcome) -> Result<()> {
        let Some(p) = self.initiation else {
            return Ok(());
        };
        // where the fracture grows stably after it initiates, the peak is above this
        out.put("initiation_pressure", p);
        out.put("initiation_rel", (p / self.closed_form() - 1.0).abs());
        // its depth behind the wall (m) and its azimuth from the σ_H axis (y), in [0°, 90°]
        let joints = model.joints.as_ref().context("joints")?;
        if let Some(first) = joints.events().first() {
            let c = first.centroid;
            out.put("initiation_depth", self.off_axis(c) - self.radius);
            let azimuth = (c[0] - self.axis[0])
                .abs()
                .atan2((c[1] - self.axis[1]).abs());
            out.put("initiation_azimuth_deg", azimuth.to_degrees());
        }
        Ok(())
    }
}

impl Measure for Breakdown {
    fn budget(&mut self, planned: u64) -> u64 {
        self.every = (planned / 200).max(1);
        planned
    }

    fn start(&mut self, model: &mut Model, _: usize) -> Result<()> {
        // the axis: the mean of the wall's vertices; the radius: their mean distance from it
        let wall = model
            .mesh
            .surface_index(&self.wall)
            .map(|i| model.mesh.surface_vertices(i))
            .with_context(|| format!("{}: no surface `{}` in the mesh", self.name, self.wall))?;
        let n = wall.len() as f64;
        let (x0, y0) = wall.iter().fold((0.0, 0.0), |(x, y), &v| {
            let p = model.mesh.vertices[v as usize];
            (x + p[0] / n, y + p[1] / n)
        });
        self.axis = [x0, y0];
        self.radius = wall
            .iter()
            .map(|&v| self.off_axis(model.mesh.vertices[v as usize]) / n)
            .sum::<f64>();
        self.on_wall = vec![false; model.mesh.vertices.len()];
        for &v in &wall {
            self.on_wall[v as usize] = true;
        }
        Ok(())
    }

    fn sample(&mut self, model: &Model, step: u64) -> Result<Next> {
        let p = model
            .fracture
            .as_ref()
            .context("fracture module")?
            .injection_pressure();
        self.largest = self.largest.max(p);
        if !self.fell {
            if p > self.peak {
                (self.peak, self.peak_t) = (p, model.time());
            } else if self.initiation.is_some() && p < (1.0 - FALL) * self.peak {
                self.fell = true;
            }
        }
        if self.initiation.is_none()
            && model
                .joints
                .as_ref()
                .is_some_and(|j| !j.events().is_empty())
        {
            self.initiation = Some(p);
        }
        if step.is_multiple_of(self.every) {
            self.series.push([model.time(), p]);
        }
        Ok(Next::Continue)
    }

    fn finish(&mut self, model: &Model, out: &mut Outcome) -> Result<()> {
        // the orientation tensor of the broken joints in the borehole's cross-section
        let joints = model.joints.as_ref().context("joints")?;
        let (mut nxx, mut nyy, mut nxy, mut area) = (0.0, 0.0, 0.0, 0.0);
        for (j, jt) in joints.joints().iter().enumerate() {
            if joints.broken()[j] && !joints.is_pre_existing(j) {
                let JointFrame {
                    normal: n, area: a, ..
                } = kinematics(jt, &model.state.position);
                nxx += a * n[0] * n[0];
                nyy += a * n[1] * n[1];
                nxy += a * n[0] * n[1];
                area += a;
            }
        }
        // principal direction of [[nxx, nxy], [nxy, nyy]] with the larger eigenvalue
        let angle = 0.5 * (2.0 * nxy).atan2(nxx - nyy);
        let closed_form = self.closed_form();
        if let Some(hf) = self.haimson_fairhurst {
            out.put("haimson_fairhurst", hf);
        }
        out.put("breakdown_rel", (self.peak / closed_form - 1.0).abs());
        out.put("breakdown_pressure", self.peak);
        out.put("hubbert_willis", self.hubbert_willis);
        out.put("breakdown_time", self.peak_t);
        out.put("peak_pressure", self.largest);
        out.put("pressure_fell", if self.fell { 1.0 } else { 0.0 });
        self.initiation(model, out)?;
        out.put("mass_balance_rel", fluid_balance_rel(model));
        out.put("broken_area", area);
        if area > 0.0 {
            out.put("normal_angle_deg", angle.to_degrees().abs());
        }
        // whether the wall stayed whole: the pieces the broken joints cut the body into (one while
        // the fracture's wings end inside the rock), the tetrahedra outside the largest and
        // those of them at the wall (a vertex on it), and the broken points whose faces slid or
        // turned off their pairing (fragments on the move)
        let piece = pieces(model);
        let mut size = vec![0usize; piece.len()];
        for &p in &piece {
            size[p] += 1;
        }
        let body = (0..size.len()).max_by_key(|&p| size[p]).unwrap_or(0);
        let on_wall = |t: usize| model.mesh.tets[t].iter().any(|&v| self.on_wall[v as usize]);
        let detached = (0..piece.len()).filter(|&t| piece[t] != body);
        out.put("pieces", size.iter().filter(|&&s| s > 0).count() as f64);
        out.put("detached_tets", detached.clone().count() as f64);
        out.put(
            "wall_detached_tets",
            detached.filter(|&t| on_wall(t)).count() as f64,
        );
        out.put("released_points", joints.released_count() as f64);
        out.curves.push(profile(
            if self.haimson_fairhurst.is_some() {
                "injection pressure against Haimson–Fairhurst's breakdown pressure"
            } else {
                "injection pressure against Hubbert–Willis's breakdown pressure"
            },
            "t (s)",
            "p (Pa)",
            std::mem::take(&mut self.series),
            (0.0, model.time()),
            |_| closed_form,
        ));
        Ok(())
    }
}

/// A hydraulic fracture on z = 0 growing along x into a pre-existing frictional interface on
/// the plane x = `interface_x`: whether it crosses (a joint on z = 0 more than `beyond` m past
/// the interface breaks) against the Renshaw–Pollard criterion.
pub struct Crossing {
    interface_x: f64,
    beyond: f64,
    /// −σ_xx / (T₀ − σ_zz) and the criterion's threshold.
    ratio: f64,
    threshold: f64,
}

impl Crossing {
    pub fn new(scene: &Scene, interface_x: f64, beyond: f64) -> Result<Self> {
        let st = in_situ(scene, "crossing")?;
        // T₀ and μ are the scene's `law`: the rock beyond the interface and the interface (a
        // region law may give the approaching path its own)
        let law = &scene.joints.as_ref().context("crossing needs joints")?.law;
        let (sigma_hh, sigma_h, t0) = (-st[0], -st[2], law.tensile_strength.0);
        let mu = law.residual_friction.0.to_radians().tan();
        // Renshaw & Pollard 1995 (Int. J. Rock Mech. 32:237): an orthogonal frictional
        // interface is crossed when −σ_xx/(T₀ − σ_zz) > (0.35 + 0.35/μ)/1.06 (tension positive)
        Ok(Self {
            interface_x,
            beyond,
            ratio: sigma_hh / (t0 + sigma_h),
            threshold: (0.35 + 0.35 / mu) / 1.06,
        })
    }
}

impl Measure for Crossing {
    fn finish(&mut self, model: &Model, out: &mut Outcome) -> Result<()> {
        let joints = model.joints.as_ref().context("joints")?;
        let (mut crossed, mut reach) = (false, f64::NEG_INFINITY);
        for (j, jt) in joints.joints().iter().enumerate() {
            if joints.broken()[j] && !joints.is_pre_existing(j) {
                let JointFrame {
                    normal: n,
                    centroid: c,
                    ..
                } = kinematics(jt, &model.state.position);
                // the fracture plane's joints (normal along z)
                if n[2].abs() > 0.9 {
                    reach = reach.max(c[0]);
                    crossed |= c[0] > self.interface_x + self.beyond;
                }
            }
        }
        let predicted = self.ratio > self.threshold;
        out.put("stress_ratio_over_threshold", self.ratio / self.threshold);
        out.put("crossed", f64::from(u8::from(crossed)));
        out.put("predicted", f64::from(u8::from(predicted)));
        out.put("disagreement", f64::from(u8::from(crossed != predicted)));
        out.put("reach", reach);
        out.put("mass_balance_rel", fluid_balance_rel(model));
        Ok(())
    }
}

/// A hydraulic fracture on the plane z = 0 driven by the scene's first injection (rate
/// control), against the vertex solution of its regime: the K-vertex (toughness, K' from
/// G_I = K_Ic²/E') or the M-vertex (viscosity, μ' = 12μ; radial only).
///
/// The fracture is measured from the joint points (each a third of its joint's area): the broken
/// area (D = 1) and the process zone's front (D > 0) give a broken size and a front size (KGD:
/// area / thickness; radial: the radius of the quarter disc of that area); the size compared is
/// the middle of the process zone between them (the tip of the equivalent LEFM crack lies inside
/// the cohesive zone); both ends and the zone's length relative to the size are reported. The
/// opening is that of the joint points at the mesh vertex nearest the injection point; the net
/// pressure the injection pressure less the normal in-situ stress on the plane, as its mean over
/// the interval since the previous sample against the closed form's mean over the same interval
/// (the density-scaled solid rings about the quasi-static state the closed form describes, and
/// the stiff fluid passes the ringing to the pressure: an instantaneous sample reads a phase of
/// it; the worst instantaneous error is reported beside). The worst errors are over the samples
/// of the second half of the injection.
pub struct HydraulicFracture {
    geometry: Geometry,
    regime: Regime,
    /// The end of the injection (s), the samples to take over it.
    end: f64,
    total: usize,
    /// E', K', μ', the rate of the whole fracture Q and the normal stress on the plane σ₀.
    ep: f64,
    kp: f64,
    mu_prime: f64,
    q: f64,
    sigma0: f64,
    /// The vertex nearest the injection point, once the model is built.
    well: u32,
    next: usize,
    /// (t, [broken size, front size, opening at the well, net pressure, its mean since the
    /// previous sample, the previous sample's time]).
    series: Vec<(f64, [f64; 6])>,
    /// The time and the injection's pressure integral at the last sample.
    mark: [f64; 2],
}

impl HydraulicFracture {
    pub fn new(
        name: &str,
        scene: &Scene,
        geometry: Geometry,
        regime: Regime,
        samples: usize,
    ) -> Result<Self> {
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
        let SiteSpec::Point(_) = inj.at else {
            bail!("{name}: the injection must be at a Point");
        };
        if let (Geometry::Kgd { .. }, Regime::Viscosity) = (geometry, regime) {
            bail!("{name}: the viscosity regime is implemented for the radial geometry only");
        }
        let law = &scene.joints.as_ref().context("joints")?.law;
        let mat = &scene.materials[0];
        let ep = exact::plane_strain_modulus(mat.young.0, mat.poisson.0);
        let k_ic = (law.g_i.0 * ep).sqrt();
        let viscosity = ff
            .fluid
            .as_ref()
            .or(scene.seepage.as_ref().map(|s| &s.fluid))
            .context("a hydraulic fracture needs a fluid")?
            .viscosity
            .0;
        Ok(Self {
            geometry,
            regime,
            end: scene.time.end.context("the case needs time.end")?.0,
            total: samples.max(1) * 2,
            ep,
            kp: exact::toughness_scale(k_ic),
            mu_prime: 12.0 * viscosity,
            q: match geometry {
                Geometry::Kgd { thickness } => 2.0 * rate / thickness,
                Geometry::Radial => 4.0 * rate,
            },
            sigma0: scene.in_situ.first().map_or(0.0, |s| -s.stress[2]),
            well: 0,
            next: 1,
            series: Vec::new(),
            mark: [0.0; 2],
        })
    }

    /// The closed form at time `t`.
    fn vertex(&self, t: f64) -> FractureVertex {
        let (ep, kp, q) = (self.ep, self.kp, self.q);
        match (self.geometry, self.regime) {
            (Geometry::Kgd { .. }, Regime::Toughness) => exact::kgd_k_vertex(ep, kp, q, t),
            (Geometry::Radial, Regime::Toughness) => exact::radial_k_vertex(ep, kp, q, t),
            // (KGD with viscosity is refused by `new`)
            (_, Regime::Viscosity) => exact::radial_m_vertex(ep, self.mu_prime, q, t),
        }
    }

    /// The size of a fracture of `area` (KGD: its length; radial: its radius).
    fn size_of(&self, area: f64) -> f64 {
        match self.geometry {
            Geometry::Kgd { thickness } => area / thickness,
            Geometry::Radial => (4.0 * area / std::f64::consts::PI).sqrt(),
        }
    }

    /// One sample: (broken size, front size, opening at the well, net pressure, its mean since
    /// the last sample, the last sample's time), from the model's own measures
    /// (`Model::fracture_extent` and the injection's pressure integral, written in series.csv).
    fn measure(&mut self, model: &Model) -> Result<[f64; 6]> {
        let e = model
            .fracture_extent(Some(self.well))
            .context("a hydraulic fracture needs joints")?;
        let f = model.fracture.as_ref().context("fracture module")?;
        let (t, integral) = (model.time(), f.injection_pressure_integral());
        let [t0, i0] = std::mem::replace(&mut self.mark, [t, integral]);
        Ok([
            self.size_of(e.broken_area),
            self.size_of(e.softened_area),
            e.well_opening,
            f.injection_pressure() - self.sigma0,
            (integral - i0) / (t - t0) - self.sigma0,
            t0,
        ])
    }

    /// The closed form's net pressure averaged over [t0, t1] (Simpson's rule, 16 panels: the
    /// vertex pressure is a power of t, smooth away from t = 0).
    fn mean_net_pressure(&self, t0: f64, t1: f64) -> f64 {
        let n = 16;
        let h = (t1 - t0) / n as f64;
        let p = |i: usize| self.vertex(t0 + h * i as f64).net_pressure;
        let mut sum = p(0) + p(n);
        for i in 1..n {
            sum += if i % 2 == 1 { 4.0 } else { 2.0 } * p(i);
        }
        sum / (3.0 * n as f64)
    }

    /// The signed worst errors over the second half: (middle size, opening, mean net pressure,
    /// broken size, front size, instantaneous net pressure).
    fn worst_errors(&self) -> [f64; 6] {
        let mut worst = [0.0f64; 6];
        for &(t, [b, fr, w, p, mean, t0]) in self
            .series
            .iter()
            .filter(|(t, _)| *t >= 0.5 * self.end - 1e-12)
        {
            let k = self.vertex(t);
            let mid = 0.5 * (b + fr);
            let errs = [
                mid / k.size - 1.0,
                w / k.opening - 1.0,
                mean / self.mean_net_pressure(t0, t) - 1.0,
                b / k.size - 1.0,
                fr / k.size - 1.0,
                p / k.net_pressure - 1.0,
            ];
            for (e, v) in worst.iter_mut().zip(errs) {
                if v.abs() > e.abs() {
                    *e = v;
                }
            }
        }
        worst
    }

    /// The size, opening and net pressure against time, each beside the closed form.
    fn curves(&self, out: &mut Outcome) {
        let label = match self.geometry {
            Geometry::Kgd { .. } => "half-length ℓ (m)",
            Geometry::Radial => "radius R (m)",
        };
        let (lo, end) = (self.end / self.total as f64, self.end);
        let vertex = match self.regime {
            Regime::Toughness => "K-vertex",
            Regime::Viscosity => "M-vertex",
        };
        // each sample as (t, value); the mean pressure at the middle of its interval
        type Pick = fn(f64, &[f64; 6]) -> [f64; 2];
        let curve = |title: &str, y: &str, pick: Pick, of: fn(&FractureVertex) -> f64| {
            profile(
                title,
                "t (s)",
                y,
                self.series.iter().map(|(t, m)| pick(*t, m)).collect(),
                (lo, end),
                |t| of(&self.vertex(t)),
            )
        };
        out.curves.push(curve(
            &format!("fracture size (middle of the process zone) against the {vertex}"),
            label,
            |t, m| [t, 0.5 * (m[0] + m[1])],
            |k| k.size,
        ));
        out.curves.push(curve(
            &format!("opening at the injection point against the {vertex}"),
            "w₀ (m)",
            |t, m| [t, m[2]],
            |k| k.opening,
        ));
        out.curves.push(curve(
            &match self.regime {
                Regime::Toughness => {
                    "net pressure at the injection point (mean over each sample interval) against the K-vertex".into()
                }
                Regime::Viscosity => {
                    "net pressure at the injection point (mean over each sample interval) against the M-vertex's scale E'ε"
                        .to_string()
                }
            },
            "p − σ₀ (Pa)",
            |t, m| [0.5 * (m[5] + t), m[4]],
            |k| k.net_pressure,
        ));
    }
}

impl Measure for HydraulicFracture {
    fn start(&mut self, model: &mut Model, _: usize) -> Result<()> {
        self.well = model
            .well_vertex()
            .context("a hydraulic fracture needs a point injection")?;
        Ok(())
    }

    fn sample(&mut self, model: &Model, _: u64) -> Result<Next> {
        let due = self.end * self.next as f64 / self.total as f64 - 1e-12;
        if self.next <= self.total && model.time() >= due {
            let m = self.measure(model)?;
            self.series.push((model.time(), m));
            self.next += 1;
        }
        Ok(Next::Continue)
    }

    fn finish(&mut self, model: &Model, out: &mut Outcome) -> Result<()> {
        out.put(
            "dimensionless_toughness",
            match self.geometry {
                Geometry::Kgd { .. } => {
                    exact::kgd_dimensionless_toughness(self.ep, self.kp, self.mu_prime, self.q)
                }
                Geometry::Radial => exact::radial_dimensionless_toughness(
                    self.ep,
                    self.kp,
                    self.mu_prime,
                    self.q,
                    self.end,
                ),
            },
        );
        let worst = self.worst_errors();
        let size = match self.geometry {
            Geometry::Kgd { .. } => "half_length",
            Geometry::Radial => "radius",
        };
        out.put(format!("{size}_rel"), worst[0].abs());
        out.put("opening_rel", worst[1].abs());
        match self.regime {
            Regime::Toughness => {
                out.put("pressure_rel", worst[2].abs());
                // what the sample at an instant reads: the mean and the ringing about it
                out.put("pressure_instant_rel", worst[5].abs());
            }
            // the M-vertex's inlet pressure is singular: the net pressure at the well over the
            // scale E'ε at the end is reported, not compared
            Regime::Viscosity => {
                if let Some(&(t, [_, _, _, _, p, _])) = self.series.last() {
                    out.put("net_pressure_over_scale", p / self.vertex(t).net_pressure);
                }
            }
        }
        // signed: where the broken crack and the process zone's front lie against the vertex
        out.put(format!("broken_{size}_err"), worst[3]);
        out.put(format!("front_{size}_err"), worst[4]);
        if let Some(&(t, [b, fr, ..])) = self.series.last() {
            out.put("process_zone_over_size", (fr - b) / self.vertex(t).size);
        }
        out.put("mass_balance_rel", fluid_balance_rel(model));
        self.curves(out);
        Ok(())
    }
}
