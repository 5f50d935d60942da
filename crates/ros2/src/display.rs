//! What the robot knows, as standard tools draw it: ROS 2 messages made from bus messages, for RViz,
//! Foxglove and the MCAP file. No node publishes them on the bus; the ROS 2 bridge and the MCAP recorder
//! make them with a [`Displays`] from what passes.
//!
//! - `belief_grid` (`nav_msgs/OccupancyGrid`, latched as `map` is, so RViz's map display gets the latest):
//!   the HL belief ([`belief_grid`]), one grid cell per scene cell, 100 for the most probable.
//! - `detection_markers` (`visualization_msgs/MarkerArray`): each detection of a `v_pack` as a sphere
//!   where the robot's pose estimate puts it in the map, its colour's strength the vision's probability,
//!   with the class name above it ([`detection_markers`]). Markers are kept (no lifetime), so the display
//!   shows every detection of the run, as `map.png` does.
//!
//! Both are in the namespace of the robot they come from (`robot2/belief_grid`; a team's beliefs share one
//! topic, and go by their sender).

use std::collections::BTreeMap;

use hri_bus::msg::{BeliefMsg, MapMsg, Message, Qos, Time, VPack};
use hri_nav::Pose2;

use crate::convert::{cdr, header, pose, stamp};
use crate::types as ros;
use crate::{Error, Result, RosTopic};

/// The topic where the HL belief shows as a map.
pub const BELIEF_GRID: &str = "belief_grid";
/// The topic where the detections show as markers.
pub const DETECTION_MARKERS: &str = "detection_markers";

const GRID_TYPE: &str = "nav_msgs::msg::dds_::OccupancyGrid_";
const MARKERS_TYPE: &str = "visualization_msgs::msg::dds_::MarkerArray_";

/// The DDS topic of a display topic (maybe namespaced); `None` for any other name.
pub fn display_topic(topic: &str) -> Option<RosTopic> {
    let (type_name, qos) = match topic.rsplit('/').next()? {
        BELIEF_GRID => (GRID_TYPE, Qos::LATCHED),
        DETECTION_MARKERS => (MARKERS_TYPE, Qos::DEFAULT),
        _ => return None,
    };
    Some(RosTopic { runtime: topic.to_string(), dds_name: format!("rt/{topic}"), type_name, qos })
}

/// The HL belief `b` as the CDR of a `nav_msgs/OccupancyGrid` (stamped `t`, frame `map`) that RViz and
/// Foxglove draw over `map`: one grid cell per scene cell of `block` x `block` map cells, its value the
/// cell's probability scaled so that the most probable cell is 100 (and a cell of no mass 0).
pub fn belief_grid(b: &BeliefMsg, map: &MapMsg, block: usize, t: Time) -> Result<Vec<u8>> {
    let bad = |message: String| Error::Value { topic: BELIEF_GRID.into(), message };
    if block == 0 {
        return Err(bad("a scene block of 0 map cells; expected 1 or more".into()));
    }
    if b.probs.len() != b.width * b.height {
        return Err(bad(format!(
            "a {}x{} belief with {} probabilities; expected width x height",
            b.width,
            b.height,
            b.probs.len()
        )));
    }
    let top = b.probs.iter().copied().filter(|p| p.is_finite()).fold(0.0, f64::max);
    let data = b
        .probs
        .iter()
        .map(|&p| if top > 0.0 && p.is_finite() { (100.0 * p.max(0.0) / top).round() as i8 } else { 0 })
        .collect();
    let info = ros::MapMetaData {
        map_load_time: stamp(t),
        resolution: (map.resolution * block as f64) as f32,
        width: b.width as u32,
        height: b.height as u32,
        origin: pose(map.origin),
    };
    cdr(BELIEF_GRID, GRID_TYPE, &ros::OccupancyGrid { header: header(t, "map"), info, data })
}

/// The detections of `v` seen from `robot` (its pose estimate) as the CDR of a
/// `visualization_msgs/MarkerArray` (frame `map`, stamped `t`): per detection a sphere (namespace
/// `detections`, id `2·(16·image + k)`) and its class name as text (the next id).
pub fn detection_markers(v: &VPack, robot: Pose2, t: Time) -> Result<Vec<u8>> {
    let mut markers = Vec::new();
    for (k, d) in v.detections.iter().enumerate() {
        let a = robot.yaw + d.bearing;
        let at = Pose2 { x: robot.x + d.distance * a.cos(), y: robot.y + d.distance * a.sin(), yaw: 0.0 };
        let id = (2 * (16 * v.image_id + k.min(15) as u64)) as i32;
        let p = d.probability.clamp(0.0, 1.0) as f32;
        let sphere = ros::Marker {
            header: header(t, "map"),
            ns: "detections".into(),
            id,
            kind: ros::Marker::SPHERE,
            action: ros::Marker::ADD,
            pose: pose(at),
            scale: ros::Vector3 { x: 0.3, y: 0.3, z: 0.3 },
            color: ros::ColorRGBA { r: 0.95, g: 0.55, b: 0.0, a: 0.3 + 0.7 * p },
            ..Default::default()
        };
        let mut label = sphere.clone();
        label.id = id + 1;
        label.kind = ros::Marker::TEXT_VIEW_FACING;
        label.pose.position.z = 0.4;
        label.scale = ros::Vector3 { x: 0.0, y: 0.0, z: 0.2 };
        label.color = ros::ColorRGBA { r: 1.0, g: 1.0, b: 1.0, a: 1.0 };
        label.text = format!("{} {:.2}", d.class, d.probability);
        markers.push(sphere);
        markers.push(label);
    }
    cdr(DETECTION_MARKERS, MARKERS_TYPE, &ros::MarkerArray { markers })
}

/// The namespace a belief's grid goes to: its topic's, or, on a team's shared `belief` topic, its
/// sender's (`robot2/`; a robot alone is `robot`, with no namespace).
pub fn belief_namespace(topic: &str, sender: &str) -> String {
    match topic.strip_suffix("belief").filter(|p| !p.is_empty()) {
        Some(ns) => ns.to_string(),
        None if sender.is_empty() || sender == "robot" => String::new(),
        None => format!("{sender}/"),
    }
}

/// Makes the display messages from the bus messages that pass (see the module's documentation).
#[derive(Clone, Debug, Default)]
pub struct Displays {
    block: usize,
    map: Option<MapMsg>,
    /// The latest pose estimate of each namespace ("" alone, "robot2/" in a team).
    poses: BTreeMap<String, Pose2>,
}

/// A display message: its topic (maybe namespaced) and CDR bytes.
#[derive(Clone, Debug, PartialEq)]
pub struct DisplayMessage {
    /// The topic, `belief_grid` or `detection_markers` in the namespace of what it was made from.
    pub topic: String,
    /// Its CDR payload.
    pub bytes: Vec<u8>,
}

impl Displays {
    /// Displays for scene cells of `scene_block` map cells (the planner's `scene_block`, at least 1).
    pub fn new(scene_block: usize) -> Result<Displays> {
        if scene_block == 0 {
            return Err(Error::Param {
                field: "scene_block",
                message: "0 map cells per scene cell; expected 1 or more".into(),
            });
        }
        Ok(Displays { block: scene_block, ..Default::default() })
    }

    /// The display messages that `msg` on bus topic `topic` at `t` makes (none for most messages).
    pub fn of(&mut self, topic: &str, msg: &Message, t: Time) -> Result<Option<DisplayMessage>> {
        let ns = |leaf: &str| topic.strip_suffix(leaf).unwrap_or("").to_string();
        Ok(match msg {
            Message::Map(m) => {
                self.map = Some(m.clone());
                None
            }
            Message::PoseEstimate(e) => {
                self.poses.insert(ns("amcl_pose"), e.pose);
                None
            }
            Message::Belief(b) => match &self.map {
                Some(map) => Some(DisplayMessage {
                    topic: format!("{}{BELIEF_GRID}", belief_namespace(topic, &b.sender)),
                    bytes: belief_grid(b, map, self.block, t)?,
                }),
                None => None,
            },
            Message::VPack(v) if !v.detections.is_empty() => {
                let ns = ns("v_pack");
                match self.poses.get(&ns) {
                    Some(&robot) => Some(DisplayMessage {
                        topic: format!("{ns}{DETECTION_MARKERS}"),
                        bytes: detection_markers(v, robot, t)?,
                    }),
                    None => None,
                }
            }
            _ => None,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_belief_goes_to_its_robots_namespace() {
        assert_eq!(belief_namespace("belief", "robot"), "");
        assert_eq!(belief_namespace("belief", "robot2"), "robot2/");
        assert_eq!(belief_namespace("robot3/belief", "robot2"), "robot3/");
        assert!(display_topic("robot2/belief_grid").is_some() && display_topic("belief").is_none());
    }
}
