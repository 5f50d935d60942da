//! The integrated mission on the built-in office: it finds the target, deterministically for a seed, with and
//! without the person, and copes with the door that closes.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::Path;

use hri_sim::*;

fn maps() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../maps"))
}

#[test]
fn the_robot_finds_the_target_and_the_same_seed_gives_the_same_run() {
    let params = MissionParams::default();
    for seed in 1..=4 {
        let world = World::office(maps(), seed).unwrap();
        let a = run_mission(&world, &params, seed, &mut |_| {}).unwrap();
        assert!(a.found, "seed {seed}: {:?}", a.events.last());
        assert!(a.analyses >= 1 && a.distance_m > 0.0);
        if seed == 1 {
            let b = run_mission(&world, &params, seed, &mut |_| {}).unwrap();
            assert_eq!(a, b);
            // This run lasts past 90 s: door 4 closed under it and the planners carried on.
            assert!(a.events.iter().any(|e| e.what.contains("door 4 closes")), "{:?}", a.events);
        }
    }
}

#[test]
fn without_a_person_to_ask_it_still_finds_the_target_by_looking() {
    let world = World::office(maps(), 2).unwrap();
    let params = MissionParams { max_questions: 0, ..MissionParams::default() };
    let r = run_mission(&world, &params, 2, &mut |_| {}).unwrap();
    assert!(r.questions.is_empty());
    assert!(r.found, "{:?}", r.events.last());
    let bad = MissionParams { declare_at: 1.5, ..MissionParams::default() };
    assert!(run_mission(&world, &bad, 2, &mut |_| {}).unwrap_err().to_string().contains("declare_at"));
}
