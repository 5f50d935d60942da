//! Benchmark problems as typed generative models, each able to write itself as an explicit [`Pomdp`](crate::Pomdp).

pub mod rock_sample;

pub use rock_sample::{MAX_ROLLOUT_ROCKS, RockKnowledge, RockRollout, RockSample, RockState, Sensor};
