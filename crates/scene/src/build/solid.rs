//! The solid's side of a scene: materials and in-situ stress by region, damping, mass scaling,
//! initial velocities and the contact mode.

use std::path::Path;

use hfdem_coupling::ContactMode;
use hfdem_mech::{Damping, Material};
use hfdem_mesh::TetMesh;

use super::{for_region, invalid};
use crate::{ContactModeSpec, DampingSpec, Scene, SceneError};

/// The material of each tetrahedron: its region's, else the one for `"*"`.
pub(super) fn tet_materials(
    scene: &Scene,
    mesh: &TetMesh,
    text: &str,
    path: &Path,
) -> Result<Vec<Material>, SceneError> {
    let regions = &mesh.regions;
    for (k, m) in scene.materials.iter().enumerate() {
        if m.region != "*" && !regions.contains(&m.region) {
            return Err(invalid(
                path,
                text,
                &format!("materials[{k}].region"),
                format!(
                    "material region {:?} is not in the mesh; regions: {}",
                    m.region,
                    regions.join(", ")
                ),
            ));
        }
    }
    let mut region_material = Vec::with_capacity(regions.len());
    for r in regions {
        let Some((k, spec)) = for_region(&scene.materials, r, |m| &m.region) else {
            return Err(invalid(
                path,
                text,
                "materials",
                format!(
                    "region {r:?} has no material: add Material(region: {r:?}, …) or one for \"*\""
                ),
            ));
        };
        let mat = Material::new(spec.density.0, spec.young.0, spec.poisson.0).map_err(|e| {
            invalid(
                path,
                text,
                &format!("materials[{k}]"),
                format!("material for region {:?}: {e}", spec.region),
            )
        })?;
        region_material.push(mat);
    }
    Ok(mesh
        .tet_region
        .iter()
        .map(|&r| region_material[r as usize])
        .collect())
}

/// The in-situ stress of each tetrahedron (none without `in_situ`): later entries override
/// earlier ones on the regions they name.
pub(super) fn prestress(
    scene: &Scene,
    mesh: &TetMesh,
    text: &str,
    path: &Path,
) -> Result<Option<Vec<[f64; 6]>>, SceneError> {
    if scene.in_situ.is_empty() {
        return Ok(None);
    }
    let regions = &mesh.regions;
    let mut region_stress = vec![[0.0; 6]; regions.len()];
    for (k, s) in scene.in_situ.iter().enumerate() {
        let targets: Vec<usize> = if s.region == "*" {
            (0..regions.len()).collect()
        } else {
            match regions.iter().position(|r| r == &s.region) {
                Some(i) => vec![i],
                None => {
                    return Err(invalid(
                        path,
                        text,
                        &format!("in_situ[{k}].region"),
                        format!(
                            "in-situ stress region {:?} is not in the mesh; regions: {}",
                            s.region,
                            regions.join(", ")
                        ),
                    ));
                }
            }
        };
        for i in targets {
            region_stress[i] = s.stress;
        }
    }
    Ok(Some(
        mesh.tet_region
            .iter()
            .map(|&r| region_stress[r as usize])
            .collect(),
    ))
}

pub(super) fn damping(scene: &Scene) -> Damping {
    match scene.damping {
        DampingSpec::None => Damping::None,
        DampingSpec::Seed => Damping::Seed,
        DampingSpec::Critical(f) => Damping::Critical { fraction: f.0 },
        DampingSpec::Rate(a) => Damping::Rate(a.0),
    }
}

/// The density multiplier (1 without `mass_scaling`; its range is checked as it is read).
pub(super) fn mass_scaling(scene: &Scene) -> f64 {
    scene.time.mass_scaling.map_or(1.0, |s| s.0)
}

/// The initial velocity of each region that has one.
pub(super) fn initial_velocities(
    scene: &Scene,
    mesh: &TetMesh,
    text: &str,
    path: &Path,
) -> Result<Vec<(u32, [f64; 3])>, SceneError> {
    let mut initial_velocity = Vec::new();
    for (k, iv) in scene.initial_velocity.iter().enumerate() {
        let Some(r) = mesh.region_index(&iv.region) else {
            return Err(invalid(
                path,
                text,
                &format!("initial_velocity[{k}].region"),
                format!(
                    "initial velocity region {:?} is not in the mesh; regions: {}",
                    iv.region,
                    mesh.regions.join(", ")
                ),
            ));
        };
        initial_velocity.push((r, iv.value));
    }
    Ok(initial_velocity)
}

/// The contact mode; full contact's search buffer defaults to a quarter of the shortest edge.
pub(super) fn contact_mode(scene: &Scene, mesh: &TetMesh) -> ContactMode {
    let Some(c) = &scene.contact else {
        return ContactMode::None;
    };
    match c.mode {
        ContactModeSpec::BrokenJoints => ContactMode::BrokenJoints,
        ContactModeSpec::Full => {
            let shortest = mesh
                .tets
                .iter()
                .flat_map(|t| {
                    let p = t.map(|v| mesh.vertices[v as usize]);
                    [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)].map(|(a, b)| {
                        (0..3)
                            .map(|k| (p[a][k] - p[b][k]).powi(2))
                            .sum::<f64>()
                            .sqrt()
                    })
                })
                .fold(f64::INFINITY, f64::min);
            ContactMode::Full(hfdem_contact::ContactParams {
                penalty: c.penalty.0,
                friction: c.friction.map_or(0.0, |d| d.0.to_radians().tan()),
                buffer: c.buffer.map_or(0.25 * shortest, |b| b.0),
                normal_damping: c.normal_damping.map_or(0.0, |x| x.0),
            })
        }
    }
}
