//! Conformance checking of models: library code, run over every model the tests know.

use std::fmt;

use crate::error::Location;
use crate::model::Pomdp;

/// How bad a finding is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Severity {
    /// The model is not a valid POMDP; solvers refuse it.
    Error,
    /// Legal but suspicious (for example a discount of 1).
    Warning,
}

/// Which table a finding is about.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Table {
    /// `T(s'|s,a)`, a row per action and state.
    Transition,
    /// `O(o|s',a)`, a row per action and next state.
    Observation,
    /// The initial belief.
    Start,
}

/// What a finding is about, with the numbers.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum FindingKind {
    /// A row does not sum to 1.
    RowSum {
        /// The table.
        table: Table,
        /// The action (0 for the start belief).
        action: usize,
        /// The state indexing the row (0 for the start belief).
        state: usize,
        /// Its sum.
        sum: f64,
    },
    /// A probability is negative or not finite.
    BadProbability {
        /// The table.
        table: Table,
        /// The action.
        action: usize,
        /// The row's state.
        state: usize,
        /// The column (next state or observation).
        column: usize,
        /// The value.
        value: f64,
    },
    /// A reward is not finite.
    BadReward {
        /// The action.
        action: usize,
        /// The state.
        state: usize,
    },
    /// The discount is outside `[0, 1]` or equal to 1.
    Discount {
        /// The value.
        value: f64,
    },
}

/// One problem found in a model, with a message that names the row.
#[derive(Clone, Debug, PartialEq)]
pub struct Finding {
    /// Error or warning.
    pub severity: Severity,
    /// The structured description.
    pub kind: FindingKind,
    /// The human-readable message (names actions and states).
    pub message: String,
    /// Where in the source file the offending row was last set, when known.
    pub location: Option<Location>,
}

impl fmt::Display for Finding {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let level = match self.severity {
            Severity::Error => "error",
            Severity::Warning => "warning",
        };
        match &self.location {
            Some(loc) => write!(f, "{loc}: {level}: {}", self.message),
            None => write!(f, "{level}: {}", self.message),
        }
    }
}

/// All findings of a check.
#[derive(Clone, Default, PartialEq)]
pub struct ModelReport {
    /// The findings, errors and warnings, in table order (at most [`MAX_FINDINGS`]).
    pub findings: Vec<Finding>,
    /// Findings past [`MAX_FINDINGS`], counted but not kept.
    pub omitted: usize,
    /// How many of the omitted findings are errors.
    pub omitted_errors: usize,
}

/// Findings kept in a report; a broken model can have millions, the rest are counted.
pub const MAX_FINDINGS: usize = 1000;

/// Collects findings up to [`MAX_FINDINGS`], building the message only for those it keeps.
#[derive(Default)]
pub(crate) struct Collector {
    report: ModelReport,
}

impl Collector {
    pub(crate) fn add(&mut self, severity: Severity, make: impl FnOnce() -> Finding) {
        if self.report.findings.len() < MAX_FINDINGS {
            self.report.findings.push(make());
        } else {
            self.report.omitted += 1;
            if severity == Severity::Error {
                self.report.omitted_errors += 1;
            }
        }
    }
    pub(crate) fn finish(self) -> ModelReport {
        self.report
    }
}

impl ModelReport {
    /// True if any finding is an error.
    pub fn has_errors(&self) -> bool {
        self.omitted_errors > 0 || self.findings.iter().any(|f| f.severity == Severity::Error)
    }
    /// The errors only.
    pub fn errors(&self) -> impl Iterator<Item = &Finding> {
        self.findings.iter().filter(|f| f.severity == Severity::Error)
    }
    /// The warnings only.
    pub fn warnings(&self) -> impl Iterator<Item = &Finding> {
        self.findings.iter().filter(|f| f.severity == Severity::Warning)
    }
}

impl fmt::Debug for ModelReport {
    /// The count and the first few findings: a broken model can have millions.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "ModelReport({} findings", self.findings.len() + self.omitted)?;
        for finding in self.findings.iter().take(5) {
            write!(f, "; {finding}")?;
        }
        if self.findings.len() > 5 {
            write!(f, "; ...")?;
        }
        write!(f, ")")
    }
}

impl fmt::Display for ModelReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        const SHOWN: usize = 20;
        for finding in self.findings.iter().take(SHOWN) {
            writeln!(f, "  {finding}")?;
        }
        let rest = self.findings.len().saturating_sub(SHOWN) + self.omitted;
        if rest > 0 {
            writeln!(f, "  ... and {rest} more")?;
        }
        Ok(())
    }
}

/// The tolerance on row sums used by [`check_model`].
pub const ROW_SUM_TOLERANCE: f64 = 1e-6;

/// Checks a model: every `T` and `O` row is a distribution (entries finite and `>= 0`, sum 1 within
/// [`ROW_SUM_TOLERANCE`]), rewards are finite, the discount is in `[0, 1)` (1 gives a warning).
///
/// ```
/// # let model = hri_pomdp::examples::tiger();
/// let report = hri_pomdp::check_model(&model);
/// assert!(!report.has_errors(), "{report}");
/// ```
pub fn check_model(model: &Pomdp) -> ModelReport {
    check_model_with(model, ROW_SUM_TOLERANCE)
}

/// [`check_model`] with another tolerance on row sums.
pub fn check_model_with(model: &Pomdp, tolerance: f64) -> ModelReport {
    let mut findings = Collector::default();
    let d = model.discount();
    if !(0.0..=1.0).contains(&d) {
        findings.add(Severity::Error, || Finding {
            severity: Severity::Error,
            kind: FindingKind::Discount { value: d },
            message: format!("discount is {d}; it must be in [0, 1] (1 only for solvers that take it)"),
            location: None,
        });
    } else if d == 1.0 {
        findings.add(Severity::Warning, || Finding {
            severity: Severity::Warning,
            kind: FindingKind::Discount { value: d },
            message: "discount is 1: infinite-horizon solvers need a discount below 1".into(),
            location: None,
        });
    }
    for a in 0..model.n_actions() {
        for s in 0..model.n_states() {
            check_row(model, Table::Transition, a, s, model.transition_row(a, s), tolerance, &mut findings);
        }
        for s in 0..model.n_states() {
            check_row(model, Table::Observation, a, s, model.observation_row(a, s), tolerance, &mut findings);
        }
        for s in 0..model.n_states() {
            if !model.reward(a, s).is_finite() {
                findings.add(Severity::Error, || Finding {
                    severity: Severity::Error,
                    kind: FindingKind::BadReward { action: a, state: s },
                    message: format!(
                        "reward for action `{}`, state `{}` is {}",
                        model.actions().name(a),
                        model.states().name(s),
                        model.reward(a, s)
                    ),
                    location: None,
                });
            }
        }
    }
    findings.finish()
}

/// Describes the row of a table for messages: "T row for action `a`, state `s`".
pub(crate) fn row_name(model: &Pomdp, table: Table, a: usize, s: usize) -> String {
    match table {
        Table::Transition => {
            format!("T row for action `{}`, state `{}`", model.actions().name(a), model.states().name(s))
        }
        Table::Observation => {
            format!("O row for action `{}`, next state `{}`", model.actions().name(a), model.states().name(s))
        }
        Table::Start => "start belief".to_string(),
    }
}

/// A sum shown to 10 significant digits: 0.9299999999999999 reads 0.93.
pub(crate) fn round_sum(x: f64) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let scale = 10f64.powi(9 - x.abs().log10().floor() as i32);
    (x * scale).round() / scale
}

fn check_row(
    model: &Pomdp,
    table: Table,
    a: usize,
    s: usize,
    row: crate::sparse::RowView<'_>,
    tolerance: f64,
    findings: &mut Collector,
) {
    for (c, v) in row.iter() {
        if !v.is_finite() || v < 0.0 {
            findings.add(Severity::Error, || Finding {
                severity: Severity::Error,
                kind: FindingKind::BadProbability { table, action: a, state: s, column: c, value: v },
                message: format!("{} has probability {v} in column {c}", row_name(model, table, a, s)),
                location: None,
            });
        }
    }
    let sum = row.sum();
    // The slack absorbs the rounding of sums of decimal inputs (six-digit rows that sum to 1.000001).
    if (sum - 1.0).abs() > tolerance + 1e-12 || !sum.is_finite() {
        findings.add(Severity::Error, || Finding {
            severity: Severity::Error,
            kind: FindingKind::RowSum { table, action: a, state: s, sum },
            message: if row.is_empty() {
                format!(
                    "{} is missing (sums to 0); every row must be a distribution",
                    row_name(model, table, a, s)
                )
            } else {
                format!(
                    "{} sums to {} (expected 1 within {tolerance:e})",
                    row_name(model, table, a, s),
                    round_sum(sum)
                )
            },
            location: None,
        });
    }
}
