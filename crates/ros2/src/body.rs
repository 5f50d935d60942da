//! # The simulated robot as a Nav2 robot: its standard ROS 2 interfaces
//!
//! [`Nav2Body`] is a runtime node that sits beside the body's nodes (`sim`, `map_server`, `amcl`,
//! `move_base`) and gives them the interfaces every robot running Nav2 has, so that a brain written for
//! such a robot (ours, `hri robot --ros2`, or anyone's) can drive the simulated one:
//!
//! | ROS 2 | type | from |
//! |---|---|---|
//! | `/map` (reliable, transient local) | `nav_msgs/OccupancyGrid` | `map` |
//! | `/tf` | `tf2_msgs/TFMessage`: `map → odom`, `odom → base_link` | `tf`, `odom` |
//! | `/tf_static` (transient local) | `base_link → base_laser`, `base_link → camera_link → camera_optical_frame` | the camera's mount |
//! | `/odom` | `nav_msgs/Odometry` | `odom` |
//! | `/scan` | `sensor_msgs/LaserScan` | `scan` |
//! | `/camera/image_raw`, `/camera/camera_info` | `sensor_msgs/Image` (rgb8), `sensor_msgs/CameraInfo` | `camera/image`, one still every [`BodyParams::camera_period`] |
//! | `/clock` | `rosgraph_msgs/Clock` | the virtual clock, for `use_sim_time` |
//! | `/cmd_vel` (in) | `geometry_msgs/Twist` | to `cmd_vel` while no goal is being carried out |
//! | `navigate_to_pose` | `nav2_msgs/action/NavigateToPose` ([`crate::nav2`]) | `move_base/goal`, `move_base/cancel`, `move_base/result` |
//!
//! A goal is carried out by `move_base` (localised by `amcl`); a newer goal preempts it (it ends
//! `ABORTED`, as Nav2's navigator ends it); a cancel stops the base (`CANCELED`); `move_base`'s "no path"
//! ends the goal `ABORTED` with the reason. Feedback every cycle: the pose in the map (`tf ∘ odom`), the
//! time since the goal came, the straight-line distance left and the time it takes at
//! [`BodyParams::nominal_speed`].

use hri_bus::msg::{Capture, Goal, Message, Qos, Time, localise};
use hri_bus::{Context, HandlerResult, Interface, Node};
use hri_nav::{MoveResult, Pose2};

use crate::convert::{pose, pose2, stamp};
use crate::dds::{Dds, DdsParams, RosNode};
use crate::nav2::{
    GoalKey, NavigateServer, NavigateToPoseFeedback, NavigateToPoseResult, Outcome, ServerEvent,
    check_ros_name,
};
use crate::types as ros;
use crate::{Error, Result};

/// Ids of the goals [`Nav2Body`] gives `move_base` (planners number theirs from 1, bridges from 2^62).
pub const NAV2_GOAL_IDS: u64 = 1 << 61;
/// Ids of its camera's captures (the planner's count from 1, `vs_vision`'s clips from their own range).
pub const STREAM_CAPTURE_IDS: u64 = 1 << 52;

/// A pinhole camera on the base: what `/camera/camera_info` and `/tf_static` say of it.
#[derive(Clone, Debug, PartialEq)]
pub struct CameraMount {
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Horizontal field of view, radians (square pixels: the vertical follows).
    pub fov: f64,
    /// The lens above the floor, metres (`base_link` is on the floor).
    pub height_m: f64,
}

/// How [`Nav2Body`] presents the robot.
#[derive(Clone, Debug, PartialEq)]
pub struct BodyParams {
    /// The navigation action's name.
    pub action: String,
    /// The camera's image topic.
    pub image_topic: String,
    /// Its camera-info topic.
    pub info_topic: String,
    /// Seconds of virtual time between the camera's stills.
    pub camera_period: Time,
    /// The camera.
    pub camera: CameraMount,
    /// Metres per second the estimated time remaining assumes.
    pub nominal_speed: f64,
}

impl Default for BodyParams {
    fn default() -> Self {
        BodyParams {
            action: crate::nav2::ACTION_NAME.into(),
            image_topic: "camera/image_raw".into(),
            info_topic: "camera/camera_info".into(),
            camera_period: Time::from_secs(0.5),
            camera: CameraMount { width: 320, height: 240, fov: 60f64.to_radians(), height_m: 0.4 },
            nominal_speed: 0.4,
        }
    }
}

impl BodyParams {
    /// Checks every field; the error names the bad one.
    pub fn check(&self) -> Result<()> {
        let bad = |field, message: &str| Err(Error::Param { field, message: message.into() });
        check_ros_name("action", &self.action)?;
        check_ros_name("image_topic", &self.image_topic)?;
        check_ros_name("info_topic", &self.info_topic)?;
        if self.camera_period <= Time::ZERO {
            return bad("camera_period", "must be positive");
        }
        let c = &self.camera;
        if c.width == 0
            || c.height == 0
            || !(c.fov > 0.0 && c.fov < std::f64::consts::PI)
            || !c.height_m.is_finite()
        {
            return bad("camera", "a positive image size, a field of view in (0, π) and a finite height");
        }
        if !(self.nominal_speed > 0.0 && self.nominal_speed.is_finite()) {
            return bad("nominal_speed", "must be positive");
        }
        Ok(())
    }
}

/// The goal `move_base` is carrying out for the action.
struct Active {
    key: GoalKey,
    id: u64,
    target: Pose2,
    since: Time,
    cancel_requested: bool,
}

/// The node (see the module's overview).
pub struct Nav2Body {
    params: BodyParams,
    dds: Dds,
    server: NavigateServer,
    tf: Pose2,
    odom: Option<Pose2>,
    active: Option<Active>,
    goals: u64,
    captures: u64,
    next_still: Time,
    static_sent: bool,
}

const MAP_FRAME: &str = "map";
const ODOM_FRAME: &str = "odom";
const BASE_FRAME: &str = "base_link";
const OPTICAL_FRAME: &str = "camera_optical_frame";

fn transform(t: Time, parent: &str, child: &str, p: Pose2, z: f64) -> ros::TransformStamped {
    let q = pose(p);
    ros::TransformStamped {
        header: ros::Header { stamp: stamp(t), frame_id: parent.into() },
        child_frame_id: child.into(),
        transform: ros::Transform {
            translation: ros::Vector3 { x: q.position.x, y: q.position.y, z },
            rotation: q.orientation,
        },
    }
}

fn cdr<T: serde::Serialize>(what: &str, value: &T) -> hri_bus::Result<Vec<u8>> {
    cdr::serialize::<_, _, cdr::CdrLe>(value, cdr::Infinite)
        .map_err(|e| node_err(format!("encoding {what}: {e}")))
}

fn node_err(message: String) -> hri_bus::Error {
    hri_bus::Error::Param { field: "nav2_body", message }
}

fn err(e: Error) -> hri_bus::Error {
    node_err(e.to_string())
}

impl Nav2Body {
    /// The interfaces on DDS where `dds` says; the action served by a ROS 2 node `bt_navigator`, the
    /// topics announced as node `hri_sim`.
    pub fn new(dds: &DdsParams, params: BodyParams) -> Result<Nav2Body> {
        params.check()?;
        let mut topics = Dds::new(dds)?;
        let sensor = Qos::SENSOR;
        let latched = Qos { depth: 1, ..Qos::LATCHED };
        for t in ["map", "scan", "odom", "tf"] {
            topics.advertise(t)?;
        }
        topics.subscribe("cmd_vel")?;
        topics.advertise_as("tf_static", "rt/tf_static", "tf2_msgs::msg::dds_::TFMessage_", latched)?;
        let image = format!("rt/{}", params.image_topic.trim_matches('/'));
        let info = format!("rt/{}", params.info_topic.trim_matches('/'));
        topics.advertise_as("image", &image, "sensor_msgs::msg::dds_::Image_", sensor)?;
        topics.advertise_as("camera_info", &info, "sensor_msgs::msg::dds_::CameraInfo_", sensor)?;
        topics.advertise_as(
            "clock",
            "rt/clock",
            "rosgraph_msgs::msg::dds_::Clock_",
            Qos { depth: 1, ..Qos::DEFAULT },
        )?;
        topics.announce(vec![RosNode {
            name: "hri_sim".into(),
            publishes: ["map", "scan", "odom", "tf", "tf_static", "image", "camera_info", "clock"]
                .map(String::from)
                .to_vec(),
            subscribes: vec!["cmd_vel".into()],
        }])?;
        let server = NavigateServer::new(dds, "bt_navigator", &params.action)?;
        Ok(Nav2Body {
            params,
            dds: topics,
            server,
            tf: Pose2::default(),
            odom: None,
            active: None,
            goals: 0,
            captures: 0,
            next_still: Time::ZERO,
            static_sent: false,
        })
    }

    fn send(&mut self, key: &str, bytes: Vec<u8>) -> hri_bus::Result<()> {
        self.dds.publish_bytes(key, bytes).map_err(err)
    }

    fn camera_info(&self, t: Time) -> ros::CameraInfo {
        let c = &self.params.camera;
        let f = f64::from(c.width) / 2.0 / (c.fov / 2.0).tan();
        let (cx, cy) = (f64::from(c.width) / 2.0, f64::from(c.height) / 2.0);
        ros::CameraInfo {
            header: ros::Header { stamp: stamp(t), frame_id: OPTICAL_FRAME.into() },
            height: c.height,
            width: c.width,
            distortion_model: "plumb_bob".into(),
            d: vec![0.0; 5],
            k: [f, 0.0, cx, 0.0, f, cy, 0.0, 0.0, 1.0],
            r: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
            p: [f, 0.0, cx, 0.0, 0.0, f, cy, 0.0, 0.0, 0.0, 1.0, 0.0],
            binning_x: 0,
            binning_y: 0,
            roi: ros::RegionOfInterest::default(),
        }
    }

    fn send_static(&mut self, t: Time) -> hri_bus::Result<()> {
        let mut camera =
            transform(t, BASE_FRAME, "camera_link", Pose2::default(), self.params.camera.height_m);
        camera.header.stamp = ros::Time::default();
        // The optical frame: z along the view, x to the right, y down (REP 103).
        let optical = ros::TransformStamped {
            header: ros::Header { stamp: ros::Time::default(), frame_id: "camera_link".into() },
            child_frame_id: OPTICAL_FRAME.into(),
            transform: ros::Transform {
                translation: ros::Vector3::default(),
                rotation: ros::Quaternion { x: -0.5, y: 0.5, z: -0.5, w: 0.5 },
            },
        };
        let mut laser = transform(t, BASE_FRAME, "base_laser", Pose2::default(), 0.0);
        laser.header.stamp = ros::Time::default();
        let bytes = cdr("/tf_static", &ros::TFMessage { transforms: vec![camera, optical, laser] })?;
        self.send("tf_static", bytes)
    }

    fn end(&mut self, outcome: Outcome, code: u16, message: &str) -> hri_bus::Result<()> {
        if let Some(a) = self.active.take() {
            let result = NavigateToPoseResult { error_code: code, error_msg: message.into() };
            self.server.finish(a.key, outcome, result).map_err(err)?;
        }
        Ok(())
    }

    fn on_goal(
        &mut self,
        ctx: &mut Context,
        key: GoalKey,
        request: crate::nav2::NavigateToPoseGoal,
    ) -> HandlerResult {
        let frame = request.pose.header.frame_id.trim_start_matches('/');
        if !frame.is_empty() && frame != MAP_FRAME {
            let result = NavigateToPoseResult {
                error_code: NavigateToPoseResult::TF_ERROR,
                error_msg: format!("goals are taken in the `map` frame, not `{frame}`"),
            };
            return Ok(self.server.finish(key, Outcome::Aborted, result).map_err(err)?);
        }
        // Nav2's navigator preempts the goal it was carrying out.
        self.end(Outcome::Aborted, NavigateToPoseResult::UNKNOWN, "preempted by a newer goal")?;
        let id = NAV2_GOAL_IDS + self.goals;
        self.goals += 1;
        let target = pose2(&request.pose.pose);
        ctx.log(format!("navigate_to_pose goal {key}: ({:.2}, {:.2})", target.x, target.y));
        ctx.publish(
            "move_base/goal",
            Message::Goal(Goal { id, pose: target, from: "navigate_to_pose".into() }),
        )?;
        self.active = Some(Active { key, id, target, since: ctx.now(), cancel_requested: false });
        Ok(())
    }
}

impl Node for Nav2Body {
    fn name(&self) -> &str {
        "nav2_body"
    }

    fn interface(&self) -> Interface {
        Interface::new(
            &["map", "scan", "odom", "tf", "camera/image", "move_base/result"],
            &["move_base/goal", "move_base/cancel", "camera/capture", "cmd_vel"],
            Some(Time::from_secs(0.1)),
        )
    }

    fn on_message(&mut self, ctx: &mut Context, topic: &str, msg: &Message) -> HandlerResult {
        let t = ctx.now();
        match (topic, msg) {
            ("map" | "scan", _) => {
                let bytes = crate::encode(topic, msg, t).map_err(err)?;
                self.send(topic, bytes)?;
            }
            ("odom", Message::Odometry(o)) => {
                self.odom = Some(o.pose);
                let bytes = crate::encode(topic, msg, t).map_err(err)?;
                self.send("odom", bytes)?;
                let tf =
                    ros::TFMessage { transforms: vec![transform(t, ODOM_FRAME, BASE_FRAME, o.pose, 0.0)] };
                let bytes = cdr("/tf", &tf)?;
                self.send("tf", bytes)?;
            }
            ("tf", Message::Transform(p)) => {
                self.tf = *p;
                let tf = ros::TFMessage { transforms: vec![transform(t, MAP_FRAME, ODOM_FRAME, *p, 0.0)] };
                let bytes = cdr("/tf", &tf)?;
                self.send("tf", bytes)?;
            }
            ("camera/image", Message::Image(i)) => {
                let image = ros::Image {
                    header: ros::Header { stamp: stamp(t), frame_id: OPTICAL_FRAME.into() },
                    height: i.height,
                    width: i.width,
                    encoding: "rgb8".into(),
                    is_bigendian: 0,
                    step: i.width * 3,
                    data: i.rgb.clone(),
                };
                let bytes = cdr("the image", &image)?;
                self.send("image", bytes)?;
                let bytes = cdr("the camera info", &self.camera_info(t))?;
                self.send("camera_info", bytes)?;
            }
            ("move_base/result", Message::GoalResult(r))
                if self.active.as_ref().is_some_and(|a| a.id == r.id) =>
            {
                let cancelled = self.active.as_ref().is_some_and(|a| a.cancel_requested);
                match &r.result {
                    MoveResult::Arrived => self.end(Outcome::Succeeded, NavigateToPoseResult::NONE, "")?,
                    MoveResult::Canceled if cancelled => {
                        self.end(Outcome::Canceled, NavigateToPoseResult::NONE, "")?
                    }
                    MoveResult::Canceled => self.end(
                        Outcome::Aborted,
                        NavigateToPoseResult::UNKNOWN,
                        "move_base cancelled the goal",
                    )?,
                    MoveResult::NotArrived { reason } => {
                        self.end(Outcome::Aborted, NavigateToPoseResult::UNKNOWN, reason)?
                    }
                }
            }
            _ => {}
        }
        Ok(())
    }

    fn on_tick(&mut self, ctx: &mut Context) -> HandlerResult {
        let t = ctx.now();
        if !self.static_sent {
            self.send_static(t)?;
            self.static_sent = true;
        }
        let bytes = cdr("/clock", &ros::Clock { clock: stamp(t) })?;
        self.send("clock", bytes)?;
        // Velocity commands from outside (a brain turning the robot to look round, a teleop) drive the
        // base while no navigation goal does.
        for bytes in self.dds.take_bytes("cmd_vel").map_err(err)? {
            match crate::decode("cmd_vel", &bytes) {
                Ok(m) if self.active.is_none() => ctx.publish("cmd_vel", m)?,
                Ok(_) => {}
                Err(e) => ctx.log(format!("dropped a /cmd_vel sample: {e}")),
            }
        }
        for event in self.server.poll().map_err(err)? {
            match event {
                ServerEvent::Goal { goal, request } => self.on_goal(ctx, goal, request)?,
                ServerEvent::Cancel { goal } => match &mut self.active {
                    Some(a) if a.key == goal => {
                        a.cancel_requested = true;
                        let cancel = Goal { id: a.id, pose: a.target, from: "navigate_to_pose".into() };
                        ctx.publish("move_base/cancel", Message::Goal(cancel))?;
                    }
                    // Not move_base's any more (it ended meanwhile): nothing to stop.
                    _ => {
                        let result = NavigateToPoseResult::default();
                        self.server.finish(goal, Outcome::Canceled, result).map_err(err)?;
                    }
                },
            }
        }
        if let (Some(a), Some(odom)) = (&self.active, self.odom) {
            let here = localise(self.tf, odom);
            let left = (a.target.x - here.x).hypot(a.target.y - here.y);
            let duration = |s: f64| {
                let t = stamp(Time::from_secs(s.max(0.0)));
                ros::Duration { sec: t.sec, nanosec: t.nanosec }
            };
            let feedback = NavigateToPoseFeedback {
                current_pose: ros::PoseStamped {
                    header: ros::Header { stamp: stamp(t), frame_id: MAP_FRAME.into() },
                    pose: pose(here),
                },
                navigation_time: duration(t.secs() - a.since.secs()),
                estimated_time_remaining: duration(left / self.params.nominal_speed),
                number_of_recoveries: 0,
                distance_remaining: left as f32,
            };
            self.server.feedback(a.key, feedback).map_err(err)?;
        }
        if t >= self.next_still {
            self.captures += 1;
            let still = Capture { id: STREAM_CAPTURE_IDS + self.captures, ..Capture::turn(0, 1) };
            ctx.publish("camera/capture", Message::Capture(still))?;
            self.next_still = Time(t.0 + self.params.camera_period.0);
        }
        Ok(())
    }
}
