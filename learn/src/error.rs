//! The one error type of the learning crate.

use std::path::PathBuf;

/// Everything that can go wrong in `learn` with a reason a user can act on.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A tensor file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file involved.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A safetensors file could not be parsed or serialised.
    #[error("{path}: not a valid safetensors file: {reason}")]
    Safetensors {
        /// The file involved.
        path: PathBuf,
        /// What the parser said.
        reason: String,
    },
    /// A tensor expected by the loader is absent from the file.
    #[error("{path}: tensor `{name}` is missing (expected shape {expected:?})")]
    MissingTensor {
        /// The file involved.
        path: PathBuf,
        /// The tensor's name.
        name: String,
        /// The shape that was expected.
        expected: Vec<usize>,
    },
    /// A tensor has a different shape or dtype than the network it is loaded into.
    #[error("{path}: tensor `{name}` has shape {found:?} and dtype {dtype}, expected shape {expected:?} and dtype F32")]
    TensorMismatch {
        /// The file involved.
        path: PathBuf,
        /// The tensor's name.
        name: String,
        /// Shape in the file.
        found: Vec<usize>,
        /// Shape of the network.
        expected: Vec<usize>,
        /// Dtype in the file.
        dtype: String,
    },
    /// A configuration value is out of its valid range.
    #[error("invalid configuration: {0}")]
    Config(String),
    /// A non-finite number reached a place where it must not enter.
    #[error("non-finite value in {what}")]
    NonFinite {
        /// Where it was found (for example "critic loss").
        what: String,
    },
    /// An input of the wrong size.
    #[error("{what} has {got} elements, expected {expected}")]
    Shape {
        /// What was passed.
        what: String,
        /// The length that was passed.
        got: usize,
        /// The length that was expected.
        expected: usize,
    },
}

/// `Result` with [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
