//! Mass (density) scaling for quasi-static problems: a block settling under gravity reaches the
//! same rest state with the density scaled by 100 as without, in a tenth of the steps, and the
//! base carries the true weight.

use std::path::Path;

use hfdem::coupling::Model;
use hfdem::run::prepare;

fn settle(scaling: &str) -> (Model, u64) {
    let text = format!(
        "Scene(
        mesh: Box(max: (0.2, 0.2, 0.2), cells: (4, 4, 4), jitter: 0.2),
        materials: [Material(region: \"*\", density: 2500, young: 20e9, poisson: 0.25)],
        damping: Critical(1.0),
        gravity: (0, 0, -9.81),
        boundary: [Fixed(on: \"zmin\", axes: \"xyz\")],
        time: Time(end: 0.05, safety: 0.5{scaling}),
    )"
    );
    let (built, mut m) = prepare(&text, Path::new("settle.ron")).expect("scene");
    let steps = hfdem::run::planned_steps(&built, m.dt());
    for _ in 0..steps {
        m.step();
    }
    m.check().expect("stable");
    (m, steps)
}

#[test]
fn a_block_settles_to_the_same_rest_state_with_its_mass_scaled_by_100() {
    let (plain, n_plain) = settle("");
    let (scaled, n_scaled) = settle(", mass_scaling: 100");
    assert_eq!(scaled.mass_scaling, 100.0);
    // √100 = 10 times fewer steps for the same time
    let ratio = n_plain as f64 / n_scaled as f64;
    assert!((ratio - 10.0).abs() < 0.1, "{n_plain} / {n_scaled}");
    // the base carries the true weight ρ V g in both
    let weight = 2500.0 * 0.2f64.powi(3) * 9.81;
    for (m, what) in [(&plain, "plain"), (&scaled, "scaled")] {
        let r = m.integrator.reactions[0][2];
        assert!(
            (r - weight).abs() < 1e-4 * weight,
            "{what}: base reaction {r} N against the weight {weight} N"
        );
    }
    // the same settlement of every node
    let settle = |m: &Model| -> Vec<f64> {
        (0..m.state.len())
            .map(|i| m.state.displacement(i)[2])
            .collect()
    };
    let (a, b) = (settle(&plain), settle(&scaled));
    let top = a.iter().copied().fold(0.0, f64::min).abs();
    let worst = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    assert!(
        top > 0.0 && worst < 1e-3 * top,
        "{worst:.3e} of {top:.3e} m"
    );
}

#[test]
fn a_mass_scaling_below_one_is_refused_at_its_place() {
    let text = "Scene(\n    mesh: Box(cells: (2, 2, 2)),\n    materials: [Material(region: \"*\", density: 2500, young: 20e9, poisson: 0.25)],\n    time: Time(steps: 5, mass_scaling: 0.5),\n)\n";
    let Err(e) = prepare(text, Path::new("ms.ron")) else {
        panic!("a mass scaling of 0.5 was taken");
    };
    let e = e.to_string();
    assert!(
        e.starts_with("ms.ron:4:") && e.contains("a finite factor ≥ 1"),
        "{e}"
    );
}
