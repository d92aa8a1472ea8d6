//! Checks of the matrix seepage, alone and Biot-coupled: a 1D column, Thiem's well, an
//! anisotropic point source, Terzaghi's and Mandel's consolidation.

use anyhow::{Context, Result};
use hfdem::analytic as exact;
use hfdem::coupling::Model;
use hfdem::scene::{Scene, SeepageBoundary, SeepageSpec};

use super::{biot_storage, constraint, pressure_l2_rel, profile, vertex_values};
use crate::report::Curve;
use crate::verify::runner::{Measure, Next, Outcome};

fn seepage_of<'a>(scene: &'a Scene, what: &str) -> Result<&'a SeepageSpec> {
    scene
        .seepage
        .as_ref()
        .with_context(|| format!("{what} needs seepage"))
}

/// The matrix pore pressure of a model, one value per vertex.
fn pore_pressure(model: &Model) -> Result<&[f64]> {
    Ok(&model
        .seepage
        .as_ref()
        .context("seepage module")?
        .solver
        .pressure)
}

/// Transient seepage in a column 0 ≤ x ≤ `length` from a pressure step at x = 0 (no flow at the
/// far end): the L2 pressure error at the end time against the series solution.
pub struct Column {
    length: f64,
    /// Diffusivity k / (μ S) (m²/s) and the step p₀ (Pa).
    c: f64,
    p0: f64,
}

impl Column {
    pub fn new(scene: &Scene, length: f64) -> Result<Self> {
        let sp = seepage_of(scene, "seep case")?;
        let (_, storage) = biot_storage(sp);
        let c = sp.media[0].permeability[0] / (sp.fluid.viscosity.0 * storage);
        let p0 = sp
            .boundary
            .iter()
            .find_map(|b| match b {
                SeepageBoundary::Pressure { value, .. } => Some(*value),
                _ => None,
            })
            .context("seep case needs a pressure boundary")?;
        Ok(Self { length, c, p0 })
    }
}

impl Measure for Column {
    fn finish(&mut self, model: &Model, out: &mut Outcome) -> Result<()> {
        let (length, c, p0) = (self.length, self.c, self.p0);
        let p = pore_pressure(model)?;
        let t = model.time();
        let v = &model.mesh.vertices;
        let err = pressure_l2_rel(v, p, 0.0, |x| exact::seepage_column(x[0], t, length, c, p0));
        out.curves.push(profile(
            &format!("pressure along the column at t = {t:.3e} s"),
            "x (m)",
            "p (Pa)",
            vertex_values(v, p, |x| x[0]),
            (0.0, length),
            |x| exact::seepage_column(x, t, length, c, p0),
        ));
        out.put("pressure_l2_rel", err);
        let s = model.seepage.as_ref().context("seepage module")?;
        out.put("mass_balance_rel", s.solver.balance().relative_error());
        Ok(())
    }
}

/// Steady radial flow between a borehole held at p_w and an outer boundary held at p_o: the L2
/// pressure error against Thiem's profile.
pub struct Thiem {
    /// (well, outer) radii (m) and pressures (Pa).
    radii: (f64, f64),
    pressures: (f64, f64),
}

impl Thiem {
    pub fn new(
        name: &str,
        scene: &Scene,
        (well, outer): (&str, &str),
        radii: (f64, f64),
    ) -> Result<Self> {
        let sp = seepage_of(scene, "thiem")?;
        let held = |on: &str| {
            sp.boundary.iter().find_map(|b| match b {
                SeepageBoundary::Pressure { on: o, value, .. } if o == on => Some(*value),
                _ => None,
            })
        };
        let pw = held(well).with_context(|| format!("{name}: no pressure on {well:?}"))?;
        let po = held(outer).with_context(|| format!("{name}: no pressure on {outer:?}"))?;
        Ok(Self {
            radii,
            pressures: (pw, po),
        })
    }
}

impl Measure for Thiem {
    fn finish(&mut self, model: &Model, out: &mut Outcome) -> Result<()> {
        let ((rw, ro), (pw, po)) = (self.radii, self.pressures);
        let p = pore_pressure(model)?;
        let v = &model.mesh.vertices;
        let err = pressure_l2_rel(v, p, po, |x| {
            let r = (x[0] * x[0] + x[1] * x[1]).sqrt();
            exact::thiem_pressure(r, rw, ro, pw, po)
        });
        out.curves.push(profile(
            "steady pressure around the well",
            "r (m)",
            "p (Pa)",
            vertex_values(v, p, |x| x[0].hypot(x[1])),
            (rw, ro),
            |r| exact::thiem_pressure(r, rw, ro, pw, po),
        ));
        out.put("pressure_l2_rel", err);
        Ok(())
    }
}

/// Steady flow around a small spherical cavity at the centre of a box, its wall and the box's
/// faces held at the closed form of a point source of `rate` (m³/s) in the anisotropic medium:
/// the L2 pressure error over the vertices.
pub struct Aniso {
    rate: f64,
    viscosity: f64,
    /// The permeability tensor and the box's centre, once the model is built.
    k: [[f64; 3]; 3],
    centre: [f64; 3],
}

impl Aniso {
    pub fn new(scene: &Scene, rate: f64) -> Result<Self> {
        let sp = seepage_of(scene, "aniso")?;
        Ok(Self {
            rate,
            viscosity: sp.fluid.viscosity.0,
            k: [[0.0; 3]; 3],
            centre: [0.0; 3],
        })
    }

    fn exact(&self, x: &[f64; 3]) -> f64 {
        let rel = std::array::from_fn(|i| x[i] - self.centre[i]);
        exact::anisotropic_point_source(rel, self.k, self.viscosity, self.rate)
    }
}

impl Measure for Aniso {
    fn start(&mut self, model: &mut Model, _: usize) -> Result<()> {
        let (lo, hi) = model.mesh.bounding_box();
        self.centre = std::array::from_fn(|i| 0.5 * (lo[i] + hi[i]));
        let s = model.seepage.as_mut().context("seepage module")?;
        let kv = s.config.media[0].permeability;
        self.k = [
            [kv[0], kv[5], kv[4]],
            [kv[5], kv[1], kv[3]],
            [kv[4], kv[3], kv[2]],
        ];
        // the cavity wall and the outer faces held at the closed form (the test's data)
        let mut held = vec![false; model.mesh.vertices.len()];
        for (_, verts, _, _) in &s.config.pressure {
            for &v in verts {
                held[v as usize] = true;
            }
        }
        for (v, x) in model.mesh.vertices.iter().enumerate() {
            if held[v] {
                s.solver.set_pressure_boundary(&[v as u32], self.exact(x));
            }
        }
        // the scene's placeholder values must not come back at each step
        s.config.pressure.clear();
        Ok(())
    }

    fn finish(&mut self, model: &Model, out: &mut Outcome) -> Result<()> {
        let p = pore_pressure(model)?;
        let err = pressure_l2_rel(&model.mesh.vertices, p, 0.0, |x| self.exact(x));
        out.put("pressure_l2_rel", err);
        Ok(())
    }
}

/// Observation times (s) counted from the middle of a load ramp: a mark is due once the model's
/// time reaches it.
struct Marks {
    times: Vec<f64>,
    /// Half the ramp (s): mark `t` is due at model time `t + offset`.
    offset: f64,
    next: usize,
}

impl Marks {
    /// The marks of `times` (at least one: a check without one would measure nothing).
    fn new(what: &str, times: &[f64], ramp: f64) -> Result<Self> {
        if times.is_empty() {
            anyhow::bail!("{what}: `times` is empty, so nothing would be measured");
        }
        Ok(Self {
            times: times.to_vec(),
            offset: 0.5 * ramp,
            next: 0,
        })
    }

    /// Whether the next mark is due at `time` (and takes it).
    fn take(&mut self, time: f64) -> bool {
        let due = self
            .times
            .get(self.next)
            .is_some_and(|&t| time >= t + self.offset);
        self.next += usize::from(due);
        due
    }

    fn done(&self) -> bool {
        self.next >= self.times.len()
    }

    /// Step until the last mark: no bound from the scene's end time.
    fn budget(&self) -> u64 {
        if self.done() { 0 } else { u64::MAX }
    }
}

/// Terzaghi consolidation of a column under `load` (Pa) on `top` (drained, z = H; the base
/// impermeable and fixed): the worst L2 pore-pressure error and settlement error over the marks.
pub struct Terzaghi {
    top: String,
    load: f64,
    marks: Marks,
    /// Biot α, the initial pressure p₀, the consolidation coefficient c_v and the oedometric
    /// modulus.
    alpha: f64,
    p0: f64,
    cv: f64,
    kv: f64,
    /// The top's height and the column's, and the top's nodes, once the model is built.
    top_z: f64,
    height: f64,
    top_nodes: Vec<u32>,
    worst_p: f64,
    worst_s: f64,
    curves: Vec<Curve>,
}

impl Terzaghi {
    pub fn new(scene: &Scene, top: &str, load: f64, ramp: f64, times: &[f64]) -> Result<Self> {
        let sp = seepage_of(scene, "terzaghi")?;
        let (alpha, storage) = biot_storage(sp);
        let mat = &scene.materials[0];
        let (lame_l, lame_g) = exact::lame(mat.young.0, mat.poisson.0);
        let kv = lame_l + 2.0 * lame_g;
        let p0 = alpha * load / (alpha * alpha + storage * kv);
        let cv = sp.media[0].permeability[0] * kv
            / (sp.fluid.viscosity.0 * (alpha * alpha + storage * kv));
        Ok(Self {
            top: top.into(),
            load,
            marks: Marks::new("terzaghi", times, ramp)?,
            alpha,
            p0,
            cv,
            kv,
            top_z: 0.0,
            height: 0.0,
            top_nodes: Vec::new(),
            worst_p: 0.0,
            worst_s: 0.0,
            curves: Vec::new(),
        })
    }

    fn observe(&mut self, model: &Model) -> Result<()> {
        while self.marks.take(model.time()) {
            let t = model.time() - self.marks.offset;
            let (zt, h, cv, p0) = (self.top_z, self.height, self.cv, self.p0);
            let p = pore_pressure(model)?;
            let v = &model.mesh.vertices;
            let err = pressure_l2_rel(v, p, 0.0, |x| {
                exact::terzaghi_pressure(zt - x[2], t, h, cv, p0)
            });
            self.worst_p = self.worst_p.max(err);
            let curve = profile(
                &format!("pore pressure against depth at t = {t:.3e} s"),
                "depth below the drained top (m)",
                "p (Pa)",
                vertex_values(v, p, |x| zt - x[2]),
                (0.0, h),
                |z| exact::terzaghi_pressure(z, t, h, cv, p0),
            );
            self.curves.push(curve);
            let pm = exact::terzaghi_mean_pressure(t, h, cv, p0);
            let settle_exact = -(self.load - self.alpha * pm) * h / self.kv;
            let settle = self
                .top_nodes
                .iter()
                .map(|&i| model.state.displacement(i as usize)[2])
                .sum::<f64>()
                / self.top_nodes.len() as f64;
            self.worst_s = self
                .worst_s
                .max((settle - settle_exact).abs() / settle_exact.abs());
        }
        Ok(())
    }
}

impl Measure for Terzaghi {
    fn budget(&mut self, _: u64) -> u64 {
        self.marks.budget()
    }

    fn start(&mut self, model: &mut Model, _: usize) -> Result<()> {
        let (lo, hi) = model.mesh.bounding_box();
        (self.top_z, self.height) = (hi[2], hi[2] - lo[2]);
        let h = self.height;
        // the loaded top: the nodes of its constraint, else those at the top's height
        self.top_nodes = match constraint(model, &self.top) {
            Some(c) => model.integrator.constraints[c].nodes.clone(),
            None => (0..model.state.len() as u32)
                .filter(|&i| (model.state.reference[i as usize][2] - hi[2]).abs() < 1e-9 * h)
                .collect(),
        };
        self.observe(model)
    }

    fn sample(&mut self, model: &Model, _: u64) -> Result<Next> {
        self.observe(model)?;
        Ok(if self.marks.done() {
            Next::Stop
        } else {
            Next::Continue
        })
    }

    fn finish(&mut self, _: &Model, out: &mut Outcome) -> Result<()> {
        out.curves.append(&mut self.curves);
        out.put("pressure_l2_rel", self.worst_p);
        out.put("settlement_rel", self.worst_s);
        Ok(())
    }
}

/// Mandel's problem on a quarter specimen (x from the centre to the drained edge at `a`) under
/// a force per unit length through a rigid platen: the worst L2 pore-pressure error over the
/// marks, and whether the centre's pressure first rises above p₀ (the Mandel–Cryer effect).
pub struct Mandel {
    mandel: exact::Mandel,
    marks: Marks,
    /// The vertex nearest the specimen's centre, once the model is built.
    centre: usize,
    cryer: Option<bool>,
    worst: f64,
}

impl Mandel {
    pub fn new(scene: &Scene, a: f64, force: f64, ramp: f64, times: &[f64]) -> Result<Self> {
        let sp = seepage_of(scene, "mandel")?;
        let (alpha, storage) = biot_storage(sp);
        let mat = &scene.materials[0];
        let (lam, g) = exact::lame(mat.young.0, mat.poisson.0);
        let kd = lam + 2.0 * g / 3.0;
        let mobility = sp.media[0].permeability[0] / sp.fluid.viscosity.0;
        let (b, nu, nu_u, c) = exact::mandel_constants(kd, g, alpha, 1.0 / storage, mobility);
        Ok(Self {
            mandel: exact::Mandel {
                a,
                force,
                b,
                nu_u,
                c,
                roots: exact::mandel_roots(nu, nu_u, 400),
            },
            marks: Marks::new("mandel", times, ramp)?,
            centre: 0,
            cryer: None,
            worst: 0.0,
        })
    }

    fn observe(&mut self, model: &Model) -> Result<()> {
        let p0 = self.mandel.initial_pressure();
        while self.marks.take(model.time()) {
            let t = model.time() - self.marks.offset;
            let p = pore_pressure(model)?;
            let err = pressure_l2_rel(&model.mesh.vertices, p, 0.0, |x| {
                self.mandel.pressure(x[0], t)
            });
            self.worst = self.worst.max(err);
            // the Mandel–Cryer effect: at the first mark the centre is above p₀
            self.cryer.get_or_insert(p[self.centre] > p0);
        }
        Ok(())
    }
}

impl Measure for Mandel {
    fn budget(&mut self, _: u64) -> u64 {
        self.marks.budget()
    }

    fn start(&mut self, model: &mut Model, _: usize) -> Result<()> {
        let v = &model.mesh.vertices;
        self.centre = (0..v.len())
            .min_by(|&i, &j| {
                let d = |k: usize| v[k][0].powi(2) + v[k][2].powi(2);
                d(i).total_cmp(&d(j))
            })
            .context("empty mesh")?;
        self.observe(model)
    }

    fn sample(&mut self, model: &Model, _: u64) -> Result<Next> {
        self.observe(model)?;
        Ok(if self.marks.done() {
            Next::Stop
        } else {
            Next::Continue
        })
    }

    fn finish(&mut self, _: &Model, out: &mut Outcome) -> Result<()> {
        out.put("pressure_l2_rel", self.worst);
        out.put(
            "cryer_miss",
            if self.cryer == Some(true) { 0.0 } else { 1.0 },
        );
        Ok(())
    }
}
