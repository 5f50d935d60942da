//! The robot looking for an object in the simulated office: [`run_mission`] assembles the standard nodes on
//! the bus, runs them on the virtual clock until the planner declares or gives up, and folds the message
//! stream into a [`MissionReport`] (what a user would compute from a recording: the report is a function of
//! the messages alone).

use hri_nav::{AmclParams, Cell, MoveBaseParams, MoveResult, Pose2, PoseEstimate};
use hri_search::SceneMap;

use hri_sim::camera::Camera;
use hri_sim::{BodyParams, World};
use serde::{Deserialize, Serialize};

use crate::Result;
use crate::decision::{HlPolicy, learn_kernel};
use crate::nodes::{
    AmclNode, DetectorModel, HumanNode, MapServer, MoveBaseNode, Person, Planner, PlannerParams, Simulator,
    VisionNode,
};
use crate::perception::{
    ImageAnalyser, SceneSensorCalibration, SceneSensorParams, TeachParams, VisionParams,
    appearance::AppearanceParams, measure_scene_sensor, teach,
};
use hri_bus::graph::Graph;
use hri_bus::msg::{
    Candidate, LightAdaptation, Message, ModelRevision, OperatorStatus, PersonReliability, Teaching, Time,
};
use hri_bus::record::{Record, Recording};
use hri_bus::{Executor, ExecutorParams, Node, Remapped};

/// Parameters of the mission.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MissionParams {
    /// The planner (the target class, the HL model, questions, the time limit).
    pub planner: PlannerParams,
    /// Navigation.
    pub move_base: MoveBaseParams,
    /// Localisation.
    pub amcl: AmclParams,
    /// The body's odometry and laser.
    pub body: BodyParams,
    /// Analyse scenes from rendered camera images with colour models learned from a view of the target
    /// (`false`: the HL detector model draws the analyses).
    pub vision: bool,
    /// The vision node (camera geometry, thresholds).
    pub vision_params: VisionParams,
    /// Seconds one scene analysis takes.
    pub analysis_seconds: f64,
    /// The executor (real-time pacing).
    pub executor: ExecutorParams,
    /// Robots in the team (each under its namespace `robotK/` when more than one).
    pub robots: usize,
    /// With `vision`, where the planner's HL detection and false-positive rates come from.
    #[serde(default)]
    pub hl_sensor: HlSensorSource,
    /// With `vision`, how the person shows the robot the target.
    #[serde(default)]
    pub teach: TeachParams,
    /// With `vision`, learn the target's layered object models from the teaching and run four of their
    /// components as LL operators beside `colour` and `size` (`false`: those two alone).
    #[serde(default = "yes")]
    pub object_models: bool,
    /// How the object models are learned and read.
    #[serde(default)]
    pub appearance: AppearanceParams,
    /// The search learner that chooses which room to examine next (`None`: the scene policy alone), shared
    /// with the caller, who keeps it across missions (one robot only).
    #[serde(skip)]
    pub learner: Option<crate::nodes::SharedLearner>,
    /// Keep the camera images' pixels in the outcome's recording. False when the run streams to a file
    /// that keeps them (`run.mcap`): the recording in memory then holds every record, each image with its
    /// size but no pixels, so a long run's images are not held in memory.
    #[serde(skip, default = "yes")]
    pub recording_pixels: bool,
}

fn yes() -> bool {
    true
}

/// Where the planner's HL sensor rates come from when scenes are analysed from camera images.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HlSensorSource {
    /// `planner.sensor` as set.
    HandSet,
    /// Measured through the vision node on rendered captures of the map
    /// ([`crate::perception::scene_sensor`]), `planner.sensor`'s rates as the prior and its range kept.
    Measure(SceneSensorParams),
    /// Measured before ([`measure_hl_sensor`]): every process of a distributed run uses one measurement.
    Measured(SceneSensorCalibration),
}

impl Default for HlSensorSource {
    fn default() -> Self {
        HlSensorSource::Measure(SceneSensorParams::default())
    }
}

impl Default for MissionParams {
    fn default() -> Self {
        MissionParams {
            planner: PlannerParams::default(),
            move_base: MoveBaseParams::default(),
            amcl: AmclParams::default(),
            body: BodyParams::default(),
            vision: false,
            vision_params: VisionParams::default(),
            analysis_seconds: 2.0,
            executor: ExecutorParams::default(),
            robots: 1,
            hl_sensor: HlSensorSource::default(),
            teach: TeachParams::default(),
            object_models: true,
            appearance: AppearanceParams::default(),
            learner: None,
            recording_pixels: true,
        }
    }
}

impl MissionParams {
    /// Checks the fields; the error names the bad one.
    pub fn check(&self) -> Result<()> {
        self.planner.check()?;
        self.move_base.check()?;
        self.amcl.check()?;
        self.body.check()?;
        self.executor.check()?;
        if let HlSensorSource::Measure(s) = &self.hl_sensor {
            s.check()?;
        }
        self.teach.check()?;
        self.appearance.check()?;
        self.vision_params.check()?;
        if !(1..=8).contains(&self.robots) {
            return Err(crate::param("robots", format!("{}: use 1 to 8 robots", self.robots)));
        }
        if self.learner.is_some() && self.robots > 1 {
            return Err(crate::param("learner", "a search learner runs on one robot; leave out --robots"));
        }
        if !(self.analysis_seconds > 0.0 && self.analysis_seconds < 60.0) {
            return Err(crate::param(
                "analysis_seconds",
                format!("{} must be in (0, 60)", self.analysis_seconds),
            ));
        }
        Ok(())
    }
}

/// Something that happened (a `rosout` line), with its virtual time.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Event {
    /// Virtual seconds.
    pub t: f64,
    /// The node that said it.
    pub node: String,
    /// What happened.
    pub what: String,
}

/// How the mission went.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MissionReport {
    /// The robot declared where the target is, within [`FOUND_RADIUS_M`] of where it was then.
    pub found: bool,
    /// Whether the declared scene cell is the target's; `None` when nothing was declared.
    pub correct: Option<bool>,
    /// The declared scene cell and its probability, if any.
    pub declared: Option<(Cell, f64)>,
    /// Where the target was declared to be, and how far that is from it (metres).
    pub declared_point: Option<((f64, f64), f64)>,
    /// The target's scene cell when the mission ended.
    pub target_scene_cell: Cell,
    /// Virtual seconds used.
    pub seconds: f64,
    /// Metres driven.
    pub distance_m: f64,
    /// Scene analyses.
    pub analyses: usize,
    /// Questions asked with the answers (`None`: no answer); "which room?" as `which room: ROOM`, the
    /// room the answer named, with `Some(true)`.
    pub questions: Vec<(String, Option<bool>)>,
    /// The moves a search learner said aloud (`hri run --learner`: the room) with the person's judgement
    /// (`Some(true)`: yes; `None`: none came).
    pub moves_said: Vec<(String, Option<bool>)>,
    /// Navigation goals and how they ended.
    pub goals: Vec<MoveResult>,
    /// Largest localisation error seen, metres.
    pub max_localisation_error_m: f64,
    /// Why it ended.
    pub reason: String,
    /// The robot's true path (one pose per second).
    pub path: Vec<Pose2>,
    /// The final HL belief (scene cells, row-major) and its width.
    pub belief: Option<(usize, Vec<f64>)>,
    /// Every `rosout` line.
    pub events: Vec<Event>,
    /// What the planner learned of the person's reliability (`None`: nobody answered).
    pub person: Option<PersonReliability>,
    /// How the robot learned the target (`None`: no camera).
    pub teaching: Option<Teaching>,
    /// The LL's operators as `vs_vision` modelled them (empty without the IL/LL hierarchy).
    pub operators: Vec<OperatorStatus>,
    /// What `vs_vision` learned during the run (the first robot's, in a team).
    pub learning: VisionLearning,
}

/// What `vs_vision` learned during a run: its revisions of the target's models and how it adapted to each
/// new light.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct VisionLearning {
    /// The probability at or above which a recognition revises the models (`None`: it never does).
    pub threshold: Option<f64>,
    /// The revisions.
    pub revisions: Vec<ModelRevision>,
    /// Revisions of the colour models undone (the revised models fitted the recognised target worse than
    /// before or outside `near`, or no longer kept its stored pixels `near`).
    #[serde(default)]
    pub declined: u32,
    /// The new lights.
    pub lights: Vec<LightAdaptation>,
    /// What it watched (new things its colour models did not explain), learned by motion when they moved,
    /// with what each truly was.
    #[serde(default)]
    pub candidates: Vec<CandidateReport>,
}

/// A thing `vs_vision` watched, and what it was.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CandidateReport {
    /// What the robot learned of it, and the name it was given.
    #[serde(flatten)]
    pub candidate: Candidate,
    /// The class of the world's object nearest where the robot put it, at the time (within a metre): what
    /// it truly was (`None`: the robot put it where nothing was, or did not place it).
    pub truth: Option<String>,
    /// How far from that object's centre the robot put it, metres.
    pub error_m: Option<f64>,
    /// The intersection over union of the learned mask's box with that object's box in the renderer's
    /// label of the clip's last image (the label scores the learning; it never was its signal).
    pub box_iou: Option<f64>,
}

impl CandidateReport {
    /// `c`, judged against `world`: the robot's camera is `camera`, and the clip it learned from is in
    /// `recording` (on `ns`'s topics: "" alone, "robot1/" in a team).
    pub fn judged(
        world: &World,
        camera: &Camera,
        recording: &Recording,
        ns: &str,
        c: &Candidate,
    ) -> CandidateReport {
        let nearest = c.at.and_then(|[x, y]| world.nearest_object(c.t, (x, y), crate::nodes::NAMED_WITHIN_M));
        let box_iou = nearest.as_ref().zip(c.mask_box).and_then(|(near, mask)| {
            let o = &near.object;
            let (image_topic, pose_topic) =
                (format!("{ns}camera/image"), format!("{ns}base_pose_ground_truth"));
            let capture = crate::nodes::WATCH_IDS + c.image;
            // The robot stood where it was when the clip began; the thing is where it was at its last image.
            let clip: Vec<(Time, f64)> = recording
                .records
                .iter()
                .filter_map(|r| match &r.msg {
                    Message::Image(i) if i.capture_id == capture && r.topic == image_topic => {
                        Some((r.t, i.yaw_offset))
                    }
                    _ => None,
                })
                .collect();
            let (&(t0, _), &(t, yaw_offset)) = (clip.first()?, clip.last()?);
            let pose =
                recording.records.iter().filter(|r| r.t <= t0 && r.topic == pose_topic).rev().find_map(
                    |r| match r.msg {
                        Message::Pose(p) => Some(p),
                        _ => None,
                    },
                )?;
            let object = world.objects_at(t.secs()).into_iter().find(|x| x.class == o.class)?;
            let view = Pose2 { yaw: pose.yaw + yaw_offset, ..pose };
            let (_, labels) = hri_sim::camera::render(&world.map, camera, view, &[object], [1.0; 3], 0);
            let w = camera.width;
            let on: Vec<usize> =
                (0..labels.len()).filter(|&i| labels[i] == hri_sim::camera::OBJECT).collect();
            let xs = on.iter().map(|i| (i % w) as u32);
            let ys = on.iter().map(|i| (i / w) as u32);
            let truth = [xs.clone().min()?, ys.clone().min()?, xs.max()?, ys.max()?];
            let area = |b: [u32; 4]| f64::from(b[2] + 1 - b[0]) * f64::from(b[3] + 1 - b[1]);
            let (ix, iy) = (mask[2].min(truth[2]) + 1, mask[3].min(truth[3]) + 1);
            let (ox, oy) = (mask[0].max(truth[0]), mask[1].max(truth[1]));
            let inter = f64::from(ix.saturating_sub(ox)) * f64::from(iy.saturating_sub(oy));
            Some(inter / (area(mask) + area(truth) - inter))
        });
        CandidateReport {
            candidate: c.clone(),
            truth: nearest.as_ref().map(|n| n.object.class.clone()),
            error_m: nearest.map(|n| n.distance),
            box_iou,
        }
    }
}

/// A declaration this close to the target (metres, about the target's size plus the localisation error the
/// robot allows itself) counts as finding it.
pub const FOUND_RADIUS_M: f64 = 0.5;

/// A mission's report, its recording and its graph.
#[derive(Clone, Debug)]
pub struct MissionOutcome {
    /// The report.
    pub report: MissionReport,
    /// Every message of the run.
    pub recording: Recording,
    /// The nodes and topics.
    pub graph: Graph,
    /// Where the computing went.
    pub computing: Computing,
}

/// Images per scene analysis: with the camera, enough views to cover the full turn (the field of view is
/// 60° by default: six); one with the HL detector model.
fn views(params: &MissionParams) -> u32 {
    let fov = params.vision_params.camera.fov;
    if params.vision { (std::f64::consts::TAU / fov).ceil().clamp(1.0, 16.0) as u32 } else { 1 }
}

/// The vision node's analyser, when scenes are analysed from images, and how it was taught: the person
/// shows the robot the target before the search (by moving it through the camera's view, or with a
/// labelled view: [`crate::perception::teach`]; the colour models: target, wall, floor, ceiling); then it
/// measures its operators on rendered views of the map and solves the LL policy (once; every robot gets the
/// same).
fn taught_vision(world: &World, params: &MissionParams, seed: u64) -> Result<Option<TaughtVision>> {
    if !params.vision {
        return Ok(None);
    }
    // `hri run` measures the HL sensor through the taught analyser before it builds the nodes, which need
    // the same analyser: the last one taught is kept, keyed by everything the teaching reads (it is
    // deterministic, so the copy is what teaching again would give), with the seconds it took.
    let key = {
        use std::hash::{Hash, Hasher};
        let mut h = std::collections::hash_map::DefaultHasher::new();
        seed.hash(&mut h);
        serde_json::to_string(&(
            &params.vision_params,
            &params.teach,
            &params.appearance,
            params.object_models,
            params.analysis_seconds,
            views(params),
        ))
        .unwrap_or_default()
        .hash(&mut h);
        format!("{:?}", (&world.map, &world.start, &world.objects, &world.lights)).hash(&mut h);
        h.finish()
    };
    static TAUGHT: std::sync::Mutex<Option<(u64, TaughtVision)>> = std::sync::Mutex::new(None);
    if let Some((k, t)) = TAUGHT.lock().ok().as_deref().and_then(Option::as_ref)
        && *k == key
    {
        return Ok(Some(t.clone()));
    }
    let taught = teach_vision(world, params, seed)?;
    if let Ok(mut slot) = TAUGHT.lock() {
        *slot = Some((key, taught.clone()));
    }
    Ok(Some(taught))
}

/// [`taught_vision`] without the copy kept.
fn teach_vision(world: &World, params: &MissionParams, seed: u64) -> Result<TaughtVision> {
    let cam = &params.vision_params.camera;
    let t0 = std::time::Instant::now();
    let taught = teach(world, cam, &params.teach, seed)?;
    let teaching_s = t0.elapsed().as_secs_f64();
    let mut vp = params.vision_params.clone();
    vp.seconds_per_image = params.analysis_seconds / f64::from(views(params));
    let t1 = std::time::Instant::now();
    let appearance = params.object_models.then_some(&params.appearance);
    let analyser = ImageAnalyser::from_teaching(&taught, vp, appearance)?.calibrate(&world.map)?;
    let calibration_s = t1.elapsed().as_secs_f64();
    Ok(TaughtVision { analyser, teaching: taught.report, teaching_s, calibration_s })
}

/// The vision node's analyser as the person taught it, and the seconds teaching and calibrating took.
#[derive(Clone)]
struct TaughtVision {
    analyser: ImageAnalyser,
    teaching: Teaching,
    teaching_s: f64,
    calibration_s: f64,
}

/// Where a mission's computing went, wall-clock seconds (they vary by machine, so they are not in the
/// recording): the start-up steps this process did and each node's handlers.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Computing {
    /// Teaching: rendering what the person showed and learning the target from it.
    pub teaching_s: f64,
    /// Learning the colour models, measuring the operators on rendered views and solving the LL policy.
    pub calibration_s: f64,
    /// Measuring the HL sensor through the vision node (when [`measure_hl_sensor`] measured it before the
    /// nodes were built: its `seconds`; the teaching it needs is the one the nodes get).
    pub hl_sensor_s: f64,
    /// Each node's handlers, by node name (a team's robots summed).
    pub nodes: Vec<(String, f64)>,
    /// Camera images analysed.
    pub images: usize,
}

impl Computing {
    /// The seconds of the nodes called `name`.
    pub fn node_s(&self, name: &str) -> f64 {
        self.nodes.iter().filter(|(n, _)| n == name).map(|(_, s)| s).sum()
    }

    /// Seconds of `vs_vision` per image analysed.
    pub fn per_image_s(&self) -> f64 {
        self.node_s("vs_vision") / self.images.max(1) as f64
    }

    /// One line: start-up, then where the run's computing went.
    pub fn summary(&self) -> String {
        let total: f64 = self.nodes.iter().map(|(_, s)| s).sum();
        let (vision, planner) = (self.node_s("vs_vision"), self.node_s("vs_planner"));
        format!(
            "start-up {:.2} s (teaching {:.2}, colour models and operator calibration {:.2}{}); the run {:.2} s (image analysis {:.2}: {:.1} ms per image over {} images; planning {:.2}; the other nodes {:.2})",
            self.teaching_s + self.calibration_s + self.hl_sensor_s,
            self.teaching_s,
            self.calibration_s,
            if self.hl_sensor_s > 0.0 {
                format!(", HL sensor {:.2}", self.hl_sensor_s)
            } else {
                String::new()
            },
            total,
            vision,
            1e3 * self.per_image_s(),
            self.images,
            planner,
            total - vision - planner
        )
    }
}

/// The HL sensor calibration `params.hl_sensor` asks for, through `vision` (`None`: the hand-set rates).
fn hl_sensor_of(
    vision: &ImageAnalyser,
    world: &World,
    params: &MissionParams,
) -> Result<Option<SceneSensorCalibration>> {
    let planner = &params.planner;
    match &params.hl_sensor {
        HlSensorSource::HandSet => Ok(None),
        HlSensorSource::Measured(cal) => {
            cal.sensor.check().map_err(|e| crate::param("hl_sensor", e.to_string()))?;
            if cal.sensor.range != planner.sensor.range {
                return Err(crate::param(
                    "hl_sensor",
                    format!(
                        "a measurement for range {}, the planner's is {}: measure again",
                        cal.sensor.range, planner.sensor.range
                    ),
                ));
            }
            Ok(Some(cal.clone()))
        }
        HlSensorSource::Measure(sp) => {
            let scene = SceneMap::from_map(&world.map, planner.scene_block, planner.sensor.clone())?;
            let cal = measure_scene_sensor(
                vision,
                &world.map,
                &scene,
                planner.scene_block,
                views(params),
                planner.robot_radius,
                sp,
            )?;
            Ok(Some(cal))
        }
    }
}

/// The HL sensor model `params` ask for, measured now when they ask for a measurement (`None`: no camera,
/// or the hand-set rates). Give the result back as [`HlSensorSource::Measured`] so that every process and
/// every call of [`mission_nodes`] uses the one measurement.
pub fn measure_hl_sensor(
    world: &World,
    params: &MissionParams,
    seed: u64,
) -> Result<Option<SceneSensorCalibration>> {
    params.check()?;
    let Some(t) = taught_vision(world, params, seed)? else { return Ok(None) };
    let start = std::time::Instant::now();
    let cal = hl_sensor_of(&t.analyser, world, params)?;
    Ok(cal.map(|c| SceneSensorCalibration { seconds: start.elapsed().as_secs_f64(), ..c }))
}

/// The nodes of the mission for `world`, seeded from `seed`, with the person who answers.
pub fn mission_nodes(
    world: &World,
    params: &MissionParams,
    seed: u64,
    person: Person,
) -> Result<Vec<Box<dyn Node>>> {
    Ok(build_nodes(world, params, seed, person)?.0)
}

/// [`mission_nodes`], and the start-up's computing.
fn build_nodes(
    world: &World,
    params: &MissionParams,
    seed: u64,
    person: Person,
) -> Result<(Vec<Box<dyn Node>>, Computing)> {
    params.check()?;
    let mut computing = Computing::default();
    let mut planner = params.planner.clone();
    planner.views = views(params);
    // Forward views while driving need the camera (the HL detector model only answers whole captures).
    if !params.vision {
        planner.glance_every_s = 0.0;
    }
    let mut nodes: Vec<Box<dyn Node>> = vec![
        Box::new(MapServer::new(world.map.clone(), world.layout.clone())),
        // A person's calls go to the first robot.
        Box::new(HumanNode::new(person).calling_on(if params.robots > 1 {
            "robot1/navigation_goals"
        } else {
            "navigation_goals"
        })),
    ];
    let vision = match taught_vision(world, params, seed)? {
        Some(t) => {
            computing.teaching_s = t.teaching_s;
            computing.calibration_s = t.calibration_s;
            let t0 = std::time::Instant::now();
            let cal = hl_sensor_of(&t.analyser, world, params)?;
            computing.hl_sensor_s = match &params.hl_sensor {
                HlSensorSource::Measure(_) => t0.elapsed().as_secs_f64(),
                HlSensorSource::Measured(c) => c.seconds,
                HlSensorSource::HandSet => 0.0,
            };
            let node = VisionNode::new(t.analyser).taught_by(t.teaching);
            match cal {
                Some(cal) => {
                    planner.sensor = cal.sensor.clone();
                    Some(node.with_scene_sensor(cal))
                }
                None => Some(node),
            }
        }
        None => None,
    };
    // The convolutional policy's kernel, for the planner's (measured) sensor: learned once for the team.
    let kernel = match planner.hl_policy {
        HlPolicy::Convolutional => Some(learn_kernel(&planner.sensor)?),
        _ => None,
    };
    let n = params.robots;
    for k in 0..n {
        // Teammates start in a row along the start's heading, 0.6 m apart; each has its own seeds.
        let s = seed.wrapping_add(0x1000 * k as u64);
        let start = Pose2 {
            x: world.start.x + 0.6 * k as f64 * world.start.yaw.cos(),
            y: world.start.y + 0.6 * k as f64 * world.start.yaw.sin(),
            yaw: world.start.yaw,
        };
        let name = if n == 1 { "robot".to_string() } else { format!("robot{}", k + 1) };
        let mut robot = robot_body(world, params, s, start, params.vision, k > 0)?;
        robot.extend([Box::new({
            let mut p = Planner::new(planner.clone(), world.layout.clone(), &name)?.in_team(k, n);
            if let Some(l) = &params.learner {
                p = p.with_learner(l.clone(), s ^ 0x1ea4);
            }
            match &kernel {
                Some(kernel) => p.with_kernel(kernel.clone()),
                None => p,
            }
        }) as Box<dyn Node>]);
        if let Some(vision) = &vision {
            robot.push(Box::new(vision.clone().in_team(k, n)));
        } else {
            robot.push(Box::new(DetectorModel::new(
                world.clone(),
                planner.sensor.clone(),
                planner.scene_block,
                params.analysis_seconds,
                s ^ 0xde7,
            )?));
        }
        if n == 1 {
            nodes.extend(robot);
        } else {
            nodes.extend(robot.into_iter().map(|node| Box::new(Remapped::new(node, &name)) as Box<dyn Node>));
        }
    }
    Ok((nodes, computing))
}

/// A robot's body: `sim` (the world, the base, the laser and, with `camera`, the camera), `amcl` and
/// `move_base`, from `start`; `follower`: the doors are another simulator's (a team's later robots).
fn robot_body(
    world: &World,
    params: &MissionParams,
    seed: u64,
    start: Pose2,
    camera: bool,
    follower: bool,
) -> Result<Vec<Box<dyn Node>>> {
    let initial =
        PoseEstimate { pose: start, covariance: [[0.01, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 0.005]] };
    let camera = camera.then(|| params.vision_params.camera.clone());
    let mut sim =
        Simulator::new(world.clone(), params.body.clone(), camera, params.analysis_seconds, seed ^ 0x51)?
            .starting_at(start)?;
    if follower {
        sim = sim.following_doors();
    }
    Ok(vec![
        Box::new(sim),
        Box::new(AmclNode::new(params.amcl.clone(), initial, seed ^ 0xa3c1)?),
        Box::new(MoveBaseNode::new(params.move_base.clone())?),
    ])
}

/// The robot's body alone, as a robot's own computer runs it (`hri sim --ros2`): `map_server` and
/// the body's `sim` (with its camera), `amcl` and `move_base`, seeded as the mission's single robot
/// is, so that a brain elsewhere meets the same world.
pub fn body_nodes(world: &World, params: &MissionParams, seed: u64) -> Result<Vec<Box<dyn Node>>> {
    params.check()?;
    let mut nodes: Vec<Box<dyn Node>> =
        vec![Box::new(MapServer::new(world.map.clone(), world.layout.clone()))];
    nodes.extend(robot_body(world, params, seed, world.start, true, false)?);
    Ok(nodes)
}

/// Runs the mission on `world` from `seed` with a simulated person; `on_record` sees every message as it is
/// published (for live output).
pub fn run_mission(
    world: &World,
    params: &MissionParams,
    seed: u64,
    on_record: &mut dyn FnMut(&Record),
) -> Result<MissionOutcome> {
    let person = Person::simulated(world, seed ^ 0x9e0);
    run_mission_with(world, params, seed, person, Vec::new(), on_record)
}

/// [`run_mission`] with the person given (for example one at the terminal) and extra nodes on the same bus
/// (for example a bridge to ROS 2).
pub fn run_mission_with<'a>(
    world: &World,
    params: &MissionParams,
    seed: u64,
    person: Person,
    extra: Vec<Box<dyn Node + 'a>>,
    on_record: &'a mut dyn FnMut(&Record),
) -> Result<MissionOutcome> {
    let (nodes, mut computing) = build_nodes(world, params, seed, person)?;
    let records = std::cell::RefCell::new(Vec::new());
    let mut ex = Executor::new(params.executor.clone())?;
    for n in nodes.into_iter().chain(extra) {
        ex.add(n)?;
    }
    let graph = ex.graph();
    let rec = &records;
    let pixels = params.recording_pixels;
    ex.observe(Box::new(move |r: &Record| {
        on_record(r);
        let kept = match &r.msg {
            Message::Image(i) if !pixels => Record {
                t: r.t,
                seq: r.seq,
                node: r.node.clone(),
                topic: r.topic.clone(),
                msg: Message::Image(hri_bus::msg::ImageMsg {
                    id: i.id,
                    capture_id: i.capture_id,
                    yaw_offset: i.yaw_offset,
                    width: i.width,
                    height: i.height,
                    rgb: Vec::new(),
                }),
            },
            _ => r.clone(),
        };
        rec.borrow_mut().push(kept);
    }));
    // The planner stops the run by its time limit; the executor's limit is a backstop.
    let summary = ex.run(Time::from_secs(params.planner.max_seconds + 60.0), None)?;
    ex.finish()?;
    drop(ex);
    let recording = Recording { records: records.into_inner(), stop: summary.stopped };
    let report = report_of(world, params, &recording);
    // A team's robots' nodes are namespaced (`robot2/vs_vision`): summed under the plain name.
    for (name, secs) in summary.busy_s {
        let name = name.rsplit('/').next().unwrap_or(&name).to_string();
        match computing.nodes.iter_mut().find(|(n, _)| *n == name) {
            Some((_, s)) => *s += secs,
            None => computing.nodes.push((name, secs)),
        }
    }
    computing.images = recording.records.iter().filter(|r| matches!(r.msg, Message::Image(_))).count();
    Ok(MissionOutcome { report, recording, graph, computing })
}

/// The report of a recorded mission in `world` run with `params`.
pub fn report_of(world: &World, params: &MissionParams, recording: &Recording) -> MissionReport {
    let block = params.planner.scene_block;
    let mut r = MissionReport {
        found: false,
        correct: None,
        declared: None,
        declared_point: None,
        target_scene_cell: Cell::new(0, 0),
        seconds: 0.0,
        distance_m: 0.0,
        analyses: 0,
        questions: Vec::new(),
        moves_said: Vec::new(),
        goals: Vec::new(),
        max_localisation_error_m: 0.0,
        reason: "the run ended without the planner's verdict".into(),
        path: Vec::new(),
        belief: None,
        events: Vec::new(),
        person: None,
        teaching: None,
        operators: Vec::new(),
        learning: VisionLearning::default(),
    };
    let mut vision_topic: Option<&str> = None;
    // The latest true pose of each robot, by namespace ("" alone, "robot2/" in a team).
    let mut truth: std::collections::BTreeMap<String, Pose2> = std::collections::BTreeMap::new();
    let ns_of = |topic: &str, leaf: &str| topic.strip_suffix(leaf).unwrap_or("").to_string();
    let mut last_path_t = -1.0;
    let mut queries: Vec<(u64, String)> = Vec::new();
    let mut which: Vec<(u64, Vec<String>)> = Vec::new();
    // The moves said aloud: query id, index into `moves_said`.
    let mut said: Vec<(u64, usize)> = Vec::new();
    let mut seen: Vec<Candidate> = Vec::new();
    let mut end_t = 0.0;
    for rec in &recording.records {
        let t = rec.t.secs();
        match &rec.msg {
            Message::Pose(p) if rec.topic.ends_with("base_pose_ground_truth") => {
                if let Some(q) = truth.insert(ns_of(&rec.topic, "base_pose_ground_truth"), *p) {
                    r.distance_m += (p.x - q.x).hypot(p.y - q.y);
                }
                if t - last_path_t >= 1.0 {
                    r.path.push(*p);
                    last_path_t = t;
                }
            }
            Message::PoseEstimate(e) => {
                if let Some(q) = truth.get(&ns_of(&rec.topic, "amcl_pose")) {
                    r.max_localisation_error_m =
                        r.max_localisation_error_m.max((e.pose.x - q.x).hypot(e.pose.y - q.y));
                }
            }
            Message::GoalResult(g) => r.goals.push(g.result.clone()),
            // The room questions (the names of things are the candidates').
            Message::HumanQuery(q) if !q.subject.starts_with(crate::nodes::WHAT_IS_AT) => {
                if let Some(room) = q.subject.strip_prefix(crate::nodes::HEADING_TO) {
                    said.push((q.id, r.moves_said.len()));
                    r.moves_said.push((room.to_string(), None));
                } else if q.subject == crate::decision::WHICH_ROOM {
                    // "Which room?": recorded as the room the answer names.
                    which.push((q.id, q.choices.clone()));
                } else {
                    queries.push((q.id, q.subject.clone()))
                }
            }
            Message::HumanAnswer(a) => {
                if let Some((_, choices)) = which.iter().find(|(id, _)| *id == a.id) {
                    let named = a.choice.and_then(|c| choices.get(c)).map_or("no answer", |n| n.as_str());
                    r.questions
                        .push((format!("{}: {named}", crate::decision::WHICH_ROOM), a.choice.map(|_| true)));
                } else if let Some((_, subject)) = queries.iter().find(|(id, _)| *id == a.id) {
                    r.questions.push((subject.clone(), a.choice.map(|c| c == 0)));
                } else if let Some(&(_, k)) = said.iter().find(|(id, _)| *id == a.id) {
                    r.moves_said[k].1 = a.choice.map(|c| c == 0);
                }
            }
            Message::Belief(b) => r.belief = Some((b.width, b.probs.clone())),
            Message::Log(l) => r.events.push(Event { t, node: l.node.clone(), what: l.text.clone() }),
            Message::Vision(v) if vision_topic.is_none_or(|t| t == rec.topic) => {
                if vision_topic.is_none() {
                    r.teaching = v.teaching.clone();
                    r.operators = v.operators.clone();
                    vision_topic = Some(&rec.topic);
                }
                r.learning = VisionLearning {
                    threshold: v.revise_at,
                    revisions: v.revisions.clone(),
                    declined: v.declined,
                    lights: v.lights.clone(),
                    candidates: Vec::new(),
                };
                seen = v.candidates.clone();
            }
            Message::Status(s) => {
                r.declared = s.declared;
                r.declared_point = s.point.map(|p| (p, 0.0));
                r.analyses = s.analyses;
                r.reason = s.reason.clone();
                r.person = s.person;
                end_t = t;
            }
            _ => {}
        }
        r.seconds = r.seconds.max(t);
    }
    if end_t > 0.0 {
        r.seconds = end_t;
    }
    let ns = vision_topic.and_then(|t| t.strip_suffix("vision/status")).unwrap_or("");
    let camera = &params.vision_params.camera;
    r.learning.candidates =
        seen.iter().map(|c| CandidateReport::judged(world, camera, recording, ns, c)).collect();
    let (tx, ty) = world.objects[world.target].position_at(r.seconds);
    let target = world.map.world_to_cell(tx, ty).unwrap_or(Cell::new(0, 0));
    r.target_scene_cell = Cell::new(target.x / block, target.y / block);
    r.correct = r.declared.map(|(c, _)| c == r.target_scene_cell);
    r.declared_point = r.declared_point.map(|((x, y), _)| ((x, y), (x - tx).hypot(y - ty)));
    r.found = r.declared_point.is_some_and(|(_, e)| e <= FOUND_RADIUS_M);
    r
}
