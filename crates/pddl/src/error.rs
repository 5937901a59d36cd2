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

/// The most characters of the offending line shown; a longer line is cut around
/// the column, with `…` where it was cut.
const SHOWN: usize = 120;

impl fmt::Display for ParseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let loc = &self.location;
        let gutter = loc.line.to_string().len();
        let (text, column) = clipped(&loc.line_text, loc.column - 1);
        writeln!(f, "{}: {}", loc, self.message)?;
        writeln!(f, "{:gutter$} |", "")?;
        writeln!(f, "{} | {}", loc.line, text)?;
        write!(
            f,
            "{:gutter$} | {}{}",
            "",
            " ".repeat(column),
            "^".repeat(loc.width.min(80))
        )
    }
}

/// At most [`SHOWN`] characters of `line` around character `column`, and the
/// column within them.
fn clipped(line: &str, column: usize) -> (String, usize) {
    let chars = line.chars().count();
    if chars <= SHOWN {
        return (line.to_string(), column);
    }
    let first = column.saturating_sub(SHOWN / 2).min(chars - SHOWN);
    let mut text: String = line.chars().skip(first).take(SHOWN).collect();
    let mut column = column - first;
    if first > 0 {
        text.insert(0, '…');
        column += 1;
    }
    if first + SHOWN < chars {
        text.push('…');
    }
    (text, column)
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Source, Span};

    #[test]
    fn a_long_line_is_shown_around_the_error_only() {
        let text = format!("{}(b{}", "a ".repeat(5000), " c".repeat(5000));
        let e = ParseError::new(&Source::new("f", text), Span::new(10_000, 10_001), "here");
        let shown = e.to_string();
        assert!(shown.len() < 600, "{shown}");
        let lines: Vec<&str> = shown.lines().collect();
        let caret = lines[3].chars().position(|c| c == '^').unwrap();
        assert_eq!(lines[2].chars().nth(caret), Some('('), "{shown}");
    }
}
