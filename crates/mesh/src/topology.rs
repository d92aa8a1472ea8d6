//! Faces, face → tetrahedra, boundary faces and vertex → tetrahedra of a [`TetMesh`].

use crate::TetMesh;

/// Local faces of a tetrahedron (vertex positions within the element), each ordered so that its
/// right-hand normal points out of a positively oriented tetrahedron.
pub const LOCAL_FACES: [[usize; 3]; 4] = [[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]];

/// A triangle of the mesh with the one or two tetrahedra that share it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Face {
    /// Vertices, sorted ascending (the face key).
    pub vertices: [u32; 3],
    /// First tetrahedron and the local face index (0..4) in it.
    pub tet: (u32, u8),
    /// Second tetrahedron, `None` on the boundary.
    pub other: Option<(u32, u8)>,
}

impl Face {
    /// Whether only one tetrahedron has this face.
    pub fn is_boundary(&self) -> bool {
        self.other.is_none()
    }
}

/// Mesh connectivity derived once from the tetrahedra.
#[derive(Clone, Debug)]
pub struct Topology {
    /// Every distinct triangle, sorted by vertex key.
    pub faces: Vec<Face>,
    /// `vertex_tets[vertex_offsets[v]..vertex_offsets[v+1]]` are `(tet, local vertex)` pairs.
    pub vertex_offsets: Vec<u32>,
    /// See [`Topology::vertex_offsets`].
    pub vertex_tets: Vec<(u32, u8)>,
}

impl Topology {
    /// Builds faces by sorting the 4N element faces by key (O(N log N), no hashing).
    pub fn build(mesh: &TetMesh) -> Topology {
        let mut entries: Vec<([u32; 3], u32, u8)> = Vec::with_capacity(mesh.tets.len() * 4);
        for (t, tet) in mesh.tets.iter().enumerate() {
            for (l, lf) in LOCAL_FACES.iter().enumerate() {
                let mut key = [tet[lf[0]], tet[lf[1]], tet[lf[2]]];
                key.sort_unstable();
                entries.push((key, t as u32, l as u8));
            }
        }
        entries.sort_unstable();
        let mut faces = Vec::with_capacity(entries.len() / 2 + 8);
        let mut i = 0;
        while i < entries.len() {
            let (key, t, l) = entries[i];
            if i + 1 < entries.len() && entries[i + 1].0 == key {
                faces.push(Face {
                    vertices: key,
                    tet: (t, l),
                    other: Some((entries[i + 1].1, entries[i + 1].2)),
                });
                // A third element on the same face would be a non-manifold mesh; skip extras.
                i += 2;
                while i < entries.len() && entries[i].0 == key {
                    i += 1;
                }
            } else {
                faces.push(Face {
                    vertices: key,
                    tet: (t, l),
                    other: None,
                });
                i += 1;
            }
        }
        let nv = mesh.vertices.len();
        let mut counts = vec![0u32; nv + 1];
        for tet in &mesh.tets {
            for &v in tet {
                counts[v as usize + 1] += 1;
            }
        }
        for v in 0..nv {
            counts[v + 1] += counts[v];
        }
        let mut fill = counts.clone();
        let mut vertex_tets = vec![(0u32, 0u8); mesh.tets.len() * 4];
        for (t, tet) in mesh.tets.iter().enumerate() {
            for (l, &v) in tet.iter().enumerate() {
                let slot = &mut fill[v as usize];
                vertex_tets[*slot as usize] = (t as u32, l as u8);
                *slot += 1;
            }
        }
        Topology {
            faces,
            vertex_offsets: counts,
            vertex_tets,
        }
    }

    /// The face of the three vertices `vertices` (in any order), if the mesh has it.
    pub fn face_of(&self, vertices: [u32; 3]) -> Option<&Face> {
        let mut key = vertices;
        key.sort_unstable();
        let i = self.faces.binary_search_by(|g| g.vertices.cmp(&key)).ok()?;
        Some(&self.faces[i])
    }

    /// The faces on the boundary of the mesh.
    pub fn boundary_faces(&self) -> impl Iterator<Item = &Face> {
        self.faces.iter().filter(|f| f.is_boundary())
    }

    /// The faces shared by two tetrahedra.
    pub fn internal_faces(&self) -> impl Iterator<Item = &Face> {
        self.faces.iter().filter(|f| !f.is_boundary())
    }

    /// `(tet, local vertex)` pairs of the tetrahedra around vertex `v`.
    pub fn tets_of_vertex(&self, v: usize) -> &[(u32, u8)] {
        &self.vertex_tets[self.vertex_offsets[v] as usize..self.vertex_offsets[v + 1] as usize]
    }

    /// The outward-oriented vertices of a face as seen from its first tetrahedron.
    pub fn oriented_face(mesh: &TetMesh, tet: u32, local: u8) -> [u32; 3] {
        let t = mesh.tets[tet as usize];
        let lf = LOCAL_FACES[local as usize];
        [t[lf[0]], t[lf[1]], t[lf[2]]]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generate::{BoxSpec, box_mesh};
    use crate::tetmesh::{cross, dot, sub};

    #[test]
    fn euler_characteristic_and_outward_faces() {
        let mesh = box_mesh(&BoxSpec {
            cells: [3, 2, 4],
            jitter: 0.3,
            ..BoxSpec::default()
        })
        .unwrap();
        let topo = Topology::build(&mesh);
        // Each tetrahedron has 4 faces: 4N = 2 F_int + F_bnd.
        let nb = topo.boundary_faces().count();
        let ni = topo.internal_faces().count();
        assert_eq!(4 * mesh.tets.len(), 2 * ni + nb);
        // Closed surface of a box: 2 triangles per boundary quad.
        assert_eq!(nb, 2 * 2 * (3 * 2 + 2 * 4 + 3 * 4));
        // Local faces point outwards: the normal points away from the opposite vertex.
        for t in 0..mesh.tets.len() {
            let x = mesh.tet_vertices(t);
            for (l, lf) in LOCAL_FACES.iter().enumerate() {
                let opposite = (0..4).find(|k| !lf.contains(k)).unwrap();
                assert_eq!(opposite, l);
                let n = cross(sub(x[lf[1]], x[lf[0]]), sub(x[lf[2]], x[lf[0]]));
                assert!(dot(n, sub(x[opposite], x[lf[0]])) < 0.0);
            }
        }
        // vertex -> tets covers every (tet, local) once
        let total: usize = (0..mesh.vertices.len())
            .map(|v| topo.tets_of_vertex(v).len())
            .sum();
        assert_eq!(total, 4 * mesh.tets.len());
    }
}
