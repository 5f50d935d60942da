//! Runs as MCAP files: what `McapRecorder` writes, `read_mcap` reads back exactly (the stop, a team's
//! namespaced topics, images whose pixels travel in their ROS channel), and bad files are errors that name
//! the file and say what was expected.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::{Path, PathBuf};

use hri_bus::msg::*;
use hri_bus::{EventKey, Record, Recording, Slot};
use hri_nav::{Cell, Pose2, Twist};
use hri_ros2::mcap_file::{McapParams, McapRecorder, read_mcap, read_mcap_from};

fn temp(tag: &str) -> PathBuf {
    std::env::temp_dir().join(format!("hri-mcap-{tag}-{}.mcap", std::process::id()))
}

fn record(t: u64, seq: u64, node: &str, topic: &str, msg: Message) -> Record {
    Record { t: Time(t), seq, node: node.into(), topic: topic.into(), msg }
}

fn write(
    path: &Path,
    records: &[Record],
    stop: Option<&(EventKey, String)>,
) -> hri_ros2::mcap_file::McapSummary {
    let mut rec = McapRecorder::create(path, McapParams::default()).unwrap();
    for r in records {
        rec.record(r).unwrap();
    }
    rec.finish(stop).unwrap()
}

fn image(id: u64, w: u32, h: u32) -> Message {
    Message::Image(ImageMsg {
        id,
        capture_id: id / 2,
        yaw_offset: 0.1 * id as f64,
        width: w,
        height: h,
        rgb: (0..w * h * 3).map(|i| (i * 7 + id as u32) as u8).collect(),
    })
}

fn map() -> Message {
    Message::Map(MapMsg {
        width: 8,
        height: 4,
        resolution: 0.05,
        origin: Pose2 { x: -1.0, y: 0.5, yaw: 0.0 },
        data: vec![0; 32],
    })
}

fn belief(sender: &str) -> Message {
    Message::Belief(BeliefMsg {
        sender: sender.into(),
        seq: 1,
        width: 2,
        height: 1,
        probs: vec![0.25, 0.75],
        index: 0,
        evidence: vec![],
        position: Some(Cell::new(1, 0)),
    })
}

#[test]
fn a_team_run_with_images_and_a_stop_reads_back_exactly() {
    let path = temp("team");
    let records = vec![
        record(0, 0, "map_server", "map", map()),
        record(100_000, 1, "robot1/sim", "robot1/camera/image", image(1, 4, 3)),
        record(100_000, 2, "robot2/sim", "robot2/camera/image", image(2, 3, 2)),
        record(150_000, 3, "robot2/vs_planner", "robot2/belief", belief("robot2")),
        record(
            200_000,
            4,
            "robot1/move_base",
            "robot1/cmd_vel",
            Message::Twist(Twist { linear: 0.2, angular: 0.1 }),
        ),
        record(
            250_000,
            5,
            "robot1/vs_planner",
            "robot1/rosout",
            Message::Log(LogMsg { node: "vs_planner".into(), text: "hello".into() }),
        ),
    ];
    let stop = (EventKey { t: Time(250_000), slot: Slot::Delivery(5) }, "the planner declared".to_string());
    let written = write(&path, &records, Some(&stop));
    assert_eq!(written.records, 6);
    // Six bridged messages and the belief's grid.
    assert_eq!(written.ros_messages, 7);
    assert!(written.bytes > 0 && written.path == path);
    let back = read_mcap(&path).unwrap();
    assert_eq!(back, Recording { records, stop: Some(stop) });
    std::fs::remove_file(&path).ok();
}

#[test]
fn images_are_not_written_twice() {
    let (one, two) = (temp("one-image"), temp("two-images"));
    write(&one, &[record(0, 0, "sim", "camera/image", image(1, 64, 48))], None);
    write(
        &two,
        &[
            record(0, 0, "sim", "camera/image", image(1, 64, 48)),
            record(1, 1, "sim", "camera/image", image(2, 64, 48)),
        ],
        None,
    );
    let grown = std::fs::metadata(&two).unwrap().len() - std::fs::metadata(&one).unwrap().len();
    let pixels = 64 * 48 * 3;
    assert!(grown > pixels && grown < pixels + 400, "a second image added {grown} bytes for {pixels} pixels");
    std::fs::remove_file(&one).ok();
    std::fs::remove_file(&two).ok();
}

#[test]
fn bad_files_are_errors_that_name_the_file_and_say_what_was_expected() {
    let path = temp("bad");
    std::fs::write(&path, "{\"format\":\"hri-recording\",\"version\":1}\n").unwrap();
    let e = read_mcap(&path).unwrap_err().to_string();
    assert!(e.contains(&*path.to_string_lossy()) && e.contains("expected an MCAP file"), "{e}");
    // Cut short: what was read is reported, not a panic.
    let good = temp("cut");
    write(
        &good,
        &[
            record(0, 0, "sim", "camera/image", image(1, 8, 8)),
            record(5, 1, "m", "cmd_vel", Message::Twist(Twist::default())),
        ],
        None,
    );
    let bytes = std::fs::read(&good).unwrap();
    for cut in [8, bytes.len() / 2, bytes.len() - 9] {
        let e = read_mcap_from(&bytes[..cut], Path::new("cut.mcap"));
        assert!(e.as_ref().is_err_and(|e| e.to_string().starts_with("cut.mcap: ")), "cut at {cut}: {e:?}");
    }
    let e = read_mcap("/no/such/run.mcap").unwrap_err().to_string();
    assert!(e.contains("/no/such/run.mcap"), "{e}");
    // An MCAP file of ROS 2 messages alone (a rosbag2 bag) is not a run that replays.
    let bag = temp("bag");
    {
        let file = std::io::BufWriter::new(std::fs::File::create(&bag).unwrap());
        let mut w = mcap::WriteOptions::new().compression(None).create(file).unwrap();
        let ch = w.add_channel(0, "/chatter", "json", &Default::default()).unwrap();
        let header =
            mcap::records::MessageHeader { channel_id: ch, sequence: 0, log_time: 0, publish_time: 0 };
        w.write_to_known_channel(&header, b"{}").unwrap();
        w.finish().unwrap();
    }
    let e = read_mcap(&bag).unwrap_err().to_string();
    assert!(e.contains("no /hri/bus/* channels"), "{e}");
    // A scene block of 0 is refused by name.
    let e = McapRecorder::create(&path, McapParams { scene_block: Some(0) }).err().unwrap().to_string();
    assert!(e.contains("scene_block"), "{e}");
    for p in [path, good, bag] {
        std::fs::remove_file(p).ok();
    }
}

mod round_trip {
    use super::*;
    use proptest::prelude::*;

    fn any_record() -> impl Strategy<Value = (u64, u8, u32, String)> {
        (0u64..10_000_000, 0u8..4, 1u32..6, "\\PC{0,20}")
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(32))]

        #[test]
        fn any_run_reads_back_as_it_was_written(items in proptest::collection::vec(any_record(), 0..20)) {
            let mut records = vec![record(0, 0, "map_server", "map", map())];
            for (i, (t, kind, n, text)) in items.into_iter().enumerate() {
                let seq = i as u64 + 1;
                let r = match kind {
                    0 => record(t, seq, "sim", "camera/image", image(seq, n, n + 1)),
                    1 => record(t, seq, "move_base", "cmd_vel", Message::Twist(Twist { linear: t as f64 * 1e-7, angular: -0.5 })),
                    2 => record(t, seq, "vs_planner", "rosout", Message::Log(LogMsg { node: text.clone(), text })),
                    _ => record(t, seq, "vs_planner", "belief", belief(&text)),
                };
                records.push(r);
            }
            let path = temp(&format!("prop-{}", records.len()));
            write(&path, &records, None);
            let back = read_mcap(&path).unwrap();
            std::fs::remove_file(&path).ok();
            prop_assert_eq!(back.records, records);
        }
    }
}
