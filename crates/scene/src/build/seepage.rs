//! The seepage module's configuration: media per tetrahedron (storage S = φ/K_f + (α−φ)/K_s),
//! boundaries resolved to mesh vertices and faces, point sources to their nearest vertex.

use std::path::Path;

use hfdem_coupling::SeepageConfig;
use hfdem_mech::Amplitude;
use hfdem_mesh::{TetMesh, Topology};
use hfdem_porous::Medium;

use super::mesh::{known_surfaces, surface_faces};
use super::{amplitude, for_region, invalid};
use crate::{Scene, SceneError, SeepageBoundary, SeepageSolver, SeepageSpec, SolidMode};

pub(super) fn config(
    sp: &SeepageSpec,
    scene: &Scene,
    mesh: &TetMesh,
    topo: &Topology,
    text: &str,
    path: &Path,
) -> Result<SeepageConfig, SceneError> {
    let region_medium = region_media(sp, mesh, text, path)?;
    let media = mesh
        .tet_region
        .iter()
        .map(|&r| region_medium[r as usize].0)
        .collect();
    let biot = mesh
        .tet_region
        .iter()
        .map(|&r| region_medium[r as usize].1)
        .collect();
    let held = boundaries(sp, mesh, topo, text, path)?;
    let rho = sp.fluid.density.0;
    Ok(SeepageConfig {
        media,
        gravity: scene.gravity.map(|g| [rho * g[0], rho * g[1], rho * g[2]]),
        initial_pressure: sp.initial_pressure,
        pressure: held.pressure,
        flux: held.flux,
        implicit: sp.solver == SeepageSolver::Implicit,
        rigid: sp.solid == SolidMode::Rigid,
        dt: sp.dt.map(|d| d.0),
        biot,
        sources: held.sources,
        pore_pressure_on_joints: sp.pore_pressure_on_joints,
    })
}

/// Each region's medium and Biot coefficient: its own, else the one for `"*"`.
fn region_media(
    sp: &SeepageSpec,
    mesh: &TetMesh,
    text: &str,
    path: &Path,
) -> Result<Vec<(Medium, f64)>, SceneError> {
    for (k, m) in sp.media.iter().enumerate() {
        if m.region != "*" && !mesh.regions.contains(&m.region) {
            return Err(invalid(
                path,
                text,
                &format!("seepage.media[{k}].region"),
                format!(
                    "seepage medium region {:?} is not in the mesh; regions: {}",
                    m.region,
                    mesh.regions.join(", ")
                ),
            ));
        }
    }
    let kf = sp.fluid.bulk_modulus.0;
    let mut region_medium = Vec::with_capacity(mesh.regions.len());
    for r in &mesh.regions {
        let Some((k, m)) = for_region(&sp.media, r, |m| &m.region) else {
            return Err(invalid(
                path,
                text,
                "seepage.media",
                format!(
                    "region {r:?} has no seepage medium: add Medium(region: {r:?}, …) or one for \"*\""
                ),
            ));
        };
        let at = format!("seepage.media[{k}]");
        // (the medium's own rules, porosity and Biot coefficient, were checked as it was read)
        let phi = m.porosity.0;
        let alpha = m.biot.map_or(1.0, |a| a.0);
        let ks_term = m.solid_bulk_modulus.map_or(0.0, |ks| (alpha - phi) / ks.0);
        let storage = phi / kf + ks_term;
        let axes = m
            .axes
            .unwrap_or([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
        let medium = Medium::anisotropic(m.permeability, axes, sp.fluid.viscosity.0, storage)
            .map_err(|e| {
                invalid(
                    path,
                    text,
                    &at,
                    format!("seepage medium of region {r:?}: {e}"),
                )
            })?;
        region_medium.push((medium, alpha));
    }
    Ok(region_medium)
}

/// The seepage boundary conditions, by kind.
struct Held {
    pressure: Vec<(String, Vec<u32>, f64, Amplitude)>,
    flux: Vec<(Vec<[u32; 3]>, f64)>,
    sources: Vec<(u32, f64)>,
}

fn boundaries(
    sp: &SeepageSpec,
    mesh: &TetMesh,
    topo: &Topology,
    text: &str,
    path: &Path,
) -> Result<Held, SceneError> {
    let mut held = Held {
        pressure: Vec::new(),
        flux: Vec::new(),
        sources: Vec::new(),
    };
    for (k, b) in sp.boundary.iter().enumerate() {
        let on = match b {
            SeepageBoundary::Pressure { on, .. } | SeepageBoundary::Flux { on, .. } => on,
            SeepageBoundary::Source { at, rate } => {
                let vertex = nearest_vertex(mesh, at).map_err(|message| {
                    invalid(path, text, &format!("seepage.boundary[{k}].at"), message)
                })?;
                held.sources.push((vertex, *rate));
                continue;
            }
        };
        let faces = surface_faces(mesh, topo, on)
            .filter(|f| !f.is_empty())
            .ok_or_else(|| {
                invalid(
                    path,
                    text,
                    &format!("seepage.boundary[{k}].on"),
                    format!(
                        "seepage boundary surface {on:?} is not in the mesh; surfaces: {}",
                        known_surfaces(mesh).join(", ")
                    ),
                )
            })?;
        match b {
            SeepageBoundary::Pressure {
                value,
                amplitude: a,
                ..
            } => {
                let mut v: Vec<u32> = faces.iter().flatten().copied().collect();
                v.sort_unstable();
                v.dedup();
                held.pressure.push((on.clone(), v, *value, amplitude(a)));
            }
            SeepageBoundary::Flux { value, .. } => held.flux.push((faces, *value)),
            SeepageBoundary::Source { .. } => {}
        }
    }
    Ok(held)
}

/// The vertex nearest a source inside the mesh's bounds.
fn nearest_vertex(mesh: &TetMesh, at: &[f64; 3]) -> Result<u32, String> {
    let d = |v: &[f64; 3]| (0..3).map(|k| (v[k] - at[k]).powi(2)).sum::<f64>();
    let (lo, hi) = mesh.bounding_box();
    if (0..3).any(|k| at[k] < lo[k] || at[k] > hi[k]) {
        return Err(format!(
            "seepage source at {at:?} is outside the mesh (bounds {lo:?} .. {hi:?})"
        ));
    }
    let v = (0..mesh.vertices.len())
        .min_by(|&i, &j| d(&mesh.vertices[i]).total_cmp(&d(&mesh.vertices[j])))
        .unwrap_or(0);
    Ok(v as u32)
}
