//! The `hri feedback` commands as a user runs them.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::io::Write;
use std::process::{Command, Stdio};

fn tempdir(tag: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("hri-cli-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn hri() -> Command {
    Command::new(env!("CARGO_BIN_EXE_hri"))
}

#[test]
fn a_person_teaches_tetris_from_the_terminal_and_the_session_is_kept() {
    let dir = tempdir("teach");
    let mut child = hri()
        .args(["feedback", "teach", "tetris", "--games", "2", "--out"])
        .arg(&dir)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    {
        let stdin = child.stdin.as_mut().unwrap();
        // A typo is asked again; then yes, no and silence; q ends the session before the second game ends.
        let mut answers = String::from("maybe\n");
        for _ in 0..12 {
            answers.push_str("y\nn\n\n");
        }
        answers.push_str("q\n");
        stdin.write_all(answers.as_bytes()).unwrap();
    }
    let out = child.wait_with_output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}");
    assert!(text.contains("`maybe`: type y, n, q or just Enter"), "{text}");
    assert!(text.contains('@') && text.contains("good placement?"), "{text}");
    let session: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("session.json")).unwrap()).unwrap();
    assert!(session["run"]["feedback"].as_u64().unwrap() >= 10, "{session}");
}

#[test]
fn the_tetris_experiment_writes_its_table_plot_and_config() {
    let dir = tempdir("tetris");
    let out = hri()
        .args(["feedback", "experiment", "tetris", "--quick", "--seeds", "2", "--episodes", "20", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let csv = std::fs::read_to_string(dir.join("results.csv")).unwrap();
    for series in ["r_only", "h_only", "arl", "arl_gamma", "tamer_rl", "policy_shaping", "w_h", "dellacherie"]
    {
        assert!(csv.lines().any(|l| l.starts_with(&format!("{series},"))), "{series} missing");
    }
    assert!(dir.join("plot.png").exists() && dir.join("config.json").exists());
    // The teacher's rate reaches the configuration; a rate that is no probability is refused before any work.
    let config: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("config.json")).unwrap()).unwrap();
    assert_eq!(config["arl"]["teacher"]["rate"], 0.1);
    let out =
        hri().args(["feedback", "experiment", "tetris", "--quick", "--feedback-rate", "2"]).output().unwrap();
    let text = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && text.contains("not a probability"), "{text}");
}

#[test]
fn the_merge_weights_can_be_held_fixed_as_an_ablation() {
    let dir = tempdir("tetris-fixed");
    let out = hri()
        .args(["feedback", "experiment", "tetris", "--quick", "--seeds", "2", "--episodes", "20"])
        .args(["--fixed-weights", "0.3", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let config: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("config.json")).unwrap()).unwrap();
    assert_eq!(config["arl"]["merge"]["eta"], 0.0);
    // ARL + gamma's weight on H stays where it was put in every block.
    let csv = std::fs::read_to_string(dir.join("results.csv")).unwrap();
    let w_h: Vec<f64> = csv
        .lines()
        .filter(|l| l.starts_with("w_h,"))
        .map(|l| l.split(',').nth(2).unwrap().parse().unwrap())
        .collect();
    assert!(!w_h.is_empty() && w_h.iter().all(|w| (w - 0.3).abs() < 1e-9), "{w_h:?}");
    // A weight the revision would never allow is refused by name before any work.
    let out = hri()
        .args(["feedback", "experiment", "keepaway", "--quick", "--fixed-weights", "0.99"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && text.contains("merge.w_h"), "{text}");
}

/// `hri feedback experiment search` on one sequence of 3 missions with `args`, its report in `dir`, from
/// the repository (where its world file is): its standard output, after checking that it succeeded.
fn short_search(dir: &std::path::Path, args: &[&str]) -> String {
    let root = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."));
    let out = hri()
        .current_dir(root)
        .args(["feedback", "experiment", "search", "--seeds", "1", "--episodes", "3"])
        .args(args)
        .arg("--out")
        .arg(dir)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(out.status.success(), "{text}{}", String::from_utf8_lossy(&out.stderr));
    text
}

#[test]
fn the_search_experiment_writes_its_table_plot_and_config_and_names_bad_input() {
    let dir = tempdir("search");
    let text = short_search(&dir, &[]);
    assert!(text.contains("targets for arl_gamma") && text.contains("through the real nodes"), "{text}");
    let csv = std::fs::read_to_string(dir.join("results.csv")).unwrap();
    for series in
        ["planner", "r_only", "h_only", "arl", "arl_gamma", "tamer_rl", "w_h", "arl_gamma_last_third"]
    {
        assert!(csv.lines().any(|l| l.starts_with(&format!("{series},"))), "{series} missing");
    }
    assert!(dir.join("plot.png").exists());
    let config: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("config.json")).unwrap()).unwrap();
    assert_eq!((config["missions"].as_u64(), config["max_questions"].as_u64()), (Some(3), Some(0)));
    // The teacher's rate is Keepaway's and Tetris's; a world that is not there is named before any work.
    let out = hri().args(["feedback", "experiment", "search", "--feedback-rate", "0.5"]).output().unwrap();
    let text = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && text.contains("judges 60% of the moves"), "{text}");
    let out = hri().args(["feedback", "experiment", "search", "--world", "nowhere.yaml"]).output().unwrap();
    let text = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && text.contains("nowhere.yaml") && text.contains("--world"), "{text}");
    // The search's questions are its own: refused for Keepaway before any work.
    let out = hri().args(["feedback", "experiment", "keepaway", "--which-room"]).output().unwrap();
    let text = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && text.contains("experiment search"), "{text}");
}

#[test]
fn the_search_experiment_asks_which_room_by_time_when_told_to() {
    let dir = tempdir("search-asking");
    let text = short_search(&dir, &["--max-questions", "2", "--which-room", "--ask-by", "time"]);
    assert!(
        text.contains("2 room questions a mission (\"which room?\" among them, valued by time)"),
        "{text}"
    );
    let config: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("config.json")).unwrap()).unwrap();
    assert_eq!((config["which_room"].as_bool(), config["ask_by"].as_str()), (Some(true), Some("time")));
}
