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
    crate::root()
        .join("cases")
        .join("verification")
        .join(format!("{name}.ron"))
}

/// Runs the first resolution of case `name`, changed by `edit` (cells, end time, tolerances).
fn run(name: &str, edit: impl FnOnce(&mut Case, &mut Resolution)) -> Result<Record> {
    let file = case_file(name);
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

// --- fracture ---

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

// --- hf ---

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
