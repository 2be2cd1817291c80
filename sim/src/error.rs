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
}

/// `Result` with [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
