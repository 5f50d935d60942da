//! Tag (Pineau, Gordon & Thrun, 2003) and LaserTag (Somani, Ye, Hsu & Lee, 2013) as DESPOT defines them:
//! a robot chases an opponent that runs away, on a floor of free cells.
//!
//! ## Description
//! The robot and the opponent each stand on a free cell of a [`Floor`]. The opponent moves away from the
//! robot: along each axis it steps away with probability 0.4 (0.2 each way when they share that row or
//! column), and stays with probability 0.2; a step into a wall or an obstacle leaves it where it is.
//!
//! ## Actions
//! `0` north (`y + 1`), `1` east (`x + 1`), `2` south, `3` west (a move into a wall stays), `4` tag.
//!
//! ## Observations
//! - [`Tag`]: the robot's cell index (`0..cells`), or `cells` when the robot stands on the opponent.
//! - [`LaserTag`]: eight laser readings packed in a `u64`, seven bits each (north, east, south, west,
//!   north-east, south-east, south-west, north-west): how far the beam goes before it meets a wall, an
//!   obstacle or the opponent (`d` cells, times `sqrt 2` on the diagonals), read short by the absolute
//!   value of a Gaussian of standard deviation 2.5 and floored to whole cells. On the opponent, every
//!   reading is [`SAME_CELL_READING`].
//!
//! ## Rewards
//! `-1` per move, `+10` for a tag on the opponent's cell, `-10` for a tag elsewhere.
//!
//! ## Starting state
//! The robot and the opponent each on a uniformly drawn free cell (the robot does not know its own).
//!
//! ## Episode end
//! A successful tag. Discount 0.95.
//!
//! ## Arguments
//! The floor: [`Tag::standard`] is the 29-cell map of the papers (a 10 x 2 corridor with a 3 x 3 room
//! above its middle), [`LaserTag::standard`] a 11 x 7 room with 8 obstacles (fixed here; DESPOT draws a
//! new one from its seed unless given a map file: [`Floor::to_despot_map`] writes ours for it).
//!
//! ```
//! use hri_pomdp::Generative;
//! use hri_pomdp::problems::Tag;
//! use rand::SeedableRng;
//!
//! let tag = Tag::standard();
//! assert_eq!((tag.floor().cells(), tag.n_actions()), (29, 5));
//! let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
//! let s = tag.initial_state(&mut rng);
//! let step = tag.step(&s, 0, &mut rng);
//! assert_eq!(step.reward, -1.0);
//! ```

use rand::{Rng, RngExt};

use crate::belief::ParticleBelief;
use crate::error::{Error, Result};
use crate::generative::{Generative, Step};
use crate::solvers::rollout::Rollout;

/// The moves: north, east, south, west; then the diagonals the laser also reads along.
const DIRECTIONS: [(i32, i32); 8] = [(0, 1), (1, 0), (0, -1), (-1, 0), (1, 1), (1, -1), (-1, -1), (-1, 1)];
/// The tag action.
pub const TAG: usize = 4;
const TAG_REWARD: f64 = 10.0;
/// Every laser reading when the robot stands on the opponent.
pub const SAME_CELL_READING: u64 = 101;
const BITS_PER_READING: u32 = 7;

/// Free cells on a grid.
#[derive(Clone, Debug, PartialEq)]
pub struct Floor {
    width: usize,
    height: usize,
    /// Each free cell's `(x, y)`, in reading order (row `y = 0` first).
    cells: Vec<(i32, i32)>,
    /// Grid position `y * width + x` to its cell, or `u16::MAX` for a wall.
    index: Vec<u16>,
    /// `next[a * n * n + from * n + to]`: the move `a` that starts a shortest path (unused when `from == to`).
    toward: Vec<u8>,
}

impl Floor {
    /// A floor from its rows, `y = 0` first: `#` a wall, anything else free.
    pub fn from_rows(rows: &[&str]) -> Result<Floor> {
        let height = rows.len();
        let width = rows.iter().map(|r| r.chars().count()).max().unwrap_or(0);
        if height == 0 || width == 0 || width * height > 4096 {
            return Err(Error::param("floor", "give 1 to 4096 grid positions, one row per line"));
        }
        let mut cells = Vec::new();
        let mut index = vec![u16::MAX; width * height];
        for (y, row) in rows.iter().enumerate() {
            for (x, c) in row.chars().enumerate() {
                if c != '#' {
                    index[y * width + x] = cells.len() as u16;
                    cells.push((x as i32, y as i32));
                }
            }
        }
        if cells.len() < 2 {
            return Err(Error::param("floor", "needs at least two free cells"));
        }
        let mut floor = Floor { width, height, cells, index, toward: Vec::new() };
        floor.toward = floor.shortest_first_moves()?;
        Ok(floor)
    }

    /// Free cells.
    pub fn cells(&self) -> usize {
        self.cells.len()
    }

    /// The cell at `(x, y)`, if free.
    pub fn cell_at(&self, x: i32, y: i32) -> Option<usize> {
        if x < 0 || y < 0 || x as usize >= self.width || y as usize >= self.height {
            return None;
        }
        match self.index[y as usize * self.width + x as usize] {
            u16::MAX => None,
            c => Some(c as usize),
        }
    }

    /// Cell `c`'s `(x, y)`.
    pub fn position(&self, c: usize) -> (i32, i32) {
        self.cells[c]
    }

    /// The cell one step from `c` in direction `d` (of the eight), or `c` itself against a wall.
    fn step(&self, c: usize, d: usize) -> usize {
        let (x, y) = self.cells[c];
        let (dx, dy) = DIRECTIONS[d];
        self.cell_at(x + dx, y + dy).unwrap_or(c)
    }

    /// For every pair of cells, the first of the four moves on a shortest path (breadth first from
    /// each target; the floor must be connected).
    fn shortest_first_moves(&self) -> Result<Vec<u8>> {
        let n = self.cells();
        let mut toward = vec![0u8; n * n];
        for to in 0..n {
            let mut dist = vec![u32::MAX; n];
            dist[to] = 0;
            let mut queue = std::collections::VecDeque::from([to]);
            while let Some(c) = queue.pop_front() {
                for d in 0..4 {
                    let nb = self.step(c, d);
                    if dist[nb] == u32::MAX {
                        dist[nb] = dist[c] + 1;
                        queue.push_back(nb);
                    }
                }
            }
            if dist.contains(&u32::MAX) {
                return Err(Error::param("floor", "its free cells must all be reachable from each other"));
            }
            for from in (0..n).filter(|&f| f != to) {
                toward[from * n + to] =
                    (0..4).find(|&d| dist[self.step(from, d)] < dist[from]).unwrap_or(0) as u8;
            }
        }
        Ok(toward)
    }

    /// The first move of a shortest path from cell `from` to cell `to`.
    pub fn toward(&self, from: usize, to: usize) -> usize {
        self.toward[from * self.cells() + to] as usize
    }

    /// The floor as DESPOT's Tag reads a map file (`tag -m FILE`, `lasertag -m FILE`): `mapSize = H W`,
    /// then the rows from `y = 0`, `#` a wall, `.` free.
    pub fn to_despot_map(&self) -> String {
        let mut out = format!("mapSize = {} {}\n", self.height, self.width);
        for y in 0..self.height as i32 {
            out.extend((0..self.width as i32).map(|x| if self.cell_at(x, y).is_some() { '.' } else { '#' }));
            out.push('\n');
        }
        out
    }
}

/// A state: the robot's cell, the opponent's, and whether the opponent was tagged.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct TagState {
    /// The robot's cell.
    pub rob: u16,
    /// The opponent's cell.
    pub opp: u16,
    /// Tagged: the episode is over.
    pub terminal: bool,
}

/// What Tag and LaserTag share: the floor and the dynamics.
#[derive(Clone, Debug, PartialEq)]
struct Chase {
    floor: Floor,
    discount: f64,
}

impl Chase {
    fn initial_state<R: Rng + ?Sized>(&self, rng: &mut R) -> TagState {
        let n = self.floor.cells();
        TagState { rob: rng.random_range(0..n) as u16, opp: rng.random_range(0..n) as u16, terminal: false }
    }

    /// The next state and the reward; `u` in `[0, 1)` draws the opponent's move.
    fn transition(&self, s: &TagState, a: usize, u: f64) -> (TagState, f64) {
        if s.terminal {
            return (*s, 0.0);
        }
        if a == TAG && s.rob == s.opp {
            return (TagState { terminal: true, ..*s }, TAG_REWARD);
        }
        let reward = if a == TAG { -TAG_REWARD } else { -1.0 };
        let rob = if a < 4 { self.floor.step(s.rob as usize, a) } else { s.rob as usize };
        // The opponent runs from where the robot was.
        let (rx, ry) = self.floor.position(s.rob as usize);
        let (ox, oy) = self.floor.position(s.opp as usize);
        let opp = s.opp as usize;
        // East, west, north, south, as the draw picks them: 0.4 along each axis, 0.2 staying.
        let along = |same: bool, away: bool, plus: usize, minus: usize, u: f64| -> Option<usize> {
            if same {
                if u < 0.2 { Some(self.floor.step(opp, plus)) } else { Some(self.floor.step(opp, minus)) }
            } else if away {
                Some(self.floor.step(opp, plus))
            } else {
                Some(self.floor.step(opp, minus))
            }
        };
        let next = if u < 0.4 {
            along(ox == rx, ox > rx, 1, 3, u)
        } else if u < 0.8 {
            along(oy == ry, oy > ry, 0, 2, u - 0.4)
        } else {
            None
        }
        .unwrap_or(opp);
        (TagState { rob: rob as u16, opp: next as u16, terminal: false }, reward)
    }

    /// The chase rollout's move: tag on the opponent's cell, otherwise the first move of a shortest path
    /// to it.
    fn chase(&self, s: &TagState) -> usize {
        if s.rob == s.opp { TAG } else { self.floor.toward(s.rob as usize, s.opp as usize) }
    }
}

/// Tag. See the [module docs](self).
#[derive(Clone, Debug, PartialEq)]
pub struct Tag {
    chase: Chase,
}

impl Tag {
    /// The papers' 29-cell floor (DESPOT's `tag`).
    pub fn standard() -> Tag {
        Tag::on(standard_floor()).unwrap_or_else(|_| unreachable!("the standard floor is valid"))
    }

    /// Tag on `floor`.
    pub fn on(floor: Floor) -> Result<Tag> {
        Ok(Tag { chase: Chase { floor, discount: 0.95 } })
    }

    /// The floor.
    pub fn floor(&self) -> &Floor {
        &self.chase.floor
    }

    /// The observation on arriving in `s`.
    pub fn observation(&self, s: &TagState) -> usize {
        if s.rob == s.opp { self.chase.floor.cells() } else { s.rob as usize }
    }

    /// The explicit model: state `rob * cells + opp`, then the terminal state; observations as above.
    pub fn to_pomdp(&self) -> Result<crate::Pomdp> {
        use crate::model::PomdpBuilder;
        use crate::space::Space;
        let n = self.chase.floor.cells();
        let ns = n * n + 1;
        let index = |s: &TagState| if s.terminal { n * n } else { s.rob as usize * n + s.opp as usize };
        let mut b = PomdpBuilder::new(Space::indexed(ns), Space::indexed(5), Space::indexed(n + 1));
        b.discount(self.chase.discount);
        let mut states: Vec<TagState> = (0..n * n)
            .map(|i| TagState { rob: (i / n) as u16, opp: (i % n) as u16, terminal: false })
            .collect();
        states.push(TagState { rob: 0, opp: 0, terminal: true });
        for s in &states {
            for a in 0..5 {
                // The opponent's move is one of five outcomes, each of a 0.2 slice of the draw.
                let mut next: Vec<(usize, f64)> = Vec::new();
                let mut reward = 0.0;
                for k in 0..5 {
                    let (t, r) = self.chase.transition(s, a, 0.1 + 0.2 * k as f64);
                    reward = r;
                    match next.iter_mut().find(|(i, _)| *i == index(&t)) {
                        Some(e) => e.1 += 0.2,
                        None => next.push((index(&t), 0.2)),
                    }
                }
                b.reward(a, index(s), reward);
                for (t, p) in next {
                    b.transition(a, index(s), t, p);
                }
                let o = if s.terminal { n } else { self.observation(s) };
                b.observation(a, index(s), o, 1.0);
            }
        }
        b.initial(crate::Belief::from_pairs(ns, (0..n * n).map(|i| (i, 1.0 / (n * n) as f64)))?);
        b.build()
    }
}

fn standard_floor() -> Floor {
    Floor::from_rows(&["#####...##", "#####...##", "#####...##", "..........", ".........."])
        .unwrap_or_else(|_| unreachable!("the standard floor is valid"))
}

impl Generative for Tag {
    type State = TagState;
    type Obs = usize;

    fn n_actions(&self) -> usize {
        5
    }

    fn discount(&self) -> f64 {
        self.chase.discount
    }

    fn initial_state<R: Rng + ?Sized>(&self, rng: &mut R) -> TagState {
        self.chase.initial_state(rng)
    }

    fn step<R: Rng + ?Sized>(&self, s: &TagState, a: usize, rng: &mut R) -> Step<TagState, usize> {
        let (next, reward) = self.chase.transition(s, a, rng.random::<f64>());
        Step { next_state: next, obs: self.observation(&next), reward }
    }

    fn is_terminal(&self, s: &TagState) -> bool {
        s.terminal
    }
}

/// LaserTag. See the [module docs](self).
#[derive(Clone, Debug, PartialEq)]
pub struct LaserTag {
    chase: Chase,
    /// `cumulative[(s * 8 + d)]`: the cumulative probabilities of readings `0, 1, ...` of beam `d` in
    /// state `s = rob * cells + opp`.
    cumulative: Vec<Vec<f64>>,
}

impl LaserTag {
    /// An 11 x 7 room with 8 obstacles, fixed (see the module docs).
    pub fn standard() -> LaserTag {
        let floor = Floor::from_rows(&[
            "...........",
            "..#.....#..",
            "......#....",
            "...#.......",
            "........#..",
            ".#....#....",
            "....#......",
        ])
        .unwrap_or_else(|_| unreachable!("the standard floor is valid"));
        LaserTag::on(floor, 2.5).unwrap_or_else(|_| unreachable!("the standard floor is valid"))
    }

    /// LaserTag on `floor` with readings short by a Gaussian of standard deviation `sigma` cells.
    pub fn on(floor: Floor, sigma: f64) -> Result<LaserTag> {
        if !(sigma > 0.0 && sigma.is_finite()) {
            return Err(Error::param("sigma", "must be a positive number of cells"));
        }
        let n = floor.cells();
        let mut cumulative = Vec::with_capacity(n * n * 8);
        for rob in 0..n {
            for opp in 0..n {
                for d in 0..8 {
                    let dist = laser_range(&floor, rob, opp, d);
                    // Reading r: the true range less a half-normal noise, floored: mass
                    // 2 (Phi(min(dist, r + 1) - dist) - Phi(r - dist)), the first from minus infinity.
                    let mut cum = Vec::new();
                    let mut total = 0.0;
                    let mut r = 0.0;
                    while r < dist {
                        let hi = normal_cdf((dist.min(r + 1.0) - dist) / sigma);
                        let lo = if r > 0.0 { normal_cdf((r - dist) / sigma) } else { 0.0 };
                        total += 2.0 * (hi - lo);
                        cum.push(total);
                        r += 1.0;
                    }
                    cumulative.push(cum);
                }
            }
        }
        Ok(LaserTag { chase: Chase { floor, discount: 0.95 }, cumulative })
    }

    /// The floor.
    pub fn floor(&self) -> &Floor {
        &self.chase.floor
    }

    /// Reading `d` (of eight) of an observation.
    pub fn reading(obs: u64, d: usize) -> u64 {
        (obs >> (d as u32 * BITS_PER_READING)) & ((1 << BITS_PER_READING) - 1)
    }

    /// The probability of observation `obs` on arriving in `s`.
    pub fn observation_probability(&self, s: &TagState, obs: u64) -> f64 {
        if s.terminal || s.rob == s.opp {
            return if obs == same_cell_obs() { 1.0 } else { 0.0 };
        }
        let base = (s.rob as usize * self.chase.floor.cells() + s.opp as usize) * 8;
        (0..8)
            .map(|d| {
                let cum = &self.cumulative[base + d];
                let r = Self::reading(obs, d) as usize;
                match r {
                    _ if r >= cum.len() => 0.0,
                    0 => cum[0],
                    _ => cum[r] - cum[r - 1],
                }
            })
            .product()
    }
}

/// The observation on the opponent's cell: every reading [`SAME_CELL_READING`].
fn same_cell_obs() -> u64 {
    (0..8).fold(0, |o, d| o | SAME_CELL_READING << (d * BITS_PER_READING))
}

/// How far beam `d` from the robot's cell goes before a wall, an obstacle or the opponent: the steps it
/// takes, times the length of one (1 or sqrt 2).
fn laser_range(floor: &Floor, rob: usize, opp: usize, d: usize) -> f64 {
    let (x, y) = floor.position(rob);
    let (dx, dy) = DIRECTIONS[d];
    let mut k = 1;
    while let Some(c) = floor.cell_at(x + dx * k, y + dy * k) {
        if c == opp {
            break;
        }
        k += 1;
    }
    k as f64 * ((dx * dx + dy * dy) as f64).sqrt()
}

/// The standard normal distribution function (Abramowitz and Stegun 7.1.26 through erf, error < 1.5e-7):
/// a few lines where a crate would add a dependency for one function.
fn normal_cdf(z: f64) -> f64 {
    let x = z.abs() / std::f64::consts::SQRT_2;
    let t = 1.0 / (1.0 + 0.327_591_1 * x);
    let poly = t
        * (0.254_829_592
            + t * (-0.284_496_736 + t * (1.421_413_741 + t * (-1.453_152_027 + t * 1.061_405_429))));
    let erf = 1.0 - poly * (-x * x).exp();
    if z >= 0.0 { 0.5 * (1.0 + erf) } else { 0.5 * (1.0 - erf) }
}

impl Generative for LaserTag {
    type State = TagState;
    type Obs = u64;

    fn n_actions(&self) -> usize {
        5
    }

    fn discount(&self) -> f64 {
        self.chase.discount
    }

    fn initial_state<R: Rng + ?Sized>(&self, rng: &mut R) -> TagState {
        self.chase.initial_state(rng)
    }

    fn step<R: Rng + ?Sized>(&self, s: &TagState, a: usize, rng: &mut R) -> Step<TagState, u64> {
        let (next, reward) = self.chase.transition(s, a, rng.random::<f64>());
        if next.terminal || next.rob == next.opp {
            return Step { next_state: next, obs: same_cell_obs(), reward };
        }
        let base = (next.rob as usize * self.chase.floor.cells() + next.opp as usize) * 8;
        let mut obs = 0u64;
        for d in 0..8 {
            let cum = &self.cumulative[base + d];
            let u = rng.random::<f64>();
            let r = cum.iter().position(|&c| u < c).unwrap_or(cum.len().saturating_sub(1));
            obs |= (r as u64) << (d as u32 * BITS_PER_READING);
        }
        Step { next_state: next, obs, reward }
    }

    fn is_terminal(&self, s: &TagState) -> bool {
        s.terminal
    }
}

impl crate::generative::ObservationModel for LaserTag {
    fn observation_probability(&self, next: &TagState, _a: usize, o: &u64) -> f64 {
        LaserTag::observation_probability(self, next, *o)
    }
}

impl crate::generative::ObservationModel for Tag {
    fn observation_probability(&self, next: &TagState, _a: usize, o: &usize) -> f64 {
        if self.observation(next) == *o { 1.0 } else { 0.0 }
    }
}

/// The rollout that chases the opponent of the simulated state: tag on its cell, otherwise the first move
/// of a shortest path to it (the simulation's state is a particle of the belief, so the chase is of
/// where the belief puts the opponent). For [`Tag`] and [`LaserTag`].
#[derive(Clone, Copy, Debug, Default)]
pub struct ChaseRollout;

impl Rollout<Tag> for ChaseRollout {
    type Memory = ();
    fn begin<R: Rng + ?Sized>(&self, _: &Tag, _: &ParticleBelief<TagState>, _: &mut R) {}
    fn action<R: Rng + ?Sized>(&self, m: &Tag, s: &TagState, _: &(), _: &mut R) -> usize {
        m.chase.chase(s)
    }
}

impl Rollout<LaserTag> for ChaseRollout {
    type Memory = ();
    fn begin<R: Rng + ?Sized>(&self, _: &LaserTag, _: &ParticleBelief<TagState>, _: &mut R) {}
    fn action<R: Rng + ?Sized>(&self, m: &LaserTag, s: &TagState, _: &(), _: &mut R) -> usize {
        m.chase.chase(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    #[test]
    fn the_opponent_runs_as_despot_moves_it() {
        let tag = Tag::standard();
        let f = tag.floor();
        let at = |x, y| f.cell_at(x, y).unwrap() as u16;
        // The robot west of the opponent in the corridor, a row apart: east 0.4, north 0.4 (a wall at
        // (1, 4)? no: row 4 is free), stay 0.2.
        let s = TagState { rob: at(0, 3), opp: at(2, 4), terminal: false };
        let mut seen = std::collections::HashMap::new();
        for k in 0..5 {
            let (t, r) = tag.chase.transition(&s, 3, 0.1 + 0.2 * k as f64);
            assert_eq!((t.rob, r), (at(0, 3), -1.0), "west into the wall: stays");
            *seen.entry(f.position(t.opp as usize)).or_insert(0) += 1;
        }
        // East 0.4; north (y + 1 = 5) is a wall, so 0.4 more on staying, with the 0.2 stay.
        assert_eq!(seen[&(3, 4)], 2);
        assert_eq!(seen[&(2, 4)], 3);
        // A tag on the opponent ends it; elsewhere it costs 10.
        let on = TagState { rob: at(2, 4), opp: at(2, 4), terminal: false };
        assert_eq!(tag.chase.transition(&on, TAG, 0.5), (TagState { terminal: true, ..on }, 10.0));
        assert_eq!(tag.chase.transition(&s, TAG, 0.9).1, -10.0);
        assert_eq!(tag.observation(&on), 29);
    }

    #[test]
    fn the_explicit_tag_is_the_generative_one() {
        let tag = Tag::standard();
        let m = tag.to_pomdp().unwrap();
        assert!(!crate::check::check_model(&m).has_errors());
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        let n = tag.floor().cells();
        for _ in 0..2000 {
            let s = tag.initial_state(&mut rng);
            let a = rng.random_range(0..5);
            let step = tag.step(&s, a, &mut rng);
            let (i, j) = (
                s.rob as usize * n + s.opp as usize,
                if step.next_state.terminal {
                    n * n
                } else {
                    step.next_state.rob as usize * n + step.next_state.opp as usize
                },
            );
            assert!(m.transition_row(a, i).idx.contains(&(j as u32)), "{s:?} {a} -> {:?}", step.next_state);
            assert_eq!(m.reward(a, i), step.reward);
        }
    }

    #[test]
    fn laser_readings_are_distributions_and_the_chase_closes_in() {
        let lt = LaserTag::standard();
        assert_eq!(lt.floor().cells(), 69);
        for cum in &lt.cumulative {
            assert!((cum.last().copied().unwrap_or(1.0) - 1.0).abs() < 1e-6, "{cum:?}");
        }
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
        let s = TagState { rob: 0, opp: 40, terminal: false };
        let step = lt.step(&s, 1, &mut rng);
        assert!(lt.observation_probability(&step.next_state, step.obs) > 0.0);
        // Chasing reaches and tags the opponent in a bounded number of steps on average.
        let (mut total, episodes) = (0usize, 50);
        for _ in 0..episodes {
            let mut s = lt.initial_state(&mut rng);
            for k in 0..200 {
                let a = lt.chase.chase(&s);
                s = lt.step(&s, a, &mut rng).next_state;
                if s.terminal {
                    total += k;
                    break;
                }
            }
            assert!(s.terminal, "the chase never caught it");
        }
        assert!(total / episodes < 40, "{}", total / episodes);
        // DESPOT's map format.
        assert!(lt.floor().to_despot_map().starts_with("mapSize = 7 11\n...........\n..#.....#..\n"));
    }
}
