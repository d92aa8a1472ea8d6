//! General contact through the whole pipeline: separate bodies (`Boxes`), initial velocities,
//! the contact module in the model, and bad input.

use std::path::Path;

use hfdem::run::prepare;

fn scene(contact: &str, extra: &str) -> String {
    format!(
        "Scene(
        mesh: Boxes([
            Box(name: \"left\", min: (0, 0, 0), max: (0.1, 0.1, 0.1), cells: (2, 2, 2)),
            Box(name: \"right\", min: (0.1002, 0, 0), max: (0.2002, 0.1, 0.1), cells: (2, 2, 2)),
        ]),
        materials: [Material(region: \"*\", density: 2500, young: 10e9, poisson: 0.25)],
        strain: Small,
        {contact}
        initial_velocity: [InitialVelocity(region: \"left\", value: (1, 0, 0))],
        {extra}
        time: Time(end: 1e-3, safety: 0.8),
    )"
    )
}

fn momentum(m: &hfdem::coupling::Model) -> [f64; 3] {
    let mut p = [0.0; 3];
    for (mass, v) in m.state.mass.iter().zip(&m.state.velocity) {
        for k in 0..3 {
            p[k] += mass * v[k];
        }
    }
    p
}

#[test]
fn two_blocks_collide_conserving_momentum_and_exchange_their_velocities() {
    let text = scene("contact: Contact(penalty: 1e12),", "");
    let (_, mut m) = prepare(&text, Path::new("impact.ron")).unwrap();
    assert_eq!(m.modules(), &["mechanics", "contact"]);
    assert_eq!(m.mesh.regions, ["left", "right"]);
    let (p0, ke0) = (momentum(&m), m.kinetic_energy());
    let mut touched = false;
    for _ in 0..((1e-3 / m.dt()) as usize) {
        m.step();
        touched |= m.contact.as_ref().unwrap().stats.active > 0;
        let p = momentum(&m);
        assert!((p[0] - p0[0]).abs() < 1e-12 * p0[0] && p[1].abs() < 1e-12 && p[2].abs() < 1e-12);
    }
    m.check().unwrap();
    assert!(touched);
    let c = m.contact.as_ref().unwrap();
    assert_eq!(c.stats.active, 0, "separated");
    // the kinetic energy comes back (within 5 %; the rest rings in the blocks)
    let ke = m.kinetic_energy();
    assert!((ke / ke0 - 1.0).abs() < 0.05, "{ke} against {ke0}");
}

#[test]
fn without_contact_the_blocks_pass_through_each_other() {
    let text = scene("", "");
    let (_, mut m) = prepare(&text, Path::new("impact.ron")).unwrap();
    assert_eq!(m.modules(), &["mechanics"]);
    for _ in 0..((1e-3 / m.dt()) as usize) {
        m.step();
    }
    // no force: the left block (the first box's nodes) keeps its velocity, the right one stays
    // at rest although they overlap by now
    let last = m.state.len() - 1;
    // (to the round-off of the translating elements' strain)
    assert!((m.state.velocity[0][0] - 1.0).abs() < 1e-9);
    assert!(m.state.velocity[last][0].abs() < 1e-9);
    let front = (0..m.state.len())
        .filter(|&i| m.state.velocity[i][0] > 0.5)
        .map(|i| m.state.position[i][0])
        .fold(0.0, f64::max);
    assert!(front > 0.1002 + 5e-4, "the blocks overlap: {front}");
}

#[test]
fn bad_contact_input_is_refused_with_the_reason_and_place() {
    let e = prepare(
        &scene("contact: Contact(penalty: -1),", ""),
        Path::new("bad.ron"),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("bad.ron:") && e.contains("Positive"), "{e}");
    let e = prepare(
        &scene("contact: Contact(penalty: 1e12, friction: 95),", ""),
        Path::new("bad.ron"),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("angle"), "{e}");
    let e = prepare(
        &scene("contact: Contact(penalty: 1e12),", "")
            .replace("region: \"left\", value", "region: \"middle\", value"),
        Path::new("bad.ron"),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("\"middle\"") && e.contains("left, right"), "{e}");
    let e = prepare(
        &scene("", "").replace("name: \"right\"", "name: \"left\""),
        Path::new("bad.ron"),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("two boxes are named") && e.contains("bad.ron:"),
        "{e}"
    );
}

/// A block set down on a fixed slab under gravity, no damping at all: it must stay on the slab,
/// its contact springs vibrating about the static depth (the drop from zero depth overshoots to
/// twice it), not rattle off. Before the tetrahedra touching the surface only at a vertex were
/// candidates, a node pressed in just there lost its contact for a step and came back harder:
/// the block gained energy until it was in the air nine steps in ten and hit 1000× deeper.
fn resting_block(contact: &str, gravity: &str) -> String {
    format!(
        "Scene(
        mesh: Boxes([
            Box(name: \"base\", min: (0, 0, -0.1), max: (1.0, 0.4, 0), cells: (10, 4, 1)),
            Box(name: \"block\", min: (0.1, 0.1, 0), max: (0.3, 0.3, 0.1), cells: (2, 2, 1)),
        ]),
        materials: [Material(region: \"*\", density: 2500, young: 10e9, poisson: 0.25)],
        strain: Small,
        boundary: [Fixed(on: \"base\", axes: \"xyz\")],
        {contact}
        gravity: {gravity},
        time: Time(end: 0.05, safety: 0.8),
    )"
    )
}

#[test]
fn an_undamped_block_set_down_on_a_slab_stays_on_it() {
    let text = resting_block("contact: Contact(penalty: 1e13),", "(0, 0, -9.81)");
    let (_, mut m) = prepare(&text, Path::new("rest.ron")).unwrap();
    // static depth W / (k_n A) of the 10 kg block on its 0.04 m² footprint
    let static_depth = 10.0 * 9.81 / (1e13 * 0.04);
    let (mut deepest, mut airborne) = (0.0f64, 0usize);
    let n = (0.05 / m.dt()) as usize;
    for step in 0..n {
        m.step();
        let s = m.contact.as_ref().unwrap().stats;
        deepest = deepest.max(s.max_depth);
        // (it starts at zero depth: the first step has no contact yet)
        airborne += usize::from(s.active == 0 && step > 0);
    }
    m.check().unwrap();
    assert_eq!(
        airborne, 0,
        "the block left the slab in {airborne} of {n} steps"
    );
    // the drop from zero depth overshoots to twice the static depth, the corners and the
    // block's own vibration more: measured 8.5× over these 25 000 steps. Undamped, the energy
    // walks slowly where nodes cross the kinks of the penalty (d = 0, and at a block's edge
    // where the nearest face turns from side to bottom) — normal damping removes it
    assert!(
        deepest < 20.0 * static_depth,
        "deepest {deepest:.3e} m against a static depth of {static_depth:.3e} m"
    );
}

#[test]
fn a_block_on_an_incline_slides_with_the_coulomb_acceleration() {
    // μ = tan 30°, tilted 40°: a = g (sin θ − μ cos θ), with normal contact damping (undamped
    // frictional sliding of an elastic body on compliant contact is unstable: it rattles)
    let th = 40f64.to_radians();
    let g = 9.81;
    let gravity = format!("({}, 0, {})", g * th.sin(), -g * th.cos());
    let text = resting_block(
        "contact: Contact(penalty: 1e12, friction: 30, normal_damping: 0.5),",
        &gravity,
    );
    let (_, mut m) = prepare(&text, Path::new("incline.ron")).unwrap();
    let block: Vec<usize> = (0..m.state.len())
        .filter(|&i| m.state.reference[i][2] > 0.05)
        .collect();
    let mean_vx = |m: &hfdem::coupling::Model| {
        block.iter().map(|&i| m.state.velocity[i][0]).sum::<f64>() / block.len() as f64
    };
    // least-squares slope of the mean velocity over the second half (the contact vibrates)
    let n = (0.05 / m.dt()) as usize;
    let (mut st, mut sv, mut stt, mut stv, mut cnt) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for step in 0..n {
        m.step();
        if step >= n / 2 {
            let (t, v) = (m.time(), mean_vx(&m));
            (st, sv, stt, stv, cnt) = (st + t, sv + v, stt + t * t, stv + t * v, cnt + 1.0);
        }
    }
    let a = (cnt * stv - st * sv) / (cnt * stt - st * st);
    let exact = g * (th.sin() - 30f64.to_radians().tan() * th.cos());
    assert!((a / exact - 1.0).abs() < 0.03, "a = {a} against {exact}");
}
