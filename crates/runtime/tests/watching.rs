//! Something new in the office: a visitor carries a purple bag round the office. `vs_vision` sees a region
//! none of its colour models explains, watches it for a moment (a clip; the planner waits), learns the bag
//! by its motion and asks the person what it is; a still thing it does not know is watched once.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use hri_bus::msg::{ImageMsg, Message, Time};
use hri_bus::{Context, Executor, HandlerResult, Interface, Node, Record, Recording, replay};
use hri_runtime::mission::{MissionParams, mission_nodes, run_mission};
use hri_runtime::nodes::{Person, WATCH_IDS, WHAT_IS_AT};
use hri_runtime::perception::novelty::learn_from_clip;
use hri_sim::World;
use hri_sim::camera::{OBJECT, render};
use hri_vision::Frame;

#[test]
fn a_visitor_s_bag_is_learned_by_its_motion_and_named_by_the_person() {
    // Seed 8: from a viewpoint in the corridor the robot sees the bag carried past.
    let world = World::office(8).unwrap();
    let params = MissionParams { vision: true, ..MissionParams::default() };
    let o = run_mission(&world, &params, 8, &mut |_| {}).unwrap();
    let ev: Vec<String> =
        o.report.events.iter().map(|e| format!("{:.1} {}: {}", e.t, e.node, e.what)).collect();
    assert!(o.report.found, "{ev:#?}");
    let seen = &o.report.learning.candidates;
    let bag = seen.iter().find(|c| c.candidate.moved).unwrap_or_else(|| panic!("{seen:#?}\n{ev:#?}"));
    let c = &bag.candidate;
    // Named by the person, and truly the bag: the robot put it within half a metre of it.
    assert_eq!(bag.truth.as_deref(), Some("purple bag"), "{bag:#?}");
    assert_eq!(c.name.as_deref(), Some("purple bag"), "{bag:#?}");
    assert!(bag.error_m.unwrap() < 0.5 && bag.box_iou.unwrap() > 0.3, "{bag:#?}");
    // Its size from the image geometry (the bag is 0.45 m tall, 0.15 m in radius).
    assert!((c.height_m - 0.45).abs() < 0.1 && (c.radius_m - 0.15).abs() < 0.1, "{bag:#?}");
    assert!(
        ev.iter().any(|e| e.contains("vs_vision: the person says candidate object 1 is a purple bag")),
        "{ev:#?}"
    );
    // The question had no choices: it was answered in words.
    let asked = o.recording.records.iter().find_map(|r| match &r.msg {
        Message::HumanQuery(q) if q.subject.starts_with(WHAT_IS_AT) => Some(q.clone()),
        _ => None,
    });
    assert!(asked.is_some_and(|q| q.choices.is_empty() && q.text.contains("what is it?")));

    // The learned mask against the renderer's label of the bag in the clip's last image.
    let clip: Vec<(f64, &ImageMsg)> = o
        .recording
        .records
        .iter()
        .filter_map(|r| match &r.msg {
            Message::Image(i) if i.capture_id == WATCH_IDS + c.image => Some((r.t.secs(), i)),
            _ => None,
        })
        .collect();
    let watch = &params.vision_params.watch;
    assert_eq!(clip.len(), watch.frames as usize);
    let frames: Vec<Frame> = clip
        .iter()
        .map(|(_, i)| Frame {
            width: i.width as usize,
            height: i.height as usize,
            pixels: i.rgb.chunks_exact(3).map(|p| [p[0], p[1], p[2]]).collect(),
        })
        .collect();
    let cam = &params.vision_params.camera;
    let min = (c.region_pixels as usize / 4).max(watch.bootstrap.min_pixels);
    let thing = learn_from_clip(&frames, cam, &watch.bootstrap, min).unwrap().thing.unwrap();
    assert_eq!(thing.blob.pixels.len(), c.mask_pixels as usize);
    // The robot stood where it was when the clip began; the bag is where it was at its last image.
    let ((t0, _), (t, last)) = (clip[0], *clip.last().unwrap());
    let pose = o
        .recording
        .records
        .iter()
        .filter(|r| r.t.secs() <= t0 && r.topic == "base_pose_ground_truth")
        .filter_map(|r| match &r.msg {
            Message::Pose(p) => Some(*p),
            _ => None,
        })
        .next_back()
        .unwrap();
    let object = world.objects_at(t).into_iter().find(|o| o.class == "purple bag").unwrap();
    let view = hri_nav::Pose2 { yaw: pose.yaw + last.yaw_offset, ..pose };
    let (_, labels) = render(&world.map, cam, view, &[object], [1.0; 3], 0);
    let inter = thing.blob.pixels.iter().filter(|&&i| labels[i] == OBJECT).count();
    let truth = labels.iter().filter(|&&l| l == OBJECT).count();
    let iou = inter as f64 / (thing.blob.pixels.len() + truth - inter) as f64;
    println!(
        "mask {} pixels, the bag {truth}, IoU {iou:.2}, box IoU {:.2}",
        thing.blob.pixels.len(),
        bag.box_iou.unwrap()
    );
    assert!(iou > 0.6, "IoU {iou:.2}: {} pixels against {truth}", thing.blob.pixels.len());

    // The node replays exactly from the recording: watches, clips and names are deterministic.
    let nodes = mission_nodes(&world, &params, 8, Person::simulated(&world, 0)).unwrap();
    let vision = nodes.into_iter().find(|n| n.name() == "vs_vision").unwrap();
    assert!(replay(vision, &o.recording).unwrap().identical());
}

#[test]
fn a_still_thing_it_does_not_know_is_watched_once_and_not_learned() {
    // Seed 5: the red cup stands in room 1, where the robot analyses two scenes.
    let world = World::office(5).unwrap();
    let params = MissionParams { vision: true, ..MissionParams::default() };
    let o = run_mission(&world, &params, 5, &mut |_| {}).unwrap();
    let seen = &o.report.learning.candidates;
    assert_eq!(seen.len(), 1, "{seen:#?}");
    assert!(!seen[0].candidate.moved && seen[0].candidate.name.is_none(), "{seen:#?}");
    assert_eq!(seen[0].truth.as_deref(), Some("red cup"), "{seen:#?}");
    let clips =
        o.recording.records.iter().filter(|r| matches!(&r.msg, Message::Capture(c) if c.frames > 1)).count();
    assert_eq!(clips, 1);
    assert!(
        !o.recording
            .records
            .iter()
            .any(|r| matches!(&r.msg, Message::HumanQuery(q) if q.subject.starts_with(WHAT_IS_AT)))
    );
}

#[test]
fn without_watching_nothing_is_watched_and_no_one_is_asked_what_things_are() {
    let world = World::office(5).unwrap();
    let mut params = MissionParams { vision: true, ..MissionParams::default() };
    params.vision_params.watch.enabled = false;
    let o = run_mission(&world, &params, 5, &mut |_| {}).unwrap();
    assert!(o.report.learning.candidates.is_empty());
    assert!(!o.recording.records.iter().any(|r| matches!(&r.msg, Message::Capture(c) if c.frames > 1)));
    assert!(
        !o.recording
            .records
            .iter()
            .any(|r| matches!(&r.msg, Message::HumanQuery(q) if q.subject.starts_with(WHAT_IS_AT)))
    );
}

/// `vs_vision` whose clip images are lost on the way (as between processes): the images of a capture
/// from [`WATCH_IDS`] never reach it.
struct LosingClips(Box<dyn Node>);

impl Node for LosingClips {
    fn name(&self) -> &str {
        self.0.name()
    }

    fn interface(&self) -> Interface {
        self.0.interface()
    }

    fn on_start(&mut self, ctx: &mut Context) -> HandlerResult {
        self.0.on_start(ctx)
    }

    fn on_message(&mut self, ctx: &mut Context, topic: &str, msg: &Message) -> HandlerResult {
        match msg {
            Message::Image(i) if (WATCH_IDS..2 * WATCH_IDS).contains(&i.capture_id) => Ok(()),
            _ => self.0.on_message(ctx, topic, msg),
        }
    }
}

#[test]
fn a_clip_that_never_comes_is_given_up_and_the_analysis_goes_on() {
    // Seed 5: the robot watches the red cup once; here the clip is lost.
    let world = World::office(5).unwrap();
    let params = MissionParams { vision: true, ..MissionParams::default() };
    let nodes = mission_nodes(&world, &params, 5, Person::simulated(&world, 5 ^ 0x9e0)).unwrap();
    let mut ex = Executor::new(params.executor.clone()).unwrap();
    for n in nodes {
        let n: Box<dyn Node> = if n.name() == "vs_vision" { Box::new(LosingClips(n)) } else { n };
        ex.add(n).unwrap();
    }
    let records = std::rc::Rc::new(std::cell::RefCell::new(Vec::new()));
    let rec = records.clone();
    ex.observe(Box::new(move |r: &Record| rec.borrow_mut().push(r.clone())));
    ex.run(Time::from_secs(params.planner.max_seconds + 60.0), None).unwrap();
    ex.finish().unwrap();
    drop(ex);
    let records = records.take();
    let said = |what: &str| {
        records.iter().find_map(|r| match &r.msg {
            Message::Log(l) if l.node == "vs_vision" && l.text.contains(what) => Some(r.t.secs()),
            _ => None,
        })
    };
    let watched = said("watching it for").expect("the cup is watched");
    let gave_up = said("gave up watching").expect("the lost clip is given up");
    // Within the clip's length and the grace after it, and well before the planner's analysis times out.
    assert!(gave_up - watched <= 1.0 + 5.0 + 1.0, "watched at {watched:.1}, gave up at {gave_up:.1}");
    let o = Recording { records, stop: None };
    let report = hri_runtime::mission::report_of(&world, &params, &o);
    assert!(report.found, "the mission goes on to find the target");
    assert!(report.learning.candidates.is_empty(), "nothing learned from a clip that never came");
}
