//! Column tables of numbers and their CSV form. A [`Table`] is what every command records
//! (learning curves, foot trajectories, joint angles): named columns whose names carry units
//! (`t_s`, `posture_rad`), the first column being the x axis. CSV output is byte-for-byte
//! deterministic: numbers use Rust's shortest round-trip formatting, which is exact and the
//! same on every platform, so reading a file back gives the very same `f64` bits.

use crate::{atomic_write, ReportError};
use std::collections::HashSet;
use std::path::Path;

/// Named columns of `f64` values; every row has one value per column.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// Column names, with units (`t_s`, `x_m`). The first column is the x axis of plots.
    pub columns: Vec<String>,
    /// Rows of values, each as long as `columns`.
    pub rows: Vec<Vec<f64>>,
}

impl Table {
    /// Builds a table, checking that there is at least one column, that names are non-empty and
    /// distinct (plots pick series by name), and that every row has one value per column.
    pub fn new<S: Into<String>>(
        columns: impl IntoIterator<Item = S>,
        rows: Vec<Vec<f64>>,
    ) -> Result<Self, ReportError> {
        let table = Table {
            columns: columns.into_iter().map(Into::into).collect(),
            rows,
        };
        table.check().map_err(ReportError::Table)?;
        Ok(table)
    }

    /// Appends a row, refusing one of the wrong length (the table is unchanged then).
    pub fn push_row(&mut self, row: Vec<f64>) -> Result<(), ReportError> {
        if row.len() != self.columns.len() {
            return Err(ReportError::Table(format!(
                "row {} has {} values but there are {} columns",
                self.rows.len(),
                row.len(),
                self.columns.len()
            )));
        }
        self.rows.push(row);
        Ok(())
    }

    /// Index of the column called `name`.
    pub fn column_index(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }

    /// All values of the column called `name`, top to bottom.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let i = self.column_index(name)?;
        Some(self.rows.iter().map(|r| r[i]).collect())
    }

    /// The invariants `new` enforces; checked again before writing or plotting because the
    /// fields are public and may have been changed since.
    pub(crate) fn check(&self) -> Result<(), String> {
        if self.columns.is_empty() {
            return Err("a table needs at least one column (the x axis)".into());
        }
        let mut seen = HashSet::new();
        for name in &self.columns {
            if name.is_empty() {
                return Err("column names must not be empty".into());
            }
            if !seen.insert(name.as_str()) {
                return Err(format!("column {name:?} appears twice"));
            }
        }
        for (i, row) in self.rows.iter().enumerate() {
            if row.len() != self.columns.len() {
                return Err(format!(
                    "row {i} has {} values but there are {} columns",
                    row.len(),
                    self.columns.len()
                ));
            }
        }
        Ok(())
    }
}

/// Writes `table` as CSV (header row, then one line per row, `\n` line endings) atomically.
/// Numbers are written with `{}`: shortest round-trip decimal, `NaN`, `inf`, `-inf`.
pub fn write_csv(path: impl AsRef<Path>, table: &Table) -> Result<(), ReportError> {
    let path = path.as_ref();
    let bytes = csv_bytes(table).map_err(|e| ReportError::Spec {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    atomic_write(path, &bytes)
}

/// The exact bytes `write_csv` writes.
pub fn csv_bytes(table: &Table) -> Result<Vec<u8>, ReportError> {
    table.check().map_err(ReportError::Table)?;
    let mut w = csv::WriterBuilder::new()
        // Fixed explicitly so the bytes do not depend on a library default or the platform.
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(Vec::new());
    // Writing into a Vec cannot fail on I/O; only a malformed record could, reported as such.
    let io = |e: csv::Error| ReportError::Table(e.to_string());
    w.write_record(&table.columns).map_err(io)?;
    for row in &table.rows {
        w.write_record(row.iter().map(|v| v.to_string()))
            .map_err(io)?;
    }
    w.into_inner()
        .map_err(|e| ReportError::Table(e.to_string()))
}

/// Reads a CSV file written by [`write_csv`] (or any CSV with a header row and numeric cells).
pub fn read_csv(path: impl AsRef<Path>) -> Result<Table, ReportError> {
    let path = path.as_ref();
    let bad = |message: String| ReportError::Csv {
        path: path.to_path_buf(),
        message,
    };
    let bytes = std::fs::read(path).map_err(|source| ReportError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    let mut r = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_reader(bytes.as_slice());
    let columns: Vec<String> = r
        .headers()
        .map_err(|e| bad(e.to_string()))?
        .iter()
        .map(str::to_string)
        .collect();
    let mut rows = Vec::new();
    for record in r.records() {
        let record = record.map_err(|e| bad(e.to_string()))?;
        let line = record.position().map_or(0, |p| p.line());
        let mut row = Vec::with_capacity(record.len());
        for (j, cell) in record.iter().enumerate() {
            let v = cell.trim().parse::<f64>().map_err(|_| {
                bad(format!(
                    "line {line}, column {}: {cell:?} is not a number",
                    j + 1
                ))
            })?;
            row.push(v);
        }
        rows.push(row);
    }
    Table::new(columns, rows).map_err(|e| bad(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_dir;
    use proptest::prelude::*;

    fn same_bits(a: &Table, b: &Table) -> bool {
        a.columns == b.columns
            && a.rows.len() == b.rows.len()
            && a.rows.iter().zip(&b.rows).all(|(x, y)| {
                x.len() == y.len()
                    && x.iter()
                        .zip(y)
                        .all(|(p, q)| p.to_bits() == q.to_bits() || (p.is_nan() && q.is_nan()))
            })
    }

    #[test]
    fn constructor_rejects_bad_shapes() {
        assert!(Table::new(Vec::<String>::new(), vec![]).is_err());
        assert!(Table::new(["t_s", "t_s"], vec![]).is_err());
        assert!(Table::new(["t_s", ""], vec![]).is_err());
        let err = Table::new(["t_s", "x_m"], vec![vec![0.0, 1.0], vec![2.0]]).unwrap_err();
        assert!(err.to_string().contains("row 1"), "{err}");
        let mut t = Table::new(["t_s", "x_m"], vec![]).unwrap();
        assert!(t.push_row(vec![1.0]).is_err());
        assert!(t.rows.is_empty());
        t.push_row(vec![1.0, 2.0]).unwrap();
        assert_eq!(t.column("x_m"), Some(vec![2.0]));
        assert_eq!(t.column("y_m"), None);
    }

    #[test]
    fn exact_text_and_special_values() {
        let t = Table::new(
            ["t_s", "posture_rad", "name, with comma"],
            vec![
                vec![0.0, -0.1, f64::NAN],
                vec![0.1, f64::INFINITY, -0.0],
                vec![1e-7, f64::NEG_INFINITY, 123456789.125],
            ],
        )
        .unwrap();
        let text = String::from_utf8(csv_bytes(&t).unwrap()).unwrap();
        assert_eq!(
            text,
            "t_s,posture_rad,\"name, with comma\"\n\
             0,-0.1,NaN\n\
             0.1,inf,-0\n\
             0.0000001,-inf,123456789.125\n"
        );
    }

    #[test]
    fn round_trip_and_determinism() {
        let dir = test_dir("csv_round_trip");
        let path = dir.join("walk.csv");
        let rows = (0..200)
            .map(|i| {
                let t = i as f64 * 0.01;
                vec![t, (t * 7.3).sin() / 3.0, f64::NAN, 1.0 / (i as f64 + 0.3)]
            })
            .collect();
        let t = Table::new(["t_s", "x_m", "missing", "inv"], rows).unwrap();
        write_csv(&path, &t).unwrap();
        let first = std::fs::read(&path).unwrap();
        write_csv(&path, &t).unwrap();
        assert_eq!(first, std::fs::read(&path).unwrap());
        assert!(same_bits(&t, &read_csv(&path).unwrap()));
    }

    #[test]
    fn ragged_public_fields_are_refused_when_writing() {
        let dir = test_dir("csv_ragged");
        let path = dir.join("bad.csv");
        let t = Table {
            columns: vec!["t_s".into(), "x_m".into()],
            rows: vec![vec![1.0]],
        };
        let err = write_csv(&path, &t).unwrap_err();
        assert!(err.to_string().contains("bad.csv"), "{err}");
        assert!(!path.exists());
    }

    #[test]
    fn read_errors_name_the_file() {
        let dir = test_dir("csv_read_errors");
        let missing = dir.join("missing.csv");
        assert!(matches!(read_csv(&missing), Err(ReportError::Read { .. })));
        let bad = dir.join("bad.csv");
        std::fs::write(&bad, "t_s,x_m\n0,1\n1,oops\n").unwrap();
        let err = read_csv(&bad).unwrap_err().to_string();
        assert!(err.contains("bad.csv") && err.contains("oops"), "{err}");
        let ragged = dir.join("ragged.csv");
        std::fs::write(&ragged, "t_s,x_m\n0,1\n1\n").unwrap();
        assert!(matches!(read_csv(&ragged), Err(ReportError::Csv { .. })));
        let empty = dir.join("empty.csv");
        std::fs::write(&empty, "").unwrap();
        assert!(matches!(read_csv(&empty), Err(ReportError::Csv { .. })));
    }

    proptest! {
        #[test]
        fn any_floats_round_trip(rows in prop::collection::vec(
            prop::collection::vec(any::<f64>(), 3), 0..20)) {
            let t = Table::new(["a", "b", "c"], rows).unwrap();
            let bytes = csv_bytes(&t).unwrap();
            let dir = test_dir("csv_prop");
            let path = dir.join("p.csv");
            atomic_write(&path, &bytes).unwrap();
            let back = read_csv(&path).unwrap();
            prop_assert!(same_bits(&t, &back));
            prop_assert_eq!(csv_bytes(&back).unwrap(), bytes);
        }
    }
}
