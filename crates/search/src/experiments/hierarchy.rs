//! `hri search experiment hierarchy`: the hierarchy plans far faster than the joint POMDP over all ROIs,
//! with the same reliability.
//!
//! For 1..=6 ROIs in an image, from the same [`OperatorModels`]: the hierarchy solves one LL-POMDP (all ROIs
//! share the operators), evaluates it, generates the IL-POMDP from it and solves that; the baseline builds
//! and solves the joint POMDP over the product of the ROIs' contents. Planning time is wall time to build
//! and solve to the same precision (the joint solve stops at a time limit, reported as not converged).
//! Accuracy is the fraction of simulated images where the declaration (which ROI holds the target, or
//! none) is right; both are simulated on the same drawn contents and operator outcomes.

use std::time::{Duration, Instant};

use hri_pomdp::episode_rng;
use rand::{Rng, RngExt};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::{ExperimentOutput, Progress, Row};
use crate::error::{Result, param};
use crate::image::{ImageAction, ImagePolicy, ImagePomdp};
use crate::joint::{JointAction, JointPolicy, JointPomdp, content_prior, decode};
use crate::roi::{DecisionRewards, OperatorModels, RoiPolicy};

/// Configuration of the hierarchy experiment.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HierarchyExperiment {
    /// ROI counts to test.
    pub rois: Vec<usize>,
    /// Simulated images per ROI count and planner.
    pub episodes: usize,
    /// The operators and hypotheses.
    pub models: OperatorModels,
    /// Rewards and costs.
    pub rewards: DecisionRewards,
    /// Probability that the target is in the image.
    pub p_present: f64,
    /// Relative frequencies of the non-target hypotheses in a ROI (one per hypothesis; the target's entry is
    /// ignored).
    pub others: Vec<f64>,
    /// SARSOP precision for every model.
    pub precision: f64,
    /// Time limit of each joint solve, seconds.
    pub joint_timeout_s: f64,
    /// Planning is timed this many times (the joint one only while a solve takes under 2 s).
    pub timing_repeats: usize,
    /// Seed.
    pub seed: u64,
}

impl Default for HierarchyExperiment {
    fn default() -> Self {
        HierarchyExperiment {
            rois: (1..=6).collect(),
            episodes: 1000,
            models: OperatorModels::default(),
            rewards: DecisionRewards::default(),
            p_present: 0.7,
            others: vec![0.0, 0.5, 0.5],
            precision: 0.05,
            joint_timeout_s: 120.0,
            timing_repeats: 5,
            seed: 1,
        }
    }
}

/// How one planner did on one image.
#[derive(Clone, Copy, Debug)]
struct Outcome {
    correct: bool,
    cost_s: f64,
}

impl HierarchyExperiment {
    /// A small configuration for smoke tests.
    pub fn quick() -> Self {
        HierarchyExperiment {
            rois: (1..=4).collect(),
            episodes: 200,
            joint_timeout_s: 10.0,
            timing_repeats: 2,
            ..Self::default()
        }
    }

    /// Checks the fields; the error names the bad one.
    pub fn check(&self) -> Result<()> {
        if self.rois.is_empty() || self.rois.contains(&0) {
            return Err(param("rois", "give ROI counts of at least 1"));
        }
        if self.episodes == 0 || self.timing_repeats == 0 {
            return Err(param("episodes", "episodes and timing_repeats must be at least 1"));
        }
        if !(0.0..=1.0).contains(&self.p_present) {
            return Err(param("p_present", format!("{} is not a probability", self.p_present)));
        }
        if self.others.len() != self.models.hypotheses.len()
            || self.others.iter().any(|x| !(x.is_finite() && *x >= 0.0))
        {
            return Err(param("others", "one non-negative weight per hypothesis"));
        }
        if self.precision.is_nan()
            || self.precision <= 0.0
            || self.joint_timeout_s.is_nan()
            || self.joint_timeout_s <= 0.0
        {
            return Err(param("precision", "precision and joint_timeout_s must be positive"));
        }
        if self.models.once_per_roi {
            return Err(param(
                "models.once_per_roi",
                "the experiment draws a fresh outcome each time an operator runs (the published setting); \
                 give models with once_per_roi false",
            ));
        }
        self.models.check()?;
        self.rewards.check()
    }

    /// The LL prior of one ROI among `rois`.
    fn roi_prior(&self, rois: usize) -> Vec<f64> {
        let t = self.models.target;
        let total: f64 = (0..self.others.len()).filter(|&x| x != t).map(|x| self.others[x]).sum();
        let p_target = self.p_present / rois as f64;
        (0..self.models.hypotheses.len())
            .map(|x| if x == t { p_target } else { (1.0 - p_target) * self.others[x] / total.max(1e-300) })
            .collect()
    }

    /// Plans with the hierarchy for `rois` ROIs.
    pub fn plan_hierarchical(&self, rois: usize) -> Result<(RoiPolicy, ImagePolicy)> {
        let ll = RoiPolicy::solve(&self.models, &self.rewards, &self.roi_prior(rois), self.precision)?;
        let il = ImagePolicy::solve(
            ImagePomdp::build(rois, &ll, &self.rewards, self.p_present)?,
            self.precision,
            Duration::from_secs(60),
        )?;
        Ok((ll, il))
    }

    /// Plans with the joint model.
    pub fn plan_joint(&self, rois: usize) -> Result<JointPolicy> {
        let pomdp = JointPomdp::build(&self.models, &self.rewards, rois, self.p_present, &self.others)?;
        JointPolicy::solve(pomdp, self.precision, Duration::from_secs_f64(self.joint_timeout_s))
    }

    /// Runs the experiment.
    pub fn run(&self, progress: Progress<'_>) -> Result<ExperimentOutput> {
        self.check()?;
        let mut rows = Vec::new();
        let mut notes = Vec::new();
        let total = self.rois.len();
        for (done, &n) in self.rois.iter().enumerate() {
            let mut h_times = Vec::new();
            let mut plan = None;
            for _ in 0..self.timing_repeats {
                let t0 = Instant::now();
                plan = Some(self.plan_hierarchical(n)?);
                h_times.push(t0.elapsed().as_secs_f64());
            }
            let Some((ll, il)) = plan else { continue };
            let mut j_times = Vec::new();
            let mut joint = None;
            for _ in 0..self.timing_repeats {
                let t0 = Instant::now();
                let policy = self.plan_joint(n)?;
                let t = t0.elapsed().as_secs_f64();
                j_times.push(t);
                joint = Some(policy);
                if t > 2.0 {
                    break;
                }
            }
            let Some(joint) = joint else { continue };
            let states = JointPomdp::state_count(&self.models, n);
            let x = n as f64;
            let outcomes: Vec<(Outcome, Outcome)> = (0..self.episodes)
                .into_par_iter()
                .map(|e| {
                    let mut rng = episode_rng(self.seed ^ ((n as u64) << 32), e as u64);
                    let contents = self.draw_contents(n, &mut rng);
                    let mut h_rng = episode_rng(self.seed.wrapping_add(1) ^ ((n as u64) << 32), e as u64);
                    let mut j_rng = h_rng.clone();
                    Ok((
                        self.run_hierarchical(&ll, &il, &contents, &mut h_rng)?,
                        self.run_joint(&joint, &contents, &mut j_rng)?,
                    ))
                })
                .collect::<Result<_>>()?;
            let flag = |o: &Outcome| f64::from(u8::from(o.correct));
            rows.push(Row::of("hierarchical_time", x, &h_times));
            rows.push(Row::of("joint_time", x, &j_times));
            rows.push(Row::of(
                "hierarchical_accuracy",
                x,
                &outcomes.iter().map(|o| flag(&o.0)).collect::<Vec<_>>(),
            ));
            rows.push(Row::of("joint_accuracy", x, &outcomes.iter().map(|o| flag(&o.1)).collect::<Vec<_>>()));
            rows.push(Row::of(
                "hierarchical_cost_s",
                x,
                &outcomes.iter().map(|o| o.0.cost_s).collect::<Vec<_>>(),
            ));
            rows.push(Row::of("joint_cost_s", x, &outcomes.iter().map(|o| o.1.cost_s).collect::<Vec<_>>()));
            rows.push(Row::of("joint_states", x, &[states as f64]));
            rows.push(Row::of("joint_converged", x, &[f64::from(u8::from(joint.converged))]));
            let (tp, fp) = ll.detection_rates();
            notes.push(format!(
                "{n} ROI(s): LL answers target with p {tp:.3} (true) / {fp:.3} (false); joint model {states} states, {} (gap {:.4}); hierarchy {:.4} s, joint {:.4} s ({:.1}x)",
                if joint.converged { "converged" } else { "stopped at its time limit" },
                joint.gap,
                mean(&h_times),
                mean(&j_times),
                mean(&j_times) / mean(&h_times).max(1e-12)
            ));
            progress(done + 1, total);
        }
        Ok(ExperimentOutput {
            name: "hierarchy".into(),
            rows,
            config: serde_json::to_value(self).unwrap_or_default(),
            notes,
            group_column: None,
        })
    }

    fn draw_contents<R: Rng + ?Sized>(&self, rois: usize, rng: &mut R) -> Vec<usize> {
        let prior = content_prior(&self.models, rois, self.p_present, &self.others);
        decode(sample_index(&prior, rng), self.models.hypotheses.len(), rois)
    }

    fn outcome<R: Rng + ?Sized>(&self, operator: usize, content: usize, rng: &mut R) -> usize {
        sample_index(&self.models.operators[operator].confusion[content], rng)
    }

    fn judge(&self, declared: Option<usize>, contents: &[usize]) -> bool {
        let truth = contents.iter().position(|&c| c == self.models.target);
        declared == truth
    }

    fn run_hierarchical<R: Rng + ?Sized>(
        &self,
        ll: &RoiPolicy,
        il: &ImagePolicy,
        contents: &[usize],
        rng: &mut R,
    ) -> Result<Outcome> {
        let mut belief = il.initial_belief();
        let mut cost_s = 0.0;
        for _ in 0..100 {
            match il.decide(&belief)? {
                ImageAction::Declare(d) => return Ok(Outcome { correct: self.judge(d, contents), cost_s }),
                ImageAction::Analyse(i) => {
                    let mut b = ll.prior().to_vec();
                    let mut answer = None;
                    for _ in 0..40 {
                        match ll.decide(&b)? {
                            Ok(d) => {
                                answer = Some(d);
                                break;
                            }
                            Err(k) => {
                                let o = self.outcome(k, contents[i], rng);
                                cost_s += self.models.operators[k].cost_s;
                                ll.update(&mut b, k, o)?;
                            }
                        }
                    }
                    let said = answer.unwrap_or(usize::MAX) == self.models.target;
                    il.update(&mut belief, i, said)?;
                }
            }
        }
        let best = belief.iter().enumerate().fold(0, |b, (i, &p)| if p > belief[b] { i } else { b });
        let declared = (best < contents.len()).then_some(best);
        Ok(Outcome { correct: self.judge(declared, contents), cost_s })
    }

    fn run_joint<R: Rng + ?Sized>(
        &self,
        joint: &JointPolicy,
        contents: &[usize],
        rng: &mut R,
    ) -> Result<Outcome> {
        let mut belief = joint.initial_belief();
        let mut cost_s = 0.0;
        for _ in 0..200 {
            match joint.decide(&belief)? {
                JointAction::Declare(ImageAction::Declare(d)) => {
                    return Ok(Outcome { correct: self.judge(d, contents), cost_s });
                }
                JointAction::Declare(ImageAction::Analyse(_)) => break,
                JointAction::Sense { roi, operator } => {
                    let o = self.outcome(operator, contents[roi], rng);
                    cost_s += self.models.operators[operator].cost_s;
                    joint.update(&mut belief, roi, operator, o)?;
                }
            }
        }
        Ok(Outcome { correct: false, cost_s })
    }
}

/// An index drawn from a distribution (the last one if rounding leaves the sum short of 1).
fn sample_index<R: Rng + ?Sized>(p: &[f64], rng: &mut R) -> usize {
    let u: f64 = rng.random();
    let mut acc = 0.0;
    for (i, x) in p.iter().enumerate() {
        acc += x;
        if u < acc {
            return i;
        }
    }
    p.len().saturating_sub(1)
}

fn mean(xs: &[f64]) -> f64 {
    xs.iter().sum::<f64>() / xs.len().max(1) as f64
}
