//! `hri run`, `hri graph` and `hri replay` as a user runs them.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn tempdir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("hri-cli-run-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The interpreter of `.venv-ros2` (the Python MCAP readers among its packages), made by
/// `scripts/ros2-venv` if needed.
fn python() -> PathBuf {
    let out = Command::new(root().join("scripts/ros2-venv")).output().unwrap();
    assert!(out.status.success(), "scripts/ros2-venv failed: {}", String::from_utf8_lossy(&out.stderr));
    PathBuf::from(String::from_utf8_lossy(&out.stdout).trim())
}

fn hri(args: &[&str]) -> (bool, String) {
    let (code, text) = hri_status(args);
    (code == Some(0), text)
}

/// The exit status and what it printed (stdout then stderr).
fn hri_status(args: &[&str]) -> (Option<i32>, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_hri")).current_dir(root()).args(args).output().unwrap();
    let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    (out.status.code(), text)
}

#[test]
fn the_main_job_runs_writes_its_report_and_replays() {
    let dir = tempdir("main");
    let out = dir.display().to_string();
    let (ok, text) = hri(&["run", "--seed", "2", "--out", &out]);
    assert!(ok && text.contains("FOUND"), "{text}");
    assert!(text.contains("vs_planner") && text.contains("asks"), "live event lines: {text}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    for key in ["found", "correct", "sim_time_s", "distance_m", "questions", "events"] {
        assert!(summary.get(key).is_some(), "summary.json lacks `{key}`: {summary}");
    }
    assert_eq!(summary["found"], true);
    for f in ["map.png", "run.mcap", "events.jsonl", "graph.svg", "graph.dot"] {
        assert!(dir.join(f).exists(), "{f} missing");
    }
    assert!(!dir.join("recording.jsonl").exists(), "JSON lines only with --record jsonl");
    let png = image::open(dir.join("map.png")).unwrap();
    assert_eq!((png.width(), png.height()), (720, 480));
    // The Python MCAP reader with its ROS 2 decoder decodes every ROS message from the file's schemas.
    let out = Command::new(python())
        .arg(root().join("scripts/mcap_interop.py"))
        .arg(dir.join("run.mcap"))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let channels = v["channels"].as_object().unwrap();
    for (topic, schema) in [
        ("/map", "nav_msgs/msg/OccupancyGrid"),
        ("/belief_grid", "nav_msgs/msg/OccupancyGrid"),
        ("/camera/image", "sensor_msgs/msg/Image"),
        ("/amcl_pose", "geometry_msgs/msg/PoseWithCovarianceStamped"),
        ("/detection_markers", "visualization_msgs/msg/MarkerArray"),
    ] {
        assert_eq!(channels[topic]["schema"], schema, "{topic}: {v}");
        assert!(channels[topic]["messages"].as_u64().unwrap() > 0, "{topic}: {v}");
    }
    let ros: u64 =
        channels.values().filter(|c| c["encoding"] == "cdr").map(|c| c["messages"].as_u64().unwrap()).sum();
    assert_eq!(v["decoded"].as_u64(), Some(ros), "every ROS 2 message decodes: {v}");
    assert!(text.contains("as ROS 2 messages"), "{text}");
    let rec = dir.join("run.mcap").display().to_string();
    let (ok, text) = hri(&["replay", &rec, "--seed", "2"]);
    assert!(ok && text.contains("every node replayed exactly"), "{text}");
    // Replayed with the wrong seed, the nodes are not the ones that made the recording.
    let (ok, text) = hri(&["replay", &rec, "--seed", "3"]);
    assert!(!ok && text.contains("DIFFERS"), "{text}");
    let (ok, text) = hri(&["replay", &rec, "--seed", "2", "--node", "nobody"]);
    assert!(!ok && text.contains("no node named `nobody`"), "{text}");
}

/// The built-in office needs no file: `hri run` works from any folder, its exit status says whether the
/// target was found, and `--json` prints the summary alone on stdout.
#[test]
fn from_an_empty_folder_the_run_finds_the_target_and_its_exit_status_says_so() {
    let dir = tempdir("anywhere");
    let run = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_hri")).current_dir(&dir).args(args).output().unwrap()
    };
    let out = run(&["run", "--seed", "2"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{text}{}", String::from_utf8_lossy(&out.stderr));
    assert!(text.contains("world the built-in office") && text.contains("FOUND"), "{text}");
    assert!(dir.join("results/run/summary.json").exists());
    // Not found in time: exit status 3, and the reason.
    let out = run(&["run", "--seed", "2", "--max-seconds", "5", "--out", "short"]);
    assert_eq!(out.status.code(), Some(3), "{}", String::from_utf8_lossy(&out.stdout));
    assert!(String::from_utf8_lossy(&out.stdout).contains("NOT FOUND"));
    // --json: the summary object and nothing else on stdout; the event lines on stderr.
    let out = run(&["run", "--seed", "2", "--json", "--out", "json"]);
    assert_eq!(out.status.code(), Some(0));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["found"], true);
    assert_eq!(v["world"], "the built-in office");
    assert!(String::from_utf8_lossy(&out.stderr).contains("vs_planner"));
    // Taught by motion; the LL's operators and where the computing went are in the summary.
    assert_eq!(v["teaching"]["method"], "motion", "{}", v["teaching"]);
    assert!(v["teaching"]["mask_iou"].as_f64().unwrap() > 0.9);
    assert_eq!(v["operators"][0]["name"], "colour");
    // What it learned during the run: the revision threshold, the revisions and the new lights.
    assert_eq!(v["models_revised"]["threshold"], 0.95, "{}", v["models_revised"]);
    assert!(v["models_revised"]["revisions"].is_array() && v["light_adaptations"].is_array());
    assert!(v["candidates"].is_array(), "{}", v["candidates"]);
    assert!(
        v["computing"]["images"].as_u64().unwrap() > 0
            && v["computing"]["teaching_s"].as_f64().unwrap() > 0.0
    );
    // A sweep over seeds prints its table row; --json gives it as one object.
    let out = run(&["run", "--seeds", "1-2", "--analysis", "hl-model", "--out", "sweep", "--json"]);
    assert_eq!(out.status.code(), Some(0), "both runs find the target");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!((v["runs"].as_u64(), v["seeds"][1].as_u64()), (Some(2), Some(2)), "{v}");
    let table = String::from_utf8_lossy(&out.stderr);
    assert!(
        table.contains(
            "| `hl-model` | (its own) | `greedy-info-gain` | `-` | `-` | `-` | `-` | - | - | - | - | 1 |"
        ) && table.contains("seed   2:"),
        "{table}"
    );
    assert_eq!(v["hl_policy"], "greedy-info-gain");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("sweep/seed-1/summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary["hl_policy"], "greedy-info-gain");
    let person = &summary["person_reliability"];
    assert_eq!(person["prior"], 0.8, "{summary}");
    assert!(person["learned"].as_f64().is_some_and(|r| r > 0.5 && r < 1.0), "{summary}");
    // The other scene policies run too, and a bad one is refused with the choices.
    let out =
        run(&["run", "--analysis", "hl-model", "--hl-policy", "convolutional", "--out", "conv", "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["hl_policy"], "convolutional", "{v}");
    assert!(String::from_utf8_lossy(&out.stderr).contains("kernel learned from the exact solution"));
    let out = run(&["run", "--hl-policy", "random"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("most-likely"));
    // --person: the record is written at the end and the next run starts from it.
    let record = |name: &str| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(dir.join(name)).unwrap()).unwrap()
    };
    let out = run(&["run", "--analysis", "hl-model", "--person", "person.json", "--out", "p1", "--json"]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let first = record("person.json");
    assert_eq!(first["missions"], 1, "{first}");
    let out = run(&[
        "run",
        "--analysis",
        "hl-model",
        "--seed",
        "2",
        "--person",
        "person.json",
        "--out",
        "p2",
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["person_reliability"]["prior"], first["reliability"], "{v}");
    assert_eq!(record("person.json")["missions"], 2);
    std::fs::write(dir.join("bad.json"), "{\"right\": -1, \"wrong\": 2}").unwrap();
    let out = run(&["run", "--person", "bad.json", "--analysis", "hl-model"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("person_record"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    std::fs::write(dir.join("bad.json"), "not json").unwrap();
    let out = run(&["run", "--person", "bad.json", "--analysis", "hl-model"]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("not a person record"));
    assert!(dir.join("sweep/seed-1/summary.json").exists() && dir.join("sweep/seed-2/map.png").exists());
    let out = run(&["run", "--seeds", "3-1"]);
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("--seeds 3-1"));
    let out = run(&["team", "--robots", "2", "--seeds", "1-2"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("scripts/team-table"));
}

#[test]
fn a_team_of_three_runs_and_its_recording_replays() {
    let dir = tempdir("team");
    let out = dir.display().to_string();
    let (ok, text) = hri(&["run", "--seed", "3", "--robots", "3", "--out", &out, "--record", "jsonl"]);
    assert!(ok && text.contains("FOUND") && text.contains("robot3/vs_planner"), "{text}");
    assert!(!dir.join("run.mcap").exists());
    let rec = dir.join("recording.jsonl").display().to_string();
    let (ok, text) = hri(&["replay", &rec, "--seed", "3", "--robots", "3"]);
    assert!(ok && text.contains("every node replayed exactly") && text.contains("robot2/amcl"), "{text}");
}

#[test]
fn the_graph_is_printed_as_text_dot_and_svg() {
    let (ok, text) = hri(&["graph", "--analysis", "hl-model"]);
    assert!(ok, "{text}");
    for n in ["map_server", "sim", "amcl", "move_base", "vs_planner", "human", "vs_detector"] {
        assert!(text.contains(&format!("  {n} (")), "{n} missing: {text}");
    }
    assert!(text.contains("amcl_pose [PoseEstimate"), "{text}");
    let (ok, dot) = hri(&["graph", "--format", "dot"]);
    assert!(
        ok && dot.starts_with("digraph") && dot.contains("\"sim\" -> \"vs_vision\" [label=\"camera/image\"]"),
        "{dot}"
    );
    let dir = tempdir("graph");
    let svg = dir.join("g.svg").display().to_string();
    let (ok, text) = hri(&["graph", "--format", "svg", "--out", &svg]);
    assert!(ok, "{text}");
    let s = std::fs::read_to_string(&svg).unwrap();
    assert!(s.starts_with("<svg") && s.trim_end().ends_with("</svg>") && s.contains("vs_planner"));
}

/// `hri run --seed SEED --human terminal --out DIR` with `lines` typed in: whether it succeeded, and what
/// it printed.
fn at_the_terminal(seed: &str, dir: &Path, lines: &[&str]) -> (bool, String) {
    at_the_terminal_with(&["--seed", seed], dir, lines)
}

/// The same with `args` (`--seed` among them).
fn at_the_terminal_with(args: &[&str], dir: &Path, lines: &[&str]) -> (bool, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_hri"))
        .current_dir(root())
        .arg("run")
        .args(args)
        .args(["--human", "terminal", "--out", &dir.display().to_string()])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    {
        use std::io::Write;
        let mut stdin = child.stdin.take().unwrap();
        for line in lines {
            writeln!(stdin, "{line}").unwrap();
        }
    }
    let out = child.wait_with_output().unwrap();
    (out.status.success(), String::from_utf8_lossy(&out.stdout).into_owned())
}

#[test]
fn a_person_at_the_terminal_answers_the_questions() {
    // Room 2 holds the target for seed 2: no to anything else, yes to room 2.
    let (ok, text) = at_the_terminal("2", &tempdir("terminal"), &["n", "n"]);
    assert!(ok, "{text}");
    assert!(text.contains(">>> the robot asks: Is the blue box in"), "{text}");
    assert!(text.contains("the person says no"), "{text}");
}

#[test]
fn a_person_at_the_terminal_names_the_room_and_the_question_is_valued_by_time() {
    // Seed 2's box is in room 2: asked which room first (nothing is known), the person says 2.
    let dir = tempdir("terminal-which");
    let args = ["--seed", "2", "--analysis", "hl-model", "--which-room", "--ask-by", "time"];
    let (ok, text) = at_the_terminal_with(&args, &dir, &["2", "n", "n"]);
    assert!(ok, "{text}");
    assert!(text.contains(">>> the robot asks: Which room is the blue box in? [room 1/room 2/"), "{text}");
    assert!(text.contains("the person says the blue box is in room 2"), "{text}");
    assert!(text.contains("expected to save"), "{text}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["questions"][0][0], "which room: room 2", "{summary}");
}

#[test]
fn a_person_at_the_terminal_judges_the_learner_s_moves_and_it_keeps_the_judgements() {
    let dir = tempdir("terminal-learner");
    let policy = dir.join("week.json").display().to_string();
    let args = ["--world", "worlds/office-habits.yaml", "--analysis", "hl-model", "--seed", "2"];
    let learner = ["--learner", "arl", "--policy", &policy, "--max-questions", "0"];
    let (_, text) = at_the_terminal_with(&[&args[..], &learner[..]].concat(), &dir, &["n"; 40]);
    assert!(text.contains("I'm heading to room") && text.contains("good idea?"), "{text}");
    assert!(text.contains("the person says no to the move"), "{text}");
    let saved: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&policy).unwrap()).unwrap();
    assert!(saved["judgements"].as_u64().is_some_and(|j| j >= 1), "{saved}");
}

#[test]
fn a_person_at_the_terminal_names_the_new_thing_the_robot_saw_move() {
    // Not an answer to "is it in room k?" (yes/no); the answer, in words, to "what is it?".
    let dir = tempdir("naming");
    let (ok, text) = at_the_terminal("1", &dir, &["purple bag"; 10]);
    assert!(ok, "{text}");
    assert!(text.contains("I saw something new moving") && text.contains("what is it?"), "{text}");
    assert!(text.contains("the person says candidate object 1 is a purple bag"), "{text}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let named: Vec<&serde_json::Value> =
        v["candidates"].as_array().unwrap().iter().filter(|c| c["name"] == "purple bag").collect();
    assert!(named.iter().any(|c| c["truth"] == "purple bag"), "{}", v["candidates"]);
}

#[test]
fn bad_input_gets_an_error_naming_the_file_and_the_field() {
    let (ok, text) = hri(&["run", "--world", "/nonexistent/world.yaml"]);
    assert!(!ok && text.contains("/nonexistent/world.yaml") && text.contains("--world"), "{text}");
    let (ok, text) = hri(&["run", "--light-threshold", "0"]);
    assert!(!ok && text.contains("vision.light_threshold_floor") && text.contains("positive"), "{text}");
    let (ok, text) = hri(&["run", "--target", "golden egg"]);
    assert!(!ok && text.contains("golden egg") && text.contains("blue box, red cup, green plant"), "{text}");
    let dir = tempdir("bad");
    let world = dir.join("w.yaml");
    let original = std::fs::read_to_string(root().join("worlds/office.yaml")).unwrap();
    let office = original
        .replace("../maps/", &format!("{}/maps/", root().display()))
        .replace("textures/", &format!("{}/worlds/textures/", root().display()));
    std::fs::write(
        &world,
        office.replace("{door: door 4, close_at_s: 90}", "{door: door 9, close_at_s: 90}"),
    )
    .unwrap();
    let (ok, text) = hri(&["run", "--world", &world.display().to_string()]);
    assert!(
        !ok && text.contains("w.yaml") && text.contains("doors[0].door") && text.contains("door 9"),
        "{text}"
    );
    // A texture that is not there, and one that is not an image.
    std::fs::write(&world, office.replace("worlds/textures/blue-box.png", "worlds/textures/gone.png"))
        .unwrap();
    let (ok, text) = hri(&["run", "--world", &world.display().to_string()]);
    assert!(!ok && text.contains("objects[0].texture") && text.contains("gone.png"), "{text}");
    std::fs::write(
        &world,
        office.replace(&format!("{}/worlds/textures/blue-box.png", root().display()), "w.yaml"),
    )
    .unwrap();
    let (ok, text) = hri(&["run", "--world", &world.display().to_string()]);
    assert!(!ok && text.contains("objects[0].texture") && text.contains("PNG, JPEG or PNM"), "{text}");
    std::fs::write(&world, original.replace("../maps/", "/missing/")).unwrap();
    let (ok, text) = hri(&["run", "--world", &world.display().to_string()]);
    assert!(!ok && text.contains("/missing/"), "{text}");
    let (ok, text) = hri(&["run", "--told", "attic"]);
    assert!(!ok && text.contains("told_room") && text.contains("attic"), "{text}");
    let (ok, text) = hri(&["run", "--robots", "9"]);
    assert!(!ok && text.contains("--robots") && text.contains("use 1 to 8 robots"), "{text}");
    let (ok, text) = hri(&["run", "--declare-at", "1.2"]);
    assert!(!ok && text.contains("declare_at"), "{text}");
    let (ok, text) = hri(&["node", "nope", "--hl-sensor", "hand-set"]);
    assert!(!ok && text.contains("no node `nope`") && text.contains("vs_vision"), "{text}");
    let (ok, text) = hri(&["node", "vision", "--bus", "inproc"]);
    assert!(!ok && text.contains("--bus ros2"), "{text}");
    let (ok, text) = hri(&["run", "--hl-sensor-file", "/missing/hl.json"]);
    assert!(!ok && text.contains("/missing/hl.json"), "{text}");
}

#[test]
fn with_bus_ros2_a_dds_participant_sees_the_robot_and_the_run_is_the_same() {
    use hri_bus::msg::Message;
    // A ROS 2 observer (our DDS participant, domain 17 on loopback) listening while the robot runs.
    let params = hri_ros2::dds::DdsParams::loopback(17);
    let mut dds = hri_ros2::dds::Dds::new(&params).unwrap();
    for t in ["amcl_pose", "rosout", "map"] {
        dds.subscribe(t).unwrap();
    }
    let bus = tempdir("bus-ros2");
    let inproc = tempdir("bus-inproc");
    let mut child = Command::new(env!("CARGO_BIN_EXE_hri"))
        .current_dir(root())
        .args([
            "run",
            "--seed",
            "2",
            "--bus",
            "ros2",
            "--domain",
            "17",
            "--realtime",
            "5",
            "--out",
            &bus.display().to_string(),
        ])
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let (mut poses, mut logs, mut maps) = (0, 0, 0);
    let start = std::time::Instant::now();
    loop {
        for t in ["amcl_pose", "rosout", "map"] {
            for m in dds.take(t).unwrap() {
                match m.unwrap() {
                    Message::PoseEstimate(_) => poses += 1,
                    Message::Log(_) => logs += 1,
                    Message::Map(_) => maps += 1,
                    other => panic!("{t}: {other:?}"),
                }
            }
        }
        if child.try_wait().unwrap().is_some() || start.elapsed().as_secs() > 60 {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("ROS 2 over DDS (domain 17"));
    let (ok, text) = hri(&["run", "--seed", "2", "--out", &inproc.display().to_string()]);
    assert!(ok, "{text}");
    assert!(poses > 10 && logs > 3 && maps >= 1, "poses {poses}, logs {logs}, maps {maps}");
    // The bridge only watches: the run is the one the in-process bus makes.
    let summary = |d: &PathBuf| {
        let mut v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(d.join("summary.json")).unwrap()).unwrap();
        v.as_object_mut().unwrap().remove("params");
        // Wall-clock seconds differ from run to run.
        v.as_object_mut().unwrap().remove("computing");
        v
    };
    assert_eq!(summary(&bus), summary(&inproc));
}

#[test]
fn a_ros_2_node_lists_the_robots_nodes_receives_its_topics_and_sends_it_a_goal() {
    // A real ROS 2 node (rclpy on Fast DDS, from scripts/ros2-venv) watching `hri run --bus ros2`, and
    // setting a goal as RViz does.
    let python = {
        let out = Command::new(root().join("scripts/ros2-venv")).output().unwrap();
        assert!(out.status.success(), "scripts/ros2-venv: {}", String::from_utf8_lossy(&out.stderr));
        PathBuf::from(String::from_utf8_lossy(&out.stdout).trim())
    };
    let dir = tempdir("bus-rclpy");
    let robot = Command::new(env!("CARGO_BIN_EXE_hri"))
        .current_dir(root())
        .args(["run", "--seed", "2", "--bus", "ros2", "--domain", "18", "--realtime", "5", "--out"])
        .arg(&dir)
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let robot = std::thread::spawn(move || robot.wait_with_output());
    let watcher = Command::new(python)
        .arg(root().join("scripts/ros2_rclpy_interop.py"))
        .args(["40", "--goal", "2.0", "3.0", "--belief-grid"])
        .env("ROS_DOMAIN_ID", "18")
        .stdin(Stdio::null())
        .output()
        .unwrap();
    let done = robot.join().unwrap().unwrap();
    let text = String::from_utf8_lossy(&watcher.stdout).to_string();
    assert!(watcher.status.success(), "rclpy: {text}{}", String::from_utf8_lossy(&watcher.stderr));
    assert!(done.status.success());
    let log = String::from_utf8_lossy(&done.stdout);
    assert!(text.contains("goal_sent"), "{text}");
    assert!(log.contains("goal_pose calls the robot to (2.0, 3.0)"), "{log}");
    let lines: Vec<serde_json::Value> = text.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    let map = &lines.iter().find(|v| v["topic"] == "/map").unwrap()["value"];
    assert_eq!((map["info"]["width"].as_u64(), map["info"]["height"].as_u64()), (Some(240), Some(160)));
    // The HL belief as a map over the same ground: scene cells of 12 map cells, the most probable 100.
    let grid = &lines.iter().find(|v| v["topic"] == "/belief_grid").unwrap()["value"];
    assert_eq!(
        (grid["info"]["width"].as_u64(), grid["info"]["height"].as_u64()),
        (Some(20), Some(14)),
        "{grid}"
    );
    let cells: Vec<i64> = grid["data"].as_array().unwrap().iter().map(|v| v.as_i64().unwrap()).collect();
    assert!(cells.iter().all(|v| (0..=100).contains(v)) && cells.contains(&100), "{grid}");
    let graph = &lines.iter().find(|v| v.get("graph").is_some()).unwrap()["graph"];
    let nodes = graph["nodes"].as_array().unwrap();
    for n in ["/vs_planner", "/vs_vision", "/amcl", "/move_base", "/map_server", "/sim", "/human"] {
        assert!(nodes.contains(&serde_json::json!(n)), "{n} not in {nodes:?}");
    }
    for (topic, node) in
        [("/amcl_pose", "amcl"), ("/cmd_vel", "move_base"), ("/map", "map_server"), ("/scan", "sim")]
    {
        assert_eq!(graph["publishers"][topic][0]["node"], node, "{topic}: {}", graph["publishers"][topic]);
    }
    assert_eq!(graph["topics"]["/v_pack"], serde_json::json!(["hri_msgs/msg/VPack"]));
}

#[test]
fn every_node_in_its_own_process_over_dds_finds_the_target() {
    let dir = tempdir("processes");
    let (ok, text) = hri(&[
        "run",
        "--seed",
        "2",
        "--bus",
        "ros2",
        "--processes",
        "--realtime",
        "3",
        "--domain",
        "23",
        "--out",
        &dir.display().to_string(),
    ]);
    assert!(ok && text.contains("7 node processes on DDS domain 23") && text.contains("FOUND"), "{text}");
    assert!(!text.contains("did not stop"), "every process stops on the verdict: {text}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["found"], true, "{summary}");
    // The bag was streamed to the file from DDS as the records came.
    assert!(text.contains("run.mcap (") && dir.join("run.mcap").metadata().unwrap().len() > 1000, "{text}");
    let (ok, text) = hri(&["node", "nobody"]);
    assert!(!ok && text.contains("no node `nobody`") && text.contains("vs_planner"), "{text}");
    let (ok, text) = hri(&["run", "--processes"]);
    assert!(!ok && text.contains("--processes needs --bus ros2"), "{text}");
}

#[test]
fn a_team_of_robot_processes_copes_with_lost_beliefs_and_a_robot_killed_and_restarted() {
    let dir = tempdir("team");
    let out = dir.display().to_string();
    // With --json: the summary alone on stdout, every other line on stderr.
    let run = Command::new(env!("CARGO_BIN_EXE_hri"))
        .current_dir(root())
        .args(["team", "--analysis", "hl-model", "--robots", "3", "--loss", "0.3", "--seed", "3"])
        .args(["--realtime", "4", "--domain", "31", "--out", &out, "--json"])
        .output()
        .unwrap();
    let text = format!("{}{}", String::from_utf8_lossy(&run.stdout), String::from_utf8_lossy(&run.stderr));
    assert_eq!(run.status.code(), Some(0), "{text}");
    let summary: serde_json::Value =
        serde_json::from_slice(&run.stdout).unwrap_or_else(|e| panic!("{e}: {text}"));
    assert_eq!(summary["found"], true, "{summary}");
    assert!(text.contains("team of 3 robots, belief loss 30%") && text.contains("FOUND"), "{text}");
    assert!(text.contains("4 node processes") && !text.contains("did not stop"), "{text}");
    // (The HL sensor model: this is about processes and faults, and keeps the run short.)
    // robot2 killed at 10 s and started again at 20 s: the others go on, it rejoins with the team's evidence,
    // and the team declares the target's cell.
    let (code, text) = hri_status(&[
        "team",
        "--analysis",
        "hl-model",
        "--robots",
        "3",
        "--loss",
        "0.3",
        "--seed",
        "1",
        "--kill",
        "robot2@10",
        "--restart",
        "robot2@20",
        "--realtime",
        "4",
        "--domain",
        "32",
        "--out",
        &out,
    ]);
    // A declaration: found (0), or its cell declared at its centre a little over 0.5 m away (4, a wrong
    // place by the run's measure: the HL sensor model declares cell centres); the summary says which cell.
    assert!(matches!(code, Some(0 | 4)), "{text}");
    let killed = text.find("killed (robot2)").unwrap_or_else(|| panic!("{text}"));
    let restarted = text.find("restarted (robot2)").unwrap_or_else(|| panic!("{text}"));
    let rejoined =
        text.rfind("robot2/vs_planner merged the team's evidence").unwrap_or_else(|| panic!("{text}"));
    assert!(killed < restarted && restarted < rejoined, "{text}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["correct"], true, "{summary}");
    for (args, expected) in [
        (vec!["team", "--robots", "1"], "at least 2 robots"),
        (vec!["team", "--robots", "3", "--kill", "robot7@5"], "robot1..robot3"),
        (vec!["team", "--robots", "3", "--kill", "robot2"], "ROBOT@SECONDS"),
        (vec!["team", "--robots", "3", "--kill", "robot2@9", "--restart", "robot2@4"], "after 9 s"),
        (vec!["team", "--robots", "3", "--loss", "1.5"], "--loss 1.5"),
    ] {
        let (ok, text) = hri(&args);
        assert!(!ok && text.contains(expected), "{args:?}: {text}");
    }
}

#[test]
fn a_search_learner_keeps_its_policy_file_across_missions_and_bad_ones_are_named() {
    let dir = tempdir("learner");
    let policy = dir.join("policy.json");
    let (p, out) = (policy.display().to_string(), dir.join("runs").display().to_string());
    let base = ["run", "--world", "worlds/office-habits.yaml", "--analysis", "hl-model", "--learner", "arl"];
    fn args<'a>(base: &[&'a str], extra: &[&'a str]) -> Vec<&'a str> {
        base.iter().chain(extra).copied().collect()
    }
    let (code, text) = hri_status(&args(&base, &["--seeds", "1-3", "--policy", &p, "--out", &out]));
    assert!(code.is_some_and(|c| c == 0 || c == 3 || c == 4), "{text}");
    assert!(
        text.contains("the learner (arl_gamma) chooses") || text.contains("3 missions learned"),
        "{text}"
    );
    let saved: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&policy).unwrap()).unwrap();
    assert_eq!(saved["missions"], 3, "{saved}");
    assert_eq!(saved["rooms"].as_array().map(Vec::len), Some(5), "{saved}");
    // The next run begins from it, and the robot said its moves aloud for the person to judge.
    let (_, text) = hri_status(&args(&base, &["--seed", "4", "--policy", &p, "--out", &out]));
    assert!(text.contains("4 missions learned"), "{text}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("runs/summary.json")).unwrap()).unwrap();
    assert!(summary["moves_said"].as_array().is_some_and(|m| !m.is_empty()), "{summary}");
    // A file that is not a policy, and a policy without a learner, are refused with what to do.
    std::fs::write(&policy, "{\"x\": 1}").unwrap();
    let (ok, text) = hri(&args(&base, &["--policy", &p, "--out", &out]));
    assert!(!ok && text.contains("not a search policy") && text.contains("policy.json"), "{text}");
    let (ok, text) = hri(&["run", "--analysis", "hl-model", "--policy", &p, "--out", &out]);
    assert!(!ok && text.contains("needs a learner"), "{text}");
}
