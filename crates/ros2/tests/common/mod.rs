//! What the interoperability tests share: the repository root and the Python of `.venv-ros2`.
#![allow(dead_code, clippy::expect_used)]

use std::path::PathBuf;
use std::process::Command;

/// The repository root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The interpreter of `.venv-ros2` (Cyclone DDS and rclpy), made by `scripts/ros2-venv` if needed.
pub fn python() -> PathBuf {
    let out = Command::new(root().join("scripts/ros2-venv")).output().expect("run scripts/ros2-venv");
    assert!(out.status.success(), "scripts/ros2-venv failed: {}", String::from_utf8_lossy(&out.stderr));
    PathBuf::from(String::from_utf8_lossy(&out.stdout).trim())
}

/// What arrived first on `topic` among `got`; a panic names the topic when nothing did.
pub fn received(got: &[(String, hri_bus::msg::Message)], topic: &str) -> hri_bus::msg::Message {
    got.iter()
        .find(|(n, _)| n == topic)
        .map(|(_, m)| m.clone())
        .unwrap_or_else(|| panic!("nothing on {topic}"))
}

/// The `test/cmd_vel` Twist and `test/map` OccupancyGrid that both peer scripts (Cyclone's and rclpy's)
/// publish, field by field.
pub fn check_peer_twist_and_map(got: &[(String, hri_bus::msg::Message)]) {
    use hri_bus::msg::Message;
    assert_eq!(received(got, "test/cmd_vel"), Message::Twist(hri_nav::Twist { linear: -0.75, angular: 0.5 }));
    let Message::Map(m) = received(got, "test/map") else { panic!("not a map") };
    assert_eq!((m.width, m.height, m.data.clone()), (4, 2, vec![0, 100, -1, 50, 0, 0, 100, 100]));
    assert_eq!((m.resolution as f32, m.origin), (0.1f32, hri_nav::Pose2 { x: 1.0, y: -2.0, yaw: 0.0 }));
}
