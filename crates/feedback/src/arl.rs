//! Augmented RL: merging the environment's reward R with a human's feedback H ([`Merge`]), and the
//! training loop that runs R only, H only (TAMER-style) or the ARL merge with or without gamma credit
//! assignment on Keepaway ([`train_keepaway_arl`]).
//!
//! The merge chooses `argmax_a w_r · n(Q_R(s, ·))_a + w_h · n(Ĥ(s, ·))_a`, where `n` centres a vector of
//! action values and scales it to [−1, 1], so both signals share a range. After each episode the weights
//! move a step towards `w_h / w_r = ρ · e^tilt`: ρ is H's reliability judged by its agreement with R
//! ([`AgreementReliability`]: agreement beyond chance against the best level it has reached, so a teacher
//! who turns wrong drives ρ to 0 and H's weight away), and the tilt is each signal's measured
//! contribution to the performance measure (how the episode length, against its running mean, went with
//! following H rather than R where they disagreed). A fully reliable H weighs as much as R.
//!
//! While the teacher gives feedback, ARL offers its policy's feedback side (the feedback model and the
//! merge weights) to a [`PolicyArchive`] of the top N every few dozen episodes; once no feedback has come
//! for a few episodes, each episode is played by a policy drawn from the archive, the current one among
//! them, in proportion to its performance. A kept policy acts on the current reward learner's values, which
//! go on learning from every episode: a frozen copy of old values would play worse than they do now.

use hri_report::argmax;
use rand::{Rng, RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

use crate::env::Env;
use crate::error::{Result, param};
use crate::keepaway::Keepaway;
use crate::learn::{FeedbackCounts, FeedbackModel, SarsaLambda, SarsaParams, TileCoder};
use crate::teacher::{FeedbackQueue, GammaDelay, SimulatedTeacher, TeacherParams, calibrated_delay};

/// Which signals drive the agent.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// The environment's reward only (Sarsa).
    ROnly,
    /// Human feedback only: act on the learned Ĥ (TAMER).
    HOnly,
    /// The ARL merge, feedback credited to the decision current when it arrives.
    Arl,
    /// The ARL merge with gamma-distributed credit over past decisions.
    ArlGamma,
    /// TAMER+RL's action biasing (Knox and Stone 2010): `argmax n(Q_R) + β n(Ĥ)` with β annealed from 1 by
    /// a factor per episode ([`ArlParams::bias_decay`]), no weight revision, gamma credit for Ĥ.
    TamerRl,
    /// Policy Shaping (Advise; Griffith et al. 2013): `argmax softmax(Q_R / τ) · π_h` with the feedback
    /// policy from credited yes/no counts and the teacher's consistency, gamma credit.
    PolicyShaping,
}

impl Method {
    /// The series name.
    pub fn name(self) -> &'static str {
        match self {
            Method::ROnly => "r_only",
            Method::HOnly => "h_only",
            Method::Arl => "arl",
            Method::ArlGamma => "arl_gamma",
            Method::TamerRl => "tamer_rl",
            Method::PolicyShaping => "policy_shaping",
        }
    }
}

/// The merge weights and how fast they move.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Merge {
    /// Weight of the reward-based values.
    pub w_r: f64,
    /// Weight of the feedback model.
    pub w_h: f64,
    /// Step of the weight revision.
    pub eta: f64,
}

impl Default for Merge {
    fn default() -> Self {
        Merge { w_r: 0.5, w_h: 0.5, eta: 0.05 }
    }
}

/// The largest distance of a value from the mean.
pub(crate) fn spread(v: &[f64]) -> f64 {
    let mean = v.iter().sum::<f64>() / v.len().max(1) as f64;
    v.iter().map(|x| (x - mean).abs()).fold(0.0, f64::max)
}

/// Centred and scaled into [−1, 1] by the spread (all zero when the values are equal).
pub(crate) fn normalise(v: &[f64]) -> Vec<f64> {
    let mean = v.iter().sum::<f64>() / v.len().max(1) as f64;
    let s = spread(v);
    if s > 1e-12 { v.iter().map(|x| (x - mean) / s).collect() } else { vec![0.0; v.len()] }
}

/// The least weight either signal keeps: the revision stops there, so a signal written off can still
/// come back.
const WEIGHT_FLOOR: f64 = 0.05;

impl Merge {
    /// Weights held at `w_h` (and `w_r = 1 − w_h`), never revised (`eta` 0): the ablation that shows what
    /// the weight revision is worth.
    pub fn fixed(w_h: f64) -> Self {
        Merge { w_r: 1.0 - w_h, w_h, eta: 0.0 }
    }

    /// Checks the fields: both weights within the revision's bounds [0.05, 0.95] and summing to 1, the step
    /// in [0, 1].
    pub fn check(&self) -> Result<()> {
        for (name, w) in [("merge.w_h", self.w_h), ("merge.w_r", self.w_r)] {
            if !(WEIGHT_FLOOR..=1.0 - WEIGHT_FLOOR).contains(&w) {
                let bounds = format!("[{WEIGHT_FLOOR}, {}]", 1.0 - WEIGHT_FLOOR);
                return Err(param(name, format!("{w} must be in {bounds}, where the revision keeps it")));
            }
        }
        if (self.w_h + self.w_r - 1.0).abs() > 1e-9 {
            return Err(param("merge.w_r", format!("{} + {} must sum to 1", self.w_h, self.w_r)));
        }
        if !(0.0..=1.0).contains(&self.eta) {
            return Err(param("merge.eta", format!("{} must be in [0, 1] (0: weights held)", self.eta)));
        }
        Ok(())
    }

    /// The merged choice.
    pub fn choose(&self, q: &[f64], h: &[f64]) -> usize {
        let (q, h) = (normalise(q), normalise(h));
        let merged: Vec<f64> = q.iter().zip(&h).map(|(a, b)| self.w_r * a + self.w_h * b).collect();
        argmax(&merged)
    }

    /// Moves the weights a step (`eta`) towards the ratio `w_h / w_r = reliability · e^tilt`: H weighs as
    /// much as R when it is fully reliable and down to the floor (0.05) when it is not at all, and `tilt`
    /// (from the performance measure, clamped to ±1) leans either way.
    pub fn revise_towards(&mut self, reliability: f64, tilt: f64) {
        let ratio = reliability.clamp(0.0, 1.0) * tilt.clamp(-1.0, 1.0).exp();
        let target = ratio / (1.0 + ratio);
        self.w_h = (self.w_h + self.eta * (target - self.w_h)).clamp(WEIGHT_FLOOR, 1.0 - WEIGHT_FLOOR);
        self.w_r = 1.0 - self.w_h;
    }

    /// Revises the weights of a merge whose policy is differentiable in `log(w_h / w_r)`: `contribution`
    /// is the policy-gradient estimate of the performance's slope along it (scale-free, clamped to ±1);
    /// `agreement` is how well H agreed with R this episode and `expected` the level it is compared with.
    pub fn revise_by_gradient(&mut self, agreement: f64, expected: f64, contribution: f64) {
        let push = (agreement - expected) + contribution.clamp(-1.0, 1.0);
        let log_ratio = (self.w_h / self.w_r).ln() + self.eta * push;
        let ratio = log_ratio.exp();
        self.w_h = (ratio / (1.0 + ratio)).clamp(WEIGHT_FLOOR, 1.0 - WEIGHT_FLOOR);
        self.w_r = 1.0 - self.w_h;
    }
}

/// Cohen's kappa of two choosers: their `agreement` beyond the `chance` level, scaled so that full
/// agreement is 1 and chance is 0.
pub(crate) fn kappa(agreement: f64, chance: f64) -> f64 {
    (agreement - chance) / (1.0 - chance).max(1e-9)
}

/// How reliable the feedback model is, judged by how well its preferred actions agree with the reward
/// learner's: Cohen's kappa (agreement beyond chance) of the two, followed by a fast running mean and
/// compared with the best level a slow running mean has reached. While the two signals agree as well as
/// they ever have, H is fully reliable (1); a teacher who turns wrong teaches a model that disagrees, and
/// the reliability falls towards 0 as the agreement falls towards chance. Until their agreement has once
/// been fair (the slow mean at kappa 0.2) there is no evidence against H, so it counts as reliable: before
/// R has learned anything the two agree only by chance, and an R that disagrees with the teacher from the
/// start may be the one that is wrong (then only the measured contribution moves the weights).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AgreementReliability {
    fast: f64,
    slow: f64,
    best: f64,
    /// The running means' steps per episode (0.1 and 0.02 by default: episodes by the thousand).
    #[serde(default = "default_fast_rate")]
    fast_rate: f64,
    #[serde(default = "default_slow_rate")]
    slow_rate: f64,
}

fn default_fast_rate() -> f64 {
    0.1
}

fn default_slow_rate() -> f64 {
    0.02
}

impl Default for AgreementReliability {
    fn default() -> Self {
        Self::with_rates(default_fast_rate(), default_slow_rate())
    }
}

impl AgreementReliability {
    /// A record whose fast and slow running means take these steps per episode (clamped to (0, 1]):
    /// larger where episodes are few (a robot's missions in a week).
    pub fn with_rates(fast: f64, slow: f64) -> Self {
        let step = |r: f64| if r.is_finite() { r.clamp(1e-6, 1.0) } else { 0.1 };
        AgreementReliability { fast: 0.0, slow: 0.0, best: 0.0, fast_rate: step(fast), slow_rate: step(slow) }
    }

    /// Folds in one episode's agreement (fraction of decisions where both preferred the same action;
    /// `chance` is the fraction expected of unrelated choices) and returns the reliability in [0, 1].
    pub fn observe(&mut self, agreement: f64, chance: f64) -> f64 {
        let kappa = kappa(agreement, chance).clamp(-1.0, 1.0);
        // Both means start at chance level (kappa 0), so a first episode's lucky agreement is no record.
        let fast = (1.0 - self.fast_rate) * self.fast + self.fast_rate * kappa;
        let slow = (1.0 - self.slow_rate) * self.slow + self.slow_rate * kappa;
        (self.fast, self.slow) = (fast, slow);
        self.best = self.best.max(slow);
        // Agreement that has never been established is no evidence either way: H may disagree with an R
        // that has learned little, or learned wrongly (a reward learner stuck in a poor policy disagrees with
        // a good teacher from the start, and trusting it would lock H out for good).
        if self.best < ESTABLISHED { 1.0 } else { (fast / self.best).clamp(0.0, 1.0) }
    }
}

/// The level of agreement (kappa of a slow running mean) from which H's agreement with R counts as
/// established and a fall from it as evidence against H: 0.2, where "slight" agreement ends and "fair" begins
/// on Landis and Koch's scale (1977). Below it nothing has been established: a reward learner that never
/// agreed with the teacher may be the one that is wrong.
const ESTABLISHED: f64 = 0.2;

/// How strongly the measured contribution (a running mean of relative episode length times the share of
/// decisions that followed H over R) tilts the merge's log weight ratio.
const CONTRIBUTION_SCALE: f64 = 20.0;

/// Parameters of an ARL run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ArlParams {
    /// Which signals drive the agent.
    pub method: Method,
    /// The reward learner.
    pub sarsa: SarsaParams,
    /// The simulated teacher.
    pub teacher: TeacherParams,
    /// Learning rate of the feedback model.
    pub h_step: f64,
    /// Initial merge weights and their step.
    pub merge: Merge,
    /// TAMER+RL: β is multiplied by this after each episode.
    pub bias_decay: f64,
    /// Calibration trials before training: the methods with gamma credit fit their delay model by maximum
    /// likelihood to the teacher's reaction times ([`GammaDelay::calibrate`]).
    pub calibration_trials: usize,
    /// The delay model used for credit when calibration gives nothing.
    pub delay_prior: GammaDelay,
    /// ARL: the best policies kept for when no feedback is present ([`PolicyArchive`]; 0: none kept).
    #[serde(default = "default_top_n")]
    pub top_n: usize,
    /// ARL: a policy is offered to the archive every this many episodes with feedback, scored by their
    /// mean length.
    #[serde(default = "default_snapshot_every")]
    pub snapshot_every: usize,
    /// ARL: after this many episodes in a row without feedback, the teacher is taken to be absent and each
    /// episode is played by a policy drawn from the archive (the current one among them) in proportion to
    /// its performance.
    #[serde(default = "default_absent_after")]
    pub absent_after: usize,
}

fn default_top_n() -> usize {
    5
}

fn default_snapshot_every() -> usize {
    50
}

fn default_absent_after() -> usize {
    3
}

impl Default for ArlParams {
    fn default() -> Self {
        ArlParams {
            method: Method::Arl,
            sarsa: SarsaParams::default(),
            teacher: TeacherParams::default(),
            h_step: 0.2,
            merge: Merge::default(),
            bias_decay: 0.999,
            calibration_trials: 30,
            delay_prior: GammaDelay { shape: 2, scale: 0.5 },
            top_n: default_top_n(),
            snapshot_every: default_snapshot_every(),
            absent_after: default_absent_after(),
        }
    }
}

impl ArlParams {
    /// Checks the fields.
    pub fn check(&self) -> Result<()> {
        self.sarsa.check()?;
        self.teacher.check()?;
        if !(self.bias_decay > 0.0 && self.bias_decay <= 1.0) {
            return Err(param("bias_decay", format!("{} must be in (0, 1]", self.bias_decay)));
        }
        if !(self.h_step > 0.0 && self.h_step <= 1.0) {
            return Err(param("h_step", format!("{} must be in (0, 1]", self.h_step)));
        }
        if self.snapshot_every == 0 {
            return Err(param("snapshot_every", "must be at least 1 episode"));
        }
        if self.absent_after == 0 {
            return Err(param("absent_after", "must be at least 1 episode"));
        }
        self.merge.check()?;
        self.delay_prior.check()
    }
}

/// One kept policy: the feedback model and the merge weights it acted with, and how long its episodes
/// last (it acts on the current reward learner's values).
#[derive(Clone, Debug)]
struct ArchivedPolicy {
    h: FeedbackModel,
    merge: Merge,
    score: f64,
    episode: usize,
}

/// The best policies met while a teacher gave feedback, for when none is present: ARL then invokes them
/// in proportion to their performance (mean episode length) instead of leaning on one current policy
/// whose feedback model no longer learns. Each invocation updates the invoked policy's score (a running
/// mean), so policies that do worse without their teacher are drawn less.
#[derive(Clone, Debug, Default)]
pub struct PolicyArchive {
    capacity: usize,
    entries: Vec<ArchivedPolicy>,
}

impl PolicyArchive {
    /// An archive keeping at most `capacity` policies.
    pub fn new(capacity: usize) -> Self {
        PolicyArchive { capacity, entries: Vec::new() }
    }

    /// Policies kept.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// Whether none is kept.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// The kept policies' (episode offered, score), best first.
    pub fn scores(&self) -> Vec<(usize, f64)> {
        self.entries.iter().map(|e| (e.episode, e.score)).collect()
    }

    /// Offers a policy with its measured performance; kept when it is among the best `capacity`.
    fn offer(&mut self, h: &FeedbackModel, merge: &Merge, score: f64, episode: usize) {
        if self.capacity == 0 || !score.is_finite() {
            return;
        }
        if self.entries.len() == self.capacity && self.entries.last().is_some_and(|w| w.score >= score) {
            return;
        }
        self.entries.push(ArchivedPolicy { h: h.clone(), merge: merge.clone(), score, episode });
        self.entries.sort_by(|a, b| b.score.total_cmp(&a.score));
        self.entries.truncate(self.capacity);
    }

    /// Draws the policy for an episode in proportion to performance: `Some(i)` a kept one, `None` the
    /// current one (of score `current`).
    fn draw<R: Rng + ?Sized>(&self, current: f64, rng: &mut R) -> Option<usize> {
        let total = current.max(0.0) + self.entries.iter().map(|e| e.score.max(0.0)).sum::<f64>();
        if total.is_nan() || total <= 0.0 {
            return None;
        }
        let mut u = rng.random::<f64>() * total;
        for (i, e) in self.entries.iter().enumerate() {
            u -= e.score.max(0.0);
            if u < 0.0 {
                return Some(i);
            }
        }
        None
    }

    /// Folds an invoked policy's episode length into its score.
    fn update(&mut self, i: usize, length: f64) {
        if let Some(e) = self.entries.get_mut(i) {
            e.score = 0.9 * e.score + 0.1 * length;
        }
    }
}

/// What a run recorded per episode.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ArlRun {
    /// Episode lengths, seconds.
    pub durations: Vec<f64>,
    /// `w_r` after each episode.
    pub w_r: Vec<f64>,
    /// `w_h` after each episode.
    pub w_h: Vec<f64>,
    /// Feedback signals received.
    pub feedback: usize,
    /// The delay model used for credit (fitted in calibration; `None` for methods without gamma credit).
    pub delay: Option<GammaDelay>,
    /// Episodes played by a kept policy from the archive (the teacher absent).
    #[serde(default)]
    pub archived_episodes: usize,
    /// Episodes played with the teacher taken to be absent.
    #[serde(default)]
    pub absent_episodes: usize,
}

#[derive(Default)]
struct Counts {
    agree: usize,
    follow_r: usize,
    follow_h: usize,
}

/// One decision: ε-greedy on the method's signal (or the merge), counting agreement and which signal's
/// preferred action was taken.
fn decide(
    params: &ArlParams,
    learner: &mut SarsaLambda,
    hmodel: &FeedbackModel,
    counts_h: &FeedbackCounts,
    merge: &Merge,
    rng: &mut Xoshiro256PlusPlus,
    x: &[f64],
    counts: &mut Counts,
) -> usize {
    let q = learner.values(x);
    let h = if params.method == Method::PolicyShaping {
        counts_h.policy(x, params.teacher.consistency)
    } else {
        hmodel.predict(x)
    };
    let (best_r, best_h) = (argmax(&q), argmax(&h));
    let greedy = match params.method {
        Method::ROnly => best_r,
        Method::HOnly => best_h,
        Method::Arl | Method::ArlGamma | Method::TamerRl => merge.choose(&q, &h),
        Method::PolicyShaping => {
            // Boltzmann over Q (temperature 0.2 s) times the feedback policy.
            let top = q.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
            let pr: Vec<f64> = q.iter().map(|v| ((v - top) / 0.2).exp()).collect();
            argmax(&pr.iter().zip(&h).map(|(a, b)| a * b).collect::<Vec<_>>())
        }
    };
    let a = if rng.random::<f64>() < params.sarsa.epsilon { rng.random_range(0..3) } else { greedy };
    counts.agree += usize::from(best_r == best_h);
    counts.follow_r += usize::from(a == best_r);
    counts.follow_h += usize::from(a == best_h);
    a
}

/// Trains a Keepaway keeper with the chosen signals for `episodes` episodes from `seed`. The teacher judges
/// each decision against `oracle`'s greedy action.
pub fn train_keepaway_arl(
    params: &ArlParams,
    oracle: &mut SarsaLambda,
    episodes: usize,
    seed: u64,
) -> Result<ArlRun> {
    params.check()?;
    let mut env = Keepaway::new();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed ^ 0xa71);
    let mut learner = SarsaLambda::new(TileCoder::keepaway(), 3, params.sarsa.clone())?;
    let mut hmodel = FeedbackModel::new(TileCoder::keepaway(), 3, params.h_step);
    let mut counts_h = FeedbackCounts::new(TileCoder::keepaway(), 3);
    let teacher = SimulatedTeacher { params: params.teacher.clone() };
    let mut merge = params.merge.clone();
    let uses_r = params.method != Method::HOnly;
    let gamma =
        matches!(params.method, Method::ArlGamma | Method::TamerRl | Method::PolicyShaping).then(|| {
            calibrated_delay(&mut teacher.clone(), params.calibration_trials, params.delay_prior, &mut rng)
        });
    if params.method == Method::TamerRl {
        // Action biasing as a merge with fixed relative weights: w_r = 1/(1+β), w_h = β/(1+β), β from 1.
        merge.w_r = 0.5;
        merge.w_h = 0.5;
    }
    let mut beta = 1.0;
    let mut run = ArlRun { delay: gamma, ..ArlRun::default() };
    let mut mean_len: Option<f64> = None;
    let archiving = matches!(params.method, Method::Arl | Method::ArlGamma) && params.top_n > 0;
    let mut archive = PolicyArchive::new(if archiving { params.top_n } else { 0 });
    let mut quiet_episodes = 0usize;
    let mut reliability = AgreementReliability::default();
    let mut contribution = 0.0;
    let (mut window, mut current_score): (Vec<f64>, Option<f64>) = (Vec::new(), None);
    for e in 0..episodes {
        // No feedback for a while: the teacher is taken to be absent, and a kept policy may play.
        let absent = archiving && quiet_episodes >= params.absent_after;
        let pick =
            if absent { archive.draw(current_score.or(mean_len).unwrap_or(0.0), &mut rng) } else { None };
        let feedback_before = run.feedback;
        let obs = env.reset(seed.wrapping_mul(1_000_003).wrapping_add(e as u64));
        let (mut times, mut xs, mut acts): (Vec<f64>, Vec<[f64; 13]>, Vec<usize>) = (vec![], vec![], vec![]);
        let mut queue = FeedbackQueue::default();
        let (mut agree, mut follow_r, mut follow_h) = (0usize, 0usize, 0usize);
        let mut deliver = |queue: &mut FeedbackQueue,
                           now: f64,
                           times: &[f64],
                           xs: &[[f64; 13]],
                           acts: &[usize],
                           hmodel: &mut FeedbackModel,
                           counts_h: &mut FeedbackCounts| {
            run.feedback += queue.deliver(now, times, gamma.as_ref(), |i, value, c| {
                hmodel.learn(&xs[i], acts[i], value, c);
                counts_h.add(&xs[i], acts[i], value, c);
            });
        };
        if !env.legal_actions().is_empty() {
            let mut counts = Counts::default();
            let mut x = obs.vars;
            // The acting policy: a kept feedback model and weights when drawn, else the current ones; both
            // act on the current reward learner's values.
            let act = |learner: &mut SarsaLambda,
                       hmodel: &FeedbackModel,
                       counts_h: &FeedbackCounts,
                       merge: &Merge,
                       rng: &mut Xoshiro256PlusPlus,
                       x: &[f64],
                       counts: &mut Counts| match pick {
                Some(i) => {
                    let kept = &archive.entries[i];
                    decide(params, learner, &kept.h, counts_h, &kept.merge, rng, x, counts)
                }
                None => decide(params, learner, hmodel, counts_h, merge, rng, x, counts),
            };
            let mut a = act(&mut learner, &hmodel, &counts_h, &merge, &mut rng, &x, &mut counts);
            if uses_r {
                learner.start_with(&x, a);
            }
            loop {
                let now = env.seconds();
                if let Some(f) = teacher.watch(e, now, a, oracle.greedy(&x), &mut rng) {
                    queue.push(f);
                }
                times.push(now);
                xs.push(x);
                acts.push(a);
                let t = env.step(a)?;
                deliver(&mut queue, env.seconds(), &times, &xs, &acts, &mut hmodel, &mut counts_h);
                if t.terminated || t.truncated {
                    if uses_r {
                        learner.end(t.reward);
                    }
                    break;
                }
                x = t.obs.vars;
                a = act(&mut learner, &hmodel, &counts_h, &merge, &mut rng, &x, &mut counts);
                if uses_r {
                    learner.step_with(t.reward, t.duration, &x, a);
                }
            }
            (agree, follow_r, follow_h) = (counts.agree, counts.follow_r, counts.follow_h);
        }
        // Feedback still on its way refers to this episode's decisions.
        deliver(&mut queue, f64::INFINITY, &times, &xs, &acts, &mut hmodel, &mut counts_h);
        let len = env.seconds();
        let decisions = times.len().max(1) as f64;
        let gain = mean_len.map_or(0.0, |m| (len - m) / m.max(1e-9));
        mean_len = Some(mean_len.map_or(len, |m| 0.95 * m + 0.05 * len));
        if params.method == Method::TamerRl {
            beta *= params.bias_decay;
            merge.w_r = 1.0 / (1.0 + beta);
            merge.w_h = beta / (1.0 + beta);
        }
        // The archive: policies offered while the teacher is present, scores updated when they play.
        let heard = run.feedback > feedback_before;
        quiet_episodes = if heard { 0 } else { quiet_episodes + 1 };
        if absent {
            run.absent_episodes += 1;
        }
        match pick {
            Some(i) => {
                archive.update(i, len);
                run.archived_episodes += 1;
            }
            None => current_score = Some(current_score.map_or(len, |s| 0.9 * s + 0.1 * len)),
        }
        if archiving && !absent {
            window.push(len);
            if window.len() == params.snapshot_every {
                let score = window.iter().sum::<f64>() / window.len() as f64;
                archive.offer(&hmodel, &merge, score, e);
                window.clear();
            }
        }
        if matches!(params.method, Method::Arl | Method::ArlGamma) && !absent {
            let rho = reliability.observe(agree as f64 / decisions, 1.0 / 3.0);
            // Each signal's measured contribution: how the episode's length (relative to the running
            // mean) went with following H rather than R where they disagreed, averaged over a hundred
            // episodes or so.
            let c = gain.clamp(-1.0, 1.0) * (follow_h as f64 - follow_r as f64) / decisions;
            contribution = 0.99 * contribution + 0.01 * c;
            merge.revise_towards(rho, CONTRIBUTION_SCALE * contribution);
        }
        run.durations.push(len);
        run.w_r.push(merge.w_r);
        run.w_h.push(merge.w_h);
    }
    Ok(run)
}

#[cfg(test)]
mod archive_tests {
    use super::*;

    #[test]
    fn the_archive_keeps_the_best_and_draws_in_proportion_to_performance() {
        let h = FeedbackModel::new(TileCoder::keepaway(), 3, 0.2);
        let mut archive = PolicyArchive::new(2);
        for (e, score) in [(0, 1.0), (1, 3.0), (2, 2.0), (3, 0.5), (4, f64::NAN)] {
            archive.offer(&h, &Merge::default(), score, e);
        }
        assert_eq!(archive.scores(), vec![(1, 3.0), (2, 2.0)]);
        // Scores 3 and 2 against a current policy of 5: drawn about 30%, 20% and 50% of the time.
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
        let mut counts = [0usize; 3];
        for _ in 0..10_000 {
            counts[archive.draw(5.0, &mut rng).map_or(2, |i| i)] += 1;
        }
        let share = |i: usize| counts[i] as f64 / 10_000.0;
        assert!(
            (share(0) - 0.3).abs() < 0.02 && (share(1) - 0.2).abs() < 0.02 && (share(2) - 0.5).abs() < 0.02
        );
        // A kept policy that plays badly is drawn less.
        for _ in 0..50 {
            archive.update(0, 0.1);
        }
        assert!(archive.scores()[0].1 < 0.2);
        // Nothing kept, or no performance at all: the current policy plays.
        assert_eq!(PolicyArchive::new(0).draw(1.0, &mut rng), None);
        assert_eq!(PolicyArchive::default().draw(0.0, &mut rng), None);
    }

    #[test]
    fn when_the_teacher_leaves_arl_invokes_its_kept_policies_and_replays_exactly() {
        let mut oracle = SarsaLambda::new(TileCoder::keepaway(), 3, SarsaParams::default()).unwrap();
        crate::keepaway::train_keepaway(&mut oracle, 300, 5).unwrap();
        let mut params = ArlParams { method: Method::ArlGamma, snapshot_every: 20, ..ArlParams::default() };
        params.teacher.leaves_after = Some(100);
        let run = train_keepaway_arl(&params, &mut oracle.clone(), 200, 3).unwrap();
        // Three quiet episodes after the teacher's last feedback (in episode 99 or a little before), it is taken
        // to be gone.
        assert!(
            (200 - 100 - params.absent_after..=100).contains(&run.absent_episodes),
            "{}",
            run.absent_episodes
        );
        assert!(run.archived_episodes > 0 && run.archived_episodes <= run.absent_episodes);
        assert_eq!(train_keepaway_arl(&params, &mut oracle.clone(), 200, 3).unwrap(), run);
        // Without an archive nothing is invoked, and R only never keeps one.
        let none = train_keepaway_arl(&ArlParams { top_n: 0, ..params.clone() }, &mut oracle.clone(), 200, 3)
            .unwrap();
        assert_eq!(none.archived_episodes, 0);
        let r =
            train_keepaway_arl(&ArlParams { method: Method::ROnly, ..params.clone() }, &mut oracle, 200, 3)
                .unwrap();
        assert_eq!((r.absent_episodes, r.archived_episodes), (0, 0));
        assert!(
            ArlParams { snapshot_every: 0, ..ArlParams::default() }
                .check()
                .unwrap_err()
                .to_string()
                .contains("snapshot_every")
        );
    }
}
