//! The explicit, finite, sparse POMDP and its builder.

use crate::belief::Belief;
use crate::check::check_model;
use crate::error::{Error, Result};
use crate::space::Space;
use crate::sparse::{RowView, SparseRows};

/// An explicit finite POMDP with sparse tables.
///
/// - `T(s'|s,a)`: [`Pomdp::transition_row`], one sparse row per `(a, s)`;
/// - `O(o|s',a)`: [`Pomdp::observation_row`], one sparse row per `(a, s')`;
/// - `R(s,a)`: [`Pomdp::reward`], the reward expected over `s'` and `o` (the `.pomdp` format allows rewards
///   that depend on `s'` and `o`; the reader reduces them to this expectation, which leaves every expected
///   return unchanged);
/// - the discount and the initial belief.
///
/// Build one with [`PomdpBuilder`] or read one with [`Pomdp::from_path`] / `str::parse`. Both check the
/// model with [`check_model`] and refuse one whose rows are not distributions.
#[derive(Clone, Debug, PartialEq)]
pub struct Pomdp {
    pub(crate) states: Space,
    pub(crate) actions: Space,
    pub(crate) observations: Space,
    pub(crate) discount: f64,
    /// `trans[a]`: rows indexed by `s`, columns `s'`.
    pub(crate) trans: Vec<SparseRows>,
    /// `obs[a]`: rows indexed by `s'`, columns `o`.
    pub(crate) obs: Vec<SparseRows>,
    /// `reward[a * n_states + s]`.
    pub(crate) reward: Vec<f64>,
    pub(crate) initial: Belief,
    /// States that are absorbing under every action with zero reward: nothing more can happen there.
    pub(crate) terminal: Vec<bool>,
}

impl Pomdp {
    /// Number of states.
    pub fn n_states(&self) -> usize {
        self.states.len()
    }
    /// Number of actions.
    pub fn n_actions(&self) -> usize {
        self.actions.len()
    }
    /// Number of observations.
    pub fn n_observations(&self) -> usize {
        self.observations.len()
    }
    /// The state space (with names, if any).
    pub fn states(&self) -> &Space {
        &self.states
    }
    /// The action space.
    pub fn actions(&self) -> &Space {
        &self.actions
    }
    /// The observation space.
    pub fn observations(&self) -> &Space {
        &self.observations
    }
    /// The discount factor.
    pub fn discount(&self) -> f64 {
        self.discount
    }
    /// The initial belief.
    pub fn initial_belief(&self) -> &Belief {
        &self.initial
    }
    /// `T(.|s,a)` as a sparse row over next states.
    #[inline]
    pub fn transition_row(&self, a: usize, s: usize) -> RowView<'_> {
        self.trans[a].row(s)
    }
    /// The whole transition table of action `a`.
    pub fn transitions(&self, a: usize) -> &SparseRows {
        &self.trans[a]
    }
    /// `O(.|s',a)` as a sparse row over observations.
    #[inline]
    pub fn observation_row(&self, a: usize, next_state: usize) -> RowView<'_> {
        self.obs[a].row(next_state)
    }
    /// The whole observation table of action `a`.
    pub fn observations_of(&self, a: usize) -> &SparseRows {
        &self.obs[a]
    }
    /// `R(s,a)`, expected over next states and observations.
    #[inline]
    pub fn reward(&self, a: usize, s: usize) -> f64 {
        self.reward[a * self.states.len() + s]
    }
    /// `R(.,a)` for every state.
    pub fn rewards(&self, a: usize) -> &[f64] {
        let n = self.states.len();
        &self.reward[a * n..(a + 1) * n]
    }
    /// The smallest and largest `R(s,a)`.
    pub fn reward_range(&self) -> (f64, f64) {
        self.reward.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &r| (lo.min(r), hi.max(r)))
    }
    /// True when `s` is absorbing under every action with zero reward (an episode can stop there).
    pub fn is_terminal_state(&self, s: usize) -> bool {
        self.terminal.get(s).copied().unwrap_or(false)
    }
    /// Total stored non-zeros of T and O (a size measure).
    pub fn nnz(&self) -> usize {
        self.trans.iter().map(SparseRows::nnz).sum::<usize>()
            + self.obs.iter().map(SparseRows::nnz).sum::<usize>()
    }
    /// Approximate heap bytes of the model.
    pub fn heap_bytes(&self) -> usize {
        self.trans.iter().chain(&self.obs).map(SparseRows::heap_bytes).sum::<usize>() + self.reward.len() * 8
    }

    /// Checks that action `a` is inside the action space.
    pub fn check_action(&self, a: usize) -> Result<()> {
        if a < self.n_actions() {
            Ok(())
        } else {
            Err(Error::OutOfRange { space: "action", index: a, len: self.n_actions() })
        }
    }

    /// Assembles a model from parts without checking it (the reader and builder check afterwards).
    pub(crate) fn from_parts(
        states: Space,
        actions: Space,
        observations: Space,
        discount: f64,
        trans: Vec<SparseRows>,
        obs: Vec<SparseRows>,
        reward: Vec<f64>,
        initial: Belief,
    ) -> Self {
        let mut m =
            Pomdp { states, actions, observations, discount, trans, obs, reward, initial, terminal: vec![] };
        m.terminal = m.find_terminal_states();
        m
    }

    fn find_terminal_states(&self) -> Vec<bool> {
        (0..self.n_states())
            .map(|s| {
                (0..self.n_actions()).all(|a| {
                    let row = self.transition_row(a, s);
                    row.len() == 1 && row.idx[0] as usize == s && self.reward(a, s) == 0.0
                })
            })
            .collect()
    }

    /// Runs [`check_model`] and turns errors into [`Error::InvalidModel`].
    pub(crate) fn validated(self) -> Result<Self> {
        let report = check_model(&self);
        if report.has_errors() { Err(Error::InvalidModel { report }) } else { Ok(self) }
    }
}

/// Builds a [`Pomdp`] in code, entry by entry. Unset entries are 0; later calls override earlier ones.
///
/// ```
/// use hri_pomdp::{PomdpBuilder, Space};
/// let mut b = PomdpBuilder::new(Space::named(["left", "right"])?, Space::named(["listen", "open"])?, Space::indexed(2));
/// b.discount(0.95);
/// for s in 0..2 {
///     b.transition(0, s, s, 1.0);                // listening keeps the tiger where it is
///     b.transition(1, s, 0, 0.5).transition(1, s, 1, 0.5); // opening resets the problem
///     b.observation(0, s, s, 0.85).observation(0, s, 1 - s, 0.15);
///     b.observation(1, s, 0, 0.5).observation(1, s, 1, 0.5);
///     b.reward(0, s, -1.0);
/// }
/// b.reward(1, 0, -100.0).reward(1, 1, 10.0);
/// let model = b.build()?;
/// assert_eq!(model.n_states(), 2);
/// # Ok::<(), hri_pomdp::Error>(())
/// ```
#[derive(Clone, Debug)]
pub struct PomdpBuilder {
    states: Space,
    actions: Space,
    observations: Space,
    discount: f64,
    trans: Vec<std::collections::BTreeMap<u32, f64>>,
    obs: Vec<std::collections::BTreeMap<u32, f64>>,
    reward: Vec<f64>,
    initial: Option<Belief>,
    /// The first out-of-range index given, reported by `build`.
    bad: Option<(&'static str, usize, usize)>,
}

impl PomdpBuilder {
    /// A builder with all probabilities and rewards 0, discount 0.95 and a uniform initial belief.
    pub fn new(states: Space, actions: Space, observations: Space) -> Self {
        let (ns, na) = (states.len(), actions.len());
        PomdpBuilder {
            trans: vec![Default::default(); ns * na],
            obs: vec![Default::default(); ns * na],
            reward: vec![0.0; ns * na],
            states,
            actions,
            observations,
            discount: 0.95,
            initial: None,
            bad: None,
        }
    }

    /// The flat row of `(a, s)`, or `None` (remembering the bad index for `build`).
    fn slot(&mut self, a: usize, s: usize) -> Option<usize> {
        let (na, ns) = (self.actions.len(), self.states.len());
        let bad = if a >= na {
            Some(("action", a, na))
        } else if s >= ns {
            Some(("state", s, ns))
        } else {
            None
        };
        if let Some(b) = bad {
            self.bad.get_or_insert(b);
            return None;
        }
        Some(a * ns + s)
    }
    /// Sets the discount factor.
    pub fn discount(&mut self, discount: f64) -> &mut Self {
        self.discount = discount;
        self
    }
    /// Sets `T(next|s,a) = p`. Out-of-range indices are reported by [`build`](Self::build).
    pub fn transition(&mut self, a: usize, s: usize, next: usize, p: f64) -> &mut Self {
        if let Some(k) = self.slot(a, s) {
            self.trans[k].insert(next as u32, p);
        }
        self
    }
    /// Sets `O(o|next,a) = p`.
    pub fn observation(&mut self, a: usize, next: usize, o: usize, p: f64) -> &mut Self {
        if let Some(k) = self.slot(a, next) {
            self.obs[k].insert(o as u32, p);
        }
        self
    }
    /// Sets `R(s,a) = r`.
    pub fn reward(&mut self, a: usize, s: usize, r: f64) -> &mut Self {
        if let Some(k) = self.slot(a, s) {
            self.reward[k] = r;
        }
        self
    }
    /// Sets the initial belief (default: uniform).
    pub fn initial(&mut self, belief: Belief) -> &mut Self {
        self.initial = Some(belief);
        self
    }

    /// Checks every index and the model ([`check_model`]), and returns it.
    pub fn build(&self) -> Result<Pomdp> {
        let (ns, na, no) = (self.states.len(), self.actions.len(), self.observations.len());
        if let Some((space, index, len)) = self.bad {
            return Err(Error::OutOfRange { space, index, len });
        }
        if ns == 0 || na == 0 || no == 0 {
            return Err(Error::param(
                "spaces",
                "a POMDP needs at least one state, one action and one observation",
            ));
        }
        let check_cols = |rows: &[std::collections::BTreeMap<u32, f64>], len: usize, space| {
            for row in rows {
                if let Some((&c, _)) = row.iter().next_back()
                    && c as usize >= len
                {
                    return Err(Error::OutOfRange { space, index: c as usize, len });
                }
            }
            Ok(())
        };
        check_cols(&self.trans, ns, "state")?;
        check_cols(&self.obs, no, "observation")?;
        let to_csr = |rows: &[std::collections::BTreeMap<u32, f64>], n_cols: usize| -> Vec<SparseRows> {
            (0..na)
                .map(|a| {
                    SparseRows::from_sorted_rows(
                        n_cols,
                        rows[a * ns..(a + 1) * ns].iter().map(|r| {
                            r.iter().filter(|&(_, &p)| p != 0.0).map(|(&c, &p)| (c, p)).collect::<Vec<_>>()
                        }),
                    )
                })
                .collect()
        };
        let initial = match &self.initial {
            Some(b) if b.n_states() != ns => {
                return Err(Error::Mismatch {
                    what: "initial belief length".into(),
                    expected: ns.to_string(),
                    found: b.n_states().to_string(),
                });
            }
            Some(b) => b.clone(),
            None => Belief::uniform(ns),
        };
        Pomdp::from_parts(
            self.states.clone(),
            self.actions.clone(),
            self.observations.clone(),
            self.discount,
            to_csr(&self.trans, ns),
            to_csr(&self.obs, no),
            self.reward.clone(),
            initial,
        )
        .validated()
    }
}
