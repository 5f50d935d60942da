//! IL and LL levels, the joint baseline and the communication layer.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use hri_nav::{Cell, OccupancyGrid};
use hri_pomdp::check_model;
use hri_search::experiments::hierarchy::HierarchyExperiment;
use hri_search::experiments::team::TeamExperiment;
use hri_search::joint::content_prior;
use hri_search::*;
use proptest::prelude::*;
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

fn rewards() -> DecisionRewards {
    DecisionRewards::default()
}

#[test]
fn operator_models_check_name_the_bad_row_and_round_trip_through_json() {
    let models = OperatorModels::default();
    models.check().unwrap();
    let mut bad = models.clone();
    bad.operators[1].confusion[2] = vec![0.5, 0.2, 0.2];
    let msg = bad.check().unwrap_err().to_string();
    assert!(msg.contains("keypoints") && msg.contains("nothing") && msg.contains("0.9"), "{msg}");
    let dir = std::env::temp_dir().join(format!("hri-search-ops-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("ops.json");
    models.write(&path).unwrap();
    assert_eq!(OperatorModels::read(&path).unwrap(), models);
    std::fs::write(&path, "{\"hypotheses\": [\"a\"], ").unwrap();
    let msg = OperatorModels::read(&path).unwrap_err().to_string();
    assert!(msg.contains("ops.json:1:"), "{msg}");
}

#[test]
fn the_ll_policy_evaluation_matches_simulation() {
    let models = OperatorModels::default();
    let prior = [0.2, 0.4, 0.4];
    let ll = RoiPolicy::solve(&models, &rewards(), &prior, 0.01).unwrap();
    assert!(!check_model(&RoiPomdp::build(&models, &rewards(), &prior).unwrap().model).has_errors());
    let stats = &ll.stats;
    for (h, row) in stats.declared.iter().enumerate() {
        let sum: f64 = row.iter().sum();
        assert!((sum - 1.0).abs() < 1e-6, "declarations for content {h} sum to {sum}");
    }
    // Simulate the policy on each content and compare with the exact expansion.
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
    let n = 20_000;
    for content in 0..3 {
        let (mut right, mut cost) = (0usize, 0.0);
        for _ in 0..n {
            let mut b = prior.to_vec();
            loop {
                match ll.decide(&b).unwrap() {
                    Ok(d) => {
                        right += usize::from(d == content);
                        break;
                    }
                    Err(k) => {
                        let op = &models.operators[k];
                        cost += op.cost_s;
                        let u: f64 = rng.random();
                        let mut acc = 0.0;
                        let o = op.confusion[content].iter().position(|p| {
                            acc += p;
                            u < acc
                        });
                        let o = o.unwrap_or(op.outcomes.len() - 1);
                        b.iter_mut().enumerate().for_each(|(s, p)| *p *= op.confusion[s][o]);
                        let z: f64 = b.iter().sum();
                        b.iter_mut().for_each(|p| *p /= z);
                    }
                }
            }
        }
        let simulated = right as f64 / n as f64;
        let exact = stats.declared[content][content];
        assert!((simulated - exact).abs() < 0.01, "content {content}: simulated {simulated}, exact {exact}");
        assert!((cost / n as f64 - stats.cost_s[content]).abs() < 0.002);
    }
    let (tp, fp) = ll.detection_rates();
    assert!(tp > 0.9 && fp < 0.1, "tp {tp}, fp {fp}");
}

#[test]
fn a_perfect_free_operator_makes_the_ll_policy_exact() {
    let mut models = OperatorModels::default();
    models.operators = vec![Operator {
        name: "oracle".into(),
        cost_s: 0.001,
        outcomes: models.hypotheses.clone(),
        confusion: vec![vec![1.0, 0.0, 0.0], vec![0.0, 1.0, 0.0], vec![0.0, 0.0, 1.0]],
    }];
    let ll = RoiPolicy::solve(&models, &rewards(), &[0.3, 0.3, 0.4], 0.001).unwrap();
    for h in 0..3 {
        assert!((ll.stats.declared[h][h] - 1.0).abs() < 1e-9);
        assert!((ll.stats.cost_s[h] - 0.001).abs() < 1e-12, "one look is enough");
    }
    // A perfect operator cannot report `other` for a surely-`target` ROI: an error, the belief unchanged.
    let mut sure = vec![1.0, 0.0, 0.0];
    assert!(matches!(ll.update(&mut sure, 0, 1), Err(Error::ImpossibleObservation { .. })));
    assert_eq!(sure, vec![1.0, 0.0, 0.0]);
    assert!(ll.update(&mut sure, 7, 0).unwrap_err().to_string().contains("operator"));
}

#[test]
fn il_and_joint_models_are_valid_and_sized_as_documented() {
    let models = OperatorModels::default();
    let ll = RoiPolicy::solve(&models, &rewards(), &[0.25, 0.375, 0.375], 0.05).unwrap();
    for n in 1..=4 {
        let il = ImagePomdp::build(n, &ll, &rewards(), 0.7).unwrap();
        assert_eq!(il.model.n_states(), n + 2);
        assert!(!check_model(&il.model).has_errors());
        assert_eq!(JointPomdp::state_count(&models, n), 3usize.pow(n as u32) + 1);
        let prior = content_prior(&models, n, 0.7, &[0.0, 0.5, 0.5]);
        assert!((prior.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        if n <= 3 {
            let joint = JointPomdp::build(&models, &rewards(), n, 0.7, &[0.0, 0.5, 0.5]).unwrap();
            assert!(!check_model(&joint.model).has_errors());
            assert_eq!(joint.model.n_actions(), 3 * n + n + 1);
        }
    }
    assert!(
        JointPomdp::build(&models, &rewards(), 20, 0.7, &[0.0, 0.5, 0.5])
            .unwrap_err()
            .to_string()
            .contains("joint states")
    );
    let il = ImagePolicy::solve(
        ImagePomdp::build(3, &ll, &rewards(), 0.7).unwrap(),
        0.05,
        std::time::Duration::from_secs(10),
    )
    .unwrap();
    let mut b = il.initial_belief();
    il.update(&mut b, 1, true).unwrap();
    assert!((b.iter().sum::<f64>() - 1.0).abs() < 1e-12 && b[1] > 0.9);
}

#[test]
fn the_hierarchy_experiment_reports_every_series_and_its_hierarchical_half_is_deterministic() {
    let config = HierarchyExperiment {
        rois: vec![1, 2],
        episodes: 60,
        joint_timeout_s: 1.0,
        timing_repeats: 1,
        ..HierarchyExperiment::quick()
    };
    let a = config.run(&|_, _| {}).unwrap();
    let b = config.run(&|_, _| {}).unwrap();
    for s in ["hierarchical_time", "joint_time", "hierarchical_accuracy", "joint_accuracy", "joint_states"] {
        assert_eq!(a.series(s).len(), 2, "{s}");
    }
    assert_eq!(a.series("hierarchical_accuracy"), b.series("hierarchical_accuracy"));
    assert_eq!(a.series("joint_states")[1].mean, 10.0);
    assert!(a.series("hierarchical_accuracy").iter().all(|r| r.mean > 0.8));
}

fn observe_all(ex: &mut BeliefExchange, scene: &SceneMap, looks: &[(Cell, SceneObservation)]) {
    for &(c, o) in looks {
        ex.observe(scene.grid(), scene.sensor(), c, scene.view(c), o).unwrap();
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 32, ..ProptestConfig::default() })]

    /// Merging a teammate's evidence gives exactly the belief of one robot that made both robots'
    /// observations, however often and in whatever order the messages arrive.
    #[test]
    fn belief_sharing_counts_each_observation_once(seed in 0u64..1000, drops in proptest::collection::vec(any::<bool>(), 8)) {
        let scene = SceneMap::new(OccupancyGrid::free(7, 7, 1.0).unwrap(), SensorModel::default()).unwrap();
        let prior = GridBelief::uniform(scene.grid()).unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let target = Cell::new(rng.random_range(0..7), rng.random_range(0..7));
        let look = |rng: &mut Xoshiro256PlusPlus| {
            let c = Cell::new(rng.random_range(0..7), rng.random_range(0..7));
            (c, scene.sensor().sample(scene.grid(), c, target, rng))
        };
        let a_looks: Vec<_> = (0..8).map(|_| look(&mut rng)).collect();
        let b_looks: Vec<_> = (0..8).map(|_| look(&mut rng)).collect();
        let mut a = BeliefExchange::new(0, 2, &prior);
        let mut b = BeliefExchange::new(1, 2, &prior);
        let mut sent = Vec::new();
        for (k, &l) in b_looks.iter().enumerate() {
            observe_all(&mut b, &scene, &[l]);
            let m = b.message(k as f64, Some(l.0));
            if !drops[k] {
                sent.push(m);
            }
        }
        sent.push(b.message(99.0, None));
        // Deliver in reverse order, each twice.
        for m in sent.iter().rev() {
            a.receive(m);
            a.receive(m);
        }
        observe_all(&mut a, &scene, &a_looks);
        let mut single = GridBelief::uniform(scene.grid()).unwrap();
        for &(c, o) in a_looks.iter().chain(&b_looks) {
            single.update(scene.grid(), scene.sensor(), c, o).unwrap();
        }
        let merged = a.belief(scene.grid()).unwrap();
        for (x, y) in merged.probs().iter().zip(single.probs()) {
            prop_assert!((x - y).abs() < 1e-9, "merged {} vs single robot {}", x, y);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 32, ..ProptestConfig::default() })]

    /// The running belief of the motion model counts each observation once too: without spreading it is
    /// the static exchange's belief, however messages are lost, repeated or reordered; spreading all of it
    /// gives the distribution it spreads to.
    #[test]
    fn the_motion_models_running_belief_counts_evidence_once(seed in 0u64..1000, drops in proptest::collection::vec(any::<bool>(), 8)) {
        let scene = SceneMap::new(OccupancyGrid::free(6, 6, 1.0).unwrap(), SensorModel::default()).unwrap();
        let prior = GridBelief::uniform(scene.grid()).unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let target = Cell::new(rng.random_range(0..6), rng.random_range(0..6));
        let look = |rng: &mut Xoshiro256PlusPlus| {
            let c = Cell::new(rng.random_range(0..6), rng.random_range(0..6));
            (c, scene.sensor().sample(scene.grid(), c, target, rng))
        };
        let mut a_static = BeliefExchange::new(0, 2, &prior);
        let mut a_moving = BeliefExchange::new(0, 2, &prior).with_motion();
        let mut b = BeliefExchange::new(1, 2, &prior);
        let mut late = Vec::new();
        for &drop in &drops {
            let l = look(&mut rng);
            observe_all(&mut b, &scene, &[l]);
            let m = b.message(0.0, None);
            let mine = look(&mut rng);
            observe_all(&mut a_static, &scene, &[mine]);
            observe_all(&mut a_moving, &scene, &[mine]);
            if drop {
                late.push(m);
            } else {
                for a in [&mut a_static, &mut a_moving] {
                    a.receive(&m);
                    a.receive(&m);
                }
            }
        }
        // Dropped messages arrive late, out of order: each older than a merged one is ignored, and the
        // newest of those merged after the last delivered one brings what they held.
        for m in late.iter().rev() {
            a_static.receive(m);
            a_moving.receive(m);
        }
        let last = b.message(1.0, None);
        a_static.receive(&last);
        a_moving.receive(&last);
        let (x, y) = (a_static.belief(scene.grid()).unwrap(), a_moving.belief(scene.grid()).unwrap());
        for (p, q) in x.probs().iter().zip(y.probs()) {
            prop_assert!((p - q).abs() < 1e-9, "static {} vs running {}", p, q);
        }
        a_static.spread(1.0, &prior).unwrap();
        let unspread = a_static.belief(scene.grid()).unwrap();
        prop_assert_eq!(unspread.probs(), x.probs(), "no motion model: no spreading");
        a_moving.spread(1.0, &prior).unwrap();
        for (p, u) in a_moving.belief(scene.grid()).unwrap().probs().iter().zip(prior.probs()) {
            prop_assert!((p - u).abs() < 1e-12);
        }
        prop_assert!(a_moving.spread(1.5, &prior).is_err());
    }
}

#[test]
fn the_team_experiment_is_deterministic_and_grouped_by_team_size() {
    let config = TeamExperiment { trials: 12, losses: vec![0.0, 0.5], ..TeamExperiment::quick() };
    let a = config.run(&|_, _| {}).unwrap();
    let b = config.run(&|_, _| {}).unwrap();
    assert_eq!(a.rows, b.rows);
    assert!(a.csv().starts_with("series,x,mean,ci_low,ci_high,n,robots\n"));
    for robots in [2, 3] {
        assert_eq!(a.series_in("belief_sharing", robots).len(), 2);
        assert_eq!(a.series_in("ad_hoc", robots).len(), 2);
    }
}

#[test]
fn a_once_per_roi_ll_remembers_which_operators_ran_and_never_repeats_one() {
    let models = OperatorModels { once_per_roi: true, ..OperatorModels::default() };
    let prior = [0.3, 0.3, 0.4];
    let pomdp = RoiPomdp::build(&models, &rewards(), &prior).unwrap();
    // Three hypotheses under each of the 2^3 sets of operators run, and `done`.
    assert_eq!(pomdp.model.states().len(), 3 * 8 + 1);
    assert!(!check_model(&pomdp.model).has_errors());
    let ll = RoiPolicy::solve(&models, &rewards(), &prior, 0.01).unwrap();
    // Every path of the policy's tree ends within three operators, none run twice.
    assert_eq!(ll.stats.truncated, 0.0);
    for (h, row) in ll.stats.declared.iter().enumerate() {
        let sum: f64 = row.iter().sum();
        assert!((sum - 1.0).abs() < 1e-6, "declarations for content {h} sum to {sum}");
    }
    let total: f64 = models.operators.iter().map(|o| o.cost_s).sum();
    assert!(ll.stats.cost_s.iter().all(|&c| c <= total + 1e-12), "{:?} > {total}", ll.stats.cost_s);
    // Walk every outcome sequence: an operator asked for is always one not run yet.
    fn walk(ll: &RoiPolicy, models: &OperatorModels, belief: Vec<f64>, used: u32) {
        if let Err(k) = ll.decide_after(&belief, used).unwrap() {
            assert_eq!(used & (1 << k), 0, "operator {k} asked for again after {used:b}");
            for o in 0..models.operators[k].outcomes.len() {
                let mut b = belief.clone();
                if ll.update(&mut b, k, o).is_ok() {
                    walk(ll, models, b, used | 1 << k);
                }
            }
        }
    }
    walk(&ll, &models, prior.to_vec(), 0);
    // Repeatable operators keep the small model.
    assert_eq!(
        RoiPomdp::build(&OperatorModels::default(), &rewards(), &prior).unwrap().model.states().len(),
        4
    );
    // The hierarchy experiment draws fresh outcomes per run: it refuses once-per-ROI models.
    let exp = hri_search::experiments::hierarchy::HierarchyExperiment {
        models: models.clone(),
        ..Default::default()
    };
    let e = exp.check().unwrap_err().to_string();
    assert!(e.contains("once_per_roi"), "{e}");
    let mut many = models.clone();
    many.operators = (0..7).map(|_| models.operators[0].clone()).collect();
    let e = many.check().unwrap_err().to_string();
    assert!(e.contains("at most 6"), "{e}");
}

#[test]
fn a_once_per_roi_il_remembers_which_rois_were_analysed_and_never_repeats_one() {
    let models = OperatorModels::default();
    let ll = RoiPolicy::solve(&models, &rewards(), &[0.25, 0.375, 0.375], 0.05).unwrap();
    for n in 1..=4usize {
        let pomdp = ImagePomdp::build_once_per_roi(n, &ll, &rewards(), 0.7).unwrap();
        // Each location (n ROIs and `absent`) under each of the 2^n sets of analysed ROIs, and `done`.
        assert_eq!(pomdp.model.states().len(), (n + 1) * (1 << n) + 1);
        assert!(!check_model(&pomdp.model).has_errors(), "{n} ROIs");
        let il = ImagePolicy::solve(pomdp, 0.01, std::time::Duration::from_secs(30)).unwrap();
        // Walk every answer sequence: a ROI asked for is one not analysed yet, and it ends within n.
        fn walk(il: &ImagePolicy, belief: Vec<f64>, analysed: u32, depth: usize, n: usize) {
            assert!(depth <= n, "more analyses than ROIs");
            if let ImageAction::Analyse(i) = il.decide_after(&belief, analysed).unwrap() {
                assert_eq!(analysed & (1 << i), 0, "ROI {i} asked for again after {analysed:b}");
                for said in [false, true] {
                    let mut b = belief.clone();
                    if il.update(&mut b, i, said).is_ok() {
                        walk(il, b, analysed | 1 << i, depth + 1, n);
                    }
                }
            }
        }
        walk(&il, il.initial_belief(), 0, 0, n);
    }
    assert!(
        ImagePomdp::build_once_per_roi(9, &ll, &rewards(), 0.7)
            .unwrap_err()
            .to_string()
            .contains("at most 8")
    );
    assert_eq!(ImagePomdp::build(3, &ll, &rewards(), 0.7).unwrap().model.states().len(), 5);
}

#[test]
fn a_running_belief_stays_finite_when_evidence_rules_cells_out() {
    // A perfect sensor: seeing nothing rules the cells in view out (log-likelihood -inf there).
    let sensor = SensorModel { range: 1, detection: vec![1.0, 1.0], false_positive: 0.0 };
    let scene = SceneMap::new(OccupancyGrid::free(5, 5, 1.0).unwrap(), sensor).unwrap();
    let prior = GridBelief::uniform(scene.grid()).unwrap();
    let mut b = BeliefExchange::new(1, 2, &prior);
    let mut a_static = BeliefExchange::new(0, 2, &prior);
    let mut a_moving = BeliefExchange::new(0, 2, &prior).with_motion();
    for from in [Cell::new(0, 0), Cell::new(4, 4)] {
        observe_all(&mut b, &scene, &[(from, SceneObservation::Nothing)]);
        let m = b.message(0.0, None);
        a_static.receive(&m);
        a_moving.receive(&m);
    }
    let (x, y) = (a_static.belief(scene.grid()).unwrap(), a_moving.belief(scene.grid()).unwrap());
    for (p, q) in x.probs().iter().zip(y.probs()) {
        assert!(q.is_finite() && (p - q).abs() < 1e-12, "static {p} vs running {q}");
    }
    assert_eq!(y.probs()[scene.grid().index(Cell::new(0, 0))], 0.0);
}

#[test]
fn an_operator_from_counts_adds_the_pseudo_count_to_every_cell_and_refuses_bad_counts() {
    let outcomes = vec!["target".to_string(), "other".to_string()];
    let counts = vec![vec![8.0, 2.0], vec![0.0, 10.0]];
    let raw = hri_search::Operator::from_counts("colour", 0.01, outcomes.clone(), &counts, 0.0).unwrap();
    assert_eq!(raw.confusion, vec![vec![0.8, 0.2], vec![0.0, 1.0]]);
    let laplace = hri_search::Operator::from_counts("colour", 0.01, outcomes.clone(), &counts, 1.0).unwrap();
    assert_eq!(laplace.confusion, vec![vec![0.75, 0.25], vec![1.0 / 12.0, 11.0 / 12.0]]);
    let e = hri_search::Operator::from_counts("colour", 0.01, outcomes.clone(), &counts, -1.0).unwrap_err();
    assert!(e.to_string().contains("pseudo_count"), "{e}");
    let e =
        hri_search::Operator::from_counts("colour", 0.01, outcomes, &[vec![f64::NAN, 1.0]], 1.0).unwrap_err();
    assert!(e.to_string().contains("counts"), "{e}");
}
