//! `hri search experiment kernel`: convolutional policies search faster than greedy ones.
//!
//! A 15x15 open grid, the target in a uniformly drawn cell, the robot starting in another, a uniform prior.
//! The camera sees the 5x5 window around the scene cell (detection 0.9, 0.7, 0.4 at Chebyshev distance 0, 1,
//! 2), with false positives at rate 0.05. Each policy moves the robot to a cell and analyses the scene ([`SensorModel`]) until the most probable
//! cell reaches each desired accuracy; we record the actions and the path length (cells) it took. The
//! convolutional policy uses a 5x5 kernel learned from the exact SARSOP solution of a 5x5 region; `greedy`
//! maximises the one-step expected information gain; both discount travel the same way. Trials use common
//! random numbers: trial `i` draws the same target, start and sensor noise stream for every policy.

use std::sync::atomic::{AtomicUsize, Ordering};

use hri_nav::{Cell, DistanceField, OccupancyGrid};
use hri_pomdp::episode_rng;
use rand::RngExt;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::{ExperimentOutput, Progress, Row};
use crate::belief::GridBelief;
use crate::error::{Result, param};
use crate::exact::SceneProblem;
use crate::kernel::{KernelFitInfo, KernelFitParams, KernelRegion, RegionKernel};
use crate::policy::{
    ConvolutionalPolicy, GreedyInfoGain, MostLikely, PolicyKernel, SceneContext, ScenePolicy, TravelWeighting,
};
use crate::scene::SceneMap;
use crate::sensor::SensorModel;

/// Configuration of the kernel experiment.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct KernelExperiment {
    /// Side of the square search grid.
    pub size: usize,
    /// Side of the exactly solved training region.
    pub region: usize,
    /// Trials per policy (each gives one value per accuracy level).
    pub trials: usize,
    /// Desired accuracies (probability that the declared cell is the target).
    pub accuracies: Vec<f64>,
    /// A trial stops after this many actions; levels not reached count this many.
    pub max_actions: usize,
    /// The scene sensor.
    pub sensor: SensorModel,
    /// Rewards of the exactly solved region.
    pub problem: SceneProblem,
    /// Kernel fit.
    pub fit: KernelFitParams,
    /// Travel discount, the same for every policy.
    pub travel: TravelWeighting,
    /// SARSOP trials on the training region (deterministic; the solve also stops at `solve_precision`).
    pub solve_trials: usize,
    /// SARSOP safety time limit, seconds (a solve that stops on the clock is not reproducible).
    pub solve_timeout_s: f64,
    /// SARSOP target gap for the training region.
    pub solve_precision: f64,
    /// Seed.
    pub seed: u64,
}

impl Default for KernelExperiment {
    fn default() -> Self {
        KernelExperiment {
            size: 15,
            region: 5,
            trials: 1000,
            accuracies: (0..8).map(|k| 0.6 + 0.05 * k as f64).collect(),
            max_actions: 150,
            sensor: SensorModel::default(),
            problem: SceneProblem::default(),
            fit: KernelFitParams::default(),
            travel: TravelWeighting::default(),
            solve_trials: 2000,
            solve_timeout_s: 300.0,
            solve_precision: 0.05,
            seed: 1,
        }
    }
}

/// The kernel experiment's result: the table and how the kernel was obtained.
#[derive(Clone, Debug)]
pub struct KernelOutcome {
    /// Table and configuration.
    pub output: ExperimentOutput,
    /// The learned kernel.
    pub kernel: PolicyKernel,
    /// Its fit diagnostics.
    pub fit: KernelFitInfo,
    /// SARSOP's bounds on the training region.
    pub region_bounds: (f64, f64),
    /// SARSOP trials run on it.
    pub region_trials: usize,
}

/// What one trial of one policy recorded at each accuracy level.
#[derive(Clone, Debug, Default)]
pub struct Reached {
    /// Actions taken when each level was reached.
    pub actions: Vec<f64>,
    /// Path length (cells) travelled by then.
    pub distance: Vec<f64>,
    /// 1 when the most probable cell was the target then, else 0.
    pub correct: Vec<f64>,
    /// Whether the trial hit `max_actions`.
    pub truncated: bool,
}

impl KernelExperiment {
    /// A small configuration for smoke tests (about a minute on 2 cores).
    pub fn quick() -> Self {
        KernelExperiment {
            trials: 60,
            fit: KernelFitParams { beliefs: 200, ..KernelFitParams::default() },
            solve_trials: 300,
            ..Self::default()
        }
    }

    /// Checks the fields; the error names the bad one.
    pub fn check(&self) -> Result<()> {
        if self.size < self.region || self.region < 2 {
            return Err(param(
                "size",
                format!("grid {} must be at least the region {} (itself at least 2)", self.size, self.region),
            ));
        }
        if self.trials == 0 {
            return Err(param("trials", "must be at least 1"));
        }
        if self.accuracies.is_empty() || self.accuracies.iter().any(|a| !(0.0..1.0).contains(a)) {
            return Err(param("accuracies", "give levels in [0, 1)"));
        }
        if self.solve_timeout_s.is_nan() || self.solve_timeout_s <= 0.0 {
            return Err(param("solve_timeout_s", "must be positive"));
        }
        self.sensor.check()?;
        self.problem.check()?;
        self.fit.check()?;
        self.travel.check()
    }

    /// The training region and how it is solved.
    pub fn region(&self) -> KernelRegion {
        KernelRegion {
            side: self.region,
            problem: self.problem.clone(),
            precision: self.solve_precision,
            trials: self.solve_trials,
            timeout_s: self.solve_timeout_s,
        }
    }

    /// Runs every trial (in parallel; the result does not depend on the thread count).
    pub fn run(&self, progress: Progress<'_>) -> Result<KernelOutcome> {
        self.check()?;
        let RegionKernel { learned, exact } = self.region().learn(&self.sensor, &self.fit)?;
        let scene = SceneMap::new(OccupancyGrid::free(self.size, self.size, 1.0)?, self.sensor.clone())?;
        let names = ["convolutional", "greedy", "most_likely"];
        let done = AtomicUsize::new(0);
        let total = self.trials * names.len();
        let per_trial: Vec<Result<Vec<Reached>>> = (0..self.trials)
            .into_par_iter()
            .map(|trial| {
                let mut policies: Vec<Box<dyn ScenePolicy>> = vec![
                    Box::new(ConvolutionalPolicy {
                        kernel: learned.kernel.clone(),
                        travel: self.travel,
                        visible_only: false,
                    }),
                    Box::new(GreedyInfoGain { travel: self.travel }),
                    Box::new(MostLikely),
                ];
                policies
                    .iter_mut()
                    .map(|p| {
                        let r = self.trial(&scene, p.as_mut(), trial as u64);
                        let d = done.fetch_add(1, Ordering::Relaxed) + 1;
                        progress(d, total);
                        r
                    })
                    .collect()
            })
            .collect();
        let mut per_policy: Vec<Vec<Reached>> = vec![Vec::new(); names.len()];
        for trial in per_trial {
            for (k, r) in trial?.into_iter().enumerate() {
                per_policy[k].push(r);
            }
        }
        let mut rows = Vec::new();
        let mut notes = Vec::new();
        for (k, name) in names.iter().enumerate() {
            let runs = &per_policy[k];
            for (l, &level) in self.accuracies.iter().enumerate() {
                let x = (level * 1000.0).round() / 1000.0;
                rows.push(Row::of(*name, x, &runs.iter().map(|r| r.actions[l]).collect::<Vec<_>>()));
                rows.push(Row::of(
                    format!("{name}_distance"),
                    x,
                    &runs.iter().map(|r| r.distance[l]).collect::<Vec<_>>(),
                ));
                rows.push(Row::of(
                    format!("{name}_correct"),
                    x,
                    &runs.iter().map(|r| r.correct[l]).collect::<Vec<_>>(),
                ));
            }
            if *name != "greedy" {
                // Paired by trial (common random numbers): the difference and its interval say whether the
                // gap between two policies is more than noise.
                let greedy = &per_policy[1];
                for (l, &level) in self.accuracies.iter().enumerate() {
                    let x = (level * 1000.0).round() / 1000.0;
                    let diff: Vec<f64> =
                        runs.iter().zip(greedy).map(|(a, b)| a.actions[l] - b.actions[l]).collect();
                    rows.push(Row::of(format!("{name}_minus_greedy"), x, &diff));
                }
            }
            let truncated = runs.iter().filter(|r| r.truncated).count();
            if truncated > 0 {
                notes.push(format!(
                    "{name}: {truncated} of {} trials hit max_actions = {} before the highest level",
                    runs.len(),
                    self.max_actions
                ));
            }
        }
        let output = ExperimentOutput {
            name: "kernel".into(),
            rows,
            config: serde_json::to_value(self).unwrap_or_default(),
            notes,
            group_column: None,
        };
        Ok(KernelOutcome {
            output,
            kernel: learned.kernel,
            fit: learned.info,
            region_bounds: exact.bounds,
            region_trials: exact.trials,
        })
    }

    /// One trial of one policy on a scene map (trial `i` draws the same target, start and noise for every
    /// policy).
    pub fn trial(&self, scene: &SceneMap, policy: &mut dyn ScenePolicy, trial: u64) -> Result<Reached> {
        let grid = scene.grid();
        let free: Vec<Cell> = grid.free_cells().collect();
        let mut setup = episode_rng(self.seed, 2 * trial);
        let target = free[setup.random_range(0..free.len())];
        let mut robot = free[setup.random_range(0..free.len())];
        let mut noise = episode_rng(self.seed, 2 * trial + 1);
        let mut belief = GridBelief::uniform(grid)?;
        let levels = self.accuracies.len();
        let mut out = Reached {
            actions: vec![f64::NAN; levels],
            distance: vec![f64::NAN; levels],
            correct: vec![f64::NAN; levels],
            truncated: false,
        };
        let (mut actions, mut travelled) = (0usize, 0.0);
        let record = |belief: &GridBelief, actions: usize, travelled: f64, out: &mut Reached| {
            let (best, p) = belief.best();
            for (l, &level) in self.accuracies.iter().enumerate() {
                if out.actions[l].is_nan() && p >= level {
                    out.actions[l] = actions as f64;
                    out.distance[l] = travelled;
                    out.correct[l] = f64::from(u8::from(best == target));
                }
            }
            out.actions.iter().all(|a| !a.is_nan())
        };
        while !record(&belief, actions, travelled, &mut out) {
            if actions >= self.max_actions {
                out.truncated = true;
                let (best, _) = belief.best();
                for l in 0..levels {
                    if out.actions[l].is_nan() {
                        out.actions[l] = actions as f64;
                        out.distance[l] = travelled;
                        out.correct[l] = f64::from(u8::from(best == target));
                    }
                }
                break;
            }
            let distances = DistanceField::new(grid, robot);
            let ctx = SceneContext { scene, belief: &belief, distances: &distances };
            let Some(next) = policy.choose(&ctx) else { break };
            travelled += distances.distance(next).unwrap_or(0.0);
            robot = next;
            let obs = scene.sensor().sample(grid, robot, target, &mut noise);
            belief.update_with_view(grid, scene.sensor(), robot, scene.view(robot), obs)?;
            actions += 1;
        }
        Ok(out)
    }
}
