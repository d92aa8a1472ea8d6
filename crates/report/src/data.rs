//! A run folder as the report reads it: whatever of its files are there and readable. A run
//! killed or stopped unstable leaves some of them behind, or none yet: each is optional, and
//! what is missing or damaged is said in [`RunData::problems`], not an error.

use std::path::{Path, PathBuf};

use hfdem_io::record::RunRecord;
use hfdem_io::{Csv, Pvd, VtuGrid, read_pvd, read_vtu};

/// What the report draws from.
#[derive(Clone, Debug, Default)]
pub struct RunData {
    pub dir: PathBuf,
    /// `run.json`: the scene, the model, how the run ended.
    pub record: Option<RunRecord>,
    /// `series.csv`.
    pub series: Option<Csv>,
    /// `events.csv` (break events).
    pub events: Option<Csv>,
    /// `run.pvd`: the snapshots.
    pub pvd: Option<Pvd>,
    /// The last crack-surface snapshot that reads, with its time.
    pub cracks: Option<(f64, VtuGrid)>,
    /// What is missing, cut short or unreadable, one sentence each.
    pub problems: Vec<String>,
}

/// A column of a CSV as numbers, when it has it.
pub(crate) fn column(csv: &Option<Csv>, name: &str) -> Option<Vec<f64>> {
    csv.as_ref()?.numbers(name)
}

impl RunData {
    /// Reads what there is of a run in `dir`.
    pub fn load(dir: &Path) -> RunData {
        let mut d = RunData {
            dir: dir.to_path_buf(),
            ..RunData::default()
        };
        d.record = RunRecord::read(dir);
        if d.record.is_none() {
            d.problems.push(if dir.join("run.json").exists() {
                "run.json does not parse: the scene's summary, the warnings and the step's profile are not shown".into()
            } else {
                "no run.json (a run of an older hfdem, or one killed before its first step): the scene's summary, the warnings and the step's profile are not shown".into()
            });
        }
        d.series = d.csv("series.csv");
        d.events = d.csv("events.csv");
        let pvd = dir.join("run.pvd");
        if pvd.exists() {
            match read_pvd(&pvd) {
                Ok(p) => d.pvd = Some(p),
                Err(e) => d.problems.push(e.to_string()),
            }
        }
        if let Some(p) = &d.pvd {
            // the last crack snapshot that reads (a killed run's last may be missing)
            for (t, file, _) in p
                .entries
                .iter()
                .rev()
                .filter(|e| e.1.starts_with("cracks_"))
            {
                match read_vtu(dir.join(file)) {
                    Ok(g) => {
                        d.cracks = Some((*t, g));
                        break;
                    }
                    Err(e) => d
                        .problems
                        .push(format!("{e} (an earlier snapshot is drawn)")),
                }
            }
        }
        d
    }

    fn csv(&mut self, name: &str) -> Option<Csv> {
        let path = self.dir.join(name);
        if !path.exists() {
            return None;
        }
        match Csv::read(&path) {
            Ok(c) => {
                if !c.skipped.is_empty() {
                    self.problems.push(format!(
                        "{name}: {} line(s) cut short or malformed, skipped (first: line {})",
                        c.skipped.len(),
                        c.skipped[0]
                    ));
                }
                Some(c)
            }
            Err(e) => {
                self.problems.push(e.to_string());
                None
            }
        }
    }

    /// Whether the folder holds anything of a run.
    pub fn is_empty(&self) -> bool {
        self.record.is_none()
            && self.series.is_none()
            && self.events.is_none()
            && self.pvd.is_none()
    }

    /// How the run ended, in words: from its record, or guessed from what is there.
    pub fn ending(&self) -> String {
        match &self.record {
            Some(r) => match r.status.as_str() {
                "finished" => "finished".into(),
                "running" => "did not finish (killed, or still running): the figures show it up to its last output".into(),
                "unstable" => format!(
                    "stopped unstable: {}",
                    r.error.as_deref().unwrap_or("(no message)")
                ),
                "stopped" => "stopped before its end (by its caller)".into(),
                other => other.to_string(),
            },
            None => "unknown (no run.json)".into(),
        }
    }
}
