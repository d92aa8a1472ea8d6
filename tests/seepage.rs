//! Matrix seepage through the whole pipeline: scene, model, output, and its bad input.

use std::path::Path;

use hfdem::run::{RunOptions, prepare, run_scene_text};

fn scene(extra_medium: &str, solid: &str) -> String {
    format!(
        "Scene(
        mesh: Box(max: (1.0, 0.1, 0.1), cells: (10, 1, 1)),
        materials: [Material(region: \"*\", density: 2500, young: 20e9, poisson: 0.25)],
        seepage: Seepage(
            fluid: Fluid(viscosity: 1e-3, density: 1000, bulk_modulus: 1e8),
            media: [Medium(region: \"*\", porosity: 0.1, permeability: (1e-15, 1e-15, 1e-15){extra_medium})],
            boundary: [Pressure(on: \"xmin\", value: 1e6)],
            {solid}
            dt: 1.0,
        ),
        time: Time(end: 100),
        output: Output(every: 50),
    )"
    )
}

#[test]
fn a_rigid_column_writes_pore_pressure_and_the_fluid_balance() {
    let out = std::env::temp_dir().join(format!("hfdem-seep-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let text = scene("", "");
    let (_, model) = prepare(&text, Path::new("seep.ron")).unwrap();
    assert_eq!(model.modules(), &["seepage"]);
    assert_eq!(model.dt(), 1.0);
    let s = run_scene_text(
        &text,
        Path::new("seep.ron"),
        &RunOptions {
            output_dir: Some(out.clone()),
            quiet: true,
        },
    )
    .unwrap();
    assert_eq!(s.steps, 100);
    let vtu = std::fs::read_to_string(out.join("fields_00002.vtu")).unwrap();
    assert!(vtu.contains("Name=\"pore_pressure\"") && vtu.contains("Name=\"darcy_velocity\""));
    let csv = std::fs::read_to_string(out.join("series.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let last: Vec<f64> = csv
        .lines()
        .last()
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    let col = |n: &str| last[header.iter().position(|h| *h == n).unwrap()];
    // fluid entered through the held face and is stored: S V Δp ≈ 1e-9 × 1e-3 m³ × O(1e5 Pa) > 0
    assert!(col("fluid_stored") > 0.0);
    assert!(
        (col("fluid_stored") - col("fluid_boundary_inflow")).abs() < 1e-9 * col("fluid_stored")
    );
    assert!(col("fluid_balance_rel") < 1e-10);
}

#[test]
fn bad_seepage_input_is_refused_with_its_place() {
    let e = prepare(&scene("", "solid: Coupled,"), Path::new("c.ron"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("c.ron:") && e.contains("Biot) is not implemented yet: use `solid: Rigid`"),
        "{e}"
    );
    let e = prepare(&scene(", biot: 0.05", ""), Path::new("b.ron"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("b.ron:") && e.contains("Biot coefficient 0.05") && e.contains("(φ = 0.1, 1]"),
        "{e}"
    );
    let e = prepare(
        &scene("", "").replace("porosity: 0.1", "porosity: 1.5"),
        Path::new("p.ron"),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("porosity 1.5") && e.contains("must be below 1"),
        "{e}"
    );
    let e = prepare(
        &scene("", "").replace("(1e-15, 1e-15, 1e-15)", "(1e-15, -1e-15, 1e-15)"),
        Path::new("k.ron"),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("permeabilities must be > 0"), "{e}");
    let e = prepare(&scene("", "").replace("dt: 1.0,", ""), Path::new("d.ron"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("needs `seepage.dt`"), "{e}");
}
