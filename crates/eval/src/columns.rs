//! The few reductions of a table's columns that the figures' words use (the means, highest
//! and lowest values quoted in `index.md` beside the paper's captions).

use biped_report::Table;

/// The values of column `name`; none when the table has no such column (the words then
/// quote what an empty column gives rather than fail).
pub fn column(table: &Table, name: &str) -> Vec<f64> {
    table.column(name).unwrap_or_default()
}

/// The mean, 0 of an empty slice.
pub fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

/// The largest value, -inf of an empty slice.
pub fn max(v: &[f64]) -> f64 {
    v.iter().copied().fold(f64::NEG_INFINITY, f64::max)
}

/// The smallest value, +inf of an empty slice.
pub fn min(v: &[f64]) -> f64 {
    v.iter().copied().fold(f64::INFINITY, f64::min)
}
