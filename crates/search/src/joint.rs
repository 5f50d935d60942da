//! The baseline: one POMDP over all ROIs at once (the product of their contents), from the same operator
//! models. Its size is `hypotheses^rois` states and `operators × rois` sensing actions, which is what the
//! hierarchy avoids.

use std::time::Duration;

use hri_pomdp::{AlphaVectorPolicy, Belief, Pomdp, PomdpBuilder, Space};

use crate::belief::bayes;
use crate::error::{Result, param};
use crate::image::ImageAction;
use crate::roi::{DecisionRewards, OperatorModels, act, solve};

/// States above which [`JointPomdp::build`] refuses (the model would not fit in memory).
pub const MAX_JOINT_STATES: usize = 2_000_000;

/// The joint POMDP over `rois` ROIs.
#[derive(Clone, Debug)]
pub struct JointPomdp {
    /// The model: state index = ROI contents in base `hypotheses` (ROI 0 least significant), then `done`;
    /// actions: `(operator k, ROI i)` at `i * operators + k`, then `declare-i`, then `declare-absent`.
    pub model: Pomdp,
    /// Number of ROIs.
    pub rois: usize,
    models: OperatorModels,
}

/// The prior over ROI contents: with probability `p_present` exactly one ROI (uniformly) holds the target;
/// every other ROI holds one of the other hypotheses with probability proportional to `others`.
pub fn content_prior(models: &OperatorModels, rois: usize, p_present: f64, others: &[f64]) -> Vec<f64> {
    let h = models.hypotheses.len();
    let t = models.target;
    let total_other: f64 = (0..h).filter(|&x| x != t).map(|x| others.get(x).copied().unwrap_or(0.0)).sum();
    let q =
        |x: usize| if x == t { 0.0 } else { others.get(x).copied().unwrap_or(0.0) / total_other.max(1e-300) };
    let n = h.pow(rois as u32);
    let mut prior = vec![0.0; n];
    for (s, slot) in prior.iter_mut().enumerate() {
        let contents = decode(s, h, rois);
        let targets = contents.iter().filter(|&&c| c == t).count();
        let rest: f64 = contents.iter().filter(|&&c| c != t).map(|&c| q(c)).product();
        *slot = match targets {
            0 => (1.0 - p_present) * rest,
            1 => p_present / rois as f64 * rest,
            _ => 0.0,
        };
    }
    prior
}

/// The contents of each ROI in state `s`.
pub fn decode(mut s: usize, h: usize, rois: usize) -> Vec<usize> {
    (0..rois)
        .map(|_| {
            let c = s % h;
            s /= h;
            c
        })
        .collect()
}

impl JointPomdp {
    /// Number of states the joint model has for these sizes (including `done`).
    pub fn state_count(models: &OperatorModels, rois: usize) -> usize {
        models.hypotheses.len().saturating_pow(rois as u32).saturating_add(1)
    }

    /// Builds the joint model.
    pub fn build(
        models: &OperatorModels,
        rewards: &DecisionRewards,
        rois: usize,
        p_present: f64,
        others: &[f64],
    ) -> Result<Self> {
        models.check()?;
        rewards.check()?;
        let states = Self::state_count(models, rois);
        if rois == 0 || states > MAX_JOINT_STATES {
            return Err(param(
                "rois",
                format!("{rois} ROIs give {states} joint states; at most {MAX_JOINT_STATES}"),
            ));
        }
        let h = models.hypotheses.len();
        let k = models.operators.len();
        let n = states - 1;
        let done = n;
        let mut actions: Vec<String> = Vec::new();
        for i in 0..rois {
            actions.extend(models.operators.iter().map(|o| format!("{}-{i}", o.name)));
        }
        actions.extend((0..rois).map(|i| format!("declare-{i}")));
        actions.push("declare-absent".into());
        let mut b = PomdpBuilder::new(
            Space::indexed(states),
            Space::named(actions)?,
            Space::indexed(models.max_outcomes()),
        );
        b.discount(rewards.discount);
        for s in 0..n {
            let contents = decode(s, h, rois);
            for i in 0..rois {
                for (kk, op) in models.operators.iter().enumerate() {
                    let a = i * k + kk;
                    b.transition(a, s, s, 1.0).reward(a, s, -rewards.cost_per_s * op.cost_s);
                    for (o, &p) in op.confusion[contents[i]].iter().enumerate() {
                        if p > 0.0 {
                            b.observation(a, s, o, p);
                        }
                    }
                }
            }
            let has_target = contents.contains(&models.target);
            for d in 0..=rois {
                let a = rois * k + d;
                let right = if d < rois { contents[d] == models.target } else { !has_target };
                b.transition(a, s, done, 1.0).observation(a, s, 0, 1.0);
                b.reward(a, s, if right { rewards.reward_right } else { -rewards.penalty_wrong });
            }
        }
        for a in 0..rois * k + rois + 1 {
            b.transition(a, done, done, 1.0).observation(a, done, 0, 1.0);
        }
        let mut init = content_prior(models, rois, p_present, others);
        init.push(0.0);
        b.initial(Belief::from_dense(&init)?);
        Ok(Self { model: b.build()?, rois, models: models.clone() })
    }
}

/// What the joint policy does next.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointAction {
    /// Run operator `operator` on ROI `roi`.
    Sense {
        /// ROI.
        roi: usize,
        /// Operator index.
        operator: usize,
    },
    /// End the search.
    Declare(ImageAction),
}

/// A solved joint POMDP.
#[derive(Clone, Debug)]
pub struct JointPolicy {
    pomdp: JointPomdp,
    policy: AlphaVectorPolicy,
    /// Whether SARSOP reached the precision before its time limit.
    pub converged: bool,
    /// The gap left.
    pub gap: f64,
}

impl JointPolicy {
    /// Solves the joint model with SARSOP.
    pub fn solve(pomdp: JointPomdp, precision: f64, timeout: Duration) -> Result<Self> {
        let (policy, converged, gap) = solve(&pomdp.model, precision, timeout)?;
        Ok(Self { pomdp, policy, converged, gap })
    }

    /// The initial belief (without `done`).
    pub fn initial_belief(&self) -> Vec<f64> {
        let mut b = self.pomdp.model.initial_belief().to_dense();
        b.pop();
        b
    }

    /// The next action.
    pub fn decide(&self, belief: &[f64]) -> Result<JointAction> {
        let mut b = belief.to_vec();
        b.push(0.0);
        let a = act(&self.policy, &b)?;
        let (n, k) = (self.pomdp.rois, self.pomdp.models.operators.len());
        Ok(if a < n * k {
            JointAction::Sense { roi: a / k, operator: a % k }
        } else if a < n * k + n {
            JointAction::Declare(ImageAction::Declare(Some(a - n * k)))
        } else {
            JointAction::Declare(ImageAction::Declare(None))
        })
    }

    /// Bayes' rule after operator `operator` on ROI `roi` gave `outcome`.
    pub fn update(&self, belief: &mut [f64], roi: usize, operator: usize, outcome: usize) -> Result<()> {
        let h = self.pomdp.models.hypotheses.len();
        let op = self
            .pomdp
            .models
            .operators
            .get(operator)
            .ok_or_else(|| param("operator", format!("no operator {operator}")))?;
        let place = h
            .checked_pow(roi as u32)
            .filter(|_| roi < self.pomdp.rois)
            .ok_or_else(|| param("roi", format!("no ROI {roi}")))?;
        bayes(
            belief,
            |s| op.confusion[(s / place) % h].get(outcome).copied().unwrap_or(0.0),
            || format!("outcome {outcome} of {} on ROI {roi}", op.name),
        )
    }
}
