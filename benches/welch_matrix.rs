//! Criterion benchmark: the full cross-spectral matrix of a 7-channel, 120 s, 100 Hz trial
//! (nperseg 512, 50 % overlap, Hann), against the per-pair way (one estimate per pair, as a
//! scipy script calls csd for each pair). Inputs are built in memory; only the estimate is timed.

use cobble::spectral::{estimate, Pairs, WelchConfig};
use cobble::trial::{Channel, Metadata, Trial};
use cobble::units::{Quantity, Unit};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use std::hint::black_box;

fn trial(n: usize) -> Trial {
    let mut state: u64 = 0x2545_F491_4F6C_DD1D;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let names = [
        "acc_bow",
        "acc_cg",
        "acc_stern",
        "p_fwd",
        "p_mid",
        "p_aft",
        "p_bag",
    ];
    Trial {
        source: "bench".into(),
        fs_hz: 100.0,
        t0_s: 0.0,
        channels: names
            .iter()
            .map(|name| Channel {
                name: name.to_string(),
                quantity: Quantity::Pressure,
                source_unit: Unit::Pa,
                samples: (0..n).map(|_| next()).collect(),
                x_m: None,
                prefilter: None,
            })
            .collect(),
        metadata: Metadata::default(),
        gaps: Vec::new(),
    }
}

fn bench(c: &mut Criterion) {
    let t = trial(12_000);
    let cfg = WelchConfig::new(100.0);
    let mut g = c.benchmark_group("cross_spectral_matrix_7ch_120s");
    g.bench_function(BenchmarkId::new("matrix", "28 pairs"), |b| {
        b.iter(|| black_box(estimate(black_box(&t), &cfg, &Pairs::All).unwrap()))
    });
    g.bench_function(BenchmarkId::new("per_pair", "21 cross pairs"), |b| {
        b.iter(|| {
            for i in 0..7 {
                for j in i + 1..7 {
                    black_box(estimate(&t, &cfg, &Pairs::Some(vec![(i, j)])).unwrap());
                }
            }
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
