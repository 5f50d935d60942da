//! `hri run`: the main job — the robot looks for an object in the simulated office; `hri graph` and
//! `hri replay` around it.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use hri_bus::msg::Message;
use hri_bus::{Executor, ExecutorParams, Record, Recording};
use hri_ros2::launch;
use hri_runtime::asking::AskBy;
use hri_runtime::decision::{HlPolicy, PersonRecord};
use hri_runtime::mission::{
    HlSensorSource, MissionOutcome, MissionParams, measure_hl_sensor, mission_nodes, run_mission_with,
};
use hri_runtime::nodes::Person;

use crate::learner::{self, LearnerKind};
use hri_runtime::perception::{LightAdaptationMethod, RoiSource, TeachMethod};
use hri_sim::World;

/// Who answers the robot's questions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum HumanKind {
    /// A simulated person (the world file's first person: reliability and answer delay).
    Simulated,
    /// You: questions appear in the terminal; answer y or n.
    Terminal,
    /// You, in the web view (`--serve`, started at 127.0.0.1:8080 if not given): the questions appear
    /// on the page with their answers as buttons, and `POST /api/answer` takes them from scripts.
    Web,
}

/// How a scene is analysed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Analysis {
    /// Rendered camera images: colour models learned from a view of the target; the IL policy chooses which
    /// target-coloured region to examine and the LL policy which operators (colour, size) to run on it.
    Vision,
    /// Rendered camera images, every target-coloured pixel taken as the target (no IL/LL).
    FlatVision,
    /// No images: the HL sensor model draws each analysis from the true target position.
    HlModel,
}

/// Where the planner's HL sensor rates come from (with camera images).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum HlSensor {
    /// Measured at start-up through the vision node on 300 rendered captures of the map (about 1.5 s), the
    /// hand-set rates as a prior.
    Measured,
    /// The hand-set rates (detection 0.9/0.8/0.6/0.4 by scene distance, false positives 0.03).
    HandSet,
}

/// Which scene policy chooses the next viewpoint.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum HlPolicyArg {
    /// The viewpoint of largest one-step expected information gain, discounted by travel.
    GreedyInfoGain,
    /// The belief convolved with a kernel learned at start-up from the SARSOP solution of a 5x5 region for
    /// the planner's sensor model (about 1.5 s), discounted by travel.
    Convolutional,
    /// The most probable reachable cell, travel ignored.
    MostLikely,
}

impl HlPolicyArg {
    fn policy(self) -> HlPolicy {
        match self {
            HlPolicyArg::GreedyInfoGain => HlPolicy::GreedyInfoGain,
            HlPolicyArg::Convolutional => HlPolicy::Convolutional,
            HlPolicyArg::MostLikely => HlPolicy::MostLikely,
        }
    }
}

/// How the person shows the robot the target before the search (with camera images).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum TeachArg {
    /// The person pushes it across the camera's view; the robot finds it by its motion (LK tracks
    /// clustered by velocity) and learns its colour from those pixels and its size from the image geometry.
    Motion,
    /// A view of it 1 m ahead labelled by the renderer, its size from the world file (the old way, for
    /// comparison).
    LabelledView,
}

impl TeachArg {
    fn method(self) -> TeachMethod {
        match self {
            TeachArg::Motion => TeachMethod::Motion,
            TeachArg::LabelledView => TeachMethod::LabelledView,
        }
    }
}

/// Which visual operators the LL chooses from (with camera images).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum OperatorsArg {
    /// `colour`, `size` and four components of the target's object models learned at teaching
    /// (`keypoints`, `keypoint_layout`, `colour_covariance`, `segments`).
    All,
    /// `colour` and `size` alone.
    ColourSize,
}

/// How the planner values a question.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum AskByArg {
    /// Expected information (nats) against a fixed cost.
    Information,
    /// Expected search seconds saved against the seconds an answer takes.
    Time,
}

impl AskByArg {
    /// The planner's setting.
    pub fn by(self) -> AskBy {
        match self {
            AskByArg::Information => AskBy::Information,
            AskByArg::Time => AskBy::Time,
        }
    }
}

/// How the IL's ROIs are made (with camera images).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum RoisArg {
    /// The target-coloured blobs grown into objects by the target's learned size.
    Objects,
    /// Each target-coloured blob alone.
    Blobs,
}

/// Where the nodes' messages go.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum BusKind {
    /// The in-process bus only.
    Inproc,
    /// The in-process bus, every bridged topic mirrored to ROS 2 over DDS (`rt/<topic>`, ROS 2 types and
    /// QoS; loopback only) and `navigation_goals` taken from DDS, as well as `goal_pose`
    /// (`geometry_msgs/PoseStamped` in the map frame, what RViz's "2D Goal Pose" sends), so a ROS 2 system
    /// sees the robot and can send it goals.
    Ros2,
}

/// How `hri run` keeps the run's messages in its report folder.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum RecordFormat {
    /// `run.mcap`, written as the run goes: the bridged topics as ROS 2 messages (what rosbag2 writes;
    /// Foxglove and `ros2 bag` open it), `/belief_grid`, and every bus message for `hri replay`.
    Mcap,
    /// `recording.jsonl`: every bus message as a JSON line (images in base64), written at the end.
    Jsonl,
    /// Both.
    Both,
    /// Neither: the report alone (for sweeps, where a recording per run would fill the disk).
    None,
}

/// The recording of one run into its report folder: `run.mcap` streamed as the messages come, and
/// `recording.jsonl` at the end when asked for.
pub(crate) struct RunRecorder {
    dir: PathBuf,
    format: RecordFormat,
    mcap: Option<hri_ros2::mcap_file::McapRecorder>,
    /// The first error while streaming: the run goes on, the recording is reported broken at the end.
    failed: Option<hri_ros2::Error>,
}

impl RunRecorder {
    /// Starts the recording in `dir`; with MCAP alone, the run keeps no pixels in memory.
    pub(crate) fn start(dir: &Path, format: RecordFormat, params: &mut MissionParams) -> Result<RunRecorder> {
        let mcap = match format {
            RecordFormat::Jsonl | RecordFormat::None => None,
            RecordFormat::Mcap | RecordFormat::Both => {
                let path = dir.join("run.mcap");
                let p = hri_ros2::mcap_file::McapParams { scene_block: Some(params.planner.scene_block) };
                Some(hri_ros2::mcap_file::McapRecorder::create(&path, p)?)
            }
        };
        params.recording_pixels = matches!(format, RecordFormat::Jsonl | RecordFormat::Both);
        Ok(RunRecorder { dir: dir.to_path_buf(), format, mcap, failed: None })
    }

    /// Records one publication.
    pub(crate) fn see(&mut self, r: &Record) {
        if self.failed.is_some() {
            return;
        }
        if let Some(m) = &mut self.mcap
            && let Err(e) = m.record(r)
        {
            self.failed = Some(e);
        }
    }

    /// Closes the recording (the stop, the summary; `recording.jsonl` if asked for); says what it wrote.
    pub(crate) fn finish(self, recording: &Recording) -> Result<String> {
        if let Some(e) = self.failed {
            return Err(anyhow::Error::new(e).context("recording the run to run.mcap"));
        }
        let mut said = Vec::new();
        if let Some(m) = self.mcap {
            let s = m.finish(recording.stop.as_ref())?;
            said.push(format!(
                "{} ({} messages, {} as ROS 2 messages, {:.1} MB; `hri replay {}` checks it)",
                s.path.display(),
                s.records,
                s.ros_messages,
                s.bytes as f64 / 1e6,
                s.path.display()
            ));
        }
        if matches!(self.format, RecordFormat::Jsonl | RecordFormat::Both) {
            let path = self.dir.join("recording.jsonl");
            recording.write(&path)?;
            said.push(format!("{} ({} messages)", path.display(), recording.records.len()));
        }
        if said.is_empty() {
            said.push(format!(
                "no recording ({} messages; --record mcap keeps them)",
                recording.records.len()
            ));
        }
        Ok(said.join(", "))
    }
}

/// Arguments shared by the commands that build the robot.
#[derive(Args, Debug, Clone)]
pub struct WorldArgs {
    /// The world file (YAML: map, rooms, doors, objects, people, lights); default: the built-in office
    /// (the repository's `worlds/office.yaml`, compiled in).
    #[arg(long, value_name = "FILE")]
    pub world: Option<PathBuf>,
    /// Seed of the world (where the objects go) and of every noise in the run.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// The class to look for (default: the world file's `target`).
    #[arg(long)]
    pub target: Option<String>,
    /// How scenes are analysed: `vision` (camera images, the IL/LL hierarchy over their regions),
    /// `flat-vision` (camera images, no IL/LL), `hl-model` (the HL sensor model, no images).
    #[arg(long, value_enum, default_value_t = Analysis::Vision)]
    pub analysis: Analysis,
    /// With camera images, where the planner's HL detection and false-positive rates come from:
    /// `measured` through the vision node at start-up, or `hand-set`.
    #[arg(long, value_enum, default_value_t = HlSensor::Measured)]
    pub hl_sensor: HlSensor,
    /// The HL sensor measurement to use instead of measuring (a `hl_sensor.json` that `hri run` writes):
    /// how the processes of a distributed run share the parent's one measurement.
    #[arg(long, value_name = "FILE", conflicts_with = "hl_sensor")]
    pub hl_sensor_file: Option<PathBuf>,
    /// What the person told the robot before the start: "it is in ROOM" (the prior puts most of the belief
    /// there).
    #[arg(long, value_name = "ROOM")]
    pub told: Option<String>,
    /// Robots in the team (1 to 8): each under its namespace (`robot2/scan`), sharing the map, the person and
    /// their evidence on `belief`; the first to declare ends the run.
    #[arg(long, default_value_t = 1)]
    pub robots: usize,
    /// The planner's motion model: how often per hour people are expected to carry the target elsewhere
    /// (0: it stays put). Searched rooms come back into play as time passes.
    #[arg(long, default_value_t = 0.0, value_name = "RATE")]
    pub target_moves_per_hour: f64,
    /// Also ask the person "which room is it in?" (a choice among every room, once a mission; in a team
    /// the first robot asks) where it is worth more (by `--ask-by`) than any "is it in room k?"; it counts as one of
    /// `--max-questions`. With `--ask-by time` the fastest way to ask measured (docs/RESULTS.md).
    #[arg(long)]
    pub which_room: bool,
    /// How the planner values a question to the person: by its expected `information` (nats, against a
    /// fixed cost), or by the search `time` it is expected to save against the seconds its answer takes
    /// (learned from the answers), from a model of the search over the rooms' masses and distances.
    #[arg(long, value_enum, default_value_t = AskByArg::Information)]
    pub ask_by: AskByArg,
    /// The planner's scene policy: which viewpoint to look from next.
    #[arg(long, value_enum, default_value_t = HlPolicyArg::GreedyInfoGain)]
    pub hl_policy: HlPolicyArg,
    /// With camera images, how the person shows the robot the target.
    #[arg(long, value_enum, default_value_t = TeachArg::Motion)]
    pub teach: TeachArg,
    /// With camera images, the LL's visual operators.
    #[arg(long, value_enum, default_value_t = OperatorsArg::All)]
    pub operators: OperatorsArg,
    /// With camera images, how the IL's ROIs are made: `objects` (the target-coloured blobs grown into
    /// the window the target's learned size would fill where each stands, so that a target broken into
    /// pieces by a lamp or its own bands of colour is one ROI) or `blobs` (each blob alone).
    #[arg(long, value_enum, default_value_t = RoisArg::Objects)]
    pub rois: RoisArg,
    /// With camera images, how the colour models are carried to a new light: per-channel gains, then
    /// region matching as soon as an image shows the target (`matching`), or the gains alone.
    #[arg(long, value_enum, default_value_t = LightArg::Matching)]
    pub light_adaptation: LightArg,
    /// With camera images, the least threshold of each known light: an image whose walls and ceiling are
    /// further than that from every known light (symmetric KL of chromaticity histograms) shows a new light.
    /// Views under one light differ by less, a change of light by more.
    #[arg(long, default_value_t = hri_runtime::perception::VisionParams::default().light_threshold_floor, value_name = "D")]
    pub light_threshold: f64,
    /// With camera images, the probability at or above which a recognition of the whole target revises
    /// its colour models during the run (the bootstrap step; in (0.5, 1]).
    #[arg(long, default_value_t = 0.95, value_name = "P")]
    pub revise_at: f64,
    /// With camera images, never revise the target's models from its recognitions during the run (region
    /// matching under a new light still does, unless `--light-adaptation gains`).
    #[arg(long)]
    pub no_revisions: bool,
    /// With camera images, how many times a run a recognition of the whole target (at `--revise-at`, once
    /// per capture) also revises its layered object models (its box against windows elsewhere in the
    /// image); 0: the colour models only.
    #[arg(long, default_value_t = 0, value_name = "N")]
    pub object_revisions: usize,
    /// With camera images, never watch what no colour model explains (so never learn a new object by its
    /// motion during the run, nor ask the person what it is).
    #[arg(long)]
    pub no_watch: bool,
}

/// How the colour models are carried to a new light.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum LightArg {
    /// Per-channel gains from the walls and floor, then region matching on the first image of the target.
    Matching,
    /// The per-channel gains alone.
    Gains,
}

/// The flags of [`WorldArgs`] whose values `MissionParams::check` checks: every command's error context
/// names them, after the command's own.
pub(crate) const WORLD_FLAGS_CHECKED: &str =
    "--robots, --target-moves-per-hour, --revise-at, --light-threshold";

/// Arguments of `hri run`.
#[derive(Args, Debug, Clone)]
pub struct RunArgs {
    #[command(flatten)]
    pub world: WorldArgs,
    /// Give up after this many virtual seconds.
    #[arg(long, default_value_t = 900.0)]
    pub max_seconds: f64,
    /// Who answers the robot's questions.
    #[arg(long, value_enum, default_value_t = HumanKind::Simulated)]
    pub human: HumanKind,
    /// Pace the run by the wall clock (optionally faster: `--realtime 4` runs four virtual seconds per second).
    #[arg(long, num_args = 0..=1, default_missing_value = "1")]
    pub realtime: Option<f64>,
    /// Serve the live web view of the run at this address (default 127.0.0.1:8080; port 0: any free one):
    /// the map with the belief, the robots, the camera, the events and the questions.
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = "127.0.0.1:8080", conflicts_with = "processes")]
    pub serve: Option<String>,
    /// Where the messages go.
    #[arg(long, value_enum, default_value_t = BusKind::Inproc)]
    pub bus: BusKind,
    /// The DDS domain with `--bus ros2` (ROS 2's ROS_DOMAIN_ID).
    #[arg(long, default_value_t = 0)]
    pub domain: u16,
    /// With `--bus ros2`: every node in its own process (`hri node`), one clock for all (real time, at
    /// `--realtime`'s speed, default 1), this process recording what crosses DDS.
    #[arg(long)]
    pub processes: bool,
    /// Declare the target's cell when its probability reaches this.
    #[arg(long, default_value_t = 0.95)]
    pub declare_at: f64,
    /// Output folder (default results/run; with `--seeds`, a `seed-K` folder per run inside it).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// How the report folder keeps the run's messages: `run.mcap` (ROS 2 bag format, streamed as the run
    /// goes), `recording.jsonl`, both, or none. `hri replay` reads either file.
    #[arg(long, value_enum, default_value_t = RecordFormat::Mcap)]
    pub record: RecordFormat,
    /// Print the summary (what `summary.json` holds; with `--seeds`, the sweep's table) as one JSON object
    /// on stdout and nothing else there: the event and status lines go to stderr.
    #[arg(long)]
    pub json: bool,
    /// Run once per seed (`1-12`, `1,4,7` or both) and print the sweep's table: found, declared cell, median
    /// and mean of the virtual seconds each run took (to its declaration, or to the time limit) and their
    /// range over the runs that found the target. One line per run, no event lines. The exit status is the
    /// worst run's: 4 if any declared a wrong place, else 3 if any did not find the target, else 0.
    #[arg(long, value_name = "LIST", conflicts_with_all = ["processes", "human", "bus", "realtime", "seed", "serve"])]
    pub seeds: Option<String>,
    /// The person's record (JSON): read at the start when the file exists, so the planner begins from the
    /// reliability earlier runs learned; written at the end with this run's settled answers added. With
    /// `--seeds`, the runs learn one after the other, like a working week of missions.
    #[arg(long, value_name = "FILE", conflicts_with = "processes")]
    pub person: Option<PathBuf>,
    /// Which search learner chooses the room to examine next: `none` (the scene policy alone), `arl` (the
    /// search's reward merged with the person's yes/no judgements of the moves it says aloud), or one of
    /// the baselines. With `--seeds`, the runs learn one after the other.
    #[arg(long, value_enum, default_value_t = LearnerKind::None, conflicts_with = "processes")]
    pub learner: LearnerKind,
    /// The most "is it in room k?" questions the robot asks in a mission (0: none).
    #[arg(long, default_value_t = 3)]
    pub max_questions: usize,
    /// The learner's policy file (JSON): read at the start when it exists, so the robot begins from what
    /// earlier missions taught it; written at the end.
    #[arg(long, value_name = "FILE", conflicts_with = "processes")]
    pub policy: Option<PathBuf>,
}

/// How a run ended, and the exit status `hri run` gives it: 0 found, 3 not found (time limit or gave up),
/// 4 a place declared more than `FOUND_RADIUS_M` from the target (`summary.json`'s `correct` says whether it
/// was still the target's scene cell). (1 is an error, 2 a bad command line.) A sweep's status is its worst
/// run's, in the order of the variants: found, then not found, then a wrong place.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Verdict {
    /// The declared point is within `FOUND_RADIUS_M` of the target.
    Found,
    /// No declaration: the time limit, or the robot gave up.
    NotFound,
    /// A place was declared, farther than `FOUND_RADIUS_M` from the target.
    WrongPlace,
}

impl Verdict {
    /// The verdict on a mission's report.
    pub fn of(r: &hri_runtime::mission::MissionReport) -> Verdict {
        match (r.found, r.declared.is_some()) {
            (true, _) => Verdict::Found,
            (false, true) => Verdict::WrongPlace,
            (false, false) => Verdict::NotFound,
        }
    }

    /// The process exit status.
    pub fn exit_code(self) -> i32 {
        match self {
            Verdict::Found => 0,
            Verdict::NotFound => 3,
            Verdict::WrongPlace => 4,
        }
    }

    /// The run's headline: `FOUND (declared 0.12 m from the target, its cell)`, ...
    pub(crate) fn headline(self, r: &hri_runtime::mission::MissionReport) -> String {
        let error = r
            .declared_point
            .map_or("declared".to_string(), |(_, e)| format!("declared {e:.2} m from the target"));
        match self {
            Verdict::Found => format!(
                "FOUND ({error}, {} cell)",
                if r.correct == Some(true) { "its" } else { "a neighbouring" }
            ),
            Verdict::WrongPlace => format!(
                "WRONG PLACE DECLARED ({error}, {})",
                if r.correct == Some(true) { "in its scene cell" } else { "another cell" }
            ),
            Verdict::NotFound => format!("NOT FOUND ({})", r.reason),
        }
    }
}

/// With `--json`, stdout holds the summary object only: the status and event lines go to stderr.
pub(crate) static STATUS_TO_STDERR: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

pub(crate) fn load_world(args: &WorldArgs) -> Result<World> {
    let mut world = match &args.world {
        Some(path) => World::read(path, args.seed).with_context(|| {
            format!("loading the world {} (--world; leave it out for the built-in office)", path.display())
        })?,
        None => World::office(args.seed).context("building the built-in office")?,
    };
    if let Some(t) = &args.target {
        world.set_target(t).with_context(|| format!("--target {t}"))?;
    }
    Ok(world)
}

/// The world file's path, or "the built-in office".
pub(crate) fn world_name(args: &WorldArgs) -> String {
    args.world.as_ref().map_or_else(|| "the built-in office".to_string(), |p| p.display().to_string())
}

pub(crate) fn params_for(
    args: &WorldArgs,
    max_seconds: f64,
    realtime: Option<f64>,
    world: &World,
) -> MissionParams {
    let mut p = MissionParams { vision: args.analysis != Analysis::HlModel, ..MissionParams::default() };
    p.vision_params.hierarchy.enabled = args.analysis == Analysis::Vision;
    if args.hl_sensor == HlSensor::HandSet {
        p.hl_sensor = HlSensorSource::HandSet;
    }
    p.planner.max_seconds = max_seconds;
    p.planner.target = world.target_object().class.clone();
    p.planner.told_room = args.told.clone();
    p.planner.target_moves_per_hour = args.target_moves_per_hour;
    p.planner.hl_policy = args.hl_policy.policy();
    p.planner.which_room = args.which_room;
    p.planner.ask.by = args.ask_by.by();
    p.teach.method = args.teach.method();
    p.object_models = args.operators == OperatorsArg::All;
    p.vision_params.hierarchy.rois = match args.rois {
        RoisArg::Objects => RoiSource::Objects,
        RoisArg::Blobs => RoiSource::Blobs,
    };
    p.vision_params.light_adaptation = match args.light_adaptation {
        LightArg::Matching => LightAdaptationMethod::Matching,
        LightArg::Gains => LightAdaptationMethod::Gains,
    };
    p.vision_params.light_threshold_floor = args.light_threshold;
    p.vision_params.revision.threshold = args.revise_at;
    p.vision_params.revision.enabled = !args.no_revisions;
    p.vision_params.revision.max_object_revisions = args.object_revisions;
    p.vision_params.watch.enabled = !args.no_watch;
    p.robots = args.robots;
    p.executor = ExecutorParams { realtime, ..ExecutorParams::default() };
    p
}

/// `params` with the HL sensor measured now (or read from `--hl-sensor-file`), so that every
/// `mission_nodes` of this process uses one measurement; says how long measuring took.
pub(crate) fn with_hl_sensor(
    args: &WorldArgs,
    mut params: MissionParams,
    world: &World,
) -> Result<MissionParams> {
    if let Some(file) = &args.hl_sensor_file {
        let text = std::fs::read_to_string(file)
            .with_context(|| format!("reading the HL sensor measurement {}", file.display()))?;
        let cal = serde_json::from_str(&text).with_context(|| {
            format!(
                "{}: not an HL sensor measurement (write one with `hri run`: hl_sensor.json)",
                file.display()
            )
        })?;
        params.hl_sensor = HlSensorSource::Measured(cal);
        return Ok(params);
    }
    if !matches!(params.hl_sensor, HlSensorSource::Measure(_)) || !params.vision {
        return Ok(params);
    }
    let start = std::time::Instant::now();
    if let Some(cal) = measure_hl_sensor(world, &params, args.seed).context("measuring the HL sensor")? {
        say(format_args!(
            "HL sensor measured through the vision node on {} rendered captures in {:.1} s (the rates: vs_vision's first line; --hl-sensor hand-set skips this)",
            cal.captures,
            start.elapsed().as_secs_f64()
        ));
        params.hl_sensor = HlSensorSource::Measured(cal);
    }
    Ok(params)
}

/// Writes the measurement in `params` (if any) to `dir/hl_sensor.json`; says where.
pub(crate) fn write_hl_sensor(dir: &Path, params: &MissionParams) -> Result<Option<PathBuf>> {
    let HlSensorSource::Measured(cal) = &params.hl_sensor else { return Ok(None) };
    let path = dir.join("hl_sensor.json");
    std::fs::write(&path, serde_json::to_string_pretty(cal)?)
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(Some(path))
}

pub fn run(args: &RunArgs) -> Result<Verdict> {
    STATUS_TO_STDERR.store(args.json, std::sync::atomic::Ordering::Relaxed);
    if let Some(list) = &args.seeds {
        return run_seeds(args, &parse_seeds(list)?);
    }
    if args.processes {
        return crate::process_cmd::run_processes(args);
    }
    let (world, params) = mission_params(args)?;
    let target_room = world.target_room(0.0).unwrap_or("?").to_string();
    say(format_args!(
        "world {} (seed {}): looking for the {} (it is in {target_room}); {} doors scheduled; {}",
        world_name(&args.world),
        args.world.seed,
        params.planner.target,
        world.doors.len(),
        match args.human {
            HumanKind::Simulated =>
                world.people.first().map_or("a simulated person answers".to_string(), |p| {
                    format!("{} (right {:.0}% of the time) answers", p.name, 100.0 * p.reliability)
                }),
            HumanKind::Terminal => "you answer, in this terminal".to_string(),
            HumanKind::Web => "you answer, in the web view".to_string(),
        }
    ));
    let dir = args.out.clone().unwrap_or_else(|| PathBuf::from("results/run"));
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let desk: Option<hri_runtime::nodes::SharedDesk> = (args.human == HumanKind::Web).then(Default::default);
    let view = crate::web::WebView::for_run(args.serve.as_deref(), desk.as_ref(), &world.map, "")?;
    // A person at the page shows the robot the target there, before the HL sensor is measured through
    // what the robot learned.
    let mut params = params;
    let shown = match (&desk, &view) {
        (Some(desk), Some(view)) if params.vision && params.teach.method == TeachMethod::Motion => {
            crate::showing::shown_on_the_page(&world, &mut params, args.world.seed, desk, view)?
        }
        _ => Vec::new(),
    };
    let mut params = with_hl_sensor(&args.world, params, &world)?;
    params.learner = learner::load(args.learner, args.policy.as_deref(), &world)?;
    params.check().context("--learner with --robots")?;
    write_hl_sensor(&dir, &params)?;
    let person = person_of(args.human, &world, args.world.seed, desk.as_ref(), args.json);
    let mut recorder = RunRecorder::start(&dir, args.record, &mut params)?;
    let t0 = std::time::Instant::now();
    let mut print = |r: &Record| {
        recorder.see(r);
        if let Some(v) = &view {
            v.see(r);
        }
        if let Message::Log(l) = &r.msg {
            print_log(r.t, l);
        }
    };
    let mut extra: Vec<Box<dyn hri_bus::Node>> = Vec::new();
    if args.bus == BusKind::Ros2 {
        let b = ros2_bridge(&world, &params, args.world.seed, args.domain)?;
        say(format_args!(
            "ROS 2 over DDS (domain {}, loopback): {} topics published as rt/<topic> (and, for RViz, the HL belief on belief_grid and the detections on detection_markers), {} taken from DDS (and goal_pose: geometry_msgs/PoseStamped goals, as RViz sends)",
            args.domain,
            b.topics.outgoing.len(),
            b.topics.incoming.join(", ")
        ));
        extra.push(Box::new(b.bridge));
    }
    let outcome = run_mission_with(&world, &params, args.world.seed, person, extra, &mut print)?;
    if view.is_some() {
        // The page's last state (the verdict) goes out at most 0.2 s after it changed.
        std::thread::sleep(std::time::Duration::from_millis(400));
    }
    // The report first: a closed pipe (`| head`) must not lose it.
    let mut summary = write_report(&dir, args, &world, &params, &outcome)?;
    if args.human != HumanKind::Simulated {
        // Who answered (`hri replay` cannot re-simulate a real person), and their showings of the target
        // before the run.
        summary["human"] =
            serde_json::to_value(args.human.to_possible_value().map(|v| v.get_name().to_string()))?;
        if !shown.is_empty() {
            summary["teaching"]["shown"] = serde_json::to_value(&shown)?;
        }
        let path = dir.join("summary.json");
        std::fs::write(&path, serde_json::to_string_pretty(&summary)?)
            .with_context(|| format!("writing {}", path.display()))?;
    }
    let recorded = recorder.finish(&outcome.recording)?;
    if let Some(l) = &params.learner {
        say(format_args!("{}", learner::save(l, args.policy.as_deref())?));
    }
    if let Some(file) = &args.person {
        let after = write_person(file, &params, &outcome)?;
        say(format_args!(
            "the person's record {}: reliability {:.3} after {} missions",
            file.display(),
            after.reliability(),
            after.missions
        ));
    }
    let r = &outcome.report;
    let verdict = Verdict::of(r);
    say(format_args!(
        "\n{}: {:.0} virtual s ({:.1} s of computing), {:.1} m driven, {} scene analyses, {} questions, {} navigation goals ({} arrived), largest localisation error {:.2} m",
        verdict.headline(r),
        r.seconds,
        t0.elapsed().as_secs_f64(),
        r.distance_m,
        r.analyses,
        r.questions.len(),
        r.goals.len(),
        r.goals.iter().filter(|g| **g == hri_nav::MoveResult::Arrived).count(),
        r.max_localisation_error_m
    ));
    if params.vision {
        say(format_args!("computing: {}", outcome.computing.summary()));
    }
    say(format_args!(
        "report: {0}/summary.json, {0}/map.png, {0}/events.jsonl, {0}/graph.svg, {recorded}",
        dir.display()
    ));
    print_json(args, &summary)?;
    Ok(verdict)
}

/// Who answers a run's questions: the world's simulated person (seeded from `seed`), you at this terminal
/// (asked on stderr when stdout holds `--json`'s object), or you at the web page of `desk`.
pub(crate) fn person_of(
    kind: HumanKind,
    world: &World,
    seed: u64,
    desk: Option<&hri_runtime::nodes::SharedDesk>,
    json: bool,
) -> Person {
    match kind {
        HumanKind::Simulated => Person::simulated(world, seed ^ 0x9e0),
        HumanKind::Terminal => Person::Terminal {
            input: Box::new(std::io::BufReader::new(std::io::stdin())),
            output: if json { Box::new(std::io::stderr()) } else { Box::new(std::io::stdout()) },
        },
        HumanKind::Web => Person::Remote { desk: desk.cloned().unwrap_or_default() },
    }
}

/// The world and the checked mission parameters of an in-process run, the HL sensor measured (or read)
/// as the run would.
fn mission_setup(args: &RunArgs) -> Result<(World, MissionParams)> {
    let (world, params) = mission_params(args)?;
    let params = with_hl_sensor(&args.world, params, &world)?;
    Ok((world, params))
}

/// [`mission_setup`] before the HL sensor is measured.
fn mission_params(args: &RunArgs) -> Result<(World, MissionParams)> {
    let world = load_world(&args.world)?;
    // A person at a web page answers in wall-clock time: the run is paced by the wall clock.
    let realtime = args.realtime.or((args.human == HumanKind::Web).then_some(1.0));
    let mut params = params_for(&args.world, args.max_seconds, realtime, &world);
    params.planner.declare_at = args.declare_at;
    params.planner.max_questions = args.max_questions;
    if let Some(file) = &args.person {
        params.planner.person_record = read_person(file)?;
    }
    params
        .check()
        .with_context(|| format!("--declare-at, --max-seconds, --person, {WORLD_FLAGS_CHECKED}"))?;
    Ok((world, params))
}

/// The person's record in `file`, if it exists.
fn read_person(file: &Path) -> Result<Option<PersonRecord>> {
    if !file.exists() {
        return Ok(None);
    }
    let text = std::fs::read_to_string(file).with_context(|| format!("reading {}", file.display()))?;
    let record: PersonRecord = serde_json::from_str(&text).with_context(|| {
        format!(
            "{}: not a person record (`hri run --person FILE` writes one; delete it to start afresh)",
            file.display()
        )
    })?;
    Ok(Some(record))
}

/// Writes the person's record after a run with `params` that ended with `outcome`; says where and what.
fn write_person(file: &Path, params: &MissionParams, outcome: &MissionOutcome) -> Result<PersonRecord> {
    let p = &params.planner;
    let before = p.person_record.unwrap_or_else(|| PersonRecord::new(p.person_prior, 10.0));
    let settled = outcome.report.person.map_or((0, 0), |r| (r.right, r.wrong));
    let after = before.after(settled.0, settled.1);
    let mut value = serde_json::to_value(after)?;
    value["reliability"] = serde_json::json!(after.reliability());
    std::fs::write(file, serde_json::to_string_pretty(&value)? + "\n")
        .with_context(|| format!("writing the person's record {}", file.display()))?;
    Ok(after)
}

/// With `--json`, the one object on stdout.
pub(crate) fn print_json(args: &RunArgs, value: &serde_json::Value) -> Result<()> {
    if args.json {
        let mut out = std::io::stdout().lock();
        serde_json::to_writer(&mut out, value)?;
        let _ = writeln!(out);
    }
    Ok(())
}

/// The median (NaN for none).
fn median(xs: &[f64]) -> f64 {
    let mut v = xs.to_vec();
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => v[n / 2],
        n => (v[n / 2 - 1] + v[n / 2]) / 2.0,
    }
}

/// `1-12`, `1,4,7`, `1-3,9`: the seeds of a sweep, in order, each once.
fn parse_seeds(list: &str) -> Result<Vec<u64>> {
    let mut seeds: Vec<u64> = Vec::new();
    for part in list.split(',').map(str::trim) {
        let bad = || anyhow::anyhow!("--seeds {list}: `{part}` is not a seed or a range such as 1-12");
        let (a, b) = match part.split_once('-') {
            Some((a, b)) => (a.trim().parse().map_err(|_| bad())?, b.trim().parse().map_err(|_| bad())?),
            None => {
                let k: u64 = part.parse().map_err(|_| bad())?;
                (k, k)
            }
        };
        if a > b || b - a >= 10_000 {
            bail!("--seeds {list}: `{part}` must run upwards, at most 10000 seeds");
        }
        for k in a..=b {
            if !seeds.contains(&k) {
                seeds.push(k);
            }
        }
    }
    Ok(seeds)
}

/// `hri run --seeds LIST`: the mission once per seed (reports in `OUT/seed-K`), a line per run, then the
/// sweep's table row: how many found the target and declared its cell, and the virtual seconds to the
/// declaration (median, mean, and the range over the runs that found it).
fn run_seeds(args: &RunArgs, seeds: &[u64]) -> Result<Verdict> {
    let base = args.out.clone().unwrap_or_else(|| PathBuf::from("results/run"));
    let mut rows: Vec<serde_json::Value> = Vec::new();
    let (mut found, mut cell, mut secs, mut found_secs) = (0, 0, Vec::new(), Vec::new());
    let mut worst = Verdict::Found;
    let t0 = std::time::Instant::now();
    // One learner for the whole sweep: the runs learn one after the other.
    let mut shared = None;
    for &seed in seeds {
        let mut one = args.clone();
        one.seeds = None;
        one.world.seed = seed;
        let (world, mut params) = mission_setup(&one)?;
        if shared.is_none() {
            shared = learner::load(args.learner, args.policy.as_deref(), &world)?;
        }
        params.learner = shared.clone();
        params.check().context("--learner with --robots")?;
        let dir = base.join(format!("seed-{seed}"));
        std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        one.out = Some(dir.clone());
        write_hl_sensor(&dir, &params)?;
        let person = Person::simulated(&world, seed ^ 0x9e0);
        let mut recorder = RunRecorder::start(&dir, args.record, &mut params)?;
        let outcome =
            run_mission_with(&world, &params, seed, person, Vec::new(), &mut |r: &Record| recorder.see(r))?;
        let summary = write_report(&dir, &one, &world, &params, &outcome)?;
        recorder.finish(&outcome.recording)?;
        if let Some(file) = &args.person {
            write_person(file, &params, &outcome)?;
        }
        if let Some(l) = &shared {
            // Saved after every run: a sweep cut short keeps what it learned.
            learner::save(l, args.policy.as_deref())?;
        }
        let r = &outcome.report;
        let verdict = Verdict::of(r);
        worst = worst.max(verdict);
        found += usize::from(r.found);
        cell += usize::from(r.correct == Some(true));
        secs.push(r.seconds);
        if r.found {
            found_secs.push(r.seconds);
        }
        say(format_args!(
            "seed {seed:>3}: {} at {:.1} virtual s, {:.1} m driven, {} question{} ({})",
            verdict.headline(r),
            r.seconds,
            r.distance_m,
            r.questions.len(),
            if r.questions.len() == 1 { "" } else { "s" },
            dir.display()
        ));
        rows.push(summary);
    }
    let (median, mean) = (median(&secs), secs.iter().sum::<f64>() / secs.len().max(1) as f64);
    let range = found_secs
        .iter()
        .cloned()
        .fold(None, |acc: Option<(f64, f64)>, x| Some(acc.map_or((x, x), |(lo, hi)| (lo.min(x), hi.max(x)))));
    let n = seeds.len();
    let analysis =
        args.world.analysis.to_possible_value().map(|v| v.get_name().to_string()).unwrap_or_default();
    let hl = if args.world.analysis == Analysis::HlModel {
        "(its own)".to_string()
    } else {
        args.world.hl_sensor.to_possible_value().map(|v| v.get_name().to_string()).unwrap_or_default()
    };
    say(format_args!(
        "\n{n} runs in {:.0} s of computing (reports in {}/seed-K)",
        t0.elapsed().as_secs_f64(),
        base.display()
    ));
    if let Some(l) = &shared {
        // Saved after the last run already.
        let saved = args.policy.as_deref().map(|p| format!("; saved to {}", p.display())).unwrap_or_default();
        say(format_args!("{}{saved}", learner::describe(l)));
    }
    if let Some(record) = args.person.as_deref().map(read_person).transpose()?.flatten() {
        say(format_args!(
            "the person's record {}: reliability {:.3} after {} missions",
            args.person.as_deref().unwrap_or(Path::new("")).display(),
            record.reliability(),
            record.missions
        ));
    }
    let policy = args.world.hl_policy.policy().name();
    let teach = match args.world.teach.to_possible_value() {
        Some(v) if args.world.analysis != Analysis::HlModel => v.get_name().to_string(),
        _ => "-".to_string(),
    };
    let operators = match args.world.operators.to_possible_value() {
        Some(v) if args.world.analysis == Analysis::Vision => v.get_name().to_string(),
        _ => "-".to_string(),
    };
    let rois = match args.world.rois.to_possible_value() {
        Some(v) if args.world.analysis == Analysis::Vision => v.get_name().to_string(),
        _ => "-".to_string(),
    };
    let light = match args.world.light_adaptation.to_possible_value() {
        Some(v) if args.world.analysis != Analysis::HlModel => v.get_name().to_string(),
        _ => "-".to_string(),
    };
    let revise = if args.world.analysis != Analysis::Vision || args.world.no_revisions {
        "-".to_string()
    } else {
        format!("{}", args.world.revise_at)
    };
    let count = |how: &str| -> usize {
        rows.iter()
            .filter_map(|r| r["models_revised"]["revisions"].as_array())
            .flatten()
            .filter(|v| v["how"] == how)
            .count()
    };
    let revisions = if args.world.analysis == Analysis::HlModel {
        "-".to_string()
    } else {
        format!("{} / {} / {}", count("recognition"), count("matching"), count("object models"))
    };
    // What it watched, what of it moved (learned by motion) and what of that the person named rightly.
    let things: Vec<&serde_json::Value> =
        rows.iter().filter_map(|r| r["candidates"].as_array()).flatten().collect();
    let watched = if args.world.analysis != Analysis::Vision || args.world.no_watch {
        "-".to_string()
    } else {
        let moved = things.iter().filter(|c| c["moved"] == true).count();
        let named = things
            .iter()
            .filter(|c| c["moved"] == true && !c["name"].is_null() && c["name"] == c["truth"])
            .count();
        format!("{} / {moved} / {named}", things.len())
    };
    let ious: Vec<f64> = rows.iter().filter_map(|r| r["teaching"]["mask_iou"].as_f64()).collect();
    let iou = if ious.is_empty() {
        "-".to_string()
    } else {
        format!("{:.2}", ious.iter().sum::<f64>() / ious.len() as f64)
    };
    say(format_args!(
        "| `--analysis` | HL sensor | `--hl-policy` | `--teach` | `--operators` | `--rois` | `--light-adaptation` | `--revise-at` | revisions: recognition / matching / object models | new things: watched / moved / named | mask IoU | robots | found | cell | median s | mean s | range, found runs |"
    ));
    say(format_args!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"));
    say(format_args!(
        "| `{analysis}` | {hl} | `{policy}` | `{teach}` | `{operators}` | `{rois}` | `{light}` | {revise} | {revisions} | {watched} | {iou} | {} | {found}/{n} | {cell}/{n} | {median:.1} | {mean:.1} | {} |",
        args.world.robots,
        range.map_or("-".to_string(), |(lo, hi)| format!("{lo:.0}–{hi:.0}"))
    ));
    print_json(
        args,
        &serde_json::json!({
            "seeds": seeds, "analysis": analysis, "hl_sensor": hl, "hl_policy": policy, "teach": teach, "operators": operators, "rois": rois,
            "light_adaptation": light, "revise_at": revise, "revisions_by_recognition": count("recognition"),
            "revisions_by_matching": count("matching"), "revisions_of_object_models": count("object models"),
            "new_things": watched,
            "mean_mask_iou": ious.iter().sum::<f64>() / ious.len().max(1) as f64,
            "robots": args.world.robots, "runs": n,
            "found": found, "correct_cell": cell, "median_s": median, "mean_s": mean,
            "found_range_s": range.map(|(lo, hi)| [lo, hi]), "world": world_name(&args.world), "summaries": rows,
        }),
    )?;
    Ok(worst)
}

/// The bridge for `--bus ros2`: every bridged topic the robot's nodes publish goes out; `navigation_goals`
/// (each robot's) comes in.
fn ros2_bridge(world: &World, params: &MissionParams, seed: u64, domain: u16) -> Result<launch::Bridged> {
    let nodes = mission_nodes(world, params, seed, Person::simulated(world, 0))?;
    let dds = hri_ros2::dds::DdsParams::loopback(domain);
    let mut b = launch::robot_bridge(&dds, &nodes).context("starting the ROS 2 bridge")?;
    b.bridge = b.bridge.with_displays(params.planner.scene_block)?;
    Ok(b)
}

/// Writes the report folder; returns the summary (`summary.json`'s object).
pub(crate) fn write_report(
    dir: &Path,
    args: &RunArgs,
    world: &World,
    params: &MissionParams,
    o: &MissionOutcome,
) -> Result<serde_json::Value> {
    let name = world_name(&args.world);
    hri_runtime::report::write_report(dir, &name, args.world.seed, world, params, o)
        .with_context(|| format!("writing the report in {}", dir.display()))
}

/// Output formats of `hri graph`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum GraphFormat {
    /// Nodes with their topics, topics with their kinds, QoS, publishers and subscribers.
    Text,
    /// Graphviz DOT.
    Dot,
    /// A self-contained SVG drawing.
    Svg,
}

/// Arguments of `hri graph`.
#[derive(Args, Debug)]
pub struct GraphArgs {
    #[command(flatten)]
    pub world: WorldArgs,
    /// Output format.
    #[arg(long, value_enum, default_value_t = GraphFormat::Text)]
    pub format: GraphFormat,
    /// Write to this file instead of the terminal.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

pub fn graph(args: &GraphArgs) -> Result<()> {
    let world = load_world(&args.world)?;
    let mut params = params_for(&args.world, 900.0, None, &world);
    // The nodes and topics do not depend on the HL sensor's rates: the graph skips measuring them (300
    // rendered captures, most of the start-up).
    params.hl_sensor = HlSensorSource::HandSet;
    let mut ex = Executor::new(params.executor.clone())?;
    for n in mission_nodes(&world, &params, args.world.seed, Person::simulated(&world, 0))? {
        ex.add(n)?;
    }
    let g = ex.graph();
    let text = match args.format {
        GraphFormat::Text => g.to_text(),
        GraphFormat::Dot => g.to_dot(),
        GraphFormat::Svg => g.to_svg(),
    };
    match &args.out {
        Some(p) => {
            std::fs::write(p, text).with_context(|| format!("writing {}", p.display()))?;
            println!("wrote {}", p.display());
        }
        None => {
            let mut out = std::io::stdout().lock();
            let _ = out.write_all(text.as_bytes());
        }
    }
    Ok(())
}

/// Arguments of `hri replay`.
#[derive(Args, Debug)]
pub struct ReplayArgs {
    /// The recording: `run.mcap` or `recording.jsonl` from `hri run`.
    pub recording: PathBuf,
    /// The world and options the run was made with (the nodes are rebuilt from them).
    #[command(flatten)]
    pub world: WorldArgs,
    /// Replay only this node (default: every node).
    #[arg(long)]
    pub node: Option<String>,
}

pub fn replay(args: &ReplayArgs) -> Result<()> {
    let rec = if args.recording.extension().is_some_and(|e| e == "mcap") {
        hri_ros2::mcap_file::read_mcap(&args.recording)?
    } else {
        Recording::read(&args.recording)?
    };
    let world = load_world(&args.world)?;
    let params = params_for(&args.world, 900.0, None, &world);
    // Rebuild the nodes as the run built them; the time limit is the planner's, read from the recording's
    // summary when it is beside it.
    let summary = std::fs::read_to_string(args.recording.with_file_name("summary.json"))
        .ok()
        .and_then(|text| serde_json::from_str::<serde_json::Value>(&text).ok());
    let params = summary
        .as_ref()
        .and_then(|v| serde_json::from_value::<MissionParams>(v["params"].clone()).ok())
        .unwrap_or(params);
    // A real person (at the terminal or the web page) is not simulated again: their answers stay inputs.
    let person = summary.as_ref().and_then(|v| v["human"].as_str().map(str::to_string));
    let nodes =
        mission_nodes(&world, &params, args.world.seed, Person::simulated(&world, args.world.seed ^ 0x9e0))?;
    let mut all_same = true;
    let mut replayed = 0;
    for n in nodes {
        if args.node.as_ref().is_some_and(|only| only != n.name()) {
            continue;
        }
        if let Some(who) = person.as_deref().filter(|_| n.name() == "human") {
            println!(
                "{:<12} a person answered ({who}): their answers are the recording's, not replayed",
                n.name()
            );
            replayed += 1;
            continue;
        }
        replayed += 1;
        let r = hri_bus::replay(n, &rec)?;
        let verdict = if r.identical() {
            "identical".to_string()
        } else {
            all_same = false;
            format!(
                "DIFFERS at publication {}: {:?}",
                r.first_difference.as_ref().map_or(0, |d| d.index),
                r.first_difference
            )
        };
        println!(
            "{:<12} {:>6} inputs, {:>6} publications recorded, {:>6} replayed: {verdict}",
            r.node, r.inputs, r.expected, r.produced
        );
    }
    if replayed == 0 {
        bail!("no node named `{}` in this robot", args.node.clone().unwrap_or_default());
    }
    if !all_same {
        bail!(
            "the replay differs from the recording (same --world, --seed, --target and --analysis as the run?)"
        );
    }
    println!("{} messages; every node replayed exactly", rec.records.len());
    Ok(())
}

/// Arguments of `hri view`.
#[derive(Args, Debug)]
pub struct ViewArgs {
    /// The run: its report folder (`run.mcap` or `recording.jsonl` in it) or the recording itself.
    pub run: PathBuf,
    /// Where to serve the page (port 0: any free one).
    #[arg(long, default_value = "127.0.0.1:8080")]
    pub serve: String,
}

/// `hri view DIR`: serves the run's recording in the web view until interrupted.
pub fn view(args: &ViewArgs) -> Result<()> {
    let path = if args.run.is_dir() {
        ["run.mcap", "recording.jsonl"].iter().map(|f| args.run.join(f)).find(|p| p.exists()).with_context(
            || {
                format!(
                    "{} holds neither run.mcap nor recording.jsonl (`hri run --out DIR` writes them)",
                    args.run.display()
                )
            },
        )?
    } else {
        args.run.clone()
    };
    let rec = if path.extension().is_some_and(|e| e == "mcap") {
        hri_ros2::mcap_file::read_mcap(&path)?
    } else {
        Recording::read(&path)?
    };
    let end = rec.records.iter().map(|r| r.t.secs()).fold(0.0, f64::max);
    let n = rec.records.len();
    let v = crate::web::WebView::replay(&args.serve, rec)?;
    say(format_args!(
        "the run in {} ({n} messages, {end:.1} virtual s): http://{} (Ctrl-C ends it)",
        path.display(),
        v.addr
    ));
    loop {
        std::thread::park();
    }
}

/// Prints a line; a closed pipe (`| head`) ends the printing, not the command.
/// With `--json`, on stderr.
pub(crate) fn say(text: std::fmt::Arguments<'_>) {
    if STATUS_TO_STDERR.load(std::sync::atomic::Ordering::Relaxed) {
        let _ = writeln!(std::io::stderr(), "{text}");
    } else {
        let _ = writeln!(std::io::stdout(), "{text}");
    }
}

/// A `rosout` line as `hri run` prints it; a closed pipe (`| head`) stops the printing, not the run.
pub(crate) fn print_log(t: hri_bus::msg::Time, l: &hri_bus::msg::LogMsg) {
    say(format_args!("[{:>6.1} s] {:<11} {}", t.secs(), l.node, l.text));
}
