//! Criterion benchmarks of the design studies (issue 18): a 50-point sweep of the bag craft
//! (N = 24 modes, describing functions warm-started along the sweep; target < 3 s) and a
//! ride-control optimisation of the gain of a 10 Hz louvre at the aft tap (target < 10 s).
//! The commands add writing tables and figures (`cobble sweep` of the same grid takes about
//! 0.1 s more on 2 cores).

use cobble::craft::Craft;
use cobble::design::optimise::{optimise, Objective, Problem};
use cobble::design::sweep::{crafts, run};
use cobble::design::Axis;
use cobble::model::Condition;
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use std::path::Path;

fn bench(c: &mut Criterion) {
    let craft = Craft::load(Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/trials/crafts/ses35_bag.toml"
    )))
    .unwrap();
    let condition = |c: &Craft| Ok::<_, String>(Condition::of_craft(c));
    let mut g = c.benchmark_group("design_bag_n24");
    g.sample_size(10);
    let axes = vec!["bag.dvc_dpc=2e-4:8e-4:50".parse::<Axis>().unwrap()];
    let grid = crafts(&craft, &axes).unwrap();
    g.bench_function("sweep_50_points", |b| {
        b.iter(|| black_box(run(&grid, &condition, 20.0, &|_| {})))
    });
    let mut vent = craft.clone();
    vent.rcs.enabled = true;
    vent.rcs.x = -12.0;
    vent.rcs.tap_x = Some(-12.0);
    vent.rcs.bandwidth_hz = Some(10.0);
    let objective: Objective = "wk_rms:acc_bow".parse().unwrap();
    let axes = vec!["rcs.gain=0:2e-3:21".parse::<Axis>().unwrap()];
    g.bench_function("rcs_optimise_gain", |b| {
        b.iter(|| {
            black_box(
                optimise(&Problem {
                    craft: &vent,
                    condition: &condition,
                    axes: &axes,
                    objective: &objective,
                    constraints: &[],
                    f_max_hz: 20.0,
                })
                .unwrap(),
            )
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
