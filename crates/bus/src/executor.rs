//! The in-process bus and its deterministic [`Executor`] on a virtual clock.
//!
//! Events are ordered by a total key, [`EventKey`]: virtual time first; at one time, deliveries of published
//! messages (by publication sequence number) before ticks (by node name). A message published while handling
//! an event reaches its subscribers at least [`ExecutorParams::min_latency`] later, so everything that happens
//! at a time is known before the first event at that time runs: the order never depends on how fast a node
//! computes, and a node fed the same messages sees them in the same order (what [`crate::replay()`] relies on).
//! Nodes start, receive a message and stop in the order of their names, whatever order they were added
//! in. With [`ExecutorParams::realtime`], the executor waits for the wall clock to catch up with the virtual one.

use std::cmp::Reverse;
use std::collections::{BTreeMap, BinaryHeap};
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};

use crate::graph::{Graph, GraphNode, GraphTopic};
use crate::msg::{Message, MessageKind, Qos, Time, topic_spec};
use crate::node::{Context, HandlerError, Interface, Node};
use crate::record::{EventKey, Record, Slot};
use crate::{Error, Result, param};

/// Parameters of the executor.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ExecutorParams {
    /// The least time between a publication and its delivery.
    pub min_latency: Time,
    /// Run no faster than the wall clock times this factor (`None`: as fast as possible).
    pub realtime: Option<f64>,
    /// With `realtime`: virtual time 0 is this wall-clock instant (milliseconds since the Unix epoch), so
    /// that executors in several processes keep one clock (`None`: when the run starts).
    #[serde(default)]
    pub epoch_unix_ms: Option<u64>,
}

impl Default for ExecutorParams {
    fn default() -> Self {
        ExecutorParams { min_latency: Time(1), realtime: None, epoch_unix_ms: None }
    }
}

impl ExecutorParams {
    /// Checks the fields; the error names the bad one.
    pub fn check(&self) -> Result<()> {
        if self.min_latency == Time::ZERO {
            return Err(param(
                "min_latency",
                "must be at least 1 µs (messages cannot arrive before they leave)",
            ));
        }
        if let Some(s) = self.realtime
            && !(s > 0.0 && s.is_finite())
        {
            return Err(param("realtime", format!("speed factor {s} must be positive")));
        }
        Ok(())
    }
}

/// How a run ended.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunSummary {
    /// The virtual time of the last event.
    pub end: Time,
    /// The event a node stopped the run at, with its reason; `None` when the time limit or the events ran
    /// out.
    pub stopped: Option<(EventKey, String)>,
    /// Messages published.
    pub published: u64,
    /// Events handled (deliveries and ticks).
    pub events: u64,
    /// Each node's name and the wall-clock seconds its handlers took so far (start, ticks, messages), in the
    /// order the nodes were added: where the computing went. Not part of any recording (it varies by
    /// machine).
    pub busy_s: Vec<(String, f64)>,
}

struct Slotted<'a> {
    node: Box<dyn Node + 'a>,
    iface: Interface,
    /// Wall-clock time its handlers took.
    busy: Duration,
}

struct TopicState {
    kind: MessageKind,
    qos: Qos,
    subscribers: Vec<usize>,
    publishers: Vec<usize>,
}

enum Item {
    /// Boxed: the largest message (a vision status) is far larger than a tick.
    Deliver {
        topic: String,
        msg: Box<Message>,
    },
    Tick(usize),
}

/// Observes every publication (recording, live printing).
pub type Observer<'a> = Box<dyn FnMut(&Record) + 'a>;

/// The bus and its executor: nodes, topics, the event queue and the virtual clock.
pub struct Executor<'a> {
    params: ExecutorParams,
    nodes: Vec<Slotted<'a>>,
    topics: BTreeMap<String, TopicState>,
    queue: BinaryHeap<Reverse<(EventKey, u64)>>,
    items: BTreeMap<u64, Item>,
    next_item: u64,
    seq: u64,
    now: Time,
    started: bool,
    finished: bool,
    observers: Vec<Observer<'a>>,
    stopped: Option<(EventKey, String)>,
    events: u64,
    wall_start: Option<Instant>,
}

impl<'a> Executor<'a> {
    /// An empty bus.
    pub fn new(params: ExecutorParams) -> Result<Executor<'a>> {
        params.check()?;
        Ok(Executor {
            params,
            nodes: Vec::new(),
            topics: BTreeMap::new(),
            queue: BinaryHeap::new(),
            items: BTreeMap::new(),
            next_item: 0,
            seq: 0,
            now: Time::ZERO,
            started: false,
            finished: false,
            observers: Vec::new(),
            stopped: None,
            events: 0,
            wall_start: None,
        })
    }

    /// Adds a node (before the run starts); its topics must be standard ones ([`crate::msg::TOPICS`], maybe
    /// namespaced) or declared with [`Executor::declare_topic`].
    pub fn add(&mut self, node: Box<dyn Node + 'a>) -> Result<()> {
        if self.started {
            return Err(param("add", "nodes must be added before the run starts"));
        }
        let name = node.name().to_string();
        if self.nodes.iter().any(|n| n.node.name() == name) {
            return Err(Error::DuplicateNode(name));
        }
        let iface = node.interface();
        if iface.period == Some(Time::ZERO) {
            return Err(param("period", format!("node `{name}` ticks with period 0")));
        }
        let index = self.nodes.len();
        for (topics, subscribe) in [(&iface.subscribes, true), (&iface.publishes, false)] {
            for t in topics {
                if !self.topics.contains_key(t) {
                    let spec = topic_spec(t)?;
                    self.declare_topic(t, spec.kind, spec.qos)?;
                }
                if let Some(state) = self.topics.get_mut(t) {
                    if subscribe { state.subscribers.push(index) } else { state.publishers.push(index) }
                }
            }
        }
        if !iface.publishes.iter().any(|t| t == "rosout") {
            let spec = topic_spec("rosout")?;
            self.declare_topic("rosout", spec.kind, spec.qos)?;
        }
        self.nodes.push(Slotted { node, iface, busy: Duration::ZERO });
        Ok(())
    }

    /// Declares a topic outside the standard set, with its kind and QoS.
    pub fn declare_topic(&mut self, name: &str, kind: MessageKind, qos: Qos) -> Result<()> {
        match self.topics.get(name) {
            Some(t) if t.kind != kind => {
                Err(Error::WrongKind { topic: name.into(), expected: t.kind, found: kind })
            }
            Some(_) => Ok(()),
            None => {
                self.topics.insert(
                    name.into(),
                    TopicState { kind, qos, subscribers: Vec::new(), publishers: Vec::new() },
                );
                Ok(())
            }
        }
    }

    /// Calls `observer` with every publication, in publication order.
    pub fn observe(&mut self, observer: Observer<'a>) {
        self.observers.push(observer);
    }

    /// The virtual time now.
    pub fn now(&self) -> Time {
        self.now
    }

    /// The graph: nodes, topics and who publishes and subscribes what.
    pub fn graph(&self) -> Graph {
        Graph {
            nodes: self
                .nodes
                .iter()
                .map(|n| GraphNode {
                    name: n.node.name().to_string(),
                    subscribes: n.iface.subscribes.clone(),
                    publishes: n.iface.publishes.clone(),
                    period_s: n.iface.period.map(Time::secs),
                })
                .collect(),
            topics: self
                .topics
                .iter()
                .map(|(name, t)| GraphTopic { name: name.clone(), kind: t.kind, qos: t.qos })
                .collect(),
        }
    }

    /// Publishes `msg` on `topic` from outside the graph (a test, a replay, a bridge), delivered at `t`
    /// with sequence number `seq` (`None`: the next one).
    pub fn inject(&mut self, t: Time, seq: Option<u64>, from: &str, topic: &str, msg: Message) -> Result<()> {
        let seq = seq.unwrap_or(self.seq);
        self.seq = self.seq.max(seq + 1);
        self.enqueue_publication(t, seq, from, topic, msg)
    }

    fn enqueue_publication(
        &mut self,
        t: Time,
        seq: u64,
        from: &str,
        topic: &str,
        msg: Message,
    ) -> Result<()> {
        let Some(state) = self.topics.get(topic) else {
            return Err(Error::UnknownTopic(topic.to_string()));
        };
        if state.kind != msg.kind() {
            return Err(Error::WrongKind { topic: topic.into(), expected: state.kind, found: msg.kind() });
        }
        let record = Record { t, seq, node: from.to_string(), topic: topic.to_string(), msg };
        for o in &mut self.observers {
            o(&record);
        }
        let Record { topic, msg, .. } = record;
        self.push(EventKey { t, slot: Slot::Delivery(seq) }, Item::Deliver { topic, msg: Box::new(msg) });
        Ok(())
    }

    fn push(&mut self, key: EventKey, item: Item) {
        let id = self.next_item;
        self.next_item += 1;
        self.items.insert(id, item);
        self.queue.push(Reverse((key, id)));
    }

    fn flush(&mut self, index: usize, ctx: Context) -> Result<()> {
        let from = self.nodes[index].node.name().to_string();
        for o in ctx.out {
            let t = self.now.after(o.delay.max(self.params.min_latency));
            let seq = self.seq;
            self.seq += 1;
            self.enqueue_publication(t, seq, &from, &o.topic, o.msg)
                .map_err(|e| failed(&from, Box::new(e)))?;
        }
        Ok(())
    }

    fn start(&mut self) -> Result<()> {
        self.started = true;
        // Joining a shared clock late (a restarted process): start at the virtual time it shows now.
        if let (Some(ms), Some(speed)) = (self.params.epoch_unix_ms, self.params.realtime) {
            let now = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).unwrap_or_default();
            if let Some(late) = now.checked_sub(Duration::from_millis(ms)) {
                self.now = Time::from_secs(late.as_secs_f64() * speed);
            }
        }
        // Nodes in name order, so that nothing depends on the order they were added in.
        self.nodes.sort_by(|a, b| a.node.name().cmp(b.node.name()));
        for t in self.topics.values_mut() {
            t.subscribers.clear();
            t.publishers.clear();
        }
        for (i, n) in self.nodes.iter().enumerate() {
            for (topics, subscribe) in [(&n.iface.subscribes, true), (&n.iface.publishes, false)] {
                for name in topics {
                    if let Some(t) = self.topics.get_mut(name) {
                        if subscribe { t.subscribers.push(i) } else { t.publishers.push(i) }
                    }
                }
            }
        }
        self.wall_start = Some(match self.params.epoch_unix_ms {
            None => Instant::now(),
            Some(ms) => {
                let now =
                    std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).unwrap_or_default();
                let epoch = Duration::from_millis(ms);
                // The instant of the epoch on the monotonic clock (later than now when it is ahead).
                match now.checked_sub(epoch) {
                    Some(past) => Instant::now().checked_sub(past).unwrap_or_else(Instant::now),
                    None => Instant::now() + (epoch - now),
                }
            }
        });
        for i in 0..self.nodes.len() {
            let n = &mut self.nodes[i];
            let mut ctx = Context::new(self.now, n.node.name(), &n.iface.publishes);
            let began = Instant::now();
            let r = n.node.on_start(&mut ctx).map_err(|e| failed(n.node.name(), e));
            n.busy += began.elapsed();
            r?;
            if let Some(p) = n.iface.period {
                let key = EventKey { t: self.now.after(p), slot: Slot::Tick(n.node.name().to_string()) };
                self.push(key, Item::Tick(i));
            }
            self.flush(i, ctx)?;
        }
        Ok(())
    }

    /// Runs events up to virtual time `end` (inclusive), until a node stops the run, or until `last` (an
    /// event key: events after it do not run; replay uses it). Returns how the run ended; call
    /// [`Executor::finish`] when done.
    pub fn run(&mut self, end: Time, last: Option<&EventKey>) -> Result<RunSummary> {
        if !self.started {
            self.start()?;
        }
        while self.stopped.is_none() {
            let Some(Reverse((key, _))) = self.queue.peek() else { break };
            if key.t > end || last.is_some_and(|l| key > l) {
                break;
            }
            let Some(Reverse((key, id))) = self.queue.pop() else { break };
            let Some(item) = self.items.remove(&id) else { continue };
            self.now = key.t;
            if let (Some(speed), Some(start)) = (self.params.realtime, self.wall_start) {
                let due = start + Duration::from_secs_f64(key.t.secs() / speed);
                if let Some(wait) = due.checked_duration_since(Instant::now()) {
                    std::thread::sleep(wait);
                }
            }
            self.events += 1;
            match item {
                Item::Deliver { topic, msg } => self.deliver(&key, &topic, &msg)?,
                Item::Tick(i) => {
                    let n = &mut self.nodes[i];
                    let mut ctx = Context::new(self.now, n.node.name(), &n.iface.publishes);
                    let began = Instant::now();
                    let r = n.node.on_tick(&mut ctx).map_err(|e| failed(n.node.name(), e));
                    n.busy += began.elapsed();
                    r?;
                    if let Some(p) = n.iface.period {
                        let next =
                            EventKey { t: self.now.after(p), slot: Slot::Tick(n.node.name().to_string()) };
                        self.push(next, Item::Tick(i));
                    }
                    let stop = ctx.stop.take();
                    self.flush(i, ctx)?;
                    if let Some(reason) = stop {
                        self.stopped = Some((key, reason));
                    }
                }
            }
        }
        Ok(RunSummary {
            end: self.now,
            stopped: self.stopped.clone(),
            published: self.seq,
            events: self.events,
            busy_s: self.nodes.iter().map(|n| (n.node.name().to_string(), n.busy.as_secs_f64())).collect(),
        })
    }

    fn deliver(&mut self, key: &EventKey, topic: &str, msg: &Message) -> Result<()> {
        let subscribers = self.topics.get(topic).map(|t| t.subscribers.clone()).unwrap_or_default();
        for i in subscribers {
            let n = &mut self.nodes[i];
            let mut ctx = Context::new(self.now, n.node.name(), &n.iface.publishes);
            let began = Instant::now();
            let r = n.node.on_message(&mut ctx, topic, msg).map_err(|e| failed(n.node.name(), e));
            n.busy += began.elapsed();
            r?;
            let stop = ctx.stop.take();
            self.flush(i, ctx)?;
            if let Some(reason) = stop {
                self.stopped.get_or_insert((key.clone(), reason));
            }
        }
        Ok(())
    }

    /// After a stop, delivers the messages published up to `within` after it (no ticks): a node whose
    /// messages leave the process (a bridge) gets the last word out, such as the planner's verdict.
    pub fn deliver_pending(&mut self, within: Time) -> Result<()> {
        let until = self.now.after(within);
        while let Some(Reverse((key, _))) = self.queue.peek() {
            if key.t > until {
                break;
            }
            let Some(Reverse((key, id))) = self.queue.pop() else { break };
            if let Some(Item::Deliver { topic, msg }) = self.items.remove(&id) {
                self.now = key.t;
                self.deliver(&key, &topic, &msg)?;
            }
        }
        Ok(())
    }

    /// Ends the run: calls every node's `on_stop` (once; later calls do nothing).
    pub fn finish(&mut self) -> Result<()> {
        if self.finished {
            return Ok(());
        }
        self.finished = true;
        for i in 0..self.nodes.len() {
            let n = &mut self.nodes[i];
            let mut ctx = Context::new(self.now, n.node.name(), &n.iface.publishes);
            n.node.on_stop(&mut ctx).map_err(|e| failed(n.node.name(), e))?;
            self.flush(i, ctx)?;
        }
        Ok(())
    }
}

fn failed(node: &str, e: HandlerError) -> Error {
    Error::NodeFailed { node: node.to_string(), error: e }
}
