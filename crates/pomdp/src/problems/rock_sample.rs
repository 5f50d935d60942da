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
//! Leaving the grid to the east reaches the terminal state. Under ZMDP's rules ([`Rules::Zmdp`], the files'),
//! so do a move off the grid elsewhere and a sample off a rock (a crash); under DESPOT's
//! ([`Rules::Despot`], the online planners' benchmark: `rocksample:N,K` in `hri pomdp simulate`) the rover
//! stays where it is, with the same -100.
//!
//! ## Arguments
//! Grid size, rock positions, start, sensor, rules. [`RockSample::rs_7_8`] and [`RockSample::rs_4_4`] are the
//! instances of ZMDP's generators (the files `RockSample_7_8.pomdp` and `RockSample_4_4.pomdp`);
//! [`RockSample::despot`] gives DESPOT's instances (7,8), (11,11) and our fixed (15,15) layout; and
//! [`RockSample::to_pomdp`] writes the same explicit model with the same state numbering: state
//! `(x * n + y) * 2^k + bits` (rock `i` good when bit `k - 1 - i` is set), then the terminal state.

use rand::{Rng, RngExt};

use crate::belief::{Belief, ParticleBelief};
use crate::error::{Error, Result};
use crate::generative::{Generative, Step};
use crate::model::{Pomdp, PomdpBuilder};
use crate::solvers::rollout::Rollout;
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
    /// What a move off the grid (not east) and a sample off a rock do.
    pub rules: Rules,
}

/// What a move off the grid (other than east, the exit) and a sample where there is no rock do: both cost
/// 100 under either rules.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Rules {
    /// The episode ends (ZMDP's generator, so the `.pomdp` files).
    #[default]
    Zmdp,
    /// The rover stays where it is (DESPOT's `RockSample`, the online planners' benchmark).
    Despot,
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
            rules: Rules::Zmdp,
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
            rules: Rules::Zmdp,
        }
    }

    /// RockSample(`n`, `k`) as the online planners are compared on it, under DESPOT's rules, `η =
    /// 2^(-d/20)`, discount 0.95: (7,8) with ZMDP's layout (DESPOT's too), (11,11) with DESPOT's layout
    /// (rocks at (0,3) (0,7) (1,8) (2,4) (3,3) (3,8) (4,3) (5,8) (6,1) (9,3) (9,9), start (0,5)), and
    /// (15,15) with a layout of our own, fixed (DESPOT draws its (15,15) rocks anew with each seed; its
    /// runs here read this one from [`to_despot_map`](Self::to_despot_map)'s file). `None` for other sizes.
    pub fn despot(n: usize, k: usize) -> Option<Self> {
        let (rocks, start) = match (n, k) {
            (7, 8) => (Self::rs_7_8().rocks, (0, 3)),
            (11, 11) => (
                vec![(0, 3), (0, 7), (1, 8), (2, 4), (3, 3), (3, 8), (4, 3), (5, 8), (6, 1), (9, 3), (9, 9)],
                (0, 5),
            ),
            (15, 15) => (
                vec![
                    (13, 12),
                    (14, 6),
                    (12, 7),
                    (5, 6),
                    (1, 4),
                    (9, 1),
                    (9, 13),
                    (7, 11),
                    (10, 10),
                    (14, 4),
                    (6, 2),
                    (6, 14),
                    (11, 2),
                    (0, 8),
                    (12, 13),
                ],
                (0, 7),
            ),
            _ => return None,
        };
        Some(RockSample {
            size: n,
            rocks,
            start,
            sensor: Sensor::HalfDistance(20.0),
            discount: 0.95,
            rules: Rules::Despot,
        })
    }

    /// The instance as a DESPOT map file (`rock_sample -m FILE`): `map size N N`, then the rows from the
    /// top (`y = N - 1`), `R` the start, `-` a rock, `.` free. DESPOT numbers the rocks in that reading
    /// order, so its rock numbers differ from ours; the problem is the same.
    pub fn to_despot_map(&self) -> String {
        let mut out = format!("map size {} {}\n", self.size, self.size);
        for y in (0..self.size).rev() {
            for x in 0..self.size {
                out.push(if (x, y) == self.start {
                    'R'
                } else if self.rocks.contains(&(x, y)) {
                    '-'
                } else {
                    '.'
                });
            }
            out.push('\n');
        }
        out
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
        let crash = match self.rules {
            Rules::Zmdp => RockState { terminal: true, ..*s },
            Rules::Despot => *s,
        };
        let (x, y) = (s.x as i32, s.y as i32);
        let moved = |nx: i32, ny: i32| RockState { x: nx as u8, y: ny as u8, ..*s };
        match a {
            0 if y + 1 < n => (moved(x, y + 1), 0.0),
            1 if x + 1 < n => (moved(x + 1, y), 0.0),
            1 => (RockState { terminal: true, ..*s }, 10.0),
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

    /// Checks that `model` is this instance's explicit form ([`to_pomdp`](Self::to_pomdp)): the same sizes,
    /// discount, start, transitions, observations (to the six decimals the files print) and rewards, with
    /// the same numbering. The error names the first difference.
    pub fn matches(&self, model: &Pomdp) -> Result<()> {
        let ours = self.to_pomdp()?;
        let dims = |m: &Pomdp| (m.n_states(), m.n_actions(), m.n_observations());
        let differ = |what: String| Err(Error::param("model", what));
        if dims(&ours) != dims(model) {
            return differ(format!(
                "has (states, actions, observations) = {:?}; this RockSample instance has {:?}",
                dims(model),
                dims(&ours)
            ));
        }
        if (ours.discount() - model.discount()).abs() > 1e-9 {
            return differ(format!("has discount {}; this instance {}", model.discount(), ours.discount()));
        }
        let same = |x: crate::sparse::RowView<'_>, y: crate::sparse::RowView<'_>| {
            x.idx == y.idx && x.val.iter().zip(y.val).all(|(p, q)| (p - q).abs() < 1e-6)
        };
        for s in 0..ours.n_states() {
            if (ours.initial_belief().prob(s) - model.initial_belief().prob(s)).abs() > 1e-9 {
                return differ(format!("differs from this RockSample instance in the start at state {s}"));
            }
            for a in 0..ours.n_actions() {
                let what = if !same(ours.transition_row(a, s), model.transition_row(a, s)) {
                    "T"
                } else if !same(ours.observation_row(a, s), model.observation_row(a, s)) {
                    "O"
                } else if (ours.reward(a, s) - model.reward(a, s)).abs() > 1e-9 {
                    "R"
                } else {
                    continue;
                };
                return differ(format!(
                    "differs from this RockSample instance in {what} at action {a}, state {s}"
                ));
            }
        }
        Ok(())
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

/// Most rocks a [`RockRollout`] tracks (its memory is a fixed array, so a simulation allocates nothing).
pub const MAX_ROLLOUT_ROCKS: usize = 20;

/// A rock-aware rollout policy for POMCP on RockSample, in the spirit of Silver & Veness's "preferred
/// actions": it acts on what the agent knows, never on the simulated rocks' values.
///
/// Its memory is the probability that each rock is good: the root belief's marginals (computed once per
/// decision in [`prepare`](Rollout::prepare)), revised by Bayes' rule with every check observed during the
/// simulation (rocks are independent under RockSample's prior and sensor, so the marginals are the
/// belief), and set to 0 once a rock is sampled. The rover's cell is read from the state, since the agent
/// knows it. The policy:
/// 1. on a rock that is more likely good than bad: sample it;
/// 2. otherwise aim at the rock with the best `γ^distance · P(good)` among those not known to be bad
///    (`P(good) > known_bad`); if none is left, go east to the exit;
/// 3. while the aimed rock is uncertain (`P(good) < known_good`), check it; once it is likely good, move
///    towards it (along the longer axis first).
///
/// New tree nodes are so valued as an agent that still has to find out would do: a history that already
/// holds the checks is worth more than one that does not, which is what makes the tree check rocks.
///
/// It also keeps the search off what a rover that knows where it is would never try
/// ([`allowed`](Rollout::allowed)): moves into the grid's edge (east is the exit), sampling where no rock
/// that could be good is left, checking a rock whose value is known (`P(good)` outside [0.01, 0.99]).
/// Without that, the -100 of one tried sample off a rock drags down every mean through the cell.
/// Its returns are noisy; use it with [`Backup::Mean`](crate::Backup::Mean) (max backups over a few noisy
/// samples are biased upwards).
///
/// Works on the typed model ([`RockSample`]) and on its explicit form (a `.pomdp` file the instance
/// generates; see [`RockRollout::for_pomdp`]).
#[derive(Clone, Debug)]
pub struct RockRollout {
    rs: RockSample,
    root: [f64; MAX_ROLLOUT_ROCKS],
    /// At or below this, a rock is taken as bad and left alone.
    pub known_bad: f64,
    /// At or above this, a rock is taken as good and gone for without checking.
    pub known_good: f64,
}

/// A [`RockRollout`]'s memory: `P(rock i good)` for each rock.
#[derive(Clone, Copy, Debug)]
pub struct RockKnowledge {
    p_good: [f64; MAX_ROLLOUT_ROCKS],
}

impl RockRollout {
    /// The rollout for an instance (at most [`MAX_ROLLOUT_ROCKS`] rocks).
    pub fn new(rs: &RockSample) -> Result<Self> {
        rs.check()?;
        if rs.k() > MAX_ROLLOUT_ROCKS {
            return Err(Error::param(
                "rocks",
                format!("the rock rollout tracks at most {MAX_ROLLOUT_ROCKS}"),
            ));
        }
        let mut root = [0.0; MAX_ROLLOUT_ROCKS];
        root[..rs.k()].fill(0.5);
        Ok(RockRollout { rs: rs.clone(), root, known_bad: 0.15, known_good: 0.85 })
    }

    /// The rollout for an explicit model, checked to be exactly the instance's (same states, actions,
    /// observations, rewards and numbering as [`RockSample::to_pomdp`]); the error says what differs.
    pub fn for_pomdp(rs: &RockSample, model: &Pomdp) -> Result<Self> {
        rs.matches(model)?;
        Self::new(rs)
    }

    /// The rover's cell of an explicit state number, `None` for the terminal state.
    fn cell_of_index(&self, s: usize) -> Option<(u8, u8)> {
        let k = self.rs.k();
        let n = self.rs.size;
        if s >= (n * n) << k {
            return None;
        }
        let cell = s >> k;
        Some(((cell / n) as u8, (cell % n) as u8))
    }

    fn choose(&self, cell: Option<(u8, u8)>, p: &[f64; MAX_ROLLOUT_ROCKS]) -> usize {
        let Some((x, y)) = cell else { return 1 };
        if let Some(i) = self.rs.rock_at(x, y)
            && p[i] > 0.5
        {
            return self.rs.sample_action();
        }
        let g = self.rs.discount;
        let mut best: Option<(usize, f64)> = None;
        for (i, &(rx, ry)) in self.rs.rocks.iter().enumerate() {
            if p[i] <= self.known_bad {
                continue;
            }
            let d = (rx as i32 - x as i32).abs() + (ry as i32 - y as i32).abs();
            let score = g.powi(d) * p[i];
            if best.is_none_or(|(_, b)| score > b) {
                best = Some((i, score));
            }
        }
        let Some((i, _)) = best else { return 1 };
        if p[i] < self.known_good {
            return 4 + i;
        }
        let (rx, ry) = self.rs.rocks[i];
        let (dx, dy) = (rx as i32 - x as i32, ry as i32 - y as i32);
        if dx.abs() >= dy.abs() {
            if dx > 0 { 1 } else { 3 }
        } else if dy > 0 {
            0
        } else {
            2
        }
    }

    /// What the search may try: no move into the grid's edge but the exit, no sample where there is no rock
    /// left that could be good, no check of a rock whose value is all but known.
    fn permits(&self, cell: Option<(u8, u8)>, p: &[f64; MAX_ROLLOUT_ROCKS], a: usize) -> bool {
        let Some((x, y)) = cell else { return true };
        let (k, n) = (self.rs.k(), self.rs.size as u8);
        match a {
            0 => y + 1 < n,
            1 => true,
            2 => y > 0,
            3 => x > 0,
            a if a < 4 + k => (0.01..=0.99).contains(&p[a - 4]),
            _ => self.rs.rock_at(x, y).is_some_and(|i| p[i] > 0.0),
        }
    }

    /// Revises the knowledge with action `a` taken to reach `cell` and observation `o`.
    fn learn(&self, p: &mut [f64; MAX_ROLLOUT_ROCKS], a: usize, cell: Option<(u8, u8)>, o: usize) {
        let Some((x, y)) = cell else { return };
        let k = self.rs.k();
        if (4..4 + k).contains(&a) {
            let i = a - 4;
            let acc = self.rs.check_accuracy(i, x, y);
            let (if_good, if_bad) = if o == 0 { (acc, 1.0 - acc) } else { (1.0 - acc, acc) };
            let num = p[i] * if_good;
            let den = num + (1.0 - p[i]) * if_bad;
            if den > 0.0 {
                p[i] = num / den;
            }
        } else if a == self.rs.sample_action()
            && let Some(i) = self.rs.rock_at(x, y)
        {
            p[i] = 0.0;
        }
    }

    fn set_root(&mut self, goods: impl Iterator<Item = Option<u32>>) {
        let k = self.rs.k();
        let mut counts = [0usize; MAX_ROLLOUT_ROCKS];
        let mut n = 0usize;
        for good in goods.flatten() {
            n += 1;
            for (i, c) in counts.iter_mut().enumerate().take(k) {
                *c += (good >> i & 1) as usize;
            }
        }
        for i in 0..k {
            self.root[i] = if n == 0 { 0.0 } else { counts[i] as f64 / n as f64 };
        }
    }
}

impl Rollout<RockSample> for RockRollout {
    type Memory = RockKnowledge;

    fn prepare(&mut self, _: &RockSample, root: &ParticleBelief<RockState>) {
        self.set_root(root.particles().iter().map(|s| (!s.terminal).then_some(s.good)));
    }

    fn begin<R: Rng + ?Sized>(
        &self,
        _: &RockSample,
        _: &ParticleBelief<RockState>,
        _: &mut R,
    ) -> RockKnowledge {
        RockKnowledge { p_good: self.root }
    }

    #[inline]
    fn action<R: Rng + ?Sized>(&self, _: &RockSample, s: &RockState, m: &RockKnowledge, _: &mut R) -> usize {
        self.choose((!s.terminal).then_some((s.x, s.y)), &m.p_good)
    }

    #[inline]
    fn allowed(&self, _: &RockSample, s: &RockState, m: &RockKnowledge, a: usize) -> bool {
        self.permits((!s.terminal).then_some((s.x, s.y)), &m.p_good, a)
    }

    #[inline]
    fn advance<R: Rng + ?Sized>(
        &self,
        _: &RockSample,
        m: &mut RockKnowledge,
        a: usize,
        next: &RockState,
        o: &usize,
        _: &mut R,
    ) {
        self.learn(&mut m.p_good, a, (!next.terminal).then_some((next.x, next.y)), *o);
    }
}

impl Rollout<Pomdp> for RockRollout {
    type Memory = RockKnowledge;

    fn prepare(&mut self, _: &Pomdp, root: &ParticleBelief<usize>) {
        let k = self.rs.k();
        let cells = self.rs.size * self.rs.size;
        // The explicit numbering holds rock 0 in the highest bit; turn it round to the typed bit order.
        let goods = root.particles().iter().map(|&s| {
            (s < cells << k).then(|| {
                let bits = s & ((1 << k) - 1);
                (0..k).fold(0u32, |g, i| g | (((bits >> (k - 1 - i)) & 1) as u32) << i)
            })
        });
        self.set_root(goods);
    }

    fn begin<R: Rng + ?Sized>(&self, _: &Pomdp, _: &ParticleBelief<usize>, _: &mut R) -> RockKnowledge {
        RockKnowledge { p_good: self.root }
    }

    #[inline]
    fn action<R: Rng + ?Sized>(&self, _: &Pomdp, s: &usize, m: &RockKnowledge, _: &mut R) -> usize {
        self.choose(self.cell_of_index(*s), &m.p_good)
    }

    #[inline]
    fn allowed(&self, _: &Pomdp, s: &usize, m: &RockKnowledge, a: usize) -> bool {
        self.permits(self.cell_of_index(*s), &m.p_good, a)
    }

    #[inline]
    fn advance<R: Rng + ?Sized>(
        &self,
        _: &Pomdp,
        m: &mut RockKnowledge,
        a: usize,
        next: &usize,
        o: &usize,
        _: &mut R,
    ) {
        self.learn(&mut m.p_good, a, self.cell_of_index(*next), *o);
    }
}
