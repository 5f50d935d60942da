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

/// Arguments of `hri sim`.
#[derive(Args, Debug)]
pub struct SimArgs {
    /// Speak ROS 2 over DDS (the only way this command talks; required so that the choice is explicit).
    #[arg(long)]
    pub ros2: bool,
    #[command(flatten)]
    pub world: WorldArgs,
    /// The DDS domain (ROS 2's `ROS_DOMAIN_ID`).
    #[arg(long, default_value_t = 0)]
    pub domain: u16,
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

/// `hri sim --ros2`: runs the body until `--max-seconds` (or Ctrl-C).
pub fn sim(args: &SimArgs) -> Result<()> {
    if !args.ros2 {
        bail!("`hri sim` runs the simulated robot for a brain elsewhere, over ROS 2 only: add --ros2");
    }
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
    let dds = DdsParams { domain: args.domain, loopback_only: true };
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
        "hri sim: {} as a ROS 2 robot on domain {} (loopback): /map /tf /tf_static /odom /scan /{} /{} /clock, \
         action /{} (nav2_msgs/action/NavigateToPose); {} x real time, until {} s",
        args.world.world.as_ref().map_or("the office".into(), |p| p.display().to_string()),
        args.domain,
        body.image_topic,
        body.info_topic,
        body.action,
        args.realtime,
        args.max_seconds
    ));
    let summary = ex.run(Time::from_secs(args.max_seconds), None).context("running the simulated robot")?;
    say(format_args!("hri sim: stopped at {:.1} s", summary.end.secs()));
    Ok(())
}
