//! The scene sensor: what the robot learns by moving to a cell and analysing the scene there.

use hri_nav::{Cell, OccupancyGrid};
use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};

use crate::error::{Result, param};

/// What one scene analysis reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum SceneObservation {
    /// The target was not seen.
    Nothing,
    /// The target was reported in this cell (a true detection or a false positive).
    Detected(Cell),
}

/// `P(observation | target in cell)` of one scene analysis: `outside` for every cell out of view, and the
/// value of each visible cell.
#[derive(Clone, Debug, PartialEq)]
pub struct Likelihood {
    /// The likelihood of cells out of view.
    pub outside: f64,
    /// `(cell index, likelihood)` of the visible cells.
    pub inside: Vec<(usize, f64)>,
}

impl Likelihood {
    /// Multiplies a distribution (one value per cell) by the likelihood, without normalising.
    pub fn multiply(&self, p: &mut [f64]) {
        let inside: Vec<(usize, f64)> =
            self.inside.iter().filter_map(|&(s, l)| p.get(s).map(|x| (s, x * l))).collect();
        p.iter_mut().for_each(|x| *x *= self.outside);
        for (s, v) in inside {
            p[s] = v;
        }
    }

    /// Adds the log-likelihood to log-evidence (one value per cell).
    pub fn add_log(&self, e: &mut [f64]) {
        let inside: Vec<(usize, f64)> =
            self.inside.iter().filter_map(|&(s, l)| e.get(s).map(|x| (s, x + l.ln()))).collect();
        let outside = self.outside.ln();
        e.iter_mut().for_each(|x| *x += outside);
        for (s, v) in inside {
            e[s] = v;
        }
    }
}

/// Detection model of a scene analysis from a viewpoint cell.
///
/// The robot pans its camera at the viewpoint, so the field of view is the square window of Chebyshev radius
/// [`range`](Self::range) around it, less the cells hidden behind obstacles (line of sight on the grid).
/// If the target is in a visible cell at distance `d`, it is detected there with probability
/// `detection[d]`; otherwise, with probability `false_positive`, a detection is reported at a visible cell
/// drawn uniformly. The hierarchy's lower levels supply `detection` and `false_positive` when they exist
/// ([`SensorModel::with_rates`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SensorModel {
    /// Chebyshev radius of the field of view, in cells.
    pub range: usize,
    /// Probability of detecting the target at each Chebyshev distance `0..=range`.
    pub detection: Vec<f64>,
    /// Probability of a false detection when the target is not detected.
    pub false_positive: f64,
}

impl Default for SensorModel {
    fn default() -> Self {
        SensorModel { range: 2, detection: vec![0.9, 0.7, 0.4], false_positive: 0.05 }
    }
}

impl SensorModel {
    /// The default geometry with detection rates scaled so that the rate in the viewpoint cell is
    /// `true_positive` (for example the IL policy's measured accuracy), and the given false-positive rate.
    pub fn with_rates(true_positive: f64, false_positive: f64) -> Self {
        let base = SensorModel::default();
        let scale = true_positive / base.detection[0];
        SensorModel {
            detection: base.detection.iter().map(|d| (d * scale).min(1.0)).collect(),
            false_positive,
            ..base
        }
    }

    /// The default field of view's shape with the given detection rates by Chebyshev distance (their number
    /// sets the range) and false-positive rate, checked.
    pub fn by_distance(detection: Vec<f64>, false_positive: f64) -> Result<Self> {
        if detection.is_empty() {
            return Err(param("detection", "give at least the viewpoint cell's detection rate"));
        }
        let sensor = SensorModel { range: detection.len() - 1, detection, false_positive };
        sensor.check()?;
        Ok(sensor)
    }

    /// Checks the fields; the error names the bad one.
    pub fn check(&self) -> Result<()> {
        if self.detection.len() != self.range + 1 {
            return Err(param(
                "detection",
                format!("{} rates for range {}; give range + 1", self.detection.len(), self.range),
            ));
        }
        if let Some(d) = self.detection.iter().find(|d| !(0.0..=1.0).contains(*d)) {
            return Err(param("detection", format!("{d} is not a probability")));
        }
        if !(0.0..1.0).contains(&self.false_positive) {
            return Err(param("false_positive", format!("{} must be in [0, 1)", self.false_positive)));
        }
        Ok(())
    }

    /// The free cells visible from `from` (the viewpoint itself first), by index.
    pub fn visible(&self, grid: &OccupancyGrid, from: Cell) -> Vec<usize> {
        let mut out = Vec::with_capacity((2 * self.range + 1).pow(2));
        if grid.is_free(from) {
            out.push(grid.index(from));
        }
        let r = self.range as i64;
        for dy in -r..=r {
            for dx in -r..=r {
                if dx == 0 && dy == 0 {
                    continue;
                }
                if let Some(c) = grid.checked_cell(from.x as i64 + dx, from.y as i64 + dy)
                    && grid.is_free(c)
                    && grid.line_of_sight(from, c)
                {
                    out.push(grid.index(c));
                }
            }
        }
        out
    }

    /// Detection probability of the target in `target` seen from `from` (0 outside the range).
    pub fn detection_at(&self, from: Cell, target: Cell) -> f64 {
        self.detection.get(from.chebyshev(target)).copied().unwrap_or(0.0)
    }

    /// The likelihood of an observation from `from` (whose visible cells are `view`) for every target cell.
    /// A detection in a cell out of view is an error.
    pub fn likelihood(
        &self,
        grid: &OccupancyGrid,
        from: Cell,
        view: &[u32],
        obs: SceneObservation,
    ) -> Result<Likelihood> {
        let n = view.len() as f64;
        let fp = if view.is_empty() { 0.0 } else { self.false_positive };
        let detected = match obs {
            SceneObservation::Nothing => None,
            SceneObservation::Detected(c) => {
                let i = grid.index(c);
                if c.x >= grid.width() || !view.contains(&(i as u32)) {
                    return Err(crate::Error::ImpossibleObservation {
                        observation: format!("{obs:?} (not in view from {from:?})"),
                    });
                }
                Some(i)
            }
        };
        let outside = match detected {
            None => 1.0 - fp,
            Some(_) => fp / n,
        };
        let inside = view
            .iter()
            .map(|&s| {
                let s = s as usize;
                let ps = self.detection_at(from, grid.cell(s));
                let l = match detected {
                    None => (1.0 - ps) * (1.0 - fp),
                    Some(c) if c == s => ps + (1.0 - ps) * fp / n,
                    Some(_) => (1.0 - ps) * fp / n,
                };
                (s, l)
            })
            .collect();
        Ok(Likelihood { outside, inside })
    }

    /// The likelihood of a detection beyond the field of view, at `cell` (a camera sees farther than the
    /// scene analysis is modelled to): the cells within Chebyshev distance 1 of it are `ratio` times as
    /// likely to hold the target as the rest (the detection's true- over false-positive rate at that range).
    /// A ratio below 1 or not finite is an error.
    pub fn far_detection(&self, grid: &OccupancyGrid, cell: Cell, ratio: f64) -> Result<Likelihood> {
        if !(ratio.is_finite() && ratio >= 1.0) {
            return Err(param("far_detection.ratio", format!("{ratio} must be finite and at least 1")));
        }
        let mut inside = Vec::with_capacity(9);
        for dy in -1..=1i64 {
            for dx in -1..=1i64 {
                if let Some(c) = grid.checked_cell(cell.x as i64 + dx, cell.y as i64 + dy)
                    && grid.is_free(c)
                {
                    inside.push((grid.index(c), ratio));
                }
            }
        }
        Ok(Likelihood { outside: 1.0, inside })
    }

    /// Draws the observation of a scene analysis at `from` when the target is at `target`.
    pub fn sample<R: Rng + ?Sized>(
        &self,
        grid: &OccupancyGrid,
        from: Cell,
        target: Cell,
        rng: &mut R,
    ) -> SceneObservation {
        let view = self.visible(grid, from);
        let target_i = grid.index(target);
        let p = if view.contains(&target_i) { self.detection_at(from, target) } else { 0.0 };
        if rng.random::<f64>() < p {
            return SceneObservation::Detected(target);
        }
        if !view.is_empty() && rng.random::<f64>() < self.false_positive {
            let k = rng.random_range(0..view.len());
            return SceneObservation::Detected(grid.cell(view[k]));
        }
        SceneObservation::Nothing
    }
}
