//! Runtime topics ↔ ROS 2 topics: names, types, QoS, and the messages both ways.

use hri_bus::msg::{
    self, BeliefMsg, Detection, Goal, HumanAnswer, HumanQuery, ImageMsg, LogMsg, MapMsg, Message, Odometry,
    Qos, Roi, Time, VPack,
};
use hri_nav::{LaserScan, MoveResult, Pose2, PoseEstimate, wrap_angle};
use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::types as ros;
use crate::{Error, Result};

/// A runtime topic on DDS.
#[derive(Clone, Debug, PartialEq)]
pub struct RosTopic {
    /// The runtime's name (maybe namespaced: `robot2/scan`).
    pub runtime: String,
    /// The DDS topic: `rt/` and the runtime's name.
    pub dds_name: String,
    /// The DDS type name, `pkg::msg::dds_::Name_`.
    pub type_name: &'static str,
    /// The QoS ROS 2 uses for it.
    pub qos: Qos,
}

/// The bridged topics (without namespace) and their ROS 2 types.
pub const BRIDGED: &[(&str, &str)] = &[
    ("map", "nav_msgs::msg::dds_::OccupancyGrid_"),
    ("scan", "sensor_msgs::msg::dds_::LaserScan_"),
    ("odom", "nav_msgs::msg::dds_::Odometry_"),
    ("base_pose_ground_truth", "nav_msgs::msg::dds_::Odometry_"),
    ("amcl_pose", "geometry_msgs::msg::dds_::PoseWithCovarianceStamped_"),
    ("cmd_vel", "geometry_msgs::msg::dds_::Twist_"),
    ("move_base/goal", "hri_msgs::msg::dds_::Goal_"),
    ("navigation_goals", "hri_msgs::msg::dds_::Goal_"),
    ("goal_pose", "geometry_msgs::msg::dds_::PoseStamped_"),
    ("move_base/result", "hri_msgs::msg::dds_::MoveResult_"),
    ("v_pack", "hri_msgs::msg::dds_::VPack_"),
    ("camera/image", "sensor_msgs::msg::dds_::Image_"),
    ("belief", "hri_msgs::msg::dds_::Belief_"),
    ("human/query", "hri_msgs::msg::dds_::HumanQuery_"),
    ("human/answer", "hri_msgs::msg::dds_::HumanAnswer_"),
    ("rosout", "rcl_interfaces::msg::dds_::Log_"),
    ("tf", "tf2_msgs::msg::dds_::TFMessage_"),
    ("camera/capture", "hri_msgs::msg::dds_::Capture_"),
    ("world/doors", "hri_msgs::msg::dds_::Door_"),
    ("world/door_commands", "hri_msgs::msg::dds_::Door_"),
    ("planner/status", "hri_msgs::msg::dds_::MissionStatus_"),
];

/// The standard topic a (maybe namespaced) name is, and its ROS 2 type.
fn base(topic: &str) -> Result<(&'static str, &'static str)> {
    let spec = msg::topic_spec(topic).map_err(|_| not_bridged(topic))?;
    BRIDGED.iter().find(|(n, _)| *n == spec.name).copied().ok_or_else(|| not_bridged(topic))
}

fn not_bridged(topic: &str) -> Error {
    Error::NotBridged(topic.to_string(), BRIDGED.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", "))
}

/// The DDS topic, type name and QoS of a runtime topic, or of a display topic made from bus messages
/// ([`crate::display`]: `belief_grid`, `detection_markers`, maybe namespaced).
pub fn ros_topic(topic: &str) -> Result<RosTopic> {
    if let Some(t) = crate::display::display_topic(topic) {
        return Ok(t);
    }
    let (name, type_name) = base(topic)?;
    let qos = msg::topic_spec(name).map_err(|_| not_bridged(topic))?.qos;
    Ok(RosTopic { runtime: topic.to_string(), dds_name: format!("rt/{topic}"), type_name, qos })
}

/// Where (x, y, yaw) sit in ROS's 6x6 pose covariance over (x, y, z, roll, pitch, yaw).
const POSE_AXES: [usize; 3] = [0, 1, 5];

pub(crate) fn stamp(t: Time) -> ros::Time {
    ros::Time { sec: (t.0 / 1_000_000) as i32, nanosec: ((t.0 % 1_000_000) * 1000) as u32 }
}

pub(crate) fn header(t: Time, frame: &str) -> ros::Header {
    ros::Header { stamp: stamp(t), frame_id: frame.to_string() }
}

pub(crate) fn pose(p: Pose2) -> ros::Pose {
    let (s, c) = (p.yaw / 2.0).sin_cos();
    ros::Pose {
        position: ros::Point { x: p.x, y: p.y, z: 0.0 },
        orientation: ros::Quaternion { x: 0.0, y: 0.0, z: s, w: c },
    }
}

pub(crate) fn pose2(p: &ros::Pose) -> Pose2 {
    let q = p.orientation;
    let yaw = (2.0 * (q.w * q.z + q.x * q.y)).atan2(1.0 - 2.0 * (q.y * q.y + q.z * q.z));
    Pose2 { x: p.position.x, y: p.position.y, yaw: wrap_angle(yaw) }
}

fn twist(t: hri_nav::Twist) -> ros::Twist {
    ros::Twist {
        linear: ros::Vector3 { x: t.linear, y: 0.0, z: 0.0 },
        angular: ros::Vector3 { x: 0.0, y: 0.0, z: t.angular },
    }
}

pub(crate) fn cdr<T: Serialize>(topic: &str, type_name: &'static str, value: &T) -> Result<Vec<u8>> {
    cdr::serialize::<_, _, cdr::CdrLe>(value, cdr::Infinite).map_err(|e| Error::Cdr {
        topic: topic.into(),
        type_name,
        message: e.to_string(),
    })
}

fn uncdr<T: DeserializeOwned>(topic: &str, type_name: &'static str, bytes: &[u8]) -> Result<T> {
    // Bounded by the payload's size: a corrupt length prefix cannot make the decoder allocate more.
    cdr::deserialize_from::<_, T, _>(bytes, cdr::Bounded(bytes.len() as u64)).map_err(|e| Error::Cdr {
        topic: topic.into(),
        type_name,
        message: e.to_string(),
    })
}

/// The CDR bytes (encapsulation header included) a ROS 2 node would publish on `topic` for `msg`, stamped
/// `t`. Floats that ROS 2 keeps in `float32` (map resolution, scan angles and ranges) are narrowed.
pub fn encode(topic: &str, msg: &Message, t: Time) -> Result<Vec<u8>> {
    let (name, ty) = base(topic)?;
    let wrong = || Error::WrongMessage { topic: topic.into(), expected: ty, found: msg.kind() };
    match (name, msg) {
        ("map", Message::Map(m)) => {
            let info = ros::MapMetaData {
                map_load_time: stamp(t),
                resolution: m.resolution as f32,
                width: m.width as u32,
                height: m.height as u32,
                origin: pose(m.origin),
            };
            cdr(topic, ty, &ros::OccupancyGrid { header: header(t, "map"), info, data: m.data.clone() })
        }
        ("scan", Message::Scan(s)) => {
            let n = s.ranges.len();
            let scan = ros::LaserScan {
                header: header(t, "base_laser"),
                angle_min: s.angle_min as f32,
                angle_max: (s.angle_min + s.angle_increment * n.saturating_sub(1) as f64) as f32,
                angle_increment: s.angle_increment as f32,
                time_increment: 0.0,
                scan_time: 0.0,
                range_min: 0.0,
                range_max: s.range_max as f32,
                ranges: s.ranges.iter().map(|r| *r as f32).collect(),
                intensities: Vec::new(),
            };
            cdr(topic, ty, &scan)
        }
        ("odom" | "base_pose_ground_truth", Message::Odometry(_) | Message::Pose(_)) => {
            let (p, v) = match msg {
                Message::Odometry(o) => (o.pose, o.twist),
                Message::Pose(p) => (*p, hri_nav::Twist::default()),
                _ => return Err(wrong()),
            };
            let frame = if name == "odom" { "odom" } else { "map" };
            let o = ros::Odometry {
                header: header(t, frame),
                child_frame_id: "base_link".into(),
                pose: ros::PoseWithCovariance { pose: pose(p), covariance: ros::Covariance::default() },
                twist: ros::TwistWithCovariance { twist: twist(v), covariance: ros::Covariance::default() },
            };
            cdr(topic, ty, &o)
        }
        ("amcl_pose", Message::PoseEstimate(e)) => {
            // (x, y, yaw) into ROS's 6x6 over (x, y, z, roll, pitch, yaw).
            let mut cov = [0.0; 36];
            for (i, a) in POSE_AXES.into_iter().enumerate() {
                for (j, b) in POSE_AXES.into_iter().enumerate() {
                    cov[a * 6 + b] = e.covariance[i][j];
                }
            }
            let p = ros::PoseWithCovariance { pose: pose(e.pose), covariance: ros::Covariance(cov) };
            cdr(topic, ty, &ros::PoseWithCovarianceStamped { header: header(t, "map"), pose: p })
        }
        ("cmd_vel", Message::Twist(v)) => cdr(topic, ty, &twist(*v)),
        ("move_base/goal" | "navigation_goals", Message::Goal(g)) => {
            let pose = ros::PoseStamped { header: header(t, "map"), pose: pose(g.pose) };
            cdr(topic, ty, &ros::Goal { id: g.id, pose, sender: g.from.clone() })
        }
        // A bare pose: the id and sender do not travel (decode makes them from the stamp and the topic).
        ("goal_pose", Message::Goal(g)) => {
            cdr(topic, ty, &ros::PoseStamped { header: header(t, "map"), pose: pose(g.pose) })
        }
        ("move_base/result", Message::GoalResult(r)) => {
            let (status, reason) = match &r.result {
                MoveResult::Arrived => (0, String::new()),
                MoveResult::Canceled => (1, String::new()),
                MoveResult::NotArrived { reason } => (2, reason.clone()),
            };
            cdr(topic, ty, &ros::MoveResult { goal_id: r.id, status, reason })
        }
        ("v_pack", Message::VPack(v)) => {
            let p = ros::VPack {
                header: header(t, "base_link"),
                image_id: v.image_id,
                capture_id: v.capture_id,
                detections: v
                    .detections
                    .iter()
                    .map(|d| ros::Detection {
                        class_name: d.class.clone(),
                        distance: d.distance,
                        bearing: d.bearing,
                        probability: d.probability,
                    })
                    .collect(),
                rois: v
                    .rois
                    .iter()
                    .map(|r| ros::RegionOfInterest {
                        x_offset: r.x,
                        y_offset: r.y,
                        height: r.h,
                        width: r.w,
                        do_rectify: false,
                    })
                    .collect(),
            };
            cdr(topic, ty, &p)
        }
        ("camera/image", Message::Image(i)) => {
            // The capture id and the camera's heading offset ride in the frame id ("camera capture=3 yaw=1.047").
            let frame = format!("camera capture={} yaw={:?} id={}", i.capture_id, i.yaw_offset, i.id);
            // `sensor_msgs/Image`'s fields, the pixels borrowed rather than copied (a slice serialises as
            // the same CDR sequence as the `Vec` of `ros::Image`).
            #[derive(Serialize)]
            struct ImageRef<'a> {
                header: ros::Header,
                height: u32,
                width: u32,
                encoding: &'a str,
                is_bigendian: u8,
                step: u32,
                data: &'a [u8],
            }
            let img = ImageRef {
                header: header(t, &frame),
                height: i.height,
                width: i.width,
                encoding: "rgb8",
                is_bigendian: 0,
                step: i.width * 3,
                data: &i.rgb,
            };
            cdr(topic, ty, &img)
        }
        ("belief", Message::Belief(b)) => {
            let (px, py) = b.position.map_or((0, 0), |c| (c.x as u32, c.y as u32));
            let m = ros::Belief {
                header: header(t, "map"),
                sender: b.sender.clone(),
                seq: b.seq,
                index: b.index as u32,
                width: b.width as u32,
                height: b.height as u32,
                probs: b.probs.clone(),
                evidence: b.evidence.clone(),
                has_position: b.position.is_some(),
                position_x: px,
                position_y: py,
            };
            cdr(topic, ty, &m)
        }
        ("human/query", Message::HumanQuery(q)) => cdr(
            topic,
            ty,
            &ros::HumanQuery {
                id: q.id,
                text: q.text.clone(),
                subject: q.subject.clone(),
                choices: q.choices.clone(),
                timeout_s: q.timeout_s,
            },
        ),
        ("human/answer", Message::HumanAnswer(a)) => {
            let choice = a.choice.map_or(-1, |c| c.min(i32::MAX as usize) as i32);
            cdr(topic, ty, &ros::HumanAnswer { id: a.id, choice, text: a.text.clone().unwrap_or_default() })
        }
        ("rosout", Message::Log(l)) => cdr(
            topic,
            ty,
            &ros::Log {
                stamp: stamp(t),
                level: ros::Log::INFO,
                name: l.node.clone(),
                msg: l.text.clone(),
                file: String::new(),
                function: String::new(),
                line: 0,
            },
        ),
        ("tf", Message::Transform(tf)) => {
            let p = pose(*tf);
            let transform = ros::Transform {
                translation: ros::Vector3 { x: p.position.x, y: p.position.y, z: 0.0 },
                rotation: p.orientation,
            };
            let ts =
                ros::TransformStamped { header: header(t, "map"), child_frame_id: "odom".into(), transform };
            cdr(topic, ty, &ros::TFMessage { transforms: vec![ts] })
        }
        ("camera/capture", Message::Capture(c)) => cdr(
            topic,
            ty,
            &ros::Capture {
                id: c.id,
                views: c.views,
                yaw_offset: c.yaw_offset,
                frames: c.frames,
                interval_s: c.interval_s,
            },
        ),
        ("world/doors" | "world/door_commands", Message::Door(d)) => {
            cdr(topic, ty, &ros::Door { door: d.door.clone(), closed: d.closed })
        }
        ("planner/status", Message::Status(s)) => {
            let ((cx, cy), p) = s.declared.map_or(((0, 0), 0.0), |(c, p)| ((c.x as u32, c.y as u32), p));
            let (px, py) = s.point.unwrap_or((0.0, 0.0));
            let m = ros::MissionStatus {
                declared: s.declared.is_some(),
                cell_x: cx,
                cell_y: cy,
                probability: p,
                point_x: px,
                point_y: py,
                analyses: s.analyses as u64,
                reason: s.reason.clone(),
                person_prior: s.person.map_or(0.0, |p| p.prior),
                person_reliability: s.person.map_or(0.0, |p| p.learned),
                answers_right: s.person.map_or(0, |p| p.right),
                answers_wrong: s.person.map_or(0, |p| p.wrong),
            };
            cdr(topic, ty, &m)
        }
        _ => Err(wrong()),
    }
}

/// The runtime message in the CDR bytes a ROS 2 node published on `topic`.
pub fn decode(topic: &str, bytes: &[u8]) -> Result<Message> {
    let (name, ty) = base(topic)?;
    let value = |message: String| Error::Value { topic: topic.into(), message };
    Ok(match name {
        "map" => {
            let g: ros::OccupancyGrid = uncdr(topic, ty, bytes)?;
            let (w, h) = (g.info.width as usize, g.info.height as usize);
            if g.data.len() != w * h {
                return Err(value(format!("{} cells for a {w}x{h} map", g.data.len())));
            }
            Message::Map(MapMsg {
                width: w,
                height: h,
                resolution: f64::from(g.info.resolution),
                origin: pose2(&g.info.origin),
                data: g.data,
            })
        }
        "scan" => {
            let s: ros::LaserScan = uncdr(topic, ty, bytes)?;
            Message::Scan(LaserScan {
                angle_min: f64::from(s.angle_min),
                angle_increment: f64::from(s.angle_increment),
                range_max: f64::from(s.range_max),
                // ROS marks "no return" with inf or NaN; the runtime with range_max.
                ranges: s
                    .ranges
                    .iter()
                    .map(|r| if r.is_finite() { f64::from(*r) } else { f64::from(s.range_max) })
                    .collect(),
            })
        }
        "odom" => {
            let o: ros::Odometry = uncdr(topic, ty, bytes)?;
            let t = o.twist.twist;
            Message::Odometry(Odometry {
                pose: pose2(&o.pose.pose),
                twist: hri_nav::Twist { linear: t.linear.x, angular: t.angular.z },
            })
        }
        "base_pose_ground_truth" => {
            let o: ros::Odometry = uncdr(topic, ty, bytes)?;
            Message::Pose(pose2(&o.pose.pose))
        }
        "amcl_pose" => {
            let p: ros::PoseWithCovarianceStamped = uncdr(topic, ty, bytes)?;
            let mut covariance = [[0.0; 3]; 3];
            for (i, a) in POSE_AXES.into_iter().enumerate() {
                for (j, b) in POSE_AXES.into_iter().enumerate() {
                    covariance[i][j] = p.pose.covariance.0[a * 6 + b];
                }
            }
            Message::PoseEstimate(PoseEstimate { pose: pose2(&p.pose.pose), covariance })
        }
        "cmd_vel" => {
            let t: ros::Twist = uncdr(topic, ty, bytes)?;
            Message::Twist(hri_nav::Twist { linear: t.linear.x, angular: t.angular.z })
        }
        "move_base/goal" | "navigation_goals" => {
            let g: ros::Goal = uncdr(topic, ty, bytes)?;
            Message::Goal(Goal { id: g.id, pose: pose2(&g.pose.pose), from: g.sender })
        }
        "goal_pose" => {
            let p: ros::PoseStamped = uncdr(topic, ty, bytes)?;
            if !["", "map", "/map"].contains(&p.header.frame_id.as_str()) {
                return Err(value(format!(
                    "a goal in frame `{}`: send goals in the `map` frame",
                    p.header.frame_id
                )));
            }
            // The stamp in microseconds is the goal's id here; a bridge renumbers the goals it brings in.
            let id = u64::from(p.header.stamp.sec.max(0) as u32) * 1_000_000
                + u64::from(p.header.stamp.nanosec / 1000);
            Message::Goal(Goal { id, pose: pose2(&p.pose), from: "goal_pose".into() })
        }
        "move_base/result" => {
            let r: ros::MoveResult = uncdr(topic, ty, bytes)?;
            let result = match r.status {
                0 => MoveResult::Arrived,
                1 => MoveResult::Canceled,
                2 => MoveResult::NotArrived { reason: r.reason },
                s => {
                    return Err(value(format!(
                        "status {s}: expected 0 (arrived), 1 (canceled) or 2 (not arrived)"
                    )));
                }
            };
            Message::GoalResult(msg::GoalResult { id: r.goal_id, result })
        }
        "v_pack" => {
            let v: ros::VPack = uncdr(topic, ty, bytes)?;
            Message::VPack(VPack {
                image_id: v.image_id,
                capture_id: v.capture_id,
                detections: v
                    .detections
                    .into_iter()
                    .map(|d| Detection {
                        class: d.class_name,
                        distance: d.distance,
                        bearing: d.bearing,
                        probability: d.probability,
                    })
                    .collect(),
                rois: v
                    .rois
                    .iter()
                    .map(|r| Roi { x: r.x_offset, y: r.y_offset, w: r.width, h: r.height })
                    .collect(),
            })
        }
        "camera/image" => {
            let i: ros::Image = uncdr(topic, ty, bytes)?;
            if i.encoding != "rgb8" || i.step != i.width * 3 || i.data.len() != (i.step * i.height) as usize {
                return Err(value(format!(
                    "a {}x{} `{}` image with step {} and {} bytes; expected rgb8 with step 3·width",
                    i.width,
                    i.height,
                    i.encoding,
                    i.step,
                    i.data.len()
                )));
            }
            let field = |key: &str| {
                i.header
                    .frame_id
                    .split(' ')
                    .find_map(|kv| kv.strip_prefix(key))
                    .map(str::to_string)
                    .unwrap_or_default()
            };
            Message::Image(ImageMsg {
                id: field("id=").parse().unwrap_or(0),
                capture_id: field("capture=").parse().unwrap_or(0),
                yaw_offset: field("yaw=").parse().unwrap_or(0.0),
                width: i.width,
                height: i.height,
                rgb: i.data,
            })
        }
        "belief" => {
            let b: ros::Belief = uncdr(topic, ty, bytes)?;
            Message::Belief(BeliefMsg {
                sender: b.sender,
                seq: b.seq,
                width: b.width as usize,
                height: b.height as usize,
                probs: b.probs,
                index: b.index as usize,
                evidence: b.evidence,
                position: b
                    .has_position
                    .then(|| hri_nav::Cell::new(b.position_x as usize, b.position_y as usize)),
            })
        }
        "human/query" => {
            let q: ros::HumanQuery = uncdr(topic, ty, bytes)?;
            Message::HumanQuery(HumanQuery {
                id: q.id,
                text: q.text,
                subject: q.subject,
                choices: q.choices,
                timeout_s: q.timeout_s,
            })
        }
        "human/answer" => {
            let a: ros::HumanAnswer = uncdr(topic, ty, bytes)?;
            Message::HumanAnswer(HumanAnswer {
                id: a.id,
                choice: usize::try_from(a.choice).ok(),
                text: Some(a.text).filter(|t| !t.is_empty()),
            })
        }
        "rosout" => {
            let l: ros::Log = uncdr(topic, ty, bytes)?;
            Message::Log(LogMsg { node: l.name, text: l.msg })
        }
        "tf" => {
            let m: ros::TFMessage = uncdr(topic, ty, bytes)?;
            let Some(ts) =
                m.transforms.iter().find(|t| t.header.frame_id == "map" && t.child_frame_id == "odom")
            else {
                return Err(value("no map → odom transform in the message".into()));
            };
            let tr = ts.transform;
            let p = ros::Pose {
                position: ros::Point { x: tr.translation.x, y: tr.translation.y, z: 0.0 },
                orientation: tr.rotation,
            };
            Message::Transform(pose2(&p))
        }
        "camera/capture" => {
            let c: ros::Capture = uncdr(topic, ty, bytes)?;
            Message::Capture(msg::Capture {
                id: c.id,
                views: c.views,
                yaw_offset: c.yaw_offset,
                frames: c.frames,
                interval_s: c.interval_s,
            })
        }
        "world/doors" | "world/door_commands" => {
            let d: ros::Door = uncdr(topic, ty, bytes)?;
            Message::Door(msg::DoorMsg { door: d.door, closed: d.closed })
        }
        "planner/status" => {
            let s: ros::MissionStatus = uncdr(topic, ty, bytes)?;
            Message::Status(msg::MissionStatus {
                declared: s
                    .declared
                    .then(|| (hri_nav::Cell::new(s.cell_x as usize, s.cell_y as usize), s.probability)),
                point: s.declared.then_some((s.point_x, s.point_y)),
                analyses: s.analyses as usize,
                reason: s.reason,
                // A prior of 0: nobody was heard.
                person: (s.person_prior > 0.0).then_some(msg::PersonReliability {
                    prior: s.person_prior,
                    learned: s.person_reliability,
                    right: s.answers_right,
                    wrong: s.answers_wrong,
                }),
            })
        }
        _ => return Err(not_bridged(topic)),
    })
}
