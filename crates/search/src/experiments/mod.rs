//! Experiments that reproduce the published planning results. Each returns an [`ExperimentOutput`] in
//! DESIGN.md's long form (`series,x,mean,ci_low,ci_high,n`) with the configuration that produced it; the
//! CLI writes `results.csv`, `config.json` and the plot.

pub mod hierarchy;
pub mod kernel;
pub mod team;

pub use hri_report::{ExperimentOutput, Progress, Row};
