//! `hri_ros2::launch` without DDS traffic: which topics each bridge carries, which nodes a process takes,
//! and the supervision of real child processes (a failure reported, every process failed, a fault that
//! kills and restarts, a process that does not stop).
#![cfg(feature = "dds")]
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::process::Command;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use hri_bus::msg::Message;
use hri_bus::{Context, HandlerResult, Interface, Node};
use hri_ros2::launch::{
    BridgeTopics, Fault, Launch, LaunchEvent, LaunchParams, Loss, recorded_topics, select_nodes,
};

struct Dummy(&'static str, Interface);

impl Node for Dummy {
    fn name(&self) -> &str {
        self.0
    }
    fn interface(&self) -> Interface {
        self.1.clone()
    }
    fn on_message(&mut self, _: &mut Context, _: &str, _: &Message) -> HandlerResult {
        Ok(())
    }
}

fn iface(publishes: &[&str], subscribes: &[&str]) -> Interface {
    Interface {
        publishes: publishes.iter().map(|s| s.to_string()).collect(),
        subscribes: subscribes.iter().map(|s| s.to_string()).collect(),
        ..Default::default()
    }
}

fn team() -> Vec<Box<dyn Node>> {
    vec![
        Box::new(Dummy("map_server", iface(&["map"], &[]))),
        Box::new(Dummy("human", iface(&["human/answer", "navigation_goals"], &["human/query"]))),
        Box::new(Dummy("robot1/amcl", iface(&["robot1/amcl_pose"], &["map", "robot1/scan"]))),
        Box::new(Dummy("robot1/vs_planner", iface(&["belief", "robot1/move_base/goal"], &["belief", "map"]))),
        Box::new(Dummy("robot2/amcl", iface(&["robot2/amcl_pose"], &["map", "robot2/scan"]))),
    ]
}

fn names(nodes: &[Box<dyn Node>]) -> Vec<&str> {
    nodes.iter().map(|n| n.name()).collect()
}

#[test]
fn a_process_takes_a_node_a_robot_or_the_world_and_a_wrong_name_lists_the_nodes() {
    assert_eq!(names(&select_nodes(team(), "robot1/amcl").unwrap()), ["robot1/amcl"]);
    assert_eq!(names(&select_nodes(team(), "robot1").unwrap()), ["robot1/amcl", "robot1/vs_planner"]);
    assert_eq!(names(&select_nodes(team(), "world").unwrap()), ["map_server", "human"]);
    let e = select_nodes(team(), "robot3").err().unwrap().to_string();
    assert!(e.contains("no node `robot3`") && e.contains("robot1/vs_planner, robot2/amcl"), "{e}");
}

#[test]
fn a_process_bridge_brings_in_what_it_does_not_publish_and_the_shared_belief() {
    let planner = iface(&["belief", "robot1/move_base/goal"], &["belief", "map", "robot1/amcl_pose"]);
    let t = BridgeTopics::of_process(&planner);
    assert_eq!(t.outgoing, ["belief", "robot1/move_base/goal", "rosout"]);
    assert_eq!(t.incoming, ["belief", "map", "robot1/amcl_pose"]);
    // A topic published and read by the same process that is not shared stays inside it.
    let both = iface(&["robot1/amcl_pose"], &["robot1/amcl_pose", "map"]);
    assert_eq!(BridgeTopics::of_process(&both).incoming, ["map"]);
}

#[test]
fn a_robot_bridge_sends_everything_it_publishes_and_takes_navigation_goals() {
    let ifaces: Vec<Interface> = team().iter().map(|n| n.interface()).collect();
    let t = BridgeTopics::of_robot(&ifaces);
    assert_eq!(t.incoming, Vec::<String>::new(), "nobody here subscribes to navigation_goals");
    assert!(t.outgoing.contains(&"navigation_goals".to_string()));
    let mut with_goals = ifaces.clone();
    with_goals.push(iface(&["cmd_vel"], &["navigation_goals"]));
    let t = BridgeTopics::of_robot(&with_goals);
    assert_eq!(t.incoming, ["navigation_goals"]);
    assert!(!t.outgoing.contains(&"navigation_goals".to_string()), "what comes in does not go out");
    assert!(t.outgoing.windows(2).all(|w| w[0] < w[1]), "sorted, each once");
    let rec = recorded_topics(&ifaces);
    assert!(rec.contains(&"rosout".to_string()) && rec.contains(&"belief".to_string()));
}

#[test]
fn the_loss_of_a_unit_is_seeded_by_the_run_and_the_unit() {
    assert_eq!(Loss::for_unit(0.3, 7, "robot1"), Loss::for_unit(0.3, 7, "robot1"));
    assert_ne!(Loss::for_unit(0.3, 7, "robot1").seed, Loss::for_unit(0.3, 7, "robot2").seed);
    assert_ne!(Loss::for_unit(0.3, 7, "robot1").seed, Loss::for_unit(0.3, 8, "robot1").seed);
}

fn now_ms() -> u64 {
    std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).unwrap().as_millis() as u64
}

fn sh(script: &str) -> Command {
    let mut c = Command::new("sh");
    c.args(["-c", script]);
    c
}

/// A list of events and the callback that fills it.
fn events() -> (Arc<Mutex<Vec<LaunchEvent>>>, impl Fn(&LaunchEvent) + Send + Sync + 'static) {
    let seen = Arc::new(Mutex::new(Vec::new()));
    let s = seen.clone();
    (seen, move |e: &LaunchEvent| s.lock().unwrap().push(e.clone()))
}

/// The events once `done` holds for them (or after 10 s).
fn wait_for(seen: &Mutex<Vec<LaunchEvent>>, done: impl Fn(&[LaunchEvent]) -> bool) -> Vec<LaunchEvent> {
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_secs(10) {
        if done(&seen.lock().unwrap()) {
            break;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    seen.lock().unwrap().clone()
}

#[test]
fn every_process_failing_is_reported_once_each_then_as_all_failed() {
    let (seen, on_event) = events();
    let params = LaunchParams { epoch_unix_ms: now_ms(), speed: 1.0, faults: Vec::new() };
    let units = ["world".to_string(), "robot1".to_string()];
    let launch = Launch::start(&units, &params, |_| sh("exit 3"), on_event).unwrap();
    let got = wait_for(&seen, |e| e.contains(&LaunchEvent::AllFailed));
    let early: Vec<&str> = got
        .iter()
        .filter_map(|e| match e {
            LaunchEvent::ExitedEarly { unit, status } if status.code() == Some(3) => Some(unit.as_str()),
            _ => None,
        })
        .collect();
    assert_eq!(early.len(), 2, "{got:?}");
    assert!(early.contains(&"world") && early.contains(&"robot1"));
    assert_eq!(got.last(), Some(&LaunchEvent::AllFailed), "{got:?}");
    launch.stop(Duration::from_secs(1)).unwrap();
}

#[test]
fn a_fault_kills_a_process_and_starts_it_again_and_stop_kills_what_is_left() {
    let (seen, on_event) = events();
    let fault = Fault { unit: "robot2".into(), kill_at: 0.2, restart_at: Some(0.6) };
    // Virtual time runs at 2x: the kill comes 0.1 s after the epoch, the restart 0.3 s.
    let params = LaunchParams { epoch_unix_ms: now_ms(), speed: 2.0, faults: vec![fault] };
    let units = ["robot1".to_string(), "robot2".to_string()];
    let launch = Launch::start(&units, &params, |_| sh("sleep 30"), on_event).unwrap();
    let got = wait_for(&seen, |e| e.iter().any(|e| matches!(e, LaunchEvent::Restarted { .. })));
    assert_eq!(
        got,
        [
            LaunchEvent::Killed { unit: "robot2".into(), at_s: 0.2 },
            LaunchEvent::Restarted { unit: "robot2".into(), at_s: 0.6 },
        ]
    );
    // Nothing stops by itself here: both running processes are killed when the time is up.
    let t0 = Instant::now();
    launch.stop(Duration::from_millis(200)).unwrap();
    assert!(t0.elapsed() < Duration::from_secs(5));
    let mut not_stopped: Vec<String> = seen
        .lock()
        .unwrap()
        .iter()
        .filter_map(|e| match e {
            LaunchEvent::NotStopped { unit } => Some(unit.clone()),
            _ => None,
        })
        .collect();
    not_stopped.sort();
    assert_eq!(not_stopped, ["robot1", "robot2"]);
}

#[test]
fn bad_launch_parameters_are_refused_with_the_field() {
    let bad = |params: LaunchParams| {
        Launch::start(&["a".to_string()], &params, |_| sh("true"), |_: &LaunchEvent| {})
            .err()
            .unwrap()
            .to_string()
    };
    let p = LaunchParams { epoch_unix_ms: 0, speed: 0.0, faults: Vec::new() };
    assert!(bad(p.clone()).contains("`speed`"));
    let f = Fault { unit: "robot2".into(), kill_at: 5.0, restart_at: Some(4.0) };
    assert!(bad(LaunchParams { speed: 1.0, faults: vec![f], ..p }).contains("`faults`"));
}
