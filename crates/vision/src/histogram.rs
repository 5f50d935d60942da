//! 3-D colour histograms as densities ([`Histogram::log_pdf`]) and the distances between them
//! ([`Distance`]: symmetric Kullback-Leibler, Jensen-Shannon, Bhattacharyya).

use serde::{Deserialize, Serialize};

use crate::colour::ColourSpace;
use crate::error::{Result, param};

/// The box a histogram covers in a colour space.
pub fn space_bounds(space: ColourSpace) -> [(f64, f64); 3] {
    match space {
        ColourSpace::Lab => [(0.0, 1.0), (-1.1, 1.1), (-1.1, 1.1)],
        _ => [(0.0, 1.0); 3],
    }
}

/// A histogram over a box of a colour space, `bins[i]` bins along axis `i`, with a pseudo-count per bin so
/// that its density is never 0.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Histogram {
    /// Bins along each axis.
    pub bins: [usize; 3],
    /// The box.
    pub bounds: [(f64, f64); 3],
    /// Counts, axis 0 fastest.
    pub counts: Vec<f64>,
    /// Total count (without the pseudo-counts).
    pub total: f64,
    /// Added to every bin.
    pub pseudo: f64,
}

impl Histogram {
    /// An empty histogram.
    pub fn new(bins: [usize; 3], bounds: [(f64, f64); 3], pseudo: f64) -> Result<Self> {
        if bins.iter().any(|&b| b == 0 || b > 256) {
            return Err(param("bins", format!("{bins:?}: use 1 to 256 bins per axis")));
        }
        if bounds.iter().any(|(lo, hi)| hi.partial_cmp(lo) != Some(std::cmp::Ordering::Greater)) {
            return Err(param("bounds", format!("{bounds:?}: each axis needs low < high")));
        }
        if !(pseudo > 0.0 && pseudo.is_finite()) {
            return Err(param("pseudo", format!("{pseudo} must be positive")));
        }
        Ok(Self { bins, bounds, counts: vec![0.0; bins[0] * bins[1] * bins[2]], total: 0.0, pseudo })
    }

    /// A histogram of `points`.
    pub fn of(points: &[[f64; 3]], bins: [usize; 3], bounds: [(f64, f64); 3], pseudo: f64) -> Result<Self> {
        let mut h = Self::new(bins, bounds, pseudo)?;
        for p in points {
            h.add(p, 1.0);
        }
        Ok(h)
    }

    /// The bin of `x` (clamped into the box).
    pub fn bin(&self, x: &[f64; 3]) -> usize {
        let mut idx = 0;
        let mut stride = 1;
        for a in 0..3 {
            let (lo, hi) = self.bounds[a];
            let t = ((x[a] - lo) / (hi - lo) * self.bins[a] as f64).floor();
            let i = if t.is_nan() { 0 } else { (t.max(0.0) as usize).min(self.bins[a] - 1) };
            idx += i * stride;
            stride *= self.bins[a];
        }
        idx
    }

    /// Adds `weight` at `x`.
    pub fn add(&mut self, x: &[f64; 3], weight: f64) {
        let b = self.bin(x);
        self.counts[b] += weight;
        self.total += weight;
    }

    fn bin_volume(&self) -> f64 {
        (0..3).map(|a| (self.bounds[a].1 - self.bounds[a].0) / self.bins[a] as f64).product()
    }

    /// The probability of each bin (pseudo-counts included).
    pub fn probabilities(&self) -> Vec<f64> {
        let z = self.total + self.pseudo * self.counts.len() as f64;
        self.counts.iter().map(|c| (c + self.pseudo) / z).collect()
    }

    /// `ln p(x)` of the histogram as a piecewise-constant density.
    pub fn log_pdf(&self, x: &[f64; 3]) -> f64 {
        let z = self.total + self.pseudo * self.counts.len() as f64;
        ((self.counts[self.bin(x)] + self.pseudo) / z / self.bin_volume()).ln()
    }

    /// Mean `ln p(x)` over `points`.
    pub fn mean_log_likelihood(&self, points: &[[f64; 3]]) -> f64 {
        points.iter().map(|p| self.log_pdf(p)).sum::<f64>() / points.len().max(1) as f64
    }

    /// Free parameters (bins − 1).
    pub fn parameters(&self) -> usize {
        self.counts.len() - 1
    }
}

/// A distance between two distributions over the same bins.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Distance {
    /// `KL(p‖q) + KL(q‖p)`.
    #[default]
    SymmetricKl,
    /// `½ KL(p‖m) + ½ KL(q‖m)`, `m = (p + q) / 2`, in nats.
    JensenShannon,
    /// `−ln Σ √(p q)`.
    Bhattacharyya,
}

impl Distance {
    /// The distance between two probability vectors of the same length (strictly positive entries for KL).
    pub fn between(self, p: &[f64], q: &[f64]) -> f64 {
        match self {
            Distance::SymmetricKl => p.iter().zip(q).map(|(a, b)| (a - b) * (a / b).ln()).sum(),
            Distance::JensenShannon => p
                .iter()
                .zip(q)
                .map(|(a, b)| {
                    let m = 0.5 * (a + b);
                    0.5 * (a * (a / m).ln() + b * (b / m).ln())
                })
                .sum(),
            Distance::Bhattacharyya => {
                -p.iter().zip(q).map(|(a, b)| (a * b).sqrt()).sum::<f64>().max(1e-300).ln()
            }
        }
    }

    /// The name used in files.
    pub fn name(self) -> &'static str {
        match self {
            Distance::SymmetricKl => "symmetric_kl",
            Distance::JensenShannon => "jensen_shannon",
            Distance::Bhattacharyya => "bhattacharyya",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn density_integrates_to_one_and_distances_behave() {
        let pts: Vec<[f64; 3]> = (0..1000).map(|i| [f64::from(i % 10) / 10.0, 0.5, 0.2]).collect();
        let h = Histogram::of(&pts, [8, 8, 8], [(0.0, 1.0); 3], 0.5).unwrap();
        let integral: f64 = h.probabilities().iter().sum();
        assert!((integral - 1.0).abs() < 1e-12);
        let p = h.probabilities();
        for d in [Distance::SymmetricKl, Distance::JensenShannon, Distance::Bhattacharyya] {
            assert!(d.between(&p, &p).abs() < 1e-12);
        }
        let other =
            Histogram::of(&[[0.9, 0.9, 0.9]], [8, 8, 8], [(0.0, 1.0); 3], 0.5).unwrap().probabilities();
        for d in [Distance::SymmetricKl, Distance::JensenShannon, Distance::Bhattacharyya] {
            assert!(d.between(&p, &other) > 0.1);
            assert!((d.between(&p, &other) - d.between(&other, &p)).abs() < 1e-12);
        }
        assert!(Histogram::new([0, 1, 1], [(0.0, 1.0); 3], 1.0).is_err());
    }
}
