//! Criterion benchmarks of the model (issue 3): one frequency point of the bag craft with
//! N = 24 (assembly + equilibrated LU), the full 7-channel response on 2000 frequencies for a
//! converged describing-function state, and the describing-function iteration from a cold
//! start and warm-started from a nearby sea state.

use cobble::craft::Craft;
use cobble::model::{Condition, Model, Output};
use cobble::sea::Spectrum;
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use std::path::Path;

fn bench(c: &mut Criterion) {
    let craft = Craft::load(Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/trials/crafts/ses35_bag.toml"
    )))
    .unwrap();
    let cond = Condition::of_craft(&craft);
    let model = Model::new(&craft, &cond);
    let lin = model.linearise(&craft.solver, None).unwrap();
    let fz = model.freeze(&lin);
    let mut ws = model.workspace();
    let mut g = c.benchmark_group("model_bag_n24");
    g.bench_function("one_frequency", |b| {
        b.iter(|| black_box(model.solve_at(&fz, black_box(5.0), &mut ws).unwrap()))
    });
    let f: Vec<f64> = (0..2000).map(|i| 0.1 + i as f64 * 0.01).collect();
    let outs = [
        Output::Acceleration { x: 14.0 },
        Output::Acceleration { x: 0.0 },
        Output::Acceleration { x: -14.0 },
        Output::Pressure { x: 12.0 },
        Output::Pressure { x: 0.0 },
        Output::Pressure { x: -12.0 },
        Output::BagPressure,
    ];
    g.sample_size(20);
    g.bench_function("response_7ch_2000f", |b| {
        b.iter(|| {
            let rao = model.rao_frozen(&fz, &f).unwrap();
            for o in &outs {
                black_box(model.transfer(&rao, o));
            }
        })
    });
    g.sample_size(10);
    g.bench_function("describing_functions_cold", |b| {
        b.iter(|| black_box(model.linearise(&craft.solver, None).unwrap()))
    });
    // Warm start: the converged state of a nearby sea (Hs 0.33 m) as the starting point.
    let near = Model::new(
        &craft,
        &Condition {
            sea: Spectrum::pm(0.33, 2.7),
            ..cond
        },
    );
    let start = near.linearise(&craft.solver, None).unwrap();
    g.bench_function("describing_functions_warm", |b| {
        b.iter(|| black_box(model.linearise(&craft.solver, Some(&start)).unwrap()))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
