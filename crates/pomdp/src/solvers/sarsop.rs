//! A point-based solver of the SARSOP class (Kurniawati, Hsu & Lee, RSS 2008), with both bounds.
//!
//! This file is long (about 1k lines) because the belief tree, both bounds and the trial and backup loop
//! share private state (the belief arena's slots and each belief's incremental bound caches) that no
//! other module should reach; the tests of its parts are at the end.
//!
//! - **Lower bound**: a set of alpha vectors, started from the blind policies, improved by point-based
//!   backups at sampled beliefs, and pruned to the vectors that are best at some belief of the part of the
//!   belief tree that an optimal policy can reach (SARSOP's "optimally reachable" region).
//! - **Upper bound**: the fast informed bound (one vector per action) and a sawtooth interpolation over
//!   belief/value points, improved by backups at the same beliefs.
//! - **Sampling**: trials from the initial belief follow the action with the best upper bound and the
//!   observation with the largest weighted gap, and stop at a belief whose bounds already meet the targets
//!   that would close the gap at the root (SARSOP's selective deep sampling, with the lower/upper targets
//!   propagated down the path). Every belief of a trial is then backed up, leaf first.
//!
//! Beliefs reached twice are merged (a belief DAG), so repeated beliefs share their bounds.

use std::collections::HashMap;
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};

use crate::belief::{Branch, Propagator, dot_sparse};
use crate::error::{Error, Result};
use crate::model::Pomdp;
use crate::policy::{AlphaVector, AlphaVectorPolicy};
use crate::solvers::bounds::{BoundParams, blind_lower_bound, fast_informed_bound, mdp_value_iteration};
use crate::solvers::{Solved, Solver};

/// Parameters of [`Sarsop`].
#[derive(Clone, Debug, PartialEq)]
pub struct SarsopParams {
    /// Stop when the gap between the bounds at the initial belief is at most this.
    pub precision: f64,
    /// Stop after this much wall time (the bounds stay valid).
    pub timeout: Option<Duration>,
    /// Stop after this many trials.
    pub max_trials: Option<usize>,
    /// Time between progress reports.
    pub progress_interval: Duration,
    /// Prune the lower bound when its vectors have grown by this factor since the last pruning.
    pub prune_growth: f64,
    /// Stopping rule of the initial bounds (MDP, FIB, blind).
    pub init: BoundParams,
    /// Deepest belief a trial may reach.
    pub max_depth: usize,
    /// Each trial aims to shrink the gap at the initial belief by this factor (SARSOP's trial improvement
    /// factor): its target width is `max(precision / 2, factor * gap)`, so early trials stay shallow.
    pub trial_improvement: f64,
    /// Once the gap reaches `precision`, keep refining until it is at most `margin * precision`, for at
    /// most as long again as reaching the precision took (or until the timeout). 1 stops at once.
    pub margin: f64,
    /// Probabilities below this are dropped from the beliefs of the tree (and the rest renormalised): long
    /// horizons spread beliefs over states of negligible mass (75% of mit's entries are below 1e-12). The
    /// upper bound stays valid: each edge carries the slack that the dropped mass can account for. 0 keeps
    /// every entry.
    pub belief_floor: f64,
}

impl Default for SarsopParams {
    fn default() -> Self {
        SarsopParams {
            precision: 1e-3,
            timeout: None,
            max_trials: None,
            progress_interval: Duration::from_secs(1),
            prune_growth: 1.1,
            init: BoundParams { tolerance: 1e-9, max_iterations: 100_000, time_limit: None },
            max_depth: 20_000,
            trial_improvement: 0.5,
            margin: 0.5,
            belief_floor: 1e-12,
        }
    }
}

impl SarsopParams {
    /// Validates, naming the bad field.
    pub fn check(&self) -> Result<()> {
        if !(self.precision > 0.0 && self.precision.is_finite()) {
            return Err(Error::param("precision", format!("{} is not a positive number", self.precision)));
        }
        if self.prune_growth.is_nan() || self.prune_growth <= 1.0 {
            return Err(Error::param("prune_growth", "must be above 1"));
        }
        if !(self.belief_floor >= 0.0 && self.belief_floor <= 1e-6) {
            return Err(Error::param("belief_floor", "must be in [0, 1e-6]"));
        }
        if !(self.margin > 0.0 && self.margin <= 1.0) {
            return Err(Error::param("margin", "must be in (0, 1]"));
        }
        if !(self.trial_improvement > 0.0 && self.trial_improvement < 1.0) {
            return Err(Error::param("trial_improvement", "must be in (0, 1)"));
        }
        if self.max_depth == 0 {
            return Err(Error::param("max_depth", "must be at least 1"));
        }
        self.init.check()
    }
}

/// Why the solver stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// The gap at the initial belief reached the precision.
    Precision,
    /// The timeout passed.
    Timeout,
    /// The trial limit was reached.
    TrialLimit,
}

/// A progress report (also the rows of [`SarsopInfo::history`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Progress {
    /// Seconds since the solver started (initial bounds included).
    pub time_s: f64,
    /// Trials run.
    pub trials: usize,
    /// Backups done.
    pub backups: usize,
    /// Lower bound at the initial belief.
    pub lower_bound: f64,
    /// Upper bound at the initial belief.
    pub upper_bound: f64,
    /// `upper_bound - lower_bound`.
    pub gap: f64,
    /// Alpha vectors in the lower bound.
    pub alpha_vectors: usize,
    /// Belief/value points in the upper bound.
    pub upper_points: usize,
    /// Beliefs in the tree.
    pub beliefs: usize,
}

/// Diagnostics of a [`Sarsop`] run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SarsopInfo {
    /// The final report.
    pub last: Progress,
    /// Why it stopped.
    pub stop: StopReason,
    /// Seconds spent on the initial bounds.
    pub init_time_s: f64,
    /// One report per progress interval.
    pub history: Vec<Progress>,
    /// Where the solver's memory went at the end.
    pub memory: MemoryUse,
}

/// Bytes held by the solver's main structures (capacity, not just length).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct MemoryUse {
    /// Belief nodes and their edges.
    pub tree: usize,
    /// The beliefs' states and probabilities.
    pub beliefs: usize,
    /// Lower-bound alpha vectors.
    pub alpha_vectors: usize,
    /// Upper-bound points.
    pub upper_points: usize,
    /// The belief cache.
    pub cache: usize,
}

/// The point-based solver. See the [module docs](self).
#[derive(Clone, Debug, Default)]
pub struct Sarsop {
    /// Its parameters.
    pub params: SarsopParams,
}

impl Sarsop {
    /// A solver with these parameters.
    pub fn new(params: SarsopParams) -> Self {
        Sarsop { params }
    }

    /// Solves `model`, calling `progress` about every [`SarsopParams::progress_interval`].
    pub fn solve_with_progress(
        &self,
        model: &Pomdp,
        progress: &mut dyn FnMut(&Progress),
    ) -> Result<Solved<AlphaVectorPolicy, SarsopInfo>> {
        self.params.check()?;
        let start = Instant::now();
        let mut state = State::new(model, &self.params, start)?;
        let init_time_s = start.elapsed().as_secs_f64();
        let stop = state.run(progress);
        let last = state.report();
        progress(&last);
        state.history.push(last);
        let memory = state.memory_use();
        let mut policy =
            AlphaVectorPolicy::new(model.n_states(), model.n_actions(), state.alphas.take_vectors())?;
        policy.model = None;
        Ok(Solved { policy, info: SarsopInfo { last, stop, init_time_s, history: state.history, memory } })
    }
}

impl Solver for Sarsop {
    type Policy = AlphaVectorPolicy;
    type Info = SarsopInfo;
    fn solve(&self, model: &Pomdp) -> Result<Solved<AlphaVectorPolicy, SarsopInfo>> {
        self.solve_with_progress(model, &mut |_| {})
    }
}

const NONE: u32 = u32::MAX;

/// A belief of the tree. Its states and probabilities live in the solver's flat belief arena.
struct Node {
    slot: Slot,
    /// The next node with the same belief hash (the cache's chain), or NONE.
    next_same: u32,
    lb: f64,
    /// Serial of the best alpha vector at this belief.
    lb_alpha: u32,
    /// Alpha vectors with a serial below this have been evaluated here.
    lb_seen: u32,
    ub: f64,
    /// Upper-bound points with a serial below this have been evaluated here.
    ub_seen: u32,
    /// `V_corner · b`, the sawtooth's base.
    corner: f64,
    /// Index of this belief's own upper-bound point, if any.
    point: u32,
    /// First action edge, or NONE before expansion.
    edges: u32,
}

#[derive(Clone, Copy)]
struct ActionEdge {
    reward: f64,
    q_lb: f64,
    q_ub: f64,
    first: u32,
    count: u32,
}

#[derive(Clone, Copy)]
struct ObsEdge {
    obs: u32,
    prob: f64,
    child: u32,
    /// How much the child's stored belief can understate the exact posterior's value (dropped mass and
    /// cache merging): added to the child's upper bound in this edge's backups.
    slack: f64,
}

/// The alpha vectors of the lower bound, each with a serial number that only grows. Each vector is its own
/// allocation, so pruning returns memory at once and growth never copies the whole set. (Single precision
/// was tried to halve their memory: its rounding puts a floor of about `ulp(V) / (1 - γ)` under the gap,
/// which a solver asked for 1e-3 on values of 100 with γ = 0.99 would hit. Double it is.)
struct Alphas {
    values: Vec<Box<[f64]>>,
    action: Vec<u32>,
    serial: Vec<u32>,
    next_serial: u32,
}

impl Alphas {
    fn len(&self) -> usize {
        self.action.len()
    }
    fn push(&mut self, action: usize, values: &[f64]) -> u32 {
        self.values.push(values.into());
        self.action.push(action as u32);
        let s = self.next_serial;
        self.serial.push(s);
        self.next_serial += 1;
        s
    }
    fn get(&self, k: usize) -> &[f64] {
        &self.values[k]
    }
    fn index_of(&self, serial: u32) -> Option<usize> {
        self.serial.binary_search(&serial).ok()
    }
    fn first_from(&self, serial: u32) -> usize {
        self.serial.partition_point(|&s| s < serial)
    }
    fn retain(&mut self, keep: impl Fn(u32) -> bool) {
        let kept: Vec<bool> = self.serial.iter().map(|&s| keep(s)).collect();
        let mut k = 0;
        self.values.retain(|_| {
            k += 1;
            kept[k - 1]
        });
        let mut k = 0;
        self.action.retain(|_| {
            k += 1;
            kept[k - 1]
        });
        let mut k = 0;
        self.serial.retain(|_| {
            k += 1;
            kept[k - 1]
        });
    }
    fn bytes(&self) -> usize {
        self.values.iter().map(|v| v.len() * 8).sum::<usize>() + self.action.capacity() * 8
    }
    /// The vectors, moved out (not copied: a copy of a large model's vectors at the end of a solve was
    /// its peak memory, and seconds past its time limit).
    fn take_vectors(&mut self) -> Vec<AlphaVector> {
        let values = std::mem::take(&mut self.values);
        let actions = std::mem::take(&mut self.action);
        self.serial.clear();
        values
            .into_iter()
            .zip(actions)
            .map(|(v, a)| AlphaVector { action: a as usize, values: v.into_vec() })
            .collect()
    }
}

/// The beliefs of the tree, back to back in chunks of fixed size (a belief never spans two), so that growth
/// never reallocates and copies everything already stored.
struct BeliefArena {
    idx: Vec<Vec<u32>>,
    val: Vec<Vec<f64>>,
}

/// Where a belief lives in the arena.
#[derive(Clone, Copy)]
struct Slot {
    chunk: u32,
    offset: u32,
    len: u32,
}

const CHUNK: usize = 1 << 20;

impl BeliefArena {
    fn push(&mut self, idx: &[u32], val: &[f64]) -> Slot {
        let need = idx.len();
        let fits = self.idx.last().is_some_and(|c| c.capacity() - c.len() >= need);
        if !fits {
            let cap = CHUNK.max(need);
            self.idx.push(Vec::with_capacity(cap));
            self.val.push(Vec::with_capacity(cap));
        }
        let chunk = self.idx.len() - 1;
        let offset = self.idx[chunk].len();
        self.idx[chunk].extend_from_slice(idx);
        self.val[chunk].extend_from_slice(val);
        Slot { chunk: chunk as u32, offset: offset as u32, len: need as u32 }
    }
    #[inline]
    fn get(&self, s: Slot) -> (&[u32], &[f64]) {
        let (c, a, b) = (s.chunk as usize, s.offset as usize, s.offset as usize + s.len as usize);
        (&self.idx[c][a..b], &self.val[c][a..b])
    }
    fn bytes(&self) -> usize {
        self.idx.iter().map(|c| c.capacity() * 4).sum::<usize>()
            + self.val.iter().map(|c| c.capacity() * 8).sum::<usize>()
    }
}

/// Drops the entries below `floor` and renormalises; returns the mass dropped.
/// The largest entry is always kept, so the belief never becomes empty.
fn drop_below(idx: &mut Vec<u32>, val: &mut Vec<f64>, floor: f64) -> f64 {
    let largest = val.iter().copied().fold(0.0, f64::max);
    let floor = floor.min(largest);
    if floor <= 0.0 || !val.iter().any(|&p| p < floor) {
        return 0.0;
    }
    let mut dropped = 0.0;
    let mut w = 0;
    for r in 0..val.len() {
        if val[r] < floor {
            dropped += val[r];
        } else {
            idx[w] = idx[r];
            val[w] = val[r];
            w += 1;
        }
    }
    idx.truncate(w);
    val.truncate(w);
    let kept = 1.0 - dropped;
    if kept > 0.0 {
        for p in val.iter_mut() {
            *p /= kept;
        }
    }
    dropped
}

/// Upper-bound points: the belief of a tree node and a value, with `V_corner · b` cached. Each point's
/// support and the inverse of its probabilities are kept in flat arrays for the sawtooth's inner loop.
struct Points {
    start: Vec<u32>,
    support: Vec<u32>,
    inv: Vec<f64>,
    value: Vec<f64>,
    corner: Vec<f64>,
    alive: Vec<bool>,
    serial: Vec<u32>,
    next_serial: u32,
    n_alive: usize,
}

impl Points {
    fn len(&self) -> usize {
        self.value.len()
    }
    fn first_from(&self, serial: u32) -> usize {
        self.serial.partition_point(|&s| s < serial)
    }
}

struct State<'m> {
    model: &'m Pomdp,
    params: &'m SarsopParams,
    start: Instant,
    gamma: f64,
    /// FIB vectors, state-major `[s * na + a]`.
    fib: Vec<f64>,
    /// Blind-policy vectors, state-major: the cheap lower bound of beliefs not yet evaluated.
    blind: Vec<f64>,
    /// Sawtooth corner values `V(s) = max_a FIB(s,a)`.
    corner: Vec<f64>,
    /// An upper bound of `max V* - min V*` over beliefs (FIB's largest value minus `R_min / (1 - γ)`).
    value_span: f64,
    nodes: Vec<Node>,
    /// The beliefs of all nodes.
    beliefs: BeliefArena,
    actions: Vec<ActionEdge>,
    obs_edges: Vec<ObsEdge>,
    /// Belief hash -> first node with that hash (the rest chain through `Node::next_same`).
    cache: HashMap<u64, u32>,
    alphas: Alphas,
    points: Points,
    prop: Propagator,
    branches: Vec<Branch>,
    dense: Vec<f64>,
    trials: usize,
    backups: usize,
    last_prune: usize,
    history: Vec<Progress>,
    scratch_alpha: Vec<f64>,
    scratch_g: Vec<f64>,
    obs_alpha: Vec<u32>,
    visit_mark: Vec<u32>,
    visit_epoch: u32,
}

fn belief_hash(idx: &[u32], val: &[f64]) -> u64 {
    // FNV-1a over the support and the probabilities rounded to 1e-9.
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut mix = |x: u64| {
        h ^= x;
        h = h.wrapping_mul(0x0100_0000_01b3);
    };
    for (&i, &v) in idx.iter().zip(val) {
        mix(i as u64);
        mix((v * 1e9).round() as i64 as u64);
    }
    h
}

/// The L1 distance of two beliefs on the same support when every entry is within 1e-12, else `None`.
fn same_belief(a_idx: &[u32], a_val: &[f64], b_idx: &[u32], b_val: &[f64]) -> Option<f64> {
    if a_idx != b_idx {
        return None;
    }
    let mut l1 = 0.0;
    for (x, y) in a_val.iter().zip(b_val) {
        let d = (x - y).abs();
        if d > 1e-12 {
            return None;
        }
        l1 += d;
    }
    Some(l1)
}

impl<'m> State<'m> {
    fn new(model: &'m Pomdp, params: &'m SarsopParams, start: Instant) -> Result<Self> {
        let (ns, na) = (model.n_states(), model.n_actions());
        let mut init = params.init;
        if let Some(t) = params.timeout {
            // Leave most of the time to the main loop.
            init.time_limit = Some(init.time_limit.map_or(t / 4, |x| x.min(t / 4)));
        }
        let mdp = mdp_value_iteration(model, &init)?;
        let fib = fast_informed_bound(model, &mdp, &init)?;
        let blind = blind_lower_bound(model, &init)?;
        let mut fib_sm = vec![0.0; ns * na];
        let mut corner = vec![f64::NEG_INFINITY; ns];
        for a in 0..na {
            for s in 0..ns {
                let q = fib.q[a * ns + s];
                fib_sm[s * na + a] = q;
                corner[s] = corner[s].max(q);
            }
        }
        let mut alphas =
            Alphas { values: Vec::new(), action: Vec::new(), serial: Vec::new(), next_serial: 0 };
        let mut blind_sm = vec![0.0; ns * na];
        for v in &blind {
            alphas.push(v.action, &v.values);
            for s in 0..ns {
                blind_sm[s * na + v.action] = v.values[s];
            }
        }
        let mut st = State {
            model,
            params,
            start,
            gamma: model.discount(),
            fib: fib_sm,
            blind: blind_sm,
            value_span: corner.iter().copied().fold(f64::NEG_INFINITY, f64::max)
                - model.reward_range().0 / (1.0 - model.discount()),
            corner,
            nodes: Vec::new(),
            beliefs: BeliefArena { idx: Vec::new(), val: Vec::new() },
            actions: Vec::new(),
            obs_edges: Vec::new(),
            cache: HashMap::new(),
            last_prune: alphas.len(),
            alphas,
            points: Points {
                start: vec![0],
                support: Vec::new(),
                inv: Vec::new(),
                value: Vec::new(),
                corner: Vec::new(),
                alive: Vec::new(),
                serial: Vec::new(),
                next_serial: 0,
                n_alive: 0,
            },
            prop: Propagator::new(model),
            branches: Vec::new(),
            dense: vec![0.0; ns],
            trials: 0,
            backups: 0,
            history: Vec::new(),
            scratch_alpha: vec![0.0; ns],
            scratch_g: vec![0.0; ns],
            obs_alpha: vec![0; model.n_observations()],
            visit_mark: Vec::new(),
            visit_epoch: 0,
        };
        let b0 = model.initial_belief().clone();
        let (idx, val) = b0.into_parts();
        let (root, _) = st.node_for(idx, val);
        st.refresh(root);
        Ok(st)
    }

    fn memory_use(&self) -> MemoryUse {
        use std::mem::size_of;
        MemoryUse {
            tree: self.nodes.capacity() * size_of::<Node>()
                + self.actions.capacity() * size_of::<ActionEdge>()
                + self.obs_edges.capacity() * size_of::<ObsEdge>(),
            beliefs: self.beliefs.bytes(),
            alpha_vectors: self.alphas.bytes(),
            // Per point: start (4), value, corner (8 each), alive (1), serial (4).
            upper_points: self.points.support.capacity() * 4
                + self.points.inv.capacity() * 8
                + self.points.value.capacity() * (4 + 8 + 8 + 1 + 4),
            cache: self.cache.capacity() * 16,
        }
    }

    fn elapsed(&self) -> f64 {
        self.start.elapsed().as_secs_f64()
    }

    fn report(&self) -> Progress {
        let root = &self.nodes[0];
        Progress {
            time_s: self.elapsed(),
            trials: self.trials,
            backups: self.backups,
            lower_bound: root.lb,
            upper_bound: root.ub,
            gap: root.ub - root.lb,
            alpha_vectors: self.alphas.len(),
            upper_points: self.points.n_alive,
            beliefs: self.nodes.len(),
        }
    }

    fn timed_out(&self) -> bool {
        self.params.timeout.is_some_and(|t| self.start.elapsed() >= t)
    }

    fn run(&mut self, progress: &mut dyn FnMut(&Progress)) -> StopReason {
        let mut next_report = self.params.progress_interval.as_secs_f64();
        let first = self.report();
        progress(&first);
        self.history.push(first);
        // When the gap first reaches the precision: the time, to bound the margin phase below.
        let mut reached: Option<f64> = None;
        loop {
            self.refresh(0);
            let root = &self.nodes[0];
            let gap = root.ub - root.lb;
            if gap <= self.params.precision {
                // Keep a margin: refine on to `margin * precision`, for at most as long again as it took.
                let t = self.elapsed();
                let t_reached = *reached.get_or_insert(t);
                if gap <= self.params.margin * self.params.precision || t >= 2.0 * t_reached {
                    return StopReason::Precision;
                }
            }
            if self.timed_out() {
                return StopReason::Timeout;
            }
            if self.params.max_trials.is_some_and(|m| self.trials >= m) {
                return StopReason::TrialLimit;
            }
            self.trial();
            self.trials += 1;
            if self.alphas.len() as f64 > self.last_prune as f64 * self.params.prune_growth + 8.0
                && !self.timed_out()
            {
                self.prune();
            }
            if self.elapsed() >= next_report {
                let r = self.report();
                progress(&r);
                self.history.push(r);
                next_report = self.elapsed() + self.params.progress_interval.as_secs_f64();
            }
        }
    }

    /// A node's belief: states and probabilities.
    #[inline]
    fn belief(&self, id: u32) -> (&[u32], &[f64]) {
        self.beliefs.get(self.nodes[id as usize].slot)
    }

    /// Finds or creates the node of a belief; also returns the L1 distance between the belief given and the
    /// node's (0 for a new node).
    fn node_for(&mut self, idx: Vec<u32>, val: Vec<f64>) -> (u32, f64) {
        let h = belief_hash(&idx, &val);
        let head = self.cache.get(&h).copied().unwrap_or(NONE);
        let mut id = head;
        while id != NONE {
            let (bi, bv) = self.belief(id);
            if let Some(l1) = same_belief(bi, bv, &idx, &val) {
                return (id, l1);
            }
            id = self.nodes[id as usize].next_same;
        }
        let na = self.model.n_actions();
        // Cheap bounds until the belief is first evaluated in full (`refresh`): the FIB bound
        // max_a Σ_s b(s) Q(s,a) with the corner interpolation above, the blind policies below.
        let (mut fib_acc, mut blind_acc) = (vec![0.0; na], vec![0.0; na]);
        for (&s, &p) in idx.iter().zip(&val) {
            let s = s as usize;
            for a in 0..na {
                fib_acc[a] += p * self.fib[s * na + a];
                blind_acc[a] += p * self.blind[s * na + a];
            }
        }
        let fib_best = fib_acc.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let blind_best = blind_acc.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let corner = dot_sparse(&idx, &val, &self.corner);
        let id = self.nodes.len() as u32;
        let slot = self.beliefs.push(&idx, &val);
        self.nodes.push(Node {
            slot,
            next_same: head,
            lb: blind_best,
            lb_alpha: NONE,
            lb_seen: 0,
            ub: fib_best.min(corner),
            ub_seen: 0,
            corner,
            point: NONE,
            edges: NONE,
        });
        self.cache.insert(h, id);
        (id, 0.0)
    }

    /// Brings a node's bounds up to date with the vectors and points added since it was last evaluated.
    fn refresh(&mut self, id: u32) {
        let node = &self.nodes[id as usize];
        let (idx, val) = self.beliefs.get(node.slot);
        // Lower bound: the new alpha vectors, or all of them when the best one was pruned.
        // A node never evaluated (no vector yet) or whose vector was pruned is evaluated against all vectors.
        let (mut lb, mut lb_alpha, from) =
            if node.lb_alpha == NONE || self.alphas.index_of(node.lb_alpha).is_none() {
                (f64::NEG_INFINITY, NONE, 0)
            } else {
                (node.lb, node.lb_alpha, self.alphas.first_from(node.lb_seen))
            };
        for k in from..self.alphas.len() {
            let v = dot_sparse(idx, val, self.alphas.get(k));
            if v > lb {
                lb = v;
                lb_alpha = self.alphas.serial[k];
            }
        }
        // Upper bound: the sawtooth over the new points.
        let mut ub = node.ub;
        let from = self.points.first_from(node.ub_seen);
        if from < self.points.len() {
            for (&s, &p) in idx.iter().zip(val) {
                self.dense[s as usize] = p;
            }
            let pts = &self.points;
            for k in from..pts.len() {
                // The point's sawtooth value is corner + ratio * drop, with drop < 0 and ratio the smallest
                // b(s) / b_k(s); it beats `ub` only while ratio stays above `need`, so stop scanning below it.
                let drop = pts.value[k] - pts.corner[k];
                if !pts.alive[k] || drop >= 0.0 {
                    continue;
                }
                let need = (ub - node.corner) / drop;
                let (a, b) = (pts.start[k] as usize, pts.start[k + 1] as usize);
                let mut ratio = f64::INFINITY;
                for (&s, &inv) in pts.support[a..b].iter().zip(&pts.inv[a..b]) {
                    ratio = ratio.min(self.dense[s as usize] * inv);
                    if ratio <= need {
                        break;
                    }
                }
                if ratio > need {
                    ub = node.corner + ratio * drop;
                }
            }
            for &s in idx {
                self.dense[s as usize] = 0.0;
            }
        }
        let node = &mut self.nodes[id as usize];
        node.lb = lb;
        node.lb_alpha = lb_alpha;
        node.lb_seen = self.alphas.next_serial;
        node.ub = ub.max(lb);
        node.ub_seen = self.points.next_serial;
    }

    fn expand(&mut self, id: u32) {
        if self.nodes[id as usize].edges != NONE {
            return;
        }
        let na = self.model.n_actions();
        let first_action = self.actions.len() as u32;
        let mut branches = std::mem::take(&mut self.branches);
        for a in 0..na {
            let (bi, bv) = self.beliefs.get(self.nodes[id as usize].slot);
            let reward = self.prop.branches_raw(self.model, bi, bv, a, &mut branches);
            let first = self.obs_edges.len() as u32;
            let count = branches.len() as u32;
            for br in branches.drain(..) {
                let (mut idx, mut val) = br.belief.into_parts();
                let dropped = drop_below(&mut idx, &mut val, self.params.belief_floor);
                let (child, merged) = self.node_for(idx, val);
                // V* is convex with values in [v_min, v_max]: |V*(b) - V*(b')| <= span / 2 * |b - b'|_1, and
                // |exact - stored|_1 <= 2 * dropped + merged.
                let slack = self.value_span * (dropped + merged / 2.0);
                self.obs_edges.push(ObsEdge { obs: br.obs as u32, prob: br.prob, child, slack });
            }
            self.actions.push(ActionEdge {
                reward,
                q_lb: f64::NEG_INFINITY,
                q_ub: f64::INFINITY,
                first,
                count,
            });
        }
        self.branches = branches;
        self.nodes[id as usize].edges = first_action;
    }

    /// Recomputes the action values of an expanded node. Children of an action are brought up to date only
    /// while the action can still be optimal: its upper value (from the children's bounds, which only fall)
    /// is at least the node's lower bound. A dominated action keeps valid, cheaper values.
    fn update_q(&mut self, id: u32) {
        let na = self.model.n_actions();
        let first = self.nodes[id as usize].edges as usize;
        let lb = self.nodes[id as usize].lb;
        let mut any = false;
        for a in 0..na {
            let live = self.action_values(self.actions[first + a]).1 >= lb;
            any |= live;
            self.set_action_values(first + a, live);
        }
        if !any {
            // Only rounding can make every action look dominated; evaluate them all.
            for a in 0..na {
                self.set_action_values(first + a, true);
            }
        }
    }

    /// `(Q_lower, Q_upper)` of an action from its children's current bounds.
    fn action_values(&self, e: ActionEdge) -> (f64, f64) {
        let (mut ql, mut qu) = (0.0, 0.0);
        for k in e.first..e.first + e.count {
            let oe = self.obs_edges[k as usize];
            let c = &self.nodes[oe.child as usize];
            ql += oe.prob * c.lb;
            qu += oe.prob * (c.ub + oe.slack);
        }
        (e.reward + self.gamma * ql, e.reward + self.gamma * qu)
    }

    /// Recomputes an action's values, first bringing its children up to date when `refresh` is set.
    fn set_action_values(&mut self, edge: usize, refresh: bool) {
        let e = self.actions[edge];
        if refresh {
            for k in e.first..e.first + e.count {
                let child = self.obs_edges[k as usize].child;
                self.refresh(child);
            }
        }
        let (ql, qu) = self.action_values(e);
        let edge = &mut self.actions[edge];
        edge.q_lb = ql;
        edge.q_ub = qu;
    }

    /// The point-based backup of both bounds at a node.
    fn backup(&mut self, id: u32) {
        self.expand(id);
        self.update_q(id);
        self.backups += 1;
        let na = self.model.n_actions();
        let first = self.nodes[id as usize].edges as usize;
        let (mut best_lb, mut best_a, mut best_ub) = (f64::NEG_INFINITY, 0, f64::NEG_INFINITY);
        for a in 0..na {
            let e = &self.actions[first + a];
            if e.q_lb > best_lb {
                best_lb = e.q_lb;
                best_a = a;
            }
            best_ub = best_ub.max(e.q_ub);
        }
        self.refresh(id);
        // Upper bound: a new point if the backup improves on the interpolation.
        let node = &self.nodes[id as usize];
        if best_ub < node.ub - 1e-12 * node.ub.abs().max(1.0) {
            let old = node.point;
            if old != NONE {
                self.points.alive[old as usize] = false;
                self.points.n_alive -= 1;
            }
            let corner = node.corner;
            let k = self.points.len() as u32;
            // Largest probabilities first: they give the smallest ratios, so scans stop sooner.
            let (bi, bv) = self.belief(id);
            let mut order: Vec<(u32, f64)> = bi.iter().copied().zip(bv.iter().copied()).collect();
            order.sort_unstable_by(|x, y| y.1.total_cmp(&x.1));
            for (s, p) in order {
                self.points.support.push(s);
                self.points.inv.push(1.0 / p);
            }
            self.points.start.push(self.points.support.len() as u32);
            self.points.value.push(best_ub);
            self.points.corner.push(corner);
            self.points.alive.push(true);
            self.points.serial.push(self.points.next_serial);
            self.points.next_serial += 1;
            self.points.n_alive += 1;
            let node = &mut self.nodes[id as usize];
            node.point = k;
            node.ub = best_ub;
            node.ub_seen = self.points.next_serial;
        }
        // Lower bound: a new alpha vector if the backup improves on the current set.
        let node = &self.nodes[id as usize];
        if best_lb > node.lb + 1e-12 * node.lb.abs().max(1.0) {
            self.make_alpha(first + best_a, best_a);
            let serial = self.alphas.push(best_a, &self.scratch_alpha);
            // The stored vector's value at the belief, so that the node's bound is exactly a vector's.
            let k = self.alphas.len() - 1;
            let (bi, bv) = self.belief(id);
            let value = dot_sparse(bi, bv, self.alphas.get(k));
            let node = &mut self.nodes[id as usize];
            if value > node.lb {
                node.lb = value;
                node.lb_alpha = serial;
            }
            node.ub = node.ub.max(node.lb);
        }
    }

    /// Builds in `scratch_alpha` the alpha vector of action `a` at node `id` from its children's best vectors:
    /// `α(s) = R(s,a) + γ Σ_s' T(s'|s,a) Σ_o O(o|s',a) α_o(s')`.
    fn make_alpha(&mut self, edge: usize, a: usize) {
        let e = self.actions[edge];
        // The best vector of each observation's child; unobserved observations take the likeliest child's.
        let mut fallback = 0usize;
        let mut best_p = -1.0;
        for k in e.first..e.first + e.count {
            let oe = self.obs_edges[k as usize];
            let c = &self.nodes[oe.child as usize];
            let idx = self.alphas.index_of(c.lb_alpha).unwrap_or(0);
            if oe.prob > best_p {
                best_p = oe.prob;
                fallback = idx;
            }
        }
        self.obs_alpha.fill(fallback as u32);
        for k in e.first..e.first + e.count {
            let oe = self.obs_edges[k as usize];
            let c = &self.nodes[oe.child as usize];
            self.obs_alpha[oe.obs as usize] = self.alphas.index_of(c.lb_alpha).unwrap_or(fallback) as u32;
        }
        let ns = self.model.n_states();
        let obs = self.model.observations_of(a);
        for n in 0..ns {
            let row = obs.row(n);
            let mut acc = 0.0;
            for (&o, &p) in row.idx.iter().zip(row.val) {
                acc += p * self.alphas.values[self.obs_alpha[o as usize] as usize][n];
            }
            self.scratch_g[n] = acc;
        }
        let rewards = self.model.rewards(a);
        let t = self.model.transitions(a);
        for s in 0..ns {
            let row = t.row(s);
            let mut acc = 0.0;
            for (&n, &p) in row.idx.iter().zip(row.val) {
                acc += p * self.scratch_g[n as usize];
            }
            self.scratch_alpha[s] = rewards[s] + self.gamma * acc;
        }
    }

    /// One trial of selective deep sampling from the root, then backups along its path.
    fn trial(&mut self) {
        let mut path: Vec<u32> = Vec::new();
        let mut id = 0u32;
        self.refresh(id);
        let root_gap = self.nodes[0].ub - self.nodes[0].lb;
        // Trials aim below the precision, so the run ends with some margin rather than just at it.
        let eps = (0.5 * self.params.precision).max(self.params.trial_improvement * root_gap);
        let mut l_t = self.nodes[0].lb;
        let mut u_t = l_t + eps;
        let mut width = eps;
        for depth in 0..self.params.max_depth {
            self.refresh(id);
            let node = &self.nodes[id as usize];
            if node.ub <= u_t.max(node.lb + width) || (depth > 0 && self.timed_out()) {
                break;
            }
            self.expand(id);
            self.update_q(id);
            let na = self.model.n_actions();
            let first = self.nodes[id as usize].edges as usize;
            let mut q_lower = f64::NEG_INFINITY;
            let mut best_a = 0;
            let mut best_ub = f64::NEG_INFINITY;
            for a in 0..na {
                let e = &self.actions[first + a];
                q_lower = q_lower.max(e.q_lb);
                if e.q_ub > best_ub {
                    best_ub = e.q_ub;
                    best_a = a;
                }
            }
            let l_prime = l_t.max(q_lower);
            let u_prime = u_t.max(q_lower + width);
            let e = self.actions[first + best_a];
            // The observation of largest weighted excess uncertainty: the gap beyond what depth t+1 allows.
            let child_width = width / self.gamma;
            let mut best_o = None;
            let mut best_score = 0.0;
            for k in e.first..e.first + e.count {
                let oe = self.obs_edges[k as usize];
                let c = &self.nodes[oe.child as usize];
                let score = oe.prob * (c.ub - c.lb - child_width);
                if score > best_score {
                    best_score = score;
                    best_o = Some(k);
                }
            }
            let Some(k) = best_o else { break };
            let chosen = self.obs_edges[k as usize];
            let (mut sum_l, mut sum_u) = (0.0, 0.0);
            for j in e.first..e.first + e.count {
                if j == k {
                    continue;
                }
                let oe = self.obs_edges[j as usize];
                let c = &self.nodes[oe.child as usize];
                sum_l += oe.prob * c.lb;
                sum_u += oe.prob * c.ub;
            }
            l_t = ((l_prime - e.reward) / self.gamma - sum_l) / chosen.prob;
            u_t = ((u_prime - e.reward) / self.gamma - sum_u) / chosen.prob;
            width /= self.gamma;
            path.push(id);
            id = chosen.child;
        }
        path.push(id);
        for &n in path.iter().rev() {
            // Past the time limit the rest of the path keeps the bounds it has (valid, only less tight):
            // a long path of large beliefs would otherwise run the limit over by seconds.
            if self.timed_out() {
                break;
            }
            self.backup(n);
        }
    }

    /// Keeps the alpha vectors that are best at some belief reachable under an action not yet ruled out
    /// (`Q_upper(b,a) >= V_lower(b)`).
    fn prune(&mut self) {
        self.visit_epoch = self.visit_epoch.wrapping_add(1);
        if self.visit_mark.len() < self.nodes.len() {
            self.visit_mark.resize(self.nodes.len(), 0);
        }
        let mut keep: Vec<u32> = Vec::new();
        let mut stack = vec![0u32];
        self.visit_mark[0] = self.visit_epoch;
        let na = self.model.n_actions();
        while let Some(id) = stack.pop() {
            // Past the time limit, give up this pruning and keep every vector (each is a valid bound):
            // over a large tree it takes longer than the 1% a limit may be overrun by.
            if self.timed_out() {
                return;
            }
            self.refresh(id);
            let node = &self.nodes[id as usize];
            if node.lb_alpha != NONE {
                keep.push(node.lb_alpha);
            }
            if node.edges == NONE {
                continue;
            }
            let (first, lb) = (node.edges as usize, node.lb);
            for a in 0..na {
                let e = self.actions[first + a];
                if e.q_ub < lb {
                    continue;
                }
                for k in e.first..e.first + e.count {
                    let c = self.obs_edges[k as usize].child;
                    if self.visit_mark[c as usize] != self.visit_epoch {
                        self.visit_mark[c as usize] = self.visit_epoch;
                        stack.push(c);
                    }
                }
            }
        }
        keep.sort_unstable();
        keep.dedup();
        self.alphas.retain(|s| keep.binary_search(&s).is_ok());
        self.last_prune = self.alphas.len();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dropping_never_empties_a_belief() {
        let (mut idx, mut val) = (vec![0, 1, 2], vec![0.4, 0.35, 0.25]);
        let dropped = drop_below(&mut idx, &mut val, 0.5);
        assert_eq!(idx, vec![0]);
        assert!((dropped - 0.6).abs() < 1e-12 && (val[0] - 1.0).abs() < 1e-12);
        let (mut idx, mut val) = (vec![3, 4], vec![1.0 - 1e-13, 1e-13]);
        assert!((drop_below(&mut idx, &mut val, 1e-12) - 1e-13).abs() < 1e-20);
        assert_eq!(idx, vec![3]);
    }
}
