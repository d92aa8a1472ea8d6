//! The verification report: `target/verify/report.md`, `report.html` beside it (opens from the
//! disk, no server) and the plots under `plots/` (SVG, drawn with plotters), made from the
//! result records and the case descriptions. Also the run history (`history.jsonl`, one line per
//! record) and the comparison of a run with an earlier one (`--compare REV-or-FILE`).
//!
//! The plots: error against wall time for every case on one page (log–log, one line per case
//! through its resolutions: the speed-against-error view); the convergence of each case's error
//! metrics against the element size (cases with more than one mesh size); and each solution
//! curve a case records against its closed form (opening profiles, pressure profiles, reaction
//! curves, histories) — drawn in `plots.rs`; and each hydraulic-fracture case's error against
//! wall time beside other codes' figures (`crate::peers`).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};

mod plots;
pub(crate) use plots::{LogLog, plot_log_log};
use plots::{plot_convergence, plot_curve, plot_error_vs_time};

/// A solution curve of one run against its closed form.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct Curve {
    /// What it shows, one line (the plot's title).
    pub name: String,
    pub x_label: String,
    pub y_label: String,
    /// The computed points (x, y).
    pub numeric: Vec<[f64; 2]>,
    /// The closed form at (or through) the same range; empty when there is none.
    pub exact: Vec<[f64; 2]>,
}

/// One case and resolution (docs/design.md §4.1), with the curves it recorded.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Record {
    pub case: String,
    pub resolution: String,
    pub elements: usize,
    /// Mean shortest edge of the tetrahedra (m).
    pub element_size: f64,
    pub joints: usize,
    pub steps: u64,
    pub wall_s: f64,
    pub threads: usize,
    pub metrics: BTreeMap<String, f64>,
    pub tolerance: BTreeMap<String, f64>,
    pub pass: bool,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub curves: Vec<Curve>,
}

/// What the report says about a case besides its records.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct CaseInfo {
    pub name: String,
    /// The problem in one paragraph.
    pub description: String,
    /// The closed form and its source.
    pub closed_form: String,
    /// Notes the harness adds (a metric that must fall with each resolution, and whether it did).
    #[serde(default)]
    pub notes: Vec<String>,
}

/// A hard case's outcome (`--hard`).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct HardRecord {
    pub case: String,
    pub description: String,
    /// `stable`, `refused` (the input was refused with a message), `stopped` (the run stopped
    /// itself with a diagnostic) or `FAILED` (a crash, a hang or a NaN without a diagnostic, or
    /// an outcome other than the expected one).
    pub outcome: String,
    /// The message of a refusal or a stop.
    pub message: String,
    /// Invariants of a stable run (fluid balance, speed against the wave speed, …).
    pub metrics: BTreeMap<String, f64>,
    pub wall_s: f64,
    pub pass: bool,
}

/// The metric a case is judged by on the error-against-time page: of its toleranced relative
/// errors, the one nearest its tolerance at the finest resolution.
pub fn headline_metric(records: &[&Record]) -> Option<String> {
    let last = records.last()?;
    last.tolerance
        .iter()
        .filter(|(k, t)| k.ends_with("_rel") && **t > 0.0 && last.metrics.contains_key(*k))
        .map(|(k, t)| (k.clone(), last.metrics[k] / t))
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(k, _)| k)
}

fn cases_of(records: &[Record]) -> Vec<String> {
    let mut names: Vec<String> = Vec::new();
    for r in records {
        if !names.contains(&r.case) {
            names.push(r.case.clone());
        }
    }
    names
}

fn file_safe(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

fn fmt_metrics(m: &BTreeMap<String, f64>) -> String {
    m.iter()
        .map(|(k, v)| format!("{k} = {v:.3e}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// How a relative error moves as the mesh is refined, over the successive resolutions whose size
/// changes: "falls" (each refinement lowers it by more than 5 %), "flat" (none moves it by more
/// than 5 %), "rises" (the finest is more than 5 % above the coarsest), else "mixed"; `None` with
/// fewer than two sizes or a value at round-off.
pub fn trend(records: &[&Record], metric: &str) -> Option<&'static str> {
    let pairs: Vec<(f64, f64)> = records
        .windows(2)
        .filter(|w| w[0].element_size / w[1].element_size > 1.0 + 1e-9)
        .map(|w| {
            let e = |r: &Record| r.metrics.get(metric).copied().unwrap_or(0.0);
            (e(w[0]), e(w[1]))
        })
        .collect();
    if pairs.is_empty() || pairs.iter().any(|&(a, b)| a <= 1e-9 || b <= 1e-9) {
        return None;
    }
    let (first, last) = (pairs[0].0, pairs[pairs.len() - 1].1);
    Some(if pairs.iter().all(|&(a, b)| b < 0.95 * a) {
        "falls"
    } else if pairs.iter().all(|&(a, b)| (b / a - 1.0).abs() <= 0.05) {
        "flat"
    } else if last > 1.05 * first {
        "rises"
    } else {
        "mixed"
    })
}

/// Observed order of each relative error between successive resolutions:
/// log(e₀/e₁) / log(h₀/h₁), "–" where a value is round-off or the size did not change.
pub fn observed_orders(records: &[&Record]) -> Vec<(String, Vec<String>)> {
    if records.len() < 2 {
        return Vec::new();
    }
    records[0]
        .metrics
        .keys()
        .filter(|k| k.ends_with("_rel"))
        .map(|metric| {
            let orders = records
                .windows(2)
                .map(|w| {
                    let (e0, e1) = (
                        w[0].metrics.get(metric).copied().unwrap_or(0.0),
                        w[1].metrics.get(metric).copied().unwrap_or(0.0),
                    );
                    let ratio = w[0].element_size / w[1].element_size;
                    if e0 > 1e-9 && e1 > 1e-9 && ratio > 1.0 + 1e-9 {
                        format!("{:.2}", (e0 / e1).ln() / ratio.ln())
                    } else {
                        "–".into()
                    }
                })
                .collect();
            (metric.clone(), orders)
        })
        .collect()
}

/// A Markdown table row of `cells` and a last "pass" cell.
fn md_row(cells: &[String], pass: bool) -> String {
    format!(
        "| {} | {} |\n",
        cells
            .iter()
            .map(|c| c.replace('|', "\\|"))
            .collect::<Vec<_>>()
            .join(" | "),
        if pass { "yes" } else { "**NO**" }
    )
}

/// An HTML table row of `cells` (HTML already) and a last "pass" cell.
fn html_row(cells: &[String], pass: bool) -> String {
    let mut row = String::from("<tr>");
    for c in cells {
        row.push_str(&format!("<td>{c}</td>"));
    }
    row.push_str(if pass {
        "<td>yes</td></tr>\n"
    } else {
        "<td class=\"fail\">NO</td></tr>\n"
    });
    row
}

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// The report's two documents, written side by side.
struct Doc {
    md: String,
    html: String,
}

/// Writes `report.md`, `report.html` and `plots/*.svg` into `dir`; returns the plot files.
pub fn write(
    cases: &[CaseInfo],
    records: &[Record],
    hard: &[HardRecord],
    map: &[crate::stability::MapPoint],
    dir: &Path,
) -> Result<Vec<PathBuf>> {
    let plots = dir.join("plots");
    std::fs::create_dir_all(&plots).with_context(|| format!("cannot make {}", plots.display()))?;
    // the plots of an earlier run that this one does not draw again would be stale
    for e in std::fs::read_dir(&plots)?.flatten() {
        if e.path().extension().is_some_and(|x| x == "svg") {
            std::fs::remove_file(e.path())?;
        }
    }
    let mut written = Vec::new();
    let mut doc = Doc {
        md: String::from("# hfdem verification report\n\n"),
        html: String::from(
            "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>hfdem verification report</title>\n<style>body{font-family:sans-serif;max-width:1150px;margin:auto;padding:1em}table{border-collapse:collapse;font-size:13px}td,th{border:1px solid #aaa;padding:3px 6px}img{max-width:100%}.fail{color:#b00;font-weight:bold}</style></head><body>\n<h1>hfdem verification report</h1>\n",
        ),
    };
    summary(&mut doc, records);
    let evt = plots.join("error_vs_time.svg");
    plot_error_vs_time(records, &evt)?;
    written.push(evt);
    doc.md
        .push_str("\n![error against wall time](plots/error_vs_time.svg)\n\n");
    doc.html.push_str("<h2>Speed against error</h2>\n<img src=\"plots/error_vs_time.svg\" alt=\"error against wall time\">\n");
    let peers = crate::peers::read(&crate::peers::file())?;
    for c in cases_of(records) {
        let mine: Vec<&Record> = records.iter().filter(|r| r.case == c).collect();
        case_text(&mut doc, &c, &mine, cases.iter().find(|i| i.name == c));
        let theirs: Vec<&crate::peers::Peer> = peers.iter().filter(|p| p.case == c).collect();
        if !theirs.is_empty() {
            peer_section(&mut doc, &c, &mine, &theirs, &plots, &mut written)?;
        }
        case_plots(&mut doc, &c, &mine, &plots, &mut written)?;
        doc.md.push('\n');
    }
    if !hard.is_empty() {
        hard_table(&mut doc, hard);
    }
    if !map.is_empty() {
        stability_table(&mut doc, map);
    }
    doc.html.push_str("</body></html>\n");
    hfdem::io::write_atomic(dir.join("report.md"), doc.md.as_bytes())?;
    hfdem::io::write_atomic(dir.join("report.html"), doc.html.as_bytes())?;
    Ok(written)
}

/// The summary table: each record's headline error against its tolerance.
fn summary(doc: &mut Doc, records: &[Record]) {
    let Doc { md, html } = doc;
    // the summary table and the speed-against-error page
    md.push_str("| case | resolution | elements | steps | wall (s) | headline error | tolerance | pass |\n|---|---|---|---|---|---|---|---|\n");
    html.push_str("<h2>Summary</h2>\n<table><tr><th>case</th><th>resolution</th><th>elements</th><th>steps</th><th>wall (s)</th><th>headline error</th><th>tolerance</th><th>pass</th></tr>\n");
    for c in cases_of(records) {
        let mine: Vec<&Record> = records.iter().filter(|r| r.case == c).collect();
        let m = headline_metric(&mine);
        for r in &mine {
            let (e, t) = m.as_ref().map_or(("–".into(), "–".into()), |m| {
                (
                    r.metrics
                        .get(m)
                        .map_or("–".into(), |v| format!("{m} = {v:.2e}")),
                    r.tolerance
                        .get(m)
                        .map_or("–".into(), |v| format!("{v:.1e}")),
                )
            });
            let mut cells = [
                r.case.clone(),
                r.resolution.clone(),
                r.elements.to_string(),
                r.steps.to_string(),
                format!("{:.2}", r.wall_s),
                e,
                t,
            ];
            md.push_str(&md_row(&cells, r.pass));
            cells[0] = format!("<a href=\"#{}\">{}</a>", file_safe(&r.case), r.case);
            html.push_str(&html_row(&cells, r.pass));
        }
    }
    html.push_str("</table>\n");
}

/// A case's description, closed form, table of resolutions, observed orders and notes.
fn case_text(doc: &mut Doc, c: &str, mine: &[&Record], info: Option<&CaseInfo>) {
    let Doc { md, html } = doc;
    md.push_str(&format!("## {c}\n\n"));
    html.push_str(&format!("<h2 id=\"{}\">{c}</h2>\n", file_safe(c)));
    if let Some(i) = info {
        md.push_str(&format!(
            "{}\n\nClosed form: {}\n\n",
            i.description, i.closed_form
        ));
        html.push_str(&format!(
            "<p>{}</p>\n<p><b>Closed form:</b> {}</p>\n",
            html_escape(&i.description),
            html_escape(&i.closed_form)
        ));
    }
    md.push_str("| resolution | elements | h (m) | steps | wall (s) | threads | metrics | tolerance | pass |\n|---|---|---|---|---|---|---|---|---|\n");
    html.push_str("<table><tr><th>resolution</th><th>elements</th><th>h (m)</th><th>steps</th><th>wall (s)</th><th>threads</th><th>metrics</th><th>tolerance</th><th>pass</th></tr>\n");
    for r in mine {
        let cells = [
            r.resolution.clone(),
            r.elements.to_string(),
            format!("{:.3e}", r.element_size),
            r.steps.to_string(),
            format!("{:.3}", r.wall_s),
            r.threads.to_string(),
            fmt_metrics(&r.metrics),
            fmt_metrics(&r.tolerance),
        ];
        md.push_str(&md_row(&cells, r.pass));
        html.push_str(&html_row(&cells, r.pass));
    }
    html.push_str("</table>\n");
    let orders = observed_orders(mine);
    if !orders.is_empty() {
        let text = orders
            .iter()
            .map(|(m, o)| match trend(mine, m) {
                Some(t) => format!("{m}: {} ({t})", o.join(", ")),
                None => format!("{m}: {}", o.join(", ")),
            })
            .collect::<Vec<_>>()
            .join("; ");
        md.push_str(&format!(
            "\nObserved order (log of the error ratio over log of the element-size ratio) between successive resolutions: {text}\n"
        ));
        html.push_str(&format!(
            "<p>Observed order between successive resolutions: {}</p>\n",
            html_escape(&text)
        ));
    }
    for n in info.map_or(&[][..], |i| &i.notes[..]) {
        md.push_str(&format!("\n{n}\n"));
        html.push_str(&format!("<p>{}</p>\n", html_escape(n)));
    }
}

/// A case's convergence plot (where the element size varies) and its solution curves.
fn case_plots(
    doc: &mut Doc,
    c: &str,
    mine: &[&Record],
    plots: &Path,
    written: &mut Vec<PathBuf>,
) -> Result<()> {
    let Doc { md, html } = doc;
    let sizes: Vec<f64> = mine.iter().map(|r| r.element_size).collect();
    let varies = sizes.windows(2).any(|w| (w[0] / w[1] - 1.0).abs() > 1e-6);
    if mine.len() > 1 && varies {
        let name = format!("convergence_{}.svg", file_safe(c));
        let path = plots.join(&name);
        plot_convergence(c, mine, &path)?;
        written.push(path);
        md.push_str(&format!("\n![{c} convergence](plots/{name})\n"));
        html.push_str(&format!(
            "<img src=\"plots/{name}\" alt=\"{c} convergence\">\n"
        ));
    }
    for r in mine {
        for (k, curve) in r.curves.iter().enumerate() {
            let name = format!(
                "solution_{}_{}_{k}.svg",
                file_safe(c),
                file_safe(&r.resolution)
            );
            let path = plots.join(&name);
            plot_curve(
                &format!("{c} / {}: {}", r.resolution, curve.name),
                curve,
                &path,
            )?;
            written.push(path);
            md.push_str(&format!(
                "\n![{c} {} {}](plots/{name})\n",
                r.resolution, curve.name
            ));
            html.push_str(&format!(
                "<img src=\"plots/{name}\" alt=\"{c} {}\">\n",
                html_escape(&curve.name)
            ));
        }
    }
    Ok(())
}

/// A case's speed against error beside other codes: the plot (peers with a wall time) and the
/// table of every peer figure with its source.
fn peer_section(
    doc: &mut Doc,
    c: &str,
    mine: &[&Record],
    peers: &[&crate::peers::Peer],
    plots: &Path,
    written: &mut Vec<PathBuf>,
) -> Result<()> {
    let name = format!("peers_{}.svg", file_safe(c));
    let path = plots.join(&name);
    crate::peers::plot(c, mine, peers, &path)?;
    written.push(path);
    let Doc { md, html } = doc;
    md.push_str(&format!(
        "\n![{c} against other codes](plots/{name})\n\n| code | metric | wall (s) | error | source |\n|---|---|---|---|---|\n"
    ));
    html.push_str(&format!(
        "<img src=\"plots/{name}\" alt=\"{c} against other codes\">\n<table><tr><th>code</th><th>metric</th><th>wall (s)</th><th>error</th><th>source</th></tr>\n"
    ));
    for p in peers {
        let wall = p.wall_s.map_or("–".into(), |t| format!("{t:.1}"));
        md.push_str(&format!(
            "| {} | {} | {wall} | {:.2e} | {} |\n",
            p.code, p.metric, p.error, p.source
        ));
        html.push_str(&format!(
            "<tr><td>{}</td><td>{}</td><td>{wall}</td><td>{:.2e}</td><td>{}</td></tr>\n",
            html_escape(&p.code),
            p.metric,
            p.error,
            html_escape(&p.source)
        ));
    }
    html.push_str("</table>\n");
    Ok(())
}

/// The hard cases: each outcome, its message or invariants, and whether it was expected.
fn hard_table(doc: &mut Doc, hard: &[HardRecord]) {
    let Doc { md, html } = doc;
    md.push_str("## Hard cases (`--hard`)\n\nEach runs stably (with its invariants) or is refused or stopped with a message; a crash, a hang or a NaN without a diagnostic fails.\n\n| case | outcome | message / invariants | wall (s) | as expected |\n|---|---|---|---|---|\n");
    html.push_str("<h2>Hard cases</h2>\n<table><tr><th>case</th><th>what</th><th>outcome</th><th>message / invariants</th><th>wall (s)</th><th>as expected</th></tr>\n");
    for h in hard {
        let detail = if h.message.is_empty() {
            fmt_metrics(&h.metrics)
        } else {
            h.message.replace('\n', " ")
        };
        md.push_str(&format!(
            "| {} | {} | {} | {:.2} | {} |\n",
            h.case,
            h.outcome,
            detail.replace('|', "\\|"),
            h.wall_s,
            if h.pass { "yes" } else { "**NO**" }
        ));
        html.push_str(&format!(
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{:.2}</td><td{}>{}</td></tr>\n",
            h.case,
            html_escape(&h.description),
            h.outcome,
            html_escape(&detail),
            h.wall_s,
            if h.pass { "" } else { " class=\"fail\"" },
            if h.pass { "yes" } else { "NO" }
        ));
    }
    html.push_str("</table>\n");
}

/// The stability map: one row per joint penalty and density scaling, one column per time-step
/// factor; each cell the outcome and the energy account's worst residual.
fn stability_table(doc: &mut Doc, map: &[crate::stability::MapPoint]) {
    let Doc { md, html } = doc;
    let mut factors: Vec<f64> = map.iter().map(|p| p.factor).collect();
    factors.sort_by(f64::total_cmp);
    factors.dedup();
    let mut rows: Vec<(f64, f64)> = map.iter().map(|p| (p.penalty, p.mass_scaling)).collect();
    rows.dedup();
    let intro = "A fully jointed 0.6 m block under (5, 5, 3) MPa, its flaw's pressure raised to 8 MPa over the first third of a run as long as 3 000 stable steps (`cargo xtask stability`; xtask/src/stability.rs), watched 30 times: the model's own checks and the energy account (|residual| ≤ 1e-2 of its largest term). Columns: Δt over the stable step the code computes. Up to 1 a scene may ask for it; above 1 the step is set past the scene's refusal, to show where the scheme really fails. A run within the bound that fails would prove the bound wrong.";
    md.push_str(&format!(
        "\n## Stability map\n\n{intro}\n\n| penalty / E | density × |{}\n|---|---|{}\n",
        factors
            .iter()
            .map(|f| format!(" {f} |"))
            .collect::<String>(),
        "---|".repeat(factors.len())
    ));
    html.push_str(&format!(
        "<h2>Stability map</h2>\n<p>{}</p>\n<table><tr><th>penalty / E</th><th>density ×</th>{}</tr>\n",
        html_escape(intro),
        factors.iter().map(|f| format!("<th>{f}</th>")).collect::<String>()
    ));
    for (pen, sc) in rows {
        md.push_str(&format!("| {pen} | {sc:e} |"));
        html.push_str(&format!("<tr><td>{pen}</td><td>{sc:e}</td>"));
        for f in &factors {
            let cell = map
                .iter()
                .find(|p| p.penalty == pen && p.mass_scaling == sc && p.factor == *f)
                .map_or(String::new(), |p| match p.step {
                    Some(s) => format!("unstable (step {s})"),
                    None => format!("{} ({:+.0e})", p.outcome, p.energy_balance_worst),
                });
            let bad = *f <= 1.0 && !cell.starts_with("stable");
            md.push_str(&format!(
                " {} |",
                if bad {
                    format!("**{cell}**")
                } else {
                    cell.clone()
                }
            ));
            html.push_str(&format!(
                "<td{}>{}</td>",
                if bad { " class=\"fail\"" } else { "" },
                html_escape(&cell)
            ));
        }
        md.push('\n');
        html.push_str("</tr>\n");
    }
    html.push_str("</table>\n");
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    fn record(case: &str, res: &str, h: f64, wall: f64, err: f64, curves: Vec<Curve>) -> Record {
        Record {
            case: case.into(),
            resolution: res.into(),
            elements: (1.0 / h.powi(3)) as usize,
            element_size: h,
            joints: 0,
            steps: 100,
            wall_s: wall,
            threads: 2,
            metrics: BTreeMap::from([("pressure_l2_rel".into(), err), ("mass_rel".into(), 1e-14)]),
            tolerance: BTreeMap::from([("pressure_l2_rel".into(), 0.05)]),
            pass: err < 0.05,
            curves,
        }
    }

    #[test]
    fn a_trend_says_falls_flat_rises_or_mixed_over_the_sizes_that_change() {
        let of = |errs: &[(f64, f64)]| {
            let rs: Vec<Record> = errs
                .iter()
                .map(|&(h, e)| record("c", "r", h, 1.0, e, Vec::new()))
                .collect();
            let refs: Vec<&Record> = rs.iter().collect();
            trend(&refs, "pressure_l2_rel")
        };
        assert_eq!(
            of(&[(0.1, 0.08), (0.05, 0.04), (0.025, 0.02)]),
            Some("falls")
        );
        // kgd-k's half-length at its two resolutions: 2.81 % and 2.81 %
        assert_eq!(of(&[(0.012, 0.0281), (0.008, 0.0281)]), Some("flat"));
        // shear-slide: 0.11, 1.31, 1.35 %
        assert_eq!(
            of(&[(0.1, 0.0011), (0.05, 0.0131), (0.025, 0.0135)]),
            Some("rises")
        );
        assert_eq!(
            of(&[(0.1, 0.05), (0.05, 0.02), (0.025, 0.03)]),
            Some("mixed")
        );
        // one size (a mass-scaling variant at the same mesh) or a round-off value: none
        assert_eq!(of(&[(0.1, 0.05), (0.1, 0.04)]), None);
        assert_eq!(of(&[(0.1, 0.05), (0.05, 1e-12)]), None);
    }

    pub(crate) fn small_results() -> (Vec<CaseInfo>, Vec<Record>) {
        let profile = Curve {
            name: "pressure profile at t = 1 s".into(),
            x_label: "z (m)".into(),
            y_label: "p (Pa)".into(),
            numeric: (0..=10)
                .map(|i| [i as f64 * 0.1, (i as f64 * 0.1).powi(2)])
                .collect(),
            exact: (0..=50)
                .map(|i| [i as f64 * 0.02, (i as f64 * 0.02).powi(2)])
                .collect(),
        };
        let records = vec![
            record("seep", "coarse", 0.1, 0.5, 0.04, vec![]),
            record("seep", "fine", 0.05, 2.0, 0.01, vec![profile]),
            record("joint", "one", 0.1, 0.2, 0.002, vec![]),
        ];
        let cases = vec![CaseInfo {
            name: "seep".into(),
            description: "A column <drained> at its top.".into(),
            closed_form: "p = p₀ erfc(z / 2√(ct))".into(),
            notes: vec![],
        }];
        (cases, records)
    }

    #[test]
    fn the_report_draws_every_plot_from_a_small_results_file() {
        let (cases, records) = small_results();
        // through the JSON file, as `cargo xtask report` reads it
        let text = serde_json::to_string(&records).unwrap();
        let records: Vec<Record> = serde_json::from_str(&text).unwrap();
        let dir = std::env::temp_dir().join(format!("hfdem-report-test-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let hard = vec![HardRecord {
            case: "dt-too-large".into(),
            description: "Δt 3× the stable step".into(),
            outcome: "stopped".into(),
            message: "unstable at step 5".into(),
            metrics: BTreeMap::new(),
            wall_s: 0.1,
            pass: true,
        }];
        let plots = write(&cases, &records, &hard, &[], &dir).unwrap();
        let names: Vec<String> = plots
            .iter()
            .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
            .collect();
        // the speed-against-error page, the convergence of the case with two sizes (not of
        // the one-resolution case), the one solution curve
        assert_eq!(
            names,
            [
                "error_vs_time.svg",
                "convergence_seep.svg",
                "solution_seep_fine_0.svg"
            ]
        );
        let html = std::fs::read_to_string(dir.join("report.html")).unwrap();
        let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
        for (p, n) in plots.iter().zip(&names) {
            let svg = std::fs::read_to_string(p).unwrap();
            assert!(svg.starts_with("<svg") && svg.contains("</svg>"), "{n}");
            assert!(html.contains(&format!("plots/{n}")) && md.contains(&format!("plots/{n}")));
        }
        // the convergence plot has the measured line (its legend), the curve plot both series
        let conv = std::fs::read_to_string(&plots[1]).unwrap();
        assert!(conv.contains("pressure_l2_rel"));
        let sol = std::fs::read_to_string(&plots[2]).unwrap();
        assert!(sol.contains("closed form") && sol.contains("hfdem"));
        // descriptions are escaped for the page; the hard case is listed
        assert!(html.contains("&lt;drained&gt;") && html.contains("dt-too-large"));
        assert!(md.contains("| dt-too-large | stopped | unstable at step 5"));
        // the order between the two sizes: log(4) / log(2) = 2
        let seep: Vec<&Record> = records.iter().filter(|r| r.case == "seep").collect();
        let orders = observed_orders(&seep);
        assert!(
            orders
                .iter()
                .any(|(m, o)| m == "pressure_l2_rel" && o == &["2.00"])
        );
        assert_eq!(trend(&seep, "pressure_l2_rel"), Some("falls"));
        assert!(md.contains("pressure_l2_rel: 2.00 (falls)"), "{md}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
