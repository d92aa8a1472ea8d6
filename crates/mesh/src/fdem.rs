//! The FDEM split: fracturable regions get their own nodes per tetrahedron and a 6-node joint on
//! every internal face; continuum regions keep shared nodes (DESIGN §3.2).

use crate::topology::LOCAL_FACES;
use crate::{TetMesh, Topology};

/// A joint between two tetrahedra: face `a` of `tet_a` (ordered so its right-hand normal points out
/// of `tet_a`, into `tet_b`) and face `b` of `tet_b`, with `a[i]` and `b[i]` split nodes of the same
/// geometric vertex.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct JointFace {
    pub a: [u32; 3],
    pub b: [u32; 3],
    pub tet_a: u32,
    pub tet_b: u32,
}

/// A mesh after the FDEM split.
#[derive(Clone, Debug)]
pub struct FdemMesh {
    /// Reference positions of the (split) nodes (m).
    pub nodes: Vec<[f64; 3]>,
    /// The geometric vertex of every node (seepage and output work on vertices).
    pub node_vertex: Vec<u32>,
    /// Node indices of each tetrahedron (same order and orientation as the mesh's).
    pub tets: Vec<[u32; 4]>,
    /// The joints.
    pub joints: Vec<JointFace>,
}

/// Splits `mesh`: tetrahedra of regions with `fracturable[region]` get their own four nodes; the
/// others share one node per vertex. Every internal face with a fracturable tetrahedron on at least
/// one side gets a joint.
pub fn split(mesh: &TetMesh, topo: &Topology, fracturable: &[bool]) -> FdemMesh {
    let frac = |t: usize| {
        fracturable
            .get(mesh.tet_region[t] as usize)
            .copied()
            .unwrap_or(false)
    };
    let mut nodes = Vec::new();
    let mut node_vertex = Vec::new();
    let mut shared = vec![u32::MAX; mesh.vertices.len()];
    let mut tets = Vec::with_capacity(mesh.tets.len());
    for (t, tet) in mesh.tets.iter().enumerate() {
        let mut n = [0u32; 4];
        for (k, &v) in tet.iter().enumerate() {
            if frac(t) || shared[v as usize] == u32::MAX {
                let id = nodes.len() as u32;
                nodes.push(mesh.vertices[v as usize]);
                node_vertex.push(v);
                if !frac(t) {
                    shared[v as usize] = id;
                }
                n[k] = id;
            } else {
                n[k] = shared[v as usize];
            }
        }
        tets.push(n);
    }
    let mut joints = Vec::new();
    for f in topo.internal_faces() {
        let Some((tb, _)) = f.other else { continue };
        let (ta, la) = f.tet;
        if !frac(ta as usize) && !frac(tb as usize) {
            continue;
        }
        let lf = LOCAL_FACES[la as usize];
        let a_local = [lf[0], lf[1], lf[2]];
        let verts_a = a_local.map(|k| mesh.tets[ta as usize][k]);
        let a = a_local.map(|k| tets[ta as usize][k]);
        let b = verts_a.map(|v| {
            let k = mesh.tets[tb as usize]
                .iter()
                .position(|&w| w == v)
                .unwrap_or(0);
            tets[tb as usize][k]
        });
        joints.push(JointFace {
            a,
            b,
            tet_a: ta,
            tet_b: tb,
        });
    }
    FdemMesh {
        nodes,
        node_vertex,
        tets,
        joints,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generate::{BoxSpec, box_mesh};

    #[test]
    fn fully_fracturable_box_has_a_joint_on_every_internal_face() {
        let mesh = box_mesh(&BoxSpec {
            cells: [2, 3, 2],
            jitter: 0.2,
            ..BoxSpec::default()
        })
        .unwrap();
        let topo = Topology::build(&mesh);
        let s = split(&mesh, &topo, &[true]);
        assert_eq!(s.nodes.len(), 4 * mesh.tets.len());
        assert_eq!(s.joints.len(), topo.internal_faces().count());
        for j in &s.joints {
            for i in 0..3 {
                // paired nodes sit on the same vertex
                assert_eq!(
                    s.node_vertex[j.a[i] as usize],
                    s.node_vertex[j.b[i] as usize]
                );
                assert_ne!(j.a[i], j.b[i]);
            }
            // face A's normal points away from tet A's fourth node
            let p = |i: u32| s.nodes[i as usize];
            let (a0, a1, a2) = (p(j.a[0]), p(j.a[1]), p(j.a[2]));
            let u = [a1[0] - a0[0], a1[1] - a0[1], a1[2] - a0[2]];
            let v = [a2[0] - a0[0], a2[1] - a0[1], a2[2] - a0[2]];
            let n = [
                u[1] * v[2] - u[2] * v[1],
                u[2] * v[0] - u[0] * v[2],
                u[0] * v[1] - u[1] * v[0],
            ];
            let other = s.tets[j.tet_a as usize]
                .iter()
                .copied()
                .find(|k| !j.a.contains(k))
                .unwrap();
            let q = p(other);
            assert!(n[0] * (q[0] - a0[0]) + n[1] * (q[1] - a0[1]) + n[2] * (q[2] - a0[2]) < 0.0);
        }
        // the split mesh keeps its volume and orientation
        let vol: f64 = s
            .tets
            .iter()
            .map(|t| {
                crate::tet_volume(
                    s.nodes[t[0] as usize],
                    s.nodes[t[1] as usize],
                    s.nodes[t[2] as usize],
                    s.nodes[t[3] as usize],
                )
            })
            .sum();
        assert!((vol - 1.0).abs() < 1e-12);
    }

    #[test]
    fn continuum_region_keeps_shared_nodes_and_interface_gets_joints() {
        let mut mesh = box_mesh(&BoxSpec {
            cells: [2, 2, 2],
            ..BoxSpec::default()
        })
        .unwrap();
        mesh.regions = vec!["lower".into(), "upper".into()];
        for t in 0..mesh.tets.len() {
            let zc: f64 = mesh.tet_vertices(t).iter().map(|v| v[2]).sum::<f64>() / 4.0;
            mesh.tet_region[t] = u32::from(zc > 0.5);
        }
        let topo = Topology::build(&mesh);
        let s = split(&mesh, &topo, &[false, true]);
        let upper = mesh.tet_region.iter().filter(|&&r| r == 1).count();
        let lower_vertices = 3 * 3 * 2; // z = 0 and z = 0.5 planes of the 3×3 grid
        assert_eq!(s.nodes.len(), 4 * upper + lower_vertices);
        // joints: every internal face touching the upper region
        let expect = topo
            .internal_faces()
            .filter(|f| {
                mesh.tet_region[f.tet.0 as usize] == 1
                    || mesh.tet_region[f.other.unwrap().0 as usize] == 1
            })
            .count();
        assert_eq!(s.joints.len(), expect);
        // no fracturable region: no joints, nodes = vertices
        let c = split(&mesh, &topo, &[false, false]);
        assert!(c.joints.is_empty());
        assert_eq!(c.nodes.len(), mesh.vertices.len());
    }
}
