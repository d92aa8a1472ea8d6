//! Element quality: volume range, minimum dihedral angle and aspect ratio, and the slivers.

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
    for i in 0..4 {
        for j in (i + 1)..4 {
            // The edge (i, j) is shared by the faces opposite the two other vertices.
            let others: Vec<usize> = (0..4).filter(|&k| k != i && k != j).collect();
            let c = dot(normals[others[0]], normals[others[1]]).clamp(-1.0, 1.0);
            let angle = std::f64::consts::PI - c.acos();
            min_dihedral = min_dihedral.min(angle);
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
    pub max_aspect: f64,
    pub min_altitude: f64,
    /// Tetrahedra whose minimum dihedral angle is below the sliver threshold, worst first:
    /// `(element, min dihedral in degrees, aspect)`.
    pub slivers: Vec<(usize, f64, f64)>,
    pub sliver_threshold_deg: f64,
}

/// Default threshold on the minimum dihedral angle below which an element counts as a sliver.
pub const SLIVER_DIHEDRAL_DEG: f64 = 5.0;

/// Quality report of `mesh`, naming the elements whose minimum dihedral angle is below
/// `sliver_threshold_deg`.
pub fn report(mesh: &TetMesh, sliver_threshold_deg: f64) -> QualityReport {
    let mut r = QualityReport {
        tets: mesh.tets.len(),
        volume_min: f64::INFINITY,
        volume_max: f64::NEG_INFINITY,
        min_dihedral_deg: f64::INFINITY,
        max_aspect: 0.0,
        min_altitude: f64::INFINITY,
        slivers: Vec::new(),
        sliver_threshold_deg,
    };
    for t in 0..mesh.tets.len() {
        let q = tet_quality(mesh.tet_vertices(t));
        r.volume_min = r.volume_min.min(q.volume);
        r.volume_max = r.volume_max.max(q.volume);
        r.min_dihedral_deg = r.min_dihedral_deg.min(q.min_dihedral_deg);
        r.max_aspect = r.max_aspect.max(q.aspect);
        r.min_altitude = r.min_altitude.min(q.min_altitude);
        if q.min_dihedral_deg < sliver_threshold_deg {
            r.slivers.push((t, q.min_dihedral_deg, q.aspect));
        }
    }
    r.slivers.sort_by(|a, b| a.1.total_cmp(&b.1));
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
        writeln!(f, "min dihedral angle:  {:.2}°", self.min_dihedral_deg)?;
        writeln!(f, "max aspect (R/3r):   {:.3}", self.max_aspect)?;
        writeln!(f, "min altitude:        {:.4e} m", self.min_altitude)?;
        write!(
            f,
            "slivers (< {}°):      {}",
            self.sliver_threshold_deg,
            self.slivers.len()
        )?;
        for (t, d, a) in self.slivers.iter().take(10) {
            write!(
                f,
                "\n  tetrahedron {t}: min dihedral {d:.3}°, aspect {a:.1}"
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
