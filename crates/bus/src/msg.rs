//! The typed messages of the integration contract (DESIGN.md, "Messages") and the topics that carry them.
//!
//! Every topic carries one [`MessageKind`]; [`TOPICS`] names each standard topic with its kind and the QoS
//! ROS 2 gives such a topic. Payloads follow the ROS messages' semantics (`nav_msgs/OccupancyGrid`,
//! `sensor_msgs/LaserScan`, ...), planar where the robot is planar.

use hri_nav::{LaserScan, MoveResult, OccupancyGrid, Pose2, PoseEstimate, Twist};
use serde::{Deserialize, Serialize};

use crate::{Error, Result};

/// Virtual time in microseconds since the start of the run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(transparent)]
pub struct Time(pub u64);

impl Time {
    /// Zero.
    pub const ZERO: Time = Time(0);

    /// From seconds (negative and NaN become 0).
    pub fn from_secs(s: f64) -> Time {
        Time((s.max(0.0) * 1e6).round() as u64)
    }

    /// In seconds.
    pub fn secs(self) -> f64 {
        self.0 as f64 / 1e6
    }

    /// `self + d`, saturating.
    pub fn after(self, d: Time) -> Time {
        Time(self.0.saturating_add(d.0))
    }
}

/// An occupancy grid as `nav_msgs/OccupancyGrid` carries it: row-major from the bottom row, −1 unknown,
/// 0..=100 occupancy in percent.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MapMsg {
    /// Cells per row.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Metres per cell.
    pub resolution: f64,
    /// The lower-left corner of cell (0, 0).
    pub origin: Pose2,
    /// The cells.
    pub data: Vec<i8>,
}

impl MapMsg {
    /// The message for a grid.
    pub fn from_grid(grid: &OccupancyGrid) -> MapMsg {
        MapMsg {
            width: grid.width(),
            height: grid.height(),
            resolution: grid.resolution(),
            origin: grid.origin(),
            data: grid.data().to_vec(),
        }
    }

    /// The grid it carries (checked: size, values, resolution).
    pub fn to_grid(&self) -> Result<OccupancyGrid> {
        Ok(OccupancyGrid::from_data(
            self.width,
            self.height,
            self.resolution,
            self.origin,
            self.data.clone(),
        )?)
    }
}

/// Odometry: the pose in the odometry frame and the velocity (`nav_msgs/Odometry`, planar).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Odometry {
    /// Pose in the odometry frame (drifts).
    pub pose: Pose2,
    /// Velocity in the robot frame.
    pub twist: Twist,
}

/// A navigation goal with its id (`move_base/goal`, `navigation_goals`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Goal {
    /// Chosen by the sender; the result carries it back.
    pub id: u64,
    /// Where to go (map frame).
    pub pose: Pose2,
    /// Who asked (a node or a person).
    pub from: String,
}

/// How a goal ended (`move_base/result`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GoalResult {
    /// The goal's id.
    pub id: u64,
    /// `Arrived`, `Canceled` or `NotArrived` with the reason.
    pub result: MoveResult,
}

/// One object the vision found in an image.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Detection {
    /// The object's class ("blue box").
    pub class: String,
    /// Metres from the robot.
    pub distance: f64,
    /// Radians, robot frame, counter-clockwise from the heading.
    pub bearing: f64,
    /// How sure the vision is.
    pub probability: f64,
}

/// A region of interest examined, in pixels.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Roi {
    /// Left column.
    pub x: u32,
    /// Top row.
    pub y: u32,
    /// Width.
    pub w: u32,
    /// Height.
    pub h: u32,
}

/// What the vision found in one image (`v_pack`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct VPack {
    /// The image analysed.
    pub image_id: u64,
    /// The capture request it answers (0: none).
    pub capture_id: u64,
    /// The detections.
    pub detections: Vec<Detection>,
    /// The regions examined.
    pub rois: Vec<Roi>,
}

/// A request to the camera: `views` images turning on the spot, for capture `id`; or, with `frames` above
/// 1, a short clip of each view (`frames` images `interval_s` apart, the robot holding still: what
/// `vs_vision` asks for to see whether something moves).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Capture {
    /// Chosen by the requester; images and v_packs carry it back.
    pub id: u64,
    /// Images, evenly spaced over the full turn.
    pub views: u32,
    /// The first view's heading relative to the robot's, radians.
    #[serde(default)]
    pub yaw_offset: f64,
    /// Images per view (1: a still).
    #[serde(default = "one_frame")]
    pub frames: u32,
    /// Seconds between a clip's images.
    #[serde(default)]
    pub interval_s: f64,
}

fn one_frame() -> u32 {
    1
}

impl Capture {
    /// `views` stills turning on the spot from the robot's heading.
    pub fn turn(id: u64, views: u32) -> Capture {
        Capture { id, views, yaw_offset: 0.0, frames: 1, interval_s: 0.0 }
    }

    /// A clip of `frames` images `interval_s` apart in one direction (`yaw_offset` from the heading).
    pub fn clip(id: u64, yaw_offset: f64, frames: u32, interval_s: f64) -> Capture {
        Capture { id, views: 1, yaw_offset, frames, interval_s }
    }
}

/// An RGB image with the pose it was taken from (`camera/image`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ImageMsg {
    /// Unique per camera.
    pub id: u64,
    /// The capture request it belongs to (0: none).
    pub capture_id: u64,
    /// The camera's heading relative to the robot's, radians.
    pub yaw_offset: f64,
    /// Pixels per row.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// Row-major RGB bytes (base64 in the JSON of recordings).
    #[serde(with = "base64_bytes")]
    pub rgb: Vec<u8>,
}

/// Bytes as a base64 string in JSON (a third of the size of a list of numbers).
mod base64_bytes {
    use base64::Engine;
    use base64::engine::general_purpose::STANDARD;
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(bytes: &[u8], s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&STANDARD.encode(bytes))
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<u8>, D::Error> {
        let text = String::deserialize(d)?;
        STANDARD.decode(text.as_bytes()).map_err(serde::de::Error::custom)
    }
}

/// The HL belief, for teammates and displays (`belief`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BeliefMsg {
    /// The robot that holds it.
    pub sender: String,
    /// Per-sender sequence number.
    pub seq: u64,
    /// Scene cells per row.
    pub width: usize,
    /// Scene rows.
    pub height: usize,
    /// Probability per scene cell, row-major.
    pub probs: Vec<f64>,
    /// The sender's index in its team.
    pub index: usize,
    /// The sender's own cumulative evidence (log-likelihood per scene cell of its own observations), what
    /// teammates merge (empty for a robot alone).
    pub evidence: Vec<f64>,
    /// The scene cell the sender is at or going to (teammates leave it to it).
    pub position: Option<hri_nav::Cell>,
}

/// A question to a person (`human/query`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HumanQuery {
    /// Chosen by the asker; the answer carries it back.
    pub id: u64,
    /// The question.
    pub text: String,
    /// What it is about, for a program to judge ("room 3"); people read `text`.
    pub subject: String,
    /// The possible answers ("yes", "no").
    pub choices: Vec<String>,
    /// Seconds to wait before taking no answer.
    pub timeout_s: f64,
}

/// A person's answer, or none (`human/answer`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HumanAnswer {
    /// The question's id.
    pub id: u64,
    /// The index of the choice, `None` when the person did not answer in time (or answered in words).
    pub choice: Option<usize>,
    /// An answer in words, to a question without choices ("what is this?": "a purple bag").
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub text: Option<String>,
}

impl HumanAnswer {
    /// The answer `choice` (or none).
    pub fn choice(id: u64, choice: Option<usize>) -> HumanAnswer {
        HumanAnswer { id, choice, text: None }
    }
}

/// A door opened or closed in the world (`world/doors`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DoorMsg {
    /// The door's name in the map layout.
    pub door: String,
    /// Closed now.
    pub closed: bool,
}

/// A log line (`rosout`): what a node did, for people.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LogMsg {
    /// The node.
    pub node: String,
    /// What happened.
    pub text: String,
}

/// The planner's verdict when the mission ends (`planner/status`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MissionStatus {
    /// The scene cell declared to hold the target, with its probability; `None` when the planner gave up.
    pub declared: Option<(hri_nav::Cell, f64)>,
    /// Where in the map the target was declared (metres): the mean of the detections in and next to the
    /// declared cell, or its centre.
    pub point: Option<(f64, f64)>,
    /// Scene analyses done.
    pub analyses: usize,
    /// Why it ended.
    pub reason: String,
    /// What the planner learned of the person's reliability (`None`: nobody was heard).
    #[serde(default)]
    pub person: Option<PersonReliability>,
}

/// A person's reliability as the planner learned it: the prior, the estimate now, and how many answers
/// what the robot saw later proved right and wrong.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PersonReliability {
    /// The reliability assumed at the start.
    pub prior: f64,
    /// The estimate now (the posterior mean, the prior worth a few answers).
    pub learned: f64,
    /// Answers that proved right.
    pub right: u32,
    /// Answers that proved wrong.
    pub wrong: u32,
}

/// How the robot learned what the target looks like (`vs_vision`'s teaching, said once at the start).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Teaching {
    /// `motion` (the person moved the object through the view) or `labelled_view`.
    pub method: String,
    /// Camera frames it learned from.
    pub frames: u32,
    /// Pixels of the object it learned from.
    pub mask_pixels: u32,
    /// The learned mask's intersection over union with the renderer's label of the object (`None`: the
    /// mask is the label).
    pub mask_iou: Option<f64>,
    /// The object's radius the robot uses, metres (from the image geometry when taught by motion).
    pub radius_m: f64,
    /// Its height, metres.
    pub height_m: f64,
    /// How far from the camera it was, metres.
    pub distance_m: f64,
    /// How far the robot turned from its heading to face where it was shown, degrees (counter-clockwise).
    pub turn_deg: f64,
    /// Which place it was shown at (0: the first; a person who says the robot learned the wrong thing
    /// shows it again at the next).
    #[serde(default)]
    pub place: u32,
}

/// One visual operator as the LL-POMDP models it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OperatorStatus {
    /// Its name (`colour`, `size`, ...).
    pub name: String,
    /// Seconds it takes on one ROI.
    pub cost_s: f64,
    /// Its outcomes.
    pub outcomes: Vec<String>,
    /// `confusion[h][o]`: the probability of outcome `o` for hypothesis `h` (target, other, nothing),
    /// measured on rendered views.
    pub confusion: Vec<Vec<f64>>,
}

/// One revision of the target's colour models during a run (the bootstrap step: a confident recognition,
/// or the target found again by region matching under a new light).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModelRevision {
    /// Virtual seconds when it was made.
    pub t: f64,
    /// The image it learned from.
    pub image: u64,
    /// The light whose models it revised.
    pub light: String,
    /// `recognition` (the hierarchy declared the target at or above the threshold: its colour models),
    /// `object models` (the same, its layered object models: its box against windows elsewhere in the image)
    /// or `matching` (region matching under a light learned by gains found the target's region, and
    /// recognition confirmed it).
    pub how: String,
    /// The probability the hierarchy gave the target in that image.
    pub probability: f64,
    /// The target's pixels it learned from.
    pub pixels: u32,
}

/// How `vs_vision` carried its models to a light it had not seen.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LightAdaptation {
    /// Virtual seconds when the light was detected.
    pub t: f64,
    /// The light's name.
    pub light: String,
    /// `matching` (the target found again as a region of the image: T2's region matching) or `gains`
    /// (per-channel gains fitted to the walls and floor: the fallback when no region could be matched).
    pub method: String,
}

/// What `vs_vision` knows: how it was taught and the operators its LL policy chooses among; it says it again
/// whenever it revises its models.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct VisionStatus {
    /// The teaching (`None`: no camera).
    pub teaching: Option<Teaching>,
    /// The LL's operators (empty without the IL/LL hierarchy).
    pub operators: Vec<OperatorStatus>,
    /// The probability at or above which a recognition revises the target's models (`None`: it never
    /// does).
    #[serde(default)]
    pub revise_at: Option<f64>,
    /// The revisions so far.
    #[serde(default)]
    pub revisions: Vec<ModelRevision>,
    /// Revisions of the colour models undone so far: the revised models fitted the recognised target worse
    /// than before or outside `near`, or no longer kept the target's stored pixels `near`.
    #[serde(default)]
    pub declined: u32,
    /// The new lights so far and how the models were carried to each.
    #[serde(default)]
    pub lights: Vec<LightAdaptation>,
    /// The new things it watched, and what it learned of each.
    #[serde(default)]
    pub candidates: Vec<Candidate>,
}

/// Something new `vs_vision` saw in an image (a region none of its colour models explains) and watched
/// for a moment: an object learned by its motion, named when a person says what it is.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Candidate {
    /// Virtual seconds, when the clip ended (where `at` puts it then).
    pub t: f64,
    /// The image it was seen in.
    pub image: u64,
    /// Pixels of the unexplained region in that image.
    pub region_pixels: u32,
    /// It moved: learned as a candidate object (`false`: a still thing the robot does not know, remembered
    /// by its colours so that it is not watched again).
    pub moved: bool,
    /// Pixels of it found by motion.
    #[serde(default)]
    pub mask_pixels: u32,
    /// Their bounding box in the clip's last image (`[x0, y0, x1, y1]`, inclusive).
    #[serde(default)]
    pub mask_box: Option<[u32; 4]>,
    /// Its size and distance by the image geometry (metres; 0 when it did not move).
    #[serde(default)]
    pub height_m: f64,
    /// Radius, metres.
    #[serde(default)]
    pub radius_m: f64,
    /// Distance from the camera, metres.
    #[serde(default)]
    pub distance_m: f64,
    /// Bearing from the robot's heading, radians (counter-clockwise).
    #[serde(default)]
    pub bearing: f64,
    /// Where it was (its centre, map metres), by the robot's pose then.
    #[serde(default)]
    pub at: Option<[f64; 2]>,
    /// The name a person gave it, once they have.
    #[serde(default)]
    pub name: Option<String>,
}

/// Any message.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", content = "data", rename_all = "snake_case")]
#[non_exhaustive]
#[allow(missing_docs)]
pub enum Message {
    Map(MapMsg),
    Scan(LaserScan),
    Odometry(Odometry),
    Pose(Pose2),
    PoseEstimate(PoseEstimate),
    Transform(Pose2),
    Twist(Twist),
    Goal(Goal),
    GoalResult(GoalResult),
    VPack(VPack),
    Capture(Capture),
    Image(ImageMsg),
    Belief(BeliefMsg),
    HumanQuery(HumanQuery),
    HumanAnswer(HumanAnswer),
    Door(DoorMsg),
    Log(LogMsg),
    Status(MissionStatus),
    Vision(VisionStatus),
}

/// The kind of a [`Message`], which a topic is declared with.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[allow(missing_docs)]
pub enum MessageKind {
    Map,
    Scan,
    Odometry,
    Pose,
    PoseEstimate,
    Transform,
    Twist,
    Goal,
    GoalResult,
    VPack,
    Capture,
    Image,
    Belief,
    HumanQuery,
    HumanAnswer,
    Door,
    Log,
    Status,
    Vision,
}

impl Message {
    /// Its kind.
    pub fn kind(&self) -> MessageKind {
        match self {
            Message::Map(_) => MessageKind::Map,
            Message::Scan(_) => MessageKind::Scan,
            Message::Odometry(_) => MessageKind::Odometry,
            Message::Pose(_) => MessageKind::Pose,
            Message::PoseEstimate(_) => MessageKind::PoseEstimate,
            Message::Transform(_) => MessageKind::Transform,
            Message::Twist(_) => MessageKind::Twist,
            Message::Goal(_) => MessageKind::Goal,
            Message::GoalResult(_) => MessageKind::GoalResult,
            Message::VPack(_) => MessageKind::VPack,
            Message::Capture(_) => MessageKind::Capture,
            Message::Image(_) => MessageKind::Image,
            Message::Belief(_) => MessageKind::Belief,
            Message::HumanQuery(_) => MessageKind::HumanQuery,
            Message::HumanAnswer(_) => MessageKind::HumanAnswer,
            Message::Door(_) => MessageKind::Door,
            Message::Log(_) => MessageKind::Log,
            Message::Status(_) => MessageKind::Status,
            Message::Vision(_) => MessageKind::Vision,
        }
    }
}

/// Whether a subscriber must get every message (`Reliable`) or may miss some (`BestEffort`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Reliability {
    /// Every message, resent if lost.
    Reliable,
    /// The latest is what matters (scans, images).
    BestEffort,
}

/// Whether a late subscriber gets the last message (`TransientLocal`, a "latched" topic) or only new ones.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Durability {
    /// Only messages published after subscribing.
    Volatile,
    /// The last `depth` messages too.
    TransientLocal,
}

/// The quality of service of a topic, as ROS 2 gives it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Qos {
    /// Reliable or best effort.
    pub reliability: Reliability,
    /// Volatile or transient local.
    pub durability: Durability,
    /// History depth (keep last).
    pub depth: u32,
}

impl Qos {
    /// Reliable, volatile, keep last 10 (ROS 2's default).
    pub const DEFAULT: Qos =
        Qos { reliability: Reliability::Reliable, durability: Durability::Volatile, depth: 10 };
    /// Best effort, volatile, keep last 5 (ROS 2's sensor data profile).
    pub const SENSOR: Qos =
        Qos { reliability: Reliability::BestEffort, durability: Durability::Volatile, depth: 5 };
    /// Reliable, transient local, keep last 1 (how `map_server` publishes `map`).
    pub const LATCHED: Qos =
        Qos { reliability: Reliability::Reliable, durability: Durability::TransientLocal, depth: 1 };
}

/// A standard topic: its name (without a robot's namespace), kind and QoS.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TopicSpec {
    /// The name, e.g. `scan`.
    pub name: &'static str,
    /// What it carries.
    pub kind: MessageKind,
    /// How ROS 2 would publish it.
    pub qos: Qos,
}

/// The standard topics.
pub const TOPICS: &[TopicSpec] = &[
    TopicSpec { name: "map", kind: MessageKind::Map, qos: Qos::LATCHED },
    TopicSpec { name: "scan", kind: MessageKind::Scan, qos: Qos::SENSOR },
    TopicSpec { name: "odom", kind: MessageKind::Odometry, qos: Qos::SENSOR },
    TopicSpec { name: "base_pose_ground_truth", kind: MessageKind::Pose, qos: Qos::SENSOR },
    TopicSpec { name: "amcl_pose", kind: MessageKind::PoseEstimate, qos: Qos::DEFAULT },
    TopicSpec { name: "tf", kind: MessageKind::Transform, qos: Qos::DEFAULT },
    TopicSpec { name: "cmd_vel", kind: MessageKind::Twist, qos: Qos::DEFAULT },
    TopicSpec { name: "move_base/goal", kind: MessageKind::Goal, qos: Qos::DEFAULT },
    TopicSpec { name: "move_base/result", kind: MessageKind::GoalResult, qos: Qos::DEFAULT },
    // The goal to cancel, by its id (the pose is not read): how a navigation action's cancel reaches
    // move_base.
    TopicSpec { name: "move_base/cancel", kind: MessageKind::Goal, qos: Qos::DEFAULT },
    TopicSpec { name: "navigation_goals", kind: MessageKind::Goal, qos: Qos::DEFAULT },
    // A goal from a ROS 2 tool (RViz's "2D Goal Pose", Nav2's convention); bridges bring it in as
    // `navigation_goals`.
    TopicSpec { name: "goal_pose", kind: MessageKind::Goal, qos: Qos::DEFAULT },
    TopicSpec { name: "v_pack", kind: MessageKind::VPack, qos: Qos::DEFAULT },
    TopicSpec { name: "camera/capture", kind: MessageKind::Capture, qos: Qos::DEFAULT },
    TopicSpec { name: "camera/image", kind: MessageKind::Image, qos: Qos::SENSOR },
    TopicSpec { name: "belief", kind: MessageKind::Belief, qos: Qos { depth: 1, ..Qos::DEFAULT } },
    TopicSpec { name: "human/query", kind: MessageKind::HumanQuery, qos: Qos::DEFAULT },
    TopicSpec { name: "human/answer", kind: MessageKind::HumanAnswer, qos: Qos::DEFAULT },
    TopicSpec { name: "world/doors", kind: MessageKind::Door, qos: Qos::DEFAULT },
    TopicSpec { name: "world/door_commands", kind: MessageKind::Door, qos: Qos::DEFAULT },
    TopicSpec { name: "rosout", kind: MessageKind::Log, qos: Qos { depth: 1000, ..Qos::DEFAULT } },
    TopicSpec { name: "planner/status", kind: MessageKind::Status, qos: Qos::LATCHED },
    TopicSpec { name: "vision/status", kind: MessageKind::Vision, qos: Qos::LATCHED },
];

/// The spec of a topic by name; a namespaced name (`robot2/scan`) finds the standard topic it ends with.
pub fn topic_spec(name: &str) -> Result<&'static TopicSpec> {
    TOPICS
        .iter()
        .find(|t| t.name == name || name.strip_suffix(t.name).is_some_and(|ns| ns.ends_with('/')))
        .ok_or_else(|| Error::UnknownTopic(name.to_string()))
}

/// The map → odom transform (what `tf` carries from `amcl`) of a pose estimate `map_pose` and the odometry
/// pose `odom` of the same instant: `map_pose ∘ odom⁻¹`.
pub fn map_to_odom(map_pose: Pose2, odom: Pose2) -> Pose2 {
    let yaw = hri_nav::wrap_angle(map_pose.yaw - odom.yaw);
    let (s, c) = yaw.sin_cos();
    Pose2 { x: map_pose.x - (c * odom.x - s * odom.y), y: map_pose.y - (s * odom.x + c * odom.y), yaw }
}

/// The pose in the map of odometry pose `odom` under the map → odom transform `tf`: `tf ∘ odom`. This is
/// how nodes localise between filter updates (the odometry moves on at 10 Hz, the transform is corrected
/// when `amcl` updates).
pub fn localise(tf: Pose2, odom: Pose2) -> Pose2 {
    let (s, c) = tf.yaw.sin_cos();
    Pose2 {
        x: tf.x + c * odom.x - s * odom.y,
        y: tf.y + s * odom.x + c * odom.y,
        yaw: hri_nav::wrap_angle(tf.yaw + odom.yaw),
    }
}
