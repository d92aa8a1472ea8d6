//! The constant-strain tetrahedron's arithmetic, written once over a number type: `f64` for one
//! element, [`Lanes`] for `LANES` elements at a time.
//!
//! `Lanes` does every operation lane by lane in the order `f64` does it (Rust never fuses a
//! multiply and an add, nor reorders them), so a lane's result has the same bits as the element's
//! own scalar evaluation; the compiler turns the lane loops into vector instructions.

use std::ops::{Add, AddAssign, Mul, Neg, Sub, SubAssign};

use crate::element::StrainMeasure;

/// Elements evaluated together.
pub(crate) const LANES: usize = 2;

/// The arithmetic the kernel needs.
pub(crate) trait Real:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
{
    fn splat(v: f64) -> Self;
}

impl Real for f64 {
    #[inline(always)]
    fn splat(v: f64) -> Self {
        v
    }
}

/// `LANES` values, one per element.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Lanes(pub [f64; LANES]);

macro_rules! lane_op {
    ($tr:ident, $f:ident, $op:tt) => {
        impl $tr for Lanes {
            type Output = Lanes;
            #[inline(always)]
            fn $f(self, o: Lanes) -> Lanes {
                Lanes(std::array::from_fn(|l| self.0[l] $op o.0[l]))
            }
        }
    };
}
lane_op!(Add, add, +);
lane_op!(Sub, sub, -);
lane_op!(Mul, mul, *);

impl Neg for Lanes {
    type Output = Lanes;
    #[inline(always)]
    fn neg(self) -> Lanes {
        Lanes(self.0.map(|v| -v))
    }
}
impl AddAssign for Lanes {
    #[inline(always)]
    fn add_assign(&mut self, o: Lanes) {
        *self = *self + o;
    }
}
impl SubAssign for Lanes {
    #[inline(always)]
    fn sub_assign(&mut self, o: Lanes) {
        *self = *self - o;
    }
}
impl Real for Lanes {
    #[inline(always)]
    fn splat(v: f64) -> Self {
        Lanes([v; LANES])
    }
}

pub(crate) type M<T> = [[T; 3]; 3];

#[inline(always)]
pub(crate) fn matmul<T: Real>(a: &M<T>, b: &M<T>) -> M<T> {
    std::array::from_fn(|i| {
        std::array::from_fn(|j| a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j])
    })
}

/// First Piola–Kirchhoff stress P for the deformation gradient `f`, the Lamé constants and the
/// prestress `s0` (a second Piola–Kirchhoff stress under Green–Lagrange, a Cauchy stress under
/// small strain), and the strain energy density ψ.
#[inline(always)]
pub(crate) fn piola<T: Real>(
    strain: StrainMeasure,
    f: &M<T>,
    lam: T,
    g: T,
    s0: Option<&M<T>>,
) -> (M<T>, T) {
    let (half, two, one) = (T::splat(0.5), T::splat(2.0), T::splat(1.0));
    match strain {
        StrainMeasure::GreenLagrange => {
            // E = ½(FᵀF − I)
            let mut ee = [[T::splat(0.0); 3]; 3];
            for i in 0..3 {
                for j in 0..3 {
                    ee[i][j] = half * (f[0][i] * f[0][j] + f[1][i] * f[1][j] + f[2][i] * f[2][j]);
                }
                ee[i][i] -= half;
            }
            let tr = ee[0][0] + ee[1][1] + ee[2][2];
            let mut s = [[T::splat(0.0); 3]; 3];
            let mut ee2 = T::splat(0.0);
            for i in 0..3 {
                for j in 0..3 {
                    s[i][j] = two * g * ee[i][j];
                    ee2 += ee[i][j] * ee[i][j];
                }
                s[i][i] += lam * tr;
            }
            let psi = half * lam * tr * tr + g * ee2;
            if let Some(s0) = s0 {
                for i in 0..3 {
                    for j in 0..3 {
                        s[i][j] += s0[i][j];
                    }
                }
            }
            (matmul(f, &s), psi)
        }
        StrainMeasure::Small => {
            let mut eps = [[T::splat(0.0); 3]; 3];
            for i in 0..3 {
                for j in 0..3 {
                    eps[i][j] = half * (f[i][j] + f[j][i]);
                }
                eps[i][i] -= one;
            }
            let tr = eps[0][0] + eps[1][1] + eps[2][2];
            let mut s = [[T::splat(0.0); 3]; 3];
            let mut e2 = T::splat(0.0);
            for i in 0..3 {
                for j in 0..3 {
                    let pre = s0.map_or(T::splat(0.0), |s0| s0[i][j]);
                    s[i][j] = two * g * eps[i][j] + pre;
                    e2 += eps[i][j] * eps[i][j];
                }
                s[i][i] += lam * tr;
            }
            (s, half * lam * tr * tr + g * e2)
        }
    }
}

/// The prestress's energy density S₀:E (Green–Lagrange, E = ½(FᵀF − I)) or σ₀:ε (small
/// strain, ε = ½(F + Fᵀ) − I): the term of the potential whose derivative is the prestress in
/// [`piola`].
pub(crate) fn prestress_density(strain: StrainMeasure, f: &M<f64>, s0: &M<f64>) -> f64 {
    let mut w = 0.0;
    for i in 0..3 {
        for j in 0..3 {
            let e = match strain {
                StrainMeasure::GreenLagrange => {
                    0.5 * (f[0][i] * f[0][j] + f[1][i] * f[1][j] + f[2][i] * f[2][j])
                        - if i == j { 0.5 } else { 0.0 }
                }
                StrainMeasure::Small => 0.5 * (f[i][j] + f[j][i]) - if i == j { 1.0 } else { 0.0 },
            };
            w += s0[i][j] * e;
        }
    }
    w
}

/// Nodal forces of one element (or of `LANES`): f_a = −V₀ P ∇N_a, i.e. H = −V₀ P D_m⁻ᵀ for nodes
/// 1..3 and f₀ = −(f₁+f₂+f₃), from the current edge matrix `ds`. (Standard constant-strain
/// element; e.g. Bonet & Wood, Nonlinear Continuum Mechanics for Finite Element Analysis, ch. 9.)
#[inline(always)]
pub(crate) fn forces<T: Real>(
    strain: StrainMeasure,
    ds: &M<T>,
    dinv: &M<T>,
    v: T,
    lam: T,
    g: T,
    s0: Option<&M<T>>,
) -> [[T; 3]; 4] {
    let f = matmul(ds, dinv);
    let (p, _) = piola(strain, &f, lam, g, s0);
    let mut out = [[T::splat(0.0); 3]; 4];
    for a in 0..3 {
        // column a of P D_m⁻ᵀ: Σ_k P[i][k] D_m⁻¹[a][k]
        for i in 0..3 {
            let h = -v * (p[i][0] * dinv[a][0] + p[i][1] * dinv[a][1] + p[i][2] * dinv[a][2]);
            out[a + 1][i] = h;
            out[0][i] -= h;
        }
    }
    out
}
