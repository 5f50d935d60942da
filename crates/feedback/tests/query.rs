//! Asking for help: information gain of questions, asking only when worth it, merging answers, learning
//! the person's reliability. The beliefs are HL-search-like: a target's cell over rooms of a grid.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use hri_feedback::*;

/// A 4-room world of 10 cells each; the belief puts `room_mass[r]` uniformly over room r.
fn belief(room_mass: [f64; 4]) -> Vec<f64> {
    (0..40).map(|i| room_mass[i / 10] / 10.0).collect()
}

fn room(r: usize) -> Question {
    Question::YesNo { text: format!("is the target in room {r}?"), states: (r * 10..r * 10 + 10).collect() }
}

#[test]
fn the_best_question_splits_the_mass_and_a_useless_person_is_never_asked() {
    let person = HumanQuery::new(0.05, 0.9, 10.0).unwrap();
    let b = belief([0.5, 0.2, 0.2, 0.1]);
    let candidates: Vec<Question> = (0..4).map(room).collect();
    let d = person.best_question(&b, &candidates).unwrap().unwrap();
    assert_eq!(d.question, 0, "room 0 holds half the mass");
    assert!(d.ask && d.gain > 0.05);
    let which = Question::Choice {
        text: "which room?".into(),
        options: (0..4).map(|r| (r * 10..r * 10 + 10).collect()).collect(),
    };
    assert!(
        person.information_gain(&b, &which).unwrap() > d.gain,
        "a choice among rooms tells more than yes/no"
    );
    let coin = HumanQuery::new(0.05, 0.5, 10.0).unwrap();
    assert!(coin.information_gain(&b, &room(0)).unwrap() < 1e-12);
    assert!(!coin.best_question(&b, &candidates).unwrap().unwrap().ask);
    let sure = belief([1.0, 0.0, 0.0, 0.0]);
    assert!(
        !person.best_question(&sure, &candidates).unwrap().unwrap().ask,
        "nothing to learn from a certain belief"
    );
}

#[test]
fn answers_update_the_belief_by_the_reliability() {
    let person = HumanQuery::new(0.0, 0.8, 100.0).unwrap();
    let mut b = belief([0.25; 4]);
    person.update(&mut b, &room(2), 1).unwrap();
    assert!((b.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    let in_room: f64 = b[20..30].iter().sum();
    assert!((in_room - 0.25 * 0.8 / (0.25 * 0.8 + 0.75 * 0.2)).abs() < 1e-9, "{in_room}");
    assert!(person.update(&mut b, &room(2), 5).is_err());
    assert!(person.information_gain(&[0.5, 0.6], &room(0)).is_err(), "not a distribution");
}

#[test]
fn the_reliability_is_learned_from_outcomes() {
    let mut person = HumanQuery::new(0.05, 0.5, 2.0).unwrap();
    for k in 0..1000 {
        person.record_outcome(k % 5 != 0);
    }
    assert!((person.reliability() - 0.8).abs() < 0.01, "{}", person.reliability());
}

#[test]
fn a_question_about_states_partly_in_the_region_weighs_each_by_its_share() {
    let person = HumanQuery::new(0.0, 0.8, 100.0).unwrap();
    // Shares of 1 and 0 are the plain yes/no question, to the last bit.
    let whole = Question::YesNoShare { text: "room 2?".into(), shares: (20..30).map(|s| (s, 1.0)).collect() };
    let (mut a, mut b) = (belief([0.4, 0.3, 0.2, 0.1]), belief([0.4, 0.3, 0.2, 0.1]));
    person.update(&mut a, &room(2), 1).unwrap();
    person.update(&mut b, &whole, 1).unwrap();
    assert_eq!(a, b);
    assert_eq!(person.information_gain(&a, &room(2)).unwrap(), person.information_gain(&a, &whole).unwrap());
    // From a state half in the region a yes is as likely as a no (0.5, against 0.2 from one outside it);
    // from one wholly in it, 0.8.
    let half = Question::YesNoShare { text: "room 0?".into(), shares: vec![(0, 1.0), (1, 0.5)] };
    let mut p = vec![1.0 / 3.0; 3];
    person.update(&mut p, &half, 1).unwrap();
    assert!((p[1] / p[2] - 2.5).abs() < 1e-12, "{p:?}");
    assert!((p[0] / p[2] - 4.0).abs() < 1e-12, "{p:?}");
    assert_eq!(half.region_share(3), vec![1.0, 0.5, 0.0]);
    // Bad shares are clamped rather than trusted.
    let odd = Question::YesNoShare { text: "?".into(), shares: vec![(0, f64::NAN), (1, 7.0)] };
    assert_eq!(odd.region_share(3), vec![0.0, 1.0, 0.0]);
}

#[test]
fn a_choice_among_rooms_with_shares_weighs_each_answer_by_the_reliability() {
    let person = HumanQuery::new(0.0, 0.8, 100.0).unwrap();
    // Whole rooms: the same as the plain choice, to the last bit.
    let plain = Question::Choice {
        text: "which room?".into(),
        options: (0..4).map(|r| (r * 10..r * 10 + 10).collect()).collect(),
    };
    let shared = Question::ChoiceShare {
        text: "which room?".into(),
        options: (0..4).map(|r| (r * 10..r * 10 + 10).map(|s| (s, 1.0)).collect()).collect(),
    };
    let (mut a, mut b) = (belief([0.4, 0.3, 0.2, 0.1]), belief([0.4, 0.3, 0.2, 0.1]));
    person.update(&mut a, &plain, 2).unwrap();
    person.update(&mut b, &shared, 2).unwrap();
    assert_eq!(a, b);
    // "Room 2": its states 0.8 / (0.2 / 3) = 12 times as likely as before against the others'.
    let before = belief([0.4, 0.3, 0.2, 0.1]);
    assert!(((a[25] / before[25]) / (a[5] / before[5]) - 12.0).abs() < 1e-9);
    // A state half in option 0 and half in no option (a corridor): answer 0 has likelihood
    // 0.5 * 0.8 + 0.5 / 3, answer 1 0.5 * 0.2 / 2 + 0.5 / 3; a state in no option, 1/3 for each.
    let q = Question::ChoiceShare {
        text: "which room?".into(),
        options: vec![vec![(0, 1.0), (1, 0.5)], vec![(3, 1.0)], vec![(4, 1.0)]],
    };
    let mut p = vec![0.2; 5];
    person.update(&mut p, &q, 0).unwrap();
    let l1 = 0.5 * 0.8 + 0.5 / 3.0;
    assert!((p[1] / p[2] - l1 / (1.0 / 3.0)).abs() < 1e-9, "{p:?}");
    assert!((p[0] / p[3] - 0.8 / 0.1).abs() < 1e-9, "{p:?}");
    assert_eq!(q.region_share(5), vec![1.0, 0.5, 0.0, 1.0, 1.0]);
    assert!(
        person.information_gain(&belief([0.25; 4]), &shared).unwrap()
            > person.information_gain(&belief([0.25; 4]), &room(0)).unwrap()
    );
    assert!(person.update(&mut p, &q, 3).is_err(), "three options: no answer 3");
}
