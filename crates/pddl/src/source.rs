//! Source text with a name, and byte spans into it that render as `file:line:column`.

use std::fmt;
use std::path::Path;

/// A half-open byte range `[start, end)` into a [`Source`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Span {
    /// First byte of the range.
    pub start: u32,
    /// One past the last byte of the range.
    pub end: u32,
}

impl Span {
    /// A span covering `start..end`.
    pub fn new(start: usize, end: usize) -> Self {
        Span {
            start: start as u32,
            end: end as u32,
        }
    }

    /// The smallest span covering both `self` and `other`.
    pub fn to(self, other: Span) -> Span {
        Span {
            start: self.start.min(other.start),
            end: self.end.max(other.end),
        }
    }
}

/// A named text (a file, or a string given programmatically) that spans point into.
#[derive(Clone, Debug)]
pub struct Source {
    name: String,
    text: String,
    line_starts: Vec<usize>,
}

/// A resolved position: 1-based line and column, with the line's text.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Location {
    /// The source's name (usually a file path).
    pub file: String,
    /// 1-based line number.
    pub line: usize,
    /// 1-based column, counted in characters.
    pub column: usize,
    /// The full text of the line, without its newline.
    pub line_text: String,
    /// How many characters of the line the span covers (at least 1).
    pub width: usize,
}

impl Source {
    /// Wraps `text` under `name` (shown in diagnostics).
    pub fn new(name: impl Into<String>, text: impl Into<String>) -> Self {
        let text = text.into();
        let mut line_starts = vec![0];
        line_starts.extend(text.match_indices('\n').map(|(i, _)| i + 1));
        Source {
            name: name.into(),
            text,
            line_starts,
        }
    }

    /// Reads a file; the path becomes the source's name. `-` reads standard input
    /// (named `<stdin>`), as command-line tools do.
    pub fn from_file(path: impl AsRef<Path>) -> std::io::Result<Self> {
        let path = path.as_ref();
        let bytes = if path.as_os_str() == "-" {
            read_at_most(std::io::stdin().lock(), MAX_SOURCE_BYTES)?
        } else {
            read_at_most(std::fs::File::open(path)?, MAX_SOURCE_BYTES)?
        };
        let text = String::from_utf8(bytes).map_err(|e| {
            let good = &e.as_bytes()[..e.utf8_error().valid_up_to()];
            let line = good.iter().filter(|&&b| b == b'\n').count() + 1;
            let start = good.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
            let column = String::from_utf8_lossy(&good[start..]).chars().count() + 1;
            std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                format!(
                    "not UTF-8 text: an invalid byte at line {line}, column {column} (byte offset {})",
                    good.len()
                ),
            )
        })?;
        let name = if path.as_os_str() == "-" {
            "<stdin>".to_string()
        } else {
            path.display().to_string()
        };
        Ok(Source::new(name, text))
    }

    /// The source's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The whole text.
    pub fn text(&self) -> &str {
        &self.text
    }

    /// The text a span covers.
    pub fn slice(&self, span: Span) -> &str {
        &self.text[span.start as usize..span.end as usize]
    }

    /// Resolves a span's start to line, column and line text.
    pub fn locate(&self, span: Span) -> Location {
        let offset = (span.start as usize).min(self.text.len());
        let line = match self.line_starts.binary_search(&offset) {
            Ok(i) => i,
            Err(i) => i - 1,
        };
        let start = self.line_starts[line];
        let end = self
            .line_starts
            .get(line + 1)
            .map_or(self.text.len(), |&e| e - 1);
        let line_text = self.text[start..end].trim_end_matches('\r').to_string();
        let column = self.text[start..offset].chars().count() + 1;
        let span_end = (span.end as usize).clamp(offset, end.max(offset));
        let width = self.text[offset..span_end].chars().count().max(1);
        Location {
            file: self.name.clone(),
            line: line + 1,
            column,
            line_text,
            width,
        }
    }
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}:{}", self.file, self.line, self.column)
    }
}

/// The largest file [`Source::from_file`] reads, 512 MiB: a larger input, or one that
/// never ends (`/dev/zero`, an endless pipe), is refused once that much has been read,
/// instead of being read into memory without bound.
pub const MAX_SOURCE_BYTES: u64 = 512 << 20;

/// `bytes` for a reader: in MiB where that is exact.
fn size(bytes: u64) -> String {
    match bytes >> 20 {
        mib if mib > 0 && bytes.is_multiple_of(1 << 20) => format!("{mib} MiB"),
        _ => format!("{bytes} bytes"),
    }
}

/// All of `r`, at most `limit` bytes; a longer input is an error that says so.
pub fn read_at_most(r: impl std::io::Read, limit: u64) -> std::io::Result<Vec<u8>> {
    let mut bytes = Vec::new();
    std::io::Read::read_to_end(&mut r.take(limit.saturating_add(1)), &mut bytes)?;
    if bytes.len() as u64 > limit {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!(
                "longer than {}: not read (the most a file may have)",
                size(limit)
            ),
        ));
    }
    Ok(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_input_longer_than_the_limit_is_refused_after_the_limit() {
        assert_eq!(read_at_most(&b"(define)"[..], 8).unwrap(), b"(define)");
        let e = read_at_most(&b"(define)"[..], 7).unwrap_err();
        assert_eq!(e.kind(), std::io::ErrorKind::InvalidData);
        assert!(e.to_string().contains("longer than 7 bytes"), "{e}");
        // An input that never ends.
        let e = read_at_most(std::io::repeat(0), 1 << 20).unwrap_err();
        assert!(e.to_string().contains("longer than 1 MiB"), "{e}");
    }

    #[test]
    fn a_file_that_is_not_utf8_is_refused_with_the_place_of_its_bad_byte() {
        let path = std::env::temp_dir().join(format!("pddl-utf8-{}.pddl", std::process::id()));
        std::fs::write(&path, b"(define\n  (domain \xc3\xa9d\xff))").unwrap();
        let err = Source::from_file(&path).unwrap_err().to_string();
        std::fs::remove_file(&path).unwrap();
        assert!(err.contains("line 2, column 13 (byte offset 21)"), "{err}");
    }

    #[test]
    fn locates_lines_and_columns() {
        let src = Source::new("f.pddl", "(define\n  (domain d))\n");
        let loc = src.locate(Span::new(11, 17));
        assert_eq!((loc.line, loc.column, loc.width), (2, 4, 6));
        assert_eq!(loc.line_text, "  (domain d))");
        assert_eq!(loc.to_string(), "f.pddl:2:4");
    }

    #[test]
    fn locates_end_of_file() {
        let src = Source::new("f", "ab");
        let loc = src.locate(Span::new(2, 2));
        assert_eq!((loc.line, loc.column), (1, 3));
    }
}
