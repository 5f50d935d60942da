//! # hri-sim: the simulated office and the integrated robot mission
//!
//! [`World`] is an office over a ROS map: named rooms and doors (with a schedule of doors closing), a target
//! object in some room, and a person who knows roughly where it is. [`run_mission`] is the robot looking for
//! the target on a virtual clock, using the engines through their public APIs:
//!
//! - `hri-search`: the HL belief over scene cells ([`hri_search::GridBelief`] on a
//!   [`hri_search::SceneMap`] built from the map) and the greedy information-gain scene policy, re-planned
//!   after every analysis and whenever the map changes (a closed door makes cells unreachable);
//! - `hri-feedback`: [`hri_feedback::HumanQuery`] decides whether asking the person "is it in room k?" is
//!   worth it, and merges the answer with the belief by the person's reliability;
//! - `hri-nav`: [`hri_nav::MoveBase`] drives to each viewpoint on the map the map server holds (updated when
//!   a door closes), [`hri_nav::Amcl`] localises from noisy odometry and laser scans.
//!
//! Scene analyses are drawn from the HL sensor model (detection by distance within the field of view, false
//! positives), or, with [`MissionParams::vision`], made from images the robot's camera renders
//! ([`camera::render`]) and labels with colour models (`hri-vision`) learned from a view of the target the
//! person showed it at the start.
//!
//! ```
//! use hri_sim::{MissionParams, World, run_mission};
//!
//! let world = World::office(std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../maps")), 3)?;
//! let report = run_mission(&world, &MissionParams { max_seconds: 240.0, ..MissionParams::default() }, 3, &mut |_| {})?;
//! assert!(report.seconds <= 240.5);
//! # Ok::<(), hri_sim::Error>(())
//! ```

pub mod camera;

use std::path::Path;

use camera::{Camera, OBJECT, SceneObject, render};

use hri_feedback::{HumanQuery, Question};
use hri_nav::{
    Amcl, AmclParams, Cell, MapLayout, MoveBase, MoveBaseParams, MoveResult, OccupancyGrid, Pose2,
    PoseEstimate, read_map, sample_normal, simulate_scan, wrap_angle,
};
use hri_search::{GridBelief, SceneContext, SceneMap, SceneObservation, SensorModel, TravelWeighting};
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

/// Everything that can fail in `hri-sim`.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A map or layout problem.
    #[error(transparent)]
    Nav(#[from] hri_nav::Error),
    /// A planner problem.
    #[error(transparent)]
    Search(#[from] hri_search::Error),
    /// A human-query problem.
    #[error(transparent)]
    Feedback(#[from] hri_feedback::Error),
    /// A parameter is out of range; the message names the field.
    #[error("invalid parameter `{field}`: {message}")]
    Param {
        /// The field.
        field: &'static str,
        /// What is wrong.
        message: String,
    },
}

/// `Result` with [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

fn param(field: &'static str, message: impl Into<String>) -> Error {
    Error::Param { field, message: message.into() }
}

/// A door that closes at a time.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DoorEvent {
    /// The door's name in the layout.
    pub door: String,
    /// Virtual seconds after the start.
    pub at_s: f64,
}

/// The simulated office.
#[derive(Clone, Debug)]
pub struct World {
    /// The map as built (all doors open).
    pub map: OccupancyGrid,
    /// Rooms and doors.
    pub layout: MapLayout,
    /// The room the target object is in.
    pub target_room: String,
    /// Where the target is (a free map cell).
    pub target: Cell,
    /// Where the robot starts.
    pub start: Pose2,
    /// Doors that close during the mission.
    pub doors_closing: Vec<DoorEvent>,
    /// Probability that the person's answer is right.
    pub person_reliability: f64,
    /// Seconds a question takes (asking and waiting for the answer).
    pub question_seconds: f64,
    /// Objects in the office; the first is the target.
    pub objects: Vec<SceneObject>,
    /// Light of each room as channel gains (rooms not listed: the reference light).
    pub lights: Vec<(String, [f64; 3])>,
}

impl World {
    /// The built-in office (`maps/office` under `maps`): the target in a room drawn from `seed` (never the
    /// corridor or the start room), the robot in the corridor's west end, door 4 closing after 90 s, a person
    /// right 85% of the time.
    pub fn office(maps: &Path, seed: u64) -> Result<Self> {
        let dir = maps.join("office");
        let map = read_map(dir.join("office.yaml"))?;
        let layout = MapLayout::read(dir.join("office.layout.yaml"))?;
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed ^ 0x0ff1ce);
        let rooms: Vec<&str> = ["room 1", "room 2", "room 3", "room 4", "room 5"].to_vec();
        let target_room = rooms[rng.random_range(0..rooms.len())].to_string();
        let r = layout.room(&target_room)?.cells;
        let free: Vec<Cell> = (r.y0..=r.y1)
            .flat_map(|y| (r.x0..=r.x1).map(move |x| Cell::new(x, y)))
            .filter(|c| map.is_free(*c))
            .collect();
        if free.is_empty() {
            return Err(param("target_room", format!("`{target_room}` has no free cell")));
        }
        let target = free[rng.random_range(0..free.len())];
        let (tx, ty) = map.cell_center(target);
        let mut objects = vec![SceneObject {
            class: "cup".into(),
            colour: [200, 40, 40],
            x: tx,
            y: ty,
            radius: 0.12,
            height: 0.3,
        }];
        // Distractors: a blue and a green box in two other rooms.
        for (k, (class, colour)) in [("box", [40, 60, 190]), ("plant", [40, 150, 50])].into_iter().enumerate()
        {
            let room =
                rooms[(rooms.iter().position(|r| *r == target_room).unwrap_or(0) + 1 + k) % rooms.len()];
            let rc = layout.room(room)?.cells;
            let cell = Cell::new((rc.x0 + rc.x1) / 2 + rng.random_range(0..10), (rc.y0 + rc.y1) / 2);
            if map.is_free(cell) {
                let (x, y) = map.cell_center(cell);
                objects.push(SceneObject { class: class.into(), colour, x, y, radius: 0.2, height: 0.5 });
            }
        }
        let c = layout.room("corridor")?.cells;
        let (x, y) = map.cell_center(Cell::new(c.x0 + 10, (c.y0 + c.y1) / 2));
        Ok(World {
            map,
            layout,
            target_room,
            target,
            start: Pose2 { x, y, yaw: 0.0 },
            doors_closing: vec![DoorEvent { door: "door 4".into(), at_s: 90.0 }],
            person_reliability: 0.85,
            question_seconds: 8.0,
            objects,
            lights: vec![("room 3".into(), [0.8, 0.8, 0.75]), ("room 5".into(), [1.1, 1.0, 0.9])],
        })
    }
}

/// Parameters of the mission.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MissionParams {
    /// Scene cells are blocks of this many map cells.
    pub scene_block: usize,
    /// The HL sensor model (scene cells).
    pub sensor: SensorModel,
    /// Declare the target's cell when its probability reaches this.
    pub declare_at: f64,
    /// Information (nats) a question must be expected to bring to be asked.
    pub question_cost: f64,
    /// Prior reliability the robot gives the person.
    pub person_prior: f64,
    /// Questions at most.
    pub max_questions: usize,
    /// Give up after this many virtual seconds.
    pub max_seconds: f64,
    /// Seconds one scene analysis takes.
    pub analysis_seconds: f64,
    /// Navigation.
    pub move_base: MoveBaseParams,
    /// Localisation.
    pub amcl: AmclParams,
    /// Analyse scenes from rendered camera images with the learned colour models (`false`: draw the
    /// analyses from the HL sensor model).
    pub vision: bool,
    /// The camera.
    pub camera: Camera,
    /// Target pixels needed in a view to call it a detection.
    pub min_target_pixels: usize,
}

impl Default for MissionParams {
    fn default() -> Self {
        MissionParams {
            scene_block: 12,
            sensor: SensorModel { range: 3, detection: vec![0.9, 0.8, 0.6, 0.4], false_positive: 0.03 },
            declare_at: 0.9,
            question_cost: 0.1,
            person_prior: 0.8,
            max_questions: 3,
            max_seconds: 900.0,
            analysis_seconds: 2.0,
            move_base: MoveBaseParams::default(),
            amcl: AmclParams::default(),
            vision: false,
            camera: Camera::default(),
            min_target_pixels: 8,
        }
    }
}

impl MissionParams {
    /// Checks the fields; the error names the bad one.
    pub fn check(&self) -> Result<()> {
        if !(2..=64).contains(&self.scene_block) {
            return Err(param("scene_block", format!("{}: use 2 to 64 map cells", self.scene_block)));
        }
        if !(self.declare_at > 0.0 && self.declare_at < 1.0) {
            return Err(param("declare_at", format!("{} must be in (0, 1)", self.declare_at)));
        }
        if !(self.max_seconds > 0.0 && self.max_seconds.is_finite()) {
            return Err(param("max_seconds", format!("{} must be positive", self.max_seconds)));
        }
        self.move_base.check()?;
        self.amcl.check()?;
        self.sensor.check()?;
        Ok(())
    }
}

/// Something that happened, with its virtual time.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Event {
    /// Virtual seconds.
    pub t: f64,
    /// What happened.
    pub what: String,
}

/// How the mission went.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MissionReport {
    /// The robot declared the target's scene cell and it was right.
    pub found: bool,
    /// The declared scene cell and its probability, if any.
    pub declared: Option<(Cell, f64)>,
    /// The target's scene cell.
    pub target_scene_cell: Cell,
    /// Virtual seconds used.
    pub seconds: f64,
    /// Metres driven.
    pub distance_m: f64,
    /// Scene analyses.
    pub analyses: usize,
    /// Questions asked, with the answers (true = yes).
    pub questions: Vec<(String, bool)>,
    /// Navigation goals and how they ended.
    pub goals: Vec<MoveResult>,
    /// Largest localisation error seen, metres.
    pub max_localisation_error_m: f64,
    /// Everything that happened.
    pub events: Vec<Event>,
}

/// The light where the robot stands.
fn room_light(world: &World, map: &OccupancyGrid, pose: Pose2) -> [f64; 3] {
    map.world_to_cell(pose.x, pose.y)
        .and_then(|c| world.layout.room_of(c))
        .and_then(|r| world.lights.iter().find(|(name, _)| *name == r.name))
        .map_or([1.0; 3], |(_, l)| *l)
}

/// Learns the colour models from a labelled view of the target shown 1 m ahead of the robot's start.
fn teach(world: &World, params: &MissionParams, seed: u64) -> Result<hri_vision::LookupTable> {
    let p = world.start;
    let mut shown = world.objects[0].clone();
    shown.x = p.x + 1.0 * p.yaw.cos();
    shown.y = p.y + 1.0 * p.yaw.sin();
    let (frame, labels) = render(&world.map, &params.camera, p, &[shown], [1.0; 3], seed ^ 0x7eac);
    let mut samples: Vec<(u8, Vec<[u8; 3]>)> = [OBJECT, camera::WALL, camera::FLOOR, camera::CEILING]
        .iter()
        .map(|&l| (l, frame.pixels.iter().zip(&labels).filter(|(_, x)| **x == l).map(|(p, _)| *p).collect()))
        .collect();
    samples.retain(|(_, px)| px.len() >= hri_vision::model::MIN_PIXELS);
    let models = hri_vision::LabelModels::fit(
        hri_vision::ColourSpace::Chromaticity,
        &samples,
        &hri_vision::Selection::Fixed(hri_vision::ModelKind::Gmm { k: 1 }),
    )
    .map_err(|e| param("vision", e.to_string()))?;
    hri_vision::LookupTable::build(&models, 6).map_err(|e| param("vision", e.to_string()))
}

/// Turns on the spot (four views) and looks for target pixels; returns where the target seems to be: along
/// the column with most target pixels, at the distance its apparent height gives.
fn look_around(
    map: &OccupancyGrid,
    params: &MissionParams,
    world: &World,
    lut: &hri_vision::LookupTable,
    pose: Pose2,
    light: [f64; 3],
    seed: u64,
) -> Option<(f64, f64)> {
    let cam = &params.camera;
    let mut best: Option<(usize, f64, f64)> = None; // (pixels in the column, angle, distance)
    for k in 0..4 {
        let yaw = pose.yaw + k as f64 * std::f64::consts::FRAC_PI_2;
        let (frame, _) = render(map, cam, Pose2 { yaw, ..pose }, &world.objects, light, seed.wrapping_add(k));
        let target: Vec<bool> = frame.pixels.iter().map(|p| lut.label(*p) == OBJECT).collect();
        if target.iter().filter(|t| **t).count() < params.min_target_pixels {
            continue;
        }
        for col in 0..cam.width {
            let n = (0..cam.height).filter(|&r| target[r * cam.width + col]).count();
            if n >= 2 && best.is_none_or(|b| n > b.0) {
                // The blob's bottom row gives the distance (the floor line at d is eye_height·f/d below the
                // middle); when the bottom is cut by the image's edge, its top row does (the object's known
                // height is below the eye).
                let rows: Vec<usize> = (0..cam.height).filter(|&r| target[r * cam.width + col]).collect();
                let (top, bottom) = (rows[0], rows[rows.len() - 1]);
                let (f, mid) = (camera::focal(cam), cam.height as f64 / 2.0);
                let rel = camera::column_angle(cam, col);
                let h = world.objects[0].height;
                let d = if bottom + 1 < cam.height || h >= cam.eye_height {
                    cam.eye_height * f / (bottom as f64 + 0.5 - mid).max(0.5)
                } else {
                    (cam.eye_height - h) * f / (top as f64 + 0.5 - mid).max(0.5)
                } / rel.cos()
                    // The image shows the near side; the object's centre is a radius further.
                    + world.objects[0].radius;
                best = Some((n, yaw + rel, d));
            }
        }
    }
    best.map(|(_, a, d)| (pose.x + d * a.cos(), pose.y + d * a.sin()))
}

/// The robot's body and what it knows, stepped at 10 Hz.
struct Robot {
    truth: Pose2,
    odom: Pose2,
    amcl: Amcl,
    distance: f64,
    max_error: f64,
}

/// Runs the mission on the world from `seed`; `on_event` sees each event as it happens (for progress).
pub fn run_mission(
    world: &World,
    params: &MissionParams,
    seed: u64,
    on_event: &mut dyn FnMut(&Event),
) -> Result<MissionReport> {
    params.check()?;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut map = world.map.clone();
    let mut events: Vec<Event> = Vec::new();
    let mut log = |events: &mut Vec<Event>, t: f64, what: String| {
        let e = Event { t, what };
        on_event(&e);
        events.push(e);
    };
    let mut scene = SceneMap::from_map(&map, params.scene_block, params.sensor.clone())?;
    let mut belief = GridBelief::uniform(scene.grid())?;
    let to_scene = |x: f64, y: f64, scene: &SceneMap| -> Option<Cell> {
        let c = world.map.world_to_cell(x, y)?;
        scene.grid().checked_cell((c.x / params.scene_block) as i64, (c.y / params.scene_block) as i64)
    };
    let target_scene = Cell::new(world.target.x / params.scene_block, world.target.y / params.scene_block);
    // Questions: one per room, "is it in <room>?", over the room's scene cells.
    let room_cells: Vec<(String, Vec<usize>)> = world
        .layout
        .rooms
        .iter()
        .filter(|r| r.name != "corridor")
        .map(|r| {
            let cells = (0..scene.grid().len())
                .filter(|&i| {
                    let c = scene.grid().cell(i);
                    let centre = Cell::new(
                        c.x * params.scene_block + params.scene_block / 2,
                        c.y * params.scene_block + params.scene_block / 2,
                    );
                    r.cells.contains(centre)
                })
                .collect();
            (r.name.clone(), cells)
        })
        .collect();
    let query = HumanQuery::new(params.question_cost, params.person_prior, 10.0)?;
    let initial = PoseEstimate {
        pose: world.start,
        covariance: [[0.01, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 0.005]],
    };
    let mut robot = Robot {
        truth: world.start,
        odom: world.start,
        amcl: Amcl::new(&map, params.amcl.clone(), initial, seed ^ 0xa3c1)?,
        distance: 0.0,
        max_error: 0.0,
    };
    let mut move_base = MoveBase::new(&map, params.move_base.clone())?;
    // The person shows the robot the target before the search: a view of it 1 m ahead, labelled by the
    // renderer, teaches the colour models (target, wall, floor, ceiling) and their look-up table.
    let lut = if params.vision { Some(teach(world, params, seed)?) } else { None };
    if lut.is_some() {
        log(&mut events, 0.0, "learned the target's colour model from the view the person showed".into());
    }
    let mut t = 0.0;
    let mut pending_doors: Vec<DoorEvent> = world.doors_closing.clone();
    let (mut analyses, mut questions, mut goals) = (0usize, Vec::new(), Vec::new());
    let mut declared = None;
    let mut unreachable: Vec<usize> = Vec::new();
    log(
        &mut events,
        t,
        format!("start in the corridor; the person knows the target is in {}", world.target_room),
    );
    while t < params.max_seconds {
        // Declare when sure enough.
        let (best, p) = belief.best();
        if p >= params.declare_at {
            declared = Some((best, p));
            log(
                &mut events,
                t,
                format!("declares the target in scene cell ({}, {}) with probability {p:.3}", best.x, best.y),
            );
            break;
        }
        // Ask the person when the expected information is worth it.
        if questions.len() < params.max_questions {
            // A person asked the same thing twice answers the same way: each room is asked about once.
            let open: Vec<&(String, Vec<usize>)> = room_cells
                .iter()
                .filter(|(name, _)| !questions.iter().any(|(q, _): &(String, bool)| q == name))
                .collect();
            let qs: Vec<Question> = open
                .iter()
                .map(|(name, cells)| Question::YesNo {
                    text: format!("is it in {name}?"),
                    states: cells.clone(),
                })
                .collect();
            if let Some(d) = query.best_question(belief.probs(), &qs)?
                && d.ask
            {
                let (name, _) = open[d.question];
                let truth = *name == world.target_room;
                let answer = if rng.random::<f64>() < world.person_reliability { truth } else { !truth };
                let mut probs = belief.probs().to_vec();
                query.update(&mut probs, &qs[d.question], usize::from(answer))?;
                belief.set_probs(scene.grid(), &probs)?;
                t += world.question_seconds;
                log(
                    &mut events,
                    t,
                    format!(
                        "asks \"is it in {name}?\" (expected gain {:.2} nats): {}",
                        d.gain,
                        if answer { "yes" } else { "no" }
                    ),
                );
                questions.push((name.clone(), answer));
                continue;
            }
        }
        // The next viewpoint.
        let here_pose = robot.amcl.estimate().pose;
        let Some(here) = to_scene(here_pose.x, here_pose.y, &scene) else {
            break;
        };
        let distances = scene.distances_from(here);
        // The greedy information-gain policy, skipping viewpoints navigation already failed to reach.
        let ctx = SceneContext { scene: &scene, belief: &belief, distances: &distances };
        let sum = belief.sum_xlogx();
        let chosen = TravelWeighting::default().argmax(&ctx, |i| {
            if unreachable.contains(&i) {
                return f64::NAN;
            }
            let c = scene.grid().cell(i);
            belief.information_gain(scene.grid(), scene.sensor(), c, scene.view(c), sum)
        });
        let Some(look) = chosen else {
            log(&mut events, t, "no reachable viewpoint is left".into());
            break;
        };
        let anchor = Cell::new(
            look.x * params.scene_block + params.scene_block / 2,
            look.y * params.scene_block + params.scene_block / 2,
        );
        let (gx, gy) = map.cell_center(anchor);
        move_base.set_goal(Pose2 { x: gx, y: gy, yaw: 0.0 });
        log(&mut events, t, format!("goes to look from scene cell ({}, {})", look.x, look.y));
        let result = loop {
            // Doors close on schedule: the map server's map changes and the planners are told.
            if let Some(i) = pending_doors.iter().position(|d| d.at_s <= t) {
                let d = pending_doors.remove(i);
                world.layout.close_door(&mut map, &d.door)?;
                move_base.set_map(&map);
                scene = SceneMap::from_map(&map, params.scene_block, params.sensor.clone())?;
                log(&mut events, t, format!("{} closes; map updated", d.door));
            }
            if t >= params.max_seconds {
                break MoveResult::NotArrived { reason: "out of time".into() };
            }
            let est = robot.amcl.estimate().pose;
            let step_index = (t * 10.0).round() as u64;
            let scan = (step_index % 4 == 0).then(|| {
                let mut s =
                    simulate_scan(&map, robot.truth, 180, -std::f64::consts::PI, std::f64::consts::TAU, 8.0);
                s.ranges.iter_mut().for_each(|r| {
                    if *r < 8.0 {
                        *r = (*r + sample_normal(&mut rng, 0.02)).max(0.0);
                    }
                });
                s
            });
            let step = move_base.step(est, scan.as_ref(), 0.1);
            if let Some(r) = step.result {
                break r;
            }
            // The body moves (stopped by walls), odometry drifts, amcl follows.
            let (v, w) = (step.cmd.linear, step.cmd.angular);
            let next = Pose2 {
                x: robot.truth.x + v * 0.1 * (robot.truth.yaw + w * 0.05).cos(),
                y: robot.truth.y + v * 0.1 * (robot.truth.yaw + w * 0.05).sin(),
                yaw: wrap_angle(robot.truth.yaw + w * 0.1),
            };
            let moved = if map.world_to_cell(next.x, next.y).is_some_and(|c| map.is_free(c)) {
                let d = ((next.x - robot.truth.x).powi(2) + (next.y - robot.truth.y).powi(2)).sqrt();
                robot.truth = next;
                d
            } else {
                robot.truth.yaw = next.yaw;
                0.0
            };
            robot.distance += moved;
            let o_trans = moved * (1.0 + sample_normal(&mut rng, 0.05));
            let o_rot = w * 0.1 + sample_normal(&mut rng, 0.05 * (w * 0.1).abs() + 0.002);
            robot.odom.x += o_trans * (robot.odom.yaw + o_rot / 2.0).cos();
            robot.odom.y += o_trans * (robot.odom.yaw + o_rot / 2.0).sin();
            robot.odom.yaw = wrap_angle(robot.odom.yaw + o_rot);
            if robot.amcl.update(robot.odom, scan.as_ref()) {
                let e = robot.amcl.estimate().pose;
                robot.max_error = robot
                    .max_error
                    .max(((e.x - robot.truth.x).powi(2) + (e.y - robot.truth.y).powi(2)).sqrt());
            }
            t += 0.1;
        };
        log(&mut events, t, format!("navigation: {result:?}"));
        let arrived = result == MoveResult::Arrived;
        goals.push(result);
        if !arrived {
            unreachable.push(scene.grid().index(look));
            t += 1.0;
            continue;
        }
        // Analyse the scene: four rendered views labelled by the colour models, or the HL sensor model.
        let view = scene.view(look).to_vec();
        let ti = scene.grid().index(target_scene);
        let p_detect =
            if view.contains(&(ti as u32)) { params.sensor.detection_at(look, target_scene) } else { 0.0 };
        let obs = if let Some(lut) = &lut {
            let light = room_light(world, &map, robot.truth);
            let seen = look_around(&map, params, world, lut, robot.truth, light, seed ^ analyses as u64);
            match seen.and_then(|(x, y)| to_scene(x, y, &scene)) {
                Some(c) if view.contains(&(scene.grid().index(c) as u32)) => SceneObservation::Detected(c),
                _ => SceneObservation::Nothing,
            }
        } else if rng.random::<f64>() < p_detect {
            SceneObservation::Detected(target_scene)
        } else if !view.is_empty() && rng.random::<f64>() < params.sensor.false_positive {
            SceneObservation::Detected(scene.grid().cell(view[rng.random_range(0..view.len())] as usize))
        } else {
            SceneObservation::Nothing
        };
        belief.update_with_view(scene.grid(), scene.sensor(), look, &view, obs)?;
        analyses += 1;
        t += params.analysis_seconds;
        let what = match obs {
            SceneObservation::Nothing => "nothing".to_string(),
            SceneObservation::Detected(c) => format!("a detection in ({}, {})", c.x, c.y),
        };
        log(&mut events, t, format!("analyses the scene: {what}; best cell now {:.3}", belief.best().1));
    }
    if declared.is_none() {
        log(&mut events, t, "gives up: out of time or viewpoints".into());
    }
    Ok(MissionReport {
        found: declared.is_some_and(|(c, _)| c == target_scene),
        declared,
        target_scene_cell: target_scene,
        seconds: t,
        distance_m: robot.distance,
        analyses,
        questions,
        goals,
        max_localisation_error_m: robot.max_error,
        events,
    })
}
