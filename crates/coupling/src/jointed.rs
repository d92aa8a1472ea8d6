//! The solid of a model with joints ([`jointed_solid`]): the FDEM split with its mirror planes,
//! the joint set with its laws, the pre-existing fractures, the in-situ tractions, and the
//! boundaries carried to the split nodes.

use hfdem_joint::{Joint, JointSet, kinematics};
use hfdem_mech::Mirror;
use hfdem_mesh::fdem::{FdemMesh, MirrorPlane, split};
use hfdem_mesh::{TetMesh, Topology};

use crate::boundary::{carry_boundaries, carry_platens, injection_walls};
use crate::build::Solid;
use crate::{CouplingError, JointsConfig, MechanicsConfig, PreExisting};

/// The solid of a model with joints: the FDEM split, the joint set with its laws, pre-existing
/// fractures and in-situ tractions, the mirror planes, and every boundary carried to the split
/// nodes (taken out of `m`); `matrix`: the model has seepage.
pub(crate) fn jointed_solid(
    mesh: &TetMesh,
    topo: &Topology,
    jc: &JointsConfig,
    m: &mut MechanicsConfig,
    (fracture, matrix): (Option<&crate::FractureFlowConfig>, bool),
) -> Result<Solid, CouplingError> {
    let planes = mirror_planes(mesh, topo, jc, m, (fracture, matrix))?;
    let fdem = split(mesh, topo, &jc.fracturable, jc.interfaces, &planes);
    let mut set = joint_set(mesh, &fdem, jc)?;
    mark_pre_existing(mesh, &fdem, jc, &mut set)?;
    let overstressed = match &m.prestress {
        Some(pre) => apply_in_situ(&fdem, pre, &mut set, &jc.mirrors)?,
        None => 0,
    };
    let mirrors = planes
        .iter()
        .zip(&jc.mirrors)
        .enumerate()
        .map(|(p, (plane, (name, _)))| Mirror {
            name: name.clone(),
            axis: plane.axis,
            at: plane.at,
            pairs: fdem
                .ghosts
                .iter()
                .filter(|g| g.plane as usize == p)
                .map(|g| [g.node, g.real])
                .collect(),
        })
        .collect();
    let (constraints, face_loads) = carry_boundaries(
        mesh,
        topo,
        &fdem,
        std::mem::take(&mut m.constraints),
        std::mem::take(&mut m.face_loads),
    )?;
    let mut platens = std::mem::take(&mut m.platens);
    carry_platens(mesh, topo, &fdem, &mut platens)?;
    let wall_nodes = match fracture {
        Some(fc) => injection_walls(mesh, topo, &fdem, fc)?,
        None => Vec::new(),
    };
    Ok(Solid {
        nodes: fdem.nodes.clone(),
        tet_nodes: fdem.tets.clone(),
        fdem: Some(fdem),
        joints: Some(set),
        constraints,
        face_loads,
        platens,
        wall_nodes,
        overstressed,
        mirrors,
    })
}

/// The mirror planes of the joints' configuration, once the scene is symmetric about each: no
/// gravity across a plane, and no leak-off into a matrix (`matrix`: the model has seepage), whose
/// share in the mirrored rock is not modelled.
fn mirror_planes(
    mesh: &TetMesh,
    topo: &Topology,
    jc: &JointsConfig,
    m: &MechanicsConfig,
    (fracture, matrix): (Option<&crate::FractureFlowConfig>, bool),
) -> Result<Vec<MirrorPlane>, CouplingError> {
    let mut planes = Vec::with_capacity(jc.mirrors.len());
    for (name, faces) in &jc.mirrors {
        let bad = |reason: String| CouplingError::Mirror {
            name: name.clone(),
            reason,
        };
        let plane = MirrorPlane::of_faces(mesh, topo, faces).map_err(bad)?;
        if m.gravity.is_some_and(|g| g[plane.axis] != 0.0) {
            return Err(bad(
                "gravity has a component across it, so the rock beyond is not this one's mirror image".into(),
            ));
        }
        if matrix && fracture.is_some_and(|f| f.leak_off != crate::LeakOff::None) {
            return Err(bad(
                "the fracture leaks off into the matrix, and the leak-off into the mirrored rock is not modelled: mesh the whole body".into(),
            ));
        }
        planes.push(plane);
    }
    Ok(planes)
}

/// The joints of the split (size h = the shortest edge of each face) with their laws: each
/// joint's law is the first `region_laws` entry covering both of its tetrahedra's regions, else
/// the scene's `law`.
fn joint_set(
    mesh: &TetMesh,
    fdem: &FdemMesh,
    jc: &JointsConfig,
) -> Result<JointSet, CouplingError> {
    let list: Vec<Joint> = fdem
        .joints
        .iter()
        .map(|j| {
            let p = j.a.map(|i| fdem.nodes[i as usize]);
            let e = |u: usize, v: usize| {
                ((0..3).map(|k| (p[u][k] - p[v][k]).powi(2)).sum::<f64>()).sqrt()
            };
            Joint {
                a: j.a,
                b: j.b,
                h: e(0, 1).min(e(1, 2)).min(e(2, 0)),
            }
        })
        .collect();
    let region = |t: u32| mesh.tet_region[t as usize] as usize;
    let law_of: Vec<u16> = fdem
        .joints
        .iter()
        .map(|jf| {
            let (ra, rb) = (region(jf.tet_a), region(jf.tet_b));
            jc.region_laws
                .iter()
                .position(|(covers, _)| covers[ra] && covers[rb])
                .map_or(0, |k| k as u16 + 1)
        })
        .collect();
    let laws = std::iter::once(jc.law)
        .chain(jc.region_laws.iter().map(|(_, l)| *l))
        .collect();
    Ok(JointSet::new(list, laws, law_of)?)
}

/// Marks the joints of each pre-existing fracture broken (and sealed ones sealed); refuses one
/// that lies on no joint.
fn mark_pre_existing(
    mesh: &TetMesh,
    fdem: &FdemMesh,
    jc: &JointsConfig,
    set: &mut JointSet,
) -> Result<(), CouplingError> {
    for (k, pre) in jc.pre_existing.iter().enumerate() {
        let (ids, aperture, sealed) = match pre {
            PreExisting::Disc {
                center,
                normal,
                radius,
                tolerance,
                aperture,
                sealed,
            } => (
                fdem.joints_on_disc(*center, *normal, *radius, *tolerance),
                *aperture,
                *sealed,
            ),
            PreExisting::Polygon {
                corners,
                tolerance,
                aperture,
                sealed,
            } => (
                fdem.joints_on_polygon(corners, *tolerance),
                *aperture,
                *sealed,
            ),
            PreExisting::Surface {
                surface,
                aperture,
                sealed,
            } => (fdem.joints_on_surface(mesh, *surface), *aperture, *sealed),
        };
        if ids.is_empty() {
            // asked for and silently absent would be worse than refused
            // a surface by its name, and where its joints must be
            let what = match pre {
                PreExisting::Surface { surface, .. } => format!(
                    "mesh surface {:?}: a fracture surface carries joints only where it lies inside a fracturable region or, with `interfaces`, between two regions",
                    mesh.surfaces
                        .get(*surface as usize)
                        .map_or("?", String::as_str)
                ),
                _ => pre.describe(),
            };
            return Err(CouplingError::PreExistingOnNoJoint { index: k + 1, what });
        }
        for j in ids {
            set.set_pre_existing(j, aperture);
            if sealed {
                set.seal(j);
            }
        }
    }
    Ok(())
}

/// In-situ stress: every joint starts carrying σ₀·n, so the body starts in equilibrium. Returns
/// the number of joints whose traction is at or beyond their strength.
/// A mirror joint's stress must have no shear on its plane (the body would not be symmetric).
fn apply_in_situ(
    fdem: &FdemMesh,
    prestress: &[[f64; 6]],
    set: &mut JointSet,
    mirrors: &[(String, Vec<[u32; 3]>)],
) -> Result<usize, CouplingError> {
    let mut overstressed = 0;
    for (j, jf) in fdem.joints.iter().enumerate() {
        let s = prestress[jf.tet_a as usize];
        let n = kinematics(&set.joints()[j], &fdem.nodes).normal;
        let t = [
            s[0] * n[0] + s[5] * n[1] + s[4] * n[2],
            s[5] * n[0] + s[1] * n[1] + s[3] * n[2],
            s[4] * n[0] + s[3] * n[1] + s[2] * n[2],
        ];
        if fdem.is_ghost(jf.a[0]) {
            let normal = t[0] * n[0] + t[1] * n[1] + t[2] * n[2];
            let shear = (0..3)
                .map(|k| (t[k] - normal * n[k]).powi(2))
                .sum::<f64>()
                .sqrt();
            if shear > 1e-9 * (normal.abs() + shear) {
                let plane = fdem
                    .ghosts
                    .iter()
                    .find(|g| g.node == jf.a[0])
                    .map_or(0, |g| g.plane);
                return Err(CouplingError::Mirror {
                    name: mirrors
                        .get(plane as usize)
                        .map_or_else(String::new, |m| m.0.clone()),
                    reason: format!(
                        "the in-situ stress of tetrahedron {} has a shear traction of {shear:.3e} Pa on it, so the rock beyond is not this one's mirror image",
                        jf.tet_a
                    ),
                });
            }
        }
        if !set.set_initial_traction(j, n, t) {
            overstressed += 1;
        }
    }
    Ok(overstressed)
}
