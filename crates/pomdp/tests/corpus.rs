//! The real corpus: every model of the data root's `pomdp-models` (the repository's `testdata/`, or
//! `$HRI_DATA`) parses, has the sizes SOURCES.md gives, passes the conformance check, and SARSOP's own policies
//! read back with the value REFERENCE.md reports.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;

use hri_pomdp::{AlphaVectorPolicy, Pomdp, check_model};

struct Source {
    file: String,
    states: usize,
    actions: usize,
    observations: usize,
    discount: f64,
}

fn sources() -> Vec<Source> {
    let text = std::fs::read_to_string(common::model_path("SOURCES.md")).expect("SOURCES.md");
    text.lines()
        .filter_map(|line| {
            let cells: Vec<&str> = line.trim().trim_matches('|').split('|').map(str::trim).collect();
            if cells.len() < 9 {
                return None;
            }
            let states = cells[3].parse().ok()?;
            Some(Source {
                file: cells[0].to_string(),
                states,
                actions: cells[4].parse().ok()?,
                observations: cells[5].parse().ok()?,
                discount: cells[6].parse().ok()?,
            })
        })
        .collect()
}

#[test]
fn every_model_parses_with_the_sizes_of_sources_md() {
    let sources = sources();
    assert!(sources.len() >= 12, "SOURCES.md lists {} models", sources.len());
    for src in &sources {
        // testdata/ leaves out the 19 MB RockSample_7_8 file: the generated model stands for it there (the
        // generator is checked against the file by `hri pomdp bench` and, with the corpus, by `problems.rs`).
        let model = if src.file == "RockSample_7_8.pomdp" && hri_data::is_testdata() {
            hri_pomdp::problems::RockSample::rs_7_8().to_pomdp().unwrap()
        } else {
            Pomdp::from_path(common::model_path(&src.file)).unwrap_or_else(|e| panic!("{}: {e}", src.file))
        };
        assert_eq!(model.n_states(), src.states, "{}", src.file);
        assert_eq!(model.n_actions(), src.actions, "{}", src.file);
        assert_eq!(model.n_observations(), src.observations, "{}", src.file);
        assert_eq!(model.discount(), src.discount, "{}", src.file);
        let report = check_model(&model);
        assert!(!report.has_errors(), "{}:\n{report}", src.file);
    }
}

#[test]
fn every_pomdp_file_in_the_folder_parses() {
    // Also the files SOURCES.md may not list.
    for entry in std::fs::read_dir(common::models_dir()).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("pomdp")) {
            Pomdp::from_path(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        }
    }
}

#[test]
fn network_has_the_default_uniform_start() {
    let m = Pomdp::from_path(common::model_path("network.pomdp")).unwrap();
    let b = m.initial_belief();
    assert_eq!(b.support().len(), 7);
    for (_, p) in b.iter() {
        assert!((p - 1.0 / 7.0).abs() < 1e-12);
    }
}

#[test]
fn tiger_matches_the_model_built_in_code() {
    let file = Pomdp::from_path(common::model_path("tiger.95.POMDP")).unwrap();
    let code = hri_pomdp::examples::tiger();
    for a in 0..3 {
        for s in 0..2 {
            assert_eq!(file.reward(a, s), code.reward(a, s));
            for next in 0..2 {
                assert!(
                    (file.transition_row(a, s).get(next) - code.transition_row(a, s).get(next)).abs() < 1e-12
                );
                assert!(
                    (file.observation_row(a, s).get(next) - code.observation_row(a, s).get(next)).abs()
                        < 1e-12
                );
            }
        }
    }
}

/// REFERENCE.md's final SARSOP lower bound per model.
fn reference_lower_bounds() -> Vec<(String, f64)> {
    let text = std::fs::read_to_string(common::model_path("REFERENCE.md")).unwrap();
    text.lines()
        .filter_map(|line| {
            let cells: Vec<&str> = line.trim().trim_matches('|').split('|').map(str::trim).collect();
            if cells.len() != 9 {
                return None;
            }
            Some((cells[0].to_string(), cells[3].replace('−', "-").parse().ok()?))
        })
        .collect()
}

#[test]
fn sarsop_policies_read_back_with_the_reference_lower_bound() {
    let dir = common::models_dir().join("sarsop-policies");
    let refs = reference_lower_bounds();
    let mut checked = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "policy") {
            continue;
        }
        let stem = path.file_stem().unwrap().to_string_lossy().into_owned();
        let model_file = std::fs::read_dir(common::models_dir())
            .unwrap()
            .map(|e| e.unwrap().path())
            .find(|p| p.file_stem().is_some_and(|s| s.to_string_lossy() == stem) && p.is_file())
            .unwrap_or_else(|| panic!("no model for {stem}"));
        let model = Pomdp::from_path(&model_file).unwrap();
        let policy = AlphaVectorPolicy::from_path(&path).unwrap().with_n_actions(model.n_actions()).unwrap();
        policy.check_against(&model).unwrap();
        let value = policy.best(model.initial_belief()).value;
        let (_, lb) =
            refs.iter().find(|(name, _)| *name == stem).unwrap_or_else(|| panic!("{stem} in REFERENCE.md"));
        // SARSOP prints six significant digits.
        assert!(
            (value - lb).abs() <= 1e-4 * lb.abs().max(1.0),
            "{stem}: value at b0 {value}, reference {lb}"
        );
        checked += 1;
    }
    assert!(checked >= 9);
}

#[test]
fn sarsop_policy_simulates_inside_the_reference_interval() {
    // REFERENCE.md: cheese.95, SARSOP's policy under pomdpsim: 3.48333 [3.46214, 3.50452] (1000 runs).
    let model = Pomdp::from_path(common::model_path("cheese.95.POMDP")).unwrap();
    let policy = AlphaVectorPolicy::from_path(common::models_dir().join("sarsop-policies/cheese.95.policy"))
        .unwrap()
        .with_n_actions(model.n_actions())
        .unwrap();
    let sim = hri_pomdp::Simulation::for_model(&model, 1e-3).unwrap();
    let eval = sim.evaluate(&model, || hri_pomdp::PolicyAgent::new(&policy), 4000, 1, true).unwrap();
    let mean = eval.discounted_return.mean;
    assert!((3.46214..=3.50452).contains(&mean), "{:?}", eval.discounted_return);
}

/// pomdp-solve's own examples read as pomdp-solve reads them (its grammar is also SARSOP's): the 14 it
/// accepts load (aloha-10max with its 42 rows that sum to 1 within 4e-6 renormalised, each named), the 4 it
/// refuses are refused at the line and column of the fault.
#[test]
fn pomdp_solve_examples_load_as_pomdp_solve_reads_them() {
    let dir = hri_data::testdata_file("pomdp-solve-examples");
    let refused = ["ejs4.POMDP", "ejs5.POMDP", "ejs6.POMDP", "ejs7.POMDP"];
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "POMDP"))
        .collect();
    files.sort();
    assert_eq!(files.len(), 18);
    for path in &files {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let result = hri_pomdp::load_pomdp_path(path, &hri_pomdp::ParseOptions::default());
        if refused.contains(&name.as_str()) {
            let err = result.unwrap_err().to_string();
            assert!(err.contains(&format!("{name}:3:9")) && err.contains("`reward` or `cost`"), "{err}");
            continue;
        }
        let loaded = result.unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(!check_model(&loaded.model).has_errors(), "{name}");
        let renormalised = loaded.warnings.warnings().filter(|w| w.message.contains("renormalised")).count();
        assert_eq!(renormalised, if name == "aloha-10max.POMDP" { 42 } else { 0 }, "{name}");
    }
    // The strict reading refuses aloha-10max, naming a row and its line.
    let strict = hri_pomdp::ParseOptions::strict();
    let err =
        hri_pomdp::format::read_pomdp_path(&dir.join("aloha-10max.POMDP"), &strict).unwrap_err().to_string();
    assert!(err.contains("aloha-10max.POMDP:223:1") && err.contains("sums to 0.999996"), "{err}");
}
