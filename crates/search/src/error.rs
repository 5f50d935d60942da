//! The one error type of `hri-search`.

/// Everything that can fail in `hri-search`.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A parameter is out of range; the message names the field.
    #[error("invalid parameter `{field}`: {message}")]
    Param {
        /// The field's name.
        field: &'static str,
        /// What is wrong and what would be right.
        message: String,
    },
    /// An observation that the belief and the sensor model give probability zero.
    #[error(
        "observation {observation} has probability 0 under the current belief; the sensor model is too confident (raise its false-positive rate) or the belief ruled out the truth: reset it"
    )]
    ImpossibleObservation {
        /// The observation, described.
        observation: String,
    },
    /// A belief or prior has no mass on any free cell.
    #[error("the belief has no mass on a free cell: {0}")]
    EmptyBelief(String),
    /// A cell given by the caller is not a free cell of the grid.
    #[error("cell ({x}, {y}) is not a free cell of the {width}x{height} scene grid")]
    NotFree {
        /// Column.
        x: usize,
        /// Row.
        y: usize,
        /// Grid width.
        width: usize,
        /// Grid height.
        height: usize,
    },
    /// The POMDP engine failed (building or solving a model).
    #[error(transparent)]
    Pomdp(#[from] hri_pomdp::Error),
    /// The map layer failed.
    #[error(transparent)]
    Nav(#[from] hri_nav::Error),
    /// An output file could not be written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// What the operating system said.
        source: std::io::Error,
    },
}

/// `Result` with [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

pub(crate) fn param(field: &'static str, message: impl Into<String>) -> Error {
    Error::Param { field, message: message.into() }
}
