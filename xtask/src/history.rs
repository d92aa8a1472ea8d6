//! The run history: `target/verify/history.jsonl` (one line per record and run, with its commit),
//! the baseline `--compare` looks up (a commit in the history, or a results file), and what
//! changed against it — first whether every metric is bit for bit the same.

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};

use crate::report::Record;

/// One line of `history.jsonl`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct HistoryLine {
    pub commit: String,
    /// Seconds since the Unix epoch.
    pub date: u64,
    pub case: String,
    pub resolution: String,
    pub wall_s: f64,
    pub metrics: BTreeMap<String, f64>,
    pub pass: bool,
}

/// The commit of the working tree (with `-dirty` when it has changes), or `unknown`.
pub fn commit_id(root: &Path) -> String {
    let git = |args: &[&str]| {
        std::process::Command::new("git")
            .args(args)
            .current_dir(root)
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
    };
    match git(&["rev-parse", "HEAD"]) {
        Some(c) => {
            let dirty = git(&["status", "--porcelain", "--untracked-files=no"])
                .is_some_and(|s| !s.is_empty());
            if dirty { format!("{c}-dirty") } else { c }
        }
        None => "unknown".into(),
    }
}

/// Appends one line per record to `history.jsonl` in `dir`.
pub fn append_history(dir: &Path, commit: &str, records: &[Record]) -> Result<()> {
    use std::io::Write;
    let date = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let path = dir.join("history.jsonl");
    let mut f = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&path)
        .with_context(|| format!("cannot open {}", path.display()))?;
    for r in records {
        let line = HistoryLine {
            commit: commit.to_string(),
            date,
            case: r.case.clone(),
            resolution: r.resolution.clone(),
            wall_s: r.wall_s,
            metrics: r.metrics.clone(),
            pass: r.pass,
        };
        writeln!(f, "{}", serde_json::to_string(&line)?)?;
    }
    Ok(())
}

/// The earlier run to compare with: a results file (a JSON array of records), a history file,
/// or a commit (its prefix) looked up in `history` — the last line of each case and resolution.
pub fn baseline(spec: &str, history: &Path) -> Result<Vec<HistoryLine>> {
    let path = Path::new(spec);
    let from_lines = |text: &str, commit: Option<&str>| -> Result<Vec<HistoryLine>> {
        let mut last: BTreeMap<(String, String), HistoryLine> = BTreeMap::new();
        for (i, l) in text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty())
        {
            let h: HistoryLine = serde_json::from_str(l)
                .with_context(|| format!("history line {}: not a history record", i + 1))?;
            if commit.is_none_or(|c| h.commit.starts_with(c)) {
                last.insert((h.case.clone(), h.resolution.clone()), h);
            }
        }
        Ok(last.into_values().collect())
    };
    if path.is_file() {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read {}", path.display()))?;
        if text.trim_start().starts_with('[') {
            let records: Vec<Record> = serde_json::from_str(&text)
                .with_context(|| format!("{}: not a results file", path.display()))?;
            return Ok(records
                .into_iter()
                .map(|r| HistoryLine {
                    commit: spec.to_string(),
                    date: 0,
                    case: r.case,
                    resolution: r.resolution,
                    wall_s: r.wall_s,
                    metrics: r.metrics,
                    pass: r.pass,
                })
                .collect());
        }
        return from_lines(&text, None);
    }
    let text = std::fs::read_to_string(history).with_context(|| {
        format!(
            "{spec:?} is not a file, and there is no history at {} to look the commit up in",
            history.display()
        )
    })?;
    let found = from_lines(&text, Some(spec))?;
    if found.is_empty() {
        anyhow::bail!(
            "no run of a commit starting with {spec:?} in {}",
            history.display()
        );
    }
    Ok(found)
}

/// What got faster, slower, more or less accurate: wall time beyond ±10 % (and 10 ms), a relative error
/// beyond ±5 % of itself (and above round-off, 1e-12), a pass that became a failure.
pub fn compare(now: &[Record], before: &[HistoryLine]) -> Vec<String> {
    let mut lines = Vec::new();
    for r in now {
        let Some(b) = before
            .iter()
            .find(|b| b.case == r.case && b.resolution == r.resolution)
        else {
            lines.push(format!("{}/{}: new (no earlier run)", r.case, r.resolution));
            continue;
        };
        let id = format!("{}/{}", r.case, r.resolution);
        // (a change of less than 10 ms is noise on this machine, whatever its ratio)
        if b.wall_s > 0.0 && (r.wall_s - b.wall_s).abs() >= 0.01 {
            let ratio = r.wall_s / b.wall_s;
            if ratio < 0.9 {
                lines.push(format!(
                    "{id}: faster, {:.3} s → {:.3} s (×{ratio:.2})",
                    b.wall_s, r.wall_s
                ));
            } else if ratio > 1.1 {
                lines.push(format!(
                    "{id}: slower, {:.3} s → {:.3} s (×{ratio:.2})",
                    b.wall_s, r.wall_s
                ));
            }
        }
        for (k, v) in r.metrics.iter().filter(|(k, _)| k.ends_with("_rel")) {
            let Some(old) = b.metrics.get(k) else {
                continue;
            };
            if old.max(*v) < 1e-12 {
                continue;
            }
            let change = (v - old) / old.abs().max(1e-300);
            if change < -0.05 {
                lines.push(format!("{id}: more accurate, {k} {old:.3e} → {v:.3e}"));
            } else if change > 0.05 {
                lines.push(format!("{id}: less accurate, {k} {old:.3e} → {v:.3e}"));
            }
        }
        if b.pass && !r.pass {
            lines.push(format!("{id}: now FAILS (passed before)"));
        } else if !b.pass && r.pass {
            lines.push(format!("{id}: now passes (failed before)"));
        }
    }
    if lines.is_empty() {
        lines.push("no change beyond ±10 % in time or ±5 % in error".into());
    }
    lines.insert(0, bitwise(now, before));
    lines
}

/// Whether the metrics of the records both runs have are bit for bit the same (a refactoring
/// must leave them so): the count, and the first differences.
fn bitwise(now: &[Record], before: &[HistoryLine]) -> String {
    let (mut same, mut total, mut records) = (0usize, 0usize, 0usize);
    let mut differ = Vec::new();
    for r in now {
        let Some(b) = before
            .iter()
            .find(|b| b.case == r.case && b.resolution == r.resolution)
        else {
            continue;
        };
        records += 1;
        let keys: std::collections::BTreeSet<&String> =
            r.metrics.keys().chain(b.metrics.keys()).collect();
        for k in keys {
            total += 1;
            match (r.metrics.get(k), b.metrics.get(k)) {
                (Some(v), Some(old)) if v.to_bits() == old.to_bits() => same += 1,
                (v, old) => differ.push(format!(
                    "{}/{} {k}: {} → {}",
                    r.case,
                    r.resolution,
                    old.map_or("none".into(), |x| format!("{x:e}")),
                    v.map_or("none".into(), |x| format!("{x:e}"))
                )),
            }
        }
    }
    if differ.is_empty() {
        format!("bitwise: all {total} metrics of the {records} records both runs have are equal")
    } else {
        let shown = differ.len().min(10);
        format!(
            "bitwise: {same} of {total} metrics of {records} records equal; {} differ: {}{}",
            differ.len(),
            differ[..shown].join("; "),
            if differ.len() > shown { "; …" } else { "" }
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::tests::small_results;

    #[test]
    fn the_comparison_names_what_changed() {
        let (_, mut now) = small_results();
        let before: Vec<HistoryLine> = now
            .iter()
            .map(|r| HistoryLine {
                commit: "abc".into(),
                date: 0,
                case: r.case.clone(),
                resolution: r.resolution.clone(),
                wall_s: r.wall_s,
                metrics: r.metrics.clone(),
                pass: r.pass,
            })
            .collect();
        assert_eq!(
            compare(&now, &before),
            [
                "bitwise: all 6 metrics of the 3 records both runs have are equal",
                "no change beyond ±10 % in time or ±5 % in error"
            ]
        );
        now[0].wall_s = 0.25; // faster
        now[2].wall_s = 0.21; // 10 % slower, but by less than 10 ms: noise
        now[1].metrics.insert("pressure_l2_rel".into(), 0.02); // less accurate
        now[2].pass = false;
        let lines = compare(&now, &before);
        assert!(
            lines.iter().any(|l| l.starts_with("seep/coarse: faster")),
            "{lines:?}"
        );
        assert!(
            lines
                .iter()
                .any(|l| l.starts_with("seep/fine: less accurate, pressure_l2_rel"))
        );
        assert!(
            lines
                .iter()
                .any(|l| l == "joint/one: now FAILS (passed before)")
        );
        // the round-off-level metric is left out of the accuracy lines, not of the bitwise one
        assert!(!lines[1..].iter().any(|l| l.contains("mass_rel")));
        assert!(lines[0].starts_with("bitwise: 5 of 6 metrics of 3 records equal; 1 differ: seep/fine pressure_l2_rel: 1e-2 → 2e-2"), "{}", lines[0]);
    }

    #[test]
    fn a_results_file_reads_back_to_the_same_bits() {
        // a value serde_json's fast float parser reads one unit in the last place off, without
        // its correctly rounded mode (`float_roundtrip`): the bitwise comparison must not see a
        // difference that is only the parser's
        let (_, mut records) = small_results();
        let v = 1.157_832_671_601_601_9e7;
        records[0].metrics.insert("breakdown_pressure".into(), v);
        let dir = std::env::temp_dir().join(format!("hfdem-bits-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("r.json");
        std::fs::write(&f, serde_json::to_string(&records).unwrap()).unwrap();
        let b = baseline(f.to_str().unwrap(), &dir.join("h.jsonl")).unwrap();
        assert_eq!(b[0].metrics["breakdown_pressure"].to_bits(), v.to_bits());
        assert!(compare(&records, &b)[0].starts_with("bitwise: all"));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_baseline_is_found_by_commit_in_the_history_or_read_from_a_results_file() {
        let dir = std::env::temp_dir().join(format!("hfdem-history-test-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let (_, records) = small_results();
        append_history(&dir, "1111aaaa", &records).unwrap();
        let mut later = records.clone();
        later[0].wall_s = 9.0;
        append_history(&dir, "2222bbbb", &later).unwrap();
        let h = dir.join("history.jsonl");
        let b = baseline("1111", &h).unwrap();
        assert_eq!(b.len(), 3);
        assert!(b.iter().all(|l| l.commit == "1111aaaa"));
        assert_eq!(
            b.iter().find(|l| l.resolution == "coarse").unwrap().wall_s,
            0.5
        );
        // the whole history: the last run of each case
        let b = baseline(h.to_str().unwrap(), &h).unwrap();
        assert_eq!(
            b.iter().find(|l| l.resolution == "coarse").unwrap().wall_s,
            9.0
        );
        // a results file
        let f = dir.join("old.json");
        std::fs::write(&f, serde_json::to_string(&records).unwrap()).unwrap();
        assert_eq!(baseline(f.to_str().unwrap(), &h).unwrap().len(), 3);
        let e = baseline("9999", &h).unwrap_err().to_string();
        assert!(
            e.contains("no run of a commit starting with \"9999\""),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
