//! Protocol T1 of VISION.md on caltech101-10 ([`T1::run`]): layered object models trained on `train`,
//! measured on `val`: accuracy, class-balanced accuracy, without `car_side`, each component alone, the merge
//! and the majority vote, a bootstrap 95% interval, the confusion matrix, and the bootstrap-learning variant
//! (5 human labels per class, then the models' own confident predictions).

use std::path::PathBuf;

use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::{Result, param};
use crate::objects::{
    COMPONENTS, Features, ObjectModels, ObjectParams, RawFeatures, Vocabulary, raw_features, read_labels,
};
use hri_report::{ExperimentOutput, Row, argmax};

/// Configuration of T1.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct T1 {
    /// The dataset folder (`labels.csv` with `path,label,split`).
    pub data: PathBuf,
    /// Splits trained on.
    pub train_splits: Vec<String>,
    /// Splits measured on.
    pub eval_splits: Vec<String>,
    /// Model parameters.
    pub params: ObjectParams,
    /// Human labels per class at the start of the bootstrap-learning variant.
    pub bootstrap_labels: usize,
    /// A prediction is taken as a label when its merged probability is at least this.
    pub bootstrap_confidence: f64,
    /// Rounds of self-labelling.
    pub bootstrap_rounds: usize,
}

impl T1 {
    /// The protocol on the shared data folder.
    pub fn standard(shared: &std::path::Path) -> Self {
        T1 {
            data: shared.join("vision-data/caltech101-10"),
            train_splits: vec!["train".into()],
            eval_splits: vec!["val".into()],
            params: ObjectParams::default(),
            bootstrap_labels: 5,
            bootstrap_confidence: 0.8,
            bootstrap_rounds: 3,
        }
    }
}

/// What T1 measured (`summary.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct T1Summary {
    /// Accuracy of the merged models on the evaluation images.
    pub accuracy: f64,
    /// Its bootstrap 95% interval.
    pub accuracy_ci: (f64, f64),
    /// Mean per-class recall.
    pub balanced_accuracy: f64,
    /// Accuracy on the images that are not `car_side`, choosing among the other classes.
    pub accuracy_without_car_side: f64,
    /// Component → accuracy alone.
    pub components: std::collections::BTreeMap<String, f64>,
    /// Accuracy of the components' majority vote.
    pub majority_vote: f64,
    /// Accuracy of the merge with equal weights (every component's evidence counted once).
    pub equal_weight_merge: f64,
    /// The learned merge weights, per component.
    pub merge_weights: Vec<(String, f64)>,
    /// Per class: (class, images, recall).
    pub per_class: Vec<(String, usize, f64)>,
    /// Class names, then `confusion[truth][predicted]`.
    pub classes: Vec<String>,
    /// Confusion matrix counts.
    pub confusion: Vec<Vec<usize>>,
    /// Bootstrap learning: (human labels, labels in use including self-labelled, accuracy).
    pub bootstrap: Vec<(usize, usize, f64)>,
    /// Incremental revision: accuracy of models learned from half the training images (every other image
    /// of each class), then after [`ObjectModels::revise`] with the other half (the vocabulary learned from
    /// all of them, as in `accuracy`).
    #[serde(default)]
    pub revision: (f64, f64),
    /// Per class: (class, sub-category models, training images in each).
    #[serde(default)]
    pub subcategories: Vec<(String, usize, Vec<usize>)>,
    /// Accuracy of the same components with one model per class (an ablation of the sub-categories).
    #[serde(default)]
    pub one_model_per_class: f64,
    /// Images trained on and measured on.
    pub images: (usize, usize),
    /// Per component, `confusion[truth][predicted]` counts of the component alone on the evaluation images
    /// (the operator models of the planner's LL).
    pub component_confusions: Vec<(String, Vec<Vec<usize>>)>,
    /// Per component, mean seconds per image to extract its input and classify it (one thread).
    pub component_seconds: Vec<(String, f64)>,
    /// Mean seconds per image for all components and the merge.
    pub merged_seconds: f64,
}

fn accuracy(pred: &[usize], truth: &[usize]) -> f64 {
    pred.iter().zip(truth).filter(|(p, t)| p == t).count() as f64 / truth.len().max(1) as f64
}

/// Learns object models from labelled images (every class that has an image), reporting stages to
/// `progress`; returns the models and the training images' encoded features and class indices.
pub fn learn_models(
    images: &[crate::objects::LabelledImage],
    params: &ObjectParams,
    progress: &(dyn Fn(&str) + Sync),
) -> Result<(ObjectModels, Vec<Features>, Vec<usize>)> {
    if images.is_empty() {
        return Err(param("images", "no training images"));
    }
    let mut classes: Vec<String> = images.iter().map(|i| i.label.clone()).collect();
    classes.sort();
    classes.dedup();
    if classes.len() < 2 {
        return Err(param("images", format!("only the class `{}`; at least two are needed", classes[0])));
    }
    let y: Vec<usize> =
        images.iter().map(|i| classes.iter().position(|c| *c == i.label).unwrap_or(0)).collect();
    progress("features");
    let raw: Vec<RawFeatures> =
        images.par_iter().map(|i| raw_features(&i.path, params)).collect::<Result<_>>()?;
    progress("vocabulary");
    let vocab = Vocabulary::learn(&raw, params);
    let f: Vec<Features> = raw.par_iter().map(|r| vocab.encode(r)).collect();
    progress("classifiers");
    let models = ObjectModels::learn(classes, vocab, &f, &y, params)?;
    Ok((models, f, y))
}

impl T1 {
    /// Runs the protocol; `progress` is told each stage's name.
    pub fn run(&self, progress: &(dyn Fn(&str) + Sync)) -> Result<(T1Summary, ExperimentOutput)> {
        let all = read_labels(&self.data)?;
        let train: Vec<_> = all.iter().filter(|i| self.train_splits.contains(&i.split)).cloned().collect();
        let eval: Vec<_> = all.iter().filter(|i| self.eval_splits.contains(&i.split)).cloned().collect();
        if train.is_empty() || eval.is_empty() {
            return Err(param(
                "train_splits",
                format!(
                    "{} training and {} evaluation images; check the split names",
                    train.len(),
                    eval.len()
                ),
            ));
        }
        let (models, ftr, ytr) = learn_models(&train, &self.params, progress)?;
        let classes = models.classes.clone();
        let vocab = models.vocabulary.clone();
        let index = |l: &str| classes.iter().position(|c| c == l);
        let yev: Vec<usize> = eval
            .iter()
            .map(|i| {
                index(&i.label)
                    .ok_or_else(|| param("eval_splits", format!("class `{}` has no training image", i.label)))
            })
            .collect::<Result<_>>()?;
        progress("evaluation features");
        let rev: Vec<RawFeatures> =
            eval.par_iter().map(|i| raw_features(&i.path, &self.params)).collect::<Result<_>>()?;
        let fev: Vec<Features> = rev.par_iter().map(|r| vocab.encode(r)).collect();
        let all_components: Vec<usize> = (0..COMPONENTS.len()).collect();
        let rec = models.recognise(&fev, &all_components);
        let pred: Vec<usize> = rec.iter().map(|r| argmax(&r.merged)).collect();
        let acc = accuracy(&pred, &yev);
        let components: std::collections::BTreeMap<String, f64> = COMPONENTS
            .iter()
            .enumerate()
            .map(|(c, name)| {
                (
                    name.to_string(),
                    accuracy(&rec.iter().map(|r| argmax(&r.components[c])).collect::<Vec<_>>(), &yev),
                )
            })
            .collect();
        let vote = accuracy(&rec.iter().map(|r| r.vote).collect::<Vec<_>>(), &yev);
        let component_confusions: Vec<(String, Vec<Vec<usize>>)> = COMPONENTS
            .iter()
            .enumerate()
            .map(|(c, name)| {
                let mut m = vec![vec![0usize; classes.len()]; classes.len()];
                for (r, t) in rec.iter().zip(&yev) {
                    m[*t][argmax(&r.components[c])] += 1;
                }
                (name.to_string(), m)
            })
            .collect();
        // Operator costs: extraction plus classification per image, one thread, over (up to) 20 images.
        progress("operator costs");
        let timed: Vec<usize> = (0..eval.len()).step_by((eval.len() / 20).max(1)).take(20).collect();
        let single = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .map_err(|e| param("threads", e.to_string()))?;
        let mut component_seconds = Vec::new();
        let mut merged_seconds = 0.0;
        single.install(|| -> Result<()> {
            let frames: Vec<crate::data::Frame> = timed
                .iter()
                .map(|&i| crate::objects::prepare(&eval[i].path, &self.params))
                .collect::<Result<_>>()?;
            let feats: Vec<Features> = timed.iter().map(|&i| fev[i].clone()).collect();
            for (c, name) in COMPONENTS.iter().enumerate() {
                let mut total = 0.0;
                for f in &frames {
                    total += crate::objects::component_extraction_seconds(f, c, &self.params)?;
                }
                let t = std::time::Instant::now();
                std::hint::black_box(models.recognise(&feats, &[c]));
                // recognise runs every component's classifier; charge this one its share.
                total += t.elapsed().as_secs_f64() / COMPONENTS.len() as f64;
                component_seconds.push((name.to_string(), total / frames.len().max(1) as f64));
            }
            let t = std::time::Instant::now();
            for &i in &timed {
                let raw = raw_features(&eval[i].path, &self.params)?;
                std::hint::black_box(models.recognise(&[vocab.encode(&raw)], &all_components));
            }
            merged_seconds = t.elapsed().as_secs_f64() / timed.len().max(1) as f64;
            Ok(())
        })?;
        // One model per class: an ablation of the sub-categories.
        // With no category split, these are the models already measured: no need to learn them again.
        let split = models.subcategories.per_class(classes.len()).iter().any(|&n| n > 1);
        let one_model_per_class = if split {
            progress("one model per class");
            let single_params = ObjectParams { max_subcategories: 1, ..self.params.clone() };
            let single = ObjectModels::learn(classes.clone(), vocab.clone(), &ftr, &ytr, &single_params)?;
            accuracy(
                &single
                    .recognise(&fev, &all_components)
                    .iter()
                    .map(|r| argmax(&r.merged))
                    .collect::<Vec<_>>(),
                &yev,
            )
        } else {
            acc
        };
        let subs = &models.subcategories;
        let subcategories: Vec<(String, usize, Vec<usize>)> = classes
            .iter()
            .enumerate()
            .map(|(c, name)| {
                let sizes: Vec<usize> = subs
                    .classes
                    .iter()
                    .zip(&subs.images)
                    .filter(|(k, _)| **k == c)
                    .map(|(_, n)| *n)
                    .collect();
                (name.clone(), sizes.len(), sizes)
            })
            .collect();
        // The same merge with equal weights: an ablation of the learned weights.
        let equal = ObjectModels { weights: vec![1.0; COMPONENTS.len()], ..models.clone() };
        let equal_weight_merge = accuracy(
            &equal.recognise(&fev, &all_components).iter().map(|r| argmax(&r.merged)).collect::<Vec<_>>(),
            &yev,
        );
        let k = classes.len();
        let mut confusion = vec![vec![0usize; k]; k];
        for (p, t) in pred.iter().zip(&yev) {
            confusion[*t][*p] += 1;
        }
        let per_class: Vec<(String, usize, f64)> = (0..k)
            .map(|c| {
                let n: usize = confusion[c].iter().sum();
                (classes[c].clone(), n, confusion[c][c] as f64 / n.max(1) as f64)
            })
            .collect();
        let present: Vec<&(String, usize, f64)> = per_class.iter().filter(|c| c.1 > 0).collect();
        let balanced = present.iter().map(|c| c.2).sum::<f64>() / present.len().max(1) as f64;
        let car = index("car_side");
        let (mut right, mut total) = (0usize, 0usize);
        for (r, t) in rec.iter().zip(&yev) {
            if Some(*t) == car {
                continue;
            }
            let best =
                (0..k).filter(|c| Some(*c) != car).max_by(|&a, &b| r.merged[a].total_cmp(&r.merged[b]));
            total += 1;
            right += usize::from(best == Some(*t));
        }
        // Bootstrap 95% interval of the accuracy over evaluation images.
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(self.params.seed);
        let mut boots: Vec<f64> = (0..1000)
            .map(|_| {
                let n = yev.len();
                (0..n)
                    .filter(|_| {
                        let i = rng.random_range(0..n);
                        pred[i] == yev[i]
                    })
                    .count() as f64
                    / n as f64
            })
            .collect();
        boots.sort_by(f64::total_cmp);
        let ci = (boots[25], boots[974]);

        // Bootstrap learning: a few human labels, then the models' own confident predictions.
        progress("bootstrap learning");
        let mut bootstrap = Vec::new();
        let mut labelled: Vec<(usize, usize)> = Vec::new(); // (training image, class)
        for c in 0..k {
            labelled.extend(
                (0..train.len()).filter(|&i| ytr[i] == c).take(self.bootstrap_labels).map(|i| (i, c)),
            );
        }
        let human = labelled.len();
        for round in 0..=self.bootstrap_rounds {
            let f: Vec<Features> = labelled.iter().map(|(i, _)| ftr[*i].clone()).collect();
            let y: Vec<usize> = labelled.iter().map(|(_, c)| *c).collect();
            let m = ObjectModels::learn(classes.clone(), vocab.clone(), &f, &y, &self.params)?;
            let p: Vec<usize> =
                m.recognise(&fev, &all_components).iter().map(|r| argmax(&r.merged)).collect();
            bootstrap.push((human, labelled.len(), accuracy(&p, &yev)));
            if round == self.bootstrap_rounds {
                break;
            }
            let unlabelled: Vec<usize> =
                (0..train.len()).filter(|i| !labelled.iter().any(|(j, _)| j == i)).collect();
            let fu: Vec<Features> = unlabelled.iter().map(|i| ftr[*i].clone()).collect();
            for (i, r) in unlabelled.iter().zip(m.recognise(&fu, &all_components)) {
                let best = argmax(&r.merged);
                if r.merged[best] >= self.bootstrap_confidence {
                    labelled.push((*i, best));
                }
            }
        }
        // Incremental revision: learn from every other training image of each class, then revise with the rest.
        progress("incremental revision");
        let (mut first, mut rest) = (Vec::new(), Vec::new());
        for c in 0..k {
            for (j, i) in (0..train.len()).filter(|&i| ytr[i] == c).enumerate() {
                if j % 2 == 0 { first.push(i) } else { rest.push(i) }
            }
        }
        let pick = |idx: &[usize]| -> (Vec<Features>, Vec<usize>) {
            (idx.iter().map(|&i| ftr[i].clone()).collect(), idx.iter().map(|&i| ytr[i]).collect())
        };
        let (f1, y1) = pick(&first);
        let mut revised = ObjectModels::learn(classes.clone(), vocab.clone(), &f1, &y1, &self.params)?;
        let score = |m: &ObjectModels| -> f64 {
            let p: Vec<usize> =
                m.recognise(&fev, &all_components).iter().map(|r| argmax(&r.merged)).collect();
            accuracy(&p, &yev)
        };
        let half = score(&revised);
        let (f2, y2) = pick(&rest);
        revised.revise(&f2, &y2)?;
        let revision = (half, score(&revised));
        let mut rows = vec![
            Row::point("merged", 0.0, acc),
            Row::point("majority_vote", 0.0, vote),
            Row::point("equal_weight_merge", 0.0, equal_weight_merge),
        ];
        for (c, name) in COMPONENTS.iter().enumerate() {
            rows.push(Row::point(*name, c as f64 + 1.0, components.get(*name).copied().unwrap_or(f64::NAN)));
        }
        for (h, n, a) in &bootstrap {
            rows.push(Row::point("bootstrap_learning", *n as f64, *a));
            let _ = h;
        }
        rows.push(Row::point("revision_half", first.len() as f64, revision.0));
        rows.push(Row::point("revision_revised", train.len() as f64, revision.1));
        let summary = T1Summary {
            accuracy: acc,
            accuracy_ci: ci,
            balanced_accuracy: balanced,
            accuracy_without_car_side: right as f64 / total.max(1) as f64,
            components,
            majority_vote: vote,
            equal_weight_merge,
            merge_weights: COMPONENTS.iter().zip(&models.weights).map(|(n, w)| (n.to_string(), *w)).collect(),
            per_class,
            classes,
            confusion,
            bootstrap,
            revision,
            subcategories,
            one_model_per_class,
            images: (train.len(), eval.len()),
            component_confusions,
            component_seconds,
            merged_seconds,
        };
        let notes = vec![
            format!(
                "T1 on {} ({} train, {} eval): merged accuracy {:.3} [{:.3}, {:.3}], balanced {:.3}, without car_side {:.3}; VISION.md's best baseline 0.688",
                self.data.display(),
                train.len(),
                eval.len(),
                summary.accuracy,
                ci.0,
                ci.1,
                summary.balanced_accuracy,
                summary.accuracy_without_car_side
            ),
            format!(
                "components alone: {}; majority vote {:.3}; equal-weight merge {:.3}; learned merge weights {}",
                summary.components.iter().map(|(n, a)| format!("{n} {a:.3}")).collect::<Vec<_>>().join(", "),
                summary.majority_vote,
                summary.equal_weight_merge,
                summary.merge_weights.iter().map(|(n, w)| format!("{n} {w}")).collect::<Vec<_>>().join(", ")
            ),
            format!(
                "bootstrap learning from {} human labels: {}",
                human,
                summary
                    .bootstrap
                    .iter()
                    .map(|(_, n, a)| format!("{n} labels in use -> {a:.3}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            format!(
                "incremental revision: learned from {} training images {:.3}, revised with the other {} {:.3} (learned from all at once {:.3})",
                first.len(),
                summary.revision.0,
                rest.len(),
                summary.revision.1,
                summary.accuracy
            ),
            format!(
                "sub-categories: {}; one model per class {:.3} (with sub-categories {:.3})",
                summary
                    .subcategories
                    .iter()
                    .map(|(c, n, sizes)| if *n > 1 { format!("{c} {n} {sizes:?}") } else { format!("{c} 1") })
                    .collect::<Vec<_>>()
                    .join(", "),
                summary.one_model_per_class,
                summary.accuracy
            ),
        ];
        let output = ExperimentOutput {
            name: "t1".into(),
            rows,
            config: serde_json::to_value(self).unwrap_or_default(),
            notes,
            group_column: None,
        };
        Ok((summary, output))
    }
}
