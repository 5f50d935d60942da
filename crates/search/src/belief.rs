//! [`GridBelief`]: the HL belief, a distribution over the free cells of a scene grid.

use hri_nav::{Cell, OccupancyGrid};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::sensor::{Likelihood, SceneObservation, SensorModel};

/// Bayes' rule on a dense distribution: multiplies each probability by `likelihood(state)` and
/// renormalises. When nothing is left (the observation is impossible under the distribution) the
/// distribution is left unchanged and the error names `observation()`.
pub fn bayes(
    p: &mut [f64],
    likelihood: impl Fn(usize) -> f64,
    observation: impl FnOnce() -> String,
) -> Result<()> {
    let next: Vec<f64> = p.iter().enumerate().map(|(s, x)| x * likelihood(s)).collect();
    let z: f64 = next.iter().sum();
    if z.is_nan() || z <= 0.0 || !z.is_finite() {
        return Err(Error::ImpossibleObservation { observation: observation() });
    }
    p.iter_mut().zip(next).for_each(|(x, n)| *x = n / z);
    Ok(())
}

/// A distribution over the cells of a grid where the target may be; non-free cells hold zero.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GridBelief {
    width: usize,
    height: usize,
    p: Vec<f64>,
}

fn xlogx(x: f64) -> f64 {
    if x > 0.0 { x * x.ln() } else { 0.0 }
}

impl GridBelief {
    /// Uniform over the free cells.
    pub fn uniform(grid: &OccupancyGrid) -> Result<Self> {
        Self::from_weights(grid, &vec![1.0; grid.len()])
    }

    /// Uniform over the free cells that `keep` accepts (a human's hint: "it is in room 3").
    pub fn uniform_where(grid: &OccupancyGrid, keep: impl Fn(Cell) -> bool) -> Result<Self> {
        let w: Vec<f64> = (0..grid.len()).map(|i| if keep(grid.cell(i)) { 1.0 } else { 0.0 }).collect();
        Self::from_weights(grid, &w)
    }

    /// Proportional to non-negative weights, one per cell (zeroed on non-free cells).
    pub fn from_weights(grid: &OccupancyGrid, weights: &[f64]) -> Result<Self> {
        if weights.len() != grid.len() {
            return Err(Error::EmptyBelief(format!("{} weights for {} cells", weights.len(), grid.len())));
        }
        let mut p: Vec<f64> = weights
            .iter()
            .enumerate()
            .map(|(i, &w)| if grid.is_free(grid.cell(i)) && w.is_finite() && w > 0.0 { w } else { 0.0 })
            .collect();
        let z: f64 = p.iter().sum();
        if z.is_nan() || z <= 0.0 {
            return Err(Error::EmptyBelief("no free cell has positive weight".into()));
        }
        p.iter_mut().for_each(|x| *x /= z);
        Ok(Self { width: grid.width(), height: grid.height(), p })
    }

    /// Probabilities by cell index.
    pub fn probs(&self) -> &[f64] {
        &self.p
    }

    /// Probability of one cell.
    pub fn prob(&self, cell: Cell) -> f64 {
        if cell.x >= self.width {
            return 0.0;
        }
        self.p.get(cell.y * self.width + cell.x).copied().unwrap_or(0.0)
    }

    /// Grid width.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Grid height.
    pub fn height(&self) -> usize {
        self.height
    }

    /// Shannon entropy in nats.
    pub fn entropy(&self) -> f64 {
        -self.p.iter().map(|&x| xlogx(x)).sum::<f64>()
    }

    /// The most likely cell and its probability (the accuracy of declaring it).
    pub fn best(&self) -> (Cell, f64) {
        let (i, &p) = self
            .p
            .iter()
            .enumerate()
            .fold((0, &0.0), |best, (i, p)| if *p > *best.1 { (i, p) } else { best });
        (Cell::new(i % self.width, i / self.width), p)
    }

    fn check_grid(&self, grid: &OccupancyGrid) -> Result<()> {
        if (grid.width(), grid.height()) != (self.width, self.height) {
            return Err(Error::EmptyBelief(format!(
                "the belief is over a {}x{} grid, the map is {}x{}",
                self.width,
                self.height,
                grid.width(),
                grid.height()
            )));
        }
        Ok(())
    }

    /// Bayes' rule after a scene analysis at `from` that reported `obs`. An observation of probability zero
    /// leaves the belief unchanged and returns [`Error::ImpossibleObservation`].
    pub fn update(
        &mut self,
        grid: &OccupancyGrid,
        sensor: &SensorModel,
        from: Cell,
        obs: SceneObservation,
    ) -> Result<()> {
        self.check_grid(grid)?;
        let view: Vec<u32> = sensor.visible(grid, from).into_iter().map(|i| i as u32).collect();
        self.update_with_view(grid, sensor, from, &view, obs)
    }

    /// [`update`](Self::update) with the visible cells already computed ([`SensorModel::visible`]).
    pub fn update_with_view(
        &mut self,
        grid: &OccupancyGrid,
        sensor: &SensorModel,
        from: Cell,
        view: &[u32],
        obs: SceneObservation,
    ) -> Result<()> {
        let likelihood = sensor.likelihood(grid, from, view, obs)?;
        self.update_with_likelihood(&likelihood, || format!("{obs:?} from {from:?}"))
    }

    /// Bayes' rule with a likelihood already computed (for evidence the scene sensor does not model, such as
    /// [`SensorModel::far_detection`]); `what` names the observation in the error when its probability is zero
    /// (the belief is then unchanged).
    pub fn update_with_likelihood(
        &mut self,
        likelihood: &Likelihood,
        what: impl FnOnce() -> String,
    ) -> Result<()> {
        let mut next = self.p.clone();
        likelihood.multiply(&mut next);
        let z: f64 = next.iter().sum();
        if !(z > 0.0 && z.is_finite()) {
            return Err(Error::ImpossibleObservation { observation: what() });
        }
        next.iter_mut().for_each(|x| *x /= z);
        self.p = next;
        Ok(())
    }

    /// Expected reduction of entropy (nats) from a scene analysis at `from` whose visible cells are `view`.
    /// Runs in O(|view|²), whatever the grid size.
    pub fn information_gain(
        &self,
        grid: &OccupancyGrid,
        sensor: &SensorModel,
        from: Cell,
        view: &[u32],
        sum_xlogx: f64,
    ) -> f64 {
        if view.is_empty() {
            return 0.0;
        }
        let n = view.len() as f64;
        let fp = sensor.false_positive;
        let b_in: f64 = view.iter().map(|&s| self.p[s as usize]).sum();
        let b_out = (1.0 - b_in).max(0.0);
        let xlogx_in: f64 = view.iter().map(|&s| xlogx(self.p[s as usize])).sum();
        let xlogx_out = sum_xlogx - xlogx_in;
        // Σ_{s outside} (b L) log(b L) = L (Σ b log b + B log L)
        let outside = |l: f64| if l > 0.0 { l * (xlogx_out + b_out * l.ln()) } else { 0.0 };
        let det: Vec<f64> = view.iter().map(|&s| sensor.detection_at(from, grid.cell(s as usize))).collect();
        let mut expected = 0.0;
        // Nothing.
        {
            let (mut z, mut wlogw) = (b_out * (1.0 - fp), outside(1.0 - fp));
            for (k, &s) in view.iter().enumerate() {
                let w = self.p[s as usize] * (1.0 - det[k]) * (1.0 - fp);
                z += w;
                wlogw += xlogx(w);
            }
            expected += xlogx(z) - wlogw;
        }
        // A detection at each visible cell.
        if fp > 0.0 || det.iter().any(|&d| d > 0.0) {
            let l_out = fp / n;
            let base_z: f64 = b_out * l_out
                + view
                    .iter()
                    .enumerate()
                    .map(|(k, &s)| self.p[s as usize] * (1.0 - det[k]) * l_out)
                    .sum::<f64>();
            let base_wlogw: f64 = outside(l_out)
                + view
                    .iter()
                    .enumerate()
                    .map(|(k, &s)| xlogx(self.p[s as usize] * (1.0 - det[k]) * l_out))
                    .sum::<f64>();
            for (k, &c) in view.iter().enumerate() {
                let miss = self.p[c as usize] * (1.0 - det[k]) * l_out;
                let hit = self.p[c as usize] * (det[k] + (1.0 - det[k]) * l_out);
                let z = base_z - miss + hit;
                let wlogw = base_wlogw - xlogx(miss) + xlogx(hit);
                expected += xlogx(z) - wlogw;
            }
        }
        (-sum_xlogx - expected).max(0.0)
    }

    /// `Σ p log p` over all cells (minus the entropy), the constant that [`information_gain`](Self::information_gain) needs.
    pub fn sum_xlogx(&self) -> f64 {
        self.p.iter().map(|&x| xlogx(x)).sum()
    }

    /// Replaces the probabilities (same grid), renormalising; used when merging teammates' beliefs.
    pub fn set_probs(&mut self, grid: &OccupancyGrid, p: &[f64]) -> Result<()> {
        *self = Self::from_weights(grid, p)?;
        Ok(())
    }
}
