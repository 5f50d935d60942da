//! `hri pomdp simulate` with the online planner, as a user runs it.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::PathBuf;
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn hri(args: &[&str]) -> (bool, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_hri")).current_dir(root()).args(args).output().unwrap();
    let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    (out.status.success(), text)
}

#[test]
fn pomcp_with_the_rock_rollout_and_the_exact_belief_reports_its_return() {
    let model = hri_data::test_file("pomdp-models/RockSample_4_4.pomdp");
    let model = model.display().to_string();
    let (ok, text) = hri(&[
        "pomdp",
        "simulate",
        &model,
        "--planner",
        "pomcp",
        "--rollout",
        "rocks",
        "--belief",
        "exact",
        "--backup",
        "mean",
        "--sims",
        "300",
        "--episodes",
        "4",
        "--seed",
        "3",
        "--json",
    ]);
    assert!(ok, "{text}");
    let last = text.lines().last().unwrap();
    let v: serde_json::Value = serde_json::from_str(last).unwrap();
    assert_eq!(v["episodes"], 4);
    // RockSample(4,4)'s optimum is 17.9; a rollout that exits and samples known-good rocks is far above 0.
    assert!(v["mean"].as_f64().unwrap() > 5.0, "{v}");
    assert!(v["simulations_per_s"].as_f64().unwrap() > 0.0, "{v}");
}

#[test]
fn the_rock_rollout_refuses_a_model_that_is_not_rocksample() {
    let (ok, text) =
        hri(&["pomdp", "simulate", "models/tiger.pomdp", "--planner", "pomcp", "--rollout", "rocks"]);
    assert!(!ok);
    assert!(
        text.contains("`--rollout rocks` needs a RockSample model") && text.contains("use another rollout"),
        "{text}"
    );
}
