//! Element quality: volume range, dihedral angles and aspect ratio, and the slivers.
//!
//! What makes a linear tetrahedron bad for a finite-element solution is a dihedral angle near
//! 180° (slivers and caps: the gradient inside it is badly interpolated and it may invert under a
//! small perturbation), not a small angle alone (Shewchuk 2002, "What is a good linear finite
//! element?"; Babuška & Aziz 1976's maximum-angle condition). The flat but right-angled
//! tetrahedra of a graded or layered box — each a Kuhn orthoscheme of a flat cell, no dihedral
//! angle above 90° — interpolate well; they only shorten the explicit step by their smallest
//! altitude, which the stable step already uses. So slivers are named by their largest dihedral
//! angle, and flat elements are counted apart.

use crate::TetMesh;
use crate::tetmesh::{cross, dot, norm, sub};
use crate::topology::LOCAL_FACES;

/// Quality measures of one tetrahedron.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TetQuality {
    /// Signed volume (m³).
    pub volume: f64,
    /// Smallest of the six dihedral angles (degrees); 70.53° for the regular tetrahedron.
    pub min_dihedral_deg: f64,
    /// Largest of the six dihedral angles (degrees); 70.53° for the regular tetrahedron, 90° for
    /// a Kuhn orthoscheme of a box, near 180° for a sliver or a cap.
    pub max_dihedral_deg: f64,
    /// Radius ratio R / (3 r) (circumradius over three inradii): 1 for the regular tetrahedron,
    /// growing without bound for slivers and needles.
    pub aspect: f64,
    /// Smallest altitude (3V / largest face area), the length that sets the stable time step (m).
    pub min_altitude: f64,
}

/// Quality of tetrahedron with vertices `x`.
pub fn tet_quality(x: [[f64; 3]; 4]) -> TetQuality {
    let volume = crate::tet_volume(x[0], x[1], x[2], x[3]);
    let mut normals = [[0.0; 3]; 4];
    let mut areas = [0.0; 4];
    for (l, lf) in LOCAL_FACES.iter().enumerate() {
        let n = cross(sub(x[lf[1]], x[lf[0]]), sub(x[lf[2]], x[lf[0]]));
        let a = norm(n);
        areas[l] = 0.5 * a;
        normals[l] = if a > 0.0 {
            [n[0] / a, n[1] / a, n[2] / a]
        } else {
            n
        };
    }
    let mut min_dihedral = f64::INFINITY;
    let mut max_dihedral = 0.0f64;
    for i in 0..4 {
        for j in (i + 1)..4 {
            // The edge (i, j) is shared by the faces opposite the two other vertices.
            let others: Vec<usize> = (0..4).filter(|&k| k != i && k != j).collect();
            let c = dot(normals[others[0]], normals[others[1]]).clamp(-1.0, 1.0);
            let angle = std::f64::consts::PI - c.acos();
            min_dihedral = min_dihedral.min(angle);
            max_dihedral = max_dihedral.max(angle);
        }
    }
    let area_sum: f64 = areas.iter().sum();
    let amax = areas.iter().cloned().fold(0.0, f64::max);
    let inradius = 3.0 * volume.abs() / area_sum;
    let (a, b, c) = (sub(x[1], x[0]), sub(x[2], x[0]), sub(x[3], x[0]));
    let num = [0, 1, 2].map(|k| {
        dot(a, a) * cross(b, c)[k] + dot(b, b) * cross(c, a)[k] + dot(c, c) * cross(a, b)[k]
    });
    let circumradius = norm(num) / (12.0 * volume.abs());
    TetQuality {
        volume,
        min_dihedral_deg: min_dihedral.to_degrees(),
        max_dihedral_deg: max_dihedral.to_degrees(),
        aspect: circumradius / (3.0 * inradius),
        min_altitude: 3.0 * volume.abs() / amax,
    }
}

/// A summary of the quality of a whole mesh.
#[derive(Clone, Debug, PartialEq)]
pub struct QualityReport {
    pub tets: usize,
    pub volume_min: f64,
    pub volume_max: f64,
    pub min_dihedral_deg: f64,
    pub max_dihedral_deg: f64,
    pub max_aspect: f64,
    pub min_altitude: f64,
    /// Tetrahedra with a dihedral angle above the sliver threshold (slivers and caps), worst
    /// first: `(element, max dihedral in degrees, aspect)`.
    pub slivers: Vec<(usize, f64, f64)>,
    pub sliver_threshold_deg: f64,
    /// Tetrahedra that are flat (a dihedral angle below [`FLAT_DIHEDRAL_DEG`]) but no sliver:
    /// anisotropic, well-shaped elements.
    pub flat: usize,
}

/// Default threshold on the largest dihedral angle above which an element counts as a sliver
/// (or a cap).
pub const SLIVER_DIHEDRAL_DEG: f64 = 165.0;

/// A dihedral angle below which an element is counted as flat.
pub const FLAT_DIHEDRAL_DEG: f64 = 5.0;

/// Quality report of `mesh`, naming the elements with a dihedral angle above
/// `sliver_threshold_deg`.
pub fn report(mesh: &TetMesh, sliver_threshold_deg: f64) -> QualityReport {
    let mut r = QualityReport {
        tets: mesh.tets.len(),
        volume_min: f64::INFINITY,
        volume_max: f64::NEG_INFINITY,
        min_dihedral_deg: f64::INFINITY,
        max_dihedral_deg: 0.0,
        max_aspect: 0.0,
        min_altitude: f64::INFINITY,
        slivers: Vec::new(),
        sliver_threshold_deg,
        flat: 0,
    };
    for t in 0..mesh.tets.len() {
        let q = tet_quality(mesh.tet_vertices(t));
        r.volume_min = r.volume_min.min(q.volume);
        r.volume_max = r.volume_max.max(q.volume);
        r.min_dihedral_deg = r.min_dihedral_deg.min(q.min_dihedral_deg);
        r.max_dihedral_deg = r.max_dihedral_deg.max(q.max_dihedral_deg);
        r.max_aspect = r.max_aspect.max(q.aspect);
        r.min_altitude = r.min_altitude.min(q.min_altitude);
        if q.max_dihedral_deg > sliver_threshold_deg {
            r.slivers.push((t, q.max_dihedral_deg, q.aspect));
        } else if q.min_dihedral_deg < FLAT_DIHEDRAL_DEG {
            r.flat += 1;
        }
    }
    r.slivers.sort_by(|a, b| b.1.total_cmp(&a.1));
    r
}

impl std::fmt::Display for QualityReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(f, "tetrahedra:          {}", self.tets)?;
        writeln!(
            f,
            "volume:              {:.4e} .. {:.4e} m³",
            self.volume_min, self.volume_max
        )?;
        writeln!(
            f,
            "dihedral angles:     {:.2}° .. {:.2}°",
            self.min_dihedral_deg, self.max_dihedral_deg
        )?;
        writeln!(f, "max aspect (R/3r):   {:.3}", self.max_aspect)?;
        writeln!(f, "min altitude:        {:.4e} m", self.min_altitude)?;
        writeln!(
            f,
            "flat (< {FLAT_DIHEDRAL_DEG}°, none > {}°): {} (anisotropic and well-shaped: accurate; their smallest altitude sets the step)",
            self.sliver_threshold_deg, self.flat
        )?;
        write!(
            f,
            "slivers (> {}°):     {}",
            self.sliver_threshold_deg,
            self.slivers.len()
        )?;
        for (t, d, a) in self.slivers.iter().take(10) {
            write!(
                f,
                "\n  tetrahedron {t}: max dihedral {d:.3}°, aspect {a:.1}"
            )?;
        }
        if self.slivers.len() > 10 {
            write!(f, "\n  … and {} more", self.slivers.len() - 10)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regular_tetrahedron_has_textbook_quality() {
        let s = 1.0 / 2f64.sqrt();
        let x = [[1., 0., -s], [-1., 0., -s], [0., 1., s], [0., -1., s]];
        let x = if crate::tet_volume(x[0], x[1], x[2], x[3]) < 0.0 {
            [x[0], x[2], x[1], x[3]]
        } else {
            x
        };
        let q = tet_quality(x);
        assert!((q.min_dihedral_deg - (1.0f64 / 3.0).acos().to_degrees()).abs() < 1e-9);
        assert!((q.aspect - 1.0).abs() < 1e-12);
        assert!((q.max_dihedral_deg - q.min_dihedral_deg).abs() < 1e-9);
    }

    #[test]
    fn the_generators_graded_box_is_flat_far_out_but_has_no_sliver() {
        // cells of aspect up to ≈ 40 far from the plane (1 mm at it, 1.2× per cell): flat
        // elements, each a Kuhn orthoscheme, no dihedral angle above 90°
        use crate::generate::{BoxSpec, Focus, Grading, box_mesh};
        let m = box_mesh(&BoxSpec {
            cells: [4, 4, 40],
            max: [1.0, 1.0, 0.3],
            grading: Some(Grading {
                focus: Focus::Plane { axis: 2, at: 0.15 },
                ratio: 1.2,
            }),
            ..BoxSpec::default()
        })
        .unwrap();
        let r = report(&m, SLIVER_DIHEDRAL_DEG);
        assert!(r.min_dihedral_deg < FLAT_DIHEDRAL_DEG, "{r}");
        assert!(r.flat > 0, "{r}");
        assert!(r.max_dihedral_deg <= 90.0 + 1e-9, "{r}");
        assert!(r.slivers.is_empty(), "{r}");
    }

    #[test]
    fn sliver_is_named() {
        let mut m = crate::generate::box_mesh(&crate::generate::BoxSpec::default()).unwrap();
        // a nearly flat tetrahedron appended to the mesh
        let base = m.vertices.len() as u32;
        m.vertices
            .extend([[5., 0., 0.], [6., 0., 0.], [5., 1., 0.], [5.5, 0.5, 0.01]]);
        m.tets.push([base, base + 1, base + 2, base + 3]);
        let r = report(&m, SLIVER_DIHEDRAL_DEG);
        assert_eq!(r.slivers.len(), 1);
        assert_eq!(r.slivers[0].0, m.tets.len() - 1);
        assert!(
            r.to_string()
                .contains(&format!("tetrahedron {}", m.tets.len() - 1))
        );
    }
}
