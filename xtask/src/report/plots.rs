//! The report's plots (plotters, SVG): log–log series (error against wall time, against element
//! size) and solution curves against their closed forms.

use std::path::Path;

use anyhow::Result;
use plotters::prelude::*;

use hfdem::report::charts::{range, tick};

use super::{Curve, Record, cases_of, headline_metric};

/// Log-scale bounds of positive values, widened to whole decades.
fn decades(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| *v > 0.0 && v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (1e-3, 1.0);
    }
    let (lo, hi) = (
        10f64.powf(lo.log10().floor()),
        10f64.powf(hi.log10().ceil()),
    );
    if hi > lo {
        (lo, hi)
    } else {
        (lo / 10.0, hi * 10.0)
    }
}

fn plot_err(e: impl std::fmt::Display) -> anyhow::Error {
    anyhow::anyhow!("plot: {e}")
}

/// A log–log plot of named series (points joined by lines), a hue per series.
pub(crate) struct LogLog<'a> {
    pub caption: &'a str,
    pub x_desc: &'a str,
    pub y_desc: &'a str,
    pub size: (u32, u32),
}

pub(crate) fn plot_log_log(
    p: &LogLog,
    series: &[(String, Vec<(f64, f64)>)],
    path: &Path,
) -> Result<()> {
    let (x0, x1) = decades(series.iter().flat_map(|s| s.1.iter().map(|p| p.0)));
    let (y0, y1) = decades(series.iter().flat_map(|s| s.1.iter().map(|p| p.1)));
    let root = SVGBackend::new(path, p.size).into_drawing_area();
    root.fill(&WHITE).map_err(plot_err)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(p.caption, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
        .map_err(plot_err)?;
    chart
        .configure_mesh()
        .x_desc(p.x_desc)
        .y_desc(p.y_desc)
        .x_label_formatter(&|v| format!("{v:.0e}"))
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .draw()
        .map_err(plot_err)?;
    let n = series.len().max(1) as f64;
    for (i, (name, pts)) in series.iter().enumerate() {
        // a hue per series, the lightness alternating so that neighbours differ
        let colour = HSLColor(i as f64 / n, 0.75, if i % 2 == 0 { 0.38 } else { 0.55 });
        chart
            .draw_series(LineSeries::new(
                pts.iter().copied(),
                ShapeStyle::from(&colour).stroke_width(2),
            ))
            .map_err(plot_err)?
            .label(name.as_str())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(3))
            });
        chart
            .draw_series(pts.iter().map(|q| Circle::new(*q, 3, colour.filled())))
            .map_err(plot_err)?;
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 11))
        .position(SeriesLabelPosition::LowerRight)
        .draw()
        .map_err(plot_err)?;
    root.present().map_err(plot_err)?;
    Ok(())
}

/// Error against wall time of every case (log–log): one line per case through its resolutions.
pub(super) fn plot_error_vs_time(records: &[Record], path: &Path) -> Result<()> {
    let series: Vec<(String, Vec<(f64, f64)>)> = cases_of(records)
        .into_iter()
        .filter_map(|c| {
            let mine: Vec<&Record> = records.iter().filter(|r| r.case == c).collect();
            let m = headline_metric(&mine)?;
            let pts: Vec<(f64, f64)> = mine
                .iter()
                .filter_map(|r| {
                    r.metrics
                        .get(&m)
                        .map(|e| (r.wall_s.max(1e-4), e.max(1e-16)))
                })
                .collect();
            Some((format!("{c} ({m})"), pts))
        })
        .collect();
    let p = LogLog {
        caption: "Error against wall time, every case",
        x_desc: "wall time (s)",
        y_desc: "relative error (the case's metric nearest its tolerance)",
        size: (1100, 750),
    };
    plot_log_log(&p, &series, path)
}

/// Each relative error metric of a case against the element size (log–log).
pub(super) fn plot_convergence(case: &str, records: &[&Record], path: &Path) -> Result<()> {
    let series: Vec<(String, Vec<(f64, f64)>)> = records[0]
        .metrics
        .keys()
        .filter(|k| k.ends_with("_rel"))
        .map(|m| {
            let pts = records
                .iter()
                .filter_map(|r| {
                    let e = *r.metrics.get(m)?;
                    (e > 0.0 && r.element_size > 0.0).then_some((r.element_size, e))
                })
                .collect();
            (m.clone(), pts)
        })
        .filter(|s: &(String, Vec<(f64, f64)>)| !s.1.is_empty())
        .collect();
    let caption = format!("{case}: error against element size");
    let p = LogLog {
        caption: &caption,
        x_desc: "mean shortest edge h (m)",
        y_desc: "relative error",
        size: (800, 560),
    };
    plot_log_log(&p, &series, path)
}

/// A computed curve (points) against its closed form (line).
pub(super) fn plot_curve(title: &str, c: &Curve, path: &Path) -> Result<()> {
    let all = || c.numeric.iter().chain(&c.exact);
    let (x0, x1) = range(all().map(|p| p[0]));
    let (y0, y1) = range(all().map(|p| p[1]));
    let root = SVGBackend::new(path, (800, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(plot_err)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(80)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(plot_err)?;
    chart
        .configure_mesh()
        .x_desc(c.x_label.as_str())
        .y_desc(c.y_label.as_str())
        .x_label_formatter(&|v| tick(*v, x1 - x0))
        .y_label_formatter(&|v| tick(*v, y1 - y0))
        .draw()
        .map_err(plot_err)?;
    if !c.exact.is_empty() {
        chart
            .draw_series(LineSeries::new(
                c.exact.iter().map(|p| (p[0], p[1])),
                ShapeStyle::from(&BLACK).stroke_width(2),
            ))
            .map_err(plot_err)?
            .label("closed form")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLACK));
    }
    let colour = RGBColor(214, 39, 40);
    chart
        .draw_series(
            c.numeric
                .iter()
                .map(|p| Circle::new((p[0], p[1]), 3, colour.filled())),
        )
        .map_err(plot_err)?
        .label("hfdem")
        .legend(move |(x, y)| Circle::new((x + 9, y), 3, colour.filled()));
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(plot_err)?;
    root.present().map_err(plot_err)?;
    Ok(())
}
