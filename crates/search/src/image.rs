//! The intermediate level (IL): which ROI of an image to analyse, generated at run time from the LL policy.
//!
//! [`ImagePomdp`]: states are "the target is in ROI `i`" for each ROI and "absent" (plus `done`); the action
//! `analyse-i` runs the LL policy on ROI `i` (cost: that policy's expected operator time; observation: its
//! answer, target or not, with the true- and false-positive rates that evaluating it gave); `declare-i` and
//! `declare-absent` end the search with the rewards of [`DecisionRewards`].

use std::time::Duration;

use hri_pomdp::{AlphaVectorPolicy, Belief, Pomdp, PomdpBuilder, Space};

use crate::belief::bayes;
use crate::error::{Result, param};
use crate::roi::{DecisionRewards, RoiPolicy, act, solve};

/// What the IL policy does next.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ImageAction {
    /// Run the LL policy on this ROI.
    Analyse(usize),
    /// Say the target is in this ROI (`Some`) or in none (`None`).
    Declare(Option<usize>),
}

/// The IL-POMDP of one image.
#[derive(Clone, Debug)]
pub struct ImagePomdp {
    /// The model.
    pub model: Pomdp,
    /// Number of ROIs.
    pub rois: usize,
    /// The LL policy's answer rates `(true positive, false positive)`.
    pub rates: (f64, f64),
}

impl ImagePomdp {
    /// Generates the IL-POMDP for `rois` ROIs from the LL policy; `p_present` is the prior probability that
    /// the target is in one of them (uniformly which).
    pub fn build(rois: usize, ll: &RoiPolicy, rewards: &DecisionRewards, p_present: f64) -> Result<Self> {
        if rois == 0 {
            return Err(param("rois", "need at least one ROI"));
        }
        if !(0.0..=1.0).contains(&p_present) {
            return Err(param("p_present", format!("{p_present} is not a probability")));
        }
        let (tp, fp) = ll.detection_rates();
        let (cost_target, cost_other) = ll.expected_costs();
        let (absent, done) = (rois, rois + 1);
        let mut states: Vec<String> = (0..rois).map(|i| format!("in-{i}")).collect();
        states.extend(["absent".to_string(), "done".to_string()]);
        let mut actions: Vec<String> = (0..rois).map(|i| format!("analyse-{i}")).collect();
        actions.extend((0..rois).map(|i| format!("declare-{i}")));
        actions.push("declare-absent".into());
        let mut b =
            PomdpBuilder::new(Space::named(states)?, Space::named(actions)?, Space::named(["no", "yes"])?);
        b.discount(rewards.discount);
        for i in 0..rois {
            for s in 0..=absent {
                let (yes, cost) = if s == i { (tp, cost_target) } else { (fp, cost_other) };
                b.transition(i, s, s, 1.0).reward(i, s, -rewards.cost_per_s * cost);
                b.observation(i, s, 1, yes).observation(i, s, 0, 1.0 - yes);
            }
            b.transition(i, done, done, 1.0).observation(i, done, 0, 1.0);
        }
        for d in 0..=rois {
            let a = rois + d;
            for s in 0..=absent {
                b.transition(a, s, done, 1.0).observation(a, s, 0, 1.0);
                b.reward(a, s, if s == d { rewards.reward_right } else { -rewards.penalty_wrong });
            }
            b.transition(a, done, done, 1.0).observation(a, done, 0, 1.0);
        }
        let mut init = vec![p_present / rois as f64; rois];
        init.extend([1.0 - p_present, 0.0]);
        b.initial(Belief::from_dense(&init)?);
        Ok(Self { model: b.build()?, rois, rates: (tp, fp) })
    }
}

/// A solved IL-POMDP.
#[derive(Clone, Debug)]
pub struct ImagePolicy {
    pomdp: ImagePomdp,
    policy: AlphaVectorPolicy,
}

impl ImagePolicy {
    /// Solves the IL-POMDP with SARSOP to `precision`.
    pub fn solve(pomdp: ImagePomdp, precision: f64, timeout: Duration) -> Result<Self> {
        let (policy, _, _) = solve(&pomdp.model, precision, timeout)?;
        Ok(Self { pomdp, policy })
    }

    /// The initial belief (over `in-0..in-n`, `absent`; without `done`).
    pub fn initial_belief(&self) -> Vec<f64> {
        let mut b = self.pomdp.model.initial_belief().to_dense();
        b.pop();
        b
    }

    /// The next action.
    pub fn decide(&self, belief: &[f64]) -> Result<ImageAction> {
        let mut b = belief.to_vec();
        b.push(0.0);
        let a = act(&self.policy, &b)?;
        let n = self.pomdp.rois;
        Ok(if a < n {
            ImageAction::Analyse(a)
        } else if a < 2 * n {
            ImageAction::Declare(Some(a - n))
        } else {
            ImageAction::Declare(None)
        })
    }

    /// Bayes' rule after the LL policy on ROI `roi` answered (`said_target`). This is also the HL
    /// evidence: the posterior's `absent` mass is the probability that the target is not in this view.
    pub fn update(&self, belief: &mut [f64], roi: usize, said_target: bool) -> Result<()> {
        let (tp, fp) = self.pomdp.rates;
        bayes(
            belief,
            |s| {
                let yes = if s == roi { tp } else { fp };
                if said_target { yes } else { 1.0 - yes }
            },
            || format!("LL answer {said_target} on ROI {roi}"),
        )
    }
}
