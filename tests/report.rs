//! The run report and the run's record: written at the end of a run, drawn from what a run folder
//! holds — also a folder a killed or stopped run left — and never a panic on what it finds.

use std::path::{Path, PathBuf};

use hfdem::io::record::RunRecord;
use hfdem::report::{Options, ReportError, write_report};
use hfdem::run::{RunError, RunOptions, Runner};

const PAGE_ONLY: Options = Options {
    png: false,
    png_scale: 1.0,
};

const INJECTION: &str = include_str!("../cases/demos/fracture-injection.ron");

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("hfdem-report-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn run_injection(out: &Path) {
    let opts = RunOptions {
        output_dir: Some(out.to_path_buf()),
        quiet: true,
        ..Default::default()
    };
    hfdem::run::run_scene_text(
        INJECTION,
        Path::new("cases/demos/fracture-injection.ron"),
        &opts,
    )
    .expect("the demo runs");
}

#[test]
fn a_finished_run_gets_every_figure_its_physics_has_with_png_files() {
    let out = temp("finished");
    run_injection(&out);
    let record = RunRecord::read(&out).expect("run.json");
    assert_eq!(record.status, "finished");
    let s = record.summary.as_ref().expect("summary");
    assert_eq!(s.steps, record.model.steps);
    assert!(s.profile.iter().any(|(m, t)| m == "mechanics" && *t > 0.0));
    let r = write_report(&out, &Options::default()).expect("report");
    for f in [
        "pressure",
        "volumes",
        "areas",
        "cracks",
        "energy",
        "fluid-balance",
        "profile",
    ] {
        assert!(
            r.figures.iter().any(|g| g == f),
            "{f} missing from {:?}",
            r.figures
        );
    }
    assert!(r.problems.is_empty(), "{:?}", r.problems);
    let page = std::fs::read_to_string(&r.html).expect("page");
    assert_eq!(page.matches("<svg").count(), r.figures.len());
    assert!(
        !page.contains("<script")
            && !page.contains("<link")
            && !page.contains("href=\"http")
            && !page.contains("src="),
        "self-contained: no scripts, nothing fetched"
    );
    assert_eq!(r.pngs.len(), r.figures.len());
    for p in &r.pngs {
        let bytes = std::fs::read(p).expect("png");
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{}", p.display());
        assert!(bytes.len() > 10_000, "{} is nearly empty", p.display());
    }
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn a_killed_run_is_reported_from_the_files_it_left() {
    let out = temp("killed");
    run_injection(&out);
    // a run killed mid-write: the record still says running, the series' last line cut, the
    // events and the last crack snapshot gone
    let mut record = RunRecord::read(&out).expect("run.json");
    record.status = "running".into();
    record.summary = None;
    record.write(&out).expect("record");
    let series = std::fs::read_to_string(out.join("series.csv")).expect("series");
    std::fs::write(out.join("series.csv"), &series[..series.len() - 40]).expect("cut");
    let _ = std::fs::remove_file(out.join("events.csv"));
    let last = std::fs::read_dir(&out)
        .expect("dir")
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with("cracks_"))
        .max()
        .expect("a crack snapshot");
    std::fs::write(out.join(&last), "<VTKFile type=\"UnstructuredGrid\"").expect("cut");
    let r = write_report(&out, &PAGE_ONLY).expect("report");
    let page = std::fs::read_to_string(&r.html).expect("page");
    assert!(
        page.contains("did not finish"),
        "the page says it did not finish"
    );
    assert!(
        r.problems
            .iter()
            .any(|p| p.contains("series.csv: 1 line(s) cut short")),
        "{:?}",
        r.problems
    );
    assert!(
        r.problems.iter().any(|p| p.contains(&last)),
        "{:?}",
        r.problems
    );
    // an earlier crack snapshot is drawn instead
    assert!(r.figures.iter().any(|f| f == "cracks") && r.figures.iter().any(|f| f == "pressure"));
    // with nothing but a record, the page still stands
    for f in ["series.csv", "run.pvd"] {
        std::fs::remove_file(out.join(f)).expect("remove");
    }
    let r = write_report(&out, &PAGE_ONLY).expect("report");
    assert!(r.figures.is_empty());
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn a_folder_without_a_run_is_a_clear_error() {
    let out = temp("empty");
    std::fs::create_dir_all(&out).expect("folder");
    let e = write_report(&out, &Options::default()).unwrap_err();
    assert!(matches!(e, ReportError::NoRun(_)));
    assert!(e.to_string().contains("holds no hfdem run"), "{e}");
    // garbage where the files should be: read as far as it goes, never a panic
    for (f, text) in [
        ("run.json", "{not json"),
        ("series.csv", "time,step\n1,2,3\nx,y\n"),
        ("events.csv", "time,x\n"),
        (
            "run.pvd",
            "<VTKFile type=\"Collection\"><DataSet timestep=\"a\" file=\"b\"/>",
        ),
    ] {
        std::fs::write(out.join(f), text).expect("write");
    }
    let r = write_report(&out, &Options::default()).expect("a page of what could be read");
    assert!(
        r.problems
            .iter()
            .any(|p| p.contains("run.json does not parse")),
        "{:?}",
        r.problems
    );
    assert!(
        r.problems
            .iter()
            .any(|p| p.contains("timestep is not a number")),
        "{:?}",
        r.problems
    );
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn a_hook_sees_the_run_advance_and_can_stop_it_with_its_outputs_kept() {
    let out = temp("stopped");
    let (built, model) = hfdem::run::prepare(INJECTION, Path::new("inj.ron")).expect("scene");
    let total = hfdem::run::planned_steps(&built, model.dt());
    std::fs::create_dir_all(&out).expect("folder");
    let runner = Runner::new(model, &built, out.clone());
    let mut seen = Vec::new();
    let err = runner
        .run_with(&mut |s| {
            seen.push(*s);
            false
        })
        .expect_err("stopped");
    let RunError::Stopped(step, dir) = &err else {
        panic!("not stopped: {err}");
    };
    assert_eq!(dir, &out);
    assert_eq!(seen.len(), 1);
    let s = seen[0];
    assert!(s.step == *step && s.step > 0 && s.step < total && s.total == total && !s.done);
    assert!(s.steps_per_s > 0.0 && s.eta_s.is_finite() && s.injection_pressure.is_some());
    let record = RunRecord::read(&out).expect("run.json");
    assert_eq!(record.status, "stopped");
    assert_eq!(record.summary.map(|x| x.steps), Some(*step));
    // the state where it stopped is one snapshot more, not a second copy of a snapshot's
    let pvd = hfdem::io::read_pvd(out.join("run.pvd")).expect("pvd");
    let times: Vec<f64> = pvd
        .entries
        .iter()
        .filter(|e| e.2 == 0)
        .map(|e| e.0)
        .collect();
    assert!(times.windows(2).all(|w| w[1] > w[0]), "{times:?}");
    let series = hfdem::io::Csv::read(out.join("series.csv")).expect("series");
    assert_eq!(
        series.numbers("step").and_then(|v| v.last().copied()),
        Some(*step as f64)
    );
    let _ = std::fs::remove_dir_all(&out);
}
