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
