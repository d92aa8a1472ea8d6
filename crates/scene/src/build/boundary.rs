//! The mechanical boundary conditions of a scene: constraints on surfaces and regions, platens,
//! tractions and pressures; two conditions on one node and axis must agree.

use std::collections::HashMap;
use std::path::Path;

use hfdem_mech::{Amplitude, Constraint, FaceLoad, FaceLoadKind, Platen};
use hfdem_mesh::{TetMesh, Topology};

use super::mesh::{known_surfaces, surface_faces};
use super::{amplitude, invalid};
use crate::{Boundary, Scene, SceneError};

/// The boundary conditions, by the kind the mechanics takes.
pub(super) struct Conditions {
    pub constraints: Vec<Constraint>,
    pub region_constraints: Vec<(u32, Constraint)>,
    pub platens: Vec<Platen>,
    pub face_loads: Vec<FaceLoad>,
}

/// (vertex, axis) → the surface that prescribes it, the velocity there and its amplitude.
type HeldBy = HashMap<(u32, usize), (String, f64, Amplitude)>;

fn parse_axes(axes: &str) -> Option<[bool; 3]> {
    let mut out = [false; 3];
    if axes.is_empty() {
        return None;
    }
    for c in axes.chars() {
        match c {
            'x' => out[0] = true,
            'y' => out[1] = true,
            'z' => out[2] = true,
            _ => return None,
        }
    }
    Some(out)
}

/// What a condition acts on: a surface (or box face) first, else a region, whose every node
/// a constraint holds. Returns its outward faces (none for a region), its region, its nodes.
fn resolve(
    on: &str,
    at: &str,
    mesh: &TetMesh,
    topo: &Topology,
    text: &str,
    path: &Path,
) -> Result<(Vec<[u32; 3]>, Option<u32>), SceneError> {
    let faces = surface_faces(mesh, topo, on);
    let region = if faces.is_none() {
        mesh.region_index(on)
    } else {
        None
    };
    if faces.is_none() && region.is_none() {
        return Err(invalid(
            path,
            text,
            &format!("{at}.on"),
            format!(
                "surface {on:?} is not in the mesh; surfaces: {}; regions: {}",
                known_surfaces(mesh).join(", "),
                mesh.regions.join(", ")
            ),
        ));
    }
    let faces = faces.unwrap_or_default();
    if region.is_none() && faces.is_empty() {
        return Err(invalid(
            path,
            text,
            &format!("{at}.on"),
            format!("surface {on:?} has no boundary faces"),
        ));
    }
    Ok((faces, region))
}

/// The boundary conditions of `scene` on `mesh`.
pub(super) fn conditions(
    scene: &Scene,
    mesh: &TetMesh,
    topo: &Topology,
    text: &str,
    path: &Path,
) -> Result<Conditions, SceneError> {
    let mut out = Conditions {
        constraints: Vec::new(),
        region_constraints: Vec::new(),
        platens: Vec::new(),
        face_loads: Vec::new(),
    };
    let mut held_by = HeldBy::new();
    for (k, b) in scene.boundary.iter().enumerate() {
        let on = b.on();
        let at = format!("boundary[{k}]");
        let (faces, region) = resolve(on, &at, mesh, topo, text, path)?;
        let constraint = condition(b, &at, faces, region, mesh, &mut out, text, path)?;
        let prescribed = prescribed(b, constraint.as_ref(), region, mesh, &out.platens);
        agree(&mut held_by, prescribed, on, &at, mesh, text, path)?;
        match (constraint, region) {
            (Some(c), Some(r)) => out.region_constraints.push((r, c)),
            (Some(c), None) => out.constraints.push(c),
            _ => {}
        }
    }
    Ok(out)
}

/// One condition: a constraint it returns, or a platen or face load it adds to `out`.
#[allow(clippy::too_many_arguments)]
fn condition(
    b: &Boundary,
    at: &str,
    faces: Vec<[u32; 3]>,
    region: Option<u32>,
    mesh: &TetMesh,
    out: &mut Conditions,
    text: &str,
    path: &Path,
) -> Result<Option<Constraint>, SceneError> {
    let on = b.on();
    let mut nodes: Vec<u32> = faces.iter().flatten().copied().collect();
    nodes.sort_unstable();
    nodes.dedup();
    let bad_axes = |axes: &str| {
        invalid(
            path,
            text,
            &format!("{at}.axes"),
            format!(
                "axes {axes:?} is not allowed: use a combination of x, y, z such as \"xyz\" or \"z\""
            ),
        )
    };
    let on_region = |what: &str| {
        invalid(
            path,
            text,
            &format!("{at}.on"),
            format!("{on:?} is a region: {what}"),
        )
    };
    Ok(match b {
        Boundary::Fixed { axes, .. } => Some(Constraint {
            name: on.to_string(),
            nodes,
            axes: parse_axes(axes).ok_or_else(|| bad_axes(axes))?,
            velocity: [0.0; 3],
            gradient: None,
            amplitude: Amplitude::Constant,
        }),
        Boundary::Velocity {
            axes,
            value,
            gradient,
            amplitude: a,
            ..
        } => Some(Constraint {
            name: on.to_string(),
            nodes,
            axes: parse_axes(axes).ok_or_else(|| bad_axes(axes))?,
            velocity: *value,
            gradient: *gradient,
            amplitude: amplitude(a),
        }),
        Boundary::Platen {
            axis,
            force,
            amplitude: a,
            ..
        } => {
            if region.is_some() {
                return Err(on_region("a platen acts on a surface"));
            }
            out.platens.push(Platen {
                name: on.to_string(),
                nodes,
                axis: axis.index(),
                force: *force,
                amplitude: amplitude(a),
            });
            None
        }
        Boundary::Traction { .. } | Boundary::Pressure { .. } if region.is_some() => {
            return Err(on_region("tractions and pressures act on surfaces"));
        }
        Boundary::Traction {
            value,
            amplitude: a,
            ..
        } => {
            out.face_loads.push(FaceLoad::new(
                on,
                faces,
                FaceLoadKind::Traction(*value),
                amplitude(a),
                &mesh.vertices,
            ));
            None
        }
        Boundary::Pressure {
            value,
            amplitude: a,
            ..
        } => {
            out.face_loads.push(FaceLoad::new(
                on,
                faces,
                FaceLoadKind::Pressure(*value),
                amplitude(a),
                &mesh.vertices,
            ));
            None
        }
    })
}

/// What a condition prescribes: (vertex, axis, velocity, amplitude); a platen's velocity is
/// NaN (it agrees with nothing). Conditions on regions are not compared.
fn prescribed(
    b: &Boundary,
    constraint: Option<&Constraint>,
    region: Option<u32>,
    mesh: &TetMesh,
    platens: &[Platen],
) -> Vec<(u32, usize, f64, Amplitude)> {
    match (constraint, region) {
        (Some(c), None) => c
            .nodes
            .iter()
            .flat_map(|&n| {
                let x = mesh.vertices[n as usize];
                (0..3).filter(|&k| c.axes[k]).map(move |k| {
                    let g = c
                        .gradient
                        .map_or(0.0, |g| g[k][0] * x[0] + g[k][1] * x[1] + g[k][2] * x[2]);
                    (n, k, c.velocity[k] + g, c.amplitude.clone())
                })
            })
            .collect(),
        (None, None) => match b {
            Boundary::Platen { axis, .. } => platens
                .last()
                .map(|p| {
                    p.nodes
                        .iter()
                        .map(|&n| (n, axis.index(), f64::NAN, Amplitude::Constant))
                        .collect()
                })
                .unwrap_or_default(),
            _ => Vec::new(),
        },
        _ => Vec::new(),
    }
}

/// Two conditions on one node and axis must agree, or the later would silently win.
fn agree(
    held_by: &mut HeldBy,
    prescribed: Vec<(u32, usize, f64, Amplitude)>,
    on: &str,
    at: &str,
    mesh: &TetMesh,
    text: &str,
    path: &Path,
) -> Result<(), SceneError> {
    for (n, k, v, amp) in prescribed {
        let Some((first, v0, amp0)) = held_by.get(&(n, k)) else {
            held_by.insert((n, k), (on.to_string(), v, amp));
            continue;
        };
        // a platen (NaN) agrees with nothing; zero velocities agree whatever the amplitude
        if v == *v0 && (v == 0.0 || amp == *amp0) {
            continue;
        }
        let x = mesh.vertices[n as usize];
        let show = |v: f64| {
            if v.is_nan() {
                "a platen's force".to_string()
            } else {
                format!("{v} m/s")
            }
        };
        return Err(invalid(
            path,
            text,
            at,
            format!(
                "boundary conditions on {first:?} and {on:?} conflict: both prescribe the {} motion of vertex {n} at ({}, {}, {}) m, as {} and as {}; give the shared nodes one condition (restrict the axes of one, or split the surface)",
                ["x", "y", "z"][k],
                x[0],
                x[1],
                x[2],
                show(*v0),
                show(v)
            ),
        ));
    }
    Ok(())
}
