//! Illuminations: what the robot knows about a light ([`Illumination`]: its colour models, the chromaticity
//! distribution of frames under it, and how far sub-views of such a frame fall from it), judging a new frame
//! against the known lights ([`IlluminationSet::judge`]: the same light, another known one, or a new one), and
//! adapting the colour models to a new light from the pixels of objects it still recognises ([`adapt`]).

use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

use crate::colour::{ColourSpace, linear_to_srgb, srgb_to_linear};
use crate::data::Frame;
use crate::error::{Result, param};
use crate::histogram::{Distance, Histogram};
use crate::model::{LabelModels, ModelKind, Selection};

/// Parameters of the change detector.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DetectorParams {
    /// Bins along r and g of the chromaticity histogram (brightness is not binned: the light's colour, not
    /// its strength, tells one light from another at a glance).
    pub bins: usize,
    /// Pseudo-count per bin.
    pub pseudo: f64,
    /// The distance.
    pub distance: Distance,
    /// Sub-views drawn from the frame to learn the distances expected under the same light.
    pub views: usize,
    /// Each sub-view covers this fraction of the frame's width and height.
    pub view_fraction: f64,
    /// A distance is expected when below `mean + sigmas · sd` of the sub-views' distances.
    pub sigmas: f64,
    /// Seed of the sub-views.
    pub seed: u64,
}

impl Default for DetectorParams {
    fn default() -> Self {
        DetectorParams {
            bins: 32,
            pseudo: 0.5,
            distance: Distance::SymmetricKl,
            views: 40,
            // Chosen on the MLS development tiles (0.6: 10/12 judged as expected, 0.7: 12/12, 0.8: 11/12).
            view_fraction: 0.7,
            sigmas: 3.0,
            seed: 0,
        }
    }
}

impl DetectorParams {
    /// Checks the fields; the error names the bad one.
    pub fn check(&self) -> Result<()> {
        if !(2..=256).contains(&self.bins) {
            return Err(param("bins", format!("{}: use 2 to 256", self.bins)));
        }
        if self.views < 3 {
            return Err(param("views", "use at least 3 sub-views"));
        }
        if !(self.view_fraction > 0.0 && self.view_fraction < 1.0) {
            return Err(param("view_fraction", format!("{} must be in (0, 1)", self.view_fraction)));
        }
        if !(self.sigmas > 0.0 && self.sigmas.is_finite()) {
            return Err(param("sigmas", format!("{} must be positive", self.sigmas)));
        }
        if !(self.pseudo > 0.0 && self.pseudo.is_finite()) {
            return Err(param("pseudo", format!("{} must be positive", self.pseudo)));
        }
        Ok(())
    }

    /// The chromaticity histogram of some pixels.
    pub fn histogram(&self, pixels: &[[u8; 3]]) -> Result<Histogram> {
        let pts: Vec<[f64; 3]> = pixels.iter().map(|p| ColourSpace::Chromaticity.convert(*p)).collect();
        Histogram::of(&pts, [self.bins, self.bins, 1], [(0.0, 1.0); 3], self.pseudo)
    }
}

/// A known light.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Illumination {
    /// Its name.
    pub name: String,
    /// Colour models of the objects learned under it (none for a light seen but not learned).
    pub models: Option<LabelModels>,
    /// Training pixels kept per label (a sample), to re-fit the models after a transform.
    pub samples: Vec<(u8, Vec<[u8; 3]>)>,
    /// Chromaticity probabilities of a frame under it.
    pub chromaticity: Vec<f64>,
    /// Distances of sub-views of that frame to it: what "the same light" looks like.
    pub self_distances: Vec<f64>,
    /// Distances up to this are expected under this light.
    pub threshold: f64,
}

impl Illumination {
    /// Learns a light from a frame under it (and, optionally, the colour models and samples of its objects).
    pub fn learn(
        name: &str,
        frame: &Frame,
        models: Option<LabelModels>,
        samples: Vec<(u8, Vec<[u8; 3]>)>,
        params: &DetectorParams,
    ) -> Result<Self> {
        params.check()?;
        let whole = params.histogram(&frame.pixels)?.probabilities();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(params.seed);
        let (w, h) = (
            ((frame.width as f64 * params.view_fraction) as usize).max(1),
            ((frame.height as f64 * params.view_fraction) as usize).max(1),
        );
        let mut self_distances = Vec::with_capacity(params.views);
        for _ in 0..params.views {
            let x0 = rng.random_range(0..=frame.width - w);
            let y0 = rng.random_range(0..=frame.height - h);
            let view = params.histogram(&frame.window(x0, y0, w, h))?.probabilities();
            self_distances.push(params.distance.between(&whole, &view));
        }
        let n = self_distances.len() as f64;
        let mean = self_distances.iter().sum::<f64>() / n;
        let sd = (self_distances.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
        Ok(Self {
            name: name.to_string(),
            models,
            samples,
            chromaticity: whole,
            self_distances,
            threshold: mean + params.sigmas * sd,
        })
    }
}

/// What a frame's light is judged to be.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "judgement")]
pub enum Judgement {
    /// A known light (`index` into the set), at `distance` (below its threshold).
    Known {
        /// Which light.
        index: usize,
        /// The distance to it.
        distance: f64,
    },
    /// No known light explains the frame; `nearest` is the closest one.
    New {
        /// The closest known light.
        nearest: usize,
        /// The distance to it.
        distance: f64,
    },
}

/// The lights the robot knows.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct IlluminationSet {
    /// The lights.
    pub lights: Vec<Illumination>,
    /// The detector's parameters.
    pub params: DetectorParams,
}

impl IlluminationSet {
    /// An empty set.
    pub fn new(params: DetectorParams) -> Result<Self> {
        params.check()?;
        Ok(Self { lights: Vec::new(), params })
    }

    /// Every light's distance to the frame.
    pub fn distances(&self, frame: &Frame) -> Result<Vec<f64>> {
        let p = self.params.histogram(&frame.pixels)?.probabilities();
        Ok(self.lights.iter().map(|l| self.params.distance.between(&l.chromaticity, &p)).collect())
    }

    /// Judges a frame: the known light whose expected distances cover it best (smallest distance / threshold
    /// below 1), or new. An empty set calls every frame new.
    pub fn judge(&self, frame: &Frame) -> Result<Judgement> {
        let d = self.distances(frame)?;
        let ratio = |i: usize| d[i] / self.lights[i].threshold.max(1e-12);
        let Some(best) = (0..d.len()).min_by(|&a, &b| ratio(a).total_cmp(&ratio(b))) else {
            return Ok(Judgement::New { nearest: 0, distance: f64::INFINITY });
        };
        Ok(if ratio(best) <= 1.0 {
            Judgement::Known { index: best, distance: d[best] }
        } else {
            let nearest = (0..d.len()).min_by(|&a, &b| d[a].total_cmp(&d[b])).unwrap_or(best);
            Judgement::New { nearest, distance: d[nearest] }
        })
    }
}

/// How colour models are carried to a new light.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Adaptation {
    /// Keep the stored models.
    None,
    /// Per-channel (von Kries) gains on the sRGB values, fitted to the known objects, then refit.
    ChannelGain,
    /// A 3x3 linear map with offset in linear RGB, fitted to the known objects and shrunk towards the
    /// per-channel gains, then refit.
    Linear,
    /// The map chosen by leave-one-object-out cross-validation on the known objects among the per-channel
    /// gains and linear maps of several shrinkages ([`ColourMap::fit_cv`]), then refit.
    CrossValidated,
    /// [`Adaptation::CrossValidated`], then EM on the new frame's unlabelled pixels with the mapped models as
    /// the prior.
    CrossValidatedEm,
    /// The targets found again as regions of the new frame, one region each, and their models refitted
    /// there ([`crate::matching`]). It needs the frame itself: call [`crate::adapt_by_matching`].
    MatchedRegions,
}

impl Adaptation {
    /// Every method.
    pub const ALL: [Adaptation; 6] = [
        Adaptation::None,
        Adaptation::ChannelGain,
        Adaptation::Linear,
        Adaptation::CrossValidated,
        Adaptation::CrossValidatedEm,
        Adaptation::MatchedRegions,
    ];

    /// The name used in tables.
    pub fn name(self) -> &'static str {
        match self {
            Adaptation::None => "none",
            Adaptation::ChannelGain => "channel_gain",
            Adaptation::Linear => "linear",
            Adaptation::CrossValidated => "cross_validated",
            Adaptation::CrossValidatedEm => "cross_validated_em",
            Adaptation::MatchedRegions => "matched_regions",
        }
    }
}

/// Parameters of [`adapt`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AdaptParams {
    /// The method.
    pub method: Adaptation,
    /// Shrinkage of the linear map towards the per-channel gains, relative to the known objects' squared
    /// colour norms.
    pub ridge: f64,
    /// EM iterations on the new frame.
    pub em_iterations: usize,
    /// Weight of the mapped model in the EM update, in pixels.
    pub prior_pixels: f64,
    /// The model kind refitted after the map.
    pub kind: ModelKind,
}

impl Default for AdaptParams {
    fn default() -> Self {
        AdaptParams {
            method: Adaptation::CrossValidatedEm,
            ridge: 0.05,
            em_iterations: 10,
            prior_pixels: 300.0,
            kind: ModelKind::Gmm { k: 1 },
        }
    }
}

/// A channel at or above this is clipped by the camera: it says only "at least this bright".
const SATURATED: u8 = 250;

/// The mean of `f` over the pixels of an object with no clipped channel (all pixels when every one is
/// clipped somewhere).
pub(crate) fn mean_of(pixels: &[[u8; 3]], f: impl Fn(u8) -> f64) -> [f64; 3] {
    let unclipped: Vec<&[u8; 3]> = pixels.iter().filter(|p| p.iter().all(|&c| c < SATURATED)).collect();
    let use_all = unclipped.is_empty();
    let mut m = [0.0; 3];
    let mut n = 0usize;
    for p in pixels.iter().filter(|p| use_all || p.iter().all(|&c| c < SATURATED)) {
        n += 1;
        for c in 0..3 {
            m[c] += f(p[c]);
        }
    }
    m.map(|v| v / n.max(1) as f64)
}

/// Solves the 4x4 system `A x = b` by Gaussian elimination with partial pivoting.
fn solve4(mut a: [[f64; 4]; 4], mut b: [f64; 4]) -> Option<[f64; 4]> {
    for col in 0..4 {
        let piv = (col..4).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[piv][col].abs() < 1e-15 {
            return None;
        }
        a.swap(col, piv);
        b.swap(col, piv);
        for r in col + 1..4 {
            let f = a[r][col] / a[col][col];
            for c in col..4 {
                a[r][c] -= f * a[col][c];
            }
            b[r] -= f * b[col];
        }
    }
    let mut x = [0.0; 4];
    for r in (0..4).rev() {
        x[r] = (b[r] - (r + 1..4).map(|c| a[r][c] * x[c]).sum::<f64>()) / a[r][r];
    }
    Some(x)
}

/// A colour map: `out = A in + b` on linear RGB, or per-channel gains on sRGB.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum ColourMap {
    /// Per-channel gains on sRGB values.
    Gain([f64; 3]),
    /// A linear map with offset on linear RGB.
    Linear {
        /// The matrix.
        a: [[f64; 3]; 3],
        /// The offset.
        b: [f64; 3],
    },
}

impl ColourMap {
    /// Maps one pixel.
    pub fn apply(&self, p: [u8; 3]) -> [u8; 3] {
        let to_u8 = |v: f64| (v * 255.0).round().clamp(0.0, 255.0) as u8;
        match self {
            ColourMap::Gain(g) => [0, 1, 2].map(|c| to_u8(f64::from(p[c]) / 255.0 * g[c])),
            ColourMap::Linear { a, b } => {
                let x = p.map(|c| srgb_to_linear(f64::from(c) / 255.0));
                [0, 1, 2].map(|r| to_u8(linear_to_srgb(b[r] + (0..3).map(|k| a[r][k] * x[k]).sum::<f64>())))
            }
        }
    }

    /// Fits per-channel gains (least squares through the origin on sRGB label means).
    pub fn fit_gain(old: &[Vec<[u8; 3]>], new: &[Vec<[u8; 3]>]) -> ColourMap {
        ColourMap::Gain(Self::fit_gains(old, new))
    }

    /// The gains of [`ColourMap::fit_gain`] themselves (1 for a channel no object shows).
    pub fn fit_gains(old: &[Vec<[u8; 3]>], new: &[Vec<[u8; 3]>]) -> [f64; 3] {
        let srgb = |c: u8| f64::from(c) / 255.0;
        let (mut num, mut den) = ([0.0; 3], [0.0; 3]);
        for (o, n) in old.iter().zip(new) {
            let (mo, mn) = (mean_of(o, srgb), mean_of(n, srgb));
            for c in 0..3 {
                num[c] += mo[c] * mn[c];
                den[c] += mo[c] * mo[c];
            }
        }
        [0, 1, 2].map(|c| if den[c] > 0.0 { num[c] / den[c] } else { 1.0 })
    }

    /// Fits `A x + b` on linear-RGB label means, each row shrunk towards the per-channel gain (ridge).
    pub fn fit_linear(old: &[Vec<[u8; 3]>], new: &[Vec<[u8; 3]>], ridge: f64) -> Option<ColourMap> {
        let lin = |c: u8| srgb_to_linear(f64::from(c) / 255.0);
        let xs: Vec<[f64; 3]> = old.iter().map(|o| mean_of(o, lin)).collect();
        let ys: Vec<[f64; 3]> = new.iter().map(|n| mean_of(n, lin)).collect();
        let scale: f64 =
            xs.iter().map(|x| x.iter().map(|v| v * v).sum::<f64>()).sum::<f64>() / xs.len().max(1) as f64;
        let lambda = ridge * scale * xs.len() as f64;
        let mut a = [[0.0; 3]; 3];
        let mut b = [0.0; 3];
        for r in 0..3 {
            // Per-channel gain through the origin: the shrinkage target.
            let g = xs.iter().zip(&ys).map(|(x, y)| x[r] * y[r]).sum::<f64>()
                / xs.iter().map(|x| x[r] * x[r]).sum::<f64>().max(1e-12);
            let mut m = [[0.0; 4]; 4];
            let mut v = [0.0; 4];
            for (x, y) in xs.iter().zip(&ys) {
                let z = [x[0], x[1], x[2], 1.0];
                for i in 0..4 {
                    for j in 0..4 {
                        m[i][j] += z[i] * z[j];
                    }
                    v[i] += z[i] * y[r];
                }
            }
            for i in 0..4 {
                let target = if i == r { g } else { 0.0 };
                m[i][i] += lambda;
                v[i] += lambda * target;
            }
            let sol = solve4(m, v)?;
            a[r] = [sol[0], sol[1], sol[2]];
            b[r] = sol[3];
        }
        Some(ColourMap::Linear { a, b })
    }
}

impl ColourMap {
    /// The shrinkages [`ColourMap::fit_cv`] tries for the linear map.
    pub const RIDGES: [f64; 6] = [0.003, 0.01, 0.03, 0.1, 0.3, 1.0];

    /// Chooses among the per-channel gains and the linear maps of [`ColourMap::RIDGES`] by leave-one-object-out
    /// cross-validation: each candidate is fitted without one known object and scored by how far it puts
    /// that object's mean colour from where it is seen (squared distance in chromaticity coordinates);
    /// the best candidate is refitted on all objects. Returns the map and each candidate's mean error
    /// (`ridge` None for the gains).
    pub fn fit_cv(old: &[Vec<[u8; 3]>], new: &[Vec<[u8; 3]>]) -> (ColourMap, Vec<(Option<f64>, f64)>) {
        let n = old.len();
        let chroma = |p: [f64; 3]| {
            let px = p.map(|v| (v * 255.0).round().clamp(0.0, 255.0) as u8);
            ColourSpace::Chromaticity.convert(px)
        };
        let seen: Vec<[f64; 3]> =
            new.iter().map(|px| chroma(mean_of(px, |c| f64::from(c) / 255.0))).collect();
        let candidates: Vec<Option<f64>> =
            std::iter::once(None).chain(Self::RIDGES.iter().map(|r| Some(*r))).collect();
        let fit = |ridge: Option<f64>, old: &[Vec<[u8; 3]>], new: &[Vec<[u8; 3]>]| match ridge {
            None => Some(ColourMap::fit_gain(old, new)),
            Some(r) => ColourMap::fit_linear(old, new, r),
        };
        let mut errors = Vec::new();
        for &ridge in &candidates {
            let mut err = 0.0;
            let mut ok = n >= 3;
            for out in 0..n {
                let keep = |v: &[Vec<[u8; 3]>]| -> Vec<Vec<[u8; 3]>> {
                    v.iter().enumerate().filter(|(i, _)| *i != out).map(|(_, x)| x.clone()).collect()
                };
                let Some(map) = fit(ridge, &keep(old), &keep(new)) else {
                    ok = false;
                    break;
                };
                let mapped: Vec<[u8; 3]> = old[out].iter().map(|p| map.apply(*p)).collect();
                let predicted = chroma(mean_of(&mapped, |c| f64::from(c) / 255.0));
                err += (0..3).map(|k| (predicted[k] - seen[out][k]).powi(2)).sum::<f64>();
            }
            errors.push((ridge, if ok { err / n as f64 } else { f64::INFINITY }));
        }
        let best = errors.iter().min_by(|a, b| a.1.total_cmp(&b.1)).and_then(|e| e.0);
        let map = fit(best, old, new).unwrap_or_else(|| ColourMap::fit_gain(old, new));
        (map, errors)
    }
}

/// Carries `stored`'s colour models to a new light. `known` are the pixels of the objects still recognised
/// in the new frame, as `(label, pixels)` (the same labels must be in `stored.samples`); `unlabelled` are other
/// pixels of the new frame (used by EM only); `targets` are the labels whose models are wanted.
pub fn adapt(
    stored: &Illumination,
    known: &[(u8, Vec<[u8; 3]>)],
    unlabelled: &[[u8; 3]],
    targets: &[u8],
    space: ColourSpace,
    params: &AdaptParams,
) -> Result<LabelModels> {
    let sample = |l: u8| stored.samples.iter().find(|s| s.0 == l).map(|s| s.1.clone());
    let target_samples: Vec<(u8, Vec<[u8; 3]>)> = targets
        .iter()
        .map(|&l| {
            sample(l)
                .map(|s| (l, s))
                .ok_or_else(|| param("targets", format!("label {l} has no stored pixels")))
        })
        .collect::<Result<_>>()?;
    type Pixels = Vec<Vec<[u8; 3]>>;
    let (old, new): (Pixels, Pixels) = known
        .iter()
        .filter(|(_, px)| !px.is_empty())
        .filter_map(|(l, px)| sample(*l).map(|o| (o, px.clone())))
        .unzip();
    if params.method != Adaptation::None && old.len() < 2 {
        return Err(param("known", "at least two known objects must be seen in the new frame to adapt"));
    }
    let map = match params.method {
        Adaptation::MatchedRegions => {
            return Err(param(
                "method",
                "matched_regions works on the new frame itself, not on pixel lists: call adapt_by_matching",
            ));
        }
        Adaptation::None => None,
        Adaptation::ChannelGain => Some(ColourMap::fit_gain(&old, &new)),
        Adaptation::Linear => Some(
            ColourMap::fit_linear(&old, &new, params.ridge)
                .ok_or_else(|| param("known", "the known objects' colours do not determine a colour map"))?,
        ),
        Adaptation::CrossValidated | Adaptation::CrossValidatedEm => Some(ColourMap::fit_cv(&old, &new).0),
    };
    let mapped: Vec<(u8, Vec<[u8; 3]>)> = match &map {
        None => target_samples,
        Some(m) => target_samples
            .into_iter()
            .map(|(l, px)| (l, px.into_iter().map(|p| m.apply(p)).collect()))
            .collect(),
    };
    let models = LabelModels::fit(space, &mapped, &Selection::Fixed(params.kind))?;
    let em = params.method == Adaptation::CrossValidatedEm;
    if em && params.em_iterations > 0 && !unlabelled.is_empty() {
        return refine_em(&models, unlabelled, params);
    }
    Ok(models)
}

/// EM over the new frame's unlabelled pixels: each target label is a Gaussian (its mapped model as a prior
/// worth `prior_pixels` pixels), plus one broad background Gaussian over all those pixels that absorbs what is
/// none of them.
fn refine_em(models: &LabelModels, pixels: &[[u8; 3]], params: &AdaptParams) -> Result<LabelModels> {
    use crate::gmm::{Gaussian, Gmm, log_sum_exp};
    use crate::model::ColourModel;
    let space = models.space;
    let pts: Vec<[f64; 3]> = pixels.iter().map(|p| space.convert(*p)).collect();
    let mut comps: Vec<Gaussian> = Vec::new();
    for m in &models.models {
        match m {
            ColourModel::Gmm(g) if g.components.len() == 1 => comps.push(g.components[0].clone()),
            _ => return Ok(models.clone()),
        }
    }
    let prior: Vec<Gaussian> = comps.clone();
    let background = {
        let g = Gmm::fit(&pts, &crate::gmm::GmmParams::default())?;
        g.components[0].clone()
    };
    let k = comps.len();
    let mut weights = vec![1.0 / (k + 1) as f64; k + 1];
    for _ in 0..params.em_iterations {
        let mut sums = vec![(0.0, [0.0; 3], [[0.0; 3]; 3]); k + 1];
        let mut lp = vec![0.0; k + 1];
        for p in &pts {
            for c in 0..k {
                lp[c] = weights[c].ln() + comps[c].log_pdf(p);
            }
            lp[k] = weights[k].ln() + background.log_pdf(p);
            let z = log_sum_exp(&lp);
            for c in 0..=k {
                let r = (lp[c] - z).exp();
                if r < 1e-9 {
                    continue;
                }
                sums[c].0 += r;
                for i in 0..3 {
                    sums[c].1[i] += r * p[i];
                    for j in 0..3 {
                        sums[c].2[i][j] += r * p[i] * p[j];
                    }
                }
            }
        }
        let total: f64 = sums.iter().map(|s| s.0).sum();
        for c in 0..k {
            let (n, s1, s2) = sums[c];
            let tau = params.prior_pixels;
            let pm = prior[c].mean;
            let mean: [f64; 3] = [0, 1, 2].map(|i| (s1[i] + tau * pm[i]) / (n + tau));
            let mut cov = [[0.0; 3]; 3];
            for i in 0..3 {
                for j in 0..3 {
                    // MAP-style blend of the scatter about the new mean with the prior covariance.
                    let scatter = s2[i][j] - mean[i] * s1[j] - s1[i] * mean[j] + n * mean[i] * mean[j];
                    let prior_part = tau * (prior[c].cov[i][j] + (pm[i] - mean[i]) * (pm[j] - mean[j]));
                    cov[i][j] = (scatter + prior_part) / (n + tau);
                }
                cov[i][i] += 1e-6;
            }
            if let Some(g) = Gaussian::new(mean, cov) {
                comps[c] = g;
            }
        }
        for c in 0..=k {
            weights[c] = ((sums[c].0 + 1.0) / (total + (k + 1) as f64)).max(1e-9);
        }
    }
    Ok(LabelModels {
        space,
        labels: models.labels.clone(),
        models: comps
            .into_iter()
            .map(|g| ColourModel::Gmm(Gmm { weights: vec![1.0], components: vec![g] }))
            .collect(),
        choices: Vec::new(),
    })
}
