//! Helpers shared by the integration tests.

use std::collections::HashMap;
use std::path::Path;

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
