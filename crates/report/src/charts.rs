//! The kinds of chart the report draws, each to an SVG string (plotters): lines against time,
//! scatter maps in three projections, filled triangles in three projections, horizontal bars.
//! They know nothing of runs: `figures` hands them numbers.

use plotters::coord::Shift;
use plotters::prelude::*;

/// Plot errors as text (plotters' error type is generic over the backend).
pub(crate) fn err(e: impl std::fmt::Display) -> String {
    format!("plot: {e}")
}

/// The range of finite values, padded by 5 %; (0, 1) when there are none.
pub fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = if hi > lo {
        0.05 * (hi - lo)
    } else if lo != 0.0 {
        0.05 * lo.abs()
    } else {
        0.05
    };
    (lo - pad, hi + pad)
}

/// A tick label: plain for moderate values, scientific for large or small ones; zero for a
/// value that is round-off against the axis's `span`.
pub fn tick(v: f64, span: f64) -> String {
    let a = v.abs();
    if a < 1e-300 || a < 1e-9 * span.abs() {
        "0".into()
    } else if !(1e-2..1e4).contains(&a) {
        format!("{v:.2e}")
    } else {
        format!("{}", (v * 1e3).round() / 1e3)
    }
}

/// The colour of a value in [0, 1] on a perceptual scale from dark blue through green to yellow
/// (anchors of the viridis map).
pub(crate) fn scale(t: f64) -> RGBColor {
    const ANCHORS: [(u8, u8, u8); 5] = [
        (68, 1, 84),
        (59, 82, 139),
        (33, 145, 140),
        (94, 201, 98),
        (253, 231, 37),
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * (ANCHORS.len() - 1) as f64;
    let k = (x.floor() as usize).min(ANCHORS.len() - 2);
    let f = x - k as f64;
    let (a, b) = (ANCHORS[k], ANCHORS[k + 1]);
    let mix = |p: u8, q: u8| (p as f64 + f * (q as f64 - p as f64)).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Distinct line colours (eight: the energy account's lines, its residual last in black).
pub(crate) const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
    RGBColor(127, 127, 127),
    RGBColor(0, 0, 0),
];

/// A named line of (x, y) points.
pub(crate) struct Line {
    pub name: String,
    pub points: Vec<(f64, f64)>,
}

impl Line {
    /// A line from two columns, dropping the points where either is not finite.
    pub(crate) fn new(name: impl Into<String>, x: &[f64], y: &[f64], y_scale: f64) -> Line {
        Line {
            name: name.into(),
            points: x
                .iter()
                .zip(y)
                .map(|(&a, &b)| (a, b * y_scale))
                .filter(|p| p.0.is_finite() && p.1.is_finite())
                .collect(),
        }
    }
}

/// Lines against a common x axis; `log_y` draws |y| on a log scale (zeros left out).
pub(crate) fn lines(
    title: &str,
    x_desc: &str,
    y_desc: &str,
    lines: &[Line],
    log_y: bool,
) -> Result<String, String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (620, 380)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let (x0, x1) = range(lines.iter().flat_map(|l| l.points.iter().map(|p| p.0)));
        let mut builder = ChartBuilder::on(&root);
        builder
            .caption(title, ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(42)
            .y_label_area_size(78);
        if log_y {
            let pos = lines
                .iter()
                .flat_map(|l| l.points.iter().map(|p| p.1.abs()))
                .filter(|v| *v > 0.0 && v.is_finite());
            let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
            for v in pos {
                lo = lo.min(v);
                hi = hi.max(v);
            }
            if !lo.is_finite() {
                (lo, hi) = (1e-16, 1.0);
            }
            let (lo, hi) = (
                10f64.powf(lo.log10().floor()),
                10f64.powf(hi.log10().ceil().max(lo.log10().floor() + 1.0)),
            );
            let mut chart = builder
                .build_cartesian_2d(x0..x1, (lo..hi).log_scale())
                .map_err(err)?;
            chart
                .configure_mesh()
                .x_desc(x_desc)
                .y_desc(y_desc)
                .x_label_formatter(&|v| tick(*v, x1 - x0))
                .y_label_formatter(&|v| format!("{v:.0e}"))
                .draw()
                .map_err(err)?;
            for (i, l) in lines.iter().enumerate() {
                let c = PALETTE[i % PALETTE.len()];
                let pts: Vec<(f64, f64)> = l
                    .points
                    .iter()
                    .map(|p| (p.0, p.1.abs()))
                    .filter(|p| p.1 > 0.0)
                    .collect();
                chart
                    .draw_series(LineSeries::new(pts, c.stroke_width(2)))
                    .map_err(err)?
                    .label(l.name.as_str())
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(3))
                    });
            }
            draw_legend(&mut chart)?;
        } else {
            let (y0, y1) = range(lines.iter().flat_map(|l| l.points.iter().map(|p| p.1)));
            let mut chart = builder.build_cartesian_2d(x0..x1, y0..y1).map_err(err)?;
            chart
                .configure_mesh()
                .x_desc(x_desc)
                .y_desc(y_desc)
                .x_label_formatter(&|v| tick(*v, x1 - x0))
                .y_label_formatter(&|v| tick(*v, y1 - y0))
                .draw()
                .map_err(err)?;
            for (i, l) in lines.iter().enumerate() {
                let c = PALETTE[i % PALETTE.len()];
                chart
                    .draw_series(LineSeries::new(l.points.iter().copied(), c.stroke_width(2)))
                    .map_err(err)?
                    .label(l.name.as_str())
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(3))
                    });
            }
            draw_legend(&mut chart)?;
        }
        root.present().map_err(err)?;
    }
    Ok(svg)
}

fn draw_legend<'a, X, Y>(
    chart: &mut ChartContext<'a, SVGBackend<'a>, Cartesian2d<X, Y>>,
) -> Result<(), String>
where
    X: plotters::coord::ranged1d::Ranged,
    Y: plotters::coord::ranged1d::Ranged,
{
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 12))
        .position(SeriesLabelPosition::UpperLeft)
        .draw()
        .map_err(err)
}

/// The three projections of a 3D point set (x–y, x–z, y–z): the coordinates on each panel's axes.
const PROJECTIONS: [(usize, usize); 3] = [(0, 1), (0, 2), (1, 2)];
const AXES: [&str; 3] = ["x (m)", "y (m)", "z (m)"];

/// One projection panel's chart.
type Panel<'a> = ChartContext<
    'a,
    SVGBackend<'a>,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// Splits a drawing into the three projection panels, each with equal axes spanning `lo..hi`.
fn panels<'a>(
    root: &DrawingArea<SVGBackend<'a>, Shift>,
    lo: [f64; 3],
    hi: [f64; 3],
    mut draw: impl FnMut(&mut Panel<'a>, usize, usize) -> Result<(), String>,
) -> Result<(), String> {
    let areas = root.split_evenly((1, 3));
    for (area, &(a, b)) in areas.iter().zip(&PROJECTIONS) {
        // a square window over the larger of the two extents, so the shapes are not stretched
        let span = (hi[a] - lo[a]).max(hi[b] - lo[b]).max(1e-12) * 1.08;
        let (ca, cb) = ((lo[a] + hi[a]) / 2.0, (lo[b] + hi[b]) / 2.0);
        let mut chart = ChartBuilder::on(area)
            .margin(8)
            .x_label_area_size(36)
            .y_label_area_size(56)
            .build_cartesian_2d(
                ca - span / 2.0..ca + span / 2.0,
                cb - span / 2.0..cb + span / 2.0,
            )
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc(AXES[a])
            .y_desc(AXES[b])
            .x_labels(5)
            .y_labels(5)
            .x_label_formatter(&|v| tick(*v, span))
            .y_label_formatter(&|v| tick(*v, span))
            .draw()
            .map_err(err)?;
        draw(&mut chart, a, b)?;
    }
    Ok(())
}

/// One marker of a scatter map.
pub(crate) struct Marker {
    pub at: [f64; 3],
    /// Colour on the scale, in [0, 1].
    pub colour: f64,
    /// Radius in pixels.
    pub radius: i32,
    /// 0 circle, 1 triangle, 2 cross.
    pub shape: u8,
}

/// A titled figure of the three projection panels over the box `lo..hi`, `draw` filling each.
fn projections(
    title: &str,
    lo: [f64; 3],
    hi: [f64; 3],
    draw: impl FnMut(&mut Panel<'_>, usize, usize) -> Result<(), String>,
) -> Result<String, String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1200, 440)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let root = root.titled(title, ("sans-serif", 18)).map_err(err)?;
        panels(&root, lo, hi, draw)?;
        root.present().map_err(err)?;
    }
    Ok(svg)
}

/// Markers in three projections (x–y, x–z, y–z) over the box `lo..hi`.
pub(crate) fn scatter3(
    title: &str,
    markers: &[Marker],
    lo: [f64; 3],
    hi: [f64; 3],
) -> Result<String, String> {
    projections(title, lo, hi, |chart, a, b| {
        for m in markers {
            let p = (m.at[a], m.at[b]);
            let c = scale(m.colour);
            let r = m.radius.max(1);
            match m.shape {
                1 => chart
                    .draw_series(std::iter::once(TriangleMarker::new(p, r + 1, c.filled())))
                    .map(|_| ()),
                2 => chart
                    .draw_series(std::iter::once(Cross::new(p, r + 1, c.stroke_width(2))))
                    .map(|_| ()),
                _ => chart
                    .draw_series(std::iter::once(Circle::new(p, r, c.mix(0.8).filled())))
                    .map(|_| ()),
            }
            .map_err(err)?;
        }
        Ok(())
    })
}

/// Filled triangles in three projections, each coloured on the scale (in [0, 1]); drawn in the
/// order given (the caller sorts them so that the ones to see are drawn last).
pub(crate) fn triangles3(
    title: &str,
    tris: &[([[f64; 3]; 3], f64)],
    lo: [f64; 3],
    hi: [f64; 3],
) -> Result<String, String> {
    projections(title, lo, hi, |chart, a, b| {
        chart
            .draw_series(tris.iter().map(|(t, v)| {
                Polygon::new(
                    t.iter().map(|p| (p[a], p[b])).collect::<Vec<_>>(),
                    scale(*v).filled(),
                )
            }))
            .map_err(err)?;
        // the outlines too: a face seen edge-on has no area, only its edges show
        chart
            .draw_series(tris.iter().map(|(t, v)| {
                let mut ring: Vec<(f64, f64)> = t.iter().map(|p| (p[a], p[b])).collect();
                ring.push(ring[0]);
                PathElement::new(ring, scale(*v).stroke_width(1))
            }))
            .map(|_| ())
            .map_err(err)
    })
}

/// Horizontal bars with their values written beside them.
pub(crate) fn bars(title: &str, x_desc: &str, items: &[(String, f64)]) -> Result<String, String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (620, 120 + 36 * items.len() as u32))
            .into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let max = items.iter().map(|i| i.1).fold(0.0f64, f64::max).max(1e-12);
        let n = items.len();
        let names: Vec<String> = items.iter().map(|i| i.0.clone()).collect();
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(110)
            .build_cartesian_2d(0.0..max * 1.25, -0.5..n as f64 - 0.5)
            .map_err(err)?;
        chart
            .configure_mesh()
            .disable_y_mesh()
            .x_desc(x_desc)
            .y_labels(n.max(1))
            .x_label_formatter(&|v| tick(*v, max))
            .y_label_formatter(&|v| {
                let k = v.round();
                if (v - k).abs() < 1e-6 && k >= 0.0 {
                    names.get(k as usize).cloned().unwrap_or_default()
                } else {
                    String::new()
                }
            })
            .draw()
            .map_err(err)?;
        let total: f64 = items.iter().map(|i| i.1).sum::<f64>().max(1e-300);
        for (k, (_, v)) in items.iter().enumerate() {
            let y = k as f64;
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(0.0, y - 0.35), (*v, y + 0.35)],
                    PALETTE[k % PALETTE.len()].filled(),
                )))
                .map_err(err)?;
            chart
                .draw_series(std::iter::once(Text::new(
                    format!("{} s ({:.0} %)", tick(*v, max), 100.0 * v / total),
                    (*v + max * 0.02, y + 0.15),
                    ("sans-serif", 13),
                )))
                .map_err(err)?;
        }
        root.present().map_err(err)?;
    }
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_colour_scale_runs_from_its_first_anchor_to_its_last() {
        assert_eq!(scale(0.0), RGBColor(68, 1, 84));
        assert_eq!(scale(1.0), RGBColor(253, 231, 37));
        assert_eq!(scale(f64::NAN), RGBColor(68, 1, 84));
        assert_eq!(scale(0.5), RGBColor(33, 145, 140));
    }

    #[test]
    fn ranges_pad_and_survive_empty_or_flat_data() {
        assert_eq!(range([].into_iter()), (0.0, 1.0));
        let (a, b) = range([2.0, 2.0].into_iter());
        assert!(a < 2.0 && b > 2.0);
        let (a, b) = range([0.0, 10.0, f64::NAN].into_iter());
        assert!((a + 0.5).abs() < 1e-12 && (b - 10.5).abs() < 1e-12);
    }
}
