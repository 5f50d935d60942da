//! The web view as a person and a script use it: `hri run --serve --human web` has the person show the
//! robot the target from the page, puts the robot's questions there and takes the answers from
//! `POST /api/answer`; bad answers are refused with a 4xx and change nothing; `hri view DIR` serves a
//! finished run with its time slider.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;
use common::{http, json};

use std::io::{BufRead, BufReader};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn tempdir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("hri-cli-web-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Starts `hri` with `args`; returns it, the address it serves on (from its "http://" line) and the
/// lines it printed so far and prints later.
fn serving(args: &[&str]) -> (Child, String, mpsc::Receiver<String>) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_hri"))
        .current_dir(root())
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .unwrap();
    let out = child.stdout.take().unwrap();
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(out).lines().map_while(Result::ok) {
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    let start = Instant::now();
    while start.elapsed() < Duration::from_secs(120) {
        if let Ok(line) = rx.recv_timeout(Duration::from_secs(1))
            && let Some(at) = line.find("http://")
        {
            let addr = line[at + 7..].split([' ', '/']).next().unwrap().to_string();
            return (child, addr, rx);
        }
    }
    child.kill().ok();
    child.wait().ok();
    panic!("no address printed in 120 s");
}

/// `hri run --seed 2 --serve 127.0.0.1:0 --human web --realtime 8` into a fresh report folder: the folder,
/// the run, its address and its lines.
fn web_run(tag: &str) -> (PathBuf, Child, String, mpsc::Receiver<String>) {
    web_run_with(tag, &[])
}

/// [`web_run`] with more arguments.
fn web_run_with(tag: &str, more: &[&str]) -> (PathBuf, Child, String, mpsc::Receiver<String>) {
    let dir = tempdir(tag);
    let out = dir.display().to_string();
    let mut args = vec![
        "run",
        "--seed",
        "2",
        "--serve",
        "127.0.0.1:0",
        "--human",
        "web",
        "--realtime",
        "8",
        "--out",
        &out,
    ];
    args.extend(more);
    let (child, addr, lines) = serving(&args);
    (dir, child, addr, lines)
}

/// Shows the robot the target from the page and says yes to what it learned.
fn show_the_target(addr: &str) {
    for (subject, said) in [("teach: show", "show it"), ("teach: confirm", "yes")] {
        let (_, q) = question(addr, subject);
        let (status, body) =
            http(addr, "POST", "/api/answer", &format!("{{\"id\": {}, \"answer\": \"{said}\"}}", q["id"]));
        assert_eq!(status, 200, "{body}");
    }
}

/// With the search learner, the moves the robot says aloud ("I'm heading to room 1 ...: good idea?") are
/// yes/no advice on the page, and the person's "no" reaches the learner as a judgement of the move.
#[test]
fn the_robots_moves_said_aloud_take_the_persons_advice() {
    let (_dir, child, addr, lines) = web_run_with("advice", &["--learner", "arl"]);
    show_the_target(&addr);
    let start = Instant::now();
    let q = loop {
        let state = json(&addr, "/api/state");
        let open = state["questions"].as_array().cloned().unwrap_or_default();
        if let Some(q) =
            open.into_iter().find(|q| q["subject"].as_str().unwrap_or("").starts_with("heading to "))
        {
            break q;
        }
        assert!(start.elapsed() < Duration::from_secs(90), "no move said aloud in 90 s: {state}");
        std::thread::sleep(Duration::from_millis(50));
    };
    assert!(q["text"].as_str().unwrap().contains("good idea?"), "{q}");
    assert_eq!(q["choices"], serde_json::json!(["yes", "no"]), "{q}");
    let (status, body) =
        http(&addr, "POST", "/api/answer", &format!("{{\"id\": {}, \"answer\": \"no\"}}", q["id"]));
    assert_eq!(status, 200, "{body}");
    let printed = finished(child, lines);
    assert!(printed.iter().any(|l| l.contains("the person says no to the move")), "{printed:?}");
    assert!(printed.iter().any(|l| l.contains("1 judgements of its moves")), "{printed:?}");
}

/// Waits for the run to end (found or not: exit status 0 or 3); what it printed.
fn finished(mut child: Child, lines: mpsc::Receiver<String>) -> Vec<String> {
    let code = child.wait().unwrap().code();
    let printed: Vec<String> = lines.try_iter().collect();
    assert!(matches!(code, Some(0) | Some(3)), "exit {code:?}: {printed:?}");
    printed
}

#[test]
fn a_person_answers_the_robots_question_from_the_web_page() {
    let (dir, child, addr, lines) = web_run("answer");
    let (status, page) = http(&addr, "GET", "/", "");
    assert!(status == 200 && page.contains("<canvas id=\"map\"") && page.contains("/api/answer"), "{page}");
    let info = json(&addr, "/api/info");
    assert_eq!((info["mode"].as_str(), info["answers"].as_bool()), (Some("live"), Some(true)), "{info}");
    assert_eq!(info["map"]["width"], 240, "{info}");
    let (status, png) = http(&addr, "GET", "/api/map.png", "");
    assert!(status == 200 && png.starts_with("\u{fffd}PNG"), "{status}");
    let answer = |body: String| http(&addr, "POST", "/api/answer", &body);
    // The person shows the robot the target; says no to what it learned, shows it again elsewhere, and
    // says yes.
    for (place, said) in [(0, "no"), (1, "yes")] {
        let (_, show) = question(&addr, "teach: show");
        assert_eq!(show["choices"], serde_json::json!(["show it"]), "{show}");
        assert_eq!(show["text"].as_str().unwrap().contains("again"), place > 0, "{show}");
        let (status, body) = answer(format!("{{\"id\": {}, \"answer\": \"show it\"}}", show["id"]));
        assert_eq!(status, 200, "{body}");
        let (state, confirm) = question(&addr, "teach: confirm");
        assert!(confirm["text"].as_str().unwrap().starts_with("Is this the blue box?"), "{confirm}");
        assert_eq!(state["teaching"]["place"], place, "{state}");
        assert!(state["teaching"]["mask_pixels"].as_u64().unwrap() > 1000, "{state}");
        let (status, png) = http(&addr, "GET", "/api/teaching.png", "");
        assert!(status == 200 && png.starts_with("\u{fffd}PNG"), "{status}");
        let (status, body) = answer(format!("{{\"id\": {}, \"answer\": \"{said}\"}}", confirm["id"]));
        assert_eq!(status, 200, "{body}");
    }
    // The robot's first question appears on the page with the robot's pose.
    let (state, q) = question(&addr, "");
    assert!(state["robots"][0]["pose"]["x"].is_number(), "{state}");
    assert_eq!(q["choices"], serde_json::json!(["yes", "no"]), "{q}");
    let id = q["id"].as_u64().unwrap();
    // Refused, and nothing changes: not JSON, a question that is not open, an answer that is no choice.
    let (status, body) = answer("yes please".into());
    assert!(status == 400 && body.contains("expected {"), "{status} {body}");
    let (status, body) = answer(format!("{{\"id\": {}, \"answer\": \"yes\"}}", id + 1000));
    assert!(status == 404 && body.contains(&format!("open now: {id}")), "{status} {body}");
    let (status, body) = answer(format!("{{\"id\": {id}, \"answer\": \"maybe\"}}"));
    assert!(status == 422 && body.contains("give one of yes, no"), "{status} {body}");
    let still = json(&addr, "/api/state");
    assert_eq!(still["questions"][0]["id"], id, "a refused answer leaves the question open: {still}");
    // Answered, once.
    let (status, body) = answer(format!("{{\"id\": {id}, \"answer\": \"yes\"}}"));
    assert_eq!(status, 200, "{body}");
    let (status, body) = answer(format!("{{\"id\": {id}, \"answer\": \"no\"}}"));
    assert!(status == 409 && body.contains("answered already"), "{status} {body}");
    let printed = finished(child, lines);
    let subject = q["subject"].as_str().unwrap();
    assert!(
        printed.iter().any(|l| l.contains(&format!("the person says yes to {subject}"))),
        "the planner heard the answer: {printed:?}"
    );
    let events = std::fs::read_to_string(dir.join("events.jsonl")).unwrap();
    assert!(events.contains(&format!("the person says yes to {subject}")), "{events}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["questions"][0], serde_json::json!([subject, true]), "{summary}");
    // The showings are recorded; the robot searched with what it learned at the second place.
    let t = &summary["teaching"];
    assert_eq!((t["place"].as_u64(), summary["human"].as_str()), (Some(1), Some("web")), "{summary}");
    let said: Vec<_> = t["shown"].as_array().unwrap().iter().map(|s| s["confirmed"].as_bool()).collect();
    assert_eq!(said, [Some(false), Some(true)], "{summary}");
    // The run replays exactly from its recording, the person's answers as they were given.
    let replay = Command::new(env!("CARGO_BIN_EXE_hri"))
        .current_dir(root())
        .args(["replay", &dir.join("run.mcap").display().to_string(), "--seed", "2"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&replay.stdout);
    assert!(replay.status.success() && text.contains("every node replayed exactly"), "{text}");
    assert!(text.contains("a person answered (web)"), "{text}");
}

/// Waits (60 s at most) for an open question whose subject starts with `subject` ("": the robot's, not
/// the showing's): the state then and the question.
fn question(addr: &str, subject: &str) -> (serde_json::Value, serde_json::Value) {
    let start = Instant::now();
    loop {
        let state = json(addr, "/api/state");
        let open = state["questions"].as_array().cloned().unwrap_or_default();
        let found = open.into_iter().find(|q| {
            let s = q["subject"].as_str().unwrap_or("");
            if subject.is_empty() { !s.starts_with("teach:") } else { s.starts_with(subject) }
        });
        if let Some(q) = found {
            return (state, q);
        }
        assert!(start.elapsed() < Duration::from_secs(60), "no `{subject}` question in 60 s: {state}");
        std::thread::sleep(Duration::from_millis(50));
    }
}

#[test]
fn a_finished_run_opens_in_the_view_with_its_time_slider() {
    let dir = tempdir("replay");
    let out = dir.display().to_string();
    let run = Command::new(env!("CARGO_BIN_EXE_hri"))
        .current_dir(root())
        .args(["run", "--seed", "2", "--out", &out])
        .output()
        .unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stdout));
    foxglove_opens(&dir.join("run.mcap"));
    let (mut child, addr, _) = serving(&["view", &out, "--serve", "127.0.0.1:0"]);
    let info = json(&addr, "/api/info");
    assert_eq!(info["mode"], "replay", "{info}");
    let end = info["end_s"].as_f64().unwrap();
    assert!(end > 1.0, "{info}");
    // Early in the run the robot is near its start and nothing is declared; at the end it is.
    let early = json(&addr, "/api/state?t=1");
    let late = json(&addr, &format!("/api/state?t={end}"));
    assert!(early["verdict"].is_null() && late["verdict"]["declared"].is_object(), "{early} {late}");
    assert!(
        early["t"].as_f64().unwrap() <= 1.0
            && late["events"].as_array().unwrap().len() > early["events"].as_array().unwrap().len()
    );
    let (status, png) = http(&addr, "GET", &format!("/api/image.png?t={end}"), "");
    assert!(status == 200 && png.starts_with("\u{fffd}PNG"), "{status}");
    // A replay takes no answers.
    let (status, body) = http(&addr, "POST", "/api/answer", "{\"id\": 1, \"answer\": \"yes\"}");
    assert!(status == 409 && body.contains("--human web"), "{status} {body}");
    child.kill().unwrap();
    child.wait().unwrap();
    let e = Command::new(env!("CARGO_BIN_EXE_hri")).args(["view", "/no/such/run"]).output().unwrap();
    assert!(!e.status.success() && String::from_utf8_lossy(&e.stderr).contains("/no/such/run"));
}

/// The run's MCAP file opens with the libraries Foxglove reads ROS 2 bags with (`scripts/web/mcap-check.mjs`:
/// @mcap/core's indexed reader, @foxglove/rosmsg's schema parser, @foxglove/rosmsg2-serialization's CDR
/// reader), every message decoded.
fn foxglove_opens(file: &std::path::Path) {
    let env = Command::new(root().join("scripts/web-env")).output().unwrap();
    assert!(env.status.success(), "scripts/web-env: {}", String::from_utf8_lossy(&env.stderr));
    let check =
        Command::new("node").arg(root().join("scripts/web/mcap-check.mjs")).arg(file).output().unwrap();
    let text = String::from_utf8_lossy(&check.stdout).to_string();
    assert!(check.status.success(), "{text}{}", String::from_utf8_lossy(&check.stderr));
    let v: serde_json::Value = serde_json::from_str(text.trim()).unwrap();
    assert_eq!(v["profile"], "ros2", "{v}");
    for (topic, schema) in [
        ("/map", "nav_msgs/msg/OccupancyGrid"),
        ("/belief_grid", "nav_msgs/msg/OccupancyGrid"),
        ("/camera/image", "sensor_msgs/msg/Image"),
        ("/amcl_pose", "geometry_msgs/msg/PoseWithCovarianceStamped"),
        ("/detection_markers", "visualization_msgs/msg/MarkerArray"),
    ] {
        let t = &v["topics"][topic];
        assert_eq!(
            (t["schema"].as_str(), t["encoding"].as_str()),
            (Some(schema), Some("cdr")),
            "{topic}: {v}"
        );
        assert!(t["messages"].as_u64().unwrap() > 0, "{topic}: {v}");
    }
    assert_eq!(v["topics"]["/map"]["fields"], serde_json::json!(["data", "header", "info"]), "{v}");
}

/// In a real browser: Debian's Chromium (driven by playwright-core: `scripts/web/check.mjs`, set up by
/// `scripts/web-env`, which `.ci/run` runs) loads the page during a run, shows the robot the target and
/// sees what it learned, finds the map drawn and the robot's question, clicks "yes", and the run's
/// events show the person's answer from the web. With
/// `HRI_WEB_SCREENSHOT=FILE` the screenshot is kept there (the README's picture), and the showing's
/// beside it (`FILE` with `-teaching` before `.png`).
#[test]
fn in_chromium_the_page_shows_the_map_and_the_question_and_a_click_answers_it() {
    let env = Command::new(root().join("scripts/web-env")).output().unwrap();
    assert!(env.status.success(), "scripts/web-env: {}", String::from_utf8_lossy(&env.stderr));
    let (dir, child, addr, lines) = web_run("chromium");
    let shot = dir.join("view.png");
    let check = Command::new("node")
        .arg(root().join("scripts/web/check.mjs"))
        .arg(format!("http://{addr}/"))
        .arg(&shot)
        .arg("2")
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&check.stdout).to_string();
    assert!(check.status.success(), "the browser: {text}{}", String::from_utf8_lossy(&check.stderr));
    let v: serde_json::Value = serde_json::from_str(text.trim()).unwrap();
    assert!(v["teaching"]["question"].as_str().unwrap().starts_with("Is this the blue box?"), "{v}");
    assert_eq!(v["teaching"]["imageWidth"], 320, "the image of what the robot learned: {v}");
    assert!(v["question"].as_str().unwrap().starts_with("Is the blue box in room"), "{v}");
    assert!(
        v["map"]["painted"].as_u64().unwrap() > 100_000 && v["map"]["robotPixels"].as_u64().unwrap() > 20,
        "{v}"
    );
    assert!(v["reply"].as_str().unwrap().starts_with("you said “yes”"), "{v}");
    assert!(v["events"].as_u64().unwrap() > 0, "{v}");
    let printed = finished(child, lines);
    assert!(printed.iter().any(|l| l.contains("the person says yes to room")), "{printed:?}");
    let png = image::open(&shot).unwrap();
    assert_eq!((png.width(), png.height()), (1280, 860));
    let teaching = dir.join("view-teaching.png");
    assert_eq!(image::open(&teaching).unwrap().width(), 1280);
    if let Ok(keep) = std::env::var("HRI_WEB_SCREENSHOT") {
        std::fs::copy(&shot, &keep).unwrap();
        std::fs::copy(&teaching, keep.replace(".png", "-teaching.png")).unwrap();
    }
}
