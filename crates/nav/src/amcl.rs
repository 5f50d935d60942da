//! `amcl`: Monte Carlo localisation on an occupancy grid ([`Amcl`]), as ROS's amcl does it: the odometry
//! motion model with four noise parameters, the likelihood-field laser model over a distance-to-obstacle map
//! ([`ObstacleDistance`]), low-variance resampling when the effective sample size halves, optional random
//! particles when the fast average likelihood falls below the slow one (augmented MCL), and a pose estimate
//! with covariance ([`PoseEstimate`]). [`LaserScan`] and [`raycast`] simulate a laser on the grid.

use rand::{Rng, RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::grid::{OccupancyGrid, Pose2};

/// A planar laser scan (`sensor_msgs/LaserScan`'s fields that matter here), beams counter-clockwise.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LaserScan {
    /// Angle of the first beam relative to the robot's heading, radians.
    pub angle_min: f64,
    /// Angle between beams, radians.
    pub angle_increment: f64,
    /// Ranges at or beyond this are "no return".
    pub range_max: f64,
    /// Measured ranges, metres.
    pub ranges: Vec<f64>,
}

/// The distance along a ray from `(x, y)` at world angle `angle` to the first obstacle or unknown cell (or
/// the map's edge), capped at `max_range`: where the ray enters that cell, found by walking the cells the
/// ray crosses in order (Amanatides and Woo's grid traversal; each cell is visited once).
pub fn raycast(grid: &OccupancyGrid, x: f64, y: f64, angle: f64, max_range: f64) -> f64 {
    let o = grid.origin();
    let res = grid.resolution();
    // The ray in grid units (cells), in the grid's own frame.
    let (so, co) = (-o.yaw).sin_cos();
    let (dx, dy) = (x - o.x, y - o.y);
    let (gx, gy) = ((dx * co - dy * so) / res, (dx * so + dy * co) / res);
    let (s, c) = (angle - o.yaw).sin_cos();
    if !(gx.is_finite() && gy.is_finite() && max_range > 0.0) {
        return 0.0;
    }
    let (w, h) = (grid.width() as i64, grid.height() as i64);
    let (mut cx, mut cy) = (gx.floor() as i64, gy.floor() as i64);
    let blocked = |cx: i64, cy: i64| {
        !(0..w).contains(&cx)
            || !(0..h).contains(&cy)
            || !grid.is_free(crate::grid::Cell { x: cx as usize, y: cy as usize })
    };
    if blocked(cx, cy) {
        return 0.0;
    }
    let limit = max_range / res;
    // Per axis: the step, the ray length (in cells) to the next boundary and between boundaries.
    let axis = |g: f64, d: f64, cell: i64| -> (i64, f64, f64) {
        if d > 1e-12 {
            (1, ((cell + 1) as f64 - g) / d, 1.0 / d)
        } else if d < -1e-12 {
            (-1, (g - cell as f64) / -d, -1.0 / d)
        } else {
            (0, f64::INFINITY, f64::INFINITY)
        }
    };
    let (step_x, mut next_x, delta_x) = axis(gx, c, cx);
    let (step_y, mut next_y, delta_y) = axis(gy, s, cy);
    loop {
        let t = if next_x < next_y {
            cx += step_x;
            let t = next_x;
            next_x += delta_x;
            t
        } else {
            cy += step_y;
            let t = next_y;
            next_y += delta_y;
            t
        };
        if t >= limit {
            return max_range;
        }
        if blocked(cx, cy) {
            return t * res;
        }
    }
}

/// Simulates a scan from `pose`: `beams` beams over `[angle_min, angle_min + fov)`.
pub fn simulate_scan(
    grid: &OccupancyGrid,
    pose: Pose2,
    beams: usize,
    angle_min: f64,
    fov: f64,
    range_max: f64,
) -> LaserScan {
    let inc = fov / beams.max(1) as f64;
    let ranges = (0..beams)
        .map(|i| raycast(grid, pose.x, pose.y, pose.yaw + angle_min + i as f64 * inc, range_max))
        .collect();
    LaserScan { angle_min, angle_increment: inc, range_max, ranges }
}

/// Distance from every cell to the nearest obstacle cell (metres), an exact Euclidean distance transform
/// (Felzenszwalb and Huttenlocher's lower envelope of parabolas, rows then columns). Unknown cells count as
/// obstacles, as walls seen from inside the map.
#[derive(Clone, Debug)]
pub struct ObstacleDistance {
    width: usize,
    height: usize,
    dist: Vec<f64>,
    /// Beyond the map, and the cap of every distance.
    pub max_distance: f64,
}

fn edt_1d(f: &[f64], out: &mut [f64]) {
    let n = f.len();
    if n == 0 {
        return;
    }
    let mut v = vec![0usize; n];
    let mut z = vec![0.0f64; n + 1];
    let mut k = 0usize;
    z[0] = f64::NEG_INFINITY;
    z[1] = f64::INFINITY;
    for q in 1..n {
        let mut s;
        loop {
            let p = v[k];
            s = ((f[q] + (q * q) as f64) - (f[p] + (p * p) as f64)) / (2.0 * (q as f64 - p as f64));
            // z[0] is −∞, so this stops at k = 0 at the latest.
            if s <= z[k] && k > 0 {
                k -= 1;
            } else {
                break;
            }
        }
        k += 1;
        v[k] = q;
        z[k] = s;
        z[k + 1] = f64::INFINITY;
    }
    let mut k = 0;
    for (q, o) in out.iter_mut().enumerate() {
        while z[k + 1] < q as f64 {
            k += 1;
        }
        let p = v[k];
        *o = (q as f64 - p as f64).powi(2) + f[p];
    }
}

impl ObstacleDistance {
    /// The transform of a grid, capped at `max_distance` metres.
    pub fn new(grid: &OccupancyGrid, max_distance: f64) -> Self {
        let (w, h) = (grid.width(), grid.height());
        const BIG: f64 = 1e12;
        let mut f: Vec<f64> =
            (0..w * h).map(|i| if grid.is_free(grid.cell(i)) { BIG } else { 0.0 }).collect();
        let mut row = vec![0.0; w];
        for y in 0..h {
            edt_1d(&f[y * w..(y + 1) * w], &mut row);
            f[y * w..(y + 1) * w].copy_from_slice(&row);
        }
        let mut col = vec![0.0; h];
        let mut out = vec![0.0; h];
        for x in 0..w {
            for y in 0..h {
                col[y] = f[y * w + x];
            }
            edt_1d(&col, &mut out);
            for y in 0..h {
                f[y * w + x] = out[y];
            }
        }
        let res = grid.resolution();
        let dist = f.into_iter().map(|d2| (d2.sqrt() * res).min(max_distance)).collect();
        Self { width: w, height: h, dist, max_distance }
    }

    /// The distance at a world point of `grid` (the grid it was built from).
    #[inline]
    pub fn at(&self, grid: &OccupancyGrid, x: f64, y: f64) -> f64 {
        match grid.world_to_cell(x, y) {
            Some(c) if c.x < self.width && c.y < self.height => self.dist[c.y * self.width + c.x],
            _ => self.max_distance,
        }
    }
}

/// Parameters (ROS amcl's names and defaults where it has them).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AmclParams {
    /// Particles.
    pub particles: usize,
    /// Rotation noise from rotation (`odom_alpha1`).
    pub alpha1: f64,
    /// Rotation noise from translation (`odom_alpha2`).
    pub alpha2: f64,
    /// Translation noise from translation (`odom_alpha3`).
    pub alpha3: f64,
    /// Translation noise from rotation (`odom_alpha4`).
    pub alpha4: f64,
    /// Weight of the hit (Gaussian) part of the beam model (`laser_z_hit`).
    pub z_hit: f64,
    /// Weight of the random part (`laser_z_rand`).
    pub z_rand: f64,
    /// Standard deviation of the hit part, metres (`laser_sigma_hit`).
    pub sigma_hit: f64,
    /// Beams used per scan, evenly spread (`laser_max_beams`).
    pub max_beams: usize,
    /// Distance-transform cap, metres (`laser_likelihood_max_dist`).
    pub max_distance: f64,
    /// Filter updates wait for this much translation (`update_min_d`, metres) ...
    pub update_min_d: f64,
    /// ... or rotation (`update_min_a`, radians).
    pub update_min_a: f64,
    /// Slow and fast averaging rates of the likelihood for random particles (`recovery_alpha_slow`,
    /// `recovery_alpha_fast`); 0 and 0 disable them, as in ROS.
    pub recovery_alpha_slow: f64,
    /// See `recovery_alpha_slow`.
    pub recovery_alpha_fast: f64,
}

impl Default for AmclParams {
    fn default() -> Self {
        AmclParams {
            particles: 500,
            alpha1: 0.2,
            alpha2: 0.2,
            alpha3: 0.2,
            alpha4: 0.2,
            z_hit: 0.95,
            z_rand: 0.05,
            sigma_hit: 0.2,
            max_beams: 30,
            max_distance: 2.0,
            update_min_d: 0.2,
            update_min_a: std::f64::consts::PI / 6.0,
            recovery_alpha_slow: 0.0,
            recovery_alpha_fast: 0.0,
        }
    }
}

impl AmclParams {
    /// Checks the fields; the error names the bad one.
    pub fn check(&self) -> Result<()> {
        let bad = |field: &str, why: String| Err(Error::Grid(format!("amcl parameter `{field}`: {why}")));
        if self.particles < 10 || self.particles > 1_000_000 {
            return bad("particles", format!("{}: use 10 to 1,000,000", self.particles));
        }
        for (f, v) in [
            ("alpha1", self.alpha1),
            ("alpha2", self.alpha2),
            ("alpha3", self.alpha3),
            ("alpha4", self.alpha4),
        ] {
            if !(v >= 0.0 && v.is_finite()) {
                return bad(f, format!("{v} must be a non-negative number"));
            }
        }
        if !(self.z_hit >= 0.0 && self.z_rand >= 0.0 && self.z_hit + self.z_rand > 0.0) {
            return bad("z_hit", "z_hit and z_rand must be non-negative and not both 0".into());
        }
        if !(self.sigma_hit > 0.0 && self.sigma_hit.is_finite()) {
            return bad("sigma_hit", format!("{} must be positive", self.sigma_hit));
        }
        if self.max_beams < 2 {
            return bad("max_beams", "use at least 2 beams".into());
        }
        if !(self.max_distance > 0.0 && self.max_distance.is_finite()) {
            return bad("max_distance", format!("{} must be positive", self.max_distance));
        }
        if !(0.0..1.0).contains(&self.recovery_alpha_slow) || !(0.0..1.0).contains(&self.recovery_alpha_fast)
        {
            return bad("recovery_alpha_slow", "the recovery rates must be in [0, 1)".into());
        }
        Ok(())
    }
}

/// A pose with its covariance over (x, y, yaw).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PoseEstimate {
    /// The mean pose (yaw: circular mean).
    pub pose: Pose2,
    /// Covariance of (x, y, yaw).
    pub covariance: [[f64; 3]; 3],
}

/// A weighted pose hypothesis.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Particle {
    /// The pose.
    pub pose: Pose2,
    /// Its weight (the set sums to 1).
    pub weight: f64,
}

/// An angle brought into [−π, π).
pub fn wrap_angle(a: f64) -> f64 {
    let t = std::f64::consts::TAU;
    (a + std::f64::consts::PI).rem_euclid(t) - std::f64::consts::PI
}

/// A draw from N(0, sd²) (Box-Muller; two uniforms per draw; 0 without drawing when `sd <= 0`).
pub fn sample_normal<R: Rng + ?Sized>(rng: &mut R, sd: f64) -> f64 {
    if sd <= 0.0 {
        return 0.0;
    }
    // Box-Muller.
    let u1 = 1.0 - rng.random::<f64>();
    let u2 = rng.random::<f64>();
    sd * (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// The particle filter.
#[derive(Clone, Debug)]
pub struct Amcl {
    params: AmclParams,
    grid: OccupancyGrid,
    field: ObstacleDistance,
    particles: Vec<Particle>,
    rng: Xoshiro256PlusPlus,
    last_odom: Option<Pose2>,
    w_slow: f64,
    w_fast: f64,
    free: Vec<usize>,
    /// Filter updates done (motion + laser).
    pub updates: usize,
}

impl Amcl {
    /// A filter with `params.particles` particles drawn around `initial` (its covariance's diagonal).
    pub fn new(grid: &OccupancyGrid, params: AmclParams, initial: PoseEstimate, seed: u64) -> Result<Self> {
        params.check()?;
        let free: Vec<usize> = (0..grid.len()).filter(|&i| grid.is_free(grid.cell(i))).collect();
        if free.is_empty() {
            return Err(Error::Grid("the map has no free cell to localise in".into()));
        }
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let sd = [0, 1, 2].map(|i| initial.covariance[i][i].max(0.0).sqrt());
        let n = params.particles;
        let particles = (0..n)
            .map(|_| Particle {
                pose: Pose2 {
                    x: initial.pose.x + sample_normal(&mut rng, sd[0]),
                    y: initial.pose.y + sample_normal(&mut rng, sd[1]),
                    yaw: wrap_angle(initial.pose.yaw + sample_normal(&mut rng, sd[2])),
                },
                weight: 1.0 / n as f64,
            })
            .collect();
        Ok(Self {
            field: ObstacleDistance::new(grid, params.max_distance),
            grid: grid.clone(),
            params,
            particles,
            rng,
            last_odom: None,
            w_slow: 0.0,
            w_fast: 0.0,
            free,
            updates: 0,
        })
    }

    /// The particles.
    pub fn particles(&self) -> &[Particle] {
        &self.particles
    }

    fn random_pose(&mut self) -> Pose2 {
        let i = self.free[self.rng.random_range(0..self.free.len())];
        let (x, y) = self.grid.cell_center(self.grid.cell(i));
        let r = self.grid.resolution();
        Pose2 {
            x: x + (self.rng.random::<f64>() - 0.5) * r,
            y: y + (self.rng.random::<f64>() - 0.5) * r,
            yaw: (self.rng.random::<f64>() - 0.5) * std::f64::consts::TAU,
        }
    }

    /// Moves every particle by the odometry increment from `from` to `to` with the odometry motion model
    /// (rotate, translate, rotate, each with noise from the four alphas).
    fn predict(&mut self, from: Pose2, to: Pose2) {
        let (dx, dy) = (to.x - from.x, to.y - from.y);
        let trans = (dx * dx + dy * dy).sqrt();
        let rot1 = if trans < 0.01 { 0.0 } else { wrap_angle(dy.atan2(dx) - from.yaw) };
        let rot2 = wrap_angle(to.yaw - from.yaw - rot1);
        // Rotations near ±π count as small (moving backwards), as ROS's model does.
        let small = |a: f64| a.abs().min((std::f64::consts::PI - a.abs()).abs());
        let (r1, r2) = (small(rot1), small(rot2));
        let p = &self.params;
        let sd_rot1 = (p.alpha1 * r1 * r1 + p.alpha2 * trans * trans).sqrt();
        let sd_trans = (p.alpha3 * trans * trans + p.alpha4 * (r1 * r1 + r2 * r2)).sqrt();
        let sd_rot2 = (p.alpha1 * r2 * r2 + p.alpha2 * trans * trans).sqrt();
        for k in 0..self.particles.len() {
            let h1 = rot1 - sample_normal(&mut self.rng, sd_rot1);
            let ht = trans - sample_normal(&mut self.rng, sd_trans);
            let h2 = rot2 - sample_normal(&mut self.rng, sd_rot2);
            let q = &mut self.particles[k].pose;
            q.x += ht * (q.yaw + h1).cos();
            q.y += ht * (q.yaw + h1).sin();
            q.yaw = wrap_angle(q.yaw + h1 + h2);
        }
    }

    /// Weighs the particles by the likelihood-field model; returns the mean per-beam likelihood (geometric).
    fn correct(&mut self, scan: &LaserScan) -> f64 {
        let n = scan.ranges.len();
        if n == 0 {
            return 1.0;
        }
        let beams = self.params.max_beams.min(n);
        let stride = n as f64 / beams as f64;
        let chosen: Vec<(f64, f64)> = (0..beams)
            .map(|b| {
                let i = ((b as f64 * stride) as usize).min(n - 1);
                (scan.angle_min + i as f64 * scan.angle_increment, scan.ranges[i])
            })
            .filter(|(_, r)| r.is_finite() && *r < scan.range_max && *r > 0.0)
            .collect();
        if chosen.is_empty() {
            return 1.0;
        }
        let p = &self.params;
        let denom = 2.0 * p.sigma_hit * p.sigma_hit;
        let rand = p.z_rand / scan.range_max;
        let mut logs = Vec::with_capacity(self.particles.len());
        for part in &self.particles {
            let mut lw = 0.0;
            for &(a, r) in &chosen {
                let (s, c) = (part.pose.yaw + a).sin_cos();
                let d = self.field.at(&self.grid, part.pose.x + r * c, part.pose.y + r * s);
                lw += (p.z_hit * (-d * d / denom).exp() + rand).ln();
            }
            logs.push(lw);
        }
        let top = logs.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let mut total = 0.0;
        for (part, l) in self.particles.iter_mut().zip(&logs) {
            part.weight *= (l - top).exp();
            total += part.weight;
        }
        if total > 0.0 && total.is_finite() {
            self.particles.iter_mut().for_each(|q| q.weight /= total);
        } else {
            let w = 1.0 / self.particles.len() as f64;
            self.particles.iter_mut().for_each(|q| q.weight = w);
        }
        let mean_log = logs.iter().sum::<f64>() / logs.len() as f64;
        (mean_log / chosen.len() as f64).exp()
    }

    /// Low-variance resampling, with random particles in proportion to `1 − w_fast / w_slow` when recovery
    /// is on.
    fn resample(&mut self, w_avg: f64) {
        let (sa, fa) = (self.params.recovery_alpha_slow, self.params.recovery_alpha_fast);
        let mut random_fraction = 0.0;
        if sa > 0.0 && fa > 0.0 {
            self.w_slow = if self.w_slow == 0.0 { w_avg } else { self.w_slow + sa * (w_avg - self.w_slow) };
            self.w_fast = if self.w_fast == 0.0 { w_avg } else { self.w_fast + fa * (w_avg - self.w_fast) };
            random_fraction = (1.0 - self.w_fast / self.w_slow.max(1e-300)).max(0.0);
        }
        let n = self.particles.len();
        let step = 1.0 / n as f64;
        let mut u = self.rng.random::<f64>() * step;
        let mut c = self.particles[0].weight;
        let mut i = 0;
        let mut out = Vec::with_capacity(n);
        for _ in 0..n {
            if self.rng.random::<f64>() < random_fraction {
                out.push(Particle { pose: self.random_pose(), weight: step });
                u += step;
                continue;
            }
            while u > c && i + 1 < n {
                i += 1;
                c += self.particles[i].weight;
            }
            out.push(Particle { pose: self.particles[i].pose, weight: step });
            u += step;
        }
        self.particles = out;
    }

    /// Feeds one odometry reading (the robot's pose in its odometry frame) and, optionally, a scan taken there.
    /// The filter moves and weighs its particles once the odometry has moved `update_min_d` or turned
    /// `update_min_a` since the last update (the first call only records the odometry). Returns whether it
    /// updated.
    pub fn update(&mut self, odom: Pose2, scan: Option<&LaserScan>) -> bool {
        let Some(last) = self.last_odom else {
            self.last_odom = Some(odom);
            return false;
        };
        let d = ((odom.x - last.x).powi(2) + (odom.y - last.y).powi(2)).sqrt();
        let a = wrap_angle(odom.yaw - last.yaw).abs();
        if d < self.params.update_min_d && a < self.params.update_min_a {
            return false;
        }
        self.predict(last, odom);
        self.last_odom = Some(odom);
        if let Some(scan) = scan {
            let w_avg = self.correct(scan);
            let n_eff = 1.0 / self.particles.iter().map(|p| p.weight * p.weight).sum::<f64>();
            if n_eff < self.particles.len() as f64 / 2.0 || self.params.recovery_alpha_slow > 0.0 {
                self.resample(w_avg);
            }
        }
        self.updates += 1;
        true
    }

    /// The weighted mean pose and covariance.
    pub fn estimate(&self) -> PoseEstimate {
        let (mut x, mut y, mut s, mut c) = (0.0, 0.0, 0.0, 0.0);
        for p in &self.particles {
            x += p.weight * p.pose.x;
            y += p.weight * p.pose.y;
            s += p.weight * p.pose.yaw.sin();
            c += p.weight * p.pose.yaw.cos();
        }
        let yaw = s.atan2(c);
        let mut cov = [[0.0; 3]; 3];
        for p in &self.particles {
            let d = [p.pose.x - x, p.pose.y - y, wrap_angle(p.pose.yaw - yaw)];
            for i in 0..3 {
                for j in 0..3 {
                    cov[i][j] += p.weight * d[i] * d[j];
                }
            }
        }
        PoseEstimate { pose: Pose2 { x, y, yaw }, covariance: cov }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::{Cell, OCCUPIED};

    #[test]
    fn the_distance_transform_is_exact_on_a_small_grid() {
        let mut g = OccupancyGrid::free(9, 7, 1.0).unwrap();
        g.set(Cell::new(2, 3), OCCUPIED);
        g.set(Cell::new(7, 1), OCCUPIED);
        let f = ObstacleDistance::new(&g, 100.0);
        for c in (0..g.len()).map(|i| g.cell(i)) {
            let brute = [(2.0, 3.0), (7.0, 1.0)]
                .iter()
                .map(|(ox, oy)| ((c.x as f64 - ox).powi(2) + (c.y as f64 - oy).powi(2)).sqrt())
                .fold(f64::INFINITY, f64::min);
            let (wx, wy) = g.cell_center(c);
            assert!((f.at(&g, wx, wy) - brute).abs() < 1e-9, "{c:?}");
        }
    }

    #[test]
    fn rays_stop_at_walls() {
        let mut g = OccupancyGrid::free(20, 10, 0.1).unwrap();
        for y in 0..10 {
            g.set(Cell::new(15, y), OCCUPIED);
        }
        let r = raycast(&g, 0.55, 0.5, 0.0, 5.0);
        assert!((r - 0.95).abs() < 0.03, "{r}");
        assert!(raycast(&g, 0.55, 0.5, std::f64::consts::PI, 5.0) < 0.6);
    }
}
