//! `cargo xtask verify`: runs the verification cases of `cases/verification/` (docs/design.md
//! §4), each a scene at several resolutions compared with a closed form from `hfdem-analytic`,
//! and the hard cases of `cases/hard/` with `--hard` (`crate::hard`).
//!
//! - `case.rs`: the case file and how a resolution changes its scene;
//! - `runner.rs`: builds, steps and checks each model, the one place that steps;
//! - `checks/`: one [`runner::Measure`] per kind of check, by physics.
//!
//! It writes `target/verify/results.json` (one record per case and resolution: metrics,
//! tolerances, wall time, elements, steps, threads, curves), `cases.json`, the report
//! (`report.md`, `report.html`, `plots/*.svg`), appends to `history.jsonl`, and fails when a
//! case misses its tolerance. Tolerances live in the case files, not here.

pub mod case;
mod checks;
pub mod runner;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Result, bail};
use hfdem::scene::MeshOrder;

use crate::report::{self, CaseInfo, HardRecord, Record};
use case::Case;
use runner::{Source, falls_with_resolution};

/// The memory order of the mesh, on the command line.
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum Order {
    Hilbert,
    AsGiven,
}

/// What `cargo xtask verify` is asked to do.
#[derive(clap::Args, Debug, Default)]
pub struct Options {
    /// Each case's first resolution only (cases marked `quick: false` are named and left out).
    #[arg(long)]
    pub quick: bool,
    /// Run the hard cases of cases/hard too.
    #[arg(long)]
    pub hard: bool,
    /// One case by name (a verification case, or with --hard a hard case).
    #[arg(long, value_name = "NAME")]
    pub case: Option<String>,
    /// Where to write the records (default target/verify/results.json).
    #[arg(long, value_name = "PATH")]
    pub json: Option<PathBuf>,
    /// Compare with an earlier run: a commit in history.jsonl or a results file.
    #[arg(long, value_name = "REV-or-FILE")]
    pub compare: Option<String>,
    /// Override every scene's memory order of the mesh.
    #[arg(long, value_enum)]
    pub mesh_order: Option<Order>,
}

impl Options {
    fn order(&self) -> Option<MeshOrder> {
        self.mesh_order.map(|o| match o {
            Order::Hilbert => MeshOrder::Hilbert,
            Order::AsGiven => MeshOrder::AsGiven,
        })
    }
}

/// Runs `cargo xtask verify` from the repository's `root`.
pub fn verify(root: &Path, opts: &Options) -> Result<()> {
    let out = root.join("target").join("verify");
    std::fs::create_dir_all(&out)?;
    // `--hard --case NAME` with NAME a hard case runs that one alone
    let hard_only = opts.hard
        && opts.case.as_ref().is_some_and(|o| {
            root.join("cases")
                .join("hard")
                .join(format!("{o}.ron"))
                .is_file()
        });
    // the run to compare with, looked up before the cases run (a wrong name fails at once)
    let history = out.join("history.jsonl");
    let baseline = opts
        .compare
        .as_deref()
        .map(|spec| crate::history::baseline(spec, &history))
        .transpose()?;
    let dir = root.join("cases").join("verification");
    let json_path = opts
        .json
        .clone()
        .unwrap_or_else(|| out.join("results.json"));
    let (records, infos) = if hard_only {
        (Vec::new(), Vec::new())
    } else {
        run_cases(&dir, opts, &json_path)?
    };
    write_records(&json_path, &records)?;
    hfdem::io::write_atomic(
        out.join("cases.json"),
        serde_json::to_string_pretty(&infos)?.as_bytes(),
    )?;
    // the hard cases of this run, or those of the last run that had them
    let hard_records: Vec<HardRecord> = if opts.hard {
        let only_hard = if hard_only {
            opts.case.as_deref()
        } else {
            None
        };
        crate::hard::run(root, only_hard, opts.quick, &out)?
    } else {
        std::fs::read_to_string(out.join("hard.json"))
            .ok()
            .and_then(|t| serde_json::from_str(&t).ok())
            .unwrap_or_default()
    };
    // the stability map with every full run of the hard cases, or the last run's
    let map: Vec<crate::stability::MapPoint> = if opts.hard && !opts.quick && !hard_only {
        crate::stability::run(&out)?
    } else {
        std::fs::read_to_string(out.join("stability.json"))
            .ok()
            .and_then(|t| serde_json::from_str(&t).ok())
            .unwrap_or_default()
    };
    let plots = report::write(&infos, &records, &hard_records, &map, &out)?;
    crate::history::append_history(&out, &crate::history::commit_id(root), &records)?;
    if let (Some(spec), Some(before)) = (&opts.compare, &baseline) {
        println!("compared with {spec}:");
        for line in crate::history::compare(&records, before) {
            println!("  {line}");
        }
    }
    println!(
        "results: {}  report: {} (and report.html, {} plots)  history: {}",
        json_path.display(),
        out.join("report.md").display(),
        plots.len(),
        history.display()
    );
    summarise(&records, opts.hard.then_some(&hard_records[..]))
}

/// Writes the records (atomically: a reader sees the old list or the new one).
fn write_records(path: &Path, records: &[Record]) -> Result<()> {
    hfdem::io::write_atomic(path, serde_json::to_string_pretty(records)?.as_bytes())?;
    Ok(())
}

/// Runs the verification cases of `dir` that `opts` selects; the records so far are written to
/// `json` after each resolution, so a long run that stops keeps what it measured.
fn run_cases(dir: &Path, opts: &Options, json: &Path) -> Result<(Vec<Record>, Vec<CaseInfo>)> {
    let mut records = Vec::new();
    let mut infos = Vec::new();
    let mut found = false;
    for file in &case::ron_files(dir)? {
        let name = case::stem(file);
        if opts.case.as_ref().is_some_and(|o| *o != name) {
            continue;
        }
        found = true;
        let (case, text) = case::load(file)?;
        if opts.quick && !case.quick {
            println!(
                "{name:<10} left out of --quick (a full-run study: cargo xtask verify --case {name})"
            );
            continue;
        }
        let mut info = CaseInfo {
            name: name.clone(),
            description: case.description.clone(),
            closed_form: case.closed_form.clone(),
            notes: Vec::new(),
        };
        let first = records.len();
        for res in case.resolutions(opts.quick) {
            let rec = run_resolution(&name, &case, res, &text, file, opts.order())?;
            print_record(&rec);
            records.push(rec);
            write_records(json, &records)?;
        }
        if let (Some(metric), false) = (&case.decreasing, opts.quick) {
            let note = convergence(&name, metric, &mut records[first..]);
            info.notes.push(note);
        }
        infos.push(info);
    }
    if !found {
        bail!(
            "no verification case named {:?} in {}{}",
            opts.case.clone().unwrap_or_default(),
            dir.display(),
            if opts.hard {
                " nor a hard case in cases/hard"
            } else {
                ""
            }
        );
    }
    Ok((records, infos))
}

/// Runs one resolution of a case through its check.
fn run_resolution(
    name: &str,
    case: &Case,
    res: &case::Resolution,
    text: &str,
    file: &Path,
    order: Option<MeshOrder>,
) -> Result<Record> {
    let scene = case.scene_for(name, res, order)?;
    let mut check = checks::for_case(name, &case.check, &scene)?;
    runner::run(
        name,
        case,
        res,
        &scene,
        &Source { text, file },
        check.as_mut(),
    )
}

fn print_record(rec: &Record) {
    let fmt = |m: &BTreeMap<String, f64>| {
        m.iter()
            .map(|(k, v)| format!("{k} = {v:.3e}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    println!(
        "{:<10} {:<8} {:>7} tets {:>7} steps {:>8.2} s  {}  [{}]",
        rec.case,
        rec.resolution,
        rec.elements,
        rec.steps,
        rec.wall_s,
        fmt(&rec.metrics),
        if rec.pass { "pass" } else { "FAIL" }
    );
}

/// Whether `metric` falls with each resolution of a case (`records`, coarsest first): a case
/// whose metric does not fails at every resolution. Returns the report's note.
fn convergence(name: &str, metric: &str, records: &mut [Record]) -> String {
    let values: Vec<Option<f64>> = records
        .iter()
        .map(|r| r.metrics.get(metric).copied())
        .collect();
    let falls = falls_with_resolution(&values);
    let note = format!(
        "{metric} falls with each resolution: {}",
        if falls { "yes" } else { "NO" }
    );
    println!("{name:<10} {note}");
    if !falls {
        for r in records.iter_mut() {
            r.pass = false;
        }
    }
    note
}

/// Prints the counts and fails when a case missed its tolerance or a hard case its expectation.
fn summarise(records: &[Record], hard: Option<&[HardRecord]>) -> Result<()> {
    let failed: Vec<String> = records
        .iter()
        .filter(|r| !r.pass)
        .map(|r| format!("{}/{}", r.case, r.resolution))
        .collect();
    let passed = records.len() - failed.len();
    println!("verify: {passed} passed, {} failed", failed.len());
    let mut problems = Vec::new();
    if !failed.is_empty() {
        problems.push(format!(
            "cases missed their tolerance: {}",
            failed.join(", ")
        ));
    }
    if let Some(hard) = hard {
        let odd: Vec<&str> = hard
            .iter()
            .filter(|r| !r.pass)
            .map(|r| r.case.as_str())
            .collect();
        println!(
            "hard: {} as expected, {} not",
            hard.len() - odd.len(),
            odd.len()
        );
        if !odd.is_empty() {
            problems.push(format!("hard cases not as expected: {}", odd.join(", ")));
        }
    }
    if !problems.is_empty() {
        bail!("{}", problems.join("; "));
    }
    Ok(())
}
