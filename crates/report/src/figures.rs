//! Which figures a run gets, from what its folder holds: each is drawn only when its data are
//! there (a dry run has no pressure plot, a run without joints no break map).

use hfdem_io::Values;

use crate::charts::{self, Line, Marker};
use crate::data::{RunData, column};

/// One figure of the report.
#[derive(Clone, Debug)]
pub struct Figure {
    /// File stem of its PNG (`report/NAME.png`).
    pub name: &'static str,
    pub title: String,
    /// What it shows and how to read it.
    pub caption: String,
    pub svg: String,
}

/// A figure of the data, `None` when they do not have what it draws, or the plot's error.
type Maker = fn(&RunData) -> Option<Result<Figure, String>>;

/// A break event: time, centroid, dissipated energy, mode (0 I, 1 II, 2 mixed).
type Event = (f64, [f64; 3], f64, u8);

fn finite_any(v: &[f64], f: impl Fn(f64) -> bool) -> bool {
    v.iter().any(|&x| x.is_finite() && f(x))
}

/// Every figure the data allow, in the page's order, and the errors of those that failed.
pub fn figures(d: &RunData) -> (Vec<Figure>, Vec<String>) {
    let makers: [Maker; 10] = [
        pressure,
        volumes,
        areas,
        extents,
        event_map,
        crack_map,
        event_count,
        energy,
        fluid_balance,
        profile,
    ];
    let (mut out, mut errors) = (Vec::new(), Vec::new());
    for m in makers {
        match m(d) {
            Some(Ok(f)) => out.push(f),
            Some(Err(e)) => errors.push(e),
            None => {}
        }
    }
    (out, errors)
}

fn time(d: &RunData) -> Option<Vec<f64>> {
    column(&d.series, "time").filter(|t| !t.is_empty())
}

fn pressure(d: &RunData) -> Option<Result<Figure, String>> {
    let t = time(d)?;
    let s = d.series.as_ref()?;
    let mut lines = Vec::new();
    for name in s
        .header
        .iter()
        .filter(|h| h.starts_with("injection_pressure"))
    {
        if name == "injection_pressure_mean" {
            continue;
        }
        let p = s.numbers(name)?;
        if finite_any(&p, |_| true) {
            let label = match name.strip_prefix("injection_pressure_") {
                Some(k) => format!("injection {k}"),
                None => "injection 1".into(),
            };
            lines.push(Line::new(label, &t, &p, 1e-6));
        }
    }
    if lines.is_empty() {
        return None;
    }
    Some(
        charts::lines(
            "Injection pressure",
            "time (s)",
            "fluid pressure (MPa)",
            &lines,
            false,
        )
        .map(|svg| Figure {
            name: "pressure",
            title: "Injection pressure against time".into(),
            caption: "The fluid pressure in the fracture network at each injection point (series.csv: injection_pressure, injection_pressure_K). Breakdown is its peak; propagation its decline or plateau; a shut-in its fall.".into(),
            svg,
        }),
    )
}

fn volumes(d: &RunData) -> Option<Result<Figure, String>> {
    let t = time(d)?;
    let inj = column(&d.series, "injected_volume")?;
    if !finite_any(&inj, |v| v > 0.0) {
        return None;
    }
    let mut lines = vec![Line::new("injected", &t, &inj, 1.0)];
    for (col, name) in [
        ("fracture_volume", "in the fractures"),
        ("leakoff_volume", "leaked off to the rock"),
    ] {
        if let Some(v) = column(&d.series, col) {
            lines.push(Line::new(name, &t, &v, 1.0));
        }
    }
    Some(
        charts::lines("Fluid volumes", "time (s)", "volume (m³)", &lines, false).map(|svg| Figure {
            name: "volumes",
            title: "Injected, fracture and leaked-off volumes".into(),
            caption: "Injected volume against what the fracture network holds and what leaked off into the rock matrix; the fracture volume also holds what the pre-existing fractures held at the start, and the fluid's compression makes up the rest.".into(),
            svg,
        }),
    )
}

fn areas(d: &RunData) -> Option<Result<Figure, String>> {
    let t = time(d)?;
    let mut lines = Vec::new();
    for (col, name) in [
        ("broken_area", "broken"),
        ("softened_area", "softened (process zone included)"),
        ("wetted_area", "wetted by the fluid"),
    ] {
        if let Some(v) = column(&d.series, col).filter(|v| finite_any(v, |x| x > 0.0)) {
            lines.push(Line::new(name, &t, &v, 1.0));
        }
    }
    if lines.is_empty() {
        return None;
    }
    Some(
        charts::lines("Fracture area", "time (s)", "area (m²)", &lines, false).map(|svg| Figure {
            name: "areas",
            title: "Broken, softened and wetted area against time".into(),
            caption: "The joints' area broken, softened (damaged at one point at least) and wetted, one side of each joint counted (series.csv).".into(),
            svg,
        }),
    )
}

/// The break events, in file order.
fn events(d: &RunData) -> Option<Vec<Event>> {
    let e = d.events.as_ref()?;
    let (t, x, y, z, en) = (
        e.numbers("time")?,
        e.numbers("x")?,
        e.numbers("y")?,
        e.numbers("z")?,
        e.numbers("energy")?,
    );
    let mode = e.texts("mode")?;
    let out: Vec<_> = (0..t.len())
        .map(|k| {
            let m = match mode[k].as_str() {
                "II" => 1,
                "mixed" => 2,
                _ => 0,
            };
            (t[k], [x[k], y[k], z[k]], en[k], m)
        })
        .filter(|e| e.0.is_finite() && e.1.iter().all(|v| v.is_finite()))
        .collect();
    (!out.is_empty()).then_some(out)
}

fn extents(d: &RunData) -> Option<Result<Figure, String>> {
    let mut ev = events(d)?;
    ev.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    let mut lines: Vec<Line> = ["along x", "along y", "along z"]
        .iter()
        .map(|n| Line {
            name: n.to_string(),
            points: Vec::new(),
        })
        .collect();
    for (t, p, _, _) in &ev {
        for a in 0..3 {
            lo[a] = lo[a].min(p[a]);
            hi[a] = hi[a].max(p[a]);
            lines[a].points.push((*t, hi[a] - lo[a]));
        }
    }
    Some(
        charts::lines("Extent of the broken joints", "time (s)", "extent (m)", &lines, false).map(
            |svg| Figure {
                name: "extents",
                title: "Extent of the fracture grown in the run".into(),
                caption: "The span, along each axis, of the centroids of the joints broken so far (events.csv; the pre-existing fractures are not counted). A planar fracture spans two axes and stays thin along the third.".into(),
                svg,
            },
        ),
    )
}

/// The box the map projections span: the crack surfaces' if there are any, else the events'.
fn bounds(d: &RunData, ev: &[Event]) -> ([f64; 3], [f64; 3]) {
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    let mut add = |p: &[f64; 3]| {
        for a in 0..3 {
            if p[a].is_finite() {
                lo[a] = lo[a].min(p[a]);
                hi[a] = hi[a].max(p[a]);
            }
        }
    };
    match &d.cracks {
        Some((_, g)) if !g.points.is_empty() => g.points.iter().for_each(&mut add),
        _ => ev.iter().for_each(|e| add(&e.1)),
    }
    for a in 0..3 {
        if !lo[a].is_finite() {
            (lo[a], hi[a]) = (-1.0, 1.0);
        }
    }
    (lo, hi)
}

fn event_map(d: &RunData) -> Option<Result<Figure, String>> {
    let ev = events(d)?;
    let (t0, t1) = ev
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), e| {
            (a.min(e.0), b.max(e.0))
        });
    let emax = ev
        .iter()
        .map(|e| e.2)
        .filter(|e| e.is_finite())
        .fold(0.0f64, f64::max);
    let markers: Vec<Marker> = ev
        .iter()
        .map(|e| Marker {
            at: e.1,
            colour: if t1 > t0 { (e.0 - t0) / (t1 - t0) } else { 1.0 },
            radius: if emax > 0.0 && e.2.is_finite() {
                2 + (3.0 * (e.2.max(0.0) / emax).sqrt()).round() as i32
            } else {
                3
            },
            shape: e.3,
        })
        .collect();
    let (lo, hi) = bounds(d, &ev);
    let count = |m: u8| ev.iter().filter(|e| e.3 == m).count();
    Some(
        charts::scatter3("Break events (acoustic-emission map)", &markers, lo, hi).map(|svg| {
            Figure {
                name: "events",
                title: "Where and when the rock broke".into(),
                caption: format!(
                    "Each joint's break at its centroid, in plan (x–y) and two elevations (x–z, y–z). Colour: time, from {t0:.4e} s (dark blue) to {t1:.4e} s (yellow); size: the energy the joint dissipated (largest {emax:.3e} J); circle mode I ({}), triangle mode II ({}), cross mixed ({}).",
                    count(0),
                    count(1),
                    count(2)
                ),
                svg,
            }
        }),
    )
}

fn event_count(d: &RunData) -> Option<Result<Figure, String>> {
    let mut ev = events(d)?;
    ev.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut lines = vec![Line {
        name: "all".into(),
        points: Vec::new(),
    }];
    let mut counts = [0usize; 4];
    let names = ["mode I", "mode II", "mixed"];
    let mut per: Vec<Line> = names
        .iter()
        .map(|n| Line {
            name: n.to_string(),
            points: Vec::new(),
        })
        .collect();
    for (t, _, _, m) in &ev {
        counts[3] += 1;
        lines[0].points.push((*t, counts[3] as f64));
        let m = *m as usize;
        counts[m] += 1;
        per[m].points.push((*t, counts[m] as f64));
    }
    let end = time(d).and_then(|t| t.last().copied());
    for l in lines.iter_mut().chain(per.iter_mut()) {
        if let (Some(&(_, n)), Some(e)) = (l.points.last(), end) {
            l.points.push((e, n));
        }
    }
    // by mode only where more than one mode broke (else the line is the total's)
    let modes: Vec<Line> = per.into_iter().filter(|l| !l.points.is_empty()).collect();
    if modes.len() > 1 {
        lines.extend(modes);
    } else if let Some(m) = modes.first() {
        lines[0].name = format!("all ({})", m.name);
    }
    Some(
        charts::lines(
            "Break events",
            "time (s)",
            "joints broken in the run",
            &lines,
            false,
        )
        .map(|svg| Figure {
            name: "event-count",
            title: "Break events against time".into(),
            caption: "The number of joints broken so far, all and by mode (events.csv).".into(),
            svg,
        }),
    )
}

fn floats(a: Option<&hfdem_io::DataArray>) -> Option<&[f64]> {
    match &a?.values {
        Values::F64(v) => Some(v),
        Values::I32(_) => None,
    }
}

fn crack_map(d: &RunData) -> Option<Result<Figure, String>> {
    let (t, g) = d.cracks.as_ref()?;
    let tris = g.cells::<3>()?;
    let broken: Vec<bool> = match &g.array("broken")?.values {
        Values::I32(v) => v.iter().map(|&b| b != 0).collect(),
        Values::F64(v) => v.iter().map(|&b| b != 0.0).collect(),
    };
    let disp = floats(g.array("displacement")).filter(|u| u.len() == 3 * g.points.len());
    let at = |i: u32| {
        let p = g.points[i as usize];
        match disp {
            Some(u) => std::array::from_fn(|a| p[a] + u[3 * i as usize + a]),
            None => p,
        }
    };
    let pressure = floats(g.array("fluid_pressure"))
        .filter(|p| p.len() == g.points.len() && p.iter().any(|&v| v != 0.0));
    let mut faces: Vec<([[f64; 3]; 3], f64)> = Vec::new();
    for (c, tri) in tris.iter().enumerate() {
        if !broken.get(c).copied().unwrap_or(false) {
            continue;
        }
        let value = match pressure {
            Some(p) => tri.iter().map(|&i| p[i as usize]).sum::<f64>() / 3.0,
            None => 1.0,
        };
        faces.push((tri.map(at), value));
    }
    if faces.is_empty() {
        return None;
    }
    let (lo, hi) = faces
        .iter()
        .map(|f| f.1)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    for f in &mut faces {
        f.1 = if hi > lo { (f.1 - lo) / (hi - lo) } else { 1.0 };
    }
    // the highest pressure drawn last, on top
    faces.sort_by(|a, b| a.1.total_cmp(&b.1));
    let (blo, bhi) = bounds(d, &[]);
    let colour = match pressure {
        Some(_) => format!(
            "coloured by the fluid pressure, from {:.3} MPa (dark blue) to {:.3} MPa (yellow)",
            lo / 1e6,
            hi / 1e6
        ),
        None => "(no fluid pressure in the snapshot)".into(),
    };
    Some(
        charts::triangles3(&format!("Broken faces at t = {t:.4e} s"), &faces, blo, bhi).map(|svg| {
            Figure {
                name: "cracks",
                title: "The fracture at the last snapshot".into(),
                caption: format!(
                    "The broken joint faces of the last crack snapshot ({} joints, one triangle each) in their deformed position, in plan and two elevations, {colour}; the window spans the jointed region. Open run.pvd in ParaView for the 3D view.",
                    faces.len()
                ),
                svg,
            }
        }),
    )
}

fn energy(d: &RunData) -> Option<Result<Figure, String>> {
    let t = time(d)?;
    let get = |c: &str| column(&d.series, c);
    let (w, u, k, dd, j) = (
        get("external_work")?,
        get("strain_energy")?,
        get("kinetic_energy")?,
        get("damping_dissipation")?,
        get("joint_work")?,
    );
    // (a folder of an older run has no prestress column: its account had no such term)
    let u0 = get("prestress_energy").unwrap_or_else(|| vec![0.0; t.len()]);
    let wf = get("fluid_work").unwrap_or_else(|| vec![0.0; t.len()]);
    let wp = get("pore_fluid_work").unwrap_or_else(|| vec![0.0; t.len()]);
    let wc = get("contact_work").unwrap_or_else(|| vec![0.0; t.len()]);
    let residual: Vec<f64> = (0..t.len())
        .map(|i| w[i] + wf[i] + wp[i] + wc[i] - (u[i] + u0[i] + k[i] + dd[i] + j[i]))
        .collect();
    let mut lines = vec![
        Line::new("external work W", &t, &w, 1.0),
        Line::new("strain energy U", &t, &u, 1.0),
        Line::new("prestress S₀:E", &t, &u0, 1.0),
        Line::new("kinetic energy K", &t, &k, 1.0),
        Line::new("damped D", &t, &dd, 1.0),
        Line::new("joints' work", &t, &j, 1.0),
        Line::new(
            "W + W_f + W_p + W_c − (U + S₀:E + K + D + joints)",
            &t,
            &residual,
            1.0,
        ),
    ];
    // the works a scene has, after the loads'
    for (name, x) in [
        ("contact's work W_c", &wc),
        ("pore fluid's work W_p", &wp),
        ("fluid's work W_f", &wf),
    ] {
        if x.iter().any(|&v| v != 0.0) {
            lines.insert(1, Line::new(name, &t, x, 1.0));
        }
    }
    Some(
        charts::lines("Energy account", "time (s)", "energy (J)", &lines, false).map(|svg| Figure {
            name: "energy",
            title: "The energy account".into(),
            caption: "The work done on the solid — by the external loads, the fracture fluid on the crack faces, the pore fluid (Biot) and contact (negative: its springs hold and its friction takes what it does) — against what the solid holds (strain ½E:C:E, the in-situ prestress's S₀:E, kinetic), what damping took and what the joints took since the start (elastic, softening, friction). The last line is the account's residual: the time step's error where nothing is missing (tests/energy.rs: 1e-3 and 3e-5 of the largest term, halving with the step).".into(),
            svg,
        }),
    )
}

fn fluid_balance(d: &RunData) -> Option<Result<Figure, String>> {
    let t = time(d)?;
    let mut lines = Vec::new();
    for (c, name) in [
        (
            "total_balance_rel",
            "the whole model (fractures and matrix)",
        ),
        ("fluid_balance_rel", "the rock matrix"),
    ] {
        if let Some(v) = column(&d.series, c).filter(|v| finite_any(v, |x| x != 0.0)) {
            lines.push(Line::new(name, &t, &v, 1.0));
        }
    }
    if lines.is_empty() {
        return None;
    }
    Some(
        charts::lines("Fluid mass balance", "time (s)", "|relative error|", &lines, true).map(
            |svg| Figure {
                name: "fluid-balance",
                title: "The fluid balance".into(),
                caption: "The relative error of the fluid mass balance (stored against injected, exchanged and released; series.csv). Round-off is 1e-12 and below; a balance that grows says fluid is made or lost.".into(),
                svg,
            },
        ),
    )
}

fn profile(d: &RunData) -> Option<Result<Figure, String>> {
    let s = d.record.as_ref()?.summary.as_ref()?;
    if s.profile.is_empty() {
        return None;
    }
    let items: Vec<(String, f64)> = s.profile.clone();
    let total: f64 = items.iter().map(|i| i.1).sum();
    Some(
        charts::bars("Where the step's time went", "wall time (s)", &items).map(|svg| Figure {
            name: "profile",
            title: "The step's profile by module".into(),
            caption: format!(
                "Wall time in each module over {} steps ({total:.2} s of {:.2} s in the steps; the rest is output and set-up).",
                s.steps, s.wall_s
            ),
            svg,
        }),
    )
}
