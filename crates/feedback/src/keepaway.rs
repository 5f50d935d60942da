//! 3 vs 2 Keepaway ([`Keepaway`]): three keepers try to keep the ball from two takers in a 20 m x 20 m
//! square, after the RoboCup keepaway benchmark (Stone, Sutton and Kuhlmann 2005) and the reference
//! server's referee and physics (constants in the project's reference notes, `ARL.md`).
//!
//! - **Cycles** of 100 ms. Ball: velocity decays by 0.94 per cycle, speed at most 3 m/cycle, noise 0.05 of
//!   its speed per component. Players: dash acceleration up to 0.006 x 100, speed at most 1.05 m/cycle,
//!   decay 0.4, noise 0.1. Kicks reach the ball within 1.085 m (kickable margin + player and ball sizes);
//!   a kick's acceleration is at most 100 x 0.027, lowered by the ball's distance, with noise 0.1.
//!   Simplification: players have no body direction (they dash and kick in any direction).
//! - **Takers** (fixed): both go to the ball.
//! - **Keepers without the ball** (fixed): the one nearest the ball goes to it; the others get open (move to
//!   the point of a 7x7 grid that is far from the takers, with an open passing lane from the ball, and near
//!   them).
//! - **Actions** of the keeper with the ball (the learner's decisions): 0 = Hold (keep the ball at the feet,
//!   shielded from the nearest taker, for one cycle), 1 = Pass to the nearest teammate, 2 = Pass to the
//!   other teammate. A decision is due whenever a keeper can kick the ball (the passer is not asked again
//!   until the ball has left it).
//! - **Observation**: the 13 state variables of the benchmark, relative to the keeper with the ball K1
//!   (teammates K2, K3 and takers T1, T2 sorted by distance from K1; C the centre): dist(K1,C),
//!   dist(K1,K2), dist(K1,K3), dist(K1,T1), dist(K1,T2), dist(K2,C), dist(K3,C), dist(T1,C), dist(T2,C),
//!   min_j dist(K2,Tj), min_j dist(K3,Tj), min_j ang(K2,K1,Tj), min_j ang(K3,K1,Tj) (metres, degrees).
//! - **Reward and duration**: the seconds until the next decision (or the end): an SMDP step; the return is
//!   the episode's duration.
//! - **Start** (as the reference referee): keepers in three corners taken in a random rotation, each drawn
//!   up to 3 m inward; both takers in the fourth corner, up to 3 m inward; the ball 4 m in from the corner
//!   of the (-, -) keeper. The environment plays the cycles until the first decision.
//! - **End**: `terminated` when the ball leaves the square, or a taker has been within kicking distance for
//!   4 cycles in a row (a keeper alone within it resets the count); `truncated` after `max_seconds`.

use rand::{Rng, RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

use crate::env::{Env, Transition};
use crate::error::{Error, Result};

const HALF: f64 = 10.0;
const BALL_DECAY: f64 = 0.94;
const BALL_RAND: f64 = 0.05;
const BALL_SPEED_MAX: f64 = 3.0;
const BALL_ACCEL_MAX: f64 = 2.7;
const KICK_POWER_RATE: f64 = 0.027;
const KICK_RAND: f64 = 0.1;
const KICKABLE_MARGIN: f64 = 0.7;
const KICKABLE: f64 = 1.085;
const PLAYER_DECAY: f64 = 0.4;
const PLAYER_RAND: f64 = 0.1;
const PLAYER_SPEED_MAX: f64 = 1.05;
const DASH_ACCEL_MAX: f64 = 0.006 * 100.0;
const TURNOVER_TIME: u32 = 4;
const CYCLE_S: f64 = 0.1;

/// A point or vector in metres, the square's centre at the origin.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Vec2 {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
}

impl Vec2 {
    const fn new(x: f64, y: f64) -> Self {
        Self { x, y }
    }
    fn add(self, o: Vec2) -> Vec2 {
        Vec2::new(self.x + o.x, self.y + o.y)
    }
    fn sub(self, o: Vec2) -> Vec2 {
        Vec2::new(self.x - o.x, self.y - o.y)
    }
    fn scale(self, k: f64) -> Vec2 {
        Vec2::new(self.x * k, self.y * k)
    }
    fn norm(self) -> f64 {
        self.x.hypot(self.y)
    }
    fn dist(self, o: Vec2) -> f64 {
        self.sub(o).norm()
    }
    fn unit(self) -> Vec2 {
        let n = self.norm();
        if n > 1e-12 { self.scale(1.0 / n) } else { Vec2::new(1.0, 0.0) }
    }
    fn clamp_norm(self, max: f64) -> Vec2 {
        let n = self.norm();
        if n > max { self.scale(max / n) } else { self }
    }
}

/// Angle at `vertex` between the rays to `a` and `b`, in degrees.
fn angle_at(vertex: Vec2, a: Vec2, b: Vec2) -> f64 {
    let (u, v) = (a.sub(vertex), b.sub(vertex));
    let c = (u.x * v.x + u.y * v.y) / (u.norm() * v.norm()).max(1e-12);
    c.clamp(-1.0, 1.0).acos().to_degrees()
}

#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Body {
    pos: Vec2,
    vel: Vec2,
}

/// The 13 state variables at a decision (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct KeepawayObs {
    /// The variables, in the benchmark's order.
    pub vars: [f64; 13],
}

/// The whole field, for the fixed policies and for drawing.
#[derive(Clone, Debug, PartialEq)]
pub struct Field {
    /// Keepers' positions.
    pub keepers: [Vec2; 3],
    /// Takers' positions.
    pub takers: [Vec2; 2],
    /// The ball.
    pub ball: Vec2,
    /// Which keeper is to decide (K1).
    pub with_ball: usize,
}

/// The Keepaway environment.
#[derive(Clone, Debug)]
pub struct Keepaway {
    keepers: [Body; 3],
    takers: [Body; 2],
    ball: Body,
    rng: Xoshiro256PlusPlus,
    cycle: u64,
    turnover: u32,
    with_ball: usize,
    last_kicker: Option<usize>,
    started: bool,
    over: bool,
    /// Truncate episodes after this many seconds.
    pub max_seconds: f64,
}

impl Default for Keepaway {
    fn default() -> Self {
        Self::new()
    }
}

enum Cycle {
    Decision,
    Continue,
    Ended,
}

impl Keepaway {
    /// A 3 vs 2 game on the 20 m square; episodes truncated after 1000 s.
    pub fn new() -> Self {
        Self {
            keepers: [Body::default(); 3],
            takers: [Body::default(); 2],
            ball: Body::default(),
            rng: Xoshiro256PlusPlus::seed_from_u64(0),
            cycle: 0,
            turnover: 0,
            with_ball: 0,
            last_kicker: None,
            started: false,
            over: false,
            max_seconds: 1000.0,
        }
    }

    /// Seconds played this episode.
    pub fn seconds(&self) -> f64 {
        self.cycle as f64 * CYCLE_S
    }

    /// Cycles simulated this episode.
    pub fn cycles(&self) -> u64 {
        self.cycle
    }

    /// The positions now.
    pub fn field(&self) -> Field {
        Field {
            keepers: self.keepers.map(|b| b.pos),
            takers: self.takers.map(|b| b.pos),
            ball: self.ball.pos,
            with_ball: self.with_ball,
        }
    }

    fn noise<R: Rng + ?Sized>(rng: &mut R, v: Vec2, rand: f64) -> Vec2 {
        let r = rand * v.norm();
        if r <= 0.0 {
            return v;
        }
        Vec2::new(v.x + rng.random_range(-r..=r), v.y + rng.random_range(-r..=r))
    }

    fn dash(body: &mut Body, target: Vec2) {
        let want = target.sub(body.pos);
        // Accelerate towards the target, braking near it so as not to overshoot.
        let desired = want.clamp_norm(PLAYER_SPEED_MAX);
        let accel = desired.sub(body.vel).clamp_norm(DASH_ACCEL_MAX);
        body.vel = body.vel.add(accel).clamp_norm(PLAYER_SPEED_MAX);
    }

    /// Kicks the ball towards a desired velocity; the acceleration is limited by the kick model.
    fn kick<R: Rng + ?Sized>(ball: &mut Body, kicker: Vec2, desired: Vec2, rng: &mut R) {
        let d = ball.pos.dist(kicker);
        if d > KICKABLE {
            return;
        }
        let gap = (d - 0.385).max(0.0);
        let rate = KICK_POWER_RATE * (1.0 - 0.25 * gap / KICKABLE_MARGIN);
        let max_accel = (100.0 * rate).min(BALL_ACCEL_MAX);
        let accel = desired.sub(ball.vel).clamp_norm(max_accel);
        let power = accel.norm() / rate.max(1e-9);
        let accel = Self::noise(rng, accel, KICK_RAND * (power / 100.0).min(1.0));
        ball.vel = ball.vel.add(accel).clamp_norm(BALL_SPEED_MAX);
    }

    fn nearest_taker_dist(&self, p: Vec2) -> f64 {
        self.takers.iter().map(|t| t.pos.dist(p)).fold(f64::INFINITY, f64::min)
    }

    /// Where a body should run to meet the ball: the first predicted ball position it can reach in time.
    fn intercept_point(&self, from: Vec2) -> Vec2 {
        let (mut p, mut v) = (self.ball.pos, self.ball.vel);
        for t in 1..60 {
            p = p.add(v);
            v = v.scale(BALL_DECAY);
            if from.dist(p) <= t as f64 * PLAYER_SPEED_MAX * 0.8 + KICKABLE * 0.5 {
                return p;
            }
        }
        p
    }

    fn get_open_point(&self, me: Vec2) -> Vec2 {
        let mut best = (f64::NEG_INFINITY, me);
        for i in 0..7 {
            for j in 0..7 {
                let c = Vec2::new(-7.5 + 2.5 * i as f64, -7.5 + 2.5 * j as f64);
                let safety = self.nearest_taker_dist(c).min(8.0);
                let lane = self
                    .takers
                    .iter()
                    .map(|t| {
                        if t.pos.dist(self.ball.pos) < 1e-9 { 0.0 } else { angle_at(self.ball.pos, c, t.pos) }
                    })
                    .fold(f64::INFINITY, f64::min)
                    .min(45.0);
                let score = safety + lane / 10.0 - 0.4 * me.dist(c);
                if score > best.0 {
                    best = (score, c);
                }
            }
        }
        best.1
    }

    fn observe(&self) -> KeepawayObs {
        let k1 = self.keepers[self.with_ball].pos;
        let mut mates: Vec<Vec2> =
            (0..3).filter(|&i| i != self.with_ball).map(|i| self.keepers[i].pos).collect();
        mates.sort_by(|a, b| a.dist(k1).total_cmp(&b.dist(k1)));
        let mut takers: Vec<Vec2> = self.takers.iter().map(|t| t.pos).collect();
        takers.sort_by(|a, b| a.dist(k1).total_cmp(&b.dist(k1)));
        let c = Vec2::default();
        let min_dist = |p: Vec2| takers.iter().map(|t| t.dist(p)).fold(f64::INFINITY, f64::min);
        let min_ang = |p: Vec2| takers.iter().map(|&t| angle_at(k1, p, t)).fold(f64::INFINITY, f64::min);
        KeepawayObs {
            vars: [
                k1.dist(c),
                k1.dist(mates[0]),
                k1.dist(mates[1]),
                k1.dist(takers[0]),
                k1.dist(takers[1]),
                mates[0].dist(c),
                mates[1].dist(c),
                takers[0].dist(c),
                takers[1].dist(c),
                min_dist(mates[0]),
                min_dist(mates[1]),
                min_ang(mates[0]),
                min_ang(mates[1]),
            ],
        }
    }

    /// Teammates of the keeper with the ball, nearest first.
    fn teammates(&self) -> [usize; 2] {
        let k1 = self.keepers[self.with_ball].pos;
        let mut mates: Vec<usize> = (0..3).filter(|&i| i != self.with_ball).collect();
        mates.sort_by(|&a, &b| self.keepers[a].pos.dist(k1).total_cmp(&self.keepers[b].pos.dist(k1)));
        [mates[0], mates[1]]
    }

    /// One cycle: everybody moves, the ball moves, the referee judges. `kick` is the decider's kick this
    /// cycle (a desired ball velocity), if any.
    fn cycle(&mut self, kick: Option<(usize, Vec2)>) -> Cycle {
        let mut rng = self.rng.clone();
        if let Some((k, desired)) = kick {
            let kicker = self.keepers[k].pos;
            Self::kick(&mut self.ball, kicker, desired, &mut rng);
        }
        // Takers go to the ball; when one can kick it, it stops the ball.
        for t in 0..2 {
            let target = self.intercept_point(self.takers[t].pos);
            let pos = self.takers[t].pos;
            if pos.dist(self.ball.pos) <= KICKABLE {
                self.ball.vel = self.ball.vel.scale(0.0);
            }
            Self::dash(&mut self.takers[t], target);
        }
        // Keepers: the nearest to the ball (other than a decider that just kicked) intercepts, the others
        // get open. The keeper that holds stays put.
        // The passer does not chase its own pass.
        let chaser = (0..3)
            .filter(|&k| kick.is_none_or(|(kk, _)| kk != k) && Some(k) != self.last_kicker)
            .min_by(|&a, &b| {
                let da = self.keepers[a].pos.dist(self.ball.pos);
                let db = self.keepers[b].pos.dist(self.ball.pos);
                da.total_cmp(&db)
            })
            .unwrap_or(0);
        for k in 0..3 {
            let pos = self.keepers[k].pos;
            let target = if kick.is_some_and(|(kk, _)| kk == k) {
                pos
            } else if k == chaser {
                self.intercept_point(pos)
            } else {
                self.get_open_point(pos)
            };
            Self::dash(&mut self.keepers[k], target);
        }
        for b in self.keepers.iter_mut().chain(self.takers.iter_mut()) {
            let v = Self::noise(&mut rng, b.vel, PLAYER_RAND);
            b.pos = b.pos.add(v);
            b.vel = v.scale(PLAYER_DECAY);
        }
        // Players are discs of radius 0.3 m: overlapping players are pushed apart (as the server's
        // collisions do), which lets a keeper shield the ball with its body.
        let mut bodies: Vec<Vec2> = self.keepers.iter().chain(self.takers.iter()).map(|b| b.pos).collect();
        for i in 0..bodies.len() {
            for j in i + 1..bodies.len() {
                let d = bodies[i].dist(bodies[j]);
                if d < 0.6 {
                    let push = bodies[i].sub(bodies[j]).unit().scale((0.6 - d) / 2.0);
                    bodies[i] = bodies[i].add(push);
                    bodies[j] = bodies[j].sub(push);
                }
            }
        }
        for (b, p) in self.keepers.iter_mut().chain(self.takers.iter_mut()).zip(bodies) {
            b.pos = p;
        }
        let v = Self::noise(&mut rng, self.ball.vel, BALL_RAND);
        self.ball.pos = self.ball.pos.add(v);
        self.ball.vel = v.scale(BALL_DECAY);
        self.rng = rng;
        self.cycle += 1;
        // Referee.
        if self.ball.pos.x.abs() >= HALF || self.ball.pos.y.abs() >= HALF {
            return Cycle::Ended;
        }
        let taker_near = self.takers.iter().any(|t| t.pos.dist(self.ball.pos) <= KICKABLE);
        let keeper_near: Vec<usize> =
            (0..3).filter(|&k| self.keepers[k].pos.dist(self.ball.pos) <= KICKABLE).collect();
        if taker_near {
            self.turnover += 1;
            if self.turnover >= TURNOVER_TIME {
                return Cycle::Ended;
            }
        } else if !keeper_near.is_empty() {
            self.turnover = 0;
        }
        if !taker_near {
            // The passer is not asked again until the ball has left it.
            if let Some(last) = self.last_kicker
                && !keeper_near.contains(&last)
            {
                self.last_kicker = None;
            }
            let candidates: Vec<usize> =
                keeper_near.into_iter().filter(|&k| Some(k) != self.last_kicker).collect();
            if let Some(&k) = candidates.iter().min_by(|&&a, &&b| {
                self.keepers[a].pos.dist(self.ball.pos).total_cmp(&self.keepers[b].pos.dist(self.ball.pos))
            }) {
                self.with_ball = k;
                self.last_kicker = None;
                return Cycle::Decision;
            }
        }
        Cycle::Continue
    }

    /// Plays cycles until a decision or the end; returns (cycles, terminated, truncated).
    fn run_until_decision(&mut self, first_kick: Option<(usize, Vec2)>) -> (u64, bool, bool) {
        let start = self.cycle;
        let mut kick = first_kick;
        loop {
            match self.cycle(kick.take()) {
                Cycle::Decision => return (self.cycle - start, false, false),
                Cycle::Ended => return (self.cycle - start, true, false),
                Cycle::Continue => {
                    if self.seconds() >= self.max_seconds {
                        return (self.cycle - start, false, true);
                    }
                }
            }
        }
    }

    /// The desired ball velocity of a macro-action by the keeper with the ball.
    fn desired_velocity(&self, action: usize) -> Vec2 {
        let k1 = self.keepers[self.with_ball].pos;
        match action {
            0 => {
                // Hold: bring the ball to 0.6 m from the body, on the side away from the nearest taker.
                let nearest = self
                    .takers
                    .iter()
                    .map(|t| t.pos)
                    .min_by(|a, b| a.dist(k1).total_cmp(&b.dist(k1)))
                    .unwrap_or(k1);
                let spot = k1.add(k1.sub(nearest).unit().scale(0.6));
                spot.sub(self.ball.pos).scale(1.0 - BALL_DECAY).add(spot.sub(self.ball.pos).scale(0.5))
            }
            _ => {
                let to = self.keepers[self.teammates()[action - 1]].pos;
                let d = to.dist(self.ball.pos);
                // The ball reaches the receiver with about 0.8 m/cycle left.
                let speed = (d * (1.0 - BALL_DECAY) + 0.8).min(BALL_SPEED_MAX);
                to.sub(self.ball.pos).unit().scale(speed)
            }
        }
    }
}

impl Env for Keepaway {
    type Obs = KeepawayObs;

    fn reset(&mut self, seed: u64) -> KeepawayObs {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let corners = [Vec2::new(-HALF, -HALF), Vec2::new(HALF, -HALF), Vec2::new(HALF, HALF)];
        let rot = rng.random_range(0..3);
        for k in 0..3 {
            let c = corners[(k + rot) % 3];
            let inward = Vec2::new(
                -c.x.signum() * rng.random_range(0.0..3.0),
                -c.y.signum() * rng.random_range(0.0..3.0),
            );
            self.keepers[k] = Body { pos: c.add(inward), vel: Vec2::default() };
        }
        for t in 0..2 {
            let pos = Vec2::new(-HALF + rng.random_range(0.0..3.0), HALF - rng.random_range(0.0..3.0));
            self.takers[t] = Body { pos, vel: Vec2::default() };
        }
        self.ball = Body { pos: Vec2::new(-HALF + 4.0, -HALF + 4.0), vel: Vec2::default() };
        self.rng = rng;
        self.cycle = 0;
        self.turnover = 0;
        self.last_kicker = None;
        self.started = true;
        let (_, terminated, truncated) = self.run_until_decision(None);
        self.over = terminated || truncated;
        self.observe()
    }

    fn step(&mut self, action: usize) -> Result<Transition<KeepawayObs>> {
        if !self.started {
            return Err(Error::NotReset);
        }
        if self.over {
            return Err(Error::EpisodeOver);
        }
        if action >= 3 {
            return Err(Error::IllegalAction { action, legal: 3 });
        }
        let desired = self.desired_velocity(action);
        if action > 0 {
            self.last_kicker = Some(self.with_ball);
        }
        let (cycles, terminated, truncated) = self.run_until_decision(Some((self.with_ball, desired)));
        self.over = terminated || truncated;
        let seconds = cycles as f64 * CYCLE_S;
        Ok(Transition { obs: self.observe(), reward: seconds, terminated, truncated, duration: seconds })
    }

    fn legal_actions(&self) -> Vec<usize> {
        if self.over || !self.started { Vec::new() } else { vec![0, 1, 2] }
    }

    fn n_actions(&self) -> usize {
        3
    }

    fn name(&self) -> String {
        "keepaway 3v2".into()
    }
}

/// The benchmark's hand-coded keeper: hold while the nearest taker is over 5 m away; otherwise the best of
/// hold (score 90) and each pass (4 x the receiver's distance to its nearest taker in metres + the smallest
/// angle at K1 between the receiver and a taker in degrees).
pub fn hand_coded(obs: &KeepawayObs) -> usize {
    let v = &obs.vars;
    if v[3] > 5.0 {
        return 0;
    }
    let scores = [90.0, 4.0 * v[9] + v[11], 4.0 * v[10] + v[12]];
    (0..3).fold(0, |b, i| if scores[i] > scores[b] { i } else { b })
}

/// One Keepaway episode's length in seconds under a policy of the observation.
pub fn play_keepaway(
    env: &mut Keepaway,
    seed: u64,
    mut policy: impl FnMut(&KeepawayObs) -> usize,
) -> Result<f64> {
    crate::env::run_episode(env, seed, |_, obs| Some(policy(obs)))?;
    Ok(env.seconds())
}

/// Trains an SMDP Sarsa(λ) keeper (one learner shared by the three keepers, tile-coded 13 variables) for
/// `episodes` episodes from `seed`; returns each episode's length in seconds.
pub fn train_keepaway(
    learner: &mut crate::learn::SarsaLambda,
    episodes: usize,
    seed: u64,
) -> Result<Vec<f64>> {
    let mut env = Keepaway::new();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed ^ 0x5eed);
    let mut out = Vec::with_capacity(episodes);
    for e in 0..episodes {
        let obs = env.reset(seed.wrapping_mul(1_000_003).wrapping_add(e as u64));
        if env.legal_actions().is_empty() {
            out.push(env.seconds());
            continue;
        }
        let mut a = learner.start(&obs.vars, &mut rng);
        loop {
            let t = env.step(a)?;
            if t.terminated || t.truncated {
                learner.end(t.reward);
                break;
            }
            a = learner.step(t.reward, t.duration, &t.obs.vars, &mut rng);
        }
        out.push(env.seconds());
    }
    Ok(out)
}
