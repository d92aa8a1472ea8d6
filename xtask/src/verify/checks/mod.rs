//! The checks, one per kind of case (`case::Check`), by the physics they test, and the pieces
//! of measurement several of them share. [`for_case`] makes the check a case names.

mod contact;
mod fracture;
mod hf;
mod joints;
mod mech;
mod seepage;

#[cfg(test)]
mod tests;

use anyhow::{Context, Result};
use hfdem::coupling::Model;
use hfdem::scene::{FractureBoundary, FractureFlowSpec, PreExistingSpec, Scene, SeepageSpec};

use super::case::Check;
use super::runner::Measure;
use crate::report::Curve;

/// The check `spec` names, for the case `name` on `scene` (its parameters read, and refused
/// with a message, before any model is built).
pub fn for_case(name: &str, spec: &Check, scene: &Scene) -> Result<Box<dyn Measure>> {
    Ok(match spec {
        Check::Patch => Box::new(mech::Patch::new(scene)?),
        Check::Wave { station } => Box::new(mech::Wave::new(name, scene, *station)?),
        Check::Uniaxial { top, lateral } => {
            Box::new(mech::Uniaxial::new(name, scene, top, lateral)?)
        }
        Check::JointDrive { top, mode } => Box::new(joints::JointDrive::new(name, top, *mode)),
        Check::Tension { top } => Box::new(joints::Tension::new(name, scene, top)?),
        Check::Brazilian {
            top,
            diameter,
            half_angle,
        } => Box::new(joints::Brazilian::new(
            name,
            scene,
            top,
            *diameter,
            *half_angle,
        )?),
        Check::ShearSlide {
            held,
            normal_stress,
        } => Box::new(joints::ShearSlide::new(name, scene, held, *normal_stress)?),
        Check::SeepColumn { length } => Box::new(seepage::Column::new(scene, *length)?),
        Check::Thiem {
            well,
            outer,
            well_radius,
            outer_radius,
        } => Box::new(seepage::Thiem::new(
            name,
            scene,
            (well, outer),
            (*well_radius, *outer_radius),
        )?),
        Check::Aniso { rate } => Box::new(seepage::Aniso::new(scene, *rate)?),
        Check::Terzaghi {
            top,
            load,
            ramp,
            times,
        } => Box::new(seepage::Terzaghi::new(scene, top, *load, *ramp, times)?),
        Check::Mandel {
            a,
            force,
            ramp,
            times,
        } => Box::new(seepage::Mandel::new(scene, *a, *force, *ramp, times)?),
        Check::Plates { length, width } => Box::new(fracture::Plates::new(scene, *length, *width)?),
        Check::PlatesTransient { length } => {
            Box::new(fracture::PlatesTransient::new(scene, *length)?)
        }
        Check::Leakoff { from } => Box::new(fracture::Leakoff::new(scene, *from)?),
        Check::Sneddon { radius } => Box::new(fracture::Sneddon::new(scene, *radius)?),
        Check::Incline {
            block,
            angles,
            friction,
        } => Box::new(contact::Incline::new(block, angles, *friction)?),
        Check::Impact { left, right } => Box::new(contact::Impact::new(name, left, right)),
        Check::Stack {
            base,
            blocks,
            steps_after,
        } => Box::new(contact::Stack::new(scene, base, blocks, *steps_after)?),
        Check::Fragments { every, element } => {
            Box::new(contact::Fragments::new(scene, *every, *element)?)
        }
        Check::Breakdown => Box::new(hf::Breakdown::new(name, scene)?),
        Check::Crossing {
            interface_x,
            beyond,
        } => Box::new(hf::Crossing::new(scene, *interface_x, *beyond)?),
        Check::HydraulicFracture {
            geometry,
            samples,
            regime,
        } => Box::new(hf::HydraulicFracture::new(
            name, scene, *geometry, *regime, *samples,
        )?),
    })
}

/// The elastic constants of a scene's first material (the closed forms' E, ν, ρ).
#[derive(Clone, Copy)]
struct Elastic {
    young: f64,
    poisson: f64,
    density: f64,
}

impl Elastic {
    fn of(scene: &Scene) -> Self {
        let m = &scene.materials[0];
        Self {
            young: m.young.0,
            poisson: m.poisson.0,
            density: m.density.0,
        }
    }
}

/// The index of the integrator's constraint on the surface `on`.
fn constraint(model: &Model, on: &str) -> Option<usize> {
    model
        .integrator
        .constraints
        .iter()
        .position(|c| c.name == on)
}

/// The Biot coefficient and the storage S = φ/K_f + (α − φ)/K_s of the first medium of a scene,
/// computed from the scene itself (independently of the model) for the closed forms.
fn biot_storage(sp: &SeepageSpec) -> (f64, f64) {
    let m = &sp.media[0];
    let phi = m.porosity.0;
    let alpha = m.biot.map_or(1.0, |a| a.0);
    (
        alpha,
        phi / sp.fluid.bulk_modulus.0 + m.solid_bulk_modulus.map_or(0.0, |ks| (alpha - phi) / ks.0),
    )
}

/// The held pressure of a fracture-flow boundary on `on`.
fn held_fracture_pressure(ff: &FractureFlowSpec, on: &str) -> Result<f64> {
    ff.boundary
        .iter()
        .map(|b| match b {
            FractureBoundary::Pressure { on: o, value, .. } => (o, *value),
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

/// The relative fluid-mass error of the whole model (fracture and matrix).
fn fluid_balance_rel(model: &Model) -> f64 {
    model.fluid_balance().map_or(0.0, |b| b.relative_error())
}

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

/// Relative L2 error over the vertices of a pressure field against a closed form:
/// ‖p − p_exact‖ / ‖p_exact − reference‖ (`reference` the level the norm is taken from, e.g. a
/// held outer pressure).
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
