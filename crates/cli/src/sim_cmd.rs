//! `hri sim --ros2`: the simulated robot alone, as a ROS 2 robot running Nav2 looks from outside
//! (`hri_ros2::body`): its map, transforms, odometry, laser, camera and clock on the standard topics, and
//! Nav2's `navigate_to_pose` action served by our `move_base` and `amcl`. A brain elsewhere (ours,
//! `hri robot --ros2`, or any Nav2 client) drives it.

use anyhow::{Context, Result, bail};
use clap::Args;
use hri_bus::Executor;
use hri_bus::msg::Time;
use hri_ros2::body::{BodyParams, CameraMount, Nav2Body};
use hri_ros2::dds::DdsParams;

use crate::run_cmd::{WorldArgs, load_world, params_for, print_log, say};

/// How `hri sim` and `hri robot` reach ROS 2.
#[derive(Args, Debug)]
pub struct Ros2Args {
    /// Speak ROS 2 over DDS (the only way these commands talk; required so that the choice is explicit).
    #[arg(long)]
    pub ros2: bool,
    /// The DDS domain (ROS 2's `ROS_DOMAIN_ID`).
    #[arg(long, default_value_t = 0)]
    pub domain: u16,
    /// The network interface DDS talks on (a name such as `wlan0`, or its address); default loopback
    /// only, or what ROS 2's `ROS_AUTOMATIC_DISCOVERY_RANGE` says (`SUBNET`: every interface).
    #[arg(long, value_name = "NAME")]
    pub dds_interface: Option<String>,
    /// Use topic or action `FROM` under the name `TO` (as ROS 2's `--ros-args -r FROM:=TO`), e.g.
    /// `--remap /camera/image_raw:=/oakd/rgb/preview/image_raw`; repeat for more.
    #[arg(long, value_name = "FROM:=TO")]
    pub remap: Vec<String>,
}

impl Ros2Args {
    /// The participant's domain and network: `--dds-interface`, else ROS 2's variables, else loopback;
    /// `what` says what the command is, for the error without `--ros2`.
    fn dds(&self, what: &str) -> Result<DdsParams> {
        if !self.ros2 {
            bail!("{what}: add --ros2");
        }
        let network =
            hri_ros2::dds::DdsNetwork::choose(self.dds_interface.as_deref(), |k| std::env::var(k).ok())
                .context("--dds-interface (or ROS_AUTOMATIC_DISCOVERY_RANGE / ROS_STATIC_PEERS)")?;
        let remap = hri_ros2::dds::Remap::parse(&self.remap).context("--remap")?;
        Ok(DdsParams { domain: self.domain, network, remap })
    }
}

/// Arguments of `hri sim`.
#[derive(Args, Debug)]
pub struct SimArgs {
    #[command(flatten)]
    pub ros: Ros2Args,
    #[command(flatten)]
    pub world: WorldArgs,
    /// Speed of the clock against the wall clock (`/clock` says the virtual time).
    #[arg(long, default_value_t = 1.0)]
    pub realtime: f64,
    /// Stop after this many virtual seconds.
    #[arg(long, default_value_t = 3600.0)]
    pub max_seconds: f64,
    /// Camera stills per virtual second on the image topic.
    #[arg(long, default_value_t = 2.0)]
    pub camera_hz: f64,
    /// The navigation action's name.
    #[arg(long, default_value = hri_ros2::nav2::ACTION_NAME)]
    pub action: String,
}

/// Where the participant talks, and its remappings, in words.
fn network_words(dds: &DdsParams) -> String {
    let net = match &dds.network {
        hri_ros2::dds::DdsNetwork::Loopback => "loopback".into(),
        hri_ros2::dds::DdsNetwork::Interfaces(ips) => {
            ips.iter().map(|ip| ip.to_string()).collect::<Vec<_>>().join(", ")
        }
        hri_ros2::dds::DdsNetwork::All => "every interface".into(),
    };
    if dds.remap.is_empty() { net } else { format!("{net}; remapped {}", dds.remap.rules().join(" ")) }
}

/// The ROS 2 names `names` as used (remapped), each with its leading `/`, joined by spaces.
fn ros_names(dds: &DdsParams, names: &[&str]) -> String {
    names.iter().map(|n| format!("/{}", dds.remap.name(n))).collect::<Vec<_>>().join(" ")
}

/// `hri sim --ros2`: runs the body until `--max-seconds` (or Ctrl-C).
pub fn sim(args: &SimArgs) -> Result<()> {
    let dds = args.ros.dds("`hri sim` runs the simulated robot for a brain elsewhere, over ROS 2 only")?;
    if !(args.camera_hz > 0.0 && args.camera_hz <= 30.0) {
        bail!("--camera-hz {}: give stills per second in (0, 30]", args.camera_hz);
    }
    if !(args.realtime > 0.0 && args.realtime.is_finite()) {
        bail!("--realtime {}: give a positive speed (1: as fast as the wall clock)", args.realtime);
    }
    let world = load_world(&args.world)?;
    let params = params_for(&args.world, args.max_seconds, Some(args.realtime), &world);
    let camera = &params.vision_params.camera;
    let body = BodyParams {
        action: args.action.clone(),
        camera_period: Time::from_secs(1.0 / args.camera_hz),
        camera: CameraMount {
            width: camera.width as u32,
            height: camera.height as u32,
            fov: camera.fov,
            height_m: camera.eye_height,
        },
        ..BodyParams::default()
    };
    let nav2 = Nav2Body::new(&dds, body.clone()).context("putting the robot's interfaces on DDS")?;
    let mut ex = Executor::new(params.executor.clone())?;
    for n in hri_runtime::mission::body_nodes(&world, &params, args.world.seed)? {
        ex.add(n)?;
    }
    ex.add(Box::new(nav2))?;
    ex.observe(Box::new(|r: &hri_bus::Record| {
        if let hri_bus::msg::Message::Log(l) = &r.msg {
            print_log(r.t, l);
        }
    }));
    say(format_args!(
        "hri sim: {} as a ROS 2 robot on domain {} ({}): {}, action {} (nav2_msgs/action/NavigateToPose); \
         {} x real time, until {} s",
        args.world.world.as_ref().map_or("the office".into(), |p| p.display().to_string()),
        args.ros.domain,
        network_words(&dds),
        ros_names(
            &dds,
            &[
                "map",
                "tf",
                "tf_static",
                "odom",
                "scan",
                &body.image_topic,
                &body.info_topic,
                "clock",
                "cmd_vel"
            ]
        ),
        ros_names(&dds, &[&body.action]),
        args.realtime,
        args.max_seconds
    ));
    let summary = ex.run(Time::from_secs(args.max_seconds), None).context("running the simulated robot")?;
    say(format_args!("hri sim: stopped at {:.1} s", summary.end.secs()));
    Ok(())
}

/// Arguments of `hri robot`.
#[derive(Args, Debug)]
pub struct RobotArgs {
    #[command(flatten)]
    pub ros: Ros2Args,
    /// What the brain knows of the place (the rooms and doors of the robot's map, the target, what is
    /// shown to it when it is taught): a world file, or the built-in office.
    #[command(flatten)]
    pub world: WorldArgs,
    /// Take the time from the robot's `/clock` (a simulated robot): wait for it, then run on it at
    /// `--realtime`.
    #[arg(long)]
    pub use_sim_time: bool,
    /// Speed of the clock against the wall clock (the robot's, with --use-sim-time).
    #[arg(long, default_value_t = 1.0)]
    pub realtime: f64,
    /// Give up after this many seconds of the clock.
    #[arg(long, default_value_t = 900.0)]
    pub max_seconds: f64,
    /// Declare the target's cell when its probability reaches this.
    #[arg(long, default_value_t = 0.95)]
    pub declare_at: f64,
    /// The most "is it in room k?" questions the robot asks in a mission (0: none).
    #[arg(long, default_value_t = 3)]
    pub max_questions: usize,
    /// Who answers the robot's questions.
    #[arg(long, value_enum, default_value_t = crate::run_cmd::HumanKind::Simulated)]
    pub human: crate::run_cmd::HumanKind,
    /// Serve the live web view at this address (default 127.0.0.1:8080; port 0: any free one): the
    /// robot's map with the belief, its pose from `/tf` and `/odom`, the camera, the events and, with
    /// `--human web`, the questions.
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = "127.0.0.1:8080")]
    pub serve: Option<String>,
    /// The rooms and doors of the robot's map (a layout file: `rooms` and `doors`, each a name and a cell
    /// rectangle [x0, y0, x1, y1] of `/map`), or `none`: the whole map as one room. Default: the world
    /// file's layout.
    #[arg(long, value_name = "FILE|none")]
    pub layout: Option<std::path::PathBuf>,
    /// The navigation action's name.
    #[arg(long, default_value = hri_ros2::nav2::ACTION_NAME)]
    pub action: String,
    /// The camera's image topic (`sensor_msgs/Image`, rgb8).
    #[arg(long, default_value = "camera/image_raw")]
    pub image_topic: String,
    /// The camera's info topic (`sensor_msgs/CameraInfo`): its size and focal length, and with
    /// `/tf_static` its height, are the vision's camera model.
    #[arg(long, default_value = "camera/camera_info")]
    pub camera_info_topic: String,
    /// Seconds to wait for the camera info (and its `/tf_static` link) before assuming the world file's.
    #[arg(long, default_value_t = 8.0)]
    pub camera_wait: f64,
}

/// Waits up to `within` for the robot's `/clock`; its reading in seconds.
fn robot_clock(dds: &DdsParams, within: std::time::Duration) -> Result<f64> {
    match hri_ros2::brain::wait_for_clock(dds, within)? {
        Some(t) => Ok(t),
        None => bail!(
            "no /clock from the robot on domain {} within {} s: is it running (hri sim --ros2), on the same \
             domain? Leave out --use-sim-time for a robot on the wall clock",
            dds.domain,
            within.as_secs()
        ),
    }
}

/// `hri robot --ros2`: the brain (vs_planner, vs_vision, the person) on a robot reached over standard ROS 2.
pub fn robot(args: &RobotArgs) -> Result<crate::run_cmd::Verdict> {
    use crate::run_cmd::{HumanKind, Verdict};
    let dds = args.ros.dds("`hri robot` runs the brain on a robot reached over ROS 2 only")?;
    if !(args.realtime > 0.0 && args.realtime.is_finite()) {
        bail!("--realtime {}: give a positive speed", args.realtime);
    }
    if !args.use_sim_time && args.realtime != 1.0 {
        bail!("--realtime {} needs --use-sim-time: a robot on the wall clock runs at 1", args.realtime);
    }
    if !(args.camera_wait > 0.0 && args.camera_wait <= 600.0) {
        bail!("--camera-wait {}: give seconds in (0, 600]", args.camera_wait);
    }
    let mut world = load_world(&args.world)?;
    // The brain's rooms: the planner divides the robot's /map by them when it comes (and says there if
    // they do not fit it).
    match args.layout.as_deref() {
        Some(p) if p == std::path::Path::new("none") => {
            world.layout = hri_nav::MapLayout::default();
            say(format_args!(
                "hri robot: no layout: the whole of the robot's map is one room (`{}`)",
                hri_runtime::nodes::WHOLE_MAP
            ));
        }
        Some(p) => {
            world.layout =
                hri_nav::MapLayout::read(p).with_context(|| format!("--layout {}", p.display()))?;
            say(format_args!(
                "hri robot: the robot's map divided by {}: {} rooms, {} doors",
                p.display(),
                world.layout.rooms.len(),
                world.layout.doors.len()
            ));
        }
        None => {}
    }
    // A person at the web page: the questions go to its desk (the page's buttons, `POST /api/answer`).
    let desk: Option<hri_runtime::nodes::SharedDesk> = (args.human == HumanKind::Web).then(Default::default);
    // The world file's map until the robot's /map comes.
    let view = crate::web::WebView::for_run(args.serve.as_deref(), desk.as_ref(), &world.map, "hri robot: ")?;
    let mut params = params_for(&args.world, args.max_seconds, Some(args.realtime), &world);
    params.planner.max_seconds = args.max_seconds;
    params.planner.declare_at = args.declare_at;
    params.planner.max_questions = args.max_questions;
    params
        .check()
        .with_context(|| format!("--declare-at, --max-seconds, {}", crate::run_cmd::WORLD_FLAGS_CHECKED))?;
    let seed = args.world.seed;
    // The brain's nodes for a camera model: teaching, calibration and the HL sensor depend on it.
    let build = |params: hri_runtime::MissionParams| -> Result<(hri_runtime::MissionParams, Vec<Box<dyn hri_bus::Node>>)> {
        let params = crate::run_cmd::with_hl_sensor(&args.world, params, &world)?;
        let person = crate::run_cmd::person_of(args.human, &world, seed, desk.as_ref(), false);
        let brain_nodes = ["vs_planner", "vs_vision", "human"];
        let nodes = hri_runtime::mission::mission_nodes(&world, &params, seed, person)?
            .into_iter()
            .filter(|n| brain_nodes.contains(&n.name()))
            .collect();
        Ok((params, nodes))
    };
    let (mut params, mut nodes) = build(params)?;
    let brain = hri_ros2::brain::BrainParams {
        action: args.action.clone(),
        image_topic: args.image_topic.clone(),
        ..Default::default()
    };
    let bridge = hri_ros2::brain::Nav2Brain::new(&dds, brain).context("reaching the robot over DDS")?;
    let mut executor = params.executor.clone();
    let started_at = if args.use_sim_time {
        say(format_args!("hri robot: ready; waiting for the robot's /clock on domain {}", args.ros.domain));
        let clock = robot_clock(&dds, std::time::Duration::from_secs(30))?;
        let now_ms = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH)?.as_millis() as f64;
        executor.epoch_unix_ms = Some((now_ms - clock * 1000.0 / args.realtime).max(0.0) as u64);
        clock
    } else {
        0.0
    };
    // The robot's camera, as its camera info and static transforms describe it: the vision is taught
    // again when it is not the model the brain was taught with.
    let taught = params.vision_params.camera.clone();
    let wait = std::time::Duration::from_secs_f64(args.camera_wait);
    match hri_ros2::brain::wait_for_camera(&dds, &args.camera_info_topic, wait)? {
        Some(c) => {
            let robot = hri_sim::camera::Camera {
                width: c.width as usize,
                height: c.height as usize,
                fov: c.fov(),
                eye_height: c.height_m.unwrap_or(taught.eye_height),
                ..taught.clone()
            };
            say(format_args!(
                "hri robot: the robot's camera: {}x{}, {:.1}° across, {} ({})",
                c.width,
                c.height,
                robot.fov.to_degrees(),
                match c.height_m {
                    Some(h) => format!("{h:.2} m above base_link"),
                    None => format!(
                        "no /tf_static link from base_link to {}: {:.2} m up assumed",
                        c.frame, taught.eye_height
                    ),
                },
                ros_names(&dds, &[&args.camera_info_topic, "tf_static"])
            ));
            if (c.fx - c.fy).abs() > 0.01 * c.fx
                || (c.cx - f64::from(c.width) / 2.0).abs() > 2.0
                || (c.cy - f64::from(c.height) / 2.0).abs() > 2.0
            {
                say(format_args!(
                    "hri robot: the vision models a pinhole with square pixels and the principal point in the middle; \
                     this camera has fx {:.1}, fy {:.1}, cx {:.1}, cy {:.1}: taken as such",
                    c.fx, c.fy, c.cx, c.cy
                ));
            }
            let same = robot.width == taught.width
                && robot.height == taught.height
                && (robot.fov - taught.fov).abs() < 0.5f64.to_radians()
                && (robot.eye_height - taught.eye_height).abs() < 0.01;
            if !same {
                say(format_args!("hri robot: teaching the vision again for the robot's camera"));
                let mut p = params.clone();
                p.vision_params.camera = robot;
                (params, nodes) = build(p)?;
            }
        }
        None => say(format_args!(
            "hri robot: no camera info on {} within {:.0} s: the vision assumes the world's camera ({}x{}, {:.1}° across, {:.2} m up)",
            ros_names(&dds, &[&args.camera_info_topic]),
            args.camera_wait,
            taught.width,
            taught.height,
            taught.fov.to_degrees(),
            taught.eye_height
        )),
    }
    say(format_args!(
        "hri robot: looking for the {} on the robot on domain {} ({}; action {}, camera {}){}",
        params.planner.target,
        args.ros.domain,
        network_words(&dds),
        ros_names(&dds, &[&args.action]),
        ros_names(&dds, &[&args.image_topic]),
        if args.use_sim_time { format!(", on its clock from {started_at:.1} s") } else { String::new() }
    ));
    let mut ex = Executor::new(executor)?;
    for n in nodes {
        ex.add(n)?;
    }
    ex.add(Box::new(bridge))?;
    let records = std::rc::Rc::new(std::cell::RefCell::new(Vec::new()));
    {
        let records = std::rc::Rc::clone(&records);
        let view = view.as_ref();
        ex.observe(Box::new(move |r: &hri_bus::Record| {
            if let Some(v) = view {
                v.see(r);
            }
            if let hri_bus::msg::Message::Log(l) = &r.msg {
                print_log(r.t, l);
            }
            // The images stay out of the recording the report is made from.
            if !matches!(r.msg, hri_bus::msg::Message::Image(_)) {
                records.borrow_mut().push(r.clone());
            }
        }));
    }
    let summary = ex.run(Time::from_secs(args.max_seconds + 60.0), None).context("running the brain")?;
    drop(ex);
    if view.is_some() {
        // The page's last state (the verdict) goes out at most 0.2 s after it changed.
        std::thread::sleep(std::time::Duration::from_millis(400));
    }
    let recording = hri_bus::Recording { records: records.take(), stop: summary.stopped };
    let report = hri_runtime::mission::report_of(&world, &params, &recording);
    let took = report.seconds - started_at;
    match report.declared_point {
        Some(((x, y), e)) => say(format_args!(
            "hri robot: declared the {} at ({x:.2}, {y:.2}) after {took:.1} s ({} analyses); the world file puts it {e:.2} m from there: {}",
            params.planner.target,
            report.analyses,
            if report.found { "found" } else { "a wrong place" }
        )),
        None => say(format_args!("hri robot: no declaration after {took:.1} s: {}", report.reason)),
    }
    Ok(Verdict::of(&report))
}
