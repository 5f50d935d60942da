//! `hri feedback experiment keepaway`: episode duration vs training episodes for the SMDP Sarsa(λ) keeper
//! learning from the environment's reward alone (`r_only`), over several seeds, beside the random,
//! always-hold and hand-coded keepers (`random`, `hold`, `hand_coded`, measured once and drawn flat).
//! The human-feedback series (`h_only`, `arl`, `arl_gamma`) come with the teachers and the merge.

use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::{ExperimentOutput, Progress, Row};
use crate::error::{Result, param};
use crate::keepaway::{Keepaway, hand_coded, play_keepaway, train_keepaway};
use crate::learn::{SarsaLambda, SarsaParams, TileCoder};

/// Configuration of the Keepaway experiment.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct KeepawayExperiment {
    /// Independent learners (seeds).
    pub seeds: usize,
    /// Training episodes per learner.
    pub episodes: usize,
    /// Episodes averaged into one point of the curve.
    pub block: usize,
    /// Learner parameters.
    pub sarsa: SarsaParams,
    /// Episodes for each fixed policy's baseline.
    pub baseline_episodes: usize,
    /// First seed.
    pub seed: u64,
}

impl Default for KeepawayExperiment {
    fn default() -> Self {
        KeepawayExperiment {
            seeds: 10,
            episodes: 10_000,
            block: 500,
            sarsa: SarsaParams::default(),
            baseline_episodes: 2000,
            seed: 1,
        }
    }
}

impl KeepawayExperiment {
    /// A small configuration for smoke tests.
    pub fn quick() -> Self {
        KeepawayExperiment { seeds: 4, episodes: 2000, block: 250, baseline_episodes: 300, ..Self::default() }
    }

    /// Checks the fields; the error names the bad one.
    pub fn check(&self) -> Result<()> {
        if self.seeds == 0 || self.episodes == 0 || self.baseline_episodes == 0 {
            return Err(param("episodes", "seeds, episodes and baseline_episodes must be at least 1"));
        }
        if self.block == 0 || self.block > self.episodes {
            return Err(param("block", format!("{} must be in 1..=episodes", self.block)));
        }
        self.sarsa.check()
    }

    /// Runs the learners (in parallel over seeds; the result does not depend on the thread count).
    pub fn run(&self, progress: Progress<'_>) -> Result<ExperimentOutput> {
        self.check()?;
        let done = AtomicUsize::new(0);
        let curves: Vec<Vec<f64>> = (0..self.seeds)
            .into_par_iter()
            .map(|k| {
                let mut learner = SarsaLambda::new(TileCoder::keepaway(), 3, self.sarsa.clone())?;
                let curve = train_keepaway(&mut learner, self.episodes, self.seed + k as u64)?;
                progress(done.fetch_add(1, Ordering::Relaxed) + 1, self.seeds);
                Ok(curve)
            })
            .collect::<Result<_>>()?;
        let baseline =
            |policy: &(dyn Fn(&crate::keepaway::KeepawayObs, u64) -> usize + Sync)| -> Result<Vec<f64>> {
                (0..self.baseline_episodes)
                    .into_par_iter()
                    .map(|e| {
                        let mut env = Keepaway::new();
                        let seed = self.seed.wrapping_mul(7_919).wrapping_add(e as u64);
                        let mut step = 0u64;
                        play_keepaway(&mut env, seed, |obs| {
                            step += 1;
                            policy(obs, seed ^ step)
                        })
                    })
                    .collect()
            };
        let random = baseline(&|_, s| (s.wrapping_mul(0x9e37_79b9_7f4a_7c15) >> 33) as usize % 3)?;
        let hold = baseline(&|_, _| 0)?;
        let hand = baseline(&|obs, _| hand_coded(obs))?;
        let mut rows = Vec::new();
        let blocks = self.episodes / self.block;
        for b in 0..blocks {
            let x = ((b + 1) * self.block) as f64;
            let per_seed: Vec<f64> = curves
                .iter()
                .map(|c| c[b * self.block..(b + 1) * self.block].iter().sum::<f64>() / self.block as f64)
                .collect();
            rows.push(Row::of("r_only", x, &per_seed));
            rows.push(Row::of("random", x, &random));
            rows.push(Row::of("hold", x, &hold));
            rows.push(Row::of("hand_coded", x, &hand));
        }
        let last = rows.iter().rev().find(|r| r.series == "r_only").cloned();
        let hand_mean = hand.iter().sum::<f64>() / hand.len() as f64;
        let notes = last
            .map(|r| {
                vec![format!(
                    "after {} episodes the learner keeps the ball {:.2} s [{:.2}, {:.2}] per episode; hand-coded {:.2} s; {}",
                    self.episodes,
                    r.mean,
                    r.ci_low,
                    r.ci_high,
                    hand_mean,
                    "the human-feedback series (h_only, arl, arl_gamma) are not built yet"
                )]
            })
            .unwrap_or_default();
        Ok(ExperimentOutput {
            name: "keepaway".into(),
            rows,
            config: serde_json::to_value(self).unwrap_or_default(),
            notes,
            group_column: None,
        })
    }
}
