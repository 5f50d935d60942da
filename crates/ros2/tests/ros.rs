//! Against a real ROS 2 node: rclpy on rmw_fastrtps_cpp (eProsima Fast DDS), installed from the ROS 2 wheels
//! by `scripts/ros2-venv`, on loopback only. It receives our `geometry_msgs/Twist`, latched
//! `nav_msgs/OccupancyGrid`, best-effort `sensor_msgs/LaserScan` and `geometry_msgs/PoseWithCovarianceStamped`,
//! publishes three of those types to us, and reads the ROS graph: our topics with their ROS types, our nodes
//! (from the `ros_discovery_info` we announce) and each publisher's node and QoS. Both sides check field by
//! field.
#![cfg(feature = "dds")]
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;
use common::{check_peer_twist_and_map, python, received, root};

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use hri_bus::msg::*;
use hri_nav::{LaserScan, Pose2, PoseEstimate, Twist};
use hri_ros2::dds::{Dds, DdsParams, RosNode};
use serde_json::{Value, json};

fn map() -> Message {
    Message::Map(MapMsg {
        width: 3,
        height: 2,
        resolution: 0.05,
        origin: Pose2 { x: -1.5, y: 2.25, yaw: 0.0 },
        data: vec![-1, 0, 100, 50, 0, 100],
    })
}

fn ours() -> Vec<(&'static str, Message)> {
    vec![
        ("cmd_vel", Message::Twist(Twist { linear: 0.5, angular: -0.25 })),
        (
            "scan",
            Message::Scan(LaserScan {
                angle_min: -0.5,
                angle_increment: 0.25,
                range_max: 8.0,
                ranges: vec![1.0, 2.5, 8.0, 0.75, 3.0],
            }),
        ),
        (
            "amcl_pose",
            Message::PoseEstimate(PoseEstimate {
                pose: Pose2 { x: 1.25, y: -0.5, yaw: 0.0 },
                covariance: [[0.01, 0.0, 0.0], [0.0, 0.04, 0.0], [0.0, 0.0, 0.09]],
            }),
        ),
    ]
}

#[test]
fn a_ros_2_node_and_we_exchange_messages_and_it_sees_our_topics_nodes_and_qos() {
    let python = python();
    let mut dds = Dds::new(&DdsParams { domain: 5, ..DdsParams::default() }).unwrap();
    let mut publishes = vec!["map".to_string(), "v_pack".to_string()];
    publishes.extend(ours().iter().map(|(t, _)| t.to_string()));
    let subscribes: Vec<String> =
        ["cmd_vel", "map", "amcl_pose"].iter().map(|t| format!("test/{t}")).collect();
    for t in &publishes {
        dds.advertise(t).unwrap();
    }
    for t in &subscribes {
        dds.subscribe(t).unwrap();
    }
    let publisher = RosNode { name: "hri_check".into(), publishes, subscribes: Vec::new() };
    let listener = RosNode { name: "robot2/listener".into(), publishes: Vec::new(), subscribes };
    dds.announce(vec![publisher, listener]).unwrap();
    // The map goes out once, before the ROS 2 node exists: transient local must deliver it late.
    dds.publish("map", &map(), Time(3_000_000)).unwrap();
    let mut child = Command::new(python)
        .arg(root().join("scripts/ros2_rclpy_interop.py"))
        .arg("40")
        .env("ROS_DOMAIN_ID", "5")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Told on its stdin when we have what we need.
    let mut done = child.stdin.take();
    let ros = std::thread::spawn(move || child.wait_with_output());
    let start = Instant::now();
    let mut got: Vec<(String, Message)> = Vec::new();
    while !ros.is_finished() && start.elapsed() < Duration::from_secs(45) {
        for (topic, msg) in ours() {
            dds.publish(topic, &msg, Time(3_000_000)).unwrap();
        }
        for t in ["test/cmd_vel", "test/map", "test/amcl_pose"] {
            for m in dds.take(t).unwrap() {
                if !got.iter().any(|(n, _)| n == t) {
                    got.push((t.to_string(), m.unwrap()));
                }
            }
        }
        if got.len() == 3
            && let Some(mut stdin) = done.take()
        {
            use std::io::Write;
            stdin.write_all(b"done\n").unwrap();
        }
        std::thread::sleep(Duration::from_millis(200));
    }
    let out = ros.join().unwrap().unwrap();
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(out.status.success(), "rclpy: {text}{}", String::from_utf8_lossy(&out.stderr));
    eprintln!("rclpy received:\n{text}");
    let lines: Vec<Value> = text.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    let value = |topic: &str| lines.iter().find(|v| v["topic"] == topic).map(|v| v["value"].clone()).unwrap();

    // What the ROS 2 node received, field by field.
    let tw = value("/cmd_vel");
    assert_eq!((tw["linear"]["x"].as_f64(), tw["angular"]["z"].as_f64()), (Some(0.5), Some(-0.25)));
    let m = value("/map");
    assert_eq!((m["info"]["width"].as_u64(), m["info"]["height"].as_u64()), (Some(3), Some(2)));
    assert_eq!(m["data"], json!([-1, 0, 100, 50, 0, 100]));
    assert_eq!(m["info"]["resolution"].as_f64().map(|r| r as f32), Some(0.05f32));
    assert_eq!(m["info"]["origin"]["position"]["y"].as_f64(), Some(2.25));
    assert_eq!(m["header"]["frame_id"], "map");
    let s = value("/scan");
    assert_eq!(s["ranges"], json!([1.0, 2.5, 8.0, 0.75, 3.0]));
    assert_eq!((s["angle_min"].as_f64(), s["angle_max"].as_f64()), (Some(-0.5), Some(0.5)));
    assert_eq!((s["angle_increment"].as_f64(), s["range_max"].as_f64()), (Some(0.25), Some(8.0)));
    let p = value("/amcl_pose");
    assert_eq!(p["pose"]["pose"]["position"]["x"].as_f64(), Some(1.25));
    assert_eq!(p["pose"]["pose"]["orientation"]["w"].as_f64(), Some(1.0));
    let cov = p["pose"]["covariance"].as_array().unwrap();
    assert_eq!((cov[0].as_f64(), cov[7].as_f64(), cov[35].as_f64()), (Some(0.01), Some(0.04), Some(0.09)));
    assert_eq!(p["header"]["stamp"], json!({"sec": 3, "nanosec": 0}));

    // The ROS graph as `ros2 topic list -t`, `ros2 node list` and `ros2 topic info -v` would show it.
    let graph = &lines.iter().find(|v| v.get("graph").is_some()).unwrap()["graph"];
    for (topic, ty) in [
        ("/cmd_vel", "geometry_msgs/msg/Twist"),
        ("/map", "nav_msgs/msg/OccupancyGrid"),
        ("/scan", "sensor_msgs/msg/LaserScan"),
        ("/amcl_pose", "geometry_msgs/msg/PoseWithCovarianceStamped"),
        ("/v_pack", "hri_msgs/msg/VPack"),
        ("/test/map", "nav_msgs/msg/OccupancyGrid"),
    ] {
        assert_eq!(graph["topics"][topic], json!([ty]), "{topic} in {}", graph["topics"]);
    }
    let nodes = graph["nodes"].as_array().unwrap();
    for n in ["/hri_check", "/robot2/listener", "/hri_interop_check"] {
        assert!(nodes.contains(&json!(n)), "{n} not in {nodes:?}");
    }
    let publisher = |topic: &str| graph["publishers"][topic][0].clone();
    assert_eq!(graph["publishers"]["/map"].as_array().map(Vec::len), Some(1));
    assert_eq!(publisher("/map")["node"], "hri_check");
    assert_eq!(publisher("/map")["namespace"], "/");
    assert_eq!(
        (&publisher("/map")["reliability"], &publisher("/map")["durability"]),
        (&json!("RELIABLE"), &json!("TRANSIENT_LOCAL"))
    );
    assert_eq!(publisher("/scan")["reliability"], "BEST_EFFORT");
    assert_eq!(
        (&publisher("/cmd_vel")["reliability"], &publisher("/cmd_vel")["durability"]),
        (&json!("RELIABLE"), &json!("VOLATILE"))
    );

    // What we received from the ROS 2 node, field by field.
    check_peer_twist_and_map(&got);
    let Message::PoseEstimate(e) = received(&got, "test/amcl_pose") else { panic!("not a pose estimate") };
    assert_eq!((e.pose.x, e.pose.y), (2.5, -1.25));
    assert!((e.pose.yaw - 0.5).abs() < 1e-12, "yaw {}", e.pose.yaw);
    assert_eq!((e.covariance[0][0], e.covariance[1][1], e.covariance[2][2]), (0.04, 0.09, 0.01));
}
