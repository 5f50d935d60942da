//! Colour models, the look-up table, illumination judgement and adaptation on the real MLS tiles in
//! the data root's `vision-data` (testdata/, or $HRI_DATA) (small: 161x132 and 268x220 pixels).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use hri_vision::experiments::illumination::{ALL_LABELS, KNOWN, PATCHES, balanced_accuracy, stored_light};
use hri_vision::*;
use proptest::prelude::*;

fn mls() -> MlsDataset {
    let dir = hri_data::test_file("vision-data/mls-colorchecker-illum");
    MlsDataset::read(&dir).unwrap()
}

#[test]
fn the_mls_tiles_load_with_their_label_maps() {
    let data = mls();
    assert_eq!(data.tiles.len(), 12);
    let t = data.tile("R025").unwrap();
    assert_eq!((t.frame.width, t.frame.height), (161, 132));
    assert_eq!(data.tile("2HAL_DESK").unwrap().frame.width, 268);
    let labelled: std::collections::BTreeSet<u8> = t.labels.labels.iter().copied().collect();
    assert!(ALL_LABELS.iter().all(|l| labelled.contains(l)));
}

#[test]
fn a_bad_dataset_folder_is_an_error_naming_the_file() {
    let dir = std::env::temp_dir().join(format!("hri-vision-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("illuminations.csv"), "file,illumination\nimages/x.png,X\n").unwrap();
    let e = MlsDataset::read(&dir).unwrap_err().to_string();
    assert!(e.contains("illuminations.csv:1") && e.contains("led_family"), "{e}");
    std::fs::write(
        dir.join("illuminations.csv"),
        "file,illumination,led_family,led_power_percent,label_map\nimages/x.png,X,R,many,labels/l.png\n",
    )
    .unwrap();
    let e = MlsDataset::read(&dir).unwrap_err().to_string();
    assert!(e.contains(":2") && e.contains("many"), "{e}");
}

#[test]
fn models_learned_under_a_light_label_it_and_the_bootstrap_reports_its_choice() {
    let data = mls();
    let t = data.tile("2HAL_DESK").unwrap();
    let samples = t.samples(&ALL_LABELS, Columns::Even);
    let choice = ChoiceParams { resamples: 4, ..ChoiceParams::default() };
    let models =
        LabelModels::fit(ColourSpace::Chromaticity, &samples, &Selection::Bootstrap(choice)).unwrap();
    assert_eq!(models.choices.len(), 20);
    for c in &models.choices {
        assert_eq!(c.scores.len(), 4);
        assert!(c.scores.iter().any(|s| s.kind == c.chosen));
    }
    // VISION.md's anchor: one Gaussian per label in chromaticity gives 0.979 under the same light.
    assert!(balanced_accuracy(&models, t, &ALL_LABELS) > 0.97);
    // The look-up table labels the labelled pixels nearly as well as the models themselves (it quantises
    // sRGB to 7 bits per channel).
    let lut = LookupTable::build(&models, 7).unwrap();
    let labelled: Vec<(u8, [u8; 3])> =
        t.labels.labels.iter().zip(&t.frame.pixels).filter(|(l, _)| **l > 0).map(|(l, p)| (*l, *p)).collect();
    let right = |f: &dyn Fn([u8; 3]) -> u8| labelled.iter().filter(|(l, p)| f(*p) == *l).count() as f64;
    let (by_lut, by_models) = (right(&|p| lut.label(p)), right(&|p| models.classify(p).0));
    assert!(by_lut > 0.97 * by_models, "{by_lut} vs {by_models}");
}

#[test]
fn the_known_lights_are_recognised_and_others_flagged_new() {
    let data = mls();
    let params = DetectorParams::default();
    let mut set = IlluminationSet::new(params.clone()).unwrap();
    for name in ["2HAL_DESK", "R025"] {
        let t = data.tile(name).unwrap();
        set.lights.push(Illumination::learn(&t.name, &t.frame, None, vec![], &params).unwrap());
    }
    assert!(matches!(
        set.judge(&data.tile("R025").unwrap().frame).unwrap(),
        Judgement::Known { index: 1, .. }
    ));
    assert!(matches!(
        set.judge(&data.tile("R050").unwrap().frame).unwrap(),
        Judgement::Known { index: 1, .. }
    ));
    assert!(matches!(set.judge(&data.tile("RG075").unwrap().frame).unwrap(), Judgement::New { .. }));
    assert!(matches!(IlluminationSet::default().judge(&data.tiles[0].frame).unwrap(), Judgement::New { .. }));
}

#[test]
fn adapting_from_the_known_objects_beats_keeping_the_old_models() {
    let data = mls();
    let stored = stored_light(data.tile("2HAL_DESK").unwrap(), &DetectorParams::default()).unwrap();
    let to = data.tile("RG050").unwrap();
    let known = to.samples(&KNOWN, Columns::Even);
    let unlabelled = to.pixels_except(&KNOWN, Columns::Even);
    let acc = |method| {
        let params = AdaptParams { method, ..AdaptParams::default() };
        let m = adapt(&stored, &known, &unlabelled, &PATCHES, ColourSpace::Chromaticity, &params).unwrap();
        balanced_accuracy(&m, to, &PATCHES)
    };
    let none = acc(Adaptation::None);
    assert!(acc(Adaptation::ChannelGain) > none + 0.2);
    assert!(acc(Adaptation::CrossValidatedEm) > none + 0.3);
    // Too few known objects is an error, not a guess.
    let one = &known[..1];
    let e = adapt(&stored, one, &unlabelled, &PATCHES, ColourSpace::Chromaticity, &AdaptParams::default());
    assert!(e.unwrap_err().to_string().contains("two known objects"));
}

#[test]
fn matching_regions_finds_the_patches_again_and_beats_the_gains_on_strong_changes() {
    let data = mls();
    let stored = stored_light(data.tile("2HAL_DESK").unwrap(), &DetectorParams::default()).unwrap();
    let params = MatchParams::default();
    for (name, gain_accuracy) in [("RG050", 0.583), ("BG050", 0.255), ("RG025", 0.750)] {
        let to = data.tile(name).unwrap();
        let matched = hri_vision::experiments::illumination::matched_models(
            &stored,
            to,
            ColourSpace::Chromaticity,
            &params,
        )
        .unwrap();
        let acc = balanced_accuracy(&matched, to, &PATCHES);
        let gain = AdaptParams { method: Adaptation::ChannelGain, ..AdaptParams::default() };
        let known = to.samples(&KNOWN, Columns::Even);
        let by_gain = adapt(&stored, &known, &[], &PATCHES, ColourSpace::Chromaticity, &gain).unwrap();
        let by_gain = balanced_accuracy(&by_gain, to, &PATCHES);
        // The gain figure is the one `hri vision eval t2` prints; matching must beat it clearly.
        assert!((by_gain - gain_accuracy).abs() < 0.01, "{name}: gains {by_gain}");
        assert!(acc > by_gain + 0.15, "{name}: matched {acc} vs gains {by_gain}");
    }
    // The frame itself is needed: the pixel-list entry point says where to go.
    let to = data.tile("RG050").unwrap();
    let known = to.samples(&KNOWN, Columns::Even);
    let m = AdaptParams { method: Adaptation::MatchedRegions, ..AdaptParams::default() };
    let e = adapt(&stored, &known, &[], &PATCHES, ColourSpace::Chromaticity, &m).unwrap_err().to_string();
    assert!(e.contains("adapt_by_matching"), "{e}");
}

/// A synthetic scene: two grey known objects and three coloured squares on a dark ground, photographed
/// under a light that halves blue and raises red.
fn squares(light: [f64; 3]) -> (Frame, Vec<(u8, Vec<usize>)>) {
    let (w, h) = (80, 16);
    let colours: [(u8, [f64; 3]); 5] = [
        (1, [200.0, 200.0, 200.0]),
        (2, [90.0, 90.0, 90.0]),
        (7, [200.0, 40.0, 40.0]),
        (8, [40.0, 180.0, 60.0]),
        (9, [50.0, 60.0, 190.0]),
    ];
    let mut pixels = vec![[10u8, 10, 10]; w * h];
    let mut known = vec![(1u8, Vec::new()), (2u8, Vec::new())];
    for (k, (label, c)) in colours.iter().enumerate() {
        for y in 2..14 {
            for x in (2 + 16 * k)..(14 + 16 * k) {
                let i = y * w + x;
                // A little texture so that every region has a spread.
                let jitter = ((x * 7 + y * 13) % 5) as f64 - 2.0;
                pixels[i] = [0, 1, 2].map(|ch| (c[ch] * light[ch] + jitter).round().clamp(0.0, 255.0) as u8);
                if *label <= 2 {
                    known[usize::from(*label) - 1].1.push(i);
                }
            }
        }
    }
    (Frame { width: w, height: h, pixels }, known)
}

#[test]
fn matching_assigns_each_target_its_own_region_under_a_new_light() {
    let (before, known_before) = squares([1.0, 1.0, 1.0]);
    let (after, known_after) = squares([1.2, 1.0, 0.5]);
    let (_, truth) = {
        let mut truth = Vec::new();
        for (k, label) in [7u8, 8, 9].iter().enumerate() {
            let i: Vec<usize> = (2..14)
                .flat_map(|y| ((2 + 16 * (k + 2))..(14 + 16 * (k + 2))).map(move |x| y * 80 + x))
                .collect();
            truth.push((*label, i));
        }
        ((), truth)
    };
    let samples: Vec<(u8, Vec<[u8; 3]>)> = known_before
        .iter()
        .chain(&truth)
        .map(|(l, idx)| (*l, idx.iter().map(|&i| before.pixels[i]).collect()))
        .collect();
    let stored = Illumination::learn("before", &before, None, samples, &DetectorParams::default()).unwrap();
    let params = MatchParams { min_area: 0.5, max_area: 2.0, ..MatchParams::default() };
    let known = KnownRegions { objects: &known_after, usable: None };
    let found =
        adapt_by_matching(&stored, &after, &known, &[7, 8, 9], ColourSpace::Chromaticity, &params).unwrap();
    assert_eq!(found.diagnostics.candidates.len(), 3, "{:?}", found.diagnostics);
    assert!(found.diagnostics.converged);
    for ((label, region), (_, pixels)) in found.assignment.iter().zip(&truth) {
        let region = &found.diagnostics.candidates[region.expect("every target has a region")];
        // The region lies inside the square and covers most of it (smoothing gives its rim to the ground).
        assert!(region.indices.iter().all(|i| pixels.contains(i)), "label {label}");
        assert!(
            region.indices.len() * 2 > pixels.len(),
            "label {label}: {} pixels; {:?}",
            region.indices.len(),
            found.diagnostics.candidates.iter().map(|c| (c.segment, c.indices.len())).collect::<Vec<_>>()
        );
    }
    // Each square's pixels are labelled as that square.
    for (label, pixels) in &truth {
        assert!(pixels.iter().all(|&i| found.models.classify(after.pixels[i]).0 == *label));
    }
    // Bad input is an error naming what is wrong, not a panic.
    let outside = [(1u8, vec![after.pixels.len()]), (2u8, vec![0])];
    let bad = KnownRegions { objects: &outside, usable: None };
    let e = adapt_by_matching(&stored, &after, &bad, &[7], ColourSpace::Chromaticity, &params).unwrap_err();
    assert!(e.to_string().contains("outside"), "{e}");
    let e =
        adapt_by_matching(&stored, &after, &known, &[42], ColourSpace::Chromaticity, &params).unwrap_err();
    assert!(e.to_string().contains("label 42"), "{e}");
}

proptest! {
    #[test]
    fn colour_conversions_are_finite_and_in_range(r in 0u8..=255, g in 0u8..=255, b in 0u8..=255) {
        for space in ColourSpace::ALL {
            let c = space.convert([r, g, b]);
            prop_assert!(c.iter().all(|v| v.is_finite()));
            let bounds = hri_vision::histogram::space_bounds(space);
            for a in 0..3 {
                prop_assert!(c[a] >= bounds[a].0 - 1e-9 && c[a] <= bounds[a].1 + 1e-9, "{space:?} {c:?}");
            }
        }
    }

    #[test]
    fn gmm_fits_never_panic_and_give_finite_likelihoods(
        pts in proptest::collection::vec((0u8..=255, 0u8..=255, 0u8..=255), 2..80), k in 1usize..4,
    ) {
        let x: Vec<[f64; 3]> = pts.iter().map(|p| ColourSpace::Rgb.convert([p.0, p.1, p.2])).collect();
        if let Ok(g) = Gmm::fit(&x, &GmmParams { k, ..GmmParams::default() }) {
            prop_assert!(g.mean_log_likelihood(&x).is_finite());
            prop_assert!((g.weights.iter().sum::<f64>() - 1.0).abs() < 1e-9);
        }
    }
}

#[test]
fn a_models_file_round_trips_and_bad_files_say_where_and_what() {
    let data = mls();
    let t = data.tile("R025").unwrap();
    let samples = t.samples(&[7, 8, 19], Columns::Even);
    let models =
        LabelModels::fit(ColourSpace::Lab, &samples, &Selection::Fixed(ModelKind::Gmm { k: 2 })).unwrap();
    let path = std::env::temp_dir().join(format!("hri-vision-models-{}.json", std::process::id()));
    models.write(&path).unwrap();
    let back = LabelModels::read(&path).unwrap();
    assert_eq!(back.labels, models.labels);
    for p in &t.frame.pixels[..500] {
        assert_eq!(back.classify(*p).0, models.classify(*p).0);
    }
    let e = LabelModels::from_json("{\n  \"format\": 3\n}", &path).unwrap_err().to_string();
    assert!(e.contains(":2:") && e.contains("column"), "{e}");
    let wrong = models.to_json().replace("hri-vision colour models", "something else");
    assert!(
        LabelModels::from_json(&wrong, &path)
            .unwrap_err()
            .to_string()
            .contains("expected `hri-vision colour models`")
    );
}

proptest! {
    #[test]
    fn random_models_round_trip_through_their_file(
        means in proptest::collection::vec((0.0f64..1.0, 0.0f64..1.0, 0.0f64..1.0), 1..5),
        var in 1e-4f64..0.1,
    ) {
        let models = LabelModels {
            space: ColourSpace::Chromaticity,
            labels: (1..=means.len() as u8).collect(),
            models: means
                .iter()
                .map(|m| ColourModel::Gmm(Gmm {
                    weights: vec![1.0],
                    components: vec![Gaussian::new([m.0, m.1, m.2], [[var, 0.0, 0.0], [0.0, var, 0.0], [0.0, 0.0, var]]).unwrap()],
                }))
                .collect(),
            choices: vec![],
        };
        let back = LabelModels::from_json(&models.to_json(), std::path::Path::new("x.json")).unwrap();
        prop_assert_eq!(back, models);
    }

    #[test]
    fn no_input_makes_the_models_reader_panic(text in ".{0,300}") {
        let _ = LabelModels::from_json(&text, std::path::Path::new("x.json"));
    }
}

#[test]
fn models_follow_a_slow_drift_of_the_light_from_confident_pixels() {
    let data = mls();
    let t = data.tile("2HAL_DESK").unwrap();
    let samples = t.samples(&ALL_LABELS, Columns::Even);
    let mut models =
        LabelModels::fit(ColourSpace::Chromaticity, &samples, &Selection::Fixed(ModelKind::Gmm { k: 1 }))
            .unwrap();
    let fixed = models.clone();
    // The light warms by 1.5% per step for 20 steps (red up, blue down): a drift, not a jump.
    let drifted = |step: usize, p: [u8; 3]| {
        let g = 1.0 + 0.015 * step as f64;
        [(f64::from(p[0]) * g).min(255.0) as u8, p[1], (f64::from(p[2]) / g) as u8]
    };
    let score = |m: &LabelModels, step: usize| {
        let test = t.samples(&ALL_LABELS, Columns::Odd);
        let (mut right, mut total) = (0usize, 0usize);
        for (l, px) in &test {
            for p in px {
                total += 1;
                right += usize::from(m.classify(drifted(step, *p)).0 == *l);
            }
        }
        right as f64 / total as f64
    };
    for step in 1..=20 {
        // The objects recognised in the new frame (here: the chart's regions), under the drifted light.
        let objects: Vec<(u8, Vec<[u8; 3]>)> =
            samples.iter().map(|(l, px)| (*l, px.iter().map(|p| drifted(step, *p)).collect())).collect();
        assert!(models.revise(&objects, 0.9, 0.3).unwrap() > 1000);
    }
    let (adapted, stale) = (score(&models, 20), score(&fixed, 20));
    assert!(adapted > stale + 0.05, "revised {adapted:.3} vs fixed {stale:.3}");
    assert!(models.revise(&[], 2.0, 0.3).is_err());
    assert!(models.revise(&[], 0.9, 1.0).unwrap_err().to_string().contains("rate"));
}
