//! The one error type of `hri-pomdp`.

use std::fmt;
use std::path::PathBuf;

use crate::check::ModelReport;

/// Where in a text input something went wrong: file (when known), 1-based line and column.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Location {
    /// The file name, when the input came from a file.
    pub file: Option<String>,
    /// 1-based line number.
    pub line: usize,
    /// 1-based column (in characters).
    pub column: usize,
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.file {
            Some(file) => write!(f, "{file}:{}:{}", self.line, self.column),
            None => write!(f, "<input>:{}:{}", self.line, self.column),
        }
    }
}

/// A syntax or semantic error in a text file (`.pomdp`, `.policy`), with its location.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ParseError {
    /// Where the problem is.
    pub location: Location,
    /// What was found (a token, quoted, or a description such as "end of file").
    pub found: String,
    /// What was expected there.
    pub expected: String,
    /// Extra advice on how to fix it, if any.
    pub hint: Option<String>,
}

impl fmt::Display for ParseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: expected {}, found {}", self.location, self.expected, self.found)?;
        if let Some(hint) = &self.hint {
            write!(f, " ({hint})")?;
        }
        Ok(())
    }
}

impl std::error::Error for ParseError {}

/// Everything that can fail in `hri-pomdp`.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A file did not parse; the message names file, line and column.
    #[error(transparent)]
    Parse(#[from] ParseError),
    /// A model failed its conformance check (rows that are not distributions, bad discount...).
    #[error("the model is not a valid POMDP:\n{report}")]
    InvalidModel {
        /// Every problem found, with the rows named.
        report: ModelReport,
    },
    /// A belief update met an observation the model gives probability 0.
    #[error(
        "observation {observation} has probability 0 after action {action} from this belief, so the belief \
         cannot be updated; check that the observation came from this model"
    )]
    ImpossibleObservation {
        /// The action index.
        action: usize,
        /// The observation index.
        observation: usize,
    },
    /// A particle filter lost all its particles.
    #[error(
        "no particle explains observation {observation} after action {action} ({attempts} tries); \
         raise the particle count or the number of tries of the particle updater"
    )]
    ParticleDepletion {
        /// The action index.
        action: usize,
        /// The observation (debug form).
        observation: String,
        /// How many samples were tried.
        attempts: usize,
    },
    /// A parameter is out of its range; names the field.
    #[error("invalid parameter `{name}`: {reason}")]
    InvalidParam {
        /// The field name.
        name: &'static str,
        /// What is wrong and what is allowed.
        reason: String,
    },
    /// Two things that must agree in size do not (a policy for another model, a belief of the wrong length...).
    #[error("{what}: expected {expected}, found {found}")]
    Mismatch {
        /// What was compared.
        what: String,
        /// The size or value expected.
        expected: String,
        /// The size or value found.
        found: String,
    },
    /// An index is outside its space.
    #[error("{space} index {index} is out of range (the model has {len}); indices start at 0")]
    OutOfRange {
        /// "state", "action" or "observation".
        space: &'static str,
        /// The index given.
        index: usize,
        /// The size of the space.
        len: usize,
    },
    /// Reading or writing a file failed.
    #[error("cannot {action} `{path}`: {source}")]
    Io {
        /// "read" or "write".
        action: &'static str,
        /// The path.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A JSON document did not match the expected schema.
    #[error("invalid JSON {what}: {source}")]
    Json {
        /// What was being read ("policy").
        what: &'static str,
        /// The underlying error (with line and column).
        source: serde_json::Error,
    },
}

/// Shorthand for results of this crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    pub(crate) fn param(name: &'static str, reason: impl Into<String>) -> Self {
        Error::InvalidParam { name, reason: reason.into() }
    }

    pub(crate) fn io_read(path: &std::path::Path, source: std::io::Error) -> Self {
        Error::Io { action: "read", path: path.to_path_buf(), source }
    }

    pub(crate) fn io_write(path: &std::path::Path, source: std::io::Error) -> Self {
        Error::Io { action: "write", path: path.to_path_buf(), source }
    }
}
