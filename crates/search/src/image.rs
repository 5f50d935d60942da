//! The intermediate level (IL): which ROI of an image to analyse, generated at run time from the LL policy.
//!
//! [`ImagePomdp`]: states are "the target is in ROI `i`" for each ROI and "absent" (plus `done`); the action
//! `analyse-i` runs the LL policy on ROI `i` (cost: that policy's expected operator time; observation: its
//! answer, target or not, with the true- and false-positive rates that evaluating it gave); `declare-i` and
//! `declare-absent` end the search with the rewards of [`DecisionRewards`].
//!
//! As published, analysing a ROI again draws a fresh answer. When the LL runs on fixed pixels it gives
//! the same answer twice, so [`ImagePomdp::build_once_per_roi`] keeps, in the state, which ROIs were
//! analysed (states: location × set of analysed ROIs, + `done`), and analysing one again ends the episode
//! with the wrong-declaration penalty, so a policy never does; [`ImagePolicy::decide_after`] takes that set.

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
    /// Whether the states remember which ROIs were analysed ([`ImagePomdp::build_once_per_roi`]).
    pub once_per_roi: bool,
}

/// The most ROIs of a [`ImagePomdp::build_once_per_roi`] model (its states grow as 2^ROIs).
pub const MAX_ONCE_ROIS: usize = 8;

impl ImagePomdp {
    /// Generates the IL-POMDP for `rois` ROIs from the LL policy; `p_present` is the prior probability that
    /// the target is in one of them (uniformly which).
    pub fn build(rois: usize, ll: &RoiPolicy, rewards: &DecisionRewards, p_present: f64) -> Result<Self> {
        Self::generate(rois, ll, rewards, p_present, false)
    }

    /// [`ImagePomdp::build`] for an LL on fixed pixels: each ROI is analysed at most once (see the
    /// module's documentation); at most [`MAX_ONCE_ROIS`] ROIs.
    pub fn build_once_per_roi(
        rois: usize,
        ll: &RoiPolicy,
        rewards: &DecisionRewards,
        p_present: f64,
    ) -> Result<Self> {
        if rois > MAX_ONCE_ROIS {
            return Err(param("rois", format!("{rois} ROIs analysed once each; at most {MAX_ONCE_ROIS}")));
        }
        Self::generate(rois, ll, rewards, p_present, true)
    }

    fn generate(
        rois: usize,
        ll: &RoiPolicy,
        rewards: &DecisionRewards,
        p_present: f64,
        once: bool,
    ) -> Result<Self> {
        if rois == 0 {
            return Err(param("rois", "need at least one ROI"));
        }
        if !(0.0..=1.0).contains(&p_present) {
            return Err(param("p_present", format!("{p_present} is not a probability")));
        }
        let (tp, fp) = ll.detection_rates();
        let (cost_target, cost_other) = ll.expected_costs();
        // Per set of analysed ROIs (one set without `once`): locations 0..rois, `absent` = rois.
        let masks = if once { 1usize << rois } else { 1 };
        let locs = rois + 1;
        let (absent, done) = (rois, masks * locs);
        let mut states: Vec<String> = Vec::with_capacity(done + 1);
        for m in 0..masks {
            for l in 0..locs {
                let name = if l == absent { "absent".to_string() } else { format!("in-{l}") };
                states.push(if once { format!("{name}-analysed{m:b}") } else { name });
            }
        }
        states.push("done".to_string());
        let mut actions: Vec<String> = (0..rois).map(|i| format!("analyse-{i}")).collect();
        actions.extend((0..rois).map(|i| format!("declare-{i}")));
        actions.push("declare-absent".into());
        let mut b =
            PomdpBuilder::new(Space::named(states)?, Space::named(actions)?, Space::named(["no", "yes"])?);
        b.discount(rewards.discount);
        for i in 0..rois {
            for m in 0..masks {
                for s in 0..locs {
                    let from = m * locs + s;
                    let (yes, cost) = if s == i { (tp, cost_target) } else { (fp, cost_other) };
                    let cost = -rewards.cost_per_s * cost;
                    if once && m & (1 << i) != 0 {
                        // Analysed before: the same answer again; never worth it.
                        b.transition(i, from, done, 1.0).reward(i, from, cost - rewards.penalty_wrong);
                        continue;
                    }
                    let to = if once { (m | 1 << i) * locs + s } else { from };
                    b.transition(i, from, to, 1.0).reward(i, from, cost);
                    b.observation(i, to, 1, yes).observation(i, to, 0, 1.0 - yes);
                }
            }
            // States no analysis of `i` leads to (those without `i` analysed) still need an observation row.
            for m in (0..masks).filter(|m| once && m & (1 << i) == 0) {
                for s in 0..locs {
                    b.observation(i, m * locs + s, 0, 1.0);
                }
            }
            b.transition(i, done, done, 1.0).observation(i, done, 0, 1.0);
        }
        for d in 0..=rois {
            let a = rois + d;
            for m in 0..masks {
                for s in 0..locs {
                    let from = m * locs + s;
                    b.transition(a, from, done, 1.0).observation(a, from, 0, 1.0);
                    b.reward(a, from, if s == d { rewards.reward_right } else { -rewards.penalty_wrong });
                }
            }
            b.transition(a, done, done, 1.0).observation(a, done, 0, 1.0);
        }
        let mut init = vec![0.0; done + 1];
        init[..rois].iter_mut().for_each(|p| *p = p_present / rois as f64);
        init[absent] = 1.0 - p_present;
        b.initial(Belief::from_dense(&init)?);
        Ok(Self { model: b.build()?, rois, rates: (tp, fp), once_per_roi: once })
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

    /// The initial belief (over `in-0..in-n`, `absent`).
    pub fn initial_belief(&self) -> Vec<f64> {
        let mut b = self.pomdp.model.initial_belief().to_dense();
        b.truncate(self.pomdp.rois + 1);
        b
    }

    /// The next action.
    pub fn decide(&self, belief: &[f64]) -> Result<ImageAction> {
        self.decide_after(belief, 0)
    }

    /// The next action after the ROIs in bit set `analysed` were analysed (what a
    /// [`ImagePomdp::build_once_per_roi`] policy needs; the others ignore `analysed`).
    pub fn decide_after(&self, belief: &[f64], analysed: u32) -> Result<ImageAction> {
        let n = self.pomdp.rois;
        if belief.len() != n + 1 {
            return Err(param("belief", format!("{} values for {n} ROIs and `absent`", belief.len())));
        }
        let b = if self.pomdp.once_per_roi {
            let m = analysed as usize & ((1 << n) - 1);
            let mut b = vec![0.0; ((n + 1) << n) + 1];
            b[m * (n + 1)..(m + 1) * (n + 1)].copy_from_slice(belief);
            b
        } else {
            let mut b = belief.to_vec();
            b.push(0.0);
            b
        };
        let a = act(&self.policy, &b)?;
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
