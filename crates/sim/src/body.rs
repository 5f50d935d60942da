//! The robot's body: differential drive stopped by walls, odometry that drifts, and a noisy laser.

use hri_nav::{LaserScan, OccupancyGrid, Pose2, Twist, sample_normal, simulate_scan, wrap_angle};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

use crate::{Result, param};

/// Noise and sensor parameters of the body.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BodyParams {
    /// Odometry's translation error, as a fraction of the distance moved (standard deviation).
    pub odom_translation_noise: f64,
    /// Odometry's rotation error, as a fraction of the turn (standard deviation).
    pub odom_rotation_noise: f64,
    /// Odometry's rotation error per step whatever the turn, radians.
    pub odom_rotation_floor: f64,
    /// Laser beams over the full turn.
    pub beams: usize,
    /// Laser range, metres.
    pub range_max: f64,
    /// Laser range noise (standard deviation), metres.
    pub range_noise: f64,
}

impl Default for BodyParams {
    fn default() -> Self {
        BodyParams {
            odom_translation_noise: 0.05,
            odom_rotation_noise: 0.05,
            odom_rotation_floor: 0.002,
            beams: 180,
            range_max: 8.0,
            range_noise: 0.02,
        }
    }
}

impl BodyParams {
    /// Checks the fields; the error names the bad one.
    pub fn check(&self) -> Result<()> {
        for (name, v) in [
            ("odom_translation_noise", self.odom_translation_noise),
            ("odom_rotation_noise", self.odom_rotation_noise),
            ("odom_rotation_floor", self.odom_rotation_floor),
            ("range_noise", self.range_noise),
        ] {
            if !(0.0..1.0).contains(&v) {
                return Err(param(name, format!("{v} must be in [0, 1)")));
            }
        }
        if !(1..=4096).contains(&self.beams) {
            return Err(param("beams", format!("{}: use 1 to 4096", self.beams)));
        }
        if !(self.range_max > 0.0 && self.range_max < 100.0) {
            return Err(param("range_max", format!("{} m must be in (0, 100)", self.range_max)));
        }
        Ok(())
    }
}

/// The body: its true pose, its odometry, the distance it drove.
#[derive(Clone, Debug)]
pub struct Body {
    params: BodyParams,
    /// The true pose (map frame).
    pub truth: Pose2,
    /// The odometry pose (drifts from the truth).
    pub odom: Pose2,
    /// Metres driven.
    pub distance: f64,
    rng: Xoshiro256PlusPlus,
}

impl Body {
    /// A body at `start` (odometry starts there too).
    pub fn new(start: Pose2, params: BodyParams, seed: u64) -> Result<Body> {
        params.check()?;
        Ok(Body {
            params,
            truth: start,
            odom: start,
            distance: 0.0,
            rng: Xoshiro256PlusPlus::seed_from_u64(seed),
        })
    }

    /// Its parameters.
    pub fn params(&self) -> &BodyParams {
        &self.params
    }

    /// Moves for `dt` seconds under `cmd` (a wall stops the move, not the turn) and drifts the odometry.
    /// Returns the distance moved.
    pub fn step(&mut self, map: &OccupancyGrid, cmd: Twist, dt: f64) -> f64 {
        let (v, w) = (cmd.linear, cmd.angular);
        let p = self.truth;
        let next = Pose2 {
            x: p.x + v * dt * (p.yaw + w * dt / 2.0).cos(),
            y: p.y + v * dt * (p.yaw + w * dt / 2.0).sin(),
            yaw: wrap_angle(p.yaw + w * dt),
        };
        let moved = if map.world_to_cell(next.x, next.y).is_some_and(|c| map.is_free(c)) {
            let d = ((next.x - p.x).powi(2) + (next.y - p.y).powi(2)).sqrt();
            self.truth = next;
            d
        } else {
            self.truth.yaw = next.yaw;
            0.0
        };
        self.distance += moved;
        let b = &self.params;
        let o_trans = moved * (1.0 + sample_normal(&mut self.rng, b.odom_translation_noise));
        let o_rot = w * dt
            + sample_normal(&mut self.rng, b.odom_rotation_noise * (w * dt).abs() + b.odom_rotation_floor);
        self.odom.x += o_trans * (self.odom.yaw + o_rot / 2.0).cos();
        self.odom.y += o_trans * (self.odom.yaw + o_rot / 2.0).sin();
        self.odom.yaw = wrap_angle(self.odom.yaw + o_rot);
        moved
    }

    /// A laser scan from the true pose over the full turn, with range noise on the returns.
    pub fn scan(&mut self, map: &OccupancyGrid) -> LaserScan {
        let b = &self.params;
        let mut s = simulate_scan(
            map,
            self.truth,
            b.beams,
            -std::f64::consts::PI,
            std::f64::consts::TAU,
            b.range_max,
        );
        let (max, sd) = (b.range_max, b.range_noise);
        s.ranges.iter_mut().for_each(|r| {
            if *r < max {
                *r = (*r + sample_normal(&mut self.rng, sd)).max(0.0);
            }
        });
        s
    }
}
