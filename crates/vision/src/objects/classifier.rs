//! One component's kernel classifier ([`ComponentClassifier`]): χ² kernel ridge, one-vs-rest, the ridge
//! chosen by exact leave-one-out, the kernel system inverted once per ridge, and a softmax temperature
//! fitted on the leave-one-out scores.

use hri_report::softmax;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::{Result, param};

/// χ² distances `Σ (p − q)² / (p + q)` between every row of `a` and every row of `b`.
pub(super) fn chi2_distances(a: &[Vec<f64>], b: &[Vec<f64>]) -> Vec<Vec<f64>> {
    a.par_iter()
        .map(|x| {
            b.iter()
                .map(|y| {
                    x.iter()
                        .zip(y)
                        .map(|(p, q)| if p + q > 0.0 { (p - q).powi(2) / (p + q) } else { 0.0 })
                        .sum()
                })
                .collect()
        })
        .collect()
}

/// Inverse of a symmetric positive-definite matrix by Cholesky (n is the number of training images; the
/// classifier needs the whole inverse for the exact leave-one-out residuals).
pub(super) fn spd_inverse(m: &[Vec<f64>]) -> Option<Vec<Vec<f64>>> {
    let n = m.len();
    let mut l = vec![vec![0.0; n]; n];
    for i in 0..n {
        for j in 0..=i {
            let s: f64 = (0..j).map(|k| l[i][k] * l[j][k]).sum();
            if i == j {
                let d = m[i][i] - s;
                if d <= 0.0 {
                    return None;
                }
                l[i][i] = d.sqrt();
            } else {
                l[i][j] = (m[i][j] - s) / l[j][j];
            }
        }
    }
    // L⁻¹ column by column, then A⁻¹ = L⁻ᵀ L⁻¹.
    let mut li = vec![vec![0.0; n]; n];
    for c in 0..n {
        for i in c..n {
            let s: f64 = (c..i).map(|k| l[i][k] * li[k][c]).sum();
            li[i][c] = if i == c { 1.0 / l[i][i] } else { -s / l[i][i] };
        }
    }
    let inv: Vec<Vec<f64>> = (0..n)
        .into_par_iter()
        .map(|i| (0..n).map(|j| (i.max(j)..n).map(|k| li[k][i] * li[k][j]).sum()).collect())
        .collect();
    Some(inv)
}

/// One component's classifier: kernel ridge regression onto ±1 per sub-category (one-vs-rest), each
/// category's probability the sum of its sub-categories'.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ComponentClassifier {
    pub(super) train: Vec<Vec<f64>>,
    /// The training images' sub-categories (kept so that [`ObjectModels::revise`] can refit with new
    /// images; empty in models written before it existed).
    #[serde(default)]
    pub(super) labels: Vec<usize>,
    /// The category of each sub-category (each column of `alpha`); empty: one sub-category per category,
    /// as in models written before sub-categories existed.
    #[serde(default)]
    pub(super) groups: Vec<usize>,
    pub(super) gamma: f64,
    pub(super) alpha: Vec<Vec<f64>>,
    /// The chosen ridge.
    pub ridge: f64,
    /// The softmax temperature fitted on the leave-one-out scores.
    pub temperature: f64,
    /// Leave-one-out accuracy on the training images (categories).
    pub loo_accuracy: f64,
    /// Leave-one-out category probabilities of the training images (for learning the merge's weights).
    pub loo_probabilities: Vec<Vec<f64>>,
}

/// Sub-category probabilities summed into category probabilities.
pub(super) fn grouped(p: Vec<f64>, groups: &[usize], classes: usize) -> Vec<f64> {
    if groups.is_empty() {
        return p;
    }
    let mut out = vec![0.0; classes];
    for (v, &g) in p.into_iter().zip(groups) {
        out[g] += v;
    }
    out
}

/// The kernel system of one component's training images, inverted once per ridge, so that different
/// targets (sub-category splits) are cheap to try: the leave-one-out residual of image i is α_i / inv_ii.
pub(super) struct Gram {
    pub(super) gamma: f64,
    pub(super) inverses: Vec<(f64, Vec<Vec<f64>>)>,
}

/// A kernel ridge solution for one set of targets.
pub(super) struct Solved {
    pub(super) loo_accuracy: f64,
    pub(super) ridge: f64,
    pub(super) alpha: Vec<Vec<f64>>,
    pub(super) temperature: f64,
    /// Leave-one-out category probabilities.
    pub(super) loo: Vec<Vec<f64>>,
    /// Their log-likelihood of the true categories.
    pub(super) log_likelihood: f64,
}

impl Gram {
    pub(super) fn new(x: &[Vec<f64>], ridges: &[f64]) -> Self {
        let n = x.len();
        // The kernel exp(−γ χ²) with γ = 1 / the mean χ² distance between training images.
        let dist = chi2_distances(x, x);
        let mean = dist.iter().flatten().sum::<f64>() / (n * n).max(1) as f64;
        let gamma = 1.0 / mean.max(1e-12);
        let d: Vec<Vec<f64>> =
            dist.into_iter().map(|r| r.into_iter().map(|v| (-gamma * v).exp()).collect()).collect();
        let inverses = ridges
            .iter()
            .filter_map(|&ridge| {
                let mut m = d.clone();
                for (i, row) in m.iter_mut().enumerate() {
                    row[i] += ridge;
                }
                spd_inverse(&m).map(|inv| (ridge, inv))
            })
            .collect();
        Gram { gamma, inverses }
    }

    /// Solves for sub-category targets `y` (column indices), `groups` mapping columns to categories (empty:
    /// columns are categories): the ridge with the best leave-one-out category accuracy, then the
    /// temperature with the best leave-one-out log-likelihood.
    pub(super) fn solve(&self, y: &[usize], groups: &[usize], classes: usize) -> Option<Solved> {
        let n = y.len();
        let columns = if groups.is_empty() { classes } else { groups.len() };
        let class_of = |col: usize| if groups.is_empty() { col } else { groups[col] };
        let targets: Vec<Vec<f64>> =
            (0..n).map(|i| (0..columns).map(|c| if y[i] == c { 1.0 } else { -1.0 }).collect()).collect();
        // (leave-one-out accuracy, ridge, α, leave-one-out scores) of the best ridge so far.
        type Fit = (f64, f64, Vec<Vec<f64>>, Vec<Vec<f64>>);
        let mut best: Option<Fit> = None;
        for (ridge, inv) in &self.inverses {
            let alpha: Vec<Vec<f64>> = (0..n)
                .into_par_iter()
                .map(|i| (0..columns).map(|c| (0..n).map(|k| inv[i][k] * targets[k][c]).sum()).collect())
                .collect();
            let loo: Vec<Vec<f64>> = (0..n)
                .map(|i| (0..columns).map(|c| targets[i][c] - alpha[i][c] / inv[i][i]).collect())
                .collect();
            let acc = (0..n)
                .filter(|&i| {
                    (0..columns).max_by(|&a, &b| loo[i][a].total_cmp(&loo[i][b])).map(class_of)
                        == Some(class_of(y[i]))
                })
                .count() as f64
                / n as f64;
            if best.as_ref().is_none_or(|b| acc > b.0) {
                best = Some((acc, *ridge, alpha, loo));
            }
        }
        let (loo_accuracy, ridge, alpha, scores) = best?;
        let probs = |t: f64| -> Vec<Vec<f64>> {
            scores.iter().map(|s| grouped(softmax(s, t), groups, classes)).collect()
        };
        let ll = |p: &[Vec<f64>]| (0..n).map(|i| p[i][class_of(y[i])].max(1e-12).ln()).sum::<f64>();
        // Temperature: maximise the leave-one-out log-likelihood over a grid.
        let (temperature, loo, log_likelihood) = [0.05, 0.1, 0.2, 0.3, 0.5, 0.8, 1.2, 2.0]
            .into_iter()
            .map(|t| {
                let p = probs(t);
                let l = ll(&p);
                (t, p, l)
            })
            .max_by(|a, b| a.2.total_cmp(&b.2))?;
        Some(Solved { loo_accuracy, ridge, alpha, temperature, loo, log_likelihood })
    }
}

impl ComponentClassifier {
    /// Fits on `x` with class indices `y` of `classes` classes (one sub-category per class).
    pub fn fit(x: &[Vec<f64>], y: &[usize], classes: usize, ridges: &[f64]) -> Result<Self> {
        Self::fit_grouped(x, y, &[], classes, ridges)
    }

    /// Fits on `x` with sub-category indices `y`; `groups[s]` is sub-category s's class (empty: the
    /// sub-categories are the classes).
    pub fn fit_grouped(
        x: &[Vec<f64>],
        y: &[usize],
        groups: &[usize],
        classes: usize,
        ridges: &[f64],
    ) -> Result<Self> {
        Self::fit_with(x, Gram::new(x, ridges), y, groups, classes)
    }

    /// [`ComponentClassifier::fit_grouped`] with the kernel system of `x` already inverted.
    pub(super) fn fit_with(
        x: &[Vec<f64>],
        gram: Gram,
        y: &[usize],
        groups: &[usize],
        classes: usize,
    ) -> Result<Self> {
        let columns = if groups.is_empty() { classes } else { groups.len() };
        if x.len() != y.len() || y.iter().any(|&s| s >= columns) || groups.iter().any(|&g| g >= classes) {
            return Err(param(
                "y",
                format!("{} labels for {} images, {columns} sub-categories", y.len(), x.len()),
            ));
        }
        let s = gram
            .solve(y, groups, classes)
            .ok_or_else(|| param("ridges", "no ridge gave a positive-definite system"))?;
        Ok(ComponentClassifier {
            train: x.to_vec(),
            labels: y.to_vec(),
            groups: groups.to_vec(),
            gamma: gram.gamma,
            alpha: s.alpha,
            ridge: s.ridge,
            temperature: s.temperature,
            loo_accuracy: s.loo_accuracy,
            loo_probabilities: s.loo,
        })
    }

    /// Its number of categories.
    pub(super) fn classes(&self) -> usize {
        if self.groups.is_empty() {
            self.alpha.first().map_or(0, Vec::len)
        } else {
            self.groups.iter().max().map_or(0, |g| g + 1)
        }
    }

    /// Category probabilities for each of `x`.
    pub fn probabilities(&self, x: &[Vec<f64>]) -> Vec<Vec<f64>> {
        let k: Vec<Vec<f64>> = chi2_distances(x, &self.train)
            .into_iter()
            .map(|r| r.into_iter().map(|v| (-self.gamma * v).exp()).collect())
            .collect();
        let columns = self.alpha.first().map_or(0, Vec::len);
        let classes = self.classes();
        k.iter()
            .map(|row| {
                let s: Vec<f64> = (0..columns)
                    .map(|c| row.iter().zip(&self.alpha).map(|(kv, a)| kv * a[c]).sum())
                    .collect();
                grouped(softmax(&s, self.temperature), &self.groups, classes)
            })
            .collect()
    }
}
