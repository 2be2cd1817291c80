//! The one error type of the simulator crate.

/// Everything that can go wrong in `sim`, with what was expected.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A task name that is not one of the six.
    #[error("unknown task `{name}`; known tasks: {known}")]
    UnknownTask {
        /// The name given.
        name: String,
        /// The valid names.
        known: String,
    },
    /// A model file that cannot be used.
    #[error("model {what}: {reason}")]
    Model {
        /// The model or file.
        what: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A state, control or action of the wrong size or with non-finite entries.
    #[error("{what}: {reason}")]
    BadInput {
        /// What was passed.
        what: String,
        /// What is wrong, with what was expected.
        reason: String,
    },
    /// The physics state became non-finite.
    #[error("physics diverged: {0}")]
    Diverged(String),
}

/// `Result` with [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
