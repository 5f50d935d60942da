//! Summary statistics with confidence intervals.

use serde::{Deserialize, Serialize};

/// Mean of a sample with its 95% confidence interval (Student's t).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MeanCi {
    /// Sample mean.
    pub mean: f64,
    /// Lower end of the 95% interval of the mean.
    pub ci_low: f64,
    /// Upper end.
    pub ci_high: f64,
    /// Sample standard deviation.
    pub std_dev: f64,
    /// Sample size.
    pub n: usize,
}

impl MeanCi {
    /// Summarises `xs` (an empty sample gives NaN fields and `n = 0`).
    pub fn of(xs: &[f64]) -> Self {
        let n = xs.len();
        if n == 0 {
            return MeanCi { mean: f64::NAN, ci_low: f64::NAN, ci_high: f64::NAN, std_dev: f64::NAN, n };
        }
        let mean = xs.iter().sum::<f64>() / n as f64;
        if n == 1 {
            return MeanCi { mean, ci_low: mean, ci_high: mean, std_dev: 0.0, n };
        }
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        let sd = var.sqrt();
        let half = t_quantile_975(n - 1) * sd / (n as f64).sqrt();
        MeanCi { mean, ci_low: mean - half, ci_high: mean + half, std_dev: sd, n }
    }

    /// Half the width of the interval.
    pub fn half_width(&self) -> f64 {
        (self.ci_high - self.ci_low) / 2.0
    }
}

/// The 0.975 quantile of Student's t with `df` degrees of freedom.
pub fn t_quantile_975(df: usize) -> f64 {
    const TABLE: [f64; 30] = [
        12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160, 2.145,
        2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048,
        2.045, 2.042,
    ];
    match df {
        0 => f64::INFINITY,
        1..=30 => TABLE[df - 1],
        // Cornish-Fisher expansion around the normal quantile; within 1e-3 of the exact value for df > 30.
        _ => {
            let z: f64 = 1.959_963_985;
            let d = df as f64;
            z + (z.powi(3) + z) / (4.0 * d) + (5.0 * z.powi(5) + 16.0 * z.powi(3) + 3.0 * z) / (96.0 * d * d)
        }
    }
}

/// The first index of the largest value (0 for an empty slice; a NaN never wins): the choice of an
/// experiment's greedy learner or classifier, shared so that every engine breaks ties alike.
pub fn argmax(v: &[f64]) -> usize {
    (0..v.len())
        .fold(0, |best, i| if v[i] > v[best] || (v[best].is_nan() && !v[i].is_nan()) { i } else { best })
}

/// `exp((v_i - max v) / temperature)`, normalised: a softmax that does not overflow.
pub fn softmax(v: &[f64], temperature: f64) -> Vec<f64> {
    let top = v.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let e: Vec<f64> = v.iter().map(|x| ((x - top) / temperature).exp()).collect();
    let z: f64 = e.iter().sum();
    e.into_iter().map(|x| x / z).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interval_of_a_known_sample() {
        let m = MeanCi::of(&[1.0, 2.0, 3.0, 4.0]);
        assert_eq!(m.mean, 2.5);
        // sd = 1.2910, t(3) = 3.182, half = 3.182 * 1.2910 / 2
        assert!((m.half_width() - 3.182 * 1.290_994_448_7 / 2.0).abs() < 1e-9);
        assert!((t_quantile_975(60) - 2.000).abs() < 2e-3);
        assert!((t_quantile_975(1000) - 1.962).abs() < 1e-3);
    }

    #[test]
    fn argmax_takes_the_first_of_equal_values_and_never_a_nan() {
        assert_eq!(argmax(&[1.0, 3.0, 3.0, 2.0]), 1);
        assert_eq!(argmax(&[f64::NAN, 0.5, 2.0, f64::NAN]), 2);
        assert_eq!(argmax(&[]), 0);
    }

    #[test]
    fn softmax_is_a_distribution_even_for_huge_scores() {
        let p = softmax(&[1000.0, 1000.0 + 2f64.ln()], 1.0);
        assert!((p[0] - 1.0 / 3.0).abs() < 1e-12 && (p[1] - 2.0 / 3.0).abs() < 1e-12, "{p:?}");
        let flat = softmax(&[1.0, 2.0], 1e6);
        assert!((flat[0] - 0.5).abs() < 1e-5);
    }
}
