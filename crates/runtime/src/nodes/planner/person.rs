//! The person as a sensor whose reliability the planner learns: every answer is kept, and when what the
//! robot sees later settles one (its own evidence, without any answer, is sure about the room and has moved
//! the room's odds far from the prior), the outcome updates the person's reliability; the belief is then
//! rebuilt from the evidence and every answer at the new reliability, and later questions are valued with
//! it.

use hri_bus::Context;
use hri_bus::msg::PersonReliability;
use hri_feedback::Question;
use hri_search::GridBelief;

use super::Planner;
use crate::Result;

/// A person's answer about a room.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Answer {
    /// The room (an index into the planner's rooms).
    pub room: usize,
    /// "Yes, it is there".
    pub yes: bool,
    /// Told before the start rather than asked.
    pub told: bool,
    /// The answer to "which room?" (naming `room`), rather than a yes or no about it.
    pub which: bool,
    /// Whether it proved right, once settled.
    pub settled: Option<bool>,
}

impl Answer {
    /// The question model's answer index (1: yes).
    fn index(&self) -> usize {
        usize::from(self.yes)
    }
}

fn odds(p: f64) -> f64 {
    p / (1.0 - p).max(1e-300)
}

impl Planner {
    /// The person's answer `choice` to the question about `room` (`None`: "which room?"): the question,
    /// the question model's answer (a yes/no's 1 is "yes", its choice 0), and the answer to keep; `None`
    /// for a room or choice the planner does not have.
    pub(super) fn answered(&self, room: Option<usize>, choice: usize) -> Option<(Question, usize, Answer)> {
        let n = self.rooms.len();
        match room {
            Some(r) if r < n => Some((
                self.rooms[r].question(),
                usize::from(choice == 0),
                Answer { room: r, yes: choice == 0, told: false, which: false, settled: None },
            )),
            None if choice < n => Some((
                super::which_room(&self.rooms),
                choice,
                Answer { room: choice, yes: true, told: false, which: true, settled: None },
            )),
            _ => None,
        }
    }

    /// Whether answers can be settled and re-weighed: not with a motion model (the target may have moved
    /// since the answer, and old answers fade with the belief).
    fn settles(&self) -> bool {
        self.params.target_moves_per_hour <= 0.0 && self.params.settle_at < 1.0
    }

    /// The belief from what the robot (and, in a team, its teammates) saw, without any answer.
    fn sensed(&self) -> Result<Option<GridBelief>> {
        match (&self.team, &self.scene) {
            (Some(t), Some(scene)) => match &t.exchange {
                Some(ex) => Ok(Some(ex.belief(scene.grid())?)),
                None => Ok(None),
            },
            (None, _) => Ok(self.sensed.clone()),
            _ => Ok(None),
        }
    }

    /// The belief from the evidence and every answer at the person's reliability now (without a motion
    /// model; with one, the answers are in the running belief already and are not re-weighed).
    pub(super) fn rebuild(&mut self) -> Result<()> {
        let (Some(sensed), Some(scene)) = (self.sensed()?, &self.scene) else { return Ok(()) };
        let mut probs = match &self.prior {
            Some(factors) => super::weigh(sensed.probs(), factors),
            None => sensed.probs().to_vec(),
        };
        if self.params.target_moves_per_hour <= 0.0 {
            for a in &self.answers {
                if a.which {
                    self.query.update(&mut probs, &super::which_room(&self.rooms), a.room)?;
                } else {
                    let q = self.rooms[a.room].question();
                    self.query.update(&mut probs, &q, a.index())?;
                }
            }
        }
        let mut b = sensed;
        b.set_probs(scene.grid(), &probs)?;
        self.belief = Some(b);
        Ok(())
    }

    /// Settles the answers the evidence now decides, updates the person's reliability with each, and when
    /// it changed, rebuilds the belief.
    pub(super) fn settle(&mut self, ctx: &mut Context) -> Result<()> {
        if !self.settles() || self.answers.iter().all(|a| a.settled.is_some()) {
            return Ok(());
        }
        let (Some(sensed), Some(scene)) = (self.sensed()?, &self.scene) else { return Ok(()) };
        let prior = GridBelief::uniform(scene.grid())?;
        let mass = |b: &GridBelief, room: usize| self.rooms[room].mass(b.probs());
        let (at, factor) = (self.params.settle_at, self.params.settle_odds);
        let mut changed = false;
        for k in 0..self.answers.len() {
            let a = &self.answers[k];
            if a.settled.is_some() {
                continue;
            }
            let (p, p0) = (mass(&sensed, a.room), mass(&prior, a.room));
            let ratio = odds(p) / odds(p0).max(1e-300);
            let truth = if p >= at && ratio >= factor {
                true
            } else if p <= 1.0 - at && ratio <= 1.0 / factor {
                false
            } else {
                continue;
            };
            let right = truth == a.yes;
            let before = self.query.reliability();
            self.query.record_outcome(right);
            self.answers[k].settled = Some(right);
            changed = true;
            let a = &self.answers[k];
            let name = &self.rooms[a.room].name;
            let (said, about) = match (a.which, a.told, a.yes) {
                (true, ..) => (format!("\"{name}\""), "to \"which room?\"".to_string()),
                (false, told, yes) => (
                    format!("\"{}\"", if yes { "yes" } else { "no" }),
                    format!("{} {name}", if told { "told before the start about" } else { "to" }),
                ),
            };
            ctx.log(format!(
                "the person's {said} {about} proved {}: what the robot saw puts the {} there with probability {p:.3} (prior {p0:.3}); the person's reliability {before:.3} -> {:.3}",
                if right { "right" } else { "wrong" },
                self.params.target,
                self.query.reliability()
            ));
        }
        if changed {
            self.rebuild()?;
        }
        Ok(())
    }

    /// What the planner learned of the person, for the mission status (`None` when nobody answered).
    pub(super) fn person(&self) -> Option<PersonReliability> {
        if self.answers.is_empty() {
            return None;
        }
        let count = |right: bool| self.answers.iter().filter(|a| a.settled == Some(right)).count() as u32;
        Some(PersonReliability {
            prior: self.params.person_record.map_or(self.params.person_prior, |r| r.reliability()),
            learned: self.query.reliability(),
            right: count(true),
            wrong: count(false),
        })
    }
}
