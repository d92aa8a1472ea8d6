//! Each check on a small model: the case files' coarsest resolutions (or coarser), run through
//! the runner as `cargo xtask verify` runs them. The assertions are exact properties of the
//! check or of the physics (a patch test, conserved momentum and fluid mass, the sampling
//! schedule), not the closed-form tolerances, which the verification runs own.

use std::path::PathBuf;

use anyhow::Result;

use super::for_case;
use crate::report::Record;
use crate::verify::case::{self, Case, Resolution};
use crate::verify::runner::{self, Source};

fn case_file(name: &str) -> PathBuf {
    case_in("verification", name)
}

fn case_in(dir: &str, name: &str) -> PathBuf {
    crate::root()
        .join("cases")
        .join(dir)
        .join(format!("{name}.ron"))
}

/// Runs the first resolution of case `name`, changed by `edit` (cells, end time, tolerances).
fn run(name: &str, edit: impl FnOnce(&mut Case, &mut Resolution)) -> Result<Record> {
    run_file(&case_file(name), name, edit)
}

/// [`run`] for the case in `file`.
fn run_file(
    file: &std::path::Path,
    name: &str,
    edit: impl FnOnce(&mut Case, &mut Resolution),
) -> Result<Record> {
    let file = file.to_path_buf();
    let (mut case, text) = case::load(&file)?;
    let mut res = case.resolutions[0].clone();
    edit(&mut case, &mut res);
    let scene = case.scene_for(name, &res, None)?;
    let mut check = for_case(name, &case.check, &scene)?;
    runner::run(
        name,
        &case,
        &res,
        &scene,
        &Source {
            text: &text,
            file: &file,
        },
        check.as_mut(),
    )
}

fn metric(r: &Record, k: &str) -> f64 {
    match r.metrics.get(k) {
        Some(v) => *v,
        None => panic!(
            "{} reports no {k:?}; it reports {:?}",
            r.case,
            r.metrics.keys()
        ),
    }
}

/// The case's time scaled by `f` (a shorter run: the check's bookkeeping, not its accuracy).
fn shorter(c: &mut Case, f: f64) {
    if let Some(end) = c.scene.time.end.as_mut() {
        end.0 *= f;
    }
}

/// Every metric the case's tolerances name is reported: a case file's misspelt name shows.
fn reports_its_toleranced_metrics(r: &Record) {
    for k in r.tolerance.keys() {
        assert!(
            r.metrics.contains_key(k),
            "{}: the tolerance names {k:?}, which the check does not report ({:?})",
            r.case,
            r.metrics.keys()
        );
    }
}

// --- mech ---

#[test]
fn patch_check_measures_the_exact_uniform_stress() {
    let r = run("patch", |_, _| {}).unwrap();
    // a linear field is exact on any mesh of constant-strain tetrahedra: round-off only
    assert!(metric(&r, "stress_max_rel") < 1e-9, "{:?}", r.metrics);
    assert!(metric(&r, "modulus_rel") < 1e-9, "{:?}", r.metrics);
    assert!(r.pass);
}

#[test]
fn a_misspelt_metric_in_a_tolerance_fails_the_record() {
    let r = run("patch", |c, _| {
        c.tolerance = [("stress_max_rell".to_string(), 1.0)].into();
    })
    .unwrap();
    assert!(!r.pass, "a tolerance on a metric never reported passed");
}

#[test]
fn uniaxial_check_refuses_a_face_it_cannot_measure() {
    let (case, _) = case::load(&case_file("uniaxial")).unwrap();
    let check = case::Check::Uniaxial {
        top: "zmax".into(),
        lateral: "zmin".into(),
    };
    let e = for_case("uniaxial", &check, &case.scene).err().unwrap();
    assert!(e.to_string().contains("\"xmax\" or \"ymax\""), "{e}");
    let r = run("uniaxial", |_, _| {}).unwrap();
    reports_its_toleranced_metrics(&r);
}

#[test]
fn wave_check_times_the_pulse_at_the_station() {
    let r = run("wave", |_, _| {}).unwrap();
    reports_its_toleranced_metrics(&r);
    assert!(metric(&r, "arrival_rel").is_finite());
}

// --- joints ---

#[test]
fn joint_drive_check_follows_the_layer_to_failure() {
    let r = run("joint-I", |_, _| {}).unwrap();
    reports_its_toleranced_metrics(&r);
    // one reaction curve, ending where the last joint broke
    assert_eq!(r.curves.len(), 1);
    assert!(r.curves[0].numeric.len() >= 2);
}

#[test]
fn tension_check_counts_the_fragments() {
    let r = run("tension", |_, _| {}).unwrap();
    reports_its_toleranced_metrics(&r);
    // |fragments − 2| is a whole number
    let extra = metric(&r, "extra_cracks");
    assert_eq!(extra, extra.round());
}

#[test]
fn shear_slide_check_reads_the_held_block() {
    let r = run("shear-slide", |_, _| {}).unwrap();
    reports_its_toleranced_metrics(&r);
}

#[test]
fn brazilian_check_stops_at_the_splitting_crack() {
    let r = run("brazilian", |_, _| {}).unwrap();
    reports_its_toleranced_metrics(&r);
    let planned = run("brazilian", |c, _| {
        // a disc too strong to crack runs to the end and says it missed
        if let Some(j) = c.scene.joints.as_mut() {
            j.law.tensile_strength = hfdem::scene::Positive(1e12);
        }
    })
    .unwrap();
    assert_eq!(metric(&planned, "centre_miss"), 1.0);
    assert!(!planned.pass);
    if metric(&r, "centre_miss") == 0.0 {
        assert!(r.steps < planned.steps, "the run went on after the crack");
    }
}

// --- seepage ---

#[test]
fn column_check_keeps_the_fluid_balance() {
    let r = run("seep-1d", |_, _| {}).unwrap();
    reports_its_toleranced_metrics(&r);
    assert!(metric(&r, "mass_balance_rel") < 1e-9, "{:?}", r.metrics);
}

#[test]
fn terzaghi_check_stops_at_its_last_observation() {
    let r = run("terzaghi", |_, _| {}).unwrap();
    reports_its_toleranced_metrics(&r);
    let (case, _) = case::load(&case_file("terzaghi")).unwrap();
    let case::Check::Terzaghi { times, .. } = &case.check else {
        panic!("terzaghi.ron is not a Terzaghi check");
    };
    // one pressure profile per observation time, each taken once
    assert_eq!(r.curves.len(), times.len());
}

#[test]
fn mandel_check_sees_the_cryer_effect_once() {
    let r = run("mandel", |_, _| {}).unwrap();
    reports_its_toleranced_metrics(&r);
    let miss = metric(&r, "cryer_miss");
    assert!(miss == 0.0 || miss == 1.0);
}

#[test]
fn thiem_check_draws_the_profile_around_the_well() {
    let r = run("thiem", |_, _| {}).unwrap();
    reports_its_toleranced_metrics(&r);
    assert_eq!(r.curves.len(), 1);
}

#[test]
fn aniso_check_holds_its_boundary_at_the_closed_form() {
    let r = run("aniso", |_, _| {}).unwrap();
    reports_its_toleranced_metrics(&r);
    // the cavity wall and the outer faces held at the closed form: the error is the interior's,
    // a fraction of the field, not the O(1) of the scene's placeholder values left in place
    assert!(metric(&r, "pressure_l2_rel") < 0.5, "{:?}", r.metrics);
}

// --- fracture ---

#[test]
fn plates_transient_check_counts_the_substeps() {
    let r = run("plates-transient", |_, _| {}).unwrap();
    reports_its_toleranced_metrics(&r);
    // the explicit flow takes at least one substep per mechanical step
    assert!(metric(&r, "substeps_per_step") >= 1.0, "{:?}", r.metrics);
    assert!(metric(&r, "mass_balance_rel") < 1e-9, "{:?}", r.metrics);
}

#[test]
fn sneddon_check_reads_the_opening_at_the_crack_vertices() {
    let r = run("sneddon", |c, _| shorter(c, 0.1)).unwrap();
    assert!(metric(&r, "crack_vertices") > 0.0);
    assert!(metric(&r, "mass_balance_rel") < 1e-9, "{:?}", r.metrics);
    assert_eq!(r.curves.len(), 1);
}

#[test]
fn plates_check_measures_the_cubic_law_flux() {
    let r = run("plates", |_, _| {}).unwrap();
    reports_its_toleranced_metrics(&r);
    assert!(metric(&r, "mass_balance_rel") < 1e-9, "{:?}", r.metrics);
}

#[test]
fn leakoff_check_compares_each_step_after_its_start() {
    let r = run("leakoff", |_, _| {}).unwrap();
    reports_its_toleranced_metrics(&r);
    assert!(metric(&r, "mass_balance_rel") < 1e-9, "{:?}", r.metrics);
}

// --- contact ---

#[test]
fn impact_check_conserves_momentum() {
    let r = run("impact", |_, _| {}).unwrap();
    reports_its_toleranced_metrics(&r);
    // the penalty forces act in equal and opposite pairs: round-off only
    assert!(metric(&r, "momentum_rel") < 1e-9, "{:?}", r.metrics);
}

#[test]
fn incline_check_runs_one_model_per_angle() {
    let r = run("incline", |_, _| {}).unwrap();
    reports_its_toleranced_metrics(&r);
    let (case, _) = case::load(&case_file("incline")).unwrap();
    let case::Check::Incline { angles, .. } = &case.check else {
        panic!("incline.ron is not an Incline check");
    };
    for a in angles {
        metric(&r, &format!("accel_{a}deg"));
    }
}

#[test]
fn stack_check_measures_every_interface() {
    let r = run("stack", |_, _| {}).unwrap();
    reports_its_toleranced_metrics(&r);
    let (case, _) = case::load(&case_file("stack")).unwrap();
    let case::Check::Stack { blocks, .. } = &case.check else {
        panic!("stack.ron is not a Stack check");
    };
    for b in blocks {
        assert!(metric(&r, &format!("depth_{b}")) > 0.0);
    }
}

#[test]
fn fragments_check_watches_the_deepest_penetration() {
    let r = run("fragments", |c, _| shorter(c, 0.2)).unwrap();
    assert!(metric(&r, "max_depth_over_tolerance") >= 0.0);
    assert!(metric(&r, "contact_rebuilds") >= 1.0);
}

// --- hf ---

#[test]
fn breakdown_check_reports_hubbert_willis_of_the_resolutions_stress() {
    // the first few percent of the injection: the closed form and the bookkeeping
    let r = run("breakdown", |c, _| shorter(c, 0.03)).unwrap();
    let (case, _) = case::load(&case_file("breakdown")).unwrap();
    let st = case.resolutions[0].stress.expect("a stress per resolution");
    let t = case.scene.joints.as_ref().unwrap().law.tensile_strength.0;
    // P_b = 3σ_h − σ_H + T with σ_h = −σ_xx, σ_H = −σ_yy
    let hw = 3.0 * -st[0] - -st[1] + t;
    assert!((metric(&r, "hubbert_willis") / hw - 1.0).abs() < 1e-12);
    for k in [
        "breakdown_pressure",
        "peak_pressure",
        "pressure_fell",
        "broken_area",
    ] {
        metric(&r, k);
    }
    assert!(metric(&r, "mass_balance_rel") < 1e-9, "{:?}", r.metrics);
}

#[test]
fn crossing_check_predicts_by_renshaw_pollard() {
    let file = case_in("wip", "crossing");
    let r = run_file(&file, "crossing", |c, _| shorter(c, 0.02)).unwrap();
    // predicted exactly when the stress ratio passes the criterion's threshold
    let over = metric(&r, "stress_ratio_over_threshold");
    assert_eq!(metric(&r, "predicted"), f64::from(u8::from(over > 1.0)));
    let disagree = metric(&r, "disagreement");
    assert_eq!(
        disagree,
        (metric(&r, "crossed") - metric(&r, "predicted")).abs()
    );
}

#[test]
fn hydraulic_fracture_check_samples_the_second_half() {
    // a coarse KGD slab over a tenth of the injection: the schedule, not the accuracy
    let r = run("kgd-k", |c, res| {
        res.cells = [41, 1, 21];
        if let Some(end) = c.scene.time.end.as_mut() {
            end.0 *= 0.1;
        }
    })
    .unwrap();
    let (case, _) = case::load(&case_file("kgd-k")).unwrap();
    let case::Check::HydraulicFracture { samples, .. } = &case.check else {
        panic!("kgd-k.ron is not a HydraulicFracture check");
    };
    reports_its_toleranced_metrics(&r);
    // 2 × samples over the run, each curve beside its closed form
    assert_eq!(r.curves.len(), 3);
    for c in &r.curves {
        assert_eq!(c.numeric.len(), 2 * samples.max(&1));
    }
}

#[test]
fn breakdown_and_hydraulic_fracture_checks_refuse_the_wrong_injection() {
    let (mut case, _) = case::load(&case_file("kgd-k")).unwrap();
    case.scene.in_situ.push(hfdem::scene::InSitu {
        region: "*".into(),
        stress: [-1e6, -2e6, -3e6, 0.0, 0.0, 0.0],
    });
    // the KGD slab's injection is at a Point: no borehole wall
    let e = for_case("kgd-k", &case::Check::Breakdown, &case.scene)
        .err()
        .unwrap();
    assert!(e.to_string().contains("borehole's Surface"), "{e}");
    let viscous = case::Check::HydraulicFracture {
        geometry: case::Geometry::Kgd { thickness: 1.0 },
        samples: 4,
        regime: case::Regime::Viscosity,
    };
    let e = for_case("kgd-k", &viscous, &case.scene).err().unwrap();
    assert!(e.to_string().contains("radial geometry only"), "{e}");
}

#[test]
fn a_check_given_nothing_to_measure_is_refused_rather_than_passed() {
    // an empty list of angles, blocks or times would leave the worst error at 0: a pass that
    // measured nothing
    let (incline, _) = case::load(&case_file("incline")).unwrap();
    let e = for_case(
        "incline",
        &case::Check::Incline {
            block: "block".into(),
            angles: vec![],
            friction: 30.0,
        },
        &incline.scene,
    )
    .err()
    .unwrap();
    assert!(e.to_string().contains("`angles` is empty"), "{e}");
    let (stack, _) = case::load(&case_file("stack")).unwrap();
    let e = for_case(
        "stack",
        &case::Check::Stack {
            base: "base".into(),
            blocks: vec![],
            steps_after: 10,
        },
        &stack.scene,
    )
    .err()
    .unwrap();
    assert!(e.to_string().contains("`blocks` is empty"), "{e}");
    let (terzaghi, _) = case::load(&case_file("terzaghi")).unwrap();
    let e = for_case(
        "terzaghi",
        &case::Check::Terzaghi {
            top: "zmax".into(),
            load: 1e6,
            ramp: 1e-3,
            times: vec![],
        },
        &terzaghi.scene,
    )
    .err()
    .unwrap();
    assert!(e.to_string().contains("`times` is empty"), "{e}");
}
