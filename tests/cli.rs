//! The `hfdem` command line: `check`, `mesh-info`, and a clear error with a non-zero exit.

use std::process::Command;

fn hfdem(args: &[&str]) -> (bool, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_hfdem"))
        .args(args)
        .output()
        .expect("run hfdem");
    (
        out.status.success(),
        format!(
            "{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        ),
    )
}

#[test]
fn check_prints_size_modules_and_stable_step() {
    let (ok, text) = hfdem(&["check"]);
    assert!(ok, "{text}");
    // the default scene: the fully jointed block (every tetrahedron its own four nodes)
    assert!(
        text.contains(
            "model:       73728 nodes, 18432 tetrahedra, 35584 joints (144 pre-existing)"
        ),
        "{text}"
    );
    assert!(
        text.contains("modules:     mechanics, joints, seepage, fracture-flow"),
        "{text}"
    );
    assert!(
        text.contains("stable Δt:") && text.contains("mass scaling:"),
        "{text}"
    );
    assert!(text.contains("leak-off Exchange"), "{text}");
}

#[test]
fn mesh_info_reads_a_gmsh_file() {
    let file = hfdem::mesh::gmsh::fixture_dir().join("two_boxes_v41_bin.msh");
    let (ok, text) = hfdem(&["mesh-info", file.to_str().unwrap()]);
    assert!(ok, "{text}");
    assert!(
        text.contains("regions:     lower, upper")
            && text.contains("surfaces:    bottom, fault, top"),
        "{text}"
    );
    assert!(text.contains("slivers (> 165°):"), "{text}");
}

#[test]
fn a_bad_scene_exits_non_zero_with_the_place() {
    let dir = std::env::temp_dir().join(format!("hfdem-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scene = dir.join("bad.ron");
    std::fs::write(&scene, "Scene(\n  mesh: Box(),\n  materials: [Material(region: \"*\", density: 1, young: 1e9, poisson: 0.7)],\n  time: Time(steps: 1),\n)\n").unwrap();
    let (ok, text) = hfdem(&["check", scene.to_str().unwrap()]);
    assert!(!ok);
    assert!(
        text.starts_with("error: ") && text.contains("bad.ron:3:") && text.contains("(-1, 0.5)"),
        "{text}"
    );
}
