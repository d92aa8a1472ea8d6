//! Unit tests of the fracture flow on flat strips of triangles.

use super::*;

/// A strip of nx × ny squares of size (lx/nx, ly/ny) in the plane z = 0, each split in two; vertex
/// (i, j) is j(nx+1) + i. Returns the corners of each triangle (vertex ids) and the positions.
fn strip(nx: usize, ny: usize, lx: f64, ly: f64) -> (Vec<[u32; 3]>, Vec<[f64; 3]>) {
    let id = |i: usize, j: usize| (j * (nx + 1) + i) as u32;
    let mut x = Vec::new();
    for j in 0..=ny {
        for i in 0..=nx {
            x.push([lx * i as f64 / nx as f64, ly * j as f64 / ny as f64, 0.0]);
        }
    }
    let mut t = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            if (i + j) % 2 == 0 {
                t.push([a, b, c]);
                t.push([a, c, d]);
            } else {
                t.push([a, b, d]);
                t.push([b, c, d]);
            }
        }
    }
    (t, x)
}

fn network(tris: &[[u32; 3]], x: &[[f64; 3]], a: f64, params: FlowParams) -> FractureFlow {
    let mut f = FractureFlow::new(params).unwrap();
    for (k, t) in tris.iter().enumerate() {
        let g = FaceGeometry {
            corners: t.map(|v| x[v as usize]),
            aperture: [a; 3],
            pressed: [0.0; 3],
        };
        f.add_face(k as u32, *t, g);
    }
    f
}

fn column(x: &[[f64; 3]], at: f64) -> Vec<u32> {
    (0..x.len() as u32)
        .filter(|&v| (x[v as usize][0] - at).abs() < 1e-12)
        .collect()
}

#[test]
fn parallel_plates_carry_the_cubic_law_flux_with_a_linear_profile() {
    let (l, w, a, dp) = (2.0, 0.5, 2e-4, 3e5);
    let (t, x) = strip(10, 3, l, w);
    let params = FlowParams::water();
    for implicit in [true, false] {
        let mut f = network(&t, &x, a, params);
        f.fill(0.0);
        f.hold(&column(&x, 0.0), dp);
        f.hold(&column(&x, l), 0.0);
        let q = hfdem_analytic::cubic_law_flux(a, params.viscosity, dp, l) * w;
        if implicit {
            for _ in 0..5 {
                f.step_implicit(10.0).unwrap();
            }
        } else {
            // the diffusion time L²/D, D = a² K_f/(12 μ), is tiny here: a few hundred steps
            let dt = f.stable_step();
            for _ in 0..20_000 {
                f.advance_explicit(dt, 1.0);
            }
        }
        let inflow = f.held_inflow(&column(&x, 0.0));
        let outflow = -f.held_inflow(&column(&x, l));
        assert!(
            (inflow / q - 1.0).abs() < 1e-9,
            "{implicit}: {inflow} vs {q}"
        );
        assert!((outflow / q - 1.0).abs() < 1e-9);
        for v in 0..x.len() as u32 {
            let p = f.pressure[f.dof(v).unwrap() as usize];
            let exact = dp * (1.0 - x[v as usize][0] / l);
            assert!((p - exact).abs() < 1e-9 * dp, "vertex {v}: {p} vs {exact}");
        }
        assert!(f.balance().relative_error() < 1e-9);
    }
}

#[test]
fn pressure_step_follows_the_diffusion_solution() {
    // p(x, t) of a step at x = 0, no flow at x = L; D = a² K_f / (12 μ)
    let (l, a) = (1.0, 1e-4);
    let params = FlowParams {
        bulk_modulus: 1e7,
        ..FlowParams::water()
    };
    let d = a * a * params.bulk_modulus / (12.0 * params.viscosity);
    let (t, x) = strip(80, 1, l, 0.02);
    let mut f = network(&t, &x, a, params);
    f.fill(0.0);
    f.hold(&column(&x, 0.0), 1e5);
    let time = 0.1 * l * l / d;
    let n = 400;
    for _ in 0..n {
        f.advance_explicit(time / n as f64, 0.9);
    }
    let (mut num, mut den) = (0.0, 0.0);
    for v in 0..x.len() as u32 {
        let xi = x[v as usize][0];
        let exact = hfdem_analytic::seepage_column(xi, time, l, d, 1e5);
        let p = f.pressure[f.dof(v).unwrap() as usize];
        num += (p - exact).powi(2);
        den += exact * exact;
    }
    let err = (num / den).sqrt();
    assert!(err < 5e-3, "L2 {err}");
    assert!(f.balance().relative_error() < 1e-9);
}

#[test]
fn implicit_and_explicit_agree_on_a_transient() {
    let params = FlowParams {
        bulk_modulus: 1e7,
        ..FlowParams::water()
    };
    let (t, x) = strip(20, 2, 1.0, 0.1);
    let run = |implicit: bool| {
        let mut f = network(&t, &x, 1e-4, params);
        f.fill(0.0);
        f.hold(&column(&x, 0.0), 1e5);
        let dt = 1e-4;
        for _ in 0..200 {
            if implicit {
                f.step_implicit(dt).unwrap();
            } else {
                f.advance_explicit(dt, 0.5);
            }
        }
        f.pressure.clone()
    };
    let (pi, pe) = (run(true), run(false));
    let diff = pi
        .iter()
        .zip(&pe)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    // backward Euler is first order: 200 steps over the transient keep it within a few percent
    assert!(diff < 0.03 * 1e5, "{diff}");
}

#[test]
fn injection_into_a_dry_network_fills_it_from_the_well_and_conserves_mass() {
    let (t, x) = strip(12, 4, 1.2, 0.4);
    let params = FlowParams::water();
    for implicit in [true, false] {
        let mut f = network(&t, &x, 1e-4, params);
        // dry: no fill; inject at the corner vertex 0
        let well = f.dof(0).unwrap();
        f.source[well as usize] = 1e-6;
        let total = f.fracture_volume();
        let dt = 0.1 * total / 1e-6 / 50.0;
        let mut last_front = 0.0;
        for _ in 0..50 {
            if implicit {
                f.step_implicit(dt).unwrap();
            } else {
                f.advance_explicit(dt, 0.9);
            }
            assert!(f.balance().relative_error() < 1e-9, "{:?}", f.balance());
            assert!(f.pressure.iter().all(|&p| p >= params.cavitation));
            // the wetted region grows from the well
            let s = f.saturation();
            let front = (0..x.len())
                .filter(|&v| s[f.dof(v as u32).unwrap() as usize] > 0.0)
                .map(|v| x[v][0].hypot(x[v][1]))
                .fold(0.0, f64::max);
            assert!(front >= last_front);
            last_front = front;
        }
        // a tenth of the volume went in: the network is partly filled, the rest dry at p_c
        let s = f.saturation();
        let filled: f64 = s.iter().zip(f.volumes()).map(|(s, v)| s * v).sum();
        assert!(
            (filled / total - 0.1).abs() < 1e-6,
            "{implicit}: {}",
            filled / total
        );
        assert!(s.contains(&0.0));
        assert!(f.wetted_area() > 0.0);
    }
}

#[test]
fn closing_a_sealed_crack_raises_its_pressure_by_the_fluid_stiffness() {
    let (t, x) = strip(4, 4, 1.0, 1.0);
    let params = FlowParams::water();
    let (a0, a1) = (1e-4, 0.99e-4);
    for implicit in [true, false] {
        let mut f = network(&t, &x, a0, params);
        f.fill(0.0);
        let v0 = f.fracture_volume();
        f.update_geometry(|k| FaceGeometry {
            corners: t[k as usize].map(|v| x[v as usize]),
            aperture: [a1; 3],
            pressed: [0.0; 3],
        });
        if implicit {
            f.step_implicit(1e-3).unwrap();
        } else {
            f.advance_explicit(1e-3, 0.5);
        }
        // v = V(1 + p/K_f) with v = V₀: p = K_f (V₀/V − 1)
        let exact = params.bulk_modulus * (v0 / f.fracture_volume() - 1.0);
        for &p in &f.pressure {
            assert!((p / exact - 1.0).abs() < 1e-9, "{p} vs {exact}");
        }
    }
}

#[test]
fn stiff_water_in_a_tight_crack_is_stable_implicitly_and_subcycled_explicitly() {
    // K_f = 2.2 GPa, a = 10 µm, 1 cm faces: the explicit limit falls to ~1e-6 s
    let (t, x) = strip(30, 3, 0.3, 0.03);
    let params = FlowParams::water();
    let mut f = network(&t, &x, 1e-5, params);
    f.fill(0.0);
    f.hold(&column(&x, 0.0), 1e6);
    let limit = f.stable_step();
    assert!(limit < 1e-5, "{limit}");
    // implicit at a step 10⁴ times the limit: bounded and monotone in x
    for _ in 0..10 {
        f.step_implicit(1e4 * limit).unwrap();
    }
    assert!(
        f.pressure
            .iter()
            .all(|&p| (-1e-6..=1e6 * (1.0 + 1e-9)).contains(&p))
    );
    assert!(f.balance().relative_error() < 1e-9);
    // explicit over the same interval: subcycled to the limit, same answer within 1 %
    let mut e = network(&t, &x, 1e-5, params);
    e.fill(0.0);
    e.hold(&column(&x, 0.0), 1e6);
    let mut subs = 0;
    for _ in 0..10 {
        subs += e.advance_explicit(1e4 * limit, 1.0);
    }
    assert!(subs >= 100_000);
    let diff = f
        .pressure
        .iter()
        .zip(&e.pressure)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(diff < 1e4, "{diff}");
}

#[test]
fn a_cavity_lumps_its_vertices_and_stores_its_volume() {
    let (t, x) = strip(4, 1, 1.0, 0.25);
    let params = FlowParams {
        bulk_modulus: 1e9,
        ..FlowParams::water()
    };
    let mut f = FractureFlow::new(params).unwrap();
    let well = f.add_cavity(&column(&x, 0.0), 1e-3);
    for (k, tri) in t.iter().enumerate() {
        f.add_face(
            k as u32,
            *tri,
            FaceGeometry {
                corners: tri.map(|v| x[v as usize]),
                aperture: [1e-4; 3],
                pressed: [0.0; 3],
            },
        );
    }
    assert_eq!(f.dof(0), Some(well));
    assert_eq!(f.dof(5), Some(well));
    assert!(f.volumes()[well as usize] > 1e-3);
    f.fill(0.0);
    f.source[well as usize] = 1e-6;
    f.step_implicit(1.0).unwrap();
    f.source[well as usize] = 0.0;
    for _ in 0..5 {
        f.step_implicit(1.0).unwrap();
    }
    // the injected microlitre compressed the fluid everywhere by the same pressure
    let total = f.fracture_volume();
    let p = params.bulk_modulus * 1e-6 / total;
    assert!(f.pressure.iter().all(|&q| (q / p - 1.0).abs() < 1e-6));
}

#[test]
fn exchange_leak_off_drains_a_sealed_crack_into_the_matrix() {
    let (t, x) = strip(3, 3, 1.0, 1.0);
    let params = FlowParams {
        bulk_modulus: 1e8,
        ..FlowParams::water()
    };
    let mut f = network(&t, &x, 1e-4, params);
    f.fill(1e5);
    let area = f.dof_area();
    for i in 0..f.len() {
        f.exchange[i] = 1e-14 * 2.0 * area[i];
    }
    for _ in 0..100 {
        f.step_implicit(1.0).unwrap();
    }
    assert!(f.balance().leaked > 0.0);
    assert!(f.balance().relative_error() < 1e-9);
    // the pressure decays towards the matrix pressure (0) and never below p_c
    assert!(f.pressure.iter().all(|&p| (0.0..1e5).contains(&p)));
}

#[test]
fn bad_parameters_are_refused_with_the_reason() {
    let bad = FlowParams {
        aperture_min: 0.0,
        ..FlowParams::water()
    };
    let e = FractureFlow::new(bad).unwrap_err().to_string();
    assert!(e.contains("a_min"), "{e}");
    let bad = FlowParams {
        viscosity: -1.0,
        ..FlowParams::water()
    };
    assert!(
        FractureFlow::new(bad)
            .unwrap_err()
            .to_string()
            .contains("viscosity")
    );
}

#[test]
fn pressed_faces_close_the_storage_but_not_the_conductance() {
    // two strips at a = 2e-4 m, one of them pressed by 5e-5 m at every corner
    let (l, w, a, dp) = (2.0, 0.5, 2e-4, 3e5);
    let (t, x) = strip(10, 3, l, w);
    let params = FlowParams::water();
    let run = |pressed: f64| {
        let mut f = FractureFlow::new(params).unwrap();
        for (k, tri) in t.iter().enumerate() {
            let g = FaceGeometry {
                corners: tri.map(|v| x[v as usize]),
                aperture: [a; 3],
                pressed: [-pressed; 3],
            };
            f.add_face(k as u32, *tri, g);
        }
        f.fill(0.0);
        f.hold(&column(&x, 0.0), dp);
        f.hold(&column(&x, l), 0.0);
        for _ in 0..200 {
            f.step_implicit(10.0).unwrap();
        }
        (f.fracture_volume(), f.held_inflow(&column(&x, 0.0)))
    };
    let (v_open, q_open) = run(0.0);
    let (v_pressed, q_pressed) = run(5e-5);
    // storage: the whole strip's volume at the closed aperture, exactly
    assert!((v_open - a * l * w).abs() < 1e-12 * v_open, "{v_open}");
    assert!(
        (v_pressed - (a - 5e-5) * l * w).abs() < 1e-12 * v_open,
        "{v_pressed}"
    );
    // conductance: the cubic-law flux of the open aperture in both (steady state)
    let q = hfdem_analytic::cubic_law_flux(a, params.viscosity, dp, l) * w;
    for got in [q_open, q_pressed] {
        assert!((got - q).abs() < 1e-6 * q, "{got} vs {q}");
    }
    // a pressing past the floor leaves a_min
    let (v_floor, _) = run(1.0);
    assert!(
        (v_floor - params.aperture_min * l * w).abs() < 1e-12 * v_open,
        "{v_floor}"
    );
}
