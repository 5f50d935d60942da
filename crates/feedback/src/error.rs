//! The one error type of `hri-feedback`.

/// Everything that can fail in `hri-feedback`.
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
    /// `step` was called with an action that is not legal now.
    #[error("action {action} is not legal now ({legal} legal actions; ask `legal_actions`)")]
    IllegalAction {
        /// The action.
        action: usize,
        /// How many actions are legal.
        legal: usize,
    },
    /// `step` was called after the episode ended.
    #[error("the episode has ended (terminated or truncated); call `reset` first")]
    EpisodeOver,
    /// `step` was called before the first `reset`.
    #[error("the environment has not been reset; call `reset(seed)` first")]
    NotReset,
}

/// `Result` with [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

pub(crate) fn param(field: &'static str, message: impl Into<String>) -> Error {
    Error::Param { field, message: message.into() }
}
