//! The rollout policies of [`super::pomcp::Pomcp`]: the [`Rollout`] trait (a per-simulation memory that
//! sees every action, an optional summary of the root belief, the actions not to try) and its
//! implementations — uniform random, the MDP's and its shadow (for unseen states), QMDP over weighted
//! particles, and the blind policies.

use rand::{Rng, RngExt};

use crate::belief::ParticleBelief;
use crate::error::{Error, Result};
use crate::generative::Generative;
use crate::model::Pomdp;
use crate::solvers::bounds::{BoundParams, mdp_value_iteration};

/// The policy of the rollouts that estimate the value of new tree nodes.
///
/// Required: [`action`](Self::action). A rollout may carry a memory through a whole simulation (tree part
/// and rollout part): [`begin`](Self::begin) makes it from the root belief, [`advance`](Self::advance) sees
/// every action taken. Memoryless rollouts keep the defaults.
pub trait Rollout<M: Generative> {
    /// What the rollout remembers during one simulation.
    type Memory;
    /// Called once per decision, before its simulations, with the root belief: a rollout that summarises
    /// the belief (for example per-variable marginals) does it here rather than once per simulation.
    fn prepare(&mut self, _model: &M, _root: &ParticleBelief<M::State>) {}
    /// The memory at the start of a simulation.
    fn begin<R: Rng + ?Sized>(&self, model: &M, root: &ParticleBelief<M::State>, rng: &mut R)
    -> Self::Memory;
    /// The action to take in state `s`.
    fn action<R: Rng + ?Sized>(&self, model: &M, s: &M::State, memory: &Self::Memory, rng: &mut R) -> usize;
    /// Whether the search may try action `a` in state `s` with this memory (provided: always). Domain
    /// knowledge in Silver & Veness's sense: an agent that knows where it is need not try driving into
    /// a wall. Decide only on what the agent could know (the memory, the observable part of the state);
    /// a node where nothing is allowed tries every action.
    fn allowed(&self, _model: &M, _s: &M::State, _memory: &Self::Memory, _a: usize) -> bool {
        true
    }
    /// Sees action `a` taken, leading to state `next` with observation `o` (in the tree or in the rollout).
    /// The state is the simulation's: use only what the agent could observe of it.
    fn advance<R: Rng + ?Sized>(
        &self,
        _model: &M,
        _memory: &mut Self::Memory,
        _a: usize,
        _next: &M::State,
        _o: &M::Obs,
        _rng: &mut R,
    ) {
    }
}

/// Uniformly random actions.
#[derive(Clone, Copy, Debug, Default)]
pub struct RandomRollout;

impl<M: Generative> Rollout<M> for RandomRollout {
    type Memory = ();
    fn begin<R: Rng + ?Sized>(&self, _: &M, _: &ParticleBelief<M::State>, _: &mut R) {}
    fn action<R: Rng + ?Sized>(&self, model: &M, _s: &M::State, _: &(), rng: &mut R) -> usize {
        rng.random_range(0..model.n_actions())
    }
}

/// Acts as the underlying MDP's optimal policy would if the state were a *shadow*: a second particle drawn
/// from the root belief at the start of each simulation and moved by the same actions. The rollout so
/// acts on what it could believe, not on the true state: it goes for what looks good under the belief
/// and pays when the belief is wrong, which is what makes information worth gathering in the tree.
/// Generic for explicit models; the only model knowledge is the MDP policy.
#[derive(Clone, Debug)]
pub struct ShadowMdpRollout {
    policy: Vec<usize>,
}

impl ShadowMdpRollout {
    /// Solves the model's MDP and uses its greedy policy on the shadow particle.
    pub fn new(model: &Pomdp) -> Result<Self> {
        let mdp = mdp_value_iteration(model, &BoundParams { tolerance: 1e-6, ..BoundParams::default() })?;
        Ok(ShadowMdpRollout { policy: mdp.policy })
    }
}

impl Rollout<Pomdp> for ShadowMdpRollout {
    type Memory = usize;
    fn begin<R: Rng + ?Sized>(&self, _: &Pomdp, root: &ParticleBelief<usize>, rng: &mut R) -> usize {
        *root.sample(rng)
    }
    #[inline]
    fn action<R: Rng + ?Sized>(&self, _: &Pomdp, _s: &usize, shadow: &usize, _: &mut R) -> usize {
        self.policy[*shadow]
    }
    #[inline]
    fn advance<R: Rng + ?Sized>(
        &self,
        model: &Pomdp,
        shadow: &mut usize,
        a: usize,
        _: &usize,
        _o: &usize,
        rng: &mut R,
    ) {
        *shadow = model.step(shadow, a, rng).next_state;
    }
}

/// QMDP on a small weighted particle set that follows the simulation: `k` particles drawn from the root
/// belief at the start of each simulation, moved by every action and weighted by the likelihood of every
/// observation (tree part and rollout part alike). The rollout acts on the belief the history supports,
/// `argmax_a Σ_i w_i Q_MDP(s_i, a)`, so new nodes are valued as an agent that believes, not one that knows,
/// would do. Costs about `k` model steps per simulation step.
#[derive(Clone, Debug)]
pub struct QmdpRollout {
    /// `Q_MDP(s, a)` at `[s * n_actions + a]`.
    q: Vec<f64>,
    n_actions: usize,
    /// Particles per simulation.
    pub particles: usize,
}

/// The weighted particles of a [`QmdpRollout`].
#[derive(Clone, Debug, Default)]
pub struct WeightedParticles {
    states: Vec<usize>,
    weights: Vec<f64>,
}

impl QmdpRollout {
    /// Solves the model's MDP; `particles` per simulation (8 to 32 is typical).
    pub fn new(model: &Pomdp, particles: usize) -> Result<Self> {
        if particles == 0 {
            return Err(Error::param("particles", "the QMDP rollout needs at least one particle"));
        }
        let mdp = mdp_value_iteration(model, &BoundParams { tolerance: 1e-6, ..BoundParams::default() })?;
        let (ns, na) = (model.n_states(), model.n_actions());
        let mut q = vec![0.0; ns * na];
        for a in 0..na {
            for s in 0..ns {
                q[s * na + a] = mdp.q[a * ns + s];
            }
        }
        Ok(QmdpRollout { q, n_actions: na, particles })
    }
}

impl Rollout<Pomdp> for QmdpRollout {
    type Memory = WeightedParticles;

    fn begin<R: Rng + ?Sized>(
        &self,
        _: &Pomdp,
        root: &ParticleBelief<usize>,
        rng: &mut R,
    ) -> WeightedParticles {
        WeightedParticles {
            states: (0..self.particles).map(|_| *root.sample(rng)).collect(),
            weights: vec![1.0; self.particles],
        }
    }

    fn action<R: Rng + ?Sized>(&self, _: &Pomdp, s: &usize, mem: &WeightedParticles, _: &mut R) -> usize {
        let na = self.n_actions;
        let mut best = (0, f64::NEG_INFINITY);
        let total: f64 = mem.weights.iter().sum();
        for a in 0..na {
            let v = if total > 0.0 {
                mem.states.iter().zip(&mem.weights).map(|(&p, &w)| w * self.q[p * na + a]).sum::<f64>()
            } else {
                // Every particle contradicts the history: fall back on the simulated state.
                self.q[s * na + a]
            };
            if v > best.1 {
                best = (a, v);
            }
        }
        best.0
    }

    fn advance<R: Rng + ?Sized>(
        &self,
        model: &Pomdp,
        mem: &mut WeightedParticles,
        a: usize,
        _: &usize,
        o: &usize,
        rng: &mut R,
    ) {
        let mut total = 0.0;
        for (p, w) in mem.states.iter_mut().zip(mem.weights.iter_mut()) {
            if *w == 0.0 {
                continue;
            }
            let next = model.step(p, a, rng).next_state;
            *p = next;
            *w *= model.observation_row(a, next).get(*o);
            total += *w;
        }
        // Keep the weights in a sane range over long simulations.
        if total > 0.0 && total < 1e-100 {
            for w in &mut mem.weights {
                *w /= total;
            }
        }
    }
}

/// The optimal policy of the underlying MDP (the rollout acts as if it saw the state), with an optional
/// share of random actions. A sensible default for explicit models: it avoids catastrophic actions and
/// collects reward the way an informed agent would, so new nodes get a useful (optimistic) value.
#[derive(Clone, Debug)]
pub struct MdpRollout {
    policy: Vec<usize>,
    /// Probability of a uniformly random action instead of the MDP's.
    pub epsilon: f64,
}

impl MdpRollout {
    /// Solves the model's MDP and uses its greedy policy.
    pub fn new(model: &Pomdp) -> Result<Self> {
        let mdp = mdp_value_iteration(model, &BoundParams { tolerance: 1e-6, ..BoundParams::default() })?;
        Ok(MdpRollout { policy: mdp.policy, epsilon: 0.0 })
    }
}

/// Per state, the action whose blind policy (repeat it forever) is worth most from that state: a
/// pessimistic rollout that takes the safe way out (for example the exit of RockSample) and leaves every
/// decision that needs information to the tree.
#[derive(Clone, Debug)]
pub struct BlindRollout {
    policy: Vec<usize>,
}

impl BlindRollout {
    /// Computes the blind policies' values and their per-state best action.
    pub fn new(model: &Pomdp) -> Result<Self> {
        let blind = crate::solvers::bounds::blind_lower_bound(
            model,
            &BoundParams { tolerance: 1e-6, ..BoundParams::default() },
        )?;
        let policy = (0..model.n_states())
            .map(|s| {
                let mut best = (0, f64::NEG_INFINITY);
                for v in &blind {
                    if v.values[s] > best.1 {
                        best = (v.action, v.values[s]);
                    }
                }
                best.0
            })
            .collect();
        Ok(BlindRollout { policy })
    }
}

impl Rollout<Pomdp> for BlindRollout {
    type Memory = ();
    fn begin<R: Rng + ?Sized>(&self, _: &Pomdp, _: &ParticleBelief<usize>, _: &mut R) {}
    #[inline]
    fn action<R: Rng + ?Sized>(&self, _model: &Pomdp, s: &usize, _: &(), _rng: &mut R) -> usize {
        self.policy[*s]
    }
}

impl Rollout<Pomdp> for MdpRollout {
    type Memory = ();
    fn begin<R: Rng + ?Sized>(&self, _: &Pomdp, _: &ParticleBelief<usize>, _: &mut R) {}
    #[inline]
    fn action<R: Rng + ?Sized>(&self, model: &Pomdp, s: &usize, _: &(), rng: &mut R) -> usize {
        if self.epsilon > 0.0 && rng.random::<f64>() < self.epsilon {
            rng.random_range(0..model.n_actions())
        } else {
            self.policy[*s]
        }
    }
}
