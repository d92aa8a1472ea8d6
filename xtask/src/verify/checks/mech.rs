//! Checks of the elastic solid alone: the patch test, a pulse's arrival, uniaxial moduli.

use anyhow::{Context, Result, bail};
use hfdem::coupling::Model;
use hfdem::scene::{AmplitudeSpec, Boundary, Scene, Strain};

use super::{Elastic, constraint};
use crate::verify::runner::{Measure, Next, Outcome};

/// Uniform strain imposed on the boundary: every element's stress against the exact one, and
/// the effective modulus (the volume-mean stress projected on the exact stress).
pub struct Patch {
    elastic: Elastic,
    strain: Strain,
    /// The imposed velocity gradient.
    gradient: [[f64; 3]; 3],
}

impl Patch {
    pub fn new(scene: &Scene) -> Result<Self> {
        let gradient = scene
            .boundary
            .iter()
            .find_map(|b| match b {
                Boundary::Velocity {
                    gradient: Some(g), ..
                } => Some(*g),
                _ => None,
            })
            .context("patch needs a Velocity boundary with a gradient")?;
        Ok(Self {
            elastic: Elastic::of(scene),
            strain: scene.strain,
            gradient,
        })
    }
}

impl Measure for Patch {
    fn finish(&mut self, model: &Model, out: &mut Outcome) -> Result<()> {
        let (g, young, poisson) = (self.gradient, self.elastic.young, self.elastic.poisson);
        // u = s·G·X on the boundary; s from the node farthest from the origin (a boundary
        // corner, prescribed, not solved for)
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
        let s = (0..3).map(|k| u[k] * gx[k]).sum::<f64>() / gx.iter().map(|v| v * v).sum::<f64>();
        let grad: [[f64; 3]; 3] = std::array::from_fn(|i| std::array::from_fn(|j| s * g[i][j]));
        let exact = match self.strain {
            Strain::Small => hfdem::analytic::linear_stress(&grad, young, poisson),
            Strain::GreenLagrange => {
                let f: [[f64; 3]; 3] = std::array::from_fn(|i| {
                    std::array::from_fn(|j| grad[i][j] + if i == j { 1.0 } else { 0.0 })
                });
                hfdem::analytic::svk_cauchy_stress(&f, young, poisson)
            }
        };
        let scale = exact.iter().fold(0.0f64, |a, b| a.max(b.abs()));
        let stress = model.tets.cauchy_stress(&model.state.position);
        let err = stress
            .iter()
            .map(|s| (0..6).map(|k| (s[k] - exact[k]).abs()).fold(0.0, f64::max))
            .fold(0.0, f64::max);
        out.put("stress_max_rel", err / scale);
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
        out.put(
            "modulus_rel",
            (dot(&mean, &exact) / dot(&exact, &exact) - 1.0).abs(),
        );
        Ok(())
    }
}

/// A Hann pulse's arrival at the plane x = `station`: the centroid in time of the mean velocity
/// there, less the input's centroid, against the travel time L/c_p.
pub struct Wave {
    name: String,
    station: f64,
    elastic: Elastic,
    /// The pulse's duration (s).
    duration: f64,
    at: Vec<usize>,
    sum_tv: f64,
    sum_v: f64,
}

impl Wave {
    pub fn new(name: &str, scene: &Scene, station: f64) -> Result<Self> {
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
        Ok(Self {
            name: name.into(),
            station,
            elastic: Elastic::of(scene),
            duration,
            at: Vec::new(),
            sum_tv: 0.0,
            sum_v: 0.0,
        })
    }
}

impl Measure for Wave {
    fn start(&mut self, model: &mut Model, _: usize) -> Result<()> {
        self.at = (0..model.state.len())
            .filter(|&i| (model.state.reference[i][0] - self.station).abs() < 1e-9)
            .collect();
        if self.at.is_empty() {
            bail!(
                "{}: no nodes on the station plane x = {}",
                self.name,
                self.station
            );
        }
        Ok(())
    }

    fn sample(&mut self, model: &Model, _: u64) -> Result<Next> {
        let t_half = model.time() - 0.5 * model.dt();
        let v: f64 = self
            .at
            .iter()
            .map(|&i| model.state.velocity[i][0])
            .sum::<f64>()
            / self.at.len() as f64;
        self.sum_tv += t_half * v;
        self.sum_v += v;
        Ok(Next::Continue)
    }

    fn finish(&mut self, model: &Model, out: &mut Outcome) -> Result<()> {
        let Elastic {
            young,
            poisson,
            density,
        } = self.elastic;
        let (lo, _) = model.mesh.bounding_box();
        let expected =
            (self.station - lo[0]) / hfdem::analytic::p_wave_speed(density, young, poisson);
        let arrival = self.sum_tv / self.sum_v - 0.5 * self.duration;
        out.put("arrival_rel", (arrival - expected).abs() / expected);
        Ok(())
    }
}

/// Uniaxial compression by the platen `top`: E from its reaction over the area and the axial
/// strain, ν from the mean displacement of the free lateral face (`xmax` or `ymax`, its opposite
/// face on a symmetry roller).
pub struct Uniaxial {
    top: String,
    /// 0 for `xmax`, 1 for `ymax`.
    axis: usize,
    elastic: Elastic,
}

impl Uniaxial {
    pub fn new(name: &str, scene: &Scene, top: &str, lateral: &str) -> Result<Self> {
        let axis = match lateral {
            "xmax" => 0,
            "ymax" => 1,
            other => bail!(
                "{name}: `lateral` is the free lateral face, \"xmax\" or \"ymax\", not {other:?}"
            ),
        };
        Ok(Self {
            top: top.into(),
            axis,
            elastic: Elastic::of(scene),
        })
    }
}

impl Measure for Uniaxial {
    fn finish(&mut self, model: &Model, out: &mut Outcome) -> Result<()> {
        let c =
            constraint(model, &self.top).context("uniaxial: no constraint on the top surface")?;
        let (lo, hi) = model.mesh.bounding_box();
        let area = (hi[0] - lo[0]) * (hi[1] - lo[1]);
        let sigma = model.integrator.reactions[c][2] / area;
        let top_nodes = &model.integrator.constraints[c].nodes;
        let uz = top_nodes
            .iter()
            .map(|&i| model.state.displacement(i as usize)[2])
            .sum::<f64>()
            / top_nodes.len() as f64;
        let k = self.axis;
        let width = hi[k] - lo[k];
        let lat: Vec<usize> = (0..model.state.len())
            .filter(|&i| (model.state.reference[i][k] - hi[k]).abs() < 1e-9 * width)
            .collect();
        if lat.is_empty() {
            bail!("uniaxial: no nodes on the lateral face");
        }
        let u = lat
            .iter()
            .map(|&i| model.state.displacement(i)[k])
            .sum::<f64>()
            / lat.len() as f64;
        let (e, nu) = hfdem::analytic::uniaxial_moduli(sigma, uz / (hi[2] - lo[2]), u / width);
        let (young, poisson) = (self.elastic.young, self.elastic.poisson);
        out.put("modulus_rel", (e - young).abs() / young);
        out.put("poisson_rel", (nu - poisson).abs() / poisson);
        Ok(())
    }
}
