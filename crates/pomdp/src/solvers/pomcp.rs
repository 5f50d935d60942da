//! POMCP (Silver & Veness, NIPS 2010): Monte-Carlo tree search over histories with particle beliefs, UCB1
//! action selection and a pluggable rollout policy.
//!
//! # Model requirements
//! Only [`Generative`]: `initial_state`, `step`, `is_terminal`, `n_actions`, `discount`. Observations are
//! compared with `==` to branch the tree.

use std::time::{Duration, Instant};

use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::belief::{ParticleBelief, ParticleUpdater};
use crate::error::{Error, Result};
use crate::generative::Generative;
use crate::model::Pomdp;
use crate::simulation::Agent;
use crate::solvers::rollout::Rollout;

/// An online planner: one decision per call, its search statistics in a side struct.
pub trait Planner<M: Generative> {
    /// The belief the planner plans from.
    type Belief;
    /// Its per-decision statistics.
    type Stats;
    /// Chooses an action at `belief`.
    fn plan<R: Rng + ?Sized>(
        &mut self,
        model: &M,
        belief: &Self::Belief,
        rng: &mut R,
    ) -> Result<Decision<Self::Stats>>;
}

/// A planner's choice with its statistics.
#[derive(Clone, Debug, PartialEq)]
pub struct Decision<S> {
    /// The chosen action.
    pub action: usize,
    /// What the search did.
    pub stats: S,
}

/// Parameters of [`Pomcp`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PomcpParams {
    /// Simulations per decision (the search stops at this or at `time_per_step`, whichever comes first).
    pub simulations: usize,
    /// Wall time per decision, if any.
    pub time_per_step: Option<Duration>,
    /// UCB1 exploration constant `c` (POMCP uses the range of returns, `R_max - R_min`).
    pub exploration: f64,
    /// Deepest step a simulation goes (tree plus rollout).
    pub max_depth: usize,
    /// Also stop a simulation once `γ^depth` falls below this.
    pub discount_horizon: f64,
    /// How a simulation's value flows back up the tree.
    pub backup: Backup,
    /// Keep the subtree of the real action and observation for the next decision.
    pub reuse_tree: bool,
    /// Most history nodes the tree may hold; the search stops growing it there (memory bound).
    pub max_nodes: usize,
    /// Which root action is taken.
    pub choice: Choice,
    /// With [`Backup::Max`]: the fewest visits the next node's most visited action needs before its
    /// value stands for the node (below, the sampled return is used). Small values let a few lucky
    /// samples through (the most visited of a handful of noisy actions is biased upwards); noisy rollouts
    /// need more.
    pub max_backup_visits: u32,
}

/// How the action is chosen at the end of a search.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Choice {
    /// The action with the best mean value (POMCP's).
    BestValue,
    /// The action the search visited most (ties: better value): robust to a lucky value estimate.
    #[default]
    MostVisited,
}

/// How action values are updated after a simulation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Backup {
    /// POMCP's: the mean of the sampled returns through the action.
    Mean,
    /// The reward plus the discounted value of the next node's most visited action (once the node has been
    /// visited twice): exploration of bad actions deep in the tree does not drag down the values above it,
    /// and a single lucky rollout does not lift them.
    #[default]
    Max,
}

impl Default for PomcpParams {
    fn default() -> Self {
        PomcpParams {
            simulations: 1000,
            time_per_step: None,
            exploration: 1.0,
            max_depth: 100,
            discount_horizon: 1e-3,
            backup: Backup::Max,
            reuse_tree: true,
            max_nodes: 2_000_000,
            choice: Choice::MostVisited,
            max_backup_visits: 1,
        }
    }
}

impl PomcpParams {
    /// Validates, naming the bad field.
    pub fn check(&self) -> Result<()> {
        if self.simulations == 0 {
            return Err(Error::param("simulations", "must be at least 1"));
        }
        if !(self.exploration >= 0.0 && self.exploration.is_finite()) {
            return Err(Error::param("exploration", "must be a number >= 0"));
        }
        if self.max_depth == 0 {
            return Err(Error::param("max_depth", "must be at least 1"));
        }
        if self.max_nodes < 2 {
            return Err(Error::param("max_nodes", "must be at least 2"));
        }
        if !(self.discount_horizon > 0.0 && self.discount_horizon < 1.0) {
            return Err(Error::param("discount_horizon", "must be in (0, 1)"));
        }
        Ok(())
    }
}

/// What one POMCP decision did.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SearchStats {
    /// Simulations run.
    pub simulations: usize,
    /// Seconds spent.
    pub time_s: f64,
    /// History nodes in the tree.
    pub tree_nodes: usize,
    /// Deepest tree node reached.
    pub max_tree_depth: usize,
    /// Per action: visits and mean return at the root.
    pub root: Vec<(u32, f64)>,
}

const NO_NODE: u32 = u32::MAX;

/// A history node: its visit count and its first action node (the node's actions are contiguous).
#[derive(Clone, Copy)]
struct VNode {
    visits: u32,
    first_q: u32,
}

/// An action node: visits, value, and the head of its list of observation edges.
#[derive(Clone, Copy)]
struct QNode {
    visits: u32,
    first_edge: u32,
    value: f64,
}

/// An observation edge from an action node to the next history node.
#[derive(Clone)]
struct Edge<O> {
    obs: O,
    child: u32,
    next: u32,
}

/// The POMCP planner. Build with [`Pomcp::new`]; call [`Planner::plan`] with a particle belief, and
/// [`Pomcp::advance`] after each real step to keep the subtree that was reached.
#[derive(Clone)]
pub struct Pomcp<M: Generative, P> {
    params: PomcpParams,
    rollout: P,
    vnodes: Vec<VNode>,
    qnodes: Vec<QNode>,
    edges: Vec<Edge<M::Obs>>,
    root: u32,
    n_actions: usize,
    depth_limit: usize,
    max_depth_seen: usize,
}

impl<M: Generative, P: Rollout<M>> Pomcp<M, P> {
    /// A planner for `model` with a rollout policy.
    pub fn new(model: &M, params: PomcpParams, rollout: P) -> Result<Self> {
        params.check()?;
        if model.n_actions() == 0 {
            return Err(Error::param("n_actions", "the model has no action to plan with"));
        }
        let g = model.discount();
        // γ = 0: only the first reward counts; γ = 1: no discount horizon.
        let by_discount = if g <= 0.0 {
            1
        } else if g < 1.0 {
            (params.discount_horizon.ln() / g.ln()).ceil() as usize
        } else {
            params.max_depth
        };
        Ok(Pomcp {
            params,
            rollout,
            vnodes: Vec::new(),
            qnodes: Vec::new(),
            edges: Vec::new(),
            root: NO_NODE,
            n_actions: model.n_actions(),
            depth_limit: params.max_depth.min(by_discount.max(1)),
            max_depth_seen: 0,
        })
    }

    /// Moves the root to the node reached by the real action and observation (when tree reuse is on and
    /// the node exists); otherwise the next decision starts a new tree.
    pub fn advance(&mut self, a: usize, o: &M::Obs) {
        if !self.params.reuse_tree || self.root == NO_NODE || a >= self.n_actions {
            self.root = NO_NODE;
            return;
        }
        let qi = self.vnodes[self.root as usize].first_q as usize + a;
        self.root = self.qnodes.get(qi).and_then(|q| self.find_child(q.first_edge, o)).unwrap_or(NO_NODE);
    }

    /// Forgets the tree.
    pub fn reset(&mut self) {
        self.vnodes.clear();
        self.qnodes.clear();
        self.edges.clear();
        self.root = NO_NODE;
    }

    fn find_child(&self, mut e: u32, o: &M::Obs) -> Option<u32> {
        while e != NO_NODE {
            let edge = &self.edges[e as usize];
            if &edge.obs == o {
                return Some(edge.child);
            }
            e = edge.next;
        }
        None
    }

    /// Copies the subtree under the root into fresh arrays, dropping the rest.
    fn compact(&mut self, na: usize) {
        let mut vnodes = Vec::new();
        let mut qnodes = Vec::new();
        let mut edges: Vec<Edge<M::Obs>> = Vec::new();
        // (old node, slot in the new edge list to patch with the new id, or NO_NODE for the root)
        let mut stack = vec![(self.root, NO_NODE)];
        while let Some((old, patch)) = stack.pop() {
            let id = vnodes.len() as u32;
            let ov = self.vnodes[old as usize];
            vnodes.push(VNode { visits: ov.visits, first_q: qnodes.len() as u32 });
            if patch != NO_NODE {
                edges[patch as usize].child = id;
            }
            for a in 0..na {
                let oq = self.qnodes[ov.first_q as usize + a];
                let mut head = NO_NODE;
                let mut e = oq.first_edge;
                while e != NO_NODE {
                    let edge = &self.edges[e as usize];
                    let k = edges.len() as u32;
                    edges.push(Edge { obs: edge.obs.clone(), child: NO_NODE, next: head });
                    head = k;
                    stack.push((edge.child, k));
                    e = edge.next;
                }
                qnodes.push(QNode { visits: oq.visits, first_edge: head, value: oq.value });
            }
        }
        self.vnodes = vnodes;
        self.qnodes = qnodes;
        self.edges = edges;
        self.root = 0;
    }

    /// The parameters.
    pub fn params(&self) -> &PomcpParams {
        &self.params
    }

    fn new_vnode(&mut self, na: usize) -> u32 {
        let id = self.vnodes.len() as u32;
        self.vnodes.push(VNode { visits: 0, first_q: self.qnodes.len() as u32 });
        for _ in 0..na {
            self.qnodes.push(QNode { visits: 0, first_edge: NO_NODE, value: 0.0 });
        }
        id
    }

    /// UCB1 over the node's actions. Untried actions are first-play-urgency: scored as if tried once with the
    /// node's best value, so the search need not try every action of every node before using what it knows.
    /// A node with no tried action takes the rollout policy's action first.
    fn select<R: Rng + ?Sized>(
        &self,
        model: &M,
        s: &M::State,
        mem: &P::Memory,
        v: u32,
        na: usize,
        rng: &mut R,
    ) -> usize {
        let vn = &self.vnodes[v as usize];
        let qs = &self.qnodes[vn.first_q as usize..vn.first_q as usize + na];
        let Some(best_tried) = qs.iter().filter(|q| q.visits > 0).map(|q| q.value).reduce(f64::max) else {
            return self.rollout.action(model, s, mem, rng).min(na - 1);
        };
        let log_n = (vn.visits.max(1) as f64).ln();
        let c = self.params.exploration;
        let score = |q: &QNode| {
            if q.visits == 0 {
                best_tried + c * log_n.sqrt()
            } else {
                q.value + c * (log_n / q.visits as f64).sqrt()
            }
        };
        let pick = |only_allowed: bool| {
            let mut best = (usize::MAX, f64::NEG_INFINITY);
            for (a, q) in qs.iter().enumerate() {
                if only_allowed && !self.rollout.allowed(model, s, mem, a) {
                    continue;
                }
                let v = score(q);
                if v > best.1 {
                    best = (a, v);
                }
            }
            best.0
        };
        // A node where the rollout allows nothing: plain UCB over every action.
        match pick(true) {
            usize::MAX => pick(false),
            a => a,
        }
    }

    /// The value of a node's most visited action, once the node has been visited twice and that action
    /// `max_backup_visits` times.
    fn best_value(&self, v: u32, na: usize) -> Option<f64> {
        let vn = &self.vnodes[v as usize];
        if vn.visits < 2 {
            return None;
        }
        let first = vn.first_q as usize;
        let mut best: Option<&QNode> = None;
        for q in &self.qnodes[first..first + na] {
            if q.visits > 0
                && best.is_none_or(|b| q.visits > b.visits || (q.visits == b.visits && q.value > b.value))
            {
                best = Some(q);
            }
        }
        best.filter(|q| q.visits >= self.params.max_backup_visits).map(|q| q.value)
    }

    fn rollout<R: Rng + ?Sized>(
        &self,
        model: &M,
        mut s: M::State,
        mem: &mut P::Memory,
        depth: usize,
        rng: &mut R,
    ) -> f64 {
        let g = model.discount();
        let (mut total, mut w) = (0.0, 1.0);
        for _ in depth..self.depth_limit {
            if model.is_terminal(&s) {
                break;
            }
            // A rollout policy's action is clamped into range, as in `select`.
            let a = self.rollout.action(model, &s, mem, rng).min(self.n_actions - 1);
            let step = model.step(&s, a, rng);
            self.rollout.advance(model, mem, a, &step.next_state, &step.obs, rng);
            total += w * step.reward;
            w *= g;
            s = step.next_state;
        }
        total
    }

    fn simulate<R: Rng + ?Sized>(
        &mut self,
        model: &M,
        s: M::State,
        mem: &mut P::Memory,
        v: u32,
        depth: usize,
        rng: &mut R,
    ) -> f64 {
        if depth >= self.depth_limit || model.is_terminal(&s) {
            return 0.0;
        }
        self.max_depth_seen = self.max_depth_seen.max(depth);
        let na = model.n_actions();
        let a = self.select(model, &s, mem, v, na, rng);
        let step = model.step(&s, a, rng);
        self.rollout.advance(model, mem, a, &step.next_state, &step.obs, rng);
        let qi = self.vnodes[v as usize].first_q as usize + a;
        let found = self.find_child(self.qnodes[qi].first_edge, &step.obs);
        let ret = match found {
            Some(child) => {
                let sampled = self.simulate(model, step.next_state, mem, child, depth + 1, rng);
                let below = match self.params.backup {
                    Backup::Mean => sampled,
                    Backup::Max => self.best_value(child, na).unwrap_or(sampled),
                };
                step.reward + model.discount() * below
            }
            None if self.vnodes.len() >= self.params.max_nodes => {
                // The tree is full: estimate by a rollout without storing the node.
                step.reward + model.discount() * self.rollout(model, step.next_state, mem, depth + 1, rng)
            }
            None => {
                let child = self.new_vnode(na);
                let k = self.edges.len() as u32;
                self.edges.push(Edge { obs: step.obs, child, next: self.qnodes[qi].first_edge });
                self.qnodes[qi].first_edge = k;
                self.vnodes[child as usize].visits = 1;
                step.reward + model.discount() * self.rollout(model, step.next_state, mem, depth + 1, rng)
            }
        };
        self.vnodes[v as usize].visits += 1;
        let q = &mut self.qnodes[qi];
        q.visits += 1;
        q.value += (ret - q.value) / q.visits as f64;
        ret
    }
}

impl<M: Generative, P: Rollout<M>> Planner<M> for Pomcp<M, P> {
    type Belief = ParticleBelief<M::State>;
    type Stats = SearchStats;

    fn plan<R: Rng + ?Sized>(
        &mut self,
        model: &M,
        belief: &Self::Belief,
        rng: &mut R,
    ) -> Result<Decision<SearchStats>> {
        let t0 = Instant::now();
        let na = model.n_actions();
        self.max_depth_seen = 0;
        if self.root == NO_NODE || !self.params.reuse_tree {
            self.reset();
            self.root = self.new_vnode(na);
        } else if self.root != 0 && self.vnodes.len() > self.params.max_nodes / 2 {
            self.compact(na);
        }
        let root = self.root;
        self.rollout.prepare(model, belief);
        let mut sims = 0;
        while sims < self.params.simulations {
            // Checking the clock every 64 simulations keeps it off the profile.
            if sims % 64 == 0 && self.params.time_per_step.is_some_and(|t| t0.elapsed() >= t) {
                break;
            }
            let s = belief.sample(rng).clone();
            let mut mem = self.rollout.begin(model, belief, rng);
            self.simulate(model, s, &mut mem, root, 0, rng);
            sims += 1;
        }
        let first = self.vnodes[root as usize].first_q as usize;
        let root_stats: Vec<(u32, f64)> =
            (0..na).map(|a| (self.qnodes[first + a].visits, self.qnodes[first + a].value)).collect();
        let action = match self.params.choice {
            Choice::BestValue => {
                let mut best = (0usize, f64::NEG_INFINITY);
                for (a, &(n, v)) in root_stats.iter().enumerate() {
                    if n > 0 && v > best.1 {
                        best = (a, v);
                    }
                }
                best.0
            }
            Choice::MostVisited => {
                let mut best = (0usize, 0u32, f64::NEG_INFINITY);
                for (a, &(n, v)) in root_stats.iter().enumerate() {
                    if n > best.1 || (n == best.1 && v > best.2) {
                        best = (a, n, v);
                    }
                }
                best.0
            }
        };
        Ok(Decision {
            action,
            stats: SearchStats {
                simulations: sims,
                time_s: t0.elapsed().as_secs_f64(),
                tree_nodes: self.vnodes.len(),
                max_tree_depth: self.max_depth_seen,
                root: root_stats,
            },
        })
    }
}

/// How a [`PomcpAgent`] keeps the particles it plans from, episode after episode.
///
/// Required: all three methods. [`ParticleTracker`] (POMCP's own rejection filter, generative models) and
/// [`ExactTracker`] (the exact Bayes filter of an explicit model, sampled into particles) implement it.
pub trait BeliefTracker<M: Generative> {
    /// Starts an episode from the model's initial belief.
    fn reset<R: Rng + ?Sized>(&mut self, model: &M, rng: &mut R) -> Result<()>;
    /// The particles to plan from (after [`reset`](Self::reset)).
    fn particles(&self) -> Option<&ParticleBelief<M::State>>;
    /// Takes in the real action and observation.
    fn update<R: Rng + ?Sized>(&mut self, model: &M, a: usize, o: &M::Obs, rng: &mut R) -> Result<()>;
}

/// POMCP's belief: particles filtered by rejection through the generative model ([`ParticleUpdater`]).
/// Needs nothing but [`Generative`]; over a long episode its particles lose variety (each update
/// resamples the previous set), which can leave states the history allows without a particle.
#[derive(Clone, Debug)]
pub struct ParticleTracker<S> {
    updater: ParticleUpdater,
    belief: Option<ParticleBelief<S>>,
}

impl<S> ParticleTracker<S> {
    /// A tracker filtering with `updater` (checked).
    pub fn new(updater: ParticleUpdater) -> Result<Self> {
        updater.check()?;
        Ok(ParticleTracker { updater, belief: None })
    }
}

impl<M: Generative> BeliefTracker<M> for ParticleTracker<M::State> {
    fn reset<R: Rng + ?Sized>(&mut self, model: &M, rng: &mut R) -> Result<()> {
        self.belief = Some(ParticleBelief::from_initial(model, self.updater.n_particles, rng)?);
        Ok(())
    }
    fn particles(&self) -> Option<&ParticleBelief<M::State>> {
        self.belief.as_ref()
    }
    fn update<R: Rng + ?Sized>(&mut self, model: &M, a: usize, o: &M::Obs, rng: &mut R) -> Result<()> {
        let Some(b) = self.belief.as_ref() else {
            return Err(Error::param("belief", "the tracker was not reset"));
        };
        self.belief = Some(self.updater.update(model, b, a, o, rng)?);
        Ok(())
    }
}

/// A particle filter that weights each propagated particle by the observation's probability and
/// resamples ([`ObservationModel`](crate::generative::ObservationModel)); for models whose observations
/// are too many for [`ParticleTracker`]'s rejection (DESPOT's filter does the same).
#[derive(Clone, Debug)]
pub struct WeightedTracker<S> {
    n_particles: usize,
    belief: Option<ParticleBelief<S>>,
}

impl<S> WeightedTracker<S> {
    /// A tracker of `n_particles` (at least 1).
    pub fn new(n_particles: usize) -> Result<Self> {
        if n_particles == 0 {
            return Err(Error::param("n_particles", "must be at least 1"));
        }
        Ok(WeightedTracker { n_particles, belief: None })
    }
}

impl<M: crate::generative::ObservationModel> BeliefTracker<M> for WeightedTracker<M::State> {
    fn reset<R: Rng + ?Sized>(&mut self, model: &M, rng: &mut R) -> Result<()> {
        self.belief = Some(ParticleBelief::from_initial(model, self.n_particles, rng)?);
        Ok(())
    }
    fn particles(&self) -> Option<&ParticleBelief<M::State>> {
        self.belief.as_ref()
    }
    fn update<R: Rng + ?Sized>(&mut self, model: &M, a: usize, o: &M::Obs, rng: &mut R) -> Result<()> {
        let Some(b) = self.belief.as_ref() else {
            return Err(Error::param("belief", "the tracker was not reset"));
        };
        let mut next = Vec::with_capacity(b.len());
        let mut weights = Vec::with_capacity(b.len());
        for s in b.particles() {
            let t = model.step(s, a, rng).next_state;
            weights.push(model.observation_probability(&t, a, o));
            next.push(t);
        }
        let total: f64 = weights.iter().sum();
        if total.is_nan() || total <= 0.0 {
            return Err(Error::ParticleDepletion {
                action: a,
                observation: format!("{o:?}"),
                attempts: b.len(),
            });
        }
        // Systematic resampling: one uniform draw, n evenly spaced pointers.
        let n = self.n_particles;
        let step = total / n as f64;
        let mut u = rand::RngExt::random::<f64>(rng) * step;
        let (mut k, mut cum) = (0, weights[0]);
        let mut out = Vec::with_capacity(n);
        for _ in 0..n {
            while cum < u && k + 1 < next.len() {
                k += 1;
                cum += weights[k];
            }
            out.push(next[k].clone());
            u += step;
        }
        self.belief = Some(ParticleBelief::new(out)?);
        Ok(())
    }
}

/// The exact Bayes filter of an explicit model ([`DiscreteUpdater`](crate::DiscreteUpdater)), from which
/// `n_particles` are drawn afresh after every step: no state the history allows is ever lost. The
/// planner still sees particles and the generative model only.
#[derive(Clone, Debug)]
pub struct ExactTracker {
    n_particles: usize,
    belief: Option<crate::Belief>,
    particles: Option<ParticleBelief<usize>>,
}

impl ExactTracker {
    /// A tracker drawing `n_particles` from the exact belief at each step.
    pub fn new(n_particles: usize) -> Result<Self> {
        if n_particles == 0 {
            return Err(Error::param("n_particles", "must be at least 1"));
        }
        Ok(ExactTracker { n_particles, belief: None, particles: None })
    }

    fn draw<R: Rng + ?Sized>(&mut self, rng: &mut R) -> Result<()> {
        if let Some(b) = &self.belief {
            self.particles =
                Some(ParticleBelief::new((0..self.n_particles).map(|_| b.sample(rng)).collect())?);
        }
        Ok(())
    }
}

impl BeliefTracker<Pomdp> for ExactTracker {
    fn reset<R: Rng + ?Sized>(&mut self, model: &Pomdp, rng: &mut R) -> Result<()> {
        self.belief = Some(model.initial_belief().clone());
        self.draw(rng)
    }
    fn particles(&self) -> Option<&ParticleBelief<usize>> {
        self.particles.as_ref()
    }
    fn update<R: Rng + ?Sized>(&mut self, model: &Pomdp, a: usize, o: &usize, rng: &mut R) -> Result<()> {
        use crate::belief::Updater;
        let Some(b) = self.belief.as_ref() else {
            return Err(Error::param("belief", "the tracker was not reset"));
        };
        self.belief = Some(crate::DiscreteUpdater::new(model).update(b, a, *o)?);
        self.draw(rng)
    }
}

/// POMCP acting in a model: plans from the particles of its [`BeliefTracker`] (POMCP's rejection filter
/// by default), then gives the tracker the real action and observation.
#[derive(Clone)]
pub struct PomcpAgent<M: Generative, P, T = ParticleTracker<<M as Generative>::State>> {
    planner: Pomcp<M, P>,
    tracker: T,
    /// Statistics of every decision of the current episode.
    pub decisions: Vec<SearchStats>,
}

impl<M: Generative, P: Rollout<M>> PomcpAgent<M, P> {
    /// An agent planning with `planner` and filtering with POMCP's rejection `updater`.
    pub fn new(planner: Pomcp<M, P>, updater: ParticleUpdater) -> Result<Self> {
        Ok(PomcpAgent { planner, tracker: ParticleTracker::new(updater)?, decisions: Vec::new() })
    }
}

impl<M: Generative, P: Rollout<M>, T: BeliefTracker<M>> PomcpAgent<M, P, T> {
    /// An agent planning with `planner` from the particles of `tracker`.
    pub fn with_tracker(planner: Pomcp<M, P>, tracker: T) -> Self {
        PomcpAgent { planner, tracker, decisions: Vec::new() }
    }
}

impl<M: Generative, P: Rollout<M>, T: BeliefTracker<M>> Agent<M> for PomcpAgent<M, P, T> {
    fn reset<R: Rng + ?Sized>(&mut self, model: &M, rng: &mut R) -> Result<()> {
        self.tracker.reset(model, rng)?;
        self.decisions.clear();
        self.planner.reset();
        Ok(())
    }

    fn act<R: Rng + ?Sized>(&mut self, model: &M, rng: &mut R) -> Result<usize> {
        if self.tracker.particles().is_none() {
            self.reset(model, rng)?;
        }
        let Some(b) = self.tracker.particles() else {
            return Err(Error::param("belief", "the agent was not reset"));
        };
        let d = self.planner.plan(model, b, rng)?;
        self.decisions.push(d.stats);
        Ok(d.action)
    }

    fn observe<R: Rng + ?Sized>(&mut self, model: &M, a: usize, o: &M::Obs, rng: &mut R) -> Result<()> {
        self.tracker.update(model, a, o, rng)?;
        self.planner.advance(a, o);
        Ok(())
    }
}
