//! The joint module's configuration: fracturable regions, the laws (angles in radians), the
//! pre-existing fractures.

use std::collections::HashMap;
use std::path::Path;

use hfdem_coupling::{JointsConfig, PreExisting};
use hfdem_joint::{JointLaw, JointLawSpec as LawParams};
use hfdem_mesh::fdem::MirrorPlane;
use hfdem_mesh::{TetMesh, Topology};

use super::invalid;
use super::mesh::{known_surfaces, surface_faces};
use crate::{JointLawSpec, JointsSpec, PreExistingSpec, SceneError};

/// The joint law of a scene's `JointLaw(…)` (angles in degrees there, radians here).
fn joint_law(l: &JointLawSpec) -> Result<JointLaw, hfdem_joint::JointError> {
    LawParams {
        penalty: l.penalty.0,
        tensile_strength: l.tensile_strength.0,
        cohesion: l.cohesion.0,
        friction: l.friction.0.to_radians(),
        g_i: l.g_i.0,
        g_ii: l.g_ii.0,
        residual_friction: l.residual_friction.0.to_radians(),
    }
    .build()
}

/// The joint module's configuration: region names resolved, angles in radians.
pub(super) fn config(
    js: &JointsSpec,
    mesh: &TetMesh,
    topo: &Topology,
    text: &str,
    path: &Path,
) -> Result<JointsConfig, SceneError> {
    let fracturable = fracturable(js, mesh, text, path)?;
    let law = joint_law(&js.law).map_err(|e| invalid(path, text, "joints.law", e.to_string()))?;
    let region_laws = region_laws(js, mesh, text, path)?;
    let pre_existing = js
        .pre_existing
        .iter()
        .enumerate()
        .map(|(k, p)| pre_existing(p, &format!("joints.pre_existing[{k}]"), mesh, text, path))
        .collect::<Result<Vec<_>, _>>()?;
    if !js.interfaces && !fracturable.iter().any(|&f| f) && js.mirror.is_empty() {
        return Err(invalid(
            path,
            text,
            "joints",
            "joints need a fracturable region, `interfaces: true` or a `mirror` plane".into(),
        ));
    }
    let mut mirrors = Vec::with_capacity(js.mirror.len());
    for (k, name) in js.mirror.iter().enumerate() {
        let at = format!("joints.mirror[{k}]");
        let faces = surface_faces(mesh, topo, name).ok_or_else(|| {
            invalid(
                path,
                text,
                &at,
                format!(
                    "surface {name:?} is not in the mesh; surfaces: {}",
                    known_surfaces(mesh).join(", ")
                ),
            )
        })?;
        if let Err(reason) = MirrorPlane::of_faces(mesh, topo, &faces) {
            return Err(invalid(
                path,
                text,
                &at,
                format!("{name:?} cannot be a mirror plane: {reason}"),
            ));
        }
        mirrors.push((name.clone(), faces));
    }
    Ok(JointsConfig {
        fracturable,
        interfaces: js.interfaces,
        law,
        region_laws,
        pre_existing,
        mirrors,
    })
}

/// Whether each region of the mesh may fracture.
fn fracturable(
    js: &JointsSpec,
    mesh: &TetMesh,
    text: &str,
    path: &Path,
) -> Result<Vec<bool>, SceneError> {
    let mut fracturable = vec![false; mesh.regions.len()];
    for (k, name) in js.fracturable.iter().enumerate() {
        if name == "*" {
            fracturable.iter_mut().for_each(|f| *f = true);
        } else if let Some(r) = mesh.region_index(name) {
            fracturable[r as usize] = true;
        } else {
            return Err(invalid(
                path,
                text,
                &format!("joints.fracturable[{k}]"),
                format!(
                    "fracturable region {name:?} is not in the mesh; regions: {}",
                    mesh.regions.join(", ")
                ),
            ));
        }
    }
    Ok(fracturable)
}

/// The region laws: for each, the regions it covers and its law.
fn region_laws(
    js: &JointsSpec,
    mesh: &TetMesh,
    text: &str,
    path: &Path,
) -> Result<Vec<(Vec<bool>, JointLaw)>, SceneError> {
    if js.region_laws.len() >= usize::from(u16::MAX) {
        return Err(invalid(
            path,
            text,
            "joints.region_laws",
            format!(
                "{} region laws: at most {} are allowed",
                js.region_laws.len(),
                u16::MAX - 1
            ),
        ));
    }
    let mut region_laws = Vec::with_capacity(js.region_laws.len());
    for (k, rl) in js.region_laws.iter().enumerate() {
        // the errors of an entry point at that entry
        let at_entry = |message: String| {
            invalid(
                path,
                text,
                &format!("joints.region_laws[{k}]"),
                format!("region law {}: {message}", k + 1),
            )
        };
        if rl.regions.is_empty() {
            return Err(at_entry("it needs at least one region".into()));
        }
        let mut covers = vec![false; mesh.regions.len()];
        for name in &rl.regions {
            let r = mesh.region_index(name).ok_or_else(|| {
                at_entry(format!(
                    "region {name:?} is not in the mesh; regions: {}",
                    mesh.regions.join(", ")
                ))
            })?;
            covers[r as usize] = true;
        }
        region_laws.push((
            covers,
            joint_law(&rl.law).map_err(|e| at_entry(e.to_string()))?,
        ));
    }
    Ok(region_laws)
}

/// One pre-existing fracture; a disc's or polygon's tolerance defaults to 1e-6 of the mesh's
/// extent.
fn pre_existing(
    p: &PreExistingSpec,
    at: &str,
    mesh: &TetMesh,
    text: &str,
    path: &Path,
) -> Result<PreExisting, SceneError> {
    let (lo, hi) = mesh.bounding_box();
    let extent = (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max);
    Ok(match p {
        PreExistingSpec::Disc {
            center,
            normal,
            radius,
            tolerance,
            aperture,
            sealed,
        } => {
            if normal.iter().all(|c| *c == 0.0) {
                return Err(invalid(
                    path,
                    text,
                    &format!("{at}.normal"),
                    "a pre-existing disc needs a non-zero normal".into(),
                ));
            }
            PreExisting::Disc {
                center: *center,
                normal: *normal,
                radius: radius.0,
                tolerance: tolerance.map_or(1e-6 * extent, |t| t.0),
                aperture: aperture.0,
                sealed: *sealed,
            }
        }
        PreExistingSpec::Polygon {
            corners,
            tolerance,
            aperture,
            sealed,
        } => {
            if corners.len() < 3 {
                return Err(invalid(
                    path,
                    text,
                    &format!("{at}.corners"),
                    format!(
                        "a pre-existing polygon needs at least 3 corners, got {}",
                        corners.len()
                    ),
                ));
            }
            PreExisting::Polygon {
                corners: corners.clone(),
                tolerance: tolerance.map_or(1e-6 * extent, |t| t.0),
                aperture: aperture.0,
                sealed: *sealed,
            }
        }
        PreExistingSpec::Surface {
            name,
            aperture,
            sealed,
        } => {
            let surface = mesh.surface_index(name).ok_or_else(|| {
                invalid(
                    path,
                    text,
                    &format!("{at}.name"),
                    format!(
                        "pre-existing fracture surface {name:?} is not in the mesh; surfaces: {}",
                        mesh.surfaces.join(", ")
                    ),
                )
            })?;
            manifold(mesh, surface, name, at, text, path)?;
            PreExisting::Surface {
                surface,
                aperture: aperture.0,
                sealed: *sealed,
            }
        }
    })
}

/// A fracture is a two-sided sheet: an edge of more than two of its triangles (a T-junction or
/// fin) has no consistent pair of faces.
fn manifold(
    mesh: &TetMesh,
    surface: u32,
    name: &str,
    at: &str,
    text: &str,
    path: &Path,
) -> Result<(), SceneError> {
    let mut edges: HashMap<(u32, u32), u32> = HashMap::new();
    for f in mesh.faces.iter().filter(|f| f.surface == surface) {
        let v = f.vertices;
        for (a, b) in [(v[0], v[1]), (v[1], v[2]), (v[2], v[0])] {
            *edges.entry((a.min(b), a.max(b))).or_default() += 1;
        }
    }
    if let Some((&(a, b), &k)) = edges.iter().filter(|e| *e.1 > 2).min() {
        let (xa, xb) = (mesh.vertices[a as usize], mesh.vertices[b as usize]);
        return Err(invalid(
            path,
            text,
            at,
            format!(
                "pre-existing fracture surface {name:?} is not manifold: {k} of its triangles share the edge from vertex {a} at {xa:?} to vertex {b} at {xb:?}; give each sheet its own physical surface (intersecting fractures are allowed as separate surfaces)"
            ),
        ));
    }
    Ok(())
}
