//! Matrix seepage through the whole pipeline: scene, model, output, and its bad input.

mod support;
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
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(s.steps, 100);
    let vtu = std::fs::read_to_string(out.join("fields_00002.vtu")).unwrap();
    assert!(vtu.contains("Name=\"pore_pressure\"") && vtu.contains("Name=\"darcy_velocity\""));
    let last = support::last_row(&out.join("series.csv"));
    let col = |n: &str| last[n];
    // fluid entered through the held face and is stored: S V Δp ≈ 1e-9 × 1e-3 m³ × O(1e5 Pa) > 0
    assert!(col("fluid_stored") > 0.0);
    assert!(
        (col("fluid_stored") - col("fluid_boundary_inflow")).abs() < 1e-9 * col("fluid_stored")
    );
    assert!(col("fluid_balance_rel") < 1e-10);
}

#[test]
fn bad_seepage_input_is_refused_with_its_place() {
    // coupled to the solid (Biot), the model steps both, at the mechanical step (only built
    // here: run, its 1.3e7 steps would write 2.5e5 snapshots, past the default limit)
    let unlimited = hfdem::scene::Limits {
        max_outputs: u64::MAX,
        ..Default::default()
    };
    let (_, model) = hfdem::run::prepare_within(
        &scene("", "solid: Coupled,"),
        Path::new("c.ron"),
        &unlimited,
    )
    .unwrap();
    assert_eq!(model.modules(), &["mechanics", "seepage"]);
    assert!(model.dt() < 1e-3);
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

/// A two-layer column (lower half `low`, upper half `high` along x) with permeabilities k and
/// k·contrast.
fn layered(contrast: f64, solver: &str, kf: &str, porosity: &str, dt: &str) -> String {
    format!(
        "Scene(
        mesh: Box(max: (1.0, 0.1, 0.1), cells: (20, 1, 1), layer: Layer(axis: \"x\", at: 0.5, below: \"low\", above: \"high\")),
        materials: [Material(region: \"*\", density: 2500, young: 20e9, poisson: 0.25)],
        seepage: Seepage(
            fluid: Fluid(viscosity: 1e-3, density: 1000, bulk_modulus: {kf}),
            media: [Medium(region: \"low\", porosity: {porosity}, permeability: (1e-18, 1e-18, 1e-18)),
                    Medium(region: \"high\", porosity: {porosity}, permeability: ({k}, {k}, {k}))],
            boundary: [Pressure(on: \"xmin\", value: 1e6)],
            solver: {solver},
            {dt}
        ),
        time: Time(end: 1000),
    )",
        k = 1e-18 * contrast
    )
}

fn run_to_end(text: &str) -> hfdem::coupling::Model {
    let (built, mut model) = prepare(text, Path::new("hard.ron")).unwrap();
    for _ in 0..hfdem::run::planned_steps(&built, model.dt()) {
        model.step();
    }
    model.check().unwrap();
    model
}

#[test]
fn permeability_contrast_of_a_million_is_stable_both_ways() {
    // explicit: the stable step follows the permeable layer; the model subcycles with a warning
    let text = layered(1e6, "Explicit", "1e8", "0.1", "dt: 10.0,");
    let (_, model) = prepare(&text, Path::new("hard.ron")).unwrap();
    assert!(
        model.warnings.iter().any(|w| matches!(
            w,
            hfdem::coupling::Warning::SeepageStepSubcycled { .. }
        ) && w.to_string().contains("explicit substeps")),
        "{:?}",
        model.warnings
    );
    let m = run_to_end(&text);
    let s = m.seepage.as_ref().unwrap();
    // the discrete maximum principle holds within the positivity step: 0 ≤ p ≤ p0
    assert!(
        s.solver
            .pressure
            .iter()
            .all(|&p| (-1e-6..=1e6 * (1.0 + 1e-12)).contains(&p))
    );
    assert!(s.solver.balance().relative_error() < 1e-9);
    // implicit: one factor, any step
    let m = run_to_end(&layered(1e6, "Implicit", "1e8", "0.1", "dt: 10.0,"));
    let si = m.seepage.as_ref().unwrap();
    assert!(si.solver.balance().relative_error() < 1e-9);
    // both reach the same state to within the time-integration error of backward Euler
    let diff = s
        .solver
        .pressure
        .iter()
        .zip(&si.solver.pressure)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(
        diff < 0.05 * 1e6,
        "explicit and implicit differ by {diff} Pa"
    );
}

#[test]
fn stiff_water_in_a_tight_rock_runs_implicitly_and_explicitly() {
    // K_f = 2.2 GPa with φ = 0.01: storage 4.5e-12 1/Pa; with k up to 1e-15 m² the explicit step
    // falls to about a millisecond
    let text = layered(1e3, "Explicit", "2.2e9", "0.01", "dt: 1.0,");
    let (_, model) = prepare(&text, Path::new("hard.ron")).unwrap();
    let s = model.seepage.as_ref().unwrap();
    assert!(s.stable_dt < 1e-2, "explicit stable step {}", s.stable_dt);
    let m = run_to_end(&text.replace("time: Time(end: 1000)", "time: Time(end: 20)"));
    assert!(
        m.seepage
            .as_ref()
            .unwrap()
            .solver
            .balance()
            .relative_error()
            < 1e-9
    );
    let m = run_to_end(&layered(1e3, "Implicit", "2.2e9", "0.01", "dt: 1.0,"));
    let p = &m.seepage.as_ref().unwrap().solver.pressure;
    assert!(
        p.iter()
            .all(|v| v.is_finite() && *v >= -1e-6 && *v <= 1e6 * (1.0 + 1e-9))
    );
}

#[test]
fn a_point_source_fills_a_closed_box_at_its_rate() {
    let text = "Scene(
        mesh: Box(cells: (4, 4, 4)),
        materials: [Material(region: \"*\", density: 2500, young: 20e9, poisson: 0.25)],
        seepage: Seepage(
            fluid: Fluid(viscosity: 1e-3, density: 1000, bulk_modulus: 1e8),
            media: [Medium(region: \"*\", porosity: 0.1, permeability: (1e-15, 1e-15, 1e-15))],
            boundary: [Source(at: (0.5, 0.5, 0.5), rate: 1e-9)],
            dt: 10.0,
        ),
        time: Time(end: 1000),
    )";
    let m = run_to_end(text);
    let b = m.seepage.as_ref().unwrap().solver.balance();
    // closed box: everything injected is stored, 1e-9 m³/s × 1000 s
    assert!(
        (b.injected - 1e-6).abs() < 1e-12 * 1e-6,
        "injected {}",
        b.injected
    );
    assert!((b.stored - b.injected).abs() < 1e-10 * b.injected);
    let e = prepare(
        &text.replace("(0.5, 0.5, 0.5)", "(2.0, 0.5, 0.5)"),
        Path::new("s.ron"),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("outside the mesh"), "{e}");
}

/// A fully jointed block on rollers (free to expand) whose pore pressure is raised to `p` on all
/// its faces (a very permeable rock: the inside follows): its total stress stays zero, so its
/// skeleton carries the effective stress αp in tension. Returns the broken joints at the end.
fn jointed_block_under_pore_pressure(p: f64, on_joints: bool) -> usize {
    let faces = ["xmin", "xmax", "ymin", "ymax", "zmin", "zmax"]
        .map(|f| {
            format!("Pressure(on: \"{f}\", value: {p}, amplitude: SmoothRamp(duration: 4e-3))")
        })
        .join(", ");
    let text = format!(
        "Scene(
        mesh: Box(cells: (2, 2, 2), jitter: 0.1),
        materials: [Material(region: \"*\", density: 2500, young: 10e9, poisson: 0.25)],
        damping: Critical(0.5),
        joints: Joints(
            fracturable: [\"*\"],
            law: JointLaw(penalty: 1e12, tensile_strength: 1e6, cohesion: 3e6, friction: 30, g_i: 10, g_ii: 100, residual_friction: 30),
        ),
        seepage: Seepage(
            fluid: Fluid(viscosity: 1e-3, density: 1000, bulk_modulus: 2.2e9),
            media: [Medium(region: \"*\", porosity: 0.1, permeability: (1e-8, 1e-8, 1e-8))],
            boundary: [{faces}],
            solver: Implicit,
            solid: Coupled,
            pore_pressure_on_joints: {on_joints},
        ),
        boundary: [Fixed(on: \"xmin\", axes: \"x\"), Fixed(on: \"ymin\", axes: \"y\"), Fixed(on: \"zmin\", axes: \"z\")],
        time: Time(end: 1e-2),
        output: Output(vtu: false, series: false),
    )"
    );
    let out = std::env::temp_dir().join(format!(
        "hfdem-pp-joints-{}-{p}-{on_joints}",
        std::process::id()
    ));
    let s = run_scene_text(
        &text,
        Path::new("pp.ron"),
        &RunOptions {
            output_dir: Some(out),
            quiet: true,
            ..Default::default()
        },
    )
    .unwrap_or_else(|e| panic!("p = {p}, on joints {on_joints}: {e}"));
    s.broken_joints
}

#[test]
fn pore_pressure_on_the_joints_keeps_the_maximum_principle() {
    // A fully jointed plate (strong joints: nothing breaks) on rollers, Biot-coupled with the pore
    // pressure on the joints, its face x = 0 held at a pressure ramped to 5 MPa while the fluid
    // diffuses in. No vertex may exceed the held pressure (measured: the held 5 MPa exactly, over
    // 2 390 steps). A guard of the coupling, not a reproduction of the instability that the
    // joints' P1 pressure (against the tetrahedra's P0 Biot forces) caused on the permeable
    // breakdown case (vertices beside the wall at twice the well's pressure, `add_joint_pore_pressure`):
    // this plate, on 10×10×3 and 25×25×5 cells, kept the maximum with either.
    let text = "Scene(
        mesh: Box(max: (0.1, 0.1, 0.02), cells: (10, 10, 3), jitter: 0.3),
        materials: [Material(region: \"*\", density: 2500, young: 20e9, poisson: 0.25)],
        damping: Critical(0.2),
        joints: Joints(
            fracturable: [\"*\"],
            law: JointLaw(penalty: 2e11, tensile_strength: 50e6, cohesion: 100e6, friction: 30, g_i: 1e4, g_ii: 1e5, residual_friction: 30),
        ),
        seepage: Seepage(
            fluid: Fluid(viscosity: 1e-3, density: 1000, bulk_modulus: 2.2e9),
            media: [Medium(region: \"*\", porosity: 0.1, permeability: (1e-15, 1e-15, 1e-15), biot: 1.0)],
            boundary: [Pressure(on: \"xmin\", value: 5e6, amplitude: SmoothRamp(duration: 0.1))],
            solver: Implicit,
            solid: Coupled,
            pore_pressure_on_joints: true,
        ),
        boundary: [Fixed(on: \"xmax\", axes: \"x\"), Fixed(on: \"ymin\", axes: \"y\"), Fixed(on: \"ymax\", axes: \"y\"),
                   Fixed(on: \"zmin\", axes: \"z\"), Fixed(on: \"zmax\", axes: \"z\")],
        time: Time(end: 0.15, safety: 0.8, mass_scaling: 1e5),
        output: Output(vtu: false, series: false),
    )";
    let (_, mut m) = prepare(text, Path::new("pmax.ron")).unwrap();
    let mut worst = f64::MIN;
    let mut steps = 0;
    while m.time() < 0.15 {
        m.step();
        steps += 1;
        let s = m.seepage.as_ref().unwrap();
        worst = worst.max(s.solver.pressure.iter().copied().fold(f64::MIN, f64::max));
    }
    m.check().unwrap();
    assert!(steps > 100, "{steps} steps");
    assert!(
        worst <= 5e6 * 1.01,
        "pore pressure up to {worst:.4e} Pa, held 5e6"
    );
}

#[test]
fn pore_pressure_on_the_joints_breaks_them_by_the_effective_stress() {
    // f_t = 1 MPa. With the pore pressure on the joints, a pore pressure above f_t in a rock under
    // no total stress breaks it (the effective stress αp is tension), one well below does not;
    // without it the joints carry the total traction, zero here, and nothing breaks.
    assert!(
        jointed_block_under_pore_pressure(3e6, true) > 0,
        "3 f_t on the joints"
    );
    assert_eq!(
        jointed_block_under_pore_pressure(0.4e6, true),
        0,
        "0.4 f_t on the joints"
    );
    assert_eq!(
        jointed_block_under_pore_pressure(3e6, false),
        0,
        "total traction only"
    );
}

#[test]
fn a_consolidation_without_a_well_books_its_fluid_as_the_solids_not_as_injected() {
    // Terzaghi's loaded column, 20 ms: the compaction squeezes fluid out through the drained top;
    // nothing is injected
    let text =
        support::case_scene("cases/verification/terzaghi.ron").replace("end: 0.152", "end: 0.02");
    let model = run_to_end(&text);
    let b = model.seepage.as_ref().unwrap().solver.balance();
    assert!(b.from_solid > 0.0, "{b:?}");
    assert!(b.boundary < 0.0, "the top drains: {b:?}");
    assert!(
        (b.injected - b.from_solid).abs() <= 1e-9 * b.from_solid,
        "sources other than the solid: {b:?}"
    );
    assert!(b.relative_error() < 1e-9, "{b:?}");
}
