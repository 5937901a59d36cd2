//! The S-expression reader. PDDL is case-insensitive, so atoms are lowercased; `;`
//! starts a comment to the end of the line. Every node keeps its span.

use crate::error::{ParseError, Result};
use crate::source::{Source, Span};

/// One node of an S-expression: an atom or a parenthesised list.
#[derive(Clone, Debug, PartialEq)]
pub enum SExpr {
    /// A symbol, variable (`?x`), keyword (`:init`) or number, lowercased.
    Atom(String, Span),
    /// A parenthesised list; the span covers both parentheses.
    List(Vec<SExpr>, Span),
}

impl SExpr {
    /// The node's span.
    pub fn span(&self) -> Span {
        match self {
            SExpr::Atom(_, s) | SExpr::List(_, s) => *s,
        }
    }

    /// The atom's text, if this is an atom.
    pub fn as_atom(&self) -> Option<&str> {
        match self {
            SExpr::Atom(a, _) => Some(a),
            SExpr::List(..) => None,
        }
    }

    /// The list's items, if this is a list.
    pub fn as_list(&self) -> Option<&[SExpr]> {
        match self {
            SExpr::List(items, _) => Some(items),
            SExpr::Atom(..) => None,
        }
    }

    /// Whether this is the atom `text`.
    pub fn is_atom(&self, text: &str) -> bool {
        self.as_atom() == Some(text)
    }
}

/// The deepest nesting of parentheses read. Real PDDL nests a few dozen levels;
/// the limit keeps the recursive reader and every pass over formulas after it
/// within the stack on any input.
pub const MAX_DEPTH: usize = 256;

/// Reads every top-level S-expression of `source`.
pub fn read_all(source: &Source) -> Result<Vec<SExpr>> {
    let mut reader = Reader {
        source,
        bytes: source.text().as_bytes(),
        pos: 0,
        depth: 0,
    };
    let mut out = Vec::new();
    loop {
        reader.skip_trivia();
        if reader.pos >= reader.bytes.len() {
            return Ok(out);
        }
        out.push(reader.read()?);
    }
}

/// Reads exactly one top-level S-expression (the usual shape of a PDDL file).
pub fn read_one(source: &Source) -> Result<SExpr> {
    let mut all = read_all(source)?;
    match all.len() {
        0 => Err(ParseError::new(
            source,
            Span::new(source.text().len(), source.text().len()),
            "expected `(define ...)`, found an empty file",
        )),
        _ if all[0].as_list().is_none() => Err(ParseError::new(
            source,
            all[0].span(),
            "expected `(define ...)`: this does not look like a PDDL file",
        )),
        1 => Ok(all.pop().expect("one item")),
        _ => Err(ParseError::new(
            source,
            all[1].span(),
            "expected the end of the file after the first top-level form",
        )),
    }
}

struct Reader<'a> {
    source: &'a Source,
    bytes: &'a [u8],
    pos: usize,
    /// Lists open around `pos`.
    depth: usize,
}

impl Reader<'_> {
    fn skip_trivia(&mut self) {
        while let Some(&b) = self.bytes.get(self.pos) {
            if b == b';' {
                while self.pos < self.bytes.len() && self.bytes[self.pos] != b'\n' {
                    self.pos += 1;
                }
            } else if b.is_ascii_whitespace() {
                self.pos += 1;
            } else {
                return;
            }
        }
    }

    fn read(&mut self) -> Result<SExpr> {
        let start = self.pos;
        match self.bytes[start] {
            b'(' => self.read_list(start),
            b')' => Err(ParseError::new(
                self.source,
                Span::new(start, start + 1),
                "unbalanced `)`: no `(` is open here",
            )),
            _ => Ok(self.read_atom(start)),
        }
    }

    fn read_list(&mut self, start: usize) -> Result<SExpr> {
        if self.depth == MAX_DEPTH {
            return Err(ParseError::new(
                self.source,
                Span::new(start, start + 1),
                format!("lists nest deeper than {MAX_DEPTH} levels here"),
            ));
        }
        self.depth += 1;
        self.pos += 1;
        let mut items = Vec::new();
        loop {
            self.skip_trivia();
            match self.bytes.get(self.pos) {
                None => return Err(unclosed(self.source, start)),
                Some(b')') => {
                    self.pos += 1;
                    self.depth -= 1;
                    return Ok(SExpr::List(items, Span::new(start, self.pos)));
                }
                Some(_) => items.push(self.read()?),
            }
        }
    }

    /// An atom: up to whitespace, a parenthesis, a comment or a `?` (which starts a
    /// token, as in Fast Downward's reader: IPC files write `(at?x)` for `(at ?x)`).
    fn read_atom(&mut self, start: usize) -> SExpr {
        while let Some(&b) = self.bytes.get(self.pos) {
            let starts_variable = b == b'?' && self.pos > start;
            if b.is_ascii_whitespace() || b == b'(' || b == b')' || b == b';' || starts_variable {
                break;
            }
            self.pos += 1;
        }
        let text = self.source.text()[start..self.pos].to_lowercase();
        SExpr::Atom(text, Span::new(start, self.pos))
    }
}

/// The error for a file that ends with the `(` at `outer` open. Counting parentheses
/// only finds the outermost `(` left open; where the indentation shows which `(` lost
/// its `)`, the error points there instead (as rustc's unclosed-delimiter hints do).
fn unclosed(source: &Source, outer: usize) -> ParseError {
    let at = source.locate(Span::new(outer, outer + 1));
    match likely_unclosed(source.text()) {
        Some((paren, line)) if paren != outer => ParseError::new(
            source,
            Span::new(paren, paren + 1),
            format!(
                "unclosed `(`: the file ends with the `(` at {}:{} open, and most likely this is the `(` that lacks its `)`: it is still open where line {} begins no deeper",
                at.line,
                at.column,
                line + 1
            ),
        ),
        _ => ParseError::new(
            source,
            Span::new(outer, outer + 1),
            "unclosed `(`: expected `)` before the end of the file",
        ),
    }
}

/// The innermost `(` still open where a later line begins at its own line's
/// indentation or less (lines that begin with `)` aside), with that line's index. Only
/// a `(` on a line indented deeper than its enclosing `(`'s line counts, since many
/// files (the IPC's among them) do not indent every level; tabs count to the next
/// multiple of eight columns. In a well-formed file no `(` is such; the answer is a
/// hint, as good as the file's indentation.
fn likely_unclosed(text: &str) -> Option<(usize, usize)> {
    let bytes = text.as_bytes();
    let mut open: Vec<Open> = Vec::new();
    let (mut i, mut line, mut indent) = (0, 0, 0);
    let mut line_start = true;
    while i < bytes.len() {
        if line_start {
            line_start = false;
            (i, indent) = indentation(bytes, i);
            if !matches!(bytes.get(i), None | Some(b'\n' | b'\r' | b';' | b')')) {
                if let Some(paren) = ended_by(&open, line, indent) {
                    return Some((paren, line));
                }
            }
            continue;
        }
        match bytes[i] {
            b';' => i += bytes[i..].iter().take_while(|&&b| b != b'\n').count() - 1,
            b'\n' => {
                line += 1;
                line_start = true;
            }
            b'(' => open.push(Open {
                at: i,
                indent,
                line,
            }),
            b')' => {
                open.pop();
            }
            _ => {}
        }
        i += 1;
    }
    None
}

/// An open `(` of [`likely_unclosed`]'s scan.
struct Open {
    at: usize,
    /// The indentation of its line.
    indent: usize,
    line: usize,
}

/// Where line `i` begins past its indentation, and its indentation in columns.
fn indentation(bytes: &[u8], mut i: usize) -> (usize, usize) {
    let mut indent = 0;
    while let Some(&b) = bytes.get(i).filter(|&&b| b == b' ' || b == b'\t') {
        indent = if b == b'\t' {
            indent / 8 * 8 + 8
        } else {
            indent + 1
        };
        i += 1;
    }
    (i, indent)
}

/// The innermost `(` of `open` that a line `line` beginning at `indent` shows should
/// have been closed before it (see [`likely_unclosed`]).
fn ended_by(open: &[Open], line: usize, indent: usize) -> Option<usize> {
    // Only where the file indents a form deeper than the one it is in.
    open.windows(2)
        .rev()
        .find(|w| w[1].line < line && w[1].indent > w[0].indent && indent <= w[1].indent)
        .map(|w| w[1].at)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(text: &str) -> Result<Vec<SExpr>> {
        read_all(&Source::new("t", text))
    }

    #[test]
    fn a_file_that_is_not_pddl_says_so_at_its_start() {
        let src = Source::new("d.pddl", "tree HEAD:psr-small/\n\np01-domain.pddl\n");
        let e = read_one(&src).unwrap_err().to_string();
        assert!(
            e.contains("1:1") && e.contains("does not look like a PDDL file"),
            "{e}"
        );
    }

    #[test]
    fn nesting_is_bounded_with_the_place_it_goes_too_deep() {
        let ok = format!("{}{}", "(".repeat(MAX_DEPTH), ")".repeat(MAX_DEPTH));
        assert!(read(&ok).is_ok());
        let deep = format!("{}{}", "(\n".repeat(100_000), ")".repeat(100_000));
        let err = read(&deep).unwrap_err().to_string();
        assert!(
            err.contains("deeper than 256") && err.contains("t:257"),
            "{err}"
        );
    }

    #[test]
    fn reads_nested_lists_lowercased_without_comments() {
        let e = read("(A (b ?X) ; comment (\n :Init)").unwrap();
        assert_eq!(e.len(), 1);
        let items = e[0].as_list().unwrap();
        assert!(items[0].is_atom("a"));
        assert!(items[1].as_list().unwrap()[1].is_atom("?x"));
        assert!(items[2].is_atom(":init"));
    }

    #[test]
    fn a_question_mark_starts_a_token_as_in_fast_downwards_reader() {
        let e = read("(at?x?y)").unwrap();
        let items = e[0].as_list().unwrap();
        let atoms: Vec<&str> = items.iter().filter_map(SExpr::as_atom).collect();
        assert_eq!(atoms, ["at", "?x", "?y"]);
    }

    #[test]
    fn reports_unclosed_paren_at_its_position() {
        let err = read("(a\n  (b c)").unwrap_err();
        assert_eq!((err.location.line, err.location.column), (1, 1));
        assert!(err.message.contains("unclosed"));
    }

    #[test]
    fn an_unclosed_paren_is_found_by_the_indentation_that_follows_it() {
        let text =
            "(define (domain d)\n  (:action a\n     :precondition (and (p)\n     :effect (q)))\n";
        let err = read(text).unwrap_err();
        assert_eq!((err.location.line, err.location.column), (3, 20), "{err}");
        assert!(
            err.message.contains("ends with the `(` at 1:1 open"),
            "{err}"
        );
        assert!(err.message.contains("where line 4 begins"), "{err}");
        // Comments, blank lines and lines that begin with `)` say nothing.
        let text = "(define (domain d)\n  (:action a ; (\n\n     :effect (and (q)\n  )\n  (:action b\n     :effect (r)))\n";
        let err = read(text).unwrap_err();
        assert_eq!((err.location.line, err.location.column), (2, 3), "{err}");
        assert!(err.message.contains("where line 6 begins"), "{err}");
    }

    #[test]
    fn a_missing_last_paren_of_a_well_indented_file_is_the_outer_one() {
        let text =
            "(define (domain d)\n  (:action a\n     :precondition (and (p))\n     :effect (q))\n";
        let err = read(text).unwrap_err();
        assert_eq!((err.location.line, err.location.column), (1, 1), "{err}");
        assert_eq!(
            err.message,
            "unclosed `(`: expected `)` before the end of the file"
        );
        // Nor do files that do not indent the forms of a `(define`, as many IPC files.
        let text = "(define (domain d)\n(:action a\n:effect (p)\n(:action b\n:effect (q)))\n";
        let err = read(text).unwrap_err();
        assert_eq!((err.location.line, err.location.column), (1, 1), "{err}");
    }

    #[test]
    fn reports_stray_close_paren() {
        let err = read("(a)\n )").unwrap_err();
        assert_eq!((err.location.line, err.location.column), (2, 2));
    }

    proptest::proptest! {
        #[test]
        fn never_panics_on_arbitrary_text(text in "[()a-z ;?\n:-]{0,60}") {
            let _ = read(&text);
        }
    }
}
