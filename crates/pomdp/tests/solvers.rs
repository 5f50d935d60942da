//! Solvers: bounds bracket each other, SARSOP closes the small models, and its policy simulates to its bound.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;

use hri_pomdp::solvers::{blind_lower_bound, fast_informed_bound, mdp_value_iteration};
use hri_pomdp::{
    BlindSolver, BoundParams, FibSolver, PolicyAgent, Pomdp, QmdpSolver, Sarsop, SarsopParams, Simulation,
    Solver, StopReason,
};

fn load(name: &str) -> Pomdp {
    Pomdp::from_path(common::model_path(name)).unwrap()
}

#[test]
fn bounds_are_ordered_blind_sarsop_fib_qmdp() {
    for name in ["tiger.95.POMDP", "shuttle.95.POMDP", "cheese.95.POMDP", "4x3.95.POMDP", "network.pomdp"] {
        let m = load(name);
        let b0 = m.initial_belief();
        let blind = BlindSolver::default().solve(&m).unwrap().info.value;
        let qmdp = QmdpSolver::default().solve(&m).unwrap().info.value;
        let fib = FibSolver::default().solve(&m).unwrap().info.value;
        let params =
            SarsopParams { timeout: Some(std::time::Duration::from_secs(2)), ..SarsopParams::default() };
        let s = Sarsop::new(params).solve(&m).unwrap();
        let (lb, ub) = (s.info.last.lower_bound, s.info.last.upper_bound);
        assert!(blind <= lb + 1e-9, "{name}: blind {blind} > lb {lb}");
        assert!(lb <= ub + 1e-9, "{name}: lb {lb} > ub {ub}");
        assert!(ub <= fib + 1e-9, "{name}: ub {ub} > fib {fib}");
        assert!(fib <= qmdp + 1e-9, "{name}: fib {fib} > qmdp {qmdp}");
        // The policy's value at b0 is the lower bound.
        assert!((s.policy.best(b0).value - lb).abs() < 1e-9, "{name}");
    }
}

/// SARSOP's reference values (REFERENCE.md) for the models it closes to 1e-3.
#[test]
fn closes_the_small_models_to_the_reference_value() {
    for (name, reference) in [
        ("tiger.95.POMDP", 19.3711),
        ("shuttle.95.POMDP", 32.889),
        ("cheese.95.POMDP", 3.48525),
        ("4x3.95.POMDP", 1.88988),
        ("RockSample_4_4.pomdp", 17.9245),
    ] {
        let m = load(name);
        let params =
            SarsopParams { timeout: Some(std::time::Duration::from_secs(60)), ..SarsopParams::default() };
        let s = Sarsop::new(params).solve(&m).unwrap();
        assert_eq!(s.info.stop, StopReason::Precision, "{name}");
        assert!(s.info.last.gap <= 1e-3);
        assert!(
            s.info.last.lower_bound >= reference - 2e-3,
            "{name}: {} vs {reference}",
            s.info.last.lower_bound
        );
        assert!(
            s.info.last.upper_bound <= reference + 2e-3,
            "{name}: {} vs {reference}",
            s.info.last.upper_bound
        );
    }
}

#[test]
fn sarsop_policy_simulates_to_its_value() {
    let m = load("cheese.95.POMDP");
    let s = Sarsop::default().solve(&m).unwrap();
    let sim = Simulation::for_model(&m, 1e-3).unwrap();
    let eval = sim.evaluate(&m, || PolicyAgent::new(&s.policy), 2000, 1, true).unwrap();
    let r = eval.discounted_return;
    assert!(r.ci_low <= s.info.last.upper_bound && s.info.last.lower_bound - 0.05 <= r.ci_high, "{r:?}");
}

#[test]
fn progress_is_reported_and_history_kept() {
    let m = load("Hallway.pomdp");
    let params = SarsopParams {
        timeout: Some(std::time::Duration::from_millis(600)),
        progress_interval: std::time::Duration::from_millis(100),
        ..SarsopParams::default()
    };
    let mut rows = Vec::new();
    let s = Sarsop::new(params).solve_with_progress(&m, &mut |p| rows.push(*p)).unwrap();
    assert_eq!(s.info.stop, StopReason::Timeout);
    assert!(rows.len() >= 3, "{}", rows.len());
    for w in rows.windows(2) {
        assert!(w[1].lower_bound >= w[0].lower_bound - 1e-9, "lower bound fell: {w:?}");
        assert!(w[1].upper_bound <= w[0].upper_bound + 1e-9, "upper bound rose: {w:?}");
    }
}

#[test]
fn params_name_the_bad_field() {
    for (params, field) in [
        (SarsopParams { precision: 0.0, ..SarsopParams::default() }, "precision"),
        (SarsopParams { prune_growth: 1.0, ..SarsopParams::default() }, "prune_growth"),
        (SarsopParams { trial_improvement: 1.5, ..SarsopParams::default() }, "trial_improvement"),
        (SarsopParams { max_depth: 0, ..SarsopParams::default() }, "max_depth"),
        (SarsopParams { margin: 0.0, ..SarsopParams::default() }, "margin"),
    ] {
        let err = params.check().unwrap_err().to_string();
        assert!(err.contains(&format!("`{field}`")), "{err}");
    }
    let bad = BoundParams { tolerance: -1.0, ..BoundParams::default() };
    assert!(bad.check().unwrap_err().to_string().contains("`tolerance`"));
}

#[test]
fn bound_functions_agree_on_rocksample() {
    let m = load("RockSample_4_4.pomdp");
    let p = BoundParams::default();
    let mdp = mdp_value_iteration(&m, &p).unwrap();
    let fib = fast_informed_bound(&m, &mdp, &p).unwrap();
    let blind = blind_lower_bound(&m, &p).unwrap();
    let b0 = m.initial_belief();
    let best = |vs: &[hri_pomdp::AlphaVector]| {
        vs.iter().map(|v| b0.dot(&v.values)).fold(f64::NEG_INFINITY, f64::max)
    };
    let (q, f, l) =
        (best(&mdp.alpha_vectors(m.n_states())), best(&fib.alpha_vectors(m.n_states())), best(&blind));
    assert!(l <= 17.9245 && 17.9245 <= f && f <= q, "{l} {f} {q}");
}

#[test]
fn dropping_small_probabilities_keeps_the_bounds_valid() {
    // Bounds from different runs must bracket each other: each run's bounds are valid for the same model.
    let m = load("Hallway2.pomdp");
    let run = |floor: f64| {
        let params = SarsopParams {
            timeout: Some(std::time::Duration::from_millis(1500)),
            belief_floor: floor,
            ..SarsopParams::default()
        };
        let s = Sarsop::new(params).solve(&m).unwrap();
        (s.info.last.lower_bound, s.info.last.upper_bound)
    };
    let (exact_lb, exact_ub) = run(0.0);
    let (coarse_lb, coarse_ub) = run(1e-6);
    assert!(
        coarse_lb <= exact_ub + 1e-9 && exact_lb <= coarse_ub + 1e-9,
        "{exact_lb} {exact_ub} {coarse_lb} {coarse_ub}"
    );
    assert!(SarsopParams { belief_floor: 0.5, ..SarsopParams::default() }.check().is_err());
}
