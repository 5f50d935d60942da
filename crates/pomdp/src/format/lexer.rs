//! A small lexer for whitespace-separated text formats with `#` comments and `:` separators, that keeps
//! the position of each token for error messages.

use std::collections::VecDeque;

use crate::error::{Location, ParseError};

/// A token's kind: the tokens of pomdp-solve's scanner (`scanner.l`, which SARSOP's parser shares).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Tok<'a> {
    Colon,
    Star,
    Minus,
    Plus,
    /// An unsigned number (`12`, `0.5`, `5.`, `1e-3`); `int` is set when it is written as digits only. Signs
    /// are tokens of their own, as in the reference scanner: `- 5` and `0.5-0.25` read as they do there.
    Num {
        value: f64,
        int: Option<u64>,
    },
    /// A name or keyword, `[A-Za-z][A-Za-z0-9_-]*` (the parser tells the two apart).
    Word(&'a str),
    /// A number run into letters or dots (`5x`, `1.2.3`), one that starts with a dot (`.5`), or one too large
    /// for a 64-bit float (`1e999`).
    BadNumber(&'a str),
    /// A character no token starts with (outside comments: anything but a letter, a digit, `-`, `+`, `*`,
    /// `:`, `#`, space, tab, carriage return and newline; a `.` only inside a number).
    Illegal(char),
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
            Tok::Minus => "`-`".into(),
            Tok::Plus => "`+`".into(),
            Tok::Num { value, int: Some(i) } if value == i as f64 => format!("number `{i}`"),
            Tok::Num { value, .. } => format!("number `{value}`"),
            Tok::Word(w) => format!("`{}`", truncate(w)),
            Tok::BadNumber(w) => format!("malformed number `{}`", truncate(w)),
            Tok::Illegal(c) => format!("the character {c:?}"),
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
        let hint = hint.or_else(|| match t.tok {
            Tok::BadNumber(w) if w.starts_with('.') => Some(format!(
                "write `0{w}`: numbers start with a digit in this format (pomdp-solve and SARSOP refuse `{w}` too)"
            )),
            Tok::BadNumber(w) if w.parse::<f64>().is_ok_and(f64::is_infinite) => {
                Some("the number is too large for a 64-bit float".into())
            }
            Tok::BadNumber(_) => Some("put a space between a number and what follows it".into()),
            Tok::Illegal(_) => Some(
                "outside `#` comments the format has only names (a letter, then letters, digits, `_` or `-`), \
                 numbers, `*`, `:`, `+`, `-`, spaces, tabs and newlines"
                    .into(),
            ),
            _ => None,
        });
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
                Some(b' ' | b'\t' | b'\r') => self.pos += 1,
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
        let single = match c {
            b':' => Some(Tok::Colon),
            b'*' => Some(Tok::Star),
            b'-' => Some(Tok::Minus),
            b'+' => Some(Tok::Plus),
            _ => None,
        };
        if let Some(tok) = single {
            self.pos += 1;
            return mk(tok, self);
        }
        let digits = |from: usize| (from..).take_while(|&i| b.get(i).is_some_and(u8::is_ascii_digit)).count();
        let tok = if c.is_ascii_alphabetic() {
            let n = 1 + b[start + 1..]
                .iter()
                .take_while(|c| c.is_ascii_alphanumeric() || **c == b'_' || **c == b'-')
                .count();
            self.pos = start + n;
            Tok::Word(self.src.get(start..self.pos).unwrap_or(""))
        } else if c.is_ascii_digit() || (c == b'.' && b.get(start + 1).is_some_and(u8::is_ascii_digit)) {
            // The scanner's INT `[0-9]+` and FLOAT `[0-9]+ ("." [0-9]* Exp? | ("." [0-9]*)? Exp)`, Exp being
            // `[eE][+-]?[0-9]+`: the longest that matches.
            let mut end = start + digits(start);
            let mut int = c != b'.';
            if b.get(end) == Some(&b'.') {
                end += 1 + digits(end + 1);
                int = false;
            }
            if matches!(b.get(end), Some(b'e' | b'E')) {
                let sign = usize::from(matches!(b.get(end + 1), Some(b'+' | b'-')));
                let exp = digits(end + 1 + sign);
                if exp > 0 {
                    end += 1 + sign + exp;
                    int = false;
                }
            }
            // A number must end where a token can begin: letters or dots straight after it (`5x`, `1.2.3`)
            // make the whole run one malformed number, as does a leading dot.
            let run_on = b.get(end).is_some_and(|c| c.is_ascii_alphanumeric() || *c == b'_' || *c == b'.');
            if run_on {
                end += b[end..]
                    .iter()
                    .take_while(|c| c.is_ascii_alphanumeric() || **c == b'_' || **c == b'.')
                    .count();
            }
            self.pos = end;
            let text = self.src.get(start..end).unwrap_or("");
            if run_on || c == b'.' {
                Tok::BadNumber(text)
            } else if int && let Ok(i) = text.parse::<u64>() {
                Tok::Num { value: i as f64, int: Some(i) }
            } else {
                match text.parse::<f64>() {
                    Ok(v) if v.is_finite() => Tok::Num { value: v, int: None },
                    _ => Tok::BadNumber(text),
                }
            }
        } else {
            // One character (the whole of it, so that the column and the message are right).
            let ch = self.src.get(start..).and_then(|s| s.chars().next()).unwrap_or('?');
            self.pos = start + ch.len_utf8().max(1);
            Tok::Illegal(ch)
        };
        mk(tok, self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn all(src: &str) -> Vec<Tok<'_>> {
        let mut lx = Lexer::new(src, None);
        let mut out = Vec::new();
        loop {
            let t = lx.next().tok;
            if t == Tok::Eof {
                return out;
            }
            out.push(t);
        }
    }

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
        assert_eq!(lx.next().tok, Tok::Minus);
        assert_eq!(lx.next().tok, Tok::Num { value: 1e-3, int: None });
        assert_eq!(lx.next().tok, Tok::Star);
        assert_eq!(lx.next().tok, Tok::Num { value: 12.0, int: Some(12) });
        assert_eq!(lx.next().tok, Tok::BadNumber("1x"));
        assert_eq!(lx.next().tok, Tok::Eof);
        assert_eq!(lx.next().tok, Tok::Eof);
    }

    #[test]
    fn tokens_need_no_space_between_them_as_in_the_reference_scanner() {
        let num = |v: f64| Tok::Num { value: v, int: None };
        assert_eq!(all("0.5-0.25"), [num(0.5), Tok::Minus, num(0.25)]);
        assert_eq!(all("*-1"), [Tok::Star, Tok::Minus, Tok::Num { value: 1.0, int: Some(1) }]);
        assert_eq!(all("obs-left"), [Tok::Word("obs-left")]);
        assert_eq!(all("5. 5.e3 1E+3 2e-1"), [num(5.0), num(5e3), num(1e3), num(0.2)]);
        // What the reference scanner refuses (an illegal `.`, a form feed) is refused here too.
        assert_eq!(all(".5"), [Tok::BadNumber(".5")]);
        assert_eq!(all("1.2.3"), [Tok::BadNumber("1.2.3")]);
        assert_eq!(all("1e999"), [Tok::BadNumber("1e999")]);
        assert_eq!(all("a\x0cb"), [Tok::Word("a"), Tok::Illegal('\x0c'), Tok::Word("b")]);
        assert_eq!(all("\u{e9}"), [Tok::Illegal('\u{e9}')]);
        assert_eq!(all("# \u{e9} in a comment\nx"), [Tok::Word("x")]);
    }
}
