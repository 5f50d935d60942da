//! Augmented RL for the robot's search ([`SearchLearner`]): which room to examine next, learned across
//! missions from the search's own reward and from a person's yes/no judgements of its moves.
//!
//! The learner knows nothing of nodes or maps: the planner describes each candidate move (a room, to be
//! examined from its best viewpoint: the belief mass in it and the scene policy's preference for it) and
//! asks [`SearchLearner::choose`] for one. R reaches the planner as its prior
//! ([`SearchLearner::prior_factors`], each room's factor raised to R's weight `w_r`), so the policy's
//! preference holds it already; a move's score is that preference times H's factor raised to `w_h`: H
//! re-ranks the moves the policy finds worth making and never revives one it finds worth nothing (a room
//! searched through).
//!
//! - **R**, the search's own outcome: each mission ends with the target declared in some room, and the
//!   learner counts where (a Dirichlet over the rooms, [`SearchParams::prior_count`] pseudo-missions per
//!   room spread as the planner's prior spreads them). The planner's belief came from its own prior; with
//!   the learned habits as the prior instead, Bayes gives each room's probability now (its mass times
//!   the habit over the planner's prior share, normalised): R's factor per room is that habit over
//!   the share, and the planner starts its belief from it, so a habitual room is preferred while its
//!   mass lasts and no longer once the robot has searched through it. Before any mission every factor
//!   is 1 and the robot moves as the planner does. (Model-free action values linear in the moves' features, learned by Q-learning or
//!   from Monte Carlo returns of information per second, were tried first: they diverged, or drifted
//!   from the planner within a few missions, and the robot ran out of time; a bounded factor
//!   `1 + 0.9 s` on a signal clamped to [-1, 1] came next, and it sent the robot back to a habitual room
//!   it had searched through while the belief pointed elsewhere; the figures are in issue 23's notes.)
//! - **H**, a person's judgements of the moves the robot says aloud ("I'm heading to room 3" - "no"),
//!   late and not every time: the feedback model `Ĥ(s, a)` in [-1, 1], linear in the room's belief mass
//!   (a weight per room) and the policy's preference, learned towards +1 for yes and -1 for no,
//!   credited to the decision current when the answer came (`arl`) or spread over the mission's
//!   decisions by the gamma delay model (`arl_gamma`, `tamer_rl`, `h_only`; [`crate::credit`]). H's
//!   factor is `1 + 0.9 Ĥ`.
//! - **The merge** is [`crate::Merge`]'s weights `w_r` (on R's prior) and `w_h` (on H's factor),
//!   revised after each mission with judgements towards H's reliability (the person's agreement with R:
//!   a yes to a move into a room R finds likelier than the planner's prior does, or a no to one it finds
//!   less likely; [`crate::AgreementReliability`]: a person who turns wrong after agreeing loses weight)
//!   tilted by its measured contribution (missions shorter than the running mean while the robot
//!   followed H where the two disagreed). `tamer_rl` uses `w_r = 1` and an annealed β as `w_h`;
//!   `r_only` and `h_only` use one signal.
//!
//! A learner is plain data ([`SearchLearner::to_json`], [`SearchLearner::from_json`]): a robot keeps it
//! in a policy file and improves over a working week of missions.
//!
//! ```
//! use hri_feedback::search::{MoveFeatures, SearchLearner, SearchParams};
//! use rand::SeedableRng;
//!
//! let rooms = vec!["room 1".to_string(), "room 2".to_string()];
//! let mut learner = SearchLearner::new(rooms, SearchParams::default())?;
//! let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
//! let preferred = MoveFeatures { mass: 0.5, preference: 1.0 };
//! let other = MoveFeatures { mass: 0.5, preference: 0.2 };
//! let choice = learner.choose(0.0, &[Some(preferred), Some(other)], &mut rng)?;
//! assert_eq!(choice.room, 0, "before any mission, the scene policy's move");
//! learner.end(30.0, Some(Some(0)));
//! assert_eq!(learner.missions(), 1);
//! # Ok::<(), hri_feedback::Error>(())
//! ```

use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};

use crate::arl::{AgreementReliability, Merge, Method};
use crate::error::{Result, param};
use crate::teacher::{GammaDelay, credit};

/// What the planner knows of one candidate move: a room, examined from its best viewpoint.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MoveFeatures {
    /// The share of the belief in the room.
    pub mass: f64,
    /// The scene policy's preference among the candidates, 0 to 1 (1: the move it would make).
    pub preference: f64,
}

/// Parameters of the search learner.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SearchParams {
    /// Which signals choose the moves: `r_only`, `h_only`, `arl`, `arl_gamma` or `tamer_rl`.
    pub method: Method,
    /// Exploration at the first mission (a random room this often) ...
    pub epsilon: f64,
    /// ... multiplied by this after each mission ...
    pub epsilon_decay: f64,
    /// ... down to this.
    pub min_epsilon: f64,
    /// Step of the feedback model.
    pub h_step: f64,
    /// Pseudo-missions per room in the learned prior over where the target is.
    pub prior_count: f64,
    /// The merge's weights at the first mission and their step.
    pub merge: Merge,
    /// TAMER+RL: β starts at 1 and is multiplied by this after each mission.
    pub bias_decay: f64,
    /// The delay model that spreads a judgement over the decisions before it.
    pub delay: GammaDelay,
}

impl Default for SearchParams {
    fn default() -> Self {
        SearchParams {
            method: Method::ArlGamma,
            epsilon: 0.05,
            epsilon_decay: 0.95,
            min_epsilon: 0.0,
            h_step: 0.3,
            prior_count: 1.0,
            // A step of 0.2 a mission: the weights follow the person within a few missions.
            merge: Merge { eta: 0.2, ..Merge::default() },
            bias_decay: 0.95,
            delay: GammaDelay { shape: 2, scale: 4.0 },
        }
    }
}

impl SearchParams {
    /// Checks the fields; the error names the bad one.
    pub fn check(&self) -> Result<()> {
        if self.method == Method::PolicyShaping {
            return Err(param(
                "search.method",
                "policy_shaping is not offered for the search; use r_only, h_only, arl, arl_gamma or tamer_rl",
            ));
        }
        let unit = |name: &'static str, v: f64, low_open: bool| {
            let ok = if low_open { v > 0.0 && v <= 1.0 } else { (0.0..=1.0).contains(&v) };
            let low = if low_open { "(" } else { "[" };
            if ok { Ok(()) } else { Err(param(name, format!("{v} must be in {low}0, 1]"))) }
        };
        unit("search.epsilon", self.epsilon, false)?;
        unit("search.epsilon_decay", self.epsilon_decay, true)?;
        unit("search.min_epsilon", self.min_epsilon, false)?;
        unit("search.h_step", self.h_step, true)?;
        unit("search.bias_decay", self.bias_decay, true)?;
        for (name, v) in [("search.prior_count", self.prior_count)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(param(name, format!("{v} must be positive")));
            }
        }
        self.merge.check()?;
        self.delay.check()
    }
}

/// One move chosen, with what each signal preferred.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SearchChoice {
    /// The room chosen (an index into the learner's rooms).
    pub room: usize,
    /// The room the action values prefer.
    pub best_r: usize,
    /// The room the feedback model prefers.
    pub best_h: usize,
    /// Whether the move was a random one (exploration).
    pub explored: bool,
}

/// A decision of the current mission, kept for credit and for the next update.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct Made {
    t: f64,
    x: Vec<f64>,
    room: usize,
    /// What R made of the room then: likelier than the planner's prior makes it (`true`), less likely
    /// (`false`), or about as likely (`None`: no opinion to agree with).
    #[serde(default)]
    r_good: Option<bool>,
}

/// The steps of the person's agreement record per mission (fast, slow): missions come by the dozen, not
/// by the thousand as Keepaway's episodes do, so that a person who turns wrong loses weight within a few
/// missions.
const RELIABILITY_RATES: (f64, f64) = (0.5, 0.2);

/// How far from 1 a room's learned lift must be for R to have an opinion of a move there.
const OPINION: f64 = 1.1;

/// The search learner: action values and a feedback model per room, the merge, and what it has seen.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SearchLearner {
    /// The policy file's format.
    version: u32,
    /// The rooms it chooses among (a policy file is for one office).
    rooms: Vec<String>,
    params: SearchParams,
    /// Feedback-model weights: one per room (on its belief mass), then one on the scene policy's
    /// preference.
    h: Vec<f64>,
    /// Declarations per room in earlier missions.
    found: Vec<f64>,
    merge: Merge,
    reliability: AgreementReliability,
    /// Missions learned from.
    missions: usize,
    /// Judgements received, in all.
    judgements: usize,
    /// TAMER+RL's β.
    beta: f64,
    /// A running mean of mission durations and of H's measured contribution.
    mean_duration: Option<f64>,
    contribution: f64,
    /// The current mission's decisions and counts (a mission cut off is dropped on load).
    #[serde(skip)]
    made: Vec<Made>,
    #[serde(skip)]
    counts: MissionCounts,
    /// The current mission's lift per room (learned habit over the planner's prior share), from
    /// [`SearchLearner::prior_factors`].
    #[serde(skip)]
    lifts: Vec<f64>,
}

#[derive(Clone, Debug, Default, PartialEq)]
struct MissionCounts {
    /// Judgements of moves R had an opinion of, and those that agreed with it.
    judged: usize,
    agree: usize,
    /// Decisions where R and H disagreed, and which one the move followed.
    disagreed: usize,
    followed_h: usize,
}

/// How far a learned signal moves a move's score: by up to this share of the scene policy's preference.
const LEARNED_WEIGHT: f64 = 0.9;

/// The policy file's format version.
const VERSION: u32 = 1;

fn dot(w: &[f64], x: &[f64]) -> f64 {
    w.iter().zip(x).map(|(a, b)| a * b).sum()
}

impl SearchLearner {
    /// A new learner over `rooms` (at least two).
    pub fn new(rooms: Vec<String>, params: SearchParams) -> Result<Self> {
        params.check()?;
        if rooms.len() < 2 {
            return Err(param(
                "rooms",
                format!("{} rooms: the search learner chooses among at least 2", rooms.len()),
            ));
        }
        let n = rooms.len();
        Ok(SearchLearner {
            version: VERSION,
            found: vec![0.0; rooms.len()],
            rooms,
            merge: params.merge.clone(),
            h: vec![0.0; n + 1],
            params,
            reliability: AgreementReliability::with_rates(RELIABILITY_RATES.0, RELIABILITY_RATES.1),
            missions: 0,
            judgements: 0,
            beta: 1.0,
            mean_duration: None,
            contribution: 0.0,
            made: Vec::new(),
            counts: MissionCounts::default(),
            lifts: Vec::new(),
        })
    }

    /// The rooms it chooses among.
    pub fn rooms(&self) -> &[String] {
        &self.rooms
    }

    /// Its parameters.
    pub fn params(&self) -> &SearchParams {
        &self.params
    }

    /// Missions learned from.
    pub fn missions(&self) -> usize {
        self.missions
    }

    /// Judgements received in all.
    pub fn judgements(&self) -> usize {
        self.judgements
    }

    /// The merge's weights now.
    pub fn merge(&self) -> &Merge {
        &self.merge
    }

    /// Exploration now.
    pub fn epsilon(&self) -> f64 {
        (self.params.epsilon * self.params.epsilon_decay.powi(self.missions as i32))
            .max(self.params.min_epsilon)
    }

    /// Uses other parameters from now on (a policy file read with the command line's method); the
    /// learned weights stay.
    pub fn with_params(mut self, params: SearchParams) -> Result<Self> {
        params.check()?;
        if params.method != self.params.method {
            self.merge = params.merge.clone();
        }
        self.params = params;
        Ok(self)
    }

    /// R's weight now: 1 for `r_only` and `tamer_rl`, 0 for `h_only`, the merge's `w_r` for ARL.
    fn w_r(&self) -> f64 {
        match self.params.method {
            Method::ROnly | Method::TamerRl => 1.0,
            Method::HOnly => 0.0,
            _ => self.merge.w_r,
        }
    }

    /// What R knows, as a prior for the planner's belief: a factor per room by which to multiply the
    /// planner's own prior there, `priors` (each room's share of it). The factor is the learned habit
    /// over that share (how much likelier the room is than the planner's prior makes it) raised to R's
    /// weight. The habits' pseudo-counts are spread by `priors`, so before any mission every factor is
    /// one. The lifts are kept for the mission (R's opinion of each move, which the person's judgements
    /// agree with or not). An error when `priors` is not one per room.
    pub fn prior_factors(&mut self, priors: &[f64]) -> Result<Vec<f64>> {
        if priors.len() != self.rooms.len() {
            return Err(param(
                "priors",
                format!("{} prior shares for {} rooms: give one per room", priors.len(), self.rooms.len()),
            ));
        }
        let n = self.rooms.len() as f64;
        let share = |p: f64| if p > 0.0 && p.is_finite() { p } else { 1.0 / n };
        let sum: f64 = priors.iter().map(|&p| share(p)).sum();
        let c = self.params.prior_count * n;
        let total = self.found.iter().sum::<f64>() + c;
        let w = self.w_r();
        self.lifts = priors
            .iter()
            .zip(&self.found)
            .map(|(&p, &f)| {
                let p = share(p) / sum;
                (f + c * p) / total / p
            })
            .collect();
        Ok(self.lifts.iter().map(|l| l.powf(w)).collect())
    }

    /// The feedback model's features of a move to `room`: its belief mass on the room's own weight, and
    /// the scene policy's preference.
    fn h_features(&self, room: usize, m: &MoveFeatures) -> Vec<f64> {
        let mut x = vec![0.0; self.rooms.len() + 1];
        x[room] = m.mass;
        x[self.rooms.len()] = m.preference;
        x
    }

    /// Chooses the next room at `t` seconds among `candidates` (one per room, `None`: no move there). An
    /// error when no room has a candidate, or the candidates are not one per room.
    pub fn choose<R: Rng + ?Sized>(
        &mut self,
        t: f64,
        candidates: &[Option<MoveFeatures>],
        rng: &mut R,
    ) -> Result<SearchChoice> {
        if candidates.len() != self.rooms.len() {
            return Err(param(
                "candidates",
                format!(
                    "{} candidates for {} rooms: give one per room (None where none)",
                    candidates.len(),
                    self.rooms.len()
                ),
            ));
        }
        let n = self.rooms.len();
        let open: Vec<usize> = (0..n).filter(|&a| candidates[a].is_some()).collect();
        if open.is_empty() {
            return Err(param("candidates", "no room has a move to choose"));
        }
        let xs: Vec<Option<Vec<f64>>> =
            candidates.iter().enumerate().map(|(a, c)| c.as_ref().map(|m| self.h_features(a, m))).collect();
        // R is in the scene policy's preference already (its habits are the planner's prior:
        // `prior_factors`); H's factor is `1 + LEARNED_WEIGHT x Ĥ`, with the feedback model Ĥ in [-1, 1],
        // raised to H's weight: it re-ranks the moves the policy finds worth making and never revives one
        // it finds worth nothing (a room searched through). NaN where a room has no move.
        let h_factor: Vec<f64> = xs
            .iter()
            .map(|x| x.as_ref().map_or(f64::NAN, |x| 1.0 + LEARNED_WEIGHT * dot(&self.h, x).clamp(-1.0, 1.0)))
            .collect();
        let score = |w_h: f64| -> Vec<f64> {
            (0..n).map(|a| candidates[a].map_or(f64::NAN, |m| m.preference * h_factor[a].powf(w_h))).collect()
        };
        let pick = |v: &[f64]| {
            open.iter().copied().max_by(|&a, &b| v[a].total_cmp(&v[b]).then(b.cmp(&a))).unwrap_or(open[0])
        };
        let (best_r, best_h) = (pick(&score(0.0)), pick(&score(1.0)));
        let w_h = match self.params.method {
            Method::ROnly => 0.0,
            Method::HOnly => 1.0,
            Method::TamerRl => self.beta,
            _ => self.merge.w_h,
        };
        let greedy = pick(&score(w_h));
        let explored = rng.random::<f64>() < self.epsilon();
        let room = if explored { open[rng.random_range(0..open.len())] } else { greedy };
        let c = &mut self.counts;
        if best_r != best_h {
            c.disagreed += 1;
            c.followed_h += usize::from(room == best_h);
        }
        let x = xs[room].clone().unwrap_or_default();
        let r_good = self.lifts.get(room).and_then(|&l| {
            if l > OPINION {
                Some(true)
            } else if l < 1.0 / OPINION {
                Some(false)
            } else {
                None
            }
        });
        self.made.push(Made { t, x, room, r_good });
        Ok(SearchChoice { room, best_r, best_h, explored })
    }

    /// A person's judgement of the robot's moves arriving at `t`: `yes` or no. Credited to the decision
    /// current then (`arl`) or spread over the mission's decisions by the delay model.
    pub fn judge(&mut self, t: f64, yes: bool) {
        if self.made.is_empty() {
            return;
        }
        self.judgements += 1;
        // The person's agreement with R, on the move current when the judgement came.
        if let Some(good) = self.made.last().and_then(|m| m.r_good) {
            self.counts.judged += 1;
            self.counts.agree += usize::from(yes == good);
        }
        let times: Vec<f64> = self.made.iter().map(|m| m.t).collect();
        let delay = match self.params.method {
            Method::Arl | Method::ROnly => None,
            _ => Some(&self.params.delay),
        };
        let shares = credit(&times, t, delay);
        let value = if yes { 1.0 } else { -1.0 };
        for (m, share) in self.made.iter().zip(shares) {
            if share <= 0.0 {
                continue;
            }
            let w = &mut self.h;
            let err = value - dot(w, &m.x).clamp(-1.0, 1.0);
            let norm = dot(&m.x, &m.x).max(1e-9);
            for (wi, xi) in w.iter_mut().zip(&m.x) {
                *wi += self.params.h_step * share * err * xi / norm;
            }
        }
    }

    /// The mission ended at `t`, the target declared in room
    /// `declared` (an index into the rooms; `Some(None)`: declared outside them) or not at all (`None`).
    /// Counts where the target was, revises the merge and starts a new mission.
    pub fn end(&mut self, t: f64, declared: Option<Option<usize>>) {
        if let Some(Some(k)) = declared
            && let Some(f) = self.found.get_mut(k)
        {
            *f += 1.0;
        }
        let c = std::mem::take(&mut self.counts);
        // Revised only after a mission with judgements that R had an opinion of: a person who said
        // nothing is no evidence either way.
        if c.judged > 0 {
            // H's reliability from the person's agreement with R: a yes to a move into a room R finds
            // likelier than the planner's prior does, or a no to one it finds less likely (chance: half).
            let rho = self.reliability.observe(c.agree as f64 / c.judged as f64, 0.5);
            // Its contribution: shorter missions than usual while following H where the two disagreed.
            let mean = *self.mean_duration.get_or_insert(t);
            if c.disagreed > 0 && mean > 0.0 {
                let lean = c.followed_h as f64 / c.disagreed as f64 - 0.5;
                self.contribution = 0.9 * self.contribution + 0.1 * ((mean - t) / mean) * lean;
            }
            self.mean_duration = Some(0.9 * mean + 0.1 * t);
            self.merge.revise_towards(rho, 10.0 * self.contribution);
        }
        self.beta *= self.params.bias_decay;
        self.missions += 1;
        self.made.clear();
    }

    /// The learner as a policy file's JSON.
    pub fn to_json(&self) -> Result<String> {
        serde_json::to_string_pretty(self).map_err(|e| param("policy", format!("cannot write it: {e}")))
    }

    /// A learner from a policy file's JSON (`source` names it in errors), for `rooms`: an error when
    /// the file is not a search policy, of another version, or for other rooms.
    pub fn from_json(text: &str, source: &str, rooms: &[String]) -> Result<Self> {
        let l: SearchLearner = serde_json::from_str(text).map_err(|e| {
            param("policy", format!("{source}: not a search policy ({e}); give a file `hri run --learner` wrote, or a new path"))
        })?;
        if l.version != VERSION {
            return Err(param(
                "policy",
                format!("{source}: format {} where this build reads {VERSION}", l.version),
            ));
        }
        if l.rooms != rooms {
            return Err(param(
                "policy",
                format!(
                    "{source}: learned for the rooms {:?}, this map has {:?}; use another file",
                    l.rooms, rooms
                ),
            ));
        }
        let finite = |w: &[f64]| w.iter().all(|v| v.is_finite() && *v >= -1e6 && *v <= 1e6);
        if l.h.len() != l.rooms.len() + 1
            || l.found.len() != l.rooms.len()
            || !finite(&l.h)
            || !finite(&l.found)
        {
            return Err(param("policy", format!("{source}: its weights are not one per room and one more")));
        }
        l.params.check()?;
        l.merge.check()?;
        Ok(l)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    fn rooms(n: usize) -> Vec<String> {
        (1..=n).map(|k| format!("room {k}")).collect()
    }

    /// A toy search: the target is in room 1 with probability 0.8, else room 0; each room takes 20 s to
    /// look in and finds the target if it is there. The toy planner's belief starts from an even prior
    /// times the learner's prior factors, and its preference is the belief mass (ties go to room 0). A
    /// person of `judge` reliability says yes to room 1 and no to room 0, 8 s after each move.
    fn mission(l: &mut SearchLearner, rng: &mut Xoshiro256PlusPlus, judge: Option<f64>) -> f64 {
        let target = usize::from(rng.random::<f64>() < 0.8);
        let factors = l.prior_factors(&[0.5, 0.5]).unwrap();
        let (mut t, mut open) = (0.0, [true, true]);
        loop {
            let mass: Vec<f64> = (0..2).map(|k| if open[k] { factors[k] } else { 0.0 }).collect();
            let (z, top) = (mass.iter().sum::<f64>(), mass.iter().cloned().fold(0.0, f64::max));
            let cands: Vec<Option<MoveFeatures>> = (0..2)
                .map(|k| open[k].then_some(MoveFeatures { mass: mass[k] / z, preference: mass[k] / top }))
                .collect();
            let c = l.choose(t, &cands, rng).unwrap();
            if let Some(reliability) = judge {
                let right = c.room == 1;
                let says = if rng.random::<f64>() < reliability { right } else { !right };
                l.judge(t + 8.0, says);
            }
            t += 20.0;
            open[c.room] = false;
            if c.room == target {
                l.end(t, Some(Some(c.room)));
                return t;
            }
        }
    }

    #[test]
    fn the_reward_learner_learns_where_the_target_usually_is() {
        let params = SearchParams { method: Method::ROnly, ..SearchParams::default() };
        let mut l = SearchLearner::new(rooms(2), params).unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        let times: Vec<f64> = (0..300).map(|_| mission(&mut l, &mut rng, None)).collect();
        let late: f64 = times[200..].iter().sum::<f64>() / 100.0;
        // Room 1 first takes 20 s 80% of the time and 40 s otherwise (24 s on average); a coin, 30 s.
        assert!(late < 27.0, "mean of the last 100 missions {late:.1} s");
        assert_eq!(l.missions(), 300);
    }

    #[test]
    fn the_learned_habits_become_the_planner_s_prior_at_r_s_weight() {
        let new = |method: Method| {
            SearchLearner::new(rooms(3), SearchParams { method, ..SearchParams::default() }).unwrap()
        };
        // Rooms 1 and 2 each a quarter of the planner's prior, room 3 half.
        let priors = [0.25, 0.25, 0.5];
        let mut r = new(Method::ROnly);
        assert_eq!(r.prior_factors(&priors).unwrap(), vec![1.0; 3], "no missions: the planner's own prior");
        // Half the time in room 1, a quarter in each of the others.
        let (mut h, mut a) = (new(Method::HOnly), new(Method::ArlGamma));
        for k in [0, 1, 0, 2].repeat(10) {
            for l in [&mut r, &mut h, &mut a] {
                l.end(30.0, Some(Some(k)));
            }
        }
        let f = r.prior_factors(&priors).unwrap();
        assert!(f[0] > 1.5 && f[1] < 1.1 && f[2] < 0.6, "room 1 likelier, room 3 less: {f:?}");
        // The factors times the prior are the habits (the pseudo-counts spread by the prior).
        let habits: Vec<f64> = f.iter().zip(priors).map(|(f, p)| f * p).collect();
        assert!((habits[0] - 20.75 / 43.0).abs() < 1e-9, "{habits:?}");
        assert_eq!(h.prior_factors(&priors).unwrap(), vec![1.0; 3], "H only leaves R out");
        let g = a.prior_factors(&priors).unwrap();
        assert!(g[0] > 1.0 && g[0] < f[0], "ARL at w_r {:.2}: {g:?}", a.merge().w_r);
        let e = r.prior_factors(&[0.5, 0.5]).unwrap_err().to_string();
        assert!(e.contains("2 prior shares for 3 rooms"), "{e}");
    }

    #[test]
    fn a_right_person_teaches_alone_and_one_who_turns_wrong_loses_weight() {
        let new =
            |method: Method| SearchLearner::new(rooms(2), SearchParams { method, ..SearchParams::default() });
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
        let mut h = new(Method::HOnly).unwrap();
        let t: Vec<f64> = (0..20).map(|_| mission(&mut h, &mut rng, Some(0.95))).collect();
        let h_only = t.iter().sum::<f64>() / 20.0;
        assert!(h_only < 27.0, "h_only with a right person, first 20 missions: {h_only:.1} s");
        assert!(h.judgements() >= 20, "one judgement per move: {}", h.judgements());
        // Right for 100 missions, then wrong for 100: the agreement with R falls and H's weight with it.
        let mut l = new(Method::ArlGamma).unwrap();
        for _ in 0..100 {
            mission(&mut l, &mut rng, Some(0.95));
        }
        let while_right = l.merge().w_h;
        for _ in 0..100 {
            mission(&mut l, &mut rng, Some(0.05));
        }
        let after_wrong = l.merge().w_h;
        assert!(after_wrong < while_right - 0.1, "w_h {while_right:.2} while right, {after_wrong:.2} after");
    }

    #[test]
    fn the_same_seed_gives_the_same_learner() {
        let go = || {
            let mut l = SearchLearner::new(rooms(2), SearchParams::default()).unwrap();
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(9);
            let t: Vec<f64> = (0..20).map(|_| mission(&mut l, &mut rng, Some(0.8))).collect();
            (t, l)
        };
        assert_eq!(go(), go());
    }

    #[test]
    fn a_policy_file_round_trips_and_bad_ones_say_why() {
        let mut l = SearchLearner::new(rooms(3), SearchParams::default()).unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
        let m = MoveFeatures { mass: 0.3, preference: 1.0 };
        l.choose(0.0, &[Some(m), None, Some(m)], &mut rng).unwrap();
        l.judge(4.0, true);
        l.end(25.0, Some(Some(2)));
        let text = l.to_json().unwrap();
        let back = SearchLearner::from_json(&text, "p.json", &rooms(3)).unwrap();
        assert_eq!(back, l);
        let other = SearchLearner::from_json(&text, "p.json", &rooms(2)).unwrap_err().to_string();
        assert!(other.contains("p.json") && other.contains("rooms"), "{other}");
        let junk = SearchLearner::from_json("{\"x\": 1}", "p.json", &rooms(3)).unwrap_err().to_string();
        assert!(junk.contains("not a search policy"), "{junk}");
        let e = l.choose(30.0, &[None, None, None], &mut rng).unwrap_err().to_string();
        assert!(e.contains("no room"), "{e}");
        let e = l.choose(30.0, &[Some(m)], &mut rng).unwrap_err().to_string();
        assert!(e.contains("1 candidates for 3 rooms"), "{e}");
        let bad = SearchParams { h_step: 0.0, ..SearchParams::default() };
        assert!(SearchLearner::new(rooms(3), bad).unwrap_err().to_string().contains("search.h_step"));
        let ps = SearchParams { method: Method::PolicyShaping, ..SearchParams::default() };
        assert!(ps.check().unwrap_err().to_string().contains("search.method"));
    }
}
