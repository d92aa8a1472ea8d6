//! Boundary conditions carried from the mesh to the model's nodes: constraints, face loads,
//! platens and injection walls given on mesh vertices and faces act on the split nodes of a
//! model with joints; region constraints and initial velocities on every node of a region; the
//! free surface that contact searches.

use hfdem_joint::JointSet;
use hfdem_mech::{Constraint, FaceLoad, NodalState, Platen};
use hfdem_mesh::fdem::FdemMesh;
use hfdem_mesh::{TetMesh, Topology};

use crate::{CouplingError, FractureFlowConfig};

/// The contact surface: the free faces of the mesh and both faces of every broken joint (one of a
/// mirror joint), on the split nodes, each with its tetrahedron.
pub(crate) fn contact_surface(
    boundary: &[([u32; 3], u32)],
    joints: Option<&JointSet>,
    fdem: Option<&FdemMesh>,
) -> Vec<([u32; 3], u32)> {
    let mut out = boundary.to_vec();
    if let (Some(j), Some(f)) = (joints, fdem) {
        for (k, jf) in f.joints.iter().enumerate() {
            if j.is_broken(k) {
                // a mirror joint's face A is the ghosts': not a surface of this rock
                if !f.is_ghost(jf.a[0]) {
                    out.push((jf.a, jf.tet_a));
                }
                out.push((jf.b, jf.tet_b));
            }
        }
    }
    out
}

/// Carries constraints (on mesh vertices) and face loads (on outward boundary faces of mesh
/// vertices) over to the split nodes: a vertex's constraint holds all its nodes; a boundary face
/// acts on the nodes of its one tetrahedron.
pub(crate) fn carry_boundaries(
    mesh: &TetMesh,
    topo: &Topology,
    fdem: &FdemMesh,
    constraints: Vec<Constraint>,
    loads: Vec<FaceLoad>,
) -> Result<(Vec<Constraint>, Vec<FaceLoad>), CouplingError> {
    let nv = mesh.vertices.len();
    // a mirror's ghosts are held by their mirror alone, not by a condition on their vertex
    let real = &fdem.node_vertex[..fdem.node_vertex.len() - fdem.ghosts.len()];
    let mut offsets = vec![0usize; nv + 1];
    for &v in real {
        offsets[v as usize + 1] += 1;
    }
    for v in 0..nv {
        offsets[v + 1] += offsets[v];
    }
    let mut fill = offsets.clone();
    let mut of_vertex = vec![0u32; real.len()];
    for (node, &v) in real.iter().enumerate() {
        of_vertex[fill[v as usize]] = node as u32;
        fill[v as usize] += 1;
    }
    let constraints = constraints
        .into_iter()
        .map(|mut c| {
            c.nodes = c
                .nodes
                .iter()
                .flat_map(|&v| {
                    of_vertex[offsets[v as usize]..offsets[v as usize + 1]]
                        .iter()
                        .copied()
                })
                .collect();
            c
        })
        .collect();
    let mut out = Vec::with_capacity(loads.len());
    for l in loads {
        let mut faces = Vec::with_capacity(l.faces.len());
        for f in &l.faces {
            let face = topo
                .face_of(*f)
                .filter(|g| g.is_boundary())
                .ok_or_else(|| CouplingError::NotOnBoundary {
                    load: l.name.clone(),
                    face: *f,
                })?;
            let tet = face.tet.0 as usize;
            faces.push(f.map(|v| {
                let k = mesh.tets[tet].iter().position(|&w| w == v).unwrap_or(0);
                fdem.tets[tet][k]
            }));
        }
        out.push(FaceLoad::new(
            l.name.clone(),
            faces,
            l.kind,
            l.amplitude.clone(),
            &fdem.nodes,
        ));
    }
    Ok((constraints, out))
}

/// Carries force-controlled platens over to the split nodes: each holds every split node of its
/// vertices, as a constraint does.
pub(crate) fn carry_platens(
    mesh: &TetMesh,
    topo: &Topology,
    fdem: &FdemMesh,
    platens: &mut [Platen],
) -> Result<(), CouplingError> {
    let as_constraints = platens
        .iter()
        .map(|p| Constraint {
            name: p.name.clone(),
            nodes: p.nodes.clone(),
            axes: [false; 3],
            velocity: [0.0; 3],
            gradient: None,
            amplitude: p.amplitude.clone(),
        })
        .collect();
    let (carried, _) = carry_boundaries(mesh, topo, fdem, as_constraints, Vec::new())?;
    for (p, c) in platens.iter_mut().zip(carried) {
        p.nodes = c.nodes;
    }
    Ok(())
}

/// The walls the injections' pressures load (a borehole's surface), on the split nodes like face
/// loads: per injection, its faces (empty for an injection without a wall).
pub(crate) fn injection_walls(
    mesh: &TetMesh,
    topo: &Topology,
    fdem: &FdemMesh,
    fc: &FractureFlowConfig,
) -> Result<Vec<Vec<[u32; 3]>>, CouplingError> {
    let walls = fc
        .injections
        .iter()
        .map(|inj| {
            FaceLoad::new(
                inj.name.clone(),
                inj.wall.clone(),
                hfdem_mech::FaceLoadKind::Pressure(0.0),
                hfdem_mech::Amplitude::Constant,
                &mesh.vertices,
            )
        })
        .collect();
    let (_, walls) = carry_boundaries(mesh, topo, fdem, Vec::new(), walls)?;
    Ok(walls.into_iter().map(|w| w.faces).collect())
}

/// Fills in the nodes of each region constraint (every node of the region's tetrahedra) and
/// appends them to `constraints`.
pub(crate) fn add_region_constraints(
    mesh: &TetMesh,
    tet_nodes: &[[u32; 4]],
    region_constraints: Vec<(u32, Constraint)>,
    constraints: &mut Vec<Constraint>,
) {
    for (r, mut c) in region_constraints {
        let mut held: Vec<u32> = tet_nodes
            .iter()
            .zip(&mesh.tet_region)
            .filter(|(_, tr)| **tr == r)
            .flat_map(|(n, _)| *n)
            .collect();
        held.sort_unstable();
        held.dedup();
        c.nodes = held;
        constraints.push(c);
    }
}

/// Gives every node of each listed region its initial velocity (m/s).
pub(crate) fn set_initial_velocity(
    mesh: &TetMesh,
    tet_nodes: &[[u32; 4]],
    initial: &[(u32, [f64; 3])],
    state: &mut NodalState,
) {
    for &(r, v) in initial {
        for (t, tn) in tet_nodes.iter().enumerate() {
            if mesh.tet_region[t] == r {
                for &n in tn {
                    state.velocity[n as usize] = v;
                }
            }
        }
    }
}

/// A face of the solid's free surface (its split-node triangle) and the tetrahedron it bounds.
pub(crate) type SurfaceFace = ([u32; 3], u32);

/// The free-surface triangles of the mesh on the model's nodes, each with its tetrahedron: what
/// general contact searches besides the broken joints' faces.
pub(crate) fn free_surface(topo: &Topology, tet_nodes: &[[u32; 4]]) -> Vec<SurfaceFace> {
    topo.faces
        .iter()
        .filter(|f| f.is_boundary())
        .map(|f| {
            let (t, lf) = f.tet;
            let local = hfdem_mesh::LOCAL_FACES[lf as usize];
            (
                [local[0], local[1], local[2]].map(|k| tet_nodes[t as usize][k]),
                t,
            )
        })
        .collect()
}
