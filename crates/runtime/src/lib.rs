//! # hri-runtime: the robot
//!
//! The runtime wires the engines into a robot made of `hri-bus` nodes that talk only through typed
//! messages on named topics, on `hri-bus`'s deterministic executor.
//!
//! [`nodes`] holds the standard nodes — `map_server`, `amcl`, `move_base`, the simulator (base driver,
//! laser, camera and the world's doors and lights), `vs_vision`, the HL detector model, `vs_planner` and the
//! human interface — and [`mission`] assembles them into the robot looking for an object in the simulated
//! office. [`perception`] is what sees (the `ImageAnalyser` that the vision node, the HL sensor
//! measurement and the tests share), [`decision`] the planner's choice as a function of what it knows,
//! [`asking`] what a question is worth in seconds of search, and [`report`] writes a mission's report folder. [`experiments`] runs the search learner over
//! sequences of missions (`hri feedback experiment search`).
//!
//! ```
//! use hri_runtime::mission::{MissionParams, run_mission};
//! use hri_sim::World;
//!
//! // The built-in office; the planner's scene analyses drawn from the HL sensor model (the default).
//! let world = World::office(1)?;
//! let outcome = run_mission(&world, &MissionParams::default(), 1, &mut |_| {})?;
//! let r = &outcome.report;
//! println!("found: {} after {:.0} virtual s, {} questions", r.found, r.seconds, r.questions.len());
//! assert!(r.seconds > 0.0 && !outcome.recording.records.is_empty());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod asking;
pub mod decision;
pub mod experiments;
pub mod mission;
pub mod nodes;
pub mod perception;
pub mod report;

use std::path::PathBuf;

pub use mission::{MissionParams, MissionReport, run_mission};

/// Everything that can fail in `hri-runtime`.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A bus problem: a topic, a message, a recording, a node that failed.
    #[error(transparent)]
    Bus(#[from] hri_bus::Error),
    /// A file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A world, map or navigation problem.
    #[error(transparent)]
    Nav(#[from] hri_nav::Error),
    /// A planner problem.
    #[error(transparent)]
    Search(#[from] hri_search::Error),
    /// A human-query problem.
    #[error(transparent)]
    Feedback(#[from] hri_feedback::Error),
    /// A vision problem.
    #[error(transparent)]
    Vision(#[from] hri_vision::Error),
    /// A simulated-world problem.
    #[error(transparent)]
    Sim(#[from] hri_sim::Error),
    /// A parameter is out of range; the message names the field.
    #[error("invalid parameter `{field}`: {message}")]
    Param {
        /// The field.
        field: &'static str,
        /// What is wrong.
        message: String,
    },
}

/// `Result` with [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

pub(crate) fn param(field: &'static str, message: impl Into<String>) -> Error {
    Error::Param { field, message: message.into() }
}
