//! The communication layer (CL): teammates share HL evidence over an unreliable channel.
//!
//! A [`BeliefExchange`] keeps a robot's own evidence (the log-likelihood, per cell, of everything it has
//! observed) apart from the latest evidence received from each teammate. Messages ([`EvidenceMessage`])
//! carry the sender's *cumulative own* evidence with a sequence number, so a lost message is made good by
//! the next one, duplicates and late arrivals are ignored (lower or equal sequence), and nothing is counted
//! twice: the belief is `prior · exp(own + Σ_teammates latest)`.
//!
//! When the target may be moved ([`BeliefExchange::with_motion`]), that product no longer holds: old
//! evidence must fade as the belief spreads. The exchange then also keeps a running belief: each own
//! observation and each teammate's *new* evidence (its cumulative evidence minus what was merged from it
//! before) multiply into it when they arrive, and [`BeliefExchange::spread`] mixes it with a distribution of
//! where the target could have been taken. Evidence still counts once (the increments of a sender add up to
//! its latest cumulative evidence, whatever was lost or repeated); it is aged from when it arrived rather
//! than from when it was observed, which differs by the message delay.

use hri_nav::{Cell, OccupancyGrid};
use serde::{Deserialize, Serialize};

use crate::belief::GridBelief;
use crate::error::{Error, Result};
use crate::sensor::{Likelihood, SceneObservation, SensorModel};

/// What a robot sends its teammates.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EvidenceMessage {
    /// Sender id.
    pub sender: usize,
    /// Increases with each message of that sender.
    pub sequence: u64,
    /// Stamp (the sender's clock, e.g. its decision round).
    pub stamp: f64,
    /// The sender's cumulative log-likelihood per cell (its own observations only).
    pub evidence: Vec<f64>,
    /// The sender's scene cell when it sent the message (teammates use it to split the work).
    pub position: Option<Cell>,
}

/// One robot's side of the belief exchange.
#[derive(Clone, Debug)]
pub struct BeliefExchange {
    id: usize,
    prior: Vec<f64>,
    own: Vec<f64>,
    received: Vec<Option<(u64, Vec<f64>)>>,
    positions: Vec<Option<Cell>>,
    sequence: u64,
    /// With a motion model: the running belief (unnormalised probabilities).
    running: Option<Vec<f64>>,
}

impl BeliefExchange {
    /// Robot `id` of a team of `team` robots, with a common prior.
    pub fn new(id: usize, team: usize, prior: &GridBelief) -> Self {
        let n = prior.probs().len();
        Self {
            id,
            prior: prior.probs().to_vec(),
            own: vec![0.0; n],
            received: vec![None; team],
            positions: vec![None; team],
            sequence: 0,
            running: None,
        }
    }

    /// Keeps a running belief for a target that may be moved (see the module's documentation); without
    /// it [`BeliefExchange::spread`] does nothing.
    pub fn with_motion(mut self) -> Self {
        self.running = Some(self.prior.clone());
        self
    }

    /// Multiplies `exp(log_factor)` into the running belief, if any.
    fn multiply(&mut self, log_factor: &[f64]) {
        let Some(run) = &mut self.running else { return };
        let top = log_factor.iter().copied().filter(|l| l.is_finite()).fold(f64::NEG_INFINITY, f64::max);
        if !top.is_finite() {
            return;
        }
        for (p, l) in run.iter_mut().zip(log_factor) {
            *p *= (l - top).exp();
        }
        let sum: f64 = run.iter().sum();
        if sum > 0.0 && sum.is_finite() {
            run.iter_mut().for_each(|p| *p /= sum);
        }
    }

    /// The motion model's step: a share `moved` of the running belief goes to `anywhere` (where the target
    /// could have been taken). Only with [`BeliefExchange::with_motion`]; `moved` outside [0, 1] is an
    /// error.
    pub fn spread(&mut self, moved: f64, anywhere: &GridBelief) -> Result<()> {
        if !(0.0..=1.0).contains(&moved) {
            return Err(Error::Param {
                field: "moved",
                message: format!("{moved} is not a share in [0, 1]"),
            });
        }
        let Some(run) = &mut self.running else { return Ok(()) };
        if anywhere.probs().len() != run.len() {
            return Err(Error::Param {
                field: "anywhere",
                message: format!("{} cells for a belief over {}", anywhere.probs().len(), run.len()),
            });
        }
        let sum: f64 = run.iter().sum();
        for (p, u) in run.iter_mut().zip(anywhere.probs()) {
            *p = (1.0 - moved) * *p / sum.max(f64::MIN_POSITIVE) + moved * u;
        }
        Ok(())
    }

    /// The running belief's probabilities, to update with evidence only this robot has (for example a
    /// person's answer every teammate hears for itself); `None` without a motion model.
    pub fn running_mut(&mut self) -> Option<&mut [f64]> {
        self.running.as_deref_mut()
    }

    /// This robot's id.
    pub fn id(&self) -> usize {
        self.id
    }

    /// Adds one of this robot's own observations.
    pub fn observe(
        &mut self,
        grid: &OccupancyGrid,
        sensor: &SensorModel,
        from: Cell,
        view: &[u32],
        obs: SceneObservation,
    ) -> Result<()> {
        let l = sensor.likelihood(grid, from, view, obs)?;
        self.observe_likelihood(&l);
        Ok(())
    }

    /// Adds one of this robot's own observations as a likelihood already computed (see
    /// [`GridBelief::update_with_likelihood`]).
    pub fn observe_likelihood(&mut self, likelihood: &Likelihood) {
        likelihood.add_log(&mut self.own);
        if self.running.is_some() {
            let mut log = vec![0.0; self.own.len()];
            likelihood.add_log(&mut log);
            self.multiply(&log);
        }
    }

    /// The message to send now (cumulative own evidence, next sequence number, where the robot is).
    pub fn message(&mut self, stamp: f64, position: Option<Cell>) -> EvidenceMessage {
        self.sequence += 1;
        EvidenceMessage {
            sender: self.id,
            sequence: self.sequence,
            stamp,
            evidence: self.own.clone(),
            position,
        }
    }

    /// The last position each teammate reported (`None` for itself and for teammates not heard from).
    pub fn teammate_positions(&self) -> impl Iterator<Item = Cell> + '_ {
        self.positions.iter().flatten().copied()
    }

    /// Takes a teammate's message; returns whether it was new (a higher sequence than any seen from that
    /// sender). Messages from itself, of the wrong size or from unknown senders are ignored.
    pub fn receive(&mut self, message: &EvidenceMessage) -> bool {
        if message.sender == self.id || message.evidence.len() != self.own.len() {
            return false;
        }
        let Some(slot) = self.received.get_mut(message.sender) else { return false };
        if slot.as_ref().is_some_and(|(seq, _)| *seq >= message.sequence) {
            return false;
        }
        // What is new since the last merged message of this sender (all of it the first time).
        let increment: Option<Vec<f64>> = self.running.is_some().then(|| match slot {
            // Equal values add nothing, also where both rule the cell out (-inf - -inf would be NaN).
            Some((_, before)) => message
                .evidence
                .iter()
                .zip(before.iter())
                .map(|(a, b)| if a == b { 0.0 } else { a - b })
                .collect(),
            None => message.evidence.clone(),
        });
        *slot = Some((message.sequence, message.evidence.clone()));
        if let Some(inc) = increment {
            self.multiply(&inc);
        }
        if let Some(p) = self.positions.get_mut(message.sender) {
            *p = message.position;
        }
        true
    }

    /// The merged belief: the prior times the own and the latest received evidence; with a motion model,
    /// the running belief.
    pub fn belief(&self, grid: &OccupancyGrid) -> Result<GridBelief> {
        match &self.running {
            Some(run) if run.iter().sum::<f64>() > 0.0 => GridBelief::from_weights(grid, run),
            Some(_) => Err(Error::EmptyBelief(
                "the team's evidence rules out every cell; start a new exchange (BeliefExchange::new)".into(),
            )),
            None => self.combine(grid, true),
        }
    }

    /// The belief from this robot's own evidence only.
    pub fn own_belief(&self, grid: &OccupancyGrid) -> Result<GridBelief> {
        self.combine(grid, false)
    }

    fn combine(&self, grid: &OccupancyGrid, with_team: bool) -> Result<GridBelief> {
        let mut log: Vec<f64> = self.own.clone();
        if with_team {
            for (_, e) in self.received.iter().flatten() {
                log.iter_mut().zip(e).for_each(|(a, b)| *a += b);
            }
        }
        let top = log
            .iter()
            .zip(&self.prior)
            .filter(|(_, p)| **p > 0.0)
            .map(|(l, _)| *l)
            .fold(f64::NEG_INFINITY, f64::max);
        if !top.is_finite() {
            return Err(Error::EmptyBelief(
                "the team's evidence rules out every cell; start a new exchange (BeliefExchange::new)".into(),
            ));
        }
        let weights: Vec<f64> = log.iter().zip(&self.prior).map(|(l, p)| p * (l - top).exp()).collect();
        GridBelief::from_weights(grid, &weights)
    }
}
