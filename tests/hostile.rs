//! Hostile inputs (docs/errors.md, "Sizes, numbers and solvers"): each is refused before
//! anything is built or written, with where and why, or reported — never run silently, never a
//! panic. The non-finite numbers of every field are walked in `crates/scene/tests/numbers.rs`.

use std::path::Path;

use hfdem::run::{RunError, prepare, prepare_within};
use hfdem::scene::Limits;

/// The elastic block of `cases/demos/block-pressure.ron`.
fn demo() -> String {
    std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/demos/block-pressure.ron"),
    )
    .expect("the demo")
}

/// The demo block with `edit` applied to its text.
fn block(edit: impl Fn(&str) -> String) -> String {
    let text = demo();
    let out = edit(&text);
    assert_ne!(out, text, "the edit changed nothing");
    out
}

fn refusal(text: &str) -> String {
    match prepare(text, Path::new("hostile.ron")) {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e.to_string(),
    }
}

/// What refuses `text` within `limits` (it must be refused).
fn refused_within(text: &str, limits: &Limits) -> RunError {
    match prepare_within(text, Path::new("b.ron"), limits) {
        Ok(_) => panic!("accepted within {limits:?}:\n{text}"),
        Err(e) => e,
    }
}

#[test]
fn an_empty_or_unsorted_amplitude_table_is_refused_at_its_line() {
    for (table, says) in [
        ("Table([])", "at least one"),
        (
            "Table([(0, 0), (2e-3, 1), (1e-3, 1)])",
            "times must increase",
        ),
    ] {
        let text = block(|t| t.replace("SmoothRamp(duration: 2e-3)", table));
        let e = refusal(&text);
        assert!(e.contains("hostile.ron:15:") && e.contains(says), "{e}");
    }
}

#[test]
fn a_run_of_more_steps_than_the_limit_is_refused_with_the_option_that_allows_it() {
    // E = 1e300: Δt ~ 1e-150 s, 2⁶⁴ − 1 steps
    let text = block(|t| {
        t.replace("young: 50e9", "young: 1e300")
            .replace("end: 6e-3", "end: 1e-3")
    });
    let e = refusal(&text);
    assert!(
        e.contains("steps, more than the limit") && e.contains("--max-steps"),
        "{e}"
    );
    // the same limit, lowered, refuses the demo itself
    let limits = Limits {
        max_steps: 10,
        ..Limits::default()
    };
    let e = refused_within(&demo(), &limits);
    assert!(matches!(e, RunError::Limit { what: "steps", .. }), "{e}");
}

#[test]
fn a_run_of_more_snapshots_than_the_limit_is_refused() {
    let text = block(|t| t.replace("interval: 2e-4", "every: 1"));
    let limits = Limits {
        max_outputs: 100,
        ..Limits::default()
    };
    let e = refused_within(&text, &limits);
    assert!(
        e.to_string()
            .contains("snapshots, more than the limit of 100")
            && e.to_string().contains("--max-outputs"),
        "{e}"
    );
}

#[test]
fn a_series_of_more_rows_than_the_limit_is_refused() {
    let text = block(|t| t.replace("interval: 2e-4", "interval: 2e-4, series_every: 1"));
    let limits = Limits {
        max_rows: 100,
        ..Limits::default()
    };
    let e = refused_within(&text, &limits).to_string();
    assert!(
        e.contains("series rows, more than the limit of 100") && e.contains("--max-rows"),
        "{e}"
    );
    // and within the default limit the same scene is accepted
    prepare_within(&text, Path::new("b.ron"), &Limits::default()).expect("within the limit");
}

#[test]
fn a_step_longer_than_the_run_is_refused() {
    // mass scaling 1e300: one step of 1e145 s
    let text = block(|t| t.replace("safety: 0.8)", "safety: 0.8, mass_scaling: 1e300)"));
    assert!(refusal(&text).contains("is longer than the whole run"));
}

#[test]
fn a_density_that_makes_the_step_nan_is_refused() {
    let text = block(|t| t.replace("density: 2650", "density: 1e-300"));
    let e = refusal(&text);
    assert!(e.contains("not a positive finite number"), "{e}");
}

#[test]
fn a_box_too_large_to_number_or_to_hold_is_refused_before_it_is_generated() {
    for cells in ["(18446744073709551615, 2, 2)", "(100000, 100000, 100000)"] {
        let text = block(|t| t.replace("cells: (10, 10, 10)", &format!("cells: {cells}")));
        let e = refusal(&text);
        assert!(e.contains("hostile.ron:8:") && e.contains("32 bits"), "{e}");
    }
    let text = block(|t| t.replace("cells: (10, 10, 10)", "cells: (10, 10, 20)"));
    let limits = Limits {
        max_elements: 1000,
        ..Limits::default()
    };
    let e = refused_within(&text, &limits).to_string();
    assert!(
        e.contains("12000 tetrahedra") && e.contains("--max-elements"),
        "{e}"
    );
}

#[test]
fn an_empty_list_of_boxes_is_refused() {
    let text = block(|t| {
        t.replace(
            "Box(min: (0, 0, 0), max: (1, 1, 1), cells: (10, 10, 10), jitter: 0.2, seed: 7)",
            "Boxes([])",
        )
    });
    assert!(refusal(&text).contains("`Boxes` needs at least one box"));
}

#[test]
fn contact_none_is_refused_with_the_reason() {
    let text = block(|t| {
        t.replace(
            "damping: Critical(0.7),",
            "damping: Critical(0.7),\n    contact: Contact(mode: None),",
        )
    });
    let e = refusal(&text);
    assert!(
        e.contains("hostile.ron:11:") && e.contains("broken joints always keep"),
        "{e}"
    );
}

/// A two-tetrahedron MSH 2.2 file with `nodes` as its node lines and `elements` its element lines.
fn msh22(node_count: &str, nodes: &str, element_count: &str, elements: &str) -> Vec<u8> {
    format!(
        "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n{node_count}\n{nodes}$EndNodes\n$Elements\n{element_count}\n{elements}$EndElements\n"
    )
    .into_bytes()
}

const NODES: &str = "1 0 0 0\n2 1 0 0\n3 0 1 0\n4 0 0 1\n5 1 1 1\n";
const TETS: &str = "1 4 2 0 1 1 2 3 4\n2 4 2 0 1 2 3 4 5\n";

#[test]
fn a_gmsh_count_larger_than_the_file_is_refused_not_wrapped() {
    use hfdem::mesh::gmsh::parse_msh;
    let p = Path::new("big.msh");
    assert!(parse_msh(&msh22("5", NODES, "2", TETS), p).is_ok());
    let e = parse_msh(&msh22("5", NODES, "18446744073709551615", TETS), p)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("$Elements announces 18446744073709551615 elements"),
        "{e}"
    );
    let e = parse_msh(&msh22("18446744073709551615", NODES, "2", TETS), p)
        .unwrap_err()
        .to_string();
    assert!(e.contains("$Nodes announces"), "{e}");
}

#[test]
fn a_gmsh_node_tag_defined_twice_is_refused() {
    use hfdem::mesh::gmsh::parse_msh;
    let nodes = "1 0 0 0\n2 1 0 0\n3 0 1 0\n4 0 0 1\n2 1 1 1\n";
    let e = parse_msh(
        &msh22("5", nodes, "1", "1 4 2 0 1 1 2 3 4\n"),
        Path::new("d.msh"),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("node tag 2 is defined twice"), "{e}");
}

#[test]
fn an_active_set_that_settles_gives_no_note_and_one_that_does_not_is_reported() {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/hard/active-set-unsettled.ron"),
    )
    .unwrap();
    let start = text.find("Scene(").unwrap();
    let end = text.rfind(')').unwrap();
    let scene = text[start..end]
        .trim_end()
        .trim_end_matches(',')
        .to_string();
    let notes = |scene: &str| {
        let (built, mut m) = prepare(scene, Path::new("a.ron")).expect("scene");
        for _ in 0..hfdem::run::planned_steps(&built, m.dt()) {
            m.step();
        }
        m.check().expect("stable");
        m.notes().iter().map(|n| n.kind()).collect::<Vec<_>>()
    };
    assert!(notes(&scene).contains(&"ActiveSetUnsettled"));
    let settled = scene.replace("active_set_iterations: 1", "active_set_iterations: 50");
    assert!(!notes(&settled).contains(&"ActiveSetUnsettled"));
}

// --- the output folder (docs/errors.md, "The output folder") ---

fn fresh_dir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("hfdem-hostile-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// A short run of the demo block into `dir` (a `title` edit makes it another scene).
fn run_into(dir: &Path, title: &str, force: bool) -> Result<(), RunError> {
    let text = demo()
        .replace("Elastic block under a top pressure", title)
        .replace("end: 6e-3", "end: 5e-4");
    hfdem::run::run_scene_text(
        &text,
        Path::new("hostile.ron"),
        &hfdem::run::RunOptions {
            output_dir: Some(dir.to_path_buf()),
            quiet: true,
            checkpoint_every: Some(2e-4),
            force,
            ..Default::default()
        },
    )
    .map(|_| ())
}

#[test]
fn a_folder_locked_by_a_live_run_is_refused_and_a_dead_runs_lock_taken_over() {
    let dir = fresh_dir("lock");
    std::fs::create_dir_all(&dir).unwrap();
    let lock = dir.join(hfdem::folder::LOCK);
    // this test's own process stands for a live run
    std::fs::write(
        &lock,
        format!("pid {}\nscene other.ron\n", std::process::id()),
    )
    .unwrap();
    match run_into(&dir, "A", false) {
        Err(RunError::FolderInUse { pid, scene, .. }) => {
            assert_eq!(pid, std::process::id());
            assert_eq!(scene, "other.ron");
        }
        other => panic!("{other:?}"),
    }
    // a process id that cannot exist: a lock left by a killed run
    std::fs::write(&lock, "pid 4000000000\nscene other.ron\n").unwrap();
    run_into(&dir, "A", false).expect("the stale lock is taken over");
    assert!(!lock.exists(), "the lock is given back at the end");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_folder_holding_another_scenes_run_is_refused_unless_forced() {
    let dir = fresh_dir("another");
    run_into(&dir, "A", false).expect("A");
    assert!(dir.join("checkpoint.ron").exists());
    // the same scene again: its own outputs, replaced
    run_into(&dir, "A", false).expect("A again");
    match run_into(&dir, "B", false) {
        Err(RunError::FolderHoldsAnotherRun { .. }) => {}
        other => panic!("{other:?}"),
    }
    run_into(&dir, "B", true).expect("B, forced");
    // what is there now is B's: resuming it is resuming B
    let (_, progress) = hfdem::checkpoint::load(&dir).expect("B's checkpoint");
    assert_ne!(progress.fingerprint, 0);
    assert!(run_into(&dir, "A", false).is_err(), "A over B's outputs");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_bad_medium_is_refused_at_its_own_entry_not_where_its_region_name_first_appears() {
    let text = "Scene(
    mesh: Box(cells: (2, 2, 2), layer: Layer(axis: \"z\", at: 0.5, below: \"low\", above: \"high\")),
    materials: [
        Material(region: \"*\", density: 2500, young: 20e9, poisson: 0.25),
    ],
    boundary: [Fixed(on: \"zmin\", axes: \"xyz\")],
    seepage: Seepage(
        fluid: Fluid(viscosity: 1e-3, density: 1000, bulk_modulus: 2.2e9),
        media: [
            Medium(region: \"low\", porosity: 0.1, permeability: (1e-15, 1e-15, 1e-15)),
            Medium(region: \"*\", porosity: 0.1,
                permeability: (1e-15, 0, 1e-15)),
        ],
        solid: Rigid,
        dt: 1.0,
    ),
    time: Time(steps: 2),
)";
    let e = refusal(text);
    assert!(
        e.contains("hostile.ron:12:") && e.contains("permeabilities must be > 0"),
        "{e}"
    );
}

#[test]
fn terse_parser_messages_say_what_to_write_and_a_byte_order_mark_is_accepted() {
    let e = refusal(&block(|t| t.replace("young: 50e9", "young: \"50e9\"")));
    assert!(
        e.contains("hostile.ron:9:") && e.contains("without quotes"),
        "{e}"
    );
    let e = refusal(&block(|t| t.replace("end: 6e-3, ", "steps: -3, ")));
    assert!(
        e.contains("hostile.ron:17:") && e.contains("out of range"),
        "{e}"
    );
    let e = refusal(&block(|t| {
        t.replace("safety: 0.8)", "safety: 0.8, mass_scaling: 0)")
    }));
    assert!(
        e.contains("hostile.ron:17:") && e.contains("factor ≥ 1"),
        "{e}"
    );
    let bom = format!("\u{feff}{}", demo());
    prepare(&bom, Path::new("bom.ron")).expect("a scene saved with a byte-order mark");
}

#[test]
fn a_fracture_surface_with_no_joints_is_named_and_told_where_joints_are() {
    let dir = fresh_dir("surface");
    std::fs::create_dir_all(&dir).unwrap();
    let mesh = hfdem::mesh::gmsh::fixture_dir().join("two_boxes_v22.msh");
    std::fs::copy(mesh, dir.join("m.msh")).unwrap();
    // "bottom" is the outer face of the lower box: no joint lies on a boundary
    let text = "Scene(
    mesh: File(path: \"m.msh\"),
    materials: [Material(region: \"*\", density: 2500, young: 20e9, poisson: 0.25)],
    joints: Joints(
        fracturable: [\"*\"],
        law: JointLaw(penalty: 2e11, tensile_strength: 4e6, cohesion: 8e6, friction: 35, g_i: 47, g_ii: 470, residual_friction: 30),
        pre_existing: [Surface(name: \"bottom\", aperture: 1e-4)],
    ),
    time: Time(steps: 2),
)";
    let e = match prepare(text, &dir.join("s.ron")) {
        Ok(_) => panic!("accepted"),
        Err(e) => e.to_string(),
    };
    assert!(
        e.contains("mesh surface \"bottom\"") && e.contains("inside a fracturable region"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn errors_found_after_parsing_point_at_their_own_entry_not_where_a_name_first_appears() {
    // each scene's bad entry is marked `// HERE`; its name, its kind or its field appear
    // earlier in the text (title, comments, a good entry of the same kind)
    let base = |body: &str| {
        format!(
            "Scene(
    title: \"soft rock, top injection, a Point and a Disc\", // \"soft\" \"top\" Point Disc
    mesh: Box(cells: (4, 4, 4), layer: Layer(axis: \"z\", at: 0.5, below: \"low\", above: \"high\")),
    materials: [Material(region: \"*\", density: 2500, young: 20e9, poisson: 0.25)],
{body}
    time: Time(steps: 2),
)"
        )
    };
    let joints = "    joints: Joints(fracturable: [\"*\"],
        law: JointLaw(penalty: 2e11, tensile_strength: 3e6, cohesion: 6e6, friction: 35, g_i: 50, g_ii: 250, residual_friction: 30),
        pre_existing: [";
    let cases = [
        // a boundary on a surface the mesh lacks, the third of three
        "    boundary: [Fixed(on: \"zmin\", axes: \"z\"), Fixed(on: \"xmin\", axes: \"x\"),
        Pressure(on: \"top\", value: 1e6)], // HERE"
            .to_string(),
        // a region the mesh lacks, named in the title
        "    initial_velocity: [InitialVelocity(region: \"low\", value: (0, 0, 1)),
        InitialVelocity(region: \"soft\", value: (0, 0, 1))], // HERE"
            .to_string(),
        // the second disc with no normal
        format!(
            "{joints}Disc(center: (0.5, 0.5, 0.5), normal: (0, 0, 1), radius: 0.2, aperture: 1e-5),
            Disc(center: (0.5, 0.5, 0.5), normal: (0, 0, 0), radius: 0.2, aperture: 1e-5)]), // HERE"
        ),
        // the second injection point outside the mesh
        format!(
            "{joints}Disc(center: (0.5, 0.5, 0.5), normal: (0, 0, 1), radius: 0.2, aperture: 1e-5)]),
    fracture_flow: FractureFlow(
        fluid: Fluid(viscosity: 1e-3, density: 1000, bulk_modulus: 2.2e9),
        injection: [Injection(name: \"a\", at: Point(0.5, 0.5, 0.5), rate: 1e-6),
            Injection(name: \"b\", at: Point(0.5, 0.5, 9), rate: 1e-6)], // HERE
    ),"
        ),
    ];
    for body in &cases {
        let text = base(body);
        let line = 1 + text
            .lines()
            .position(|l| l.ends_with("// HERE"))
            .expect("a marked line");
        let e = refusal(&text);
        assert!(
            e.contains(&format!("hostile.ron:{line}:")),
            "line {line}: {e}"
        );
    }
}
