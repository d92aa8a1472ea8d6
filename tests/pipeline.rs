//! The whole pipeline: the default scene runs and writes a PVD of whole VTU files, and bad input is
//! refused with a message that says what and where.

mod support;
use std::path::{Path, PathBuf};

/// The elastic block under a top pressure (the first default scene).
const BLOCK_SCENE: &str = include_str!("../cases/demos/block-pressure.ron");

use hfdem::run::{RunError, RunOptions, RunSummary, run_scene_text};

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("hfdem-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs `text` (read as the file `path`) into the folder `out`, quietly.
fn run_quiet(text: &str, path: &Path, out: &Path) -> Result<RunSummary, RunError> {
    run_scene_text(
        text,
        path,
        &RunOptions {
            output_dir: Some(out.to_path_buf()),
            quiet: true,
            ..Default::default()
        },
    )
}

fn err_of(text: &str, path: &Path) -> String {
    match run_quiet(text, path, &temp("err-out")) {
        Ok(_) => panic!("scene was accepted:\n{text}"),
        Err(e) => e.to_string(),
    }
}

/// A small valid scene with one marker to replace.
fn scene(mesh: &str, material: &str, extra: &str) -> String {
    format!(
        "Scene(\n    mesh: {mesh},\n    materials: [{material}],\n    boundary: [Fixed(on: \"zmin\", axes: \"xyz\")],\n    time: Time(steps: 5{extra}),\n    output: Output(vtu: false, series: false),\n)\n"
    )
}
const BOX: &str = "Box(cells: (2, 2, 2))";
const ROCK: &str = "Material(region: \"*\", density: 2700, young: 20e9, poisson: 0.25)";

/// Decodes one base64 VTK block (UInt64 length header) and returns its byte length.
fn b64_len(s: &str) -> usize {
    let s = s.trim().trim_end_matches('=');
    let bits = s.len() * 6;
    bits / 8 - 8
}

#[test]
fn the_elastic_block_writes_a_pvd_of_whole_vtu_files() {
    let out = temp("default");
    let summary = run_quiet(BLOCK_SCENE, Path::new("block-pressure.ron"), &out).unwrap();
    assert!(summary.steps > 100);
    let pvd = std::fs::read_to_string(out.join("run.pvd")).unwrap();
    let files: Vec<&str> = pvd
        .split("file=\"")
        .skip(1)
        .map(|s| s.split('"').next().unwrap())
        .collect();
    assert_eq!(files.len(), summary.outputs);
    for f in &files {
        let vtu = std::fs::read_to_string(out.join(f)).unwrap();
        assert!(vtu.trim_end().ends_with("</VTKFile>"), "{f} is not whole");
        // the connectivity block holds 4 Int64 per tetrahedron
        let conn = vtu
            .split("Name=\"connectivity\" format=\"binary\">")
            .nth(1)
            .unwrap()
            .split("</DataArray>")
            .next()
            .unwrap();
        assert_eq!(b64_len(conn), summary.tets * 4 * 8);
    }
    // No temporary file is left behind.
    assert!(
        std::fs::read_dir(&out).unwrap().all(|e| !e
            .unwrap()
            .path()
            .to_string_lossy()
            .ends_with(".tmp"))
    );
    // Static equilibrium of the loaded block: the floor reaction balances 10 MPa on 1 m²
    // (to the 1e-4 area change of the follower pressure under lateral expansion ν ε).
    let last = support::last_row(&out.join("series.csv"));
    let rz = last["reaction_zmin_z"];
    assert!((rz - 10e6).abs() < 3e-4 * 10e6, "floor reaction {rz}");
    // Energy balance W_ext = U + K + D to 1 %.
    let balance = summary.external_work
        - summary.strain_energy
        - summary.kinetic_energy
        - summary.damping_dissipation;
    assert!(
        balance.abs() < 1e-2 * summary.external_work,
        "energy balance off by {balance} J"
    );
}

#[test]
fn missing_mesh_file_is_named() {
    let e = err_of(
        &scene("File(path: \"no/such.msh\")", ROCK, ""),
        Path::new("s.ron"),
    );
    assert!(
        e.contains("s.ron:2:") && e.contains("no/such.msh does not exist"),
        "{e}"
    );
}

#[test]
fn truncated_mesh_is_refused_with_file_and_line() {
    let dir = temp("trunc");
    let src = hfdem::mesh::gmsh::fixture_dir().join("two_boxes_v22.msh");
    let bytes = std::fs::read(src).unwrap();
    std::fs::write(dir.join("cut.msh"), &bytes[..bytes.len() / 2]).unwrap();
    let e = err_of(
        &scene("File(path: \"cut.msh\")", ROCK, ""),
        &dir.join("s.ron"),
    );
    // file and line of the cut: "…/cut.msh:LINE: …"
    let after = e.split("cut.msh:").nth(1).unwrap_or("");
    let line: String = after.chars().take_while(|c| c.is_ascii_digit()).collect();
    assert!(
        !line.is_empty() && after[line.len()..].starts_with(':'),
        "{e}"
    );
}

#[test]
fn physical_group_absent_from_the_mesh_is_refused_with_the_choices() {
    let dir = temp("group");
    std::fs::copy(
        hfdem::mesh::gmsh::fixture_dir().join("two_boxes_v41.msh"),
        dir.join("m.msh"),
    )
    .unwrap();
    let text = scene(
        "File(path: \"m.msh\")",
        "Material(region: \"granite\", density: 2700, young: 20e9, poisson: 0.25)",
        "",
    );
    let e = err_of(&text, &dir.join("s.ron"));
    assert!(
        e.contains("s.ron:3:")
            && e.contains("region \"granite\" is not in the mesh; regions: lower, upper"),
        "{e}"
    );
    let text = scene("File(path: \"m.msh\")", ROCK, "").replace("on: \"zmin\"", "on: \"roof\"");
    let e = err_of(&text, &dir.join("s.ron"));
    assert!(
        e.contains("surface \"roof\" is not in the mesh; surfaces: bottom, fault, top, xmin"),
        "{e}"
    );
}

#[test]
fn zero_volume_tetrahedron_is_refused_with_its_number() {
    let dir = temp("flat");
    let msh = "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n5\n1 0 0 0\n2 1 0 0\n3 0 1 0\n4 0 0 1\n5 1 1 0\n$EndNodes\n$Elements\n2\n1 4 2 1 1 1 2 3 4\n2 4 2 1 1 1 2 3 5\n$EndElements\n";
    std::fs::write(dir.join("flat.msh"), msh).unwrap();
    let e = err_of(
        &scene("File(path: \"flat.msh\")", ROCK, ""),
        &dir.join("s.ron"),
    );
    assert!(e.contains("tetrahedron 1 is degenerate"), "{e}");
}

#[test]
fn impossible_material_values_are_refused_at_their_line_and_column() {
    for (bad, what) in [
        ("young: -20e9", "Positive -20000000000 is not allowed"),
        ("young: 0", "Positive 0 is not allowed"),
        ("poisson: 0.5", "Poisson's ratio must lie in (-1, 0.5)"),
        ("poisson: -1", "Poisson's ratio must lie in (-1, 0.5)"),
        ("density: 0", "Positive 0 is not allowed"),
    ] {
        let key = bad.split(':').next().unwrap();
        let good = ROCK
            .split(", ")
            .find(|s| s.starts_with(key))
            .unwrap()
            .trim_end_matches(')')
            .to_string();
        let material = ROCK.replace(&good, bad);
        let text = scene(BOX, &material, "");
        let e = err_of(&text, Path::new("m.ron"));
        assert!(e.starts_with("m.ron:3:") && e.contains(what), "{bad}: {e}");
    }
}

#[test]
fn step_factor_above_one_is_refused() {
    let e = err_of(&scene(BOX, ROCK, ", safety: 1.5"), Path::new("t.ron"));
    assert!(
        e.starts_with("t.ron:5:") && e.contains("above 1 the explicit scheme is unstable"),
        "{e}"
    );
}

#[test]
fn unknown_field_and_syntax_errors_give_line_and_column() {
    let text = scene(BOX, ROCK, "").replace("time: Time(", "time: Time(dt: 1e-6, ");
    let e = err_of(&text, Path::new("u.ron"));
    assert!(e.starts_with("u.ron:5:") && e.contains("dt"), "{e}");
    let e = err_of(
        "Scene(mesh: Box(cells: (2, 2, 2)), materials: [",
        Path::new("v.ron"),
    );
    assert!(e.starts_with("v.ron:1:"), "{e}");
}

#[test]
fn unwritable_output_folder_is_reported_before_the_run() {
    let text = scene(BOX, ROCK, "").replace("steps: 5", "steps: 100000000");
    let start = std::time::Instant::now();
    let r = run_scene_text(
        &text,
        Path::new("w.ron"),
        &RunOptions {
            output_dir: Some("/proc/hfdem-no".into()),
            quiet: true,
            ..Default::default()
        },
    );
    match r {
        Err(RunError::Io(e)) => assert!(
            e.to_string()
                .contains("output folder /proc/hfdem-no cannot be written"),
            "{e}"
        ),
        other => panic!("expected an output-folder error, got {other:?}"),
    }
    // 10⁸ steps would take minutes: the refusal came before any step.
    assert!(start.elapsed().as_secs() < 5);
}

#[test]
fn intact_block_under_in_situ_stress_stays_still() {
    // In-situ stress −10/−20/−30 MPa, rollers on the min faces and matching tractions on the max
    // faces: nothing moves over 10⁴ steps. (Dead tractions on all six faces would leave the rigid
    // rotation free, which the Green–Lagrange law makes unstable under compressive prestress.)
    let text = "Scene(
        mesh: Box(cells: (3, 3, 3), jitter: 0.3),
        materials: [Material(region: \"*\", density: 2700, young: 20e9, poisson: 0.25)],
        in_situ: [InSitu(region: \"*\", stress: (-10e6, -20e6, -30e6, 0, 0, 0))],
        boundary: [
            Fixed(on: \"xmin\", axes: \"x\"), Traction(on: \"xmax\", value: (-10e6, 0, 0)),
            Fixed(on: \"ymin\", axes: \"y\"), Traction(on: \"ymax\", value: (0, -20e6, 0)),
            Fixed(on: \"zmin\", axes: \"z\"), Traction(on: \"zmax\", value: (0, 0, -30e6)),
        ],
        time: Time(steps: 10000),
    )";
    let (_, mut model) = hfdem::run::prepare(text, Path::new("insitu.ron")).unwrap();
    for _ in 0..10_000 {
        model.step();
    }
    let umax = (0..model.state.len())
        .map(|i| {
            model
                .state
                .displacement(i)
                .iter()
                .fold(0.0f64, |a, b| a.max(b.abs()))
        })
        .fold(0.0, f64::max);
    // elastic displacement scale of the in-situ stress would be σ/E·L = 1.5e-3 m
    assert!(umax < 1e-12, "drift {umax} m");
}

#[test]
fn self_weight_reaction_equals_the_weight_with_seed_damping() {
    // A column under gravity on a fixed floor, relaxed by the seed's critical damping (eq. 3):
    // the floor carries ρ g V.
    let text = "Scene(
        mesh: Box(max: (1, 1, 2), cells: (2, 2, 4), jitter: 0.2),
        materials: [Material(region: \"*\", density: 2500, young: 1e9, poisson: 0.2)],
        damping: Seed,
        gravity: (0, 0, -9.81),
        boundary: [Fixed(on: \"zmin\", axes: \"xyz\")],
        time: Time(end: 0.35, safety: 0.9),
    )";
    let (_, mut model) = hfdem::run::prepare(text, Path::new("g.ron")).unwrap();
    // The seed damping overdamps the fundamental mode (ξ ≈ 2.5 here): it decays slowly (≈ 36/s measured),
    // measured: 2.5e-3 off at 0.05 s, 1.9e-6 at 0.25 s.
    while model.time() < 0.35 {
        model.step();
    }
    model.check().unwrap();
    let weight = 2500.0 * 9.81 * 2.0;
    let rz = model.integrator.reactions[0][2];
    assert!(
        (rz - weight).abs() < 1e-6 * weight,
        "reaction {rz} vs weight {weight}"
    );
    // the top settles by ρ g H²/(2M) in 1D strain, M the P-wave modulus: here with lateral freedom,
    // it lies between the uniaxial-stress and the 1D-strain values
    let uz = (0..model.state.len())
        .filter(|&i| model.state.reference[i][2] > 2.0 - 1e-9)
        .map(|i| model.state.displacement(i)[2])
        .sum::<f64>()
        / 9.0;
    let (e, nu) = (1e9, 0.2);
    let m = e * (1.0 - nu) / ((1.0 + nu) * (1.0 - 2.0 * nu));
    let (lo, hi) = (
        2500.0 * 9.81 * 4.0 / (2.0 * m),
        2500.0 * 9.81 * 4.0 / (2.0 * e),
    );
    assert!(-uz > 0.95 * lo && -uz < 1.05 * hi, "settlement {uz}");
}

#[test]
fn a_force_controlled_rigid_platen_compresses_a_block_uniformly() {
    // 1 MN on a 1 m² top through a frictionless rigid platen, lateral faces free: uniaxial stress,
    // the platen settles by F H/(E A) and the top stays flat.
    let text = "Scene(
        mesh: Box(cells: (3, 3, 3), jitter: 0.2),
        materials: [Material(region: \"*\", density: 2500, young: 20e9, poisson: 0.25)],
        strain: Small,
        damping: Critical(1.0),
        boundary: [Fixed(on: \"xmin\", axes: \"x\"), Fixed(on: \"ymin\", axes: \"y\"), Fixed(on: \"zmin\", axes: \"z\"),
                   Platen(on: \"zmax\", axis: \"z\", force: -1e6, amplitude: SmoothRamp(duration: 1e-3))],
        time: Time(end: 1e-2, safety: 0.9),
    )";
    let (built, mut model) = hfdem::run::prepare(text, Path::new("platen.ron")).unwrap();
    for _ in 0..hfdem::run::planned_steps(&built, model.dt()) {
        model.step();
    }
    let expect = -1e6 / 20e9;
    let got = model.integrator.platen_displacement[0];
    assert!(
        (got - expect).abs() < 1e-4 * expect.abs(),
        "platen {got} vs {expect}"
    );
    for &i in &model.integrator.platens[0].nodes {
        let uz = model.state.displacement(i as usize)[2];
        assert!(
            (uz - got).abs() < 1e-12,
            "top node {i} at {uz}, platen at {got}"
        );
    }
}

#[test]
fn a_scene_without_end_or_steps_is_refused_and_nothing_is_written() {
    let out = std::env::temp_dir().join(format!("hfdem-refused-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let text = scene(BOX, ROCK, "").replace("steps: 5", "safety: 0.5");
    let r = run_quiet(&text, Path::new("n.ron"), &out);
    let e = r.expect_err("refused").to_string();
    assert!(
        e.starts_with("n.ron:") && e.contains("time needs `end` (s) or `steps`"),
        "{e}"
    );
    // validation comes first: the output folder was not even made
    assert!(!out.exists());
}

#[test]
fn duplicated_nodes_within_one_body_are_refused_with_their_place() {
    let dir = temp("dup");
    // two tetrahedra sharing the face 2-3 (so one body) and vertex 1 duplicated as node 5
    let msh = "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n6\n1 0 0 0\n2 1 0 0\n3 0 1 0\n4 0 0 1\n5 1 0 0\n6 1 1 1\n$EndNodes\n$Elements\n2\n1 4 2 1 1 1 2 3 4\n2 4 2 1 1 5 3 4 6\n$EndElements\n";
    std::fs::write(dir.join("dup.msh"), msh).unwrap();
    let e = err_of(
        &scene("File(path: \"dup.msh\")", ROCK, ""),
        &dir.join("s.ron"),
    );
    assert!(
        e.contains("dup.msh")
            && e.contains("coincide at [1.0, 0.0, 0.0]")
            && e.contains("merge them"),
        "{e}"
    );
}

#[test]
fn conflicting_boundary_conditions_on_shared_nodes_are_refused() {
    let text = "Scene(\n    mesh: Box(cells: (2, 2, 2)),\n    materials: [Material(region: \"*\", density: 2700, young: 20e9, poisson: 0.25)],\n    boundary: [Fixed(on: \"zmin\", axes: \"xyz\"),\n        Velocity(on: \"xmin\", axes: \"z\", value: (0, 0, 1))],\n    time: Time(steps: 5),\n)\n";
    let e = err_of(text, Path::new("bc.ron"));
    assert!(
        e.starts_with("bc.ron:5:")
            && e.contains("\"zmin\" and \"xmin\" conflict")
            && e.contains("z motion of vertex")
            && e.contains("as 0 m/s and as 1 m/s"),
        "{e}"
    );
    // the same velocity on shared nodes, or other axes, is no conflict
    let fine = text.replace(
        "axes: \"z\", value: (0, 0, 1)",
        "axes: \"x\", value: (0, 0, 1)",
    );
    let out = temp("bc-fine");
    run_quiet(&fine, Path::new("bc.ron"), &out).expect("no conflict");
}

#[test]
fn a_non_manifold_fracture_surface_is_refused() {
    // crossing30.msh with its two fracture sheets under one name: four triangles meet on the
    // line where they cross
    let dir = temp("nonmanifold");
    let fixture = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/crossing30.msh");
    let msh = std::fs::read_to_string(fixture)
        .unwrap()
        .replace("2 3 \"f2\"", "2 3 \"f1\"");
    std::fs::write(dir.join("one.msh"), msh).unwrap();
    let text = "Scene(\n    mesh: File(path: \"one.msh\"),\n    materials: [Material(region: \"*\", density: 2500, young: 20e9, poisson: 0.25)],\n    joints: Joints(fracturable: [\"*\"],\n        law: JointLaw(penalty: 2e11, tensile_strength: 3e6, cohesion: 6e6, friction: 35, g_i: 50, g_ii: 250, residual_friction: 30),\n        pre_existing: [Surface(name: \"f1\", aperture: 1e-4)]),\n    time: Time(steps: 5),\n)\n";
    let e = err_of(text, &dir.join("nm.ron"));
    assert!(
        e.contains("nm.ron:6:")
            && e.contains("\"f1\" is not manifold")
            && e.contains("4 of its triangles share the edge"),
        "{e}"
    );
}

#[test]
fn a_pre_existing_fracture_where_there_are_no_joints_is_refused() {
    // joints only on the layer interface z = 0; a vertical disc at x = 0.25 meets none of them
    let text = "Scene(\n    mesh: Box(min: (-0.5, -0.5, -0.5), max: (0.5, 0.5, 0.5), cells: (4, 4, 4), layer: Layer(axis: \"z\", at: 0.0, below: \"lower\", above: \"upper\")),\n    materials: [Material(region: \"*\", density: 2500, young: 20e9, poisson: 0.25)],\n    joints: Joints(interfaces: true,\n        law: JointLaw(penalty: 2e11, tensile_strength: 3e6, cohesion: 6e6, friction: 35, g_i: 50, g_ii: 250, residual_friction: 30),\n        pre_existing: [\n            Disc(center: (0, 0, 0), normal: (0, 0, 1), radius: 0.2, aperture: 1e-5),\n            Disc(center: (0.25, 0, 0), normal: (1, 0, 0), radius: 0.2, aperture: 1e-5),\n        ]),\n    time: Time(steps: 5),\n)\n";
    let dir = temp("pre-nowhere");
    let e = err_of(text, &dir.join("pre.ron"));
    assert!(
        e.contains("pre.ron")
            && e.contains("pre-existing fracture 2")
            && e.contains("(0.25, 0, 0)")
            && e.contains("lies on no joint face"),
        "{e}"
    );
    // the one on the interface alone is fine
    let one = text.replace(
        "            Disc(center: (0.25, 0, 0), normal: (1, 0, 0), radius: 0.2, aperture: 1e-5),\n",
        "",
    );
    hfdem::run::prepare(&one, &dir.join("pre.ron")).expect("the interface disc has joints");
}

#[test]
fn renumbering_the_mesh_changes_only_the_order_of_sums_and_names_the_source_cells() {
    // the elastic block and the fracture-injection demo (joints, fracture flow), each run with the
    // mesh as the generator gives it and renumbered along the Hilbert curve (the default)
    // tolerance relative: the elastic block agrees to round-off; in the fracturing run the
    // softening joints amplify the different rounding (measured 3.7e-9 on the external work
    // after 400 steps)
    for (name, text, steps, tol) in [
        ("block", BLOCK_SCENE, None, 1e-9),
        (
            "fracture",
            include_str!("../cases/demos/fracture-injection.ron"),
            Some(400),
            1e-6,
        ),
    ] {
        let run = |order: &str| {
            let out = temp(&format!("order-{name}-{order}"));
            let mut t = text.replacen("mesh:", &format!("mesh_order: {order},\n    mesh:"), 1);
            if let Some(n) = steps {
                // the first of `end` and `steps` ends the run
                t = t.replacen("Time(", &format!("Time(steps: {n}, "), 1);
            }
            let s = run_quiet(&t, Path::new("cases/demos/x.ron"), &out)
                .unwrap_or_else(|e| panic!("{name} {order}: {e}"));
            (s, out)
        };
        let (a, _) = run("AsGiven");
        let (b, out) = run("Hilbert");
        assert_eq!(
            (a.steps, a.tets, a.nodes, a.joints),
            (b.steps, b.tets, b.nodes, b.joints)
        );
        assert_eq!(a.broken_joints, b.broken_joints, "{name}");
        // energies against the work done on the body (a body at rest has a kinetic energy of
        // round-off); volumes against themselves
        let work = a.external_work.abs().max(a.strain_energy.abs());
        let close_to = |x: f64, y: f64, scale: f64, what: &str| {
            assert!(
                (x - y).abs() <= tol * scale,
                "{name}: {what} {x:e} (as given) vs {y:e} (Hilbert)"
            );
        };
        let close = |x: f64, y: f64, what: &str| close_to(x, y, work, what);
        close(a.strain_energy, b.strain_energy, "strain energy");
        close(a.kinetic_energy, b.kinetic_energy, "kinetic energy");
        close(a.external_work, b.external_work, "external work");
        if let (Some(fa), Some(fb)) = (a.fracture, b.fracture) {
            close_to(fa.0, fb.0, fa.0.abs(), "injected volume");
            close_to(fa.1, fb.1, fa.1.abs(), "fracture volume");
        }
        // the cells name their number in the source: a permutation of 0..tets
        let vtu = std::fs::read_to_string(out.join("fields_00000.vtu")).unwrap();
        assert!(
            vtu.contains("Name=\"source_element\""),
            "{name}: no source_element field"
        );
    }
}

#[test]
fn auto_order_renumbers_a_mesh_file_and_keeps_a_generated_box() {
    let dir = temp("auto-order");
    std::fs::copy(
        hfdem::mesh::gmsh::fixture_dir().join("two_boxes_v41.msh"),
        dir.join("m.msh"),
    )
    .unwrap();
    let source = |mesh: &str, order: &str| {
        let text =
            scene(mesh, ROCK, "").replacen("mesh:", &format!("mesh_order: {order}, mesh:"), 1);
        let scene: hfdem::scene::Scene = hfdem::scene::parse(&text, dir.join("s.ron")).unwrap();
        let built = hfdem::scene::build(&scene, &text, &dir.join("s.ron")).unwrap();
        let identity: Vec<u32> = (0..built.mesh.tets.len() as u32).collect();
        (built.source_tet == identity, built.source_tet.len())
    };
    let file = "File(path: \"m.msh\")";
    assert!(!source(file, "Auto").0, "a mesh file is renumbered");
    assert!(source(file, "AsGiven").0);
    assert!(source(BOX, "Auto").0, "a generated box keeps its order");
    let (same, n) = source("Box(cells: (4, 4, 4))", "Hilbert");
    assert!(!same && n == 4 * 4 * 4 * 6, "Hilbert renumbers a box too");
}

#[test]
fn snapshots_land_at_or_just_after_each_asked_time_and_the_series_keeps_its_own_interval() {
    // the block's step is not a divisor of the interval: snapshots every 1 ms over 6 ms, series
    // rows every 0.2 ms
    let text = BLOCK_SCENE.replace("interval: 2e-4", "interval: 1e-3, series_interval: 2e-4");
    assert!(text.contains("series_interval"), "the block scene changed");
    let out = temp("schedules");
    let summary = run_quiet(&text, Path::new("block-pressure.ron"), &out).unwrap();
    let dt = summary.dt;
    assert!((1e-3 / dt).fract() > 0.01, "the step divides the interval");
    let pvd = std::fs::read_to_string(out.join("run.pvd")).unwrap();
    let times: Vec<f64> = pvd
        .split("timestep=\"")
        .skip(1)
        .map(|s| s.split('"').next().unwrap().parse().unwrap())
        .collect();
    let mut snaps = times.clone();
    snaps.dedup();
    // t = 0, then one at or within a step after each millisecond, the last at the end: no
    // duplicate final snapshot
    assert_eq!(snaps.len(), 7, "{snaps:?}");
    assert_eq!(summary.outputs, 7);
    for (k, t) in snaps.iter().enumerate() {
        let asked = k as f64 * 1e-3;
        assert!(
            *t >= asked * (1.0 - 1e-9) && *t < asked + dt,
            "snapshot {k} at {t} s"
        );
    }
    let csv = std::fs::read_to_string(out.join("series.csv")).unwrap();
    let rows: Vec<f64> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert_eq!(rows.len(), 31, "{rows:?}");
    for (k, t) in rows.iter().enumerate() {
        let asked = k as f64 * 2e-4;
        assert!(
            *t >= asked * (1.0 - 1e-9) && *t < asked + dt,
            "row {k} at {t} s"
        );
    }
}

#[test]
fn a_run_writes_only_the_fields_asked_for_or_only_the_crack_surfaces() {
    let bar = include_str!("../cases/demos/bar-tension.ron").replace("end: 5e-3", "end: 1e-3");
    let run = |fields: &str, name: &str| {
        let out = temp(name);
        let text = bar.replace(
            "interval: 2.5e-4",
            &format!("interval: 5e-4, fields: {fields}"),
        );
        run_quiet(&text, Path::new("bar-tension.ron"), &out).unwrap();
        out
    };
    let names = |vtu: &Path| -> Vec<String> {
        std::fs::read_to_string(vtu)
            .unwrap()
            .split("Name=\"")
            .skip(1)
            .map(|s| s.split('"').next().unwrap().to_string())
            .filter(|n| !["connectivity", "offsets", "types", "Points"].contains(&n.as_str()))
            .collect()
    };
    let out = run("[\"stress\", \"velocity\"]", "fields-some");
    assert_eq!(names(&out.join("fields_00001.vtu")), ["velocity", "stress"]);
    assert!(names(&out.join("cracks_00001.vtu")).contains(&"damage".to_string()));
    let out = run("[]", "fields-none");
    let files: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(!files.iter().any(|f| f.starts_with("fields_")), "{files:?}");
    assert!(files.iter().any(|f| f == "cracks_00002.vtu"), "{files:?}");
    let pvd = std::fs::read_to_string(out.join("run.pvd")).unwrap();
    assert!(
        pvd.contains("cracks_00002.vtu") && !pvd.contains("fields_"),
        "{pvd}"
    );
    // a field that does not exist is refused at its place, with the choices
    let e = err_of(
        &bar.replace(
            "interval: 2.5e-4",
            "interval: 5e-4, fields: [\"stress\", \"strain\"]",
        ),
        Path::new("bar.ron"),
    );
    assert!(
        e.contains("bar.ron:19:") && e.contains("\"strain\"") && e.contains("von_mises"),
        "{e}"
    );
}
