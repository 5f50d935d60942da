//! The generative model interface: what online planners and simulators need, and nothing more.

use rand::{Rng, RngExt};

use crate::model::Pomdp;

/// The result of one generative step.
#[derive(Clone, Debug, PartialEq)]
pub struct Step<S, O> {
    /// The state after the action.
    pub next_state: S,
    /// The observation emitted on arrival.
    pub obs: O,
    /// The reward of the step.
    pub reward: f64,
}

/// A POMDP known only through a simulator: draw a start state, step from a state with an action.
///
/// Required: [`n_actions`](Self::n_actions), [`discount`](Self::discount),
/// [`initial_state`](Self::initial_state), [`step`](Self::step). Provided: [`is_terminal`](Self::is_terminal)
/// (never, by default). Actions are `0..n_actions()`.
///
/// Every explicit [`Pomdp`] is generative (states and observations are indices; the step's reward is the
/// expected `R(s,a)`).
pub trait Generative {
    /// The state type.
    type State: Clone;
    /// The observation type (compared for equality to branch search trees and filter particles).
    type Obs: Clone + PartialEq + std::fmt::Debug;

    /// Number of actions.
    fn n_actions(&self) -> usize;
    /// The discount factor.
    fn discount(&self) -> f64;
    /// Draws a start state.
    fn initial_state<R: Rng + ?Sized>(&self, rng: &mut R) -> Self::State;
    /// Draws the next state, observation and reward of taking `a` in `s`.
    fn step<R: Rng + ?Sized>(&self, s: &Self::State, a: usize, rng: &mut R) -> Step<Self::State, Self::Obs>;
    /// True when nothing more can happen from `s` (episodes stop there).
    fn is_terminal(&self, _s: &Self::State) -> bool {
        false
    }
}

impl Generative for Pomdp {
    type State = usize;
    type Obs = usize;

    fn n_actions(&self) -> usize {
        Pomdp::n_actions(self)
    }

    fn discount(&self) -> f64 {
        Pomdp::discount(self)
    }

    fn initial_state<R: Rng + ?Sized>(&self, rng: &mut R) -> usize {
        self.initial_belief().sample(rng)
    }

    #[inline]
    fn step<R: Rng + ?Sized>(&self, s: &usize, a: usize, rng: &mut R) -> Step<usize, usize> {
        let s = *s;
        let next = sample_row(self.transition_row(a, s), rng).unwrap_or(s);
        let obs = sample_row(self.observation_row(a, next), rng).unwrap_or(0);
        Step { next_state: next, obs, reward: self.reward(a, s) }
    }

    fn is_terminal(&self, s: &usize) -> bool {
        self.is_terminal_state(*s)
    }
}

#[inline]
fn sample_row<R: Rng + ?Sized>(row: crate::sparse::RowView<'_>, rng: &mut R) -> Option<usize> {
    match row.len() {
        0 => None,
        1 => Some(row.idx[0] as usize),
        _ => row.sample_with(rng.random::<f64>()),
    }
}

/// A generative model that can also say how likely an observation is: what a weighting particle filter
/// ([`WeightedTracker`](crate::WeightedTracker)) needs where observations are too many to match by
/// rejection (LaserTag's eight readings).
pub trait ObservationModel: Generative {
    /// `P(o | a, next)`: the probability of observing `o` on arriving in `next` by action `a`.
    fn observation_probability(&self, next: &Self::State, a: usize, o: &Self::Obs) -> f64;
}
