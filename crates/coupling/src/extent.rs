//! How large a fracture is, measured on the joints: the area broken and the area softened (the
//! broken area and the process zone ahead of it), and the opening at the well. The run writes
//! these in `series.csv` and the verification compares them with the closed forms, so what
//! verify measures a user can recompute from a run's outputs.
//!
//! Each of a joint's three integration points stands for a third of its area: a point is broken
//! at damage 1 and softened at damage > 0. The size a closed form predicts lies between the two
//! (the tip of the equivalent linear-elastic crack lies inside the cohesive zone); the middle of
//! the process zone, half their sum, is the size compared (docs/hydraulic-fracture.md).

use hfdem_joint::{JointFrame, kinematics};

use crate::Model;
use crate::fracture::Site;

/// The extent of the fracture network of a model at one instant.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FractureExtent {
    /// Area of the joints' points at damage 1 (m², of the mesh as modelled: a quarter of the
    /// whole fracture under quarter symmetry).
    pub broken_area: f64,
    /// Area of the points at damage > 0: the broken area and the process zone (m²).
    pub softened_area: f64,
    /// The mean normal opening (m) of the joint points at the well vertex (NaN where none is).
    pub well_opening: f64,
}

impl Model {
    /// The mesh vertex of the first injection: the one nearest its point (`None` without a
    /// point injection).
    pub fn well_vertex(&self) -> Option<u32> {
        let f = self.fracture.as_ref()?;
        let Site::Point(at) = f.config.injections.first()?.site else {
            return None;
        };
        let v = &self.mesh.vertices;
        let d = |i: usize| (0..3).map(|k| (v[i][k] - at[k]).powi(2)).sum::<f64>();
        (0..v.len())
            .min_by(|&a, &b| d(a).total_cmp(&d(b)))
            .map(|i| i as u32)
    }

    /// The broken and softened areas of the joints, and the opening at mesh vertex `well`
    /// (`None` for a model without joints).
    pub fn fracture_extent(&self, well: Option<u32>) -> Option<FractureExtent> {
        let joints = self.joints.as_ref()?;
        let fdem = self.fdem.as_ref()?;
        let (mut broken, mut softened, mut w, mut nw) = (0.0, 0.0, 0.0, 0usize);
        for (j, jt) in joints.joints().iter().enumerate() {
            let JointFrame {
                area, points: pts, ..
            } = kinematics(jt, &self.state.position);
            for (i, st) in joints.states()[j].iter().enumerate() {
                if st.damage >= 1.0 {
                    broken += area / 3.0;
                }
                if st.damage > 0.0 {
                    softened += area / 3.0;
                }
                if Some(fdem.node_vertex[jt.a[i] as usize]) == well {
                    w += pts[i].opening;
                    nw += 1;
                }
            }
        }
        Some(FractureExtent {
            broken_area: broken,
            softened_area: softened,
            well_opening: if nw == 0 { f64::NAN } else { w / nw as f64 },
        })
    }
}
