//! Benchmark problems as typed generative models, each able to write itself as an explicit [`Pomdp`](crate::Pomdp).

pub mod rock_sample;

pub use rock_sample::{RockSample, RockState, Sensor};
