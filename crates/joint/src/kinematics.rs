//! The kinematics of a joint at given positions: the mid-surface of its three node pairs, each
//! pair's opening and slip, and whether its two faces have turned against each other.

use hfdem_geom::area_vector;

use crate::{Joint, RELEASE_TURN_COS};

/// Kinematics of one point of a joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointKinematics {
    /// Normal opening (m), positive apart.
    pub opening: f64,
    /// Slip vector in the joint plane (m).
    pub slip: [f64; 3],
}

/// Whether the two faces of `joint` have turned against each other by more than 10° (the cosine
/// of their normals below [`RELEASE_TURN_COS`]; a degenerate face counts as turned).
pub(crate) fn faces_turned(joint: &Joint, x: &[[f64; 3]]) -> bool {
    let normal = |f: [u32; 3]| area_vector(x[f[0] as usize], x[f[1] as usize], x[f[2] as usize]);
    let (a, b) = (normal(joint.a), normal(joint.b));
    let dot = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let norms = ((a[0] * a[0] + a[1] * a[1] + a[2] * a[2])
        * (b[0] * b[0] + b[1] * b[1] + b[2] * b[2]))
        .sqrt();
    // a NaN (a degenerate face) counts as turned
    dot.partial_cmp(&(RELEASE_TURN_COS * norms)) != Some(std::cmp::Ordering::Greater)
}

/// The frame of a joint at given positions: the mid-surface of its three node pairs and each
/// pair's relative displacement split into opening and slip.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointFrame {
    /// Unit normal of the mid-surface, from face A into face B (zero for a degenerate one).
    pub normal: [f64; 3],
    /// Area of the mid-surface (m²).
    pub area: f64,
    /// Centroid of the mid-surface (m).
    pub centroid: [f64; 3],
    /// Opening and slip of the three node pairs.
    pub points: [PointKinematics; 3],
}

/// The frame of `joint` at positions `x` ([`JointFrame`]).
#[inline]
pub fn kinematics(joint: &Joint, x: &[[f64; 3]]) -> JointFrame {
    let (normal, area, points) = frame(joint, x);
    let p = |i: u32| x[i as usize];
    let centroid = std::array::from_fn(|k| {
        let mid = |i: usize| 0.5 * (p(joint.a[i])[k] + p(joint.b[i])[k]);
        (mid(0) + mid(1) + mid(2)) / 3.0
    });
    JointFrame {
        normal,
        area,
        centroid,
        points,
    }
}

/// The normal, area and point kinematics of [`kinematics`], without the centroid (which the
/// force pass does not need).
#[inline]
pub(crate) fn frame(joint: &Joint, x: &[[f64; 3]]) -> ([f64; 3], f64, [PointKinematics; 3]) {
    let p = |i: u32| x[i as usize];
    let mid: [[f64; 3]; 3] = std::array::from_fn(|i| {
        let (a, b) = (p(joint.a[i]), p(joint.b[i]));
        [
            0.5 * (a[0] + b[0]),
            0.5 * (a[1] + b[1]),
            0.5 * (a[2] + b[2]),
        ]
    });
    let c = area_vector(mid[0], mid[1], mid[2]);
    let twice = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
    let n = if twice > 0.0 {
        [c[0] / twice, c[1] / twice, c[2] / twice]
    } else {
        [0.0; 3]
    };
    let points = std::array::from_fn(|i| {
        let (a, b) = (p(joint.a[i]), p(joint.b[i]));
        let d = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let o = d[0] * n[0] + d[1] * n[1] + d[2] * n[2];
        PointKinematics {
            opening: o,
            slip: [d[0] - o * n[0], d[1] - o * n[1], d[2] - o * n[2]],
        }
    });
    (n, 0.5 * twice, points)
}
