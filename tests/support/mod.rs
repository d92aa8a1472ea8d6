//! Helpers shared by the integration tests.
// each test crate uses some of them
#![allow(dead_code)]

use std::collections::HashMap;
use std::path::Path;

/// The scene of a case file (`cases/…`, relative to the repository): the part inside its
/// `scene: Scene(…)`.
pub fn case_scene(case: &str) -> String {
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(case))
        .unwrap_or_else(|e| panic!("{case}: {e}"));
    let start = text.find("scene: Scene(").expect("a scene") + "scene: ".len();
    let end = text.rfind(')').expect("the case's end");
    text[start..end]
        .trim_end()
        .trim_end_matches(',')
        .to_string()
}

/// The last row of a `series.csv`, by column name.
pub fn last_row(csv: &Path) -> HashMap<String, f64> {
    let text = std::fs::read_to_string(csv).expect("series.csv");
    let header: Vec<&str> = text.lines().next().expect("header").split(',').collect();
    let last = text.lines().last().expect("a row");
    header
        .iter()
        .zip(last.split(','))
        .map(|(h, v)| (h.to_string(), v.parse().expect("a number")))
        .collect()
}
