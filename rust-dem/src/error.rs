//! The one error type of the library: every fallible call returns it, and the C
//! ABI turns it into a status code plus a readable message.

use std::fmt;

/// What went wrong, grouped the way the C ABI reports it (see `RdemStatus`).
#[derive(Debug, Clone, PartialEq)]
pub enum DemError {
    /// Bad settings or bad input data (file, keyword and allowed values named).
    Input(String),
    /// The simulation left its valid range (NaN, tunnelling, unstable step ...).
    Physics(String),
    /// Reading or writing a file failed.
    Io(String),
    /// A call made in the wrong order (e.g. evolve before the mesh was given).
    State(String),
    /// A required pointer passed through the C ABI was null.
    NullPointer(String),
}

impl DemError {
    /// The message without the category.
    pub fn message(&self) -> &str {
        match self {
            DemError::Input(m) | DemError::Physics(m) | DemError::Io(m) | DemError::State(m) | DemError::NullPointer(m) => m,
        }
    }
}

impl fmt::Display for DemError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.message())
    }
}

impl std::error::Error for DemError {}

/// Result alias used across the crate.
pub type Result<T> = std::result::Result<T, DemError>;
