//! Running episodes: an [`Agent`] (policy + belief updater, or online planner) acting in a [`Generative`]
//! model, with explicit seeds; evaluation over many episodes in parallel with the same result as serial.

use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::belief::{Belief, DiscreteUpdater, Updater};
use crate::error::{Error, Result};
use crate::generative::Generative;
use crate::model::Pomdp;
use crate::policy::Policy;
use hri_report::MeanCi;

/// Something that acts in a model: it keeps its own belief (or history) between calls.
pub trait Agent<M: Generative> {
    /// Starts a new episode.
    fn reset<R: Rng + ?Sized>(&mut self, model: &M, rng: &mut R) -> Result<()>;
    /// Chooses the next action.
    fn act<R: Rng + ?Sized>(&mut self, model: &M, rng: &mut R) -> Result<usize>;
    /// Takes in the observation that followed action `a`.
    fn observe<R: Rng + ?Sized>(&mut self, model: &M, a: usize, o: &M::Obs, rng: &mut R) -> Result<()>;
}

/// A belief-based [`Policy`] with the exact updater of an explicit model.
#[derive(Clone, Debug)]
pub struct PolicyAgent<'p, P> {
    policy: &'p P,
    belief: Option<Belief>,
}

impl<'p, P: Policy> PolicyAgent<'p, P> {
    /// An agent following `policy`.
    pub fn new(policy: &'p P) -> Self {
        PolicyAgent { policy, belief: None }
    }
    /// The current belief (after `reset`).
    pub fn belief(&self) -> Option<&Belief> {
        self.belief.as_ref()
    }
}

impl<P: Policy> Agent<Pomdp> for PolicyAgent<'_, P> {
    fn reset<R: Rng + ?Sized>(&mut self, model: &Pomdp, _rng: &mut R) -> Result<()> {
        self.policy.check_model(model)?;
        self.belief = Some(model.initial_belief().clone());
        Ok(())
    }
    fn act<R: Rng + ?Sized>(&mut self, model: &Pomdp, _rng: &mut R) -> Result<usize> {
        let b = self.belief.get_or_insert_with(|| model.initial_belief().clone());
        Ok(self.policy.action(b))
    }
    fn observe<R: Rng + ?Sized>(&mut self, model: &Pomdp, a: usize, o: &usize, _rng: &mut R) -> Result<()> {
        let b = self.belief.get_or_insert_with(|| model.initial_belief().clone());
        *b = DiscreteUpdater::new(model).update(b, a, *o)?;
        Ok(())
    }
}

/// One step of a recorded episode.
#[derive(Clone, Debug, PartialEq)]
pub struct StepRecord<S, O> {
    /// The state before the action.
    pub state: S,
    /// The action.
    pub action: usize,
    /// The observation after it.
    pub obs: O,
    /// The reward.
    pub reward: f64,
}

/// The outcome of one episode.
#[derive(Clone, Debug, PartialEq)]
pub struct EpisodeResult<S, O> {
    /// `Σ_t γ^t r_t`.
    pub discounted_return: f64,
    /// `Σ_t r_t`.
    pub total_reward: f64,
    /// Steps taken.
    pub steps: usize,
    /// The episode reached a terminal state.
    pub terminated: bool,
    /// The episode was cut at `max_steps`.
    pub truncated: bool,
    /// Every step, when [`Simulation::record_history`] is set.
    pub history: Vec<StepRecord<S, O>>,
}

/// Summary of many episodes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Evaluation {
    /// Discounted return: mean and 95% interval.
    pub discounted_return: MeanCi,
    /// Mean number of steps.
    pub mean_steps: f64,
    /// Episodes that ended in a terminal state.
    pub terminated: usize,
    /// Episodes cut at the step limit.
    pub truncated: usize,
    /// Each episode's discounted return, in episode order.
    pub returns: Vec<f64>,
}

/// Episode runner. `max_steps` bounds each episode; seeds are explicit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Simulation {
    /// Steps after which an episode is truncated.
    pub max_steps: usize,
    /// Keep every step in [`EpisodeResult::history`].
    pub record_history: bool,
}

impl Default for Simulation {
    fn default() -> Self {
        Simulation { max_steps: 1000, record_history: false }
    }
}

/// The RNG of episode `index` of a run seeded with `seed`: independent streams, the same for serial and
/// parallel runs.
pub fn episode_rng(seed: u64, index: u64) -> Xoshiro256PlusPlus {
    Xoshiro256PlusPlus::seed_from_u64(splitmix(seed ^ splitmix(index.wrapping_add(0x9e37_79b9_7f4a_7c15))))
}

fn splitmix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

impl Simulation {
    /// A simulation long enough that the rewards it cuts off are worth less than `epsilon`:
    /// `γ^T · max|R| / (1 - γ) < epsilon` (at most 100,000 steps).
    pub fn for_model(model: &Pomdp, epsilon: f64) -> Result<Self> {
        if !(epsilon > 0.0 && epsilon.is_finite()) {
            return Err(Error::param("epsilon", format!("{epsilon} is not a positive number")));
        }
        let (lo, hi) = model.reward_range();
        Ok(Simulation {
            max_steps: horizon(model.discount(), lo.abs().max(hi.abs()), epsilon),
            record_history: false,
        })
    }

    /// Validates the parameters.
    pub fn check(&self) -> Result<()> {
        if self.max_steps == 0 {
            return Err(Error::param("max_steps", "must be at least 1"));
        }
        Ok(())
    }

    /// Runs one episode of `agent` in `model`.
    pub fn run<M, A, R>(
        &self,
        model: &M,
        agent: &mut A,
        rng: &mut R,
    ) -> Result<EpisodeResult<M::State, M::Obs>>
    where
        M: Generative,
        A: Agent<M>,
        R: Rng + ?Sized,
    {
        self.check()?;
        let gamma = model.discount();
        let mut s = model.initial_state(rng);
        agent.reset(model, rng)?;
        let mut res = EpisodeResult {
            discounted_return: 0.0,
            total_reward: 0.0,
            steps: 0,
            terminated: false,
            truncated: false,
            history: Vec::new(),
        };
        let mut weight = 1.0;
        while !model.is_terminal(&s) {
            if res.steps >= self.max_steps {
                res.truncated = true;
                break;
            }
            let a = agent.act(model, rng)?;
            if a >= model.n_actions() {
                return Err(Error::OutOfRange { space: "action", index: a, len: model.n_actions() });
            }
            let step = model.step(&s, a, rng);
            res.discounted_return += weight * step.reward;
            res.total_reward += step.reward;
            weight *= gamma;
            res.steps += 1;
            if self.record_history {
                res.history.push(StepRecord {
                    state: s.clone(),
                    action: a,
                    obs: step.obs.clone(),
                    reward: step.reward,
                });
            }
            s = step.next_state;
            if model.is_terminal(&s) {
                break;
            }
            agent.observe(model, a, &step.obs, rng)?;
        }
        res.terminated = model.is_terminal(&s);
        Ok(res)
    }

    /// Runs `episodes` episodes, episode `i` with [`episode_rng`]`(seed, i)` and a fresh agent from
    /// `make_agent`; in parallel when `parallel` is set, with exactly the serial result (for agents that are
    /// deterministic given their RNG: a planner with a wall-clock budget, such as POMCP with
    /// `time_per_step`, is not).
    pub fn evaluate<M, A, F>(
        &self,
        model: &M,
        make_agent: F,
        episodes: usize,
        seed: u64,
        parallel: bool,
    ) -> Result<Evaluation>
    where
        M: Generative + Sync,
        A: Agent<M>,
        F: Fn() -> A + Sync,
    {
        self.evaluate_with_progress(model, make_agent, episodes, seed, parallel, |_| {})
    }

    /// [`evaluate`](Self::evaluate), calling `progress(done)` as episodes finish.
    pub fn evaluate_with_progress<M, A, F, P>(
        &self,
        model: &M,
        make_agent: F,
        episodes: usize,
        seed: u64,
        parallel: bool,
        progress: P,
    ) -> Result<Evaluation>
    where
        M: Generative + Sync,
        A: Agent<M>,
        F: Fn() -> A + Sync,
        P: Fn(usize) + Sync,
    {
        if episodes == 0 {
            return Err(Error::param("episodes", "must be at least 1"));
        }
        let done = std::sync::atomic::AtomicUsize::new(0);
        let one = |i: usize| -> Result<(f64, usize, bool, bool)> {
            let mut rng = episode_rng(seed, i as u64);
            let mut agent = make_agent();
            let r = self.run(model, &mut agent, &mut rng)?;
            progress(done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1);
            Ok((r.discounted_return, r.steps, r.terminated, r.truncated))
        };
        // Collect every outcome, then report the first failing episode: the same error serial or parallel.
        let outcomes: Vec<Result<(f64, usize, bool, bool)>> = if parallel {
            (0..episodes).into_par_iter().map(one).collect()
        } else {
            (0..episodes).map(one).collect()
        };
        let results: Vec<(f64, usize, bool, bool)> = outcomes.into_iter().collect::<Result<_>>()?;
        let returns: Vec<f64> = results.iter().map(|r| r.0).collect();
        Ok(Evaluation {
            discounted_return: MeanCi::of(&returns),
            mean_steps: results.iter().map(|r| r.1 as f64).sum::<f64>() / episodes as f64,
            terminated: results.iter().filter(|r| r.2).count(),
            truncated: results.iter().filter(|r| r.3).count(),
            returns,
        })
    }
}

/// Steps after which discounted rewards of magnitude `max_abs_reward` sum to less than `epsilon` (a
/// non-positive `epsilon` gives the cap, 100,000).
pub fn horizon(discount: f64, max_abs_reward: f64, epsilon: f64) -> usize {
    if epsilon.is_nan() || epsilon <= 0.0 {
        return 100_000;
    }
    if discount <= 0.0 {
        return 1;
    }
    if discount >= 1.0 || max_abs_reward == 0.0 {
        return if max_abs_reward == 0.0 { 1 } else { 100_000 };
    }
    let tail = max_abs_reward / (1.0 - discount);
    let t = (epsilon / tail).ln() / discount.ln();
    (t.ceil().max(1.0) as usize).min(100_000)
}
