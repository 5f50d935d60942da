//! Per-label colour models: a Gaussian mixture or a 3-D histogram for each label, chosen (with the number of
//! components) by a bootstrap test ([`choose_model`]); [`LabelModels`] classify pixels and build the
//! [`LookupTable`] that labels a frame with one table read per pixel.

use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::colour::ColourSpace;
use crate::error::{Error, Result, param};
use crate::gmm::{Gmm, GmmParams};
use crate::histogram::{Histogram, space_bounds};

/// One label's colour density.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ColourModel {
    /// A Gaussian mixture.
    Gmm(Gmm),
    /// A histogram.
    Histogram(Histogram),
}

impl ColourModel {
    /// `ln p(x)`.
    pub fn log_pdf(&self, x: &[f64; 3]) -> f64 {
        match self {
            ColourModel::Gmm(g) => g.log_pdf(x),
            ColourModel::Histogram(h) => h.log_pdf(x),
        }
    }

    /// Mean `ln p(x)` over `points`.
    pub fn mean_log_likelihood(&self, points: &[[f64; 3]]) -> f64 {
        points.iter().map(|p| self.log_pdf(p)).sum::<f64>() / points.len().max(1) as f64
    }

    /// A short description: `gmm(k=2)` or `histogram(16x16x16)`.
    pub fn describe(&self) -> String {
        match self {
            ColourModel::Gmm(g) => format!("gmm(k={})", g.components.len()),
            ColourModel::Histogram(h) => format!("histogram({}x{}x{})", h.bins[0], h.bins[1], h.bins[2]),
        }
    }
}

/// A candidate kind of model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ModelKind {
    /// A mixture of `k` Gaussians.
    Gmm {
        /// Components.
        k: usize,
    },
    /// A histogram with this many bins per axis.
    Histogram {
        /// Bins per axis.
        bins: usize,
    },
}

impl ModelKind {
    /// Fits this kind to `points` in `space`.
    pub fn fit(self, points: &[[f64; 3]], space: ColourSpace, seed: u64) -> Result<ColourModel> {
        match self {
            ModelKind::Gmm { k } => {
                Ok(ColourModel::Gmm(Gmm::fit(points, &GmmParams { k, seed, ..GmmParams::default() })?))
            }
            ModelKind::Histogram { bins } => {
                Ok(ColourModel::Histogram(Histogram::of(points, [bins; 3], space_bounds(space), 0.1)?))
            }
        }
    }

    /// Free parameters in 3-D (the parsimony order of the test).
    pub fn parameters(self) -> usize {
        match self {
            ModelKind::Gmm { k } => 10 * k - 1,
            ModelKind::Histogram { bins } => bins * bins * bins - 1,
        }
    }

    /// `gmm1`, `gmm2`, ..., `hist16`.
    pub fn name(self) -> String {
        match self {
            ModelKind::Gmm { k } => format!("gmm{k}"),
            ModelKind::Histogram { bins } => format!("hist{bins}"),
        }
    }
}

/// Parameters of the bootstrap model choice.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ChoiceParams {
    /// The candidates.
    pub candidates: Vec<ModelKind>,
    /// Bootstrap resamples.
    pub resamples: usize,
    /// At most this many pixels (drawn at random) enter the test.
    pub max_points: usize,
    /// Seed of the resampling.
    pub seed: u64,
}

impl Default for ChoiceParams {
    fn default() -> Self {
        ChoiceParams {
            candidates: vec![
                ModelKind::Gmm { k: 1 },
                ModelKind::Gmm { k: 2 },
                ModelKind::Gmm { k: 3 },
                ModelKind::Histogram { bins: 16 },
            ],
            resamples: 10,
            max_points: 1500,
            seed: 0,
        }
    }
}

/// One candidate's out-of-bag score in the bootstrap.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CandidateScore {
    /// The candidate.
    pub kind: ModelKind,
    /// Mean out-of-bag log-likelihood per pixel over the resamples.
    pub mean: f64,
    /// Its standard deviation over the resamples.
    pub sd: f64,
}

/// The outcome of the test for one label.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModelChoice {
    /// The chosen kind.
    pub chosen: ModelKind,
    /// Every candidate's score.
    pub scores: Vec<CandidateScore>,
}

/// Chooses a model kind for `points` by the bootstrap: each resample fits every candidate on the drawn
/// pixels and scores it on the pixels not drawn (out of bag); the choice is the candidate with the fewest
/// parameters whose mean score is within one bootstrap standard deviation of the best mean (the one-standard-
/// error rule), so extra components or bins must earn their keep.
pub fn choose_model(points: &[[f64; 3]], space: ColourSpace, params: &ChoiceParams) -> Result<ModelChoice> {
    if params.candidates.is_empty() {
        return Err(param("candidates", "give at least one candidate"));
    }
    if params.resamples < 2 {
        return Err(param("resamples", "use at least 2 bootstrap resamples"));
    }
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(params.seed);
    let pts: Vec<[f64; 3]> = if points.len() > params.max_points {
        (0..params.max_points).map(|_| points[rng.random_range(0..points.len())]).collect()
    } else {
        points.to_vec()
    };
    let n = pts.len();
    let mut per: Vec<Vec<f64>> = vec![Vec::new(); params.candidates.len()];
    for r in 0..params.resamples {
        let mut drawn = vec![false; n];
        let bag: Vec<[f64; 3]> = (0..n)
            .map(|_| {
                let i = rng.random_range(0..n);
                drawn[i] = true;
                pts[i]
            })
            .collect();
        let oob: Vec<[f64; 3]> = (0..n).filter(|&i| !drawn[i]).map(|i| pts[i]).collect();
        if oob.is_empty() {
            continue;
        }
        for (c, kind) in params.candidates.iter().enumerate() {
            let score = match kind.fit(&bag, space, params.seed + r as u64) {
                Ok(m) => m.mean_log_likelihood(&oob),
                Err(_) => f64::NEG_INFINITY,
            };
            per[c].push(score);
        }
    }
    let scores: Vec<CandidateScore> = params
        .candidates
        .iter()
        .zip(&per)
        .map(|(kind, s)| {
            let m = s.iter().sum::<f64>() / s.len().max(1) as f64;
            let var = s.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (s.len().max(2) - 1) as f64;
            CandidateScore { kind: *kind, mean: m, sd: var.sqrt() }
        })
        .collect();
    let best = scores
        .iter()
        .filter(|s| s.mean.is_finite())
        .max_by(|a, b| a.mean.total_cmp(&b.mean))
        .ok_or_else(|| param("points", "no candidate could be fitted to these pixels"))?;
    let bar = best.mean - if best.sd.is_finite() { best.sd } else { 0.0 };
    let chosen = scores
        .iter()
        .filter(|s| s.mean.is_finite() && s.mean >= bar)
        .min_by_key(|s| s.kind.parameters())
        .map_or(best.kind, |s| s.kind);
    Ok(ModelChoice { chosen, scores })
}

/// How [`LabelModels::fit`] picks each label's model.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Selection {
    /// Always this kind.
    Fixed(ModelKind),
    /// The bootstrap test among candidates.
    Bootstrap(ChoiceParams),
}

/// Colour models for a set of labels in one colour space.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LabelModels {
    /// The space the models live in.
    pub space: ColourSpace,
    /// The labels, in model order.
    pub labels: Vec<u8>,
    /// One model per label.
    pub models: Vec<ColourModel>,
    /// The bootstrap outcome per label (empty for a fixed kind).
    pub choices: Vec<ModelChoice>,
}

/// Pixels needed to fit a label's model.
pub const MIN_PIXELS: usize = 12;

impl LabelModels {
    /// Fits one model per label from `(label, pixels)` (sRGB) in `space` (labels in parallel).
    pub fn fit(space: ColourSpace, samples: &[(u8, Vec<[u8; 3]>)], selection: &Selection) -> Result<Self> {
        if samples.is_empty() {
            return Err(param("samples", "no labels to learn"));
        }
        let fitted: Vec<(ColourModel, Option<ModelChoice>)> = samples
            .par_iter()
            .map(|(label, pixels)| {
                if pixels.len() < MIN_PIXELS {
                    return Err(Error::TooFewPixels {
                        label: *label,
                        found: pixels.len(),
                        needed: MIN_PIXELS,
                    });
                }
                let pts: Vec<[f64; 3]> = pixels.iter().map(|p| space.convert(*p)).collect();
                match selection {
                    Selection::Fixed(kind) => Ok((kind.fit(&pts, space, u64::from(*label))?, None)),
                    Selection::Bootstrap(params) => {
                        let params = ChoiceParams { seed: params.seed ^ u64::from(*label), ..params.clone() };
                        let choice = choose_model(&pts, space, &params)?;
                        Ok((choice.chosen.fit(&pts, space, u64::from(*label))?, Some(choice)))
                    }
                }
            })
            .collect::<Result<_>>()?;
        let (models, choices): (Vec<_>, Vec<_>) = fitted.into_iter().unzip();
        Ok(LabelModels {
            space,
            labels: samples.iter().map(|s| s.0).collect(),
            models,
            choices: choices.into_iter().flatten().collect(),
        })
    }

    /// The most likely label of a pixel and the posterior of that label (equal priors).
    pub fn classify(&self, rgb: [u8; 3]) -> (u8, f64) {
        let x = self.space.convert(rgb);
        self.classify_point(&x)
    }

    /// [`LabelModels::classify`] for a point already in the models' space.
    pub fn classify_point(&self, x: &[f64; 3]) -> (u8, f64) {
        let lp: Vec<f64> = self.models.iter().map(|m| m.log_pdf(x)).collect();
        let best = (0..lp.len()).max_by(|&a, &b| lp[a].total_cmp(&lp[b])).unwrap_or(0);
        let z = crate::gmm::log_sum_exp(&lp);
        (self.labels.get(best).copied().unwrap_or(0), (lp[best] - z).exp())
    }

    /// Revises the models incrementally (minor drift of the light) from the pixels of objects recognised in the
    /// new frame, given as `(label, pixels of its region)`: a pixel counts when the models still give it that
    /// label with posterior at least `min_posterior` and it is typical of the label (for a mixture: within the
    /// 99% ellipsoid of a component, squared Mahalanobis distance at most 11.34 = χ²₃(0.99); for a histogram:
    /// in a bin already seen); it then moves its label's model towards it. Gaussian components move by
    /// exponential forgetting with weight `rate` per revision (mean and covariance blended with those of the
    /// confident pixels, each pixel credited to its most responsible component); histograms add the pixels
    /// with weight `rate` relative to their current total. Returns how many pixels were used.
    pub fn revise(&mut self, objects: &[(u8, Vec<[u8; 3]>)], min_posterior: f64, rate: f64) -> Result<usize> {
        if !(0.0..=1.0).contains(&min_posterior) {
            return Err(param("min_posterior", format!("{min_posterior} is not a probability")));
        }
        if !(rate > 0.0 && rate < 1.0) {
            return Err(param("rate", format!("{rate} must be in (0, 1)")));
        }
        let mut per_label: Vec<Vec<[f64; 3]>> = vec![Vec::new(); self.models.len()];
        for (object, p) in objects.iter().flat_map(|(l, px)| px.iter().map(move |p| (*l, p))) {
            let x = self.space.convert(*p);
            let (label, post) = self.classify_point(&x);
            if post < min_posterior || label != object {
                continue;
            }
            let Some(i) = self.labels.iter().position(|l| *l == label) else { continue };
            let typical = match &self.models[i] {
                ColourModel::Gmm(g) => g.components.iter().any(|c| c.mahalanobis2(&x) <= 11.34),
                ColourModel::Histogram(h) => h.counts[h.bin(&x)] > 0.0,
            };
            if typical {
                per_label[i].push(x);
            }
        }
        let mut used = 0;
        for (model, pts) in self.models.iter_mut().zip(&per_label) {
            if pts.len() < MIN_PIXELS {
                continue;
            }
            used += pts.len();
            match model {
                ColourModel::Histogram(h) => {
                    let w = rate * h.total.max(1.0) / pts.len() as f64 / (1.0 - rate);
                    for p in pts {
                        h.add(p, w);
                    }
                }
                ColourModel::Gmm(g) => {
                    let k = g.components.len();
                    let mut groups: Vec<Vec<[f64; 3]>> = vec![Vec::new(); k];
                    for p in pts {
                        let c = (0..k)
                            .max_by(|&a, &b| {
                                (g.weights[a].ln() + g.components[a].log_pdf(p))
                                    .total_cmp(&(g.weights[b].ln() + g.components[b].log_pdf(p)))
                            })
                            .unwrap_or(0);
                        groups[c].push(*p);
                    }
                    for (comp, grp) in g.components.iter_mut().zip(&groups) {
                        if grp.len() < 3 {
                            continue;
                        }
                        let n = grp.len() as f64;
                        let m: [f64; 3] = [0, 1, 2].map(|i| grp.iter().map(|p| p[i]).sum::<f64>() / n);
                        let mean: [f64; 3] = [0, 1, 2].map(|i| (1.0 - rate) * comp.mean[i] + rate * m[i]);
                        let mut cov = [[0.0; 3]; 3];
                        for i in 0..3 {
                            for j in 0..3 {
                                let new: f64 =
                                    grp.iter().map(|p| (p[i] - mean[i]) * (p[j] - mean[j])).sum::<f64>() / n;
                                let old =
                                    comp.cov[i][j] + (comp.mean[i] - mean[i]) * (comp.mean[j] - mean[j]);
                                cov[i][j] = (1.0 - rate) * old + rate * new;
                            }
                        }
                        if let Some(updated) = crate::gmm::Gaussian::new(mean, cov) {
                            *comp = updated;
                        }
                    }
                }
            }
        }
        Ok(used)
    }

    /// The models restricted to `keep` (in that order; labels not modelled are skipped).
    pub fn subset(&self, keep: &[u8]) -> LabelModels {
        let idx: Vec<usize> = keep.iter().filter_map(|l| self.labels.iter().position(|x| x == l)).collect();
        LabelModels {
            space: self.space,
            labels: idx.iter().map(|&i| self.labels[i]).collect(),
            models: idx.iter().map(|&i| self.models[i].clone()).collect(),
            choices: Vec::new(),
        }
    }
}

/// The file format of learned colour models: JSON with a format tag and version, written by
/// [`LabelModels::write`] and read back by [`LabelModels::read`] / [`LabelModels::from_json`].
#[derive(Serialize, Deserialize)]
struct ModelsFile {
    format: String,
    version: u32,
    models: LabelModels,
}

const MODELS_FORMAT: &str = "hri-vision colour models";

impl LabelModels {
    /// The models as the JSON of their file format.
    pub fn to_json(&self) -> String {
        let file = ModelsFile { format: MODELS_FORMAT.into(), version: 1, models: self.clone() };
        serde_json::to_string_pretty(&file).unwrap_or_default()
    }

    /// Parses the file format; `origin` names the source in errors (line and column of what was wrong).
    pub fn from_json(text: &str, origin: &std::path::Path) -> Result<Self> {
        let file: ModelsFile = serde_json::from_str(text).map_err(|e| Error::Data {
            path: origin.to_path_buf(),
            line: e.line(),
            message: format!(
                "column {}: {e}; expected a colour-models file written by `hri vision colors learn`",
                e.column()
            ),
        })?;
        if file.format != MODELS_FORMAT || file.version != 1 {
            return Err(Error::Data {
                path: origin.to_path_buf(),
                line: 1,
                message: format!(
                    "format `{}` version {}; expected `{MODELS_FORMAT}` version 1",
                    file.format, file.version
                ),
            });
        }
        let m = file.models;
        if m.labels.len() != m.models.len() || m.labels.is_empty() {
            return Err(Error::Data {
                path: origin.to_path_buf(),
                line: 0,
                message: format!(
                    "{} labels but {} models; expected one model per label",
                    m.labels.len(),
                    m.models.len()
                ),
            });
        }
        for model in &m.models {
            let bad = match model {
                ColourModel::Gmm(g) => {
                    g.components.is_empty()
                        || g.components.len() > 16
                        || g.weights.len() != g.components.len()
                        || g.components.iter().any(|c| crate::gmm::Gaussian::new(c.mean, c.cov).is_none())
                }
                ColourModel::Histogram(h) => {
                    h.bins.iter().any(|&b| b == 0 || b > 256)
                        || h.counts.len() != h.bins.iter().product::<usize>()
                }
            };
            if bad {
                return Err(Error::Data {
                    path: origin.to_path_buf(),
                    line: 0,
                    message: format!(
                        "a model is malformed ({}); expected positive-definite covariances and matching sizes",
                        model.describe()
                    ),
                });
            }
        }
        // Rebuild the Gaussians so that their cached inverses match the stored covariances.
        let models = m
            .models
            .into_iter()
            .map(|model| match model {
                ColourModel::Gmm(g) => ColourModel::Gmm(crate::gmm::Gmm {
                    weights: g.weights,
                    components: g
                        .components
                        .iter()
                        .filter_map(|c| crate::gmm::Gaussian::new(c.mean, c.cov))
                        .collect(),
                }),
                h => h,
            })
            .collect();
        Ok(LabelModels { models, ..m })
    }

    /// Writes the models to `path`.
    pub fn write(&self, path: &std::path::Path) -> Result<()> {
        std::fs::write(path, self.to_json()).map_err(|e| Error::Io { path: path.to_path_buf(), source: e })
    }

    /// Reads models from `path`.
    pub fn read(path: &std::path::Path) -> Result<Self> {
        let text = crate::data::read_text(path, "a colour-models file written by `hri vision colors learn`")?;
        Self::from_json(&text, path)
    }
}

/// A pixel → label table over sRGB quantised to `bits` bits per channel, built from [`LabelModels`] at each
/// cell's centre: labelling is one shift-and-read per pixel.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LookupTable {
    /// Bits per channel (1..=8).
    pub bits: u32,
    /// Labels, index `(r >> s) << 2b | (g >> s) << b | (b >> s)`.
    pub table: Vec<u8>,
}

impl LookupTable {
    /// Builds the table (in parallel over red levels).
    pub fn build(models: &LabelModels, bits: u32) -> Result<Self> {
        if !(1..=8).contains(&bits) {
            return Err(param("bits", format!("{bits}: use 1 to 8 bits per channel")));
        }
        let levels = 1usize << bits;
        let shift = 8 - bits;
        let centre = |i: usize| -> u8 { ((i << shift) + ((1 << shift) >> 1)).min(255) as u8 };
        let table: Vec<u8> = (0..levels)
            .into_par_iter()
            .flat_map_iter(|r| (0..levels).flat_map(move |g| (0..levels).map(move |b| (r, g, b))))
            .map(|(r, g, b)| models.classify([centre(r), centre(g), centre(b)]).0)
            .collect();
        Ok(Self { bits, table })
    }

    /// The label of one pixel.
    #[inline]
    pub fn label(&self, rgb: [u8; 3]) -> u8 {
        let s = 8 - self.bits;
        let b = self.bits;
        let i = ((rgb[0] as usize >> s) << (2 * b)) | ((rgb[1] as usize >> s) << b) | (rgb[2] as usize >> s);
        self.table[i]
    }

    /// Labels packed RGB bytes (3 per pixel) into `out` (one label per pixel).
    pub fn label_into(&self, rgb: &[u8], out: &mut Vec<u8>) {
        out.clear();
        out.extend(rgb.chunks_exact(3).map(|p| self.label([p[0], p[1], p[2]])));
    }
}
