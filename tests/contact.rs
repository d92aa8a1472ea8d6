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
