//! Protocol T2 of VISION.md on the MLS colour-chart tiles ([`T2::run`]): model choice, change detection,
//! adaptation from the known objects only, and false alarms under unchanged light.

use std::path::PathBuf;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::colour::ColourSpace;
use crate::data::{Columns, Frame, MlsDataset, Tile};
use crate::error::Result;
use crate::illumination::{
    AdaptParams, Adaptation, DetectorParams, Illumination, IlluminationSet, Judgement, adapt,
};
use crate::matching::{KnownRegions, MatchParams, adapt_by_matching};
use crate::model::{ChoiceParams, LabelModels, ModelKind, Selection};
use hri_report::{ExperimentOutput, Row};

/// The known objects of T2: the six grey/brown patches, the wall and the table.
pub const KNOWN: [u8; 8] = [1, 2, 3, 4, 5, 6, 19, 20];
/// The colour patches to relabel after a change.
pub const PATCHES: [u8; 12] = [7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18];
/// Every label of the chart scene.
pub const ALL_LABELS: [u8; 20] = [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20];

/// Configuration of T2.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct T2 {
    /// The MLS folder.
    pub data: PathBuf,
    /// The lights stored before change detection.
    pub stored: Vec<String>,
    /// The light whose models are adapted.
    pub adapt_from: String,
    /// The models' colour space.
    pub space: ColourSpace,
    /// Bootstrap model choice.
    pub choice: ChoiceParams,
    /// Change detector.
    pub detector: DetectorParams,
    /// Adaptation.
    pub adapt: AdaptParams,
    /// Adaptation by matching regions ([`Adaptation::MatchedRegions`]).
    pub matching: MatchParams,
    /// Pairs of frames under unchanged light, for false alarms (stored frame, then the others).
    pub same_light: Vec<Vec<PathBuf>>,
}

impl T2 {
    /// The protocol as VISION.md gives it, on the data root `shared` (the corpus, or `testdata/`).
    pub fn standard(shared: &std::path::Path) -> Self {
        let samples = shared.join("vision-data/opencv-samples");
        let vt = |i: u32| samples.join(format!("vtest_frames/frame_{i:04}.jpg"));
        T2 {
            data: shared.join("vision-data/mls-colorchecker-illum"),
            stored: ["2HAL_DESK", "R025", "RG025", "BG025"].map(String::from).to_vec(),
            adapt_from: "2HAL_DESK".into(),
            space: ColourSpace::Chromaticity,
            choice: ChoiceParams::default(),
            detector: DetectorParams::default(),
            adapt: AdaptParams { method: Adaptation::MatchedRegions, ..AdaptParams::default() },
            matching: MatchParams::default(),
            same_light: vec![
                vec![vt(0), vt(10), vt(99)],
                vec![samples.join("leuvenA.jpg"), samples.join("leuvenB.jpg")],
            ],
        }
    }
}

/// The light adaptation starts from: `tile`'s light with every label's pixels in the even columns kept as
/// its samples.
pub fn stored_light(tile: &Tile, detector: &DetectorParams) -> Result<Illumination> {
    Illumination::learn(&tile.name, &tile.frame, None, tile.samples(&ALL_LABELS, Columns::Even), detector)
}

/// The patches' models carried from `stored` to `tile`'s light by matching regions, from the known objects'
/// regions only (even columns usable, odd ones held out for scoring).
pub fn matched_models(
    stored: &Illumination,
    tile: &Tile,
    space: ColourSpace,
    params: &MatchParams,
) -> Result<LabelModels> {
    let w = tile.frame.width;
    let mut objects: Vec<(u8, Vec<usize>)> = KNOWN.iter().map(|&l| (l, Vec::new())).collect();
    for (i, l) in tile.labels.labels.iter().enumerate() {
        if let Some(o) = objects.iter_mut().find(|o| o.0 == *l) {
            o.1.push(i);
        }
    }
    let usable: Vec<bool> = (0..tile.frame.pixels.len()).map(|i| Columns::Even.takes(i % w)).collect();
    let known = KnownRegions { objects: &objects, usable: Some(&usable) };
    Ok(adapt_by_matching(stored, &tile.frame, &known, &PATCHES, space, params)?.models)
}

/// Class-balanced accuracy of `models` on the labelled pixels of `tile` (odd columns) among `labels`.
pub fn balanced_accuracy(models: &LabelModels, tile: &Tile, labels: &[u8]) -> f64 {
    let per: Vec<f64> = tile
        .samples(labels, Columns::Odd)
        .iter()
        .filter(|(_, px)| !px.is_empty())
        .map(|(l, px)| px.iter().filter(|p| models.classify(**p).0 == *l).count() as f64 / px.len() as f64)
        .collect();
    per.iter().sum::<f64>() / per.len().max(1) as f64
}

/// What T2 measured (`summary.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct T2Summary {
    /// Mean class-balanced accuracy of the bootstrap-chosen models under the light they were fitted in.
    pub model_choice_accuracy: f64,
    /// The same for one Gaussian per label (VISION.md's anchor, 0.979).
    pub anchor_accuracy: f64,
    /// Per tile: (bootstrap-chosen accuracy, one-Gaussian accuracy).
    pub model_choice_per_tile: Vec<(String, f64, f64)>,
    /// How often each kind was chosen.
    pub choices: Vec<(String, usize)>,
    /// Tiles judged as expected.
    pub detection_correct: usize,
    /// Tiles judged.
    pub detection_total: usize,
    /// Per tile: (expected, judged, nearest light, distance, its threshold).
    pub detection: Vec<(String, String, String, String, f64, f64)>,
    /// Tile → accuracy on labels 7-18 after adaptation from the known objects only.
    pub adaptation: std::collections::BTreeMap<String, f64>,
    /// Tile → accuracy of the per-channel gain baseline.
    pub baseline_gain: std::collections::BTreeMap<String, f64>,
    /// Tile → accuracy without adaptation.
    pub no_adaptation: std::collections::BTreeMap<String, f64>,
    /// Tile → accuracy of every adaptation method (in [`Adaptation::ALL`] order).
    pub ablation: Vec<(String, Vec<f64>)>,
    /// New tiles where the adaptation beats the gain baseline / new tiles.
    pub adaptation_beats_gain: (usize, usize),
    /// Same-light frames judged a change (must be 0).
    pub false_alarms: usize,
    /// Same-light frames judged.
    pub same_light_frames: usize,
}

impl T2 {
    /// Runs the protocol.
    pub fn run(&self) -> Result<(T2Summary, ExperimentOutput)> {
        let data = MlsDataset::read(&self.data)?;
        let tile = |name: &str| {
            data.tile(name).ok_or_else(|| {
                crate::error::param("stored", format!("no tile `{name}` in {}", self.data.display()))
            })
        };
        let mut rows = Vec::new();
        // 1. Model choice per tile, scored under the same light.
        let choice: Vec<(String, f64, f64, LabelModels)> = data
            .tiles
            .par_iter()
            .map(|t| {
                let samples = t.samples(&ALL_LABELS, Columns::Even);
                let chosen =
                    LabelModels::fit(self.space, &samples, &Selection::Bootstrap(self.choice.clone()))?;
                let anchor =
                    LabelModels::fit(self.space, &samples, &Selection::Fixed(ModelKind::Gmm { k: 1 }))?;
                Ok((
                    t.name.clone(),
                    balanced_accuracy(&chosen, t, &ALL_LABELS),
                    balanced_accuracy(&anchor, t, &ALL_LABELS),
                    chosen,
                ))
            })
            .collect::<Result<_>>()?;
        let mut counts: Vec<(String, usize)> = Vec::new();
        for (_, _, _, m) in &choice {
            for c in &m.choices {
                let name = c.chosen.name();
                match counts.iter_mut().find(|x| x.0 == name) {
                    Some(x) => x.1 += 1,
                    None => counts.push((name, 1)),
                }
            }
        }
        counts.sort();
        for (i, (name, acc, anchor, _)) in choice.iter().enumerate() {
            rows.push(Row::point("model_choice", i as f64, *acc));
            rows.push(Row::point("anchor_one_gaussian", i as f64, *anchor));
            let _ = name;
        }
        let n = choice.len().max(1) as f64;
        let model_choice_accuracy = choice.iter().map(|c| c.1).sum::<f64>() / n;
        let anchor_accuracy = choice.iter().map(|c| c.2).sum::<f64>() / n;

        // 2. Change detection against the stored lights.
        let detector = self.detector.clone();
        let mut set = IlluminationSet::new(detector.clone())?;
        for name in &self.stored {
            let t = tile(name)?;
            set.lights.push(Illumination::learn(&t.name, &t.frame, None, Vec::new(), &detector)?);
        }
        let mut detection = Vec::new();
        let mut detection_correct = 0;
        for t in &data.tiles {
            let stored = set.lights.iter().any(|l| l.name == t.name);
            // VISION.md: R050 is "known" (R025's models still label it); every other unstored tile is new.
            let expected = if stored || t.name.ends_with("R050") { "known" } else { "new" };
            let j = set.judge(&t.frame)?;
            let (judged, idx, d) = match j {
                Judgement::Known { index, distance } => ("known", index, distance),
                Judgement::New { nearest, distance } => ("new", nearest, distance),
            };
            detection_correct += usize::from(judged == expected);
            let light = &set.lights[idx];
            detection.push((
                t.name.clone(),
                expected.to_string(),
                judged.to_string(),
                light.name.clone(),
                d,
                light.threshold,
            ));
        }
        for (i, d) in detection.iter().enumerate() {
            rows.push(Row::point("detection_distance", i as f64, d.4));
            rows.push(Row::point("detection_threshold", i as f64, d.5));
        }

        // 3. Adaptation from the known objects only.
        let from = tile(&self.adapt_from)?;
        let stored = stored_light(from, &self.detector)?;
        let targets: Vec<&Tile> = data.tiles.iter().filter(|t| t.name != from.name).collect();
        // Every method on every tile (the ablation); the configured one is the system's.
        let per_method: Vec<(String, Vec<f64>)> = targets
            .par_iter()
            .map(|t| {
                let known = t.samples(&KNOWN, Columns::Even);
                let unlabelled = t.pixels_except(&KNOWN, Columns::Even);
                let accs = Adaptation::ALL
                    .iter()
                    .map(|&method| {
                        let models = if method == Adaptation::MatchedRegions {
                            matched_models(&stored, t, self.space, &self.matching)?
                        } else {
                            let params = AdaptParams { method, ..self.adapt.clone() };
                            adapt(&stored, &known, &unlabelled, &PATCHES, self.space, &params)?
                        };
                        Ok(balanced_accuracy(&models, t, &PATCHES))
                    })
                    .collect::<Result<Vec<f64>>>()?;
                Ok((t.name.clone(), accs))
            })
            .collect::<Result<_>>()?;
        let col = |m: Adaptation| Adaptation::ALL.iter().position(|x| *x == m).unwrap_or(0);
        let scores: Vec<(String, f64, f64, f64)> = per_method
            .iter()
            .map(|(n, a)| {
                (
                    n.clone(),
                    a[col(Adaptation::None)],
                    a[col(Adaptation::ChannelGain)],
                    a[col(self.adapt.method)],
                )
            })
            .collect();
        for (i, (_, accs)) in per_method.iter().enumerate() {
            for (m, v) in Adaptation::ALL.iter().zip(accs) {
                rows.push(Row::point(m.name(), i as f64, *v));
            }
        }
        let beats = scores.iter().filter(|s| s.3 > s.2).count();

        // 4. False alarms under unchanged light.
        let mut false_alarms = 0;
        let mut same_light_frames = 0;
        for group in &self.same_light {
            let Some((first, rest)) = group.split_first() else { continue };
            let frame = Frame::read(first)?;
            let mut one = IlluminationSet::new(detector.clone())?;
            one.lights.push(Illumination::learn("stored", &frame, None, Vec::new(), &detector)?);
            for path in rest {
                same_light_frames += 1;
                if matches!(one.judge(&Frame::read(path)?)?, Judgement::New { .. }) {
                    false_alarms += 1;
                }
            }
        }

        let summary = T2Summary {
            model_choice_accuracy,
            anchor_accuracy,
            model_choice_per_tile: choice.iter().map(|c| (c.0.clone(), c.1, c.2)).collect(),
            choices: counts,
            detection_correct,
            detection_total: detection.len(),
            detection,
            adaptation: scores.iter().map(|s| (s.0.clone(), s.3)).collect(),
            baseline_gain: scores.iter().map(|s| (s.0.clone(), s.2)).collect(),
            no_adaptation: scores.iter().map(|s| (s.0.clone(), s.1)).collect(),
            ablation: per_method.clone(),
            adaptation_beats_gain: (beats, scores.len()),
            false_alarms,
            same_light_frames,
        };
        let notes = vec![
            format!(
                "model choice: bootstrap-chosen models {:.3} class-balanced accuracy (one Gaussian per label {:.3}; VISION.md anchor 0.979); chosen kinds {:?}",
                summary.model_choice_accuracy, summary.anchor_accuracy, summary.choices
            ),
            format!(
                "change detection: {}/{} tiles judged as expected",
                summary.detection_correct, summary.detection_total
            ),
            format!(
                "adaptation from the known objects beats the per-channel gain baseline on {}/{} tiles",
                beats,
                scores.len()
            ),
            format!(
                "false alarms under unchanged light: {}/{}",
                summary.false_alarms, summary.same_light_frames
            ),
        ];
        let output = ExperimentOutput {
            name: "t2".into(),
            rows,
            config: serde_json::to_value(self).unwrap_or_default(),
            notes,
            group_column: None,
        };
        Ok((summary, output))
    }
}
