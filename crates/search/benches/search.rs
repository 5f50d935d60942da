//! Criterion benchmarks of the planner's hot paths: convolutional scene selection on 100x100 and 500x500
//! grids (targets: under 1 ms and 20 ms), greedy information gain beside it, the HL belief update, and
//! generating and solving the IL model from an LL policy, plus A* and distance fields on a real map.
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use std::time::Duration;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use hri_nav::{Cell, DistanceField, OccupancyGrid, astar, read_map};
use hri_search::*;

fn scene(size: usize) -> (SceneMap, GridBelief, DistanceField) {
    let scene = SceneMap::new(OccupancyGrid::free(size, size, 1.0).unwrap(), SensorModel::default()).unwrap();
    // A belief after a few looks: not uniform, so nothing is special-cased.
    let mut belief = GridBelief::uniform(scene.grid()).unwrap();
    for k in 0..5 {
        let c = Cell::new(k * size / 5, k * size / 7);
        belief.update(scene.grid(), scene.sensor(), c, SceneObservation::Nothing).unwrap();
    }
    let distances = DistanceField::new(scene.grid(), Cell::new(size / 2, size / 2));
    (scene, belief, distances)
}

fn selection(c: &mut Criterion) {
    let kernel = PolicyKernel::from_orbit_weights(2, &[0.9, 0.7, 0.7, 0.4, 0.4, 0.4]).unwrap();
    let mut g = c.benchmark_group("scene selection");
    for size in [100usize, 500] {
        let (scene, belief, distances) = scene(size);
        let ctx = SceneContext { scene: &scene, belief: &belief, distances: &distances };
        let mut conv = ConvolutionalPolicy {
            kernel: kernel.clone(),
            travel: TravelWeighting::default(),
            visible_only: false,
        };
        g.bench_with_input(BenchmarkId::new("convolutional", size), &size, |b, _| {
            b.iter(|| conv.choose(&ctx))
        });
        if size == 100 {
            let mut greedy = GreedyInfoGain::default();
            g.bench_with_input(BenchmarkId::new("greedy information gain", size), &size, |b, _| {
                b.iter(|| greedy.choose(&ctx))
            });
        }
    }
    g.finish();
}

fn belief_update(c: &mut Criterion) {
    let mut g = c.benchmark_group("HL belief update");
    for size in [100usize, 500] {
        let (scene, belief, _) = scene(size);
        let from = Cell::new(size / 3, size / 3);
        g.bench_with_input(BenchmarkId::from_parameter(size), &size, |b, _| {
            b.iter(|| {
                let mut next = belief.clone();
                next.update_with_view(
                    scene.grid(),
                    scene.sensor(),
                    from,
                    scene.view(from),
                    SceneObservation::Nothing,
                )
                .unwrap();
                next
            })
        });
    }
    g.finish();
}

fn il_generation(c: &mut Criterion) {
    let models = OperatorModels::default();
    let rewards = DecisionRewards::default();
    let ll = RoiPolicy::solve(&models, &rewards, &[0.12, 0.44, 0.44], 0.05).unwrap();
    let mut g = c.benchmark_group("IL model");
    g.sample_size(20);
    g.bench_function("LL solve and evaluate", |b| {
        b.iter(|| RoiPolicy::solve(&models, &rewards, &[0.12, 0.44, 0.44], 0.05).unwrap())
    });
    for rois in [3usize, 6] {
        g.bench_with_input(BenchmarkId::new("generate", rois), &rois, |b, &n| {
            b.iter(|| ImagePomdp::build(n, &ll, &rewards, 0.7).unwrap())
        });
        g.bench_with_input(BenchmarkId::new("generate and solve", rois), &rois, |b, &n| {
            b.iter(|| {
                ImagePolicy::solve(
                    ImagePomdp::build(n, &ll, &rewards, 0.7).unwrap(),
                    0.05,
                    Duration::from_secs(10),
                )
                .unwrap()
            })
        });
    }
    g.finish();
}

fn paths(c: &mut Criterion) {
    let map =
        read_map(concat!(env!("CARGO_MANIFEST_DIR"), "/../../maps/office-large/office-large.yaml")).unwrap();
    let free: Vec<Cell> = map.free_cells().collect();
    let (a, b) = (free[free.len() / 10], free[free.len() * 9 / 10]);
    let mut g = c.benchmark_group("paths on office-large (720x400)");
    g.sample_size(20);
    g.bench_function("A* across the building", |bench| bench.iter(|| astar(&map, a, b).unwrap()));
    g.bench_function("distance field from one cell", |bench| bench.iter(|| DistanceField::new(&map, a)));
    let coarse = map.coarsen(20, 0.5).unwrap();
    g.bench_function("scene map from the map (20x20 cells per scene)", |bench| {
        bench.iter(|| SceneMap::from_map(&map, 20, SensorModel::default()).unwrap())
    });
    let _ = coarse;
    g.finish();
}

criterion_group!(benches, selection, belief_update, il_generation, paths);
criterion_main!(benches);
