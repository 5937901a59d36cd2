//! Typed errors of the front end. A [`ParseError`] always carries a [`Location`] and
//! renders like a compiler diagnostic: `file:line:column`, the offending line, a caret.

use crate::source::{Location, Source, Span};
use std::fmt;

/// A syntax or semantic error at a place in a source.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ParseError {
    /// Where the error is.
    pub location: Location,
    /// What was wrong, usually phrased as what was expected.
    pub message: String,
}

impl ParseError {
    /// An error at `span` of `source`.
    pub fn new(source: &Source, span: Span, message: impl Into<String>) -> Self {
        ParseError {
            location: source.locate(span),
            message: message.into(),
        }
    }
}

impl fmt::Display for ParseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let loc = &self.location;
        let gutter = loc.line.to_string().len();
        writeln!(f, "{}: {}", loc, self.message)?;
        writeln!(f, "{:gutter$} |", "")?;
        writeln!(f, "{} | {}", loc.line, loc.line_text)?;
        write!(
            f,
            "{:gutter$} | {}{}",
            "",
            " ".repeat(loc.column - 1),
            "^".repeat(loc.width.min(80))
        )
    }
}

impl std::error::Error for ParseError {}

/// Any error of this crate: reading a file, or parsing it.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The file could not be read.
    #[error("cannot read {path}: {reason}")]
    Io {
        /// The path that failed.
        path: String,
        /// The underlying error (in the message, so not also a source that
        /// error reporters would print again).
        reason: std::io::Error,
    },
    /// The text is not valid PDDL.
    #[error(transparent)]
    Parse(#[from] ParseError),
}

/// Result type of this crate.
pub type Result<T, E = ParseError> = std::result::Result<T, E>;
