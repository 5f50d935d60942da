//! The search-learning experiment (`hri feedback experiment search`) on a short sequence: every series
//! runs, the same seed gives the same table, and the wrong-person variant reports its own rows.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use hri_runtime::experiments::{SERIES, SearchExperiment};
use hri_sim::World;

fn world(seed: u64) -> hri_runtime::Result<World> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../worlds/office-habits.yaml");
    Ok(World::read(path, seed)?)
}

#[test]
fn a_short_sequence_runs_every_series_and_the_same_seed_gives_the_same_table() {
    let config = SearchExperiment {
        sequences: 1,
        missions: 3,
        block: 3,
        max_seconds: 300.0,
        // The room questions too: their answers rebuild the belief with the learner's prior.
        max_questions: 3,
        wrong_person: true,
        ..SearchExperiment::quick()
    };
    let calls = std::sync::atomic::AtomicUsize::new(0);
    let out = config
        .run(&world, &|_, total| {
            assert_eq!(total, SERIES.len());
            calls.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        })
        .unwrap();
    assert_eq!(calls.into_inner(), SERIES.len(), "progress after each sequence");
    assert_eq!(out.name, "search-wrong-person");
    for (name, _) in SERIES {
        let curve = out.series(name);
        assert_eq!(curve.len(), 1, "{name}: one block of 3 missions");
        assert!(curve[0].mean > 0.0 && curve[0].mean <= 300.0, "{name}: {:?}", curve[0]);
        for summary in ["all", "last_third", "wrong_third", "correct"] {
            assert_eq!(out.series(&format!("{name}_{summary}")).len(), 1, "{name}_{summary}");
        }
    }
    let w_h = out.series("w_h")[0].mean;
    assert!(w_h > 0.0 && w_h < 1.0, "arl_gamma's weight: {w_h}");
    let notes = out.notes.join("\n");
    for expected in
        ["targets for arl_gamma", "targets for arl ", "targets with a wrong person", "HL detector model"]
    {
        assert!(notes.contains(expected), "{expected}: {notes}");
    }
    assert_eq!(out.config["missions"], 3);
    let again = config.run(&world, &|_, _| {}).unwrap();
    let table = |o: &hri_feedback::experiments::ExperimentOutput| {
        o.rows.iter().map(|r| (r.series.clone(), r.x, r.mean)).collect::<Vec<_>>()
    };
    assert_eq!(table(&out), table(&again), "the same seed, the same missions");
}
