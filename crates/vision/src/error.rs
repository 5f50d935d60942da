//! The one error type of `hri-vision`.

use std::path::PathBuf;

/// Everything that can fail in `hri-vision`.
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
    /// An image could not be read.
    #[error("{}: cannot read the image: {message}", path.display())]
    Image {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// A data file is malformed.
    #[error("{}:{line}: {message}", path.display())]
    Data {
        /// The file.
        path: PathBuf,
        /// 1-based line (0 when the whole file is at fault).
        line: usize,
        /// What was found and what was expected.
        message: String,
    },
    /// Not enough pixels to fit a model.
    #[error("label {label}: {found} pixels, at least {needed} are needed to fit a colour model")]
    TooFewPixels {
        /// The label.
        label: u8,
        /// Pixels given.
        found: usize,
        /// Pixels needed.
        needed: usize,
    },
    /// Writing output failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
}

/// `Result` with [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

pub(crate) fn param(field: &'static str, message: impl Into<String>) -> Error {
    Error::Param { field, message: message.into() }
}
