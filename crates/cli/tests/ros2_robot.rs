//! `hri sim --ros2` as a Nav2 user's ROS 2 node sees it: a real rclpy node (Fast DDS, from
//! `scripts/ros2-venv`, with the nav2_msgs and tf2_msgs stand-ins built there) reads the robot's standard
//! topics and drives it with Nav2's `navigate_to_pose` action: one goal to SUCCEEDED, one cancelled.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;

use std::path::PathBuf;
use std::process::{Command, Stdio};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn python() -> PathBuf {
    let out = Command::new(root().join("scripts/ros2-venv")).output().unwrap();
    assert!(out.status.success(), "scripts/ros2-venv failed: {}", String::from_utf8_lossy(&out.stderr));
    PathBuf::from(String::from_utf8_lossy(&out.stdout).trim())
}

#[test]
fn an_rclpy_node_reads_hri_sims_topics_and_drives_it_with_navigate_to_pose() {
    let python = python();
    let mut sim = Command::new(env!("CARGO_BIN_EXE_hri"))
        .current_dir(root())
        .args(["sim", "--ros2", "--domain", "64", "--realtime", "2", "--max-seconds", "240"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // The office's start is at (0.5, 4.0) in the corridor: a goal 1.5 m east, then one 8 m further that
    // the node cancels.
    let out = Command::new(python)
        .arg(root().join("scripts/ros2_nav2_interop.py"))
        .args(["sim", "60", "2.0", "4.0"])
        .env("ROS_DOMAIN_ID", "64")
        .output()
        .unwrap();
    sim.kill().unwrap();
    let sim_out = sim.wait_with_output().unwrap();
    let log =
        format!("{}{}", String::from_utf8_lossy(&sim_out.stdout), String::from_utf8_lossy(&sim_out.stderr));
    let stderr = String::from_utf8_lossy(&out.stderr);
    let lines: Vec<serde_json::Value> =
        String::from_utf8_lossy(&out.stdout).lines().filter_map(|l| serde_json::from_str(l).ok()).collect();
    assert!(out.status.success(), "the rclpy node failed: {lines:?}\n{stderr}\nhri sim said:\n{log}");
    assert_eq!(lines.len(), 4, "{lines:?}");

    let topics = &lines[0]["topics"];
    assert_eq!(
        topics["/map"],
        serde_json::json!({"width": 240, "height": 160, "resolution": 0.05, "frame": "map"})
    );
    assert_eq!(topics["/tf"], serde_json::json!([["map", "odom"], ["odom", "base_link"]]), "{topics}");
    assert_eq!(
        topics["/tf_static"],
        serde_json::json!([
            ["base_link", "base_laser"],
            ["base_link", "camera_link"],
            ["camera_link", "camera_optical_frame"]
        ])
    );
    assert_eq!(
        (topics["/odom"]["frame"].as_str(), topics["/odom"]["child"].as_str()),
        (Some("odom"), Some("base_link"))
    );
    assert_eq!(topics["/scan"]["frame"].as_str(), Some("base_laser"));
    let image = &topics["/camera/image_raw"];
    assert_eq!(
        (
            image["width"].as_u64(),
            image["height"].as_u64(),
            image["encoding"].as_str(),
            image["bytes"].as_u64()
        ),
        (Some(320), Some(240), Some("rgb8"), Some(320 * 240 * 3))
    );
    // The renderer's pinhole: 60° across 320 pixels, square pixels, the centre in the middle.
    let k: Vec<f64> =
        topics["/camera/camera_info"]["k"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    assert!((k[0] - 160.0 / 30f64.to_radians().tan()).abs() < 0.01 && k[0] == k[4], "{k:?}");
    assert_eq!((k[2], k[5]), (160.0, 120.0));
    assert!(topics["/clock"]["sec"].is_u64());

    let (first, second) = (&lines[1], &lines[2]);
    assert_eq!((first["status"].as_i64(), first["error_code"].as_i64()), (Some(4), Some(0)), "{first}");
    let remaining: Vec<f64> =
        first["remaining"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    assert!(remaining.len() >= 5, "feedback while driving: {remaining:?}");
    assert!(
        remaining[0] > 1.0 && *remaining.last().unwrap() < 0.5,
        "the distance left shrinks: {remaining:?}"
    );
    assert_eq!(
        (second["status"].as_i64(), second["goals_canceling"].as_i64()),
        (Some(5), Some(1)),
        "{second}"
    );
    assert_eq!(
        lines[3]["actions"][0],
        serde_json::json!(["/navigate_to_pose", ["nav2_msgs/action/NavigateToPose"]])
    );
    assert!(log.contains("navigate_to_pose goal"), "{log}");
}

#[test]
fn hri_sim_says_what_it_needs() {
    let out = Command::new(env!("CARGO_BIN_EXE_hri")).args(["sim"]).output().unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("add --ros2"));
    let out =
        Command::new(env!("CARGO_BIN_EXE_hri")).args(["sim", "--ros2", "--camera-hz", "0"]).output().unwrap();
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("--camera-hz 0"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // A layout file that is not there is named.
    let out = Command::new(env!("CARGO_BIN_EXE_hri"))
        .args(["robot", "--ros2", "--layout", "no/such.layout.yaml"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("--layout no/such.layout.yaml"), "{err}");
    // A remapping that is not FROM:=TO, or names something that is no ROS 2 name, is refused by name.
    for (rule, says) in [("odom", "FROM:=TO"), ("odom:=~/odom", "not a ROS 2 name")] {
        let out = Command::new(env!("CARGO_BIN_EXE_hri"))
            .args(["robot", "--ros2", "--remap", rule])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && err.contains("--remap") && err.contains(says), "{rule}: {err}");
    }
}

/// Spawns `hri` with `args`, its stdout lines sent to the returned channel as they come.
fn spawn_hri(args: &[&str]) -> (std::process::Child, std::sync::mpsc::Receiver<String>) {
    use std::io::BufRead;
    let mut child = Command::new(env!("CARGO_BIN_EXE_hri"))
        .current_dir(root())
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    let stdout = child.stdout.take().unwrap();
    std::thread::spawn(move || {
        for line in std::io::BufReader::new(stdout).lines().map_while(Result::ok) {
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    (child, rx)
}

/// The web view's state, when it answers (it may be between two states of the run).
fn page_state(addr: &str) -> Option<serde_json::Value> {
    let (status, body) = common::http(addr, "GET", "/api/state", "");
    if status == 200 { serde_json::from_str(&body).ok() } else { None }
}

#[test]
fn the_brain_and_the_body_in_two_processes_over_standard_ros_2_find_the_target() {
    use std::time::{Duration, Instant};
    // The brain first (teaching, calibration); the body once the brain waits for its clock, so that the
    // world's clock starts with the mission as in `hri run`.
    let (mut brain, lines) = spawn_hri(&[
        "robot",
        "--ros2",
        "--seed",
        "2",
        "--domain",
        "65",
        "--use-sim-time",
        "--realtime",
        "2",
        "--max-seconds",
        "300",
        // A robot whose camera and navigator live under other names, remapped on both sides as ROS 2
        // nodes are (`--ros-args -r`): the leading `/` is optional.
        "--remap",
        "camera/image_raw:=oakd/rgb/image_raw",
        "--remap",
        "/navigate_to_pose:=robot7/navigate_to_pose",
        // The rooms from a layout file beside the robot's map (here the world's own).
        "--layout",
        "maps/office/office.layout.yaml",
        // The person answers on the web page (this test, truthfully: seed 2's box is in room 1).
        "--human",
        "web",
        "--serve",
        "127.0.0.1:0",
    ]);
    let mut said = Vec::new();
    let start = Instant::now();
    while !said.iter().any(|l: &String| l.contains("waiting for the robot's /clock")) {
        assert!(start.elapsed() < Duration::from_secs(120), "the brain never got ready: {said:?}");
        if let Ok(l) = lines.recv_timeout(Duration::from_millis(200)) {
            said.push(l);
        }
    }
    let addr = said
        .iter()
        .find_map(|l| l.split("the live view: http://").nth(1))
        .and_then(|rest| rest.split_whitespace().next())
        .unwrap_or_else(|| panic!("no live view: {said:?}"))
        .to_string();
    let (mut answered, mut seen_pose) = (Vec::new(), false);
    let (mut body, _) = spawn_hri(&[
        "sim",
        "--ros2",
        "--seed",
        "2",
        "--domain",
        "65",
        "--realtime",
        "2",
        "--camera-hz",
        "4",
        "--max-seconds",
        "600",
        "--remap",
        "/camera/image_raw:=/oakd/rgb/image_raw",
        "--remap",
        "navigate_to_pose:=/robot7/navigate_to_pose",
    ]);
    let status = loop {
        while let Ok(l) = lines.try_recv() {
            said.push(l);
        }
        if let Some(s) = brain.try_wait().unwrap() {
            break s;
        }
        if start.elapsed() > Duration::from_secs(400) {
            brain.kill().unwrap();
            body.kill().unwrap();
            panic!("the split mission did not end: {said:#?}");
        }
        // The page's state: the robot's pose (from /tf and /odom) and the questions open now.
        if let Some(state) = page_state(&addr) {
            seen_pose |= state["robots"][0]["estimate"]["x"].is_number();
            for q in state["questions"].as_array().into_iter().flatten() {
                let subject = q["subject"].as_str().unwrap_or("").to_string();
                let yes_no = q["choices"] == serde_json::json!(["yes", "no"]);
                let reply = if !yes_no {
                    "I don't know"
                } else if subject == "room 1" {
                    "yes"
                } else {
                    "no"
                };
                let body = format!("{{\"id\": {}, \"answer\": \"{reply}\"}}", q["id"]);
                if common::http(&addr, "POST", "/api/answer", &body).0 == 200 && yes_no {
                    answered.push(format!("{reply} to {subject}"));
                }
            }
        }
        std::thread::sleep(Duration::from_millis(100));
    };
    body.kill().unwrap();
    body.wait().unwrap();
    while let Ok(l) = lines.recv_timeout(Duration::from_millis(500)) {
        said.push(l);
    }
    let text = said.join("\n");
    assert_eq!(status.code(), Some(0), "the brain did not find the target:\n{text}");
    assert!(text.contains("action /robot7/navigate_to_pose, camera /oakd/rgb/image_raw"), "{text}");
    assert!(text.contains("divided by maps/office/office.layout.yaml: 6 rooms"), "{text}");
    // The person answered on the page, the brain heard it, and the page showed where the robot was.
    assert!(!answered.is_empty(), "no yes/no question on the page:\n{text}");
    for a in &answered {
        assert!(text.contains(&format!("the person says {a}")), "{a}:\n{text}");
    }
    assert!(seen_pose, "the page never showed the robot's pose");
    let verdict = said.iter().rev().find(|l| l.starts_with("hri robot: declared")).expect("a declaration");
    assert!(verdict.ends_with(": found"), "{verdict}");
    // It went there by navigate_to_pose and looked round by turning the body.
    assert!(text.contains("navigation: Arrived"), "{text}");
    assert!(text.contains("analyses the scene"), "{text}");
    // The same mission in one process finds it too.
    let run = Command::new(env!("CARGO_BIN_EXE_hri"))
        .current_dir(root())
        .args(["run", "--seed", "2"])
        .output()
        .unwrap();
    assert_eq!(run.status.code(), Some(0), "{}", String::from_utf8_lossy(&run.stdout));
}

/// `hri robot --ros2` drives a fake Nav2 robot written with rclpy (`scripts/ros2_nav2_interop.py robot`:
/// the office's map, tf, odometry, a grey camera, `/cmd_vel`, and a navigate_to_pose ActionServer over a
/// base that moves in straight lines, a camera wider and higher than the simulated one): the brain takes
/// the camera's model from its camera info and `/tf_static`, its goals reach the rclpy server, it turns the
/// robot to look round and analyses the rclpy camera's images. There is nothing to find in grey images: the run ends unfound.
#[test]
fn the_brain_drives_a_fake_nav2_robot_written_with_rclpy() {
    use std::io::Write;
    let mut fake = Command::new(python())
        .arg(root().join("scripts/ros2_nav2_interop.py"))
        .args(["robot", "120"])
        .arg(root().join("maps/office/office.pgm"))
        .args(["0.05", "0.5", "4.0"])
        .env("ROS_DOMAIN_ID", "66")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let brain = Command::new(env!("CARGO_BIN_EXE_hri"))
        .current_dir(root())
        .args(["robot", "--ros2", "--domain", "66", "--max-seconds", "40", "--max-questions", "0"])
        // A robot with a map and no layout: the whole map is one room.
        .args(["--hl-sensor", "hand-set", "--layout", "none"])
        .output()
        .unwrap();
    fake.stdin.take().unwrap().write_all(b"done\n").unwrap();
    let fake_out = fake.wait_with_output().unwrap();
    let said = String::from_utf8_lossy(&brain.stdout);
    let lines: Vec<serde_json::Value> = String::from_utf8_lossy(&fake_out.stdout)
        .lines()
        .filter_map(|l| serde_json::from_str(l).ok())
        .collect();
    let context = format!(
        "the brain said:\n{said}{}\nthe fake robot said: {lines:?}\n{}",
        String::from_utf8_lossy(&brain.stderr),
        String::from_utf8_lossy(&fake_out.stderr)
    );
    assert_eq!(brain.status.code(), Some(3), "nothing to find in grey images: {context}");
    assert!(said.contains("the robot's camera: 320x240 rgb8 images"), "{context}");
    // Its camera info and static transforms are the vision's camera model, taught again for them.
    assert!(said.contains("the robot's camera: 320x240, 77.3° across, 0.55 m above base_link"), "{context}");
    assert!(said.contains("teaching the vision again for the robot's camera"), "{context}");
    assert!(said.contains("the whole of the robot's map is one room"), "{context}");
    assert!(said.contains("navigation: Arrived") && said.contains("analyses the scene"), "{context}");
    let goals: Vec<&serde_json::Value> = lines.iter().filter(|l| l.get("goal").is_some()).collect();
    assert!(!goals.is_empty(), "{context}");
    for g in &goals {
        let (x, y) = (g["goal"]["x"].as_f64().unwrap(), g["goal"]["y"].as_f64().unwrap());
        assert_eq!(g["goal"]["frame"].as_str(), Some("map"));
        assert!((0.0..12.0).contains(&x) && (0.0..8.0).contains(&y), "a goal inside the office: {g}");
    }
    assert_eq!(goals[0]["status"].as_i64(), Some(4), "{context}");
    // A goal still running when the fake robot is told to stop may print its line after the summary.
    let robot = lines.iter().find_map(|l| l.get("robot")).unwrap_or_else(|| panic!("no summary: {context}"));
    assert!(robot["turns"].as_u64().unwrap() > 0, "it turned the robot to look round: {context}");
    assert!(robot["images"].as_u64().unwrap() > 0, "{context}");
}

/// The brain and the body in two network namespaces joined by a veth pair (private addresses inside a
/// user and network namespace this test creates: nothing leaves it), each on its own interface
/// (`--dds-interface`): the same mission, over a real link rather than loopback.
#[test]
fn the_brain_and_the_body_in_two_network_namespaces_joined_by_a_veth_pair() {
    let can = Command::new("unshare")
        .args(["-rn", "sh", "-c", "ip link add name hri-a type veth peer name hri-b"])
        .output();
    if !can.is_ok_and(|o| o.status.success()) {
        eprintln!(
            "skipped: this machine allows no user and network namespaces with a veth pair (unshare -rn)"
        );
        return;
    }
    let script = r#"
set -e
hri=$1; log=$2
ip link set lo up
ip link add name hri-brain type veth peer name hri-body
unshare -n sleep 600 & ns=$!
sleep 0.3
ip link set hri-body netns $ns
ip addr add 10.77.0.1/24 dev hri-brain
ip link set hri-brain up
nsenter --net=/proc/$ns/ns/net sh -c "ip link set lo up; ip addr add 10.77.0.2/24 dev hri-body; ip link set hri-body up"
"$hri" robot --ros2 --seed 2 --domain 71 --dds-interface hri-brain --use-sim-time --realtime 2 --max-seconds 300 > "$log/brain.log" 2>&1 &
brain=$!
n=0
until grep -q "waiting for the robot" "$log/brain.log"; do sleep 0.2; n=$((n + 1)); [ $n -lt 600 ]; done
nsenter --net=/proc/$ns/ns/net "$hri" sim --ros2 --seed 2 --domain 71 --dds-interface hri-body --realtime 2 --camera-hz 4 --max-seconds 700 > "$log/body.log" 2>&1 &
body=$!
set +e
wait $brain
echo "brain exit $?"
echo "rx_bytes $(awk '/hri-brain:/ {print $2}' /proc/net/dev)"
kill $body $ns
"#;
    let dir = std::env::temp_dir().join(format!("hri-veth-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = Command::new("unshare")
        .args(["-rn", "sh", "-c", script, "sh", env!("CARGO_BIN_EXE_hri")])
        .arg(&dir)
        .current_dir(root())
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&out.stdout);
    let brain = std::fs::read_to_string(dir.join("brain.log")).unwrap_or_default();
    let body = std::fs::read_to_string(dir.join("body.log")).unwrap_or_default();
    let context = format!("{said}{}\nbrain:\n{brain}\nbody:\n{body}", String::from_utf8_lossy(&out.stderr));
    assert!(said.contains("brain exit 0"), "{context}");
    assert!(
        brain.contains("(10.77.0.1;") && body.contains("(10.77.0.2)"),
        "each on its interface: {context}"
    );
    let verdict = brain.lines().rev().find(|l| l.starts_with("hri robot: declared")).expect("a declaration");
    assert!(verdict.ends_with(": found"), "{verdict}");
    // The map, the images and the rest crossed the veth link (a still alone is 230 KB).
    let rx: u64 = said.lines().find_map(|l| l.strip_prefix("rx_bytes ")).unwrap().trim().parse().unwrap();
    assert!(rx > 2_000_000, "{rx} bytes came over the link: {context}");
    let _ = std::fs::remove_dir_all(&dir);
}
