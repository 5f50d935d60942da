//! The [`Node`] trait and the [`Context`] a node acts through.

use crate::msg::{LogMsg, Message, Time};
use crate::{Error, Result};

/// What a node subscribes to, publishes, and how often it ticks: the graph is built from these.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Interface {
    /// Topics it receives.
    pub subscribes: Vec<String>,
    /// Topics it may publish.
    pub publishes: Vec<String>,
    /// Its tick period (`None`: it only reacts to messages).
    pub period: Option<Time>,
}

impl Interface {
    /// An interface from topic names.
    pub fn new(subscribes: &[&str], publishes: &[&str], period: Option<Time>) -> Interface {
        Interface {
            subscribes: subscribes.iter().map(|s| s.to_string()).collect(),
            publishes: publishes.iter().map(|s| s.to_string()).collect(),
            period,
        }
    }
}

/// What a node's handler failed with: any error, boxed (a node's own crate has its own error type; `?`
/// converts it). The executor wraps it in [`Error::NodeFailed`] with the node's name.
pub type HandlerError = Box<dyn std::error::Error + Send + Sync + 'static>;

/// What a node's handler returns.
pub type HandlerResult = std::result::Result<(), HandlerError>;

/// A node: a named component that reacts to messages and ticks, and publishes messages.
///
/// Nodes must be deterministic given their construction (seeds included) and the messages and ticks they
/// see, so that a recorded run replays exactly.
pub trait Node {
    /// Its unique name (`amcl`, `vs_planner`).
    fn name(&self) -> &str;
    /// What it subscribes to and publishes.
    fn interface(&self) -> Interface;
    /// Called once before anything else.
    fn on_start(&mut self, _ctx: &mut Context) -> HandlerResult {
        Ok(())
    }
    /// A message on a subscribed topic.
    fn on_message(&mut self, ctx: &mut Context, topic: &str, msg: &Message) -> HandlerResult;
    /// A tick, every [`Interface::period`].
    fn on_tick(&mut self, _ctx: &mut Context) -> HandlerResult {
        Ok(())
    }
    /// Called once when the run ends.
    fn on_stop(&mut self, _ctx: &mut Context) -> HandlerResult {
        Ok(())
    }
}

/// A message a node published, waiting for the executor.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Outgoing {
    pub topic: String,
    pub msg: Message,
    pub delay: Time,
}

/// What a node can do while it handles a message or a tick: read the clock, publish, log, stop the run.
#[derive(Debug)]
pub struct Context {
    pub(crate) now: Time,
    pub(crate) node: String,
    pub(crate) publishes: Vec<String>,
    pub(crate) out: Vec<Outgoing>,
    pub(crate) stop: Option<String>,
}

impl Context {
    pub(crate) fn new(now: Time, node: &str, publishes: &[String]) -> Context {
        Context { now, node: node.to_string(), publishes: publishes.to_vec(), out: Vec::new(), stop: None }
    }

    /// The virtual time now.
    pub fn now(&self) -> Time {
        self.now
    }

    /// Publishes `msg` on `topic`; subscribers get it after the bus's minimum latency.
    pub fn publish(&mut self, topic: &str, msg: Message) -> Result<()> {
        self.publish_after(Time::ZERO, topic, msg)
    }

    /// Publishes `msg` on `topic` after `delay` (the time the work that makes it takes).
    pub fn publish_after(&mut self, delay: Time, topic: &str, msg: Message) -> Result<()> {
        if !self.publishes.iter().any(|t| t == topic) {
            return Err(Error::Undeclared { node: self.node.clone(), topic: topic.to_string() });
        }
        self.out.push(Outgoing { topic: topic.to_string(), msg, delay });
        Ok(())
    }

    /// A line on `rosout` for people (printed live by `hri run`).
    pub fn log(&mut self, text: impl Into<String>) {
        self.out.push(Outgoing {
            topic: "rosout".into(),
            msg: Message::Log(LogMsg { node: self.node.clone(), text: text.into() }),
            delay: Time::ZERO,
        });
    }

    /// Ends the run after this handler, for `reason`.
    pub fn stop(&mut self, reason: impl Into<String>) {
        self.stop = Some(reason.into());
    }
}
