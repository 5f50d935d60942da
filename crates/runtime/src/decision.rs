//! The planner's decisions, as library code: [`decide`] takes what the planner knows ([`SearchState`]: the
//! HL belief, the maps, the rooms and what was asked) and the moment ([`DecisionInputs`]: the time, the
//! robot's pose, where teammates are) and returns the next [`Decision`]: declare the target, ask the person
//! about a room or which room it is in, go to a viewpoint, ask for a door to be opened, wait for the map to
//! change, or give up. `vs_planner` turns messages into a state and decisions into publications; nothing
//! here knows the bus.
//!
//! The order of the choice: declare when the best scene cell is sure enough; else ask the question worth
//! most ("is it in room k?", each room once, and with [`PlannerParams::which_room`] "which room?", once),
//! when it is worth asking (by its information against a cost, or by the search seconds it saves against
//! the answer's: [`crate::asking`]; only the robot that speaks to the person); else, when the viewpoints the robot can reach see too little of the belief, wait (asking for a
//! closed door to be opened, once per door) and give up after a while; else go to the reachable viewpoint
//! the scene policy ([`HlPolicy`]) scores best, or give up when none is left or none would bring
//! information.

use hri_bus::msg::Time;
use hri_feedback::{HumanQuery as QueryModel, MoveFeatures, Question};
use hri_nav::{Cell, MapLayout, OccupancyGrid, Pose2};
use hri_search::{
    ConvolutionalPolicy, GreedyInfoGain, GridBelief, KernelFitParams, KernelRegion, LearnedKernel,
    MostLikely, PolicyKernel, SceneContext, SceneMap, ScenePolicy, SensorModel, TravelWeighting,
};
use serde::{Deserialize, Serialize};

use crate::asking::{AskBy, AskParams, SearchModel};
use crate::{Result, param};

/// Which scene policy chooses the next viewpoint (`hri run --hl-policy`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum HlPolicy {
    /// The viewpoint of largest one-step expected information gain, discounted by travel.
    #[default]
    GreedyInfoGain,
    /// The belief convolved with a kernel learned from the exact (SARSOP) solution of a 5x5 region for the
    /// planner's sensor model, discounted by travel; closed doors count through reachability.
    Convolutional,
    /// The most probable reachable cell, travel ignored.
    MostLikely,
}

impl HlPolicy {
    /// Its name on the command line and in `summary.json`.
    pub fn name(self) -> &'static str {
        match self {
            HlPolicy::GreedyInfoGain => "greedy-info-gain",
            HlPolicy::Convolutional => "convolutional",
            HlPolicy::MostLikely => "most-likely",
        }
    }
}

/// The convolutional policy's kernel for a scene sensor: learned from the SARSOP solution of a 5x5 open
/// region ([`KernelRegion`], at most 100 trials so that start-up stays short), as wide as the sensor sees
/// (at most 9x9), fitted to 300 of the exact policy's beliefs. On this project's 2-core machine: 1.4 s for
/// the default range-3 sensor (the region converges in 18 trials), about 4 s for range 1 or 2.
pub fn learn_kernel(sensor: &SensorModel) -> Result<LearnedKernel> {
    let fit =
        KernelFitParams { radius: sensor.range.clamp(1, 4), beliefs: 300, ..KernelFitParams::default() };
    let region = KernelRegion { trials: 100, timeout_s: 60.0, ..KernelRegion::default() };
    Ok(region.learn(sensor, &fit)?.learned)
}

/// The scene policy `policy` names; the convolutional one needs its kernel.
pub fn scene_policy(policy: HlPolicy, kernel: Option<&PolicyKernel>) -> Result<Box<dyn ScenePolicy>> {
    Ok(match policy {
        HlPolicy::GreedyInfoGain => Box::new(GreedyInfoGain::default()),
        HlPolicy::MostLikely => Box::new(MostLikely),
        HlPolicy::Convolutional => {
            let Some(kernel) = kernel else {
                return Err(param("hl_policy", "the convolutional policy needs a kernel (learn_kernel)"));
            };
            Box::new(ConvolutionalPolicy {
                kernel: kernel.clone(),
                travel: TravelWeighting::default(),
                visible_only: true,
            })
        }
    })
}

/// What is known of a person from earlier missions (`hri run --person FILE`): the answers that proved right
/// and wrong, the prior's pseudo-counts included.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PersonRecord {
    /// Answers that proved right, plus the prior's pseudo-counts.
    pub right: f64,
    /// Answers that proved wrong, plus the prior's pseudo-counts.
    pub wrong: f64,
    /// Missions the record has been through.
    #[serde(default)]
    pub missions: u32,
}

impl PersonRecord {
    /// A new person: reliability `prior` worth `strength` answers.
    pub fn new(prior: f64, strength: f64) -> PersonRecord {
        // Rounded to a billionth, so that a record file says `4.0` and not `3.9999999999999996` for 0.4 of 10.
        let count = |x: f64| (x * 1e9).round() / 1e9;
        PersonRecord { right: count(prior * strength), wrong: count((1.0 - prior) * strength), missions: 0 }
    }

    /// The estimated reliability (the posterior mean).
    pub fn reliability(&self) -> f64 {
        self.right / (self.right + self.wrong)
    }

    /// Checks the counts.
    pub fn check(&self) -> Result<()> {
        if !(self.right.is_finite() && self.wrong.is_finite() && self.right > 0.0 && self.wrong > 0.0) {
            return Err(param(
                "person_record",
                format!("right {} and wrong {} must be positive counts", self.right, self.wrong),
            ));
        }
        Ok(())
    }

    /// The record after a mission that settled `right` and `wrong` more answers.
    pub fn after(&self, right: u32, wrong: u32) -> PersonRecord {
        PersonRecord {
            right: self.right + f64::from(right),
            wrong: self.wrong + f64::from(wrong),
            missions: self.missions + 1,
        }
    }
}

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
    /// Prior reliability given to the person (worth 10 answers), unless `person_record` says more.
    pub person_prior: f64,
    /// What earlier missions learned of the person; replaces `person_prior` when given.
    #[serde(default)]
    pub person_record: Option<PersonRecord>,
    /// Questions at most.
    pub max_questions: usize,
    /// Also ask "which room is it in?" (a choice among every room, once a mission) where it is worth
    /// more than any "is it in room k?".
    #[serde(default)]
    pub which_room: bool,
    /// How questions are valued: by information, or by the search seconds they save
    /// ([`crate::asking`]).
    #[serde(default)]
    pub ask: AskParams,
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
    /// Which scene policy chooses the next viewpoint.
    #[serde(default)]
    pub hl_policy: HlPolicy,
    /// A person's answer about a room is settled when the robot's own evidence (what it saw, without any
    /// answer) puts the room's probability at least this high (the answer "yes" was right) or at most one
    /// minus this ("no" was right), and has moved its odds at least `settle_odds`-fold from the prior. The
    /// outcome updates the person's reliability, which re-weighs every answer and the value of asking
    /// (1: answers are never settled). Not with a motion model: the target may have moved since.
    #[serde(default = "default_settle_at")]
    pub settle_at: f64,
    /// See `settle_at`.
    #[serde(default = "default_settle_odds")]
    pub settle_odds: f64,
}

fn default_settle_at() -> f64 {
    0.95
}

fn default_settle_odds() -> f64 {
    10.0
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
            person_record: None,
            max_questions: 3,
            which_room: false,
            ask: AskParams::default(),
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
            hl_policy: HlPolicy::default(),
            settle_at: default_settle_at(),
            settle_odds: default_settle_odds(),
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
        if let Some(r) = &self.person_record {
            r.check()?;
        }
        self.ask.check()?;
        if !(self.settle_at > 0.5 && self.settle_at <= 1.0) {
            return Err(param("settle_at", format!("{} must be in (0.5, 1] (1: never)", self.settle_at)));
        }
        if !(self.settle_odds >= 1.0 && self.settle_odds.is_finite()) {
            return Err(param("settle_odds", format!("{} must be finite and at least 1", self.settle_odds)));
        }
        self.sensor.check()?;
        Ok(())
    }
}

/// How long the planner waits before it looks again at a belief out of reach, seconds.
pub const RECHECK_REACH_S: f64 = 5.0;

/// A room questions are about: its name and the scene cells in it, each with the share of its free map
/// cells that lie in the room (a scene cell across a wall or a doorway is partly in two rooms).
#[derive(Clone, Debug, PartialEq)]
pub struct Room {
    /// Its name in the map layout.
    pub name: String,
    /// `(scene cell index, share)` for every scene cell with free map cells in the room.
    pub shares: Vec<(usize, f64)>,
}

impl Room {
    /// The rooms of `layout` questions can be about (all but the corridor), each with the scene cells of
    /// `scene` (blocks of `block` cells of `map`) that have free map cells in it, and their share.
    pub fn of_layout(layout: &MapLayout, map: &OccupancyGrid, scene: &SceneMap, block: usize) -> Vec<Room> {
        let grid = scene.grid();
        let free_of = |c: Cell| -> Vec<Cell> {
            (c.y * block..((c.y + 1) * block).min(map.height()))
                .flat_map(|y| {
                    (c.x * block..((c.x + 1) * block).min(map.width())).map(move |x| Cell::new(x, y))
                })
                .filter(|f| map.is_free(*f))
                .collect()
        };
        let free: Vec<Vec<Cell>> = (0..grid.len())
            .map(|i| if grid.is_free(grid.cell(i)) { free_of(grid.cell(i)) } else { Vec::new() })
            .collect();
        layout
            .rooms
            .iter()
            .filter(|r| r.name != "corridor")
            .map(|r| {
                let shares = free
                    .iter()
                    .enumerate()
                    .filter(|(_, f)| !f.is_empty())
                    .filter_map(|(i, f)| {
                        let inside = f.iter().filter(|c| r.cells.contains(**c)).count();
                        (inside > 0).then(|| (i, inside as f64 / f.len() as f64))
                    })
                    .collect();
                Room { name: r.name.clone(), shares }
            })
            .collect()
    }

    /// The scene cells mostly in the room (a share of at least a half).
    pub fn cells(&self) -> Vec<usize> {
        self.shares.iter().filter(|(_, f)| *f >= 0.5).map(|(i, _)| *i).collect()
    }

    /// The question "is it in this room?".
    pub fn question(&self) -> Question {
        Question::YesNoShare { text: format!("is it in {}?", self.name), shares: self.shares.clone() }
    }

    /// The room's probability under a belief over the scene cells.
    pub fn mass(&self, probs: &[f64]) -> f64 {
        self.shares.iter().map(|&(i, f)| f * probs.get(i).copied().unwrap_or(0.0)).sum()
    }
}

/// The subject of the question "which room is it in?" (what [`SearchState::asked`] holds once it was
/// asked, and the `human/query`'s subject).
pub const WHICH_ROOM: &str = "which room";

/// The question "which room is it in?": a choice among `rooms` (in their order), each option its scene
/// cells with their shares; the corridor's mass is in none of them.
pub fn which_room(rooms: &[Room]) -> Question {
    Question::ChoiceShare {
        text: "which room is it in?".into(),
        options: rooms.iter().map(|r| r.shares.clone()).collect(),
    }
}

/// What the planner knows when it decides.
#[derive(Clone, Copy)]
pub struct SearchState<'a> {
    /// Its parameters.
    pub params: &'a PlannerParams,
    /// The question model (cost of a question, the person's reliability).
    pub query: &'a QueryModel,
    /// The scene policy that scores viewpoints.
    pub policy: &'a dyn ScenePolicy,
    /// The HL belief over scene cells.
    pub belief: &'a GridBelief,
    /// The scene map of the latest map (its views and sensor model).
    pub scene: &'a SceneMap,
    /// The latest map.
    pub map: &'a OccupancyGrid,
    /// The latest map inflated by the robot's radius: where the robot can stand.
    pub inflated: &'a OccupancyGrid,
    /// The first map, doors as built (a door closed now and open then can be asked about).
    pub built: Option<&'a OccupancyGrid>,
    /// The rooms and doors of the map.
    pub layout: &'a MapLayout,
    /// The rooms questions are about.
    pub rooms: &'a [Room],
    /// The rooms asked about already (by anyone in a team, or told before the start).
    pub asked: &'a [String],
    /// The doors asked about already.
    pub asked_doors: &'a [String],
    /// Scene cells whose viewpoint could not be reached.
    pub unreachable: &'a [usize],
    /// Since when the belief within reach has been too small (`None`: it is not).
    pub out_of_reach_since: Option<Time>,
    /// Whether this robot speaks to the person (alone, or the first of a team).
    pub speaks: bool,
    /// The seconds the person's next answer is expected to take (learned: [`crate::asking::AnswerTimes`]).
    pub answer_s: f64,
}

/// The moment of a decision.
#[derive(Clone, Copy, Debug)]
pub struct DecisionInputs<'a> {
    /// The time now.
    pub now: Time,
    /// The robot's pose in the map.
    pub pose: Pose2,
    /// Scene cells teammates are at or going to (their viewpoints are left to them).
    pub teammates: &'a [Cell],
}

/// The viewpoints within reach see too little of the belief.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OutOfReach {
    /// Since when (now, when it has just happened).
    pub since: Time,
    /// The share of the belief the reachable viewpoints see.
    pub mass: f64,
}

/// Why the search ends without declaring.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GiveUp {
    /// The robot's pose is not on the map.
    OffMap,
    /// The robot stands in an obstacle with no free cell near.
    Stuck,
    /// The belief has been out of reach for `wait_for_reach_s`.
    OutOfReach {
        /// The share within reach.
        mass: f64,
    },
    /// No viewpoint is left that the robot can reach.
    NoViewpoint,
    /// The best reachable viewpoint would bring less than `min_gain`.
    NothingToLearn {
        /// Its expected information, nats.
        best_gain: f64,
    },
}

impl GiveUp {
    /// The reason, as the mission status says it.
    pub fn reason(&self) -> &'static str {
        match self {
            GiveUp::OffMap => "the robot is off the map",
            GiveUp::Stuck => "the robot is stuck in an obstacle",
            GiveUp::OutOfReach { .. } => "the rest of the belief is out of reach",
            GiveUp::NoViewpoint => "no reachable viewpoint",
            GiveUp::NothingToLearn { .. } => "nothing left to learn within reach",
        }
    }

    /// The line the planner logs, if any.
    pub fn log(&self) -> Option<String> {
        match self {
            GiveUp::OffMap | GiveUp::Stuck => None,
            GiveUp::OutOfReach { mass } => Some(format!(
                "gives up: the viewpoints within reach see {:.1}% of the belief; the rest is out of reach",
                100.0 * mass
            )),
            GiveUp::NoViewpoint => Some("gives up: no reachable viewpoint is left".into()),
            GiveUp::NothingToLearn { best_gain } => {
                Some(format!("gives up: the best reachable viewpoint would bring {best_gain:.1e} nats"))
            }
        }
    }
}

/// What the planner does next.
#[derive(Clone, Debug, PartialEq)]
pub enum Decision {
    /// Declare the target in `cell`, whose probability is `probability`.
    Declare {
        /// The scene cell.
        cell: Cell,
        /// Its probability.
        probability: f64,
    },
    /// Ask the person "is it in room `room`?" (an index into [`SearchState::rooms`]).
    Ask {
        /// The room.
        room: usize,
        /// The question's expected information, nats.
        gain: f64,
        /// With [`AskBy::Time`], the search seconds it is expected to save beyond its answer's.
        saves_s: Option<f64>,
    },
    /// Ask the person "which room is it in?", a choice among every room ([`which_room`]).
    AskWhich {
        /// The question's expected information, nats.
        gain: f64,
        /// With [`AskBy::Time`], the search seconds it is expected to save beyond its answer's.
        saves_s: Option<f64>,
    },
    /// Drive to map cell `goal` to look from scene cell `look`.
    GoTo {
        /// The scene cell to look from.
        look: Cell,
        /// Where to stand: its reachable map cell nearest its centre.
        goal: Cell,
    },
    /// The belief is out of reach: ask the person to open `door` (closed now, open as built).
    AskToOpen {
        /// The door's name in the layout.
        door: String,
        /// How far out of reach.
        reach: OutOfReach,
    },
    /// The belief is out of reach: look again in [`RECHECK_REACH_S`].
    Wait {
        /// How far out of reach.
        reach: OutOfReach,
    },
    /// End the search without declaring.
    GiveUp(GiveUp),
}

/// The scene cell of map point `(x, y)`, when it is on the map.
pub fn scene_cell(map: &OccupancyGrid, scene: &SceneMap, block: usize, x: f64, y: f64) -> Option<Cell> {
    let c = map.world_to_cell(x, y)?;
    scene.grid().checked_cell((c.x / block) as i64, (c.y / block) as i64)
}

/// One room's move for a search learner ([`hri_feedback::SearchLearner`]): the room's best viewpoint
/// (the scene policy's travel-discounted choice among the room's candidate cells) and what the learner
/// reads of it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RoomMove {
    /// The scene cell to look from.
    pub look: Cell,
    /// Where to stand.
    pub goal: Cell,
    /// The room's belief mass and the scene policy's preference for the move.
    pub features: MoveFeatures,
}

/// The planner's next decision (see the module's documentation for the order of the choice).
pub fn decide(state: &SearchState<'_>, inputs: &DecisionInputs<'_>) -> Result<Decision> {
    Ok(decide_with_moves(state, inputs, false)?.0)
}

/// [`decide`], and when it goes to a viewpoint and `moves` is set, each room's move
/// ([`SearchState::rooms`] order; `None` where the room has no candidate viewpoint) for a learner to
/// choose among instead.
pub fn decide_with_moves(
    state: &SearchState<'_>,
    inputs: &DecisionInputs<'_>,
    moves: bool,
) -> Result<(Decision, Vec<Option<RoomMove>>)> {
    let decision = |d: Decision| Ok((d, Vec::new()));
    let SearchState { params, belief, scene, inflated, .. } = *state;
    let (best, p) = belief.best();
    if p >= params.declare_at {
        return decision(Decision::Declare { cell: best, probability: p });
    }
    if state.speaks && state.asked.len() < params.max_questions {
        // A person asked the same thing twice answers the same way: each room is asked about once.
        let open: Vec<usize> =
            (0..state.rooms.len()).filter(|&i| !state.asked.contains(&state.rooms[i].name)).collect();
        let mut qs: Vec<Question> = open.iter().map(|&i| state.rooms[i].question()).collect();
        // "Which room?", once a mission (by anyone in a team).
        let which =
            params.which_room && state.rooms.len() > 2 && !state.asked.iter().any(|a| a == WHICH_ROOM);
        if which {
            qs.push(which_room(state.rooms));
        }
        let chosen = match params.ask.by {
            AskBy::Information => state
                .query
                .best_question(belief.probs(), &qs)?
                .filter(|d| d.ask)
                .map(|d| (d.question, d.gain, None)),
            AskBy::Time => {
                let model = SearchModel {
                    params: &params.ask,
                    scene: scene.grid(),
                    rooms: state.rooms,
                    from: (inputs.pose.x, inputs.pose.y),
                };
                let best = model.best_question(state.query, belief.probs(), &qs, state.answer_s)?;
                match best.filter(|(_, v)| *v > 0.0) {
                    Some((k, v)) => Some((k, state.query.information_gain(belief.probs(), &qs[k])?, Some(v))),
                    None => None,
                }
            }
        };
        if let Some((k, gain, saves_s)) = chosen {
            if k == open.len() {
                return decision(Decision::AskWhich { gain, saves_s });
            }
            return decision(Decision::Ask { room: open[k], gain, saves_s });
        }
    }
    let pose = inputs.pose;
    let Some(here) = scene_cell(state.map, scene, params.scene_block, pose.x, pose.y) else {
        return decision(Decision::GiveUp(GiveUp::OffMap));
    };
    // Where the robot can drive, on the fine map inflated by its radius: a viewpoint is a scene cell
    // with a reachable map cell, and the goal is its reachable cell nearest the cell's centre.
    let start = inflated.world_to_cell(pose.x, pose.y).and_then(|c| hri_nav::nearest_free(inflated, c, 20));
    let Some(start) = start else {
        return decision(Decision::GiveUp(GiveUp::Stuck));
    };
    let fine = hri_nav::DistanceField::new(inflated, start);
    let b = params.scene_block;
    let goal_of = |c: Cell| stand_cell(inflated, c, b, |f| fine.reachable(f));
    let goals: Vec<Option<Cell>> = (0..scene.grid().len()).map(|i| goal_of(scene.grid().cell(i))).collect();
    let mut seen = vec![false; scene.grid().len()];
    for i in (0..goals.len()).filter(|&i| goals[i].is_some() && !state.unreachable.contains(&i)) {
        scene.view(scene.grid().cell(i)).iter().for_each(|&j| seen[j as usize] = true);
    }
    let reachable_mass: f64 = belief.probs().iter().zip(&seen).filter(|(_, s)| **s).map(|(p, _)| p).sum();
    // A door that is closed now and open on the map as built, not asked about yet (each door once).
    let closed_door = || {
        let built = state.built.filter(|_| params.ask_for_help)?;
        let door = state.layout.doors.iter().find(|d| {
            !state.asked_doors.contains(&d.name)
                && d.cells.cells().any(|c| built.is_free(c) && !state.map.is_free(c))
        })?;
        Some(door.name.clone())
    };
    if reachable_mass < params.min_reachable_mass {
        let since = state.out_of_reach_since.unwrap_or(inputs.now);
        if inputs.now.secs() - since.secs() >= params.wait_for_reach_s {
            return decision(Decision::GiveUp(GiveUp::OutOfReach { mass: reachable_mass }));
        }
        let reach = OutOfReach { since, mass: reachable_mass };
        if let Some(door) = closed_door() {
            return decision(Decision::AskToOpen { door, reach });
        }
        return decision(Decision::Wait { reach });
    }
    let distances = scene.distances_from(here);
    let ctx_s = SceneContext { scene, belief, distances: &distances };
    let candidate = |i: usize| {
        let c = scene.grid().cell(i);
        !state.unreachable.contains(&i)
            && goals[i].is_some()
            && !inputs.teammates.iter().any(|t| t.chebyshev(c) <= 2)
    };
    let scores = state.policy.scores(&ctx_s);
    let chosen = state.policy.travel().argmax(&ctx_s, |i| if candidate(i) { scores[i] } else { f64::NAN });
    let (Some(look), Some(goal)) = (chosen, chosen.and_then(|c| goals[scene.grid().index(c)])) else {
        return decision(Decision::GiveUp(GiveUp::NoViewpoint));
    };
    // Whatever the policy, the search ends when no candidate viewpoint would teach anything.
    let sum = belief.sum_xlogx();
    let best_gain = (0..scene.grid().len())
        .filter(|&i| candidate(i))
        .map(|i| {
            let c = scene.grid().cell(i);
            belief.information_gain(scene.grid(), scene.sensor(), c, scene.view(c), sum)
        })
        .fold(0.0, f64::max);
    if best_gain < params.min_gain {
        return decision(Decision::GiveUp(GiveUp::NothingToLearn { best_gain }));
    }
    let grid = scene.grid();
    let room_moves = if moves {
        let lowest = (0..grid.len())
            .filter(|&j| candidate(j) && scores[j].is_finite())
            .map(|j| scores[j])
            .fold(f64::INFINITY, f64::min);
        let weighted =
            |i: usize| (scores[i] - lowest) / (1.0 + distances.distance_at(i) / state.policy.travel().scale);
        let best = weighted(grid.index(look)).max(1e-300);
        state
            .rooms
            .iter()
            .map(|room| {
                let cells = room.cells();
                let c = state.policy.travel().argmax(&ctx_s, |i| {
                    if candidate(i) && cells.contains(&i) { scores[i] } else { f64::NAN }
                })?;
                let i = grid.index(c);
                let features = MoveFeatures {
                    mass: room.mass(belief.probs()),
                    preference: (weighted(i) / best).clamp(0.0, 1.0),
                };
                Some(RoomMove { look: c, goal: goals[i]?, features })
            })
            .collect()
    } else {
        Vec::new()
    };
    // With a learner, opening a door is one of its moves: asked for as soon as more of the belief lies
    // out of reach than in the likeliest room within reach (its prior may put the target there), rather
    // than once the reachable belief has run out.
    if moves && state.speaks {
        let best_room = room_moves.iter().flatten().map(|m| m.features.mass).fold(0.0, f64::max);
        if 1.0 - reachable_mass > best_room
            && let Some(door) = closed_door()
        {
            let reach =
                OutOfReach { since: state.out_of_reach_since.unwrap_or(inputs.now), mass: reachable_mass };
            return Ok((Decision::AskToOpen { door, reach }, Vec::new()));
        }
    }
    Ok((Decision::GoTo { look, goal }, room_moves))
}

/// Where the robot stands to look from scene cell `c` (blocks of `block` cells of `grid`): the cell of the
/// block nearest its centre that `ok` accepts (free on the inflated map, reachable, ...).
pub fn stand_cell(
    grid: &hri_nav::OccupancyGrid,
    c: hri_nav::Cell,
    block: usize,
    ok: impl Fn(hri_nav::Cell) -> bool,
) -> Option<hri_nav::Cell> {
    let centre = (c.x * block + block / 2, c.y * block + block / 2);
    (c.y * block..((c.y + 1) * block).min(grid.height()))
        .flat_map(|y| {
            (c.x * block..((c.x + 1) * block).min(grid.width())).map(move |x| hri_nav::Cell::new(x, y))
        })
        .filter(|f| ok(*f))
        .min_by_key(|f| f.x.abs_diff(centre.0).pow(2) + f.y.abs_diff(centre.1).pow(2))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_new_person_s_pseudo_counts_are_written_as_people_read_them() {
        let r = PersonRecord::new(0.6, 10.0);
        assert_eq!((r.right, r.wrong), (6.0, 4.0));
        assert_eq!(serde_json::to_string(&r).unwrap(), r#"{"right":6.0,"wrong":4.0,"missions":0}"#);
        assert!((r.after(3, 1).reliability() - 9.0 / 14.0).abs() < 1e-12);
    }
}
