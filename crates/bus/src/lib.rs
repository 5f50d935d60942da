//! # hri-bus: messages, nodes and the deterministic bus they run on
//!
//! The framework under the robot: components are [`Node`]s that talk only through typed messages
//! ([`msg::Message`]) on named topics ([`msg::TOPICS`], DESIGN.md's message table). The [`Executor`] is an
//! in-process bus with a deterministic event order ([`EventKey`]) on a virtual clock (or paced by the wall
//! clock), so that a run is the same for the same seed, and a [`Recording`] of it replays exactly
//! ([`replay()`]). [`Graph`] describes who publishes and subscribes what (text, DOT, SVG); [`Remapped`] puts a
//! node in a namespace (a robot of a team). Nothing here knows the robot: `hri-runtime` holds its nodes and
//! mission, `hri-ros2` carries these topics over DDS.
//!
//! A node's handlers return a [`HandlerResult`]: any error of the node's own crate converts into it with
//! `?`, and the executor reports it as [`Error::NodeFailed`] with the node's name.
//!
//! ```
//! use hri_bus::{Context, Executor, ExecutorParams, Interface, Node};
//! use hri_bus::msg::{Message, Time};
//! use hri_nav::Twist;
//!
//! /// Publishes a velocity command every 0.5 s.
//! struct Driver(u32);
//! impl Node for Driver {
//!     fn name(&self) -> &str { "driver" }
//!     fn interface(&self) -> Interface { Interface::new(&[], &["cmd_vel"], Some(Time::from_secs(0.5))) }
//!     fn on_message(&mut self, _: &mut Context, _: &str, _: &Message) -> hri_bus::HandlerResult { Ok(()) }
//!     fn on_tick(&mut self, ctx: &mut Context) -> hri_bus::HandlerResult {
//!         self.0 += 1;
//!         ctx.publish("cmd_vel", Message::Twist(Twist { linear: 0.1 * self.0 as f64, angular: 0.0 }))?;
//!         Ok(())
//!     }
//! }
//!
//! let mut ex = Executor::new(ExecutorParams::default())?;
//! ex.add(Box::new(Driver(0)))?;
//! let summary = ex.run(Time::from_secs(2.0), None)?;
//! assert_eq!(summary.published, 4);
//! # Ok::<(), hri_bus::Error>(())
//! ```

pub mod executor;
pub mod graph;
pub mod msg;
pub mod node;
pub mod record;
pub mod remap;
pub mod replay;

use std::path::PathBuf;

pub use executor::{Executor, ExecutorParams, RunSummary};
pub use graph::Graph;
pub use node::{Context, HandlerError, HandlerResult, Interface, Node};
pub use record::{EventKey, Record, Recording, Slot};
pub use remap::Remapped;
pub use replay::{ReplayDifference, ReplayReport, replay};

/// Everything that can fail on the bus.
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
    #[error("node `{node}` failed: {error}")]
    NodeFailed {
        /// The node.
        node: String,
        /// What went wrong: in the message, and so not also the error's `source()` (an error chain
        /// printed whole, as `{:#}` does, would say it twice).
        error: HandlerError,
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
    /// A map in a message is not a valid grid.
    #[error(transparent)]
    Nav(#[from] hri_nav::Error),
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
