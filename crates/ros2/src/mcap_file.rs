//! Runs as MCAP files, the format of ROS 2 bags (rosbag2's default since Iron), written as the run goes.
//!
//! [`McapRecorder`] takes every bus publication ([`Record`]) as it happens and writes it twice over:
//! - the bridged topics as ROS 2 messages: channel `/<topic>` (`/map`, `/camera/image`, `/amcl_pose`,
//!   `/robot2/belief`, ...), CDR payloads (encoding `cdr`) with `ros2msg` schemas ([`crate::schema`]), what
//!   rosbag2 writes, so that `ros2 bag info`, Foxglove and the Python `mcap-ros2-support` reader open them;
//!   and what the robot knows as standard tools draw it ([`crate::display`]): each HL belief as an
//!   `nav_msgs/OccupancyGrid` on `/belief_grid`, each detection as a marker on `/detection_markers`;
//! - every bus message as JSON on channel `/hri/bus/<topic>` (encoding `json`, no schema): the record
//!   exactly as the bus delivered it (time, sequence number, publisher, message), so that
//!   [`read_mcap`] gives back the [`Recording`] and `hri replay run.mcap` checks every node. A camera
//!   image's pixels are not repeated there: its JSON record names the ROS channel whose message of the
//!   same sequence number holds them (the image's CDR form is lossless).
//!
//! The run's stop, when a node stopped it, is the one message on `/hri/stop`. Chunks are not compressed
//! (as rosbag2's default): writing costs a copy of each message and no more.
//!
//! ```
//! use hri_bus::msg::{Message, Time};
//! use hri_bus::{Record, Recording};
//! use hri_nav::Twist;
//!
//! let path = std::env::temp_dir().join(format!("hri-mcap-doc-{}.mcap", std::process::id()));
//! let mut rec = hri_ros2::mcap_file::McapRecorder::create(&path, Default::default())?;
//! let msg = Message::Twist(Twist { linear: 0.5, angular: 0.0 });
//! let record = Record { t: Time(250_000), seq: 0, node: "move_base".into(), topic: "cmd_vel".into(), msg };
//! rec.record(&record)?;
//! let written = rec.finish(None)?;
//! assert_eq!((written.records, written.ros_messages), (1, 1));
//! assert_eq!(hri_ros2::mcap_file::read_mcap(&path)?, Recording { records: vec![record], stop: None });
//! # std::fs::remove_file(&path).ok();
//! # Ok::<(), hri_ros2::Error>(())
//! ```

use std::collections::BTreeMap;
use std::io::{BufReader, BufWriter, Read, Write};
use std::path::{Path, PathBuf};

use hri_bus::msg::{Message, Time};
use hri_bus::{EventKey, Record, Recording};
use serde::{Deserialize, Serialize};

use crate::{Error, Result};

/// The prefix of the JSON channels that carry every bus message.
pub const BUS_PREFIX: &str = "/hri/bus/";
/// The channel of the run's stop.
pub const STOP_TOPIC: &str = "/hri/stop";

/// What the recorder needs to know beyond the messages.
#[derive(Clone, Debug, PartialEq)]
pub struct McapParams {
    /// Map cells per side of a scene cell (the planner's `scene_block`), for `/belief_grid`; `None`:
    /// no display topics.
    pub scene_block: Option<usize>,
}

impl Default for McapParams {
    fn default() -> Self {
        McapParams { scene_block: Some(4) }
    }
}

/// What a finished recording holds.
#[derive(Clone, Debug, PartialEq)]
pub struct McapSummary {
    /// The file.
    pub path: PathBuf,
    /// Bus records (the JSON channels).
    pub records: u64,
    /// ROS 2 messages (the CDR channels, the display topics included).
    pub ros_messages: u64,
    /// The file's size in bytes.
    pub bytes: u64,
}

/// One bus record as JSON: the [`Record`], or, for a message whose ROS 2 form is lossless and holds
/// most of its bytes (a camera image), the ROS channel that holds it instead of `msg`.
#[derive(Serialize)]
struct BusLineRef<'a> {
    t: Time,
    seq: u64,
    node: &'a str,
    topic: &'a str,
    #[serde(skip_serializing_if = "Option::is_none")]
    msg: Option<&'a Message>,
    #[serde(skip_serializing_if = "Option::is_none")]
    ros: Option<&'a str>,
}

#[derive(Deserialize)]
struct BusLine {
    t: Time,
    seq: u64,
    node: String,
    topic: String,
    #[serde(default)]
    msg: Option<Message>,
    #[serde(default)]
    ros: Option<String>,
}

#[derive(Serialize, Deserialize)]
struct StopLine {
    stop: EventKey,
    reason: String,
}

/// Streams a run to an MCAP file (see the module's documentation).
pub struct McapRecorder {
    path: PathBuf,
    writer: mcap::Writer<BufWriter<std::fs::File>>,
    /// Schema ids by DDS type name.
    schemas: BTreeMap<&'static str, u16>,
    /// Channel ids by MCAP topic.
    channels: BTreeMap<String, u16>,
    /// The display messages (`/belief_grid`, `/detection_markers`), with `scene_block`.
    displays: Option<crate::Displays>,
    records: u64,
    ros_messages: u64,
}

impl McapRecorder {
    /// Creates (or truncates) `path` and writes the file's header.
    pub fn create(path: impl AsRef<Path>, params: McapParams) -> Result<McapRecorder> {
        let path = path.as_ref().to_path_buf();
        let file = std::fs::File::create(&path).map_err(|e| mcap_error(&path, e))?;
        let writer = mcap::WriteOptions::new()
            .compression(None)
            .profile("ros2")
            .library(concat!("hri ", env!("CARGO_PKG_VERSION")))
            .create(BufWriter::new(file))
            .map_err(|e| mcap_error(&path, e))?;
        Ok(McapRecorder {
            path,
            writer,
            schemas: BTreeMap::new(),
            channels: BTreeMap::new(),
            displays: params.scene_block.map(crate::Displays::new).transpose()?,
            records: 0,
            ros_messages: 0,
        })
    }

    /// The file being written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    fn channel(&mut self, topic: &str, dds_type: Option<&'static str>) -> Result<u16> {
        if let Some(&id) = self.channels.get(topic) {
            return Ok(id);
        }
        let path = self.path.clone();
        let (schema, encoding) = match dds_type {
            Some(ty) => {
                let id = match self.schemas.get(ty) {
                    Some(&id) => id,
                    None => {
                        let text = crate::schema::ros2msg(ty)?;
                        let name = crate::schema::schema_name(ty);
                        let id = self
                            .writer
                            .add_schema(&name, "ros2msg", text.as_bytes())
                            .map_err(|e| mcap_error(&path, e))?;
                        self.schemas.insert(ty, id);
                        id
                    }
                };
                (id, "cdr")
            }
            None => (0, "json"),
        };
        let id = self
            .writer
            .add_channel(schema, topic, encoding, &BTreeMap::new())
            .map_err(|e| mcap_error(&path, e))?;
        self.channels.insert(topic.to_string(), id);
        Ok(id)
    }

    fn write(&mut self, channel_id: u16, seq: u64, t: Time, data: &[u8]) -> Result<()> {
        let ns = t.0.saturating_mul(1000);
        // MCAP's sequence numbers are 32 bits: a run's publications wrap past 4 billion, which the reader
        // allows for (it pairs an image with the latest ROS message of its channel).
        let header =
            mcap::records::MessageHeader { channel_id, sequence: seq as u32, log_time: ns, publish_time: ns };
        self.writer.write_to_known_channel(&header, data).map_err(|e| mcap_error(&self.path, e))
    }

    /// Writes one publication: its ROS 2 message (if its topic is bridged), the belief grid (for a
    /// belief, once a map has been seen) and its JSON record.
    pub fn record(&mut self, r: &Record) -> Result<()> {
        let mut ros_channel = None;
        if let Ok(topic) = crate::ros_topic(&r.topic)
            && crate::display::display_topic(&r.topic).is_none()
        {
            let bytes = crate::encode(&r.topic, &r.msg, r.t)?;
            let name = format!("/{}", r.topic);
            let id = self.channel(&name, Some(topic.type_name))?;
            self.write(id, r.seq, r.t, &bytes)?;
            self.ros_messages += 1;
            ros_channel = Some(name);
        }
        let displays = self.displays.as_mut().map(|d| d.of(&r.topic, &r.msg, r.t)).transpose()?;
        if let Some(d) = displays.flatten() {
            let ty = crate::display::display_topic(&d.topic).map(|t| t.type_name);
            let id = self.channel(&format!("/{}", d.topic), ty)?;
            self.write(id, r.seq, r.t, &d.bytes)?;
            self.ros_messages += 1;
        }
        let by_ros = matches!(r.msg, Message::Image(_)) && ros_channel.is_some();
        let line = BusLineRef {
            t: r.t,
            seq: r.seq,
            node: &r.node,
            topic: &r.topic,
            msg: (!by_ros).then_some(&r.msg),
            ros: if by_ros { ros_channel.as_deref() } else { None },
        };
        let json = serde_json::to_vec(&line).map_err(|e| mcap_error(&self.path, e))?;
        let id = self.channel(&format!("{BUS_PREFIX}{}", r.topic), None)?;
        self.write(id, r.seq, r.t, &json)?;
        self.records += 1;
        Ok(())
    }

    /// Writes the stop (if a node stopped the run) and the file's summary, and closes it.
    pub fn finish(mut self, stop: Option<&(EventKey, String)>) -> Result<McapSummary> {
        if let Some((key, reason)) = stop {
            let line = StopLine { stop: key.clone(), reason: reason.clone() };
            let json = serde_json::to_vec(&line).map_err(|e| mcap_error(&self.path, e))?;
            let id = self.channel(STOP_TOPIC, None)?;
            self.write(id, 0, key.t, &json)?;
        }
        self.writer.finish().map_err(|e| mcap_error(&self.path, e))?;
        let path = self.path.clone();
        let mut file = self.writer.into_inner();
        file.flush().map_err(|e| mcap_error(&path, e))?;
        let bytes = std::fs::metadata(&path).map(|m| m.len()).map_err(|e| mcap_error(&path, e))?;
        Ok(McapSummary { path, records: self.records, ros_messages: self.ros_messages, bytes })
    }
}

fn mcap_error(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Mcap { path: path.to_path_buf(), message: e.to_string() }
}

/// Reads the recording back from an MCAP file written by [`McapRecorder`] (the `/hri/bus/*` channels,
/// with the images from their ROS channels), streaming it from the file.
pub fn read_mcap(path: impl AsRef<Path>) -> Result<Recording> {
    let path = path.as_ref();
    let file = std::fs::File::open(path).map_err(|e| mcap_error(path, e))?;
    read_mcap_from(BufReader::new(file), path)
}

/// [`read_mcap`] from any byte source; `path` names it in errors.
pub fn read_mcap_from(source: impl Read, path: &Path) -> Result<Recording> {
    let mut rec = Recording::default();
    // The latest ROS message of each CDR channel: (sequence, payload).
    let mut latest: BTreeMap<String, (u32, Vec<u8>)> = BTreeMap::new();
    let mut bus_channels = 0usize;
    let mut seen_channels: Vec<u16> = Vec::new();
    for (i, m) in mcap::io::MessageReader::new(source).enumerate() {
        let m = m.map_err(|e| {
            mcap_error(
                path,
                format!("{e} (after {i} messages); expected an MCAP file that `hri run --out` wrote"),
            )
        })?;
        let topic = m.channel.topic.as_str();
        let bad = |what: String| mcap_error(path, format!("message {} on {topic}: {what}", i + 1));
        if let Some(bus) = topic.strip_prefix(BUS_PREFIX) {
            if !seen_channels.contains(&m.channel.id) {
                seen_channels.push(m.channel.id);
                bus_channels += 1;
            }
            let line: BusLine = serde_json::from_slice(&m.data)
                .map_err(|e| bad(format!("{e}; expected a record {{t, seq, node, topic, msg}}")))?;
            if line.topic != bus {
                return Err(bad(format!("a record of topic `{}` on the channel of `{bus}`", line.topic)));
            }
            let msg = match (line.msg, line.ros) {
                (Some(msg), _) => msg,
                (None, Some(ros)) => {
                    let (seq, bytes) = latest.get(&ros).ok_or_else(|| {
                        bad(format!("its message is on {ros}, where nothing came before it"))
                    })?;
                    if *seq != line.seq as u32 {
                        return Err(bad(format!(
                            "its message is on {ros}, whose latest message has sequence {seq}, not {}",
                            line.seq as u32
                        )));
                    }
                    crate::decode(&line.topic, bytes)?
                }
                (None, None) => return Err(bad("a record with neither `msg` nor `ros`".into())),
            };
            rec.records.push(Record { t: line.t, seq: line.seq, node: line.node, topic: line.topic, msg });
        } else if topic == STOP_TOPIC {
            let line: StopLine = serde_json::from_slice(&m.data)
                .map_err(|e| bad(format!("{e}; expected {{stop, reason}}")))?;
            rec.stop = Some((line.stop, line.reason));
        } else if m.channel.message_encoding == "cdr" {
            latest.insert(topic.to_string(), (m.sequence, m.data.into_owned()));
        }
    }
    if bus_channels == 0 {
        return Err(mcap_error(
            path,
            format!(
                "no {BUS_PREFIX}* channels: this MCAP file holds ROS 2 messages only, not a run recorded by `hri run --out` (which replays)"
            ),
        ));
    }
    Ok(rec)
}
