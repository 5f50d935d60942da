//! # hri-pomdp: POMDP models, beliefs, solvers, policies and simulation
//!
//! The planning engine of the HRI framework, usable on its own by anyone who works with POMDPs.
//!
//! - Models: [`Pomdp`], an explicit finite model with sparse tables, read from Cassandra's `.pomdp` format
//!   ([`Pomdp::from_path`]) or built with [`PomdpBuilder`]; checked by [`check_model`]. Any model that can
//!   only be simulated implements [`Generative`]; every [`Pomdp`] is generative too.
//! - Beliefs: [`Belief`] (sparse) with the exact [`DiscreteUpdater`]; [`ParticleBelief`] with the
//!   rejection-sampling [`ParticleUpdater`]. An impossible observation is an error, never a NaN.
//! - Offline solvers ([`Solver`]): [`Sarsop`] (point-based, both bounds), [`QmdpSolver`], [`FibSolver`],
//!   [`BlindSolver`]; they return an [`AlphaVectorPolicy`], which reads and writes SARSOP's `.policy` XML and
//!   a JSON form.
//! - Online planner: [`Pomcp`] (Monte-Carlo tree search over a [`Generative`] model), one decision per call
//!   with [`SearchStats`], from a [`ParticleTracker`] (rejection) or a [`WeightedTracker`] (for an
//!   [`ObservationModel`]).
//! - Problems ([`problems`]): RockSample (ZMDP's and DESPOT's instances), Tag and LaserTag as typed
//!   generative models, each with its explicit form where it is small enough.
//! - [`Simulation`]: seeded episodes, and evaluation with a 95% interval, serial or parallel with the same
//!   result.
//!
//! ```
//! use hri_pomdp::{Pomdp, Sarsop, SarsopParams, Simulation, PolicyAgent, Solver};
//!
//! let model: Pomdp = "discount: 0.95
//! values: reward
//! states: tiger-left tiger-right
//! actions: listen open-left open-right
//! observations: tiger-left tiger-right
//! start: uniform
//! T: listen identity
//! T: open-left uniform
//! T: open-right uniform
//! O: listen
//! 0.85 0.15
//! 0.15 0.85
//! O: open-left uniform
//! O: open-right uniform
//! R: listen : * : * : * -1
//! R: open-left : tiger-left : * : * -100
//! R: open-left : tiger-right : * : * 10
//! R: open-right : tiger-left : * : * 10
//! R: open-right : tiger-right : * : * -100
//! ".parse()?;
//!
//! let solved = Sarsop::new(SarsopParams { precision: 1e-3, ..Default::default() }).solve(&model)?;
//! assert!(solved.info.last.gap <= 1e-3);
//!
//! let sim = Simulation { max_steps: 100, record_history: false };
//! let eval = sim.evaluate(&model, || PolicyAgent::new(&solved.policy), 200, 7, true)?;
//! assert!(eval.discounted_return.mean > 0.0);
//! # Ok::<(), hri_pomdp::Error>(())
//! ```

pub mod belief;
pub mod check;
pub mod error;
pub mod examples;
pub mod format;
pub mod generative;
pub mod model;
pub mod policy;
pub mod problems;
pub mod simulation;
pub mod solvers;
pub mod space;
pub mod sparse;

pub use belief::{Belief, Branch, DiscreteUpdater, ParticleBelief, ParticleUpdater, Propagator, Updater};
pub use check::{Finding, FindingKind, MAX_FINDINGS, ModelReport, Severity, check_model, check_model_with};
pub use error::{Error, Location, ParseError, Result};
pub use format::{Loaded, ParseOptions, load_pomdp_path, read_pomdp_str};
pub use generative::{Generative, ObservationModel, Step};
pub use hri_report::MeanCi;
pub use model::{Pomdp, PomdpBuilder};
pub use policy::{AlphaVector, AlphaVectorPolicy, Policy};
pub use simulation::{Agent, EpisodeResult, Evaluation, PolicyAgent, Simulation, StepRecord, episode_rng};
pub use solvers::pomcp::{
    Backup, BeliefTracker, Choice, Decision, ExactTracker, ParticleTracker, Planner, WeightedTracker,
};
pub use solvers::{
    BlindRollout, BlindSolver, BoundParams, FibSolver, MdpRollout, Pomcp, PomcpAgent, PomcpParams,
    QmdpRollout, QmdpSolver, RandomRollout, Rollout, Sarsop, SarsopInfo, SarsopParams, SearchStats,
    ShadowMdpRollout, Solved, Solver, StopReason,
};
pub use space::Space;
