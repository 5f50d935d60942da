//! Learning a [`PolicyKernel`] from the exact solution of a small region.
//!
//! The exact policy's look values `Q(b, look x)` on the training region (5x5 by default) are fitted by
//! `c(b) + Σ_orbit θ_orbit · (belief mass at x's offsets in that orbit)`: a kernel that is the same at every
//! cell (shift symmetry) and under the square's rotations and reflections (one weight per orbit), with a
//! per-belief constant `c(b)` that does not change the choice. Least squares over beliefs visited by the
//! exact policy (and by random looks, for variety).

use hri_report::argmax;
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

use std::time::Duration;

use hri_nav::OccupancyGrid;

use crate::belief::GridBelief;
use crate::error::{Result, param};
use crate::exact::{ExactScenePolicy, SceneProblem};
use crate::policy::{PolicyKernel, orbit_features, symmetry_orbits};
use crate::scene::SceneMap;
use crate::sensor::SensorModel;

/// How the kernel's orbit weights are fitted to the exact policy.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FitMethod {
    /// Least squares on the centred look values `Q(b, look x)`.
    LeastSquares,
    /// Imitation: maximise the likelihood of the exact policy's choices under a softmax over the kernel's
    /// scores (a convex multinomial logistic regression). It fits the choice, not the value scale.
    Imitation,
}

/// Parameters of the kernel fit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct KernelFitParams {
    /// Kernel half side (2 gives a 5x5 kernel).
    pub radius: usize,
    /// Training beliefs to collect.
    pub beliefs: usize,
    /// Longest training episode.
    pub max_steps: usize,
    /// Probability of a random look instead of the exact policy's, while collecting beliefs.
    pub explore: f64,
    /// Seed of the belief collection.
    pub seed: u64,
    /// How the weights are fitted.
    pub method: FitMethod,
}

impl Default for KernelFitParams {
    fn default() -> Self {
        KernelFitParams {
            radius: 2,
            beliefs: 2000,
            max_steps: 12,
            explore: 0.5,
            seed: 11,
            method: FitMethod::Imitation,
        }
    }
}

impl KernelFitParams {
    /// Checks the fields; the error names the bad one.
    pub fn check(&self) -> Result<()> {
        if self.beliefs < 10 {
            return Err(param(
                "beliefs",
                format!("{} is too few to fit a kernel; use at least 10", self.beliefs),
            ));
        }
        if !(0.0..=1.0).contains(&self.explore) {
            return Err(param("explore", format!("{} is not a probability", self.explore)));
        }
        if self.max_steps == 0 {
            return Err(param("max_steps", "must be at least 1"));
        }
        Ok(())
    }
}

/// How well the kernel reproduces the exact policy on its training beliefs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct KernelFitInfo {
    /// Beliefs used.
    pub beliefs: usize,
    /// Fraction of beliefs where the kernel's best cell is the exact policy's best cell.
    pub agreement: f64,
    /// Fraction where the kernel's cell is within 1% (of the value range) of the exact best value.
    pub near_agreement: f64,
    /// Coefficient of determination of the least-squares fit of the centred look values (how linear the
    /// exact values are in the orbit masses).
    pub r_squared: f64,
    /// The orbit weights, by orbit representative `(a, b)`.
    pub orbit_weights: Vec<((usize, usize), f64)>,
}

/// A learned kernel with its diagnostics.
#[derive(Clone, Debug)]
pub struct LearnedKernel {
    /// The kernel.
    pub kernel: PolicyKernel,
    /// Fit diagnostics.
    pub info: KernelFitInfo,
}

/// The open square region a kernel is learned on, and how its scene POMDP is solved.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct KernelRegion {
    /// Side of the region (scene cells).
    pub side: usize,
    /// Rewards of the region's scene POMDP.
    pub problem: SceneProblem,
    /// SARSOP's target gap.
    pub precision: f64,
    /// SARSOP trials at most (deterministic, like the gap).
    pub trials: usize,
    /// SARSOP's safety time limit, seconds (a solve that stops on the clock is not reproducible).
    pub timeout_s: f64,
}

impl Default for KernelRegion {
    fn default() -> Self {
        KernelRegion {
            side: 5,
            problem: SceneProblem::default(),
            precision: 0.05,
            trials: 2000,
            timeout_s: 300.0,
        }
    }
}

/// A kernel learned on a region, with the region's exact policy.
#[derive(Clone, Debug)]
pub struct RegionKernel {
    /// The kernel and its fit.
    pub learned: LearnedKernel,
    /// The region's solved scene POMDP.
    pub exact: ExactScenePolicy,
}

impl KernelRegion {
    /// Checks the fields; the error names the bad one.
    pub fn check(&self) -> Result<()> {
        if !(2..=20).contains(&self.side) {
            return Err(param("side", format!("{}: use a region of 2 to 20 cells a side", self.side)));
        }
        if !(self.precision.is_finite() && self.precision > 0.0) {
            return Err(param("precision", format!("{} must be positive", self.precision)));
        }
        if self.trials == 0 {
            return Err(param("trials", "must be at least 1"));
        }
        if self.timeout_s.is_nan() || self.timeout_s <= 0.0 {
            return Err(param("timeout_s", format!("{} must be positive", self.timeout_s)));
        }
        self.problem.check()
    }

    /// Solves the region's scene POMDP for `sensor` with SARSOP and fits a kernel to its policy.
    pub fn learn(&self, sensor: &SensorModel, fit: &KernelFitParams) -> Result<RegionKernel> {
        self.check()?;
        let region = SceneMap::new(OccupancyGrid::free(self.side, self.side, 1.0)?, sensor.clone())?;
        let exact = ExactScenePolicy::solve(
            &region,
            &self.problem,
            self.precision,
            self.trials,
            Duration::from_secs_f64(self.timeout_s),
        )?;
        let learned = PolicyKernel::learn(&exact, &self.problem, fit)?;
        Ok(RegionKernel { learned, exact })
    }
}

impl PolicyKernel {
    /// Fits a kernel to the look values of an exact policy.
    pub fn learn(
        exact: &ExactScenePolicy,
        problem: &SceneProblem,
        params: &KernelFitParams,
    ) -> Result<LearnedKernel> {
        params.check()?;
        let scene = exact.scene();
        let grid = scene.grid();
        let cells: Vec<_> = exact.cells().collect();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(params.seed);
        let mut samples: Vec<(GridBelief, Vec<f64>)> = Vec::with_capacity(params.beliefs);
        while samples.len() < params.beliefs {
            let target = cells[rng.random_range(0..cells.len())];
            let mut belief = if rng.random::<f64>() < 0.5 {
                GridBelief::uniform(grid)?
            } else {
                // A random prior: uniform over a random subset that contains the target.
                let keep = 0.2 + 0.8 * rng.random::<f64>();
                let weights: Vec<f64> = (0..grid.len())
                    .map(|i| {
                        if grid.cell(i) == target || rng.random::<f64>() < keep {
                            0.5 + rng.random::<f64>()
                        } else {
                            0.0
                        }
                    })
                    .collect();
                GridBelief::from_weights(grid, &weights)?
            };
            for _ in 0..params.max_steps {
                if samples.len() >= params.beliefs || belief.best().1 > 0.97 {
                    break;
                }
                let q = exact.look_values(&belief, problem)?;
                let look = if rng.random::<f64>() < params.explore {
                    rng.random_range(0..cells.len())
                } else {
                    argmax(&q)
                };
                samples.push((belief.clone(), q));
                let from = cells[look];
                let obs = scene.sensor().sample(grid, from, target, &mut rng);
                belief.update_with_view(grid, scene.sensor(), from, scene.view(from), obs)?;
            }
        }
        let orbits = symmetry_orbits(params.radius);
        let k = orbits.len();
        let mut ata = vec![vec![0.0; k]; k];
        let mut atb = vec![0.0; k];
        let mut centred: Vec<(Vec<Vec<f64>>, Vec<f64>)> = Vec::with_capacity(samples.len());
        for (belief, q) in &samples {
            let feats: Vec<Vec<f64>> =
                cells.iter().map(|&c| orbit_features(belief, scene, c, params.radius, &orbits)).collect();
            let n = cells.len() as f64;
            let mean_f: Vec<f64> = (0..k).map(|j| feats.iter().map(|f| f[j]).sum::<f64>() / n).collect();
            let mean_q = q.iter().sum::<f64>() / n;
            let fc: Vec<Vec<f64>> =
                feats.iter().map(|f| f.iter().zip(&mean_f).map(|(a, m)| a - m).collect()).collect();
            let qc: Vec<f64> = q.iter().map(|v| v - mean_q).collect();
            for (f, &y) in fc.iter().zip(&qc) {
                for a in 0..k {
                    atb[a] += f[a] * y;
                    for b in 0..k {
                        ata[a][b] += f[a] * f[b];
                    }
                }
            }
            centred.push((fc, qc));
        }
        // A tiny ridge keeps orbits that never carry mass (e.g. on a grid smaller than the kernel) at 0.
        let trace: f64 = (0..k).map(|a| ata[a][a]).sum::<f64>().max(1e-300);
        for (a, row) in ata.iter_mut().enumerate() {
            row[a] += 1e-9 * trace;
        }
        let least_squares = solve_linear(ata, atb)
            .ok_or_else(|| param("beliefs", "the kernel fit is singular; collect more varied beliefs"))?;
        let (mut ss_res, mut ss_tot) = (0.0, 0.0);
        for (fc, qc) in &centred {
            for (f, y) in fc.iter().zip(qc) {
                let p: f64 = f.iter().zip(&least_squares).map(|(a, t)| a * t).sum();
                ss_res += (p - y).powi(2);
                ss_tot += y * y;
            }
        }
        let theta = match params.method {
            FitMethod::LeastSquares => least_squares,
            FitMethod::Imitation => imitate(&centred, &samples, least_squares),
        };
        let kernel = PolicyKernel::from_orbit_weights(params.radius, &theta)?;
        let (mut agree, mut near) = (0usize, 0usize);
        for ((fc, _), (_, q)) in centred.iter().zip(&samples) {
            let pred: Vec<f64> = fc.iter().map(|f| f.iter().zip(&theta).map(|(a, t)| a * t).sum()).collect();
            let (best, chosen) = (argmax(q), argmax(&pred));
            agree += usize::from(best == chosen);
            let range = q.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
                - q.iter().cloned().fold(f64::INFINITY, f64::min);
            near += usize::from(q[best] - q[chosen] <= 0.01 * range.max(1e-12));
        }
        let n = samples.len() as f64;
        let info = KernelFitInfo {
            beliefs: samples.len(),
            agreement: agree as f64 / n,
            near_agreement: near as f64 / n,
            r_squared: if ss_tot > 0.0 { 1.0 - ss_res / ss_tot } else { 1.0 },
            orbit_weights: orbits.into_iter().zip(theta).collect(),
        };
        Ok(LearnedKernel { kernel, info })
    }
}

/// Multinomial logistic regression of the exact policy's choices on the centred orbit features, started
/// from the least-squares weights; plain gradient ascent with a step that halves when the likelihood drops.
fn imitate(
    centred: &[(Vec<Vec<f64>>, Vec<f64>)],
    samples: &[(GridBelief, Vec<f64>)],
    start: Vec<f64>,
) -> Vec<f64> {
    let k = start.len();
    let choices: Vec<usize> = samples.iter().map(|(_, q)| argmax(q)).collect();
    let loglik = |theta: &[f64], grad: Option<&mut Vec<f64>>| -> f64 {
        let mut total = 0.0;
        let mut g = vec![0.0; k];
        for ((fc, _), &choice) in centred.iter().zip(&choices) {
            let scores: Vec<f64> = fc.iter().map(|f| f.iter().zip(theta).map(|(a, t)| a * t).sum()).collect();
            let top = scores.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
            let exps: Vec<f64> = scores.iter().map(|s| (s - top).exp()).collect();
            let z: f64 = exps.iter().sum();
            total += scores[choice] - top - z.ln();
            for (x, f) in fc.iter().enumerate() {
                let p = exps[x] / z;
                let target = if x == choice { 1.0 } else { 0.0 };
                for j in 0..k {
                    g[j] += (target - p) * f[j];
                }
            }
        }
        if let Some(out) = grad {
            *out = g;
        }
        total
    };
    // The least-squares weights are in value units; scale them to a sharp softmax first.
    let norm = start.iter().map(|v| v * v).sum::<f64>().sqrt().max(1e-12);
    let mut theta: Vec<f64> = start.iter().map(|v| v / norm * 100.0).collect();
    let mut grad = vec![0.0; k];
    let mut current = loglik(&theta, Some(&mut grad));
    let mut step = 1.0;
    for _ in 0..400 {
        let trial: Vec<f64> = theta.iter().zip(&grad).map(|(t, g)| t + step * g).collect();
        let mut trial_grad = vec![0.0; k];
        let value = loglik(&trial, Some(&mut trial_grad));
        if value > current {
            theta = trial;
            grad = trial_grad;
            current = value;
            step *= 1.2;
        } else {
            step *= 0.5;
            if step < 1e-9 {
                break;
            }
        }
    }
    theta
}

/// Solves `A x = b` by Gaussian elimination with partial pivoting (a k x k system with k ≤ 20; not worth a
/// linear-algebra dependency). `None` when singular.
fn solve_linear(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Option<Vec<f64>> {
    let n = b.len();
    for col in 0..n {
        let pivot = (col..n).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[pivot][col].abs() < 1e-300 {
            return None;
        }
        a.swap(col, pivot);
        b.swap(col, pivot);
        for row in col + 1..n {
            let f = a[row][col] / a[col][col];
            for c in col..n {
                a[row][c] -= f * a[col][c];
            }
            b[row] -= f * b[col];
        }
    }
    let mut x = vec![0.0; n];
    for row in (0..n).rev() {
        let s: f64 = (row + 1..n).map(|c| a[row][c] * x[c]).sum();
        x[row] = (b[row] - s) / a[row][row];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}
