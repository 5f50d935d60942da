//! Replaying one node against a recording: [`replay`] feeds it the recorded messages at their recorded
//! times and order and compares what it publishes with what it published in the run.

use serde::{Deserialize, Serialize};

use crate::Result;
use crate::executor::{Executor, ExecutorParams};
use crate::msg::Time;
use crate::node::Node;
use crate::record::{Record, Recording};

/// A replay of one node against a recording.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReplayReport {
    /// The node.
    pub node: String,
    /// Recorded messages fed to it.
    pub inputs: usize,
    /// What it published in the recording.
    pub expected: usize,
    /// What it published in the replay.
    pub produced: usize,
    /// The first publication that differs (index into the node's publications), with both sides.
    pub first_difference: Option<ReplayDifference>,
}

/// Where a replay diverged.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReplayDifference {
    /// Index into the node's publications.
    pub index: usize,
    /// The recorded publication, if there was one.
    pub expected: Option<Record>,
    /// The replayed publication, if there was one.
    pub produced: Option<Record>,
}

impl ReplayReport {
    /// The replay published exactly what was recorded.
    pub fn identical(&self) -> bool {
        self.first_difference.is_none()
    }
}

/// Runs `node` alone, fed the recorded messages on the topics it subscribes to (those it did not publish
/// itself) at their recorded times and order, up to the recorded stop, and compares what it publishes with
/// what it published in the recording.
pub fn replay<'a>(node: Box<dyn Node + 'a>, recording: &Recording) -> Result<ReplayReport> {
    let name = node.name().to_string();
    let iface = node.interface();
    let mut ex = Executor::new(ExecutorParams::default())?;
    ex.add(node)?;
    let produced = std::rc::Rc::new(std::cell::RefCell::new(Vec::new()));
    let sink = produced.clone();
    let me = name.clone();
    ex.observe(Box::new(move |r: &Record| {
        if r.node == me {
            sink.borrow_mut().push(r.clone());
        }
    }));
    let mut inputs = 0;
    let last_t = recording.records.iter().map(|r| r.t).max().unwrap_or(Time::ZERO);
    for r in &recording.records {
        if r.node != name && iface.subscribes.contains(&r.topic) {
            ex.inject(r.t, Some(r.seq), &r.node, &r.topic, r.msg.clone())?;
            inputs += 1;
        }
    }
    let last = recording.stop.as_ref().map(|(k, _)| k);
    let end = last.map_or(last_t, |k| k.t);
    ex.run(end, last)?;
    if recording.stop.is_some() {
        ex.finish()?;
    }
    let produced = produced.borrow().clone();
    let expected: Vec<&Record> = recording.by(&name).collect();
    let n = expected.len().max(produced.len());
    let first_difference = (0..n)
        .find(|&i| {
            let (a, b) = (expected.get(i), produced.get(i));
            !matches!((a, b), (Some(a), Some(b)) if a.t == b.t && a.topic == b.topic && a.msg == b.msg)
        })
        .map(|index| ReplayDifference {
            index,
            expected: expected.get(index).map(|r| (*r).clone()),
            produced: produced.get(index).cloned(),
        });
    Ok(ReplayReport {
        node: name.clone(),
        inputs,
        expected: expected.len(),
        produced: produced.len(),
        first_difference,
    })
}
