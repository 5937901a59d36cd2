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

/// Reads every top-level S-expression of `source`.
pub fn read_all(source: &Source) -> Result<Vec<SExpr>> {
    let mut reader = Reader {
        source,
        bytes: source.text().as_bytes(),
        pos: 0,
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
        self.pos += 1;
        let mut items = Vec::new();
        loop {
            self.skip_trivia();
            match self.bytes.get(self.pos) {
                None => {
                    return Err(ParseError::new(
                        self.source,
                        Span::new(start, start + 1),
                        "unclosed `(`: expected `)` before the end of the file",
                    ))
                }
                Some(b')') => {
                    self.pos += 1;
                    return Ok(SExpr::List(items, Span::new(start, self.pos)));
                }
                Some(_) => items.push(self.read()?),
            }
        }
    }

    fn read_atom(&mut self, start: usize) -> SExpr {
        while let Some(&b) = self.bytes.get(self.pos) {
            if b.is_ascii_whitespace() || b == b'(' || b == b')' || b == b';' {
                break;
            }
            self.pos += 1;
        }
        let text = self.source.text()[start..self.pos].to_lowercase();
        SExpr::Atom(text, Span::new(start, self.pos))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(text: &str) -> Result<Vec<SExpr>> {
        read_all(&Source::new("t", text))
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
    fn reports_unclosed_paren_at_its_position() {
        let err = read("(a\n  (b c)").unwrap_err();
        assert_eq!((err.location.line, err.location.column), (1, 1));
        assert!(err.message.contains("unclosed"));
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
