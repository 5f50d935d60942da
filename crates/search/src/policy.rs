//! Scene policies: which cell to move to and analyse next.
//!
//! - [`MostLikely`]: the most probable cell.
//! - [`GreedyInfoGain`]: the cell of largest one-step expected information gain.
//! - [`ConvolutionalPolicy`]: the belief convolved with a [`PolicyKernel`] learned from the exact solution of
//!   a small region ([`PolicyKernel::learn`]), so it applies to any map without solving it.
//!
//! All of them score only reachable free cells and discount far ones by travel cost ([`TravelWeighting`]):
//! when the map changes (a door closes) the policy adapts through the distance field, without re-solving.

use hri_nav::{Cell, DistanceField};
use serde::{Deserialize, Serialize};

use crate::belief::GridBelief;
use crate::error::{Result, param};
use crate::scene::SceneMap;

/// What a policy sees when it chooses.
#[derive(Clone, Copy, Debug)]
pub struct SceneContext<'a> {
    /// The scene grid, sensor and views.
    pub scene: &'a SceneMap,
    /// The current belief.
    pub belief: &'a GridBelief,
    /// Path lengths from the robot's cell (unreachable cells are excluded).
    pub distances: &'a DistanceField,
}

/// A scene policy: a score for each cell (its value of being analysed next), discounted by travel.
pub trait ScenePolicy {
    /// A short name for tables and plots.
    fn name(&self) -> &str;
    /// Each scene cell's score, by grid index (higher is better; NaN or `-∞` for cells that are not
    /// candidates, such as obstacles). A planner that excludes more cells (ones it could not reach,
    /// teammates' viewpoints) masks these and discounts the rest with [`ScenePolicy::travel`].
    fn scores(&self, ctx: &SceneContext<'_>) -> Vec<f64>;
    /// How travel discounts the scores.
    fn travel(&self) -> TravelWeighting;
    /// The next cell to analyse (the reachable free cell of best travel-discounted score), or `None` when
    /// no reachable free cell is left.
    fn choose(&mut self, ctx: &SceneContext<'_>) -> Option<Cell> {
        let scores = self.scores(ctx);
        self.travel().argmax(ctx, |i| scores[i])
    }
}

/// How travel cost discounts a cell's score: `score / (1 + distance / scale)` after the scores are shifted to
/// be non-negative (the lowest reachable score becomes 0). `scale = ∞` ignores travel.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TravelWeighting {
    /// Path length (cells) at which a cell's score is halved.
    pub scale: f64,
}

impl Default for TravelWeighting {
    fn default() -> Self {
        TravelWeighting { scale: 4.0 }
    }
}

impl TravelWeighting {
    /// No travel discount.
    pub const NONE: TravelWeighting = TravelWeighting { scale: f64::INFINITY };

    /// Checks the scale.
    pub fn check(&self) -> Result<()> {
        if self.scale.is_nan() || self.scale <= 0.0 {
            return Err(param(
                "travel.scale",
                format!("{} must be positive (or infinite to ignore travel)", self.scale),
            ));
        }
        Ok(())
    }

    /// The best reachable cell under `score` (by index), ties to the nearer, then the lower index.
    pub fn argmax(&self, ctx: &SceneContext<'_>, mut score: impl FnMut(usize) -> f64) -> Option<Cell> {
        let grid = ctx.scene.grid();
        let mut scored: Vec<(usize, f64, f64)> = Vec::new();
        let mut lowest = f64::INFINITY;
        for i in 0..grid.len() {
            let d = ctx.distances.distance_at(i);
            if !d.is_finite() || !grid.is_free(grid.cell(i)) {
                continue;
            }
            let s = score(i);
            if s.is_finite() {
                lowest = lowest.min(s);
                scored.push((i, s, d));
            }
        }
        let mut best: Option<(usize, f64, f64)> = None;
        for (i, s, d) in scored {
            let w = (s - lowest) / (1.0 + d / self.scale);
            let better = match best {
                None => true,
                Some((_, bw, bd)) => {
                    w > bw + 1e-12 * bw.abs().max(1e-300)
                        || ((w - bw).abs() <= 1e-12 * bw.abs().max(1e-300) && d < bd)
                }
            };
            if better {
                best = Some((i, w, d));
            }
        }
        best.map(|(i, _, _)| grid.cell(i))
    }
}

/// Go to the most probable reachable cell (ties: the nearest).
#[derive(Clone, Debug, Default)]
pub struct MostLikely;

impl ScenePolicy for MostLikely {
    fn name(&self) -> &str {
        "most_likely"
    }

    fn scores(&self, ctx: &SceneContext<'_>) -> Vec<f64> {
        ctx.belief.probs().to_vec()
    }

    fn travel(&self) -> TravelWeighting {
        TravelWeighting::NONE
    }
}

/// Go to the cell whose analysis has the largest expected information gain, discounted by travel.
#[derive(Clone, Debug, Default)]
pub struct GreedyInfoGain {
    /// Travel discount.
    pub travel: TravelWeighting,
}

impl ScenePolicy for GreedyInfoGain {
    fn name(&self) -> &str {
        "greedy"
    }

    /// The expected information gain of analysing each reachable free cell (NaN elsewhere).
    fn scores(&self, ctx: &SceneContext<'_>) -> Vec<f64> {
        let grid = ctx.scene.grid();
        let sum = ctx.belief.sum_xlogx();
        (0..grid.len())
            .map(|i| {
                let c = grid.cell(i);
                if !grid.is_free(c) || !ctx.distances.distance_at(i).is_finite() {
                    return f64::NAN;
                }
                ctx.belief.information_gain(grid, ctx.scene.sensor(), c, ctx.scene.view(c), sum)
            })
            .collect()
    }

    fn travel(&self) -> TravelWeighting {
        self.travel
    }
}

/// A square kernel of odd side: the value of analysing a cell is `Σ_offset K(offset) b(cell + offset)`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PolicyKernel {
    /// Half the side: offsets run over `-radius..=radius` in both axes.
    pub radius: usize,
    /// Weights row by row (`dy` from `-radius`, then `dx`).
    pub weights: Vec<f64>,
}

impl PolicyKernel {
    /// Side length.
    pub fn side(&self) -> usize {
        2 * self.radius + 1
    }

    /// Weight at an offset (0 outside the kernel).
    pub fn at(&self, dx: i64, dy: i64) -> f64 {
        let r = self.radius as i64;
        if dx.abs() > r || dy.abs() > r {
            return 0.0;
        }
        self.weights[((dy + r) * (2 * r + 1) + dx + r) as usize]
    }

    /// A kernel symmetric under the eight rotations and reflections of the square, from one weight per
    /// orbit (see [`symmetry_orbits`]).
    pub fn from_orbit_weights(radius: usize, orbit_weights: &[f64]) -> Result<Self> {
        let orbits = symmetry_orbits(radius);
        if orbit_weights.len() != orbits.len() {
            return Err(param(
                "orbit_weights",
                format!("{} weights for {} orbits", orbit_weights.len(), orbits.len()),
            ));
        }
        let r = radius as i64;
        let side = 2 * radius + 1;
        let mut weights = vec![0.0; side * side];
        for dy in -r..=r {
            for dx in -r..=r {
                let k = orbit_of(dx, dy, &orbits);
                weights[((dy + r) as usize) * side + (dx + r) as usize] = orbit_weights[k];
            }
        }
        Ok(Self { radius, weights })
    }

    /// The belief convolved with the kernel at every cell (`f64::NEG_INFINITY` on non-free cells).
    pub fn convolve(&self, belief: &GridBelief, scene: &SceneMap) -> Vec<f64> {
        let grid = scene.grid();
        let (w, h) = (grid.width(), grid.height());
        let r = self.radius as i64;
        let side = self.side();
        let b = belief.probs();
        let mut out = vec![f64::NEG_INFINITY; w * h];
        for y in 0..h {
            for x in 0..w {
                let i = y * w + x;
                if !grid.is_free(grid.cell(i)) {
                    continue;
                }
                let mut acc = 0.0;
                let y0 = (y as i64 - r).max(0) as usize;
                let y1 = (y as i64 + r).min(h as i64 - 1) as usize;
                let x0 = (x as i64 - r).max(0) as usize;
                let x1 = (x as i64 + r).min(w as i64 - 1) as usize;
                for yy in y0..=y1 {
                    let krow = (yy as i64 - y as i64 + r) as usize * side;
                    let brow = yy * w;
                    for xx in x0..=x1 {
                        acc += self.weights[krow + (xx as i64 - x as i64 + r) as usize] * b[brow + xx];
                    }
                }
                out[i] = acc;
            }
        }
        out
    }
}

impl PolicyKernel {
    /// The kernel summed over each free cell's view only (the cells it sees, walls and closed doors
    /// blocking) instead of its whole window: on a map with walls a viewpoint gains nothing from belief
    /// behind them (`f64::NEG_INFINITY` on non-free cells).
    pub fn convolve_visible(&self, belief: &GridBelief, scene: &SceneMap) -> Vec<f64> {
        let grid = scene.grid();
        let b = belief.probs();
        (0..grid.len())
            .map(|i| {
                let c = grid.cell(i);
                if !grid.is_free(c) {
                    return f64::NEG_INFINITY;
                }
                scene
                    .view(c)
                    .iter()
                    .map(|&v| {
                        let o = grid.cell(v as usize);
                        self.at(o.x as i64 - c.x as i64, o.y as i64 - c.y as i64) * b[v as usize]
                    })
                    .sum()
            })
            .collect()
    }
}

/// The orbits of kernel offsets under the symmetries of the square: offsets `(dx, dy)` with the same
/// `{|dx|, |dy|}`. Each orbit is named by its representative `(a, b)` with `a <= b`.
pub fn symmetry_orbits(radius: usize) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    for b in 0..=radius {
        for a in 0..=b {
            out.push((a, b));
        }
    }
    out
}

fn orbit_of(dx: i64, dy: i64, orbits: &[(usize, usize)]) -> usize {
    let (a, b) = (dx.unsigned_abs() as usize, dy.unsigned_abs() as usize);
    let key = (a.min(b), a.max(b));
    orbits.iter().position(|&o| o == key).unwrap_or(0)
}

/// The features of a linear kernel fit: for each orbit, the belief mass at the cell's offsets in that orbit.
pub(crate) fn orbit_features(
    belief: &GridBelief,
    scene: &SceneMap,
    cell: Cell,
    radius: usize,
    orbits: &[(usize, usize)],
) -> Vec<f64> {
    let grid = scene.grid();
    let r = radius as i64;
    let mut f = vec![0.0; orbits.len()];
    for dy in -r..=r {
        for dx in -r..=r {
            if let Some(c) = grid.checked_cell(cell.x as i64 + dx, cell.y as i64 + dy) {
                f[orbit_of(dx, dy, orbits)] += belief.prob(c);
            }
        }
    }
    f
}

/// The convolutional policy: convolve the belief with the kernel, keep reachable cells, discount by travel.
#[derive(Clone, Debug)]
pub struct ConvolutionalPolicy {
    /// The kernel.
    pub kernel: PolicyKernel,
    /// Travel discount.
    pub travel: TravelWeighting,
    /// Sum the kernel over each cell's view only ([`PolicyKernel::convolve_visible`]), not its whole
    /// window: for maps with walls. On an open grid whose sensor sees as far as the kernel reaches the two
    /// agree.
    pub visible_only: bool,
}

impl ScenePolicy for ConvolutionalPolicy {
    fn name(&self) -> &str {
        "convolutional"
    }

    fn scores(&self, ctx: &SceneContext<'_>) -> Vec<f64> {
        if self.visible_only {
            self.kernel.convolve_visible(ctx.belief, ctx.scene)
        } else {
            self.kernel.convolve(ctx.belief, ctx.scene)
        }
    }

    fn travel(&self) -> TravelWeighting {
        self.travel
    }
}
