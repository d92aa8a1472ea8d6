//! The FDEM split: fracturable regions get their own nodes per tetrahedron and a 6-node joint on
//! every internal face; continuum regions keep shared nodes (docs/design.md §3.2).

use crate::topology::LOCAL_FACES;
use crate::{TetMesh, Topology};

/// A joint between two tetrahedra: face `a` of `tet_a` (ordered so its right-hand normal points out
/// of `tet_a`, into `tet_b`) and face `b` of `tet_b`, with `a[i]` and `b[i]` split nodes of the same
/// geometric vertex.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct JointFace {
    pub a: [u32; 3],
    pub b: [u32; 3],
    pub tet_a: u32,
    pub tet_b: u32,
}

/// A mesh after the FDEM split.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct FdemMesh {
    /// Reference positions of the (split) nodes (m).
    pub nodes: Vec<[f64; 3]>,
    /// The geometric vertex of every node (seepage and output work on vertices).
    pub node_vertex: Vec<u32>,
    /// Node indices of each tetrahedron (same order and orientation as the mesh's).
    pub tets: Vec<[u32; 4]>,
    /// The joints.
    pub joints: Vec<JointFace>,
    /// The ghost nodes of the mirror planes, numbered after every other node: each is the mirror
    /// image of a node on a mirror plane, the partner of its joint against the mirrored rock.
    #[serde(default)]
    pub ghosts: Vec<Ghost>,
}

/// A ghost node: the mirror image of node `real` in mirror plane `plane` (index into the planes
/// given to [`split`]). It belongs to no tetrahedron; a mirror joint's face A is made of ghosts,
/// its tetrahedron A is its tetrahedron B (the mirrored rock's is the same one, reflected).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Ghost {
    pub node: u32,
    pub real: u32,
    pub plane: u32,
}

/// A plane of symmetry on the boundary of the mesh, normal to axis `axis` at coordinate `at` (m):
/// the rock beyond it is the mesh's mirror image, and the boundary faces on it (`faces`: the
/// tetrahedron and its local face) carry joints against that image — the fracture on a plane of
/// symmetry, modelled on one side.
#[derive(Clone, Debug, PartialEq)]
pub struct MirrorPlane {
    pub axis: usize,
    pub at: f64,
    pub faces: Vec<(u32, u8)>,
}

impl MirrorPlane {
    /// The mirror plane of the boundary faces `faces` (mesh vertices): every face on the boundary
    /// of the mesh and every vertex on one plane x, y or z = const (within 1e-9 of the mesh's
    /// extent). The reason otherwise.
    pub fn of_faces(
        mesh: &TetMesh,
        topo: &Topology,
        faces: &[[u32; 3]],
    ) -> Result<MirrorPlane, String> {
        let Some(first) = faces.first() else {
            return Err("it has no faces".into());
        };
        let (lo, hi) = mesh.bounding_box();
        let extent = (0..3).map(|a| hi[a] - lo[a]).fold(0.0, f64::max);
        let tol = 1e-9 * extent;
        let p0 = mesh.vertices[first[0] as usize];
        let on = |axis: usize| {
            faces
                .iter()
                .flatten()
                .all(|&v| (mesh.vertices[v as usize][axis] - p0[axis]).abs() <= tol)
        };
        let Some(axis) = (0..3).find(|&a| on(a)) else {
            return Err("its vertices do not lie on one plane x, y or z = const".into());
        };
        let mut out = Vec::with_capacity(faces.len());
        for f in faces {
            match topo.face_of(*f) {
                Some(g) if g.is_boundary() => out.push(g.tet),
                _ => {
                    return Err(format!(
                        "its face of vertices {f:?} is not on the boundary of the mesh"
                    ));
                }
            }
        }
        Ok(MirrorPlane {
            axis,
            at: p0[axis],
            faces: out,
        })
    }

    /// The mirror image of `p`.
    pub fn reflect(&self, p: [f64; 3]) -> [f64; 3] {
        let mut q = p;
        q[self.axis] = 2.0 * self.at - p[self.axis];
        q
    }
}

/// Splits `mesh`: tetrahedra of regions with `fracturable[region]` get their own four nodes; the
/// others share one node per vertex (per region when `interfaces`). Every internal face with a
/// fracturable tetrahedron on at least one side gets a joint, and with `interfaces` every face
/// between two regions too (a bedding plane, or a weak contact between two materials). Every face
/// of a mirror plane gets a joint against its mirror image: face A on ghost nodes, one per node
/// of the plane's faces, at the mirror image of that node.
pub fn split(
    mesh: &TetMesh,
    topo: &Topology,
    fracturable: &[bool],
    interfaces: bool,
    mirrors: &[MirrorPlane],
) -> FdemMesh {
    let frac = |t: usize| {
        fracturable
            .get(mesh.tet_region[t] as usize)
            .copied()
            .unwrap_or(false)
    };
    let clusters = if interfaces {
        mesh.regions.len().max(1)
    } else {
        1
    };
    let nv = mesh.vertices.len();
    let mut nodes = Vec::new();
    let mut node_vertex = Vec::new();
    let mut shared = vec![u32::MAX; nv * clusters];
    let mut tets = Vec::with_capacity(mesh.tets.len());
    for (t, tet) in mesh.tets.iter().enumerate() {
        let cluster = if interfaces {
            mesh.tet_region[t] as usize
        } else {
            0
        };
        let mut n = [0u32; 4];
        for (k, &v) in tet.iter().enumerate() {
            let slot = cluster * nv + v as usize;
            if frac(t) || shared[slot] == u32::MAX {
                let id = nodes.len() as u32;
                nodes.push(mesh.vertices[v as usize]);
                node_vertex.push(v);
                if !frac(t) {
                    shared[slot] = id;
                }
                n[k] = id;
            } else {
                n[k] = shared[slot];
            }
        }
        tets.push(n);
    }
    let mut joints = Vec::new();
    for f in topo.internal_faces() {
        let Some((tb, _)) = f.other else { continue };
        let (ta, la) = f.tet;
        let between = interfaces && mesh.tet_region[ta as usize] != mesh.tet_region[tb as usize];
        if !frac(ta as usize) && !frac(tb as usize) && !between {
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
    let ghosts = mirror_joints(mirrors, &tets, &mut nodes, &mut node_vertex, &mut joints);
    FdemMesh {
        nodes,
        node_vertex,
        tets,
        joints,
        ghosts,
    }
}

/// The ghost nodes and joints of the mirror planes: a ghost per node of a plane's faces (at the
/// node's image, on the node's vertex), and per face a joint whose face A is the ghosts' — ordered
/// against the tetrahedron's outward face, so that its normal points from A into the rock.
fn mirror_joints(
    mirrors: &[MirrorPlane],
    tets: &[[u32; 4]],
    nodes: &mut Vec<[f64; 3]>,
    node_vertex: &mut Vec<u32>,
    joints: &mut Vec<JointFace>,
) -> Vec<Ghost> {
    let mut ghosts = Vec::new();
    for (p, plane) in mirrors.iter().enumerate() {
        let mut ghost_of = std::collections::HashMap::new();
        for &(t, local) in &plane.faces {
            let lf = LOCAL_FACES[local as usize];
            let b = [lf[0], lf[2], lf[1]].map(|k| tets[t as usize][k]);
            let a = b.map(|real| {
                *ghost_of.entry(real).or_insert_with(|| {
                    let node = nodes.len() as u32;
                    nodes.push(plane.reflect(nodes[real as usize]));
                    node_vertex.push(node_vertex[real as usize]);
                    ghosts.push(Ghost {
                        node,
                        real,
                        plane: p as u32,
                    });
                    node
                })
            });
            joints.push(JointFace {
                a,
                b,
                tet_a: t,
                tet_b: t,
            });
        }
    }
    ghosts
}

impl FdemMesh {
    /// Whether node `n` is a ghost (the mirror image of a node on a mirror plane).
    pub fn is_ghost(&self, n: u32) -> bool {
        n as usize >= self.nodes.len() - self.ghosts.len()
    }

    /// The geometric vertices of joint `j`'s face (sorted).
    pub fn joint_vertices(&self, j: usize) -> [u32; 3] {
        let mut v = self.joints[j].a.map(|n| self.node_vertex[n as usize]);
        v.sort_unstable();
        v
    }

    /// Joints on the disc of `radius` about `center` with unit `normal`: the three vertices within
    /// `tolerance` of the disc's plane and the centroid within the radius.
    pub fn joints_on_disc(
        &self,
        center: [f64; 3],
        normal: [f64; 3],
        radius: f64,
        tolerance: f64,
    ) -> Vec<usize> {
        let len = (normal[0] * normal[0] + normal[1] * normal[1] + normal[2] * normal[2]).sqrt();
        let n = normal.map(|c| c / len);
        let off = |q: [f64; 3]| [q[0] - center[0], q[1] - center[1], q[2] - center[2]];
        let height = |q: [f64; 3]| {
            let d = off(q);
            d[0] * n[0] + d[1] * n[1] + d[2] * n[2]
        };
        (0..self.joints.len())
            .filter(|&j| {
                let p = self.joints[j].a.map(|i| self.nodes[i as usize]);
                if p.iter().any(|q| height(*q).abs() > tolerance) {
                    return false;
                }
                let c: [f64; 3] = std::array::from_fn(|k| (p[0][k] + p[1][k] + p[2][k]) / 3.0);
                let d = off(c);
                let along = height(c);
                d[0] * d[0] + d[1] * d[1] + d[2] * d[2] - along * along <= radius * radius
            })
            .collect()
    }

    /// Joints on a planar polygon (`corners` in order, at least three, m): the three vertices within
    /// `tolerance` of the polygon's plane (its normal by Newell's method) and the centroid inside the
    /// polygon (even–odd rule in the plane). Empty when the corners span no plane.
    pub fn joints_on_polygon(&self, corners: &[[f64; 3]], tolerance: f64) -> Vec<usize> {
        let n = corners.len();
        if n < 3 {
            return Vec::new();
        }
        // Newell's normal and the centre of the corners
        let mut nrm = [0.0; 3];
        let mut c = [0.0; 3];
        for i in 0..n {
            let (p, q) = (corners[i], corners[(i + 1) % n]);
            nrm[0] += (p[1] - q[1]) * (p[2] + q[2]);
            nrm[1] += (p[2] - q[2]) * (p[0] + q[0]);
            nrm[2] += (p[0] - q[0]) * (p[1] + q[1]);
            for k in 0..3 {
                c[k] += p[k] / n as f64;
            }
        }
        let len = (nrm[0] * nrm[0] + nrm[1] * nrm[1] + nrm[2] * nrm[2]).sqrt();
        if len == 0.0 {
            return Vec::new();
        }
        let nrm = nrm.map(|v| v / len);
        // an in-plane basis (e1, e2)
        let pick = if nrm[0].abs() < 0.9 {
            [1.0, 0.0, 0.0]
        } else {
            [0.0, 1.0, 0.0]
        };
        use hfdem_geom::{cross, dot};
        let e1 = {
            let v = cross(nrm, pick);
            let l = dot(v, v).sqrt();
            v.map(|x| x / l)
        };
        let e2 = cross(nrm, e1);
        let plane = |q: [f64; 3]| {
            let d = [q[0] - c[0], q[1] - c[1], q[2] - c[2]];
            (dot(d, e1), dot(d, e2), dot(d, nrm))
        };
        let poly: Vec<(f64, f64)> = corners
            .iter()
            .map(|&q| {
                let (u, v, _) = plane(q);
                (u, v)
            })
            .collect();
        let inside = |u: f64, v: f64| {
            let mut odd = false;
            for i in 0..poly.len() {
                let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
                if (a.1 > v) != (b.1 > v) && u < a.0 + (v - a.1) * (b.0 - a.0) / (b.1 - a.1) {
                    odd = !odd;
                }
            }
            odd
        };
        (0..self.joints.len())
            .filter(|&j| {
                let p = self.joints[j].a.map(|i| self.nodes[i as usize]);
                if p.iter().any(|q| plane(*q).2.abs() > tolerance) {
                    return false;
                }
                let cen: [f64; 3] = std::array::from_fn(|k| (p[0][k] + p[1][k] + p[2][k]) / 3.0);
                let (u, v, _) = plane(cen);
                inside(u, v)
            })
            .collect()
    }

    /// Joints whose face is a triangle of the named surface `surface` of `mesh`.
    pub fn joints_on_surface(&self, mesh: &TetMesh, surface: u32) -> Vec<usize> {
        let mut keys: Vec<[u32; 3]> = mesh
            .faces
            .iter()
            .filter(|f| f.surface == surface)
            .map(|f| {
                let mut k = f.vertices;
                k.sort_unstable();
                k
            })
            .collect();
        keys.sort_unstable();
        (0..self.joints.len())
            .filter(|&j| keys.binary_search(&self.joint_vertices(j)).is_ok())
            .collect()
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
        let s = split(&mesh, &topo, &[true], false, &[]);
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
            let n = hfdem_geom::area_vector(a0, a1, a2);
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
    fn a_mirror_plane_gets_ghosts_at_its_nodes_images_and_joints_facing_the_rock() {
        let mesh = box_mesh(&BoxSpec {
            min: [0.0, 0.0, 2.0],
            max: [1.0, 1.0, 3.0],
            cells: [2, 2, 2],
            ..BoxSpec::default()
        })
        .unwrap();
        let topo = Topology::build(&mesh);
        let on = |z: f64| -> Vec<[u32; 3]> {
            topo.boundary_faces()
                .filter(|f| {
                    f.vertices
                        .iter()
                        .all(|&v| mesh.vertices[v as usize][2] == z)
                })
                .map(|f| f.vertices)
                .collect()
        };
        let plane = MirrorPlane::of_faces(&mesh, &topo, &on(2.0)).unwrap();
        assert_eq!((plane.axis, plane.at, plane.faces.len()), (2, 2.0, 8));
        let s = split(&mesh, &topo, &[false], false, std::slice::from_ref(&plane));
        // a continuum region: one node per vertex, and a ghost per node of the plane (3 × 3)
        assert_eq!(s.ghosts.len(), 9);
        assert_eq!(s.nodes.len(), mesh.vertices.len() + 9);
        assert_eq!(s.joints.len(), 8);
        for g in &s.ghosts {
            assert!(s.is_ghost(g.node) && !s.is_ghost(g.real) && g.real < g.node);
            assert_eq!(
                s.node_vertex[g.node as usize],
                s.node_vertex[g.real as usize]
            );
            let (p, q) = (s.nodes[g.node as usize], s.nodes[g.real as usize]);
            assert_eq!([p[0], p[1], p[2] - 2.0], [q[0], q[1], 2.0 - q[2]]);
        }
        for j in &s.joints {
            assert_eq!(j.tet_a, j.tet_b);
            assert!(j.a.iter().all(|&n| s.is_ghost(n)) && j.b.iter().all(|&n| !s.is_ghost(n)));
            // face A's normal points into the rock (+z)
            let p = |i: u32| s.nodes[i as usize];
            let n = hfdem_geom::area_vector(p(j.a[0]), p(j.a[1]), p(j.a[2]));
            assert!(n[2] > 0.0);
        }
        // refused: a face inside the mesh, faces off one plane, no faces
        let inner: Vec<[u32; 3]> = topo
            .internal_faces()
            .filter(|f| {
                f.vertices
                    .iter()
                    .all(|&v| mesh.vertices[v as usize][2] == 2.5)
            })
            .map(|f| f.vertices)
            .collect();
        let e = MirrorPlane::of_faces(&mesh, &topo, &inner).unwrap_err();
        assert!(e.contains("not on the boundary"), "{e}");
        let mut two = on(2.0);
        two.extend(on(3.0));
        let e = MirrorPlane::of_faces(&mesh, &topo, &two).unwrap_err();
        assert!(e.contains("one plane"), "{e}");
        assert!(MirrorPlane::of_faces(&mesh, &topo, &[]).is_err());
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
        let s = split(&mesh, &topo, &[false, true], false, &[]);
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
        let c = split(&mesh, &topo, &[false, false], false, &[]);
        assert!(c.joints.is_empty());
        assert_eq!(c.nodes.len(), mesh.vertices.len());
        // interfaces only: the 2×2 squares of z = 0.5, two triangles each
        let i = split(&mesh, &topo, &[false, false], true, &[]);
        assert_eq!(i.joints.len(), 8);
        assert_eq!(i.nodes.len(), 2 * 18);
        assert!(i.joints.iter().all(|j| {
            j.a.iter()
                .all(|&n| (i.nodes[n as usize][2] - 0.5).abs() < 1e-12)
        }));
        // a disc of radius 0.3 about the centre of z = 0.5 holds the triangles whose centroid is inside
        let d = i.joints_on_disc([0.5, 0.5, 0.5], [0.0, 0.0, 2.0], 0.3, 1e-9);
        assert!(!d.is_empty() && d.len() < 8);
        // a square polygon over the whole plane takes all 8; one over the x < 0.5 half takes 4
        let all = i.joints_on_polygon(
            &[
                [0.0, 0.0, 0.5],
                [1.0, 0.0, 0.5],
                [1.0, 1.0, 0.5],
                [0.0, 1.0, 0.5],
            ],
            1e-9,
        );
        assert_eq!(all.len(), 8);
        let half = i.joints_on_polygon(
            &[
                [0.0, 0.0, 0.5],
                [0.5, 0.0, 0.5],
                [0.5, 1.0, 0.5],
                [0.0, 1.0, 0.5],
            ],
            1e-9,
        );
        assert_eq!(half.len(), 4);
        // off the plane: none
        assert!(
            i.joints_on_polygon(&[[0.0, 0.0, 0.7], [1.0, 0.0, 0.7], [1.0, 1.0, 0.7]], 1e-9)
                .is_empty()
        );
    }
}
