//! Errors. Every variant says what the user did wrong and how to fix it.

use std::fmt;

/// A parameter outside its allowed range. `field` is the dotted path the user
/// wrote (scene key or CLI flag), so the message points straight at it.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamError {
    pub field: String,
    pub value: String,
    pub allowed: String,
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "invalid value for `{}`: {} (allowed: {})", self.field, self.value, self.allowed)
    }
}

impl std::error::Error for ParamError {}

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Bad user input: a parameter, a scene file, an image file. CLI exit code 2.
    #[error("{0}")]
    Param(#[from] ParamError),
    #[error("cannot parse scene file {path}: {message}")]
    SceneParse { path: String, message: String },
    #[error("cannot read {path}: {message}")]
    Input { path: String, message: String },
    /// No usable GPU or a missing capability. CLI exit code 1.
    #[error("{0}")]
    Gpu(String),
    #[error("cannot write {path}: {message}")]
    Output { path: String, message: String },
}

impl Error {
    /// True for errors the user caused with their input (exit code 2).
    pub fn is_user_input(&self) -> bool {
        matches!(self, Error::Param(_) | Error::SceneParse { .. } | Error::Input { .. })
    }
}

pub type Result<T> = std::result::Result<T, Error>;
