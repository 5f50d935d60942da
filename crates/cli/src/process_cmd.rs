//! `hri node`, `hri team` and `hri run --processes`: the robot's nodes in separate processes over DDS.
//! The processes, their bridges, their supervision and the DDS recorder are `hri_ros2::launch`; this
//! file parses, builds each process's command line, calls and prints.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::Args;
use clap::ValueEnum;
use hri_bus::msg::Message;
use hri_bus::{Executor, ExecutorParams, Record};
use hri_ros2::launch::{self, Fault};
use hri_runtime::mission::{MissionOutcome, mission_nodes};
use hri_runtime::nodes::Person;

use crate::run_cmd::{
    BusKind, RunArgs, STATUS_TO_STDERR, Verdict, WORLD_FLAGS_CHECKED, WorldArgs, load_world, params_for,
    print_json, print_log, say, with_hl_sensor, write_hl_sensor, write_report,
};

fn now_unix_ms() -> u64 {
    std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_millis() as u64)
}

/// Arguments of `hri node`.
#[derive(Args, Debug)]
pub struct NodeArgs {
    /// The node (`hri graph` lists them: sim, amcl, move_base, vs_planner, ...; `robot2/amcl` in a team).
    pub name: String,
    #[command(flatten)]
    pub world: WorldArgs,
    /// Where its messages go: a node in its own process talks to the others over ROS 2 (DDS), the only
    /// choice.
    #[arg(long, value_enum, default_value_t = BusKind::Ros2)]
    pub bus: BusKind,
    /// The DDS domain.
    #[arg(long, default_value_t = 0)]
    pub domain: u16,
    /// Speed of the clock against the wall clock.
    #[arg(long, default_value_t = 1.0)]
    pub realtime: f64,
    /// Virtual time 0 at this wall-clock instant (ms since the Unix epoch; default: now). Processes of one
    /// robot share it.
    #[arg(long)]
    pub epoch: Option<u64>,
    /// Give up after this many virtual seconds.
    #[arg(long, default_value_t = 900.0)]
    pub max_seconds: f64,
    /// Declare the target's cell when its probability reaches this.
    #[arg(long, default_value_t = 0.95)]
    pub declare_at: f64,
    /// The most "is it in room k?" questions the robot asks in a mission (0: none).
    #[arg(long, default_value_t = 3)]
    pub max_questions: usize,
    /// Drop this fraction of the outgoing `belief` messages (injected loss).
    #[arg(long)]
    pub loss: Option<f64>,
}

/// `hri node NAME --bus ros2`: one of the robot's nodes in this process, its topics on DDS.
pub fn node(args: &NodeArgs) -> Result<()> {
    if args.bus != BusKind::Ros2 {
        bail!("a node in its own process talks to the others over DDS: use --bus ros2 (the default)");
    }
    // `vision` and `planner` are short for the nodes `vs_vision` and `vs_planner` (also in a namespace).
    let name = match args.name.rsplit_once('/') {
        Some((ns, n)) if ["vision", "planner"].contains(&n) => format!("{ns}/vs_{n}"),
        None if ["vision", "planner"].contains(&args.name.as_str()) => format!("vs_{}", args.name),
        _ => args.name.clone(),
    };
    let world = load_world(&args.world)?;
    let mut params = params_for(&args.world, args.max_seconds, Some(args.realtime), &world);
    params.planner.declare_at = args.declare_at;
    params.planner.max_questions = args.max_questions;
    let mut params = with_hl_sensor(&args.world, params, &world)?;
    params.executor.epoch_unix_ms = Some(args.epoch.unwrap_or_else(now_unix_ms));
    params
        .check()
        .with_context(|| format!("--realtime, --declare-at, --max-seconds, {WORLD_FLAGS_CHECKED}"))?;
    let seed = args.world.seed;
    let nodes = mission_nodes(&world, &params, seed, Person::simulated(&world, seed ^ 0x9e0))?;
    let chosen = launch::select_nodes(nodes, &name)?;
    let session = launch::SessionParams {
        dds: hri_ros2::dds::DdsParams::loopback(args.domain),
        executor: params.executor.clone(),
        end: hri_bus::msg::Time::from_secs(args.max_seconds + 60.0),
    };
    let loss = args.loss.map(|p| launch::Loss::for_unit(p, seed, &name));
    let summary = launch::run_process(chosen, &session, loss, print_log)
        .with_context(|| format!("running `{name}` on DDS"))?;
    eprintln!(
        "{}: stopped at {:.1} s ({})",
        args.name,
        summary.end.secs(),
        summary.stopped.map_or("time limit".into(), |s| s.1)
    );
    Ok(())
}

/// `hri run --bus ros2 --processes`: a process per node on one clock; this one records DDS and reports.
pub(crate) fn run_processes(args: &RunArgs) -> Result<Verdict> {
    if args.bus != BusKind::Ros2 {
        bail!("--processes needs --bus ros2 (the nodes of separate processes talk over DDS)");
    }
    let world = load_world(&args.world)?;
    let params = params_for(&args.world, args.max_seconds, Some(1.0), &world);
    let names: Vec<String> = mission_nodes(&world, &params, args.world.seed, Person::simulated(&world, 0))?
        .iter()
        .map(|n| n.name().to_string())
        .collect();
    run_distributed(args, &names, None, &[])
}

fn node_command(
    exe: &Path,
    args: &RunArgs,
    unit: &str,
    epoch: u64,
    loss: Option<f64>,
    hl_sensor: Option<&Path>,
) -> std::process::Command {
    let mut cmd = std::process::Command::new(exe);
    cmd.args(["node", unit]);
    if let Some(w) = &args.world.world {
        cmd.arg("--world").arg(w);
    }
    cmd.args(["--seed", &args.world.seed.to_string(), "--robots", &args.world.robots.to_string()]);
    cmd.args(["--domain", &args.domain.to_string(), "--epoch", &epoch.to_string()]);
    cmd.args(["--realtime", &args.realtime.unwrap_or(1.0).to_string()]);
    cmd.args(["--max-seconds", &args.max_seconds.to_string(), "--declare-at", &args.declare_at.to_string()]);
    cmd.args(["--max-questions", &args.max_questions.to_string()]);
    if let Some(a) = args.world.analysis.to_possible_value() {
        cmd.args(["--analysis", a.get_name()]);
    }
    // The parent's measurement when it made one, else how to get the rates (the two exclude each other).
    match (hl_sensor, args.world.hl_sensor.to_possible_value()) {
        (Some(f), _) => {
            cmd.arg("--hl-sensor-file").arg(f);
        }
        (None, Some(s)) => {
            cmd.args(["--hl-sensor", s.get_name()]);
        }
        (None, None) => {}
    }
    if let Some(t) = &args.world.target {
        cmd.args(["--target", t]);
    }
    if let Some(r) = &args.world.told {
        cmd.args(["--told", r]);
    }
    cmd.args(["--target-moves-per-hour", &args.world.target_moves_per_hour.to_string()]);
    if let Some(p) = args.world.hl_policy.to_possible_value() {
        cmd.args(["--hl-policy", p.get_name()]);
    }
    if let Some(p) = args.world.teach.to_possible_value() {
        cmd.args(["--teach", p.get_name()]);
    }
    if let Some(p) = args.world.operators.to_possible_value() {
        cmd.args(["--operators", p.get_name()]);
    }
    if let Some(p) = args.world.rois.to_possible_value() {
        cmd.args(["--rois", p.get_name()]);
    }
    if let Some(p) = args.world.light_adaptation.to_possible_value() {
        cmd.args(["--light-adaptation", p.get_name()]);
    }
    cmd.args(["--light-threshold", &args.world.light_threshold.to_string()]);
    cmd.args(["--revise-at", &args.world.revise_at.to_string()]);
    if args.world.no_revisions {
        cmd.arg("--no-revisions");
    }
    cmd.args(["--object-revisions", &args.world.object_revisions.to_string()]);
    if args.world.no_watch {
        cmd.arg("--no-watch");
    }
    if args.world.which_room {
        cmd.arg("--which-room");
    }
    if let Some(p) = args.world.ask_by.to_possible_value() {
        cmd.args(["--ask-by", p.get_name()]);
    }
    if let Some(p) = loss {
        cmd.args(["--loss", &p.to_string()]);
    }
    cmd.stdout(std::process::Stdio::null());
    cmd
}

/// Runs `units` (node names, robot namespaces, `world`) each in its own `hri node` process on one clock,
/// with injected `loss` on the robots' beliefs and `faults`; this process records DDS and reports.
fn run_distributed(args: &RunArgs, units: &[String], loss: Option<f64>, faults: &[Fault]) -> Result<Verdict> {
    let world = load_world(&args.world)?;
    let speed = args.realtime.unwrap_or(1.0);
    let mut params = params_for(&args.world, args.max_seconds, Some(speed), &world);
    params.planner.declare_at = args.declare_at;
    params.planner.max_questions = args.max_questions;
    params
        .check()
        .with_context(|| format!("--declare-at, --max-seconds, --realtime, {WORLD_FLAGS_CHECKED}"))?;
    let seed = args.world.seed;
    // One HL sensor measurement, here, for every process (they read it from the report folder).
    let mut params = with_hl_sensor(&args.world, params, &world)?;
    let dir = args.out.clone().unwrap_or_else(|| PathBuf::from("results/run"));
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let hl_file = write_hl_sensor(&dir, &params)?;
    let nodes = mission_nodes(&world, &params, seed, Person::simulated(&world, 0))?;
    // Start in 4 s: time for every process to come up and discover the others.
    let epoch = now_unix_ms() + 4000;
    params.executor.epoch_unix_ms = Some(epoch);
    let exe = std::env::current_exe().context("finding the hri executable")?;
    let (one, hl) = (args.clone(), hl_file.clone());
    let command = move |unit: &str| {
        node_command(&exe, &one, unit, epoch, loss.filter(|_| unit.starts_with("robot")), hl.as_deref())
    };
    let launch_params = launch::LaunchParams { epoch_unix_ms: epoch, speed, faults: faults.to_vec() };
    let processes = launch::Launch::start(units, &launch_params, command, on_launch_event)
        .context("starting the `hri node` processes")?;
    let interfaces: Vec<hri_bus::Interface> = nodes.iter().map(|n| n.interface()).collect();
    let topics = launch::recorded_topics(&interfaces);
    say(format_args!(
        "{} node processes on DDS domain {} (loopback), clock at {speed}x from the start in 4 s; recording {} topics",
        units.len(),
        args.domain,
        topics.len()
    ));
    let session = launch::SessionParams {
        dds: hri_ros2::dds::DdsParams::loopback(args.domain),
        executor: params.executor.clone(),
        end: hri_bus::msg::Time::from_secs(args.max_seconds + 60.0),
    };
    // Streamed to run.mcap as the records arrive (and kept in memory too: the report reads every one).
    let mut recorder = crate::run_cmd::RunRecorder::start(&dir, args.record, &mut params)?;
    let recording = launch::record(&topics, &session, |r: &Record| {
        recorder.see(r);
        if let Message::Log(l) = &r.msg {
            print_log(r.t, l);
        }
    })
    .context("recording the run from DDS")?;
    // Every process stops on the verdict; give them a moment, then make sure.
    processes.stop(std::time::Duration::from_secs(10))?;

    let report = hri_runtime::mission::report_of(&world, &params, &recording);
    let mut graph_ex = Executor::new(ExecutorParams::default())?;
    for n in nodes {
        graph_ex.add(n)?;
    }
    let o = MissionOutcome { report, recording, graph: graph_ex.graph(), computing: Default::default() };
    let r = &o.report;
    let verdict = Verdict::of(r);
    say(format_args!(
        "\n{}: {:.0} virtual s, {:.1} m driven, {} questions, {} navigation goals (as recorded from DDS)",
        verdict.headline(r),
        r.seconds,
        r.distance_m,
        r.questions.len(),
        r.goals.len()
    ));
    let summary = write_report(&dir, args, &world, &params, &o)?;
    let recorded = recorder.finish(&o.recording)?;
    say(format_args!("report: {}/summary.json, {recorded} (recorded from DDS)", dir.display()));
    print_json(args, &summary)?;
    Ok(verdict)
}

/// Arguments of `hri team`.
#[derive(Args, Debug)]
pub struct TeamArgs {
    #[command(flatten)]
    pub run: RunArgs,
    /// Drop this fraction of each robot's outgoing belief messages.
    #[arg(long, default_value_t = 0.0)]
    pub loss: f64,
    /// Kill a robot's process at a virtual time: `robot2@40`.
    #[arg(long, value_name = "ROBOT@SECONDS")]
    pub kill: Option<String>,
    /// Start it again at a virtual time: `robot2@80` (it rejoins from its start pose, merging the team's
    /// evidence from the next belief messages).
    #[arg(long, value_name = "ROBOT@SECONDS")]
    pub restart: Option<String>,
}

fn robot_at(spec: &str, flag: &str, robots: usize) -> Result<(String, f64)> {
    let (robot, t) = spec
        .split_once('@')
        .with_context(|| format!("{flag} {spec}: expected ROBOT@SECONDS, e.g. robot2@40"))?;
    let t: f64 = t.parse().with_context(|| format!("{flag} {spec}: `{t}` is not a number of seconds"))?;
    let k: usize = robot.strip_prefix("robot").and_then(|k| k.parse().ok()).unwrap_or(0);
    if !(1..=robots).contains(&k) || t.is_nan() || t < 0.0 {
        bail!("{flag} {spec}: the team's robots are robot1..robot{robots}, at a time >= 0");
    }
    Ok((robot.to_string(), t))
}

/// What `hri run --processes` and `hri team` print of their processes' lives.
fn on_launch_event(e: &launch::LaunchEvent) {
    use launch::LaunchEvent as E;
    match e {
        E::ExitedEarly { unit, status } => {
            eprintln!("`hri node {unit}` exited early ({status}); see its error above");
        }
        E::AllFailed => {
            eprintln!("every node process failed; stopping");
            std::process::exit(1);
        }
        E::Killed { unit, at_s } => say(format_args!("[{at_s:>6.1} s] {:<11} killed ({unit})", "fault")),
        E::Restarted { unit, at_s } => {
            say(format_args!("[{at_s:>6.1} s] {:<11} restarted ({unit})", "fault"))
        }
        E::NotStopped { unit } => eprintln!("{unit} did not stop; killing it"),
        _ => {}
    }
}

/// `hri team`: a team of robot processes (each its sim body, amcl, move_base, planner, detector or vision)
/// and a world process (map server, the person), over DDS, with injected belief loss and process faults.
pub fn team(args: &TeamArgs) -> Result<Verdict> {
    STATUS_TO_STDERR.store(args.run.json, std::sync::atomic::Ordering::Relaxed);
    if args.run.seeds.is_some() {
        bail!(
            "--seeds: `hri team` runs one team; sweep with scripts/team-table, or `hri run --seeds` in process"
        );
    }
    let mut run = RunArgs { bus: BusKind::Ros2, processes: true, ..args.run.clone() };
    if run.realtime.is_none() {
        run.realtime = Some(1.0);
    }
    let n = run.world.robots;
    if n < 2 {
        bail!("--robots {n}: a team has at least 2 robots");
    }
    if !(0.0..1.0).contains(&args.loss) {
        bail!("--loss {}: a fraction in [0, 1)", args.loss);
    }
    let mut faults = Vec::new();
    if let Some(k) = &args.kill {
        let (unit, kill_at) = robot_at(k, "--kill", n)?;
        let restart_at = match &args.restart {
            Some(r) => {
                let (u, t) = robot_at(r, "--restart", n)?;
                if u != unit || t <= kill_at {
                    bail!("--restart {r}: restart the killed robot ({unit}), after {kill_at} s");
                }
                Some(t)
            }
            None => None,
        };
        faults.push(Fault { unit, kill_at, restart_at });
    } else if args.restart.is_some() {
        bail!("--restart needs --kill");
    }
    let units: Vec<String> =
        std::iter::once("world".to_string()).chain((1..=n).map(|k| format!("robot{k}"))).collect();
    say(format_args!(
        "team of {n} robots, belief loss {:.0}%{}",
        100.0 * args.loss,
        faults.first().map_or(String::new(), |f| format!(
            ", {} killed at {} s{}",
            f.unit,
            f.kill_at,
            f.restart_at.map_or(String::new(), |r| format!(" and restarted at {r} s"))
        ))
    ));
    run_distributed(&run, &units, Some(args.loss), &faults)
}
