//! Recordings: the JSON-lines format round-trips bit for bit, bad files get errors with line and column,
//! and a replay of a node against a recording says where it diverges.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::Path;

use hri_bus::msg::{BeliefMsg, Detection, ImageMsg, Message, Odometry, Time, VPack};
use hri_bus::{EventKey, Record, Recording, Slot};
use hri_nav::{LaserScan, Pose2, PoseEstimate, Twist};
use proptest::prelude::*;

fn message() -> impl Strategy<Value = Message> {
    let f = -1e6f64..1e6;
    prop_oneof![
        (f.clone(), f.clone()).prop_map(|(a, b)| Message::Twist(Twist { linear: a, angular: b })),
        (f.clone(), f.clone(), f.clone()).prop_map(|(x, y, yaw)| Message::Odometry(Odometry {
            pose: Pose2 { x, y, yaw },
            twist: Twist::default()
        })),
        (proptest::collection::vec(0.0f64..8.0, 0..20), f.clone()).prop_map(|(ranges, a)| Message::Scan(
            LaserScan { angle_min: a, angle_increment: 0.01, range_max: 8.0, ranges }
        )),
        (proptest::collection::vec(any::<u8>(), 0..48), any::<u64>()).prop_map(|(rgb, id)| Message::Image(
            ImageMsg { id, capture_id: 1, yaw_offset: 0.5, width: 4, height: 4, rgb }
        )),
        (proptest::collection::vec(0.0f64..1.0, 0..12), "[a-z ]{0,12}").prop_map(|(probs, sender)| {
            Message::Belief(BeliefMsg {
                sender,
                seq: 3,
                width: 3,
                height: 4,
                evidence: probs.iter().map(|p| (p + 1e-3).ln()).collect(),
                probs,
                index: 1,
                position: Some(hri_nav::Cell::new(2, 1)),
            })
        }),
        (f.clone(), "[a-z ]{1,10}").prop_map(|(d, class)| Message::VPack(VPack {
            image_id: 1,
            capture_id: 2,
            detections: vec![Detection { class, distance: d, bearing: -d, probability: 0.5 }],
            rois: vec![]
        })),
        f.prop_map(|x| Message::PoseEstimate(PoseEstimate {
            pose: Pose2 { x, y: x / 3.0, yaw: 0.1 },
            covariance: [[x; 3]; 3]
        })),
    ]
}

proptest! {
    #[test]
    fn recordings_round_trip_exactly(msgs in proptest::collection::vec((message(), 0u64..1_000_000_000), 0..20), stop in any::<bool>()) {
        let records: Vec<Record> = msgs
            .into_iter()
            .enumerate()
            .map(|(i, (msg, t))| Record { t: Time(t), seq: i as u64, node: format!("n{}", i % 3), topic: "t".into(), msg })
            .collect();
        let stop = stop.then(|| (EventKey { t: Time(5), slot: Slot::Tick("vs_planner".into()) }, "declared".to_string()));
        let rec = Recording { records, stop };
        let mut buf = Vec::new();
        rec.write_to(&mut buf).unwrap();
        let back = Recording::parse(std::str::from_utf8(&buf).unwrap(), Path::new("mem.jsonl")).unwrap();
        prop_assert_eq!(back, rec);
    }

    #[test]
    fn garbage_never_panics(text in "\\PC{0,200}") {
        let _ = Recording::parse(&text, Path::new("fuzz.jsonl"));
    }
}

#[test]
fn bad_recordings_say_where_and_what() {
    let p = Path::new("run/recording.jsonl");
    let header = r#"{"format":"hri-recording","version":1}"#;
    let cases = [
        ("", "run/recording.jsonl:1:1: empty file"),
        (
            r#"{"t":1,"seq":0,"node":"a","topic":"b","msg":{"kind":"twist","data":{"linear":1,"angular":0}}}"#,
            ":1:1: expected the header line",
        ),
        (r#"{"format":"rosbag","version":2}"#, "found format `rosbag` version 2"),
        (&format!("{header}\n{{\"t\":1,\"seq\":0}}"), "run/recording.jsonl:2:"),
        (
            &format!(
                "{header}\n{{\"t\":1,\"seq\":0,\"node\":\"a\",\"topic\":\"b\",\"msg\":{{\"kind\":\"warp\",\"data\":1}}}}"
            ),
            ":2:",
        ),
        (
            &format!(
                "{header}\n{{\"stop\":{{\"t\":1,\"slot\":{{\"tick\":\"a\"}}}},\"reason\":\"x\"}}\n{header}"
            ),
            ":3:1: a line after the stop line",
        ),
    ];
    for (text, expected) in cases {
        let e = Recording::parse(text, p).unwrap_err().to_string();
        assert!(e.contains(expected), "{e:?} should contain {expected:?}");
    }
    let e = Recording::read("/no/such/recording.jsonl").unwrap_err().to_string();
    assert!(e.contains("/no/such/recording.jsonl"), "{e}");
}
