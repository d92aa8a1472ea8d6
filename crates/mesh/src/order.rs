//! Renumbering a mesh for memory locality along a Hilbert curve.
//!
//! The explicit step streams over tetrahedra and joints and reads and writes the nodes each one
//! touches; when neighbours in space are neighbours in memory those reads hit the cache. A mesh in
//! an arbitrary order (a file written by another tool, merged parts) is put in that order by
//! sorting its tetrahedra along a Hilbert curve through their centroids and numbering the vertices
//! in the order the sorted tetrahedra first use them. The joints of the FDEM split follow, since
//! [`crate::Topology`] sorts faces by their vertex numbers.
//!
//! The curve is Skilling's transpose form of the Hilbert index (J. Skilling, "Programming the
//! Hilbert curve", AIP Conf. Proc. 707, 381 (2004)), 21 bits per axis.

use crate::TetMesh;

/// Bits per axis of the Hilbert key (3 × 21 = 63 bits in a `u64`).
const BITS: u32 = 21;

/// The Hilbert index of the integer point `x` (each coordinate below `2^bits`), `3 · bits` bits:
/// consecutive indices are face-adjacent cells of the `2^bits` grid.
pub fn hilbert_index(x: [u32; 3], bits: u32) -> u64 {
    debug_assert!((1..=BITS).contains(&bits));
    let mut x = x;
    let top = 1u32 << (bits - 1);
    // axes to transpose: undo the excess work of the reflections, from the top bit down
    let mut q = top;
    while q > 1 {
        let p = q - 1;
        for i in 0..3 {
            if x[i] & q != 0 {
                x[0] ^= p;
            } else {
                let t = (x[0] ^ x[i]) & p;
                x[0] ^= t;
                x[i] ^= t;
            }
        }
        q >>= 1;
    }
    // Gray encode
    x[1] ^= x[0];
    x[2] ^= x[1];
    let mut t = 0;
    q = top;
    while q > 1 {
        if x[2] & q != 0 {
            t ^= q - 1;
        }
        q >>= 1;
    }
    for xi in &mut x {
        *xi ^= t;
    }
    // interleave the transposed bits, most significant first
    let mut h = 0u64;
    for b in (0..bits).rev() {
        for xi in &x {
            h = (h << 1) | u64::from((xi >> b) & 1);
        }
    }
    h
}

impl TetMesh {
    /// Sorts the tetrahedra along a Hilbert curve through their centroids and numbers the
    /// vertices in the order the sorted tetrahedra first use them (a vertex no tetrahedron uses
    /// goes last, in its old order); region tags and tagged faces follow. Returns, for each new
    /// tetrahedron, its index before (to name an element in the source's numbering).
    ///
    /// Geometry, regions and surfaces are unchanged, so every result of a simulation is the same
    /// up to the order of floating-point sums.
    pub fn renumber_along_hilbert(&mut self) -> Vec<u32> {
        let n = self.tets.len();
        if n == 0 {
            return Vec::new();
        }
        let (lo, hi) = self.bounding_box();
        let extent = (0..3).map(|a| hi[a] - lo[a]).fold(0.0, f64::max);
        let scale = if extent > 0.0 {
            f64::from((1u32 << BITS) - 1) / extent
        } else {
            0.0
        };
        let mut keyed: Vec<(u64, u32)> = (0..n)
            .map(|t| {
                let v = self.tet_vertices(t);
                let mut cell = [0u32; 3];
                for (a, c) in cell.iter_mut().enumerate() {
                    let mid = 0.25 * (v[0][a] + v[1][a] + v[2][a] + v[3][a]);
                    // in [0, 2^BITS − 1] by construction; `as` saturates a rounding excess
                    *c = ((mid - lo[a]) * scale) as u32;
                }
                (hilbert_index(cell, BITS), t as u32)
            })
            .collect();
        // stable on equal keys: tetrahedra in one curve cell keep their relative order
        keyed.sort_by_key(|&(k, _)| k);
        let source: Vec<u32> = keyed.into_iter().map(|(_, t)| t).collect();

        // vertices by first use in the new tetrahedron order
        let mut used = vec![false; self.vertices.len()];
        let mut order: Vec<u32> = Vec::with_capacity(self.vertices.len());
        for &t in &source {
            for &v in &self.tets[t as usize] {
                if !std::mem::replace(&mut used[v as usize], true) {
                    order.push(v);
                }
            }
        }
        order.extend((0..self.vertices.len() as u32).filter(|&v| !used[v as usize]));
        self.permute(&source, &order);
        source
    }

    /// Puts the mesh in a new order: new tetrahedron `i` is old `tets[i]`, new vertex `i` is old
    /// `vertices[i]` (both permutations); region tags and tagged faces follow.
    pub fn permute(&mut self, tets: &[u32], vertices: &[u32]) {
        debug_assert!(tets.len() == self.tets.len() && vertices.len() == self.vertices.len());
        let mut new_vertex = vec![0u32; vertices.len()];
        for (new, &old) in vertices.iter().enumerate() {
            new_vertex[old as usize] = new as u32;
        }
        self.vertices = vertices
            .iter()
            .map(|&v| self.vertices[v as usize])
            .collect();
        self.tets = tets
            .iter()
            .map(|&t| self.tets[t as usize].map(|v| new_vertex[v as usize]))
            .collect();
        self.tet_region = tets.iter().map(|&t| self.tet_region[t as usize]).collect();
        for f in &mut self.faces {
            f.vertices = f.vertices.map(|v| new_vertex[v as usize]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Topology;
    use crate::generate::{BoxSpec, box_mesh};

    #[test]
    fn consecutive_hilbert_cells_are_face_neighbours() {
        for bits in [1, 2, 3, 4] {
            let side = 1u32 << bits;
            let mut cells: Vec<(u64, [u32; 3])> = Vec::new();
            for x in 0..side {
                for y in 0..side {
                    for z in 0..side {
                        cells.push((hilbert_index([x, y, z], bits), [x, y, z]));
                    }
                }
            }
            cells.sort_by_key(|c| c.0);
            // a bijection onto 0 .. side³
            for (i, c) in cells.iter().enumerate() {
                assert_eq!(c.0, i as u64, "bits {bits}: index {i} missing");
            }
            for w in cells.windows(2) {
                let d: u32 = (0..3).map(|a| w[0].1[a].abs_diff(w[1].1[a])).sum();
                assert_eq!(
                    d, 1,
                    "bits {bits}: {:?} → {:?} is not a step",
                    w[0].1, w[1].1
                );
            }
        }
    }

    #[test]
    fn renumbering_keeps_the_geometry_and_the_surfaces() {
        let mut m = box_mesh(&BoxSpec {
            cells: [5, 4, 3],
            jitter: 0.2,
            ..BoxSpec::default()
        })
        .unwrap();
        let before = m.clone();
        let source = m.renumber_along_hilbert();
        let mut sorted = source.clone();
        sorted.sort_unstable();
        assert_eq!(sorted, (0..before.tets.len() as u32).collect::<Vec<_>>());
        assert_ne!(
            source, sorted,
            "a lexicographic box is not in Hilbert order"
        );
        for (t, &s) in source.iter().enumerate() {
            assert_eq!(m.tet_vertices(t), before.tet_vertices(s as usize));
            assert_eq!(m.tet_region[t], before.tet_region[s as usize]);
        }
        assert!((m.total_volume() - before.total_volume()).abs() < 1e-14);
        for s in 0..m.surfaces.len() as u32 {
            let pts = |mesh: &TetMesh| {
                let mut p: Vec<[u64; 3]> = mesh
                    .surface_vertices(s)
                    .iter()
                    .map(|&v| mesh.vertices[v as usize].map(f64::to_bits))
                    .collect();
                p.sort_unstable();
                p
            };
            assert_eq!(pts(&m), pts(&before), "surface {}", m.surfaces[s as usize]);
        }
        let (a, b) = (Topology::build(&m), Topology::build(&before));
        assert_eq!(a.faces.len(), b.faces.len());
        assert_eq!(a.boundary_faces().count(), b.boundary_faces().count());
    }
}
