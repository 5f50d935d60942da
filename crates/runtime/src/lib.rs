//! # hri-runtime: messages, nodes, the bus, recording, and the robot's standard nodes
//!
//! The runtime wires the engines into a robot made of [`Node`]s that talk only through typed messages
//! ([`msg::Message`]) on named topics ([`msg::TOPICS`], DESIGN.md's message table). The [`Executor`] is an
//! in-process bus with a deterministic event order on a virtual clock (or paced by the wall clock), so that
//! a run is the same for the same seed and a [`Recording`] of it replays exactly ([`replay`]). [`Graph`]
//! describes who publishes and subscribes what (text, DOT, SVG).
//!
//! [`nodes`] holds the standard nodes — `map_server`, `amcl`, `move_base`, the simulator (base driver,
//! laser, camera and the world's doors and lights), `vs_vision`, the HL detector model, `vs_planner` and the
//! human interface — and [`mission`] assembles them into the robot looking for an object in the simulated
//! office.
//!
//! ```
//! use hri_runtime::{Context, Executor, ExecutorParams, Interface, Node, Result};
//! use hri_runtime::msg::{Message, Time};
//! use hri_nav::Twist;
//!
//! /// Publishes a velocity command every 0.5 s.
//! struct Driver(u32);
//! impl Node for Driver {
//!     fn name(&self) -> &str { "driver" }
//!     fn interface(&self) -> Interface { Interface::new(&[], &["cmd_vel"], Some(Time::from_secs(0.5))) }
//!     fn on_message(&mut self, _: &mut Context, _: &str, _: &Message) -> Result<()> { Ok(()) }
//!     fn on_tick(&mut self, ctx: &mut Context) -> Result<()> {
//!         self.0 += 1;
//!         ctx.publish("cmd_vel", Message::Twist(Twist { linear: 0.1 * self.0 as f64, angular: 0.0 }))
//!     }
//! }
//!
//! let mut ex = Executor::new(ExecutorParams::default())?;
//! ex.add(Box::new(Driver(0)))?;
//! let summary = ex.run(Time::from_secs(2.0), None)?;
//! assert_eq!(summary.published, 4);
//! # Ok::<(), hri_runtime::Error>(())
//! ```

pub mod executor;
pub mod graph;
pub mod mission;
pub mod msg;
pub mod node;
pub mod nodes;
pub mod record;
pub mod remap;

use std::path::PathBuf;

pub use executor::{EventKey, Executor, ExecutorParams, RunSummary, Slot};
pub use graph::Graph;
pub use mission::{MissionParams, MissionReport, run_mission};
pub use node::{Context, Interface, Node};
pub use record::{Record, Recording, ReplayReport, replay};
pub use remap::Remapped;

/// Everything that can fail in `hri-runtime`.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A topic that is neither standard nor declared.
    #[error("unknown topic `{0}`: use one of the standard topics (hri graph lists them) or declare it first")]
    UnknownTopic(String),
    /// A node published on a topic it did not declare in its interface.
    #[error(
        "node `{node}` published on `{topic}`, which its interface does not declare; add it to `publishes`"
    )]
    Undeclared {
        /// The node.
        node: String,
        /// The topic.
        topic: String,
    },
    /// A message of the wrong kind for its topic.
    #[error("topic `{topic}` carries {expected:?} messages, not {found:?}")]
    WrongKind {
        /// The topic.
        topic: String,
        /// Its kind.
        expected: msg::MessageKind,
        /// What was published.
        found: msg::MessageKind,
    },
    /// Two nodes with one name.
    #[error("two nodes are named `{0}`; node names must be unique")]
    DuplicateNode(String),
    /// A node's handler failed.
    #[error("node `{node}` failed: {source}")]
    NodeFailed {
        /// The node.
        node: String,
        /// What went wrong.
        source: Box<Error>,
    },
    /// A recording file is malformed.
    #[error("{}:{line}:{column}: {message}", path.display())]
    Recording {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What was found and expected.
        message: String,
    },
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
