//! Simulated teachers, the gamma delay model, credit assignment and the merge.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use hri_feedback::*;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

#[test]
fn the_gamma_delay_samples_match_its_cdf_and_its_scale_is_recovered() {
    let d = GammaDelay::default();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    let samples: Vec<f64> = (0..50_000).map(|_| d.sample(&mut rng)).collect();
    for x in [0.2, 0.56, 1.0, 2.0] {
        let empirical = samples.iter().filter(|&&s| s <= x).count() as f64 / samples.len() as f64;
        assert!((empirical - d.cdf(x)).abs() < 0.01, "F({x}): {empirical} vs {}", d.cdf(x));
    }
    let fit = d.fit_scale(&samples).unwrap();
    assert!((fit.scale - 0.28).abs() < 0.005, "{}", fit.scale);
    assert!(GammaDelay { shape: 0, scale: 1.0 }.check().unwrap_err().to_string().contains("delay.shape"));
}

#[test]
fn credit_goes_to_the_current_decision_or_spreads_by_the_delay() {
    let times = [0.0, 0.1, 0.2, 0.3, 1.5];
    let none = credit(&times, 0.45, None);
    assert_eq!(none, vec![0.0, 0.0, 0.0, 1.0, 0.0]);
    let d = GammaDelay::default();
    let spread = credit(&times, 0.45, Some(&d));
    assert!((spread.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    assert_eq!(spread[4], 0.0, "a later decision gets nothing");
    assert!(spread[0] > 0.0 && spread[3] > 0.0);
    // The delays peak at 0.28 s: the decisions made 0.15 to 0.35 s before the arrival get the most.
    let best = (0..5).fold(0, |b, i| if spread[i] > spread[b] { i } else { b });
    assert!(best == 1 || best == 2, "{spread:?}");
    assert!(spread[3] < spread[best], "the current decision, 0.15 s old, gets less than the peak");
}

#[test]
fn teachers_are_right_with_their_consistency_and_wrong_on_purpose_when_told() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(2);
    let teacher = SimulatedTeacher {
        params: TeacherParams { consistency: 0.8, rate: 1.0, ..TeacherParams::default() },
    };
    let n = 20_000;
    let yes = (0..n).filter(|_| teacher.watch(0, 0.0, 1, 1, &mut rng).unwrap().value > 0.0).count();
    assert!(((yes as f64 / n as f64) - 0.8).abs() < 0.01);
    let liar = SimulatedTeacher {
        params: TeacherParams {
            consistency: 1.0,
            rate: 1.0,
            wrong_from: Some(5),
            wrong_until: Some(10),
            ..TeacherParams::default()
        },
    };
    assert_eq!(liar.watch(4, 0.0, 2, 2, &mut rng).unwrap().value, 1.0);
    assert_eq!(liar.watch(7, 0.0, 2, 2, &mut rng).unwrap().value, -1.0);
    assert_eq!(liar.watch(10, 0.0, 2, 2, &mut rng).unwrap().value, 1.0);
    let f = liar.watch(0, 3.0, 0, 1, &mut rng).unwrap();
    assert!(f.arrives_at > f.decided_at && f.value == -1.0);
    let quiet = SimulatedTeacher { params: TeacherParams { rate: 0.0, ..TeacherParams::default() } };
    assert!(quiet.watch(0, 0.0, 0, 0, &mut rng).is_none());
}

#[test]
fn the_merge_normalises_both_signals_and_moves_its_weights() {
    let mut merge = Merge::default();
    // R's values are large, H's small; normalised, H's strong preference for action 2 wins at equal weights.
    assert_eq!(merge.choose(&[100.0, 101.0, 100.5], &[-0.01, -0.01, 0.02]), 2);
    // A fully reliable H weighs as much as R; an unreliable one loses its weight, down to the floor.
    merge.revise_towards(1.0, 0.0);
    assert!((merge.w_h - 0.5).abs() < 1e-12 && (merge.w_h + merge.w_r - 1.0).abs() < 1e-12);
    merge.revise_towards(0.2, 0.0);
    assert!(merge.w_h < 0.5, "an unreliable H loses weight");
    for _ in 0..1000 {
        merge.revise_towards(0.0, -1.0);
    }
    assert!((merge.w_h - 0.05).abs() < 1e-12, "{}", merge.w_h);
    // Longer episodes when H was followed tilt the merge towards H.
    let mut tilted = Merge::default();
    tilted.revise_towards(1.0, 0.5);
    assert!(tilted.w_h > 0.5);
}

#[test]
fn fixed_merge_weights_hold_and_bad_weights_are_named() {
    let mut fixed = Merge::fixed(0.3);
    assert!(fixed.check().is_ok());
    fixed.revise_towards(1.0, 1.0);
    fixed.revise_by_gradient(1.0, 0.0, 1.0);
    assert!((fixed.w_h - 0.3).abs() < 1e-12 && (fixed.w_r - 0.7).abs() < 1e-12, "{fixed:?}");
    let named = |m: Merge| m.check().unwrap_err().to_string();
    assert!(named(Merge::fixed(0.99)).contains("merge.w_h"));
    assert!(named(Merge { w_r: 0.6, ..Merge::default() }).contains("sum to 1"));
    assert!(named(Merge { eta: -0.1, ..Merge::default() }).contains("merge.eta"));
    let params = ArlParams { merge: Merge::fixed(0.01), ..ArlParams::default() };
    assert!(params.check().unwrap_err().to_string().contains("merge.w_h"));
}

#[test]
fn agreement_reliability_falls_when_h_stops_agreeing_with_r_and_recovers() {
    let mut rel = AgreementReliability::default();
    // Chance-level agreement at first (R has learned nothing): no evidence against H.
    for _ in 0..50 {
        assert_eq!(rel.observe(1.0 / 3.0, 1.0 / 3.0), 1.0);
    }
    // The two come to agree: H stays reliable.
    let mut rho = 0.0;
    for _ in 0..300 {
        rho = rel.observe(0.85, 1.0 / 3.0);
    }
    assert!(rho > 0.95, "{rho}");
    // The teacher turns wrong: H's model prefers other actions than R's, and within a few dozen episodes
    // its reliability is gone.
    for _ in 0..40 {
        rho = rel.observe(0.1, 1.0 / 3.0);
    }
    assert_eq!(rho, 0.0);
    // Right again: the agreement, and the reliability, come back.
    for _ in 0..60 {
        rho = rel.observe(0.85, 1.0 / 3.0);
    }
    assert!(rho > 0.95, "{rho}");
}

#[test]
fn agreement_never_established_is_no_evidence_against_h() {
    // A reward learner that disagrees with the teacher from the start (kappa below 0, or only slight
    // agreement) may be the one that is wrong: H keeps its full reliability.
    let mut rel = AgreementReliability::default();
    for e in 0..500 {
        let agreement = if e % 2 == 0 { 0.0 } else { 0.45 };
        assert_eq!(rel.observe(agreement, 1.0 / 3.0), 1.0, "episode {e}");
    }
    // A lucky first stretch does not count as a record either: ten episodes of full agreement lift the slow
    // mean to about 0.18, short of fair agreement, so the disagreement that follows takes nothing from H.
    let mut rel = AgreementReliability::default();
    for _ in 0..10 {
        rel.observe(1.0, 1.0 / 3.0);
    }
    for e in 0..100 {
        assert_eq!(rel.observe(0.0, 1.0 / 3.0), 1.0, "episode {e}");
    }
}

#[test]
fn the_delay_model_is_fitted_by_maximum_likelihood_to_reaction_times() {
    let truth = GammaDelay { shape: 2, scale: 0.28 };
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
    let times: Vec<f64> = (0..4000).map(|_| truth.sample(&mut rng)).collect();
    let fit = GammaDelay::fit(&times).unwrap();
    assert_eq!(fit.shape, 2);
    assert!((fit.scale - 0.28).abs() < 0.01, "scale {}", fit.scale);
    let slow = GammaDelay { shape: 5, scale: 0.1 };
    let times: Vec<f64> = (0..4000).map(|_| slow.sample(&mut rng)).collect();
    assert_eq!(GammaDelay::fit(&times).unwrap().shape, 5);
    assert_eq!(GammaDelay::fit(&[f64::NAN, -1.0]), None);
}

#[test]
fn tetris_learning_takes_any_teacher_and_stops_when_it_quits() {
    struct Quitter(usize);
    impl Teacher for Quitter {
        fn watch(&mut self, d: &Decision<'_>, _: &mut dyn rand::Rng) -> TeacherAction {
            assert!((d.view)().contains('@'), "the view marks the placement");
            self.0 += 1;
            if self.0 > 300 {
                TeacherAction::Quit
            } else {
                TeacherAction::Say(Feedback { value: 1.0, decided_at: d.time, arrives_at: d.time + 0.3 })
            }
        }
    }
    let params = TetrisArlParams { method: Method::ArlGamma, ..TetrisArlParams::default() };
    let mut games = 0;
    let run = train_tetris_with(&params, 100, 1, &mut Quitter(0), &mut |_, _| games += 1).unwrap();
    assert!(run.quit);
    assert_eq!(run.lines.len(), games);
    assert!(run.feedback >= 200);
    // This teacher gives no reaction times: the prior is kept.
    assert_eq!(run.delay, Some(params.delay_prior));
}

#[test]
fn the_gamma_methods_fit_the_simulated_teachers_delay() {
    let params =
        TetrisArlParams { method: Method::ArlGamma, calibration_trials: 400, ..TetrisArlParams::default() };
    let run = train_tetris_arl(&params, 1, 2).unwrap();
    let fit = run.delay.unwrap();
    assert!((fit.mean() - 0.56).abs() < 0.08, "{fit:?}");
    let plain = train_tetris_arl(&TetrisArlParams { method: Method::Arl, ..params }, 1, 2).unwrap();
    assert_eq!(plain.delay, None);
}

#[test]
fn a_panel_of_teachers_with_different_consistency_and_delay_teaches_tetris() {
    let careful = TeacherParams {
        consistency: 0.95,
        rate: 0.05,
        delay: GammaDelay { shape: 2, scale: 0.2 },
        ..TeacherParams::default()
    };
    let hasty = TeacherParams {
        consistency: 0.7,
        rate: 0.1,
        delay: GammaDelay { shape: 3, scale: 0.4 },
        ..TeacherParams::default()
    };
    let mut panel = TeacherPanel::new(vec![careful, hasty]).unwrap();
    let params =
        TetrisArlParams { method: Method::ArlGamma, calibration_trials: 200, ..TetrisArlParams::default() };
    let run = train_tetris_with(&params, 40, 3, &mut panel, &mut |_, _| {}).unwrap();
    assert!(run.feedback > 0);
    // The fitted delay sits between the two teachers' means (0.4 s and 1.2 s).
    let mean = run.delay.unwrap().mean();
    assert!(mean > 0.5 && mean < 1.1, "{mean}");
    assert!(TeacherPanel::new(vec![]).is_err());
    assert!(TeacherPanel::new(vec![TeacherParams { consistency: 2.0, ..TeacherParams::default() }]).is_err());
}

#[test]
fn a_teacher_who_leaves_says_nothing_from_then_on() {
    let t = SimulatedTeacher {
        params: TeacherParams { rate: 1.0, leaves_after: Some(5), ..TeacherParams::default() },
    };
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(2);
    assert!(t.watch(4, 0.0, 0, 0, &mut rng).is_some());
    assert!((5..10).all(|e| t.watch(e, 0.0, 0, 0, &mut rng).is_none()));
}
