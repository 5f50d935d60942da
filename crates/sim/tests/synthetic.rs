//! The vision engine on the simulated camera: an object seen moving is learned and later recognised still.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use hri_sim::World;
use hri_sim::synthetic::{MotionCheckParams, motion_bootstrap_check};

#[test]
fn an_object_seen_moving_is_learned_and_recognised_later_when_still() {
    let world = World::office(1).unwrap();
    for seed in [1, 2] {
        let c = motion_bootstrap_check(&world, &MotionCheckParams { seed, ..MotionCheckParams::default() })
            .unwrap();
        println!("{c:?}");
        assert!(c.passed(), "seed {seed}: {c:?}");
        assert!((c.later_columns.0 - c.later_columns.1).abs() < 3.0, "{c:?}");
    }
    // Nothing moves: nothing is learned.
    let c =
        motion_bootstrap_check(&world, &MotionCheckParams { step_m: 0.0, ..MotionCheckParams::default() })
            .unwrap();
    assert_eq!(c.learned, 0, "{c:?}");
    assert!(!c.passed());
}
