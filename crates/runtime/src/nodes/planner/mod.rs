use hri_feedback::HumanQuery as QueryModel;
use hri_nav::{Cell, MapLayout, OccupancyGrid, Pose2};
use hri_search::{BeliefExchange, EvidenceMessage, GridBelief, LearnedKernel, SceneMap, ScenePolicy};

mod evidence;
mod learner;
mod person;
mod team;

use learner::PlannerLearner;
pub use learner::{HEADING_TO, SharedLearner, learner_rooms};

use person::Answer;

use super::localiser::{CYCLE, Localiser};
use crate::asking::AnswerTimes;
use crate::decision::{
    Decision, DecisionInputs, HlPolicy, OutOfReach, PersonRecord, PlannerParams, RECHECK_REACH_S, Room,
    SearchState, WHICH_ROOM, decide_with_moves, learn_kernel, scene_cell, scene_policy, which_room,
};
use crate::{Result, param};
use hri_bus::msg::{Capture, Goal, HumanQuery, Message, MissionStatus, Time, VPack};
use hri_bus::{Context, HandlerResult, Interface, Node};

#[derive(Clone, Debug, PartialEq)]
enum State {
    Idle,
    Waiting {
        until: Time,
    },
    Asking {
        id: u64,
        /// The room asked about; `None`: "which room?".
        room: Option<usize>,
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
    /// The scene policy (built when the planner starts: the convolutional one needs its kernel).
    policy: Option<Box<dyn ScenePolicy>>,
    /// The convolutional policy's kernel, when given before the start.
    kernel: Option<LearnedKernel>,
    scene: Option<SceneMap>,
    map: Option<OccupancyGrid>,
    inflated: Option<OccupancyGrid>,
    belief: Option<GridBelief>,
    /// Alone: the belief from what the robot saw, without the person's answers (a team keeps it in its
    /// exchange).
    sensed: Option<GridBelief>,
    /// Every answer the person gave (told before the start, to this robot or, in a team, to anyone).
    answers: Vec<Answer>,
    pose: Localiser,
    rooms: Vec<Room>,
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
    pending_question: Option<(u64, Option<usize>)>,
    /// How long the person's answers took.
    answer_times: AnswerTimes,
    /// The forward view asked for while driving (its capture id and the robot's pose then) and when the
    /// last one was asked for.
    glance: (Option<(u64, Pose2)>, Time),
    /// The search learner that chooses the rooms, when there is one (`hri run --learner`).
    learner: Option<PlannerLearner>,
    /// The learner's prior: a factor per scene cell on the planner's own (uniform) prior.
    prior: Option<Vec<f64>>,
}

/// `probs` times `factors`, cell by cell, normalised (`probs` itself when that leaves nothing).
fn weigh(probs: &[f64], factors: &[f64]) -> Vec<f64> {
    let w: Vec<f64> = probs.iter().zip(factors).map(|(p, f)| p * f).collect();
    let z: f64 = w.iter().sum();
    if z > 0.0 && z.is_finite() { w.iter().map(|x| x / z).collect() } else { probs.to_vec() }
}

/// A planner's side of the team: its index, the evidence exchange, and every answer the person gave anyone.
struct Team {
    index: usize,
    size: usize,
    exchange: Option<BeliefExchange>,
    /// Questions anyone asked: id and room (`None`: "which room?").
    queries: Vec<(u64, Option<usize>)>,
    /// Where the robot is going (told to teammates).
    heading_for: Option<Cell>,
}

/// The name of the one room of a layout without rooms: the whole map.
pub const WHOLE_MAP: &str = "the whole map";

impl Planner {
    /// A planner for `robot` in the office of `layout` (its rooms are what questions are about; a layout
    /// without rooms makes the whole map, when it comes, one room named [`WHOLE_MAP`]).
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
        let record = params.person_record.unwrap_or_else(|| PersonRecord::new(params.person_prior, 10.0));
        let query = QueryModel::new(params.question_cost, 0.5, 1.0)?;
        let query = QueryModel { right: record.right, wrong: record.wrong, ..query };
        Ok(Planner {
            params,
            robot: robot.to_string(),
            layout,
            query,
            policy: None,
            kernel: None,
            scene: None,
            map: None,
            inflated: None,
            belief: None,
            sensed: None,
            answers: Vec::new(),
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
            answer_times: AnswerTimes::default(),
            glance: (None, Time::ZERO),
            learner: None,
            prior: None,
        })
    }

    /// Lets `learner` choose which room's viewpoint to go to (its exploration drawn from `seed`).
    pub fn with_learner(mut self, learner: SharedLearner, seed: u64) -> Planner {
        use rand::SeedableRng;
        self.learner =
            Some(PlannerLearner::new(learner, rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed)));
        self
    }

    /// The convolutional policy's kernel (learned once for every robot of a mission); without it a
    /// convolutional planner learns its own when it starts.
    pub fn with_kernel(mut self, kernel: LearnedKernel) -> Planner {
        self.kernel = Some(kernel);
        self
    }

    /// Builds the scene policy, learning the kernel if it needs one and none was given; says which.
    fn start_policy(&mut self) -> Result<String> {
        let policy = self.params.hl_policy;
        if policy == HlPolicy::Convolutional && self.kernel.is_none() {
            self.kernel = Some(learn_kernel(&self.params.sensor)?);
        }
        self.policy = Some(scene_policy(policy, self.kernel.as_ref().map(|k| &k.kernel))?);
        Ok(match (&self.kernel, policy) {
            (Some(k), HlPolicy::Convolutional) => format!(
                "convolutional, a {0}x{0} kernel learned from the exact solution of a 5x5 region (it picks the exact policy's cell on {1:.1}% of {2} beliefs)",
                k.kernel.side(),
                100.0 * k.info.agreement,
                k.info.beliefs
            ),
            _ => policy.name().to_string(),
        })
    }

    fn id(&mut self) -> u64 {
        self.next_id += 1;
        self.next_id - 1
    }

    fn to_scene(&self, x: f64, y: f64) -> Option<Cell> {
        scene_cell(self.map.as_ref()?, self.scene.as_ref()?, self.params.scene_block, x, y)
    }

    fn end(&mut self, ctx: &mut Context, declared: Option<(Cell, f64)>, reason: &str) -> Result<()> {
        self.state = State::Done;
        self.settle(ctx)?;
        self.learner_end(ctx.now().secs(), declared.map(|(c, _)| c));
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
        let status = MissionStatus {
            declared,
            point,
            analyses: self.analyses,
            reason: reason.to_string(),
            person: self.person(),
        };
        ctx.publish("planner/status", Message::Status(status))?;
        ctx.stop(reason);
        Ok(())
    }

    /// Decides ([`decide`]) on what the planner knows now, and acts on the decision.
    fn decide(&mut self, ctx: &mut Context) -> Result<()> {
        self.spread(ctx.now())?;
        let (Some(belief), Some(scene), Some(pose), Some(map), Some(inflated), Some(policy)) =
            (&self.belief, &self.scene, self.pose.pose(), &self.map, &self.inflated, &self.policy)
        else {
            return Ok(());
        };
        let teammates: Vec<Cell> = self
            .team
            .as_ref()
            .and_then(|t| t.exchange.as_ref())
            .map(|e| e.teammate_positions().collect())
            .unwrap_or_default();
        let state = SearchState {
            params: &self.params,
            query: &self.query,
            policy: policy.as_ref(),
            belief,
            scene,
            map,
            inflated,
            built: self.built.as_ref(),
            layout: &self.layout,
            rooms: &self.rooms,
            asked: &self.asked,
            asked_doors: &self.asked_doors,
            unreachable: &self.unreachable,
            out_of_reach_since: self.out_of_reach_since,
            // In a team one robot speaks to the person (its questions' answers count for all).
            speaks: self.team.as_ref().is_none_or(|t| t.index == 0),
            answer_s: self.answer_times.expected(&self.params.ask),
        };
        let inputs = DecisionInputs { now: ctx.now(), pose, teammates: &teammates };
        let (decision, moves) = decide_with_moves(&state, &inputs, self.learner.is_some())?;
        let decision = self.learned_move(ctx, decision, &moves)?;
        self.act(ctx, decision)
    }

    /// The person's answer `choice` to the question about `room` (`None`: "which room?"), for the log.
    fn said(&self, room: Option<usize>, choice: usize) -> String {
        let name = |k: usize| self.rooms.get(k).map_or("?", |r| r.name.as_str());
        match room {
            None => format!("the person says the {} is in {}", self.params.target, name(choice)),
            Some(r) => format!("the person says {} to {}", if choice == 0 { "yes" } else { "no" }, name(r)),
        }
    }

    /// What a question valued by time is expected to save, for its log line.
    fn saves(&self, saves_s: Option<f64>) -> String {
        saves_s.map_or_else(String::new, |s| {
            format!(
                "; expected to save {s:.1} s of search beyond the {:.1} s an answer takes",
                self.answer_times.expected(&self.params.ask)
            )
        })
    }

    /// Turns a decision into publications and the next state.
    fn act(&mut self, ctx: &mut Context, decision: Decision) -> Result<()> {
        let now = ctx.now();
        match decision {
            Decision::Declare { cell, probability: p } => {
                ctx.log(format!(
                    "declares the target in scene cell ({}, {}) with probability {p:.3}",
                    cell.x, cell.y
                ));
                self.end(ctx, Some((cell, p)), "declared")
            }
            Decision::Ask { room, gain, saves_s } => {
                let id = self.id();
                let name = self.rooms[room].name.clone();
                ctx.log(format!(
                    "asks \"is the {} in {name}?\" (expected gain {gain:.2} nats{})",
                    self.params.target,
                    self.saves(saves_s)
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
                let deadline = now.after(Time::from_secs(self.params.question_timeout_s));
                self.state = State::Asking { id, room: Some(room), deadline };
                Ok(())
            }
            Decision::AskWhich { gain, saves_s } => {
                let id = self.id();
                let target = &self.params.target;
                let saves = self.saves(saves_s);
                ctx.log(format!(
                    "asks \"which room is the {target} in?\" (expected gain {gain:.2} nats{saves})"
                ));
                let q = HumanQuery {
                    id,
                    text: format!("Which room is the {target} in?"),
                    subject: WHICH_ROOM.into(),
                    choices: self.rooms.iter().map(|r| r.name.clone()).collect(),
                    timeout_s: self.params.question_timeout_s,
                };
                ctx.publish("human/query", Message::HumanQuery(q))?;
                self.asked.push(WHICH_ROOM.into());
                let deadline = now.after(Time::from_secs(self.params.question_timeout_s));
                self.state = State::Asking { id, room: None, deadline };
                Ok(())
            }
            Decision::GiveUp(why) => {
                if let Some(line) = why.log() {
                    ctx.log(line);
                }
                self.end(ctx, None, why.reason())
            }
            Decision::Wait { reach } => {
                self.out_of_reach(ctx, reach);
                self.state = State::Waiting { until: now.after(Time::from_secs(RECHECK_REACH_S)) };
                Ok(())
            }
            Decision::AskToOpen { door, reach } => {
                if reach.mass < self.params.min_reachable_mass {
                    self.out_of_reach(ctx, reach);
                } else {
                    ctx.log(format!(
                        "{:.0}% of the belief lies behind closed doors, more than in any room within reach",
                        100.0 * (1.0 - reach.mass)
                    ));
                }
                let id = self.id();
                ctx.log(format!("asks for help: \"could you open {door}?\""));
                let q = HumanQuery {
                    id,
                    text: format!("I cannot reach the rest of my search: could you open {door}?"),
                    subject: format!("open {door}"),
                    choices: vec!["yes".into(), "no".into()],
                    timeout_s: self.params.question_timeout_s,
                };
                ctx.publish("human/query", Message::HumanQuery(q))?;
                self.asked_doors.push(door);
                let deadline = now.after(Time::from_secs(self.params.question_timeout_s));
                self.state = State::AskingHelp { id, deadline };
                Ok(())
            }
            Decision::GoTo { look, goal } => {
                self.out_of_reach_since = None;
                let Some(map) = &self.map else { return Ok(()) };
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
        }
    }

    /// The belief within reach is too small: since when (said the first time).
    fn out_of_reach(&mut self, ctx: &mut Context, reach: OutOfReach) {
        if reach.since == ctx.now() {
            ctx.log(format!(
                "waits: the viewpoints within reach see {:.1}% of the belief; the rest is behind closed doors",
                100.0 * reach.mass
            ));
        }
        self.out_of_reach_since = Some(reach.since);
    }

    fn set_map(&mut self, map: OccupancyGrid) -> Result<()> {
        let scene = SceneMap::from_map(&map, self.params.scene_block, self.params.sensor.clone())?;
        if self.belief.is_none() {
            // A layout without rooms (a robot's map nobody divided): the whole map is one room.
            if self.layout.rooms.is_empty() {
                self.layout = MapLayout::whole(&map, WHOLE_MAP);
            }
            self.layout.check(&map).map_err(|e| {
                param(
                    "layout",
                    format!("{e}: the layout does not fit the robot's map; is it this map's layout?"),
                )
            })?;
            self.rooms = Room::of_layout(&self.layout, &map, &scene, self.params.scene_block);
            let uniform = GridBelief::uniform(scene.grid())?;
            let mut belief = uniform.clone();
            // What the search learner knows of where the target usually is, as the belief's prior.
            if let Some(factors) = self.learned_prior(scene.grid(), &uniform)? {
                belief.set_probs(scene.grid(), &weigh(uniform.probs(), &factors))?;
            }
            if let Some(room) = &self.params.told_room {
                let Some(k) = self.rooms.iter().position(|r| r.name == *room) else {
                    let known: Vec<&str> = self.rooms.iter().map(|r| r.name.as_str()).collect();
                    return Err(param(
                        "told_room",
                        format!("no room `{room}`; the rooms are {}", known.join(", ")),
                    ));
                };
                // The person's word as a yes to "is it in that room?" from someone right `person_prior`
                // of the time.
                let q = self.rooms[k].question();
                let mut probs = belief.probs().to_vec();
                self.query.update(&mut probs, &q, 1)?;
                belief.set_probs(scene.grid(), &probs)?;
                self.asked.push(room.clone());
                self.answers.push(Answer { room: k, yes: true, told: true, which: false, settled: None });
            }
            if let Some(t) = &mut self.team {
                // The exchange holds what the robots saw (a uniform prior); the answers stay apart.
                let mut ex = BeliefExchange::new(t.index, t.size, &uniform);
                // With a motion model the exchange keeps a running belief that spreads, with the answers
                // in it (they fade alike).
                if self.params.target_moves_per_hour > 0.0 {
                    ex = ex.with_motion();
                    if let Some(probs) = ex.running_mut() {
                        probs.copy_from_slice(belief.probs());
                    }
                }
                t.exchange = Some(ex);
            }
            self.sensed = Some(uniform);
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

    fn on_start(&mut self, ctx: &mut Context) -> HandlerResult {
        let policy = self.start_policy()?;
        ctx.log(format!("looking for the {}; scene policy: {policy}", self.params.target));
        Ok(())
    }

    fn on_message(&mut self, ctx: &mut Context, _topic: &str, msg: &Message) -> HandlerResult {
        if self.pose.take(msg) {
            return Ok(());
        }
        match msg {
            Message::Map(m) => self.set_map(m.to_grid()?)?,
            // A teammate's question: its room is asked; its answer will count for everyone.
            Message::HumanQuery(q) if self.team.is_some() => {
                let room = self.rooms.iter().position(|r| r.name == q.subject);
                if room.is_some() || q.subject == WHICH_ROOM {
                    if let Some(t) = &mut self.team {
                        t.queries.push((q.id, room));
                    }
                    if !self.asked.contains(&q.subject) {
                        self.asked.push(q.subject.clone());
                    }
                }
            }
            Message::HumanAnswer(a) if self.judged(ctx, a) => {}
            Message::HumanAnswer(a)
                if self.team.as_ref().is_some_and(|t| t.queries.iter().any(|(id, _)| *id == a.id))
                    && !matches!(self.state, State::Asking { id, .. } if id == a.id) =>
            {
                if let (Some(t), Some(choice)) = (&self.team, a.choice)
                    && let Some(&(_, room)) = t.queries.iter().find(|(id, _)| *id == a.id)
                {
                    self.team_answer(room, choice)?;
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
                        self.rebuild()?;
                        self.settle(ctx)?;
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
                if let State::Asking { deadline, .. } = self.state {
                    // How long the answer took (none: the person did not answer in time).
                    if a.choice.is_some() {
                        let asked = deadline.secs() - self.params.question_timeout_s;
                        self.answer_times.seen.push((ctx.now().secs() - asked).max(0.0));
                    }
                    self.state = State::Idle;
                }
                self.pending_question = None;
                let Some(choice) = a.choice else {
                    ctx.log("no answer");
                    return Ok(());
                };
                if self.team.is_some() {
                    self.team_answer(room, choice)?;
                    ctx.log(self.said(room, choice));
                    return Ok(self.publish_belief(ctx)?);
                }
                // The choices of a yes/no are ["yes", "no"]; the question model's answer 1 is "yes".
                let (Some((q, answer, kept)), Some(b), Some(scene)) =
                    (self.answered(room, choice), &mut self.belief, &self.scene)
                else {
                    return Ok(());
                };
                let mut probs = b.probs().to_vec();
                self.query.update(&mut probs, &q, answer)?;
                b.set_probs(scene.grid(), &probs)?;
                self.answers.push(kept);
                ctx.log(self.said(room, choice));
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
                    ctx.publish("camera/capture", Message::Capture(Capture::turn(id, self.params.views)))?;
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

    fn on_tick(&mut self, ctx: &mut Context) -> HandlerResult {
        if self.state == State::Done {
            return Ok(());
        }
        let now = ctx.now();
        if now.secs() >= self.params.max_seconds {
            ctx.log("gives up: out of time");
            return Ok(self.end(ctx, None, "out of time")?);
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
            ctx.publish("camera/capture", Message::Capture(Capture::turn(id, 1)))?;
        }
        match &mut self.state {
            State::Idle => Ok(self.decide(ctx)?),
            State::Waiting { until } if now >= *until => {
                self.state = State::Idle;
                Ok(self.decide(ctx)?)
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
                Ok(self.analyse(ctx, look, &packs)?)
            }
            _ => Ok(()),
        }
    }
}
