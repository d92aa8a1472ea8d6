//! The fracture-flow module's configuration: fluid, apertures, injections and held pressures on
//! mesh vertices, the leak-off mode.

use std::path::Path;

use hfdem_coupling::{
    Control, FlowParams, FractureFlowConfig, Injection, LeakOff, NetworkRule, Site,
};
use hfdem_mesh::{TetMesh, Topology};

use super::mesh::{known_surfaces, surface_faces, surface_vertices};
use super::{amplitude, invalid};
use crate::{
    FractureBoundary, FractureFlowSpec, InjectionSpec, LeakOffSpec, NetworkSpec, Scene, SceneError,
    SeepageSolver, SiteSpec, SolidMode,
};

pub(super) fn config(
    fs: &FractureFlowSpec,
    scene: &Scene,
    mesh: &TetMesh,
    topo: &Topology,
    text: &str,
    path: &Path,
) -> Result<FractureFlowConfig, SceneError> {
    let params = flow_params(fs, scene, text, path)?;
    let injections = fs
        .injection
        .iter()
        .enumerate()
        .map(|(k, inj)| {
            let at = format!("fracture_flow.injection[{k}]");
            injection(inj, &at, mesh, topo, text, path)
        })
        .collect::<Result<Vec<_>, _>>()?;
    let mut pressure = Vec::new();
    for (k, b) in fs.boundary.iter().enumerate() {
        let FractureBoundary::Pressure {
            on,
            value,
            amplitude: a,
        } = b;
        let vertices = if on == "fractures" {
            (0..mesh.vertices.len() as u32).collect()
        } else {
            surface_vertices(mesh, topo, on)
                .filter(|v| !v.is_empty())
                .ok_or_else(|| {
                    let at = format!("fracture_flow.boundary[{k}].on");
                    unknown(mesh, on, "fracture-flow boundary", &at, text, path)
                })?
        };
        pressure.push((on.clone(), vertices, *value, amplitude(a)));
    }
    Ok(FractureFlowConfig {
        params,
        initial_pressure: fs.initial_pressure,
        injections,
        pressure,
        leak_off: leak_off(fs, scene, text, path)?,
        network: match fs.network {
            NetworkSpec::Damaged => NetworkRule::Damaged,
            NetworkSpec::Broken => NetworkRule::Broken,
            NetworkSpec::SoftenedPoints => NetworkRule::SoftenedPoints,
        },
        implicit: fs.solver == SeepageSolver::Implicit,
        rigid: fs.solid == SolidMode::Rigid,
        dt: fs.dt.map(|d| d.0),
        active_set_iterations: fs.active_set_iterations,
    })
}

/// The error for a surface `on` the mesh lacks, named at `at`.
fn unknown(mesh: &TetMesh, on: &str, what: &str, at: &str, text: &str, path: &Path) -> SceneError {
    invalid(
        path,
        text,
        at,
        format!(
            "{what} surface {on:?} is not in the mesh; surfaces: {}",
            known_surfaces(mesh).join(", ")
        ),
    )
}

/// The fluid (the section's own, else the seepage's) and the aperture bounds.
fn flow_params(
    fs: &FractureFlowSpec,
    scene: &Scene,
    text: &str,
    path: &Path,
) -> Result<FlowParams, SceneError> {
    let fluid = fs
        .fluid
        .as_ref()
        .or(scene.seepage.as_ref().map(|s| &s.fluid))
        .ok_or_else(|| {
            invalid(
                path,
                text,
                "fracture_flow",
                "fracture_flow needs a `fluid` (or a `seepage` section whose fluid it shares)"
                    .into(),
            )
        })?;
    if scene.joints.is_none() {
        return Err(invalid(
            path,
            text,
            "fracture_flow",
            "fracture_flow needs a `joints` section: pre-existing fractures or fracturable regions make the network".into(),
        ));
    }
    let params = FlowParams {
        viscosity: fluid.viscosity.0,
        bulk_modulus: fluid.bulk_modulus.0,
        aperture_min: fs.aperture_min.0,
        aperture_max: fs.aperture_max.0,
        cavitation: fs.cavitation_pressure,
    };
    if params.aperture_max < params.aperture_min {
        return Err(invalid(
            path,
            text,
            "fracture_flow.aperture_max",
            format!(
                "aperture_max {} m is below aperture_min {} m",
                params.aperture_max, params.aperture_min
            ),
        ));
    }
    Ok(params)
}

/// One injection: its site on the mesh, the wall its pressure loads (through a surface), its
/// control.
fn injection(
    inj: &InjectionSpec,
    at_entry: &str,
    mesh: &TetMesh,
    topo: &Topology,
    text: &str,
    path: &Path,
) -> Result<Injection, SceneError> {
    let (lo, hi) = mesh.bounding_box();
    let outside = |p: &[f64; 3]| (0..3).any(|k| p[k] < lo[k] || p[k] > hi[k]);
    let mut wall = Vec::new();
    let site = match &inj.at {
        SiteSpec::Point(at) => {
            if outside(at) {
                return Err(invalid(
                    path,
                    text,
                    &format!("{at_entry}.at"),
                    format!(
                        "injection {:?} at {at:?} is outside the mesh (bounds {lo:?} .. {hi:?})",
                        inj.name
                    ),
                ));
            }
            Site::Point(*at)
        }
        SiteSpec::Borehole { from, to, radius } => {
            if outside(from) || outside(to) {
                return Err(invalid(
                    path,
                    text,
                    &format!("{at_entry}.at"),
                    format!(
                        "injection {:?}: the borehole {from:?} – {to:?} leaves the mesh (bounds {lo:?} .. {hi:?})",
                        inj.name
                    ),
                ));
            }
            let near = near_segment(mesh, from, to, radius.0);
            if near.is_empty() {
                return Err(invalid(
                    path,
                    text,
                    &format!("{at_entry}.at"),
                    format!(
                        "injection {:?}: no mesh vertex lies within {} m of the borehole",
                        inj.name, radius.0
                    ),
                ));
            }
            Site::Vertices(near)
        }
        SiteSpec::Surface(on) => {
            // the pressure of an injection through a surface loads the surface's boundary
            // faces: the wall of the borehole or cavity it stands for
            wall = surface_faces(mesh, topo, on)
                .unwrap_or_default()
                .into_iter()
                .filter(|f| topo.face_of(*f).is_some_and(|g| g.is_boundary()))
                .collect();
            Site::Vertices(
                surface_vertices(mesh, topo, on)
                    .filter(|v| !v.is_empty())
                    .ok_or_else(|| {
                        unknown(mesh, on, "injection", &format!("{at_entry}.at"), text, path)
                    })?,
            )
        }
    };
    let amp = amplitude(&inj.amplitude);
    let control = match (inj.rate, inj.pressure) {
        (Some(q), None) => Control::Rate {
            value: q,
            amplitude: amp,
        },
        (None, Some(p)) => Control::Pressure {
            value: p,
            amplitude: amp,
        },
        _ => {
            return Err(invalid(
                path,
                text,
                at_entry,
                format!(
                    "injection {:?} needs exactly one of `rate` (m³/s) or `pressure` (Pa)",
                    inj.name
                ),
            ));
        }
    };
    Ok(Injection {
        name: inj.name.clone(),
        site,
        cavity: inj.cavity.0,
        control,
        wall,
    })
}

/// The mesh vertices within `radius` of the segment from `from` to `to`.
fn near_segment(mesh: &TetMesh, from: &[f64; 3], to: &[f64; 3], radius: f64) -> Vec<u32> {
    let d = [to[0] - from[0], to[1] - from[1], to[2] - from[2]];
    let dd = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    (0..mesh.vertices.len() as u32)
        .filter(|&v| {
            let x = mesh.vertices[v as usize];
            let r = [x[0] - from[0], x[1] - from[1], x[2] - from[2]];
            let s = if dd > 0.0 {
                ((r[0] * d[0] + r[1] * d[1] + r[2] * d[2]) / dd).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let q: [f64; 3] = std::array::from_fn(|k| r[k] - s * d[k]);
            q[0] * q[0] + q[1] * q[1] + q[2] * q[2] <= radius * radius
        })
        .collect()
}

/// The leak-off mode: `Auto` is the continuity coupling where the scene has a matrix.
fn leak_off(
    fs: &FractureFlowSpec,
    scene: &Scene,
    text: &str,
    path: &Path,
) -> Result<LeakOff, SceneError> {
    Ok(match fs.leak_off {
        LeakOffSpec::Auto if scene.seepage.is_some() => LeakOff::Continuity,
        LeakOffSpec::Auto | LeakOffSpec::None => LeakOff::None,
        LeakOffSpec::Continuity | LeakOffSpec::WallLayer => {
            let (name, mode) = if fs.leak_off == LeakOffSpec::WallLayer {
                ("WallLayer", LeakOff::WallLayer)
            } else {
                ("Continuity", LeakOff::Continuity)
            };
            if scene.seepage.is_none() {
                return Err(invalid(
                    path,
                    text,
                    "fracture_flow.leak_off",
                    format!(
                        "leak_off: {name} needs a `seepage` section (the matrix the fluid leaks into)"
                    ),
                ));
            }
            mode
        }
        LeakOffSpec::Exchange(l) => LeakOff::Exchange(l.0),
    })
}
