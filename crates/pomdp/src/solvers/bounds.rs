//! Value bounds from simpler problems: MDP value iteration, QMDP and the fast informed bound (upper bounds),
//! and the blind policy (lower bound).
//!
//! Every function returns values that are *valid* bounds whenever it stops, not only at convergence:
//! upper bounds iterate down from above (or add the residual term of value iteration), lower bounds iterate
//! up from below.

use std::time::{Duration, Instant};

use crate::error::{Error, Result};
use crate::model::Pomdp;
use crate::policy::AlphaVector;

/// Stopping rule of the iterative bound computations.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoundParams {
    /// Stop when the largest change of an iteration is below this.
    pub tolerance: f64,
    /// Stop after this many iterations.
    pub max_iterations: usize,
    /// Stop after this much time.
    pub time_limit: Option<Duration>,
}

impl Default for BoundParams {
    fn default() -> Self {
        BoundParams { tolerance: 1e-9, max_iterations: 1_000_000, time_limit: None }
    }
}

impl BoundParams {
    /// Validates, naming the bad field.
    pub fn check(&self) -> Result<()> {
        if !(self.tolerance > 0.0 && self.tolerance.is_finite()) {
            return Err(Error::param("tolerance", format!("{} is not a positive number", self.tolerance)));
        }
        if self.max_iterations == 0 {
            return Err(Error::param("max_iterations", "must be at least 1"));
        }
        Ok(())
    }

    /// True once the time limit has passed. Every computation runs at least one iteration regardless, so
    /// that its result is finite.
    fn out_of_time(&self, start: Instant) -> bool {
        self.time_limit.is_some_and(|t| start.elapsed() >= t)
    }
}

fn check_discount(model: &Pomdp) -> Result<f64> {
    let g = model.discount();
    if !(0.0..1.0).contains(&g) {
        return Err(Error::param(
            "discount",
            format!("the model's discount is {g}; infinite-horizon bounds need a discount below 1"),
        ));
    }
    Ok(g)
}

/// The solution of the fully observable MDP underlying a POMDP.
#[derive(Clone, Debug, PartialEq)]
pub struct MdpSolution {
    /// `Q(s,a)` at `[a * n_states + s]`: an upper bound of the MDP's optimal Q-values (residual added).
    pub q: Vec<f64>,
    /// `V(s) = max_a Q(s,a)`.
    pub values: Vec<f64>,
    /// `argmax_a Q(s,a)` per state.
    pub policy: Vec<usize>,
    /// Iterations run.
    pub iterations: usize,
    /// The last iteration's largest change.
    pub residual: f64,
}

impl MdpSolution {
    /// The QMDP alpha vectors: one per action, `α_a(s) = Q(s,a)`; `max_a α_a·b` bounds the POMDP value from above.
    pub fn alpha_vectors(&self, n_states: usize) -> Vec<AlphaVector> {
        q_alpha_vectors(&self.q, n_states)
    }
}

/// One alpha vector per action from Q-values laid out `[a * n_states + s]`.
fn q_alpha_vectors(q: &[f64], n_states: usize) -> Vec<AlphaVector> {
    q.chunks(n_states).enumerate().map(|(a, q)| AlphaVector { action: a, values: q.to_vec() }).collect()
}

/// Value iteration on the underlying MDP (`T` and `R`, states fully observed).
pub fn mdp_value_iteration(model: &Pomdp, params: &BoundParams) -> Result<MdpSolution> {
    params.check()?;
    let g = check_discount(model)?;
    let (ns, na) = (model.n_states(), model.n_actions());
    let mut v = vec![0.0; ns];
    let mut q = vec![0.0; ns * na];
    let mut iterations = 0;
    let mut residual = f64::INFINITY;
    let start = Instant::now();
    while iterations < params.max_iterations
        && residual > params.tolerance
        && (iterations == 0 || !params.out_of_time(start))
    {
        iterations += 1;
        for a in 0..na {
            let rewards = model.rewards(a);
            let t = model.transitions(a);
            for s in 0..ns {
                let row = t.row(s);
                let mut acc = 0.0;
                for (&n, &p) in row.idx.iter().zip(row.val) {
                    acc += p * v[n as usize];
                }
                q[a * ns + s] = rewards[s] + g * acc;
            }
        }
        residual = 0.0;
        for s in 0..ns {
            let best = (0..na).map(|a| q[a * ns + s]).fold(f64::NEG_INFINITY, f64::max);
            residual = f64::max(residual, (best - v[s]).abs());
            v[s] = best;
        }
    }
    // V* <= V_k + γ/(1-γ) ||V_k - V_{k-1}||: shift everything up by that much so the result is an upper bound.
    let shift = g / (1.0 - g) * residual;
    for x in q.iter_mut() {
        *x += shift;
    }
    let mut policy = vec![0; ns];
    for s in 0..ns {
        let mut best = f64::NEG_INFINITY;
        for a in 0..na {
            if q[a * ns + s] > best {
                best = q[a * ns + s];
                policy[s] = a;
            }
        }
        v[s] = best;
    }
    Ok(MdpSolution { q, values: v, policy, iterations, residual })
}

/// The fast informed bound (Hauskrecht 2000): `Q(s,a) = R(s,a) + γ Σ_o max_a' Σ_s' O(o|s',a) T(s'|s,a) Q(s',a')`.
/// Tighter than QMDP, still an upper bound. Starts from the QMDP values `start` and iterates down.
#[derive(Clone, Debug, PartialEq)]
pub struct FibSolution {
    /// `Q(s,a)` at `[a * n_states + s]`.
    pub q: Vec<f64>,
    /// Iterations run.
    pub iterations: usize,
    /// The last iteration's largest change.
    pub residual: f64,
}

impl FibSolution {
    /// One alpha vector per action; `max_a α_a·b` bounds the POMDP value from above.
    pub fn alpha_vectors(&self, n_states: usize) -> Vec<AlphaVector> {
        q_alpha_vectors(&self.q, n_states)
    }
}

/// Computes the fast informed bound from an upper bound `start` (usually [`mdp_value_iteration`]).
pub fn fast_informed_bound(model: &Pomdp, start: &MdpSolution, params: &BoundParams) -> Result<FibSolution> {
    params.check()?;
    let g = check_discount(model)?;
    let (ns, na, no) = (model.n_states(), model.n_actions(), model.n_observations());
    // State-major copy of Q for contiguous access over a'.
    let mut qs = vec![0.0; ns * na];
    for a in 0..na {
        for s in 0..ns {
            qs[s * na + a] = start.q[a * ns + s];
        }
    }
    let mut next = qs.clone();
    let mut acc = vec![0.0; no * na];
    let mut touched: Vec<usize> = Vec::new();
    let mut seen = vec![false; no];
    let mut iterations = 0;
    let mut residual = f64::INFINITY;
    let t0 = Instant::now();
    while iterations < params.max_iterations
        && residual > params.tolerance
        && (iterations == 0 || !params.out_of_time(t0))
    {
        iterations += 1;
        residual = 0.0;
        for a in 0..na {
            let rewards = model.rewards(a);
            let t = model.transitions(a);
            let obs = model.observations_of(a);
            for s in 0..ns {
                let row = t.row(s);
                for (&n, &p) in row.idx.iter().zip(row.val) {
                    let n = n as usize;
                    let orow = obs.row(n);
                    let qn = &qs[n * na..(n + 1) * na];
                    for (&o, &po) in orow.idx.iter().zip(orow.val) {
                        let o = o as usize;
                        if !seen[o] {
                            seen[o] = true;
                            touched.push(o);
                        }
                        let w = p * po;
                        let slot = &mut acc[o * na..(o + 1) * na];
                        for (x, &qv) in slot.iter_mut().zip(qn) {
                            *x += w * qv;
                        }
                    }
                }
                let mut total = 0.0;
                for &o in &touched {
                    let slot = &mut acc[o * na..(o + 1) * na];
                    total += slot.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                    slot.fill(0.0);
                    seen[o] = false;
                }
                touched.clear();
                let value = rewards[s] + g * total;
                // Monotone from above: never let rounding lift the bound.
                let old = qs[s * na + a];
                let value = value.min(old);
                residual = f64::max(residual, old - value);
                next[s * na + a] = value;
            }
        }
        std::mem::swap(&mut qs, &mut next);
    }
    let mut q = vec![0.0; ns * na];
    for a in 0..na {
        for s in 0..ns {
            q[a * ns + s] = qs[s * na + a];
        }
    }
    Ok(FibSolution { q, iterations, residual })
}

/// The blind policies' values: for each action `a`, the value of taking `a` forever,
/// `α_a = R(.,a) + γ T_a α_a`. `max_a α_a·b` is a lower bound of the optimal value.
pub fn blind_lower_bound(model: &Pomdp, params: &BoundParams) -> Result<Vec<AlphaVector>> {
    params.check()?;
    let g = check_discount(model)?;
    let (ns, na) = (model.n_states(), model.n_actions());
    let (lo, _) = model.reward_range();
    let floor = lo / (1.0 - g);
    let t0 = Instant::now();
    let mut out = Vec::with_capacity(na);
    for a in 0..na {
        // Starting below the fixed point, every iterate stays below it.
        let mut alpha = vec![floor; ns];
        let mut next = vec![0.0; ns];
        let rewards = model.rewards(a);
        let t = model.transitions(a);
        let mut residual = f64::INFINITY;
        let mut it = 0;
        while it < params.max_iterations
            && residual > params.tolerance
            && (it == 0 || !params.out_of_time(t0))
        {
            it += 1;
            residual = 0.0;
            for s in 0..ns {
                let row = t.row(s);
                let mut acc = 0.0;
                for (&n, &p) in row.idx.iter().zip(row.val) {
                    acc += p * alpha[n as usize];
                }
                let v = (rewards[s] + g * acc).max(alpha[s]);
                residual = f64::max(residual, v - alpha[s]);
                next[s] = v;
            }
            std::mem::swap(&mut alpha, &mut next);
        }
        out.push(AlphaVector { action: a, values: alpha });
    }
    Ok(out)
}
