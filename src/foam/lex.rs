//! Tokens of the OpenFOAM file language, recognised with nom combinators on bytes, plus a byte scanner
//! for numbers (the fast path of numeric lists).
//!
//! Word rules follow OpenFOAM's tokenizer: a word runs until whitespace, a quote, `;`, `{`, `}`, `[`, `]`
//! or an unbalanced `)`, so `div(phi,U)` and `laplacian((1|A(U)),p)` are single words. A token that
//! starts like a number is a number only if it ends at a delimiter (`1e` or `2D` are words).

use nom::branch::alt;
use nom::bytes::complete::{tag, take_until, take_while, take_while1};
use nom::combinator::recognize;
use nom::sequence::pair;
use nom::{IResult, Parser};

/// A lexical token.
#[derive(Clone, Debug, PartialEq)]
pub enum Tok<'a> {
    /// A word.
    Word(&'a str),
    /// A quoted string, without quotes.
    Str(String),
    /// An integer literal.
    Label(i64),
    /// A floating-point literal.
    Scalar(f64),
    /// One of `{ } ( ) [ ] ;`.
    Punct(u8),
    /// `#name` (the name without `#`).
    Directive(&'a str),
    /// `$name` or `${name}` (the name without `$` and braces).
    Macro(&'a str),
    /// `#{`: the start of a verbatim block.
    VerbatimOpen,
    /// End of input.
    Eof,
}

/// True for bytes that end a word.
#[inline]
pub fn is_delim(c: u8) -> bool {
    matches!(
        c,
        b' ' | b'\t' | b'\n' | b'\r' | b'\x0c' | b'\x0b' | b'"' | b';' | b'{' | b'}' | b'[' | b']'
    )
}

/// True for bytes that may end a number (a delimiter or a list bracket).
#[inline]
pub fn ends_number(c: u8) -> bool {
    is_delim(c) || c == b'(' || c == b')'
}

fn line_comment(i: &[u8]) -> IResult<&[u8], &[u8]> {
    recognize(pair(tag(&b"//"[..]), take_while(|c| c != b'\n'))).parse_complete(i)
}

fn block_comment(i: &[u8]) -> IResult<&[u8], &[u8]> {
    recognize((tag(&b"/*"[..]), take_until(&b"*/"[..]), tag(&b"*/"[..]))).parse_complete(i)
}

fn spaces(i: &[u8]) -> IResult<&[u8], &[u8]> {
    take_while1(|c: u8| c.is_ascii_whitespace() || c == b'\x0b').parse_complete(i)
}

/// Skips whitespace and comments. Returns the remaining input, or `Err(offset)` of an unterminated
/// `/*` comment.
pub fn skip_ws(i: &[u8]) -> Result<&[u8], usize> {
    let mut rest = i;
    loop {
        match alt((spaces, line_comment, block_comment)).parse_complete(rest) {
            Ok((r, _)) => rest = r,
            Err(_) => {
                if rest.starts_with(b"/*") {
                    return Err(i.len() - rest.len());
                }
                return Ok(rest);
            }
        }
    }
}

/// Length of a word starting at `i[0]` (OpenFOAM's balanced-parenthesis rule).
pub fn word_len(i: &[u8]) -> usize {
    let mut depth = 0usize;
    let mut n = 0;
    while n < i.len() {
        let c = i[n];
        if is_delim(c) {
            break;
        }
        if c == b'/' && n + 1 < i.len() && (i[n + 1] == b'/' || i[n + 1] == b'*') {
            break;
        }
        if c == b'(' {
            depth += 1;
        } else if c == b')' {
            if depth == 0 {
                break;
            }
            depth -= 1;
        }
        n += 1;
    }
    n
}

/// Length of a run of number characters.
#[inline]
pub fn number_len(i: &[u8]) -> usize {
    i.iter()
        .position(|&c| !(c.is_ascii_digit() || matches!(c, b'.' | b'e' | b'E' | b'+' | b'-')))
        .unwrap_or(i.len())
}

/// Parses `s` as an OpenFOAM number: an integer (label) or a float; `nan`, `inf`, `infinity` with an
/// optional sign are floats.
pub fn classify_number(s: &[u8]) -> Option<Tok<'static>> {
    if s.is_empty() {
        return None;
    }
    let digits = if s[0] == b'-' || s[0] == b'+' {
        &s[1..]
    } else {
        s
    };
    if !digits.is_empty()
        && digits.iter().all(u8::is_ascii_digit)
        && let Ok(text) = std::str::from_utf8(s)
        && let Ok(v) = text.parse::<i64>()
    {
        return Some(Tok::Label(v));
    }
    let lower: Vec<u8> = digits.iter().map(|c| c.to_ascii_lowercase()).collect();
    if matches!(lower.as_slice(), b"nan" | b"inf" | b"infinity") {
        let neg = s[0] == b'-';
        let v = if lower == b"nan" {
            f64::NAN
        } else if neg {
            f64::NEG_INFINITY
        } else {
            f64::INFINITY
        };
        return Some(Tok::Scalar(v));
    }
    // Reject forms fast-float accepts but OpenFOAM does not write as numbers.
    if !digits
        .first()
        .is_some_and(|c| c.is_ascii_digit() || *c == b'.')
    {
        return None;
    }
    match fast_float2::parse_partial::<f64, _>(s) {
        Ok((v, n)) if n == s.len() => Some(Tok::Scalar(v)),
        _ => None,
    }
}

/// Reads one token at the start of `i` (which must not start with whitespace or a comment).
/// Returns the token and its length in bytes, or an error message.
pub fn token(i: &[u8]) -> Result<(Tok<'_>, usize), String> {
    let Some(&c) = i.first() else {
        return Ok((Tok::Eof, 0));
    };
    match c {
        b'{' | b'}' | b'(' | b')' | b'[' | b']' | b';' => Ok((Tok::Punct(c), 1)),
        b'"' => {
            let mut n = 1;
            let mut s = Vec::new();
            while n < i.len() {
                match i[n] {
                    b'\\' if n + 1 < i.len() => {
                        // Keep escapes as written except the escaped quote and a line continuation.
                        match i[n + 1] {
                            b'"' => s.push(b'"'),
                            b'\n' => {}
                            other => {
                                s.push(b'\\');
                                s.push(other);
                            }
                        }
                        n += 2;
                    }
                    b'"' => {
                        return Ok((Tok::Str(String::from_utf8_lossy(&s).into_owned()), n + 1));
                    }
                    other => {
                        s.push(other);
                        n += 1;
                    }
                }
            }
            Err("unterminated string: a '\"' is missing".into())
        }
        b'#' => {
            if i.get(1) == Some(&b'{') {
                return Ok((Tok::VerbatimOpen, 2));
            }
            let n = 1 + word_len(&i[1..]);
            let name = std::str::from_utf8(&i[1..n]).map_err(|_| "invalid UTF-8 in directive")?;
            if name.is_empty() {
                return Err("'#' must be followed by a directive name".into());
            }
            Ok((Tok::Directive(name), n))
        }
        b'$' => {
            if i.get(1) == Some(&b'{') {
                let mut depth = 0usize;
                let Some(end) = i.iter().position(|&c| {
                    if c == b'{' {
                        depth += 1;
                    } else if c == b'}' {
                        depth -= 1;
                        return depth == 0;
                    }
                    false
                }) else {
                    return Err("unterminated '${': a '}' is missing".into());
                };
                let name = std::str::from_utf8(&i[2..end]).map_err(|_| "invalid UTF-8 in macro")?;
                return Ok((Tok::Macro(name), end + 1));
            }
            let n = 1 + word_len(&i[1..]);
            let name = std::str::from_utf8(&i[1..n]).map_err(|_| "invalid UTF-8 in macro")?;
            if name.is_empty() {
                return Err("'$' must be followed by a variable name".into());
            }
            Ok((Tok::Macro(name), n))
        }
        _ => {
            if c.is_ascii_digit() || c == b'-' || c == b'+' || c == b'.' {
                let n = number_len(i);
                if n > 0
                    && (n == i.len() || ends_number(i[n]))
                    && let Some(t) = classify_number(&i[..n])
                {
                    return Ok((t, n));
                }
            }
            let n = word_len(i);
            if n == 0 {
                return Err(format!("unexpected character '{}'", c as char));
            }
            if let Some(t) = classify_number(&i[..n]) {
                return Ok((t, n));
            }
            let w = std::str::from_utf8(&i[..n]).map_err(|_| "invalid UTF-8 in word")?;
            Ok((Tok::Word(w), n))
        }
    }
}

/// Scans a whitespace-separated run of numbers up to a `)` (not consumed): the fast path of numeric
/// lists. Returns the numbers, whether all were integers, and the bytes consumed; `None` if anything
/// other than numbers and whitespace comes before the `)`.
pub fn scan_numbers(i: &[u8], out: &mut Vec<f64>) -> Option<(bool, usize)> {
    let mut n = 0;
    let mut all_int = true;
    loop {
        while n < i.len() && i[n].is_ascii_whitespace() {
            n += 1;
        }
        if n >= i.len() {
            return None;
        }
        if i[n] == b')' {
            return Some((all_int, n));
        }
        let len = number_len(&i[n..]);
        if len == 0 || (n + len < i.len() && !ends_number(i[n + len])) {
            return None;
        }
        let s = &i[n..n + len];
        let is_int = s
            .iter()
            .enumerate()
            .all(|(k, c)| c.is_ascii_digit() || (k == 0 && (*c == b'-' || *c == b'+')))
            && s.iter().any(u8::is_ascii_digit);
        if is_int && len <= 18 {
            let (neg, d) = match s[0] {
                b'-' => (true, &s[1..]),
                b'+' => (false, &s[1..]),
                _ => (false, s),
            };
            let mut v: i64 = 0;
            for &c in d {
                v = v * 10 + (c - b'0') as i64;
            }
            out.push(if neg { -(v as f64) } else { v as f64 });
        } else {
            all_int = false;
            if !s
                .iter()
                .find(|c| **c != b'-' && **c != b'+')
                .is_some_and(|c| c.is_ascii_digit() || *c == b'.')
            {
                return None;
            }
            match fast_float2::parse_partial::<f64, _>(s) {
                Ok((v, k)) if k == len => out.push(v),
                _ => return None,
            }
        }
        n += len;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn words_keep_balanced_parentheses() {
        assert_eq!(
            token(b"div(phi,U) x").unwrap(),
            (Tok::Word("div(phi,U)"), 10)
        );
        assert_eq!(
            token(b"laplacian((1|A(U)),p);").unwrap().0,
            Tok::Word("laplacian((1|A(U)),p)")
        );
        assert_eq!(token(b"abc)").unwrap(), (Tok::Word("abc"), 3));
        assert_eq!(token(b"alpha.air;").unwrap().0, Tok::Word("alpha.air"));
    }

    #[test]
    fn numbers_and_lookalikes() {
        assert_eq!(token(b"1 ").unwrap().0, Tok::Label(1));
        assert_eq!(token(b"-3;").unwrap().0, Tok::Label(-3));
        assert_eq!(token(b"1.").unwrap().0, Tok::Scalar(1.0));
        assert_eq!(token(b".1)").unwrap().0, Tok::Scalar(0.1));
        assert_eq!(token(b"1e-3").unwrap().0, Tok::Scalar(1e-3));
        assert_eq!(token(b"inf").unwrap().0, Tok::Scalar(f64::INFINITY));
        assert_eq!(token(b"-inf").unwrap().0, Tok::Scalar(f64::NEG_INFINITY));
        assert_eq!(token(b"infinity").unwrap().0, Tok::Scalar(f64::INFINITY));
        assert_eq!(token(b"inference").unwrap().0, Tok::Word("inference"));
        assert_eq!(token(b"1e").unwrap().0, Tok::Word("1e"));
        assert_eq!(token(b"2D").unwrap().0, Tok::Word("2D"));
        assert!(matches!(token(b"nan").unwrap().0, Tok::Scalar(x) if x.is_nan()));
        assert_eq!(token(b"-").unwrap().0, Tok::Word("-"));
    }

    #[test]
    fn directives_macros_strings() {
        assert_eq!(
            token(b"#include \"x\"").unwrap(),
            (Tok::Directive("include"), 8)
        );
        assert_eq!(token(b"$a.b;").unwrap(), (Tok::Macro("a.b"), 4));
        assert_eq!(token(b"${x}").unwrap(), (Tok::Macro("x"), 4));
        assert_eq!(token(b"#{").unwrap(), (Tok::VerbatimOpen, 2));
        assert_eq!(
            token(b"\"(U|k)Final\" x").unwrap(),
            (Tok::Str("(U|k)Final".into()), 12)
        );
        assert!(token(b"\"abc").is_err());
    }

    #[test]
    fn comments_are_skipped() {
        assert_eq!(skip_ws(b"  // c\n /* x */ a").unwrap(), b"a");
        assert!(skip_ws(b" /* open").is_err());
    }

    #[test]
    fn scanner_reads_numbers() {
        let mut v = Vec::new();
        assert_eq!(scan_numbers(b"1 2 -3)", &mut v), Some((true, 6)));
        assert_eq!(v, vec![1.0, 2.0, -3.0]);
        v.clear();
        assert_eq!(scan_numbers(b"1 2.5e3 )", &mut v), Some((false, 8)));
        assert_eq!(v, vec![1.0, 2500.0]);
        v.clear();
        assert_eq!(scan_numbers(b"1 a)", &mut v), None);
        v.clear();
        assert_eq!(scan_numbers(b"1 1e)", &mut v), None);
    }
}
