//! A small lexer for whitespace-separated text formats with `#` comments and `:` separators, that keeps
//! the position of each token for error messages.

use std::collections::VecDeque;

use crate::error::{Location, ParseError};

/// A token's kind.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Tok<'a> {
    Colon,
    Star,
    /// A number; `int` is set when the text is a plain non-negative integer.
    Num {
        value: f64,
        int: Option<u64>,
    },
    /// Anything else: a keyword or a name (validated by the parser where it matters).
    Word(&'a str),
    /// A run that starts like a number but is not one.
    BadNumber(&'a str),
    Eof,
}

/// A token with its position.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Token<'a> {
    pub tok: Tok<'a>,
    pub line: u32,
    pub offset: usize,
    pub line_start: usize,
}

impl Token<'_> {
    /// A description of the token for "found ..." messages.
    pub fn describe(&self) -> String {
        match self.tok {
            Tok::Colon => "`:`".into(),
            Tok::Star => "`*`".into(),
            Tok::Num { value, int: Some(i) } if value == i as f64 => format!("number `{i}`"),
            Tok::Num { value, .. } => format!("number `{value}`"),
            Tok::Word(w) => format!("`{}`", truncate(w)),
            Tok::BadNumber(w) => format!("malformed number `{}`", truncate(w)),
            Tok::Eof => "end of file".into(),
        }
    }
}

fn truncate(s: &str) -> String {
    if s.chars().count() > 40 {
        format!("{}...", s.chars().take(40).collect::<String>())
    } else {
        s.to_string()
    }
}

pub(crate) struct Lexer<'a> {
    src: &'a str,
    bytes: &'a [u8],
    pos: usize,
    line: u32,
    line_start: usize,
    file: Option<&'a str>,
    ahead: VecDeque<Token<'a>>,
    last: Option<Token<'a>>,
}

impl<'a> Lexer<'a> {
    pub fn new(src: &'a str, file: Option<&'a str>) -> Self {
        Lexer {
            src,
            bytes: src.as_bytes(),
            pos: 0,
            line: 1,
            line_start: 0,
            file,
            ahead: VecDeque::new(),
            last: None,
        }
    }

    /// The location of a token (column counted in characters).
    pub fn location(&self, t: &Token<'_>) -> Location {
        let col = self.src.get(t.line_start..t.offset).map(|s| s.chars().count()).unwrap_or(0) + 1;
        Location { file: self.file.map(str::to_string), line: t.line as usize, column: col }
    }

    /// An error at token `t`.
    pub fn error(&self, t: &Token<'_>, expected: impl Into<String>, hint: Option<String>) -> ParseError {
        ParseError { location: self.location(t), found: t.describe(), expected: expected.into(), hint }
    }

    pub fn next(&mut self) -> Token<'a> {
        let t = match self.ahead.pop_front() {
            Some(t) => t,
            None => self.scan(),
        };
        self.last = Some(t);
        t
    }

    /// The last token consumed (or the first of the input), for errors that concern what was just read.
    pub fn last(&self) -> Token<'a> {
        self.last.unwrap_or(Token { tok: Tok::Eof, line: 1, offset: 0, line_start: 0 })
    }

    /// The file name given to the lexer.
    pub fn file(&self) -> Option<&'a str> {
        self.file
    }

    /// The number of the line the lexer has reached.
    pub fn line_count(&self) -> usize {
        self.line as usize
    }

    /// The `k`-th token ahead (0 = next) without consuming it.
    pub fn peek(&mut self, k: usize) -> Token<'a> {
        while self.ahead.len() <= k {
            let t = self.scan();
            self.ahead.push_back(t);
        }
        self.ahead[k]
    }

    fn scan(&mut self) -> Token<'a> {
        let b = self.bytes;
        loop {
            match b.get(self.pos) {
                None => break,
                Some(b'\n') => {
                    self.pos += 1;
                    self.line += 1;
                    self.line_start = self.pos;
                }
                Some(c) if c.is_ascii_whitespace() => self.pos += 1,
                Some(b'#') => {
                    while let Some(&c) = b.get(self.pos) {
                        if c == b'\n' {
                            break;
                        }
                        self.pos += 1;
                    }
                }
                Some(_) => break,
            }
        }
        let start = self.pos;
        let mk = |tok, s: &Self| Token { tok, line: s.line, offset: start, line_start: s.line_start };
        let Some(&c) = b.get(start) else { return mk(Tok::Eof, self) };
        if c == b':' {
            self.pos += 1;
            return mk(Tok::Colon, self);
        }
        let mut end = start;
        while let Some(&c) = b.get(end) {
            if c.is_ascii_whitespace() || c == b':' || c == b'#' {
                break;
            }
            end += 1;
        }
        self.pos = end;
        // Slicing at ASCII boundaries of a str is always valid.
        let text = self.src.get(start..end).unwrap_or("");
        let tok = if text == "*" {
            Tok::Star
        } else if c.is_ascii_digit() || c == b'.' || c == b'-' || c == b'+' {
            number(text)
        } else {
            Tok::Word(text)
        };
        mk(tok, self)
    }
}

fn number(text: &str) -> Tok<'_> {
    let digits = text.strip_prefix('+').unwrap_or(text);
    if !digits.is_empty()
        && digits.bytes().all(|c| c.is_ascii_digit())
        && let Ok(i) = digits.parse::<u64>()
    {
        return Tok::Num { value: i as f64, int: Some(i) };
    }
    // Only plain decimal notation: Rust's parser would also take "inf" and "nan", which cannot start here.
    match text.parse::<f64>() {
        Ok(v) if v.is_finite() => Tok::Num { value: v, int: None },
        _ => Tok::BadNumber(text),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tokens_and_positions() {
        let mut lx = Lexer::new("T:listen # c\n  0.5 -1e-3 * 12 1x", None);
        assert_eq!(lx.next().tok, Tok::Word("T"));
        assert_eq!(lx.next().tok, Tok::Colon);
        assert_eq!(lx.next().tok, Tok::Word("listen"));
        let t = lx.next();
        assert_eq!(t.tok, Tok::Num { value: 0.5, int: None });
        assert_eq!(lx.location(&t).line, 2);
        assert_eq!(lx.location(&t).column, 3);
        assert_eq!(lx.next().tok, Tok::Num { value: -1e-3, int: None });
        assert_eq!(lx.next().tok, Tok::Star);
        assert_eq!(lx.next().tok, Tok::Num { value: 12.0, int: Some(12) });
        assert_eq!(lx.next().tok, Tok::BadNumber("1x"));
        assert_eq!(lx.next().tok, Tok::Eof);
        assert_eq!(lx.next().tok, Tok::Eof);
    }
}
