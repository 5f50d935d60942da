//! Simulated human teachers and the delay model used for credit assignment.
//!
//! A [`SimulatedTeacher`] watches the agent's decisions and, for a fraction of them, says yes (+1) when the
//! action is the oracle's and no (−1) otherwise, right with probability `consistency` (C), after a delay
//! drawn from a [`GammaDelay`] (the response-time model of Knox and Stone: shape 2, scale 0.28 s).

use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};

use crate::error::{Result, param};

/// A gamma distribution of response delays with integer shape (sums of exponentials).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct GammaDelay {
    /// Shape k (an integer ≥ 1).
    pub shape: u32,
    /// Scale θ, seconds.
    pub scale: f64,
}

impl Default for GammaDelay {
    fn default() -> Self {
        GammaDelay { shape: 2, scale: 0.28 }
    }
}

impl GammaDelay {
    /// Checks the fields.
    pub fn check(&self) -> Result<()> {
        if self.shape == 0 || self.shape > 50 {
            return Err(param("delay.shape", format!("{}: use an integer from 1 to 50", self.shape)));
        }
        if !(self.scale > 0.0 && self.scale.is_finite()) {
            return Err(param("delay.scale", format!("{} must be a positive number of seconds", self.scale)));
        }
        Ok(())
    }

    /// Draws a delay.
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        (0..self.shape).map(|_| -(1.0 - rng.random::<f64>()).ln() * self.scale).sum()
    }

    /// The mean delay, `shape · scale`.
    pub fn mean(&self) -> f64 {
        f64::from(self.shape) * self.scale
    }

    /// `P(delay <= x)`.
    pub fn cdf(&self, x: f64) -> f64 {
        if x <= 0.0 {
            return 0.0;
        }
        let z = x / self.scale;
        let (mut term, mut sum) = (1.0, 1.0);
        for n in 1..self.shape {
            term *= z / n as f64;
            sum += term;
        }
        (1.0 - (-z).exp() * sum).clamp(0.0, 1.0)
    }

    /// The maximum-likelihood gamma for measured response times, over integer shapes 1..=20 (at each shape
    /// the best scale is `mean / shape`). `None` without a positive finite delay.
    pub fn fit(delays: &[f64]) -> Option<GammaDelay> {
        let d: Vec<f64> = delays.iter().copied().filter(|d| d.is_finite() && *d > 0.0).collect();
        if d.is_empty() {
            return None;
        }
        let n = d.len() as f64;
        let mean = d.iter().sum::<f64>() / n;
        let mean_log = d.iter().map(|x| x.ln()).sum::<f64>() / n;
        let loglik = |k: u32| {
            let k = f64::from(k);
            let theta = mean / k;
            // Per sample: (k − 1) ln x − x / θ − k ln θ − ln Γ(k), with ln Γ(k) = ln (k − 1)!.
            let ln_gamma: f64 = (1..k as u32).map(|i| f64::from(i).ln()).sum();
            (k - 1.0) * mean_log - mean / theta - k * theta.ln() - ln_gamma
        };
        let shape = (1..=20).max_by(|a, b| loglik(*a).total_cmp(&loglik(*b)))?;
        Some(GammaDelay { shape, scale: mean / f64::from(shape) })
    }

    /// The delay model after calibration: [`GammaDelay::fit`] from 10 reaction times on, the prior's shape
    /// with the fitted scale from fewer (one or two trials cannot tell the shape), the prior from none.
    pub fn calibrate(prior: GammaDelay, times: &[f64]) -> GammaDelay {
        let usable = times.iter().filter(|d| d.is_finite() && **d > 0.0).count();
        let fitted = if usable >= 10 { GammaDelay::fit(times) } else { prior.fit_scale(times) };
        fitted.unwrap_or(prior)
    }

    /// The maximum-likelihood scale for observed delays at this shape (`mean / shape`).
    pub fn fit_scale(&self, delays: &[f64]) -> Option<GammaDelay> {
        let n = delays.iter().filter(|d| d.is_finite() && **d > 0.0).count();
        if n == 0 {
            return None;
        }
        let mean = delays.iter().filter(|d| d.is_finite() && **d > 0.0).sum::<f64>() / n as f64;
        Some(GammaDelay { shape: self.shape, scale: mean / self.shape as f64 })
    }
}

/// How a simulated teacher behaves.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TeacherParams {
    /// Probability that a given piece of feedback is right (C).
    pub consistency: f64,
    /// Probability of giving feedback on a decision (L).
    pub rate: f64,
    /// Response delay.
    pub delay: GammaDelay,
    /// From this episode on, the teacher is intentionally wrong (says the opposite), until `wrong_until`.
    pub wrong_from: Option<usize>,
    /// End (exclusive) of the wrong period.
    pub wrong_until: Option<usize>,
    /// From this episode on, the teacher is gone: no more feedback.
    #[serde(default)]
    pub leaves_after: Option<usize>,
}

impl Default for TeacherParams {
    fn default() -> Self {
        TeacherParams {
            consistency: 0.9,
            rate: 0.3,
            delay: GammaDelay::default(),
            wrong_from: None,
            wrong_until: None,
            leaves_after: None,
        }
    }
}

impl TeacherParams {
    /// Checks the fields.
    pub fn check(&self) -> Result<()> {
        if !(0.0..=1.0).contains(&self.consistency) {
            return Err(param("consistency", format!("{} is not a probability", self.consistency)));
        }
        if !(0.0..=1.0).contains(&self.rate) {
            return Err(param("rate", format!("{} is not a probability", self.rate)));
        }
        self.delay.check()
    }
}

/// One piece of feedback: about the decision made at `decided_at`, arriving at `arrives_at` (seconds).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Feedback {
    /// +1 yes, −1 no.
    pub value: f64,
    /// When the judged decision was made.
    pub decided_at: f64,
    /// When the feedback arrives.
    pub arrives_at: f64,
}

/// What a teacher is shown: one decision of the agent.
#[derive(Clone, Copy)]
pub struct Decision<'a> {
    /// Training episode.
    pub episode: usize,
    /// When the decision was made (seconds of the episode).
    pub time: f64,
    /// Whether the oracle calls the action right (simulated teachers judge by it; people judge by `view`).
    pub right: bool,
    /// What a person sees: the state and the action, drawn as text (drawn only when asked for).
    pub view: &'a dyn Fn() -> String,
}

/// Someone who watches decisions and sometimes says yes or no: a [`SimulatedTeacher`] or a person at a
/// terminal (the `hri feedback teach` command). `None` when they say nothing; [`TeacherAction::Quit`] ends
/// the session.
pub trait Teacher {
    /// Watches one decision.
    fn watch(&mut self, decision: &Decision<'_>, rng: &mut dyn rand::Rng) -> TeacherAction;

    /// One calibration trial: the seconds from a cue to the teacher's response, which the learner fits its
    /// delay model to ([`GammaDelay::fit`]). `None`: no measurement (the learner keeps its prior).
    fn reaction_time(&mut self, _rng: &mut dyn rand::Rng) -> Option<f64> {
        None
    }

    /// Whether the game waits for this teacher's answer before going on (a person at a terminal): then every
    /// answer is about the decision on screen and the learner gives it all the credit, whatever the delay.
    fn turn_based(&self) -> bool {
        false
    }
}

/// A teacher's response to one decision.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TeacherAction {
    /// Feedback, arriving later.
    Say(Feedback),
    /// Nothing this time.
    Silent,
    /// The teacher ends the session.
    Quit,
}

impl Teacher for SimulatedTeacher {
    fn watch(&mut self, d: &Decision<'_>, rng: &mut dyn rand::Rng) -> TeacherAction {
        match SimulatedTeacher::watch(self, d.episode, d.time, 0, usize::from(!d.right), rng) {
            Some(f) => TeacherAction::Say(f),
            None => TeacherAction::Silent,
        }
    }

    fn reaction_time(&mut self, rng: &mut dyn rand::Rng) -> Option<f64> {
        Some(self.params.delay.sample(rng))
    }
}

/// Several teachers watching the same agent, each with its own consistency, rate and delay (a family in
/// front of the robot, say): every one of them may answer a decision; their answers arrive in delay order.
/// Calibration asks each in turn, so the fitted delay model is the mixture of theirs.
#[derive(Clone, Debug)]
pub struct TeacherPanel {
    /// The teachers.
    pub teachers: Vec<SimulatedTeacher>,
    pending: Vec<Feedback>,
    next: usize,
}

impl TeacherPanel {
    /// A panel; at least one teacher, each checked.
    pub fn new(teachers: Vec<TeacherParams>) -> Result<Self> {
        if teachers.is_empty() {
            return Err(param("teachers", "a panel needs at least one teacher"));
        }
        for t in &teachers {
            t.check()?;
        }
        Ok(Self {
            teachers: teachers.into_iter().map(|params| SimulatedTeacher { params }).collect(),
            pending: vec![],
            next: 0,
        })
    }
}

impl Teacher for TeacherPanel {
    fn watch(&mut self, d: &Decision<'_>, rng: &mut dyn rand::Rng) -> TeacherAction {
        // Everyone who speaks up is queued; one answer is handed over per decision, earliest first, so that
        // the learner's one-answer-per-decision interface still gets all of them in time order.
        for t in &self.teachers {
            if let Some(f) = SimulatedTeacher::watch(t, d.episode, d.time, 0, usize::from(!d.right), rng) {
                self.pending.push(f);
            }
        }
        self.pending.sort_by(|a, b| b.arrives_at.total_cmp(&a.arrives_at));
        match self.pending.pop() {
            Some(f) => TeacherAction::Say(f),
            None => TeacherAction::Silent,
        }
    }

    fn reaction_time(&mut self, rng: &mut dyn rand::Rng) -> Option<f64> {
        let t = &self.teachers[self.next % self.teachers.len()];
        self.next += 1;
        Some(t.params.delay.sample(rng))
    }
}

/// A simulated teacher judging actions against an oracle's.
#[derive(Clone, Debug)]
pub struct SimulatedTeacher {
    /// Its behaviour.
    pub params: TeacherParams,
}

impl SimulatedTeacher {
    /// Watches a decision at time `now` in episode `episode`: the agent took `action`, the oracle would take
    /// `oracle`. Returns the feedback it will give, if any.
    pub fn watch<R: Rng + ?Sized>(
        &self,
        episode: usize,
        now: f64,
        action: usize,
        oracle: usize,
        rng: &mut R,
    ) -> Option<Feedback> {
        if self.params.leaves_after.is_some_and(|l| episode >= l) {
            return None;
        }
        if rng.random::<f64>() >= self.params.rate {
            return None;
        }
        let truth = if action == oracle { 1.0 } else { -1.0 };
        let right = rng.random::<f64>() < self.params.consistency;
        let adversarial = self.params.wrong_from.is_some_and(|f| episode >= f)
            && self.params.wrong_until.is_none_or(|u| episode < u);
        let value = if right != adversarial { truth } else { -truth };
        Some(Feedback { value, decided_at: now, arrives_at: now + self.params.delay.sample(rng) })
    }
}

/// Feedback on its way to a learner: queued when the teacher gives it, delivered once it has arrived, each
/// piece spread over the decisions it may refer to by [`credit`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FeedbackQueue {
    pending: Vec<Feedback>,
}

impl FeedbackQueue {
    /// Queues a piece of feedback.
    pub fn push(&mut self, f: Feedback) {
        self.pending.push(f);
    }

    /// Delivers, in the order given, every piece that has arrived by `now` (decisions made at `times`, the
    /// delay model `delay` for credit): `learn(decision, value, credit)` for each decision whose credit
    /// exceeds 10⁻⁶. Returns how many pieces were delivered; the rest stay queued.
    pub fn deliver(
        &mut self,
        now: f64,
        times: &[f64],
        delay: Option<&GammaDelay>,
        mut learn: impl FnMut(usize, f64, f64),
    ) -> usize {
        let mut delivered = 0;
        let mut left = Vec::new();
        for f in self.pending.drain(..) {
            if f.arrives_at > now {
                left.push(f);
                continue;
            }
            for (i, c) in credit(times, f.arrives_at, delay).into_iter().enumerate() {
                if c > 1e-6 {
                    learn(i, f.value, c);
                }
            }
            delivered += 1;
        }
        self.pending = left;
        delivered
    }
}

/// The delay model for credit: [`GammaDelay::calibrate`] on `trials` reaction times of `teacher` (the prior
/// when it gives none).
pub fn calibrated_delay(
    teacher: &mut dyn Teacher,
    trials: usize,
    prior: GammaDelay,
    rng: &mut dyn rand::Rng,
) -> GammaDelay {
    let times: Vec<f64> = (0..trials).filter_map(|_| teacher.reaction_time(rng)).collect();
    GammaDelay::calibrate(prior, &times)
}

/// Spreads one piece of feedback over the decisions made at `times` (ascending; the last one still current
/// when it arrives): decision `i` gets the probability that the delay falls while it was the current one,
/// `F(t_arrive − t_i) − F(t_arrive − t_{i+1})`, normalised. Without a delay model, the current decision gets
/// all of it.
pub fn credit(times: &[f64], arrives_at: f64, delay: Option<&GammaDelay>) -> Vec<f64> {
    let n = times.iter().take_while(|&&t| t <= arrives_at).count();
    let mut out = vec![0.0; times.len()];
    if n == 0 {
        return out;
    }
    let Some(delay) = delay else {
        out[n - 1] = 1.0;
        return out;
    };
    for i in 0..n {
        let start = times[i];
        let end = if i + 1 < n { times[i + 1] } else { arrives_at };
        out[i] = delay.cdf(arrives_at - start) - delay.cdf(arrives_at - end);
    }
    let z: f64 = out.iter().sum();
    if z > 0.0 {
        out.iter_mut().for_each(|c| *c /= z);
    } else {
        out[n - 1] = 1.0;
    }
    out
}
