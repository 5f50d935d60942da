//! Recording a run ([`Recording`], every publication in order, to a JSON-lines file) and replaying one
//! node against it ([`replay`]).
//!
//! The file's first line is a header (`{"format":"hri-recording","version":1}`), then one [`Record`] per
//! line, then, when a node stopped the run, the event it stopped at. Floats are written so that they read
//! back bit for bit, so a replay sees exactly the messages of the run.

use std::io::Write;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::executor::{EventKey, Executor, ExecutorParams};
use crate::msg::{Message, Time};
use crate::node::Node;
use crate::{Error, Result};

/// One publication: when it is delivered, its sequence number, who published it, where, what.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Record {
    /// Delivery time.
    pub t: Time,
    /// Publication sequence number (orders deliveries of the same time).
    pub seq: u64,
    /// The publishing node.
    pub node: String,
    /// The topic.
    pub topic: String,
    /// The message.
    pub msg: Message,
}

/// A recorded run.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Recording {
    /// Every publication, in publication order.
    pub records: Vec<Record>,
    /// The event a node stopped the run at, and why.
    pub stop: Option<(EventKey, String)>,
}

#[derive(Serialize, Deserialize)]
#[serde(untagged)]
enum Line {
    Header { format: String, version: u32 },
    Record(Record),
    Stop { stop: EventKey, reason: String },
}

const FORMAT: &str = "hri-recording";

impl Recording {
    /// Writes the JSON-lines form.
    pub fn write_to(&self, w: &mut dyn Write) -> std::io::Result<()> {
        writeln!(w, "{}", serde_json::to_string(&Line::Header { format: FORMAT.into(), version: 1 })?)?;
        for r in &self.records {
            write_record(w, r)?;
        }
        if let Some((stop, reason)) = &self.stop {
            let line = Line::Stop { stop: stop.clone(), reason: reason.clone() };
            writeln!(w, "{}", serde_json::to_string(&line)?)?;
        }
        Ok(())
    }

    /// Writes the file.
    pub fn write(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        let io = |source| Error::Io { path: path.into(), source };
        let file = std::fs::File::create(path).map_err(io)?;
        let mut w = std::io::BufWriter::new(file);
        self.write_to(&mut w).map_err(io)?;
        w.flush().map_err(io)
    }

    /// Reads a file.
    pub fn read(path: impl AsRef<Path>) -> Result<Recording> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| Error::Io { path: path.into(), source })?;
        Recording::parse(&text, path)
    }

    /// Parses the JSON-lines form; `path` names the source in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Recording> {
        let bad = |line: usize, column: usize, message: String| Error::Recording {
            path: path.into(),
            line,
            column,
            message,
        };
        let mut rec = Recording::default();
        let mut header = false;
        for (i, l) in text.lines().enumerate() {
            if l.trim().is_empty() {
                continue;
            }
            if rec.stop.is_some() {
                return Err(bad(
                    i + 1,
                    1,
                    "a line after the stop line; the stop line must be the last".into(),
                ));
            }
            let line: Line = serde_json::from_str(l).map_err(|e| {
                bad(
                    i + 1,
                    e.column(),
                    format!("{e}; expected a header, a record {{t, seq, node, topic, msg}} or a stop line"),
                )
            })?;
            match line {
                Line::Header { format, version } => {
                    if header || !rec.records.is_empty() {
                        return Err(bad(i + 1, 1, "a second header".into()));
                    }
                    if format != FORMAT || version != 1 {
                        return Err(bad(
                            i + 1,
                            1,
                            format!(
                                "found format `{format}` version {version}, expected `{FORMAT}` version 1"
                            ),
                        ));
                    }
                    header = true;
                }
                Line::Record(r) if header => rec.records.push(r),
                Line::Stop { stop, reason } if header => rec.stop = Some((stop, reason)),
                _ => {
                    return Err(bad(
                        i + 1,
                        1,
                        format!("expected the header line {{\"format\":\"{FORMAT}\",\"version\":1}} first"),
                    ));
                }
            }
        }
        if !header {
            return Err(bad(1, 1, "empty file; expected the header line".into()));
        }
        Ok(rec)
    }

    /// The records published by `node`.
    pub fn by<'a>(&'a self, node: &'a str) -> impl Iterator<Item = &'a Record> + 'a {
        self.records.iter().filter(move |r| r.node == node)
    }
}

/// Writes one record as a line (for streaming a run to a file as it goes).
pub fn write_record(w: &mut dyn Write, r: &Record) -> std::io::Result<()> {
    writeln!(w, "{}", serde_json::to_string(&Line::Record(r.clone()))?)
}

/// The header line (for streaming).
pub fn write_header(w: &mut dyn Write) -> std::io::Result<()> {
    writeln!(w, "{}", serde_json::to_string(&Line::Header { format: FORMAT.into(), version: 1 })?)
}

/// The stop line (for streaming).
pub fn write_stop(w: &mut dyn Write, stop: &EventKey, reason: &str) -> std::io::Result<()> {
    writeln!(w, "{}", serde_json::to_string(&Line::Stop { stop: stop.clone(), reason: reason.into() })?)
}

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
