//! The runtime's topics on DDS against an independent implementation, on loopback only: Cyclone DDS's
//! Python binding subscribes to what we publish (a `geometry_msgs/Twist`, a `nav_msgs/OccupancyGrid`, our
//! `hri_msgs/VPack`) and publishes the same types to us; both sides check what they got field by field.
#![cfg(feature = "dds")]
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;
use common::{check_peer_twist_and_map, python, root};

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use hri_bus::msg::*;
use hri_nav::{Pose2, Twist};
use hri_ros2::dds::{Dds, DdsParams};

fn ours() -> Vec<(&'static str, Message)> {
    vec![
        ("cmd_vel", Message::Twist(Twist { linear: 0.5, angular: -0.25 })),
        (
            "map",
            Message::Map(MapMsg {
                width: 3,
                height: 2,
                resolution: 0.05,
                origin: Pose2 { x: -1.5, y: 2.25, yaw: 0.0 },
                data: vec![-1, 0, 100, 50, 0, 100],
            }),
        ),
        (
            "v_pack",
            Message::VPack(VPack {
                image_id: 12,
                capture_id: 3,
                detections: vec![Detection {
                    class: "blue box".into(),
                    distance: 1.75,
                    bearing: -0.4,
                    probability: 0.93,
                }],
                rois: vec![Roi { x: 10, y: 20, w: 30, h: 40 }],
            }),
        ),
    ]
}

#[test]
fn cyclone_dds_and_we_exchange_twist_occupancy_grid_and_v_pack_on_loopback() {
    let python = python();
    let mut dds = Dds::new(&DdsParams::default()).unwrap();
    for (topic, _) in ours() {
        dds.advertise(topic).unwrap();
        dds.subscribe(&format!("test/{topic}")).unwrap();
    }
    let child = Command::new(python)
        .arg(root().join("scripts/ros2_dds_interop.py"))
        .arg("25")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let cyclone = std::thread::spawn(move || child.wait_with_output());
    let start = Instant::now();
    let mut got: Vec<(String, Message)> = Vec::new();
    // Publish every 0.2 s and take what arrives, until Cyclone is done (it stops two seconds after it has
    // everything) or 30 s pass.
    while !cyclone.is_finished() && start.elapsed() < Duration::from_secs(30) {
        for (topic, msg) in ours() {
            dds.publish(topic, &msg, Time(3_000_000)).unwrap();
        }
        for (topic, _) in ours() {
            let t = format!("test/{topic}");
            for m in dds.take(&t).unwrap() {
                let m = m.unwrap();
                if !got.iter().any(|(n, _)| *n == t) {
                    got.push((t.clone(), m));
                }
            }
        }
        std::thread::sleep(Duration::from_millis(200));
    }
    let out = cyclone.join().unwrap().unwrap();
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(out.status.success(), "Cyclone: {text}{}", String::from_utf8_lossy(&out.stderr));
    eprintln!("Cyclone received:\n{text}");
    // What Cyclone received, field by field.
    let received: Vec<serde_json::Value> = text.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    let value =
        |topic: &str| received.iter().find(|v| v["topic"] == topic).map(|v| v["value"].clone()).unwrap();
    let tw = value("cmd_vel");
    assert_eq!((tw["linear"]["x"].as_f64(), tw["angular"]["z"].as_f64()), (Some(0.5), Some(-0.25)));
    let map = value("map");
    assert_eq!((map["info"]["width"].as_u64(), map["info"]["height"].as_u64()), (Some(3), Some(2)));
    assert_eq!(map["data"], serde_json::json!([-1, 0, 100, 50, 0, 100]));
    assert_eq!(map["info"]["resolution"].as_f64().map(|r| r as f32), Some(0.05f32));
    assert_eq!(map["info"]["origin"]["position"]["x"].as_f64(), Some(-1.5));
    assert_eq!(map["header"]["frame_id"], "map");
    let vp = value("v_pack");
    assert_eq!((vp["image_id"].as_u64(), vp["capture_id"].as_u64()), (Some(12), Some(3)));
    assert_eq!(vp["detections"][0]["class_name"], "blue box");
    assert_eq!(vp["detections"][0]["probability"].as_f64(), Some(0.93));
    assert_eq!(vp["rois"][0]["width"].as_u64(), Some(30));
    // What we received from Cyclone, field by field.
    check_peer_twist_and_map(&got);
    assert_eq!(
        common::received(&got, "test/v_pack"),
        Message::VPack(VPack {
            image_id: 21,
            capture_id: 5,
            detections: vec![Detection {
                class: "green plant".into(),
                distance: 2.5,
                bearing: 0.25,
                probability: 0.875
            }],
            rois: vec![Roi { x: 1, y: 2, w: 4, h: 3 }],
        })
    );
}

#[test]
fn the_benchmark_measures_every_payload_on_both_buses() {
    use hri_ros2::bench::{bench_dds, bench_inprocess, bench_payloads};
    let payloads = bench_payloads();
    assert_eq!(payloads.len(), 3);
    for (name, topic, msg) in payloads {
        let a = bench_inprocess(name, topic, &msg, 5).unwrap();
        assert_eq!((a.round_trips, a.bus), (5, "in-process"));
        assert!(a.latency_us > 0.0 && a.rate_per_s > 0.0 && a.bytes > 200);
        let b = bench_dds(name, topic, &msg, 3, 43, Duration::from_secs(5)).unwrap();
        assert_eq!((b.round_trips, b.bytes), (3, a.bytes), "{name}");
        let s = hri_ros2::bench::stream_inprocess(name, topic, &msg, 20, 4).unwrap();
        assert_eq!((s.sent, s.received, s.bytes), (20, 20, a.bytes), "{name}");
        let d = hri_ros2::bench::stream_dds(name, topic, &msg, 20, 4, 43).unwrap();
        assert_eq!((d.sent, d.bytes), (20, a.bytes), "{name}");
        assert!(d.received > 0 && d.rate_per_s > 0.0 && d.mb_per_s > 0.0, "{name}: {d:?}");
    }
}
