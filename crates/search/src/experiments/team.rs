//! `hri search experiment team`: belief sharing lets a team localise a target with less travel than ad-hoc
//! collaboration, despite an unreliable channel.
//!
//! A 20x20 open grid, 2 or 3 robots starting in drawn cells, the target in a drawn cell, a uniform prior.
//! Every round each robot that does not yet know where the target is moves to a cell chosen by one-step
//! information gain (with the travel discount) and analyses the scene. A robot knows the target when its
//! belief's most probable cell reaches the accuracy; it then broadcasts `found` (again every round, as
//! messages may be lost), and a teammate that receives it stops too. The episode ends when every robot has stopped; we report the team's total path
//! length.
//!
//! - `belief_sharing`: after each analysis a robot sends its cumulative evidence and its position
//!   ([`BeliefExchange`]) to every teammate and plans on the merged belief, leaving to a teammate the cells
//!   nearer to that teammate's last reported position.
//! - `ad_hoc`: the grid is split into vertical strips, one per robot; a robot searches its own strip on its
//!   own evidence (anywhere once its strip holds under 5% of its belief) and shares only `found`.
//!
//! The channel drops each message with the loss probability, delays it by 1 to `1 + max_delay` rounds and
//! duplicates it with `duplicate` probability.

use hri_nav::{Cell, DistanceField, OccupancyGrid};
use hri_pomdp::episode_rng;
use rand::RngExt;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::{ExperimentOutput, Progress, Row};
use crate::belief::GridBelief;
use crate::error::{Result, param};
use crate::policy::{SceneContext, TravelWeighting};
use crate::scene::SceneMap;
use crate::sensor::SensorModel;
use crate::team::{BeliefExchange, EvidenceMessage};

/// Configuration of the team experiment.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TeamExperiment {
    /// Side of the square grid.
    pub size: usize,
    /// Team sizes.
    pub robots: Vec<usize>,
    /// Message loss probabilities.
    pub losses: Vec<f64>,
    /// Extra delay of a message, in rounds (uniform in 0..=max_delay).
    pub max_delay: usize,
    /// Probability that a delivered message arrives twice.
    pub duplicate: f64,
    /// Trials per point.
    pub trials: usize,
    /// Accuracy at which a robot declares the target found.
    pub accuracy: f64,
    /// Longest episode, rounds.
    pub max_rounds: usize,
    /// Scene sensor.
    pub sensor: SensorModel,
    /// Travel discount of the scene choice.
    pub travel: TravelWeighting,
    /// Seed.
    pub seed: u64,
}

impl Default for TeamExperiment {
    fn default() -> Self {
        TeamExperiment {
            size: 20,
            robots: vec![2, 3],
            losses: vec![0.0, 0.2, 0.5],
            max_delay: 2,
            duplicate: 0.1,
            trials: 500,
            accuracy: 0.9,
            max_rounds: 300,
            sensor: SensorModel::default(),
            travel: TravelWeighting::default(),
            seed: 1,
        }
    }
}

/// One trial's result.
#[derive(Clone, Copy, Debug)]
struct TeamRun {
    distance: f64,
    rounds: usize,
    correct: bool,
}

enum Payload {
    Evidence(EvidenceMessage),
    Found(Cell),
}

struct Envelope {
    deliver: usize,
    to: usize,
    payload: Payload,
}

impl TeamExperiment {
    /// A small configuration for smoke tests.
    pub fn quick() -> Self {
        TeamExperiment { trials: 40, ..Self::default() }
    }

    /// Checks the fields; the error names the bad one.
    pub fn check(&self) -> Result<()> {
        if self.size < 2 {
            return Err(param("size", "must be at least 2"));
        }
        if self.robots.is_empty() || self.robots.iter().any(|&r| r == 0 || r > self.size) {
            return Err(param("robots", "team sizes from 1 to the grid side"));
        }
        if self.losses.is_empty() || self.losses.iter().any(|l| !(0.0..=1.0).contains(l)) {
            return Err(param("losses", "probabilities in [0, 1]"));
        }
        if !(0.0..=1.0).contains(&self.duplicate) {
            return Err(param("duplicate", "a probability"));
        }
        if !(0.0..1.0).contains(&self.accuracy) {
            return Err(param("accuracy", "in [0, 1)"));
        }
        if self.trials == 0 || self.max_rounds == 0 {
            return Err(param("trials", "trials and max_rounds must be at least 1"));
        }
        self.sensor.check()?;
        self.travel.check()
    }

    /// Runs every team size, loss and strategy.
    pub fn run(&self, progress: Progress<'_>) -> Result<ExperimentOutput> {
        self.check()?;
        let scene = SceneMap::new(OccupancyGrid::free(self.size, self.size, 1.0)?, self.sensor.clone())?;
        let mut rows = Vec::new();
        let mut notes = Vec::new();
        let total = self.robots.len() * self.losses.len();
        let mut done = 0;
        for &robots in &self.robots {
            for &loss in &self.losses {
                let runs: Vec<(TeamRun, TeamRun)> = (0..self.trials)
                    .into_par_iter()
                    .map(|t| {
                        Ok((
                            self.episode(&scene, robots, loss, true, t as u64)?,
                            self.episode(&scene, robots, loss, false, t as u64)?,
                        ))
                    })
                    .collect::<Result<_>>()?;
                let x = loss;
                let g = robots;
                let dist = |f: fn(&(TeamRun, TeamRun)) -> TeamRun| {
                    runs.iter().map(|r| f(r).distance).collect::<Vec<_>>()
                };
                let share = dist(|r| r.0);
                let adhoc = dist(|r| r.1);
                rows.push(Row::of("belief_sharing", x, &share).in_group(g));
                rows.push(Row::of("ad_hoc", x, &adhoc).in_group(g));
                let diff: Vec<f64> = share.iter().zip(&adhoc).map(|(a, b)| a - b).collect();
                rows.push(Row::of("sharing_minus_ad_hoc", x, &diff).in_group(g));
                let rounds = |f: fn(&(TeamRun, TeamRun)) -> TeamRun| {
                    runs.iter().map(|r| f(r).rounds as f64).collect::<Vec<_>>()
                };
                rows.push(Row::of("belief_sharing_rounds", x, &rounds(|r| r.0)).in_group(g));
                rows.push(Row::of("ad_hoc_rounds", x, &rounds(|r| r.1)).in_group(g));
                let correct = |f: fn(&(TeamRun, TeamRun)) -> TeamRun| {
                    runs.iter().map(|r| f64::from(u8::from(f(r).correct))).collect::<Vec<_>>()
                };
                rows.push(Row::of("belief_sharing_correct", x, &correct(|r| r.0)).in_group(g));
                rows.push(Row::of("ad_hoc_correct", x, &correct(|r| r.1)).in_group(g));
                let capped = runs
                    .iter()
                    .filter(|r| r.0.rounds >= self.max_rounds || r.1.rounds >= self.max_rounds)
                    .count();
                if capped > 0 {
                    notes.push(format!("{robots} robots, loss {loss}: {capped} trials hit max_rounds"));
                }
                done += 1;
                progress(done, total);
            }
        }
        Ok(ExperimentOutput {
            name: "team".into(),
            rows,
            config: serde_json::to_value(self).unwrap_or_default(),
            notes,
            group_column: Some("robots".into()),
        })
    }

    fn send<R: rand::Rng + ?Sized>(
        &self,
        queue: &mut Vec<Envelope>,
        rng: &mut R,
        round: usize,
        to: usize,
        loss: f64,
        payload: impl Fn() -> Payload,
    ) {
        if rng.random::<f64>() < loss {
            return;
        }
        let copies = if rng.random::<f64>() < self.duplicate { 2 } else { 1 };
        for _ in 0..copies {
            let deliver = round + 1 + rng.random_range(0..=self.max_delay);
            queue.push(Envelope { deliver, to, payload: payload() });
        }
    }

    fn episode(
        &self,
        scene: &SceneMap,
        robots: usize,
        loss: f64,
        sharing: bool,
        trial: u64,
    ) -> Result<TeamRun> {
        let grid = scene.grid();
        let free: Vec<Cell> = grid.free_cells().collect();
        let mut setup = episode_rng(self.seed, 3 * trial);
        let target = free[setup.random_range(0..free.len())];
        let mut pos: Vec<Cell> = (0..robots).map(|_| free[setup.random_range(0..free.len())]).collect();
        let mut noise: Vec<_> =
            (0..robots).map(|k| episode_rng(self.seed.wrapping_add(1 + k as u64), 3 * trial + 1)).collect();
        let mut channel = episode_rng(self.seed, 3 * trial + 2);
        let prior = GridBelief::uniform(grid)?;
        let mut exchange: Vec<BeliefExchange> =
            (0..robots).map(|k| BeliefExchange::new(k, robots, &prior)).collect();
        let mut known: Vec<Option<Cell>> = vec![None; robots];
        let mut queue: Vec<Envelope> = Vec::new();
        let mut travelled = 0.0;
        let strip = |k: usize, c: Cell| c.x * robots / self.size == k;
        let mut round = 0;
        while round < self.max_rounds && known.iter().any(Option::is_none) {
            let (now, later): (Vec<Envelope>, Vec<Envelope>) =
                queue.drain(..).partition(|e| e.deliver <= round);
            queue = later;
            for e in now {
                match e.payload {
                    Payload::Evidence(m) => {
                        exchange[e.to].receive(&m);
                    }
                    Payload::Found(c) => {
                        if known[e.to].is_none() {
                            known[e.to] = Some(c);
                        }
                    }
                }
            }
            for k in 0..robots {
                if let Some(c) = known[k] {
                    // A robot that knows keeps telling the others: a lost `found` is sent again next round.
                    for j in (0..robots).filter(|&j| j != k) {
                        self.send(&mut queue, &mut channel, round, j, loss, || Payload::Found(c));
                    }
                    continue;
                }
                let belief =
                    if sharing { exchange[k].belief(grid)? } else { exchange[k].own_belief(grid)? };
                let (best, p) = belief.best();
                if p >= self.accuracy {
                    known[k] = Some(best);
                    for j in (0..robots).filter(|&j| j != k) {
                        self.send(&mut queue, &mut channel, round, j, loss, || Payload::Found(best));
                    }
                    continue;
                }
                // (Robots that already knew re-sent `found` above, at the start of their turn.)
                let distances = DistanceField::new(grid, pos[k]);
                let ctx = SceneContext { scene, belief: &belief, distances: &distances };
                let sum = belief.sum_xlogx();
                let own_strip_mass: f64 =
                    (0..grid.len()).filter(|&i| strip(k, grid.cell(i))).map(|i| belief.probs()[i]).sum();
                let restrict = !sharing && own_strip_mass >= 0.05;
                let mates: Vec<Cell> =
                    if sharing { exchange[k].teammate_positions().collect() } else { Vec::new() };
                let me = pos[k];
                let Some(next) = self.travel.argmax(&ctx, |i| {
                    let c = grid.cell(i);
                    if restrict && !strip(k, c) {
                        return f64::NEG_INFINITY;
                    }
                    // Sharing robots split the work on the fly: leave a cell to a teammate that is nearer to
                    // it (by its last reported position).
                    if mates.iter().any(|m| m.euclidean(c) + 1e-9 < me.euclidean(c)) {
                        return f64::NEG_INFINITY;
                    }
                    belief.information_gain(grid, scene.sensor(), c, scene.view(c), sum)
                }) else {
                    continue;
                };
                travelled += distances.distance(next).unwrap_or(0.0);
                pos[k] = next;
                let obs = scene.sensor().sample(grid, next, target, &mut noise[k]);
                exchange[k].observe(grid, scene.sensor(), next, scene.view(next), obs)?;
                if sharing {
                    let message = exchange[k].message(round as f64, Some(next));
                    for j in (0..robots).filter(|&j| j != k) {
                        self.send(&mut queue, &mut channel, round, j, loss, || {
                            Payload::Evidence(message.clone())
                        });
                    }
                }
            }
            round += 1;
        }
        let correct = known.iter().all(|c| *c == Some(target));
        Ok(TeamRun { distance: travelled, rounds: round, correct })
    }
}
