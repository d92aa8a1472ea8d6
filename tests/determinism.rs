//! Results do not depend on the thread count: a fully jointed block pulled until joints break, the
//! fracture-injection demo (joints, fracture flow, pressure on the crack faces), the same fully
//! jointed (the parallel joint pass and integrator with fracture flow) and two blocks in
//! frictional contact (the parallel narrow phase), stepped in a pool of one thread and in one of
//! two, end bitwise equal (positions, velocities, damage, joint work, energy account, fracture
//! pressure).

use std::path::Path;

use hfdem::coupling::Model;
use hfdem::run::prepare;

fn run(text: &str, steps: usize, threads: usize) -> Model {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("pool");
    pool.install(|| {
        let (_, mut m) = prepare(text, Path::new("determinism.ron")).expect("scene");
        for _ in 0..steps {
            m.step();
        }
        m
    })
}

fn same(a: &Model, b: &Model) {
    assert_eq!(a.state.position, b.state.position);
    assert_eq!(a.state.velocity, b.state.velocity);
    if let (Some(ja), Some(jb)) = (&a.joints, &b.joints) {
        let da: Vec<f64> = ja.states().iter().flatten().map(|s| s.damage).collect();
        let db: Vec<f64> = jb.states().iter().flatten().map(|s| s.damage).collect();
        assert_eq!(da, db);
        assert_eq!(ja.events().len(), jb.events().len());
        assert_eq!(ja.work().to_bits(), jb.work().to_bits());
    }
    assert_eq!(a.integrator.energy, b.integrator.energy);
    assert_eq!(a.integrator.reactions, b.integrator.reactions);
    if let (Some(fa), Some(fb)) = (&a.fracture, &b.fracture) {
        assert_eq!(fa.flow.pressure, fb.flow.pressure);
    }
}

#[test]
fn a_jointed_block_pulled_to_failure_is_bitwise_the_same_on_one_and_two_threads() {
    // 6 000 tetrahedra and ~12 000 joints: both force passes run in parallel above 4 096
    let text = "Scene(
        mesh: Box(max: (0.1, 0.1, 0.1), cells: (10, 10, 10), jitter: 0.2),
        materials: [Material(region: \"*\", density: 2500, young: 20e9, poisson: 0.25)],
        joints: Joints(fracturable: [\"*\"],
            law: JointLaw(penalty: 2e11, tensile_strength: 1e6, cohesion: 2e6, friction: 30, g_i: 1, g_ii: 5, residual_friction: 30)),
        boundary: [Fixed(on: \"zmin\", axes: \"xyz\"), Velocity(on: \"zmax\", axes: \"z\", value: (0, 0, 2))],
        time: Time(steps: 10),
    )";
    let one = run(text, 300, 1);
    let two = run(text, 300, 2);
    assert!(one.joints.as_ref().unwrap().len() > 4096);
    assert!(
        !one.joints.as_ref().unwrap().events().is_empty(),
        "joints broke"
    );
    same(&one, &two);
}

#[test]
fn the_fracture_injection_demo_is_bitwise_the_same_on_one_and_two_threads() {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/demos/fracture-injection.ron");
    let text = std::fs::read_to_string(file).expect("demo");
    let one = run(&text, 200, 1);
    let two = run(&text, 200, 2);
    same(&one, &two);
}

#[test]
fn the_fracture_injection_demo_fully_jointed_is_bitwise_the_same_on_one_and_two_threads() {
    // every internal face a joint: ~20 000 joints and ~41 000 nodes, above the joint pass's 4 096
    // joints and the integrator's 32 768 nodes, so both run in parallel with the fracture flow
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/demos/fracture-injection.ron");
    let text = std::fs::read_to_string(file)
        .expect("demo")
        .replace("interfaces: true,", "fracturable: [\"*\"],");
    let one = run(&text, 200, 1);
    let two = run(&text, 200, 2);
    assert!(one.joints.as_ref().unwrap().len() > 4096);
    assert!(one.state.len() > 32_768, "{} nodes", one.state.len());
    let f = one.fracture.as_ref().unwrap();
    assert!(
        f.flow.pressure.iter().any(|&p| p > 1e5),
        "the fluid pressurised the crack"
    );
    same(&one, &two);
}

#[test]
fn two_blocks_in_frictional_contact_are_bitwise_the_same_on_one_and_two_threads() {
    // ~2 700 candidate surface nodes: the narrow phase runs in parallel above 2 048
    let text = "Scene(
        mesh: Boxes([
            Box(name: \"left\", min: (0, 0, 0), max: (0.1, 0.1, 0.1), cells: (14, 14, 14)),
            Box(name: \"right\", min: (0.1001, 0.003, 0.002), max: (0.2001, 0.103, 0.102), cells: (14, 14, 14)),
        ]),
        materials: [Material(region: \"*\", density: 2500, young: 10e9, poisson: 0.25)],
        contact: Contact(penalty: 1e12, friction: 30),
        initial_velocity: [InitialVelocity(region: \"left\", value: (2, 0.5, 0))],
        time: Time(steps: 10),
    )";
    let one = run(text, 400, 1);
    let two = run(text, 400, 2);
    let c = one.contact.as_ref().unwrap();
    assert!(c.stats.nodes > 2048, "{} surface nodes", c.stats.nodes);
    // the right block was hit: it moves
    let hit = (0..one.state.len())
        .filter(|&i| one.state.reference[i][0] > 0.1001)
        .any(|i| one.state.velocity[i][0] > 0.1);
    assert!(hit, "the blocks met");
    same(&one, &two);
}
