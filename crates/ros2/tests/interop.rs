//! The CDR of every bridged topic against an independent implementation: Eclipse Cyclone DDS's Python
//! binding (installed by `scripts/ros2-venv`, which `.ci/run` runs) decodes our bytes field by field and
//! encodes the same values, which must be our bytes exactly; our decoder reads its bytes back. And the
//! MCAP file of the same messages, read by the Python `mcap` library with `mcap-ros2-support`'s decoder,
//! which knows the types only from the schemas in the file.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;
use common::{python, root};

use std::process::Command;

use hri_bus::msg::*;
use hri_nav::{Cell, LaserScan, MoveResult, Pose2, PoseEstimate, Twist};
use hri_ros2::types as ros;
use serde::Serialize;
use serde::de::DeserializeOwned;

/// Every bridged topic with a message that exercises its fields.
fn samples() -> Vec<(&'static str, Message)> {
    vec![
        ("cmd_vel", Message::Twist(Twist { linear: 0.5, angular: -0.25 })),
        ("robot2/cmd_vel", Message::Twist(Twist { linear: -0.1, angular: 1.5 })),
        (
            "map",
            Message::Map(MapMsg {
                width: 5,
                height: 3,
                resolution: 0.05,
                origin: Pose2 { x: -1.5, y: 2.25, yaw: 0.3 },
                data: vec![-1, 0, 100, 50, 0, 0, 0, 100, -1, 0, 0, 0, 0, 100, 100],
            }),
        ),
        (
            "scan",
            Message::Scan(LaserScan {
                angle_min: -std::f64::consts::PI,
                angle_increment: 0.5,
                range_max: 8.0,
                ranges: vec![0.5, 1.25, 8.0, 3.0],
            }),
        ),
        (
            "odom",
            Message::Odometry(Odometry {
                pose: Pose2 { x: 1.0, y: -2.0, yaw: 1.0 },
                twist: Twist { linear: 0.3, angular: 0.1 },
            }),
        ),
        ("base_pose_ground_truth", Message::Pose(Pose2 { x: 4.5, y: 0.5, yaw: -2.0 })),
        (
            "amcl_pose",
            Message::PoseEstimate(PoseEstimate {
                pose: Pose2 { x: 3.0, y: 4.0, yaw: -0.5 },
                covariance: [[0.01, 0.001, 0.0], [0.001, 0.02, 0.0], [0.0, 0.0, 0.005]],
            }),
        ),
        (
            "move_base/goal",
            Message::Goal(Goal {
                id: 7,
                pose: Pose2 { x: 2.0, y: 3.0, yaw: 0.0 },
                from: "robot/vs_planner".into(),
            }),
        ),
        (
            "move_base/result",
            Message::GoalResult(GoalResult {
                id: 7,
                result: MoveResult::NotArrived { reason: "no path to the goal".into() },
            }),
        ),
        (
            "navigation_goals",
            Message::Goal(Goal { id: 1, pose: Pose2 { x: 0.5, y: 0.5, yaw: 1.57 }, from: "a person".into() }),
        ),
        (
            "goal_pose",
            // Decoding makes the id from the stamp the test encodes with (12.345678 s).
            Message::Goal(Goal {
                id: 12_345_678,
                pose: Pose2 { x: -1.5, y: 2.0, yaw: -2.5 },
                from: "goal_pose".into(),
            }),
        ),
        (
            "v_pack",
            Message::VPack(VPack {
                image_id: 12,
                capture_id: 3,
                detections: vec![
                    Detection { class: "blue box".into(), distance: 1.75, bearing: -0.4, probability: 0.93 },
                    Detection { class: "red cup".into(), distance: 3.5, bearing: 2.0, probability: 0.4 },
                ],
                rois: vec![Roi { x: 10, y: 20, w: 30, h: 40 }],
            }),
        ),
        (
            "camera/image",
            Message::Image(ImageMsg {
                id: 9,
                capture_id: 3,
                yaw_offset: 1.0471975511965976,
                width: 2,
                height: 2,
                rgb: (0..12).collect(),
            }),
        ),
        (
            "belief",
            Message::Belief(BeliefMsg {
                sender: "robot2".into(),
                seq: 4,
                width: 2,
                height: 2,
                probs: vec![0.1, 0.2, 0.3, 0.4],
                index: 1,
                evidence: vec![-0.5, 0.0, 0.25, -2.0],
                position: Some(Cell::new(1, 0)),
            }),
        ),
        (
            "human/query",
            Message::HumanQuery(HumanQuery {
                id: 5,
                text: "Is the blue box in room 3?".into(),
                subject: "room 3".into(),
                choices: vec!["yes".into(), "no".into()],
                timeout_s: 30.0,
            }),
        ),
        ("human/answer", Message::HumanAnswer(HumanAnswer::choice(5, Some(1)))),
        ("human/answer", Message::HumanAnswer(HumanAnswer::choice(6, None))),
        (
            "human/answer",
            Message::HumanAnswer(HumanAnswer { id: 7, choice: None, text: Some("a purple bag".into()) }),
        ),
        ("rosout", Message::Log(LogMsg { node: "vs_planner".into(), text: "declares the target".into() })),
        ("tf", Message::Transform(Pose2 { x: 0.25, y: -0.5, yaw: 0.1 })),
        ("camera/capture", Message::Capture(Capture::turn(8, 6))),
        ("camera/capture", Message::Capture(Capture::clip(9, -1.047, 4, 0.25))),
        ("world/doors", Message::Door(DoorMsg { door: "door 4".into(), closed: true })),
        ("world/door_commands", Message::Door(DoorMsg { door: "door 4".into(), closed: false })),
        (
            "planner/status",
            Message::Status(MissionStatus {
                declared: Some((Cell::new(6, 2), 0.97)),
                point: Some((3.6, 1.55)),
                analyses: 7,
                reason: "declared".into(),
                person: Some(PersonReliability { prior: 0.8, learned: 0.75, right: 1, wrong: 2 }),
            }),
        ),
        (
            "planner/status",
            Message::Status(MissionStatus {
                declared: None,
                point: None,
                analyses: 3,
                reason: "out of time".into(),
                person: None,
            }),
        ),
    ]
}

/// The bytes' value as our ROS type, as JSON for the Python side.
fn json_of<T: Serialize + DeserializeOwned>(bytes: &[u8]) -> serde_json::Value {
    serde_json::to_value(cdr::deserialize::<T>(bytes).unwrap()).unwrap()
}

fn value_of(type_name: &str, bytes: &[u8]) -> serde_json::Value {
    match type_name {
        "geometry_msgs::msg::dds_::Twist_" => json_of::<ros::Twist>(bytes),
        "nav_msgs::msg::dds_::OccupancyGrid_" => json_of::<ros::OccupancyGrid>(bytes),
        "sensor_msgs::msg::dds_::LaserScan_" => json_of::<ros::LaserScan>(bytes),
        "nav_msgs::msg::dds_::Odometry_" => json_of::<ros::Odometry>(bytes),
        "geometry_msgs::msg::dds_::PoseWithCovarianceStamped_" => {
            json_of::<ros::PoseWithCovarianceStamped>(bytes)
        }
        "hri_msgs::msg::dds_::Goal_" => json_of::<ros::Goal>(bytes),
        "geometry_msgs::msg::dds_::PoseStamped_" => json_of::<ros::PoseStamped>(bytes),
        "hri_msgs::msg::dds_::MoveResult_" => json_of::<ros::MoveResult>(bytes),
        "hri_msgs::msg::dds_::VPack_" => json_of::<ros::VPack>(bytes),
        "sensor_msgs::msg::dds_::Image_" => json_of::<ros::Image>(bytes),
        "hri_msgs::msg::dds_::Belief_" => json_of::<ros::Belief>(bytes),
        "hri_msgs::msg::dds_::HumanQuery_" => json_of::<ros::HumanQuery>(bytes),
        "hri_msgs::msg::dds_::HumanAnswer_" => json_of::<ros::HumanAnswer>(bytes),
        "rcl_interfaces::msg::dds_::Log_" => json_of::<ros::Log>(bytes),
        "tf2_msgs::msg::dds_::TFMessage_" => json_of::<ros::TFMessage>(bytes),
        "hri_msgs::msg::dds_::Capture_" => json_of::<ros::Capture>(bytes),
        "hri_msgs::msg::dds_::Door_" => json_of::<ros::Door>(bytes),
        "hri_msgs::msg::dds_::MissionStatus_" => json_of::<ros::MissionStatus>(bytes),
        "visualization_msgs::msg::dds_::MarkerArray_" => json_of::<ros::MarkerArray>(bytes),
        other => panic!("no sample type for {other}"),
    }
}

#[test]
fn cyclone_dds_reads_our_cdr_field_by_field_and_writes_the_same_bytes() {
    let dir = std::env::temp_dir().join(format!("hri-ros2-interop-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let stamp = Time(12_345_678);
    let mut expected = Vec::new();
    for (i, (topic, msg)) in samples().into_iter().enumerate() {
        let t = hri_ros2::ros_topic(topic).unwrap();
        let bytes = hri_ros2::encode(topic, &msg, stamp).unwrap();
        let name = format!("{i:02}-{}", topic.replace('/', "_"));
        std::fs::write(dir.join(format!("{name}.cdr")), &bytes).unwrap();
        let spec = serde_json::json!({ "type": t.type_name, "value": value_of(t.type_name, &bytes) });
        std::fs::write(dir.join(format!("{name}.json")), spec.to_string()).unwrap();
        expected.push((name, topic, msg, bytes));
    }
    let out = Command::new(python()).arg(root().join("scripts/ros2_interop.py")).arg(&dir).output().unwrap();
    let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "Cyclone disagreed:\n{text}");
    eprintln!("{text}");
    for (name, topic, msg, ours) in expected {
        let theirs = std::fs::read(dir.join(format!("{name}.cyclone.cdr"))).unwrap();
        assert_eq!(theirs, ours, "{name}: Cyclone's bytes differ from ours\n{text}");
        let back = hri_ros2::decode(topic, &theirs).unwrap();
        same(topic, &back, &msg);
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn mcap_ros2_support_decodes_every_channel_of_our_mcap_from_its_schemas_alone() {
    use hri_bus::Record;
    use hri_ros2::mcap_file::{McapParams, McapRecorder, read_mcap};
    let dir = std::env::temp_dir().join(format!("hri-ros2-mcap-interop-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("run.mcap");
    let mut rec = McapRecorder::create(&path, McapParams { scene_block: Some(2) }).unwrap();
    let mut spec: std::collections::BTreeMap<String, Vec<serde_json::Value>> = Default::default();
    let mut records = Vec::new();
    let mut displays = hri_ros2::Displays::new(2).unwrap();
    for (i, (topic, msg)) in samples().into_iter().enumerate() {
        let t = Time(1_000_000 + 250_000 * i as u64);
        let r = Record { t, seq: i as u64, node: "test".into(), topic: topic.into(), msg };
        rec.record(&r).unwrap();
        let ros = hri_ros2::ros_topic(topic).unwrap();
        let bytes = hri_ros2::encode(topic, &r.msg, t).unwrap();
        spec.entry(format!("/{topic}")).or_default().push(value_of(ros.type_name, &bytes));
        if let Some(d) = displays.of(topic, &r.msg, t).unwrap() {
            let ty = hri_ros2::ros_topic(&d.topic).unwrap().type_name;
            spec.entry(format!("/{}", d.topic)).or_default().push(value_of(ty, &d.bytes));
        }
        records.push(r);
    }
    // A bus message no ROS topic carries goes to the JSON channels only.
    let extra = Record {
        t: Time(9_000_000),
        seq: records.len() as u64,
        node: "test".into(),
        topic: "teleop/twist".into(),
        msg: Message::Twist(Twist { linear: 0.1, angular: 0.0 }),
    };
    rec.record(&extra).unwrap();
    records.push(extra);
    let written = rec.finish(None).unwrap();
    assert_eq!(written.records as usize, records.len());
    std::fs::write(dir.join("spec.json"), serde_json::to_string(&spec).unwrap()).unwrap();
    let out = Command::new(python())
        .arg(root().join("scripts/mcap_interop.py"))
        .arg(&path)
        .arg(dir.join("spec.json"))
        .output()
        .unwrap();
    let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "the Python MCAP reader disagreed:\n{text}");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["decoded"].as_u64().unwrap() as usize, spec.values().map(Vec::len).sum::<usize>(), "{v}");
    assert_eq!(v["channels"]["/map"]["schema"], "nav_msgs/msg/OccupancyGrid", "{v}");
    assert_eq!(v["channels"]["/robot2/belief_grid"]["schema"], "nav_msgs/msg/OccupancyGrid", "{v}");
    assert_eq!(v["channels"]["/camera/image"]["schema"], "sensor_msgs/msg/Image", "{v}");
    assert_eq!(v["channels"]["/detection_markers"]["schema"], "visualization_msgs/msg/MarkerArray", "{v}");
    // The belief's grid: the most probable cell is 100; the resolution is two map cells'.
    let grid = &spec["/robot2/belief_grid"][0];
    assert_eq!(grid["data"], serde_json::json!([25, 50, 75, 100]), "{grid}");
    let markers = &spec["/detection_markers"][0]["markers"];
    assert_eq!(
        markers.as_array().map(Vec::len),
        Some(4),
        "two detections, each a sphere and its label: {markers}"
    );
    assert_eq!(v["channels"]["/hri/bus/teleop/twist"]["encoding"], "json", "{v}");
    // And ours reads the recording back, the image's pixels from its ROS channel.
    let back = read_mcap(&path).unwrap();
    assert_eq!(back.records, records);
    std::fs::remove_dir_all(&dir).ok();
}

/// Equal, except for what ROS 2 keeps in float32.
fn same(topic: &str, a: &Message, b: &Message) {
    match (a, b) {
        (Message::Map(x), Message::Map(y)) => {
            assert_eq!((x.width, x.height, &x.data), (y.width, y.height, &y.data));
            assert!(
                (x.resolution - y.resolution).abs() < 1e-7 && (x.origin.yaw - y.origin.yaw).abs() < 1e-12
            );
        }
        (Message::Scan(x), Message::Scan(y)) => {
            assert_eq!(x.ranges.len(), y.ranges.len());
            assert!(x.ranges.iter().zip(&y.ranges).all(|(p, q)| (p - q).abs() < 1e-6));
            assert!(
                (x.angle_min - y.angle_min).abs() < 1e-6
                    && (x.angle_increment - y.angle_increment).abs() < 1e-6
            );
        }
        (Message::Odometry(x), Message::Odometry(y)) => {
            assert!((x.pose.yaw - y.pose.yaw).abs() < 1e-12 && x.pose.x == y.pose.x && x.twist == y.twist);
        }
        (Message::PoseEstimate(x), Message::PoseEstimate(y)) => {
            assert!((x.pose.yaw - y.pose.yaw).abs() < 1e-12 && x.covariance == y.covariance);
        }
        (Message::Pose(x), Message::Pose(y)) | (Message::Transform(x), Message::Transform(y)) => {
            assert!((x.yaw - y.yaw).abs() < 1e-12 && x.x == y.x && x.y == y.y)
        }
        (Message::Goal(x), Message::Goal(y)) => {
            assert!(x.id == y.id && x.from == y.from && (x.pose.yaw - y.pose.yaw).abs() < 1e-12)
        }
        _ => assert_eq!(a, b, "{topic}"),
    }
}

#[test]
fn names_types_and_qos_follow_ros2_and_bad_input_is_an_error_not_a_panic() {
    let t = hri_ros2::ros_topic("robot3/amcl_pose").unwrap();
    assert_eq!(t.dds_name, "rt/robot3/amcl_pose");
    assert_eq!(t.type_name, "geometry_msgs::msg::dds_::PoseWithCovarianceStamped_");
    let map = hri_ros2::ros_topic("map").unwrap();
    assert_eq!(
        (map.qos.reliability, map.qos.durability),
        (Reliability::Reliable, Durability::TransientLocal)
    );
    assert_eq!(hri_ros2::ros_topic("scan").unwrap().qos.reliability, Reliability::BestEffort);
    let e = hri_ros2::ros_topic("no/such/topic").unwrap_err().to_string();
    assert!(e.contains("no ROS 2 mapping") && e.contains("v_pack"), "{e}");
    let e =
        hri_ros2::encode("cmd_vel", &Message::Log(LogMsg { node: "a".into(), text: "b".into() }), Time::ZERO)
            .unwrap_err();
    assert!(e.to_string().contains("geometry_msgs::msg::dds_::Twist_"), "{e}");
    // Truncated, garbage and mis-sized payloads.
    let good = hri_ros2::encode("map", &samples()[2].1, Time::ZERO).unwrap();
    for cut in [0, 3, 4, 20, good.len() - 1] {
        assert!(hri_ros2::decode("map", &good[..cut]).is_err(), "{cut} bytes");
    }
    assert!(hri_ros2::decode("v_pack", &[0, 1, 0, 0, 0xff, 0xff, 0xff, 0xff, 1, 2]).is_err());
    // A string announcing 4 GiB (the header's frame id after its stamp) is an error, not an allocation
    // (`cargo fuzz run decode_ros2` found the `cdr` crate's string reader allocating it).
    let huge = [0u8, 1, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0, 0xff, 0xff, 0xff, 0xff, b'a'];
    for topic in ["v_pack", "rosout", "human/query", "move_base/result", "belief"] {
        assert!(hri_ros2::decode(topic, &huge).is_err(), "{topic}");
    }
    // A twist with its header and 48 bytes of float64 as ROS 2 sends it.
    let bytes = hri_ros2::encode("cmd_vel", &samples()[0].1, Time::ZERO).unwrap();
    let mut golden = vec![0u8, 1, 0, 0];
    for v in [0.5f64, 0.0, 0.0, 0.0, 0.0, -0.25] {
        golden.extend(v.to_le_bytes());
    }
    assert_eq!(bytes, golden);
}

mod round_trip {
    use hri_bus::msg::*;
    use hri_nav::Twist;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn runtime_messages_survive_the_trip_through_cdr(
            v in -1e6f64..1e6, w in -10.0f64..10.0, id in any::<u64>(), text in "\\PC{0,40}",
            probs in proptest::collection::vec(0.0f64..1.0, 0..50), choice in proptest::option::of(0usize..5),
        ) {
            let msgs = [
                ("cmd_vel", Message::Twist(Twist { linear: v, angular: w })),
                ("human/query", Message::HumanQuery(HumanQuery { id, text: text.clone(), subject: text.clone(), choices: vec![text.clone(); 3], timeout_s: w.abs() })),
                ("human/answer", Message::HumanAnswer(HumanAnswer { id, choice, text: Some(text.clone()).filter(|t| !t.is_empty() && choice.is_none()) })),
                ("belief", Message::Belief(BeliefMsg { sender: text.clone(), seq: id, width: probs.len(), height: 1, probs: probs.clone(), index: 2, evidence: probs.clone(), position: None })),
                ("v_pack", Message::VPack(VPack { image_id: id, capture_id: 1, detections: vec![Detection { class: text.clone(), distance: v, bearing: w, probability: 0.5 }], rois: vec![] })),
                ("rosout", Message::Log(LogMsg { node: text.clone(), text })),
            ];
            for (topic, m) in msgs {
                let bytes = hri_ros2::encode(topic, &m, Time(id % 1_000_000_000_000)).unwrap();
                prop_assert_eq!(hri_ros2::decode(topic, &bytes).unwrap(), m);
            }
        }
    }

    proptest! {
        // 23 topics per case: fewer cases than the default keep it a test, not a fuzz run (the fuzz target
        // `decode_ros2` is for that).
        #![proptest_config(ProptestConfig::with_cases(24))]

        #[test]
        fn any_bytes_decode_to_a_message_or_an_error(bytes in proptest::collection::vec(any::<u8>(), 0..300)) {
            for (topic, _) in hri_ros2::BRIDGED {
                let _ = hri_ros2::decode(topic, &bytes);
            }
        }
    }
}
