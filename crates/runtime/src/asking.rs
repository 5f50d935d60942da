//! What a question to the person is worth in seconds ([`SearchModel::question_value_s`]): the search time it is
//! expected to save, less the time the answer takes.
//!
//! The search time under a belief is a small model of the robot's own search ([`expected_search_s`]): it
//! visits the rooms (and, as one more place, the rest of the belief: the corridor) greedily by mass per
//! second of travel and look, each visit finding the target when it is there; the expected time is the sum
//! over places of their mass times the time at which they are visited. A question's value is that time
//! now less its expectation over the answers (their probabilities and the beliefs after each, by the
//! person's learned reliability: [`hri_feedback::HumanQuery`]) less the seconds an answer takes, which the
//! planner learns from the answers it gets ([`AnswerTimes`]).
//!
//! ```
//! use hri_runtime::asking::{AskParams, expected_search_s};
//!
//! // Two places, 10 m and 2 m away; most of the mass in the far one.
//! let p = AskParams::default();
//! let t = expected_search_s(&p, (0.0, 0.0), &[(10.0, 0.0), (2.0, 0.0)], &[0.8, 0.2]);
//! assert!(t > 0.0);
//! // Knowing it is in the near one is worth the drive to the far one.
//! assert!(expected_search_s(&p, (0.0, 0.0), &[(10.0, 0.0), (2.0, 0.0)], &[0.0, 1.0]) < t);
//! ```

use hri_feedback::{HumanQuery, Question};
use hri_nav::OccupancyGrid;
use serde::{Deserialize, Serialize};

use crate::decision::Room;
use crate::{Result, param};

/// How the planner values a question.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum AskBy {
    /// By its expected information (nats) against `PlannerParams::question_cost`.
    #[default]
    Information,
    /// By the search seconds it is expected to save against the seconds its answer takes
    /// ([`SearchModel::question_value_s`]).
    Time,
}

impl AskBy {
    /// Its name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            AskBy::Information => "information",
            AskBy::Time => "time",
        }
    }
}

/// The search-time model's parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct AskParams {
    /// How questions are valued.
    pub by: AskBy,
    /// The seconds an answer is expected to take before any came (worth [`AskParams::prior_answers`]).
    pub answer_s: f64,
    /// How many answers the prior answer time weighs.
    pub prior_answers: f64,
    /// The robot's speed over the ground on its way between rooms, m/s (below `move_base`'s top speed:
    /// turns, doorways).
    pub speed_mps: f64,
    /// Paths between rooms are this many times the straight line.
    pub detour: f64,
    /// Seconds a look in a place takes (the analysis turning on the spot).
    pub look_s: f64,
}

impl Default for AskParams {
    fn default() -> Self {
        AskParams {
            by: AskBy::Information,
            answer_s: 8.0,
            prior_answers: 2.0,
            speed_mps: 0.35,
            detour: 1.4,
            look_s: 2.0,
        }
    }
}

impl AskParams {
    /// Checks the fields; the error names the bad one.
    pub fn check(&self) -> Result<()> {
        for (name, v) in [
            ("ask.answer_s", self.answer_s),
            ("ask.prior_answers", self.prior_answers),
            ("ask.speed_mps", self.speed_mps),
            ("ask.look_s", self.look_s),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(param(name, format!("{v} must be a finite number, 0 or more")));
            }
        }
        if self.speed_mps <= 0.0 {
            return Err(param("ask.speed_mps", "the robot must move: use a positive speed"));
        }
        if !(self.detour >= 1.0 && self.detour.is_finite()) {
            return Err(param("ask.detour", format!("{} must be at least 1", self.detour)));
        }
        Ok(())
    }
}

/// The seconds the person's answers took, learned from the answers: the mean of what came, with the prior
/// worth a few answers.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct AnswerTimes {
    /// Seconds each answer took.
    pub seen: Vec<f64>,
}

impl AnswerTimes {
    /// The expected seconds of the next answer.
    pub fn expected(&self, p: &AskParams) -> f64 {
        (p.answer_s * p.prior_answers + self.seen.iter().sum::<f64>())
            / (p.prior_answers + self.seen.len() as f64).max(1e-9)
    }
}

/// The expected seconds to find the target from `from` (metres) when it is at place `k` (metres) with
/// probability `masses[k]` (the rest: nowhere the robot looks), visiting the places greedily by mass per
/// second of travel and look.
pub fn expected_search_s(p: &AskParams, from: (f64, f64), places: &[(f64, f64)], masses: &[f64]) -> f64 {
    let n = places.len().min(masses.len());
    let mut left: Vec<usize> = (0..n).filter(|&k| masses[k] > 0.0).collect();
    let (mut at, mut t, mut expected) = (from, 0.0, 0.0);
    let cost =
        |a: (f64, f64), b: (f64, f64)| (a.0 - b.0).hypot(a.1 - b.1) * p.detour / p.speed_mps + p.look_s;
    while !left.is_empty() {
        let best = (0..left.len())
            .max_by(|&i, &j| {
                let v = |k: usize| masses[left[k]] / cost(at, places[left[k]]).max(1e-9);
                v(i).total_cmp(&v(j))
            })
            .unwrap_or(0);
        let k = left.swap_remove(best);
        t += cost(at, places[k]);
        expected += masses[k] * t;
        at = places[k];
    }
    expected
}

/// The places of the search model: each room's centre (its scene cells' centres weighed by their share
/// in it and their probability, or by share alone where the room holds none) with its mass, then the rest
/// of the belief as one more place.
pub fn places(scene: &OccupancyGrid, rooms: &[Room], probs: &[f64]) -> (Vec<(f64, f64)>, Vec<f64>) {
    let mut inside = vec![0.0; probs.len()];
    let mut at = Vec::with_capacity(rooms.len() + 1);
    let mut masses = Vec::with_capacity(rooms.len() + 1);
    let centre = |weights: &mut dyn Iterator<Item = (usize, f64)>| {
        let (mut x, mut y, mut w) = (0.0, 0.0, 0.0);
        for (i, f) in weights {
            let (cx, cy) = scene.cell_center(scene.cell(i));
            (x, y, w) = (x + f * cx, y + f * cy, w + f);
        }
        (w > 0.0).then(|| (x / w, y / w))
    };
    for r in rooms {
        for &(i, f) in &r.shares {
            if let Some(v) = inside.get_mut(i) {
                *v += f;
            }
        }
        let p = |i: usize| probs.get(i).copied().unwrap_or(0.0);
        let c = centre(&mut r.shares.iter().map(|&(i, f)| (i, f * p(i))))
            .or_else(|| centre(&mut r.shares.iter().copied()))
            .unwrap_or((0.0, 0.0));
        at.push(c);
        masses.push(r.mass(probs));
    }
    let rest: Vec<(usize, f64)> = probs
        .iter()
        .enumerate()
        .map(|(i, p)| (i, p * (1.0 - inside[i]).max(0.0)))
        .filter(|(_, w)| *w > 0.0)
        .collect();
    if let Some(c) = centre(&mut rest.iter().copied()) {
        at.push(c);
        masses.push(rest.iter().map(|(_, w)| w).sum());
    }
    (at, masses)
}

/// The search-time model of one moment: the robot at `from` (metres) among `rooms` of the scene grid.
#[derive(Clone, Copy)]
pub struct SearchModel<'a> {
    /// Its parameters.
    pub params: &'a AskParams,
    /// The scene grid (its cell centres in metres).
    pub scene: &'a OccupancyGrid,
    /// The rooms questions are about.
    pub rooms: &'a [Room],
    /// Where the robot is.
    pub from: (f64, f64),
}

impl SearchModel<'_> {
    /// The expected seconds to find the target under the belief `probs` over scene cells.
    pub fn expected_s(&self, probs: &[f64]) -> f64 {
        let (at, m) = places(self.scene, self.rooms, probs);
        expected_search_s(self.params, self.from, &at, &m)
    }

    /// What asking `q` is worth, seconds: the search time it is expected to save (its expectation over
    /// the answers, at the person's reliability in `query`) less `answer_s`. Positive: worth asking.
    pub fn question_value_s(
        &self,
        query: &HumanQuery,
        probs: &[f64],
        q: &Question,
        answer_s: f64,
    ) -> Result<f64> {
        Ok(self.expected_s(probs) - self.expected_after_s(query, probs, q)? - answer_s)
    }

    /// The candidate worth most ([`SearchModel::question_value_s`]: index and seconds), the search time
    /// now computed once for all of them; `None` when there is none.
    pub fn best_question(
        &self,
        query: &HumanQuery,
        probs: &[f64],
        candidates: &[Question],
        answer_s: f64,
    ) -> Result<Option<(usize, f64)>> {
        let now = self.expected_s(probs);
        let mut best: Option<(usize, f64)> = None;
        for (k, q) in candidates.iter().enumerate() {
            let v = now - self.expected_after_s(query, probs, q)? - answer_s;
            if best.is_none_or(|(_, b)| v > b) {
                best = Some((k, v));
            }
        }
        Ok(best)
    }

    /// The expected search seconds once `q` is answered: over its answers, by their probabilities.
    fn expected_after_s(&self, query: &HumanQuery, probs: &[f64], q: &Question) -> Result<f64> {
        let chances = query.answer_probabilities(probs, q)?;
        let mut after = 0.0;
        for (a, chance) in chances.iter().enumerate().filter(|(_, c)| **c > 1e-12) {
            let mut b = probs.to_vec();
            query.update(&mut b, q, a)?;
            after += chance * self.expected_s(&b);
        }
        Ok(after)
    }
}
