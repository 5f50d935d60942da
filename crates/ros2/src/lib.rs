//! # hri-ros2: the runtime's topics as ROS 2 messages
//!
//! ROS 2 nodes talk over DDS with topics named `rt/<topic>`, types named `pkg::msg::dds_::Name_` and
//! payloads in plain CDR (XCDR1) with a 4-byte encapsulation header. This crate holds the ROS 2 message
//! types that the runtime's topics map to ([`types`]: the standard ones — `nav_msgs/OccupancyGrid`,
//! `sensor_msgs/LaserScan`, `geometry_msgs/PoseWithCovarianceStamped`, `geometry_msgs/Twist`,
//! `sensor_msgs/Image`, `nav_msgs/Odometry`, `rcl_interfaces/Log` — and ours, `hri_msgs/VPack`, `Belief`,
//! `HumanQuery`, `HumanAnswer`, `MoveResult`, `Goal`, whose `.msg` files are in `hri_msgs/msg/`), the mapping
//! of each runtime topic to its DDS topic, type name and QoS ([`ros_topic`]), and the conversion of a runtime
//! [`hri_bus::msg::Message`] to the CDR bytes a ROS 2 node would send and back ([`encode`], [`decode`]).
//! [`display`] makes, from bus messages, what standard tools draw (the HL belief as an
//! `nav_msgs/OccupancyGrid`, detections as `visualization_msgs/MarkerArray`); [`schema`] has each type's
//! `ros2msg` text. With the `dds` feature (on by default), `dds` puts them on DDS with `rustdds`, and
//! `launch` runs the robot's nodes as ROS 2 processes: the bridge of each, starting, watching and faulting
//! them on one clock, recording what crosses DDS. With the `mcap` feature (on by default), `mcap_file`
//! streams a run to an MCAP file (a ROS 2 bag) and reads it back for replay.
//!
//! ```
//! use hri_bus::msg::{Message, Time};
//! use hri_nav::Twist;
//!
//! let cmd = Message::Twist(Twist { linear: 0.5, angular: -0.25 });
//! let topic = hri_ros2::ros_topic("cmd_vel")?;
//! assert_eq!((topic.dds_name.as_str(), topic.type_name), ("rt/cmd_vel", "geometry_msgs::msg::dds_::Twist_"));
//! let bytes = hri_ros2::encode("cmd_vel", &cmd, Time::ZERO)?;
//! assert_eq!(bytes.len(), 4 + 6 * 8); // the encapsulation header, then six float64
//! assert_eq!(hri_ros2::decode("cmd_vel", &bytes)?, cmd);
//! # Ok::<(), hri_ros2::Error>(())
//! ```

#[cfg(feature = "dds")]
pub mod bench;
#[cfg(feature = "dds")]
pub mod body;
#[cfg(feature = "dds")]
pub mod brain;
mod convert;
#[cfg(feature = "dds")]
pub mod dds;
pub mod display;
#[cfg(feature = "dds")]
pub mod launch;
#[cfg(feature = "mcap")]
pub mod mcap_file;
#[cfg(feature = "dds")]
pub mod nav2;
pub mod schema;
pub mod types;

pub use convert::{BRIDGED, RosTopic, decode, encode, ros_topic};
pub use display::{BELIEF_GRID, DETECTION_MARKERS, Displays, belief_grid, detection_markers};

/// Everything that can fail in `hri-ros2`.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A runtime topic without a ROS 2 mapping yet.
    #[error("topic `{0}` has no ROS 2 mapping; bridged topics: {1}")]
    NotBridged(String, String),
    /// The message's kind is not what the topic carries.
    #[error("topic `{topic}` carries {expected}, not this {found:?} message")]
    WrongMessage {
        /// The topic.
        topic: String,
        /// Its ROS 2 type.
        expected: &'static str,
        /// What was given.
        found: hri_bus::msg::MessageKind,
    },
    /// Bytes that are not the CDR of the topic's type.
    #[error("topic `{topic}`: the payload is not a CDR-encoded {type_name}: {message}")]
    Cdr {
        /// The topic.
        topic: String,
        /// Its ROS 2 type.
        type_name: &'static str,
        /// The decoder's message.
        message: String,
    },
    /// The DDS layer failed (participant, topic, writer or reader).
    #[error("DDS: {0}")]
    Dds(String),
    /// A ROS 2 message whose values do not make a runtime message (e.g. a map of the wrong size).
    #[error("topic `{topic}`: {message}")]
    Value {
        /// The topic.
        topic: String,
        /// What is wrong.
        message: String,
    },
    /// A process's nodes were asked for by a name that is none of the robot's.
    #[error(
        "no node `{unit}` in this robot; its nodes are {nodes} (or, in a team, a robot's namespace such as robot2, or `world`)"
    )]
    NoSuchUnit {
        /// The name asked for.
        unit: String,
        /// The robot's nodes, comma-separated.
        nodes: String,
    },
    /// A node process could not be started or watched.
    #[error("the process of `{unit}`: {source}")]
    Process {
        /// Its unit (a node, a robot's namespace, `world`).
        unit: String,
        /// The cause.
        source: std::io::Error,
    },
    /// A bus problem while running a process's nodes: a node failed, a topic is undeclared.
    #[error(transparent)]
    Bus(#[from] hri_bus::Error),
    /// An MCAP file that could not be written or read.
    #[error("{}: {message}", path.display())]
    Mcap {
        /// The file.
        path: std::path::PathBuf,
        /// What went wrong, and what was expected.
        message: String,
    },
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
