//! Augmented RL: merging the environment's reward R with a human's feedback H ([`Merge`]), and the
//! training loop that runs R only, H only (TAMER-style) or the ARL merge with or without gamma credit
//! assignment on Keepaway ([`train_keepaway_arl`]).
//!
//! The merge chooses `argmax_a w_r · n(Q_R(s, ·))_a + w_h · n(Ĥ(s, ·))_a`, where `n` centres a vector of
//! action values and scales it to [−1, 1], so both signals share a range. After each episode the weights
//! move: towards H when H's preferred actions agree with R's more often than chance, and towards the
//! signal whose choices were followed in episodes longer than the running mean (each signal's measured
//! contribution to the performance measure).

use rand::{RngExt, SeedableRng};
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

/// The first index of the largest value.
pub(crate) fn argmax(v: &[f64]) -> usize {
    (0..v.len()).fold(0, |b, a| if v[a] > v[b] { a } else { b })
}

impl Merge {
    /// The merged choice.
    pub fn choose(&self, q: &[f64], h: &[f64]) -> usize {
        let (q, h) = (normalise(q), normalise(h));
        let merged: Vec<f64> = q.iter().zip(&h).map(|(a, b)| self.w_r * a + self.w_h * b).collect();
        argmax(&merged)
    }

    /// Revises the weights after an episode: `agreement` is the fraction of decisions where H's and R's
    /// preferred actions were the same (chance is `1 / actions`), `gain` the episode's length relative to
    /// the running mean (−1..), `follow_r` and `follow_h` the fractions of decisions that took each
    /// signal's preferred action.
    pub fn revise(&mut self, agreement: f64, chance: f64, gain: f64, follow_r: f64, follow_h: f64) {
        let push = (agreement - chance) + gain.clamp(-1.0, 1.0) * (follow_h - follow_r);
        self.w_h = (self.w_h + self.eta * push).clamp(0.05, 0.95);
        self.w_r = 1.0 - self.w_h;
    }

    /// Revises the weights of a merge whose policy is differentiable in `log(w_h / w_r)`: `contribution`
    /// is the policy-gradient estimate of the performance's slope along it (scale-free, clamped to ±1);
    /// `agreement` is how well H agreed with R this episode and `expected` the level it is compared with.
    pub fn revise_by_gradient(&mut self, agreement: f64, expected: f64, contribution: f64) {
        let push = (agreement - expected) + contribution.clamp(-1.0, 1.0);
        let log_ratio = (self.w_h / self.w_r).ln() + self.eta * push;
        let ratio = log_ratio.exp();
        self.w_h = (ratio / (1.0 + ratio)).clamp(0.05, 0.95);
        self.w_r = 1.0 - self.w_h;
    }
}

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
        self.delay_prior.check()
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
    for e in 0..episodes {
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
            let mut a = decide(params, &mut learner, &hmodel, &counts_h, &merge, &mut rng, &x, &mut counts);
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
                a = decide(params, &mut learner, &hmodel, &counts_h, &merge, &mut rng, &x, &mut counts);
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
        if matches!(params.method, Method::Arl | Method::ArlGamma) {
            merge.revise(
                agree as f64 / decisions,
                1.0 / 3.0,
                gain,
                follow_r as f64 / decisions,
                follow_h as f64 / decisions,
            );
        }
        run.durations.push(len);
        run.w_r.push(merge.w_r);
        run.w_h.push(merge.w_h);
    }
    Ok(run)
}
