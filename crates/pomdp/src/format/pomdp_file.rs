//! Reader and writer of Cassandra's `.pomdp` format (the input format of pomdp-solve, APPL/SARSOP, ZMDP).
//!
//! This file is long because it is one grammar: the reader follows pomdp-solve's parser production by
//! production, each with the error that names file, line, column and what was expected, and the writer
//! must emit exactly what the reader reads back.
//!
//! The reader takes the format as pomdp-solve's parser does (SARSOP's has the same grammar), in the order
//! `preamble start? (T | O | R)*`:
//! - the preamble, in any order: `discount:` and `values: reward|cost` (both required, as there),
//!   `states:` / `actions:` / `observations:` as a count or a list of names (the format's 16 keywords are not
//!   names);
//! - `start:` as a probability vector, `uniform` or a state name, or `start include:` / `start exclude:` a
//!   list of states (uniform over them); uniform when absent;
//! - `T:`, `O:` and `R:` in all their forms: single entries, rows and whole matrices, `*` wildcards,
//!   `uniform` and (for T matrices) `identity`, `reset` rows (T) (the row is the start belief), states, actions and
//!   observations by name or index;
//! - comments (`#` to end of line), spaces, tabs and newlines anywhere between tokens, none needed between
//!   tokens that the scanner tells apart (`R:*:*:*:*-1`); signs are tokens of their own (`- 5`);
//! - row sums within [`ParseOptions::tolerance`] of 1 as they are, within
//!   [`ParseOptions::renormalise_within`] (pomdp-solve's and SARSOP's 1e-5) renormalised with a warning;
//! - rewards that depend on the next state and the observation, reduced to the expected `R(s,a)`.
//!
//! Later entries override earlier ones, as the format specifies. Errors name the file, line and column,
//! what was found and what was expected; limits in [`ParseOptions`] bound the memory any input can make
//! the reader allocate.

use std::collections::HashMap;
use std::io::Write;
use std::path::Path;
use std::rc::Rc;

use crate::belief::Belief;
use crate::check::{Finding, FindingKind, ModelReport, Severity, Table, check_model_with, row_name};
use crate::error::{Error, Location, ParseError, Result};
use crate::format::lexer::{Lexer, Tok, Token};
use crate::model::Pomdp;
use crate::space::Space;
use crate::sparse::SparseRows;

/// Limits and tolerances of the reader.
#[derive(Clone, Debug, PartialEq)]
pub struct ParseOptions {
    /// Most states a file may declare.
    pub max_states: usize,
    /// Most actions a file may declare.
    pub max_actions: usize,
    /// Most observations a file may declare.
    pub max_observations: usize,
    /// Most table entries the reader may hold at once (T and O together, before and after resolution);
    /// about 12 bytes each.
    pub max_entries: usize,
    /// Most rows, `states x actions`, per table (T and O each); about 100 bytes each while reading.
    pub max_rows: usize,
    /// Row sums (T rows, O rows, the start vector) within this of 1 are taken as they are.
    pub tolerance: f64,
    /// Row sums farther from 1 than [`tolerance`](Self::tolerance) but within this are renormalised, each
    /// with a warning that names the row ([`Loaded::warnings`]); farther still, the file is refused.
    /// pomdp-solve and SARSOP accept sums within 1e-5 (their `EPSILON`), so that is the default;
    /// [`ParseOptions::strict`] sets it to the tolerance, for authors checking their own files.
    pub renormalise_within: f64,
}

impl Default for ParseOptions {
    fn default() -> Self {
        ParseOptions {
            max_states: 10_000_000,
            max_actions: 100_000,
            max_observations: 1_000_000,
            max_entries: 200_000_000,
            max_rows: 20_000_000,
            tolerance: crate::check::ROW_SUM_TOLERANCE,
            renormalise_within: REFERENCE_ROW_SUM_TOLERANCE,
        }
    }
}

/// How far from 1 pomdp-solve and SARSOP let a row sum be (`EPSILON 0.00001` in both parsers).
pub const REFERENCE_ROW_SUM_TOLERANCE: f64 = 1e-5;

impl ParseOptions {
    /// Row sums within [`ROW_SUM_TOLERANCE`](crate::check::ROW_SUM_TOLERANCE) (1e-6) of 1 or the file is
    /// refused: nothing renormalised. For authors checking their own files (`hri pomdp ... --strict`).
    pub fn strict() -> Self {
        ParseOptions { renormalise_within: crate::check::ROW_SUM_TOLERANCE, ..Self::default() }
    }

    /// Checks the options; the error names the bad field.
    pub fn check(&self) -> Result<()> {
        if !(self.tolerance >= 0.0 && self.tolerance < 1.0) {
            return Err(Error::param("tolerance", format!("{} is not in [0, 1)", self.tolerance)));
        }
        if !(self.renormalise_within >= self.tolerance && self.renormalise_within < 1.0) {
            return Err(Error::param(
                "renormalise_within",
                format!("{} is not in [tolerance = {}, 1)", self.renormalise_within, self.tolerance),
            ));
        }
        Ok(())
    }

    /// Small limits, for fuzzing and untrusted input.
    pub fn small() -> Self {
        ParseOptions {
            max_states: 10_000,
            max_actions: 1_000,
            max_observations: 10_000,
            max_entries: 5_000_000,
            max_rows: 1_000_000,
            ..Self::default()
        }
    }
}

const STAR: u32 = u32::MAX;

/// A model read from a file, with what the reader noticed and accepted.
#[derive(Clone, Debug)]
pub struct Loaded {
    /// The model.
    pub model: Pomdp,
    /// Warnings: rows renormalised because their sums were off by more than [`ParseOptions::tolerance`] but
    /// within [`ParseOptions::renormalise_within`] (each named, with its line), and the model's own warnings
    /// ([`check_model`](crate::check_model)'s, such as a discount of 1). Never errors: those refuse the file.
    pub warnings: ModelReport,
}

/// How a row sum is taken.
#[derive(Clone, Copy, Debug, PartialEq)]
enum SumVerdict {
    Exact,
    Renormalise,
    Refuse,
}

/// Reads a model from a `.pomdp` file (its warnings dropped: [`load_pomdp_path`] keeps them).
pub fn read_pomdp_path(path: &Path, opts: &ParseOptions) -> Result<Pomdp> {
    load_pomdp_path(path, opts).map(|l| l.model)
}

/// Reads a model from the text of a `.pomdp` file; `file` names it in error messages (its warnings dropped:
/// [`load_pomdp_str`] keeps them).
pub fn read_pomdp_str(src: &str, file: Option<&str>, opts: &ParseOptions) -> Result<Pomdp> {
    load_pomdp_str(src, file, opts).map(|l| l.model)
}

/// Reads a model from a `.pomdp` file, with the reader's warnings.
pub fn load_pomdp_path(path: &Path, opts: &ParseOptions) -> Result<Loaded> {
    let bytes = std::fs::read(path).map_err(|e| Error::io_read(path, e))?;
    let name = path.display().to_string();
    let text = String::from_utf8_lossy(&bytes);
    load_pomdp_str(&text, Some(&name), opts)
}

/// Reads a model from the text of a `.pomdp` file, with the reader's warnings; `file` names it in messages.
pub fn load_pomdp_str(src: &str, file: Option<&str>, opts: &ParseOptions) -> Result<Loaded> {
    opts.check()?;
    let mut p = Parser::new(src, file, opts);
    p.parse()?;
    p.finish()
}

struct Decl {
    n: usize,
    names: Option<Vec<String>>,
    lookup: HashMap<String, u32>,
}

impl Decl {
    fn space(&self) -> Space {
        match &self.names {
            Some(names) => Space::named(names.iter().cloned()).unwrap_or_else(|_| Space::indexed(self.n)),
            None => Space::indexed(self.n),
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Base {
    Zero,
    Const(f64),
    Start,
}

#[derive(Clone, Debug)]
struct Row {
    base: Base,
    entries: Vec<(u32, f64)>,
    line: u32,
}

impl Row {
    fn new() -> Self {
        Row { base: Base::Zero, entries: Vec::new(), line: 0 }
    }
}

#[derive(Clone, Debug)]
enum Body {
    Value(f64),
    /// One value per observation.
    Row(Rc<[f64]>),
    /// `|S| x |O|` values, by next state then observation.
    Matrix(Rc<[f64]>),
}

#[derive(Clone, Debug)]
struct Rule {
    seq: u32,
    obs: u32,
    body: Body,
}

#[derive(Default, Debug)]
struct Bucket {
    by_next: HashMap<u32, Vec<Rule>>,
    any_next: Vec<Rule>,
    last_seq: u32,
}

#[derive(Clone, Debug)]
enum Start {
    Vector(Vec<f64>),
    Uniform,
    Include(Vec<u32>),
    Exclude(Vec<u32>),
}

struct Parser<'a> {
    lx: Lexer<'a>,
    opts: &'a ParseOptions,
    discount: Option<f64>,
    /// `values:` given (`reward` or `cost`); pomdp-solve and SARSOP require it.
    values: bool,
    sign: f64,
    phase: Phase,
    /// The token that ended the preamble (`start` or the first T, O or R), for errors about what it lacked.
    preamble_end: Option<Token<'a>>,
    states: Option<Decl>,
    actions: Option<Decl>,
    observations: Option<Decl>,
    start: Option<(Start, Token<'a>)>,
    trans: Vec<Row>,
    obs: Vec<Row>,
    rewards: HashMap<(u32, u32), Bucket>,
    seq: u32,
    entries: usize,
    tables_started: bool,
}

/// Where the parser is in the file: pomdp-solve's grammar is `preamble start? (T | O | R)*`.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Phase {
    Preamble,
    /// After `start`.
    Start,
    /// After the first T, O or R entry.
    Tables,
}

/// The words pomdp-solve's and SARSOP's scanner reads as keywords (case-sensitive); they cannot be names.
const RESERVED: [&str; 16] = [
    "discount",
    "values",
    "states",
    "actions",
    "observations",
    "T",
    "O",
    "R",
    "uniform",
    "identity",
    "reward",
    "cost",
    "start",
    "include",
    "exclude",
    "reset",
];

#[derive(Clone, Copy, PartialEq)]
enum Which {
    States,
    Actions,
    Observations,
}

impl Which {
    fn word(self) -> &'static str {
        match self {
            Which::States => "states",
            Which::Actions => "actions",
            Which::Observations => "observations",
        }
    }
    fn singular(self) -> &'static str {
        match self {
            Which::States => "state",
            Which::Actions => "action",
            Which::Observations => "observation",
        }
    }
    /// "a state", "an action", "an observation".
    fn a(self) -> &'static str {
        match self {
            Which::States => "a state",
            Which::Actions => "an action",
            Which::Observations => "an observation",
        }
    }
}

fn is_statement_keyword(w: &str) -> bool {
    matches!(w, "discount" | "values" | "states" | "actions" | "observations" | "T" | "O" | "R")
}

impl<'a> Parser<'a> {
    fn new(src: &'a str, file: Option<&'a str>, opts: &'a ParseOptions) -> Self {
        Parser {
            lx: Lexer::new(src, file),
            opts,
            discount: None,
            values: false,
            sign: 1.0,
            phase: Phase::Preamble,
            preamble_end: None,
            states: None,
            actions: None,
            observations: None,
            start: None,
            trans: Vec::new(),
            obs: Vec::new(),
            rewards: HashMap::new(),
            seq: 0,
            entries: 0,
            tables_started: false,
        }
    }

    fn err<T>(&self, t: &Token<'_>, expected: impl Into<String>) -> Result<T> {
        Err(self.lx.error(t, expected, None).into())
    }

    fn err_hint<T>(&self, t: &Token<'_>, expected: impl Into<String>, hint: impl Into<String>) -> Result<T> {
        Err(self.lx.error(t, expected, Some(hint.into())).into())
    }

    fn expect_colon(&mut self) -> Result<()> {
        let t = self.lx.next();
        if t.tok == Tok::Colon { Ok(()) } else { self.err(&t, "`:`") }
    }

    /// True when the next tokens begin a statement (a keyword followed by `:`, or `start` ...).
    fn at_statement(&mut self) -> bool {
        let t0 = self.lx.peek(0);
        match t0.tok {
            Tok::Eof => true,
            Tok::Word("start") => {
                matches!(self.lx.peek(1).tok, Tok::Colon | Tok::Word("include") | Tok::Word("exclude"))
            }
            Tok::Word(w) if is_statement_keyword(w) => self.lx.peek(1).tok == Tok::Colon,
            _ => false,
        }
    }

    /// Checks that a preamble item (`discount:`, `values:`, `states:`, ...) comes where the grammar has it.
    fn in_preamble(&self, kw: &Token<'a>) -> Result<()> {
        if self.phase == Phase::Preamble {
            return Ok(());
        }
        let after = if self.phase == Phase::Start { "`start`" } else { "the first T, O or R entry" };
        self.err_hint(
            kw,
            if self.phase == Phase::Start { "`T:`, `O:` or `R:` after `start`" } else { "`T:`, `O:` or `R:`" },
            format!(
                "the preamble (discount, values, states, actions, observations) comes first, then `start`, then \
                 the T, O and R entries; move this line above {after}"
            ),
        )
    }

    /// Ends the preamble at `t` (a `start` or the first table entry).
    fn end_preamble(&mut self, t: &Token<'a>, phase: Phase) {
        if self.preamble_end.is_none() {
            self.preamble_end = Some(*t);
        }
        self.phase = phase;
    }

    fn parse(&mut self) -> Result<()> {
        loop {
            let t = self.lx.next();
            match t.tok {
                Tok::Eof => return Ok(()),
                Tok::Word("discount") => {
                    self.in_preamble(&t)?;
                    self.expect_colon()?;
                    let v = self.lx.peek(0);
                    match self.number() {
                        Ok(value) if (0.0..=1.0).contains(&value) => self.discount = Some(value),
                        _ => return self.err(&v, "a discount factor in [0, 1]"),
                    }
                }
                Tok::Word("values") => {
                    self.in_preamble(&t)?;
                    self.expect_colon()?;
                    let v = self.lx.next();
                    self.sign = match v.tok {
                        Tok::Word("reward") => 1.0,
                        Tok::Word("cost") => -1.0,
                        _ => return self.err(&v, "`reward` or `cost`"),
                    };
                    self.values = true;
                }
                Tok::Word("states") => self.declaration(t, Which::States)?,
                Tok::Word("actions") => self.declaration(t, Which::Actions)?,
                Tok::Word("observations") => self.declaration(t, Which::Observations)?,
                Tok::Word("start") => self.start_statement(t)?,
                Tok::Word("T") => {
                    self.expect_colon()?;
                    self.ensure_tables(&t)?;
                    self.table_statement(Table::Transition)?;
                }
                Tok::Word("O") => {
                    self.expect_colon()?;
                    self.ensure_tables(&t)?;
                    self.table_statement(Table::Observation)?;
                }
                Tok::Word("R") => {
                    self.expect_colon()?;
                    self.ensure_tables(&t)?;
                    self.reward_statement()?;
                }
                Tok::Num { .. } | Tok::Minus | Tok::Plus => {
                    return self.err_hint(
                        &t,
                        "a statement (`T:`, `O:`, `R:`, `start:`, ...)",
                        "a row or matrix above has more numbers than the model's sizes allow",
                    );
                }
                _ => {
                    return self.err(
                        &t,
                        "a statement (`discount:`, `values:`, `states:`, `actions:`, `observations:`, \
                         `start:`, `T:`, `O:` or `R:`)",
                    );
                }
            }
        }
    }

    fn declaration(&mut self, kw: Token<'a>, which: Which) -> Result<()> {
        self.in_preamble(&kw)?;
        self.expect_colon()?;
        if self.decl(which).is_some() {
            return self.err_hint(
                &kw,
                "each of `states:`, `actions:`, `observations:` once",
                "declared twice (pomdp-solve would add the second list to the first; say it once)",
            );
        }
        let limit = match which {
            Which::States => self.opts.max_states,
            Which::Actions => self.opts.max_actions,
            Which::Observations => self.opts.max_observations,
        };
        let first = self.lx.peek(0);
        let decl = match first.tok {
            Tok::Num { int: Some(n), .. } => {
                self.lx.next();
                let n = n as usize;
                if n == 0 || n > limit {
                    return self.err_hint(
                        &first,
                        format!("a number of {} between 1 and {limit}", which.word()),
                        "the limit is ParseOptions::max_".to_string() + which.word(),
                    );
                }
                Decl { n, names: None, lookup: HashMap::new() }
            }
            Tok::Word(w) if RESERVED.contains(&w) => {
                let hint = if self.at_statement() {
                    format!("`{}:` is empty", which.word())
                } else {
                    format!("`{w}` is a keyword of the format and cannot be a name")
                };
                return self.err_hint(
                    &first,
                    format!("a number of {} or a list of names", which.word()),
                    hint,
                );
            }
            Tok::Word(_) => {
                let mut names = Vec::new();
                let mut lookup = HashMap::new();
                while let Tok::Word(w) = self.lx.peek(0).tok {
                    if RESERVED.contains(&w) {
                        // The keyword ends the list, as in the reference grammar; if a `:` does not follow,
                        // the next statement says so. A keyword meant as a name gets its own hint.
                        if self.at_statement() {
                            break;
                        }
                        let t = self.lx.next();
                        return self.err_hint(
                            &t,
                            format!("{} name", which.a()),
                            format!(
                                "`{w}` is a keyword of the format and cannot be a name (pomdp-solve and \
                                 SARSOP read it as the keyword); rename it"
                            ),
                        );
                    }
                    // The lexer makes a `Word` only of a valid name (a letter, then letters, digits, `_`, `-`).
                    let t = self.lx.next();
                    if lookup.insert(w.to_string(), names.len() as u32).is_some() {
                        return self.err_hint(
                            &t,
                            format!("a new {} name", which.singular()),
                            "declared twice",
                        );
                    }
                    if names.len() >= limit {
                        return self.err(&t, format!("at most {limit} {}", which.word()));
                    }
                    names.push(w.to_string());
                }
                Decl { n: names.len(), names: Some(names), lookup }
            }
            _ => return self.err(&first, format!("a number of {} or a list of names", which.word())),
        };
        match which {
            Which::States => self.states = Some(decl),
            Which::Actions => self.actions = Some(decl),
            Which::Observations => self.observations = Some(decl),
        }
        Ok(())
    }

    /// The declaration of states, actions or observations, once read.
    fn decl(&self, which: Which) -> &Option<Decl> {
        match which {
            Which::States => &self.states,
            Which::Actions => &self.actions,
            Which::Observations => &self.observations,
        }
    }

    fn n(&self, which: Which) -> usize {
        self.decl(which).as_ref().map_or(0, |d| d.n)
    }

    fn ensure_tables(&mut self, t: &Token<'a>) -> Result<()> {
        if self.tables_started {
            return Ok(());
        }
        self.end_preamble(t, Phase::Tables);
        for which in [Which::States, Which::Actions, Which::Observations] {
            if self.n(which) == 0 {
                return self.err_hint(
                    t,
                    format!("`{}:` before the first T, O or R entry", which.word()),
                    "declare states, actions and observations in the preamble",
                );
            }
        }
        let rows = self.n(Which::States).saturating_mul(self.n(Which::Actions));
        if rows > self.opts.max_rows {
            return self.err_hint(
                t,
                "a model within the reader's limits",
                format!(
                    "{} states x {} actions = {rows} rows exceed ParseOptions::max_rows = {}",
                    self.n(Which::States),
                    self.n(Which::Actions),
                    self.opts.max_rows
                ),
            );
        }
        self.trans = vec![Row::new(); rows];
        self.obs = vec![Row::new(); rows];
        self.tables_started = true;
        Ok(())
    }

    /// A state, action or observation reference: `*`, an index or a name.
    fn reference(&mut self, which: Which) -> Result<u32> {
        let t = self.lx.next();
        let n = self.n(which);
        match t.tok {
            Tok::Star => Ok(STAR),
            Tok::Num { int: Some(i), .. } if (i as usize) < n => Ok(i as u32),
            Tok::Num { int: Some(i), .. } => self.err_hint(
                &t,
                format!("{} index below {n}", which.a()),
                format!("{} {i} does not exist; indices start at 0", which.singular()),
            ),
            Tok::Word(w) => match self.decl(which).as_ref().and_then(|d| d.lookup.get(w)) {
                Some(&i) => Ok(i),
                None => self.err_hint(
                    &t,
                    format!("{} (name, index or `*`)", which.a()),
                    format!("no {} is named `{w}`", which.singular()),
                ),
            },
            Tok::Minus | Tok::Plus => {
                self.err_hint(&t, format!("{} (name, index or `*`)", which.a()), "indices take no sign")
            }
            _ => self.err(&t, format!("{} (name, index or `*`)", which.a())),
        }
    }

    /// A probability: an unsigned number in [0, 1], as the reference grammar's `prob`.
    fn prob(&mut self) -> Result<f64> {
        let t = self.lx.next();
        match t.tok {
            Tok::Num { value, .. } if (0.0..=1.0).contains(&value) => Ok(value),
            Tok::Minus | Tok::Plus => self.err_hint(
                &t,
                "a probability (a number in [0, 1])",
                "probabilities take no sign in this format",
            ),
            _ => self.err(&t, "a probability (a number in [0, 1])"),
        }
    }

    /// A number with an optional sign (`-5`, `- 5` and `+5` alike), as the reference grammar's `number`.
    fn number(&mut self) -> Result<f64> {
        let t = self.lx.next();
        let (sign, t) = match t.tok {
            Tok::Minus => (-1.0, self.lx.next()),
            Tok::Plus => (1.0, self.lx.next()),
            _ => (1.0, t),
        };
        match t.tok {
            Tok::Num { value, .. } => Ok(sign * value),
            _ => self.err(&t, "a number"),
        }
    }

    fn probs(&mut self, count: usize, what: &str) -> Result<Vec<f64>> {
        self.check_alloc(count)?;
        let mut v = Vec::with_capacity(count);
        for k in 0..count {
            let t = self.lx.peek(0);
            match t.tok {
                Tok::Num { value, .. } if (0.0..=1.0).contains(&value) => {
                    self.lx.next();
                    v.push(value);
                }
                Tok::Num { .. } => return self.err(&t, "a probability (a number in [0, 1])"),
                Tok::Minus | Tok::Plus => {
                    return self.err_hint(
                        &t,
                        "a probability (a number in [0, 1])",
                        "probabilities take no sign in this format",
                    );
                }
                _ => {
                    return self.err_hint(
                        &t,
                        format!("{count} probabilities ({what})"),
                        format!("only {k} were given"),
                    );
                }
            }
        }
        Ok(v)
    }

    fn numbers(&mut self, count: usize, what: &str) -> Result<Vec<f64>> {
        self.check_alloc(count)?;
        let mut v = Vec::with_capacity(count);
        for k in 0..count {
            let t = self.lx.peek(0);
            match t.tok {
                Tok::Num { .. } | Tok::Minus | Tok::Plus => v.push(self.number()?),
                _ => {
                    return self.err_hint(
                        &t,
                        format!("{count} numbers ({what})"),
                        format!("only {k} were given"),
                    );
                }
            }
        }
        Ok(v)
    }

    fn check_alloc(&self, more: usize) -> Result<()> {
        if self.entries.saturating_add(more) > self.opts.max_entries {
            let t = self.lx.last();
            return self.err_hint(
                &t,
                "a model within the reader's limits",
                format!("more than ParseOptions::max_entries = {} table entries", self.opts.max_entries),
            );
        }
        Ok(())
    }

    fn start_statement(&mut self, kw: Token<'a>) -> Result<()> {
        if self.start.is_some() {
            return self.err_hint(&kw, "a single `start` statement", "the start belief is given twice");
        }
        if self.phase != Phase::Preamble {
            return self.err_hint(
                &kw,
                "`T:`, `O:` or `R:`",
                "`start` comes right after the preamble, before the first T, O or R entry",
            );
        }
        self.end_preamble(&kw, Phase::Start);
        let ns = self.n(Which::States);
        if ns == 0 {
            return self.err_hint(&kw, "`states:` before `start:`", "declare the states first");
        }
        let next = self.lx.next();
        let spec = match next.tok {
            Tok::Colon => {
                let t = self.lx.peek(0);
                match t.tok {
                    Tok::Word("uniform") => {
                        self.lx.next();
                        Start::Uniform
                    }
                    Tok::Num { int, .. } => {
                        if ns > 1
                            && let Some(i) = int
                            && !matches!(self.lx.peek(1).tok, Tok::Num { .. })
                        {
                            // `start: 3`: pomdp-solve reads a one-entry vector and refuses it; so do we,
                            // saying what was probably meant.
                            let after = self.lx.peek(1);
                            return self.err_hint(
                                &after,
                                format!("{ns} probabilities (the start vector, one per state)"),
                                format!(
                                    "for the single state {i} write `start include: {i}` (a number after \
                                     `start:` begins a probability vector)"
                                ),
                            );
                        }
                        Start::Vector(self.probs(ns, "one per state")?)
                    }
                    Tok::Word(w) if RESERVED.contains(&w) => {
                        return self.err(&t, "a start vector, `uniform` or a state name");
                    }
                    Tok::Word(_) => Start::Include(vec![self.reference(Which::States)?]),
                    _ => return self.err(&t, "a start vector, `uniform` or a state"),
                }
            }
            Tok::Word(w @ ("include" | "exclude")) => {
                self.expect_colon()?;
                let mut list = Vec::new();
                while !self.at_statement() {
                    let t = self.lx.peek(0);
                    let r = self.reference(Which::States)?;
                    if r == STAR {
                        // pomdp-solve's `state` takes `*` here but then writes outside its belief array.
                        return self.err_hint(
                            &t,
                            "a state (name or index)",
                            "`*` is not defined in a start list; for every state write `start: uniform`",
                        );
                    }
                    list.push(r);
                    if list.len() > 2 * ns + 16 {
                        list.sort_unstable();
                        list.dedup();
                    }
                }
                if list.is_empty() {
                    let t = self.lx.peek(0);
                    return self.err(&t, "at least one state");
                }
                if w == "include" { Start::Include(list) } else { Start::Exclude(list) }
            }
            _ => return self.err(&next, "`:`, `include:` or `exclude:` after `start`"),
        };
        self.start = Some((spec, kw));
        Ok(())
    }

    fn each(n: usize, r: u32) -> std::ops::Range<usize> {
        if r == STAR { 0..n } else { r as usize..r as usize + 1 }
    }

    fn touch(&mut self, table: Table, a: usize, s: usize, line: u32) -> &mut Row {
        let ns = self.n(Which::States);
        let rows = if table == Table::Transition { &mut self.trans } else { &mut self.obs };
        let row = &mut rows[a * ns + s];
        row.line = line;
        row
    }

    /// Sets one entry (`col` may be `*`: the whole row) in every row the wildcards select. Keeps
    /// `self.entries`, the live entry count the limits apply to, exact.
    fn set_entry(&mut self, table: Table, a: u32, s: u32, col: u32, p: f64, line: u32) -> Result<()> {
        let (na, ns) = (self.n(Which::Actions), self.n(Which::States));
        let width = if table == Table::Transition { ns } else { self.n(Which::Observations) };
        let (mut added, mut removed) = (0usize, 0usize);
        for a in Self::each(na, a) {
            for s in Self::each(ns, s) {
                let row = self.touch(table, a, s, line);
                if col == STAR {
                    removed += row.entries.len();
                    row.base = Base::Const(p);
                    row.entries.clear();
                } else {
                    row.entries.push((col, p));
                    added += 1;
                    if row.entries.len() > 2 * width + 16 {
                        let before = row.entries.len();
                        compact(&mut row.entries);
                        removed += before - row.entries.len();
                    }
                }
            }
            self.entries = (self.entries + added).saturating_sub(removed);
            (added, removed) = (0, 0);
            self.check_alloc(0)?;
        }
        Ok(())
    }

    /// Replaces whole rows (a base and optional explicit values) in every row the wildcards select.
    fn set_row(
        &mut self,
        table: Table,
        a: u32,
        s: u32,
        base: Base,
        values: Option<&[f64]>,
        line: u32,
    ) -> Result<()> {
        let (na, ns) = (self.n(Which::Actions), self.n(Which::States));
        let (mut added, mut removed) = (0usize, 0usize);
        for a in Self::each(na, a) {
            for s in Self::each(ns, s) {
                let row = self.touch(table, a, s, line);
                removed += row.entries.len();
                row.base = base;
                row.entries.clear();
                if let Some(values) = values {
                    row.entries.extend(
                        values.iter().enumerate().filter(|&(_, &p)| p != 0.0).map(|(c, &p)| (c as u32, p)),
                    );
                    added += row.entries.len();
                }
            }
            self.entries = (self.entries + added).saturating_sub(removed);
            (added, removed) = (0, 0);
            self.check_alloc(0)?;
        }
        Ok(())
    }

    /// `T:` or `O:`: an entry, a row (`uniform`, `reset` for T, or numbers) or a whole matrix (`uniform`,
    /// `identity`, or numbers). O rows are indexed by the next state and run over observations.
    fn table_statement(&mut self, table: Table) -> Result<()> {
        let ns = self.n(Which::States);
        let transition = table == Table::Transition;
        let (cols, width) =
            if transition { (Which::States, ns) } else { (Which::Observations, self.n(Which::Observations)) };
        let a = self.reference(Which::Actions)?;
        let line = self.lx.peek(0).line;
        if self.lx.peek(0).tok == Tok::Colon {
            self.lx.next();
            let s = self.reference(Which::States)?;
            if self.lx.peek(0).tok == Tok::Colon {
                self.lx.next();
                let c = self.reference(cols)?;
                let p = self.prob()?;
                return self.set_entry(table, a, s, c, p, line);
            }
            let t = self.lx.peek(0);
            return match t.tok {
                Tok::Word("uniform") => {
                    self.lx.next();
                    self.set_row(table, a, s, Base::Const(1.0 / width as f64), None, line)
                }
                Tok::Word("reset") if transition => {
                    self.lx.next();
                    self.set_row(table, a, s, Base::Start, None, line)
                }
                Tok::Num { .. } | Tok::Minus | Tok::Plus => {
                    let what = if transition {
                        "a transition row: one per next state"
                    } else {
                        "an observation row: one per observation"
                    };
                    let row = self.probs(width, what)?;
                    self.set_row(table, a, s, Base::Zero, Some(&row), line)
                }
                _ if transition => {
                    self.err(&t, "`:` and a next state, `uniform`, `reset` or a row of probabilities")
                }
                _ => self.err(&t, "`:` and an observation, `uniform` or a row of probabilities"),
            };
        }
        let t = self.lx.peek(0);
        match t.tok {
            Tok::Word("uniform") => {
                self.lx.next();
                self.set_row(table, a, STAR, Base::Const(1.0 / width as f64), None, line)
            }
            Tok::Word("identity") if transition => {
                self.lx.next();
                for s in 0..ns {
                    self.set_row(table, a, s as u32, Base::Zero, None, line)?;
                    self.set_entry(table, a, s as u32, s as u32, 1.0, line)?;
                }
                Ok(())
            }
            Tok::Num { .. } | Tok::Minus | Tok::Plus => self.matrix(table, a, width, line),
            _ if transition => {
                self.err(&t, "`:` and a state, `uniform`, `identity` or a matrix of probabilities")
            }
            Tok::Word("identity") => self.err_hint(
                &t,
                "`:` and a state, `uniform` or a matrix of probabilities",
                "`identity` is for T matrices only (pomdp-solve and SARSOP refuse it for O); write the matrix",
            ),
            _ => self.err(&t, "`:` and a state, `uniform` or a matrix of probabilities"),
        }
    }

    /// A whole matrix, one row per state, for one action (or all).
    fn matrix(&mut self, table: Table, a: u32, width: usize, line: u32) -> Result<()> {
        let ns = self.n(Which::States);
        let what = if table == Table::Transition { "one per next state" } else { "one per observation" };
        for s in 0..ns {
            let row = self.probs(width, &format!("row {s} of the matrix, {what}"))?;
            self.set_row(table, a, s as u32, Base::Zero, Some(&row), line)?;
        }
        Ok(())
    }

    fn reward_statement(&mut self) -> Result<()> {
        let (ns, no) = (self.n(Which::States), self.n(Which::Observations));
        let a = self.reference(Which::Actions)?;
        self.expect_colon()?;
        let s = self.reference(Which::States)?;
        self.seq += 1;
        let seq = self.seq;
        let (next, rule) = if self.lx.peek(0).tok == Tok::Colon {
            self.lx.next();
            let next = self.reference(Which::States)?;
            if self.lx.peek(0).tok == Tok::Colon {
                self.lx.next();
                let o = self.reference(Which::Observations)?;
                let v = self.number()?;
                (next, Rule { seq, obs: o, body: Body::Value(v) })
            } else {
                let row = self.numbers(no, "rewards, one per observation")?;
                self.entries = self.entries.saturating_add(row.len());
                (next, Rule { seq, obs: STAR, body: Body::Row(row.into()) })
            }
        } else {
            let m = self.numbers(
                ns.saturating_mul(no),
                "a reward matrix: a row per next state, a column per observation",
            )?;
            self.entries = self.entries.saturating_add(m.len());
            (STAR, Rule { seq, obs: STAR, body: Body::Matrix(m.into()) })
        };
        let bucket = self.rewards.entry((a, s)).or_default();
        bucket.last_seq = seq;
        if next == STAR {
            bucket.any_next.push(rule)
        } else {
            bucket.by_next.entry(next).or_default().push(rule)
        }
        self.entries = self.entries.saturating_add(1);
        self.check_alloc(0)
    }

    /// A name for messages: the declared one, else the index.
    fn name_of(&self, which: Which, i: usize) -> String {
        let names = self.decl(which).as_ref().and_then(|d| d.names.as_ref());
        names.and_then(|n| n.get(i)).cloned().unwrap_or_else(|| i.to_string())
    }

    /// How a row whose sum is `sum` is taken: as it is, renormalised (with a warning), or refused.
    fn judge_sum(&self, sum: f64) -> SumVerdict {
        let off = (sum - 1.0).abs();
        // The slack absorbs the rounding of sums of decimal inputs (six-digit rows that sum to 1.000001).
        if off <= self.opts.tolerance + 1e-12 {
            SumVerdict::Exact
        } else if off <= self.opts.renormalise_within + 1e-12 && sum.is_finite() {
            SumVerdict::Renormalise
        } else {
            SumVerdict::Refuse
        }
    }

    fn renormalised_message(&self, what: &str, sum: f64) -> String {
        format!(
            "{what} sums to {}: renormalised (within {:e} of 1, which pomdp-solve and SARSOP accept; the strict \
             reading refuses sums beyond {:e})",
            crate::check::round_sum(sum),
            self.opts.renormalise_within,
            self.opts.tolerance
        )
    }

    fn finish(self) -> Result<Loaded> {
        for which in [Which::States, Which::Actions, Which::Observations] {
            if self.n(which) == 0 {
                return Err(Error::Parse(ParseError {
                    location: self.end_location(),
                    found: "end of file".into(),
                    expected: format!("a `{}:` declaration", which.word()),
                    hint: (which == Which::Observations).then(|| {
                        "a file without observations is an MDP, which pomdp-solve reads but this POMDP reader \
                         does not; declare `observations:`"
                            .into()
                    }),
                }));
            }
        }
        // pomdp-solve and SARSOP refuse a file without `discount:` or `values:`.
        for (missing, what, add) in [
            (self.discount.is_none(), "discount", "`discount: 0.95` (the discount factor)"),
            (!self.values, "values", "`values: reward` (or `values: cost`)"),
        ] {
            if missing {
                return Err(Error::Parse(ParseError {
                    location: self.preamble_end.map_or_else(|| self.end_location(), |t| self.lx.location(&t)),
                    found: self.preamble_end.map_or_else(
                        || "end of file".into(),
                        |t| format!("{} before any `{what}:`", t.describe()),
                    ),
                    expected: format!("a `{what}:` line in the preamble"),
                    hint: Some(format!("add {add} at the top; pomdp-solve and SARSOP require it")),
                }));
            }
        }
        let (ns, na, no) = (self.n(Which::States), self.n(Which::Actions), self.n(Which::Observations));
        let mut findings = Vec::new();
        let mut warnings = crate::check::Collector::default();

        // The start belief.
        let mut start_dense: Vec<f64> = match self.start.as_ref().map(|(s, _)| s) {
            None | Some(Start::Uniform) => vec![1.0 / ns as f64; ns],
            Some(Start::Vector(v)) => v.clone(),
            Some(Start::Include(list)) => {
                let mut v = vec![0.0; ns];
                for &s in list {
                    v[s as usize] = 1.0;
                }
                normalise(&mut v);
                v
            }
            Some(Start::Exclude(list)) => {
                let mut v = vec![1.0; ns];
                for &s in list {
                    v[s as usize] = 0.0;
                }
                normalise(&mut v);
                v
            }
        };
        let start_sum: f64 = start_dense.iter().sum();
        let start_verdict = self.judge_sum(start_sum);
        if start_verdict == SumVerdict::Renormalise {
            warnings.add(Severity::Warning, || Finding {
                severity: Severity::Warning,
                kind: FindingKind::RowSum { table: Table::Start, action: 0, state: 0, sum: start_sum },
                message: self.renormalised_message("start belief", start_sum),
                location: self.start.as_ref().map(|(_, t)| self.lx.location(t)),
            });
        }
        if start_verdict == SumVerdict::Refuse {
            findings.push(Finding {
                severity: Severity::Error,
                kind: FindingKind::RowSum { table: Table::Start, action: 0, state: 0, sum: start_sum },
                message: format!(
                    "start belief sums to {} (expected 1 within {:e})",
                    crate::check::round_sum(start_sum),
                    self.opts.renormalise_within
                ),
                location: self.start.as_ref().map(|(_, t)| self.lx.location(t)),
            });
        }
        let pairs: Vec<(u32, f64)> =
            start_dense.iter().enumerate().filter(|&(_, &p)| p > 0.0).map(|(s, &p)| (s as u32, p)).collect();
        let initial = if (start_sum - 1.0).abs() <= 1e-12 {
            Belief::from_sorted_unchecked(
                ns,
                pairs.iter().map(|p| p.0).collect(),
                pairs.iter().map(|p| p.1).collect(),
            )
        } else {
            Belief::from_unnormalized(ns, pairs).unwrap_or_else(|| Belief::uniform(ns))
        };
        // `reset` rows take the start belief as the model has it: normalised, so that one start vector a
        // little off does not make every reset row a renormalised row of its own.
        if start_verdict != SumVerdict::Refuse {
            normalise(&mut start_dense);
        }

        // Resolve the tables; rows whose sums are off by more than the tolerance but within
        // `renormalise_within` are renormalised, with a warning naming them.
        let mut total = 0usize;
        let resolve = |table: Table,
                       rows: &[Row],
                       width: usize,
                       total: &mut usize,
                       warnings: &mut crate::check::Collector|
         -> Result<Vec<SparseRows>> {
            let mut out = Vec::with_capacity(na);
            for a in 0..na {
                let mut resolved = Vec::with_capacity(ns);
                for (s, row) in rows[a * ns..(a + 1) * ns].iter().enumerate() {
                    let mut r = resolve_row(row, width, &start_dense);
                    let sum: f64 = r.iter().map(|e| e.1).sum();
                    if r.iter().all(|e| e.1 >= 0.0) && self.judge_sum(sum) == SumVerdict::Renormalise {
                        for e in &mut r {
                            e.1 /= sum;
                        }
                        warnings.add(Severity::Warning, || Finding {
                            severity: Severity::Warning,
                            kind: FindingKind::RowSum { table, action: a, state: s, sum },
                            message: self.renormalised_message(
                                &if table == Table::Transition {
                                    format!(
                                        "T row for action `{}`, state `{}`",
                                        self.name_of(Which::Actions, a),
                                        self.name_of(Which::States, s)
                                    )
                                } else {
                                    format!(
                                        "O row for action `{}`, next state `{}`",
                                        self.name_of(Which::Actions, a),
                                        self.name_of(Which::States, s)
                                    )
                                },
                                sum,
                            ),
                            location: (row.line > 0).then(|| Location {
                                file: self.file_name(),
                                line: row.line as usize,
                                column: 1,
                            }),
                        });
                    }
                    *total = total.saturating_add(r.len());
                    if *total > self.opts.max_entries {
                        return Err(Error::Parse(ParseError {
                            location: self.end_location(),
                            found: format!("more than {} table entries", self.opts.max_entries),
                            expected: "a model within the reader's limits".into(),
                            hint: Some("raise ParseOptions::max_entries".into()),
                        }));
                    }
                    resolved.push(r);
                }
                out.push(SparseRows::from_sorted_rows(width, resolved));
            }
            Ok(out)
        };
        let (trans, obs) = if self.tables_started {
            (
                resolve(Table::Transition, &self.trans, ns, &mut total, &mut warnings)?,
                resolve(Table::Observation, &self.obs, no, &mut total, &mut warnings)?,
            )
        } else {
            let empty =
                || (0..na).map(|_| SparseRows::from_sorted_rows(0, (0..ns).map(|_| Vec::new()))).collect();
            (empty(), empty())
        };

        let reward = expected_rewards(&self.rewards, &trans, &obs, ns, na, no, self.sign);
        let model = Pomdp::from_parts(
            self.states.as_ref().map(Decl::space).unwrap_or_else(|| Space::indexed(ns)),
            self.actions.as_ref().map(Decl::space).unwrap_or_else(|| Space::indexed(na)),
            self.observations.as_ref().map(Decl::space).unwrap_or_else(|| Space::indexed(no)),
            self.discount.unwrap_or(1.0),
            trans,
            obs,
            reward,
            initial,
        );
        // Rows within `renormalise_within` are exact by now: what the check finds is beyond it.
        let mut report = check_model_with(&model, self.opts.renormalise_within);
        for f in &mut report.findings {
            if let FindingKind::RowSum { table, action, state, .. } = f.kind {
                let rows = if table == Table::Transition { &self.trans } else { &self.obs };
                if let Some(row) = rows.get(action * ns + state)
                    && row.line > 0
                {
                    f.location =
                        Some(Location { file: self.file_name(), line: row.line as usize, column: 1 });
                } else if table != Table::Start {
                    f.message = format!(
                        "{} is never set; give it with `{}: {} : {} ...`",
                        row_name(&model, table, action, state),
                        if table == Table::Transition { "T" } else { "O" },
                        model.actions().name(action),
                        model.states().name(state)
                    );
                }
            }
        }
        findings.extend(report.findings);
        let report = ModelReport { findings, omitted: report.omitted, omitted_errors: report.omitted_errors };
        if report.has_errors() {
            return Err(Error::InvalidModel { report });
        }
        // The model's own warnings (a discount of 1, ...) after the reader's.
        for f in report.findings {
            warnings.add(f.severity, || f);
        }
        Ok(Loaded { model, warnings: warnings.finish() })
    }

    fn file_name(&self) -> Option<String> {
        self.lx.file().map(str::to_string)
    }

    fn end_location(&self) -> Location {
        Location { file: self.file_name(), line: self.lx.line_count(), column: 1 }
    }
}

fn normalise(v: &mut [f64]) {
    let total: f64 = v.iter().sum();
    if total > 0.0 {
        for x in v {
            *x /= total;
        }
    }
}

/// Sorts entries by column, keeping the last value given for each column.
fn compact(entries: &mut Vec<(u32, f64)>) {
    // A stable sort keeps equal columns in the order they were given; keep the last of each run.
    entries.sort_by_key(|&(c, _)| c);
    let mut out: Vec<(u32, f64)> = Vec::with_capacity(entries.len());
    for &(c, p) in entries.iter() {
        match out.last_mut() {
            Some(last) if last.0 == c => last.1 = p,
            _ => out.push((c, p)),
        }
    }
    *entries = out;
}

fn resolve_row(row: &Row, width: usize, start: &[f64]) -> Vec<(u32, f64)> {
    let mut entries = row.entries.clone();
    compact(&mut entries);
    let base_value = |c: usize| match row.base {
        Base::Zero => 0.0,
        Base::Const(p) => p,
        Base::Start => start.get(c).copied().unwrap_or(0.0),
    };
    if row.base == Base::Zero {
        entries.retain(|&(_, p)| p != 0.0);
        return entries;
    }
    let mut out = Vec::with_capacity(width);
    let mut k = 0;
    for c in 0..width {
        let v = if k < entries.len() && entries[k].0 as usize == c {
            k += 1;
            entries[k - 1].1
        } else {
            base_value(c)
        };
        if v != 0.0 {
            out.push((c as u32, v));
        }
    }
    out
}

fn body_value(body: &Body, next: usize, o: usize, no: usize) -> f64 {
    match body {
        Body::Value(v) => *v,
        Body::Row(r) => r.get(o).copied().unwrap_or(0.0),
        Body::Matrix(m) => m.get(next * no + o).copied().unwrap_or(0.0),
    }
}

/// The latest rule of a list that applies to observation `o`: `(seq, value)`.
fn latest(list: &[Rule], next: usize, o: usize, no: usize) -> Option<(u32, f64)> {
    list.iter()
        .rev()
        .find(|r| r.obs == STAR || r.obs as usize == o)
        .map(|r| (r.seq, body_value(&r.body, next, o, no)))
}

/// `R(s,a) = Σ_s' T(s'|s,a) Σ_o O(o|s',a) R(a,s,s',o)` where `R(a,s,s',o)` is given by the latest rule that
/// matches.
fn expected_rewards(
    rules: &HashMap<(u32, u32), Bucket>,
    trans: &[SparseRows],
    obs: &[SparseRows],
    ns: usize,
    na: usize,
    no: usize,
    sign: f64,
) -> Vec<f64> {
    let mut out = vec![0.0; na * ns];
    if rules.is_empty() {
        return out;
    }
    let star_star = rules.get(&(STAR, STAR));
    for a in 0..na {
        let star_a = rules.get(&(a as u32, STAR));
        for s in 0..ns {
            let buckets = [rules.get(&(a as u32, s as u32)), star_a, rules.get(&(STAR, s as u32)), star_star];
            if buckets.iter().all(Option::is_none) {
                continue;
            }
            // Fast path: the latest rule overall covers every next state and observation with one value.
            let last_seq = buckets.iter().flatten().map(|b| b.last_seq).max().unwrap_or(0);
            let cover = buckets.iter().flatten().find_map(|b| {
                b.any_next
                    .last()
                    .filter(|r| r.seq == last_seq && r.obs == STAR)
                    .and_then(|r| if let Body::Value(v) = r.body { Some(v) } else { None })
            });
            if let Some(v) = cover {
                out[a * ns + s] = sign * v;
                continue;
            }
            let mut total = 0.0;
            for (next, t) in trans[a].row(s).iter() {
                for (o, q) in obs[a].row(next).iter() {
                    let mut best: Option<(u32, f64)> = None;
                    for b in buckets.iter().flatten() {
                        let cands = [
                            b.by_next.get(&(next as u32)).and_then(|l| latest(l, next, o, no)),
                            latest(&b.any_next, next, o, no),
                        ];
                        for c in cands.into_iter().flatten() {
                            if best.is_none_or(|(seq, _)| c.0 > seq) {
                                best = Some(c);
                            }
                        }
                    }
                    if let Some((_, v)) = best {
                        total += t * q * v;
                    }
                }
            }
            out[a * ns + s] = sign * total;
        }
    }
    out
}

/// Writes `model` in `.pomdp` format (names where the model has them, one entry per non-zero).
pub fn write_pomdp<W: Write>(model: &Pomdp, mut w: W) -> std::io::Result<()> {
    let ns = model.n_states();
    writeln!(w, "# written by hri-pomdp")?;
    writeln!(w, "discount: {:?}", model.discount())?;
    writeln!(w, "values: reward")?;
    // Names the format cannot read back (its keywords: a state called `start`) make the space indexed.
    let labels = |space: &Space| -> (bool, Vec<String>) {
        match space.names() {
            Some(names) if !names.iter().any(|n| RESERVED.contains(&n.as_str())) => (true, names.to_vec()),
            _ => (false, (0..space.len()).map(|i| i.to_string()).collect()),
        }
    };
    let (sn, an, on) = (labels(model.states()), labels(model.actions()), labels(model.observations()));
    for (kw, (named, names)) in [("states", &sn), ("actions", &an), ("observations", &on)] {
        if *named {
            writeln!(w, "{kw}: {}", names.join(" "))?;
        } else {
            writeln!(w, "{kw}: {}", names.len())?;
        }
    }
    let (sn, an, on) = (&sn.1, &an.1, &on.1);
    write!(w, "start:")?;
    let start = model.initial_belief().to_dense();
    for (k, p) in start.iter().enumerate() {
        if k % 16 == 0 {
            writeln!(w)?;
        } else {
            write!(w, " ")?;
        }
        write!(w, "{p:?}")?;
    }
    writeln!(w)?;
    for a in 0..model.n_actions() {
        let an = &an[a];
        for s in 0..ns {
            let sname = &sn[s];
            for (next, p) in model.transition_row(a, s).iter() {
                writeln!(w, "T: {an} : {sname} : {} {p:?}", sn[next])?;
            }
        }
        for next in 0..ns {
            let sname = &sn[next];
            for (o, p) in model.observation_row(a, next).iter() {
                writeln!(w, "O: {an} : {sname} : {} {p:?}", on[o])?;
            }
        }
        for s in 0..ns {
            let r = model.reward(a, s);
            if r != 0.0 {
                writeln!(w, "R: {an} : {} : * : * {r:?}", sn[s])?;
            }
        }
    }
    Ok(())
}

impl std::str::FromStr for Pomdp {
    type Err = Error;

    /// Reads a model from `.pomdp` text with the default [`ParseOptions`].
    fn from_str(src: &str) -> Result<Self> {
        read_pomdp_str(src, None, &ParseOptions::default())
    }
}

impl Pomdp {
    /// Reads a `.pomdp` file with the default [`ParseOptions`].
    pub fn from_path(path: impl AsRef<Path>) -> Result<Self> {
        read_pomdp_path(path.as_ref(), &ParseOptions::default())
    }

    /// The model as `.pomdp` text.
    pub fn to_pomdp_string(&self) -> String {
        let mut buf = Vec::new();
        // Writing to a Vec cannot fail.
        let _ = write_pomdp(self, &mut buf);
        String::from_utf8_lossy(&buf).into_owned()
    }

    /// Writes the model to a `.pomdp` file.
    pub fn write_path(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        let f = std::fs::File::create(path).map_err(|e| Error::io_write(path, e))?;
        let mut w = std::io::BufWriter::new(f);
        write_pomdp(self, &mut w).and_then(|_| w.flush()).map_err(|e| Error::io_write(path, e))
    }
}
