//! Gaussian mixtures in a 3-D colour space, fitted by EM with full covariances ([`Gmm::fit`]).
//!
//! The 3x3 algebra (Cholesky factor, inverse, log-determinant) is written out by hand: the matrices are
//! always 3x3, and the fixed-size code needs no allocation per pixel, which matters when a look-up table is
//! built from millions of density evaluations.

use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

use crate::error::{Result, param};

const LN_2PI: f64 = 1.837_877_066_409_345_5;

/// One 3-D Gaussian with its precomputed inverse covariance and log-normaliser.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Gaussian {
    /// Mean.
    pub mean: [f64; 3],
    /// Covariance (symmetric positive definite).
    pub cov: [[f64; 3]; 3],
    inv: [[f64; 3]; 3],
    log_norm: f64,
}

/// The Cholesky factor `L` of a symmetric 3x3 matrix (`A = L Lᵀ`), or `None` when it is not positive definite.
fn cholesky(a: &[[f64; 3]; 3]) -> Option<[[f64; 3]; 3]> {
    let mut l = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..=i {
            let s: f64 = (0..j).map(|k| l[i][k] * l[j][k]).sum();
            if i == j {
                let d = a[i][i] - s;
                if !(d > 0.0 && d.is_finite()) {
                    return None;
                }
                l[i][j] = d.sqrt();
            } else {
                l[i][j] = (a[i][j] - s) / l[j][j];
            }
        }
    }
    Some(l)
}

impl Gaussian {
    /// A Gaussian; `None` when `cov` is not symmetric positive definite.
    pub fn new(mean: [f64; 3], cov: [[f64; 3]; 3]) -> Option<Self> {
        let l = cholesky(&cov)?;
        let log_det = 2.0 * (0..3).map(|i| l[i][i].ln()).sum::<f64>();
        // Inverse of L (lower triangular), then A⁻¹ = L⁻ᵀ L⁻¹.
        let mut li = [[0.0; 3]; 3];
        for i in 0..3 {
            li[i][i] = 1.0 / l[i][i];
            for j in 0..i {
                let s: f64 = (j..i).map(|k| l[i][k] * li[k][j]).sum();
                li[i][j] = -s / l[i][i];
            }
        }
        let mut inv = [[0.0; 3]; 3];
        for (i, row) in inv.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = (0..3).map(|k| li[k][i] * li[k][j]).sum();
            }
        }
        Some(Self { mean, cov, inv, log_norm: -0.5 * (3.0 * LN_2PI + log_det) })
    }

    /// `ln N(x; mean, cov)`.
    pub fn log_pdf(&self, x: &[f64; 3]) -> f64 {
        let d = [x[0] - self.mean[0], x[1] - self.mean[1], x[2] - self.mean[2]];
        let mut q = 0.0;
        for i in 0..3 {
            for j in 0..3 {
                q += d[i] * self.inv[i][j] * d[j];
            }
        }
        self.log_norm - 0.5 * q
    }

    /// Squared Mahalanobis distance of `x` from the mean.
    pub fn mahalanobis2(&self, x: &[f64; 3]) -> f64 {
        2.0 * (self.log_norm - self.log_pdf(x))
    }
}

/// Parameters of the EM fit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GmmParams {
    /// Components.
    pub k: usize,
    /// EM iterations at most.
    pub max_iter: usize,
    /// Stop when the mean log-likelihood improves by less than this.
    pub tol: f64,
    /// Added to each covariance's diagonal (scikit-learn's `reg_covar`).
    pub reg_covar: f64,
    /// Seed of the k-means++ initialisation.
    pub seed: u64,
}

impl Default for GmmParams {
    fn default() -> Self {
        GmmParams { k: 1, max_iter: 100, tol: 1e-3, reg_covar: 1e-6, seed: 0 }
    }
}

impl GmmParams {
    /// Checks the fields; the error names the bad one.
    pub fn check(&self) -> Result<()> {
        if !(1..=16).contains(&self.k) {
            return Err(param("k", format!("{}: use 1 to 16 components", self.k)));
        }
        if self.max_iter == 0 {
            return Err(param("max_iter", "must be at least 1"));
        }
        if !(self.tol > 0.0 && self.tol.is_finite()) {
            return Err(param("tol", format!("{} must be positive", self.tol)));
        }
        if !(self.reg_covar > 0.0 && self.reg_covar.is_finite()) {
            return Err(param("reg_covar", format!("{} must be positive", self.reg_covar)));
        }
        Ok(())
    }
}

/// A Gaussian mixture.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Gmm {
    /// Mixing weights (sum 1).
    pub weights: Vec<f64>,
    /// Components.
    pub components: Vec<Gaussian>,
}

/// `ln Σ exp(v)`, stable.
pub fn log_sum_exp(v: &[f64]) -> f64 {
    let top = v.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    if top == f64::NEG_INFINITY {
        return top;
    }
    top + v.iter().map(|x| (x - top).exp()).sum::<f64>().ln()
}

fn weighted_gaussian(points: &[[f64; 3]], resp: &[f64], reg: f64) -> Option<(f64, Gaussian)> {
    let n: f64 = resp.iter().sum();
    if n <= 1e-12 {
        return None;
    }
    let mut mean = [0.0; 3];
    for (p, r) in points.iter().zip(resp) {
        for k in 0..3 {
            mean[k] += r * p[k];
        }
    }
    mean.iter_mut().for_each(|m| *m /= n);
    let mut cov = [[0.0; 3]; 3];
    for (p, r) in points.iter().zip(resp) {
        let d = [p[0] - mean[0], p[1] - mean[1], p[2] - mean[2]];
        for i in 0..3 {
            for j in 0..3 {
                cov[i][j] += r * d[i] * d[j];
            }
        }
    }
    for (i, row) in cov.iter_mut().enumerate() {
        row.iter_mut().for_each(|v| *v /= n);
        row[i] += reg;
    }
    Gaussian::new(mean, cov).map(|g| (n, g))
}

impl Gmm {
    /// Fits a mixture to `points` by EM from a k-means++ start (seeded by `params.seed`).
    pub fn fit(points: &[[f64; 3]], params: &GmmParams) -> Result<Gmm> {
        params.check()?;
        let k = params.k;
        if points.len() < 2 * k {
            return Err(param("points", format!("{} points cannot fit {k} components", points.len())));
        }
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(params.seed);
        // k-means++ seeds.
        let dist2 = |a: &[f64; 3], b: &[f64; 3]| (0..3).map(|i| (a[i] - b[i]).powi(2)).sum::<f64>();
        let mut centres = vec![points[rng.random_range(0..points.len())]];
        while centres.len() < k {
            let d: Vec<f64> = points
                .iter()
                .map(|p| centres.iter().map(|c| dist2(p, c)).fold(f64::INFINITY, f64::min))
                .collect();
            let total: f64 = d.iter().sum();
            let mut u = rng.random::<f64>() * total;
            let mut pick = points.len() - 1;
            for (i, di) in d.iter().enumerate() {
                u -= di;
                if u <= 0.0 {
                    pick = i;
                    break;
                }
            }
            centres.push(points[pick]);
        }
        // Hard assignments to the nearest seed start EM.
        let n = points.len();
        let mut resp = vec![0.0; n * k];
        for (i, p) in points.iter().enumerate() {
            let best =
                (0..k).min_by(|&a, &b| dist2(p, &centres[a]).total_cmp(&dist2(p, &centres[b]))).unwrap_or(0);
            resp[i * k + best] = 1.0;
        }
        let mut gmm = Gmm { weights: vec![], components: vec![] };
        let mut last = f64::NEG_INFINITY;
        for _ in 0..params.max_iter {
            // M-step.
            let mut weights = Vec::with_capacity(k);
            let mut comps = Vec::with_capacity(k);
            for c in 0..k {
                let r: Vec<f64> = (0..n).map(|i| resp[i * k + c]).collect();
                if let Some((nk, g)) = weighted_gaussian(points, &r, params.reg_covar) {
                    weights.push(nk / n as f64);
                    comps.push(g);
                }
            }
            if comps.is_empty() {
                return Err(param("points", "the points are degenerate (no covariance could be fitted)"));
            }
            let z: f64 = weights.iter().sum();
            weights.iter_mut().for_each(|w| *w /= z);
            let kk = comps.len();
            gmm = Gmm { weights, components: comps };
            // E-step.
            let mut ll = 0.0;
            resp = vec![0.0; n * kk];
            let mut lp = vec![0.0; kk];
            for (i, p) in points.iter().enumerate() {
                for (c, (w, g)) in gmm.weights.iter().zip(&gmm.components).enumerate() {
                    lp[c] = w.ln() + g.log_pdf(p);
                }
                let total = log_sum_exp(&lp);
                ll += total;
                for c in 0..kk {
                    resp[i * kk + c] = (lp[c] - total).exp();
                }
            }
            let mean_ll = ll / n as f64;
            if kk != k {
                // A component died; go on with the others.
                return Gmm::refit_from(points, gmm, params);
            }
            if (mean_ll - last).abs() < params.tol {
                break;
            }
            last = mean_ll;
        }
        Ok(gmm)
    }

    fn refit_from(points: &[[f64; 3]], gmm: Gmm, params: &GmmParams) -> Result<Gmm> {
        let reduced = GmmParams { k: gmm.components.len(), ..params.clone() };
        if reduced.k == params.k { Ok(gmm) } else { Gmm::fit(points, &reduced) }
    }

    /// `ln p(x)`.
    pub fn log_pdf(&self, x: &[f64; 3]) -> f64 {
        let mut best = f64::NEG_INFINITY;
        let mut terms = [0.0f64; 16];
        for (c, (w, g)) in self.weights.iter().zip(&self.components).enumerate() {
            terms[c] = w.ln() + g.log_pdf(x);
            best = best.max(terms[c]);
        }
        if best == f64::NEG_INFINITY {
            return best;
        }
        best + terms[..self.components.len()].iter().map(|t| (t - best).exp()).sum::<f64>().ln()
    }

    /// Mean `ln p(x)` over `points`.
    pub fn mean_log_likelihood(&self, points: &[[f64; 3]]) -> f64 {
        points.iter().map(|p| self.log_pdf(p)).sum::<f64>() / points.len().max(1) as f64
    }

    /// Free parameters (for information criteria).
    pub fn parameters(&self) -> usize {
        self.components.len() * 10 - 1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaussian_matches_the_closed_form() {
        let g = Gaussian::new([0.0; 3], [[4.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.25]]).unwrap();
        // det = 1, so ln N(0) = -1.5 ln 2π.
        assert!((g.log_pdf(&[0.0; 3]) + 1.5 * LN_2PI).abs() < 1e-12);
        assert!((g.log_pdf(&[2.0, 0.0, 0.0]) - (g.log_pdf(&[0.0; 3]) - 0.5)).abs() < 1e-12);
        assert!(Gaussian::new([0.0; 3], [[1.0, 2.0, 0.0], [2.0, 1.0, 0.0], [0.0, 0.0, 1.0]]).is_none());
    }

    #[test]
    fn em_recovers_two_clusters() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        let mut pts = Vec::new();
        for i in 0..2000 {
            let c = if i % 4 == 0 { 1.0 } else { 0.0 };
            pts.push([c + 0.05 * (rng.random::<f64>() - 0.5), 0.1 * rng.random::<f64>(), c]);
        }
        let g = Gmm::fit(&pts, &GmmParams { k: 2, ..GmmParams::default() }).unwrap();
        let mut w = g.weights.clone();
        w.sort_by(f64::total_cmp);
        assert!((w[0] - 0.25).abs() < 0.01 && (w[1] - 0.75).abs() < 0.01, "{w:?}");
        assert!(
            g.mean_log_likelihood(&pts)
                > Gmm::fit(&pts, &GmmParams::default()).unwrap().mean_log_likelihood(&pts)
        );
    }
}
