//! Checkpoints: a run resumed from its checkpoint writes the same files, byte for byte, as the run
//! that never stopped — after an orderly stop, and after the process was killed by a signal — and
//! a damaged checkpoint is refused, never taken for a good one.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use hfdem::run::{RunOptions, resume, run_scene_text};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn fresh(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("hfdem-ck-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn demo(name: &str) -> String {
    std::fs::read_to_string(root().join("cases/demos").join(name)).expect("demo scene")
}

/// The files of `b` are a subset of those of `a`, each byte-for-byte equal; `must` are among
/// them.
fn same_files(a: &Path, b: &Path, must: &[&str]) {
    let mut n = 0;
    for e in std::fs::read_dir(b).expect("folder") {
        let name = e.expect("entry").file_name();
        let (fa, fb) = (a.join(&name), b.join(&name));
        let (ta, tb) = (
            std::fs::read(&fa)
                .unwrap_or_else(|_| panic!("{} only in the resumed run", fb.display())),
            std::fs::read(&fb).expect("file"),
        );
        assert!(ta == tb, "{} differs from {}", fb.display(), fa.display());
        n += 1;
    }
    for m in must {
        assert!(b.join(m).exists(), "{m} was not written again");
    }
    assert!(n >= must.len());
}

/// Runs `text` with one checkpoint at `at` (simulated s), deletes every output but the checkpoint
/// from a copy of the folder, resumes the copy and compares.
fn resume_matches(name: &str, text: &str, at: f64, must: &[&str]) {
    let (a, b) = (fresh(&format!("{name}-a")), fresh(&format!("{name}-b")));
    let opts = |dir: &Path| RunOptions {
        output_dir: Some(dir.to_path_buf()),
        quiet: true,
        checkpoint_every: Some(at),
        ..Default::default()
    };
    let full = run_scene_text(text, Path::new("scene.ron"), &opts(&a)).expect("run");
    std::fs::create_dir_all(&b).expect("folder");
    std::fs::copy(a.join("checkpoint.ron"), b.join("checkpoint.ron")).expect("checkpoint");
    let again = resume(
        &b,
        &RunOptions {
            quiet: true,
            ..Default::default()
        },
    )
    .expect("resume");
    assert_eq!(full.steps, again.steps);
    assert_eq!(full.outputs, again.outputs);
    same_files(&a, &b, must);
    let _ = std::fs::remove_dir_all(&a);
    let _ = std::fs::remove_dir_all(&b);
}

#[test]
fn fracture_injection_resumed_from_a_checkpoint_ends_bitwise_equal() {
    // joints, in-situ stress, fracture flow with the stiff-fluid scaling, crack-face pressure
    let text = demo("fracture-injection.ron");
    resume_matches(
        "frac",
        &text,
        0.011,
        &[
            "series.csv",
            "run.pvd",
            "events.csv",
            "fields_00020.vtu",
            "cracks_00020.vtu",
        ],
    );
}

#[test]
fn falling_fragments_with_friction_resumed_from_a_checkpoint_end_bitwise_equal() {
    // general contact: the Verlet list and the tangential history of every contact point
    let case = std::fs::read_to_string(root().join("cases/verification/fragments.ron"))
        .expect("fragments case");
    let start = case.find("scene: Scene(").expect("scene") + "scene: ".len();
    let end = case.rfind(")").expect("end");
    let scene = case[start..end]
        .trim_end()
        .trim_end_matches(',')
        .replace("end: 0.15", "end: 0.03")
        .replace(
            "output: Output(vtu: false, series: false)",
            "output: Output(every: 400)",
        );
    resume_matches(
        "frag",
        &scene,
        0.017,
        &["series.csv", "run.pvd", "fields_00010.vtu"],
    );
}

#[test]
fn implicit_seepage_resumed_from_a_checkpoint_ends_bitwise_equal() {
    // the factorised operator is not saved: it is rebuilt from the same numbers
    let text = demo("seepage-column.ron").replace("end: 2000", "end: 400");
    resume_matches(
        "seep",
        &text,
        210.0,
        &["series.csv", "run.pvd", "fields_00004.vtu"],
    );
}

#[test]
fn a_run_killed_by_a_signal_resumes_to_the_uninterrupted_result() {
    let exe = env!("CARGO_BIN_EXE_hfdem");
    let base = fresh("kill");
    std::fs::create_dir_all(&base).expect("folder");
    let scene = base.join("scene.ron");
    std::fs::write(
        &scene,
        demo("fracture-injection.ron").replace("end: 0.02", "end: 0.04"),
    )
    .expect("scene");
    let (killed, whole) = (base.join("killed"), base.join("whole"));
    let mut child = Command::new(exe)
        .args([
            "run",
            scene.to_str().expect("path"),
            "--quiet",
            "--checkpoint-every",
            "2e-3",
        ])
        .arg("--output")
        .arg(&killed)
        .spawn()
        .expect("start hfdem");
    let t0 = Instant::now();
    while !killed.join("checkpoint.ron").exists() {
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "no checkpoint written"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().expect("kill");
    let status = child.wait().expect("wait");
    assert!(
        !status.success(),
        "the run finished before the signal; the test needs a longer run"
    );
    // the state it was killed in: outputs beyond the checkpoint, perhaps a half-written .tmp
    let out = Command::new(exe)
        .arg("resume")
        .arg(&killed)
        .arg("--quiet")
        .output()
        .expect("resume");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = Command::new(exe)
        .args(["run", scene.to_str().expect("path"), "--quiet", "--output"])
        .arg(&whole)
        .output()
        .expect("run");
    assert!(out.status.success());
    for f in [
        "series.csv",
        "run.pvd",
        "events.csv",
        "fields_00040.vtu",
        "cracks_00040.vtu",
    ] {
        let (a, b) = (
            std::fs::read(killed.join(f)).expect("resumed output"),
            std::fs::read(whole.join(f)).expect("whole output"),
        );
        assert!(a == b, "{f} of the resumed run differs");
    }
    let _ = std::fs::remove_dir_all(&base);
}

#[test]
fn a_damaged_or_missing_checkpoint_is_refused_with_the_reason() {
    let dir = fresh("damaged");
    let text = demo("fracture-injection.ron").replace("end: 0.02", "end: 0.004");
    run_scene_text(
        &text,
        Path::new("scene.ron"),
        &RunOptions {
            output_dir: Some(dir.clone()),
            quiet: true,
            checkpoint_every: Some(2e-3),
            ..Default::default()
        },
    )
    .expect("run");
    let ck = dir.join("checkpoint.ron");
    let good = std::fs::read(&ck).expect("checkpoint");
    let quiet = RunOptions {
        quiet: true,
        ..Default::default()
    };
    let refused = |bytes: &[u8]| {
        std::fs::write(&ck, bytes).expect("write");
        resume(&dir, &quiet)
            .expect_err("a damaged checkpoint")
            .to_string()
    };
    let e = refused(&good[..good.len() / 2]);
    assert!(
        e.contains("cut short") && e.contains("checkpoint.ron"),
        "{e}"
    );
    let mut flipped = good.clone();
    let k = good.len() - 100;
    flipped[k] = if flipped[k] == b'1' { b'2' } else { b'1' };
    let e = refused(&flipped);
    assert!(e.contains("checksum"), "{e}");
    let e = refused(b"Scene(\n    title: \"not a checkpoint\",\n)");
    assert!(e.contains("expected \"hfdem-checkpoint 3\""), "{e}");
    // a checkpoint of an older format is refused with both format numbers
    let mut old = b"hfdem-checkpoint 2".to_vec();
    old.extend_from_slice(&good[good.iter().position(|&b| b == b' ').unwrap() + 2..]);
    let e = refused(&old);
    assert!(
        e.contains("checkpoint format 2") && e.contains("reads format 3"),
        "{e}"
    );
    std::fs::remove_file(&ck).expect("remove");
    let e = resume(&dir, &quiet).expect_err("no checkpoint").to_string();
    assert!(
        e.contains("there is no checkpoint in") && e.contains("--checkpoint-every"),
        "{e}"
    );
    let bad = run_scene_text(
        &text,
        Path::new("scene.ron"),
        &RunOptions {
            output_dir: Some(dir.clone()),
            quiet: true,
            checkpoint_every: Some(-1.0),
            ..Default::default()
        },
    )
    .expect_err("a negative interval");
    assert!(bad.to_string().contains("checkpoint interval"), "{bad}");
    let _ = std::fs::remove_dir_all(&dir);
}
