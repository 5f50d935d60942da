//! Policies over beliefs; the alpha-vector policy that offline solvers produce.

use serde::{Deserialize, Serialize};

use crate::belief::Belief;
use crate::error::{Error, Result};
use crate::model::Pomdp;

/// A policy maps beliefs to actions.
pub trait Policy {
    /// The action to take at belief `b`.
    fn action(&self, b: &Belief) -> usize;
    /// The policy's value estimate at `b`, when it has one.
    fn value(&self, _b: &Belief) -> Option<f64> {
        None
    }
    /// Checks that the policy fits `model` (sizes), before it is run on it.
    fn check_model(&self, _model: &Pomdp) -> Result<()> {
        Ok(())
    }
}

/// One alpha vector: the value, state by state, of a conditional plan that starts with `action`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AlphaVector {
    /// The first action of the plan.
    pub action: usize,
    /// One value per state.
    pub values: Vec<f64>,
}

/// A policy given by a set of alpha vectors: at `b`, take the action of the vector that maximises `α·b`.
///
/// Its value `max_α α·b` is a lower bound on the optimal value when the vectors come from a lower-bound
/// solver (blind, point-based), and an upper bound for QMDP and FIB vectors. Read one with
/// [`AlphaVectorPolicy::from_path`] (validated), not by deserialising.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AlphaVectorPolicy {
    n_states: usize,
    n_actions: usize,
    vectors: Vec<AlphaVector>,
    /// The model file the policy was computed for, when known.
    pub model: Option<String>,
}

/// The best vector at a belief.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BestVector {
    /// Index of the vector in [`AlphaVectorPolicy::vectors`].
    pub index: usize,
    /// Its action.
    pub action: usize,
    /// `α·b`.
    pub value: f64,
}

impl AlphaVectorPolicy {
    /// A policy from its vectors; each must have `n_states` finite values and an action below `n_actions`.
    pub fn new(n_states: usize, n_actions: usize, vectors: Vec<AlphaVector>) -> Result<Self> {
        if vectors.is_empty() {
            return Err(Error::param("vectors", "an alpha-vector policy needs at least one vector"));
        }
        for (k, v) in vectors.iter().enumerate() {
            if v.values.len() != n_states {
                return Err(Error::Mismatch {
                    what: format!("length of alpha vector {k}"),
                    expected: n_states.to_string(),
                    found: v.values.len().to_string(),
                });
            }
            if v.action >= n_actions {
                return Err(Error::OutOfRange { space: "action", index: v.action, len: n_actions });
            }
            if let Some(x) = v.values.iter().find(|x| !x.is_finite()) {
                return Err(Error::param("vectors", format!("alpha vector {k} holds the value {x}")));
            }
        }
        Ok(AlphaVectorPolicy { n_states, n_actions, vectors, model: None })
    }

    /// Number of states the vectors cover.
    pub fn n_states(&self) -> usize {
        self.n_states
    }
    /// Number of actions of the model.
    pub fn n_actions(&self) -> usize {
        self.n_actions
    }
    /// The vectors.
    pub fn vectors(&self) -> &[AlphaVector] {
        &self.vectors
    }
    /// Number of vectors.
    pub fn len(&self) -> usize {
        self.vectors.len()
    }
    /// Never true: a policy has at least one vector.
    pub fn is_empty(&self) -> bool {
        self.vectors.is_empty()
    }

    /// The vector maximising `α·b` (the first on ties). A belief over another number of states than the
    /// vectors matches none: the result is vector 0 with value `-inf` ([`check_against`](Self::check_against)
    /// finds the mismatch up front).
    pub fn best(&self, b: &Belief) -> BestVector {
        let mut best = BestVector { index: 0, action: self.vectors[0].action, value: f64::NEG_INFINITY };
        if b.n_states() != self.n_states {
            return best;
        }
        for (k, v) in self.vectors.iter().enumerate() {
            let x = b.dot(&v.values);
            if x > best.value {
                best = BestVector { index: k, action: v.action, value: x };
            }
        }
        best
    }

    /// Checks that the policy fits `model` (same number of states, actions in range).
    pub fn check_against(&self, model: &Pomdp) -> Result<()> {
        if self.n_states != model.n_states() {
            return Err(Error::Mismatch {
                what: "policy vector length vs the model's number of states".into(),
                expected: model.n_states().to_string(),
                found: self.n_states.to_string(),
            });
        }
        if let Some(v) = self.vectors.iter().find(|v| v.action >= model.n_actions()) {
            return Err(Error::OutOfRange { space: "action", index: v.action, len: model.n_actions() });
        }
        Ok(())
    }

    /// Sets the number of actions (used when a file does not say it).
    pub(crate) fn set_n_actions(&mut self, n: usize) {
        self.n_actions = n;
    }
}

impl Policy for AlphaVectorPolicy {
    fn action(&self, b: &Belief) -> usize {
        self.best(b).action
    }
    fn value(&self, b: &Belief) -> Option<f64> {
        Some(self.best(b).value)
    }
    fn check_model(&self, model: &Pomdp) -> Result<()> {
        self.check_against(model)
    }
}
