//! Errors: bad input, reported before any planning work.
//!
//! Outcomes of planning ("no plan exists", "the start is invalid") are not
//! errors; they are [`crate::plan::PlanStatus`] values.

use std::borrow::Cow;
use std::fmt;

/// A scene that cannot be used, with the place and the reason.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneError {
    /// The scene file, when the scene came from one.
    pub file: Option<String>,
    /// The offending field as a dotted path, e.g. `state[1].theta.step`.
    pub field: String,
    /// What is wrong with it.
    pub reason: String,
    /// Line and column (1-based) in the file, for syntax errors.
    pub location: Option<(usize, usize)>,
}

impl SceneError {
    /// An error about `field`.
    pub fn new(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Self {
            file: None,
            field: field.into(),
            reason: reason.into(),
            location: None,
        }
    }

    /// The same error, attributed to `file`.
    pub fn in_file(mut self, file: impl Into<String>) -> Self {
        self.file = Some(file.into());
        self
    }
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&printable(self.file.as_deref().unwrap_or("scene")))?;
        if let Some((line, col)) = self.location {
            write!(f, ":{line}:{col}")?;
        }
        if !self.field.is_empty() {
            write!(f, ": {}", printable(&self.field))?;
        }
        write!(f, ": {}", printable(&self.reason))
    }
}

impl std::error::Error for SceneError {}

/// Every error gm-core returns.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The scene is malformed or inconsistent.
    #[error("{0}")]
    Scene(#[from] SceneError),
    /// A file could not be read or written.
    #[error("{}: {source}", printable(path))]
    Io {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// A query argument (state name, coordinates, finger positions) is wrong.
    #[error("{}: {}", printable(name), printable(reason))]
    Argument {
        /// The argument, e.g. `--coords` or `state`.
        name: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A plan file could not be read.
    #[error("{}: {}", printable(path), printable(reason))]
    PlanFile {
        /// The file.
        path: String,
        /// What is wrong with it.
        reason: String,
    },
    /// Planning was cancelled before it finished.
    #[error("planning was cancelled")]
    Cancelled,
}

impl Error {
    /// An [`Error::Argument`].
    pub fn argument(name: impl Into<String>, reason: impl Into<String>) -> Self {
        Self::Argument {
            name: name.into(),
            reason: reason.into(),
        }
    }
}

/// `Result` with gm-core's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// `text` with its control characters escaped (`\u{7}`, `\n`), so that a
/// name or path from the input cannot move the cursor or forge lines where
/// it is printed.
pub fn printable(text: &str) -> Cow<'_, str> {
    if !text.chars().any(char::is_control) {
        return Cow::Borrowed(text);
    }
    Cow::Owned(
        text.chars()
            .map(|c| {
                if c.is_control() {
                    c.escape_default().collect()
                } else {
                    c.to_string()
                }
            })
            .collect(),
    )
}
