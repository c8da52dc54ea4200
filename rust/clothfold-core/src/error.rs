//! The crate's error type: one enum, one variant per kind of failure the Python side maps to its
//! own exception class.

use thiserror::Error as ThisError;

/// Result alias used across the crate.
pub type Result<T> = std::result::Result<T, Error>;

/// Everything that can go wrong in the core. Each variant names the argument at fault, so the
/// message a user sees says which input to fix.
#[derive(Debug, Clone, PartialEq, ThisError)]
pub enum Error {
    /// An argument has the wrong length or shape.
    #[error("{argument}: expected shape {expected}, got {found}")]
    Shape {
        /// The argument's name as the user passed it.
        argument: String,
        /// The shape that was expected, e.g. `(K, 3)`.
        expected: String,
        /// The shape that was found.
        found: String,
    },
    /// An argument holds NaN or an infinite value where finite numbers are required.
    #[error("{argument}: non-finite value at flat index {index}")]
    NonFinite {
        /// The argument's name.
        argument: String,
        /// Flat (C-order) index of the first offending value.
        index: usize,
    },
    /// A geometric input is degenerate (coincident points, zero area, …).
    #[error("{argument}: degenerate input: {reason}")]
    Degenerate {
        /// The argument's name.
        argument: String,
        /// What is degenerate about it.
        reason: String,
    },
    /// A simulation went unstable (non-finite or exploding state) at an output frame.
    #[error("simulation unstable at frame {frame}: {reason}")]
    Simulation {
        /// The output frame at which the state stopped being valid.
        frame: usize,
        /// What was observed.
        reason: String,
    },
    /// Any other invalid argument value (out of range, wrong option, …).
    #[error("{argument}: {reason}")]
    InvalidArgument {
        /// The argument's name.
        argument: String,
        /// What is wrong with it.
        reason: String,
    },
}

impl Error {
    /// Shorthand for [`Error::InvalidArgument`].
    pub fn invalid(argument: &str, reason: impl Into<String>) -> Self {
        Error::InvalidArgument {
            argument: argument.to_owned(),
            reason: reason.into(),
        }
    }

    /// Shorthand for [`Error::Degenerate`].
    pub fn degenerate(argument: &str, reason: impl Into<String>) -> Self {
        Error::Degenerate {
            argument: argument.to_owned(),
            reason: reason.into(),
        }
    }

    /// Shorthand for [`Error::Shape`].
    pub fn shape(argument: &str, expected: impl Into<String>, found: impl Into<String>) -> Self {
        Error::Shape {
            argument: argument.to_owned(),
            expected: expected.into(),
            found: found.into(),
        }
    }

    /// The name of the argument at fault (empty for a simulation failure, which has none).
    pub fn argument(&self) -> &str {
        match self {
            Error::Shape { argument, .. }
            | Error::NonFinite { argument, .. }
            | Error::Degenerate { argument, .. }
            | Error::InvalidArgument { argument, .. } => argument,
            Error::Simulation { .. } => "",
        }
    }
}
