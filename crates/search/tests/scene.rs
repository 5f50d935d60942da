//! HL scene search: beliefs, the sensor model, the exact and convolutional policies, re-weighting.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::time::Duration;

use hri_nav::{Cell, DistanceField, MapLayout, OccupancyGrid, read_map};
use hri_pomdp::check_model;
use hri_search::exact::observation_probability;
use hri_search::experiments::kernel::KernelExperiment;
use hri_search::*;
use proptest::prelude::*;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

fn all_observations(scene: &SceneMap, from: Cell) -> Vec<SceneObservation> {
    let mut out = vec![SceneObservation::Nothing];
    out.extend(scene.view(from).iter().map(|&v| SceneObservation::Detected(scene.grid().cell(v as usize))));
    out
}

fn entropy_after(belief: &GridBelief, scene: &SceneMap, from: Cell) -> f64 {
    let mut expected = 0.0;
    for obs in all_observations(scene, from) {
        let p = observation_probability(belief, scene, from, scene.view(from), obs);
        if p > 1e-300 {
            let mut next = belief.clone();
            next.update(scene.grid(), scene.sensor(), from, obs).unwrap();
            expected += p * next.entropy();
        }
    }
    expected
}

fn arb_scene() -> impl Strategy<Value = (OccupancyGrid, Vec<f64>)> {
    (3usize..9, 3usize..9).prop_flat_map(|(w, h)| {
        (
            proptest::collection::vec(prop_oneof![4 => Just(0i8), 1 => Just(100i8)], w * h),
            proptest::collection::vec(0.0f64..1.0, w * h),
        )
            .prop_filter_map("a free cell", move |(data, weights)| {
                let grid = OccupancyGrid::from_data(w, h, 1.0, Default::default(), data).ok()?;
                grid.free_cells().next()?;
                Some((grid, weights))
            })
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn observations_are_distributions_and_updates_stay_normalised((grid, weights) in arb_scene(), pick in 0usize..100) {
        let scene = SceneMap::new(grid, SensorModel::default()).unwrap();
        let belief = GridBelief::from_weights(scene.grid(), &weights).unwrap();
        let free: Vec<Cell> = scene.grid().free_cells().collect();
        let from = free[pick % free.len()];
        let total: f64 = all_observations(&scene, from).iter().map(|&o| observation_probability(&belief, &scene, from, scene.view(from), o)).sum();
        prop_assert!((total - 1.0).abs() < 1e-9, "observation probabilities sum to {}", total);
        for obs in all_observations(&scene, from) {
            let mut next = belief.clone();
            next.update(scene.grid(), scene.sensor(), from, obs).unwrap();
            let sum: f64 = next.probs().iter().sum();
            prop_assert!((sum - 1.0).abs() < 1e-9 && next.probs().iter().all(|p| p.is_finite() && *p >= 0.0));
            prop_assert!(scene.grid().cells_where_blocked().all(|i| next.probs()[i] == 0.0));
        }
    }

    #[test]
    fn fast_information_gain_equals_the_brute_force_one((grid, weights) in arb_scene(), pick in 0usize..100) {
        let scene = SceneMap::new(grid, SensorModel::default()).unwrap();
        let belief = GridBelief::from_weights(scene.grid(), &weights).unwrap();
        let free: Vec<Cell> = scene.grid().free_cells().collect();
        let from = free[pick % free.len()];
        let fast = belief.information_gain(scene.grid(), scene.sensor(), from, scene.view(from), belief.sum_xlogx());
        let slow = (belief.entropy() - entropy_after(&belief, &scene, from)).max(0.0);
        prop_assert!((fast - slow).abs() < 1e-9, "fast {} vs brute force {}", fast, slow);
    }

    #[test]
    fn reweighting_never_sends_the_robot_to_an_unreachable_cell((grid, weights) in arb_scene(), start in 0usize..100) {
        let scene = SceneMap::new(grid, SensorModel::default()).unwrap();
        // The belief keeps mass on cells the robot cannot reach (behind walls).
        let belief = GridBelief::from_weights(scene.grid(), &weights).unwrap();
        let free: Vec<Cell> = scene.grid().free_cells().collect();
        let robot = free[start % free.len()];
        let distances = DistanceField::new(scene.grid(), robot);
        let ctx = SceneContext { scene: &scene, belief: &belief, distances: &distances };
        let kernel = PolicyKernel::from_orbit_weights(2, &[0.9, 0.7, 0.7, 0.4, 0.4, 0.4]).unwrap();
        let mut policies: Vec<Box<dyn ScenePolicy>> = vec![
            Box::new(ConvolutionalPolicy { kernel, travel: TravelWeighting::default(), visible_only: false }),
            Box::new(GreedyInfoGain::default()),
            Box::new(MostLikely),
        ];
        for p in policies.iter_mut() {
            let chosen = p.choose(&ctx).expect("the robot's own cell is reachable");
            prop_assert!(distances.reachable(chosen), "{} chose unreachable {:?}", p.name(), chosen);
        }
    }
}

trait Blocked {
    fn cells_where_blocked(&self) -> Box<dyn Iterator<Item = usize> + '_>;
}

impl Blocked for OccupancyGrid {
    fn cells_where_blocked(&self) -> Box<dyn Iterator<Item = usize> + '_> {
        Box::new((0..self.len()).filter(|&i| !self.is_free(self.cell(i))))
    }
}

#[test]
fn an_impossible_observation_is_an_error_and_leaves_the_belief_alone() {
    let scene = SceneMap::new(OccupancyGrid::free(9, 9, 1.0).unwrap(), SensorModel::default()).unwrap();
    let mut belief = GridBelief::uniform(scene.grid()).unwrap();
    let before = belief.clone();
    let far = SceneObservation::Detected(Cell::new(8, 8));
    let err = belief.update(scene.grid(), scene.sensor(), Cell::new(0, 0), far).unwrap_err();
    assert!(matches!(err, Error::ImpossibleObservation { .. }), "{err}");
    assert_eq!(belief, before);
    // A perfect sensor with no false positives makes "nothing" impossible when the target is surely in view.
    let perfect = SensorModel { range: 0, detection: vec![1.0], false_positive: 0.0 };
    let scene = SceneMap::new(OccupancyGrid::free(2, 1, 1.0).unwrap(), perfect).unwrap();
    let mut sure = GridBelief::uniform_where(scene.grid(), |c| c == Cell::new(0, 0)).unwrap();
    let err =
        sure.update(scene.grid(), scene.sensor(), Cell::new(0, 0), SceneObservation::Nothing).unwrap_err();
    assert!(matches!(err, Error::ImpossibleObservation { .. }));
    assert!(sure.probs().iter().all(|p| p.is_finite()));
}

#[test]
fn bad_parameters_name_the_field() {
    let bad = SensorModel { range: 2, detection: vec![0.9], false_positive: 0.05 };
    assert!(bad.check().unwrap_err().to_string().contains("detection"));
    let bad = SensorModel { false_positive: 1.0, ..SensorModel::default() };
    assert!(bad.check().unwrap_err().to_string().contains("false_positive"));
    let bad = KernelExperiment { trials: 0, ..KernelExperiment::default() };
    assert!(bad.check().unwrap_err().to_string().contains("trials"));
    let bad = SceneProblem { discount: 1.0, ..SceneProblem::default() };
    assert!(bad.check().unwrap_err().to_string().contains("discount"));
}

/// On the 5x5 training region itself, along the exact policy's own episodes, the learned kernel chooses the
/// exact policy's cell, or one of exactly the same value (the region's symmetric cells tie).
#[test]
fn the_kernel_policy_chooses_what_the_exact_policy_chooses_on_the_training_region() {
    let config = KernelExperiment::quick();
    let region = SceneMap::new(OccupancyGrid::free(5, 5, 1.0).unwrap(), config.sensor.clone()).unwrap();
    let mut exact = ExactScenePolicy::solve(
        &region,
        &config.problem,
        config.solve_precision,
        config.solve_trials,
        Duration::from_secs(60),
    )
    .unwrap();
    assert!(!check_model(&exact.pomdp().model).has_errors());
    let learned = PolicyKernel::learn(&exact, &config.problem, &config.fit).unwrap();
    let mut conv = ConvolutionalPolicy {
        kernel: learned.kernel.clone(),
        travel: TravelWeighting::NONE,
        visible_only: false,
    };
    let cells: Vec<Cell> = exact.cells().collect();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
    let mut checked = 0;
    for episode in 0..40u64 {
        let target = cells[(episode as usize * 7) % cells.len()];
        let mut belief = GridBelief::uniform(region.grid()).unwrap();
        for _ in 0..6 {
            let distances = DistanceField::new(region.grid(), Cell::new(2, 2));
            let ctx = SceneContext { scene: &region, belief: &belief, distances: &distances };
            let e = exact.choose(&ctx).unwrap();
            let k = conv.choose(&ctx).unwrap();
            let q = exact.look_values(&belief, &config.problem).unwrap();
            let value = |c: Cell| q[cells.iter().position(|&x| x == c).unwrap()];
            assert!(
                (value(e) - value(k)).abs() <= 1e-9 * value(e).abs().max(1.0),
                "episode {episode}: exact looks at {e:?} ({}), the kernel at {k:?} ({})",
                value(e),
                value(k)
            );
            checked += 1;
            let obs = region.sensor().sample(region.grid(), e, target, &mut rng);
            belief.update(region.grid(), region.sensor(), e, obs).unwrap();
            if belief.best().1 > 0.97 {
                break;
            }
        }
    }
    assert!(checked >= 40);
}

#[test]
fn a_closed_door_reweights_the_policy_without_resolving() {
    let fine = read_map(concat!(env!("CARGO_MANIFEST_DIR"), "/../../maps/office/office.yaml")).unwrap();
    let layout =
        MapLayout::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../../maps/office/office.layout.yaml"))
            .unwrap();
    // Scene cells of 1 m: 20 x 20 map cells; sight and travel use the map itself.
    let scene = SceneMap::from_map(&fine, 20, SensorModel::default()).unwrap();
    let room = layout.room("room 4").unwrap().cells;
    let in_room = |c: Cell| room.contains(Cell::new(c.x * 20 + 10, c.y * 20 + 10));
    let belief = GridBelief::uniform_where(scene.grid(), in_room).unwrap();
    let corridor = layout.room("corridor").unwrap().cells;
    let robot = Cell::new((corridor.x0 + corridor.x1) / 40, (corridor.y0 + corridor.y1) / 40);
    let kernel = PolicyKernel::from_orbit_weights(2, &[0.9, 0.7, 0.7, 0.4, 0.4, 0.4]).unwrap();
    let mut policy = ConvolutionalPolicy { kernel, travel: TravelWeighting::default(), visible_only: false };
    let open = scene.distances_from(robot);
    let chosen = policy.choose(&SceneContext { scene: &scene, belief: &belief, distances: &open }).unwrap();
    assert!(in_room(chosen), "with the door open the robot goes into room 4, not {chosen:?}");
    // The walls between rooms block sight: no cell of room 4 sees into room 3 or 5.
    for i in 0..scene.grid().len() {
        let c = scene.grid().cell(i);
        if in_room(c) {
            for &v in scene.view(c) {
                let seen = scene.grid().cell(v as usize);
                let fine_seen = Cell::new(seen.x * 20 + 10, seen.y * 20 + 10);
                let other = layout.room_of(fine_seen).map(|r| r.name.as_str());
                assert!(
                    !matches!(other, Some("room 3") | Some("room 5")),
                    "{c:?} in room 4 sees {seen:?} in {other:?}"
                );
            }
        }
    }
    let mut closed = fine.clone();
    layout.close_door(&mut closed, "door 4").unwrap();
    let closed_scene = SceneMap::from_map(&closed, 20, SensorModel::default()).unwrap();
    let distances = closed_scene.distances_from(robot);
    let chosen = policy
        .choose(&SceneContext { scene: &closed_scene, belief: &belief, distances: &distances })
        .unwrap();
    assert!(
        distances.reachable(chosen) && !in_room(chosen),
        "door closed: {chosen:?} must be outside room 4"
    );
}

#[test]
fn the_kernel_experiment_is_deterministic_for_a_seed() {
    let config = KernelExperiment { trials: 12, ..KernelExperiment::quick() };
    let a = config.run(&|_, _| {}).unwrap();
    let b = config.run(&|_, _| {}).unwrap();
    assert_eq!(a.output.rows, b.output.rows);
    assert_eq!(a.kernel, b.kernel);
    let csv = a.output.csv();
    assert!(csv.starts_with("series,x,mean,ci_low,ci_high,n\n"));
    for series in ["convolutional", "greedy", "convolutional_distance", "greedy_distance"] {
        assert_eq!(a.output.series(series).len(), config.accuracies.len(), "{series}");
    }
}

#[test]
fn a_far_detection_raises_the_cells_around_it_and_the_exchange_carries_it() {
    let scene = SceneMap::new(OccupancyGrid::free(9, 9, 1.0).unwrap(), SensorModel::default()).unwrap();
    let grid = scene.grid();
    let mut belief = GridBelief::uniform(grid).unwrap();
    let at = Cell::new(7, 7);
    let l = scene.sensor().far_detection(grid, at, 10.0).unwrap();
    belief.update_with_likelihood(&l, || "far".into()).unwrap();
    let total: f64 = belief.probs().iter().sum();
    assert!((total - 1.0).abs() < 1e-12);
    // 9 cells at 10x of 81: each 10 / (9 * 10 + 72).
    assert!((belief.prob(at) - 10.0 / 162.0).abs() < 1e-12, "{}", belief.prob(at));
    assert!((belief.prob(Cell::new(8, 8)) - belief.prob(at)).abs() < 1e-15);
    assert!((belief.prob(Cell::new(0, 0)) - 1.0 / 162.0).abs() < 1e-12);
    // The same evidence through the exchange gives the same belief.
    let mut ex = BeliefExchange::new(0, 2, &GridBelief::uniform(grid).unwrap());
    ex.observe_likelihood(&l);
    let b = ex.belief(grid).unwrap();
    assert!(b.probs().iter().zip(belief.probs()).all(|(a, b)| (a - b).abs() < 1e-12));
    for bad in [0.5, f64::NAN, f64::INFINITY] {
        let e = scene.sensor().far_detection(grid, at, bad).unwrap_err().to_string();
        assert!(e.contains("far_detection.ratio"), "{e}");
    }
}

#[test]
fn the_kernel_summed_over_what_each_cell_sees_is_the_convolution_on_an_open_grid_and_stops_at_walls() {
    let kernel = PolicyKernel::from_orbit_weights(2, &[1.0, 0.8, 0.7, 0.5, 0.4, 0.3]).unwrap();
    let weights: Vec<f64> = (0..81).map(|i| 1.0 + (i % 7) as f64).collect();
    let b = GridBelief::from_weights(&OccupancyGrid::free(9, 9, 1.0).unwrap(), &weights).unwrap();
    // Open grid, a sensor that sees the whole 5x5 window: the two agree.
    let open = SceneMap::new(OccupancyGrid::free(9, 9, 1.0).unwrap(), SensorModel::default()).unwrap();
    let (full, visible) = (kernel.convolve(&b, &open), kernel.convolve_visible(&b, &open));
    for (a, v) in full.iter().zip(&visible) {
        assert!((a - v).abs() < 1e-12, "{a} vs {v}");
    }
    // A wall along column 4: a cell next to it gains nothing from the belief behind it.
    let mut walled = OccupancyGrid::free(9, 9, 1.0).unwrap();
    (0..9).for_each(|y| walled.set(Cell::new(4, y), hri_nav::OCCUPIED));
    let walled = SceneMap::new(walled, SensorModel::default()).unwrap();
    let b = GridBelief::uniform(walled.grid()).unwrap();
    let (full, visible) = (kernel.convolve(&b, &walled), kernel.convolve_visible(&b, &walled));
    let next_to_wall = walled.grid().index(Cell::new(3, 4));
    assert!(
        visible[next_to_wall] < full[next_to_wall] - 1e-6,
        "{} vs {}",
        visible[next_to_wall],
        full[next_to_wall]
    );
    assert_eq!(visible[walled.grid().index(Cell::new(4, 4))], f64::NEG_INFINITY);
    // The policies agree on how they weigh travel and score what they see.
    let conv = ConvolutionalPolicy { kernel, travel: TravelWeighting::default(), visible_only: true };
    assert_eq!(conv.travel(), TravelWeighting::default());
    assert_eq!(MostLikely.travel(), TravelWeighting::NONE);
}

#[test]
fn a_kernel_region_names_its_bad_field() {
    let fit = KernelFitParams::default();
    for (region, field) in [
        (KernelRegion { side: 1, ..KernelRegion::default() }, "side"),
        (KernelRegion { precision: 0.0, ..KernelRegion::default() }, "precision"),
        (KernelRegion { trials: 0, ..KernelRegion::default() }, "trials"),
        (KernelRegion { timeout_s: f64::NAN, ..KernelRegion::default() }, "timeout_s"),
    ] {
        let e = region.learn(&SensorModel::default(), &fit).unwrap_err().to_string();
        assert!(e.contains(field), "{field}: {e}");
    }
}
