//! Tile coding, SMDP Sarsa(λ), and the Keepaway learner against the fixed keepers.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use hri_feedback::experiments::keepaway::KeepawayExperiment;
use hri_feedback::*;

#[test]
fn tile_coding_activates_one_tile_per_tiling_per_variable() {
    let coder = TileCoder::keepaway();
    let mut tiles = Vec::new();
    coder.active(&[5.0; 13], &mut tiles);
    assert_eq!(tiles.len(), 13 * 32);
    assert!(tiles.iter().all(|&t| t < coder.len()));
    let mut near = Vec::new();
    coder.active(&[5.1; 13], &mut near);
    let shared = tiles.iter().filter(|t| near.contains(t)).count();
    assert!(shared > 13 * 28, "nearby states share most tiles ({shared})");
    let mut out_of_range = Vec::new();
    coder.active(&[1e9; 13], &mut out_of_range);
    assert!(out_of_range.iter().all(|&t| t < coder.len()), "values are clamped");
    assert!(TileCoder::new(vec![0.0], vec![1.0], vec![0.0], 4).unwrap_err().to_string().contains("widths"));
    assert!(
        SarsaParams { alpha: 0.0, ..SarsaParams::default() }
            .check()
            .unwrap_err()
            .to_string()
            .contains("alpha")
    );
}

#[test]
fn the_keepaway_learner_beats_always_hold_and_random_and_is_seeded() {
    let train = || {
        let mut learner = SarsaLambda::new(TileCoder::keepaway(), 3, SarsaParams::default()).unwrap();
        train_keepaway(&mut learner, 1500, 3).unwrap()
    };
    let curve = train();
    assert_eq!(curve, train(), "the same seed trains the same learner");
    let late = curve[1000..].iter().sum::<f64>() / 500.0;
    let mut env = Keepaway::new();
    let hold = (0..300).map(|s| play_keepaway(&mut env, 10_000 + s, |_| 0).unwrap()).sum::<f64>() / 300.0;
    let mut state = 99u64;
    let random = (0..300)
        .map(|s| {
            play_keepaway(&mut env, 10_000 + s, |_| {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                (state % 3) as usize
            })
            .unwrap()
        })
        .sum::<f64>()
        / 300.0;
    assert!(
        late > hold * 1.5 && late > random,
        "learner {late:.2} s, hold {hold:.2} s, random {random:.2} s"
    );
}

#[test]
fn the_keepaway_experiment_reports_its_series_deterministically() {
    let config = KeepawayExperiment {
        seeds: 2,
        episodes: 200,
        block: 100,
        oracle_episodes: 300,
        baseline_episodes: 50,
        ..KeepawayExperiment::quick()
    };
    let a = config.run(&|_, _| {}).unwrap();
    let b = config.run(&|_, _| {}).unwrap();
    assert_eq!(a.rows, b.rows);
    for s in [
        "r_only",
        "h_only",
        "arl",
        "arl_gamma",
        "tamer_rl",
        "policy_shaping",
        "w_h",
        "w_r",
        "random",
        "hold",
        "hand_coded",
    ] {
        assert_eq!(a.series(s).len(), config.episodes / config.block, "{s}");
    }
}
