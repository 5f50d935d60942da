//! Experiments that reproduce the augmented-RL results (so far: the Keepaway learner's curve against the
//! benchmark's fixed policies). Each returns an [`ExperimentOutput`].

pub mod keepaway;

pub use hri_pomdp::report::{ExperimentOutput, Progress, Row};
