//! The contact geometry: a tetrahedron face's outward normal and local index, barycentric
//! coordinates, and the closest point of a triangle.

use hfdem_geom::{V3, cross, dot, sub};

/// The outward (unnormalised, twice the area) normal of the triangle `t` of a tetrahedron whose
/// fourth vertex is `opposite`.
pub(crate) fn outward_normal(t: [V3; 3], opposite: V3) -> V3 {
    let n = cross(sub(t[1], t[0]), sub(t[2], t[0]));
    if dot(n, sub(opposite, t[0])) > 0.0 {
        n.map(|c| -c)
    } else {
        n
    }
}

/// The local vertex of tetrahedron `q` that is not on its face `f`.
pub(crate) fn face_opposite(q: [u32; 4], f: &[u32; 3]) -> usize {
    (0..4).find(|&i| !f.contains(&q[i])).unwrap_or(0)
}

/// Barycentric coordinates of `p` in the tetrahedron `x` (none for a degenerate one).
pub(crate) fn barycentric(x: [V3; 4], p: V3) -> Option<[f64; 4]> {
    let (a, b, c) = (sub(x[1], x[0]), sub(x[2], x[0]), sub(x[3], x[0]));
    let det = dot(a, cross(b, c));
    if det.abs() <= f64::MIN_POSITIVE {
        return None;
    }
    // the rows of the inverse edge matrix are ∇λ_1..3
    let r = sub(p, x[0]);
    let l1 = dot(cross(b, c), r) / det;
    let l2 = dot(cross(c, a), r) / det;
    let l3 = dot(cross(a, b), r) / det;
    Some([1.0 - l1 - l2 - l3, l1, l2, l3])
}

/// The point of triangle `t` closest to `p` and its barycentric weights (Ericson, Real-Time
/// Collision Detection, §5.1.5).
pub(crate) fn closest_on_triangle(p: V3, t: [V3; 3]) -> (V3, [f64; 3]) {
    let (a, b, c) = (t[0], t[1], t[2]);
    let ab = sub(b, a);
    let ac = sub(c, a);
    let ap = sub(p, a);
    let d1 = dot(ab, ap);
    let d2 = dot(ac, ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return (a, [1.0, 0.0, 0.0]);
    }
    let bp = sub(p, b);
    let d3 = dot(ab, bp);
    let d4 = dot(ac, bp);
    if d3 >= 0.0 && d4 <= d3 {
        return (b, [0.0, 1.0, 0.0]);
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return (std::array::from_fn(|k| a[k] + v * ab[k]), [1.0 - v, v, 0.0]);
    }
    let cp = sub(p, c);
    let d5 = dot(ab, cp);
    let d6 = dot(ac, cp);
    if d6 >= 0.0 && d5 <= d6 {
        return (c, [0.0, 0.0, 1.0]);
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return (std::array::from_fn(|k| a[k] + w * ac[k]), [1.0 - w, 0.0, w]);
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        let bc = sub(c, b);
        return (std::array::from_fn(|k| b[k] + w * bc[k]), [0.0, 1.0 - w, w]);
    }
    let denom = 1.0 / (va + vb + vc);
    let v = vb * denom;
    let w = vc * denom;
    (
        std::array::from_fn(|k| a[k] + ab[k] * v + ac[k] * w),
        [1.0 - v - w, v, w],
    )
}
