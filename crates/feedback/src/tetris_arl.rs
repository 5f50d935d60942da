//! Learning Tetris from lines cleared, from a teacher's yes/no, and from both ([`train_tetris_arl`]).
//!
//! The reward learner is a policy gradient on a linear softmax policy over placements,
//! `π(a | s) ∝ exp(θ · φ(s, a))`, where `φ` are the afterstate's [`placement_features`] (Dellacherie's six,
//! scaled to about 1, and a game-over indicator). It learns from the discounted lines cleared after each
//! placement, with a running-mean baseline (REINFORCE; [`PolicyGradient`]).
//!
//! The feedback model `Ĥ(s, a) = w · φ(s, a)` is a linear regression onto the teacher's +1/−1, each
//! example weighted by the credit it gets ([`crate::credit`]). The methods are those of Keepaway
//! ([`Method`]): R only samples from `π`; H only is TAMER (greedy on `Ĥ`); ARL samples from the softmax of
//! `w_r θ·φ + w_h σ n(Ĥ)` (`n` scales the feedback to [−1, 1], `σ` puts it on the policy's logit scale),
//! its weights revised after each episode by [`Merge::revise_by_gradient`]; TAMER+RL biases the logits by
//! `β σ n(Ĥ)` with `β` annealed; Policy Shaping multiplies `π` with Advise's feedback policy from credited
//! counts.
//! In every case the policy gradient is taken through the policy actually followed (the feedback term is a
//! fixed bias of its logits), so the reward learner stays on-policy.
//!
//! The simulated teacher watches one placement every `seconds_per_placement` and calls it right when its
//! Dellacherie score is within `tolerance` of the best placement's.

use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

use crate::arl::{Merge, Method, kappa, normalise, spread};
use crate::env::Env;
use crate::error::{Result, param};
use crate::learn::{FeedbackCounts, TileCoder};
use crate::teacher::{
    Decision, FeedbackQueue, GammaDelay, SimulatedTeacher, Teacher, TeacherAction, TeacherParams,
    calibrated_delay,
};
use crate::tetris::{Afterstate, Tetris, dellacherie_features, dellacherie_score_of, render_placement};
use hri_report::{argmax, softmax};

/// Number of [`placement_features`].
pub const PLACEMENT_FEATURES: usize = 8;

/// The features of a placement's afterstate on a `width` x `height` board: Dellacherie's six divided by
/// scales that make typical values about 1 (landing height / height, eroded cells / 4, row transitions /
/// 2·height, column transitions / width, holes / width, wells / height), 1 if the game is over, and a
/// constant 1 (the feedback model's intercept; it cancels in the softmax policy).
pub fn placement_features(after: &Afterstate) -> [f64; PLACEMENT_FEATURES] {
    scaled_features(after, &dellacherie_features(after))
}

/// [`placement_features`] from Dellacherie's features already computed.
fn scaled_features(after: &Afterstate, d: &[f64; 6]) -> [f64; PLACEMENT_FEATURES] {
    let (w, h) = (after.board.width as f64, after.board.height as f64);
    [
        d[0] / h,
        d[1] / 4.0,
        d[2] / (2.0 * h),
        d[3] / w,
        d[4] / w,
        d[5] / h,
        f64::from(u8::from(after.game_over)),
        1.0,
    ]
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Parameters of the policy-gradient learner.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PgParams {
    /// Step size of the episode's mean gradient.
    pub step: f64,
    /// Discount of the lines cleared after a placement.
    pub discount: f64,
    /// Weight of the newest return in the running-mean baseline.
    pub baseline_rate: f64,
}

impl Default for PgParams {
    fn default() -> Self {
        PgParams { step: 50.0, discount: 0.95, baseline_rate: 0.01 }
    }
}

impl PgParams {
    /// Checks the fields; the error names the bad one.
    pub fn check(&self) -> Result<()> {
        if !(self.step > 0.0 && self.step.is_finite()) {
            return Err(param("pg.step", format!("{} must be a positive number", self.step)));
        }
        if !(0.0..1.0).contains(&self.discount) {
            return Err(param("pg.discount", format!("{} must be in [0, 1)", self.discount)));
        }
        if !(self.baseline_rate > 0.0 && self.baseline_rate <= 1.0) {
            return Err(param("pg.baseline_rate", format!("{} must be in (0, 1]", self.baseline_rate)));
        }
        Ok(())
    }
}

/// REINFORCE on a linear softmax policy over placement features, with a running-mean baseline.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PolicyGradient {
    /// The policy's weights θ.
    pub theta: [f64; PLACEMENT_FEATURES],
    /// Its parameters.
    pub params: PgParams,
    baseline: f64,
    grads: Vec<[f64; PLACEMENT_FEATURES]>,
    aux: Vec<f64>,
    rewards: Vec<f64>,
}

impl PolicyGradient {
    /// A uniform policy (θ = 0).
    pub fn new(params: PgParams) -> Result<Self> {
        params.check()?;
        Ok(Self {
            theta: [0.0; PLACEMENT_FEATURES],
            params,
            baseline: 0.0,
            grads: vec![],
            aux: vec![],
            rewards: vec![],
        })
    }

    /// The policy's logits `θ · φ` for each candidate.
    pub fn logits(&self, features: &[[f64; PLACEMENT_FEATURES]]) -> Vec<f64> {
        features.iter().map(|f| dot(&self.theta, f)).collect()
    }

    /// Records a decision: the candidates' features, the probabilities the followed policy gave them, the
    /// chosen index, `scale = ∂logit/∂(θ·φ)` in that policy, the reward that followed, and `aux`, the
    /// derivative of `log π(a_t | s_t)` with respect to some other parameter of the followed policy (the
    /// ARL merge's weight), whose gradient [`PolicyGradient::end_episode`] returns.
    pub fn record(
        &mut self,
        features: &[[f64; PLACEMENT_FEATURES]],
        probs: &[f64],
        chosen: usize,
        scale: f64,
        reward: f64,
        aux: f64,
    ) {
        let mut g = features[chosen];
        for (f, p) in features.iter().zip(probs) {
            for k in 0..PLACEMENT_FEATURES {
                g[k] -= p * f[k];
            }
        }
        g.iter_mut().for_each(|x| *x *= scale);
        self.grads.push(g);
        self.aux.push(aux);
        self.rewards.push(reward);
    }

    /// Ends the episode: one step along the mean of `(G_t − b) ∇ log π(a_t | s_t)`. Returns the same mean
    /// for the recorded `aux` derivatives, divided by the mean `|G_t − b|` (a scale-free direction).
    pub fn end_episode(&mut self) -> f64 {
        let n = self.rewards.len();
        if n == 0 {
            return 0.0;
        }
        let mut ret = 0.0;
        let mut step = [0.0; PLACEMENT_FEATURES];
        let (mut aux, mut size) = (0.0, 0.0);
        for t in (0..n).rev() {
            ret = self.rewards[t] + self.params.discount * ret;
            let adv = ret - self.baseline;
            for k in 0..PLACEMENT_FEATURES {
                step[k] += adv * self.grads[t][k];
            }
            aux += adv * self.aux[t];
            size += adv.abs();
            self.baseline += self.params.baseline_rate * (ret - self.baseline);
        }
        for k in 0..PLACEMENT_FEATURES {
            self.theta[k] += self.params.step * step[k] / n as f64;
        }
        self.grads.clear();
        self.aux.clear();
        self.rewards.clear();
        if size > 0.0 { aux / size } else { 0.0 }
    }
}

/// Parameters of a Tetris ARL run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TetrisArlParams {
    /// Which signals drive the agent.
    pub method: Method,
    /// Board width.
    pub width: usize,
    /// Board height.
    pub height: usize,
    /// Each game is cut (truncated) after this many placements.
    pub max_placements: u64,
    /// The reward learner.
    pub pg: PgParams,
    /// The simulated teacher (`rate` is per placement).
    pub teacher: TeacherParams,
    /// Seconds the teacher watches each placement (the time axis of the delays).
    pub seconds_per_placement: f64,
    /// The teacher calls a placement right when its Dellacherie score is within this of the best one's.
    pub tolerance: f64,
    /// Learning rate of the feedback model.
    pub h_step: f64,
    /// Logit scale of the feedback term while the policy's own logits are flatter than this.
    pub h_scale: f64,
    /// Initial merge weights and their step.
    pub merge: Merge,
    /// TAMER+RL: β is multiplied by this after each episode.
    pub bias_decay: f64,
    /// The delay model used for credit when calibration gives nothing.
    pub delay_prior: GammaDelay,
    /// Calibration trials before training: the methods with gamma credit fit their delay model by maximum
    /// likelihood to the teacher's reaction times ([`Teacher::reaction_time`], [`GammaDelay::calibrate`]).
    pub calibration_trials: usize,
}

impl Default for TetrisArlParams {
    fn default() -> Self {
        TetrisArlParams {
            method: Method::Arl,
            width: 10,
            height: 10,
            max_placements: 2000,
            pg: PgParams::default(),
            teacher: TeacherParams { rate: 0.1, ..TeacherParams::default() },
            seconds_per_placement: 0.4,
            tolerance: 1.0,
            h_step: 0.2,
            h_scale: 3.0,
            merge: Merge { eta: 0.2, ..Merge::default() },
            bias_decay: 0.99,
            delay_prior: GammaDelay { shape: 2, scale: 0.5 },
            calibration_trials: 30,
        }
    }
}

impl TetrisArlParams {
    /// Checks the fields; the error names the bad one.
    pub fn check(&self) -> Result<()> {
        Tetris::new(self.width, self.height)?;
        self.pg.check()?;
        self.teacher.check()?;
        if self.max_placements == 0 {
            return Err(param("max_placements", "must be at least 1"));
        }
        if !(self.seconds_per_placement > 0.0 && self.seconds_per_placement.is_finite()) {
            return Err(param(
                "seconds_per_placement",
                format!("{} must be positive", self.seconds_per_placement),
            ));
        }
        if !(self.tolerance >= 0.0 && self.tolerance.is_finite()) {
            return Err(param("tolerance", format!("{} must be a non-negative number", self.tolerance)));
        }
        if !(self.h_step > 0.0 && self.h_step <= 1.0) {
            return Err(param("h_step", format!("{} must be in (0, 1]", self.h_step)));
        }
        if !(self.h_scale > 0.0 && self.h_scale.is_finite()) {
            return Err(param("h_scale", format!("{} must be positive", self.h_scale)));
        }
        if !(self.bias_decay > 0.0 && self.bias_decay <= 1.0) {
            return Err(param("bias_decay", format!("{} must be in (0, 1]", self.bias_decay)));
        }
        self.merge.check()?;
        self.delay_prior.check()
    }
}

/// What a Tetris run recorded per game.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TetrisRun {
    /// Lines cleared per game.
    pub lines: Vec<f64>,
    /// Placements per game.
    pub placements: Vec<f64>,
    /// Games cut at the placement limit.
    pub truncated: usize,
    /// `w_r` after each game.
    pub w_r: Vec<f64>,
    /// `w_h` after each game.
    pub w_h: Vec<f64>,
    /// Feedback signals received.
    pub feedback: usize,
    /// The delay model used for credit (fitted in calibration; `None` for methods without gamma credit).
    pub delay: Option<GammaDelay>,
    /// The teacher ended the session before the last game.
    pub quit: bool,
    /// The reward learner's final weights.
    pub theta: [f64; PLACEMENT_FEATURES],
    /// The feedback model's final weights.
    pub h_weights: [f64; PLACEMENT_FEATURES],
}

/// The linear feedback model `Ĥ(φ) = w · φ`, learned by credit-weighted least mean squares.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LinearFeedback {
    /// Its weights.
    pub weights: [f64; PLACEMENT_FEATURES],
}

impl LinearFeedback {
    /// Predicted feedback for a placement.
    pub fn predict(&self, f: &[f64; PLACEMENT_FEATURES]) -> f64 {
        dot(&self.weights, f)
    }

    /// One credited example: `w += step · credit · (value − Ĥ) · φ / |φ|²`.
    pub fn learn(&mut self, f: &[f64; PLACEMENT_FEATURES], value: f64, credit: f64, step: f64) {
        let norm = dot(f, f).max(1e-9);
        let err = value - self.predict(f);
        for k in 0..PLACEMENT_FEATURES {
            self.weights[k] += step * credit * err * f[k] / norm;
        }
    }
}

fn placement_coder() -> Result<TileCoder> {
    // Policy Shaping's counts over placement features: 1-D tilings of each feature, 8 offsets.
    TileCoder::new(
        vec![0.0; PLACEMENT_FEATURES],
        vec![1.5, 4.0, 2.0, 3.0, 3.0, 2.0, 1.0, 1.0],
        vec![0.1, 1.0, 0.1, 0.2, 0.2, 0.2, 0.5, 1.0],
        8,
    )
}

/// Trains a Tetris player with the chosen signals for `games` games from `seed`, taught by the simulated
/// teacher of `params.teacher`, and records each game.
pub fn train_tetris_arl(params: &TetrisArlParams, games: usize, seed: u64) -> Result<TetrisRun> {
    let mut teacher = SimulatedTeacher { params: params.teacher.clone() };
    train_tetris_with(params, games, seed, &mut teacher, &mut |_, _| {})
}

/// [`train_tetris_arl`] with any [`Teacher`] (a person at a terminal, for example), calling `after_game`
/// with the game's index and the record so far after each game. Stops early when the teacher quits.
pub fn train_tetris_with(
    params: &TetrisArlParams,
    games: usize,
    seed: u64,
    teacher: &mut dyn Teacher,
    after_game: &mut dyn FnMut(usize, &TetrisRun),
) -> Result<TetrisRun> {
    params.check()?;
    let mut env = Tetris::new(params.width, params.height)?;
    env.max_placements = Some(params.max_placements);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed ^ 0x7e7_a11);
    let mut pg = PolicyGradient::new(params.pg.clone())?;
    let mut hmodel = LinearFeedback::default();
    let mut counts = FeedbackCounts::new(placement_coder()?, 1);
    let mut merge = params.merge.clone();
    let uses_gamma = matches!(params.method, Method::ArlGamma | Method::TamerRl | Method::PolicyShaping);
    // A turn-based teacher's answers are about the placement on screen: no credit to spread.
    let gamma = (uses_gamma && !teacher.turn_based())
        .then(|| calibrated_delay(teacher, params.calibration_trials, params.delay_prior, &mut rng));
    let uses_r = params.method != Method::HOnly;
    let mut beta = 1.0;
    let mut mean_kappa: Option<f64> = None;
    let mut run = TetrisRun { delay: gamma, ..TetrisRun::default() };
    'games: for g in 0..games {
        env.reset(seed.wrapping_mul(1_000_003).wrapping_add(g as u64));
        let (mut times, mut taken): (Vec<f64>, Vec<[f64; PLACEMENT_FEATURES]>) = (vec![], vec![]);
        let mut queue = FeedbackQueue::default();
        let (mut agree, mut chance) = (0usize, 0.0);
        let mut deliver = |queue: &mut FeedbackQueue,
                           now: f64,
                           times: &[f64],
                           taken: &[[f64; PLACEMENT_FEATURES]],
                           hmodel: &mut LinearFeedback,
                           counts: &mut FeedbackCounts| {
            run.feedback += queue.deliver(now, times, gamma.as_ref(), |i, value, c| {
                hmodel.learn(&taken[i], value, c, params.h_step);
                counts.add(&taken[i], 0, value, c);
            });
        };
        loop {
            let legal = env.legal_actions();
            if legal.is_empty() {
                break;
            }
            let afters: Vec<Afterstate> = legal.iter().filter_map(|&a| env.afterstate(a)).collect();
            if afters.len() != legal.len() {
                break;
            }
            // Dellacherie's features once per candidate: the learner's features and the teacher's oracle score.
            let raw: Vec<[f64; 6]> = afters.iter().map(dellacherie_features).collect();
            let feats: Vec<[f64; PLACEMENT_FEATURES]> =
                afters.iter().zip(&raw).map(|(a, d)| scaled_features(a, d)).collect();
            let q = pg.logits(&feats);
            let h: Vec<f64> = feats.iter().map(|f| hmodel.predict(f)).collect();
            let sigma = spread(&q).max(params.h_scale);
            let nh = normalise(&h);
            let (logits, scale) = match params.method {
                Method::ROnly => (q.clone(), 1.0),
                // TAMER is greedy on Ĥ; random among ties (all tie before any feedback).
                Method::HOnly => {
                    let top = h.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
                    (h.iter().map(|&x| if x >= top - 1e-12 { 0.0 } else { -1e9 }).collect(), 0.0)
                }
                Method::Arl | Method::ArlGamma => {
                    let ratio = merge.w_h / merge.w_r;
                    (q.iter().zip(&nh).map(|(a, b)| a + ratio * sigma * b).collect(), 1.0)
                }
                Method::TamerRl => (q.iter().zip(&nh).map(|(a, b)| a + beta * sigma * b).collect(), 1.0),
                Method::PolicyShaping => {
                    let ph: Vec<f64> =
                        feats.iter().map(|f| counts.factor(f, 0, params.teacher.consistency)).collect();
                    // Advise's per-action factor C^Δ / (C^Δ + (1−C)^Δ) is 1/2 where nothing was said.
                    (q.iter().zip(&ph).map(|(a, p)| a + p.max(1e-12).ln()).collect(), 1.0)
                }
            };
            let probs = softmax(&logits, 1.0);
            let u = rng.random::<f64>();
            let mut acc = 0.0;
            let mut i = probs.len() - 1;
            for (k, p) in probs.iter().enumerate() {
                acc += p;
                if u < acc {
                    i = k;
                    break;
                }
            }
            let (best_r, best_h) = (argmax(&q), argmax(&h));
            agree += usize::from(best_r == best_h);
            chance += 1.0 / legal.len() as f64;
            let scores: Vec<f64> =
                afters.iter().zip(&raw).map(|(a, d)| dellacherie_score_of(d, a.game_over)).collect();
            let best = scores.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
            let right = scores[i] >= best - params.tolerance;
            let now = env.placements() as f64 * params.seconds_per_placement;
            let w = params.width;
            let view = || {
                let a = legal[i];
                let mut s = render_placement(env.board(), env.piece(), a / w, a % w, afters[i].landing_row);
                s.push_str(&format!(
                    "game {}, placement {}, lines {}\n",
                    g + 1,
                    env.placements() + 1,
                    env.lines()
                ));
                s
            };
            match teacher.watch(&Decision { episode: g, time: now, right, view: &view }, &mut rng) {
                TeacherAction::Say(f) => queue.push(f),
                TeacherAction::Silent => {}
                TeacherAction::Quit => {
                    run.quit = true;
                    break 'games;
                }
            }
            times.push(now);
            taken.push(feats[i]);
            let t = env.step(legal[i])?;
            if uses_r {
                // d log π(a) / d log(w_h / w_r) for the merge's logits q + (w_h / w_r) σ n(Ĥ).
                let ratio = merge.w_h / merge.w_r;
                let mean_nh: f64 = probs.iter().zip(&nh).map(|(p, x)| p * x).sum();
                let aux = ratio * sigma * (nh[i] - mean_nh);
                pg.record(&feats, &probs, i, scale, t.reward, aux);
            }
            deliver(
                &mut queue,
                env.placements() as f64 * params.seconds_per_placement,
                &times,
                &taken,
                &mut hmodel,
                &mut counts,
            );
            if t.terminated || t.truncated {
                run.truncated += usize::from(t.truncated);
                break;
            }
        }
        deliver(&mut queue, f64::INFINITY, &times, &taken, &mut hmodel, &mut counts);
        let contribution = if uses_r { pg.end_episode() } else { 0.0 };
        let len = env.lines() as f64;
        let decisions = times.len().max(1) as f64;
        if params.method == Method::TamerRl {
            beta *= params.bias_decay;
        }
        if matches!(params.method, Method::Arl | Method::ArlGamma) {
            // Agreement beyond chance (a kappa), against its running mean: H agreeing with R more than it
            // used to raises w_h, a teacher turning wrong lowers it; steady agreement is neutral.
            let kappa = kappa(agree as f64 / decisions, chance / decisions);
            let expected = *mean_kappa.get_or_insert(kappa);
            merge.revise_by_gradient(kappa, expected, contribution);
            mean_kappa = Some(0.9 * expected + 0.1 * kappa);
        }
        run.lines.push(len);
        run.placements.push(env.placements() as f64);
        run.w_r.push(merge.w_r);
        run.w_h.push(merge.w_h);
        after_game(g, &run);
    }
    run.theta = pg.theta;
    run.h_weights = hmodel.weights;
    Ok(run)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_run() {
        let p = TetrisArlParams { method: Method::ArlGamma, ..TetrisArlParams::default() };
        let a = train_tetris_arl(&p, 5, 3).unwrap();
        let b = train_tetris_arl(&p, 5, 3).unwrap();
        assert_eq!(a, b);
    }

    #[test]
    fn bad_params_name_the_field() {
        let p = TetrisArlParams { tolerance: -1.0, ..TetrisArlParams::default() };
        assert!(train_tetris_arl(&p, 1, 1).unwrap_err().to_string().contains("tolerance"));
    }
}
