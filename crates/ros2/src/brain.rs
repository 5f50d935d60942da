//! # The brain on a Nav2 robot: the planner's and the vision's topics from standard ROS 2 interfaces
//!
//! [`Nav2Brain`] is a runtime node beside `vs_planner`, `vs_vision` and `human` that takes what those
//! nodes need from any robot running Nav2, and gives the robot what they ask, over standard ROS 2 only:
//!
//! | the brain's topic | from the robot |
//! |---|---|
//! | `map` | `/map` (`nav_msgs/OccupancyGrid`, transient local; re-read when it changes) |
//! | `tf` (map → odom), `odom` | `/tf` (`tf2_msgs/TFMessage`, the `map → odom` transform), `/odom` (`nav_msgs/Odometry`) |
//! | `move_base/goal` → `move_base/result` | Nav2's `navigate_to_pose` action ([`crate::nav2::NavigateClient`]): `SUCCEEDED` is `Arrived`, `CANCELED` `Canceled`, `ABORTED` or rejected `NotArrived` with the navigator's message |
//! | `camera/capture` → `camera/image` | `/camera/image_raw` (`sensor_msgs/Image`, rgb8), and `/cmd_vel` to turn |
//!
//! A capture of several views (a look round from a viewpoint) turns the robot on the spot with `/cmd_vel`
//! (at most [`BrainParams::max_turn`]), stops at each view's heading, takes the first image stamped after
//! it stopped (by `/clock`, or by the image stamps themselves), and, back at the first heading, hands the
//! images on with the heading each was taken at (from `/odom`) relative to that first one, so the
//! planner's analysis of the whole look, made from where the robot then stands, places what it saw
//! correctly. A single forward view while driving (a glance) takes the next image without turning.
//! Images are not reshaped: the camera must give the size the vision was taught at.

use std::collections::VecDeque;
use std::f64::consts::TAU;

use hri_bus::msg::{Capture, GoalResult, ImageMsg, Message, Qos, Time};
use hri_bus::{Context, HandlerResult, Interface, Node};
use hri_nav::{MoveResult, wrap_angle};

use crate::convert::{pose, stamp};
use crate::dds::{Dds, DdsParams, RosNode};
use crate::nav2::{ClientEvent, GoalKey, GoalState, NavigateClient, NavigateToPoseGoal, Outcome};
use crate::types as ros;
use crate::{Error, Result};

/// How [`Nav2Brain`] reaches the robot.
#[derive(Clone, Debug, PartialEq)]
pub struct BrainParams {
    /// The navigation action's name.
    pub action: String,
    /// The camera's image topic.
    pub image_topic: String,
    /// Fastest turn on the spot, radians per second.
    pub max_turn: f64,
    /// Turning speed per radian of heading still to turn (the turn slows as the view nears).
    pub turn_gain: f64,
    /// Close enough to a view's heading, radians.
    pub heading_tolerance: f64,
    /// Give a capture up after this many seconds without its images.
    pub capture_timeout_s: f64,
}

impl Default for BrainParams {
    fn default() -> Self {
        BrainParams {
            action: crate::nav2::ACTION_NAME.into(),
            image_topic: "camera/image_raw".into(),
            max_turn: 1.5,
            turn_gain: 4.0,
            heading_tolerance: 0.05,
            capture_timeout_s: 30.0,
        }
    }
}

impl BrainParams {
    /// Checks every field; the error names the bad one.
    pub fn check(&self) -> Result<()> {
        let bad = |field, message: &str| Err(Error::Param { field, message: message.into() });
        crate::nav2::check_ros_name("action", &self.action)?;
        crate::nav2::check_ros_name("image_topic", &self.image_topic)?;
        if !(self.max_turn > 0.0 && self.max_turn <= 10.0) {
            return bad("max_turn", "radians per second in (0, 10]");
        }
        if !(self.turn_gain > 0.0 && self.turn_gain <= 20.0) {
            return bad("turn_gain", "per second, in (0, 20]");
        }
        if !(self.heading_tolerance > 0.0 && self.heading_tolerance < 0.5) {
            return bad("heading_tolerance", "radians in (0, 0.5)");
        }
        if !(self.capture_timeout_s > 0.0 && self.capture_timeout_s.is_finite()) {
            return bad("capture_timeout_s", "must be positive");
        }
        Ok(())
    }
}

/// A capture being taken.
struct Pan {
    capture: Capture,
    /// The heading (odometry) the first view is measured from.
    start: f64,
    /// The headings still to visit, relative to `start`, and how many images each.
    views: VecDeque<f64>,
    /// The view under way: its relative heading, whether the robot has stopped there, at what stamp.
    at: Option<(f64, Option<f64>)>,
    /// Images taken (relative heading, image), handed on at the end.
    taken: Vec<(f64, ros::Image)>,
    /// Images still to take at the current view.
    frames_left: u32,
    since: Time,
    /// A glance: no turning, handed on at once.
    glance: bool,
}

/// The node (see the module's overview).
pub struct Nav2Brain {
    params: BrainParams,
    dds: Dds,
    client: NavigateClient,
    ready: Option<Time>,
    /// Goals from the planner not sent yet (the action server not discovered yet).
    waiting: Vec<hri_bus::msg::Goal>,
    /// The action goal carrying out the planner's current goal.
    current: Option<(GoalKey, u64)>,
    heading: Option<f64>,
    /// The robot's clock (`/clock`), seconds.
    clock: Option<f64>,
    /// The latest image's stamp, seconds.
    latest: Option<(f64, ros::Image)>,
    pans: VecDeque<Capture>,
    pan: Option<Pan>,
    images: u64,
    map_bytes: Option<Vec<u8>>,
}

/// Starts reading the robot's `/clock` (`rosgraph_msgs/Clock`, the latest only) under the key `clock`.
fn read_clock(d: &mut Dds) -> Result<()> {
    d.subscribe_as("clock", "rt/clock", "rosgraph_msgs::msg::dds_::Clock_", Qos { depth: 1, ..Qos::SENSOR })
}

/// The robot's `/clock` (seconds) once one arrives, waiting at most `within`; `None` if none came.
pub fn wait_for_clock(dds: &DdsParams, within: std::time::Duration) -> Result<Option<f64>> {
    let mut d = Dds::new(dds)?;
    read_clock(&mut d)?;
    let t0 = std::time::Instant::now();
    while t0.elapsed() < within {
        if let Some(b) = d.take_bytes("clock")?.last() {
            let c: ros::Clock = cdr::deserialize(b).map_err(|e| Error::Cdr {
                topic: "clock".into(),
                type_name: "rosgraph_msgs::msg::dds_::Clock_",
                message: e.to_string(),
            })?;
            return Ok(Some(secs(c.clock)));
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    Ok(None)
}

fn err(e: Error) -> hri_bus::Error {
    hri_bus::Error::Param { field: "nav2_brain", message: e.to_string() }
}

fn secs(t: ros::Time) -> f64 {
    f64::from(t.sec) + f64::from(t.nanosec) * 1e-9
}

impl Nav2Brain {
    /// Reads and drives the robot where `dds` says, as ROS 2 node `hri_brain` (and an action client node
    /// `vs_planner_nav`).
    pub fn new(dds: &DdsParams, params: BrainParams) -> Result<Nav2Brain> {
        params.check()?;
        let mut topics = Dds::new(dds)?;
        for t in ["map", "odom", "tf"] {
            topics.subscribe(t)?;
        }
        topics.advertise("cmd_vel")?;
        let image = format!("rt/{}", params.image_topic.trim_matches('/'));
        topics.subscribe_as("image", &image, "sensor_msgs::msg::dds_::Image_", Qos::SENSOR)?;
        read_clock(&mut topics)?;
        topics.announce(vec![RosNode {
            name: "hri_brain".into(),
            publishes: vec!["cmd_vel".into()],
            subscribes: ["map", "odom", "tf", "image", "clock"].map(String::from).to_vec(),
        }])?;
        let client = NavigateClient::new(dds, "vs_planner_nav", &params.action)?;
        Ok(Nav2Brain {
            params,
            dds: topics,
            client,
            ready: None,
            waiting: Vec::new(),
            current: None,
            heading: None,
            clock: None,
            latest: None,
            pans: VecDeque::new(),
            pan: None,
            images: 0,
            map_bytes: None,
        })
    }

    fn turn(&mut self, angular: f64) -> hri_bus::Result<()> {
        let twist = Message::Twist(hri_nav::Twist { linear: 0.0, angular });
        let bytes = crate::encode("cmd_vel", &twist, Time::ZERO).map_err(err)?;
        self.dds.publish_bytes("cmd_vel", bytes).map_err(err)
    }

    fn send_goal(&mut self, ctx: &mut Context, g: &hri_bus::msg::Goal) -> hri_bus::Result<()> {
        let goal = NavigateToPoseGoal {
            pose: ros::PoseStamped {
                header: ros::Header { stamp: stamp(ctx.now()), frame_id: "map".into() },
                pose: pose(g.pose),
            },
            behavior_tree: String::new(),
        };
        let key = self.client.send(goal).map_err(err)?;
        // Nav2 preempts the goal it was carrying out; the planner hears of it as move_base says it.
        if let Some((_, old)) = self.current.replace((key, g.id)) {
            let result = GoalResult { id: old, result: MoveResult::Canceled };
            ctx.publish("move_base/result", Message::GoalResult(result))?;
        }
        Ok(())
    }

    fn take_robot(&mut self, ctx: &mut Context) -> hri_bus::HandlerResult {
        for bytes in self.dds.take_bytes("map").map_err(err)? {
            // Re-read only when it changed (a transient-local map can come again on a new match).
            if self.map_bytes.as_ref() != Some(&bytes) {
                match crate::decode("map", &bytes) {
                    Ok(m) => ctx.publish("map", m)?,
                    Err(e) => ctx.log(format!("dropped a /map sample: {e}")),
                }
                self.map_bytes = Some(bytes);
            }
        }
        for bytes in self.dds.take_bytes("odom").map_err(err)? {
            if let Ok(Message::Odometry(o)) = crate::decode("odom", &bytes) {
                self.heading = Some(o.pose.yaw);
                ctx.publish("odom", Message::Odometry(o))?;
            }
        }
        for bytes in self.dds.take_bytes("tf").map_err(err)? {
            // Only the map → odom transform is the brain's; odom → base_link and the rest are not.
            if let Ok(m) = crate::decode("tf", &bytes) {
                ctx.publish("tf", m)?;
            }
        }
        for bytes in self.dds.take_bytes("clock").map_err(err)? {
            if let Ok(c) = cdr::deserialize::<ros::Clock>(&bytes) {
                self.clock = Some(secs(c.clock));
            }
        }
        for bytes in self.dds.take_bytes("image").map_err(err)? {
            match cdr::deserialize::<ros::Image>(&bytes) {
                Ok(i)
                    if i.encoding == "rgb8"
                        && i.data.len() as u64 == u64::from(i.width) * u64::from(i.height) * 3 =>
                {
                    if self.latest.is_none() {
                        ctx.log(format!("the robot's camera: {}x{} rgb8 images", i.width, i.height));
                    }
                    self.latest = Some((secs(i.header.stamp), i));
                }
                Ok(i) => {
                    ctx.log(format!("dropped a {}x{} {} image: rgb8 only", i.width, i.height, i.encoding))
                }
                Err(e) => ctx.log(format!("dropped an image that does not decode: {e}")),
            }
        }
        Ok(())
    }

    fn navigation(&mut self, ctx: &mut Context) -> hri_bus::HandlerResult {
        if self.ready.is_none() && self.client.server_ready() {
            // A few hundred milliseconds for the match, as for any reliable volatile topic.
            self.ready = Some(Time(ctx.now().0 + 300_000));
        }
        if self.ready.is_some_and(|t| ctx.now() >= t) {
            for g in std::mem::take(&mut self.waiting) {
                self.send_goal(ctx, &g)?;
            }
        }
        for event in self.client.poll().map_err(err)? {
            let (goal, result) = match event {
                ClientEvent::Finished { goal, state, result } => {
                    let r = match state {
                        GoalState::Ended(Outcome::Succeeded) => MoveResult::Arrived,
                        GoalState::Ended(Outcome::Canceled) => MoveResult::Canceled,
                        _ if !result.error_msg.is_empty() => {
                            MoveResult::NotArrived { reason: result.error_msg }
                        }
                        s => MoveResult::NotArrived { reason: format!("navigate_to_pose ended {s:?}") },
                    };
                    (goal, r)
                }
                ClientEvent::Rejected { goal } => {
                    (goal, MoveResult::NotArrived { reason: "the navigator rejected the goal".into() })
                }
                _ => continue,
            };
            if let Some((key, id)) = self.current
                && key == goal
            {
                self.current = None;
                ctx.publish("move_base/result", Message::GoalResult(GoalResult { id, result }))?;
            }
        }
        Ok(())
    }

    fn start_pan(&mut self, now: Time) {
        let Some(c) = self.pans.pop_front() else { return };
        let n = c.views.max(1);
        let glance = n == 1 && c.yaw_offset.abs() < self.params.heading_tolerance && self.current.is_some();
        let views = (0..n).map(|k| c.yaw_offset + TAU * f64::from(k) / f64::from(n)).collect();
        self.pan = Some(Pan {
            frames_left: c.frames.clamp(1, 32),
            capture: c,
            start: self.heading.unwrap_or(0.0),
            views,
            at: None,
            taken: Vec::new(),
            since: now,
            glance,
        });
    }

    /// One step of the capture under way: turn toward the view, stop, take its images; at the end turn
    /// back and hand them on.
    fn pan_step(&mut self, ctx: &mut Context) -> hri_bus::HandlerResult {
        if self.pan.is_none() {
            self.start_pan(ctx.now());
        }
        // Nothing to do without a capture, or before the robot's odometry says where it points.
        let Some(heading) = self.heading else { return Ok(()) };
        let Some(mut pan) = self.pan.take() else { return Ok(()) };
        if ctx.now().secs() - pan.since.secs() > self.params.capture_timeout_s {
            let why = match (&self.latest, pan.at) {
                (None, _) => "no image has come from the robot's camera".to_string(),
                (_, Some((view, None))) => {
                    format!(
                        "the robot did not turn to the view ({:.2} rad, at {:.2})",
                        view,
                        wrap_angle(heading - pan.start)
                    )
                }
                _ => "no new image came from the robot's camera".to_string(),
            };
            ctx.log(format!("capture {} given up: {why}", pan.capture.id));
            if !pan.glance {
                self.turn(0.0)?;
            }
            return Ok(());
        }
        let here = wrap_angle(heading - pan.start);
        if pan.at.is_none() {
            match pan.views.pop_front() {
                Some(v) => pan.at = Some((v, None)),
                None => {
                    // Back to the first heading, then the images go to the vision.
                    let back = wrap_angle(-here);
                    if back.abs() > self.params.heading_tolerance {
                        self.turn(
                            (self.params.turn_gain * back).clamp(-self.params.max_turn, self.params.max_turn),
                        )?;
                        self.pan = Some(pan);
                        return Ok(());
                    }
                    self.turn(0.0)?;
                    return self.hand_on(ctx, pan);
                }
            }
        }
        let Some((view, stopped)) = pan.at else { return Ok(()) };
        let error = wrap_angle(view - here);
        match stopped {
            None if pan.glance || error.abs() <= self.params.heading_tolerance => {
                if !pan.glance {
                    self.turn(0.0)?;
                }
                // Images stamped from now on were taken here (the robot's clock, else the newest image's).
                let now = self.clock.or(self.latest.as_ref().map(|(t, _)| *t)).unwrap_or(f64::NEG_INFINITY);
                pan.at = Some((view, Some(now)));
            }
            None => {
                // The shorter way to the view (the views go round counter-clockwise), slowing near it.
                self.turn(
                    (self.params.turn_gain * error).clamp(-self.params.max_turn, self.params.max_turn),
                )?;
            }
            Some(after) => {
                if let Some((t, image)) = &self.latest
                    && *t > after
                {
                    let offset = if pan.glance { 0.0 } else { here };
                    pan.taken.push((offset, image.clone()));
                    pan.frames_left -= 1;
                    if pan.frames_left == 0 {
                        pan.frames_left = pan.capture.frames.clamp(1, 32);
                        pan.at = None;
                    } else {
                        pan.at = Some((view, Some(*t)));
                    }
                    if pan.glance && pan.at.is_none() && pan.views.is_empty() {
                        return self.hand_on(ctx, pan);
                    }
                }
            }
        }
        self.pan = Some(pan);
        Ok(())
    }

    fn hand_on(&mut self, ctx: &mut Context, pan: Pan) -> hri_bus::HandlerResult {
        for (offset, image) in pan.taken {
            self.images += 1;
            let msg = ImageMsg {
                id: self.images,
                capture_id: pan.capture.id,
                yaw_offset: offset,
                width: image.width,
                height: image.height,
                rgb: image.data,
            };
            ctx.publish("camera/image", Message::Image(msg))?;
        }
        Ok(())
    }
}

impl Node for Nav2Brain {
    fn name(&self) -> &str {
        "nav2_brain"
    }

    fn interface(&self) -> Interface {
        Interface::new(
            &["move_base/goal", "camera/capture"],
            &["map", "tf", "odom", "move_base/result", "camera/image"],
            Some(Time::from_secs(0.05)),
        )
    }

    fn on_message(&mut self, ctx: &mut Context, _topic: &str, msg: &Message) -> HandlerResult {
        match msg {
            Message::Goal(g) if self.ready.is_some_and(|t| ctx.now() >= t) => self.send_goal(ctx, g)?,
            Message::Goal(g) => self.waiting.push(g.clone()),
            Message::Capture(c) => self.pans.push_back(*c),
            _ => {}
        }
        Ok(())
    }

    fn on_tick(&mut self, ctx: &mut Context) -> HandlerResult {
        self.take_robot(ctx)?;
        self.navigation(ctx)?;
        self.pan_step(ctx)
    }

    fn on_stop(&mut self, _ctx: &mut Context) -> HandlerResult {
        if self.pan.is_some() {
            self.turn(0.0)?;
        }
        Ok(())
    }
}

/// The robot's camera as its `camera_info` and `/tf_static` describe it.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotCamera {
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Focal lengths in pixels (`K[0]`, `K[4]`).
    pub fx: f64,
    /// See `fx`.
    pub fy: f64,
    /// The principal point (`K[2]`, `K[5]`).
    pub cx: f64,
    /// See `cx`.
    pub cy: f64,
    /// The image's frame (`header.frame_id`).
    pub frame: String,
    /// How high the lens is above `base_link`, metres, when `/tf_static` links the two.
    pub height_m: Option<f64>,
}

impl RobotCamera {
    /// The horizontal field of view, radians.
    pub fn fov(&self) -> f64 {
        2.0 * (f64::from(self.width) / 2.0 / self.fx).atan()
    }
}

/// Rotates `v` by the unit quaternion `q`.
fn rotate(q: ros::Quaternion, v: [f64; 3]) -> [f64; 3] {
    let (w, x, y, z) = (q.w, q.x, q.y, q.z);
    let (vx, vy, vz) = (v[0], v[1], v[2]);
    // t = 2 q_vec × v; v' = v + w t + q_vec × t
    let t = [2.0 * (y * vz - z * vy), 2.0 * (z * vx - x * vz), 2.0 * (x * vy - y * vx)];
    [
        vx + w * t[0] + (y * t[2] - z * t[1]),
        vy + w * t[1] + (z * t[0] - x * t[2]),
        vz + w * t[2] + (x * t[1] - y * t[0]),
    ]
}

fn compose(q1: ros::Quaternion, q2: ros::Quaternion) -> ros::Quaternion {
    ros::Quaternion {
        w: q1.w * q2.w - q1.x * q2.x - q1.y * q2.y - q1.z * q2.z,
        x: q1.w * q2.x + q1.x * q2.w + q1.y * q2.z - q1.z * q2.y,
        y: q1.w * q2.y - q1.x * q2.z + q1.y * q2.w + q1.z * q2.x,
        z: q1.w * q2.z + q1.x * q2.y - q1.y * q2.x + q1.z * q2.w,
    }
}

/// Where `frame` is in `base`'s frame (its translation), by the chain of parent links in `transforms`.
fn position_in(transforms: &[ros::TransformStamped], base: &str, frame: &str) -> Option<[f64; 3]> {
    // Walk up from the frame to the base, then compose from the base down.
    let mut chain = Vec::new();
    let mut at = frame.trim_start_matches('/');
    while at != base {
        let t = transforms.iter().find(|t| t.child_frame_id.trim_start_matches('/') == at)?;
        chain.push(t);
        at = t.header.frame_id.trim_start_matches('/');
        if chain.len() > 32 {
            return None;
        }
    }
    let (mut p, mut q) = ([0.0; 3], ros::Quaternion::default());
    for t in chain.iter().rev() {
        let tr = t.transform.translation;
        let d = rotate(q, [tr.x, tr.y, tr.z]);
        p = [p[0] + d[0], p[1] + d[1], p[2] + d[2]];
        q = compose(q, t.transform.rotation);
    }
    Some(p)
}

/// The robot's camera from `info_topic` (`sensor_msgs/CameraInfo`) and `/tf_static`, waiting at most
/// `within`; `None` if no camera info came.
pub fn wait_for_camera(
    dds: &DdsParams,
    info_topic: &str,
    within: std::time::Duration,
) -> Result<Option<RobotCamera>> {
    let mut d = Dds::new(dds)?;
    let info = format!("rt/{}", info_topic.trim_matches('/'));
    d.subscribe_as("info", &info, "sensor_msgs::msg::dds_::CameraInfo_", Qos::SENSOR)?;
    d.subscribe_as(
        "tf_static",
        "rt/tf_static",
        "tf2_msgs::msg::dds_::TFMessage_",
        Qos { depth: 1, ..Qos::LATCHED },
    )?;
    let t0 = std::time::Instant::now();
    let mut transforms: Vec<ros::TransformStamped> = Vec::new();
    let mut camera: Option<RobotCamera> = None;
    let decode_err = |what: &'static str, e: cdr::Error| Error::Cdr {
        topic: info_topic.into(),
        type_name: what,
        message: e.to_string(),
    };
    while t0.elapsed() < within {
        for b in d.take_bytes("tf_static")? {
            let m: ros::TFMessage =
                cdr::deserialize(&b).map_err(|e| decode_err("tf2_msgs::msg::dds_::TFMessage_", e))?;
            transforms.extend(m.transforms);
        }
        if let Some(b) = d.take_bytes("info")?.last() {
            let c: ros::CameraInfo =
                cdr::deserialize(b).map_err(|e| decode_err("sensor_msgs::msg::dds_::CameraInfo_", e))?;
            camera = Some(RobotCamera {
                width: c.width,
                height: c.height,
                fx: c.k[0],
                fy: c.k[4],
                cx: c.k[2],
                cy: c.k[5],
                frame: c.header.frame_id,
                height_m: None,
            });
        }
        if let Some(c) = &mut camera {
            c.height_m = position_in(&transforms, "base_link", &c.frame).map(|p| p[2]);
            // The static transforms come once, transient local, after the writer's first heartbeat
            // (Fast DDS: up to 3 s): waited for until `within`.
            if c.height_m.is_some() {
                break;
            }
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    if let Some(c) = &camera
        && !(c.width > 0 && c.height > 0 && c.fx > 0.0 && c.fy > 0.0)
    {
        return Err(Error::Value {
            topic: info_topic.into(),
            message: format!(
                "a camera info of {}x{} with focal lengths {} and {}: not a calibrated camera",
                c.width, c.height, c.fx, c.fy
            ),
        });
    }
    Ok(camera)
}
