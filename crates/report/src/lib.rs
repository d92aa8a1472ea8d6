//! # hfdem-report — the run report
//!
//! This crate owns the report of one run: from what its output folder holds (`run.json`,
//! `series.csv`, `events.csv`, `run.pvd` and the last crack snapshot, read through
//! `hfdem-io`'s readers) it draws the figures an engineer reads a hydraulic-fracturing run by —
//! the injection pressure, the fluid volumes, the fracture's area and extent, the break events as
//! a map and a count, the fracture at the end, the energy and fluid balances, the step's profile —
//! and writes them as one self-contained page, `report.html`, and as PNG files, `report/*.png`.
//!
//! It works on what there is: a run killed or stopped unstable gets the figures its files allow
//! and a list of what was missing or cut short; only a folder with nothing of a run in it is an
//! error. It knows nothing of the physics or the model: it reads files.
//!
//! ```no_run
//! let r = hfdem_report::write_report("out".as_ref(), &hfdem_report::Options::default()).unwrap();
//! println!("{} ({} figures)", r.html.display(), r.figures.len());
//! ```

use std::path::{Path, PathBuf};

pub mod charts;
pub mod data;
pub mod figures;
mod html;
pub mod png;

pub use data::RunData;
pub use figures::Figure;

/// Errors of the report: a folder with no run in it, or a file that cannot be written.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    #[error(
        "{0} holds no hfdem run (none of run.json, series.csv, events.csv, run.pvd): give the output folder of `hfdem run`"
    )]
    NoRun(PathBuf),
    #[error(transparent)]
    Write(#[from] hfdem_io::IoError),
}

/// What to write besides the page.
#[derive(Clone, Copy, Debug)]
pub struct Options {
    /// PNG files of the figures (`report/NAME.png`).
    pub png: bool,
    /// Their scale over the SVG's pixel size.
    pub png_scale: f32,
}

impl Default for Options {
    fn default() -> Options {
        Options {
            png: true,
            png_scale: 1.5,
        }
    }
}

/// What was written.
#[derive(Clone, Debug)]
pub struct Report {
    pub html: PathBuf,
    pub pngs: Vec<PathBuf>,
    /// The figures' names, in the page's order.
    pub figures: Vec<String>,
    /// What could not be read or drawn (also listed on the page).
    pub problems: Vec<String>,
}

/// Reads the run in `dir` and writes `dir/report.html` (and `dir/report/*.png`).
pub fn write_report(dir: &Path, opts: &Options) -> Result<Report, ReportError> {
    let data = RunData::load(dir);
    if data.is_empty() {
        return Err(ReportError::NoRun(dir.to_path_buf()));
    }
    let (figs, mut errors) = figures::figures(&data);
    let mut pngs = Vec::new();
    if opts.png {
        let sub = dir.join("report");
        hfdem_io::ensure_writable_dir(&sub)?;
        if !png::has_fonts() {
            errors.push(
                "no system fonts: the PNG figures have no text (the page's SVG figures do)".into(),
            );
        }
        for f in &figs {
            match png::svg_to_png(&f.svg, opts.png_scale) {
                Ok(bytes) => {
                    let p = sub.join(format!("{}.png", f.name));
                    hfdem_io::write_atomic(&p, &bytes)?;
                    pngs.push(p);
                }
                Err(e) => errors.push(format!("{}.png: {e}", f.name)),
            }
        }
    }
    let html = dir.join("report.html");
    hfdem_io::write_atomic(&html, html::page(&data, &figs, &errors).as_bytes())?;
    let mut problems = data.problems.clone();
    problems.extend(errors);
    Ok(Report {
        html,
        pngs,
        figures: figs.iter().map(|f| f.name.to_string()).collect(),
        problems,
    })
}
