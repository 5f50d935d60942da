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

/// Runs `hri ARGS --json` and returns its stdout, which must be exactly one JSON object (the progress and
/// summary lines go to stderr).
fn hri_json(args: &[&str]) -> serde_json::Value {
    let out = Command::new(env!("CARGO_BIN_EXE_hri"))
        .current_dir(root())
        .args(args)
        .arg("--json")
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_str(&stdout)
        .unwrap_or_else(|e| panic!("stdout is not one JSON value ({e}): {stdout}"));
    assert!(v.is_object(), "{v}");
    v
}

#[test]
fn pomcp_with_the_rock_rollout_and_the_exact_belief_reports_its_return() {
    let model = hri_data::test_file("pomdp-models/RockSample_4_4.pomdp");
    let model = model.display().to_string();
    let v = hri_json(&[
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
    ]);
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

/// The built-in generative problems run wherever a model file does: POMCP on `rocksample:N,K`, `tag`
/// and `laser-tag` (with its weighted particle filter), the same seed giving the same returns; DESPOT's
/// map of each; clear errors for what does not fit.
#[test]
fn built_in_problems_simulate_by_name() {
    let run = |p: &str| {
        hri_json(&[
            "pomdp",
            "simulate",
            p,
            "--planner",
            "pomcp",
            "--sims",
            "300",
            "--episodes",
            "3",
            "--max-steps",
            "40",
        ])
    };
    for p in ["rocksample:7,8", "rocksample:11,11", "tag", "laser-tag"] {
        let v = run(p);
        assert_eq!(v["episodes"], 3, "{p}: {v}");
        assert!(
            v["mean"].as_f64().unwrap().is_finite() && v["mean_steps"].as_f64().unwrap() <= 40.0,
            "{p}: {v}"
        );
        assert_eq!(run(p)["mean"], v["mean"], "{p}: the same seed, the same returns");
    }
    // RockSample(7,8) with its rock rollout: above going straight to the exit (10 x 0.95^6 = 7.35).
    assert!(run("rocksample:7,8")["mean"].as_f64().unwrap() > 8.0);
    let (ok, map) = hri(&["pomdp", "despot-map", "rocksample:15,15"]);
    assert!(ok && map.starts_with("map size 15 15\n") && map.matches('-').count() == 15, "{map}");
    let (ok, map) = hri(&["pomdp", "despot-map", "laser-tag"]);
    assert!(ok && map.starts_with("mapSize = 7 11\n"), "{map}");
    for (args, says) in [
        (vec!["rocksample:9,9", "--planner", "pomcp"], "built in are (7,8), (11,11) and (15,15)"),
        (vec!["tag", "--planner", "pomcp", "--rollout", "rocks"], "does not fit tag"),
        (vec!["tag", "--policy", "x.policy"], "no explicit model for a policy file"),
        (vec!["tag", "--planner", "pomcp", "--belief", "exact"], "needs an explicit model file"),
    ] {
        let mut all = vec!["pomdp", "simulate"];
        all.extend(args);
        let (ok, text) = hri(&all);
        assert!(!ok && text.contains(says), "{all:?}: {text}");
    }
}

#[test]
fn info_and_solve_with_json_print_one_object_and_nothing_else() {
    let v = hri_json(&["pomdp", "info", "models/tiger.pomdp"]);
    assert_eq!(
        (v["states"].as_u64(), v["actions"].as_u64(), v["observations"].as_u64()),
        (Some(2), Some(3), Some(2))
    );
    let dir = std::env::temp_dir().join(format!("hri-cli-pomdp-solve-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let policy = dir.join("tiger.policy").display().to_string();
    let v = hri_json(&["pomdp", "solve", "models/tiger.pomdp", "-o", &policy]);
    assert!(v["gap"].as_f64().unwrap() <= 1e-3 && v["lower_bound"].as_f64().unwrap() > 19.0, "{v}");
    // Rows that sum to 1 within pomdp-solve's 1e-5 load with a warning on stderr; --strict refuses them.
    let model = dir.join("near.pomdp");
    std::fs::write(
        &model,
        std::fs::read_to_string(root().join("models/tiger.pomdp"))
            .unwrap()
            .replace("0.85 0.15", "0.85 0.149996"),
    )
    .unwrap();
    let m = model.display().to_string();
    let v = hri_json(&["pomdp", "info", &m]);
    assert!(v["findings"][0].as_str().unwrap().contains("renormalised"), "{v}");
    let (ok, text) = hri(&["pomdp", "info", "--strict", &m]);
    assert!(!ok && text.contains("sums to 0.999996"), "{text}");
}

/// `hri pomdp bench` on two models SARSOP closes: beside the bounds, the seconds our solver took to reach
/// SARSOP's (a tenth of the limit is the target), our memory against SARSOP's and the time limit, in the
/// table, results.csv and the verdict.
#[test]
fn the_bench_reports_the_time_to_sarsops_bounds_memory_and_the_limit() {
    let models = hri_data::test_file("pomdp-models");
    let out = std::env::temp_dir().join(format!("hri-cli-bench-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let (models, dir) = (models.display().to_string(), out.display().to_string());
    let (ok, text) = hri(&[
        "pomdp",
        "bench",
        "--models",
        &models,
        "--only",
        "tiger.95,shuttle.95",
        "--timeout",
        "5",
        "--episodes",
        "200",
        "--out",
        &dir,
    ]);
    assert!(ok, "{text}");
    assert!(text.contains("to_ref_s"), "{text}");
    let csv = std::fs::read_to_string(out.join("results.csv")).unwrap();
    let mut lines = csv.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap_or_else(|| panic!("{name}: {csv}"));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 2, "{csv}");
    for r in &rows {
        // Both close in well under a tenth of the 5 s: SARSOP's bounds reached early, within the limit.
        let t: f64 = r[col("to_ref_s")].parse().unwrap_or_else(|_| panic!("{csv}"));
        assert!(t <= 0.5 && t >= r[col("to_ref_lb_s")].parse::<f64>().unwrap(), "{csv}");
        assert_eq!((r[col("fast_ok")], r[col("limit_ok")]), ("true", "true"), "{csv}");
        assert!(["true", "false"].contains(&r[col("memory_ok")]), "{csv}");
    }
    assert!(text.contains("fast:ok") && text.contains("limit:ok") && text.contains("mem:"), "{text}");
    let _ = std::fs::remove_dir_all(&out);
}
