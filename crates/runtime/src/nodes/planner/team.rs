//! The planner's side of a team: sharing evidence on `belief`, merging teammates' and the person's
//! answers to anyone's questions, and the motion model's spreading of the running belief.

use hri_bus::Context;
use hri_bus::msg::{BeliefMsg, Message, Time};
use hri_search::GridBelief;

use super::{Planner, Team};
use crate::Result;

impl Planner {
    /// The motion model: a share `1 - exp(-rate · Δt)` of the belief spreads uniformly over the map's
    /// cells (where a person could have put the target since the last decision).
    pub(super) fn spread(&mut self, now: Time) -> Result<()> {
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
            return self.rebuild();
        }
        let probs: Vec<f64> =
            belief.probs().iter().zip(anywhere.probs()).map(|(p, u)| (1.0 - moved) * p + moved * u).collect();
        belief.set_probs(scene.grid(), &probs)?;
        if let Some(sensed) = &mut self.sensed {
            let probs: Vec<f64> = sensed
                .probs()
                .iter()
                .zip(anywhere.probs())
                .map(|(p, u)| (1.0 - moved) * p + moved * u)
                .collect();
            sensed.set_probs(scene.grid(), &probs)?;
        }
        Ok(())
    }

    /// Robot `index` of a team of `size` (`size` > 1): it shares its evidence on `belief`, merges its
    /// teammates' (`hri-search`'s `BeliefExchange`), merges the person's answers to anyone's questions, and
    /// leaves the viewpoints teammates are at or going to to them.
    pub fn in_team(mut self, index: usize, size: usize) -> Planner {
        if size > 1 {
            self.next_id = ((index as u64 + 1) << 32) + 1;
            self.team = Some(Team { index, size, exchange: None, queries: Vec::new(), heading_for: None });
        }
        self
    }

    /// A person's answer `choice` about `room` ("yes" 0, "no" 1) or to "which room?" (`room` `None`:
    /// the room named) in team mode: kept to apply on top of the team's evidence, or, with a motion
    /// model, applied once to the exchange's running belief as well (so that it fades as the belief
    /// spreads); then the belief is recomputed.
    pub(super) fn team_answer(&mut self, room: Option<usize>, choice: usize) -> Result<()> {
        let Some((q, answer, a)) = self.answered(room, choice) else { return Ok(()) };
        let Some(t) = &mut self.team else { return Ok(()) };
        if let Some(probs) = t.exchange.as_mut().and_then(|ex| ex.running_mut()) {
            self.query.update(probs, &q, answer)?;
        }
        self.answers.push(a);
        self.rebuild()
    }

    pub(super) fn publish_belief(&mut self, ctx: &mut Context) -> Result<()> {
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
        Ok(ctx.publish("belief", Message::Belief(msg))?)
    }
}
