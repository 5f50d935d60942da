//! Beliefs: exact sparse beliefs over the states of a [`Pomdp`], and particle beliefs for generative models.
//!
//! An update that meets an observation of probability 0 returns [`Error::ImpossibleObservation`]; no NaN is
//! ever produced.

use rand::{Rng, RngExt};
use serde::Serialize;

use crate::error::{Error, Result};
use crate::generative::Generative;
use crate::model::Pomdp;

/// A probability distribution over the states `0..n`, stored sparsely (increasing state indices, no zero).
/// (Serialisable; not deserialisable, since its invariants are checked by its constructors.)
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Belief {
    n: usize,
    idx: Vec<u32>,
    prob: Vec<f64>,
}

impl Belief {
    /// The uniform belief over `n` states.
    pub fn uniform(n: usize) -> Self {
        let p = 1.0 / n as f64;
        Belief { n, idx: (0..n as u32).collect(), prob: vec![p; n] }
    }

    /// All mass on state `s` of `n`.
    pub fn point(n: usize, s: usize) -> Result<Self> {
        if s >= n {
            return Err(Error::OutOfRange { space: "state", index: s, len: n });
        }
        Ok(Belief { n, idx: vec![s as u32], prob: vec![1.0] })
    }

    /// From a dense vector; zeros are dropped. Errors on negative or non-finite entries or a zero sum; the
    /// vector is normalised.
    pub fn from_dense(p: &[f64]) -> Result<Self> {
        Self::from_pairs(p.len(), p.iter().enumerate().map(|(i, &v)| (i, v)))
    }

    /// From `(state, probability)` pairs in any order (repeated states add up); normalised.
    pub fn from_pairs(n: usize, pairs: impl IntoIterator<Item = (usize, f64)>) -> Result<Self> {
        let mut v: Vec<(u32, f64)> = Vec::new();
        for (s, p) in pairs {
            if s >= n {
                return Err(Error::OutOfRange { space: "state", index: s, len: n });
            }
            if !p.is_finite() || p < 0.0 {
                return Err(Error::param(
                    "belief",
                    format!("probability of state {s} is {p}; it must be >= 0"),
                ));
            }
            if p > 0.0 {
                v.push((s as u32, p));
            }
        }
        let b = Self::from_unnormalized(n, v);
        b.ok_or_else(|| Error::param("belief", "all probabilities are zero"))
    }

    /// From unsorted, possibly repeated `(state, mass)` pairs with positive masses; `None` if the mass is 0.
    pub(crate) fn from_unnormalized(n: usize, mut v: Vec<(u32, f64)>) -> Option<Self> {
        v.sort_unstable_by_key(|&(s, _)| s);
        let mut idx = Vec::with_capacity(v.len());
        let mut prob: Vec<f64> = Vec::with_capacity(v.len());
        for (s, p) in v {
            if idx.last() == Some(&s) {
                if let Some(last) = prob.last_mut() {
                    *last += p;
                }
            } else {
                idx.push(s);
                prob.push(p);
            }
        }
        let total: f64 = prob.iter().sum();
        if total <= 0.0 || !total.is_finite() {
            return None;
        }
        for p in &mut prob {
            *p /= total;
        }
        Some(Belief { n, idx, prob })
    }

    /// Builds from parallel sorted slices already normalised (internal fast path).
    pub(crate) fn from_sorted_unchecked(n: usize, idx: Vec<u32>, prob: Vec<f64>) -> Self {
        Belief { n, idx, prob }
    }

    /// Takes the belief apart into its sorted states and probabilities.
    pub(crate) fn into_parts(self) -> (Vec<u32>, Vec<f64>) {
        (self.idx, self.prob)
    }

    /// Number of states of the model.
    pub fn n_states(&self) -> usize {
        self.n
    }
    /// States with non-zero probability, increasing.
    pub fn support(&self) -> &[u32] {
        &self.idx
    }
    /// Probabilities, parallel to [`support`](Self::support).
    pub fn probs(&self) -> &[f64] {
        &self.prob
    }
    /// `(state, probability)` pairs with non-zero probability.
    pub fn iter(&self) -> impl Iterator<Item = (usize, f64)> + '_ {
        self.idx.iter().map(|&s| s as usize).zip(self.prob.iter().copied())
    }
    /// The probability of state `s`.
    pub fn prob(&self, s: usize) -> f64 {
        self.idx.binary_search(&(s as u32)).map(|k| self.prob[k]).unwrap_or(0.0)
    }
    /// The dense vector.
    pub fn to_dense(&self) -> Vec<f64> {
        let mut d = vec![0.0; self.n];
        for (s, p) in self.iter() {
            d[s] = p;
        }
        d
    }
    /// `sum_s b(s) v(s)`; `v` must have one entry per state.
    #[inline]
    pub fn dot(&self, v: &[f64]) -> f64 {
        dot_sparse(&self.idx, &self.prob, v)
    }
    /// Shannon entropy in nats.
    pub fn entropy(&self) -> f64 {
        -self.prob.iter().map(|&p| if p > 0.0 { p * p.ln() } else { 0.0 }).sum::<f64>()
    }
    /// The most likely state (lowest index on ties).
    pub fn mode(&self) -> usize {
        let mut best = (0usize, f64::NEG_INFINITY);
        for (s, p) in self.iter() {
            if p > best.1 {
                best = (s, p);
            }
        }
        best.0
    }
    /// Draws a state.
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> usize {
        let u: f64 = rng.random();
        let mut acc = 0.0;
        for (s, p) in self.iter() {
            acc += p;
            if u < acc {
                return s;
            }
        }
        self.idx.last().map(|&s| s as usize).unwrap_or(0)
    }
}

/// `sum_k val[k] * v[idx[k]]`.
#[inline]
pub(crate) fn dot_sparse(idx: &[u32], val: &[f64], v: &[f64]) -> f64 {
    // Four accumulators break the dependency chain of the additions (the loop is latency-bound).
    let mut acc = [0.0; 4];
    let (ic, ir) = (idx.chunks_exact(4), idx.chunks_exact(4).remainder());
    let (pc, pr) = (val.chunks_exact(4), val.chunks_exact(4).remainder());
    for (i, p) in ic.zip(pc) {
        acc[0] += p[0] * v[i[0] as usize];
        acc[1] += p[1] * v[i[1] as usize];
        acc[2] += p[2] * v[i[2] as usize];
        acc[3] += p[3] * v[i[3] as usize];
    }
    for (&i, &p) in ir.iter().zip(pr) {
        acc[0] += p * v[i as usize];
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3])
}

/// A belief updater: the Bayes filter of a model.
pub trait Updater {
    /// The belief type it maintains.
    type Belief;
    /// The belief after taking action `a` and observing `o` from belief `b`.
    fn update(&self, b: &Self::Belief, a: usize, o: usize) -> Result<Self::Belief>;
}

/// The exact Bayes filter on an explicit sparse model: `b'(s') ∝ O(o|s',a) Σ_s T(s'|s,a) b(s)`.
#[derive(Clone, Copy, Debug)]
pub struct DiscreteUpdater<'m> {
    model: &'m Pomdp,
}

impl<'m> DiscreteUpdater<'m> {
    /// The updater of `model`.
    pub fn new(model: &'m Pomdp) -> Self {
        DiscreteUpdater { model }
    }
}

impl Updater for DiscreteUpdater<'_> {
    type Belief = Belief;

    fn update(&self, b: &Belief, a: usize, o: usize) -> Result<Belief> {
        let m = self.model;
        m.check_action(a)?;
        if o >= m.n_observations() {
            return Err(Error::OutOfRange { space: "observation", index: o, len: m.n_observations() });
        }
        if b.n_states() != m.n_states() {
            return Err(Error::Mismatch {
                what: "belief length".into(),
                expected: m.n_states().to_string(),
                found: b.n_states().to_string(),
            });
        }
        let mut mass = Vec::new();
        for (s, p) in b.iter() {
            for (next, t) in m.transition_row(a, s).iter() {
                mass.push((next as u32, p * t));
            }
        }
        // Merge the repeated next states, then weigh by the observation likelihood.
        mass.sort_unstable_by_key(|&(s, _)| s);
        let mut out: Vec<(u32, f64)> = Vec::with_capacity(mass.len());
        for (s, p) in mass {
            match out.last_mut() {
                Some((last, q)) if *last == s => *q += p,
                _ => out.push((s, p)),
            }
        }
        out.retain_mut(|(s, p)| {
            *p *= m.observation_row(a, *s as usize).get(o);
            *p > 0.0
        });
        Belief::from_unnormalized(m.n_states(), out)
            .ok_or(Error::ImpossibleObservation { action: a, observation: o })
    }
}

/// One observation branch of a belief and action: `P(o|b,a)` and the updated belief.
#[derive(Clone, Debug)]
pub struct Branch {
    /// The observation.
    pub obs: usize,
    /// Its probability `P(o|b,a)`.
    pub prob: f64,
    /// The belief after `a` and `o`.
    pub belief: Belief,
}

/// Computes all observation branches of a belief in one pass, reusing its buffers between calls (the
/// inner loop of point-based solvers).
#[derive(Clone, Debug)]
pub struct Propagator {
    dense: Vec<f64>,
    touched: Vec<u32>,
    per_obs: Vec<Vec<(u32, f64)>>,
    obs_touched: Vec<u32>,
}

impl Propagator {
    /// Buffers sized for `model`.
    pub fn new(model: &Pomdp) -> Self {
        Propagator {
            dense: vec![0.0; model.n_states()],
            touched: Vec::new(),
            per_obs: vec![Vec::new(); model.n_observations()],
            obs_touched: Vec::new(),
        }
    }

    /// The branches of `(b, a)` with non-zero probability, in increasing observation order, written to `out`
    /// (cleared first). Also returns `R(b,a)`.
    pub fn branches(&mut self, model: &Pomdp, b: &Belief, a: usize, out: &mut Vec<Branch>) -> f64 {
        self.branches_raw(model, &b.idx, &b.prob, a, out)
    }

    /// [`branches`](Self::branches) of the sparse belief given by parallel slices (sorted states).
    pub fn branches_raw(
        &mut self,
        model: &Pomdp,
        idx: &[u32],
        prob: &[f64],
        a: usize,
        out: &mut Vec<Branch>,
    ) -> f64 {
        out.clear();
        self.touched.clear();
        let mut reward = 0.0;
        let rewards = model.rewards(a);
        for (&s, &p) in idx.iter().zip(prob) {
            let s = s as usize;
            reward += p * rewards[s];
            let row = model.transition_row(a, s);
            for (&next, &t) in row.idx.iter().zip(row.val) {
                let d = &mut self.dense[next as usize];
                if *d == 0.0 {
                    self.touched.push(next);
                }
                *d += p * t;
            }
        }
        self.touched.sort_unstable();
        self.obs_touched.clear();
        for &next in &self.touched {
            let mass = std::mem::replace(&mut self.dense[next as usize], 0.0);
            if mass <= 0.0 {
                continue;
            }
            let row = model.observation_row(a, next as usize);
            for (&o, &q) in row.idx.iter().zip(row.val) {
                let list = &mut self.per_obs[o as usize];
                if list.is_empty() {
                    self.obs_touched.push(o);
                }
                list.push((next, mass * q));
            }
        }
        self.obs_touched.sort_unstable();
        for &o in &self.obs_touched {
            let list = &mut self.per_obs[o as usize];
            let total: f64 = list.iter().map(|&(_, p)| p).sum();
            if total > 0.0 {
                let idx = list.iter().map(|&(s, _)| s).collect();
                let prob = list.iter().map(|&(_, p)| p / total).collect();
                out.push(Branch {
                    obs: o as usize,
                    prob: total,
                    belief: Belief::from_sorted_unchecked(model.n_states(), idx, prob),
                });
            }
            list.clear();
        }
        reward
    }
}

/// An unweighted particle belief: a multiset of sampled states.
#[derive(Clone, Debug, PartialEq)]
pub struct ParticleBelief<S> {
    particles: Vec<S>,
}

impl<S: Clone> ParticleBelief<S> {
    /// From a non-empty set of particles.
    pub fn new(particles: Vec<S>) -> Result<Self> {
        if particles.is_empty() {
            return Err(Error::param("particles", "a particle belief needs at least one particle"));
        }
        Ok(ParticleBelief { particles })
    }

    /// `n` particles drawn from the model's initial state distribution.
    pub fn from_initial<M, R>(model: &M, n: usize, rng: &mut R) -> Result<Self>
    where
        M: Generative<State = S>,
        R: Rng + ?Sized,
    {
        Self::new((0..n).map(|_| model.initial_state(rng)).collect())
    }

    /// The particles.
    pub fn particles(&self) -> &[S] {
        &self.particles
    }
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.particles.len()
    }
    /// Never true (a particle belief has at least one particle).
    pub fn is_empty(&self) -> bool {
        self.particles.is_empty()
    }
    /// A particle drawn uniformly.
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> &S {
        &self.particles[rng.random_range(0..self.particles.len())]
    }
}

/// The rejection-sampling particle filter of POMCP: simulate a particle through the generative model and keep
/// the next state when it produces the real observation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParticleUpdater {
    /// Particles kept after each update.
    pub n_particles: usize,
    /// Samples tried before giving up with [`Error::ParticleDepletion`].
    pub max_attempts: usize,
}

impl Default for ParticleUpdater {
    fn default() -> Self {
        ParticleUpdater { n_particles: 1000, max_attempts: 1_000_000 }
    }
}

impl ParticleUpdater {
    /// Validates the parameters, naming the bad field.
    pub fn check(&self) -> Result<()> {
        if self.n_particles == 0 {
            return Err(Error::param("n_particles", "must be at least 1"));
        }
        if self.max_attempts < self.n_particles {
            return Err(Error::param("max_attempts", "must be at least `n_particles`"));
        }
        Ok(())
    }

    /// The particle belief after action `a` and observation `o`.
    pub fn update<M, R>(
        &self,
        model: &M,
        b: &ParticleBelief<M::State>,
        a: usize,
        o: &M::Obs,
        rng: &mut R,
    ) -> Result<ParticleBelief<M::State>>
    where
        M: Generative,
        R: Rng + ?Sized,
    {
        self.check()?;
        let mut out = Vec::with_capacity(self.n_particles);
        let mut attempts = 0;
        while out.len() < self.n_particles && attempts < self.max_attempts {
            attempts += 1;
            let s = b.sample(rng);
            let step = model.step(s, a, rng);
            if &step.obs == o {
                out.push(step.next_state);
            }
        }
        if out.is_empty() {
            return Err(Error::ParticleDepletion { action: a, observation: format!("{o:?}"), attempts });
        }
        Ok(ParticleBelief { particles: out })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn from_pairs_normalises_and_merges() {
        let b = Belief::from_pairs(4, [(2, 1.0), (0, 1.0), (2, 2.0)]).unwrap();
        assert_eq!(b.support(), &[0, 2]);
        assert!((b.prob(2) - 0.75).abs() < 1e-12);
        assert_eq!(b.prob(1), 0.0);
        assert!(Belief::from_pairs(2, [(0, -1.0)]).is_err());
        assert!(Belief::from_pairs(2, [(5, 1.0)]).is_err());
        assert!(Belief::from_dense(&[0.0, 0.0]).is_err());
    }
}
