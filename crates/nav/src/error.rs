//! The one error type of `hri-nav`.

use std::path::PathBuf;

/// Everything that can fail in `hri-nav`.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What the operating system said.
        source: std::io::Error,
    },
    /// A YAML file is not valid YAML or lacks a field; the message says where.
    #[error("{}: {message}", path.display())]
    Yaml {
        /// The file.
        path: PathBuf,
        /// The parser's message, with line and column.
        message: String,
    },
    /// A map field has a value that cannot be used.
    #[error("{}: field `{field}`: {message}", path.display())]
    Field {
        /// The file (YAML) the field came from.
        path: PathBuf,
        /// The field's name.
        field: &'static str,
        /// What is wrong and what would be right.
        message: String,
    },
    /// The map image could not be decoded.
    #[error("{}: cannot decode the map image: {message} (map_server reads PGM and PNG)", path.display())]
    Image {
        /// The image file.
        path: PathBuf,
        /// The decoder's message.
        message: String,
    },
    /// A cell or region lies outside the grid.
    #[error("{what} ({x}, {y}) is outside the {width}x{height} grid")]
    OutOfGrid {
        /// What was out of the grid (a door, a room, a start cell...).
        what: String,
        /// Column.
        x: i64,
        /// Row.
        y: i64,
        /// Grid width.
        width: usize,
        /// Grid height.
        height: usize,
    },
    /// A grid was built from data of the wrong size or with invalid values.
    #[error("invalid grid: {0}")]
    Grid(String),
    /// A name (room, door) was not found.
    #[error("no {kind} named `{name}` (known: {known})")]
    UnknownName {
        /// "room" or "door".
        kind: &'static str,
        /// The name asked for.
        name: String,
        /// The names that exist.
        known: String,
    },
}

/// `Result` with [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
