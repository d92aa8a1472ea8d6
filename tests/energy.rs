//! The energy account (`Model::energy_account`): the work of the loads, of the fracture fluid,
//! of the pore fluid and of contact goes into the strain energy, the prestress's part of the
//! potential, the kinetic energy, damping and the joints — counted from the start, when the rock
//! and its joints already carry the in-situ stress, with the kinetic energy the scene starts
//! with as its opening balance.

use std::path::Path;

/// A jointed block under true-triaxial in-situ stress held by the matching boundary pressures,
/// then the top pressure raised from 3 to 5 MPa: `{strain}` and `{damping}` filled in.
const BLOCK: &str = r#"Scene(
    mesh: Box(min: (0, 0, 0), max: (1, 1, 1), cells: (4, 4, 4)),
    materials: [Material(region: "*", density: 2600, young: 20e9, poisson: 0.25)],
    strain: STRAIN,
    damping: DAMPING,
    in_situ: [InSitu(region: "*", stress: (-5e6, -4e6, -3e6, 0, 0, 0))],
    joints: Joints(
        fracturable: ["*"],
        law: JointLaw(penalty: 2e11, tensile_strength: 4e6, cohesion: 8e6, friction: 35, g_i: 47, g_ii: 470, residual_friction: 30),
    ),
    boundary: [
        Fixed(on: "xmin", axes: "x"), Fixed(on: "ymin", axes: "y"), Fixed(on: "zmin", axes: "z"),
        Pressure(on: "xmax", value: 5e6), Pressure(on: "ymax", value: 4e6),
        Pressure(on: "zmax", value: 5e6, amplitude: Table([(0, 0.6), (2e-3, 1.0)])),
    ],
    time: Time(end: 4e-3, safety: SAFETY),
    output: Output(vtu: false, series: false),
)"#;

fn account(strain: &str, damping: &str, safety: f64) -> [f64; 7] {
    let text = BLOCK
        .replace("STRAIN", strain)
        .replace("DAMPING", damping)
        .replace("SAFETY", &safety.to_string());
    let (built, mut m) = hfdem::run::prepare(&text, Path::new("energy.ron")).expect("scene");
    let steps = hfdem::run::planned_steps(&built, m.dt());
    for _ in 0..steps {
        m.step();
    }
    m.check().expect("stable");
    let a = m.energy_account();
    [
        a.external,
        a.strain,
        a.prestress,
        a.kinetic,
        a.damped,
        a.joints,
        steps as f64,
    ]
}

/// The residual W − (U + U₀ + K + D + J) over the largest term, at the time-step factor `safety`.
fn residual(strain: &str, damping: &str, safety: f64) -> f64 {
    let [w, u, u0, k, d, j, _] = account(strain, damping, safety);
    let scale = [w, u, u0, k, d, j]
        .iter()
        .map(|x| x.abs())
        .fold(0.0, f64::max);
    // every term is there: the prestress's part and the joints' are a third and a quarter of W
    assert!(u0 > 0.2 * w && j > 0.2 * w, "U0 {u0}, J {j} against W {w}");
    (w - (u + u0 + k + d + j)) / scale
}

/// The balance closes to the time discretisation's error: below 1e-3 of the largest term at the
/// step factor 0.8, and halving with the step (the central difference's velocities sit half a
/// step from the work's positions: first order) — a term missing from the account would not
/// fall. Measured: 8.5e-4, 4.4e-4, 2.2e-4 (Green–Lagrange, undamped) and 2.2e-4, 1.1e-4, 5.0e-5
/// (small strain, 10 % critical damping) at factors 0.8, 0.4, 0.2. Without the prestress's part
/// the residual would be U₀ itself: 0.23 and 0.27 of W here.
#[test]
fn the_loads_work_is_the_prestressed_rocks_energy_and_its_joints() {
    for (strain, damping) in [("GreenLagrange", "None"), ("Small", "Critical(0.1)")] {
        let r: Vec<f64> = [0.8, 0.4, 0.2]
            .iter()
            .map(|&s| residual(strain, damping, s))
            .collect();
        assert!(r[0].abs() < 1e-3, "{strain}: {r:?}");
        for w in r.windows(2) {
            let ratio = w[0] / w[1];
            assert!(
                (1.7..2.3).contains(&ratio),
                "{strain}: {r:?} does not halve with the step"
            );
        }
    }
}

/// The fracture-injection demo (joints under in-situ stress, a pre-existing crack opened by the
/// injected fluid): the fluid's work on the crack faces joins the loads'.
fn injection_residual(safety: f64) -> (f64, [f64; 7]) {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/demos/fracture-injection.ron"),
    )
    .expect("demo");
    residual_of(&text.replace("safety: 0.5", &format!("safety: {safety}")))
}

/// The residual W + W_f − (U + U₀ + K + D + J) of a scene run to its end over the largest term
/// (`Model::energy_account`), and the terms.
fn residual_of(text: &str) -> (f64, [f64; 7]) {
    let (built, mut m) = hfdem::run::prepare(text, Path::new("inj.ron")).expect("scene");
    let steps = hfdem::run::planned_steps(&built, m.dt());
    for _ in 0..steps {
        m.step();
    }
    let a = m.energy_account();
    let t = [
        a.external,
        a.fluid,
        a.strain,
        a.prestress,
        a.kinetic,
        a.damped,
        a.joints,
    ];
    (a.relative_residual(), t)
}

/// A scene file's `scene:` (a case or a hard case), with `safety: {from}` set to `to`.
fn scene_of(file: &str, from: &str, to: f64) -> String {
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(file))
        .expect("scene file");
    let start = text.find("scene: Scene(").expect("a scene") + "scene: ".len();
    let end = text.rfind(')').expect("closed");
    let scene = text[start..end].trim_end().trim_end_matches(',');
    let key = format!("safety: {from}");
    assert!(scene.contains(&key), "{file} has no {key}");
    scene.replace(&key, &format!("safety: {to}"))
}

/// Runs a scene to its end, watching its energy account 50 times; the worst residual over the
/// run's largest term, and the terms at the end.
fn watched(text: &str) -> (f64, hfdem::coupling::EnergyAccount) {
    let (built, mut m) = hfdem::run::prepare(text, Path::new("watched.ron")).expect("scene");
    let steps = hfdem::run::planned_steps(&built, m.dt());
    for s in 1..=steps {
        m.step();
        if s % (steps / 50).max(1) == 0 || s == steps {
            m.watch_energy();
        }
    }
    m.check().expect("stable");
    (m.energy_watch.relative(), m.energy_account())
}

/// Terzaghi's consolidation with compressible grains (the `terzaghi-biot` case, coarse): the
/// pore fluid resists the load, and its Biot forces' work (a third of the load's, negative)
/// closes the account. Measured −2.6e-6 and −1.3e-6 of the largest term at step factors 0.9 and
/// 0.45 — halving with the step; without the pore fluid's work the residual would be that work,
/// 0.34 of the load's.
#[test]
fn the_pore_fluids_work_closes_the_account_of_a_consolidating_column() {
    let r: Vec<f64> = [0.9, 0.45]
        .iter()
        .map(|&s| {
            let (r, a) = watched(&scene_of("cases/verification/terzaghi-biot.ron", "0.9", s));
            assert!(a.pore_fluid < -0.2 * a.external, "{a:?}");
            r
        })
        .collect();
    assert!(r[0].abs() < 1e-4, "{r:?}");
    let ratio = r[0] / r[1];
    assert!((1.7..2.3).contains(&ratio), "{r:?} does not halve");
}

/// Four blocks thrown at each other at 20 m/s (the `fragments-colliding` hard case): their
/// kinetic energy at the start is the account's opening balance, and contact's work (the
/// friction and the dashpot take most of it) its largest outgoing term. The worst residual over
/// 50 watches, measured: −4.8e-3, −5.5e-4 and −4.6e-4 of the largest term (the initial kinetic
/// energy, 2 000 J) at step factors 0.8, 0.4 and 0.2 — within the model's limit and falling
/// with the step, if not in proportion (the contacts chatter); without contact's work the
/// residual would be of order 1.
#[test]
fn contacts_work_closes_the_account_of_colliding_blocks() {
    let r: Vec<f64> = [0.8, 0.4]
        .iter()
        .map(|&s| {
            let (r, a) = watched(&scene_of("cases/hard/fragments-colliding.ron", "0.8", s));
            assert!(a.initial > 1e3 && a.contact < -0.3 * a.initial, "{a:?}");
            r
        })
        .collect();
    assert!(
        r[0].abs() < hfdem::coupling::ENERGY_BALANCE_LIMIT && r[1].abs() < 0.5 * r[0].abs(),
        "{r:?}"
    );
}
/// The balance with the fluid's work closes as the dry one does: measured −3.3e-5, −1.6e-5,
/// −8.0e-6 of the largest term (the fluid's work, 5.0 J) at step factors 0.5, 0.25, 0.125 —
/// halving with the step. Without the fluid's work the residual is that work itself.
#[test]
fn the_fluids_work_on_the_crack_faces_closes_the_account_of_a_fluid_driven_crack() {
    let r: Vec<f64> = [0.5, 0.25, 0.125]
        .iter()
        .map(|&s| {
            let (r, t) = injection_residual(s);
            // the fluid drives it: its work is the largest term, the joints' (the in-situ
            // compression given back as the crack opens) of the order of the strain energy
            assert!(t[1] > 0.0 && t[1] >= t[0].abs() && t[6] < 0.0, "{t:?}");
            r
        })
        .collect();
    assert!(r[0].abs() < 1e-4, "{r:?}");
    for w in r.windows(2) {
        let ratio = w[0] / w[1];
        assert!(
            (1.7..2.3).contains(&ratio),
            "{r:?} does not halve with the step"
        );
    }
}

/// The same crack on one side of its plane, the plane a mirror: the ghosts' share of the fluid's
/// work is booked with it and their holding force in W_ext, so the half's account closes too
/// (measured −1.5e-5 and −7.2e-6 of W_f at step factors 0.5 and 0.25).
#[test]
fn a_mirrored_cracks_account_closes_with_its_ghosts() {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/demos/fracture-injection.ron"),
    )
    .expect("demo");
    let half = [
        (
            r#"min: (-1, -1, -1), max: (1, 1, 1), cells: (12, 12, 12), layer: Layer(axis: "z", at: 0.0, below: "lower", above: "upper")"#,
            "min: (-1, -1, 0), max: (1, 1, 1), cells: (12, 12, 6)",
        ),
        ("interfaces: true,", r#"mirror: ["zmin"],"#),
        (r#"Fixed(on: "zmin", axes: "z"), "#, ""),
    ]
    .iter()
    .fold(text, |t, (a, b)| {
        assert!(t.contains(a), "the demo has no {a:?}");
        t.replace(a, b)
    });
    let (r, t) = residual_of(&half);
    assert!(t[1] > 0.0, "{t:?}");
    assert!(r.abs() < 1e-4, "{r} ({t:?})");
}

/// The stability map's scene (`xtask/src/stability.rs`: a fully jointed block under (5, 5, 3) MPa
/// with a horizontal flaw) at 10 E and the step factor 0.25, its flaw filled with water at 8 MPa
/// and sealed: no injection.
fn sealed_flaw() -> String {
    [
        ("PENALTY", "2e11"),
        ("SCALING", "1"),
        ("FACTOR", "0.25"),
        ("END", "1.27e-2"),
        ("initial_pressure: 0,", "initial_pressure: 8e6,"),
        (
            "injection: [Injection(at: Point(0, 0, 0), pressure: 8e6, amplitude: SmoothRamp(duration: RAMP))],",
            "injection: [],",
        ),
    ]
    .iter()
    .fold(
        include_str!("../xtask/src/stability-scene.ron").to_string(),
        |t, (a, b)| {
            assert!(t.contains(a), "the map's scene has no {a:?}");
            t.replace(a, b)
        },
    )
}

/// The sealed fluid opens the flaw, the damped body comes to rest, and a sealed fluid can do only
/// the work its compression stores. Its pressure pushes on the flaw's pressed faces at the rim as
/// on the open ones, so the fluid's volume must answer their motion too: while the aperture
/// ignored pressed faces (the separation clamped at zero) the fluid's work grew without bound,
/// from 8 J at 2 ms to 41 J at 12.7 ms, the kinetic energy near 1 J. The step factor 0.25 leaves
/// the fluid most of its stiffness; at 0.5 the fluid is softened to fit the step and this sealed
/// flaw did not show the defect (the stability map's held-pressure runs showed it there).
#[test]
fn a_sealed_pressurised_crack_comes_to_rest_having_done_bounded_work() {
    let (built, mut m) =
        hfdem::run::prepare(&sealed_flaw(), Path::new("sealed.ron")).expect("scene");
    let steps = hfdem::run::planned_steps(&built, m.dt());
    let mut third = None;
    for s in 1..=steps {
        m.step();
        if s == steps / 3 {
            third = Some(m.energy_account());
        }
    }
    m.check().expect("stable");
    let (a, end) = (third.expect("a third of the run"), m.energy_account());
    // measured: 6.79e-2 J at a third, 6.81e-2 J at the end, kinetic 1.1e-5 J; the old
    // separation gave 14 J and 41 J. 1 % and 1e-3 leave room for the step's error
    assert!(a.fluid > 0.0, "{a:?}");
    assert!(
        (end.fluid - a.fluid).abs() < 1e-2 * a.fluid,
        "the sealed fluid went on working: {} J at a third, {} J at the end",
        a.fluid,
        end.fluid
    );
    assert!(end.kinetic < 1e-3 * end.fluid, "not at rest: {end:?}");
    assert!(end.relative_residual().abs() < 1e-2, "{end:?}");
}
