//! `hri feedback experiment keepaway`: episode duration vs training episodes for the SMDP Sarsa(λ) keeper
//! learning from the environment's reward alone (`r_only`), from a simulated teacher's feedback alone
//! (`h_only`, TAMER-style), and from both through the ARL merge without (`arl`) and with (`arl_gamma`)
//! gamma credit assignment, over several seeds, beside the random, always-hold and hand-coded keepers
//! (`random`, `hold`, `hand_coded`, measured once and drawn flat). `w_h` and `w_r` are `arl_gamma`'s merge
//! weights. `tamer_rl` is TAMER+RL's action biasing with the same feedback model and gamma credit;
//! `policy_shaping` is Advise's feedback policy from credited counts, multiplied with a Boltzmann policy over
//! Q_R. The teacher judges against a Sarsa keeper trained beforehand (the oracle), right with
//! probability C = 0.9, on 30% of the decisions, after a gamma(2, 0.28 s) delay.

use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::{Curve, ExperimentOutput, METHODS, Progress, Row, block_mean, curve_rows, target_notes};
use crate::arl::{ArlParams, ArlRun, Method, train_keepaway_arl};
use crate::error::{Result, param};
use crate::keepaway::{Keepaway, KeepawayObs, hand_coded, play_keepaway, train_keepaway};
use crate::learn::{SarsaLambda, TileCoder};

/// Configuration of the Keepaway experiment.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct KeepawayExperiment {
    /// Independent learners (seeds) per method.
    pub seeds: usize,
    /// Training episodes per learner.
    pub episodes: usize,
    /// Episodes averaged into one point of the curve.
    pub block: usize,
    /// Learner, teacher and merge parameters (the method is set per series).
    pub arl: ArlParams,
    /// Training episodes of the oracle the teacher judges against.
    pub oracle_episodes: usize,
    /// Episodes for each fixed policy's baseline.
    pub baseline_episodes: usize,
    /// First seed.
    pub seed: u64,
}

impl Default for KeepawayExperiment {
    fn default() -> Self {
        KeepawayExperiment {
            seeds: 30,
            episodes: 3000,
            block: 300,
            arl: ArlParams::default(),
            oracle_episodes: 20_000,
            baseline_episodes: 2000,
            seed: 1,
        }
    }
}

impl KeepawayExperiment {
    /// A small configuration for smoke tests.
    pub fn quick() -> Self {
        KeepawayExperiment {
            seeds: 3,
            episodes: 600,
            block: 100,
            oracle_episodes: 3000,
            baseline_episodes: 300,
            ..Self::default()
        }
    }

    /// Checks the fields; the error names the bad one.
    pub fn check(&self) -> Result<()> {
        if self.seeds == 0 || self.episodes == 0 || self.baseline_episodes == 0 {
            return Err(param("episodes", "seeds, episodes and baseline_episodes must be at least 1"));
        }
        if self.block == 0 || self.block > self.episodes {
            return Err(param("block", format!("{} must be in 1..=episodes", self.block)));
        }
        self.arl.check()
    }

    fn baseline(&self, policy: &(dyn Fn(&KeepawayObs, u64) -> usize + Sync)) -> Result<Vec<f64>> {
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
    }

    /// Trains the oracle, then every method on every seed (in parallel; the result does not depend on the
    /// thread count).
    pub fn run(&self, progress: Progress<'_>) -> Result<ExperimentOutput> {
        self.check()?;
        let mut oracle = SarsaLambda::new(TileCoder::keepaway(), 3, self.arl.sarsa.clone())?;
        train_keepaway(&mut oracle, self.oracle_episodes, self.seed.wrapping_add(12_345))?;
        let methods = METHODS;
        let done = AtomicUsize::new(0);
        let jobs: Vec<(usize, usize)> =
            (0..methods.len()).flat_map(|m| (0..self.seeds).map(move |k| (m, k))).collect();
        let runs: Vec<ArlRun> = jobs
            .par_iter()
            .map(|&(m, k)| {
                let params = ArlParams { method: methods[m], ..self.arl.clone() };
                let run =
                    train_keepaway_arl(&params, &mut oracle.clone(), self.episodes, self.seed + k as u64)?;
                progress(done.fetch_add(1, Ordering::Relaxed) + 1, jobs.len());
                Ok(run)
            })
            .collect::<Result<_>>()?;
        // A teacher who leaves: ARL + gamma once more without its archive of kept policies, to measure
        // what invoking them when no feedback is present does.
        let leaves = self.arl.teacher.leaves_after.is_some();
        let without: Vec<ArlRun> = if leaves {
            (0..self.seeds)
                .into_par_iter()
                .map(|k| {
                    let params = ArlParams { method: Method::ArlGamma, top_n: 0, ..self.arl.clone() };
                    train_keepaway_arl(&params, &mut oracle.clone(), self.episodes, self.seed + k as u64)
                })
                .collect::<Result<_>>()?
        } else {
            Vec::new()
        };
        let random = self.baseline(&|_, s| (s.wrapping_mul(0x9e37_79b9_7f4a_7c15) >> 33) as usize % 3)?;
        let hold = self.baseline(&|_, _| 0)?;
        let hand = self.baseline(&|obs, _| hand_coded(obs))?;
        let curves: Vec<Curve<'_>> =
            runs.iter().map(|r| Curve { length: &r.durations, w_h: &r.w_h, w_r: &r.w_r }).collect();
        let mut rows = curve_rows(
            &curves,
            self.seeds,
            self.episodes,
            self.block,
            &[("random", &random), ("hold", &hold), ("hand_coded", &hand)],
        );
        let mut notes = target_notes(&rows, self.block, "hand_coded");
        if leaves {
            let gamma = METHODS.iter().position(|m| *m == Method::ArlGamma).unwrap_or(0);
            let with = &runs[gamma * self.seeds..(gamma + 1) * self.seeds];
            let block_mean = |v: &[f64], b: usize| block_mean(v, b, self.block);
            for b in 0..self.episodes / self.block {
                let x = ((b + 1) * self.block) as f64;
                let alone: Vec<f64> = without.iter().map(|r| block_mean(&r.durations, b)).collect();
                rows.push(Row::of("arl_gamma_no_archive", x, &alone));
                let diff: Vec<f64> = with
                    .iter()
                    .zip(&without)
                    .map(|(w, o)| block_mean(&w.durations, b) - block_mean(&o.durations, b))
                    .collect();
                rows.push(Row::of("arl_gamma_minus_no_archive", x, &diff));
            }
            let x_end = (self.episodes / self.block * self.block) as f64;
            let at_end = |name: &str| rows.iter().find(|r| r.series == name && r.x == x_end);
            if let (Some(a), Some(d)) = (at_end("arl_gamma_no_archive"), at_end("arl_gamma_minus_no_archive"))
            {
                let absent: usize = with.iter().map(|r| r.absent_episodes).sum();
                let archived: usize = with.iter().map(|r| r.archived_episodes).sum();
                notes.push(format!(
                    "the teacher leaves at episode {}: ARL + gamma without its archive {:.2} [{:.2}, {:.2}] in the last {} episodes; with minus without, paired by seed, {:.2} [{:.2}, {:.2}]; {} of {} episodes without the teacher were played by kept policies",
                    self.arl.teacher.leaves_after.unwrap_or(0),
                    a.mean,
                    a.ci_low,
                    a.ci_high,
                    self.block,
                    d.mean,
                    d.ci_low,
                    d.ci_high,
                    archived,
                    absent
                ));
            }
        }
        Ok(ExperimentOutput {
            name: "keepaway".into(),
            rows,
            config: serde_json::to_value(self).unwrap_or_default(),
            notes,
            group_column: None,
        })
    }
}
