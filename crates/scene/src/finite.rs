//! Every plain number of a scene is finite. The fields that are not a range-checked newtype of
//! the schema (coordinates, stresses, signed values) deserialise through [`finite`], so that a
//! NaN or an infinity is refused where it stands in the file — the parser's own position —
//! before anything is built; an amplitude table through [`table`] (non-empty, its times
//! increasing); a box's cells through [`box_cells`] (its vertices and tetrahedra numbered in 32
//! bits).

use serde::{Deserialize, Deserializer, de::Error as _};

/// Values made of f64 that can say whether all of theirs are finite.
pub(crate) trait AllFinite {
    fn all_finite(&self) -> bool;
}

impl AllFinite for f64 {
    fn all_finite(&self) -> bool {
        self.is_finite()
    }
}

impl<T: AllFinite, const N: usize> AllFinite for [T; N] {
    fn all_finite(&self) -> bool {
        self.iter().all(AllFinite::all_finite)
    }
}

impl<T: AllFinite> AllFinite for Option<T> {
    fn all_finite(&self) -> bool {
        self.as_ref().is_none_or(AllFinite::all_finite)
    }
}

impl<T: AllFinite> AllFinite for Vec<T> {
    fn all_finite(&self) -> bool {
        self.iter().all(AllFinite::all_finite)
    }
}

impl<A: AllFinite, B: AllFinite> AllFinite for (A, B) {
    fn all_finite(&self) -> bool {
        self.0.all_finite() && self.1.all_finite()
    }
}

/// Deserialises a value and refuses it unless every number in it is finite.
pub(crate) fn finite<'de, D, T>(d: D) -> Result<T, D::Error>
where
    D: Deserializer<'de>,
    T: Deserialize<'de> + AllFinite,
{
    let v = T::deserialize(d)?;
    if v.all_finite() {
        Ok(v)
    } else {
        Err(D::Error::custom(
            "a number here is not finite (NaN or infinite, or too large for a 64-bit float): every number of a scene must be finite",
        ))
    }
}

/// An amplitude table: (time s, factor) rows, at least one, finite, the times increasing.
pub(crate) fn table<'de, D>(d: D) -> Result<Vec<(f64, f64)>, D::Error>
where
    D: Deserializer<'de>,
{
    let rows: Vec<(f64, f64)> = finite(d)?;
    if rows.is_empty() {
        return Err(D::Error::custom(
            "an amplitude Table needs at least one (time, factor) row",
        ));
    }
    if let Some(w) = rows.windows(2).find(|w| w[1].0 <= w[0].0) {
        return Err(D::Error::custom(format!(
            "an amplitude Table's times must increase: {} s follows {} s",
            w[1].0, w[0].0
        )));
    }
    Ok(rows)
}

/// A box's cells: at least one along each axis, and few enough that its vertices, (n_x + 1)(n_y +
/// 1)(n_z + 1), and its tetrahedra, 6 n_x n_y n_z, are numbered in 32 bits (how much memory a box
/// may take is the build's limit, not the schema's).
pub(crate) fn box_cells<'de, D>(d: D) -> Result<[usize; 3], D::Error>
where
    D: Deserializer<'de>,
{
    let cells = <[usize; 3]>::deserialize(d)?;
    if cells.contains(&0) {
        return Err(D::Error::custom(format!(
            "box cells must be at least 1 along each axis, got {cells:?}"
        )));
    }
    let count = |extra: usize, factor: usize| {
        cells
            .iter()
            .try_fold(factor, |acc, &n| acc.checked_mul(n.checked_add(extra)?))
    };
    let limit = u32::MAX as usize;
    match (count(1, 1), count(0, 6)) {
        (Some(v), Some(t)) if v <= limit && t <= limit => Ok(cells),
        _ => Err(D::Error::custom(format!(
            "box cells {cells:?} make more than {limit} vertices or tetrahedra, beyond what a mesh numbers (32 bits)"
        ))),
    }
}
