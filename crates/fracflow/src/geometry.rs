//! The network's geometry: a triangle's area and P1 transmissibilities, a face shaped from its
//! geometry (aperture, transmissivity), the in-plane pressure gradient.

use crate::{Face, FaceGeometry, FractureFlow, PAIRS};

/// Area and the P1 transmissibilities of a triangle with transmissivity `c`.
pub(crate) fn triangle(corners: [[f64; 3]; 3], c: f64) -> (f64, [f64; 3]) {
    let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    // edge opposite corner k
    let e = [
        sub(corners[2], corners[1]),
        sub(corners[0], corners[2]),
        sub(corners[1], corners[0]),
    ];
    let (u, v) = (e[2], sub(corners[2], corners[0]));
    let cr = hfdem_geom::cross(u, v);
    let area = 0.5 * dot(cr, cr).sqrt();
    if area <= 0.0 || !area.is_finite() {
        return (0.0, [0.0; 3]);
    }
    let t = PAIRS.map(|(a, b)| -c * dot(e[a], e[b]) / (4.0 * area));
    (area, t)
}

/// Gradient of the linear interpolation of `p` over the triangle `x`, in its plane.
pub(crate) fn in_plane_gradient(x: [[f64; 3]; 3], p: [f64; 3]) -> [f64; 3] {
    use hfdem_geom::{cross, sub};
    let n = cross(sub(x[1], x[0]), sub(x[2], x[0]));
    let nn = n[0] * n[0] + n[1] * n[1] + n[2] * n[2];
    if nn <= 0.0 {
        return [0.0; 3];
    }
    // ∇N_k = n × e_k / |n|², e_k the edge opposite k (counter-clockwise about n)
    let e = [sub(x[2], x[1]), sub(x[0], x[2]), sub(x[1], x[0])];
    let mut g = [0.0; 3];
    for k in 0..3 {
        let gk = cross(n, e[k]);
        for c in 0..3 {
            g[c] += p[k] * gk[c] / nn;
        }
    }
    g
}

impl FractureFlow {
    /// Starts a step: the current volumes become the start-of-step volumes, then each face's
    /// geometry is updated by `geometry(tag)`. The volume change is spread over the step.
    pub fn update_geometry(&mut self, geometry: impl Fn(u32) -> FaceGeometry) {
        std::mem::swap(&mut self.volume, &mut self.volume_old);
        self.volume.copy_from_slice(&self.cavity);
        let mut faces = std::mem::take(&mut self.faces);
        for f in &mut faces {
            let g = geometry(f.tag);
            self.shape_face(f, &g);
            for k in 0..3 {
                self.volume[f.dof[k] as usize] += f.share(k);
            }
        }
        self.faces = faces;
    }

    pub(crate) fn shape_face(&self, face: &mut Face, g: &FaceGeometry) {
        let p = &self.params;
        face.aperture = std::array::from_fn(|k| p.clamp(g.aperture[k] + g.pressed[k]));
        face.hydraulic = p.clamp((g.aperture[0] + g.aperture[1] + g.aperture[2]) / 3.0);
        let c = face.hydraulic.powi(3) / (12.0 * p.viscosity);
        let (area, trans) = triangle(g.corners, c);
        face.area = area;
        face.trans = trans;
    }
}
