//! Solvers: offline ones return a [`Policy`](crate::Policy) ([`Solver`]); online ones decide one step at a
//! time ([`Planner`](pomcp::Planner)).
//!
//! | solver | kind | needs | gives |
//! |---|---|---|---|
//! | [`Sarsop`] | offline, point-based | explicit [`Pomdp`] | alpha vectors (lower bound) + upper bound |
//! | [`QmdpSolver`] | offline | explicit | alpha vectors, an upper bound |
//! | [`FibSolver`] | offline | explicit | alpha vectors, an upper bound tighter than QMDP |
//! | [`BlindSolver`] | offline | explicit | alpha vectors, a lower bound |
//! | [`Pomcp`] | online, Monte-Carlo tree search | any [`Generative`](crate::Generative) model | one action per call |

pub mod bounds;
pub mod pomcp;
pub mod rollout;
pub mod sarsop;

use serde::{Deserialize, Serialize};

pub use bounds::{
    BoundParams, FibSolution, MdpSolution, blind_lower_bound, fast_informed_bound, mdp_value_iteration,
};
pub use pomcp::{Backup, Choice, Pomcp, PomcpAgent, PomcpParams, SearchStats};
pub use rollout::{BlindRollout, MdpRollout, QmdpRollout, RandomRollout, Rollout, ShadowMdpRollout};
pub use sarsop::{MemoryUse, Progress, Sarsop, SarsopInfo, SarsopParams, StopReason};

use crate::error::Result;
use crate::model::Pomdp;
use crate::policy::AlphaVectorPolicy;

/// A solver's result: the policy, and its diagnostics in a side struct.
#[derive(Clone, Debug)]
pub struct Solved<P, I> {
    /// The policy.
    pub policy: P,
    /// What the solver reports about the run.
    pub info: I,
}

/// An offline solver for explicit models.
pub trait Solver {
    /// The policy it produces.
    type Policy;
    /// Its diagnostics.
    type Info;
    /// Solves `model`.
    fn solve(&self, model: &Pomdp) -> Result<Solved<Self::Policy, Self::Info>>;
}

/// Diagnostics of the one-shot bound solvers.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BoundInfo {
    /// The bound at the initial belief (`max_α α·b0`).
    pub value: f64,
    /// Iterations run.
    pub iterations: usize,
    /// Seconds taken.
    pub time_s: f64,
}

/// The blind-policy lower bound as a policy (one vector per action).
#[derive(Clone, Debug, Default)]
pub struct BlindSolver {
    /// Stopping rule.
    pub params: BoundParams,
}

/// The QMDP upper bound as a policy.
#[derive(Clone, Debug, Default)]
pub struct QmdpSolver {
    /// Stopping rule.
    pub params: BoundParams,
}

/// The fast informed bound as a policy.
#[derive(Clone, Debug, Default)]
pub struct FibSolver {
    /// Stopping rule.
    pub params: BoundParams,
}

fn bound_policy(
    model: &Pomdp,
    vectors: Vec<crate::AlphaVector>,
    iterations: usize,
    t0: std::time::Instant,
) -> Result<Solved<AlphaVectorPolicy, BoundInfo>> {
    let policy = AlphaVectorPolicy::new(model.n_states(), model.n_actions(), vectors)?;
    let value = policy.best(model.initial_belief()).value;
    Ok(Solved { policy, info: BoundInfo { value, iterations, time_s: t0.elapsed().as_secs_f64() } })
}

impl Solver for BlindSolver {
    type Policy = AlphaVectorPolicy;
    type Info = BoundInfo;
    fn solve(&self, model: &Pomdp) -> Result<Solved<AlphaVectorPolicy, BoundInfo>> {
        let t0 = std::time::Instant::now();
        bound_policy(model, blind_lower_bound(model, &self.params)?, 0, t0)
    }
}

impl Solver for QmdpSolver {
    type Policy = AlphaVectorPolicy;
    type Info = BoundInfo;
    fn solve(&self, model: &Pomdp) -> Result<Solved<AlphaVectorPolicy, BoundInfo>> {
        let t0 = std::time::Instant::now();
        let mdp = mdp_value_iteration(model, &self.params)?;
        bound_policy(model, mdp.alpha_vectors(model.n_states()), mdp.iterations, t0)
    }
}

impl Solver for FibSolver {
    type Policy = AlphaVectorPolicy;
    type Info = BoundInfo;
    fn solve(&self, model: &Pomdp) -> Result<Solved<AlphaVectorPolicy, BoundInfo>> {
        let t0 = std::time::Instant::now();
        let mdp = mdp_value_iteration(model, &self.params)?;
        let fib = fast_informed_bound(model, &mdp, &self.params)?;
        bound_policy(model, fib.alpha_vectors(model.n_states()), fib.iterations, t0)
    }
}
