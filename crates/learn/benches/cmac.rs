//! Speed of the CPG-sized CMAC (3 inputs, resolution 10, 4 layers, 6 outputs; section
//! 4.1): one lookup, and one lookup plus the eq. (1) reinforcement update. Target: under
//! a microsecond each.

use biped_learn::{Cmac, CmacConfig, InputSpec};
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

/// The CPG's shape in `scenarios/paper.json` (`cpg.size`): phase, period (s) and step length
/// (m), resolution 10 each, 4 layers, 6 joints.
fn cpg_config() -> CmacConfig {
    CmacConfig::new(
        vec![
            InputSpec::periodic("phase", 0.0, 1.0, 10),
            InputSpec::clipped("period_s", 0.0, 2.0, 10),
            InputSpec::clipped("step_length_m", -0.1, 0.3, 10),
        ],
        6,
        4,
    )
}

fn trained_cpg() -> Cmac {
    let mut cmac = Cmac::new(cpg_config()).unwrap();
    let weights: Vec<f64> = (0..cmac.num_weights())
        .map(|i| (i as f64 * 0.37).sin())
        .collect();
    cmac.set_weights(&weights).unwrap();
    cmac
}

/// Inputs that walk through the table so that the benchmark does not measure one cache
/// line: phase, period (s), step length (m).
fn inputs() -> Vec<[f64; 3]> {
    (0..64)
        .map(|i| {
            let f = i as f64 / 64.0;
            [
                f,
                2.0 * (1.0 - f),
                -0.1 + 0.4 * ((i * 7) % 64) as f64 / 64.0,
            ]
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let xs = inputs();
    let cmac = trained_cpg();
    let mut out = [0.0; 6];
    let mut i = 0;
    c.bench_function("cpg_lookup", |b| {
        b.iter(|| {
            i = (i + 1) % xs.len();
            cmac.output(black_box(&xs[i]), &mut out).unwrap();
            black_box(out[0])
        })
    });

    let mut cmac = trained_cpg();
    let y = [0.1, -0.2, 0.3, -0.4, 0.5, -0.6];
    c.bench_function("cpg_lookup_and_reinforce", |b| {
        b.iter(|| {
            i = (i + 1) % xs.len();
            let act = cmac.activate(black_box(&xs[i])).unwrap();
            cmac.output_at(&act, &mut out).unwrap();
            cmac.reinforce(&act, black_box(&y), black_box(0.3), 0.01)
                .unwrap();
            black_box(out[0])
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
