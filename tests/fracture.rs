//! Fracture flow through the whole pipeline: intersecting fractures, the hard cases of the
//! fracture-flow issue (stiff water in tight cracks, sudden pressurisation of a closed crack,
//! injection into an open network, growth as joints break) and bad input.

mod support;
use std::path::Path;

use hfdem::coupling::Model;
use hfdem::run::prepare;

fn fixture(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests")
        .join("fixtures")
        .join(name)
}

/// Runs `text` (as `scene.ron`) into a fresh temporary folder named by `tag`; returns it.
fn run_quietly(text: &str, tag: &str) -> std::path::PathBuf {
    let out = std::env::temp_dir().join(format!("hfdem-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    hfdem::run::run_scene_text(
        text,
        Path::new("scene.ron"),
        &hfdem::run::RunOptions {
            output_dir: Some(out.clone()),
            quiet: true,
            ..Default::default()
        },
    )
    .unwrap();
    out
}

fn model(text: &str) -> Model {
    match prepare(text, &fixture("scene.ron")) {
        Ok((_, m)) => m,
        Err(e) => panic!("{e}"),
    }
}

fn error(text: &str) -> String {
    match prepare(text, &fixture("scene.ron")) {
        Ok(_) => panic!("the scene was accepted"),
        Err(e) => e.to_string(),
    }
}

const LAW: &str = "JointLaw(penalty: 2e11, tensile_strength: 5e6, cohesion: 10e6, friction: 35, g_i: 100, g_ii: 500, residual_friction: 30)";

/// A 1 × 0.5 × 1 m block in two layers with a pre-existing fracture on their interface z = 0.5
/// (a square of side `side` at the centre), water in it.
fn layered(side: f64, aperture: f64, flow: &str, extra: &str) -> String {
    let (a, b) = (0.5 - side / 2.0, 0.5 + side / 2.0);
    let (c, d) = (0.25 - side / 4.0, 0.25 + side / 4.0);
    format!(
        "Scene(
        mesh: Box(max: (1, 0.5, 1), cells: (8, 4, 8), layer: Layer(axis: \"z\", at: 0.5, below: \"lower\", above: \"upper\")),
        materials: [Material(region: \"*\", density: 2500, young: 20e9, poisson: 0.25)],
        strain: Small,
        joints: Joints(interfaces: true, law: {LAW},
            pre_existing: [Polygon(corners: [({a}, {c}, 0.5), ({b}, {c}, 0.5), ({b}, {d}, 0.5), ({a}, {d}, 0.5)], aperture: {aperture})]),
        boundary: [Fixed(on: \"zmin\", axes: \"xyz\"), Fixed(on: \"zmax\", axes: \"xyz\")],
        fracture_flow: FractureFlow(fluid: Fluid(viscosity: 1e-3, density: 1000, bulk_modulus: 2.2e9), {flow}),
        {extra}
        time: Time(steps: 10),
    )"
    )
}

/// Two pre-existing planes meeting at 30° (`crossing30.msh`, surfaces f1 and f2) in a rigid solid,
/// water injected into f1; `f2_extra` is spliced into f2's `Surface(…)` (e.g. `, sealed: true`).
fn crossing30(f2_extra: &str) -> String {
    format!(
        "Scene(
        mesh: File(path: \"crossing30.msh\"),
        materials: [Material(region: \"*\", density: 2500, young: 20e9, poisson: 0.25)],
        joints: Joints(fracturable: [\"*\"], law: {LAW},
            pre_existing: [Surface(name: \"f1\", aperture: 1e-4), Surface(name: \"f2\", aperture: 1e-4{f2_extra})]),
        fracture_flow: FractureFlow(
            fluid: Fluid(viscosity: 1e-3, density: 1000, bulk_modulus: 2.2e9),
            initial_pressure: 0,
            injection: [Injection(at: Point(0.1, 0.2, 0.5), rate: 1e-7)],
            solid: Rigid, dt: 0.01,
        ),
        time: Time(steps: 20),
    )"
    )
}

/// The mesh vertices of a named surface, sorted, each once.
fn surface_vertices(m: &Model, name: &str) -> Vec<u32> {
    let s = m.mesh.surface_index(name).unwrap();
    let mut v: Vec<u32> = m
        .mesh
        .faces
        .iter()
        .filter(|f| f.surface == s)
        .flat_map(|f| f.vertices)
        .collect();
    v.sort_unstable();
    v.dedup();
    v
}

#[test]
fn fluid_crosses_from_one_fracture_plane_to_another_at_30_degrees() {
    let mut m = model(&crossing30(""));
    let f2 = surface_vertices(&m, "f2");
    for _ in 0..20 {
        m.step();
        let b = m.fluid_balance().unwrap();
        assert!(b.relative_error() < 1e-9, "{b:?}");
    }
    m.check().unwrap();
    let f = m.fracture.as_ref().unwrap();
    // every vertex of the tilted plane is pressurised through the intersection line
    for v in &f2 {
        let d = f.flow.dof(*v).expect("f2 vertex in the network");
        assert!(f.flow.pressure[d as usize] > 0.0, "vertex {v}");
    }
    // the injected volume went into compressing the water of both planes
    assert!(
        (f.injected_volume() - 20.0 * 0.01 * 1e-7).abs() < 1e-12 * f.injected_volume().max(1.0)
    );
}

/// The elastic energy Σ p² V/(2K) of the full fracture vertices with the moduli in use (J).
fn fluid_energy(m: &Model) -> f64 {
    let f = &m.fracture.as_ref().unwrap().flow;
    let sat = f.saturation();
    (0..f.len())
        .filter(|&d| sat[d] >= 1.0)
        .map(|d| f.pressure[d].powi(2) * f.volumes()[d] / (2.0 * f.bulk()[d]))
        .sum()
}

/// Kinetic, strain, joint and fluid energy together (J).
fn total_energy(m: &Model) -> f64 {
    m.kinetic_energy() + m.strain_energy() + m.joint_work() + fluid_energy(m)
}

#[test]
fn stiff_water_in_a_10_micron_crack_keeps_the_coupled_run_stable() {
    // K_f = 2.2 GPa in a sealed 10 µm crack: the fluid spring K_f A²/V is ~100 times the joint
    // penalty, far beyond what the mechanical step resolves; the model scales the modulus of those
    // vertices down (and says so), and the undamped run stays bounded: after the first
    // transient (in which the total rises to about twice the fluid's initial energy, a rise not
    // yet explained) the total energy of solid, joints and fluid stays constant within 5 %.
    // Without the scaling the same run blows up within a few hundred steps.
    for solver in ["Implicit", "Explicit"] {
        let flow = format!("initial_pressure: 1e5, solver: {solver}");
        let mut m = model(&layered(0.5, 1e-5, &flow, ""));
        assert!(
            m.warnings
                .iter()
                .any(|w| matches!(w, hfdem::coupling::Warning::FluidStiffnessScaled { .. })),
            "{:?}",
            m.warnings
        );
        let e0 = fluid_energy(&m);
        assert!(e0 > 0.0);
        let (mut ke, mut settled) = (0.0f64, 0.0);
        for s in 0..4000 {
            m.step();
            ke = ke.max(m.kinetic_energy());
            if s == 500 {
                settled = total_energy(&m);
            }
        }
        m.check().unwrap();
        let end = total_energy(&m);
        assert!(
            ke < 3.0 * e0,
            "{solver}: kinetic {ke:.3e} J against {e0:.3e} J"
        );
        assert!(
            (end / settled - 1.0).abs() < 0.05,
            "{solver}: energy {settled:.4e} J at step 500, {end:.4e} J at the end"
        );
        let b = m.fluid_balance().unwrap();
        assert!(b.relative_error() < 1e-9, "{b:?}");
    }
    // with 0.2 mm the explicit fluid step falls below the mechanical one: subcycled, and said
    let flow = "initial_pressure: 1e5, solver: Explicit";
    let mut m = model(&layered(0.5, 2e-4, flow, ""));
    assert!(
        m.warnings
            .iter()
            .any(|w| matches!(w, hfdem::coupling::Warning::FractureFlowSubcycled { .. })),
        "{:?}",
        m.warnings
    );
    for _ in 0..10 {
        m.step();
    }
    assert!(m.fracture.as_ref().unwrap().substeps > 10);
    m.check().unwrap();
}

#[test]
fn sudden_pressurisation_of_a_closed_crack_stays_stable() {
    // a closed crack (a₀ = 0, held at a_min) loaded by 5 MPa at once, no damping
    let flow = "boundary: [Pressure(on: \"fractures\", value: 5e6)], leak_off: None";
    let mut m = model(&layered(0.5, 0.0, flow, ""));
    let (mut max_open, mut max_ke) = (0.0f64, 0.0f64);
    for _ in 0..2000 {
        m.step();
        max_ke = max_ke.max(m.kinetic_energy());
        let f = m.fracture.as_ref().unwrap();
        max_open = max_open.max(f.flow.fracture_volume());
    }
    m.check().unwrap();
    assert!(max_ke.is_finite() && max_open.is_finite());
    // the crack opened: its volume is far above the a_min storage of 0.25 m² × 1 µm
    assert!(max_open > 10.0 * 0.125 * 1e-6, "{max_open}");
    // the work of 5 MPa on that volume bounds the kinetic energy (no energy from nowhere)
    assert!(max_ke < 5e6 * max_open, "{max_ke} J");
}

#[test]
fn injection_into_an_already_open_network_conserves_mass_every_step() {
    let flow =
        "initial_pressure: 1e6, injection: [Injection(at: Point(0.5, 0.25, 0.5), rate: 1e-6)]";
    let mut m = model(&layered(0.5, 1e-4, flow, ""));
    let v0 = m
        .fracture
        .as_ref()
        .unwrap()
        .flow
        .fluid()
        .iter()
        .sum::<f64>();
    assert!(v0 > 0.125 * 1e-4 * 0.99, "the network starts full: {v0}");
    for _ in 0..200 {
        m.step();
        let b = m.fluid_balance().unwrap();
        assert!(b.relative_error() < 1e-9, "{b:?}");
    }
    m.check().unwrap();
    let f = m.fracture.as_ref().unwrap();
    let t = m.time();
    assert!((f.injected_volume() - 1e-6 * t).abs() < 1e-9 * 1e-6 * t);
}

/// A fracturable block with a pre-existing crack, pressurised beyond the joint strength; `rule`
/// is spliced into the fracture-flow section (e.g. `network: Broken,`).
fn growth_scene(rule: &str) -> String {
    format!(
        "Scene(
        mesh: Box(max: (0.4, 0.4, 0.4), cells: (4, 4, 4)),
        materials: [Material(region: \"*\", density: 2500, young: 20e9, poisson: 0.25)],
        damping: Critical(0.5),
        joints: Joints(fracturable: [\"*\"],
            law: JointLaw(penalty: 2e11, tensile_strength: 1e5, cohesion: 2e5, friction: 30, g_i: 1, g_ii: 5, residual_friction: 30),
            pre_existing: [Disc(center: (0.2, 0.2, 0.2), normal: (0, 0, 1), radius: 0.12, aperture: 1e-5)]),
        fracture_flow: FractureFlow(fluid: Fluid(viscosity: 1e-3, density: 1000, bulk_modulus: 2.2e9),
            initial_pressure: 0, {rule}
            injection: [Injection(at: Point(0.2, 0.2, 0.2), pressure: 5e6, amplitude: Ramp(duration: 1e-4))]),
        time: Time(steps: 10),
    )"
    )
}

#[test]
fn the_network_grows_as_joints_break_and_new_faces_join_dry() {
    let mut m = model(&growth_scene(""));
    let faces0 = m.fracture.as_ref().unwrap().flow.face_count();
    for _ in 0..3000 {
        m.step();
    }
    m.check().unwrap();
    let f = m.fracture.as_ref().unwrap();
    assert!(f.grown > 0, "no joint joined the network");
    assert_eq!(f.flow.face_count(), faces0 + f.grown as usize);
    let b = m.fluid_balance().unwrap();
    assert!(b.relative_error() < 1e-9, "{b:?}");
}

#[test]
fn under_softened_points_the_fluid_loads_only_the_points_that_have_softened() {
    // joints join as under Damaged, at their first point's onset; a face's intact points then
    // store no fluid beyond the closed aperture: opening one leaves the fluid's volume as it was
    // (so, by F = Σ p ∂V/∂x, the pressure does no work there: its nodal forces skip those points)
    let mut m = model(&growth_scene("network: SoftenedPoints,"));
    for _ in 0..400 {
        m.step();
    }
    m.check().unwrap();
    let j = m.joints.as_ref().unwrap();
    let f = m.fracture.as_ref().unwrap();
    let tags: Vec<usize> = f.flow.face_tags().map(|t| t as usize).collect();
    let partial: Vec<usize> = tags
        .iter()
        .copied()
        .filter(|&t| j.states()[t].iter().any(|p| p.damage == 0.0))
        .collect();
    assert!(
        !partial.is_empty(),
        "no face with an intact point joined: the rule was not exercised"
    );
    assert!(tags.iter().all(|&t| j.is_softened(t)));
    // open each point of a partial face by 1 µm (its B node moved along the normal): the
    // storage's aperture (aperture + pressed, what the flow stores) follows a softened point and
    // not an intact one
    let t = partial[0];
    let jt = &j.joints()[t];
    let x0 = m.state.position.clone();
    let n = hfdem::joint::kinematics(jt, &x0).normal;
    for p in 0..3 {
        let mut x1 = x0.clone();
        let b = jt.b[p] as usize;
        for k in 0..3 {
            x1[b][k] += 1e-6 * n[k];
        }
        let moved = j.separation(t, &x1)[p] - j.separation(t, &x0)[p];
        assert!(
            moved > 0.9e-6,
            "the test's motion did not open the point ({moved:.3e} m)"
        );
        let stored = |x: &[[f64; 3]]| {
            let g = f.face_geometry(j, t, x);
            g.aperture[p] + g.pressed[p]
        };
        let change = stored(&x1) - stored(&x0);
        if j.states()[t][p].damage > 0.0 {
            assert!(
                (change - moved).abs() < 1e-9 * moved,
                "a softened point's storage moved {change:.3e} m for {moved:.3e}"
            );
        } else {
            assert!(
                change.abs() < 1e-12 * moved,
                "an intact point's storage followed its faces: {change:.3e} m"
            );
        }
    }
    let b = m.fluid_balance().unwrap();
    assert!(b.relative_error() < 1e-9, "{b:?}");
}

#[test]
fn joints_join_the_network_once_they_soften_or_with_the_broken_rule_once_broken() {
    // the growth scene: with the default rule (Damaged) every joint in the network has a
    // softened point, and some are in it before they broke; with `network: Broken` only broken
    // joints join, and fewer of them in the same time
    let run = |rule: &str| {
        let mut m = model(&growth_scene(rule));
        for _ in 0..400 {
            m.step();
        }
        m.check().unwrap();
        let j = m.joints.as_ref().unwrap();
        let tags: Vec<usize> = m
            .fracture
            .as_ref()
            .unwrap()
            .flow
            .face_tags()
            .map(|t| t as usize)
            .collect();
        let unbroken = tags.iter().filter(|&&t| !j.broken()[t]).count();
        assert!(tags.iter().all(|&t| j.is_softened(t)));
        (tags.len(), unbroken)
    };
    let (damaged, damaged_unbroken) = run("");
    let (broken, broken_unbroken) = run("network: Broken,");
    assert_eq!(
        broken_unbroken, 0,
        "an unbroken joint joined under the Broken rule"
    );
    assert!(
        damaged_unbroken > 0,
        "no softening joint joined under the Damaged rule"
    );
    assert!(
        damaged > broken,
        "{damaged} faces (Damaged) against {broken} (Broken)"
    );
}

/// A fracturable 0.4 m cube with a sealed pre-existing disc on z = 0.2, fixed at the bottom and
/// its top face moved along z at `vz` (m/s): apart for vz > 0, together for vz < 0.
fn sealed_scene(vz: f64) -> String {
    format!(
        "Scene(
        mesh: Box(max: (0.4, 0.4, 0.4), cells: (4, 4, 4)),
        materials: [Material(region: \"*\", density: 2500, young: 20e9, poisson: 0.25)],
        damping: Critical(0.5),
        joints: Joints(fracturable: [\"*\"], law: {LAW},
            pre_existing: [Disc(center: (0.2, 0.2, 0.2), normal: (0, 0, 1), radius: 0.12, aperture: 1e-5, sealed: true)]),
        boundary: [Fixed(on: \"zmin\", axes: \"xyz\"), Velocity(on: \"zmax\", axes: \"z\", value: (0, 0, {vz}))],
        fracture_flow: FractureFlow(fluid: Fluid(viscosity: 1e-3, density: 1000, bulk_modulus: 2.2e9)),
        time: Time(steps: 10),
    )"
    )
}

#[test]
fn a_sealed_fracture_stays_out_of_the_flow_until_its_faces_part() {
    // Pulled apart, every joint of the sealed disc joins once its faces part by more than
    // aperture_min (1 µm; the top moves by 30 µm); pressed together, none does. Before either, the network is
    // empty.
    let run = |vz: f64| {
        let mut m = model(&sealed_scene(vz));
        let disc: Vec<usize> = {
            let j = m.joints.as_ref().unwrap();
            (0..j.len()).filter(|&k| j.is_sealed(k)).collect()
        };
        assert!(!disc.is_empty());
        assert!(
            disc.iter()
                .all(|&k| m.joints.as_ref().unwrap().is_pre_existing(k)),
            "a sealed joint that is not pre-existing"
        );
        assert_eq!(m.fracture.as_ref().unwrap().flow.face_count(), 0);
        while m.time() < 3e-5 / vz.abs() {
            m.step();
        }
        m.check().unwrap();
        let f = m.fracture.as_ref().unwrap();
        let joined = disc.iter().filter(|&&k| f.in_network()[k]).count();
        let b = m.fluid_balance().unwrap();
        assert!(b.relative_error() < 1e-9, "{b:?}");
        (disc.len(), joined, f.flow.face_count())
    };
    let (n, joined, faces) = run(1e-3);
    assert_eq!(
        joined, n,
        "{joined} of the {n} sealed joints joined when pulled apart"
    );
    assert!(faces >= n);
    let (n, joined, faces) = run(-1e-3);
    assert_eq!(
        (joined, faces),
        (0, 0),
        "{joined} of {n} sealed joints joined when pressed"
    );
    // an injection into nothing but a sealed fracture is refused, and the message says why
    let text = sealed_scene(1e-3).replace(
        "bulk_modulus: 2.2e9))",
        "bulk_modulus: 2.2e9), injection: [Injection(at: Point(0.2, 0.2, 0.2), rate: 1e-6)])",
    );
    let e = error(&text);
    assert!(
        e.contains("no pre-existing fracture") && e.contains("sealed"),
        "{e}"
    );
}

#[test]
fn a_sealed_fracture_under_a_rigid_solid_takes_no_fluid() {
    // The 30° crossing pair with f2 sealed: the fluid injected into f1 never enters f2 (its
    // faces never part, the solid being rigid), so f2 has no vertex in the network except those
    // it shares with f1 along the intersection line.
    let mut m = model(&crossing30(", sealed: true"));
    let (f1, f2) = (surface_vertices(&m, "f1"), surface_vertices(&m, "f2"));
    for _ in 0..20 {
        m.step();
    }
    m.check().unwrap();
    let f = m.fracture.as_ref().unwrap();
    assert_eq!(f.grown, 0);
    let only_f2: Vec<u32> = f2
        .iter()
        .copied()
        .filter(|v| f1.binary_search(v).is_err())
        .collect();
    assert!(!only_f2.is_empty());
    for v in &only_f2 {
        assert!(f.flow.dof(*v).is_none(), "f2 vertex {v} is in the network");
    }
    for v in &f1 {
        let d = f.flow.dof(*v).expect("f1 vertex in the network");
        assert!(f.flow.pressure[d as usize] > 0.0, "vertex {v}");
    }
}

#[test]
fn a_closed_fracture_draining_the_matrix_keeps_the_maximum_principle() {
    // A full fracture at 0 Pa with the hydraulic aperture 1 µm in a matrix at 1 MPa, continuity
    // leak-off, no injection: the matrix vertices held at the fracture pressure drain into it.
    // The fracture's compliance V/K_f (≈ 1e-18 m³/Pa a vertex) is 10⁻⁵ of those vertices'
    // storage; moved whole, the drained volume raised its pressure to 1e10–8e10 Pa in one step.
    // Settled as one reservoir, the pressures keep to [0, 1 MPa] (diffusion has no source here)
    // but for the staggering: a matrix vertex held at the fracture pressure of the step's start
    // draws its neighbours' flux at that pressure, one step's flux over the storage too much
    // (measured 0.56 % above 1 MPa); bound 2 %. The fluid is conserved.
    let seepage =
        "seepage: Seepage(fluid: Fluid(viscosity: 1e-3, density: 1000, bulk_modulus: 2.2e9),
        media: [Medium(region: \"*\", porosity: 0.1, permeability: (1e-15, 1e-15, 1e-15))],
        initial_pressure: 1e6, solver: Implicit, solid: Rigid, dt: 1e-3),";
    let mut m = model(&layered(
        0.5,
        1e-6,
        "initial_pressure: 0, leak_off: Continuity, solid: Rigid, dt: 1e-3",
        seepage,
    ));
    for _ in 0..20 {
        m.step();
        m.check().unwrap();
        let f = m.fracture.as_ref().unwrap();
        let top = f.flow.pressure.iter().copied().fold(f64::MIN, f64::max);
        let low = f.flow.pressure.iter().copied().fold(f64::MAX, f64::min);
        assert!(
            top <= 1.02e6 && low >= -1e-6,
            "fracture pressure in [{low:.4e}, {top:.4e}] Pa"
        );
        let s = m.seepage.as_ref().unwrap();
        let top = s.solver.pressure.iter().copied().fold(f64::MIN, f64::max);
        assert!(top <= 1.02e6, "matrix pressure up to {top:.4e} Pa");
        let b = m.fluid_balance().unwrap();
        assert!(b.relative_error() < 1e-9, "{b:?}");
    }
    // and the fracture took fluid from the matrix: its pressure rose from 0
    let f = m.fracture.as_ref().unwrap();
    assert!(
        f.flow.pressure.iter().all(|&p| p > 1e3),
        "{:?}",
        f.flow.pressure
    );
}

#[test]
fn leak_off_none_is_honoured_with_a_matrix() {
    // `leak_off: None` once read as "not given" (implicit Some) and became Continuity
    let seepage = "seepage: Seepage(fluid: Fluid(viscosity: 1e-3, density: 1000, bulk_modulus: 2.2e9),
        media: [Medium(region: \"*\", porosity: 0.1, permeability: (1e-14, 1e-14, 1e-14))], solver: Implicit, solid: Coupled),";
    let m = model(&layered(
        0.5,
        1e-4,
        "initial_pressure: 1e5, leak_off: None",
        seepage,
    ));
    let f = m.fracture.as_ref().unwrap();
    assert_eq!(f.config.leak_off, hfdem::coupling::LeakOff::None);
    let m = model(&layered(0.5, 1e-4, "initial_pressure: 1e5", seepage));
    let f = m.fracture.as_ref().unwrap();
    assert_eq!(f.config.leak_off, hfdem::coupling::LeakOff::Continuity);
}

#[test]
fn a_strong_exchange_far_above_its_explicit_limit_stays_stable_and_is_reported() {
    // λ = 1e-7 m/(Pa·s) into a permeable matrix with the density scaled by 1e4: g Δt is 15 times
    // the storage of a vertex pair, where the staggered exchange grew without bound; the
    // exchange is limited to the pair's exact relaxation, and the run notes that the fracture
    // never filled
    let text = "Scene(
        mesh: Box(min: (-0.5, -0.5, -0.5), max: (0.5, 0.5, 0.5), cells: (6, 6, 6), layer: Layer(axis: \"z\", at: 0.0, below: \"lower\", above: \"upper\")),
        materials: [Material(region: \"*\", density: 2500, young: 20e9, poisson: 0.25)],
        damping: Critical(0.5),
        joints: Joints(interfaces: true, law: JointLaw(penalty: 2e11, tensile_strength: 3e6, cohesion: 6e6, friction: 35, g_i: 50, g_ii: 250, residual_friction: 30),
            pre_existing: [Disc(center: (0, 0, 0), normal: (0, 0, 1), radius: 0.3, aperture: 1e-5)]),
        boundary: [Fixed(on: \"zmin\", axes: \"xyz\")],
        seepage: Seepage(fluid: Fluid(viscosity: 1e-3, density: 1000, bulk_modulus: 2.2e9),
            media: [Medium(region: \"*\", porosity: 0.1, permeability: (1e-12, 1e-12, 1e-12))],
            boundary: [Pressure(on: \"xmax\", value: 0)], solver: Implicit, solid: Coupled),
        fracture_flow: FractureFlow(fluid: Fluid(viscosity: 1e-3, density: 1000, bulk_modulus: 2.2e9),
            injection: [Injection(at: Point(0, 0, 0), rate: 1e-6)], leak_off: Exchange(1e-7)),
        time: Time(end: 1.0, safety: 0.5, mass_scaling: 1e4),
    )";
    let mut m = model(text);
    assert!(m.notes().is_empty());
    for _ in 0..1800 {
        m.step();
    }
    m.check().unwrap();
    assert!(
        m.kinetic_energy() < 1e-6,
        "kinetic {:.3e} J",
        m.kinetic_energy()
    );
    let b = m.fluid_balance().unwrap();
    assert!(b.relative_error() < 1e-9, "{b:?}");
    let notes = m
        .notes()
        .iter()
        .map(|n| n.to_string())
        .collect::<Vec<_>>()
        .join("\n");
    assert!(notes.contains("the fracture never filled"), "{notes}");
}

#[test]
fn an_injection_through_a_surface_loads_its_wall() {
    // a cavity injection through the face x = 0 of a block held at x = 1 (rollers elsewhere):
    // its pressure pushes that face, uniaxial compression u = pL/E
    let text = format!(
        "Scene(
        mesh: Box(max: (1, 0.5, 1), cells: (4, 2, 4), layer: Layer(axis: \"z\", at: 0.5, below: \"lower\", above: \"upper\")),
        materials: [Material(region: \"*\", density: 2500, young: 20e9, poisson: 0.25)],
        strain: Small,
        damping: Critical(1.0),
        joints: Joints(interfaces: true, law: {LAW}),
        boundary: [Fixed(on: \"xmax\", axes: \"x\"), Fixed(on: \"ymin\", axes: \"y\"), Fixed(on: \"zmin\", axes: \"z\")],
        fracture_flow: FractureFlow(fluid: Fluid(viscosity: 1e-3, density: 1000, bulk_modulus: 2.2e9),
            injection: [Injection(at: Surface(\"xmin\"), cavity: 1e-3, pressure: 1e6, amplitude: SmoothRamp(duration: 1e-3))]),
        time: Time(steps: 10),
    )"
    );
    let mut m = model(&text);
    for _ in 0..6000 {
        m.step();
    }
    m.check().unwrap();
    let (mut u, mut n) = (0.0, 0);
    for i in 0..m.state.len() {
        if m.state.reference[i][0].abs() < 1e-9 {
            u += m.state.displacement(i)[0];
            n += 1;
        }
    }
    let exact = 1e6 * 1.0 / 20e9;
    let rel = (u / n as f64 / exact - 1.0).abs();
    assert!(
        rel < 0.02,
        "face displacement {:.4e} m against pL/E = {exact:.4e} m",
        u / n as f64
    );
}

#[test]
fn bad_fracture_flow_input_is_refused_with_the_reason_and_place() {
    let ok = layered(0.5, 1e-4, "initial_pressure: 0", "");
    model(&ok);
    // no joints
    let text = ok.replace("joints: Joints(", "joints_off: Joints(");
    let e = error(&text);
    assert!(e.contains("joints_off"), "{e}");
    let e = error(&ok.replace(
        "joints: Joints(interfaces: true",
        "seepage_x: 1, joints: Joints(interfaces: true",
    ));
    assert!(e.contains("seepage_x"), "{e}");
    let no_joints = {
        let start = ok.find("joints: Joints(").unwrap();
        let end = ok[start..].find("]),").unwrap() + start + 3;
        format!("{}{}", &ok[..start], &ok[end..])
    };
    let e = error(&no_joints);
    assert!(
        e.contains("needs a `joints` section") && e.contains("scene.ron:"),
        "{e}"
    );
    // injection outside the mesh
    let e = error(&layered(
        0.5,
        1e-4,
        "injection: [Injection(at: Point(5, 0, 0), rate: 1e-6)]",
        "",
    ));
    assert!(
        e.contains("outside the mesh") && e.contains("scene.ron:"),
        "{e}"
    );
    // rate and pressure together
    let e = error(&layered(
        0.5,
        1e-4,
        "injection: [Injection(at: Point(0.5, 0.25, 0.5), rate: 1e-6, pressure: 1e6)]",
        "",
    ));
    assert!(e.contains("exactly one of `rate`"), "{e}");
    // continuity leak-off with no matrix
    let e = error(&layered(0.5, 1e-4, "leak_off: Continuity", ""));
    assert!(e.contains("needs a `seepage` section"), "{e}");
    let e = error(&layered(0.5, 1e-4, "leak_off: WallLayer", ""));
    assert!(e.contains("WallLayer needs a `seepage` section"), "{e}");
    // unknown surface
    let e = error(&layered(
        0.5,
        1e-4,
        "boundary: [Pressure(on: \"nowhere\", value: 1)]",
        "",
    ));
    assert!(e.contains("\"nowhere\"") && e.contains("xmin"), "{e}");
    // a_min above a_max
    let e = error(&layered(
        0.5,
        1e-4,
        "aperture_min: 1e-3, aperture_max: 1e-4",
        "",
    ));
    assert!(e.contains("aperture_max"), "{e}");
    // negative aperture
    let e = error(&layered(0.5, 1e-4, "aperture_min: -1e-3", ""));
    assert!(e.contains("Positive") && e.contains("scene.ron:"), "{e}");
    // an injection far from any fracture and without a cavity
    let text = ok.replace(
        "initial_pressure: 0",
        "injection: [Injection(at: Point(0.5, 0.25, 0.05), rate: 1e-6)]",
    );
    // the nearest network vertex is used for a point: this one is accepted
    model(&text);
    let e = error(&ok.replace(
        "initial_pressure: 0",
        "injection: [Injection(at: Surface(\"zmin\"), rate: 1e-6)]",
    ));
    assert!(e.contains("touches no pre-existing fracture"), "{e}");
}

#[test]
fn a_run_writes_the_fluid_fields_and_the_fluid_series() {
    let out = std::env::temp_dir().join(format!("hfdem-frac-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let flow = "initial_pressure: 0, injection: [Injection(at: Point(0.5, 0.25, 0.5), rate: 1e-6)]";
    let text = layered(0.5, 1e-4, flow, "output: Output(every: 5),");
    let s = hfdem::run::run_scene_text(
        &text,
        &fixture("scene.ron"),
        &hfdem::run::RunOptions {
            output_dir: Some(out.clone()),
            quiet: true,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(s.steps, 10);
    assert!(s.fracture.is_some() && s.to_string().contains("fracture:"));
    let vtu = std::fs::read_to_string(out.join("cracks_00002.vtu")).unwrap();
    for name in [
        "fluid_pressure",
        "saturation",
        "hydraulic_aperture",
        "fluid_flux",
        "opening",
        "separation",
    ] {
        assert!(vtu.contains(&format!("Name=\"{name}\"")), "{name}");
    }
    let last = support::last_row(&out.join("series.csv"));
    let col = |n: &str| last[n];
    assert!((col("injected_volume") - 1e-6 * s.time).abs() < 1e-12);
    assert!(col("fracture_volume") > 0.0 && col("network_faces") > 0.0);
    assert!(col("total_balance_rel") < 1e-9);
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn the_fracture_extent_in_the_series_is_what_the_crack_surfaces_show() {
    // the pre-existing disc is born broken; injection opens it at the well
    let text =
        include_str!("../cases/demos/fracture-injection.ron").replace("end: 0.02", "end: 0.004");
    let mut m = model(&text);
    let set = m.joints.as_ref().unwrap();
    let pre: f64 = (0..set.len())
        .filter(|&j| set.is_pre_existing(j))
        .map(|j| hfdem::joint::kinematics(&set.joints()[j], &m.state.position).area)
        .sum();
    let well = m.well_vertex();
    assert!(well.is_some());
    let e0 = m.fracture_extent(well).unwrap();
    assert!(
        (e0.broken_area - pre).abs() < 1e-12 * pre,
        "{e0:?} vs {pre}"
    );
    assert!(e0.softened_area >= e0.broken_area);
    let (built, _) = prepare(&text, Path::new("scene.ron")).unwrap();
    for _ in 0..hfdem::run::planned_steps(&built, m.dt()) {
        m.step();
    }
    let e = m.fracture_extent(well).unwrap();
    assert!(e.well_opening > 0.0, "{e:?}");
    // from the crack surfaces: each triangle's area, a third per point at damage 1 (> 0)
    let (points, tris, grid) = hfdem::run::cracks_grid(&m);
    let damage = grid
        .point_data
        .iter()
        .find(|a| a.name == "point_damage")
        .expect("point_damage");
    let hfdem::io::Values::F64(d) = &damage.values else {
        panic!("point_damage is not f64");
    };
    let (mut broken, mut softened) = (0.0, 0.0);
    for t in &tris {
        let [a, b, c] = t.map(|i| points[i as usize]);
        let (u, v) = (
            [b[0] - a[0], b[1] - a[1], b[2] - a[2]],
            [c[0] - a[0], c[1] - a[1], c[2] - a[2]],
        );
        let n = [
            u[1] * v[2] - u[2] * v[1],
            u[2] * v[0] - u[0] * v[2],
            u[0] * v[1] - u[1] * v[0],
        ];
        let area = 0.5 * (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        for &i in t {
            let di = d[i as usize];
            broken += if di >= 1.0 { area / 3.0 } else { 0.0 };
            softened += if di > 0.0 { area / 3.0 } else { 0.0 };
        }
    }
    // the triangles sit at the reference positions, the series' areas are the deformed joints'
    assert!(
        (broken - e.broken_area).abs() < 1e-3 * e.broken_area,
        "{broken} vs {e:?}"
    );
    assert!(
        (softened - e.softened_area).abs() < 1e-3 * e.softened_area,
        "{softened} vs {e:?}"
    );
    // and the run writes the same figures in its series
    let out = run_quietly(&text, "extent");
    let last = support::last_row(&out.join("series.csv"));
    for (col, value) in [
        ("broken_area", e.broken_area),
        ("softened_area", e.softened_area),
        ("well_opening", e.well_opening),
    ] {
        assert!(
            (last[col] - value).abs() <= 1e-9 * value.abs(),
            "{col}: {} vs {value}",
            last[col]
        );
    }
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn the_series_mean_injection_pressure_is_the_time_mean_over_each_row_interval() {
    let text =
        include_str!("../cases/demos/fracture-injection.ron").replace("end: 0.02", "end: 0.004");
    let mut m = model(&text);
    let (built, _) = prepare(&text, Path::new("scene.ron")).unwrap();
    // each step: (time, the pressure after it, the integral after it); the integral is the sum
    // of each step's pressure times the step, in step order (bitwise)
    let mut steps = Vec::new();
    let mut sum = 0.0;
    for _ in 0..hfdem::run::planned_steps(&built, m.dt()) {
        m.step();
        let f = m.fracture.as_ref().unwrap();
        sum += m.dt() * f.injection_pressure();
        assert_eq!(f.injection_pressure_integral(), sum);
        steps.push((m.time(), f.injection_pressure(), sum));
    }
    // the run's rows: each row's mean is the integral's difference quotient since the row before
    // and lies within the range of the step pressures it averages
    let out = run_quietly(&text, "pmean");
    let csv = std::fs::read_to_string(out.join("series.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    let (t, p, mean) = (
        col("time"),
        col("injection_pressure"),
        col("injection_pressure_mean"),
    );
    let rows: Vec<Vec<f64>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert!(rows.len() >= 3, "{} rows", rows.len());
    // the first row (t = 0) has nothing to average: the pressure itself
    assert_eq!(rows[0][t], 0.0);
    assert_eq!(rows[0][mean], rows[0][p]);
    // (the file holds 11 significant digits)
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-10 * b.abs();
    let at = |time: f64| {
        steps
            .iter()
            .position(|s| close(time, s.0))
            .unwrap_or_else(|| panic!("no step at {time}"))
    };
    let mut last = (0.0, 0.0, None);
    for row in &rows[1..] {
        let k = at(row[t]);
        let (t1, i1) = (steps[k].0, steps[k].2);
        let want = (i1 - last.1) / (t1 - last.0);
        assert!(close(row[mean], want), "t {t1}: {} vs {want}", row[mean]);
        assert!(
            close(row[p], steps[k].1),
            "t {t1}: {} vs {}",
            row[p],
            steps[k].1
        );
        let from = last.2.map_or(0, |j: usize| j + 1);
        let (lo, hi) = steps[from..=k]
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), s| {
                (lo.min(s.1), hi.max(s.1))
            });
        assert!(
            row[mean] >= lo * (1.0 - 1e-10) && row[mean] <= hi * (1.0 + 1e-10),
            "t {t1}: mean {} outside [{lo}, {hi}]",
            row[mean]
        );
        last = (t1, i1, Some(k));
    }
    std::fs::remove_dir_all(&out).unwrap();
}

/// A hydraulic fracture on the plane z = 0 of a 1 m block of permeable rock (k = 2e-16 m²,
/// σ = (5, 5, 3) MPa), fed at 0.04 L/s from a notch at its centre, on a mesh of `cells`.
fn permeable_fracture(cells: [usize; 3]) -> String {
    format!(
        "Scene(
        mesh: Box(min: (-0.5, -0.5, -0.5), max: (0.5, 0.5, 0.5), cells: ({}, {}, {}),
            layer: Layer(axis: \"z\", at: 0.0, below: \"lower\", above: \"upper\")),
        materials: [Material(region: \"*\", density: 2600, young: 20e9, poisson: 0.25)],
        damping: Critical(0.1),
        in_situ: [InSitu(region: \"*\", stress: (-5e6, -5e6, -3e6, 0, 0, 0))],
        joints: Joints(interfaces: true,
            law: JointLaw(penalty: 2e11, tensile_strength: 4e6, cohesion: 8e6, friction: 35, g_i: 47, g_ii: 470, residual_friction: 30),
            pre_existing: [Disc(center: (0, 0, 0), normal: (0, 0, 1), radius: 0.15, aperture: 1e-5)]),
        boundary: [
            Fixed(on: \"xmin\", axes: \"x\"), Fixed(on: \"ymin\", axes: \"y\"), Fixed(on: \"zmin\", axes: \"z\"),
            Pressure(on: \"xmax\", value: 5e6), Pressure(on: \"ymax\", value: 5e6), Pressure(on: \"zmax\", value: 3e6),
        ],
        seepage: Seepage(
            fluid: Fluid(viscosity: 1e-3, density: 1000, bulk_modulus: 2.2e9),
            media: [Medium(region: \"*\", porosity: 0.05, permeability: (2e-16, 2e-16, 2e-16))],
            solver: Implicit, solid: Coupled),
        fracture_flow: FractureFlow(
            fluid: Fluid(viscosity: 1e-3, density: 1000, bulk_modulus: 2.2e9),
            initial_pressure: 0,
            injection: [Injection(at: Point(0, 0, 0), rate: 4e-5, amplitude: SmoothRamp(duration: 0.02))],
            leak_off: WallLayer, solver: Implicit, solid: Coupled),
        time: Time(end: 0.3, safety: 0.8, mass_scaling: 1e4),
    )",
        cells[0], cells[1], cells[2]
    )
}

#[test]
fn a_hydraulic_fracture_in_permeable_rock_leaks_the_same_volume_on_two_meshes() {
    // Measured (leaked at 0.3 s of 1.16e-5 m³ injected): 1.80e-6 and 1.83e-6 m³ on these two
    // meshes, 1.92e-6 on (12, 12, 8); with plain `Continuity`, holding a wet vertex at the
    // fracture pressure at once, 5.27e-6 and 4.59e-6 (6.53e-6), falling with the mesh
    // (docs/notes/leakoff-wall-layer.md). Bound 5 %.
    let mut leaked = Vec::new();
    for cells in [[18, 18, 12], [24, 24, 16]] {
        let mut m = model(&permeable_fracture(cells));
        while m.time() < 0.3 {
            m.step();
        }
        m.check().unwrap();
        let b = m.fluid_balance().unwrap();
        assert!(b.relative_error() < 1e-9, "{b:?}");
        let f = m.fracture.as_ref().unwrap().flow.balance();
        // the rock takes a real share: the comparison is not of two small numbers
        assert!(f.leaked > 0.1 * f.injected, "{f:?}");
        leaked.push(f.leaked);
    }
    let diff = (leaked[1] / leaked[0] - 1.0).abs();
    assert!(
        diff < 0.05,
        "leaked {leaked:?} m³: {:.1} % apart",
        100.0 * diff
    );
}
