use hri_feedback::{HumanQuery as QueryModel, Question};
use hri_nav::{Cell, MapLayout, OccupancyGrid, Pose2};
use hri_search::{
    BeliefExchange, EvidenceMessage, GridBelief, SceneContext, SceneMap, SceneObservation, SensorModel,
    TravelWeighting,
};
use serde::{Deserialize, Serialize};

use super::{CYCLE, Localiser};
use crate::msg::{BeliefMsg, Capture, Goal, HumanQuery, Message, MissionStatus, Time, VPack};
use crate::{Context, Interface, Node, Result, param};

/// Parameters of the planner.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlannerParams {
    /// The class looked for.
    pub target: String,
    /// Scene cells are blocks of this many map cells.
    pub scene_block: usize,
    /// The HL sensor model (scene cells).
    pub sensor: SensorModel,
    /// Declare the target's cell when its probability reaches this.
    pub declare_at: f64,
    /// Information (nats) a question must be expected to bring to be asked.
    pub question_cost: f64,
    /// Prior reliability given to the person.
    pub person_prior: f64,
    /// Questions at most.
    pub max_questions: usize,
    /// Seconds to wait for an answer.
    pub question_timeout_s: f64,
    /// Give up after this many virtual seconds.
    pub max_seconds: f64,
    /// Images per scene analysis (turning on the spot); 1 with the HL detector model.
    pub views: u32,
    /// Seconds to wait for an analysis before going on with what came.
    pub analysis_timeout_s: f64,
    /// Give up when the best reachable viewpoint is expected to bring less information than this (nats).
    pub min_gain: f64,
    /// Give up when the belief that reachable viewpoints can see falls below this (the rest is out of
    /// reach, for example behind a door that closed).
    pub min_reachable_mass: f64,
    /// The robot's radius (metres): viewpoints are cells the robot fits in and can drive to.
    pub robot_radius: f64,
    /// When the belief within reach is too small, wait this long (seconds) for the map to change (a door
    /// opening) before giving up.
    pub wait_for_reach_s: f64,
    /// When shut off from the rest of the belief by a closed door, ask the person to open it.
    pub ask_for_help: bool,
    /// What a person told the robot before the start: the target is in this room; the prior puts
    /// `person_prior` of the belief there (`None`: a uniform prior).
    pub told_room: Option<String>,
    /// How often people are expected to carry the target elsewhere (per hour; 0: it stays put). The
    /// belief's motion model: before each decision a share `1 - exp(-rate · Δt)` of it spreads uniformly
    /// over the map, so rooms searched long ago come back into play. In a team the exchange keeps a
    /// running belief that spreads alike (`BeliefExchange::with_motion`): teammates' evidence multiplies
    /// in when it arrives, and a person's answers when they come.
    pub target_moves_per_hour: f64,
    /// A detection outside the scene analysis's modelled view (mostly farther: the camera sees up to 8 m):
    /// the 3x3 scene cells around it become this many times as likely as the rest (1: such detections are
    /// ignored).
    #[serde(default = "default_far_ratio")]
    pub far_detection_ratio: f64,
    /// While driving to a viewpoint, ask for one forward camera view this often (virtual seconds; 0: never).
    /// It needs a camera: the HL detector model answers any capture with a whole scene's draw, so
    /// `mission_nodes` sets 0 without images.
    /// The target seen in it updates the belief as a detection beyond the view does
    /// (`far_detection_ratio`), and when that changes the most likely cell the robot re-plans at once.
    #[serde(default = "default_glance")]
    pub glance_every_s: f64,
}

fn default_far_ratio() -> f64 {
    10.0
}

fn default_glance() -> f64 {
    2.0
}

impl Default for PlannerParams {
    fn default() -> Self {
        PlannerParams {
            target: "blue box".into(),
            scene_block: 12,
            sensor: SensorModel { range: 3, detection: vec![0.9, 0.8, 0.6, 0.4], false_positive: 0.03 },
            declare_at: 0.95,
            question_cost: 0.1,
            person_prior: 0.8,
            max_questions: 3,
            question_timeout_s: 30.0,
            max_seconds: 900.0,
            views: 1,
            analysis_timeout_s: 20.0,
            min_gain: 1e-3,
            min_reachable_mass: 0.02,
            robot_radius: 0.2,
            wait_for_reach_s: 120.0,
            told_room: None,
            ask_for_help: true,
            target_moves_per_hour: 0.0,
            far_detection_ratio: default_far_ratio(),
            glance_every_s: default_glance(),
        }
    }
}

impl PlannerParams {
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
        if !(1..=16).contains(&self.views) {
            return Err(param("views", format!("{}: use 1 to 16 images per analysis", self.views)));
        }
        if !(self.wait_for_reach_s >= 0.0 && self.wait_for_reach_s.is_finite()) {
            return Err(param("wait_for_reach_s", format!("{} must be >= 0", self.wait_for_reach_s)));
        }
        if !(self.person_prior > 0.5 && self.person_prior < 1.0) {
            return Err(param("person_prior", format!("{} must be in (0.5, 1)", self.person_prior)));
        }
        if !(self.question_timeout_s > 0.0 && self.analysis_timeout_s > 0.0) {
            return Err(param("question_timeout_s", "timeouts must be positive"));
        }
        if !(self.target_moves_per_hour >= 0.0 && self.target_moves_per_hour <= 3600.0) {
            return Err(param(
                "target_moves_per_hour",
                format!("{} must be in [0, 3600]", self.target_moves_per_hour),
            ));
        }
        if !(self.glance_every_s >= 0.0 && self.glance_every_s.is_finite()) {
            return Err(param(
                "glance_every_s",
                format!("{} must be 0 (never) or positive", self.glance_every_s),
            ));
        }
        if !(self.far_detection_ratio >= 1.0 && self.far_detection_ratio.is_finite()) {
            return Err(param(
                "far_detection_ratio",
                format!("{} must be finite and at least 1", self.far_detection_ratio),
            ));
        }
        self.sensor.check()?;
        Ok(())
    }
}

#[derive(Clone, Debug, PartialEq)]
enum State {
    Idle,
    Waiting {
        until: Time,
    },
    Asking {
        id: u64,
        room: usize,
        deadline: Time,
    },
    AskingHelp {
        id: u64,
        deadline: Time,
    },
    Navigating {
        id: u64,
        look: Cell,
    },
    /// A person called the robot over (`navigation_goals`): the search waits for that goal to end.
    Called {
        id: u64,
    },
    Analysing {
        id: u64,
        look: Cell,
        packs: Vec<VPack>,
        deadline: Time,
    },
    Done,
}

/// `vs_planner`: the HL search. Its belief is over scene cells of the latest `map` (cells cut off by a
/// closed door stay in it but cannot be travelled to); at each decision it declares the target's cell when
/// sure enough, else asks the person "is it in room k?" when the expected information is worth the
/// question, else sends `move_base` to the viewpoint with the best travel-discounted information gain (the
/// greedy policy of `hri-search`) and, on arrival, asks the camera for a capture and updates the belief
/// with the `v_pack`s that answer it. A goal that ends `NotArrived` marks its viewpoint unreachable.
pub struct Planner {
    params: PlannerParams,
    robot: String,
    layout: MapLayout,
    query: QueryModel,
    scene: Option<SceneMap>,
    map: Option<OccupancyGrid>,
    inflated: Option<OccupancyGrid>,
    belief: Option<GridBelief>,
    pose: Localiser,
    rooms: Vec<(String, Vec<usize>)>,
    asked: Vec<String>,
    unreachable: Vec<usize>,
    state: State,
    next_id: u64,
    analyses: usize,
    seq: u64,
    /// Where each detection put the target: its scene cell and map point.
    detections: Vec<(Cell, f64, f64)>,
    out_of_reach_since: Option<Time>,
    /// The first map (doors as built), to tell which doors are closed now.
    built: Option<OccupancyGrid>,
    asked_doors: Vec<String>,
    team: Option<Team>,
    heard_team: bool,
    /// When the motion model last spread the belief.
    spread_at: Option<Time>,
    /// A question whose answer is still to come after a person's call interrupted the wait (id, room).
    pending_question: Option<(u64, usize)>,
    /// The forward view asked for while driving (its capture id and the robot's pose then) and when the
    /// last one was asked for.
    glance: (Option<(u64, Pose2)>, Time),
}

/// Of the detections of `class`, the most probable; of equally probable ones the nearest (its distance is
/// measured best).
pub(crate) fn best_detection<'a>(
    detections: impl IntoIterator<Item = &'a crate::msg::Detection>,
    class: &str,
) -> Option<&'a crate::msg::Detection> {
    detections
        .into_iter()
        .filter(|d| d.class == class)
        .max_by(|a, b| a.probability.total_cmp(&b.probability).then(b.distance.total_cmp(&a.distance)))
}

/// Where a detection puts the object, seen from `pose`.
pub(crate) fn seen_at(pose: Pose2, d: &crate::msg::Detection) -> (f64, f64) {
    let a = pose.yaw + d.bearing;
    (pose.x + d.distance * a.cos(), pose.y + d.distance * a.sin())
}

/// A planner's side of the team: its index, the evidence exchange, and every answer the person gave anyone.
struct Team {
    index: usize,
    size: usize,
    exchange: Option<BeliefExchange>,
    /// Questions anyone asked: id and room.
    queries: Vec<(u64, usize)>,
    /// Answers to them, as (room, answer index of the question model).
    answers: Vec<(usize, usize)>,
    /// Where the robot is going (told to teammates).
    heading_for: Option<Cell>,
}

impl Planner {
    /// A planner for `robot` in the office of `layout` (its rooms are what questions are about).
    pub fn new(params: PlannerParams, layout: MapLayout, robot: &str) -> Result<Planner> {
        params.check()?;
        if let Some(room) = &params.told_room
            && (room == "corridor" || layout.room(room).is_err())
        {
            let known: Vec<&str> =
                layout.rooms.iter().map(|r| r.name.as_str()).filter(|n| *n != "corridor").collect();
            return Err(param(
                "told_room",
                format!("no room `{room}` to look in; the rooms are {}", known.join(", ")),
            ));
        }
        let query = QueryModel::new(params.question_cost, params.person_prior, 10.0)?;
        Ok(Planner {
            params,
            robot: robot.to_string(),
            layout,
            query,
            scene: None,
            map: None,
            inflated: None,
            belief: None,
            pose: Localiser::default(),
            rooms: Vec::new(),
            asked: Vec::new(),
            unreachable: Vec::new(),
            state: State::Idle,
            next_id: 1,
            analyses: 0,
            seq: 0,
            detections: Vec::new(),
            out_of_reach_since: None,
            built: None,
            asked_doors: Vec::new(),
            team: None,
            heard_team: false,
            spread_at: None,
            pending_question: None,
            glance: (None, Time::ZERO),
        })
    }

    /// The motion model: a share `1 - exp(-rate · Δt)` of the belief spreads uniformly over the map's
    /// cells (where a person could have put the target since the last decision).
    fn spread(&mut self, now: Time) -> Result<()> {
        let rate = self.params.target_moves_per_hour / 3600.0;
        let last = self.spread_at.replace(now);
        let (Some(last), Some(belief), Some(scene)) = (last, &mut self.belief, &self.scene) else {
            return Ok(());
        };
        let dt = now.secs() - last.secs();
        if rate <= 0.0 || dt <= 0.0 {
            return Ok(());
        }
        let moved = 1.0 - (-rate * dt).exp();
        let anywhere = GridBelief::uniform(scene.grid())?;
        // A team spreads the running belief of its exchange (the evidence merged so far fades alike).
        if let Some(ex) = self.team.as_mut().and_then(|t| t.exchange.as_mut()) {
            ex.spread(moved, &anywhere)?;
            return self.recompute();
        }
        let probs: Vec<f64> =
            belief.probs().iter().zip(anywhere.probs()).map(|(p, u)| (1.0 - moved) * p + moved * u).collect();
        belief.set_probs(scene.grid(), &probs)?;
        Ok(())
    }

    /// Robot `index` of a team of `size` (`size` > 1): it shares its evidence on `belief`, merges its
    /// teammates' (`hri-search`'s `BeliefExchange`), merges the person's answers to anyone's questions, and
    /// leaves the viewpoints teammates are at or going to to them.
    pub fn in_team(mut self, index: usize, size: usize) -> Planner {
        if size > 1 {
            self.next_id = ((index as u64 + 1) << 32) + 1;
            self.team = Some(Team {
                index,
                size,
                exchange: None,
                queries: Vec::new(),
                answers: Vec::new(),
                heading_for: None,
            });
        }
        self
    }

    /// A person's answer about `room` (1: yes) in team mode: kept to apply on top of the team's evidence,
    /// or, with a motion model, applied once to the exchange's running belief (so that it fades as the
    /// belief spreads); then the belief is recomputed.
    fn team_answer(&mut self, room: usize, answer: usize) -> Result<()> {
        let Some(t) = &mut self.team else { return Ok(()) };
        match t.exchange.as_mut().and_then(|ex| ex.running_mut()) {
            Some(probs) => {
                let q = Question::YesNo { text: String::new(), states: self.rooms[room].1.clone() };
                self.query.update(probs, &q, answer)?;
            }
            None => t.answers.push((room, answer)),
        }
        self.recompute()
    }

    /// The belief from the team's evidence and every answer (team mode).
    fn recompute(&mut self) -> Result<()> {
        let (Some(team), Some(scene)) = (&self.team, &self.scene) else { return Ok(()) };
        let Some(ex) = &team.exchange else { return Ok(()) };
        let mut b = ex.belief(scene.grid())?;
        let mut probs = b.probs().to_vec();
        for &(room, answer) in &team.answers {
            let q = Question::YesNo { text: String::new(), states: self.rooms[room].1.clone() };
            self.query.update(&mut probs, &q, answer)?;
        }
        b.set_probs(scene.grid(), &probs)?;
        self.belief = Some(b);
        Ok(())
    }

    fn id(&mut self) -> u64 {
        self.next_id += 1;
        self.next_id - 1
    }

    fn to_scene(&self, x: f64, y: f64) -> Option<Cell> {
        let (map, scene) = (self.map.as_ref()?, self.scene.as_ref()?);
        let c = map.world_to_cell(x, y)?;
        let b = self.params.scene_block;
        scene.grid().checked_cell((c.x / b) as i64, (c.y / b) as i64)
    }

    fn publish_belief(&mut self, ctx: &mut Context) -> Result<()> {
        let Some(b) = &self.belief else { return Ok(()) };
        self.seq += 1;
        let (index, evidence, position) = match &mut self.team {
            Some(t) => {
                let m = t.exchange.as_mut().map(|e| e.message(ctx.now().secs(), t.heading_for));
                (t.index, m.map(|m| m.evidence).unwrap_or_default(), t.heading_for)
            }
            None => (0, Vec::new(), None),
        };
        let msg = BeliefMsg {
            sender: self.robot.clone(),
            seq: self.seq,
            width: b.width(),
            height: b.height(),
            probs: b.probs().to_vec(),
            index,
            evidence,
            position,
        };
        ctx.publish("belief", Message::Belief(msg))
    }

    fn end(&mut self, ctx: &mut Context, declared: Option<(Cell, f64)>, reason: &str) -> Result<()> {
        self.state = State::Done;
        let point = declared.map(|(c, _)| {
            let near: Vec<(f64, f64)> = self
                .detections
                .iter()
                .filter(|(d, _, _)| d.chebyshev(c) <= 1)
                .map(|&(_, x, y)| (x, y))
                .collect();
            match near.len() {
                0 => self.scene.as_ref().map_or((0.0, 0.0), |s| s.grid().cell_center(c)),
                n => (
                    near.iter().map(|p| p.0).sum::<f64>() / n as f64,
                    near.iter().map(|p| p.1).sum::<f64>() / n as f64,
                ),
            }
        });
        let status = MissionStatus { declared, point, analyses: self.analyses, reason: reason.to_string() };
        ctx.publish("planner/status", Message::Status(status))?;
        ctx.stop(reason);
        Ok(())
    }

    fn decide(&mut self, ctx: &mut Context) -> Result<()> {
        self.spread(ctx.now())?;
        let (Some(belief), Some(scene), Some(pose)) = (&self.belief, &self.scene, self.pose.pose()) else {
            return Ok(());
        };
        let (best, p) = belief.best();
        if p >= self.params.declare_at {
            ctx.log(format!(
                "declares the target in scene cell ({}, {}) with probability {p:.3}",
                best.x, best.y
            ));
            return self.end(ctx, Some((best, p)), "declared");
        }
        // In a team one robot speaks to the person (its questions' answers count for all).
        let speaks = self.team.as_ref().is_none_or(|t| t.index == 0);
        if speaks && self.asked.len() < self.params.max_questions {
            // A person asked the same thing twice answers the same way: each room is asked about once.
            let open: Vec<usize> =
                (0..self.rooms.len()).filter(|&i| !self.asked.contains(&self.rooms[i].0)).collect();
            let qs: Vec<Question> = open
                .iter()
                .map(|&i| Question::YesNo {
                    text: format!("is it in {}?", self.rooms[i].0),
                    states: self.rooms[i].1.clone(),
                })
                .collect();
            if let Some(d) = self.query.best_question(belief.probs(), &qs)?
                && d.ask
            {
                let room = open[d.question];
                let id = self.id();
                let name = self.rooms[room].0.clone();
                ctx.log(format!(
                    "asks \"is the {} in {name}?\" (expected gain {:.2} nats)",
                    self.params.target, d.gain
                ));
                let q = HumanQuery {
                    id,
                    text: format!("Is the {} in {name}?", self.params.target),
                    subject: name.clone(),
                    choices: vec!["yes".into(), "no".into()],
                    timeout_s: self.params.question_timeout_s,
                };
                ctx.publish("human/query", Message::HumanQuery(q))?;
                self.asked.push(name);
                let deadline = ctx.now().after(Time::from_secs(self.params.question_timeout_s));
                self.state = State::Asking { id, room, deadline };
                return Ok(());
            }
        }
        let Some(here) = self.to_scene(pose.x, pose.y) else {
            return self.end(ctx, None, "the robot is off the map");
        };
        let (Some(map), Some(inflated)) = (&self.map, &self.inflated) else { return Ok(()) };
        // Where the robot can drive, on the fine map inflated by its radius: a viewpoint is a scene cell
        // with a reachable map cell, and the goal is its reachable cell nearest the cell's centre.
        let start =
            inflated.world_to_cell(pose.x, pose.y).and_then(|c| hri_nav::nearest_free(inflated, c, 20));
        let Some(start) = start else {
            return self.end(ctx, None, "the robot is stuck in an obstacle");
        };
        let fine = hri_nav::DistanceField::new(inflated, start);
        let b = self.params.scene_block;
        let goal_of = |c: Cell| super::stand_cell(inflated, c, b, |f| fine.reachable(f));
        let goals: Vec<Option<Cell>> =
            (0..scene.grid().len()).map(|i| goal_of(scene.grid().cell(i))).collect();
        let mut seen = vec![false; scene.grid().len()];
        for i in (0..goals.len()).filter(|&i| goals[i].is_some() && !self.unreachable.contains(&i)) {
            scene.view(scene.grid().cell(i)).iter().for_each(|&j| seen[j as usize] = true);
        }
        let reachable_mass: f64 = belief.probs().iter().zip(&seen).filter(|(_, s)| **s).map(|(p, _)| p).sum();
        if reachable_mass < self.params.min_reachable_mass {
            let since = *self.out_of_reach_since.get_or_insert(ctx.now());
            if ctx.now().secs() - since.secs() >= self.params.wait_for_reach_s {
                ctx.log(format!(
                    "gives up: the viewpoints within reach see {:.1}% of the belief; the rest is out of reach",
                    100.0 * reachable_mass
                ));
                return self.end(ctx, None, "the rest of the belief is out of reach");
            }
            if since == ctx.now() {
                ctx.log(format!(
                    "waits: the viewpoints within reach see {:.1}% of the belief; the rest is behind closed doors",
                    100.0 * reachable_mass
                ));
            }
            // Ask for help with a door that is closed now and open on the map as built, once per door.
            if let (true, Some(built), Some(map)) = (self.params.ask_for_help, &self.built, &self.map) {
                let closed = self.layout.doors.iter().find(|d| {
                    !self.asked_doors.contains(&d.name)
                        && d.cells.cells().any(|c| built.is_free(c) && !map.is_free(c))
                });
                if let Some(name) = closed.map(|d| d.name.clone()) {
                    let id = self.id();
                    ctx.log(format!("asks for help: \"could you open {name}?\""));
                    let q = HumanQuery {
                        id,
                        text: format!("I cannot reach the rest of my search: could you open {name}?"),
                        subject: format!("open {name}"),
                        choices: vec!["yes".into(), "no".into()],
                        timeout_s: self.params.question_timeout_s,
                    };
                    ctx.publish("human/query", Message::HumanQuery(q))?;
                    self.asked_doors.push(name);
                    let deadline = ctx.now().after(Time::from_secs(self.params.question_timeout_s));
                    self.state = State::AskingHelp { id, deadline };
                    return Ok(());
                }
            }
            self.state = State::Waiting { until: ctx.now().after(Time::from_secs(5.0)) };
            return Ok(());
        }
        self.out_of_reach_since = None;
        let distances = scene.distances_from(here);
        let ctx_s = SceneContext { scene, belief, distances: &distances };
        let sum = belief.sum_xlogx();
        let unreachable = &self.unreachable;
        let teammates: Vec<Cell> = self
            .team
            .as_ref()
            .and_then(|t| t.exchange.as_ref())
            .map(|e| e.teammate_positions().collect())
            .unwrap_or_default();
        let gain = |i: usize| {
            let c = scene.grid().cell(i);
            if unreachable.contains(&i) || goals[i].is_none() || teammates.iter().any(|t| t.chebyshev(c) <= 2)
            {
                return f64::NAN;
            }
            let c = scene.grid().cell(i);
            belief.information_gain(scene.grid(), scene.sensor(), c, scene.view(c), sum)
        };
        let chosen = TravelWeighting::default().argmax(&ctx_s, gain);
        let (Some(look), Some(goal)) = (chosen, chosen.and_then(|c| goals[scene.grid().index(c)])) else {
            ctx.log("gives up: no reachable viewpoint is left");
            return self.end(ctx, None, "no reachable viewpoint");
        };
        let best_gain = (0..scene.grid().len()).map(gain).filter(|g| g.is_finite()).fold(0.0, f64::max);
        if best_gain < self.params.min_gain {
            ctx.log(format!("gives up: the best reachable viewpoint would bring {best_gain:.1e} nats"));
            return self.end(ctx, None, "nothing left to learn within reach");
        }
        let (x, y) = map.cell_center(goal);
        let id = self.id();
        ctx.log(format!("goes to look from scene cell ({}, {})", look.x, look.y));
        ctx.publish(
            "move_base/goal",
            Message::Goal(Goal {
                id,
                pose: Pose2 { x, y, yaw: 0.0 },
                from: format!("{}/vs_planner", self.robot),
            }),
        )?;
        self.state = State::Navigating { id, look };
        if let Some(t) = &mut self.team {
            t.heading_for = Some(look);
            self.publish_belief(ctx)?;
        }
        Ok(())
    }

    fn analyse(&mut self, ctx: &mut Context, look: Cell, packs: &[VPack]) -> Result<()> {
        let (Some(scene), Some(pose)) = (&self.scene, self.pose.pose()) else { return Ok(()) };
        let view = scene.view(look).to_vec();
        let point = best_detection(packs.iter().flat_map(|p| &p.detections), &self.params.target)
            .map(|d| seen_at(pose, d));
        let mut far = None;
        let obs = match point.and_then(|(x, y)| self.to_scene(x, y).map(|c| (c, x, y))) {
            Some((c, x, y)) if view.contains(&(scene.grid().index(c) as u32)) => {
                self.detections.push((c, x, y));
                SceneObservation::Detected(c)
            }
            // Seen beyond the modelled view: nothing in the view, and evidence for where it was seen.
            Some((c, x, y)) if self.params.far_detection_ratio > 1.0 => {
                self.detections.push((c, x, y));
                far = Some((
                    c,
                    scene.sensor().far_detection(scene.grid(), c, self.params.far_detection_ratio)?,
                ));
                SceneObservation::Nothing
            }
            _ => SceneObservation::Nothing,
        };
        if let Some(ex) = self.team.as_mut().and_then(|t| t.exchange.as_mut()) {
            ex.observe(scene.grid(), scene.sensor(), look, &view, obs)?;
            if let Some((_, l)) = &far {
                ex.observe_likelihood(l);
            }
        }
        let Some(belief) = &mut self.belief else { return Ok(()) };
        belief.update_with_view(scene.grid(), scene.sensor(), look, &view, obs)?;
        if let Some((c, l)) = &far {
            belief
                .update_with_likelihood(l, || format!("a detection in ({}, {}) beyond the view", c.x, c.y))?;
        }
        self.analyses += 1;
        let what = match (obs, far) {
            (SceneObservation::Detected(c), _) => format!("a detection in ({}, {})", c.x, c.y),
            (_, Some((c, _))) => format!("nothing in view, a detection farther in ({}, {})", c.x, c.y),
            _ => "nothing".to_string(),
        };
        ctx.log(format!("analyses the scene: {what}; best cell now {:.3}", belief.best().1));
        self.publish_belief(ctx)
    }

    /// A forward view taken while driving: the target seen in it raises the cells around where it was seen
    /// (as a detection beyond the view does); when the most likely cell changes, the robot re-plans now.
    /// `pose`: where the robot was when it asked for the view (it has driven on since).
    fn glanced(&mut self, ctx: &mut Context, pack: &VPack, pose: Pose2) -> Result<()> {
        let Some(scene) = &self.scene else { return Ok(()) };
        if self.params.far_detection_ratio <= 1.0 {
            return Ok(());
        }
        let Some(d) = best_detection(&pack.detections, &self.params.target) else { return Ok(()) };
        let (x, y) = seen_at(pose, d);
        let Some(c) = self.to_scene(x, y) else { return Ok(()) };
        let l = scene.sensor().far_detection(scene.grid(), c, self.params.far_detection_ratio)?;
        if let Some(ex) = self.team.as_mut().and_then(|t| t.exchange.as_mut()) {
            ex.observe_likelihood(&l);
        }
        let Some(belief) = &mut self.belief else { return Ok(()) };
        let before = belief.best().0;
        belief
            .update_with_likelihood(&l, || format!("the target seen while moving, in ({}, {})", c.x, c.y))?;
        // Not kept for the declared point: a glance sees from afar and on the move, and the analyses that
        // follow place the target better.
        let (after, p) = belief.best();
        ctx.log(format!(
            "sees the {} while moving, around ({x:.1}, {y:.1}) in scene cell ({}, {}); best cell now {p:.3}",
            self.params.target, c.x, c.y
        ));
        self.publish_belief(ctx)?;
        if after != before && matches!(self.state, State::Navigating { .. }) {
            ctx.log("re-plans: the most likely cell changed");
            self.state = State::Idle;
        }
        Ok(())
    }

    fn set_map(&mut self, map: OccupancyGrid) -> Result<()> {
        let scene = SceneMap::from_map(&map, self.params.scene_block, self.params.sensor.clone())?;
        if self.belief.is_none() {
            let b = self.params.scene_block;
            self.rooms = self
                .layout
                .rooms
                .iter()
                .filter(|r| r.name != "corridor")
                .map(|r| {
                    let cells = (0..scene.grid().len())
                        .filter(|&i| {
                            let c = scene.grid().cell(i);
                            r.cells.contains(Cell::new(c.x * b + b / 2, c.y * b + b / 2))
                        })
                        .collect();
                    (r.name.clone(), cells)
                })
                .collect();
            let mut belief = GridBelief::uniform(scene.grid())?;
            if let Some(room) = &self.params.told_room {
                let Some((_, cells)) = self.rooms.iter().find(|(n, _)| n == room) else {
                    let known: Vec<&str> = self.rooms.iter().map(|(n, _)| n.as_str()).collect();
                    return Err(param(
                        "told_room",
                        format!("no room `{room}`; the rooms are {}", known.join(", ")),
                    ));
                };
                // The person's word as a yes to "is it in that room?" from someone right `person_prior`
                // of the time.
                let q = Question::YesNo { text: room.clone(), states: cells.clone() };
                let mut probs = belief.probs().to_vec();
                self.query.update(&mut probs, &q, 1)?;
                belief.set_probs(scene.grid(), &probs)?;
                self.asked.push(room.clone());
            }
            if let Some(t) = &mut self.team {
                let ex = BeliefExchange::new(t.index, t.size, &belief);
                // With a motion model the exchange keeps a running belief that spreads.
                t.exchange =
                    Some(if self.params.target_moves_per_hour > 0.0 { ex.with_motion() } else { ex });
            }
            self.belief = Some(belief);
        }
        self.scene = Some(scene);
        if self.built.is_none() {
            self.built = Some(map.clone());
        }
        self.inflated = Some(hri_nav::inflate(&map, self.params.robot_radius));
        self.map = Some(map);
        Ok(())
    }
}

impl Node for Planner {
    fn name(&self) -> &str {
        "vs_planner"
    }

    fn interface(&self) -> Interface {
        Interface::new(
            if self.team.is_some() {
                &[
                    "map",
                    "tf",
                    "odom",
                    "move_base/result",
                    "v_pack",
                    "human/answer",
                    "human/query",
                    "belief",
                    "navigation_goals",
                ]
            } else {
                &["map", "tf", "odom", "move_base/result", "v_pack", "human/answer", "navigation_goals"]
            },
            &["move_base/goal", "camera/capture", "human/query", "belief", "planner/status"],
            Some(CYCLE),
        )
    }

    fn on_start(&mut self, ctx: &mut Context) -> Result<()> {
        ctx.log(format!("looking for the {}", self.params.target));
        Ok(())
    }

    fn on_message(&mut self, ctx: &mut Context, _topic: &str, msg: &Message) -> Result<()> {
        if self.pose.take(msg) {
            return Ok(());
        }
        match msg {
            Message::Map(m) => self.set_map(m.to_grid()?)?,
            // A teammate's question: its room is asked; its answer will count for everyone.
            Message::HumanQuery(q) if self.team.is_some() => {
                if let Some(room) = self.rooms.iter().position(|(n, _)| *n == q.subject) {
                    if let Some(t) = &mut self.team {
                        t.queries.push((q.id, room));
                    }
                    if !self.asked.contains(&q.subject) {
                        self.asked.push(q.subject.clone());
                    }
                }
            }
            Message::HumanAnswer(a)
                if self.team.as_ref().is_some_and(|t| t.queries.iter().any(|(id, _)| *id == a.id))
                    && !matches!(self.state, State::Asking { id, .. } if id == a.id) =>
            {
                if let (Some(t), Some(choice)) = (&self.team, a.choice)
                    && let Some(&(_, room)) = t.queries.iter().find(|(id, _)| *id == a.id)
                {
                    self.team_answer(room, usize::from(choice == 0))?;
                }
            }
            Message::Belief(b) if b.sender != self.robot => {
                if let Some(ex) = self.team.as_mut().and_then(|t| t.exchange.as_mut()) {
                    let m = EvidenceMessage {
                        sender: b.index,
                        sequence: b.seq,
                        stamp: ctx.now().secs(),
                        evidence: b.evidence.clone(),
                        position: b.position,
                    };
                    let first = ex.teammate_positions().count() == 0 && !self.heard_team;
                    if ex.receive(&m) {
                        if first {
                            ctx.log(format!("merged the team's evidence (first from {})", b.sender));
                        }
                        self.heard_team = true;
                        self.recompute()?;
                    }
                }
            }
            Message::HumanAnswer(a) if matches!(self.state, State::AskingHelp { id, .. } if id == a.id) => {
                ctx.log(match a.choice {
                    Some(0) => "the person will open the door; waiting for it",
                    Some(_) => "the person will not open the door",
                    None => "no answer about the door",
                });
                // The wait for the map to change starts again from the answer.
                self.out_of_reach_since = Some(ctx.now());
                self.state = State::Waiting { until: ctx.now().after(Time::from_secs(5.0)) };
            }
            Message::HumanAnswer(a) => {
                let (id, room) = match self.state {
                    State::Asking { id, room, .. } => (id, room),
                    _ => match self.pending_question {
                        Some(q) => q,
                        None => return Ok(()),
                    },
                };
                if a.id != id {
                    return Ok(());
                }
                if matches!(self.state, State::Asking { .. }) {
                    self.state = State::Idle;
                }
                self.pending_question = None;
                let Some(choice) = a.choice else {
                    ctx.log("no answer");
                    return Ok(());
                };
                let (name, cells) = self.rooms[room].clone();
                let q = Question::YesNo { text: name.clone(), states: cells };
                if self.team.is_some() {
                    self.team_answer(room, usize::from(choice == 0))?;
                } else if let (Some(b), Some(scene)) = (&mut self.belief, &self.scene) {
                    let mut probs = b.probs().to_vec();
                    // The choices are ["yes", "no"]; the question model's answer 1 is "yes".
                    self.query.update(&mut probs, &q, usize::from(choice == 0))?;
                    b.set_probs(scene.grid(), &probs)?;
                }
                ctx.log(format!("the person says {} to {name}", if choice == 0 { "yes" } else { "no" }));
                self.publish_belief(ctx)?;
            }
            // A person calls the robot over: move_base takes their goal (cancelling ours) and the search
            // waits until it ends.
            Message::Goal(g) if self.state != State::Done => {
                ctx.log(format!(
                    "{} calls the robot to ({:.1}, {:.1}); the search waits until it gets there",
                    g.from, g.pose.x, g.pose.y
                ));
                match &self.state {
                    // The answer to a question in flight still counts when it comes.
                    State::Asking { id, room, .. } => self.pending_question = Some((*id, *room)),
                    // The analysis reads the detections from where the robot stands; it is leaving.
                    State::Analysing { look, .. } => {
                        ctx.log(format!("the analysis from scene cell ({}, {}) is dropped", look.x, look.y))
                    }
                    _ => {}
                }
                self.state = State::Called { id: g.id };
            }
            Message::GoalResult(r) if matches!(self.state, State::Called { id } if id == r.id) => {
                ctx.log(format!("the person's call: {:?}; the search goes on", r.result));
                self.state = State::Waiting { until: ctx.now().after(Time::from_secs(1.0)) };
            }
            Message::GoalResult(r) => {
                let State::Navigating { id, look } = self.state else { return Ok(()) };
                if r.id != id {
                    return Ok(());
                }
                ctx.log(format!("navigation: {:?}", r.result));
                if r.result == hri_nav::MoveResult::Arrived {
                    ctx.publish(
                        "camera/capture",
                        Message::Capture(Capture { id, views: self.params.views }),
                    )?;
                    let deadline = ctx.now().after(Time::from_secs(self.params.analysis_timeout_s));
                    self.state = State::Analysing { id, look, packs: Vec::new(), deadline };
                } else {
                    // A cancelled goal says nothing about the viewpoint; one not reached does.
                    if let (Some(scene), hri_nav::MoveResult::NotArrived { .. }) = (&self.scene, &r.result) {
                        self.unreachable.push(scene.grid().index(look));
                    }
                    self.state = State::Waiting { until: ctx.now().after(Time::from_secs(1.0)) };
                }
            }
            Message::VPack(p) if self.glance.0.is_some_and(|(id, _)| id == p.capture_id) => {
                if let Some((_, pose)) = self.glance.0.take() {
                    self.glanced(ctx, p, pose)?;
                }
            }
            Message::VPack(p) => {
                let State::Analysing { id, look, packs, .. } = &mut self.state else { return Ok(()) };
                if p.capture_id != *id {
                    return Ok(());
                }
                packs.push(p.clone());
                if packs.len() as u32 >= self.params.views {
                    let (look, packs) = (*look, std::mem::take(packs));
                    self.state = State::Idle;
                    self.analyse(ctx, look, &packs)?;
                }
            }
            _ => {}
        }
        Ok(())
    }

    fn on_tick(&mut self, ctx: &mut Context) -> Result<()> {
        if self.state == State::Done {
            return Ok(());
        }
        let now = ctx.now();
        if now.secs() >= self.params.max_seconds {
            ctx.log("gives up: out of time");
            return self.end(ctx, None, "out of time");
        }
        // Teammates start one second apart, so that they do not all choose the same first viewpoint.
        if self.team.as_ref().is_some_and(|t| now.secs() < t.index as f64) {
            return Ok(());
        }
        // A forward view while driving; one whose answer never came (a lost image) is given up after
        // the analysis timeout.
        if self.glance.0.is_some() && now.secs() - self.glance.1.secs() >= self.params.analysis_timeout_s {
            self.glance.0 = None;
        }
        if matches!(self.state, State::Navigating { .. })
            && self.params.glance_every_s > 0.0
            && self.glance.0.is_none()
            && now.secs() - self.glance.1.secs() >= self.params.glance_every_s
            && let Some(pose) = self.pose.pose()
        {
            let id = self.id();
            self.glance = (Some((id, pose)), now);
            ctx.publish("camera/capture", Message::Capture(Capture { id, views: 1 }))?;
        }
        match &mut self.state {
            State::Idle => self.decide(ctx),
            State::Waiting { until } if now >= *until => {
                self.state = State::Idle;
                self.decide(ctx)
            }
            State::Asking { deadline, .. } | State::AskingHelp { deadline, .. } if now >= *deadline => {
                ctx.log("no answer in time");
                self.state = State::Idle;
                Ok(())
            }
            State::Analysing { look, packs, deadline, .. } if now >= *deadline => {
                let (look, packs) = (*look, std::mem::take(packs));
                ctx.log(format!("analysis timed out with {} of {} images", packs.len(), self.params.views));
                self.state = State::Idle;
                self.analyse(ctx, look, &packs)
            }
            _ => Ok(()),
        }
    }
}
