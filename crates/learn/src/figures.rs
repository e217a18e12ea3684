//! Data behind the paper's algorithm figures, as tables for the CLI to write as CSV or
//! plot (this crate does no file I/O): Figure 25 (the SSR function, eq. 9, for three
//! ranges), Figure 26 (rmax and rmin converging under eqs. 10–13) and Figure 27(b) (the
//! output of the three-layer example CMAC of section 7.1, eq. 16).
//!
//! Each function returns `(column names, rows)`, every row as long as the names.

use crate::cmac::{Cmac, CmacConfig};
use crate::exploration::{ssr_scale, Exploration, Ssr, SsrParams};
use crate::gaussian::GaussianUnit;

/// A table: column names and rows.
pub type Table = (Vec<String>, Vec<Vec<f64>>);

/// The `rmax − rmin` of Figure 25's large, medium and small curves.
pub const FIG25_RANGES: [f64; 3] = [8.0, 2.0, 0.5];

/// Figure 25: `r` from −4 to 4 in steps of 0.05, then eq. (9)'s `r̂` for each range of
/// [`FIG25_RANGES`], centred on 0 (rmin = −range/2, rmax = range/2), in columns
/// `r_hat_range_8`, `r_hat_range_2`, `r_hat_range_0.5`. A curve is defined only on its
/// own `[rmin, rmax]` (outside it SSR would widen the range), so the value there is NaN;
/// skip NaN when plotting.
pub fn fig25() -> Table {
    let mut names = vec!["r".to_string()];
    names.extend(
        FIG25_RANGES
            .iter()
            .map(|range| format!("r_hat_range_{range}")),
    );
    let rows = (0..=160)
        .map(|i| {
            // Divide rather than multiply by 0.05 so that grid points such as 0.25 are exact.
            let r = -4.0 + i as f64 / 20.0;
            let mut row = vec![r];
            for range in FIG25_RANGES {
                let (r_min, r_max) = (-range / 2.0, range / 2.0);
                let inside = r >= r_min && r <= r_max;
                row.push(if inside {
                    ssr_scale(r, r_min, r_max)
                } else {
                    f64::NAN
                });
            }
            row
        })
        .collect();
    (names, rows)
}

/// Figure 26: a run of SSR (λ = 0.99, γ = 0.9, k = 1, rmax = rmin = −1 at the start) on
/// a learning-like reward sequence: Gaussian rewards from a [`GaussianUnit`] seeded with
/// `seed`, whose mean rises from −1 towards 0 and whose standard deviation falls from
/// 0.65 towards 0.05, both with time constant `steps / 5`. Columns `step`, `rmax`,
/// `rmin` (after the step's update) and `r`.
pub fn fig26(steps: usize, seed: u64) -> Table {
    let params = SsrParams {
        lambda: 0.99,
        gamma: 0.9,
        k: 1.0,
        r_max_init: -1.0,
        r_min_init: -1.0,
        sigma_init: 0.0,
    };
    let mut ssr = Ssr::new(params).expect("constant SSR parameters are valid");
    let mut noise = GaussianUnit::new(seed);
    let tau = (steps as f64 / 5.0).max(1.0);
    let names = ["step", "rmax", "rmin", "r"].map(String::from).to_vec();
    let rows = (0..steps)
        .map(|t| {
            let progress = 1.0 - (-(t as f64) / tau).exp();
            let mean = -1.0 + progress;
            let sd = 0.05 + 0.6 * (1.0 - progress);
            let r = noise
                .sample_one(mean, sd)
                .expect("finite mean and positive sd");
            ssr.observe(r).expect("finite reward");
            vec![t as f64, ssr.r_max(), ssr.r_min(), r]
        })
        .collect();
    (names, rows)
}

/// The example CMAC of Figure 27(b): [`CmacConfig::figure27`] with
/// `a_{0,3} = a_{1,2} = a_{2,2} = 1` (the boxes of `x2`) and all other weights 0.
pub fn figure27_cmac() -> Cmac {
    let mut cmac = Cmac::new(CmacConfig::figure27()).expect("the Figure 27 configuration is valid");
    let mut weights = vec![0.0; cmac.num_weights()];
    for (layer, j) in [(0, 3), (1, 2), (2, 2)] {
        let cell = cmac.cell_of(layer, &[j]).expect("box exists");
        weights[cell] = 1.0;
    }
    cmac.set_weights(&weights)
        .expect("finite weights of the right length");
    cmac
}

/// Figure 27(b): `x` from 0 to 12 (cell units) in steps of 0.02, and the output `a` of
/// [`figure27_cmac`]: a staircase reading 0, 1/3, 2/3, 1, 2/3, 1/3, 0 in cells 4 to 10
/// (non-zero in cells 5–9, peak in cell 7 where `x2` lies), 0 elsewhere.
pub fn fig27() -> Table {
    let cmac = figure27_cmac();
    let names = vec!["x".to_string(), "a".to_string()];
    let rows = (0..=600)
        .map(|i| {
            let x = i as f64 / 50.0;
            let mut a = [0.0];
            cmac.output(&[x], &mut a).expect("finite x of length 1");
            vec![x, a[0]]
        })
        .collect();
    (names, rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn well_formed((names, rows): &Table) {
        assert!(!rows.is_empty());
        assert!(rows.iter().all(|row| row.len() == names.len()));
    }

    #[test]
    fn fig25_curves() {
        let table = fig25();
        well_formed(&table);
        let (names, rows) = table;
        assert_eq!(
            names,
            ["r", "r_hat_range_8", "r_hat_range_2", "r_hat_range_0.5"]
        );
        assert_eq!(rows.len(), 161);
        // Each curve runs from ε − 1 to 1 − ε over its own range and is NaN outside it.
        for (col, range) in FIG25_RANGES.iter().enumerate() {
            let values: Vec<(f64, f64)> = rows
                .iter()
                .map(|row| (row[0], row[col + 1]))
                .filter(|(_, v)| !v.is_nan())
                .collect();
            let eps = (-range).exp();
            assert!((values.first().unwrap().1 - (eps - 1.0)).abs() < 1e-9);
            assert!((values.last().unwrap().1 - (1.0 - eps)).abs() < 1e-9);
            assert!(values.windows(2).all(|w| w[0].1 < w[1].1));
            assert!(values.iter().all(|(r, _)| r.abs() <= range / 2.0 + 1e-9));
        }
        // The large range is nearly flat in the middle (only extremes count).
        let mid = &rows[80];
        assert_eq!(mid[0], 0.0);
        assert!(mid[1].abs() < 1e-12);
        // At r = 1: exp(−3) − exp(−5) ≈ 0.043 for the large range; the small one is
        // undefined there and already at 0.39 at its edge r = 0.25.
        assert!(rows[100][1] < 0.05 && rows[100][3].is_nan() && rows[85][3] > 0.35);
    }

    #[test]
    fn fig26_range_converges() {
        let table = fig26(3000, 26);
        well_formed(&table);
        let (names, rows) = table;
        assert_eq!(names, ["step", "rmax", "rmin", "r"]);
        for row in &rows {
            assert!(
                row[1] >= row[3] - 1e-12 && row[3] >= row[2] - 1e-12,
                "{row:?}"
            );
        }
        let range = |rows: &[Vec<f64>]| {
            rows.iter().map(|row| row[1] - row[2]).sum::<f64>() / rows.len() as f64
        };
        let early = range(&rows[100..400]);
        let late = range(&rows[2700..]);
        assert!(late < early / 3.0, "early {early}, late {late}");
        // rmax ends near the final mean reward (≈ −0.007), from −1 at the start.
        assert!(rows.last().unwrap()[1] > -0.2 && rows.last().unwrap()[1] < 0.3);
        // Seeded: the same table every time, a different one for another seed.
        assert_eq!(fig26(3000, 26).1, rows);
        assert_ne!(fig26(3000, 27).1, rows);
    }

    #[test]
    fn fig27_staircase() {
        let table = fig27();
        well_formed(&table);
        let (_, rows) = table;
        assert_eq!(rows.len(), 601);
        let mut levels: Vec<f64> = Vec::new();
        for row in &rows {
            let thirds = (row[1] * 3.0).round();
            assert!((row[1] * 3.0 - thirds).abs() < 1e-12);
            if levels.last() != Some(&thirds) {
                levels.push(thirds);
            }
        }
        assert_eq!(levels, [0.0, 1.0, 2.0, 3.0, 2.0, 1.0, 0.0]);
        // The steps are at the cell edges 5, 6, ..., 10.
        let at = |x: f64| rows.iter().find(|row| (row[0] - x).abs() < 1e-9).unwrap()[1];
        assert_eq!(at(4.98), 0.0);
        assert!((at(5.0) - 1.0 / 3.0).abs() < 1e-12);
        assert!((at(6.98) - 2.0 / 3.0).abs() < 1e-12);
        assert_eq!(at(7.0), 1.0);
        assert_eq!(at(10.0), 0.0);
    }
}
