//! The instability guard ([`Model::check`] and the run driver) and the invariants of a run:
//! an unstable step is caught as a kinetic-energy blow-up before anything overflows, with the
//! place, the cause and the fix; an inverted element, a non-finite value and a fluid imbalance are
//! named; an unstable run keeps its outputs and adds a final snapshot; a free body keeps its
//! momentum and every fluid demo its fluid mass.

use std::path::Path;

use hfdem::coupling::Model;
use hfdem::run::{RunError, Runner, prepare};

/// A free elastic block, 2 × 2 × 2 cells of 0.1 m, its halves thrown at each other at ±1 m/s.
const FREE_BLOCK: &str = "Scene(
    mesh: Box(max: (0.2, 0.2, 0.2), cells: (4, 4, 4), jitter: 0.2, layer: Layer(axis: \"x\", at: 0.1, below: \"left\", above: \"right\")),
    materials: [Material(region: \"*\", density: 2500, young: 20e9, poisson: 0.25)],
    initial_velocity: [InitialVelocity(region: \"left\", value: (1, 0.5, 0)), InitialVelocity(region: \"right\", value: (-3, 0, 0.25))],
    time: Time(steps: 2000),
    output: Output(every: 100),
)";

fn model(text: &str) -> Model {
    prepare(text, Path::new("reliability.ron"))
        .expect("scene")
        .1
}

fn momentum(m: &Model) -> [f64; 3] {
    let mut p = [0.0; 3];
    for (v, &mass) in m.state.velocity.iter().zip(&m.state.mass) {
        for k in 0..3 {
            p[k] += mass * v[k];
        }
    }
    p
}

#[test]
fn a_step_above_the_stable_limit_is_caught_as_a_kinetic_energy_blow_up_before_it_overflows() {
    let mut m = model(FREE_BLOCK);
    m.integrator.dt = 3.0 * m.stable_dt();
    for step in 0..5000 {
        m.step();
        if let Err(e) = m.check() {
            let msg = e.to_string();
            assert!(msg.contains("kinetic-energy blow-up"), "{msg}");
            for part in [
                "node ",
                "m/s",
                "P-wave speed",
                "likely cause",
                "fix:",
                "step ",
            ] {
                assert!(msg.contains(part), "{part:?} missing from {msg}");
            }
            assert!(m.kinetic_energy().is_finite(), "caught before overflow");
            assert!(step > 0, "a stable start");
            return;
        }
    }
    panic!("the unstable step was not detected");
}

#[test]
fn an_unstable_run_stops_with_its_diagnostic_and_keeps_its_outputs_and_a_final_snapshot() {
    let out = std::env::temp_dir().join(format!("hfdem-unstable-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let (built, mut m) = prepare(FREE_BLOCK, Path::new("reliability.ron")).expect("scene");
    m.integrator.dt = 3.0 * m.stable_dt();
    let runner = Runner::new(m, &built, out.clone());
    std::fs::create_dir_all(&out).expect("folder");
    let err = runner.run(false).expect_err("an unstable run");
    let RunError::Unstable(what, dir) = &err else {
        panic!("not an instability: {err}");
    };
    assert_eq!(dir, &out);
    assert!(what.step > 0 && what.step % 100 == 0, "{what}");
    let snapshots = what.step / 100;
    // the regular outputs and the state that failed, all readable
    for k in 0..=snapshots {
        let f = out.join(format!("fields_{k:05}.vtu"));
        assert!(f.exists(), "{} missing", f.display());
    }
    let series = std::fs::read_to_string(out.join("series.csv")).expect("series");
    assert_eq!(
        series.lines().count() as u64,
        snapshots + 2,
        "header + rows"
    );
    let pvd = std::fs::read_to_string(out.join("run.pvd")).expect("pvd");
    assert!(pvd.contains(&format!("fields_{snapshots:05}.vtu")));
    assert!(err.to_string().contains("outputs written so far are kept"));
    // the run's record says how it ended, and the report reads what it left
    let record = hfdem::io::record::RunRecord::read(&out).expect("run.json");
    assert_eq!(record.status, "unstable");
    assert_eq!(record.error, Some(what.to_string()));
    assert_eq!(record.summary.map(|s| s.steps), Some(what.step));
    let report = hfdem::report::write_report(
        &out,
        &hfdem::report::Options {
            png: false,
            ..Default::default()
        },
    )
    .expect("a report of the unstable run");
    let page = std::fs::read_to_string(&report.html).expect("page");
    assert!(
        page.contains("stopped unstable"),
        "the page says how it ended"
    );
    assert!(report.figures.iter().any(|f| f == "energy"));
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn an_inverted_element_and_a_non_finite_velocity_are_named() {
    let mut m = model(FREE_BLOCK);
    let n = m.tets.nodes[7];
    // push one vertex of tetrahedron 7 through its opposite face
    let (a, b, c, d) = (
        m.state.position[n[0] as usize],
        m.state.position[n[1] as usize],
        m.state.position[n[2] as usize],
        m.state.position[n[3] as usize],
    );
    let centroid: [f64; 3] = std::array::from_fn(|k| (b[k] + c[k] + d[k]) / 3.0);
    m.state.position[n[0] as usize] = std::array::from_fn(|k| 2.0 * centroid[k] - a[k]);
    let msg = m.check().expect_err("inverted").to_string();
    assert!(msg.contains("inverted") && msg.contains("near ("), "{msg}");
    assert!(msg.contains("fix:"), "{msg}");
    let mut m = model(FREE_BLOCK);
    m.state.velocity[11][1] = f64::NAN;
    let msg = m.check().expect_err("NaN").to_string();
    assert!(
        msg.contains("node 11") && msg.contains("non-finite"),
        "{msg}"
    );
}

#[test]
fn a_fluid_mass_imbalance_stops_the_run() {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/demos/fracture-injection.ron"),
    )
    .expect("demo");
    let mut m = model(&text);
    for _ in 0..100 {
        m.step();
    }
    m.check().expect("a balanced run");
    let f = m.fracture.as_mut().expect("fracture flow");
    // the fracture refilled outside the step: its fluid restarts from a full network while the
    // account still holds what was injected, as fluid that came from nowhere would
    f.flow.fill(1e6);
    let msg = m.check().expect_err("an imbalance").to_string();
    assert!(msg.contains("fluid mass balance is off by"), "{msg}");
    assert!(msg.contains("fix:"), "{msg}");
}

#[test]
fn a_free_body_keeps_its_momentum_to_round_off() {
    let mut m = model(FREE_BLOCK);
    let p0 = momentum(&m);
    let scale: f64 = m
        .state
        .velocity
        .iter()
        .zip(&m.state.mass)
        .map(|(v, &mass)| mass * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt())
        .sum();
    let mut worst: f64 = 0.0;
    for _ in 0..2000 {
        m.step();
        let p = momentum(&m);
        let d = ((p[0] - p0[0]).powi(2) + (p[1] - p0[1]).powi(2) + (p[2] - p0[2]).powi(2)).sqrt();
        worst = worst.max(d / scale);
    }
    m.check().expect("stable");
    // the halves collided and rang: the strain energy is far from zero
    assert!(m.strain_energy() > 1e-3 * m.kinetic_energy());
    assert!(worst < 1e-12, "momentum drift {worst:.3e} of Σ m|v|");
}

#[test]
fn every_fluid_demo_conserves_its_fluid_mass() {
    for (demo, steps) in [("fracture-injection.ron", 600), ("seepage-column.ron", 300)] {
        let text = std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("cases/demos")
                .join(demo),
        )
        .expect("demo");
        let mut m = model(&text);
        for _ in 0..steps {
            m.step();
        }
        let b = m.fluid_balance().expect("a fluid");
        let moved = b.entered.abs() + b.leaked.abs();
        assert!(moved > 0.0, "{demo}: fluid moved");
        assert!(
            b.relative_error() < 1e-12,
            "{demo}: fluid balance {:.3e}",
            b.relative_error()
        );
    }
}
