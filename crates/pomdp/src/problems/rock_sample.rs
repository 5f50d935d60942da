//! RockSample (Smith & Simmons, 2004): a rover on an `n x n` grid with `k` rocks of unknown value.
//!
//! ## Description
//! The rover knows where it is and where the rocks are, not which rocks are good. It can check a rock from
//! afar with a noisy sensor that gets worse with distance, sample the rock it stands on, and leave the grid
//! to the east.
//!
//! ## Actions
//! `0` north (`y + 1`), `1` east (`x + 1`), `2` south, `3` west, `4 + i` check rock `i`, `4 + k` sample.
//!
//! ## Observations
//! `0` ("good") or `1` ("bad"), from a check: right with probability `(1 + η(d)) / 2` where `d` is the
//! Euclidean distance to the rock and `η` the [`Sensor`] efficiency. Every other action observes `0`.
//!
//! ## Rewards
//! `+10` for leaving to the east, `+10` for sampling a good rock (which then turns bad), `-10` for sampling
//! a bad one, `-100` for a move off the grid elsewhere or a sample where there is no rock.
//!
//! ## Starting state
//! The rover at [`RockSample::start`]; each rock good with probability 1/2, independently.
//!
//! ## Episode end
//! Leaving the grid (east: the exit; elsewhere: a crash) or sampling off a rock reaches the terminal state.
//!
//! ## Arguments
//! Grid size, rock positions, start, sensor. [`RockSample::rs_7_8`] and [`RockSample::rs_4_4`] are the
//! instances of ZMDP's generators (the files `RockSample_7_8.pomdp` and `RockSample_4_4.pomdp`), and
//! [`RockSample::to_pomdp`] writes the same explicit model with the same state numbering: state
//! `(x * n + y) * 2^k + bits` (rock `i` good when bit `k - 1 - i` is set), then the terminal state.

use rand::{Rng, RngExt};

use crate::belief::Belief;
use crate::error::{Error, Result};
use crate::generative::{Generative, Step};
use crate::model::{Pomdp, PomdpBuilder};
use crate::space::Space;

/// How the check sensor's efficiency falls with distance `d`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Sensor {
    /// `η = exp(-d)` (ZMDP's RockSample_4_4).
    Exponential,
    /// `η = 2^(-d / h)`: halves every `h` cells (ZMDP's 5_7 and 7_8 use `h = 20`).
    HalfDistance(f64),
}

impl Sensor {
    fn efficiency(self, d: f64) -> f64 {
        match self {
            Sensor::Exponential => (-d).exp(),
            Sensor::HalfDistance(h) => 2f64.powf(-d / h),
        }
    }
}

/// A RockSample instance. See the [module docs](self).
#[derive(Clone, Debug, PartialEq)]
pub struct RockSample {
    /// Grid side.
    pub size: usize,
    /// Rock positions `(x, y)`.
    pub rocks: Vec<(usize, usize)>,
    /// The rover's start `(x, y)`.
    pub start: (usize, usize),
    /// Check sensor.
    pub sensor: Sensor,
    /// Discount factor.
    pub discount: f64,
}

/// A state: the rover's cell and which rocks are good (bit `i` for rock `i`), or the terminal state.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct RockState {
    /// Column.
    pub x: u8,
    /// Row.
    pub y: u8,
    /// Bit `i` set: rock `i` is good.
    pub good: u32,
    /// The episode is over.
    pub terminal: bool,
}

impl RockSample {
    /// RockSample(7,8) as ZMDP generates it: rocks at (2,0) (0,1) (3,1) (6,3) (2,4) (3,4) (5,5) (1,6),
    /// start (0,3), `η = 2^(-d/20)`.
    pub fn rs_7_8() -> Self {
        RockSample {
            size: 7,
            rocks: vec![(2, 0), (0, 1), (3, 1), (6, 3), (2, 4), (3, 4), (5, 5), (1, 6)],
            start: (0, 3),
            sensor: Sensor::HalfDistance(20.0),
            discount: 0.95,
        }
    }

    /// RockSample(4,4) as ZMDP generates it: rocks at (3,1) (2,1) (1,3) (1,0), start (0,2), `η = exp(-d)`.
    pub fn rs_4_4() -> Self {
        RockSample {
            size: 4,
            rocks: vec![(3, 1), (2, 1), (1, 3), (1, 0)],
            start: (0, 2),
            sensor: Sensor::Exponential,
            discount: 0.95,
        }
    }

    /// Validates, naming the bad field.
    pub fn check(&self) -> Result<()> {
        if self.size == 0 || self.size > 64 {
            return Err(Error::param("size", "must be between 1 and 64"));
        }
        if self.rocks.len() > 20 {
            return Err(Error::param(
                "rocks",
                "at most 20 rocks (the explicit model has 2^k states per cell)",
            ));
        }
        if self
            .rocks
            .iter()
            .chain(std::iter::once(&self.start))
            .any(|&(x, y)| x >= self.size || y >= self.size)
        {
            return Err(Error::param("rocks", "every rock and the start must lie on the grid"));
        }
        for (i, r) in self.rocks.iter().enumerate() {
            if self.rocks[..i].contains(r) {
                return Err(Error::param(
                    "rocks",
                    format!("two rocks at {r:?}; each cell holds at most one"),
                ));
            }
        }
        if !(0.0..1.0).contains(&self.discount) {
            return Err(Error::param("discount", "must be in [0, 1)"));
        }
        Ok(())
    }

    fn k(&self) -> usize {
        self.rocks.len()
    }

    /// The sample action.
    pub fn sample_action(&self) -> usize {
        4 + self.k()
    }

    /// The rock at `(x, y)`, if any.
    pub fn rock_at(&self, x: u8, y: u8) -> Option<usize> {
        self.rocks.iter().position(|&(rx, ry)| rx == x as usize && ry == y as usize)
    }

    /// Probability that a check of rock `i` from `(x, y)` reports the truth.
    pub fn check_accuracy(&self, i: usize, x: u8, y: u8) -> f64 {
        let (rx, ry) = self.rocks[i];
        let d = ((rx as f64 - x as f64).powi(2) + (ry as f64 - y as f64).powi(2)).sqrt();
        (1.0 + self.sensor.efficiency(d)) / 2.0
    }

    /// The explicit model's number for a state.
    pub fn state_index(&self, s: &RockState) -> usize {
        let k = self.k();
        if s.terminal {
            return (self.size * self.size) << k;
        }
        // The files number rock 0 as the highest bit.
        let mut bits = 0usize;
        for i in 0..k {
            if s.good >> i & 1 == 1 {
                bits |= 1 << (k - 1 - i);
            }
        }
        ((s.x as usize * self.size + s.y as usize) << k) | bits
    }

    /// The deterministic part of a step: next state and reward.
    fn transition(&self, s: &RockState, a: usize) -> (RockState, f64) {
        if s.terminal {
            return (*s, 0.0);
        }
        let n = self.size as i32;
        let crash = RockState { terminal: true, ..*s };
        let (x, y) = (s.x as i32, s.y as i32);
        let moved = |nx: i32, ny: i32| RockState { x: nx as u8, y: ny as u8, ..*s };
        match a {
            0 if y + 1 < n => (moved(x, y + 1), 0.0),
            1 if x + 1 < n => (moved(x + 1, y), 0.0),
            1 => (crash, 10.0),
            2 if y > 0 => (moved(x, y - 1), 0.0),
            3 if x > 0 => (moved(x - 1, y), 0.0),
            0..=3 => (crash, -100.0),
            a if a == self.sample_action() => match self.rock_at(s.x, s.y) {
                Some(i) if s.good >> i & 1 == 1 => (RockState { good: s.good & !(1 << i), ..*s }, 10.0),
                Some(_) => (*s, -10.0),
                None => (crash, -100.0),
            },
            _ => (*s, 0.0),
        }
    }

    /// The explicit model, numbered as ZMDP numbers it (see the module docs).
    pub fn to_pomdp(&self) -> Result<Pomdp> {
        self.check()?;
        let k = self.k();
        let cells = self.size * self.size;
        let ns = (cells << k) + 1;
        let na = 5 + k;
        let mut b = PomdpBuilder::new(Space::indexed(ns), Space::indexed(na), Space::indexed(2));
        b.discount(self.discount);
        let mut states = Vec::with_capacity(ns);
        for x in 0..self.size as u8 {
            for y in 0..self.size as u8 {
                for good in 0..1u32 << k {
                    states.push(RockState { x, y, good, terminal: false });
                }
            }
        }
        states.push(RockState { x: 0, y: 0, good: 0, terminal: true });
        for s in &states {
            let si = self.state_index(s);
            for a in 0..na {
                let (next, r) = self.transition(s, a);
                b.transition(a, si, self.state_index(&next), 1.0).reward(a, si, r);
                // O is defined for every state reached or not, as the files define it.
                let p_good = self.p_good_observation(s, a);
                if p_good > 0.0 {
                    b.observation(a, si, 0, p_good);
                }
                if p_good < 1.0 {
                    b.observation(a, si, 1, 1.0 - p_good);
                }
            }
        }
        let mut start = Vec::new();
        for good in 0..1u32 << k {
            let s = RockState { x: self.start.0 as u8, y: self.start.1 as u8, good, terminal: false };
            start.push((self.state_index(&s), 1.0));
        }
        b.initial(Belief::from_pairs(ns, start)?);
        b.build()
    }

    /// `P(o = good | next state, a)`.
    fn p_good_observation(&self, next: &RockState, a: usize) -> f64 {
        if next.terminal || a < 4 || a >= self.sample_action() {
            return 1.0;
        }
        let i = a - 4;
        let acc = self.check_accuracy(i, next.x, next.y);
        if next.good >> i & 1 == 1 { acc } else { 1.0 - acc }
    }
}

impl Generative for RockSample {
    type State = RockState;
    type Obs = usize;

    fn n_actions(&self) -> usize {
        5 + self.k()
    }

    fn discount(&self) -> f64 {
        self.discount
    }

    fn initial_state<R: Rng + ?Sized>(&self, rng: &mut R) -> RockState {
        let good = if self.k() == 0 { 0 } else { rng.random_range(0..1u32 << self.k()) };
        RockState { x: self.start.0 as u8, y: self.start.1 as u8, good, terminal: false }
    }

    #[inline]
    fn step<R: Rng + ?Sized>(&self, s: &RockState, a: usize, rng: &mut R) -> Step<RockState, usize> {
        let (next, reward) = self.transition(s, a);
        let p = self.p_good_observation(&next, a);
        let obs = if p >= 1.0 || rng.random::<f64>() < p { 0 } else { 1 };
        Step { next_state: next, obs, reward }
    }

    fn is_terminal(&self, s: &RockState) -> bool {
        s.terminal
    }
}
