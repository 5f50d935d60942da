//! Learning during the run, in the office: confident recognitions of the whole target revise its colour
//! models (the bootstrap step, at the threshold the run reports) and, when asked for, its object models, and a
//! new light is carried by per-channel gains and then, once an image shows the target, by region matching;
//! `--light-adaptation gains` and `--no-revisions` turn each off. The vision node's recording replays
//! exactly, revisions and all.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use hri_bus::replay;
use hri_runtime::mission::{MissionOutcome, MissionParams, mission_nodes, run_mission};
use hri_runtime::nodes::Person;
use hri_runtime::perception::LightAdaptationMethod;
use hri_sim::World;

/// The world without the visitor's bag: these scenarios are about lights, and the bag walking through them
/// would change which images the robot takes.
fn without_visitor(mut world: World) -> World {
    world.objects.retain(|o| o.object.class != "purple bag");
    world
}

fn root() -> &'static std::path::Path {
    std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

fn events(o: &MissionOutcome) -> Vec<String> {
    o.report.events.iter().map(|e| format!("{:.1} {}: {}", e.t, e.node, e.what)).collect()
}

#[test]
fn recognitions_revise_the_target_models_and_a_new_light_is_matched_on_the_target() {
    // Seed 10 puts the blue box in room 3, under a dimmer light than the one it was shown in.
    let world = without_visitor(World::office(10).unwrap());
    let params = MissionParams { vision: true, ..MissionParams::default() };
    let o = run_mission(&world, &params, 10, &mut |_| {}).unwrap();
    let ev = events(&o);
    assert!(o.report.found, "{ev:#?}");
    let l = &o.report.learning;
    assert_eq!(l.threshold, Some(0.95));
    let by = |how: &str| l.revisions.iter().filter(|r| r.how == how).count();
    assert!(by("recognition") >= 1, "{l:#?}");
    assert!(l.revisions.iter().filter(|r| r.how == "recognition").all(|r| r.probability >= 0.95));
    // Room 3's light: first carried by gains, then matched on the box once an image showed it.
    assert_eq!(l.lights.len(), 1, "{l:#?}");
    assert_eq!((l.lights[0].light.as_str(), l.lights[0].method.as_str()), ("light 2", "matching"));
    assert_eq!(by("matching"), 1, "{l:#?}");
    let matched = l.revisions.iter().find(|r| r.how == "matching").unwrap();
    assert!(matched.t > l.lights[0].t && matched.light == "light 2");
    assert!(ev.iter().any(|e| e.contains("vs_vision: region matching under light 2")), "{ev:#?}");
    assert!(ev.iter().any(|e| e.contains("vs_vision: revised the blue box's colour models")), "{ev:#?}");
    // The node replays exactly from the recording: the revisions are part of its deterministic state.
    let nodes = mission_nodes(&world, &params, 10, Person::simulated(&world, 0)).unwrap();
    let vision = nodes.into_iter().find(|n| n.name() == "vs_vision").unwrap();
    assert!(replay(vision, &o.recording).unwrap().identical());

    // The gains alone: the light stays carried by them.
    let mut gains = params.clone();
    gains.vision_params.light_adaptation = LightAdaptationMethod::Gains;
    let g = run_mission(&world, &gains, 10, &mut |_| {}).unwrap();
    let gl = &g.report.learning;
    assert!(gl.lights.iter().all(|x| x.method == "gains") && !gl.lights.is_empty(), "{gl:#?}");
    assert!(gl.revisions.iter().all(|r| r.how == "recognition"));

    // No revisions by recognition: the light is still matched, and no threshold is reported.
    let mut none = params.clone();
    none.vision_params.revision.enabled = false;
    let n = run_mission(&world, &none, 10, &mut |_| {}).unwrap();
    let nl = &n.report.learning;
    assert!(nl.revisions.iter().all(|r| r.how == "matching") && nl.threshold.is_none(), "{nl:#?}");
    assert!(n.report.found);

    // Neither: nothing revised.
    gains.vision_params.revision.enabled = false;
    let neither = run_mission(&world, &gains, 10, &mut |_| {}).unwrap();
    assert!(neither.report.learning.revisions.is_empty());
}

#[test]
fn a_revision_threshold_outside_its_range_is_named() {
    let world = World::office(1).unwrap();
    let mut p = MissionParams { vision: true, ..MissionParams::default() };
    p.vision_params.revision.threshold = 0.4;
    let e = run_mission(&world, &p, 1, &mut |_| {}).unwrap_err().to_string();
    assert!(e.contains("vision.revision.threshold"), "{e}");
}

#[test]
fn under_an_orange_light_the_gains_come_from_every_surface_and_the_object_models_see_through_them() {
    // Seed 4 of the strongly lit office puts the box in room 1, lit orange (1.3, 1.0, 0.6). Under it the
    // taught colour models take nearly every wall pixel for the target: the gains are fitted to all of the
    // surfaces, and the object models (learned under the taught light) see each ROI divided by them.
    let path =
        std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../worlds/office-strong-light.yaml"));
    let world = without_visitor(World::read(path, 4).unwrap());
    assert_eq!(world.target_room(0.0), Some("room 1"));
    let params = MissionParams { vision: true, ..MissionParams::default() };
    let o = run_mission(&world, &params, 4, &mut |_| {}).unwrap();
    let ev = events(&o);
    assert!(o.report.found && o.report.seconds < 60.0, "{:.0} s: {ev:#?}", o.report.seconds);
    assert!(!o.report.learning.lights.is_empty(), "{ev:#?}");
    assert!(ev.iter().any(|e| e.contains("colour_covariance like")), "{ev:#?}");
}

#[test]
fn with_object_revisions_confident_recognitions_revise_the_object_models_too() {
    // Seed 3: the robot sees the whole blue box from several viewpoints, recognised at 0.99.
    let world = without_visitor(World::office(3).unwrap());
    let mut params = MissionParams { vision: true, ..MissionParams::default() };
    params.vision_params.revision.max_object_revisions = 2;
    let o = run_mission(&world, &params, 3, &mut |_| {}).unwrap();
    let ev = events(&o);
    assert!(o.report.found, "{ev:#?}");
    let l = &o.report.learning;
    let by_models: Vec<_> = l.revisions.iter().filter(|r| r.how == "object models").collect();
    assert_eq!(by_models.len(), 2, "at most max_object_revisions: {l:#?}");
    assert!(by_models.iter().all(|r| r.probability >= 0.95 && r.pixels >= 400), "{l:#?}");
    assert!(ev.iter().any(|e| e.contains("vs_vision: revised the blue box's object models")), "{ev:#?}");
    // The revised models are part of the node's deterministic state.
    let nodes = mission_nodes(&world, &params, 3, Person::simulated(&world, 0)).unwrap();
    let vision = nodes.into_iter().find(|n| n.name() == "vs_vision").unwrap();
    assert!(replay(vision, &o.recording).unwrap().identical());
}

#[test]
fn under_a_lamp_no_gains_carry_the_object_models_find_the_target_for_region_matching() {
    // Seed 5: the blue box is in room 5, whose lamp (from 40 s) bleeds the camera's channels into each
    // other; the gains fitted on its walls leave the box's colours outside its model, and the hierarchy
    // declares nothing. The object models' keypoint operators take the box's region for the target, and
    // region matching refits its colour model there.
    let world = without_visitor(World::read(root().join("worlds/office-mixed-light.yaml"), 5).unwrap());
    let mut params = MissionParams { vision: true, ..MissionParams::default() };
    params.planner.max_seconds = 70.0;
    let o = run_mission(&world, &params, 5, &mut |_| {}).unwrap();
    let ev = events(&o);
    let l = &o.report.learning;
    let matched =
        l.revisions.iter().find(|r| r.how == "matching").unwrap_or_else(|| panic!("{l:#?}\n{ev:#?}"));
    assert_eq!(matched.light, "light 2", "{l:#?}");
    assert!(l.lights.iter().any(|x| x.light == "light 2" && x.method == "matching"), "{l:#?}");
    let line = ev.iter().find(|e| e.contains("vs_vision: region matching under light 2")).unwrap();
    // The refitted model fits the box's colours within `near` (the carried one did not).
    let fit: Vec<f64> = line
        .rsplit("colour fit ")
        .next()
        .unwrap()
        .trim_end_matches(')')
        .split(" -> ")
        .map(|v| v.parse().unwrap())
        .collect();
    assert!(fit[0] > 1.0 && fit[1] < fit[0], "{line}");
}

#[test]
fn a_revision_after_a_match_that_would_lose_the_target_is_undone() {
    // Seed 5 as `hri run` runs it (the visitor too): region matching under room 5's lamp at 58.8 s; a
    // recognition at 61.3 s on the matched models tries a revision whose refitted mixture gives a part to
    // colours the box does not show under this lamp (stored pixels carried by the gains), so that the box
    // would look `far` from then on. It is undone, and the box is declared at 65.9 s.
    let world = World::read(root().join("worlds/office-mixed-light.yaml"), 5).unwrap();
    let mut params = MissionParams { vision: true, ..MissionParams::default() };
    params.planner.max_seconds = 70.0;
    let o = run_mission(&world, &params, 5, &mut |_| {}).unwrap();
    let ev = events(&o);
    let l = &o.report.learning;
    assert!(l.revisions.iter().any(|r| r.how == "matching" && r.light == "light 2"), "{l:#?}");
    assert_eq!(l.declined, 1, "{l:#?}");
    let undone = ev.iter().find(|e| e.contains("undid a revision")).unwrap();
    assert!(undone.contains("under light 2"), "{undone}");
    assert!(o.report.found && o.report.correct == Some(true), "{}\n{ev:#?}", o.report.reason);
}
