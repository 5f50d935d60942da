//! The HL search as an explicit POMDP on a small grid ([`ScenePomdp`]), solved with `hri-pomdp`'s SARSOP
//! into an [`ExactScenePolicy`].
//!
//! States: one per free cell (where the target is) plus an absorbing `done`. Actions: `look-i` (move to
//! free cell `i` and analyse the scene; cost [`SceneProblem::look_cost`]) and `declare-i` (say the target
//! is in cell `i`: reward [`SceneProblem::reward_right`] or minus [`SceneProblem::penalty_wrong`], then
//! `done`). Observations: `nothing` and `seen-j` for each free cell `j`, with the [`SensorModel`](crate::SensorModel)'s
//! probabilities.

use std::time::Duration;

use hri_nav::Cell;
use hri_pomdp::{AlphaVectorPolicy, Belief, Pomdp, PomdpBuilder, Sarsop, SarsopParams, Solver, Space};
use serde::{Deserialize, Serialize};

use crate::belief::GridBelief;
use crate::error::{Result, param};
use crate::policy::{SceneContext, ScenePolicy, TravelWeighting};
use crate::scene::SceneMap;
use crate::sensor::SceneObservation;

/// Rewards and discount of the scene POMDP.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SceneProblem {
    /// Cost of one scene analysis.
    pub look_cost: f64,
    /// Reward for declaring the right cell.
    pub reward_right: f64,
    /// Penalty for declaring a wrong cell.
    pub penalty_wrong: f64,
    /// Discount factor.
    pub discount: f64,
}

impl Default for SceneProblem {
    fn default() -> Self {
        SceneProblem { look_cost: 1.0, reward_right: 20.0, penalty_wrong: 20.0, discount: 0.95 }
    }
}

impl SceneProblem {
    /// Checks the fields; the error names the bad one.
    pub fn check(&self) -> Result<()> {
        for (field, v) in [
            ("look_cost", self.look_cost),
            ("reward_right", self.reward_right),
            ("penalty_wrong", self.penalty_wrong),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(param(field, format!("{v} must be a finite non-negative number")));
            }
        }
        if !(self.discount > 0.0 && self.discount < 1.0) {
            return Err(param("discount", format!("{} must be in (0, 1)", self.discount)));
        }
        Ok(())
    }
}

/// The explicit POMDP of a scene search on a small grid, with the maps between its states and grid cells.
#[derive(Clone, Debug)]
pub struct ScenePomdp {
    /// The model.
    pub model: Pomdp,
    /// Grid index of each state's cell (the last state, `done`, has none).
    pub cells: Vec<usize>,
}

impl ScenePomdp {
    /// Builds the model for every free cell of the scene map.
    pub fn build(scene: &SceneMap, problem: &SceneProblem) -> Result<Self> {
        problem.check()?;
        let grid = scene.grid();
        let cells: Vec<usize> = grid.free_cells().map(|c| grid.index(c)).collect();
        let n = cells.len();
        if n == 0 || n > 400 {
            return Err(param(
                "grid",
                format!(
                    "{n} free cells; the exact scene POMDP is for 1..=400 cells (use the convolutional policy on larger maps)"
                ),
            ));
        }
        let state_of = |grid_index: usize| cells.iter().position(|&c| c == grid_index);
        let done = n;
        let mut states: Vec<String> = cells.iter().map(|&i| cell_name(grid.cell(i))).collect();
        states.push("done".into());
        let mut actions: Vec<String> =
            cells.iter().map(|&i| format!("look-{}", cell_name(grid.cell(i)))).collect();
        actions.extend(cells.iter().map(|&i| format!("declare-{}", cell_name(grid.cell(i)))));
        let mut observations = vec!["nothing".to_string()];
        observations.extend(cells.iter().map(|&i| format!("seen-{}", cell_name(grid.cell(i)))));
        let mut b =
            PomdpBuilder::new(Space::named(states)?, Space::named(actions)?, Space::named(observations)?);
        b.discount(problem.discount);
        let sensor = scene.sensor();
        for (a, &look) in cells.iter().enumerate() {
            let from = grid.cell(look);
            let view = scene.view(from);
            let nv = view.len() as f64;
            let fp = if view.is_empty() { 0.0 } else { sensor.false_positive };
            for s in 0..n {
                b.transition(a, s, s, 1.0);
                b.reward(a, s, -problem.look_cost);
                let target = grid.cell(cells[s]);
                let ps =
                    if view.contains(&(cells[s] as u32)) { sensor.detection_at(from, target) } else { 0.0 };
                let mut nothing = (1.0 - ps) * (1.0 - fp);
                if view.is_empty() {
                    nothing = 1.0;
                }
                b.observation(a, s, 0, nothing);
                for &v in view {
                    let Some(j) = state_of(v as usize) else { continue };
                    let p = if j == s { ps + (1.0 - ps) * fp / nv } else { (1.0 - ps) * fp / nv };
                    if p > 0.0 {
                        b.observation(a, s, 1 + j, p);
                    }
                }
            }
            b.transition(a, done, done, 1.0);
            b.observation(a, done, 0, 1.0);
        }
        for c in 0..n {
            let a = n + c;
            for s in 0..n {
                b.transition(a, s, done, 1.0);
                b.observation(a, s, 0, 1.0);
                b.reward(a, s, if s == c { problem.reward_right } else { -problem.penalty_wrong });
            }
            b.transition(a, done, done, 1.0);
            b.observation(a, done, 0, 1.0);
        }
        let mut init = vec![1.0 / n as f64; n];
        init.push(0.0);
        b.initial(Belief::from_dense(&init)?);
        Ok(Self { model: b.build()?, cells })
    }

    /// Number of cells (look actions).
    pub fn n_cells(&self) -> usize {
        self.cells.len()
    }

    /// The model's belief for a grid belief.
    pub fn to_model_belief(&self, belief: &GridBelief) -> Result<Belief> {
        let mut p: Vec<f64> =
            self.cells.iter().map(|&i| belief.probs().get(i).copied().unwrap_or(0.0)).collect();
        p.push(0.0);
        Ok(Belief::from_dense(&p)?)
    }
}

fn cell_name(c: Cell) -> String {
    format!("x{}y{}", c.x, c.y)
}

/// The exact (SARSOP) policy of a small scene search. It chooses among the look actions by their
/// one-step lookahead value on the solved lower bound.
#[derive(Clone, Debug)]
pub struct ExactScenePolicy {
    scene: SceneMap,
    pomdp: ScenePomdp,
    policy: AlphaVectorPolicy,
    problem: SceneProblem,
    /// Lower and upper bound at the uniform belief when solving stopped.
    pub bounds: (f64, f64),
    /// SARSOP trials run.
    pub trials: usize,
}

impl ExactScenePolicy {
    /// Builds and solves the scene POMDP with SARSOP, to `precision` or `max_trials` trials (both
    /// deterministic), or `timeout` as a safety net (a run that stops on the clock is not reproducible).
    pub fn solve(
        scene: &SceneMap,
        problem: &SceneProblem,
        precision: f64,
        max_trials: usize,
        timeout: Duration,
    ) -> Result<Self> {
        let pomdp = ScenePomdp::build(scene, problem)?;
        let params = SarsopParams {
            precision,
            timeout: Some(timeout),
            max_trials: Some(max_trials),
            ..SarsopParams::default()
        };
        let solved = Sarsop::new(params).solve(&pomdp.model)?;
        let bounds = (solved.info.last.lower_bound, solved.info.last.upper_bound);
        let trials = solved.info.last.trials;
        Ok(Self {
            scene: scene.clone(),
            pomdp,
            policy: solved.policy,
            problem: problem.clone(),
            bounds,
            trials,
        })
    }

    /// The scene map it was solved for.
    pub fn scene(&self) -> &SceneMap {
        &self.scene
    }

    /// The explicit model.
    pub fn pomdp(&self) -> &ScenePomdp {
        &self.pomdp
    }

    /// The value of the solved lower bound at a grid belief.
    pub fn value(&self, belief: &GridBelief) -> Result<f64> {
        Ok(self.policy.best(&self.pomdp.to_model_belief(belief)?).value)
    }

    /// One-step lookahead value of looking at each free cell (in the model's cell order).
    pub fn look_values(&self, belief: &GridBelief, problem: &SceneProblem) -> Result<Vec<f64>> {
        let grid = self.scene.grid();
        let sensor = self.scene.sensor();
        let mut out = Vec::with_capacity(self.pomdp.n_cells());
        for &look in &self.pomdp.cells {
            let from = grid.cell(look);
            let view = self.scene.view(from);
            let mut q = -problem.look_cost;
            let mut observations = vec![SceneObservation::Nothing];
            observations.extend(view.iter().map(|&v| SceneObservation::Detected(grid.cell(v as usize))));
            for obs in observations {
                let p = observation_probability(belief, &self.scene, from, view, obs);
                if p <= 1e-15 {
                    continue;
                }
                let mut next = belief.clone();
                next.update_with_view(grid, sensor, from, view, obs)?;
                q += problem.discount * p * self.value(&next)?;
            }
            out.push(q);
        }
        Ok(out)
    }

    /// The free cells in the model's order.
    pub fn cells(&self) -> impl Iterator<Item = Cell> + '_ {
        self.pomdp.cells.iter().map(|&i| self.scene.grid().cell(i))
    }
}

impl ScenePolicy for ExactScenePolicy {
    fn name(&self) -> &str {
        "exact"
    }

    /// The one-step lookahead value of looking at each cell of the model (NaN elsewhere, and everywhere
    /// when the belief is not over this policy's grid).
    fn scores(&self, ctx: &SceneContext<'_>) -> Vec<f64> {
        let mut out = vec![f64::NAN; self.scene.grid().len()];
        if let Ok(q) = self.look_values(ctx.belief, &self.problem) {
            for (&i, v) in self.pomdp.cells.iter().zip(q) {
                out[i] = v;
            }
        }
        out
    }

    /// Travel is not weighed (the small model has none).
    fn travel(&self) -> TravelWeighting {
        TravelWeighting::NONE
    }

    /// The look with the best one-step lookahead value (ties: the first in the model's cell order).
    /// `None` when the belief is not over this policy's grid.
    fn choose(&mut self, ctx: &SceneContext<'_>) -> Option<Cell> {
        let q = self.look_values(ctx.belief, &self.problem).ok()?;
        let cells: Vec<Cell> = self.cells().collect();
        let mut best: Option<(Cell, f64)> = None;
        for (c, v) in cells.into_iter().zip(q) {
            if ctx.distances.reachable(c) && best.is_none_or(|(_, bv)| v > bv) {
                best = Some((c, v));
            }
        }
        best.map(|(c, _)| c)
    }
}

/// Probability of an observation from `from` under a belief.
pub fn observation_probability(
    belief: &GridBelief,
    scene: &SceneMap,
    from: Cell,
    view: &[u32],
    obs: SceneObservation,
) -> f64 {
    let grid = scene.grid();
    let sensor = scene.sensor();
    let n = view.len() as f64;
    let fp = if view.is_empty() { 0.0 } else { sensor.false_positive };
    let b = belief.probs();
    let b_in: f64 = view.iter().map(|&s| b[s as usize]).sum();
    let b_out = (1.0 - b_in).max(0.0);
    match obs {
        SceneObservation::Nothing => {
            b_out * (1.0 - fp)
                + view
                    .iter()
                    .map(|&s| {
                        b[s as usize] * (1.0 - sensor.detection_at(from, grid.cell(s as usize))) * (1.0 - fp)
                    })
                    .sum::<f64>()
        }
        SceneObservation::Detected(c) => {
            let ci = grid.index(c) as u32;
            if !view.contains(&ci) {
                return 0.0;
            }
            let l_out = fp / n;
            b_out * l_out
                + view
                    .iter()
                    .map(|&s| {
                        let ps = sensor.detection_at(from, grid.cell(s as usize));
                        b[s as usize] * if s == ci { ps + (1.0 - ps) * l_out } else { (1.0 - ps) * l_out }
                    })
                    .sum::<f64>()
        }
    }
}
