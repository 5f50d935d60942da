//! Layered object models for recognition ([`ObjectModels`]) and VISION.md's protocol T1 on caltech101-10
//! ([`crate::experiments::recognition::T1::run`]).
//!
//! Layer 1 components describe an image on their own: `keypoints` (dense RootSIFT-like gradient descriptors
//! quantised against a learned vocabulary), `colour` (an HSV histogram), `segments` (Felzenszwalb
//! segments described by their mean colour, quantised into a vocabulary of segment types) and
//! `keypoint_connections` (connection potentials: how often two coarse keypoint words are neighbours on the
//! sampling grid). Layer 2 adds the relative spatial arrangement of the keypoints (`keypoint_layout`, a 2x2
//! spatial pyramid over the keypoint words), neighbourhood relations between segments (`segment_neighbours`:
//! the pairwise statistics of an MRF over segment types, adjacent types weighted by their shared boundary),
//! part-based models of segments (`segment_parts`: each segment type at its place on a 3x3 grid) and
//! second-order colour statistics (`colour_covariance`). Each component is a kernel classifier (kernel
//! ridge regression with the χ² kernel, one-vs-rest, the ridge chosen by exact leave-one-out on the training
//! images) whose scores are turned into class probabilities by a softmax with a temperature fitted on the
//! leave-one-out scores; the components' evidence is merged by summing their log-probabilities (a naive-Bayes
//! merge), and the result keeps each component's probabilities so that they can be shown side by side.
//!
//! Images are resized to a fixed long side first: size, aspect and greyness are never features.
//!
//! By concern: `data` reads `labels.csv` datasets, `features` computes an image's raw features,
//! `vocabulary` quantises them into one vector per component, `classifier` is one component's kernel
//! classifier and `subcategories` splits a category; this module holds the parameters and the merge
//! ([`ObjectModels`]).

mod classifier;
mod data;
mod features;
mod subcategories;
mod vocabulary;

pub use classifier::ComponentClassifier;
pub use data::{LabelledImage, read_labels};
pub use features::{RawFeatures, component_extraction_seconds, frame_features, prepare, raw_features};
pub use subcategories::Subcategories;
pub use vocabulary::{Features, Vocabulary};

use classifier::Gram;
use subcategories::{SUBCATEGORY_COMPONENT, choose_subcategories, cluster_point};

use hri_report::softmax;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result, param};

/// Parameters of the object models.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObjectParams {
    /// Images are resized to this long side.
    pub long_side: u32,
    /// Grid step of the dense descriptors (pixels).
    pub step: usize,
    /// Side of a descriptor's patch (4x4 cells).
    pub patch: usize,
    /// Keypoint vocabulary size.
    pub words: usize,
    /// Segment-type vocabulary size.
    pub segment_words: usize,
    /// k-means iterations.
    pub kmeans_iterations: usize,
    /// Descriptors sampled per training image for the vocabulary.
    pub samples_per_image: usize,
    /// Ridges tried by the leave-one-out choice.
    pub ridges: Vec<f64>,
    /// Seed of the sampling and k-means.
    pub seed: u64,
    /// Sub-category models per category at most (1: one model per category).
    #[serde(default = "default_max_subcategories")]
    pub max_subcategories: usize,
    /// A sub-category holds at least this many training images.
    #[serde(default = "default_min_subcategory_images")]
    pub min_subcategory_images: usize,
    /// A category is split only when that raises the keypoint-layout classifier's leave-one-out
    /// log-likelihood of the training labels by more than this many nats (a large negative value: whenever the clusters
    /// are large enough).
    #[serde(default = "default_min_subcategory_gain")]
    pub min_subcategory_gain: f64,
}

fn default_min_subcategory_gain() -> f64 {
    1.0
}

impl ObjectParams {
    /// Checks the fields; the error names the bad one.
    pub fn check(&self) -> Result<()> {
        let positive = |field: &'static str, v: usize| {
            if v == 0 { Err(param(field, "must be at least 1")) } else { Ok(()) }
        };
        positive("long_side", self.long_side as usize)?;
        positive("step", self.step)?;
        positive("patch", self.patch)?;
        positive("words", self.words)?;
        positive("segment_words", self.segment_words)?;
        positive("max_subcategories", self.max_subcategories)?;
        positive("min_subcategory_images", self.min_subcategory_images)?;
        if self.ridges.is_empty() || self.ridges.iter().any(|r| !(*r > 0.0 && r.is_finite())) {
            return Err(param("ridges", format!("{:?}: give one or more positive ridges", self.ridges)));
        }
        if self.min_subcategory_gain.is_nan() {
            return Err(param("min_subcategory_gain", "NaN; give a number of nats"));
        }
        Ok(())
    }
}

fn default_max_subcategories() -> usize {
    3
}

fn default_min_subcategory_images() -> usize {
    8
}

impl Default for ObjectParams {
    fn default() -> Self {
        ObjectParams {
            long_side: 200,
            step: 6,
            patch: 16,
            words: 300,
            segment_words: 48,
            kmeans_iterations: 12,
            samples_per_image: 150,
            ridges: vec![0.01, 0.03, 0.1, 0.3, 1.0, 3.0],
            seed: 1,
            max_subcategories: default_max_subcategories(),
            min_subcategory_images: default_min_subcategory_images(),
            min_subcategory_gain: default_min_subcategory_gain(),
        }
    }
}

const OBJECT_MODELS_FORMAT: &str = "hri-vision object models";

/// The components, in the order of [`Features::components`].
pub const COMPONENTS: [&str; 8] = [
    "keypoints",
    "keypoint_layout",
    "colour",
    "colour_covariance",
    "segments",
    "keypoint_connections",
    "segment_neighbours",
    "segment_parts",
];

/// Coarse keypoint words for the connection statistics (pairs of coarse words: 24·25/2 bins).
pub(super) const COARSE_WORDS: usize = 24;

/// The learned object models: vocabularies and one classifier per component.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObjectModels {
    /// Class names.
    pub classes: Vec<String>,
    /// The vocabularies.
    pub vocabulary: Vocabulary,
    /// One classifier per component of [`COMPONENTS`].
    pub components: Vec<ComponentClassifier>,
    /// The parameters the models were learned with (images must be prepared the same way).
    pub params: ObjectParams,
    /// Weight of each component's log-probability in the merge, learned from the leave-one-out
    /// probabilities of the training images (the components are not independent: equal weights would count
    /// shared evidence several times).
    pub weights: Vec<f64>,
    /// The sub-categories every component's classifier is trained on (empty in models written before
    /// they existed: one per category).
    #[serde(default)]
    pub subcategories: Subcategories,
}

/// The merge's weights: coordinate ascent over a grid, maximising the leave-one-out log-likelihood of the
/// training labels under the weighted product of the components' leave-one-out probabilities.
fn merge_weights(components: &[ComponentClassifier], y: &[usize]) -> Vec<f64> {
    let n = y.len();
    let k = components.first().and_then(|c| c.loo_probabilities.first()).map_or(0, Vec::len);
    let score = |w: &[f64]| -> f64 {
        (0..n)
            .map(|i| {
                let log: Vec<f64> = (0..k)
                    .map(|c| {
                        components
                            .iter()
                            .zip(w)
                            .map(|(m, wc)| wc * m.loo_probabilities[i][c].max(1e-12).ln())
                            .sum()
                    })
                    .collect();
                softmax(&log, 1.0)[y[i]].max(1e-12).ln()
            })
            .sum()
    };
    let mut w = vec![1.0; components.len()];
    let grid = [0.0, 0.25, 0.5, 1.0, 1.5, 2.0];
    for _ in 0..3 {
        for c in 0..w.len() {
            let mut best = (w[c], score(&w));
            for &g in &grid {
                w[c] = g;
                let s = score(&w);
                if s > best.1 + 1e-9 {
                    best = (g, s);
                }
            }
            w[c] = best.0;
        }
    }
    w
}

/// One image's recognition: per-component and merged class probabilities.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Recognition {
    /// Per component (in [`COMPONENTS`] order), the class probabilities.
    pub components: Vec<Vec<f64>>,
    /// The merged probabilities (product of the components', renormalised).
    pub merged: Vec<f64>,
    /// The majority vote of the components' best classes (ties: the merged order).
    pub vote: usize,
}

impl ObjectModels {
    /// Learns from encoded training images.
    pub fn learn(
        classes: Vec<String>,
        vocabulary: Vocabulary,
        features: &[Features],
        y: &[usize],
        params: &ObjectParams,
    ) -> Result<Self> {
        params.check()?;
        let k = classes.len();
        if features.len() != y.len() || y.iter().any(|&c| c >= k) {
            return Err(param(
                "y",
                format!("{} labels for {} images of {k} classes", y.len(), features.len()),
            ));
        }
        if features.iter().any(|f| f.components.len() != COMPONENTS.len()) {
            return Err(param(
                "features",
                format!("each image needs {} component vectors", COMPONENTS.len()),
            ));
        }
        let (subcategories, sub, mut layout_gram) = choose_subcategories(features, y, k, params);
        let components = (0..COMPONENTS.len())
            .map(|c| {
                let x: Vec<Vec<f64>> = features.iter().map(|f| f.components[c].clone()).collect();
                let gram = if c == SUBCATEGORY_COMPONENT { layout_gram.take() } else { None }
                    .unwrap_or_else(|| Gram::new(&x, &params.ridges));
                ComponentClassifier::fit_with(&x, gram, &sub, &subcategories.classes, k)
            })
            .collect::<Result<Vec<ComponentClassifier>>>()?;
        let weights = merge_weights(&components, y);
        Ok(ObjectModels { classes, vocabulary, components, params: params.clone(), weights, subcategories })
    }

    /// Revises the models with new labelled images (encoded with these models' vocabulary, which stays):
    /// each component's classifier is refitted on its training images and the new ones (the ridge and the
    /// temperature chosen again by leave-one-out), and the merge weights are learned again. The old images'
    /// pixels are not needed: their encoded features are part of the models.
    pub fn revise(&mut self, features: &[Features], y: &[usize]) -> Result<()> {
        let k = self.classes.len();
        if features.len() != y.len() {
            return Err(param("y", format!("{} labels for {} images", y.len(), features.len())));
        }
        if let Some(bad) = y.iter().find(|&&c| c >= k) {
            return Err(param("y", format!("class {bad}; the models have {k} classes")));
        }
        if features.iter().any(|f| f.components.len() != COMPONENTS.len())
            || self.components.len() != COMPONENTS.len()
        {
            return Err(param(
                "features",
                format!("each image needs {} component vectors", COMPONENTS.len()),
            ));
        }
        if self.components.iter().any(|c| c.labels.len() != c.train.len()) {
            return Err(param(
                "models",
                "these models were written without their training labels; learn them again to revise them",
            ));
        }
        // New images join their category's nearest sub-category (models without sub-categories: the
        // category itself).
        let subs = &self.subcategories;
        let new_sub: Vec<usize> = if subs.classes.is_empty() {
            y.to_vec()
        } else {
            features.iter().zip(y).map(|(f, &c)| subs.of(c, f).unwrap_or(c)).collect()
        };
        let groups = subs.classes.clone();
        let components = (0..COMPONENTS.len())
            .map(|c| {
                let old = &self.components[c];
                let mut x = old.train.clone();
                x.extend(features.iter().map(|f| f.components[c].clone()));
                let mut labels = old.labels.clone();
                labels.extend_from_slice(&new_sub);
                ComponentClassifier::fit_grouped(&x, &labels, &groups, k, &self.params.ridges)
            })
            .collect::<Result<Vec<ComponentClassifier>>>()?;
        let class_labels: Vec<usize> = components
            .first()
            .map(|c| c.labels.iter().map(|&s| if groups.is_empty() { s } else { groups[s] }).collect())
            .unwrap_or_default();
        self.weights = merge_weights(&components, &class_labels);
        // Each sub-category's centre becomes the mean of its old and new images.
        let subs = &mut self.subcategories;
        for s in 0..subs.classes.len() {
            let joined: Vec<Vec<f32>> = features
                .iter()
                .zip(&new_sub)
                .filter(|(_, x)| **x == s)
                .map(|(f, _)| cluster_point(f))
                .collect();
            if joined.is_empty() {
                continue;
            }
            let (old, total) = (subs.images[s] as f32, (subs.images[s] + joined.len()) as f32);
            for (d, c) in subs.centres[s].iter_mut().enumerate() {
                *c = (*c * old + joined.iter().map(|p| p[d]).sum::<f32>()) / total;
            }
            subs.images[s] += joined.len();
        }
        self.components = components;
        Ok(())
    }

    /// Recognises one image file with every component.
    pub fn recognise_file(&self, path: &Path) -> Result<Recognition> {
        let raw = raw_features(path, &self.params)?;
        let all: Vec<usize> = (0..COMPONENTS.len()).collect();
        self.recognise(&[self.vocabulary.encode(&raw)], &all)
            .pop()
            .ok_or_else(|| param("image", "nothing was recognised"))
    }

    /// Writes the models as JSON (format tag and version first).
    pub fn write(&self, path: &Path) -> Result<()> {
        let file = serde_json::json!({ "format": OBJECT_MODELS_FORMAT, "version": 1, "models": self });
        std::fs::write(path, file.to_string()).map_err(|e| Error::Io { path: path.to_path_buf(), source: e })
    }

    /// Reads models written by [`ObjectModels::write`]; errors give the line and column of what is wrong.
    pub fn read(path: &Path) -> Result<Self> {
        let text = crate::data::read_text(path, "object models written by `hri vision learn`")?;
        #[derive(Deserialize)]
        struct File {
            format: String,
            version: u32,
            models: ObjectModels,
        }
        let file: File = serde_json::from_str(&text).map_err(|e| Error::Data {
            path: path.to_path_buf(),
            line: e.line(),
            message: format!(
                "column {}: {e}; expected object models written by `hri vision learn`",
                e.column()
            ),
        })?;
        if file.format != OBJECT_MODELS_FORMAT || file.version != 1 {
            return Err(Error::Data {
                path: path.to_path_buf(),
                line: 1,
                message: format!(
                    "format `{}` version {}; expected `{OBJECT_MODELS_FORMAT}` version 1",
                    file.format, file.version
                ),
            });
        }
        let m = file.models;
        let k = m.classes.len();
        if m.components.len() != COMPONENTS.len() {
            return Err(Error::Data {
                path: path.to_path_buf(),
                line: 0,
                message: format!(
                    "{} components, this version has {} ({}): learn the models again with `hri vision learn`",
                    m.components.len(),
                    COMPONENTS.len(),
                    COMPONENTS.join(", ")
                ),
            });
        }
        let subs = &m.subcategories;
        let columns = if subs.classes.is_empty() { k } else { subs.classes.len() };
        let consistent = m.components.len() == COMPONENTS.len()
            && m.weights.len() == COMPONENTS.len()
            && k >= 2
            && subs.classes.iter().all(|&c| c < k)
            && subs.centres.len() == subs.classes.len()
            && subs.images.len() == subs.classes.len()
            && m.components.iter().all(|c| {
                c.alpha.len() == c.train.len()
                    && c.alpha.iter().all(|a| a.len() == columns)
                    && c.groups == subs.classes
                    && c.labels.iter().all(|&l| l < columns)
            });
        if !consistent {
            return Err(Error::Data {
                path: path.to_path_buf(),
                line: 0,
                message: format!(
                    "{} classes, {} components: the sizes inside do not agree",
                    k,
                    m.components.len()
                ),
            });
        }
        Ok(m)
    }

    /// Recognises encoded images, keeping only the components in `use_components` in the merge.
    pub fn recognise(&self, features: &[Features], use_components: &[usize]) -> Vec<Recognition> {
        let per: Vec<Vec<Vec<f64>>> = (0..COMPONENTS.len())
            .map(|c| {
                let x: Vec<Vec<f64>> = features.iter().map(|f| f.components[c].clone()).collect();
                self.components[c].probabilities(&x)
            })
            .collect();
        let k = self.classes.len();
        (0..features.len())
            .map(|i| {
                let comps: Vec<Vec<f64>> = per.iter().map(|p| p[i].clone()).collect();
                let mut log = vec![0.0f64; k];
                // With every component, the learned weights; with a subset (an ablation), equal ones.
                let all = use_components.len() == COMPONENTS.len();
                for &c in use_components {
                    let w = if all { self.weights[c] } else { 1.0 };
                    for (l, p) in log.iter_mut().zip(&comps[c]) {
                        *l += w * p.max(1e-12).ln();
                    }
                }
                let merged = softmax(&log, 1.0);
                let mut votes = vec![0usize; k];
                for &c in use_components {
                    let best = (0..k).max_by(|&a, &b| comps[c][a].total_cmp(&comps[c][b])).unwrap_or(0);
                    votes[best] += 1;
                }
                let top = votes.iter().copied().max().unwrap_or(0);
                let vote = (0..k)
                    .filter(|&c| votes[c] == top)
                    .max_by(|&a, &b| merged[a].total_cmp(&merged[b]))
                    .unwrap_or(0);
                Recognition { components: comps, merged, vote }
            })
            .collect()
    }
}

#[cfg(test)]
mod revision_tests {
    use super::features::{describe_segments, lab_of};
    use super::*;
    use crate::data::Frame;
    use rand::{RngExt, SeedableRng};

    /// Two classes of random histograms, class 1 heavier in the first half of each vector.
    fn images(n: usize, seed: u64) -> (Vec<Features>, Vec<usize>) {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed);
        let y: Vec<usize> = (0..n).map(|i| i % 2).collect();
        let f = y
            .iter()
            .map(|&c| Features {
                components: (0..COMPONENTS.len())
                    .map(|_| {
                        (0..8)
                            .map(|j| rng.random::<f64>() + if c == 1 && j < 4 { 0.8 } else { 0.0 })
                            .collect()
                    })
                    .collect(),
            })
            .collect();
        (f, y)
    }

    #[test]
    fn revising_with_new_images_gives_the_models_learned_from_all_of_them() {
        // With the sub-categories fixed (one per class): learning again re-chooses them, revising keeps them.
        let params = ObjectParams { max_subcategories: 1, ..ObjectParams::default() };
        let vocab = Vocabulary { keypoints: Vec::new(), segments: Vec::new(), coarse: Vec::new() };
        let classes = vec!["a".to_string(), "b".to_string()];
        let (f1, y1) = images(20, 1);
        let (f2, y2) = images(16, 2);
        let mut revised = ObjectModels::learn(classes.clone(), vocab.clone(), &f1, &y1, &params).unwrap();
        revised.revise(&f2, &y2).unwrap();
        let all_f: Vec<Features> = f1.iter().chain(&f2).cloned().collect();
        let all_y: Vec<usize> = y1.iter().chain(&y2).copied().collect();
        let at_once = ObjectModels::learn(classes, vocab, &all_f, &all_y, &params).unwrap();
        assert_eq!(revised.components, at_once.components);
        assert_eq!(revised.weights, at_once.weights);
        assert_eq!(revised.subcategories.classes, at_once.subcategories.classes);
        assert_eq!(revised.subcategories.images, at_once.subcategories.images);
        for (a, b) in revised.subcategories.centres.iter().zip(&at_once.subcategories.centres) {
            assert!(a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-5), "{a:?} vs {b:?}");
        }
        let e = revised.revise(&f2, &[0]).unwrap_err().to_string();
        assert!(e.contains("1 labels for 16 images"), "{e}");
        let e = revised.revise(&f2[..1], &[2]).unwrap_err().to_string();
        assert!(e.contains("class 2"), "{e}");
        let mut old = at_once.clone();
        old.components.iter_mut().for_each(|c| c.labels.clear());
        let e = old.revise(&f2, &y2).unwrap_err().to_string();
        assert!(e.contains("learn them again"), "{e}");
        let bad = ObjectParams { max_subcategories: 0, ..ObjectParams::default() };
        let vocab = Vocabulary { keypoints: Vec::new(), segments: Vec::new(), coarse: Vec::new() };
        let e = ObjectModels::learn(vec!["a".into(), "b".into()], vocab.clone(), &f1, &y1, &bad).unwrap_err();
        assert!(e.to_string().contains("max_subcategories"), "{e}");
        let short = vec![Features { components: vec![vec![1.0]] }; 2];
        let e =
            ObjectModels::learn(vec!["a".into(), "b".into()], vocab, &short, &[0, 1], &params).unwrap_err();
        assert!(e.to_string().contains("component vectors"), "{e}");
    }

    /// Class 1 in two kinds at either end of an axis, class 0 between them, with noise that makes them
    /// overlap: one smooth score for class 1 has to rise at both ends, two sub-categories each rise at one.
    fn two_kinds(n: usize, seed: u64) -> (Vec<Features>, Vec<usize>) {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed);
        let y: Vec<usize> = (0..n).map(|i| i % 2).collect();
        let f = (0..n)
            .map(|i| {
                let centre = match (y[i], (i / 2) % 2) {
                    (0, _) => 0.5,
                    (_, 0) => 0.15,
                    _ => 0.85,
                };
                Features {
                    components: (0..COMPONENTS.len())
                        .map(|_| {
                            let a: f64 = (centre + 0.8 * (rng.random::<f64>() - 0.5)).clamp(0.0, 1.0);
                            vec![a, 1.0 - a]
                        })
                        .collect(),
                }
            })
            .collect();
        (f, y)
    }

    #[test]
    fn segments_know_their_neighbours_and_places_and_keypoints_their_connections() {
        // Left half red, right half blue: two segments side by side, sharing the whole boundary.
        let (w, h) = (60, 40);
        let pixels = (0..w * h).map(|i| if i % w < w / 2 { [200, 30, 30] } else { [30, 30, 200] }).collect();
        let frame = Frame { width: w, height: h, pixels };
        let d = describe_segments(&frame, &lab_of(&frame)).unwrap();
        // Smoothing leaves thin strips of blended colour along the edge; the two halves are the big ones.
        let mut by_size: Vec<usize> = (0..d.parts.len()).collect();
        by_size.sort_by(|a, b| d.parts[*b].1.total_cmp(&d.parts[*a].1));
        let mut xs: Vec<f64> = by_size[..2].iter().map(|&i| d.centres[i][0]).collect();
        xs.sort_by(f64::total_cmp);
        assert!((xs[0] - 0.25).abs() < 0.05 && (xs[1] - 0.75).abs() < 0.05, "{:?}", d.centres);
        assert!(d.centres.iter().all(|c| (c[1] - 0.5).abs() < 1e-9));
        assert!(d.adjacency.iter().all(|&(a, b, _)| a < b && b < d.parts.len()));
        assert!((d.adjacency.iter().map(|p| p.2).sum::<f64>() - 1.0).abs() < 1e-9);
        // Encoding: the pair of types is one neighbourhood bin; each type sits in its own column of places.
        let vocab = Vocabulary {
            keypoints: vec![vec![0.0; 128], vec![1.0; 128]],
            segments: vec![vec![50.0, 60.0, 40.0], vec![30.0, 60.0, -90.0]],
            coarse: vec![0, 1],
        };
        let raw = RawFeatures {
            // Three descriptors in a row on the grid, of words 0, 1, 1.
            descriptors: vec![
                (vec![0.0; 128], [0.1, 0.5]),
                (vec![1.0; 128], [0.5, 0.5]),
                (vec![1.0; 128], [0.9, 0.5]),
            ],
            grid: vec![[0, 0], [1, 0], [2, 0]],
            hsv: vec![1.0],
            colour_stats: vec![1.0],
            segments: d.parts.clone(),
            segment_centres: d.centres.clone(),
            segment_adjacency: d.adjacency.clone(),
        };
        let f = vocab.encode(&raw);
        assert_eq!(f.components.len(), COMPONENTS.len());
        let nonzero = |v: &[f64]| v.iter().filter(|x| **x > 0.0).count();
        // Connections: (0,1) once and (1,1) once.
        assert_eq!(nonzero(&f.components[5]), 2);
        assert!((f.components[5].iter().sum::<f64>() - 1.0).abs() < 1e-9);
        // Neighbouring pairs of segment types, and parts in the left and right columns of places only.
        assert!(nonzero(&f.components[6]) >= 1);
        let t = vocab.segments.len();
        let placed: Vec<usize> =
            (0..9 * t).filter(|&i| f.components[7][i] > 0.0).map(|i| (i / t) % 3).collect();
        assert!(placed.contains(&0) && placed.contains(&2), "{placed:?}");
    }

    #[test]
    fn a_category_is_split_only_on_evidence_and_its_sub_categories_follow_its_kinds() {
        let vocab = Vocabulary { keypoints: Vec::new(), segments: Vec::new(), coarse: Vec::new() };
        let classes = vec!["between".to_string(), "two kinds".to_string()];
        // Classes already told apart leave nothing for a split to gain: one model each.
        let (e, z) = images(40, 1);
        let params = ObjectParams { min_subcategory_images: 6, ..ObjectParams::default() };
        let models = ObjectModels::learn(classes.clone(), vocab.clone(), &e, &z, &params).unwrap();
        assert_eq!(models.subcategories.per_class(2), vec![1, 1]);
        let (f, y) = two_kinds(120, 3);
        // Split whenever the clusters are large enough: class 1's sub-categories are its two kinds.
        let params = ObjectParams {
            max_subcategories: 2,
            min_subcategory_images: 6,
            min_subcategory_gain: -1e9,
            ..ObjectParams::default()
        };
        let mut models = ObjectModels::learn(classes, vocab, &f, &y, &params).unwrap();
        let subs = models.subcategories.clone();
        assert_eq!(subs.per_class(2), vec![2, 2], "{subs:?}");
        let of = |i: usize| subs.of(1, &f[i]).unwrap();
        for kind in 0..2 {
            let members: Vec<usize> = (0..120).filter(|&i| y[i] == 1 && (i / 2) % 2 == kind).collect();
            let first = of(members[0]);
            let same = members.iter().filter(|&&i| of(i) == first).count();
            // The kinds overlap (noise of width 0.8 around 0.15 and 0.85): most, not all, go together.
            assert!(same * 10 >= members.len() * 8, "kind {kind}: {same} of {}", members.len());
        }
        assert_ne!(of(1), of(3));
        // Probabilities are over the categories, summing to one.
        let p = models.recognise(&f[..4], &[0, 1, 2, 3, 4]);
        assert!(p.iter().all(|r| r.merged.len() == 2 && (r.merged.iter().sum::<f64>() - 1.0).abs() < 1e-9));
        // Revising keeps the sub-categories and counts the new images in their own.
        let (g, z) = two_kinds(8, 4);
        models.revise(&g, &z).unwrap();
        assert_eq!(models.subcategories.classes, subs.classes);
        assert_eq!(models.subcategories.images.iter().sum::<usize>(), 128);
        // A models file with sub-categories round-trips; one whose sizes disagree is refused.
        let dir = std::env::temp_dir().join(format!("hri-subcat-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("models.json");
        models.write(&path).unwrap();
        assert_eq!(ObjectModels::read(&path).unwrap(), models);
        let mut bad = models.clone();
        bad.subcategories.classes.pop();
        bad.write(&path).unwrap();
        assert!(ObjectModels::read(&path).unwrap_err().to_string().contains("do not agree"));
    }
}
