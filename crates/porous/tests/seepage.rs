//! The seepage module on its own: exactness, convergence against the 1D series solution,
//! explicit against implicit, anisotropy and the mass balance.

use hfdem_mesh::TetMesh;
use hfdem_mesh::generate::{BoxSpec, box_mesh};
use hfdem_porous::{Medium, Seepage};

fn on_plane(m: &TetMesh, axis: usize, at: f64) -> Vec<u32> {
    (0..m.vertices.len() as u32)
        .filter(|&v| (m.vertices[v as usize][axis] - at).abs() < 1e-12)
        .collect()
}

const K: f64 = 1e-15;
const MU: f64 = 1e-3;
const S: f64 = 1e-9; // c = k/(μS) = 1e-3 m²/s

#[test]
fn uniform_pressure_stays_uniform() {
    let m = box_mesh(&BoxSpec {
        cells: [3, 3, 3],
        jitter: 0.3,
        ..BoxSpec::default()
    })
    .unwrap();
    let media = vec![Medium::isotropic(K, MU, S).unwrap(); m.tets.len()];
    let mut s = Seepage::new(&m.vertices, &m.tets, &media, None).unwrap();
    s.pressure.iter_mut().for_each(|p| *p = 2e6);
    let dt = s.stable_step();
    for _ in 0..100 {
        s.step_explicit(dt);
    }
    assert!(s.pressure.iter().all(|p| (p - 2e6).abs() < 1e-9 * 2e6));
}

#[test]
fn steady_linear_pressure_is_exact_on_a_jittered_mesh() {
    // The P1 patch test: p = p0 (1 − x) between two held faces, any mesh.
    let m = box_mesh(&BoxSpec {
        cells: [4, 3, 3],
        jitter: 0.3,
        seed: 9,
        ..BoxSpec::default()
    })
    .unwrap();
    let media = vec![Medium::isotropic(K, MU, S).unwrap(); m.tets.len()];
    let mut s = Seepage::new(&m.vertices, &m.tets, &media, None).unwrap();
    s.set_pressure_boundary(&on_plane(&m, 0, 0.0), 1e6);
    s.set_pressure_boundary(&on_plane(&m, 0, 1.0), 0.0);
    for _ in 0..50 {
        s.step_implicit(1e6).unwrap(); // 1e6 s ≫ L²/c = 1e3 s
    }
    let err = m
        .vertices
        .iter()
        .zip(&s.pressure)
        .map(|(x, p)| (p - 1e6 * (1.0 - x[0])).abs())
        .fold(0.0, f64::max);
    assert!(err < 1e-9 * 1e6, "max error {err} Pa");
}

/// L2 error (relative to p0) of the column at time t, and the mass-balance error.
fn column(cells: usize, implicit: bool, t: f64) -> (f64, f64, usize) {
    let m = box_mesh(&BoxSpec {
        max: [1.0, 0.1, 0.1],
        cells: [cells, 1, 1],
        ..BoxSpec::default()
    })
    .unwrap();
    let media = vec![Medium::isotropic(K, MU, S).unwrap(); m.tets.len()];
    let mut s = Seepage::new(&m.vertices, &m.tets, &media, None).unwrap();
    s.set_pressure_boundary(&on_plane(&m, 0, 0.0), 1e6);
    let steps = if implicit {
        // backward Euler is first order in time: 4000 steps keep its error well below the mesh's
        let n = 4000;
        for _ in 0..n {
            s.step_implicit(t / n as f64).unwrap();
        }
        n
    } else {
        s.advance_explicit(t, 1.0)
    };
    let c = K / (MU * S);
    let (mut e2, mut r2) = (0.0, 0.0);
    for (x, p) in m.vertices.iter().zip(&s.pressure) {
        let exact = hfdem_analytic::seepage_column(x[0], t, 1.0, c, 1e6);
        e2 += (p - exact).powi(2);
        r2 += exact * exact;
    }
    ((e2 / r2).sqrt(), s.balance().relative_error(), steps)
}

#[test]
fn transient_column_converges_to_the_series_solution() {
    let t = 100.0; // c t / L² = 0.1: the front is half way
    let errs: Vec<f64> = [10, 20, 40].iter().map(|&n| column(n, true, t).0).collect();
    eprintln!("seep-1d L2 errors at 10, 20, 40 cells: {errs:?}");
    assert!(errs[2] < 0.01, "L2 errors {errs:?}");
    // second order in space: halving h cuts the error by about 4
    assert!(
        errs[0] / errs[1] > 3.0 && errs[1] / errs[2] > 2.5,
        "L2 errors {errs:?}"
    );
}

#[test]
fn explicit_and_implicit_agree_and_conserve_mass() {
    let t = 100.0;
    let (ei, mi, _) = column(20, true, t);
    let (ee, me, steps) = column(20, false, t);
    eprintln!(
        "20 cells: implicit L2 {ei:.3e}, explicit L2 {ee:.3e} in {steps} substeps; mass errors {mi:.1e} {me:.1e}"
    );
    assert!(
        (ei - ee).abs() < 0.2 * ei,
        "implicit {ei}, explicit {ee} ({steps} substeps)"
    );
    assert!(mi < 1e-10 && me < 1e-10, "mass balance errors {mi} {me}");
}

#[test]
fn anisotropic_darcy_velocity_follows_the_rotated_tensor() {
    // k_x:k_y:k_z = 1:4:16 on axes rotated by 30° about z: a unit pressure gradient along x drives
    // q = −k·∇p/μ, with a y component from the off-diagonal term.
    let (c, s30) = (30f64.to_radians().cos(), 30f64.to_radians().sin());
    let axes = [[c, s30, 0.0], [-s30, c, 0.0], [0.0, 0.0, 1.0]];
    let medium = Medium::anisotropic([K, 4.0 * K, 16.0 * K], axes, MU, S).unwrap();
    let k = medium.permeability;
    // rotation leaves the trace
    assert!(((k[0] + k[1] + k[2]) / K - 21.0).abs() < 1e-12);
    let m = box_mesh(&BoxSpec {
        cells: [3, 3, 3],
        jitter: 0.3,
        ..BoxSpec::default()
    })
    .unwrap();
    let media = vec![medium; m.tets.len()];
    let mut s = Seepage::new(&m.vertices, &m.tets, &media, None).unwrap();
    s.pressure = m.vertices.iter().map(|x| 1e6 * (1.0 - x[0])).collect();
    let q = s.darcy_velocity(&m.vertices, &m.tets, &media, None);
    for v in &q {
        // ∇p = (−1e6, 0, 0): q = k·(1e6, 0, 0)/μ
        assert!((v[0] - k[0] * 1e6 / MU).abs() < 1e-9 * k[0] * 1e6 / MU);
        assert!((v[1] - k[5] * 1e6 / MU).abs() < 1e-9 * k[0] * 1e6 / MU);
        assert!(v[2].abs() < 1e-9 * k[0] * 1e6 / MU);
    }
    assert!(
        Medium::anisotropic(
            [K, K, K],
            [[1.0, 1.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            MU,
            S
        )
        .is_err()
    );
    assert!(
        Medium::isotropic(-1.0, MU, S)
            .unwrap_err()
            .to_string()
            .contains("permeabilities must be > 0")
    );
}
