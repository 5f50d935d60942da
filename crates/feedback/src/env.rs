//! The environment interface ([`Env`], in the style of Gymnasium) and its conformance checker
//! ([`check_env`]).

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// The result of one step.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Transition<O> {
    /// The observation after the step.
    pub obs: O,
    /// The reward of the step.
    pub reward: f64,
    /// The episode ended in a terminal state (the task's own end: game over, ball lost).
    pub terminated: bool,
    /// The episode was cut short from outside (a step limit); the state is not terminal.
    pub truncated: bool,
    /// How long the step took in the environment's time unit (1 for Tetris placements, cycles or seconds
    /// for SMDP steps).
    pub duration: f64,
}

/// An episodic environment with a finite, state-dependent action set.
///
/// Required: [`reset`](Env::reset), [`step`](Env::step), [`legal_actions`](Env::legal_actions),
/// [`n_actions`](Env::n_actions). Determinism is a contract: the same seed and the same actions give the same
/// observations and rewards ([`check_env`] verifies it).
pub trait Env {
    /// What the agent sees.
    type Obs: Clone + PartialEq + std::fmt::Debug;

    /// Starts an episode from a seed; every random draw of the episode comes from it.
    fn reset(&mut self, seed: u64) -> Self::Obs;

    /// Takes a legal action.
    fn step(&mut self, action: usize) -> Result<Transition<Self::Obs>>;

    /// The actions legal now (indices below [`n_actions`](Env::n_actions)); empty once the episode is over.
    fn legal_actions(&self) -> Vec<usize>;

    /// Size of the action space.
    fn n_actions(&self) -> usize;

    /// A short name for tables.
    fn name(&self) -> String {
        std::any::type_name::<Self>().rsplit("::").next().unwrap_or("env").to_string()
    }
}

/// How one episode went.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Episode {
    /// Steps taken.
    pub steps: usize,
    /// Sum of the rewards.
    pub total_reward: f64,
    /// Sum of the steps' durations.
    pub duration: f64,
    /// Whether it was cut short (`truncated`) rather than ended.
    pub truncated: bool,
}

/// Plays one episode from `seed`: `choose` sees the environment and the observation and returns the
/// action, or `None` to stop. The episode also stops when no action is legal.
pub fn run_episode<E: Env>(
    env: &mut E,
    seed: u64,
    mut choose: impl FnMut(&E, &E::Obs) -> Option<usize>,
) -> Result<Episode> {
    let mut obs = env.reset(seed);
    let mut episode = Episode::default();
    while !env.legal_actions().is_empty() {
        let Some(a) = choose(env, &obs) else { break };
        let t = env.step(a)?;
        episode.steps += 1;
        episode.total_reward += t.reward;
        episode.duration += t.duration;
        if t.terminated || t.truncated {
            episode.truncated = t.truncated;
            break;
        }
        obs = t.obs;
    }
    Ok(episode)
}

/// One finding of [`check_env`].
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct EnvFinding {
    /// Which seed showed it.
    pub seed: u64,
    /// What is wrong.
    pub message: String,
}

/// What [`check_env`] found.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct EnvReport {
    /// Episodes played.
    pub episodes: usize,
    /// Steps taken.
    pub steps: usize,
    /// Problems found (empty when the environment conforms).
    pub findings: Vec<EnvFinding>,
}

impl EnvReport {
    /// Whether no problem was found.
    pub fn ok(&self) -> bool {
        self.findings.is_empty()
    }
}

/// One played episode: every observation and `(reward, terminated, truncated)` of every step.
#[derive(PartialEq)]
struct Played<O> {
    obs: Vec<O>,
    outcomes: Vec<(f64, bool, bool)>,
}

/// Plays episodes from each seed with a seeded pseudo-random legal-action choice, at most `max_steps` steps
/// each, and checks the contract: the same seed and actions replay identically; rewards and durations are
/// finite (durations non-negative); legal actions are in range and non-empty until the episode ends;
/// `terminated` and `truncated` are not both set; an illegal action and a step after the end are errors,
/// not panics; `reset` starts afresh.
pub fn check_env<E: Env>(env: &mut E, seeds: &[u64], max_steps: usize) -> EnvReport {
    let mut report = EnvReport::default();
    for &seed in seeds {
        let mut note = |m: String| report.findings.push(EnvFinding { seed, message: m });
        let play = |env: &mut E, note: &mut dyn FnMut(String)| -> Played<E::Obs> {
            let mut obs = vec![env.reset(seed)];
            let mut outs = Vec::new();
            let mut choice = seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1;
            for step in 0..max_steps {
                let legal = env.legal_actions();
                if legal.is_empty() {
                    note(format!("no legal action at step {step} before the episode ended"));
                    break;
                }
                if let Some(a) = legal.iter().find(|&&a| a >= env.n_actions()) {
                    note(format!("legal action {a} is outside 0..{}", env.n_actions()));
                }
                choice ^= choice << 13;
                choice ^= choice >> 7;
                choice ^= choice << 17;
                let a = legal[(choice % legal.len() as u64) as usize];
                match env.step(a) {
                    Ok(t) => {
                        if !t.reward.is_finite() || !t.duration.is_finite() || t.duration < 0.0 {
                            note(format!(
                                "step {step}: reward {} or duration {} is not a finite (non-negative) number",
                                t.reward, t.duration
                            ));
                        }
                        if t.terminated && t.truncated {
                            note(format!("step {step}: terminated and truncated are both set"));
                        }
                        outs.push((t.reward, t.terminated, t.truncated));
                        obs.push(t.obs);
                        if t.terminated || t.truncated {
                            if !env.legal_actions().is_empty() {
                                note("legal actions remain after the episode ended".into());
                            }
                            if !matches!(env.step(a), Err(Error::EpisodeOver)) {
                                note("a step after the end of the episode is not Error::EpisodeOver".into());
                            }
                            break;
                        }
                    }
                    Err(e) => {
                        note(format!("step {step}: legal action {a} failed: {e}"));
                        break;
                    }
                }
            }
            Played { obs, outcomes: outs }
        };
        let a = play(env, &mut note);
        let b = play(env, &mut note);
        let steps = a.outcomes.len();
        if a != b {
            note(
                "the same seed and actions gave a different episode: the environment is not deterministic"
                    .into(),
            );
        }
        env.reset(seed);
        if let Some(bad) = (0..env.n_actions() + 1).find(|a| !env.legal_actions().contains(a))
            && env.step(bad).is_ok()
        {
            note(format!("illegal action {bad} was accepted"));
        }
        report.episodes += 2;
        report.steps += 2 * steps;
    }
    report
}
