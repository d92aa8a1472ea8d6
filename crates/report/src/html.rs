//! The page: one self-contained HTML file (inline CSS and SVG, no scripts, nothing fetched), so
//! it opens from a copied folder or a mail attachment as it does from the run's.

use std::fmt::Write as _;

use crate::data::{RunData, column};
use crate::figures::Figure;

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

const STYLE: &str = "body{font-family:sans-serif;max-width:1280px;margin:1.5em auto;padding:0 1em;color:#222}\
h1{font-size:1.5em;margin-bottom:.2em}h2{font-size:1.15em;margin-top:1.6em;border-bottom:1px solid #ccc}\
table{border-collapse:collapse;margin:.5em 0}td,th{padding:.15em .8em;text-align:left;border-bottom:1px solid #eee}\
.status{display:inline-block;padding:.2em .7em;border-radius:.3em;font-weight:bold}\
.ok{background:#d8f0d8}.bad{background:#f6d5d5}.partial{background:#f6ecc8}\
figure{margin:1.2em 0}figcaption{font-size:.9em;color:#444;max-width:1100px}\
.grid{display:flex;flex-wrap:wrap;gap:.5em}.grid figure{flex:0 0 auto}\
li{margin:.2em 0}";

/// A number as the tables show it.
fn num(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if !(1e-3..1e5).contains(&v.abs()) {
        format!("{v:.4e}")
    } else {
        format!("{v:.4}")
    }
}

pub(crate) fn page(d: &RunData, figures: &[Figure], errors: &[String]) -> String {
    let mut h = String::new();
    let scene = d
        .record
        .as_ref()
        .map_or("(unknown scene)", |r| r.scene.as_str());
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>hfdem run: {}</title><style>{STYLE}</style></head><body>\n",
        esc(scene)
    );
    let _ = writeln!(h, "<h1>hfdem run: {}</h1>", esc(scene));
    let ending = d.ending();
    let class = match d.record.as_ref().map(|r| r.status.as_str()) {
        Some("finished") => "ok",
        Some("unstable") => "bad",
        _ => "partial",
    };
    let _ = writeln!(
        h,
        "<p>Output folder <code>{}</code> · <span class=\"status {class}\">{}</span></p>",
        esc(&d.dir.display().to_string()),
        esc(&ending)
    );
    summary_table(&mut h, d);
    let warnings = d.record.as_ref().map_or(&[][..], |r| &r.warnings[..]);
    let notes = d
        .record
        .as_ref()
        .and_then(|r| r.summary.as_ref())
        .map_or(&[][..], |s| &s.notes[..]);
    if !warnings.is_empty() || !notes.is_empty() {
        h.push_str("<h2>Warnings and notes</h2><ul>\n");
        for w in warnings {
            let _ = writeln!(h, "<li><b>warning:</b> {}</li>", esc(w));
        }
        for n in notes {
            let _ = writeln!(h, "<li><b>note:</b> {}</li>", esc(n));
        }
        h.push_str("</ul>\n");
    }
    if !d.problems.is_empty() || !errors.is_empty() {
        h.push_str("<h2>What this report could not read or draw</h2><ul>\n");
        for p in d.problems.iter().chain(errors) {
            let _ = writeln!(h, "<li>{}</li>", esc(p));
        }
        h.push_str("</ul>\n");
    }
    h.push_str("<h2>Figures</h2>\n");
    if figures.is_empty() {
        h.push_str(
            "<p>Nothing to draw: the folder has no series, events or crack snapshot yet.</p>\n",
        );
    }
    h.push_str("<div class=\"grid\">\n");
    for f in figures {
        let svg = strip_xml_declaration(&f.svg);
        let _ = writeln!(
            h,
            "<figure id=\"{}\" style=\"width:{}px\">\n{svg}\n<figcaption><b>{}.</b> {}</figcaption></figure>",
            f.name,
            svg_width(svg),
            esc(&f.title),
            esc(&f.caption)
        );
    }
    h.push_str("</div>\n");
    h.push_str("<p style=\"color:#777;font-size:.85em\">Written by <code>hfdem report</code>; the PNG files of these figures are in <code>report/</code> beside this page.</p>\n</body></html>\n");
    h
}

/// The `width` of an SVG's root element (pixels; 620 when it has none).
fn svg_width(svg: &str) -> u32 {
    svg.split_once("width=\"")
        .and_then(|(_, r)| r.split('"').next())
        .and_then(|w| w.trim_end_matches("px").parse().ok())
        .unwrap_or(620)
}

fn strip_xml_declaration(svg: &str) -> &str {
    match svg.find("<svg") {
        Some(k) => &svg[k..],
        None => svg,
    }
}

fn summary_table(h: &mut String, d: &RunData) {
    let mut rows: Vec<(String, String)> = Vec::new();
    if let Some(r) = &d.record {
        let m = &r.model;
        rows.push((
            "model".into(),
            format!(
                "{} tetrahedra, {} nodes, {} joints ({} broken at the start)",
                m.tetrahedra, m.nodes, m.joints, m.pre_broken
            ),
        ));
        rows.push(("modules".into(), m.modules.join(", ")));
        rows.push((
            "time step".into(),
            format!(
                "Δt = {:.4e} s (stable limit {:.4e} s), {} steps to {:.4e} s{}",
                m.dt,
                m.stable_dt,
                m.steps,
                m.end_time,
                if m.mass_scaling > 1.0 {
                    format!(", density × {:.3e}", m.mass_scaling)
                } else {
                    String::new()
                }
            ),
        ));
        if let Some(s) = &r.summary {
            rows.push((
                "reached".into(),
                format!(
                    "step {} at t = {:.4e} s in {:.2} s wall",
                    s.steps, s.time, s.wall_s
                ),
            ));
            rows.push((
                "joints".into(),
                format!(
                    "{} broken, {} break events",
                    s.broken_joints, s.break_events
                ),
            ));
            rows.push((
                "energy (J)".into(),
                format!(
                    "external work {}, fluid's work {}, pore fluid's work {}, contact's work {}, strain {}, prestress {}, kinetic {}, damped {}, joints {}",
                    num(s.external_work),
                    num(s.fluid_work),
                    num(s.pore_fluid_work),
                    num(s.contact_work),
                    num(s.strain_energy),
                    num(s.prestress_energy),
                    num(s.kinetic_energy),
                    num(s.damping_dissipation),
                    num(s.joint_work)
                ),
            ));
            if let Some(b) = s.fluid_balance_rel {
                rows.push((
                    "fluid balance".into(),
                    format!("conserved to {b:.1e} (relative)"),
                ));
            }
        }
    }
    if let Some(t) = column(&d.series, "time") {
        let last = |c: &str| column(&d.series, c).and_then(|v| v.last().copied());
        rows.push((
            "series".into(),
            format!(
                "{} rows to t = {}",
                t.len(),
                t.last().map_or("-".into(), |v| format!("{v:.4e} s"))
            ),
        ));
        if let (Some(inj), Some(frac), Some(leak)) = (
            last("injected_volume"),
            last("fracture_volume"),
            last("leakoff_volume"),
        ) && inj > 0.0
        {
            rows.push((
                "fluid at the last row".into(),
                format!(
                    "injected {} m³, in the fractures {} m³, leaked off {} m³",
                    num(inj),
                    num(frac),
                    num(leak)
                ),
            ));
        }
    }
    if let Some(p) = &d.pvd {
        rows.push((
            "snapshots".into(),
            format!("{} files in run.pvd", p.entries.len()),
        ));
    }
    h.push_str("<table>\n");
    for (k, v) in rows {
        let _ = writeln!(h, "<tr><th>{}</th><td>{}</td></tr>", esc(&k), esc(&v));
    }
    h.push_str("</table>\n");
}
