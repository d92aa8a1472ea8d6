//! # hfdem-analytic — closed-form reference solutions
//!
//! This crate owns the exact and closed-form solutions that verify hfdem: elastic stress for a
//! uniform deformation (linear and St Venant–Kirchhoff), elastic wave speeds and the uniaxial
//! relations between modulus, Poisson's ratio and the measured stress and strains; seepage (the
//! pressure-step series, Thiem, the anisotropic point source, Terzaghi, Mandel); fracture flow (the
//! cubic law, the fracture diffusivity, step leak-off into a half-space) and the pressurised
//! penny crack (Sneddon). Each function cites its source.
//!
//! It depends on no other hfdem crate, so tests and `cargo xtask verify` compare against it
//! independently of the solver.
//!
//! ```
//! let cp = hfdem_analytic::p_wave_speed(2500.0, 20e9, 0.25);
//! assert!((cp - (24e9f64 / 2500.0).sqrt()).abs() < 1e-9);
//! ```

/// A 3×3 matrix, row-major.
pub type Mat3 = [[f64; 3]; 3];

/// Lamé constants (λ, G) of E (Pa) and ν.
pub fn lame(young: f64, poisson: f64) -> (f64, f64) {
    let g = young / (2.0 * (1.0 + poisson));
    let lam = young * poisson / ((1.0 + poisson) * (1.0 - 2.0 * poisson));
    (lam, g)
}

/// P-wave speed in an unbounded solid (1D strain): c_p = √((λ+2G)/ρ) (m/s).
pub fn p_wave_speed(density: f64, young: f64, poisson: f64) -> f64 {
    let (lam, g) = lame(young, poisson);
    ((lam + 2.0 * g) / density).sqrt()
}

/// Linear elastic stress σ = λ tr(ε) I + 2G ε for the displacement gradient ∇u (Voigt xx, yy, zz,
/// yz, xz, xy).
pub fn linear_stress(grad_u: &Mat3, young: f64, poisson: f64) -> [f64; 6] {
    let (lam, g) = lame(young, poisson);
    let e = |i: usize, j: usize| 0.5 * (grad_u[i][j] + grad_u[j][i]);
    let tr = e(0, 0) + e(1, 1) + e(2, 2);
    [
        lam * tr + 2.0 * g * e(0, 0),
        lam * tr + 2.0 * g * e(1, 1),
        lam * tr + 2.0 * g * e(2, 2),
        2.0 * g * e(1, 2),
        2.0 * g * e(0, 2),
        2.0 * g * e(0, 1),
    ]
}

/// Cauchy stress of the St Venant–Kirchhoff solid for a uniform deformation gradient F:
/// σ = J⁻¹ F S Fᵀ, S = λ tr(E) I + 2G E, E = ½(FᵀF − I) (Voigt order).
pub fn svk_cauchy_stress(f: &Mat3, young: f64, poisson: f64) -> [f64; 6] {
    let (lam, g) = lame(young, poisson);
    let mut e = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            e[i][j] = 0.5 * (0..3).map(|k| f[k][i] * f[k][j]).sum::<f64>();
        }
        e[i][i] -= 0.5;
    }
    let tr = e[0][0] + e[1][1] + e[2][2];
    let mut s = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            s[i][j] = 2.0 * g * e[i][j] + if i == j { lam * tr } else { 0.0 };
        }
    }
    let j = f[0][0] * (f[1][1] * f[2][2] - f[1][2] * f[2][1])
        - f[0][1] * (f[1][0] * f[2][2] - f[1][2] * f[2][0])
        + f[0][2] * (f[1][0] * f[2][1] - f[1][1] * f[2][0]);
    let mut sig = [[0.0; 3]; 3];
    for i in 0..3 {
        for l in 0..3 {
            let mut acc = 0.0;
            for a in 0..3 {
                for b in 0..3 {
                    acc += f[i][a] * s[a][b] * f[l][b];
                }
            }
            sig[i][l] = acc / j;
        }
    }
    [
        sig[0][0], sig[1][1], sig[2][2], sig[1][2], sig[0][2], sig[0][1],
    ]
}

/// Tensile stress at the centre of a disc loaded by a radial pressure `p` (Pa) on two opposite rim
/// arcs of half-angle `alpha` (rad): σ = (2p/π)(sin 2α − α) (Hondros, 1959, "The evaluation of
/// Poisson's ratio and the modulus of materials of a low tensile resistance by the Brazilian
/// test"). With the load P = 2αRtp it tends to the point-load value 2P/(πDt) as α → 0.
pub fn hondros_centre_stress(p: f64, alpha: f64) -> f64 {
    2.0 * p / std::f64::consts::PI * ((2.0 * alpha).sin() - alpha)
}

/// Transient 1D seepage in a column 0 ≤ x ≤ L at rest (p = 0) when the pressure at x = 0 is
/// raised to p₀ at t = 0, with no flow at x = L; diffusivity c = k/(μS) (m²/s):
/// p = p₀ [1 − (4/π) Σ_m (2m+1)⁻¹ sin((2m+1)πx/(2L)) exp(−(2m+1)²π² c t/(4L²))]
/// (separation of variables; Carslaw & Jaeger, Conduction of Heat in Solids, §3.3; the same series
/// as Terzaghi's consolidation). Summed until the terms fall below 1e-15 p₀.
pub fn seepage_column(x: f64, t: f64, length: f64, diffusivity: f64, p0: f64) -> f64 {
    use std::f64::consts::PI;
    if t <= 0.0 {
        return if x <= 0.0 { p0 } else { 0.0 };
    }
    let mut sum = 0.0;
    for m in 0..100_000 {
        let n = (2 * m + 1) as f64;
        let decay = (-n * n * PI * PI * diffusivity * t / (4.0 * length * length)).exp();
        let term = (n * PI * x / (2.0 * length)).sin() * decay / n;
        sum += term;
        if decay / n < 1e-15 {
            break;
        }
    }
    p0 * (1.0 - 4.0 / PI * sum)
}

/// Terzaghi's 1D consolidation: excess pore pressure at distance `zeta` from the drained boundary
/// of a layer of thickness `h` (the other boundary impermeable), time `t` after a sudden load that
/// raised it to `p0`, consolidation coefficient c_v (m²/s):
/// p = (4p₀/π) Σ (2m+1)⁻¹ sin((2m+1)πζ/2H) exp(−(2m+1)²π² c_v t/4H²) (Terzaghi 1925; docs/design.md §4).
pub fn terzaghi_pressure(zeta: f64, t: f64, h: f64, cv: f64, p0: f64) -> f64 {
    p0 - seepage_column(zeta, t, h, cv, p0)
}

/// The depth average of [`terzaghi_pressure`]: p̄ = p₀ Σ 8/((2m+1)²π²) exp(−(2m+1)²π² c_v t/4H²).
pub fn terzaghi_mean_pressure(t: f64, h: f64, cv: f64, p0: f64) -> f64 {
    use std::f64::consts::PI;
    if t <= 0.0 {
        return p0; // Σ 8/((2m+1)²π²) = 1
    }
    let mut sum = 0.0;
    for m in 0..100_000 {
        let n = (2 * m + 1) as f64;
        let term = 8.0 / (n * n * PI * PI) * (-n * n * PI * PI * cv * t / (4.0 * h * h)).exp();
        sum += term;
        if term < 1e-16 {
            break;
        }
    }
    p0 * sum
}

/// Mandel's problem (plane strain): the constants of a poroelastic specimen from its drained
/// moduli (K, G, Pa), Biot coefficient α, Biot modulus M = 1/S (Pa) and mobility κ = k/μ:
/// Skempton's B = αM/K_u, the undrained Poisson ratio ν_u and the consolidation coefficient
/// c = κM(K + 4G/3)/(K_u + 4G/3), with K_u = K + α²M (Detournay & Cheng 1993, §5).
pub fn mandel_constants(
    k_drained: f64,
    g: f64,
    alpha: f64,
    m: f64,
    mobility: f64,
) -> (f64, f64, f64, f64) {
    let ku = k_drained + alpha * alpha * m;
    let b = alpha * m / ku;
    let nu = (3.0 * k_drained - 2.0 * g) / (2.0 * (3.0 * k_drained + g));
    let nu_u = (3.0 * ku - 2.0 * g) / (2.0 * (3.0 * ku + g));
    let c = mobility * m * (k_drained + 4.0 * g / 3.0) / (ku + 4.0 * g / 3.0);
    (b, nu, nu_u, c)
}

/// The first `n` positive roots of tan α = ((1 − ν)/(ν_u − ν)) α, one in each (jπ, jπ + π/2).
pub fn mandel_roots(nu: f64, nu_u: f64, n: usize) -> Vec<f64> {
    use std::f64::consts::PI;
    let c = (1.0 - nu) / (nu_u - nu);
    (0..n)
        .map(|j| {
            let (mut lo, mut hi) = (j as f64 * PI + 1e-12, j as f64 * PI + PI / 2.0 - 1e-12);
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if mid.tan() - c * mid < 0.0 {
                    lo = mid
                } else {
                    hi = mid
                }
            }
            0.5 * (lo + hi)
        })
        .filter(|&a| a > 1e-6)
        .collect()
}

/// Mandel's problem for a specimen of half-width `a` (m) under a force `force` per unit length on
/// its half-width (2F in all, N/m), with Skempton's `b`, the undrained Poisson ratio `nu_u`, the
/// consolidation coefficient `c` (m²/s) and the roots of [`mandel_roots`].
#[derive(Clone, Debug)]
pub struct Mandel {
    pub a: f64,
    pub force: f64,
    pub b: f64,
    pub nu_u: f64,
    pub c: f64,
    pub roots: Vec<f64>,
}

impl Mandel {
    /// The initial (undrained) pore pressure p₀ = FB(1+ν_u)/(3a).
    pub fn initial_pressure(&self) -> f64 {
        self.force * self.b * (1.0 + self.nu_u) / (3.0 * self.a)
    }

    /// Pore pressure at distance x from the centre, time t after the sudden load:
    /// p = (2FB(1+ν_u)/3a) Σ sin α_n/(α_n − sin α_n cos α_n) (cos(α_n x/a) − cos α_n)
    /// exp(−α_n² c t/a²) (Mandel 1953; Abousleiman et al. 1996, eq. 21).
    pub fn pressure(&self, x: f64, t: f64) -> f64 {
        let mut sum = 0.0;
        for &r in &self.roots {
            let (s, co) = (r.sin(), r.cos());
            sum += s / (r - s * co)
                * ((r * x / self.a).cos() - co)
                * (-r * r * self.c * t / (self.a * self.a)).exp();
        }
        2.0 * self.initial_pressure() * sum
    }
}

/// Steady radial (Thiem) flow between a well of radius `rw` held at `pw` and a circle of radius
/// `ro` held at `po`: p(r) = pw + (po − pw) ln(r/rw)/ln(ro/rw) (Thiem, 1906; e.g. Bear, Dynamics of
/// Fluids in Porous Media, §8.2).
pub fn thiem_pressure(r: f64, rw: f64, ro: f64, pw: f64, po: f64) -> f64 {
    pw + (po - pw) * (r / rw).ln() / (ro / rw).ln()
}

/// Steady pressure of a point source Q (m³/s) at the origin of an unbounded anisotropic medium with
/// permeability tensor k (m², symmetric positive definite, rows) and viscosity μ:
/// p(x) = μQ / (4π √det k · √(xᵀ k⁻¹ x)). (The change of variables x = k^½ y turns
/// ∇·(k∇p) = −μQδ into the isotropic Laplace problem; e.g. Bear, §7.7.)
pub fn anisotropic_point_source(x: [f64; 3], k: [[f64; 3]; 3], viscosity: f64, q: f64) -> f64 {
    let det = k[0][0] * (k[1][1] * k[2][2] - k[1][2] * k[2][1])
        - k[0][1] * (k[1][0] * k[2][2] - k[1][2] * k[2][0])
        + k[0][2] * (k[1][0] * k[2][1] - k[1][1] * k[2][0]);
    // k⁻¹ by cofactors
    let c = |i: usize, j: usize| {
        let (a, b) = ((i + 1) % 3, (i + 2) % 3);
        let (d, e) = ((j + 1) % 3, (j + 2) % 3);
        k[a][d] * k[b][e] - k[a][e] * k[b][d]
    };
    let mut quad = 0.0;
    for i in 0..3 {
        for j in 0..3 {
            quad += x[i] * c(j, i) / det * x[j];
        }
    }
    viscosity * q / (4.0 * std::f64::consts::PI * det.sqrt() * quad.sqrt())
}

/// Uniaxial stress test: Young's modulus E = σ_axial/ε_axial and Poisson's ratio
/// ν = −ε_lateral/ε_axial from measured axial stress and strains (Hooke's law in uniaxial stress).
pub fn uniaxial_moduli(axial_stress: f64, axial_strain: f64, lateral_strain: f64) -> (f64, f64) {
    (axial_stress / axial_strain, -lateral_strain / axial_strain)
}

/// Flow per unit width between parallel plates (the cubic law): q = a³Δp/(12μL) (m²/s), for
/// aperture `a` (m), viscosity `mu` (Pa·s), pressure drop `dp` (Pa) over length `l` (m)
/// (Boussinesq 1868; Witherspoon et al. 1980, Water Resour. Res. 16(6)).
pub fn cubic_law_flux(a: f64, mu: f64, dp: f64, l: f64) -> f64 {
    a * a * a * dp / (12.0 * mu * l)
}

/// Pressure diffusivity of a rigid fracture of aperture `a` filled with a fluid of bulk modulus
/// `kf` and viscosity `mu`: D = (a³/12μ)/(a/K_f) = a² K_f/(12μ) (m²/s).
pub fn fracture_diffusivity(a: f64, kf: f64, mu: f64) -> f64 {
    a * a * kf / (12.0 * mu)
}

/// Leak-off flux (m/s, per unit area of one face) into a half-space of matrix held at a pressure
/// step `dp` (Pa) at its face from t = 0: q = kΔp/(μ√(π c t)), with permeability `k` (m²),
/// viscosity `mu`, diffusivity c = k/(μS) (m²/s) and time `t` (s) — the flux of the 1D diffusion
/// solution p = Δp erfc(x/2√(ct)) (Carslaw & Jaeger 1959, §2.5; Carter's leak-off, Howard & Fast
/// 1957).
pub fn step_leakoff_flux(k: f64, mu: f64, dp: f64, c: f64, t: f64) -> f64 {
    k * dp / (mu * (std::f64::consts::PI * c * t).sqrt())
}

/// Opening (both faces together, m) of a penny-shaped crack of radius `r_crack` under a uniform
/// internal pressure `p` in an infinite elastic solid (E, ν), at distance `r` from its centre:
/// w = 8(1−ν²)pR/(πE) √(1 − r²/R²) (Sneddon 1946, Proc. R. Soc. A 187); 0 outside the crack.
pub fn sneddon_opening(r: f64, r_crack: f64, p: f64, young: f64, poisson: f64) -> f64 {
    let rho = r / r_crack;
    if rho >= 1.0 {
        return 0.0;
    }
    8.0 * (1.0 - poisson * poisson) * p * r_crack / (std::f64::consts::PI * young)
        * (1.0 - rho * rho).sqrt()
}

/// A hydraulic fracture's size, opening at the injection point and net pressure at one time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FractureVertex {
    /// Half-length (plane strain) or radius (radial), m.
    pub size: f64,
    /// Opening at the injection point, m.
    pub opening: f64,
    /// Net pressure p − σ₀, Pa (uniform: the toughness-dominated fluid pressure).
    pub net_pressure: f64,
}

/// E' = E/(1 − ν²), the plane-strain modulus.
pub fn plane_strain_modulus(young: f64, poisson: f64) -> f64 {
    young / (1.0 - poisson * poisson)
}

/// K' = √(32/π) K_Ic, the toughness scale of the hydraulic-fracture solutions.
pub fn toughness_scale(k_ic: f64) -> f64 {
    (32.0 / std::f64::consts::PI).sqrt() * k_ic
}

/// The toughness-dominated (K-vertex) plane-strain (KGD) hydraulic fracture driven by an
/// injection rate `q` per unit height into both wings (m²/s), at time `t` (s): ℓ = 0.9324
/// (E'Qt/K')^{2/3}, w₀ = 0.6828 (K'²Qt/E'²)^{1/3}, p = 0.1831 (K'⁴/(E'Qt))^{1/3} (zero viscosity,
/// zero leak-off; Spence & Sharp 1985, Garagash & Detournay 2005; Detournay 2016, Annu. Rev.
/// Fluid Mech. 48, Table 1). `e_prime` = E', `k_prime` = K'.
pub fn kgd_k_vertex(e_prime: f64, k_prime: f64, q: f64, t: f64) -> FractureVertex {
    let qt = q * t;
    FractureVertex {
        size: 0.9324 * (e_prime * qt / k_prime).powf(2.0 / 3.0),
        opening: 0.6828 * (k_prime * k_prime * qt / (e_prime * e_prime)).powf(1.0 / 3.0),
        net_pressure: 0.1831 * (k_prime.powi(4) / (e_prime * qt)).powf(1.0 / 3.0),
    }
}

/// The toughness-dominated (K-vertex) radial (penny-shaped) hydraulic fracture driven by an
/// injection rate `q` (m³/s) at time `t` (s): R = 0.8546 (E'Qt/K')^{2/5}, w₀ = 0.6537
/// (K'⁴Qt/E'⁴)^{1/5}, p = 0.3004 (K'⁶/(E'Qt))^{1/5} (zero viscosity, zero leak-off; Savitski &
/// Detournay 2002, Int. J. Solids Struct. 39; Detournay 2016, Table 1).
pub fn radial_k_vertex(e_prime: f64, k_prime: f64, q: f64, t: f64) -> FractureVertex {
    let qt = q * t;
    FractureVertex {
        size: 0.8546 * (e_prime * qt / k_prime).powf(0.4),
        opening: 0.6537 * (k_prime.powi(4) * qt / e_prime.powi(4)).powf(0.2),
        net_pressure: 0.3004 * (k_prime.powi(6) / (e_prime * qt)).powf(0.2),
    }
}

/// The viscosity-dominated (M-vertex) radial (penny-shaped) hydraulic fracture driven by an
/// injection rate `q` (m³/s) at time `t` (s): R = 0.6955 (E'Q³t⁴/μ')^{1/9}, w₀ = 1.1901
/// (μ'²Q³t/E'²)^{1/9} (zero toughness, zero leak-off, no fluid lag; Savitski & Detournay 2002,
/// Int. J. Solids Struct. 39; Detournay 2016, Annu. Rev. Fluid Mech. 48, Table 1). The inlet
/// pressure of this solution is singular (logarithmically, at a point source), so `net_pressure`
/// is the scale E'ε = E'(μ'/(E't))^{1/3} of the net pressure, not a value at the well.
/// `e_prime` = E', `mu_prime` = μ' = 12μ.
pub fn radial_m_vertex(e_prime: f64, mu_prime: f64, q: f64, t: f64) -> FractureVertex {
    FractureVertex {
        size: 0.6955 * (e_prime * q.powi(3) * t.powi(4) / mu_prime).powf(1.0 / 9.0),
        opening: 1.1901
            * (mu_prime * mu_prime * q.powi(3) * t / (e_prime * e_prime)).powf(1.0 / 9.0),
        net_pressure: e_prime * (mu_prime / (e_prime * t)).powf(1.0 / 3.0),
    }
}

/// The dimensionless toughness of a radial hydraulic fracture, K = K'(t²/(μ'⁵Q³E'¹³))^{1/18}: it
/// grows as t^{1/9} from the viscosity-dominated M-vertex (K ≲ 1) to the toughness-dominated
/// K-vertex (K ≳ 3.5) (Savitski & Detournay 2002).
pub fn radial_dimensionless_toughness(
    e_prime: f64,
    k_prime: f64,
    mu_prime: f64,
    q: f64,
    t: f64,
) -> f64 {
    k_prime * (t * t / (mu_prime.powi(5) * q.powi(3) * e_prime.powi(13))).powf(1.0 / 18.0)
}

/// The dimensionless toughness of a plane-strain (KGD) hydraulic fracture, K = K'/(E'³μ'Q)^{1/4}
/// (time-independent; viscosity-dominated below ≈ 1, toughness-dominated above ≈ 4; Detournay
/// 2004, Int. J. Geomech. 4).
pub fn kgd_dimensionless_toughness(e_prime: f64, k_prime: f64, mu_prime: f64, q: f64) -> f64 {
    k_prime / (e_prime.powi(3) * mu_prime * q).powf(0.25)
}

/// Breakdown pressure of a borehole in impermeable rock (Hubbert & Willis 1957): the hoop stress
/// at the wall, 3σ_h − σ_H − p (compression positive), reaches the tensile strength −T:
/// P_b = 3σ_h − σ_H + T. Stresses as positive compressions (Pa).
pub fn hubbert_willis(sigma_h: f64, sigma_hh: f64, tensile_strength: f64) -> f64 {
    3.0 * sigma_h - sigma_hh + tensile_strength
}

/// Breakdown pressure of a borehole whose wall lets the fluid into a poroelastic rock (Haimson &
/// Fairhurst 1967): the pore pressure at the wall equals the borehole pressure p and adds the
/// poroelastic hoop compression 2η(p − p₀), η = α(1 − 2ν)/(2(1 − ν)); the effective hoop stress
/// 3σ_h − σ_H − p + 2η(p − p₀) − p reaches −T at P_b = (3σ_h − σ_H + T − 2ηp₀)/(2 − 2η).
/// Stresses as positive compressions, `p0` the initial pore pressure (Pa), `alpha` Biot's α.
pub fn haimson_fairhurst(
    sigma_h: f64,
    sigma_hh: f64,
    tensile_strength: f64,
    p0: f64,
    alpha: f64,
    poisson: f64,
) -> f64 {
    let eta = alpha * (1.0 - 2.0 * poisson) / (2.0 * (1.0 - poisson));
    (3.0 * sigma_h - sigma_hh + tensile_strength - 2.0 * eta * p0) / (2.0 - 2.0 * eta)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn breakdown_pressures_satisfy_their_wall_criteria() {
        let (sh, s_h, t, nu) = (5e6, 10e6, 5e6, 0.25);
        assert_eq!(hubbert_willis(sh, s_h, t), 10e6);
        // α = 1, ν = 1/4: η = 1/3 and P_b = 10 MPa / (4/3)
        assert!((haimson_fairhurst(sh, s_h, t, 0.0, 1.0, nu) - 7.5e6).abs() < 1e-6);
        // the effective hoop stress at P_b is −T, whatever p₀
        for p0 in [0.0, 1e6, 3e6] {
            let p = haimson_fairhurst(sh, s_h, t, p0, 0.8, nu);
            let eta = 0.8 * (1.0 - 2.0 * nu) / (2.0 * (1.0 - nu));
            let hoop = 3.0 * sh - s_h - p + 2.0 * eta * (p - p0) - p;
            assert!((hoop + t).abs() < 1e-6 * t, "p0 {p0}: {hoop}");
        }
    }

    #[test]
    fn svk_reduces_to_linear_for_small_strain() {
        let h = 1e-7;
        let gu = [[h, 2.0 * h, 0.0], [0.0, -h, 0.5 * h], [h, 0.0, 3.0 * h]];
        let f = [
            [1.0 + gu[0][0], gu[0][1], gu[0][2]],
            [gu[1][0], 1.0 + gu[1][1], gu[1][2]],
            [gu[2][0], gu[2][1], 1.0 + gu[2][2]],
        ];
        let a = linear_stress(&gu, 10e9, 0.3);
        let b = svk_cauchy_stress(&f, 10e9, 0.3);
        for k in 0..6 {
            assert!(
                (a[k] - b[k]).abs() < 1e-5 * 10e9 * h,
                "{k}: {} vs {}",
                a[k],
                b[k]
            );
        }
    }

    #[test]
    fn hondros_tends_to_the_point_load_formula() {
        let (r, t, load) = (0.05, 0.02, 1e4);
        let alpha = 1e-4;
        let p = load / (2.0 * alpha * r * t);
        let point = 2.0 * load / (std::f64::consts::PI * 2.0 * r * t);
        assert!((hondros_centre_stress(p, alpha) / point - 1.0).abs() < 1e-7);
    }

    #[test]
    fn seepage_column_meets_its_boundary_conditions() {
        let (l, c, p0) = (2.0, 1e-3, 1e6);
        let t = 200.0;
        assert!((seepage_column(0.0, t, l, c, p0) - p0).abs() < 1e-9 * p0);
        // no flow at x = L: zero slope
        let h = 1e-5;
        let slope = (seepage_column(l, t, l, c, p0) - seepage_column(l - h, t, l, c, p0)) / h;
        assert!(slope.abs() < 1e-3 * p0 / l);
        // late times: uniform p0
        assert!((seepage_column(1.0, 1e7, l, c, p0) - p0).abs() < 1e-6 * p0);
    }

    #[test]
    fn anisotropic_point_source_reduces_to_the_isotropic_one() {
        let k = [[2.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 2.0]];
        let p = anisotropic_point_source([0.0, 3.0, 4.0], k, 1.5, 0.7);
        // isotropic: μQ/(4π k r)
        assert!((p - 1.5 * 0.7 / (4.0 * std::f64::consts::PI * 2.0 * 5.0)).abs() < 1e-15);
        // anisotropic: along a principal axis the distance scales by 1/√k_i
        let ka = [[1.0, 0.0, 0.0], [0.0, 4.0, 0.0], [0.0, 0.0, 16.0]];
        let py = anisotropic_point_source([0.0, 2.0, 0.0], ka, 1.0, 1.0);
        assert!((py - 1.0 / (4.0 * std::f64::consts::PI * 8.0 * 1.0)).abs() < 1e-15);
    }

    #[test]
    fn terzaghi_starts_at_p0_and_drains() {
        let (h, cv, p0) = (1.0, 1.0, 1e5);
        assert_eq!(terzaghi_mean_pressure(0.0, h, cv, p0), p0);
        // early: the series still sums to nearly p0
        assert!((terzaghi_mean_pressure(1e-6, h, cv, p0) / p0 - 1.0).abs() < 2e-3);
        assert!(terzaghi_pressure(0.0, 0.1, h, cv, p0).abs() < 1e-9 * p0);
        assert!(terzaghi_mean_pressure(10.0, h, cv, p0) < 1e-9 * p0);
        // the mean is the average of the profile
        let n = 2000;
        let avg: f64 = (0..n)
            .map(|i| terzaghi_pressure((i as f64 + 0.5) / n as f64, 0.2, h, cv, p0))
            .sum::<f64>()
            / n as f64;
        assert!((avg - terzaghi_mean_pressure(0.2, h, cv, p0)).abs() < 1e-5 * p0);
    }

    #[test]
    fn mandel_starts_uniform_and_shows_the_mandel_cryer_rise() {
        let (k, g) = (5.556e7, 4.167e7);
        let (b, nu, nu_u, c) = mandel_constants(k, g, 1.0, 1.0 / 3e-9, 6e-8);
        assert!((nu - 0.2).abs() < 1e-3 && nu_u > nu && b > 0.0 && b < 1.0);
        // the classical form of c agrees: 2κB²G(1−ν)(1+ν_u)²/(9(1−ν_u)(ν_u−ν))
        let c2 = 2.0 * 6e-8 * b * b * g * (1.0 - nu) * (1.0 + nu_u).powi(2)
            / (9.0 * (1.0 - nu_u) * (nu_u - nu));
        assert!((c / c2 - 1.0).abs() < 1e-9, "{c} vs {c2}");
        let m = Mandel {
            a: 1.0,
            force: 1e5,
            b,
            nu_u,
            c,
            roots: mandel_roots(nu, nu_u, 400),
        };
        let p0 = m.initial_pressure();
        // just after loading: uniform p0 away from the drained edge
        let early = m.pressure(0.3, 1e-7);
        assert!((early / p0 - 1.0).abs() < 1e-2, "{early} vs {p0}");
        // Mandel–Cryer: the centre pressure first rises above p0
        let centre = m.pressure(0.0, 0.01);
        assert!(centre > p0, "{centre} vs {p0}");
    }

    #[test]
    fn uniaxial_stress_recovers_hooke() {
        let (e, nu) = (30e9, 0.2);
        let eps = -1e-4;
        let (em, num) = uniaxial_moduli(e * eps, eps, -nu * eps);
        assert!((em - e).abs() < 1e-3 && (num - nu).abs() < 1e-15);
    }

    #[test]
    fn k_vertex_solutions_hold_their_volume_and_griffith_balance() {
        // a uniformly pressurised crack: its volume is the injected one and K_I = K_Ic
        let (ep, kic, t) = (20.8e9, 1e6, 0.7);
        let kp = toughness_scale(kic);
        let pi = std::f64::consts::PI;
        // plane strain, both wings: V = π ℓ w₀ / 2 (elliptic profile), K_I = p √(π ℓ), w₀ = 4pℓ/E'
        let q = 2.24e-4;
        let k = kgd_k_vertex(ep, kp, q, t);
        assert!((pi * k.size * k.opening / 2.0 / (q * t) - 1.0).abs() < 1e-3);
        assert!((k.net_pressure * (pi * k.size).sqrt() / kic - 1.0).abs() < 1e-3);
        assert!((4.0 * k.net_pressure * k.size / ep / k.opening - 1.0).abs() < 1e-3);
        // radial: V = 16 p R³/(3E'), K_I = 2p √(R/π), w₀ = 8pR/(πE')
        let q = 1e-4;
        let r = radial_k_vertex(ep, kp, q, t);
        let v = 16.0 * r.net_pressure * r.size.powi(3) / (3.0 * ep);
        assert!((v / (q * t) - 1.0).abs() < 1e-3);
        assert!((2.0 * r.net_pressure * (r.size / pi).sqrt() / kic - 1.0).abs() < 1e-3);
        assert!((8.0 * r.net_pressure * r.size / (pi * ep) / r.opening - 1.0).abs() < 1e-3);
    }

    #[test]
    fn m_vertex_holds_its_volume_and_regimes_scale() {
        // the M-vertex opening profile w = w₀(1+ρ)^0.487(1−ρ)^{2/3} (Dontsov 2016, R. Soc. Open
        // Sci. 3, a fit within 1 % of Savitski & Detournay's) holds the injected volume:
        // V = 2πR² ∫ w ρ dρ
        let (ep, mup, q, t) = (20.8e9, 12e-3, 8e-5, 0.5);
        let m = radial_m_vertex(ep, mup, q, t);
        let n = 20_000;
        let integral: f64 = (0..n)
            .map(|i| {
                let rho = (i as f64 + 0.5) / n as f64;
                (1.0 + rho).powf(0.487) * (1.0 - rho).powf(2.0 / 3.0) * rho / n as f64
            })
            .sum();
        let v = 2.0 * std::f64::consts::PI * m.size * m.size * m.opening * integral;
        assert!((v / (q * t) - 1.0).abs() < 0.01, "{}", v / (q * t));
        // K grows as t^{1/9}
        let kp = toughness_scale(0.2e6);
        let k1 = radial_dimensionless_toughness(ep, kp, mup, q, t);
        let k2 = radial_dimensionless_toughness(ep, kp, mup, q, 2f64.powi(9) * t);
        assert!((k2 / k1 - 2.0).abs() < 1e-12);
        // K = 1 where the M-vertex's net pressure E'ε is the toughness's K'/√R
        let t1 = t * (1.0 / k1).powi(9);
        let m1 = radial_m_vertex(ep, mup, q, t1);
        let ratio = m1.net_pressure * m1.size.sqrt() / kp;
        assert!((ratio - 0.6955f64.sqrt()).abs() < 1e-9, "{ratio}");
        let kgd = kgd_dimensionless_toughness(ep, kp, mup, q);
        assert!((kgd - kp / (ep * ep * ep * mup * q).sqrt().sqrt()).abs() < 1e-12 * kgd);
    }
}
