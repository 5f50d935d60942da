//! The `hri search` commands as a user runs them.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::process::Command;

fn hri() -> Command {
    Command::new(env!("CARGO_BIN_EXE_hri"))
}

#[test]
fn the_kernel_experiment_refuses_a_sensor_that_is_no_sensor_by_name() {
    // Checked before any solving: a detection rate above 1, an empty list, a false-positive rate of 1.
    for (flag, value, expected) in [
        ("--detection", "0.9,1.5", "detection"),
        ("--detection", "", "--detection"),
        ("--false-positive", "1", "false_positive"),
    ] {
        let out = hri().args(["search", "experiment", "kernel", "--quick", flag, value]).output().unwrap();
        let text = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && text.contains(expected), "{flag} {value}: {text}");
    }
}
