//! The low level (LL): which visual operators to run on one region of interest (ROI).
//!
//! [`OperatorModels`] say what each visual operator costs (its run time) and tells (a confusion matrix from
//! the ROI's true content to the operator's outcome). The vision crate fills them from learned data; until
//! then they load from a JSON file, and [`OperatorModels::default`] takes the costs measured for the
//! reference implementations on this machine kind (the project's reference notes, `VISION.md`: colour histogram
//! ~1–2 ms, SIFT-500 12–19 ms, Felzenszwalb segmentation 40–60 ms); its confusion matrices are illustrative
//! until the vision engine measures them.
//!
//! [`RoiPomdp`] is the LL-POMDP: states are the hypotheses about the ROI's content (times the set of operators
//! already run, with [`OperatorModels::once_per_roi`]; plus `done`), actions
//! are the operators and one `declare` per hypothesis. [`RoiPolicy`] is its SARSOP solution together with
//! what it achieves ([`RoiPolicy::evaluate`]: expected cost and the confusion of its declarations), which the
//! intermediate level uses as the model of "analyse this ROI".

use std::path::Path;
use std::time::Duration;

use hri_pomdp::{AlphaVectorPolicy, Belief, Pomdp, PomdpBuilder, Sarsop, SarsopParams, Solver, Space};
use serde::{Deserialize, Serialize};

use crate::belief::bayes;
use crate::error::{Error, Result, param};

/// One visual operator.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Operator {
    /// Name (`colour`, `keypoints`, `segments`...).
    pub name: String,
    /// Run time on one ROI, seconds.
    pub cost_s: f64,
    /// Outcome names.
    pub outcomes: Vec<String>,
    /// `confusion[h][o]`: probability of outcome `o` when the ROI's content is hypothesis `h`.
    pub confusion: Vec<Vec<f64>>,
}

impl Operator {
    /// An operator whose confusion is estimated from `counts[h][o]` (how often outcome `o` came when the
    /// content was hypothesis `h`) with `pseudo_count` added to every cell (0: the raw frequencies; 1:
    /// Laplace's rule, so that no outcome is impossible).
    pub fn from_counts(
        name: &str,
        cost_s: f64,
        outcomes: Vec<String>,
        counts: &[Vec<f64>],
        pseudo_count: f64,
    ) -> Result<Operator> {
        if !(pseudo_count >= 0.0 && pseudo_count.is_finite()) {
            return Err(param("pseudo_count", format!("{pseudo_count} must be a non-negative number")));
        }
        if counts.iter().flatten().any(|c| !(c.is_finite() && *c >= 0.0)) {
            return Err(param("counts", format!("operator `{name}`: counts must be non-negative numbers")));
        }
        let confusion = counts
            .iter()
            .map(|row| {
                let z: f64 = row.iter().map(|&v| v + pseudo_count).sum();
                row.iter().map(|&v| (v + pseudo_count) / z.max(1e-12)).collect()
            })
            .collect();
        Ok(Operator { name: name.to_string(), cost_s, outcomes, confusion })
    }
}

/// The hypotheses about a ROI's content and the operators that test them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OperatorModels {
    /// Hypotheses (object classes, including one for "nothing").
    pub hypotheses: Vec<String>,
    /// Which hypothesis is the target being searched for.
    pub target: usize,
    /// The operators.
    pub operators: Vec<Operator>,
    /// Each operator gives the same outcome every time it runs on the same ROI (a deterministic operator on
    /// fixed pixels), so the LL-POMDP remembers which have run (states: hypothesis x operators used; at most
    /// [`MAX_ONCE_OPERATORS`]) and running one again tells nothing. `false` (the default): each run is a
    /// fresh noisy outcome (a new image of the ROI).
    #[serde(default)]
    pub once_per_roi: bool,
}

/// The most operators a [`OperatorModels::once_per_roi`] model may have (its states grow as 2^operators).
pub const MAX_ONCE_OPERATORS: usize = 6;

impl Default for OperatorModels {
    fn default() -> Self {
        let labels = ["target", "other", "nothing"].map(String::from).to_vec();
        OperatorModels {
            hypotheses: labels.clone(),
            target: 0,
            operators: vec![
                Operator {
                    name: "colour".into(),
                    cost_s: 0.002,
                    outcomes: labels.clone(),
                    confusion: vec![vec![0.70, 0.20, 0.10], vec![0.25, 0.60, 0.15], vec![0.10, 0.15, 0.75]],
                },
                Operator {
                    name: "keypoints".into(),
                    cost_s: 0.015,
                    outcomes: labels.clone(),
                    confusion: vec![vec![0.85, 0.10, 0.05], vec![0.10, 0.80, 0.10], vec![0.05, 0.10, 0.85]],
                },
                Operator {
                    name: "segments".into(),
                    cost_s: 0.050,
                    outcomes: labels,
                    confusion: vec![vec![0.92, 0.05, 0.03], vec![0.05, 0.90, 0.05], vec![0.03, 0.05, 0.92]],
                },
            ],
            once_per_roi: false,
        }
    }
}

impl OperatorModels {
    /// Checks sizes and that every confusion row is a distribution; the error names the operator and row.
    pub fn check(&self) -> Result<()> {
        let h = self.hypotheses.len();
        if h < 2 {
            return Err(param("hypotheses", "need at least two (the target and something else)"));
        }
        if self.target >= h {
            return Err(param("target", format!("{} is not one of the {h} hypotheses", self.target)));
        }
        if self.operators.is_empty() {
            return Err(param("operators", "need at least one operator"));
        }
        if self.once_per_roi && self.operators.len() > MAX_ONCE_OPERATORS {
            return Err(param(
                "operators",
                format!(
                    "{} operators with once_per_roi; at most {MAX_ONCE_OPERATORS} (the states grow as 2^operators)",
                    self.operators.len()
                ),
            ));
        }
        for op in &self.operators {
            if !(op.cost_s.is_finite() && op.cost_s >= 0.0) {
                return Err(param(
                    "operators.cost_s",
                    format!("operator `{}`: cost {} must be a non-negative time", op.name, op.cost_s),
                ));
            }
            if op.outcomes.is_empty() || op.confusion.len() != h {
                return Err(param(
                    "operators.confusion",
                    format!(
                        "operator `{}`: need one row per hypothesis ({h}) and at least one outcome",
                        op.name
                    ),
                ));
            }
            for (k, row) in op.confusion.iter().enumerate() {
                let sum: f64 = row.iter().sum();
                if row.len() != op.outcomes.len()
                    || row.iter().any(|p| !(0.0..=1.0).contains(p))
                    || (sum - 1.0).abs() > 1e-6
                {
                    return Err(param(
                        "operators.confusion",
                        format!(
                            "operator `{}`, row for `{}`: {} probabilities summing to {sum:.6}; need {} summing to 1",
                            op.name,
                            self.hypotheses[k],
                            row.len(),
                            op.outcomes.len()
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// Reads operator models from a JSON file (checked).
    pub fn read(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path)
            .map_err(|source| Error::Io { path: path.display().to_string(), source })?;
        let models: Self = serde_json::from_str(&text).map_err(|e| {
            param("operator file", format!("{}:{}:{}: {e}", path.display(), e.line(), e.column()))
        })?;
        models.check()?;
        Ok(models)
    }

    /// Writes them as JSON.
    pub fn write(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        let text = serde_json::to_string_pretty(self).unwrap_or_default();
        std::fs::write(path, text + "\n")
            .map_err(|source| Error::Io { path: path.display().to_string(), source })
    }

    /// Largest outcome count over the operators.
    pub fn max_outcomes(&self) -> usize {
        self.operators.iter().map(|o| o.outcomes.len()).max().unwrap_or(1)
    }
}

/// Rewards of the LL and IL decisions.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DecisionRewards {
    /// Reward for a right declaration.
    pub reward_right: f64,
    /// Penalty for a wrong one.
    pub penalty_wrong: f64,
    /// Reward units per second of operator time.
    pub cost_per_s: f64,
    /// Discount.
    pub discount: f64,
}

impl Default for DecisionRewards {
    fn default() -> Self {
        DecisionRewards { reward_right: 20.0, penalty_wrong: 20.0, cost_per_s: 40.0, discount: 0.95 }
    }
}

impl DecisionRewards {
    /// Checks the fields.
    pub fn check(&self) -> Result<()> {
        for (field, v) in [
            ("reward_right", self.reward_right),
            ("penalty_wrong", self.penalty_wrong),
            ("cost_per_s", self.cost_per_s),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(param(field, format!("{v} must be finite and non-negative")));
            }
        }
        if !(self.discount > 0.0 && self.discount < 1.0) {
            return Err(param("discount", format!("{} must be in (0, 1)", self.discount)));
        }
        Ok(())
    }
}

/// The LL-POMDP of one ROI.
#[derive(Clone, Debug)]
pub struct RoiPomdp {
    /// The model: states = hypotheses (per set of operators run, with `once_per_roi`) + `done`; actions =
    /// operators, then one `declare` per hypothesis;
    /// observations = outcome indices (0..max outcomes).
    pub model: Pomdp,
    /// Number of hypotheses.
    pub hypotheses: usize,
    /// Number of operators.
    pub operators: usize,
}

impl RoiPomdp {
    /// Builds the LL-POMDP with the given prior over the hypotheses. With
    /// [`OperatorModels::once_per_roi`], state `m·H + h` is hypothesis `h` after the operators in bit set `m`
    /// ran (`done` is the last state); running an operator again ends the ROI with the wrong-answer penalty,
    /// so a policy never does.
    pub fn build(models: &OperatorModels, rewards: &DecisionRewards, prior: &[f64]) -> Result<Self> {
        models.check()?;
        rewards.check()?;
        let h = models.hypotheses.len();
        if prior.len() != h {
            return Err(param("prior", format!("{} values for {h} hypotheses", prior.len())));
        }
        let k = models.operators.len();
        let masks = if models.once_per_roi { 1usize << k } else { 1 };
        let done = masks * h;
        let mut states: Vec<String> = Vec::with_capacity(done + 1);
        for m in 0..masks {
            for x in &models.hypotheses {
                states.push(if masks == 1 { x.clone() } else { format!("{x}-used{m:b}") });
            }
        }
        states.push("done".into());
        let mut actions: Vec<String> = models.operators.iter().map(|o| o.name.clone()).collect();
        actions.extend(models.hypotheses.iter().map(|x| format!("declare-{x}")));
        let n_obs = models.max_outcomes();
        let mut b = PomdpBuilder::new(Space::named(states)?, Space::named(actions)?, Space::indexed(n_obs));
        b.discount(rewards.discount);
        for (a, op) in models.operators.iter().enumerate() {
            let cost = -rewards.cost_per_s * op.cost_s;
            for m in 0..masks {
                for s in 0..h {
                    let from = m * h + s;
                    if masks > 1 && m & (1 << a) != 0 {
                        b.transition(a, from, done, 1.0).reward(a, from, cost - rewards.penalty_wrong);
                        continue;
                    }
                    let to = if masks > 1 { (m | 1 << a) * h + s } else { from };
                    b.transition(a, from, to, 1.0).reward(a, from, cost);
                    for (o, &p) in op.confusion[s].iter().enumerate() {
                        if p > 0.0 {
                            b.observation(a, to, o, p);
                        }
                    }
                }
            }
            // States no run of `a` leads to (those without `a`'s bit) still need an observation row.
            for m in (0..masks).filter(|m| masks > 1 && m & (1 << a) == 0) {
                for s in 0..h {
                    b.observation(a, m * h + s, 0, 1.0);
                }
            }
            b.transition(a, done, done, 1.0).observation(a, done, 0, 1.0);
        }
        for d in 0..h {
            let a = k + d;
            for m in 0..masks {
                for s in 0..h {
                    let from = m * h + s;
                    b.transition(a, from, done, 1.0).observation(a, from, 0, 1.0);
                    b.reward(a, from, if s == d { rewards.reward_right } else { -rewards.penalty_wrong });
                }
            }
            b.transition(a, done, done, 1.0).observation(a, done, 0, 1.0);
        }
        let mut init = vec![0.0; done + 1];
        init[..h].copy_from_slice(prior);
        b.initial(Belief::from_dense(&init)?);
        Ok(Self { model: b.build()?, hypotheses: h, operators: k })
    }
}

/// What the LL policy achieves on one ROI, by true content (exact, by expanding its decision tree).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RoiPolicyStats {
    /// `declared[h][d]`: probability of declaring `d` when the content is `h`.
    pub declared: Vec<Vec<f64>>,
    /// Expected operator time (seconds) when the content is `h`.
    pub cost_s: Vec<f64>,
    /// Probability mass of paths cut at the depth limit (declared as the most likely hypothesis).
    pub truncated: f64,
}

/// A solved LL-POMDP.
#[derive(Clone, Debug)]
pub struct RoiPolicy {
    models: OperatorModels,
    prior: Vec<f64>,
    policy: AlphaVectorPolicy,
    /// Its performance.
    pub stats: RoiPolicyStats,
}

/// The action of an alpha-vector policy at a dense belief.
pub(crate) fn act(policy: &AlphaVectorPolicy, belief: &[f64]) -> Result<usize> {
    Ok(policy.best(&Belief::from_dense(belief)?).action)
}

/// Solves a POMDP with SARSOP to `precision` (or `timeout`); returns the policy and whether it converged.
pub(crate) fn solve(
    model: &Pomdp,
    precision: f64,
    timeout: Duration,
) -> Result<(AlphaVectorPolicy, bool, f64)> {
    let params = SarsopParams { precision, timeout: Some(timeout), ..SarsopParams::default() };
    let solved = Sarsop::new(params).solve(model)?;
    let gap = solved.info.last.upper_bound - solved.info.last.lower_bound;
    Ok((solved.policy, gap <= precision * 1.000_001, gap))
}

impl RoiPolicy {
    /// Builds, solves and evaluates the LL-POMDP for a ROI whose content has the given prior.
    pub fn solve(
        models: &OperatorModels,
        rewards: &DecisionRewards,
        prior: &[f64],
        precision: f64,
    ) -> Result<Self> {
        let pomdp = RoiPomdp::build(models, rewards, prior)?;
        let (policy, _, _) = solve(&pomdp.model, precision, Duration::from_secs(30))?;
        let mut out = Self {
            models: models.clone(),
            prior: prior.to_vec(),
            policy,
            stats: RoiPolicyStats { declared: vec![], cost_s: vec![], truncated: 0.0 },
        };
        out.stats = out.evaluate()?;
        Ok(out)
    }

    /// The next action at a belief over the hypotheses: `Ok(Err(k))` runs operator `k`, `Ok(Ok(d))` declares
    /// hypothesis `d`.
    pub fn decide(&self, belief: &[f64]) -> Result<std::result::Result<usize, usize>> {
        self.decide_after(belief, 0)
    }

    /// [`RoiPolicy::decide`] after the operators in bit set `used` ran on the ROI (what a
    /// [`OperatorModels::once_per_roi`] policy needs; the others ignore `used`).
    pub fn decide_after(&self, belief: &[f64], used: u32) -> Result<std::result::Result<usize, usize>> {
        let h = self.models.hypotheses.len();
        let k = self.models.operators.len();
        if belief.len() != h {
            return Err(param("belief", format!("{} values for {h} hypotheses", belief.len())));
        }
        let b = if self.models.once_per_roi {
            let m = used as usize & ((1 << k) - 1);
            let mut b = vec![0.0; (h << k) + 1];
            b[m * h..(m + 1) * h].copy_from_slice(belief);
            b
        } else {
            let mut b = belief.to_vec();
            b.push(0.0);
            b
        };
        let a = act(&self.policy, &b)?;
        Ok(if a < k { Err(a) } else { Ok(a - k) })
    }

    /// Bayes' rule on a belief over the hypotheses after operator `operator` gave `outcome`.
    pub fn update(&self, belief: &mut [f64], operator: usize, outcome: usize) -> Result<()> {
        let op = self
            .models
            .operators
            .get(operator)
            .ok_or_else(|| param("operator", format!("no operator {operator}")))?;
        bayes(
            belief,
            |s| op.confusion.get(s).and_then(|row| row.get(outcome)).copied().unwrap_or(0.0),
            || format!("outcome {outcome} of `{}`", op.name),
        )
    }

    /// The prior it was solved for.
    pub fn prior(&self) -> &[f64] {
        &self.prior
    }

    /// The operator models.
    pub fn models(&self) -> &OperatorModels {
        &self.models
    }

    /// Expands the policy's decision tree from the prior, keeping per-content path probabilities, to get the
    /// confusion of its declarations and its expected cost. Paths below 1e-9 are dropped; at depth 40 the
    /// most likely hypothesis is declared (counted in `truncated`).
    pub fn evaluate(&self) -> Result<RoiPolicyStats> {
        let h = self.models.hypotheses.len();
        let mut stats =
            RoiPolicyStats { declared: vec![vec![0.0; h]; h], cost_s: vec![0.0; h], truncated: 0.0 };
        // Each path carries, per true content, P(content) * P(outcomes so far | content). Outcomes commute,
        // so paths that reach the same belief are merged level by level (their vectors add).
        let mut level: Vec<(u32, Vec<f64>)> = vec![(0, self.prior.clone())];
        for depth in 0..=40 {
            let mut next: std::collections::HashMap<(u32, Vec<i64>), Vec<f64>> =
                std::collections::HashMap::new();
            for (used, joint) in level {
                let mass: f64 = joint.iter().sum();
                if mass < 1e-9 {
                    continue;
                }
                let belief: Vec<f64> = joint.iter().map(|p| p / mass).collect();
                let most_likely =
                    || belief.iter().enumerate().fold(0, |b, (i, &p)| if p > belief[b] { i } else { b });
                let decision = if depth == 40 {
                    stats.truncated += mass;
                    Ok(most_likely())
                } else {
                    match self.decide_after(&belief, used)? {
                        // A once-per-ROI operator asked for again tells nothing: the most likely is declared.
                        Err(k) if self.models.once_per_roi && used & (1 << k) != 0 => Ok(most_likely()),
                        d => d,
                    }
                };
                match decision {
                    Ok(d) => {
                        for s in 0..h {
                            stats.declared[s][d] += joint[s];
                        }
                    }
                    Err(k) => {
                        let op = &self.models.operators[k];
                        for s in 0..h {
                            stats.cost_s[s] += joint[s] * op.cost_s;
                        }
                        for o in 0..op.outcomes.len() {
                            let child: Vec<f64> = (0..h).map(|s| joint[s] * op.confusion[s][o]).collect();
                            let m: f64 = child.iter().sum();
                            if m < 1e-9 {
                                continue;
                            }
                            let key: Vec<i64> = child.iter().map(|p| (p / m * 1e9).round() as i64).collect();
                            let used = if self.models.once_per_roi { used | 1 << k } else { used };
                            let slot = next.entry((used, key)).or_insert_with(|| vec![0.0; h]);
                            slot.iter_mut().zip(&child).for_each(|(a, b)| *a += b);
                        }
                    }
                }
            }
            let mut keys: Vec<_> = next.into_iter().collect();
            // A fixed order keeps the sums bit-for-bit reproducible.
            keys.sort_by(|a, b| a.0.cmp(&b.0));
            level = keys.into_iter().map(|((used, _), v)| (used, v)).collect();
            if level.is_empty() {
                break;
            }
        }
        for s in 0..h {
            let p = self.prior[s];
            if p > 0.0 {
                stats.declared[s].iter_mut().for_each(|x| *x /= p);
                stats.cost_s[s] /= p;
            }
        }
        Ok(stats)
    }

    /// Probability that the policy answers "target" when the content is the target (`true_positive`) and
    /// when it is not (`false_positive`, averaged over the other hypotheses by the prior).
    pub fn detection_rates(&self) -> (f64, f64) {
        let t = self.models.target;
        let tp = self.stats.declared[t][t];
        let others: f64 = (0..self.prior.len()).filter(|&s| s != t).map(|s| self.prior[s]).sum();
        let fp = (0..self.prior.len())
            .filter(|&s| s != t)
            .map(|s| self.prior[s] * self.stats.declared[s][t])
            .sum::<f64>()
            / others.max(1e-300);
        (tp, fp)
    }

    /// Expected operator time when the content is the target, and when it is not.
    pub fn expected_costs(&self) -> (f64, f64) {
        let t = self.models.target;
        let others: f64 = (0..self.prior.len()).filter(|&s| s != t).map(|s| self.prior[s]).sum();
        let other = (0..self.prior.len())
            .filter(|&s| s != t)
            .map(|s| self.prior[s] * self.stats.cost_s[s])
            .sum::<f64>()
            / others.max(1e-300);
        (self.stats.cost_s[t], other)
    }
}
