//! Recording a run ([`Recording`], every publication in order, to a JSON-lines file), and the total order
//! of the bus's events ([`EventKey`]). Replaying one node against a recording is [`crate::replay()`].
//!
//! The file's first line is a header (`{"format":"hri-recording","version":1}`), then one [`Record`] per
//! line, then, when a node stopped the run, the event it stopped at. Floats are written so that they read
//! back bit for bit, so a replay sees exactly the messages of the run.

use std::io::Write;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::msg::{Message, Time};
use crate::{Error, Result};

/// Where an event sits among events of the same time.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Slot {
    /// The delivery of publication number `seq`.
    Delivery(u64),
    /// The tick of the named node.
    Tick(String),
}

/// The total order of events.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct EventKey {
    /// When.
    pub t: Time,
    /// Which, at that time.
    pub slot: Slot,
}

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
    Record(Box<Record>),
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
                Line::Record(r) if header => rec.records.push(*r),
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
    // `Line` is untagged: its `Record` line is the record itself, written here without a copy.
    writeln!(w, "{}", serde_json::to_string(r)?)
}
