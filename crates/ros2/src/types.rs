//! ROS 2 message types with the fields, order and widths of their `.msg` definitions, so that their CDR
//! encoding (serde + the `cdr` crate) is byte for byte what a ROS 2 node sends. Standard packages
//! (`builtin_interfaces`, `std_msgs`, `geometry_msgs`, `nav_msgs`, `sensor_msgs`) as ROS 2 defines them;
//! `hri_msgs` as the `.msg` files in this crate's `hri_msgs/msg/` folder (a ROS 2 interface package).
#![allow(missing_docs)] // Field names and meanings are ROS 2's; see the .msg definitions.

use serde::{Deserialize, Deserializer, Serialize};

/// A CDR string (u32 length counting the NUL, the bytes, the NUL) read as a sequence of bytes, so that a
/// corrupt length is checked against the payload's size byte by byte: the `cdr` crate's own string reader
/// allocates the announced length first (4 GiB for a length of 0xFFFFFFFF; found by `cargo fuzz run
/// decode_ros2`).
pub(crate) fn cdr_string<'de, D: Deserializer<'de>>(d: D) -> Result<String, D::Error> {
    let mut bytes: Vec<u8> = Vec::deserialize(d)?;
    if bytes.pop() != Some(0) {
        return Err(serde::de::Error::custom("a CDR string must end with NUL"));
    }
    String::from_utf8(bytes).map_err(serde::de::Error::custom)
}

/// A sequence of CDR strings, each read as [`cdr_string`] does.
fn cdr_strings<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<String>, D::Error> {
    #[derive(Deserialize)]
    struct S(#[serde(deserialize_with = "cdr_string")] String);
    Ok(Vec::<S>::deserialize(d)?.into_iter().map(|s| s.0).collect())
}

/// `builtin_interfaces/Time`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Time {
    pub sec: i32,
    pub nanosec: u32,
}

/// `std_msgs/Header`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Header {
    pub stamp: Time,
    #[serde(deserialize_with = "cdr_string")]
    pub frame_id: String,
}

/// `geometry_msgs/Vector3`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Vector3 {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

/// `geometry_msgs/Twist`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Twist {
    pub linear: Vector3,
    pub angular: Vector3,
}

/// `geometry_msgs/Point`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Point {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

/// `geometry_msgs/Quaternion`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Quaternion {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub w: f64,
}

impl Default for Quaternion {
    fn default() -> Self {
        Quaternion { x: 0.0, y: 0.0, z: 0.0, w: 1.0 }
    }
}

/// `geometry_msgs/Pose`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    pub position: Point,
    pub orientation: Quaternion,
}

/// `geometry_msgs/PoseStamped`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PoseStamped {
    pub header: Header,
    pub pose: Pose,
}

/// `geometry_msgs/PoseWithCovariance` (row-major 6x6 over x, y, z, roll, pitch, yaw).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PoseWithCovariance {
    pub pose: Pose,
    pub covariance: Covariance,
}

/// `geometry_msgs/PoseWithCovarianceStamped` (topic `amcl_pose`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PoseWithCovarianceStamped {
    pub header: Header,
    pub pose: PoseWithCovariance,
}

/// `geometry_msgs/TwistWithCovariance`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TwistWithCovariance {
    pub twist: Twist,
    pub covariance: Covariance,
}

/// `float64[36]`: a fixed-size array is encoded without a length, as CDR arrays are. Serde's derives stop
/// at 32 elements, so this one is written as a tuple by hand.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Covariance(pub [f64; 36]);

impl Default for Covariance {
    fn default() -> Self {
        Covariance([0.0; 36])
    }
}

impl Serialize for Covariance {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeTuple;
        let mut t = s.serialize_tuple(36)?;
        for v in &self.0 {
            t.serialize_element(v)?;
        }
        t.end()
    }
}

impl<'de> Deserialize<'de> for Covariance {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = Covariance;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("36 float64")
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<Covariance, A::Error> {
                let mut out = [0.0; 36];
                for (i, slot) in out.iter_mut().enumerate() {
                    *slot = seq.next_element()?.ok_or_else(|| serde::de::Error::invalid_length(i, &self))?;
                }
                Ok(Covariance(out))
            }
        }
        d.deserialize_tuple(36, V)
    }
}

/// `nav_msgs/Odometry` (topic `odom`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Odometry {
    pub header: Header,
    #[serde(deserialize_with = "cdr_string")]
    pub child_frame_id: String,
    pub pose: PoseWithCovariance,
    pub twist: TwistWithCovariance,
}

/// `nav_msgs/MapMetaData`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MapMetaData {
    pub map_load_time: Time,
    pub resolution: f32,
    pub width: u32,
    pub height: u32,
    pub origin: Pose,
}

/// `nav_msgs/OccupancyGrid` (topic `map`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct OccupancyGrid {
    pub header: Header,
    pub info: MapMetaData,
    pub data: Vec<i8>,
}

/// `sensor_msgs/LaserScan` (topic `scan`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LaserScan {
    pub header: Header,
    pub angle_min: f32,
    pub angle_max: f32,
    pub angle_increment: f32,
    pub time_increment: f32,
    pub scan_time: f32,
    pub range_min: f32,
    pub range_max: f32,
    pub ranges: Vec<f32>,
    pub intensities: Vec<f32>,
}

/// `sensor_msgs/Image` (topic `camera/image`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Image {
    pub header: Header,
    pub height: u32,
    pub width: u32,
    #[serde(deserialize_with = "cdr_string")]
    pub encoding: String,
    pub is_bigendian: u8,
    pub step: u32,
    pub data: Vec<u8>,
}

/// `sensor_msgs/RegionOfInterest`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RegionOfInterest {
    pub x_offset: u32,
    pub y_offset: u32,
    pub height: u32,
    pub width: u32,
    pub do_rectify: bool,
}

/// `sensor_msgs/CameraInfo`: a pinhole camera's intrinsics (`k`, row-major 3x3), rectification (`r`) and
/// projection (`p`, 3x4), with the distortion model's coefficients (`d`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CameraInfo {
    pub header: Header,
    pub height: u32,
    pub width: u32,
    #[serde(deserialize_with = "cdr_string")]
    pub distortion_model: String,
    pub d: Vec<f64>,
    pub k: [f64; 9],
    pub r: [f64; 9],
    pub p: [f64; 12],
    pub binning_x: u32,
    pub binning_y: u32,
    pub roi: RegionOfInterest,
}

/// `rosgraph_msgs/Clock` (topic `/clock`: simulated time, for nodes with `use_sim_time`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Clock {
    pub clock: Time,
}

/// `hri_msgs/Detection`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Detection {
    #[serde(deserialize_with = "cdr_string")]
    pub class_name: String,
    pub distance: f64,
    pub bearing: f64,
    pub probability: f64,
}

/// `hri_msgs/VPack` (topic `v_pack`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct VPack {
    pub header: Header,
    pub image_id: u64,
    pub capture_id: u64,
    pub detections: Vec<Detection>,
    pub rois: Vec<RegionOfInterest>,
}

/// `hri_msgs/Belief` (topic `belief`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Belief {
    pub header: Header,
    #[serde(deserialize_with = "cdr_string")]
    pub sender: String,
    pub seq: u64,
    pub index: u32,
    pub width: u32,
    pub height: u32,
    pub probs: Vec<f64>,
    pub evidence: Vec<f64>,
    pub has_position: bool,
    pub position_x: u32,
    pub position_y: u32,
}

/// `hri_msgs/HumanQuery` (topic `human/query`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct HumanQuery {
    pub id: u64,
    #[serde(deserialize_with = "cdr_string")]
    pub text: String,
    #[serde(deserialize_with = "cdr_string")]
    pub subject: String,
    #[serde(deserialize_with = "cdr_strings")]
    pub choices: Vec<String>,
    pub timeout_s: f64,
}

/// `hri_msgs/HumanAnswer` (topic `human/answer`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct HumanAnswer {
    pub id: u64,
    pub choice: i32,
    #[serde(deserialize_with = "cdr_string")]
    pub text: String,
}

/// `hri_msgs/MoveResult` (topic `move_base/result`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MoveResult {
    pub goal_id: u64,
    pub status: u8,
    #[serde(deserialize_with = "cdr_string")]
    pub reason: String,
}

/// `hri_msgs/Goal` (topics `move_base/goal`, `navigation_goals`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Goal {
    pub id: u64,
    pub pose: PoseStamped,
    #[serde(deserialize_with = "cdr_string")]
    pub sender: String,
}

/// `rcl_interfaces/Log` (topic `rosout`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Log {
    pub stamp: Time,
    pub level: u8,
    #[serde(deserialize_with = "cdr_string")]
    pub name: String,
    #[serde(deserialize_with = "cdr_string")]
    pub msg: String,
    #[serde(deserialize_with = "cdr_string")]
    pub file: String,
    #[serde(deserialize_with = "cdr_string")]
    pub function: String,
    pub line: u32,
}

impl Log {
    /// `rcl_interfaces/Log`'s INFO level.
    pub const INFO: u8 = 20;
}

/// `geometry_msgs/Transform`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Transform {
    pub translation: Vector3,
    pub rotation: Quaternion,
}

/// `geometry_msgs/TransformStamped`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TransformStamped {
    pub header: Header,
    #[serde(deserialize_with = "cdr_string")]
    pub child_frame_id: String,
    pub transform: Transform,
}

/// `tf2_msgs/TFMessage` (topic `tf`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TFMessage {
    pub transforms: Vec<TransformStamped>,
}

/// `hri_msgs/Capture` (topic `camera/capture`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Capture {
    pub id: u64,
    pub views: u32,
    pub yaw_offset: f64,
    pub frames: u32,
    pub interval_s: f64,
}

/// `hri_msgs/Door` (topics `world/doors`, `world/door_commands`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Door {
    #[serde(deserialize_with = "cdr_string")]
    pub door: String,
    pub closed: bool,
}

/// `hri_msgs/MissionStatus` (topic `planner/status`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MissionStatus {
    pub declared: bool,
    pub cell_x: u32,
    pub cell_y: u32,
    pub probability: f64,
    pub point_x: f64,
    pub point_y: f64,
    pub analyses: u64,
    #[serde(deserialize_with = "cdr_string")]
    pub reason: String,
    pub person_prior: f64,
    pub person_reliability: f64,
    pub answers_right: u32,
    pub answers_wrong: u32,
}

/// `rmw_dds_common/Gid`: a DDS entity's GUID (12-byte prefix, 4-byte entity id).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Gid {
    pub data: [u8; 16],
}

/// `rmw_dds_common/NodeEntitiesInfo`: one ROS node and the DDS readers and writers that carry its topics.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct NodeEntitiesInfo {
    #[serde(deserialize_with = "cdr_string")]
    pub node_namespace: String,
    #[serde(deserialize_with = "cdr_string")]
    pub node_name: String,
    pub reader_gid_seq: Vec<Gid>,
    pub writer_gid_seq: Vec<Gid>,
}

/// `rmw_dds_common/ParticipantEntitiesInfo` (DDS topic `ros_discovery_info`): the ROS nodes a participant
/// hosts. ROS 2 tools (`ros2 node list`, `get_publishers_info_by_topic`) learn node names from it.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ParticipantEntitiesInfo {
    pub gid: Gid,
    pub node_entities_info_seq: Vec<NodeEntitiesInfo>,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Duration {
    pub sec: i32,
    pub nanosec: u32,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ColorRGBA {
    pub r: f32,
    pub g: f32,
    pub b: f32,
    pub a: f32,
}

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CompressedImage {
    pub header: Header,
    #[serde(deserialize_with = "cdr_string")]
    pub format: String,
    pub data: Vec<u8>,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct UVCoordinate {
    pub u: f32,
    pub v: f32,
}

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MeshFile {
    #[serde(deserialize_with = "cdr_string")]
    pub filename: String,
    pub data: Vec<u8>,
}

/// `visualization_msgs/Marker` as ROS 2 Jazzy and later define it (with the texture and mesh fields).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Marker {
    pub header: Header,
    #[serde(deserialize_with = "cdr_string")]
    pub ns: String,
    pub id: i32,
    #[serde(rename = "type")]
    pub kind: i32,
    pub action: i32,
    pub pose: Pose,
    pub scale: Vector3,
    pub color: ColorRGBA,
    pub lifetime: Duration,
    pub frame_locked: bool,
    pub points: Vec<Point>,
    pub colors: Vec<ColorRGBA>,
    #[serde(deserialize_with = "cdr_string")]
    pub texture_resource: String,
    pub texture: CompressedImage,
    pub uv_coordinates: Vec<UVCoordinate>,
    #[serde(deserialize_with = "cdr_string")]
    pub text: String,
    #[serde(deserialize_with = "cdr_string")]
    pub mesh_resource: String,
    pub mesh_file: MeshFile,
    pub mesh_use_embedded_materials: bool,
}

impl Marker {
    pub const SPHERE: i32 = 2;
    pub const TEXT_VIEW_FACING: i32 = 9;
    pub const ADD: i32 = 0;
}

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MarkerArray {
    pub markers: Vec<Marker>,
}
