//! Boundary conditions: prescribed velocities per axis, tractions and pressures on faces, and the
//! time amplitudes that scale them.

/// Time scaling of a load or prescribed velocity: the value applied at time t is `value · a(t)`.
#[derive(Clone, Debug, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub enum Amplitude {
    /// a(t) = 1.
    #[default]
    Constant,
    /// a(t) = min(t/T, 1): a linear ramp over `duration` T (s), then held.
    Ramp { duration: f64 },
    /// A smooth step: a(t) = ½(1 − cos(π t/T)) for t < T, then 1.
    SmoothRamp { duration: f64 },
    /// A Hann pulse: a(t) = ½(1 − cos(2π t/T)) for t < T, then 0.
    Hann { duration: f64 },
    /// Piecewise linear through `(t, a)` points, sorted by t; held constant outside.
    Table(Vec<(f64, f64)>),
}

impl Amplitude {
    /// The factor a(t).
    pub fn at(&self, t: f64) -> f64 {
        use std::f64::consts::PI;
        match self {
            Amplitude::Constant => 1.0,
            Amplitude::Ramp { duration } => {
                if *duration <= 0.0 {
                    1.0
                } else {
                    (t / duration).clamp(0.0, 1.0)
                }
            }
            Amplitude::SmoothRamp { duration } => {
                if t >= *duration {
                    1.0
                } else if t <= 0.0 {
                    0.0
                } else {
                    0.5 * (1.0 - (PI * t / duration).cos())
                }
            }
            Amplitude::Hann { duration } => {
                if t <= 0.0 || t >= *duration {
                    0.0
                } else {
                    0.5 * (1.0 - (2.0 * PI * t / duration).cos())
                }
            }
            Amplitude::Table(pts) => {
                if pts.is_empty() {
                    return 0.0;
                }
                if t <= pts[0].0 {
                    return pts[0].1;
                }
                for w in pts.windows(2) {
                    let ((t0, a0), (t1, a1)) = (w[0], w[1]);
                    if t <= t1 {
                        return if t1 > t0 {
                            a0 + (a1 - a0) * (t - t0) / (t1 - t0)
                        } else {
                            a1
                        };
                    }
                }
                pts[pts.len() - 1].1
            }
        }
    }
}

/// Prescribed velocity on some axes of a set of nodes (zero velocity = fixed).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Constraint {
    /// Name for reports (the surface it came from).
    pub name: String,
    pub nodes: Vec<u32>,
    /// Which of x, y, z are prescribed.
    pub axes: [bool; 3],
    /// Velocity on the prescribed axes (m/s), scaled by `amplitude`.
    pub velocity: [f64; 3],
    /// Optional velocity gradient L (1/s): node i gets (velocity + L·X_i)·a(t), X_i its reference
    /// position. With L a strain rate this imposes an affine (uniform-strain) motion.
    pub gradient: Option<[[f64; 3]; 3]>,
    pub amplitude: Amplitude,
}

impl Constraint {
    /// The prescribed velocity of a node at reference position `x` at time `t`.
    #[inline]
    pub fn velocity_at(&self, x: [f64; 3], t: f64) -> [f64; 3] {
        let a = self.amplitude.at(t);
        let mut v = self.velocity;
        if let Some(g) = &self.gradient {
            for k in 0..3 {
                v[k] += g[k][0] * x[0] + g[k][1] * x[1] + g[k][2] * x[2];
            }
        }
        [v[0] * a, v[1] * a, v[2] * a]
    }
}

/// A rigid frictionless platen: the nodes of a surface move together along `axis` (and freely
/// across it), pushed by a total `force` (N, along +axis) scaled by `amplitude`. The platen's own
/// motion follows from the nodal forces and masses (a force-controlled rigid plate).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Platen {
    pub name: String,
    pub nodes: Vec<u32>,
    pub axis: usize,
    pub force: f64,
    pub amplitude: Amplitude,
}

/// A plane of symmetry with the rock beyond it the mirror image of this one: each ghost node
/// follows its node's mirror image (normal to `axis` at `at`, m), so that the joints between the
/// two see the opening a symmetric fracture has, twice the node's distance from the plane. The
/// integrator holds the ghosts there; the work it takes to (the forces on the ghosts against their
/// motion) is external work, as at a support that moves.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Mirror {
    pub name: String,
    pub axis: usize,
    pub at: f64,
    /// `[ghost, node]`, each ghost numbered above its node.
    pub pairs: Vec<[u32; 2]>,
}

impl Mirror {
    /// The mirror image of `p` (a position: `shift` true) or of a velocity (`shift` false).
    #[inline]
    pub fn image(&self, p: [f64; 3], shift: bool) -> [f64; 3] {
        let mut q = p;
        q[self.axis] = if shift {
            2.0 * self.at - p[self.axis]
        } else {
            -p[self.axis]
        };
        q
    }
}

/// What a face load applies.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum FaceLoadKind {
    /// A fixed traction vector per unit reference area (Pa).
    Traction([f64; 3]),
    /// A pressure (Pa, positive pushes into the body) along the current outward normal (a follower
    /// load).
    Pressure(f64),
}

/// A distributed load on a set of outward-oriented triangles: each node gets a third of the face
/// force (exact for a uniform load on a linear triangle).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FaceLoad {
    pub name: String,
    pub faces: Vec<[u32; 3]>,
    pub kind: FaceLoadKind,
    pub amplitude: Amplitude,
    reference_area: Vec<f64>,
}

fn tri_normal(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> [f64; 3] {
    // half the cross product: the area-weighted normal
    hfdem_geom::area_vector(a, b, c).map(|x| 0.5 * x)
}

impl FaceLoad {
    /// Whether its per-face arrays agree (a state read back must).
    pub fn sizes_agree(&self) -> bool {
        self.reference_area.len() == self.faces.len()
    }

    /// A face load on `faces` (outward oriented in the reference configuration `reference`).
    pub fn new(
        name: impl Into<String>,
        faces: Vec<[u32; 3]>,
        kind: FaceLoadKind,
        amplitude: Amplitude,
        reference: &[[f64; 3]],
    ) -> FaceLoad {
        let reference_area = faces
            .iter()
            .map(|f| {
                let n = tri_normal(
                    reference[f[0] as usize],
                    reference[f[1] as usize],
                    reference[f[2] as usize],
                );
                (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt()
            })
            .collect();
        FaceLoad {
            name: name.into(),
            faces,
            kind,
            amplitude,
            reference_area,
        }
    }

    /// Adds the nodal forces at time `t` and positions `x` into `force`.
    pub fn add_forces(&self, x: &[[f64; 3]], t: f64, force: &mut [[f64; 3]]) {
        let a = self.amplitude.at(t);
        if a == 0.0 {
            return;
        }
        for (f, area) in self.faces.iter().zip(&self.reference_area) {
            let load = match self.kind {
                FaceLoadKind::Traction(tr) => [tr[0] * area, tr[1] * area, tr[2] * area],
                FaceLoadKind::Pressure(p) => {
                    let n = tri_normal(x[f[0] as usize], x[f[1] as usize], x[f[2] as usize]);
                    [-p * n[0], -p * n[1], -p * n[2]]
                }
            };
            for &i in f {
                for k in 0..3 {
                    force[i as usize][k] += a * load[k] / 3.0;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn amplitudes() {
        assert_eq!(Amplitude::Ramp { duration: 2.0 }.at(1.0), 0.5);
        assert_eq!(Amplitude::Ramp { duration: 2.0 }.at(3.0), 1.0);
        assert!((Amplitude::Hann { duration: 2.0 }.at(1.0) - 1.0).abs() < 1e-15);
        assert_eq!(Amplitude::Hann { duration: 2.0 }.at(2.5), 0.0);
        assert!((Amplitude::SmoothRamp { duration: 2.0 }.at(1.0) - 0.5).abs() < 1e-15);
        let t = Amplitude::Table(vec![(0.0, 0.0), (1.0, 2.0), (3.0, 2.0)]);
        assert_eq!(t.at(0.5), 1.0);
        assert_eq!(t.at(9.0), 2.0);
    }

    #[test]
    fn pressure_on_a_closed_surface_has_zero_resultant_and_traction_sums_to_area() {
        // unit tetrahedron, outward faces
        let x = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
        ];
        let faces = vec![[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]];
        let p = FaceLoad::new(
            "all",
            faces.clone(),
            FaceLoadKind::Pressure(1e6),
            Amplitude::Constant,
            &x,
        );
        let mut f = vec![[0.0; 3]; 4];
        p.add_forces(&x, 0.0, &mut f);
        for k in 0..3 {
            assert!(f.iter().map(|v| v[k]).sum::<f64>().abs() < 1e-9);
        }
        // the face z = 0 ([0, 2, 1]) has outward normal −z: pressure pushes +z
        let bottom = FaceLoad::new(
            "b",
            vec![[0, 2, 1]],
            FaceLoadKind::Pressure(2.0),
            Amplitude::Constant,
            &x,
        );
        let mut f = vec![[0.0; 3]; 4];
        bottom.add_forces(&x, 0.0, &mut f);
        let fz: f64 = f.iter().map(|v| v[2]).sum();
        assert!((fz - 2.0 * 0.5).abs() < 1e-15);
        let t = FaceLoad::new(
            "b",
            vec![[0, 2, 1]],
            FaceLoadKind::Traction([0.0, 3.0, 0.0]),
            Amplitude::Constant,
            &x,
        );
        let mut f = vec![[0.0; 3]; 4];
        t.add_forces(&x, 0.0, &mut f);
        assert!((f.iter().map(|v| v[1]).sum::<f64>() - 1.5).abs() < 1e-15);
    }
}
