//! The robot made of nodes on the bus, in scenarios: it finds the target in the office, the same way for the
//! same seed; a recorded run replays exactly, node by node; a door closing in its way sends it elsewhere
//! until the door opens; it asks the person when the belief is ambiguous and not when it is sure.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::{Path, PathBuf};

use hri_bus::msg::Message;
use hri_bus::replay;
use hri_runtime::mission::{MissionOutcome, MissionParams, mission_nodes, run_mission};
use hri_runtime::nodes::Person;
use hri_sim::world::{DoorSpec, Place};
use hri_sim::{World, WorldFile};

fn office() -> (WorldFile, PathBuf) {
    let path = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../worlds/office.yaml")).to_path_buf();
    let file: WorldFile = serde_saphyr::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    (file, path)
}

fn run(file: &WorldFile, path: &Path, params: &MissionParams, seed: u64) -> (World, MissionOutcome) {
    let world = World::build(file, path, seed).unwrap();
    let out = run_mission(&world, params, seed, &mut |_| {}).unwrap();
    (world, out)
}

fn events(o: &MissionOutcome) -> Vec<String> {
    o.report.events.iter().map(|e| format!("{:.1} {}: {}", e.t, e.node, e.what)).collect()
}

#[test]
fn in_an_open_office_it_finds_the_target_deterministically_and_the_recording_replays_exactly() {
    let (mut file, path) = office();
    file.doors.clear();
    let params = MissionParams::default();
    for seed in [1, 3] {
        let (world, a) = run(&file, &path, &params, seed);
        let r = &a.report;
        assert!(r.found, "seed {seed}: {:#?}", events(&a));
        assert!(r.analyses >= 1 && r.distance_m > 0.0 && r.max_localisation_error_m < 0.5);
        assert_eq!(r.reason, "declared");
        let (_, b) = run(&file, &path, &params, seed);
        assert_eq!(a.report, b.report, "same seed, same run");
        assert_eq!(a.recording, b.recording);
        // Written and read back, the recording replays exactly for every node.
        let file_path = std::env::temp_dir().join(format!("hri-replay-{}-{seed}.jsonl", std::process::id()));
        a.recording.write(&file_path).unwrap();
        let rec = hri_bus::Recording::read(&file_path).unwrap();
        assert_eq!(rec, a.recording);
        let nodes = mission_nodes(&world, &params, seed, Person::simulated(&world, seed ^ 0x9e0)).unwrap();
        assert_eq!(nodes.len(), 7);
        for n in nodes {
            let rep = replay(n, &rec).unwrap();
            assert!(rep.identical(), "{}: {:?}", rep.node, rep.first_difference);
            assert!(rep.expected > 0, "{} published nothing", rep.node);
        }
        // A changed input shows: amcl fed a different odometry reading publishes something else.
        let mut tampered = rec.clone();
        let odom = tampered
            .records
            .iter_mut()
            .find(|r| matches!(r.msg, Message::Odometry(_)) && r.t.secs() > 5.0)
            .unwrap();
        if let Message::Odometry(o) = &mut odom.msg {
            o.pose.x += 0.5;
        }
        let amcl = mission_nodes(&world, &params, seed, Person::simulated(&world, 0))
            .unwrap()
            .into_iter()
            .find(|n| n.name() == "amcl")
            .unwrap();
        assert!(!replay(amcl, &tampered).unwrap().identical());
        std::fs::remove_file(&file_path).ok();
    }
}

#[test]
fn a_door_closing_in_its_way_sends_it_elsewhere_until_the_door_opens() {
    let (mut file, path) = office();
    // The blue box in room 4, which only door 4 leads to; the person said so; the door closes at 5 s while
    // the robot drives there and opens again at 150 s.
    file.objects[0].place = Place { room: Some("room 4".into()), ..Default::default() };
    file.doors = vec![DoorSpec { door: "door 4".into(), close_at_s: Some(6.0), open_at_s: Some(150.0) }];
    file.people[0].reliability = 1.0;
    let mut params = MissionParams::default();
    params.planner.told_room = Some("room 4".into());
    params.planner.person_prior = 0.98;
    // Told, it sets off at once (a question about a neighbouring room would still bring a little about the
    // scene cells across its wall).
    params.planner.max_questions = 0;
    let (_, o) = run(&file, &path, &params, 2);
    let ev = events(&o);
    let closed = ev.iter().position(|e| e.contains("door 4 closes")).expect("the door closes");
    let not_arrived = ev.iter().position(|e| e.contains("NotArrived")).unwrap_or_else(|| panic!("{ev:#?}"));
    let opened = ev.iter().position(|e| e.contains("door 4 opens")).unwrap_or_else(|| panic!("{ev:#?}"));
    assert!(closed < not_arrived && not_arrived < opened, "{ev:#?}");
    // After NotArrived it re-planned: more goals before the door opened.
    assert!(
        ev[not_arrived + 1..opened].iter().any(|e| e.contains("goes to look") || e.contains("waits")),
        "{ev:#?}"
    );
    assert!(o.report.found, "{ev:#?}");
    assert!(o.report.seconds > 150.0);
    // With the door shut for good, it asks the person to open it, and finds the target when they have.
    file.doors[0].open_at_s = None;
    let (_, o) = run(&file, &path, &params, 2);
    let ev = events(&o);
    let asked = ev
        .iter()
        .position(|e| e.contains("asks for help: \"could you open door 4?\""))
        .unwrap_or_else(|| panic!("{ev:#?}"));
    let opened = ev.iter().position(|e| e.contains("door 4 opens")).unwrap_or_else(|| panic!("{ev:#?}"));
    assert!(asked < opened && o.report.found, "{ev:#?}");
    // Not allowed to ask, it gives up with the reason instead of wandering until the time limit.
    params.planner.ask_for_help = false;
    let (_, o) = run(&file, &path, &params, 2);
    assert!(!o.report.found);
    assert_eq!(o.report.reason, "the rest of the belief is out of reach", "{:#?}", events(&o));
    assert!(o.report.seconds < params.planner.max_seconds);
}

#[test]
fn it_asks_when_the_belief_is_ambiguous_and_not_when_it_is_sure() {
    let (mut file, path) = office();
    file.doors.clear();
    let params = MissionParams::default();
    let first_act = |o: &MissionOutcome| {
        o.report
            .events
            .iter()
            .map(|e| e.what.clone())
            .find(|w| w.starts_with("asks") || w.starts_with("goes to look"))
            .unwrap()
    };
    for seed in 1..=3 {
        let (_, o) = run(&file, &path, &params, seed);
        assert!(!o.report.questions.is_empty(), "seed {seed}: a uniform prior is ambiguous");
        assert!(first_act(&o).starts_with("asks"), "seed {seed}: {:#?}", events(&o));
        // Each question was expected to bring more than it costs.
        for e in o.report.events.iter().filter(|e| e.what.starts_with("asks")) {
            let gain: f64 =
                e.what.split("expected gain ").nth(1).unwrap().split(' ').next().unwrap().parse().unwrap();
            assert!(gain >= params.planner.question_cost, "{}", e.what);
        }
    }
    // Told by someone nearly always right where it is, the robot goes to look rather than ask.
    for seed in 1..=3 {
        let world = World::build(&file, &path, seed).unwrap();
        let mut sure = params.clone();
        sure.planner.person_prior = 0.99;
        sure.planner.told_room = world.target_room(0.0).map(str::to_string);
        let o = run_mission(&world, &sure, seed, &mut |_| {}).unwrap();
        assert!(first_act(&o).starts_with("goes to look"), "seed {seed}: {:#?}", events(&o));
        assert!(o.report.found, "seed {seed}: {:#?}", events(&o));
    }
}

#[test]
fn bad_parameters_are_named() {
    let (file, path) = office();
    let world = World::build(&file, &path, 1).unwrap();
    let mut p = MissionParams::default();
    p.planner.declare_at = 1.5;
    assert!(run_mission(&world, &p, 1, &mut |_| {}).unwrap_err().to_string().contains("declare_at"));
    let mut p = MissionParams::default();
    p.planner.told_room = Some("attic".into());
    let e = run_mission(&world, &p, 1, &mut |_| {}).unwrap_err().to_string();
    assert!(e.contains("told_room") && e.contains("room 3"), "{e}");
}

#[test]
fn with_the_camera_a_light_change_is_detected_adapted_to_and_the_target_still_found() {
    let (mut file, path) = office();
    file.doors.clear();
    let params = MissionParams { vision: true, ..MissionParams::default() };
    // Unchanged light: no change is reported.
    file.lights.clear();
    for seed in [2, 3] {
        let (_, o) = run(&file, &path, &params, seed);
        assert!(o.report.found, "seed {seed}: {:#?}", events(&o));
        assert!(
            !events(&o).iter().any(|e| e.contains("light change")),
            "seed {seed}: a false alarm: {:#?}",
            events(&o)
        );
    }
    // Seed 10 puts the blue box in room 3, whose light turns orange at 30 s, before the robot gets there
    // (seed 3 puts it there too, but the robot, with the measured HL sensor, declares it from the doorway,
    // under the corridor's light).
    file.lights.push(hri_sim::world::LightSpec {
        room: "room 3".into(),
        gains: [1.3, 1.0, 0.6],
        mix: None,
        from_s: 30.0,
    });
    let (world, o) = run(&file, &path, &params, 10);
    assert_eq!(world.target_room(0.0), Some("room 3"));
    let ev = events(&o);
    assert!(ev.iter().any(|e| e.contains("vs_vision: light change detected")), "{ev:#?}");
    assert!(o.report.found, "{ev:#?}");
    // The vision node replays exactly from the recording, light changes and all.
    let nodes = mission_nodes(&world, &params, 10, Person::simulated(&world, 0)).unwrap();
    let vision = nodes.into_iter().find(|n| n.name() == "vs_vision").unwrap();
    assert!(replay(vision, &o.recording).unwrap().identical());
}

#[test]
fn a_team_shares_the_map_the_person_and_its_evidence_and_finds_the_target_sooner() {
    let (mut file, path) = office();
    file.doors.clear();
    let (mut alone, mut team) = (0.0, 0.0);
    for seed in 1..=3 {
        let world = World::build(&file, &path, seed).unwrap();
        let one = run_mission(&world, &MissionParams::default(), seed, &mut |_| {}).unwrap();
        let params = MissionParams { robots: 3, ..MissionParams::default() };
        let three = run_mission(&world, &params, seed, &mut |_| {}).unwrap();
        assert!(one.report.found && three.report.found, "seed {seed}: {:#?}", events(&three));
        alone += one.report.seconds;
        team += three.report.seconds;
        // Each robot's topics under its namespace; the shared ones not; only robot 1 speaks to the person.
        let topics: std::collections::BTreeSet<&str> =
            three.recording.records.iter().map(|r| r.topic.as_str()).collect();
        for t in [
            "robot1/scan",
            "robot2/odom",
            "robot3/move_base/goal",
            "robot3/v_pack",
            "map",
            "belief",
            "human/query",
        ] {
            assert!(topics.contains(t), "seed {seed}: no `{t}` in {topics:?}");
        }
        assert!(!topics.contains("scan"));
        assert!(
            three
                .report
                .events
                .iter()
                .filter(|e| e.what.starts_with("asks \""))
                .all(|e| e.node == "robot1/vs_planner")
        );
        // Teammates merge each other's evidence: robot 2 publishes beliefs with its own evidence.
        assert!(
            three.recording.records.iter().any(
                |r| matches!(&r.msg, Message::Belief(b) if b.sender == "robot2" && !b.evidence.is_empty())
            )
        );
        // Remapped nodes replay exactly too.
        if seed == 1 {
            let nodes =
                mission_nodes(&world, &params, seed, Person::simulated(&world, seed ^ 0x9e0)).unwrap();
            assert_eq!(nodes.len(), 2 + 3 * 5);
            for n in nodes {
                let rep = replay(n, &three.recording).unwrap();
                assert!(rep.identical(), "{}: {:?}", rep.node, rep.first_difference);
            }
        }
    }
    assert!(team < alone, "three robots took {team:.0} s over seeds 1-3, one robot {alone:.0} s");
}

/// The office without doors, the box in room 4, and a person who carries it to room 1 at 22 s.
fn box_carried_to_room_1() -> (WorldFile, PathBuf) {
    let (mut file, path) = office();
    file.doors.clear();
    file.objects[0].place = Place { room: Some("room 4".into()), ..Default::default() };
    file.objects[1].place = Place { room: Some("room 2".into()), ..Default::default() };
    file.objects[2].place = Place { room: Some("room 3".into()), ..Default::default() };
    file.people[0].moves = vec![hri_sim::world::MoveSpec {
        object: "blue box".into(),
        at_s: 22.0,
        to: Place { room: Some("room 1".into()), ..Default::default() },
    }];
    (file, path)
}

#[test]
fn a_person_carries_the_target_to_a_room_already_searched_and_the_robot_finds_it_there() {
    // The robot looks into room 1 first and the person, asked then, rightly says no; at 22 s they carry
    // the box there.
    let (file, path) = box_carried_to_room_1();
    let mut params = MissionParams::default();
    params.planner.target_moves_per_hour = 4.0;
    let (world, out) = run(&file, &path, &params, 4);
    let r = &out.report;
    assert!(r.found && r.correct == Some(true), "{:#?}", events(&out));
    assert_eq!(world.target_room(0.0), Some("room 4"));
    let ((x, y), _) = r.declared_point.unwrap();
    assert_eq!(world.room_at(x, y), Some("room 1"), "declared where the box was carried");
    assert!(
        r.questions.iter().any(|(room, yes)| room == "room 1" && *yes == Some(false)),
        "{:?}",
        r.questions
    );
}

#[test]
fn a_team_with_the_motion_model_finds_the_target_a_person_carried_into_a_searched_room() {
    let (file, path) = box_carried_to_room_1();
    let mut params = MissionParams { robots: 2, ..MissionParams::default() };
    params.planner.target_moves_per_hour = 4.0;
    let (world, out) = run(&file, &path, &params, 4);
    let r = &out.report;
    assert!(r.found, "{:#?}", events(&out));
    let ((x, y), _) = r.declared_point.unwrap();
    assert_eq!(
        world.room_at(x, y),
        Some("room 1"),
        "declared where the box was carried: {:#?}",
        events(&out)
    );
    // Same seed, same run.
    let (_, again) = run(&file, &path, &params, 4);
    assert_eq!(again.report.events, out.report.events);
}

#[test]
fn a_person_calls_the_robot_over_and_the_search_waits_then_goes_on() {
    let (mut file, path) = office();
    let call = |at_s: f64, room: &str| hri_sim::world::CallSpec {
        at_s,
        to: Place { room: Some(room.into()), ..Default::default() },
    };
    // At 4 s the robot waits for the answer to its first question (asked at 0.2 s, answered at 8.2 s).
    file.people[0].calls = vec![call(4.0, "room 2"), call(30.0, "room 5")];
    let (world, out) = run(&file, &path, &MissionParams::default(), 1);
    let ev = events(&out);
    let first = ev.iter().position(|e| e.starts_with("4.0") && e.contains("calls the robot")).unwrap();
    assert!(
        ev[first..].iter().take(8).any(|e| e.contains("the person says")),
        "the answer that came during the call counts: {ev:#?}"
    );
    let called = ev.iter().position(|e| e.starts_with("30.0") && e.contains("calls the robot")).unwrap();
    let arrived =
        called + ev[called..].iter().position(|e| e.contains("the person's call: Arrived")).unwrap();
    assert!(ev.iter().any(|e| e.contains("move_base: goal from person")), "{ev:#?}");
    // The robot went where it was called, and then on with the search to the end.
    let (x, y) = world.people[0].calls[1].1;
    assert!(out.report.path.iter().any(|p| (p.x - x).hypot(p.y - y) < 0.6), "never reached ({x}, {y})");
    assert!(ev[arrived + 1..].iter().any(|e| e.contains("goes to look from")), "{ev:#?}");
    assert!(out.report.found, "{ev:#?}");
}

#[test]
fn with_the_hierarchy_a_look_alike_is_examined_and_rejected_where_flat_vision_takes_it() {
    let (file, path) = office();
    let mut params = MissionParams { vision: true, ..MissionParams::default() };
    // Seed 12 puts the blue bin (the box's look-alike) where the robot sees it before the box.
    let (_, o) = run(&file, &path, &params, 12);
    let ev = events(&o);
    assert!(o.report.found, "{ev:#?}");
    assert!(
        ev.iter().any(|e| e.contains("vs_vision: operator models measured on 400 rendered views")),
        "{ev:#?}"
    );
    // The bin shares the box's blue but not its yellow tape and logos: its ROI is examined and rejected.
    assert!(ev.iter().any(|e| e.contains("-> other; no blue box here")), "{ev:#?}");
    params.vision_params.hierarchy.enabled = false;
    let (_, flat) = run(&file, &path, &params, 12);
    assert!(!flat.report.found, "flat vision should take the look-alike: {:#?}", events(&flat));
}

#[test]
fn a_target_seen_beyond_the_modelled_view_draws_the_search_there() {
    let (file, path) = office();
    let mut params = MissionParams { vision: true, ..MissionParams::default() };
    // Seed 1: the blue box in room 2 is first seen from the corridor, farther than the HL view.
    let (_, o) = run(&file, &path, &params, 1);
    let ev = events(&o);
    assert!(ev.iter().any(|e| e.contains("nothing in view, a detection farther in")), "{ev:#?}");
    assert!(o.report.found, "{ev:#?}");
    // Ignoring such detections (ratio 1), it does not find it in the same time.
    params.planner.far_detection_ratio = 1.0;
    params.planner.max_seconds = o.report.seconds + 1.0;
    let (_, ignoring) = run(&file, &path, &params, 1);
    assert!(!ignoring.report.found, "{:#?}", events(&ignoring));
}

#[test]
fn with_the_camera_the_target_seen_while_driving_updates_the_belief_and_the_robot_replans() {
    let (file, path) = office();
    let params = MissionParams { vision: true, ..MissionParams::default() };
    // Seed 1: the box is in room 2; driving down the corridor the robot glimpses it.
    let (_, o) = run(&file, &path, &params, 1);
    let ev = events(&o);
    let seen = ev.iter().position(|e| e.contains("sees the blue box while moving")).expect("no glimpse");
    assert!(ev[seen + 1].contains("re-plans: the most likely cell changed"), "{ev:#?}");
    assert!(o.report.found, "{ev:#?}");
    // Seed 2: the box glimpsed on the way, it is declared sooner than without forward views (17 against
    // 25 virtual s). Not on every seed: on seed 1 the box is seen again and again from afar and the robot
    // takes 121 s with forward views, 90 s without.
    let (_, o) = run(&file, &path, &params, 2);
    assert!(events(&o).iter().any(|e| e.contains("while moving")), "{:#?}", events(&o));
    let mut blind = params.clone();
    blind.planner.glance_every_s = 0.0;
    let (_, b) = run(&file, &path, &blind, 2);
    assert!(!events(&b).iter().any(|e| e.contains("while moving")));
    assert!(b.report.seconds > o.report.seconds, "{} vs {}", b.report.seconds, o.report.seconds);
    // A bad period is named.
    let mut bad = params;
    bad.planner.glance_every_s = -1.0;
    let world = World::build(&file, &path, 1).unwrap();
    assert!(run_mission(&world, &bad, 1, &mut |_| {}).unwrap_err().to_string().contains("glance_every_s"));
}

#[test]
fn a_person_whose_answers_prove_wrong_loses_the_robots_trust_and_one_always_right_gains_it() {
    let (mut file, path) = office();
    file.doors.clear();
    let params = MissionParams::default();
    let prior = params.planner.person_prior;
    // Always wrong: what the robot later sees settles the answers against the person.
    file.people[0].reliability = 0.0;
    for seed in 1..=3 {
        let (_, o) = run(&file, &path, &params, seed);
        let ev = events(&o);
        let person = o.report.person.unwrap_or_else(|| panic!("seed {seed}: {ev:#?}"));
        assert_eq!(person.prior, prior);
        assert!(person.wrong >= 1 && person.right == 0, "seed {seed}: {person:?} {ev:#?}");
        assert!(person.learned < prior, "seed {seed}: {person:?}");
        assert!(ev.iter().any(|e| e.contains("proved wrong")), "seed {seed}: {ev:#?}");
    }
    // Always right: its settled answers raise the reliability, and the target is found.
    file.people[0].reliability = 1.0;
    for seed in 1..=3 {
        let (_, o) = run(&file, &path, &params, seed);
        let person = o.report.person.unwrap();
        assert!(person.right >= 1 && person.wrong == 0, "seed {seed}: {person:?} {:#?}", events(&o));
        assert!(person.learned > prior && o.report.found, "seed {seed}: {person:?}");
    }
    // With settling off, the reliability stays at the prior.
    let mut off = params.clone();
    off.planner.settle_at = 1.0;
    let (_, o) = run(&file, &path, &off, 1);
    let person = o.report.person.unwrap();
    assert_eq!((person.learned, person.right, person.wrong), (prior, 0, 0));
}

#[test]
fn asked_which_room_the_person_names_one_and_the_answer_is_weighed_and_settled() {
    let (mut file, path) = office();
    file.doors.clear();
    let mut params = MissionParams::default();
    params.planner.which_room = true;
    let mut named = 0;
    for seed in 1..=3 {
        let (world, o) = run(&file, &path, &params, seed);
        let ev = events(&o);
        // The choice among every room brings more than any yes/no when nothing is known: asked first.
        let first = o.report.events.iter().find(|e| e.what.starts_with("asks")).unwrap();
        assert!(first.what.starts_with("asks \"which room is the blue box in?\""), "{ev:#?}");
        let (q, _) = &o.report.questions[0];
        let room = q.strip_prefix("which room: ").expect("recorded as the room named");
        named += usize::from(Some(room) == world.target_room(0.0));
        assert!(
            ev.iter().any(|e| e.contains(&format!("the person says the blue box is in {room}"))),
            "{ev:#?}"
        );
        // Asked once; yes/no questions may follow.
        assert_eq!(o.report.questions.iter().filter(|(q, _)| q.starts_with("which room")).count(), 1);
        assert!(o.report.found, "{ev:#?}");
        if let Some(e) = ev.iter().find(|e| e.contains("to \"which room?\" proved")) {
            assert!(e.contains(&format!("\"{room}\"")), "{e}");
        }
        let (_, again) = run(&file, &path, &params, seed);
        assert_eq!(again.report.events, o.report.events, "the same seed, the same run");
    }
    assert!(named >= 2, "a person right 85% of the time names the right room: {named} of 3");
    // In a team the first robot asks, once, and the answer counts for both.
    let team = MissionParams { robots: 2, ..params };
    let (_, o) = run(&file, &path, &team, 1);
    let ev = events(&o);
    assert_eq!(ev.iter().filter(|e| e.contains("asks \"which room")).count(), 1, "{ev:#?}");
    assert!(o.report.questions.iter().any(|(q, _)| q.starts_with("which room: ")), "{ev:#?}");
    assert!(o.report.found, "{ev:#?}");
}
