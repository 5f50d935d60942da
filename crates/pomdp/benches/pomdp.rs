//! Criterion benchmarks of the hot paths: parsing, belief propagation, a small solve, POMCP simulations.
//! The models come from the data root (`testdata/pomdp-models`, or `$HRI_DATA/pomdp-models` for the full corpus);
//! RockSample_7_8 is generated where the file is absent.
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use std::path::PathBuf;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use hri_pomdp::{
    ParticleBelief, Planner, Pomcp, PomcpParams, Pomdp, Propagator, RandomRollout, Sarsop, SarsopParams,
    Solver,
};

fn model_path(name: &str) -> PathBuf {
    hri_data::test_file(&format!("pomdp-models/{name}"))
}

/// A model of the data root, or RockSample_7_8 generated when its 19 MB file is not there.
fn model(name: &str) -> Pomdp {
    match hri_data::path(&format!("pomdp-models/{name}")) {
        Err(_) if name == "RockSample_7_8.pomdp" => {
            hri_pomdp::problems::RockSample::rs_7_8().to_pomdp().unwrap()
        }
        _ => Pomdp::from_path(model_path(name)).unwrap(),
    }
}

fn parse(c: &mut Criterion) {
    let mut g = c.benchmark_group("parse");
    for name in ["tiger.95.POMDP", "Hallway.pomdp", "TagAvoid.pomdp"] {
        let text = std::fs::read_to_string(model_path(name)).unwrap();
        g.bench_with_input(BenchmarkId::from_parameter(name), &text, |b, t| {
            b.iter(|| t.parse::<Pomdp>().unwrap())
        });
    }
    g.finish();
}

fn propagate(c: &mut Criterion) {
    let mut g = c.benchmark_group("belief branches (all observations of one action)");
    for name in ["Hallway.pomdp", "TagAvoid.pomdp", "RockSample_7_8.pomdp"] {
        let m = model(name);
        let mut prop = Propagator::new(&m);
        let mut out = Vec::new();
        g.bench_function(name, |b| b.iter(|| prop.branches(&m, m.initial_belief(), 1, &mut out)));
    }
    g.finish();
}

fn solve(c: &mut Criterion) {
    let mut g = c.benchmark_group("sarsop to 1e-3");
    g.sample_size(10);
    for name in ["4x3.95.POMDP", "RockSample_4_4.pomdp"] {
        let m = model(name);
        g.bench_function(name, |b| b.iter(|| Sarsop::new(SarsopParams::default()).solve(&m).unwrap()));
    }
    g.finish();
}

fn pomcp(c: &mut Criterion) {
    let mut g = c.benchmark_group("pomcp 1000 simulations");
    g.sample_size(20);
    let m = model("RockSample_7_8.pomdp");
    let params =
        PomcpParams { simulations: 1000, exploration: 20.0, reuse_tree: false, ..PomcpParams::default() };
    let mut planner = Pomcp::new(&m, params, RandomRollout).unwrap();
    let mut rng = hri_pomdp::episode_rng(1, 0);
    let belief = ParticleBelief::from_initial(&m, 1000, &mut rng).unwrap();
    g.bench_function("RockSample_7_8, random rollouts", |b| {
        b.iter(|| planner.plan(&m, &belief, &mut rng).unwrap())
    });
    g.finish();
}

criterion_group!(all, parse, propagate, solve, pomcp);
criterion_main!(all);
