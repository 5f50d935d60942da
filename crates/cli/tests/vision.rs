//! The `hri vision` commands as a user runs them, on the data root (testdata/, or $HRI_DATA).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::PathBuf;
use std::process::Command;

/// A file of the data root; a test that needs one that is not there fails and says what to do.
fn data(rel: &str) -> PathBuf {
    hri_data::test_file(rel)
}

fn tempdir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("hri-cli-vision-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn hri(args: &[&str]) -> (bool, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_hri")).args(args).output().unwrap();
    let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    (out.status.success(), text)
}

#[test]
fn colour_models_are_learned_saved_used_and_the_light_judged() {
    let dir = tempdir("colors");
    let mls = data("vision-data/mls-colorchecker-illum");
    let s = |p: PathBuf| p.display().to_string();
    let models = s(dir.join("m.json"));
    let (ok, text) = hri(&[
        "vision",
        "colors",
        "learn",
        &s(mls.join("images/2HAL_DESK_LED-R025.png")),
        "--labels",
        &s(mls.join("labels/labels_small.png")),
        "--out",
        &models,
    ]);
    assert!(ok, "{text}");
    assert!(text.contains("gmm1") && text.contains("out-of-bag"), "{text}");
    let labels = s(dir.join("labels.png"));
    let (ok, text) = hri(&[
        "vision",
        "colors",
        "label",
        "--models",
        &models,
        &s(mls.join("images/2HAL_DESK_LED-R025.png")),
        "--out",
        &labels,
    ]);
    assert!(ok && text.contains("labelled in"), "{text}");
    let map = hri_vision::LabelMap::read(std::path::Path::new(&labels)).unwrap();
    assert_eq!((map.width, map.height), (161, 132));
    let (ok, text) = hri(&[
        "vision",
        "colors",
        "illum",
        "--known",
        &s(mls.join("images/2HAL_DESK_LED-R025.png")),
        &s(mls.join("images/2HAL_DESK_LED-RG100.png")),
    ]);
    assert!(ok && text.contains("a new light"), "{text}");
    // A label map of the wrong size is refused with both sizes named.
    let (ok, text) = hri(&[
        "vision",
        "colors",
        "learn",
        &s(mls.join("images/2HAL_DESK.png")),
        "--labels",
        &s(mls.join("labels/labels_small.png")),
    ]);
    assert!(!ok && text.contains("161x132") && text.contains("268x220"), "{text}");
}

#[test]
fn tracking_vtest_frames_finds_moving_clusters_and_t2_writes_its_summary() {
    let dir = tempdir("track");
    let frames: Vec<String> = (0..=5)
        .map(|i| {
            data(&format!("vision-data/opencv-samples/vtest_frames/frame_{i:04}.jpg")).display().to_string()
        })
        .collect();
    let out = dir.join("tracks.png").display().to_string();
    let mut args = vec!["vision", "track", "--out", out.as_str()];
    args.extend(frames.iter().map(String::as_str));
    let (ok, text) = hri(&args);
    assert!(ok && text.contains("moving clusters"), "{text}");
    assert!(dir.join("tracks.png").exists());
    let t2 = dir.join("t2").display().to_string();
    // On the default data root: every file T2 reads is in testdata/.
    let (ok, text) = hri(&["vision", "eval", "t2", "--out", &t2]);
    assert!(ok, "{text}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("t2/summary.json")).unwrap()).unwrap();
    for key in
        ["model_choice_accuracy", "detection_correct", "detection_total", "adaptation", "baseline_gain"]
    {
        assert!(summary.get(key).is_some(), "{key} missing");
    }
    assert_eq!(summary["false_alarms"], 0);
    // Without the reference, t3 says what to run.
    let (ok, text) = hri(&["vision", "eval", "t3", "--reference", &dir.join("none").display().to_string()]);
    assert!(!ok && text.contains("scripts/vision-reference"), "{text}");
    // --data is the data root: a dataset folder there is refused with what to pass instead.
    let mls = data("vision-data/mls-colorchecker-illum").display().to_string();
    let (ok, text) = hri(&["vision", "eval", "t2", "--data", &mls, "--out", &t2]);
    assert!(!ok && text.contains("that is a dataset folder") && text.contains("--dataset"), "{text}");
    // A bad matching parameter is refused by name before any work.
    let (ok, text) = hri(&["vision", "eval", "t2", "--brightness-weight=-1", "--out", &t2]);
    assert!(!ok && text.contains("brightness_weight"), "{text}");
}

#[test]
fn object_models_are_learned_saved_and_recognise_an_image_with_their_evidence_chart() {
    let dir = tempdir("objects");
    let data = data("vision-data/caltech101-10");
    let all = hri_vision::objects::read_labels(&data).unwrap();
    let mut csv = String::from("path,label,split\n");
    for class in ["Motorbikes", "stop_sign"] {
        for img in all.iter().filter(|i| i.label == class && i.split == "train").take(8) {
            csv.push_str(&format!("{},{},train\n", img.path.display(), img.label));
        }
    }
    std::fs::write(dir.join("labels.csv"), csv).unwrap();
    let models = dir.join("models.json").display().to_string();
    let (ok, text) = hri(&["vision", "learn", "--dataset", &dir.display().to_string(), "--out", &models]);
    assert!(ok && text.contains("merge weight"), "{text}");
    let probe = all.iter().find(|i| i.label == "stop_sign" && i.split == "val").unwrap();
    let chart = dir.join("chart.png").display().to_string();
    let (ok, text) = hri(&[
        "vision",
        "recognize",
        "--models",
        &models,
        &probe.path.display().to_string(),
        "--plot",
        &chart,
    ]);
    assert!(ok && text.contains("merged probability"), "{text}");
    assert!(dir.join("chart.png").exists());
    let (ok, text) = hri(&["vision", "recognize", "--models", &chart, &probe.path.display().to_string()]);
    assert!(!ok && text.contains("expected object models"), "{text}");
    // Revised with four more images per class; a class the models do not know is refused by name.
    let more = dir.join("more");
    std::fs::create_dir_all(&more).unwrap();
    let mut csv = String::from("path,label,split\n");
    for class in ["Motorbikes", "stop_sign"] {
        for img in all.iter().filter(|i| i.label == class && i.split == "train").skip(8).take(4) {
            csv.push_str(&format!("{},{},train\n", img.path.display(), img.label));
        }
    }
    std::fs::write(more.join("labels.csv"), &csv).unwrap();
    let revised = dir.join("revised.json").display().to_string();
    let more_s = more.display().to_string();
    let (ok, text) = hri(&["vision", "learn", "--dataset", &more_s, "--revise", &models, "--out", &revised]);
    assert!(
        ok && text.contains("revising")
            && text.contains("8 images (24 training images in the models), 2 classes"),
        "{text}"
    );
    let m = hri_vision::ObjectModels::read(std::path::Path::new(&revised)).unwrap();
    assert_eq!(m.classes, vec!["Motorbikes".to_string(), "stop_sign".to_string()]);
    let other = all.iter().find(|i| i.label == "soccer_ball").unwrap();
    std::fs::write(
        more.join("labels.csv"),
        format!("path,label,split\n{},soccer_ball,train\n", other.path.display()),
    )
    .unwrap();
    let (ok, text) = hri(&["vision", "learn", "--dataset", &more_s, "--revise", &models, "--out", &revised]);
    assert!(!ok && text.contains("class `soccer_ball` is not one of the models'"), "{text}");
}

#[test]
fn keypoints_of_graf1_match_graf3_through_its_homography() {
    let dir = tempdir("keypoints");
    let samples = data("vision-data/opencv-samples");
    let s = |p: PathBuf| p.display().to_string();
    let (png, json) = (s(dir.join("kp.png")), s(dir.join("kp.json")));
    let (ok, text) = hri(&[
        "vision",
        "keypoints",
        &s(samples.join("graf1.png")),
        &s(samples.join("graf3.png")),
        "--homography",
        &s(samples.join("H1to3p.xml")),
        "--out",
        &png,
        "--save",
        &json,
    ]);
    assert!(ok && text.contains("500 keypoints") && text.contains("matching precision"), "{text}");
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    // With --json, stdout is that object and nothing else.
    let out = Command::new(env!("CARGO_BIN_EXE_hri"))
        .args(["vision", "keypoints", &s(samples.join("graf1.png")), "--out", &png, "--json"])
        .output()
        .unwrap();
    let alone: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(alone["keypoints"].as_array().unwrap().len(), 500);
    assert!(v["precision"].as_f64().unwrap() > 0.45, "{}", v["precision"]);
    assert_eq!(v["keypoints"].as_array().unwrap().len(), v["descriptors"].as_array().unwrap().len());
    assert!(dir.join("kp.png").exists());
    // A missing homography file is named before any work.
    let (ok, text) = hri(&[
        "vision",
        "keypoints",
        &s(samples.join("graf1.png")),
        &s(samples.join("graf3.png")),
        "--homography",
        &s(dir.join("missing.xml")),
    ]);
    assert!(!ok && text.contains("missing.xml"), "{text}");
}

#[test]
fn the_motion_check_learns_the_moving_object_and_recognises_it_later() {
    let world = concat!(env!("CARGO_MANIFEST_DIR"), "/../../worlds/office.yaml");
    // The built-in office by default, a world file with --world.
    let (ok, text) = hri(&["vision", "motion-check"]);
    assert!(ok && text.contains("objects learned: 1") && text.trim_end().ends_with("passed"), "{text}");
    let (ok, text) = hri(&["vision", "motion-check", "--world", world, "--json"]);
    assert_eq!(text.lines().count(), 1, "one line: {text}");
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert!(ok && v["learned_iou"].as_f64().unwrap() >= 0.5, "{text}");
    let (ok, text) = hri(&["vision", "motion-check", "--world", world, "--room", "attic"]);
    assert!(!ok && text.contains("no room named `attic`"), "{text}");
}
