//! What a question is worth in seconds of search: the search-time model, the learned answer time, and a
//! question's value by the person's reliability.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use hri_feedback::{HumanQuery, Question};
use hri_nav::OccupancyGrid;
use hri_runtime::asking::{AnswerTimes, AskParams, SearchModel, expected_search_s};
use hri_runtime::decision::Room;

#[test]
fn the_search_time_visits_places_by_mass_per_second() {
    let p = AskParams { detour: 1.0, speed_mps: 1.0, look_s: 1.0, ..AskParams::default() };
    // Sure it is 5 m away: 5 s of driving and a look.
    assert!((expected_search_s(&p, (0.0, 0.0), &[(5.0, 0.0)], &[1.0]) - 6.0).abs() < 1e-12);
    // Half 1 m east, half 3 m west: east first (0.5 per 2 s), then 4 m back west: 0.5·2 + 0.5·(2 + 5).
    let t = expected_search_s(&p, (0.0, 0.0), &[(1.0, 0.0), (-3.0, 0.0)], &[0.5, 0.5]);
    assert!((t - 4.5).abs() < 1e-12, "{t}");
    // A place with no mass is never visited; none at all costs nothing.
    assert_eq!(expected_search_s(&p, (0.0, 0.0), &[(1.0, 0.0), (9.0, 0.0)], &[1.0, 0.0]), 2.0);
    assert_eq!(expected_search_s(&p, (0.0, 0.0), &[], &[]), 0.0);
}

#[test]
fn the_answer_time_is_learned_and_bad_parameters_are_named() {
    let p = AskParams::default();
    let mut times = AnswerTimes::default();
    assert_eq!(times.expected(&p), p.answer_s);
    times.seen.extend([20.0, 20.0]);
    // The prior (8 s) worth two answers, and two answers of 20 s.
    assert!((times.expected(&p) - 14.0).abs() < 1e-12);
    let e = AskParams { detour: 0.5, ..p.clone() }.check().unwrap_err().to_string();
    assert!(e.contains("ask.detour"), "{e}");
    let e = AskParams { speed_mps: 0.0, ..p }.check().unwrap_err().to_string();
    assert!(e.contains("ask.speed_mps"), "{e}");
}

#[test]
fn a_question_is_worth_the_drive_it_saves_by_the_persons_reliability() {
    // A 20 x 1 scene grid of 1 m cells: room "west" the first 2 cells, room "east" the last 2.
    let scene = OccupancyGrid::free(20, 1, 1.0).unwrap();
    let rooms = vec![
        Room { name: "west".into(), shares: vec![(0, 1.0), (1, 1.0)] },
        Room { name: "east".into(), shares: vec![(18, 1.0), (19, 1.0)] },
    ];
    let mut probs = vec![0.0; 20];
    for i in [0, 1, 18, 19] {
        probs[i] = 0.25;
    }
    let p = AskParams::default();
    // The robot in the middle: either room is a long drive, and the wrong one first costs the way back.
    let model = SearchModel { params: &p, scene: &scene, rooms: &rooms, from: (10.0, 0.5) };
    let east = Question::YesNoShare { text: "east?".into(), shares: rooms[1].shares.clone() };
    let sure = HumanQuery::new(0.0, 0.99, 1000.0).unwrap();
    let coin = HumanQuery::new(0.0, 0.5, 1000.0).unwrap();
    let v_sure = model.question_value_s(&sure, &probs, &east, 8.0).unwrap();
    let v_coin = model.question_value_s(&coin, &probs, &east, 8.0).unwrap();
    // 9 m either way (38 s with the look), 18 m between: 75 s expected against 38 when told, less 8 s.
    assert!(v_sure > 25.0 && v_sure < 29.0, "a reliable answer saves the drive to the wrong end: {v_sure}");
    assert!((v_coin + 8.0).abs() < 1e-6, "a coin's answer saves nothing and costs its 8 s: {v_coin}");
    // Nothing to learn when the belief is sure.
    let mut certain = vec![0.0; 20];
    certain[19] = 1.0;
    assert!(model.question_value_s(&sure, &certain, &east, 8.0).unwrap() < -7.9);
    // "Which room?" over both: as much as the yes/no here (two rooms), never less.
    let which = Question::ChoiceShare {
        text: "which?".into(),
        options: rooms.iter().map(|r| r.shares.clone()).collect(),
    };
    let v_which = model.question_value_s(&sure, &probs, &which, 8.0).unwrap();
    assert!((v_which - v_sure).abs() < 1e-6, "{v_which} {v_sure}");
}
