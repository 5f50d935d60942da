//! Keepaway: conformance, determinism, the referee's start and end, and the baselines' order.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use hri_feedback::*;

#[test]
fn keepaway_conforms_and_replays_from_a_seed() {
    let mut env = Keepaway::new();
    let report = check_env(&mut env, &[1, 2, 3, 4, 5], 500);
    assert!(report.ok(), "{:?}", report.findings);
    let a = play_keepaway(&mut env, 9, hand_coded).unwrap();
    let b = play_keepaway(&mut env, 9, hand_coded).unwrap();
    assert_eq!(a, b);
    let mut short = Keepaway::new();
    short.max_seconds = 0.5;
    let report = check_env(&mut short, &[1, 2], 100);
    assert!(report.ok(), "{:?}", report.findings);
}

#[test]
fn episodes_start_as_the_reference_referee_places_the_players() {
    let mut env = Keepaway::new();
    for seed in 0..20 {
        env.reset(seed);
        let f = env.field();
        // By the first decision the keeper nearest the (-, -) corner has reached the ball there.
        assert!(f.ball.x < -3.0 && f.ball.y < -3.0, "seed {seed}: ball at {:?}", f.ball);
        assert!(f.takers.iter().all(|t| t.y > -2.0), "takers start in the (-, +) corner");
        let obs = env.step(0).map(|t| t.obs);
        assert!(obs.is_ok());
    }
}

#[test]
fn the_observation_has_the_benchmark_variables_in_range() {
    let mut env = Keepaway::new();
    let obs = env.reset(3);
    let v = obs.vars;
    let diag = 20.0 * 2f64.sqrt();
    assert!(v[..11].iter().all(|&d| (0.0..=diag).contains(&d)), "{v:?}");
    assert!(v[11..].iter().all(|&a| (0.0..=180.0).contains(&a)), "{v:?}");
    assert!(v[1] <= v[2] && v[3] <= v[4], "teammates and takers sorted by distance from K1");
}

#[test]
fn baselines_keep_the_published_order_hold_below_random_below_hand_coded() {
    let mut env = Keepaway::new();
    let n = 300;
    let mean = |f: &mut dyn FnMut(u64, &mut Keepaway) -> f64, env: &mut Keepaway| {
        (0..n).map(|s| f(s, env)).sum::<f64>() / n as f64
    };
    let hold = mean(&mut |s, e| play_keepaway(e, s, |_| 0).unwrap(), &mut env);
    let mut state = 12345u64;
    let random = mean(
        &mut |s, e| {
            play_keepaway(e, s, |_| {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                (state % 3) as usize
            })
            .unwrap()
        },
        &mut env,
    );
    let hand = mean(&mut |s, e| play_keepaway(e, s, hand_coded).unwrap(), &mut env);
    assert!(hold < random && random < hand, "hold {hold:.2} s, random {random:.2} s, hand-coded {hand:.2} s");
}
