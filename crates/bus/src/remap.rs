//! Namespaces: [`Remapped`] runs a node under a namespace, as ROS's remapping does — its topics become
//! `ns/topic` except the ones shared by everyone (the map, the person, the team's belief, `rosout`), and its
//! name becomes `ns/name` — so that several robots made of the same nodes share one bus.

use crate::msg::Message;
use crate::node::{Context, HandlerResult, Interface, Node, Outgoing};

/// Topics every robot shares.
pub const SHARED_TOPICS: &[&str] = &[
    "map",
    "world/doors",
    "world/door_commands",
    "human/query",
    "human/answer",
    "belief",
    "rosout",
    "planner/status",
];

/// A node under a namespace.
pub struct Remapped<'a> {
    inner: Box<dyn Node + 'a>,
    name: String,
    ns: String,
    shared: Vec<String>,
    inner_publishes: Vec<String>,
}

impl<'a> Remapped<'a> {
    /// `inner` under namespace `ns` (no trailing slash), sharing [`SHARED_TOPICS`].
    pub fn new(inner: Box<dyn Node + 'a>, ns: &str) -> Remapped<'a> {
        let name = format!("{ns}/{}", inner.name());
        let inner_publishes = inner.interface().publishes;
        Remapped {
            inner,
            name,
            ns: ns.to_string(),
            shared: SHARED_TOPICS.iter().map(|s| s.to_string()).collect(),
            inner_publishes,
        }
    }

    fn outer(&self, topic: &str) -> String {
        if self.shared.iter().any(|s| s == topic) {
            topic.to_string()
        } else {
            format!("{}/{topic}", self.ns)
        }
    }

    fn inner_topic<'t>(&self, topic: &'t str) -> &'t str {
        topic.strip_prefix(self.ns.as_str()).and_then(|t| t.strip_prefix('/')).unwrap_or(topic)
    }

    /// Runs `f` on the inner node with a context in its own topic names, then passes what it published on
    /// under the outer names.
    fn call(
        &mut self,
        ctx: &mut Context,
        f: impl FnOnce(&mut dyn Node, &mut Context) -> HandlerResult,
    ) -> HandlerResult {
        let mut inner = Context::new(ctx.now, &self.name, &self.inner_publishes);
        f(self.inner.as_mut(), &mut inner)?;
        for o in inner.out {
            let topic = self.outer(&o.topic);
            ctx.out.push(Outgoing { topic, ..o });
        }
        if let Some(s) = inner.stop {
            ctx.stop = Some(s);
        }
        Ok(())
    }
}

impl Node for Remapped<'_> {
    fn name(&self) -> &str {
        &self.name
    }

    fn interface(&self) -> Interface {
        let i = self.inner.interface();
        Interface {
            subscribes: i.subscribes.iter().map(|t| self.outer(t)).collect(),
            publishes: i.publishes.iter().map(|t| self.outer(t)).collect(),
            period: i.period,
        }
    }

    fn on_start(&mut self, ctx: &mut Context) -> HandlerResult {
        self.call(ctx, |n, c| n.on_start(c))
    }

    fn on_message(&mut self, ctx: &mut Context, topic: &str, msg: &Message) -> HandlerResult {
        let t = self.inner_topic(topic).to_string();
        self.call(ctx, |n, c| n.on_message(c, &t, msg))
    }

    fn on_tick(&mut self, ctx: &mut Context) -> HandlerResult {
        self.call(ctx, |n, c| n.on_tick(c))
    }

    fn on_stop(&mut self, ctx: &mut Context) -> HandlerResult {
        self.call(ctx, |n, c| n.on_stop(c))
    }
}
