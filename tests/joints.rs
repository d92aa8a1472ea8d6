//! Joints in whole models: the hard cases of the joint issue and the joint outputs.

use std::path::Path;

/// The elastic block under a top pressure (the first default scene).
const BLOCK_SCENE: &str = include_str!("../cases/demos/block-pressure.ron");

use hfdem::run::{RunOptions, prepare, run_scene_text};

const LAW: &str = "JointLaw(penalty: 200e9, tensile_strength: 5e6, cohesion: 10e6, friction: 30, g_i: 100, g_ii: 500, residual_friction: 25)";

fn max_displacement(model: &hfdem::coupling::Model) -> f64 {
    (0..model.state.len())
        .map(|i| {
            model
                .state
                .displacement(i)
                .iter()
                .fold(0.0f64, |a, b| a.max(b.abs()))
        })
        .fold(0.0, f64::max)
}

#[test]
fn elastic_scene_builds_no_joints() {
    let (_, model) = prepare(BLOCK_SCENE, Path::new("block-pressure.ron")).unwrap();
    assert_eq!(model.modules(), &["mechanics"]);
    assert!(model.joints.is_none() && model.fdem.is_none());
    assert_eq!(model.state.len(), model.mesh.vertices.len());
}

#[test]
fn fully_jointed_block_under_in_situ_stress_stays_still() {
    // σ₀ with a shear part on a jittered mesh: inclined joints carry normal and shear in-situ
    // tractions. Rollers on the min faces (with the in-situ shear as traction there) and t = σ₀·n on
    // the max faces; nothing may move or break in 10⁴ steps. (Held by dead tractions alone, the
    // body's free rigid rotation is unstable under the Green–Lagrange law with compressive
    // prestress: a physical effect of dead loads, measured while writing this test.)
    let text = format!(
        "Scene(
        mesh: Box(cells: (3, 3, 3), jitter: 0.3, seed: 4),
        materials: [Material(region: \"*\", density: 2700, young: 20e9, poisson: 0.25)],
        in_situ: [InSitu(region: \"*\", stress: (-10e6, -20e6, -30e6, 0, 0, -2e6))],
        joints: Joints(fracturable: [\"*\"], law: {LAW}),
        boundary: [
            Fixed(on: \"xmin\", axes: \"x\"), Traction(on: \"xmin\", value: (0, 2e6, 0)), Traction(on: \"xmax\", value: (-10e6, -2e6, 0)),
            Fixed(on: \"ymin\", axes: \"y\"), Traction(on: \"ymin\", value: (2e6, 0, 0)), Traction(on: \"ymax\", value: (-2e6, -20e6, 0)),
            Fixed(on: \"zmin\", axes: \"z\"), Traction(on: \"zmax\", value: (0, 0, -30e6)),
        ],
        time: Time(steps: 10000),
    )"
    );
    let (_, mut model) = prepare(&text, Path::new("insitu-jointed.ron")).unwrap();
    assert!(model.warnings.is_empty(), "{:?}", model.warnings);
    for _ in 0..10_000 {
        model.step();
    }
    let set = model.joints.as_ref().unwrap();
    assert_eq!(set.events().len(), 0, "spurious breaking");
    assert!(
        set.states().iter().flatten().all(|s| s.damage == 0.0),
        "spurious damage"
    );
    // the in-situ displacement scale σ/E·L is 1.5e-3 m; round-off drift must stay far below it
    let drift = max_displacement(&model);
    assert!(drift < 1e-12, "drift {drift} m");
}

#[test]
fn penalty_of_1000_e_runs_stably_at_the_computed_step() {
    let text = "Scene(
        mesh: Box(cells: (3, 3, 3), jitter: 0.2),
        materials: [Material(region: \"*\", density: 2700, young: 20e9, poisson: 0.25)],
        damping: Critical(0.5),
        joints: Joints(fracturable: [\"*\"], law: JointLaw(penalty: 20e12, tensile_strength: 5e6, cohesion: 10e6, friction: 30, g_i: 100, g_ii: 500, residual_friction: 25)),
        boundary: [Fixed(on: \"zmin\", axes: \"xyz\"), Pressure(on: \"zmax\", value: 2e6, amplitude: SmoothRamp(duration: 1e-3))],
        time: Time(end: 3e-3, safety: 1.0),
    )";
    let (built, mut model) = prepare(text, Path::new("p1000.ron")).unwrap();
    let steps = hfdem::run::planned_steps(&built, model.dt());
    for _ in 0..steps {
        model.step();
    }
    model.check().unwrap();
    // settled under 2 MPa: the top moves down by about σ/E·H = 1e-4 m, no more than that order
    let u = max_displacement(&model);
    assert!(u > 5e-5 && u < 2e-4, "displacement {u}");
    // the energy account closes: W_ext = K + U + D + W_joints to 2 %
    let e = &model.integrator.energy;
    let bal = e.external_work
        - model.kinetic_energy()
        - model.strain_energy()
        - e.damping_dissipation
        - model.joint_work();
    assert!(
        bal.abs() < 0.02 * e.external_work,
        "energy balance off by {bal} of {}",
        e.external_work
    );
}

#[test]
fn snap_back_law_is_reported_with_the_fix() {
    let text = "Scene(
        mesh: Box(cells: (2, 2, 2)),
        materials: [Material(region: \"*\", density: 2700, young: 20e9, poisson: 0.25)],
        joints: Joints(fracturable: [\"*\"], law: JointLaw(penalty: 200e9, tensile_strength: 5e6, cohesion: 10e6, friction: 30, g_i: 1, g_ii: 500, residual_friction: 25)),
        time: Time(steps: 1),
    )";
    let (_, model) = prepare(text, Path::new("snap.ron")).unwrap();
    let w = model
        .warnings
        .iter()
        .map(|w| w.to_string())
        .collect::<Vec<_>>()
        .join("\n");
    assert!(
        w.contains("snaps back in mode I")
            && w.contains("raise the penalty above")
            && w.contains("refine them below"),
        "{w}"
    );
}

/// The demo bar, graded towards its middle plane (small joints there, large ones at its ends),
/// with a law whose snap-back size lies between its smallest and largest joints.
fn graded_bar(pull: bool) -> String {
    let bar = include_str!("../cases/demos/bar-tension.ron")
        .replace(
            "cells: (2, 2, 8))",
            "cells: (2, 2, 8), grading: Plane(axis: \"z\", at: 0.1, ratio: 2.0))",
        )
        .replace("penalty: 400e9", "penalty: 40e9");
    if pull {
        bar
    } else {
        bar.replace("value: (0, 0, 0.05)", "value: (0, 0, 0)")
    }
}

#[test]
fn the_snap_back_warning_counts_only_the_joints_of_its_law_too_large_and_notes_only_those_that_softened()
 {
    let (_, probe) = prepare(&graded_bar(false), Path::new("bar.ron")).unwrap();
    let j = probe.joints.as_ref().unwrap();
    let sizes: Vec<f64> = j.joints().iter().map(|j| j.h).collect();
    let (lo, hi) = sizes
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), &h| (a.min(h), b.max(h)));
    assert!(
        hi > 2.0 * lo,
        "the grading made no large joints: {lo} .. {hi}"
    );
    // g_i putting the snap-back size h = 3 p G_I / (4 f_t²) halfway (geometrically)
    let (p, ft) = (40e9, 5e6);
    let g_i = (lo * hi).sqrt() * 4.0 * ft * ft / (3.0 * p);
    let larger = sizes.iter().filter(|&&h| h >= (lo * hi).sqrt()).count();
    for (pull, expect_note) in [(false, false), (true, true)] {
        let text = graded_bar(pull).replace("g_i: 200", &format!("g_i: {g_i:e}"));
        let (built, mut model) = prepare(&text, Path::new("bar.ron")).unwrap();
        let mode_i: Vec<String> = model
            .warnings
            .iter()
            .map(|w| w.to_string())
            .filter(|w| w.contains("mode I "))
            .collect();
        assert_eq!(mode_i.len(), 1, "{mode_i:?}");
        assert!(
            mode_i[0].contains(&format!("on {larger} of its {} joints", sizes.len())),
            "{} of {}: {}",
            larger,
            sizes.len(),
            mode_i[0]
        );
        for _ in 0..hfdem::run::planned_steps(&built, model.dt()) {
            model.step();
        }
        let notes: Vec<String> = model
            .notes()
            .iter()
            .filter(|n| n.kind() == "SnappedBack")
            .map(|n| n.to_string())
            .collect();
        // unloaded, no joint softens; pulled to failure, large joints soften with the crack
        assert_eq!(!notes.is_empty(), expect_note, "pulled {pull}: {notes:?}");
    }
}

#[test]
fn pre_existing_fracture_on_a_gmsh_surface_is_born_broken() {
    let dir = std::env::temp_dir().join(format!("hfdem-joints-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::copy(
        hfdem::mesh::gmsh::fixture_dir().join("two_boxes_v41.msh"),
        dir.join("m.msh"),
    )
    .unwrap();
    let text = format!(
        "Scene(
        mesh: File(path: \"m.msh\"),
        materials: [Material(region: \"*\", density: 2700, young: 20e9, poisson: 0.25)],
        joints: Joints(interfaces: true, law: {LAW}, pre_existing: [Surface(name: \"fault\", aperture: 1e-4)]),
        time: Time(steps: 1),
    )"
    );
    let (_, model) = prepare(&text, &dir.join("s.ron")).unwrap();
    let set = model.joints.as_ref().unwrap();
    // interfaces only: every joint is on z = 1, and all of them are on the fault
    assert!(!set.is_empty());
    assert_eq!(set.broken_count(), set.len());
    assert!((0..set.len()).all(|j| set.aperture0(j) == 1e-4));
    let fdem = model.fdem.as_ref().unwrap();
    for j in &fdem.joints {
        for &n in &j.a {
            assert!((fdem.nodes[n as usize][2] - 1.0).abs() < 1e-12);
        }
    }
    let e = prepare(&text.replace("\"fault\"", "\"fualt\""), &dir.join("s.ron"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("pre-existing fracture surface \"fualt\" is not in the mesh; surfaces: bottom, fault, top"), "{e}");
}

#[test]
fn a_pulled_bar_writes_break_events_and_crack_surfaces() {
    let out = std::env::temp_dir().join(format!("hfdem-joints-run-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let text = "Scene(
        mesh: Box(max: (0.05, 0.05, 0.2), cells: (1, 1, 8)),
        materials: [Material(region: \"*\", density: 2500, young: 20e9, poisson: 0.2)],
        damping: Critical(0.1),
        joints: Joints(fracturable: [\"*\"], law: JointLaw(penalty: 400e9, tensile_strength: 5e6, cohesion: 10e6, friction: 30, g_i: 200, g_ii: 1000, residual_friction: 25)),
        boundary: [Fixed(on: \"zmin\", axes: \"z\"), Fixed(on: \"xmin\", axes: \"x\"), Fixed(on: \"ymin\", axes: \"y\"),
                   Velocity(on: \"zmax\", axes: \"z\", value: (0, 0, 0.05), amplitude: SmoothRamp(duration: 5e-4))],
        time: Time(end: 5e-3, safety: 0.9),
        output: Output(every: 2000),
    )";
    let s = run_scene_text(
        text,
        Path::new("bar.ron"),
        &RunOptions {
            output_dir: Some(out.clone()),
            quiet: true,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(s.break_events > 0 && s.broken_joints == s.break_events);
    let events = std::fs::read_to_string(out.join("events.csv")).unwrap();
    assert_eq!(events.lines().count(), s.break_events + 1);
    assert!(events.lines().nth(1).unwrap().contains(",I,"), "{events}");
    // the series carries the breaks per interval; they sum to the catalogue
    let csv = std::fs::read_to_string(out.join("series.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let k = header
        .iter()
        .position(|h| *h == "breaks_in_interval")
        .unwrap();
    let total: f64 = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(k).unwrap().parse::<f64>().unwrap())
        .sum();
    assert_eq!(total as usize, s.break_events);
    // the PVD has a crack part, and the last crack file holds every broken joint
    let pvd = std::fs::read_to_string(out.join("run.pvd")).unwrap();
    assert!(pvd.contains("part=\"1\" file=\"cracks_"));
    let last = pvd
        .split("file=\"")
        .filter_map(|s| s.split('"').next())
        .filter(|f| f.starts_with("cracks_"))
        .last()
        .unwrap()
        .to_string();
    let vtu = std::fs::read_to_string(out.join(last)).unwrap();
    let cells: usize = vtu
        .split("NumberOfCells=\"")
        .nth(1)
        .unwrap()
        .split('"')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!(
        cells >= s.broken_joints,
        "{cells} crack cells for {} broken joints",
        s.broken_joints
    );
    // energy balance with joints: W_ext = K + U + D + W_joints to 1 %
    let bal =
        s.external_work - s.kinetic_energy - s.strain_energy - s.damping_dissipation - s.joint_work;
    assert!(
        bal.abs() < 0.01 * s.external_work,
        "balance {bal} of {}",
        s.external_work
    );
}

#[test]
fn pre_existing_disc_and_polygon_on_a_graded_box() {
    // A box graded towards the disc's plane has a plane of faces there; the disc takes the faces
    // whose centroid lies within its radius, a polygon the faces inside it.
    let scene = |pre: &str| {
        format!(
            "Scene(
            mesh: Box(cells: (8, 8, 8), grading: Disc(axis: \"z\", center: (0.5, 0.5, 0.5), radius: 0.25, ratio: 1.2)),
            materials: [Material(region: \"*\", density: 2700, young: 20e9, poisson: 0.25)],
            joints: Joints(fracturable: [\"*\"], law: {LAW}, pre_existing: [{pre}]),
            time: Time(steps: 1),
        )"
        )
    };
    let (_, model) = prepare(
        &scene("Disc(center: (0.5, 0.5, 0.5), normal: (0, 0, 1), radius: 0.25, aperture: 2e-5)"),
        Path::new("d.ron"),
    )
    .unwrap();
    let set = model.joints.as_ref().unwrap();
    let area: f64 = (0..set.len())
        .filter(|&j| set.is_pre_existing(j))
        .map(|j| hfdem::joint::kinematics(&set.joints()[j], &model.state.reference).area)
        .sum();
    let disc = std::f64::consts::PI * 0.25 * 0.25;
    // the staircase of whole faces approximates the disc's area
    assert!(
        (area - disc).abs() < 0.15 * disc,
        "pre-broken area {area} vs disc {disc}"
    );
    let fdem = model.fdem.as_ref().unwrap();
    for j in (0..set.len()).filter(|&j| set.is_pre_existing(j)) {
        assert!(
            fdem.joints[j]
                .a
                .iter()
                .all(|&n| (fdem.nodes[n as usize][2] - 0.5).abs() < 1e-12)
        );
    }
    let (_, model) = prepare(&scene("Polygon(corners: [(0.3, 0.3, 0.5), (0.7, 0.3, 0.5), (0.7, 0.7, 0.5), (0.3, 0.7, 0.5)])"), Path::new("p.ron")).unwrap();
    let set = model.joints.as_ref().unwrap();
    let area: f64 = (0..set.len())
        .filter(|&j| set.is_pre_existing(j))
        .map(|j| hfdem::joint::kinematics(&set.joints()[j], &model.state.reference).area)
        .sum();
    assert!(
        (area - 0.16).abs() < 0.2 * 0.16,
        "pre-broken area {area} vs square 0.16"
    );
    let e = prepare(
        &scene("Polygon(corners: [(0, 0, 0.5), (1, 0, 0.5)])"),
        Path::new("q.ron"),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("needs at least 3 corners"), "{e}");
}

#[test]
fn the_default_scene_is_a_hydraulic_fracturing_run_with_leak_off_and_a_natural_fracture() {
    // what `hfdem run` runs with no argument (docs/design.md §1; the run itself, 45 s, is in .ci/run)
    let (built, model) = prepare(hfdem::DEFAULT_SCENE, Path::new("default.ron")).unwrap();
    assert_eq!(
        model.modules(),
        &["mechanics", "joints", "seepage", "fracture-flow"]
    );
    let f = model.fracture.as_ref().unwrap();
    assert!(
        matches!(f.config.leak_off, hfdem::coupling::LeakOff::Exchange(l) if l > 0.0),
        "matrix leak-off"
    );
    let joints = model.joints.as_ref().unwrap();
    // the flaw (z = 0) and the natural fracture (x = 0.25) are both in, born broken
    let broken: Vec<[f64; 3]> = (0..joints.len())
        .filter(|&j| joints.broken()[j])
        .map(|j| hfdem::joint::kinematics(&joints.joints()[j], &model.state.reference).centroid)
        .collect();
    assert!(broken.iter().any(|c| c[2].abs() < 1e-9 && c[0].abs() < 0.1));
    assert!(broken.iter().any(|c| (c[0] - 0.25).abs() < 1e-9));
    // it finishes in under two minutes on 2 cores: ≈ 5 000 steps of 18 432 tetrahedra
    let steps = hfdem::run::planned_steps(&built, model.dt());
    assert!(steps < 6000 && model.tets.len() < 20_000, "{steps} steps");
}

#[test]
fn a_region_law_claims_the_joints_within_its_regions_and_no_others() {
    // two layers, joints on every face; the upper layer gets a weaker law. Each joint must take
    // the upper law exactly when both of its tetrahedra lie in the upper layer.
    let scene = |regions: &str| {
        format!(
            "Scene(
        mesh: Box(cells: (3, 3, 4), layer: Layer(axis: \"z\", at: 0.5, below: \"lower\", above: \"upper\")),
        materials: [Material(region: \"*\", density: 2700, young: 20e9, poisson: 0.25)],
        joints: Joints(fracturable: [\"*\"], law: {LAW},
            region_laws: [RegionLaw(regions: [{regions}], law: JointLaw(penalty: 200e9, tensile_strength: 1e6, cohesion: 2e6, friction: 30, g_i: 20, g_ii: 100, residual_friction: 25))]),
        boundary: [Fixed(on: \"zmin\", axes: \"xyz\")],
        time: Time(steps: 1),
    )"
        )
    };
    let (_, model) = prepare(&scene("\"upper\""), Path::new("layered.ron")).unwrap();
    let (set, fdem) = (model.joints.as_ref().unwrap(), model.fdem.as_ref().unwrap());
    let upper = model.mesh.region_index("upper").unwrap();
    let in_upper = |t: u32| model.mesh.tet_region[t as usize] == upper;
    let mut counts = [0usize; 2];
    for (jf, &law) in fdem.joints.iter().zip(set.law_of()) {
        let expected = u16::from(in_upper(jf.tet_a) && in_upper(jf.tet_b));
        assert_eq!(
            law, expected,
            "joint between tets {} and {}",
            jf.tet_a, jf.tet_b
        );
        counts[law as usize] += 1;
    }
    assert!(counts[0] > 0 && counts[1] > 0, "{counts:?}");
    assert_eq!(set.laws()[1].tensile_strength(), 1e6);
    // a region law over both layers claims every joint
    let (_, model) = prepare(&scene("\"upper\", \"lower\""), Path::new("layered.ron")).unwrap();
    assert!(
        model
            .joints
            .as_ref()
            .unwrap()
            .law_of()
            .iter()
            .all(|&l| l == 1)
    );
    // an unknown region is refused with its name and the mesh's regions
    let Err(err) = prepare(&scene("\"uper\""), Path::new("layered.ron")) else {
        panic!("an unknown region must be refused");
    };
    let err = err.to_string();
    assert!(
        err.contains("\"uper\"") && err.contains("lower, upper"),
        "{err}"
    );
    assert!(err.contains("region law 1") && err.contains(":5:"), "{err}");
    // as is an empty list, and a bad value in a region law is refused where it stands
    let Err(err) = prepare(&scene(""), Path::new("layered.ron")) else {
        panic!("no region");
    };
    let err = err.to_string();
    assert!(err.contains("needs at least one region"), "{err}");
    let bad = scene("\"upper\"").replace("friction: 30, g_i: 20", "friction: 90, g_i: 20");
    let Err(err) = prepare(&bad, Path::new("layered.ron")) else {
        panic!("φ = 90°");
    };
    let err = err.to_string();
    assert!(err.contains(":5:") && err.contains("90"), "{err}");
}
