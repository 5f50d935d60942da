//! Learners: tile coding over state variables ([`TileCoder`]) and SMDP Sarsa(λ) with replacing traces
//! ([`SarsaLambda`]), as the Keepaway benchmark's learner.

use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};

use crate::error::{Result, param};

/// One-dimensional tilings per state variable (the Keepaway benchmark's coding): variable `i` has
/// `tilings` tilings of width `widths[i]`, each offset by `width / tilings`; a state activates one tile per
/// tiling per variable.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TileCoder {
    /// Lowest value of each variable (values below are clamped).
    pub lows: Vec<f64>,
    /// Highest value of each variable (values above are clamped).
    pub highs: Vec<f64>,
    /// Tile width of each variable.
    pub widths: Vec<f64>,
    /// Tilings per variable.
    pub tilings: usize,
    offsets: Vec<usize>,
    tiles_per_tiling: Vec<usize>,
}

impl TileCoder {
    /// A coder for variables in `[lows[i], highs[i]]` with tile widths `widths[i]`.
    pub fn new(lows: Vec<f64>, highs: Vec<f64>, widths: Vec<f64>, tilings: usize) -> Result<Self> {
        if lows.len() != highs.len() || lows.len() != widths.len() || lows.is_empty() {
            return Err(param("widths", "give a low, a high and a width for every variable"));
        }
        if tilings == 0 {
            return Err(param("tilings", "at least 1"));
        }
        if let Some(i) = (0..lows.len()).find(|&i| !(widths[i] > 0.0 && highs[i] > lows[i])) {
            return Err(param(
                "widths",
                format!("variable {i}: width {} over [{}, {}]", widths[i], lows[i], highs[i]),
            ));
        }
        let tiles_per_tiling: Vec<usize> =
            (0..lows.len()).map(|i| ((highs[i] - lows[i]) / widths[i]).ceil() as usize + 2).collect();
        let mut offsets = Vec::with_capacity(lows.len());
        let mut next = 0;
        for &n in &tiles_per_tiling {
            offsets.push(next);
            next += n * tilings;
        }
        Ok(Self { lows, highs, widths, tilings, offsets, tiles_per_tiling })
    }

    /// The Keepaway 3v2 coder: the released learner's widths (2 or 3 m for distances from the centre and
    /// between players, 4 m for teammate-taker distances, 10 degrees for angles), 32 tilings.
    pub fn keepaway() -> Self {
        let widths = vec![2.0, 2.0, 3.0, 2.0, 3.0, 2.0, 3.0, 3.0, 3.0, 4.0, 4.0, 10.0, 10.0];
        let highs = vec![15.0, 29.0, 29.0, 29.0, 29.0, 15.0, 15.0, 15.0, 15.0, 29.0, 29.0, 180.0, 180.0];
        let coder = Self::new(vec![0.0; 13], highs, widths, 32);
        coder.unwrap_or_else(|_| Self {
            lows: vec![],
            highs: vec![],
            widths: vec![],
            tilings: 1,
            offsets: vec![],
            tiles_per_tiling: vec![],
        })
    }

    /// Total number of tiles.
    pub fn len(&self) -> usize {
        self.offsets
            .last()
            .map_or(0, |o| o + self.tiles_per_tiling.last().copied().unwrap_or(0) * self.tilings)
    }

    /// Whether the coder has no tiles.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The active tiles of a state (one per tiling per variable).
    pub fn active(&self, x: &[f64], out: &mut Vec<usize>) {
        out.clear();
        for (i, &v) in x.iter().enumerate().take(self.lows.len()) {
            let v = v.clamp(self.lows[i], self.highs[i]) - self.lows[i];
            let w = self.widths[i];
            for k in 0..self.tilings {
                let shifted = v + w * k as f64 / self.tilings as f64;
                let tile = ((shifted / w).floor() as usize).min(self.tiles_per_tiling[i] - 1);
                out.push(self.offsets[i] + k * self.tiles_per_tiling[i] + tile);
            }
        }
    }
}

/// Parameters of [`SarsaLambda`] (the benchmark's: α = 0.125 split over the active tiles, λ = 0, ε = 0.01).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SarsaParams {
    /// Step size, divided by the number of active tiles.
    pub alpha: f64,
    /// Trace decay.
    pub lambda: f64,
    /// Exploration rate.
    pub epsilon: f64,
    /// Discount per unit of duration (1 in Keepaway).
    pub gamma: f64,
}

impl Default for SarsaParams {
    fn default() -> Self {
        SarsaParams { alpha: 0.125, lambda: 0.0, epsilon: 0.01, gamma: 1.0 }
    }
}

impl SarsaParams {
    /// Checks the fields.
    pub fn check(&self) -> Result<()> {
        if !(self.alpha > 0.0 && self.alpha <= 1.0) {
            return Err(param("alpha", format!("{} must be in (0, 1]", self.alpha)));
        }
        for (field, v) in [("lambda", self.lambda), ("epsilon", self.epsilon), ("gamma", self.gamma)] {
            if !(0.0..=1.0).contains(&v) {
                return Err(param(field, format!("{v} must be in [0, 1]")));
            }
        }
        Ok(())
    }
}

/// SMDP Sarsa(λ) over tile-coded states with one weight vector per action and replacing traces (the
/// traces of the other actions at the active tiles are cleared).
#[derive(Clone, Debug)]
pub struct SarsaLambda {
    coder: TileCoder,
    params: SarsaParams,
    n_actions: usize,
    weights: Vec<f64>,
    traces: Vec<f64>,
    live: Vec<usize>,
    last: Option<(Vec<usize>, usize)>,
    scratch: Vec<usize>,
}

impl SarsaLambda {
    /// A learner with all weights 0.
    pub fn new(coder: TileCoder, n_actions: usize, params: SarsaParams) -> Result<Self> {
        params.check()?;
        if n_actions == 0 {
            return Err(param("n_actions", "at least 1"));
        }
        let n = coder.len() * n_actions;
        Ok(Self {
            coder,
            params,
            n_actions,
            weights: vec![0.0; n],
            traces: vec![0.0; n],
            live: Vec::new(),
            last: None,
            scratch: Vec::new(),
        })
    }

    fn q(&self, tiles: &[usize], a: usize) -> f64 {
        let base = a * self.coder.len();
        tiles.iter().map(|&t| self.weights[base + t]).sum()
    }

    /// Action values at a state.
    pub fn values(&mut self, x: &[f64]) -> Vec<f64> {
        let mut tiles = std::mem::take(&mut self.scratch);
        self.coder.active(x, &mut tiles);
        let out = (0..self.n_actions).map(|a| self.q(&tiles, a)).collect();
        self.scratch = tiles;
        out
    }

    fn choose<R: Rng + ?Sized>(&self, tiles: &[usize], rng: &mut R) -> usize {
        if rng.random::<f64>() < self.params.epsilon {
            return rng.random_range(0..self.n_actions);
        }
        let q: Vec<f64> = (0..self.n_actions).map(|a| self.q(tiles, a)).collect();
        (0..self.n_actions).fold(0, |b, a| if q[a] > q[b] { a } else { b })
    }

    /// The first decision of an episode.
    pub fn start<R: Rng + ?Sized>(&mut self, x: &[f64], rng: &mut R) -> usize {
        let mut tiles = Vec::new();
        self.coder.active(x, &mut tiles);
        let a = self.choose(&tiles, rng);
        self.start_with(x, a);
        a
    }

    /// The first decision of an episode, taken by someone else (a merge of this learner with others).
    pub fn start_with(&mut self, x: &[f64], action: usize) {
        self.clear_traces();
        let mut tiles = Vec::new();
        self.coder.active(x, &mut tiles);
        self.mark(&tiles, action);
        self.last = Some((tiles, action));
    }

    /// Sarsa's update after a decision that lasted `duration` and earned `reward`, when the next action at
    /// `x` was chosen by someone else.
    pub fn step_with(&mut self, reward: f64, duration: f64, x: &[f64], next: usize) {
        let Some((tiles, a)) = self.last.take() else { return self.start_with(x, next) };
        let discount = self.params.gamma.powf(duration);
        let mut next_tiles = Vec::new();
        self.coder.active(x, &mut next_tiles);
        let delta = reward + discount * self.q(&next_tiles, next) - self.q(&tiles, a);
        self.update(delta);
        self.decay(discount * self.params.lambda);
        self.mark(&next_tiles, next);
        self.last = Some((next_tiles, next));
    }

    /// The exploration rate.
    pub fn epsilon(&self) -> f64 {
        self.params.epsilon
    }

    fn clear_traces(&mut self) {
        for &i in &self.live {
            self.traces[i] = 0.0;
        }
        self.live.clear();
    }

    /// `w += α / active tiles · δ · e` (the benchmark divides α by the number of active tiles).
    fn update(&mut self, delta: f64) {
        let step = self.params.alpha / (self.coder.tilings * self.coder.lows.len()).max(1) as f64;
        for &i in &self.live {
            self.weights[i] += step * delta * self.traces[i];
        }
    }

    /// Decays every live trace, dropping those under 0.01.
    fn decay(&mut self, factor: f64) {
        let mut kept = Vec::with_capacity(self.live.len());
        for &i in &self.live {
            self.traces[i] *= factor;
            if self.traces[i] >= 0.01 {
                kept.push(i);
            } else {
                self.traces[i] = 0.0;
            }
        }
        self.live = kept;
    }

    /// Replacing traces for the taken action at the active tiles; the other actions' traces there cleared.
    fn mark(&mut self, tiles: &[usize], a: usize) {
        let len = self.coder.len();
        for &t in tiles {
            for b in 0..self.n_actions {
                let i = b * len + t;
                if b == a {
                    if self.traces[i] == 0.0 {
                        self.live.push(i);
                    }
                    self.traces[i] = 1.0;
                } else {
                    self.traces[i] = 0.0;
                }
            }
        }
    }

    /// After a decision that lasted `duration` and earned `reward`, at the next state: learns and returns
    /// the next action.
    pub fn step<R: Rng + ?Sized>(&mut self, reward: f64, duration: f64, x: &[f64], rng: &mut R) -> usize {
        if self.last.is_none() {
            return self.start(x, rng);
        }
        let mut next_tiles = Vec::new();
        self.coder.active(x, &mut next_tiles);
        let next = self.choose(&next_tiles, rng);
        self.step_with(reward, duration, x, next);
        next
    }

    /// The end of an episode after the last decision earned `reward`.
    pub fn end(&mut self, reward: f64) {
        if let Some((tiles, a)) = self.last.take() {
            let delta = reward - self.q(&tiles, a);
            self.update(delta);
        }
        self.clear_traces();
    }

    /// Greedy action (no exploration, no learning).
    pub fn greedy(&mut self, x: &[f64]) -> usize {
        let q = self.values(x);
        (0..self.n_actions).fold(0, |b, a| if q[a] > q[b] { a } else { b })
    }
}

/// A learned model of human feedback `Ĥ(s, a)` (TAMER's): a tile-coded linear regression onto the
/// feedback values (+1 yes, −1 no), each example weighted by the credit it gets.
#[derive(Clone, Debug)]
pub struct FeedbackModel {
    coder: TileCoder,
    n_actions: usize,
    step: f64,
    weights: Vec<f64>,
}

impl FeedbackModel {
    /// A model with all predictions 0; `step` is the learning rate (split over the active tiles).
    pub fn new(coder: TileCoder, n_actions: usize, step: f64) -> Self {
        let n = coder.len() * n_actions;
        Self { coder, n_actions, step, weights: vec![0.0; n] }
    }

    /// Predicted feedback for each action at a state.
    pub fn predict(&self, x: &[f64]) -> Vec<f64> {
        let mut tiles = Vec::new();
        self.coder.active(x, &mut tiles);
        let len = self.coder.len();
        (0..self.n_actions).map(|a| tiles.iter().map(|&t| self.weights[a * len + t]).sum()).collect()
    }

    /// Learns from one feedback value about action `a` at `x`, with credit `weight` in [0, 1].
    pub fn learn(&mut self, x: &[f64], a: usize, value: f64, weight: f64) {
        let mut tiles = Vec::new();
        self.coder.active(x, &mut tiles);
        let len = self.coder.len();
        let predicted: f64 = tiles.iter().map(|&t| self.weights[a * len + t]).sum();
        let step = self.step * weight / tiles.len().max(1) as f64;
        for &t in &tiles {
            self.weights[a * len + t] += step * (value - predicted);
        }
    }
}

/// Policy Shaping's feedback counts (Advise, Griffith et al. 2013) over tile-coded states: for each tile and
/// action the credited sum of yes (+1) and no (−1); `Δ(s, a)` is their mean over the state's active tiles,
/// and the feedback policy is `π_h(a) ∝ C^Δ / (C^Δ + (1 − C)^Δ)` for a teacher of consistency `C`.
#[derive(Clone, Debug)]
pub struct FeedbackCounts {
    coder: TileCoder,
    n_actions: usize,
    delta: Vec<f64>,
}

impl FeedbackCounts {
    /// Empty counts.
    pub fn new(coder: TileCoder, n_actions: usize) -> Self {
        let n = coder.len() * n_actions;
        Self { coder, n_actions, delta: vec![0.0; n] }
    }

    /// Adds one credited feedback value about action `a` at `x`.
    pub fn add(&mut self, x: &[f64], a: usize, value: f64, weight: f64) {
        let mut tiles = Vec::new();
        self.coder.active(x, &mut tiles);
        let len = self.coder.len();
        for &t in &tiles {
            self.delta[a * len + t] += value * weight;
        }
    }

    /// Advise's factor for action `a` at `x`: `C^Δ / (C^Δ + (1 − C)^Δ)`, 1/2 where nothing was said.
    pub fn factor(&self, x: &[f64], a: usize, c: f64) -> f64 {
        let mut tiles = Vec::new();
        self.coder.active(x, &mut tiles);
        self.factor_on(&tiles, a, c)
    }

    fn factor_on(&self, tiles: &[usize], a: usize, c: f64) -> f64 {
        let len = self.coder.len();
        let c = c.clamp(1e-6, 1.0 - 1e-6);
        let d = tiles.iter().map(|&t| self.delta[a * len + t]).sum::<f64>() / tiles.len().max(1) as f64;
        let (yes, no) = (c.powf(d), (1.0 - c).powf(d));
        yes / (yes + no)
    }

    /// The feedback policy at `x` for consistency `c` (uniform where nothing was said).
    pub fn policy(&self, x: &[f64], c: f64) -> Vec<f64> {
        let mut tiles = Vec::new();
        self.coder.active(x, &mut tiles);
        let p: Vec<f64> = (0..self.n_actions).map(|a| self.factor_on(&tiles, a, c)).collect();
        let z: f64 = p.iter().sum();
        p.iter().map(|x| x / z.max(1e-300)).collect()
    }
}
