//! Other codes' figures on hfdem's hydraulic-fracture problems (`cases/reference/peers.ron`, each
//! with its source), drawn beside hfdem's resolutions as users compare codes: error against wall
//! time, per case and metric.

use std::path::Path;

use anyhow::{Context, Result};

use crate::report::{LogLog, Record, plot_log_log};

/// One figure of another code.
#[derive(Clone, Debug, serde::Deserialize)]
pub struct Peer {
    /// The verification case whose problem it solved, and the metric it is compared on.
    pub case: String,
    pub metric: String,
    /// The code and its setting.
    pub code: String,
    /// Its wall time on a machine like this one (s), where measured.
    #[serde(default)]
    pub wall_s: Option<f64>,
    /// Its relative error against the closed form.
    pub error: f64,
    /// Where the figure comes from.
    pub source: String,
}

#[derive(serde::Deserialize)]
struct Peers(Vec<Peer>);

/// The committed file of peer figures.
pub fn file() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../cases/reference/peers.ron")
}

/// Reads the peer figures from `path`.
pub fn read(path: &Path) -> Result<Vec<Peer>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let Peers(all) = crate::verify::case::ron_options()
        .from_str(&text)
        .map_err(|e| anyhow::anyhow!("{}:{}: {}", path.display(), e.span.start, e.code))?;
    Ok(all)
}

/// Error against wall time of case `case`: a line through hfdem's resolutions for each metric
/// the peers report, and each peer figure with a wall time as a point of its own.
pub fn plot(case: &str, mine: &[&Record], peers: &[&Peer], path: &Path) -> Result<()> {
    let mut metrics: Vec<&str> = peers.iter().map(|p| p.metric.as_str()).collect();
    metrics.sort_unstable();
    metrics.dedup();
    let mut series: Vec<(String, Vec<(f64, f64)>)> = metrics
        .iter()
        .map(|&m| {
            let pts = mine
                .iter()
                .filter_map(|r| {
                    let e = *r.metrics.get(m)?;
                    (e > 0.0).then_some((r.wall_s.max(1e-4), e))
                })
                .collect();
            (format!("hfdem {m}"), pts)
        })
        .filter(|s: &(String, Vec<(f64, f64)>)| !s.1.is_empty())
        .collect();
    for p in peers {
        if let Some(t) = p.wall_s {
            series.push((
                format!("{} {}", p.code, p.metric),
                vec![(t, p.error.max(1e-16))],
            ));
        }
    }
    let caption = format!("{case}: error against wall time, hfdem and other codes");
    let p = LogLog {
        caption: &caption,
        x_desc: "wall time (s)",
        y_desc: "relative error",
        size: (900, 620),
    };
    plot_log_log(&p, &series, path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_peer_figures_read_and_name_cases_that_exist() {
        let peers = read(&file()).unwrap();
        assert!(peers.len() >= 10, "{}", peers.len());
        let cases = Path::new(env!("CARGO_MANIFEST_DIR")).join("../cases/verification");
        for p in &peers {
            assert!(
                cases.join(format!("{}.ron", p.case)).exists(),
                "{}: no such case",
                p.case
            );
            assert!(p.metric.ends_with("_rel"), "{}", p.metric);
            assert!(p.error > 0.0 && p.error < 1.0, "{}: {}", p.code, p.error);
            assert!(p.wall_s.is_none_or(|t| t > 0.0), "{}", p.code);
            assert!(!p.source.is_empty(), "{}", p.code);
        }
    }
}
