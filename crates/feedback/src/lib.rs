//! # hri-feedback: environments, learners and human feedback for augmented reinforcement learning
//!
//! So far: the [`Env`] interface (Gymnasium-style `reset(seed)` / `step` returning a [`Transition`] with
//! separate `terminated` and `truncated`), its conformance checker [`check_env`], and [`Tetris`]
//! (placement-level, 10x20 or 10x10) with the Dellacherie and Bertsekas-Ioffe features and the hand-tuned
//! [`Dellacherie`] player; 3 vs 2 [`Keepaway`] with the benchmark's 13 state variables, SMDP steps and the
//! [`hand_coded`] keeper; tile-coded SMDP [`SarsaLambda`], [`SimulatedTeacher`]s with gamma delays (alone or as a [`TeacherPanel`] of several) and
//! [`credit`] assignment with a delay model fitted to the teacher's reaction times, the ARL [`Merge`] with TAMER+RL and
//! Policy Shaping baselines on Keepaway ([`train_keepaway_arl`]) and on Tetris with a policy-gradient player
//! ([`train_tetris_arl`]; any [`Teacher`], a person at a terminal included, through [`train_tetris_with`]),
//! [`HumanQuery`] for deciding when to ask a person, and the robot's [`SearchLearner`] (which room to
//! examine next, from the search's reward and a person's yes/no judgements of its moves).
//!
//! ```
//! use hri_feedback::{Dellacherie, Env, Tetris, check_env, play};
//!
//! let mut game = Tetris::new(10, 10)?;
//! assert!(check_env(&mut game, &[1, 2], 200).ok());
//! let result = play(&mut game, &mut Dellacherie, 7)?;
//! assert!(result.lines > 0);
//! # Ok::<(), hri_feedback::Error>(())
//! ```

pub mod arl;
pub mod env;
pub mod error;
pub mod experiments;
pub mod keepaway;
pub mod learn;
pub mod query;
pub mod search;
pub mod teacher;
pub mod tetris;
pub mod tetris_arl;

pub use arl::{AgreementReliability, ArlParams, ArlRun, Merge, Method, train_keepaway_arl};
pub use env::{Env, EnvFinding, EnvReport, Episode, Transition, check_env, run_episode};
pub use error::{Error, Result};
pub use keepaway::{Field, Keepaway, KeepawayObs, Vec2, hand_coded, play_keepaway, train_keepaway};
pub use learn::{FeedbackModel, SarsaLambda, SarsaParams, TileCoder};
pub use query::{HumanQuery, QueryDecision, Question};
pub use search::{MoveFeatures, SearchChoice, SearchLearner, SearchParams};
pub use teacher::{
    Decision, Feedback, GammaDelay, SimulatedTeacher, Teacher, TeacherAction, TeacherPanel, TeacherParams,
    credit,
};
pub use tetris::{
    Afterstate, Board, DELLACHERIE_WEIGHTS, Dellacherie, GameResult, Piece, RandomPlayer, Tetris, TetrisObs,
    TetrisPlayer, bertsekas_ioffe_features, dellacherie_features, dellacherie_score_of, place, place_on,
    play, render_placement,
};
pub use tetris_arl::{
    LinearFeedback, PgParams, PolicyGradient, TetrisArlParams, TetrisRun, placement_features,
    train_tetris_arl, train_tetris_with,
};
