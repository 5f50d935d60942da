//! The planner's search learner (`hri run --learner`). What it learned of where the target usually is
//! (R) becomes the planner's prior: its belief starts from the uniform prior times the learner's factor
//! per room ([`hri_feedback::SearchLearner::prior_factors`], at R's weight), so the scene policy itself
//! goes first where the target usually is and moves on once it has searched there. Whenever the scene
//! policy would go into a room other than the one the learner chose last (the first time, into any
//! room), the learner ([`hri_feedback::SearchLearner`]) chooses which room's best viewpoint to go to,
//! re-ranking the policy's moves by what the person's judgements taught it (H; within the room it chose
//! and through the corridor, the scene policy's moves are followed); the planner says each move aloud
//! ("I'm heading to room 3") so that the person can judge it yes or no, late or not at all, and passes
//! their judgements on. The learner is shared ([`SharedLearner`]): the mission's caller keeps it across
//! missions and writes it to a policy file.

use std::sync::{Arc, Mutex};

use hri_bus::Context;
use hri_bus::msg::{HumanAnswer, HumanQuery, Message};
use hri_feedback::search::SearchLearner;
use hri_feedback::{Method, MoveFeatures};
use rand_xoshiro::Xoshiro256PlusPlus;

use super::Planner;
use crate::decision::{Decision, RoomMove};
use crate::{Result, param};

/// How a move is said aloud to the person: the subject of its `human/query`, then the room's name.
pub const HEADING_TO: &str = "heading to ";

/// The rooms a search learner chooses among in `layout`, in the planner's order: the layout's rooms but
/// the corridor.
pub fn learner_rooms(layout: &hri_nav::MapLayout) -> Vec<String> {
    layout.rooms.iter().map(|r| r.name.clone()).filter(|n| n != "corridor").collect()
}

/// A search learner shared between the missions that use it (and the caller that saves it).
#[derive(Clone, Debug)]
pub struct SharedLearner(pub Arc<Mutex<SearchLearner>>);

impl SharedLearner {
    /// Shares `learner`.
    pub fn new(learner: SearchLearner) -> Self {
        SharedLearner(Arc::new(Mutex::new(learner)))
    }

    /// A copy of the learner now.
    pub fn snapshot(&self) -> SearchLearner {
        self.0.lock().unwrap_or_else(|e| e.into_inner()).clone()
    }

    fn with<T>(&self, f: impl FnOnce(&mut SearchLearner) -> T) -> T {
        f(&mut self.0.lock().unwrap_or_else(|e| e.into_inner()))
    }
}

impl PartialEq for SharedLearner {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.0, &other.0)
    }
}

/// The planner's side of the learner.
pub(super) struct PlannerLearner {
    learner: SharedLearner,
    rng: Xoshiro256PlusPlus,
    /// The ids of the moves said aloud.
    said: Vec<u64>,
    /// The room the learner chose last: the planner's own moves within it are followed.
    room: Option<usize>,
    /// The learner's prior factor per room, said with the first move.
    factors: Vec<f64>,
}

impl PlannerLearner {
    pub(super) fn new(learner: SharedLearner, rng: Xoshiro256PlusPlus) -> Self {
        PlannerLearner { learner, rng, said: Vec::new(), room: None, factors: Vec::new() }
    }
}

impl Planner {
    /// With a learner, its prior for the belief over `grid`: a factor per scene cell, the rooms'
    /// factors ([`SearchLearner::prior_factors`], each room's share of `uniform` its prior share) shared
    /// out by how much of the cell lies in each room (1 for the rest of the cell: the corridor). Kept
    /// for rebuilding the belief.
    pub(super) fn learned_prior(
        &mut self,
        grid: &hri_nav::OccupancyGrid,
        uniform: &hri_search::GridBelief,
    ) -> Result<Option<Vec<f64>>> {
        let Some(l) = &mut self.learner else { return Ok(None) };
        let shares: Vec<f64> = self.rooms.iter().map(|r| r.mass(uniform.probs())).collect();
        let factors =
            l.learner.with(|s| s.prior_factors(&shares)).map_err(|e| param("learner", e.to_string()))?;
        let mut cells = vec![1.0; grid.len()];
        for (room, f) in self.rooms.iter().zip(&factors) {
            for &(i, share) in &room.shares {
                if let Some(c) = cells.get_mut(i) {
                    *c += share * (f - 1.0);
                }
            }
        }
        l.factors = factors;
        self.prior = Some(cells.clone());
        Ok(Some(cells))
    }

    /// Chooses the move with the learner, when there is one and the decision goes to a viewpoint: one of
    /// `moves` (a room's best viewpoint each); says it aloud when the learner listens to the person.
    pub(super) fn learned_move(
        &mut self,
        ctx: &mut Context,
        decision: Decision,
        moves: &[Option<RoomMove>],
    ) -> Result<Decision> {
        let (Some(l), Decision::GoTo { look: policy_look, .. }) = (&mut self.learner, &decision) else {
            return Ok(decision);
        };
        if moves.iter().all(Option::is_none) {
            return Ok(decision);
        }
        // The scene policy's moves are followed within the room the learner chose and through the
        // corridor; the learner chooses the room when the policy would go into another (or at the
        // start), among the others.
        let look_index = self.scene.as_ref().map(|s| s.grid().index(*policy_look));
        let policy_room = self.rooms.iter().position(|r| look_index.is_some_and(|i| r.cells().contains(&i)));
        if policy_room.is_none() || (l.room.is_some() && policy_room == l.room) {
            return Ok(decision);
        }
        let mut features: Vec<Option<MoveFeatures>> = moves.iter().map(|m| m.map(|m| m.features)).collect();
        if let Some(r) = l.room
            && features.iter().enumerate().any(|(k, f)| k != r && f.is_some())
        {
            features[r] = None;
        }
        let (choice, method) = l.learner.with(|s| {
            let c = s.choose(ctx.now().secs(), &features, &mut l.rng);
            (c, s.params().method)
        });
        let choice = choice.map_err(|e| param("learner", e.to_string()))?;
        let Some(m) = moves.get(choice.room).copied().flatten() else { return Ok(decision) };
        if l.room.is_none() && l.factors.iter().any(|f| (f - 1.0).abs() > 1e-9) {
            let said: Vec<String> =
                self.rooms.iter().zip(&l.factors).map(|(r, f)| format!("{} x{f:.2}", r.name)).collect();
            ctx.log(format!("the learner's prior on the rooms: {}", said.join(", ")));
        }
        l.room = Some(choice.room);
        let room = self.rooms[choice.room].name.clone();
        ctx.log(format!(
            "the learner ({}) chooses {room}{}{}",
            method.name(),
            if choice.explored { ", exploring" } else { "" },
            match policy_room {
                Some(k) if k != choice.room => format!(" (the scene policy's move: {})", self.rooms[k].name),
                _ => String::new(),
            }
        ));
        let speaks = self.team.as_ref().is_none_or(|t| t.index == 0);
        if method != Method::ROnly && speaks {
            let id = self.id();
            let q = HumanQuery {
                id,
                text: format!("I'm heading to {room} to look for the {}: good idea?", self.params.target),
                subject: format!("{HEADING_TO}{room}"),
                choices: vec!["yes".into(), "no".into()],
                timeout_s: self.params.question_timeout_s,
            };
            ctx.publish("human/query", Message::HumanQuery(q))?;
            if let Some(l) = &mut self.learner {
                l.said.push(id);
            }
        }
        Ok(Decision::GoTo { look: m.look, goal: m.goal })
    }

    /// A person's judgement of a move said aloud: passed to the learner. `false` when `a` answers
    /// something else.
    pub(super) fn judged(&mut self, ctx: &mut Context, a: &HumanAnswer) -> bool {
        let Some(l) = &mut self.learner else { return false };
        if !l.said.contains(&a.id) {
            return false;
        }
        if let Some(choice) = a.choice {
            let yes = choice == 0;
            l.learner.with(|s| s.judge(ctx.now().secs(), yes));
            ctx.log(format!("the person says {} to the move", if yes { "yes" } else { "no" }));
        }
        true
    }

    /// The mission ends, the target declared in scene cell `declared` or not: the learner learns its last
    /// step and where the target was (the room that holds most of the cell).
    pub(super) fn learner_end(&mut self, now: f64, declared: Option<hri_nav::Cell>) {
        let room = declared.map(|c| {
            let i = self.scene.as_ref().map(|s| s.grid().index(c));
            let share = |r: &crate::decision::Room| {
                r.shares.iter().find(|(j, _)| Some(*j) == i).map_or(0.0, |(_, f)| *f)
            };
            (0..self.rooms.len())
                .filter(|&k| share(&self.rooms[k]) > 0.0)
                .max_by(|&a, &b| share(&self.rooms[a]).total_cmp(&share(&self.rooms[b])))
        });
        if let Some(l) = &mut self.learner {
            l.learner.with(|s| s.end(now, room));
        }
    }
}
