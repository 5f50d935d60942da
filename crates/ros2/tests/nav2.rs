//! Nav2's `navigate_to_pose` action over DDS on loopback: our client and our server (a goal with feedback
//! that succeeds, one cancelled, one preempted, a cancel of a goal that had ended), and each of them against
//! rclpy's (`scripts/ros2_nav2_interop.py`, rmw_fastrtps_cpp, nav2_msgs built by `scripts/ros2-venv`).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;
use common::{python, root};

use std::process::{Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use hri_ros2::dds::DdsParams;
use hri_ros2::nav2::{
    ClientEvent, GoalKey, GoalState, NavigateClient, NavigateServer, NavigateToPoseFeedback,
    NavigateToPoseGoal, NavigateToPoseResult, Outcome, ServerEvent,
};
use hri_ros2::types::{Header, Point, Pose, PoseStamped};

fn goal_at(x: f64, y: f64) -> NavigateToPoseGoal {
    NavigateToPoseGoal {
        pose: PoseStamped {
            header: Header { frame_id: "map".into(), ..Default::default() },
            pose: Pose { position: Point { x, y, z: 0.0 }, ..Default::default() },
        },
        behavior_tree: String::new(),
    }
}

/// Polls both sides until `done` holds of what the client saw, handing each of the server's events to
/// `serve`.
fn run_until(
    server: &mut NavigateServer,
    client: &mut NavigateClient,
    mut serve: impl FnMut(&mut NavigateServer, ServerEvent),
    mut done: impl FnMut(&mut NavigateClient, &[ClientEvent]) -> bool,
) -> Vec<ClientEvent> {
    let start = Instant::now();
    let mut seen = Vec::new();
    while start.elapsed() < Duration::from_secs(20) {
        for e in server.poll().unwrap() {
            serve(server, e);
        }
        seen.extend(client.poll().unwrap());
        if done(client, &seen) {
            return seen;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    panic!("timed out; the client saw {seen:?}");
}

fn finished(events: &[ClientEvent], goal: GoalKey) -> Option<(GoalState, NavigateToPoseResult)> {
    events.iter().find_map(|e| match e {
        ClientEvent::Finished { goal: g, state, result } if *g == goal => Some((*state, result.clone())),
        _ => None,
    })
}

#[test]
fn goals_succeed_with_feedback_are_cancelled_and_preempted() {
    let params = DdsParams { domain: 61, ..Default::default() };
    let mut server = NavigateServer::new(&params, "bt_navigator", "navigate_to_pose").unwrap();
    let mut client = NavigateClient::new(&params, "test_client", "navigate_to_pose").unwrap();
    let start = Instant::now();
    while !client.server_ready() {
        assert!(start.elapsed() < Duration::from_secs(20), "the server was never discovered");
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(300));

    // 1. Feedback, then success.
    let first = client.send(goal_at(2.0, -1.5)).unwrap();
    let mut received = None;
    let events = run_until(
        &mut server,
        &mut client,
        |s, e| {
            if let ServerEvent::Goal { goal, request } = e {
                received = Some(request);
                let feedback = NavigateToPoseFeedback { distance_remaining: 1.25, ..Default::default() };
                s.feedback(goal, feedback).unwrap();
                std::thread::sleep(Duration::from_millis(100));
                s.finish(goal, Outcome::Succeeded, NavigateToPoseResult::default()).unwrap();
            }
        },
        |_, seen| finished(seen, first).is_some(),
    );
    assert_eq!(received, Some(goal_at(2.0, -1.5)), "the goal arrives field for field");
    assert!(events.contains(&ClientEvent::Accepted { goal: first }), "{events:?}");
    assert!(
        events.iter().any(|e| matches!(e, ClientEvent::Feedback { goal, feedback }
            if *goal == first && feedback.distance_remaining == 1.25)),
        "{events:?}"
    );
    assert_eq!(finished(&events, first).unwrap().0, GoalState::Ended(Outcome::Succeeded));
    assert!(server.active().is_empty());
    assert!(client.pending().is_empty());

    // 2. Cancelled once accepted: the server hears the cancel and ends the goal CANCELED.
    let second = client.send(goal_at(5.0, 5.0)).unwrap();
    let mut cancels = Vec::new();
    let mut asked = false;
    let events = run_until(
        &mut server,
        &mut client,
        |s, e| {
            if let ServerEvent::Cancel { goal } = e {
                cancels.push(goal);
                let result = NavigateToPoseResult { error_code: 0, error_msg: "stopped".into() };
                s.finish(goal, Outcome::Canceled, result).unwrap();
            }
        },
        |c, seen| {
            if !asked && seen.contains(&ClientEvent::Accepted { goal: second }) {
                c.cancel(second).unwrap();
                asked = true;
            }
            finished(seen, second).is_some()
        },
    );
    assert_eq!(cancels, [second]);
    let (state, result) = finished(&events, second).unwrap();
    assert_eq!((state, result.error_msg.as_str()), (GoalState::Ended(Outcome::Canceled), "stopped"));

    // 3. A newer goal preempts the one executing, which ends ABORTED with the navigator's code.
    let third = client.send(goal_at(1.0, 1.0)).unwrap();
    let mut fourth = None;
    let mut executing: Option<GoalKey> = None;
    let events = run_until(
        &mut server,
        &mut client,
        |s, e| {
            if let ServerEvent::Goal { goal, .. } = e
                && let Some(old) = executing.replace(goal)
            {
                let result = NavigateToPoseResult {
                    error_code: NavigateToPoseResult::UNKNOWN,
                    error_msg: "preempted by a newer goal".into(),
                };
                s.finish(old, Outcome::Aborted, result).unwrap();
                s.finish(goal, Outcome::Succeeded, NavigateToPoseResult::default()).unwrap();
            }
        },
        |c, seen| {
            if fourth.is_none() && seen.contains(&ClientEvent::Accepted { goal: third }) {
                fourth = Some(c.send(goal_at(-1.0, 0.5)).unwrap());
            }
            fourth.is_some_and(|f| finished(seen, f).is_some()) && finished(seen, third).is_some()
        },
    );
    let (state, result) = finished(&events, third).unwrap();
    assert_eq!(
        (state, result.error_code),
        (GoalState::Ended(Outcome::Aborted), NavigateToPoseResult::UNKNOWN)
    );
    assert_eq!(finished(&events, fourth.unwrap()).unwrap().0, GoalState::Ended(Outcome::Succeeded));

    // 4. A cancel of a goal that ended changes nothing; the server keeps no active goal.
    client.cancel(first).unwrap();
    let start = Instant::now();
    while start.elapsed() < Duration::from_millis(500) {
        assert!(server.poll().unwrap().is_empty(), "a cancel of an ended goal is no event");
        client.poll().unwrap();
        std::thread::sleep(Duration::from_millis(10));
    }
    assert!(server.active().is_empty());
    assert!(server.finish(first, Outcome::Succeeded, NavigateToPoseResult::default()).is_err());
}

/// A server whose action is remapped (`--remap navigate_to_pose:=/robot7/navigate_to_pose`) is found under
/// the new name by a client that asks for it by that name, and not under the old one.
#[test]
fn a_remapped_action_is_served_under_its_new_name() {
    use hri_ros2::dds::Remap;
    let remap = Remap::parse(&["navigate_to_pose:=/robot7/navigate_to_pose".to_string()]).unwrap();
    let served = DdsParams { domain: 67, remap, ..Default::default() };
    let plain = DdsParams { domain: 67, ..Default::default() };
    let mut server = NavigateServer::new(&served, "bt_navigator", "navigate_to_pose").unwrap();
    let old_name = NavigateClient::new(&plain, "old_client", "navigate_to_pose").unwrap();
    let mut client = NavigateClient::new(&plain, "new_client", "/robot7/navigate_to_pose").unwrap();
    let start = Instant::now();
    while !client.server_ready() {
        assert!(start.elapsed() < Duration::from_secs(20), "the remapped server was never discovered");
        std::thread::sleep(Duration::from_millis(20));
    }
    assert!(!old_name.server_ready(), "nothing serves the old name");
    std::thread::sleep(Duration::from_millis(300));
    let goal = client.send(goal_at(1.0, 2.0)).unwrap();
    let events = run_until(
        &mut server,
        &mut client,
        |s, e| {
            if let ServerEvent::Goal { goal, .. } = e {
                s.finish(goal, Outcome::Succeeded, NavigateToPoseResult::default()).unwrap();
            }
        },
        |_, seen| finished(seen, goal).is_some(),
    );
    assert_eq!(finished(&events, goal).unwrap().0, GoalState::Ended(Outcome::Succeeded));
}

/// The JSON lines a peer script printed.
fn json_lines(out: &[u8]) -> Vec<serde_json::Value> {
    String::from_utf8_lossy(out).lines().filter_map(|l| serde_json::from_str(l).ok()).collect()
}

/// An rclpy ActionClient (rmw_fastrtps_cpp) drives our server: a goal with feedback that succeeds, and a
/// goal it cancels; the ROS graph lists our action with Nav2's type.
#[test]
fn an_rclpy_client_sends_goals_to_our_server_and_cancels_one() {
    let params = DdsParams { domain: 62, ..Default::default() };
    let mut server = NavigateServer::new(&params, "bt_navigator", "navigate_to_pose").unwrap();
    let child = Command::new(python())
        .arg(root().join("scripts/ros2_nav2_interop.py"))
        .args(["client", "40", "2.0", "-1.5"])
        .env("ROS_DOMAIN_ID", "62")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let output = Arc::new(Mutex::new(None));
    let waiter = {
        let output = Arc::clone(&output);
        std::thread::spawn(move || *output.lock().unwrap() = Some(child.wait_with_output().unwrap()))
    };
    // A goal drives for 0.5 s with feedback every 0.1 s; a cancel stops it at once.
    let mut driving: Vec<(GoalKey, Instant, f32)> = Vec::new();
    let mut goals = Vec::new();
    let start = Instant::now();
    while output.lock().unwrap().is_none() {
        assert!(start.elapsed() < Duration::from_secs(60), "the rclpy client did not finish");
        for e in server.poll().unwrap() {
            match e {
                ServerEvent::Goal { goal, request } => {
                    goals.push(request);
                    driving.push((goal, Instant::now(), 1.0));
                }
                ServerEvent::Cancel { goal } => {
                    driving.retain(|(g, _, _)| *g != goal);
                    let result = NavigateToPoseResult { error_code: 0, error_msg: "cancelled".into() };
                    server.finish(goal, Outcome::Canceled, result).unwrap();
                }
            }
        }
        for (goal, since, remaining) in &mut driving {
            *remaining -= 0.2;
            server
                .feedback(
                    *goal,
                    NavigateToPoseFeedback { distance_remaining: *remaining, ..Default::default() },
                )
                .unwrap();
            if since.elapsed() > Duration::from_millis(500) {
                server.finish(*goal, Outcome::Succeeded, NavigateToPoseResult::default()).unwrap();
            }
        }
        driving.retain(|(_, since, _)| since.elapsed() <= Duration::from_millis(500));
        std::thread::sleep(Duration::from_millis(100));
    }
    waiter.join().unwrap();
    let out = output.lock().unwrap().take().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "the rclpy client failed: {stderr}");
    let lines = json_lines(&out.stdout);
    assert_eq!(lines.len(), 3, "{lines:?} {stderr}");
    assert_eq!(
        (lines[0]["status"].as_i64(), lines[0]["error_code"].as_i64()),
        (Some(4), Some(0)),
        "{lines:?}"
    );
    assert!(lines[0]["feedback"].as_u64().unwrap() >= 2, "feedback reaches rclpy: {lines:?}");
    assert_eq!(lines[0]["remaining"][0].as_f64(), Some(0.8));
    assert_eq!(
        (lines[1]["status"].as_i64(), lines[1]["goals_canceling"].as_i64()),
        (Some(5), Some(1)),
        "{lines:?}"
    );
    assert_eq!(lines[1]["error_msg"].as_str(), Some("cancelled"));
    assert_eq!(
        lines[2]["actions"][0],
        serde_json::json!(["/navigate_to_pose", ["nav2_msgs/action/NavigateToPose"]])
    );
    // The goals arrived field for field.
    assert_eq!(goals[0], goal_at(2.0, -1.5));
    assert_eq!(goals[1], goal_at(5.0, 5.0));
}

/// Our client drives an rclpy ActionServer (a fake Nav2 over a base that moves 1 m/s): a goal with
/// feedback that succeeds, and one we cancel.
#[test]
fn our_client_drives_an_rclpy_navigate_to_pose_server() {
    let mut child = Command::new(python())
        .arg(root().join("scripts/ros2_nav2_interop.py"))
        .args(["server", "60"])
        .env("ROS_DOMAIN_ID", "63")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let params = DdsParams { domain: 63, ..Default::default() };
    let mut client = NavigateClient::new(&params, "vs_planner", "navigate_to_pose").unwrap();
    let start = Instant::now();
    while !client.server_ready() {
        assert!(start.elapsed() < Duration::from_secs(30), "the rclpy server was never discovered");
        std::thread::sleep(Duration::from_millis(50));
    }
    std::thread::sleep(Duration::from_millis(300));
    let poll_until =
        |client: &mut NavigateClient, seen: &mut Vec<ClientEvent>, done: &dyn Fn(&[ClientEvent]) -> bool| {
            let start = Instant::now();
            while !done(seen) {
                assert!(start.elapsed() < Duration::from_secs(20), "timed out; seen {seen:?}");
                seen.extend(client.poll().unwrap());
                std::thread::sleep(Duration::from_millis(20));
            }
        };
    let mut seen = Vec::new();
    let first = client.send(goal_at(0.6, 0.8)).unwrap();
    poll_until(&mut client, &mut seen, &|s| finished(s, first).is_some());
    assert!(seen.contains(&ClientEvent::Accepted { goal: first }), "{seen:?}");
    let remaining: Vec<f32> = seen
        .iter()
        .filter_map(|e| match e {
            ClientEvent::Feedback { goal, feedback } if *goal == first => Some(feedback.distance_remaining),
            _ => None,
        })
        .collect();
    assert!(remaining.len() >= 5 && remaining.windows(2).all(|w| w[1] <= w[0]), "{remaining:?}");
    assert_eq!(
        finished(&seen, first).unwrap(),
        (GoalState::Ended(Outcome::Succeeded), NavigateToPoseResult::default())
    );

    let second = client.send(goal_at(20.0, 0.0)).unwrap();
    poll_until(&mut client, &mut seen, &|s| s.contains(&ClientEvent::Accepted { goal: second }));
    client.cancel(second).unwrap();
    poll_until(&mut client, &mut seen, &|s| finished(s, second).is_some());
    let (state, result) = finished(&seen, second).unwrap();
    assert_eq!((state, result.error_msg.as_str()), (GoalState::Ended(Outcome::Canceled), "canceled"));

    use std::io::Write;
    child.stdin.take().unwrap().write_all(b"done\n").unwrap();
    let out = child.wait_with_output().unwrap();
    let lines = json_lines(&out.stdout);
    assert_eq!(lines.len(), 2, "{lines:?} {}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(lines[0]["goal"], serde_json::json!({"x": 0.6, "y": 0.8}));
    assert_eq!((lines[0]["status"].as_i64(), lines[1]["status"].as_i64()), (Some(4), Some(5)));
}
