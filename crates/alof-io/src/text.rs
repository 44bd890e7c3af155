//! Shared helpers of the text readers: lines, tokens and number parsing on raw bytes.
//!
//! Files are read as bytes, never as one `String`: a Latin-1 comment must not make a mesh
//! unreadable, and no line is copied into a `String`. Only a number token is checked as UTF-8
//! (a few bytes) before parsing.
//!
//! Floats are parsed with `str::parse::<f64>`: since Rust 1.55 it is an Eisel-Lemire
//! implementation (a port of `fast_float`), correctly rounded and within a few percent of the
//! `fast-float2`/`lexical-core` crates, so an extra dependency would not pay for itself. It
//! accepts `nan`, `inf` and `infinity` (any case), which are passed through to cleaning.

/// Whitespace between tokens (ASCII space, tab, CR, vertical tab, form feed).
#[inline]
pub(crate) fn is_space(b: u8) -> bool {
    matches!(b, b' ' | b'\t' | b'\r' | 0x0b | 0x0c)
}

/// Skips a UTF-8 byte order mark.
pub(crate) fn strip_bom(data: &[u8]) -> &[u8] {
    data.strip_prefix(&[0xef, 0xbb, 0xbf][..]).unwrap_or(data)
}

/// Lines of a buffer without their `\n` or `\r\n`, numbered from 1.
pub(crate) struct Lines<'a> {
    data: &'a [u8],
    pos: usize,
    line: usize,
}

impl<'a> Lines<'a> {
    pub(crate) fn new(data: &'a [u8]) -> Self {
        Lines {
            data,
            pos: 0,
            line: 0,
        }
    }

    /// Byte offset of the start of the next line.
    pub(crate) fn offset(&self) -> usize {
        self.pos
    }

    /// Bytes not yet returned.
    pub(crate) fn remaining(&self) -> usize {
        self.data.len() - self.pos
    }
}

impl<'a> Iterator for Lines<'a> {
    type Item = (usize, &'a [u8]);

    #[inline]
    fn next(&mut self) -> Option<Self::Item> {
        if self.pos >= self.data.len() {
            return None;
        }
        let rest = &self.data[self.pos..];
        let (line, advance) = match rest.iter().position(|&b| b == b'\n') {
            Some(end) => (&rest[..end], end + 1),
            None => (rest, rest.len()),
        };
        self.pos += advance;
        self.line += 1;
        let line = line.strip_suffix(b"\r").unwrap_or(line);
        Some((self.line, line))
    }
}

/// Whitespace-separated tokens across lines, tracking the line number (for formats that are not
/// line-oriented: ascii PLY and STL).
pub(crate) struct TokenStream<'a> {
    data: &'a [u8],
    pos: usize,
    line: usize,
    last_line: usize,
}

impl<'a> TokenStream<'a> {
    /// Tokens of `data` from byte `pos`, which is on line `line` (1-based).
    pub(crate) fn new(data: &'a [u8], pos: usize, line: usize) -> Self {
        TokenStream {
            data,
            pos: pos.min(data.len()),
            line,
            last_line: line,
        }
    }

    /// The next token, or `None` at the end of the data.
    #[inline]
    pub(crate) fn next_token(&mut self) -> Option<&'a [u8]> {
        let d = self.data;
        while self.pos < d.len() && (is_space(d[self.pos]) || d[self.pos] == b'\n') {
            if d[self.pos] == b'\n' {
                self.line += 1;
            }
            self.pos += 1;
        }
        if self.pos >= d.len() {
            return None;
        }
        let start = self.pos;
        while self.pos < d.len() && !is_space(d[self.pos]) && d[self.pos] != b'\n' {
            self.pos += 1;
        }
        self.last_line = self.line;
        Some(&d[start..self.pos])
    }

    /// Skips the rest of the current line (after the last token returned).
    pub(crate) fn skip_line(&mut self) {
        match self.data[self.pos..].iter().position(|&b| b == b'\n') {
            Some(p) => {
                self.pos += p + 1;
                self.line += 1;
            }
            None => self.pos = self.data.len(),
        }
    }

    /// Line of the last token returned.
    pub(crate) fn last_line(&self) -> usize {
        self.last_line
    }

    /// Bytes not yet read.
    pub(crate) fn remaining(&self) -> usize {
        self.data.len() - self.pos
    }
}

/// The whitespace-separated tokens of a line.
#[inline]
pub(crate) fn tokens(line: &[u8]) -> impl Iterator<Item = &[u8]> {
    line.split(|&b| is_space(b)).filter(|t| !t.is_empty())
}

/// The part of a line before a `#` comment.
#[inline]
pub(crate) fn strip_comment(line: &[u8]) -> &[u8] {
    match line.iter().position(|&b| b == b'#') {
        Some(p) => &line[..p],
        None => line,
    }
}

/// Whether the line holds nothing but whitespace.
#[inline]
pub(crate) fn is_blank(line: &[u8]) -> bool {
    line.iter().all(|&b| is_space(b))
}

/// Parses a float token (`1`, `-2.5e-3`, `.5`, `nan`, `inf`...).
#[inline]
pub(crate) fn parse_f64(token: &[u8]) -> Option<f64> {
    std::str::from_utf8(token).ok()?.parse::<f64>().ok()
}

/// Parses a decimal integer token with an optional sign; `None` on anything else or overflow.
#[inline]
pub(crate) fn parse_i64(token: &[u8]) -> Option<i64> {
    let (negative, digits) = match token.first()? {
        b'-' => (true, &token[1..]),
        b'+' => (false, &token[1..]),
        _ => (false, token),
    };
    if digits.is_empty() {
        return None;
    }
    let mut value: i64 = 0;
    for &b in digits {
        let d = b.wrapping_sub(b'0');
        if d > 9 {
            return None;
        }
        value = value.checked_mul(10)?.checked_sub(i64::from(d))?;
    }
    // Accumulated negatively so that i64::MIN parses.
    if negative {
        Some(value)
    } else {
        value.checked_neg()
    }
}

/// A token shown in a message: quoted text cut to a readable length (tabs and line ends
/// escaped), or, where it is not text (invalid UTF-8 or other control characters: a binary or
/// random file), its first bytes in hex, so that a message never carries terminal garbage.
pub(crate) fn show(token: &[u8]) -> String {
    const MAX: usize = 40;
    const MAX_BYTES: usize = 8;
    let Ok(text) = std::str::from_utf8(token) else {
        return binary(token, MAX_BYTES);
    };
    if text
        .chars()
        .any(|c| c.is_control() && !matches!(c, '\t' | '\r' | '\n'))
    {
        return binary(token, MAX_BYTES);
    }
    let mut out: String = text
        .chars()
        .take(MAX)
        .flat_map(char::escape_debug)
        .collect();
    if text.chars().count() > MAX {
        out.push('…');
    }
    format!("'{out}'")
}

/// `binary data (bytes 6f 17 1f …)`: the first `max` bytes of `token` in hex.
fn binary(token: &[u8], max: usize) -> String {
    let mut out = String::from("binary data (bytes");
    for b in token.iter().take(max) {
        out.push_str(&format!(" {b:02x}"));
    }
    if token.len() > max {
        out.push_str(" …");
    }
    out.push(')');
    out
}

/// Capacity to reserve for `announced` items when the rest of the input, `remaining` bytes,
/// can hold at most `remaining / min_bytes_each` of them: a lying header cannot make us
/// allocate more than the file could describe.
#[inline]
pub(crate) fn capped(announced: u64, remaining: usize, min_bytes_each: usize) -> usize {
    let possible = remaining / min_bytes_each.max(1);
    usize::try_from(announced)
        .unwrap_or(usize::MAX)
        .min(possible)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shown_tokens_are_text_or_hex_never_garbage() {
        assert_eq!(show(b"PLY"), "'PLY'");
        assert_eq!(show("é".as_bytes()), "'é'");
        assert_eq!(show(b"o\x17\x1f"), "binary data (bytes 6f 17 1f)");
        assert_eq!(
            show(b"\xff\xfe\x00\x01\x02\x03\x04\x05\x06"),
            "binary data (bytes ff fe 00 01 02 03 04 05 …)"
        );
        let long = [b'a'; 50];
        assert_eq!(show(&long), format!("'{}…'", "a".repeat(40)));
    }

    #[test]
    fn lines_strip_crlf_and_count() {
        let v: Vec<_> = Lines::new(b"a\r\nb\n\nc").collect();
        assert_eq!(
            v,
            vec![
                (1, &b"a"[..]),
                (2, &b"b"[..]),
                (3, &b""[..]),
                (4, &b"c"[..])
            ]
        );
        assert_eq!(Lines::new(b"").count(), 0);
        assert_eq!(Lines::new(b"x\n").count(), 1);
    }

    #[test]
    fn token_stream_tracks_lines() {
        let mut t = TokenStream::new(b"a b\r\n\n c # d\ne", 0, 1);
        assert_eq!(t.next_token(), Some(&b"a"[..]));
        assert_eq!(t.next_token(), Some(&b"b"[..]));
        assert_eq!(t.last_line(), 1);
        assert_eq!(t.next_token(), Some(&b"c"[..]));
        assert_eq!(t.last_line(), 3);
        t.skip_line();
        assert_eq!(t.next_token(), Some(&b"e"[..]));
        assert_eq!(t.last_line(), 4);
        assert_eq!(t.next_token(), None);
        assert_eq!(t.remaining(), 0);
        t.skip_line();
    }

    #[test]
    fn integers() {
        assert_eq!(parse_i64(b"0"), Some(0));
        assert_eq!(parse_i64(b"-17"), Some(-17));
        assert_eq!(parse_i64(b"+5"), Some(5));
        assert_eq!(parse_i64(b"-9223372036854775808"), Some(i64::MIN));
        assert_eq!(parse_i64(b"9223372036854775808"), None);
        assert_eq!(parse_i64(b"-"), None);
        assert_eq!(parse_i64(b""), None);
        assert_eq!(parse_i64(b"1.0"), None);
        assert_eq!(parse_i64(b"1a"), None);
    }

    #[test]
    fn floats() {
        assert_eq!(parse_f64(b"-.5"), Some(-0.5));
        assert_eq!(parse_f64(b"1e3"), Some(1000.0));
        assert!(parse_f64(b"nan").is_some_and(f64::is_nan));
        assert_eq!(parse_f64(b"-inf"), Some(f64::NEG_INFINITY));
        assert_eq!(parse_f64(b"1,5"), None);
        assert_eq!(parse_f64(&[0xff, 0x31]), None);
    }

    #[test]
    fn show_cuts_and_escapes() {
        assert_eq!(show(b"ab\tc"), "'ab\\tc'");
        assert!(show(&[b'x'; 100]).ends_with("…'"));
    }

    #[test]
    fn capped_limits_by_remaining_bytes() {
        assert_eq!(capped(4_000_000_000, 1000, 12), 83);
        assert_eq!(capped(5, 1000, 12), 5);
        assert_eq!(capped(u64::MAX, 0, 0), 0);
    }
}
