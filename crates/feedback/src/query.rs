//! Asking for help as a sensing action: [`HumanQuery`] scores candidate questions to a person by their
//! expected information gain on a belief (from `hri-pomdp` or the visual-search planner), asks only when the
//! gain exceeds the question's cost, merges the answer as an observation of the person's reliability, and
//! learns that reliability from how often answers prove right.

use serde::{Deserialize, Serialize};

use crate::error::{Result, param};

/// A question about the state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Question {
    /// "Is the state one of these?" (e.g. "is the target in room 3?": the room's cells).
    YesNo {
        /// What is asked, for the person.
        text: String,
        /// The states for which the true answer is yes.
        states: Vec<usize>,
    },
    /// "Is the state in this region?" when states lie only partly in it (a coarse grid cell across a
    /// room's wall): state `s` is in the region with probability `share` (states not listed: 0), and the
    /// true answer is yes with that probability.
    YesNoShare {
        /// What is asked, for the person.
        text: String,
        /// `(state, share)`: the probability that the state is in the region.
        shares: Vec<(usize, f64)>,
    },
    /// "Which of these is it?": each option is a set of states; the sets should not overlap.
    Choice {
        /// What is asked.
        text: String,
        /// The options' state sets.
        options: Vec<Vec<usize>>,
    },
    /// "Which of these is it?" when states lie only partly in the options (a coarse grid cell across two
    /// rooms' wall): state `s` is in option `k` with the share listed there; the rest of a state's
    /// probability lies in none of them (a corridor), where a person's answer says nothing.
    ChoiceShare {
        /// What is asked.
        text: String,
        /// Each option's `(state, share)`.
        options: Vec<Vec<(usize, f64)>>,
    },
}

impl Question {
    /// Number of possible answers.
    pub fn answers(&self) -> usize {
        match self {
            Question::YesNo { .. } | Question::YesNoShare { .. } => 2,
            Question::Choice { options, .. } => options.len(),
            Question::ChoiceShare { options, .. } => options.len(),
        }
    }

    /// For each state, the distribution of the true answer (`YesNo`: answer 0 no, 1 yes; `Choice`: the
    /// option index); empty when no option holds the state.
    fn truth(&self, n: usize) -> Vec<Vec<f64>> {
        match self {
            Question::YesNo { states, .. } => {
                let mut t = vec![vec![1.0, 0.0]; n];
                states.iter().filter(|&&s| s < n).for_each(|&s| t[s] = vec![0.0, 1.0]);
                t
            }
            Question::YesNoShare { shares, .. } => {
                let mut t = vec![vec![1.0, 0.0]; n];
                for &(s, f) in shares.iter().filter(|(s, _)| *s < n) {
                    let f = if f.is_finite() { f.clamp(0.0, 1.0) } else { 0.0 };
                    t[s] = vec![1.0 - f, f];
                }
                t
            }
            Question::Choice { options, .. } => {
                let mut t = vec![Vec::new(); n];
                for (k, o) in options.iter().enumerate() {
                    for &s in o.iter().filter(|&&s| s < n) {
                        let mut one = vec![0.0; options.len()];
                        one[k] = 1.0;
                        t[s] = one;
                    }
                }
                t
            }
            Question::ChoiceShare { options, .. } => {
                let mut t = vec![Vec::new(); n];
                for (k, o) in options.iter().enumerate() {
                    for &(s, f) in o.iter().filter(|(s, _)| *s < n) {
                        let f = if f.is_finite() { f.clamp(0.0, 1.0) } else { 0.0 };
                        if t[s].is_empty() {
                            t[s] = vec![0.0; options.len()];
                        }
                        t[s][k] += f;
                    }
                }
                // Shares over 1 (overlapping options) are scaled back to 1.
                for ts in t.iter_mut().filter(|ts| ts.iter().sum::<f64>() > 1.0) {
                    let z: f64 = ts.iter().sum();
                    ts.iter_mut().for_each(|x| *x /= z);
                }
                t
            }
        }
    }

    /// The probability that the state is in the question's region (`YesNo`, `YesNoShare`) or in one of
    /// its options (`Choice`), for each of `n` states.
    pub fn region_share(&self, n: usize) -> Vec<f64> {
        let choice = matches!(self, Question::Choice { .. } | Question::ChoiceShare { .. });
        // A yes/no question's answer 0 is "no"; every option of a choice is in its region.
        let from = usize::from(!choice);
        self.truth(n).iter().map(|t| t.iter().skip(from).sum()).collect()
    }
}

/// The decision about the best candidate question.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct QueryDecision {
    /// Index of the best question among the candidates.
    pub question: usize,
    /// Its expected information gain (nats).
    pub gain: f64,
    /// Whether the gain exceeds the cost: ask.
    pub ask: bool,
}

/// A person as a sensor: a cost per question and a learned reliability.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HumanQuery {
    /// Cost of asking, in nats of information it must at least bring.
    pub cost: f64,
    /// Answers that proved right (plus the prior's pseudo-counts).
    pub right: f64,
    /// Answers that proved wrong (plus the prior's pseudo-counts).
    pub wrong: f64,
}

impl HumanQuery {
    /// A person with a prior reliability `c` worth `strength` answers, and a cost per question.
    pub fn new(cost: f64, c: f64, strength: f64) -> Result<Self> {
        if !(cost.is_finite() && cost >= 0.0) {
            return Err(param("cost", format!("{cost} must be a non-negative number of nats")));
        }
        if !(0.0..=1.0).contains(&c) || strength.is_nan() || strength <= 0.0 {
            return Err(param(
                "reliability",
                "the prior reliability must be a probability with a positive strength",
            ));
        }
        Ok(Self { cost, right: c * strength, wrong: (1.0 - c) * strength })
    }

    /// The person's estimated reliability (the posterior mean of a beta distribution).
    pub fn reliability(&self) -> f64 {
        self.right / (self.right + self.wrong)
    }

    /// Records whether an answer proved right once the truth was known.
    pub fn record_outcome(&mut self, answer_was_right: bool) {
        if answer_was_right {
            self.right += 1.0;
        } else {
            self.wrong += 1.0;
        }
    }

    /// `P(answer | state)` under the estimated reliability: the true answer with probability C, each other
    /// answer with `(1 − C) / (answers − 1)`; a state that no option holds gets every answer alike.
    fn likelihood(&self, q: &Question, truth: &[f64], answer: usize) -> f64 {
        let k = q.answers().max(2) as f64;
        let c = self.reliability();
        if truth.is_empty() {
            return 1.0 / k;
        }
        // The true answer drawn from its distribution, then said rightly with probability C; where the
        // state is in no option (the rest of a share), every answer alike.
        let rest = (1.0 - truth.iter().sum::<f64>()).max(0.0);
        truth
            .iter()
            .enumerate()
            .map(|(t, p)| p * if t == answer { c } else { (1.0 - c) / (k - 1.0) })
            .sum::<f64>()
            + rest / k
    }

    /// Expected reduction of the belief's entropy (nats) from asking `q`.
    pub fn information_gain(&self, belief: &[f64], q: &Question) -> Result<f64> {
        check_belief(belief)?;
        let truth = q.truth(belief.len());
        let h0 = entropy(belief);
        let mut expected = 0.0;
        for answer in 0..q.answers() {
            let joint: Vec<f64> =
                belief.iter().zip(&truth).map(|(p, t)| p * self.likelihood(q, t, answer)).collect();
            let z: f64 = joint.iter().sum();
            if z > 0.0 {
                expected += z * entropy(&joint.iter().map(|x| x / z).collect::<Vec<_>>());
            }
        }
        Ok((h0 - expected).max(0.0))
    }

    /// How likely each of `q`'s answers is under `belief` and the estimated reliability.
    pub fn answer_probabilities(&self, belief: &[f64], q: &Question) -> Result<Vec<f64>> {
        check_belief(belief)?;
        let truth = q.truth(belief.len());
        Ok((0..q.answers())
            .map(|a| belief.iter().zip(&truth).map(|(p, t)| p * self.likelihood(q, t, a)).sum())
            .collect())
    }

    /// The candidate with the largest gain, and whether it is worth its cost.
    pub fn best_question(&self, belief: &[f64], candidates: &[Question]) -> Result<Option<QueryDecision>> {
        let mut best: Option<QueryDecision> = None;
        for (i, q) in candidates.iter().enumerate() {
            let gain = self.information_gain(belief, q)?;
            if best.is_none_or(|b| gain > b.gain) {
                best = Some(QueryDecision { question: i, gain, ask: gain > self.cost });
            }
        }
        Ok(best)
    }

    /// Bayes' rule with the answer as an observation of the estimated reliability.
    pub fn update(&self, belief: &mut [f64], q: &Question, answer: usize) -> Result<()> {
        check_belief(belief)?;
        if answer >= q.answers() {
            return Err(param(
                "answer",
                format!("{answer} is not one of the question's {} answers", q.answers()),
            ));
        }
        let truth = q.truth(belief.len());
        for (p, t) in belief.iter_mut().zip(&truth) {
            *p *= self.likelihood(q, t, answer);
        }
        let z: f64 = belief.iter().sum();
        if z.is_nan() || z <= 0.0 {
            return Err(crate::Error::Param {
                field: "answer",
                message: "the answer has probability 0 under the belief; reset the belief".into(),
            });
        }
        belief.iter_mut().for_each(|p| *p /= z);
        Ok(())
    }
}

fn check_belief(b: &[f64]) -> Result<()> {
    let z: f64 = b.iter().sum();
    if b.is_empty() || b.iter().any(|p| !(p.is_finite() && *p >= 0.0)) || (z - 1.0).abs() > 1e-6 {
        return Err(param("belief", "a belief is non-negative probabilities summing to 1"));
    }
    Ok(())
}

fn entropy(p: &[f64]) -> f64 {
    -p.iter().filter(|&&x| x > 0.0).map(|&x| x * x.ln()).sum::<f64>()
}
