//! Shared pieces of the text readers and writers: a whitespace tokenizer that counts lines,
//! strict number parsing, and shortest round-trip float formatting.

use std::io::Write;

/// A whitespace-separated token stream over bytes that tracks 1-based line numbers and
/// skips comments (from `comment` to the end of the line).
///
/// Works on bytes, not `str`: comments in real files are often Latin-1.
pub(crate) struct Tokens<'a> {
    data: &'a [u8],
    pos: usize,
    line: u64,
    comment: Option<u8>,
}

impl<'a> Tokens<'a> {
    /// Starts at byte `pos` of `data`, which is on line `line`.
    pub(crate) fn new(data: &'a [u8], pos: usize, line: u64, comment: Option<u8>) -> Self {
        Tokens { data, pos: pos.min(data.len()), line, comment }
    }

    /// The line the cursor is on (the line of the token just returned).
    pub(crate) fn line(&self) -> u64 {
        self.line
    }

    /// The line of the next token (skipping blanks and comments first).
    pub(crate) fn peek_line(&mut self) -> u64 {
        self.skip_blank(false);
        self.line
    }

    /// Bytes not yet consumed.
    pub(crate) fn left(&self) -> u64 {
        (self.data.len() - self.pos) as u64
    }

    /// Skips blanks and comments; stops at a newline if `stop_at_newline`.
    fn skip_blank(&mut self, stop_at_newline: bool) {
        while let Some(&b) = self.data.get(self.pos) {
            if b == b'\n' {
                if stop_at_newline {
                    return;
                }
                self.line += 1;
                self.pos += 1;
            } else if b.is_ascii_whitespace() {
                self.pos += 1;
            } else if Some(b) == self.comment {
                while self.data.get(self.pos).is_some_and(|&c| c != b'\n') {
                    self.pos += 1;
                }
            } else {
                return;
            }
        }
    }

    fn take_token(&mut self) -> Option<&'a [u8]> {
        let start = self.pos;
        while self.data.get(self.pos).is_some_and(|&b| !b.is_ascii_whitespace() && Some(b) != self.comment) {
            self.pos += 1;
        }
        (self.pos > start).then(|| &self.data[start..self.pos])
    }

    /// The next token, crossing line ends.
    pub(crate) fn next_token(&mut self) -> Option<&'a [u8]> {
        self.skip_blank(false);
        self.take_token()
    }

    /// The next token on the current line, or `None` at the end of the line.
    pub(crate) fn next_on_line(&mut self) -> Option<&'a [u8]> {
        self.skip_blank(true);
        self.take_token()
    }

    /// Skips the rest of the current line, including its newline.
    pub(crate) fn skip_line(&mut self) {
        while let Some(&b) = self.data.get(self.pos) {
            self.pos += 1;
            if b == b'\n' {
                self.line += 1;
                return;
            }
        }
    }
}

/// Parses a decimal float (Rust syntax: `1`, `-1.5e-3`, `.5`, `inf`, `nan`). The result may
/// be non-finite; callers decide whether that is an error.
pub(crate) fn parse_f64(tok: &[u8]) -> Option<f64> {
    std::str::from_utf8(tok).ok()?.parse().ok()
}

/// Like [`parse_f64`], rounding to the nearest `f32` (as a PLY `float` property means).
pub(crate) fn parse_f32(tok: &[u8]) -> Option<f32> {
    std::str::from_utf8(tok).ok()?.parse().ok()
}

/// Parses a decimal integer with an optional sign.
pub(crate) fn parse_i64(tok: &[u8]) -> Option<i64> {
    std::str::from_utf8(tok).ok()?.parse().ok()
}

/// Parses a non-negative decimal integer.
pub(crate) fn parse_u64(tok: &[u8]) -> Option<u64> {
    std::str::from_utf8(tok).ok()?.parse().ok()
}

/// Appends the shortest decimal text that parses back to exactly `x` (plain notation for
/// moderate magnitudes, exponent notation otherwise, so 1e300 stays short).
pub(crate) fn push_f64(out: &mut Vec<u8>, x: f64) {
    let a = x.abs();
    // Writing to a Vec cannot fail.
    let _ = if a == 0.0 || (1e-5..1e16).contains(&a) { write!(out, "{x}") } else { write!(out, "{x:e}") };
}

/// Appends the shortest decimal text that parses back (as `f32`) to exactly `x`.
pub(crate) fn push_f32(out: &mut Vec<u8>, x: f32) {
    let a = x.abs();
    let _ = if a == 0.0 || (1e-5..1e16).contains(&a) { write!(out, "{x}") } else { write!(out, "{x:e}") };
}

/// Appends an unsigned integer in decimal (without going through `fmt`).
pub(crate) fn push_u64(out: &mut Vec<u8>, x: u64) {
    let mut buf = [0u8; 20];
    let mut i = buf.len();
    let mut v = x;
    loop {
        i -= 1;
        buf[i] = b'0' + (v % 10) as u8;
        v /= 10;
        if v == 0 {
            break;
        }
    }
    out.extend_from_slice(&buf[i..]);
}

/// A buffered sink that hands full chunks to a `dyn Write`, so formatting goes into a
/// `Vec` (no dynamic dispatch per number).
pub(crate) struct Sink<'w> {
    pub(crate) buf: Vec<u8>,
    w: &'w mut dyn Write,
}

impl<'w> Sink<'w> {
    const CHUNK: usize = 1 << 16;

    pub(crate) fn new(w: &'w mut dyn Write) -> Self {
        Sink { buf: Vec::with_capacity(Self::CHUNK + 256), w }
    }

    /// Writes the buffer out if it is full.
    pub(crate) fn maybe_flush(&mut self) -> std::io::Result<()> {
        if self.buf.len() >= Self::CHUNK {
            self.w.write_all(&self.buf)?;
            self.buf.clear();
        }
        Ok(())
    }

    /// Writes out everything buffered.
    pub(crate) fn finish(mut self) -> std::io::Result<()> {
        self.w.write_all(&self.buf)?;
        self.buf.clear();
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tokens_track_lines_and_skip_comments() {
        let src = b"a b # c d\n\n  e\r\nf";
        let mut t = Tokens::new(src, 0, 1, Some(b'#'));
        assert_eq!(t.next_token(), Some(&b"a"[..]));
        assert_eq!(t.line(), 1);
        assert_eq!(t.next_on_line(), Some(&b"b"[..]));
        assert_eq!(t.next_on_line(), None);
        assert_eq!(t.next_token(), Some(&b"e"[..]));
        assert_eq!(t.line(), 3);
        t.skip_line();
        assert_eq!(t.next_token(), Some(&b"f"[..]));
        assert_eq!(t.line(), 4);
        assert_eq!(t.next_token(), None);
    }

    #[test]
    fn float_text_round_trips_exactly() {
        let values = [
            0.0,
            -0.0,
            1.0,
            0.1,
            1.0 / 3.0,
            -2.5e-300,
            1e300,
            f64::MIN_POSITIVE,
            5e-324,
            f64::MAX,
            123456.789,
            f64::from(0.1f32),
        ];
        for x in values {
            let mut s = Vec::new();
            push_f64(&mut s, x);
            let y = parse_f64(&s).unwrap();
            assert_eq!(x.to_bits(), y.to_bits(), "{x} -> {}", String::from_utf8_lossy(&s));
        }
        let mut s = Vec::new();
        push_f64(&mut s, 1e300);
        assert_eq!(s, b"1e300");
        for x in [0.1f32, 1.0 / 3.0, f32::MAX, 1e-40, -7.25] {
            let mut s = Vec::new();
            push_f32(&mut s, x);
            assert_eq!(parse_f32(&s).unwrap().to_bits(), x.to_bits());
        }
    }

    #[test]
    fn integers_format_in_decimal() {
        for x in [0u64, 7, 10, 12345, u64::MAX] {
            let mut s = Vec::new();
            push_u64(&mut s, x);
            assert_eq!(s, x.to_string().as_bytes());
        }
    }

    #[test]
    fn number_parsing_is_strict() {
        assert_eq!(parse_i64(b"-12"), Some(-12));
        assert_eq!(parse_i64(b"1.5"), None);
        assert_eq!(parse_u64(b"-1"), None);
        assert_eq!(parse_f64(b"1e3"), Some(1000.0));
        assert!(parse_f64(b"nan").unwrap().is_nan());
        assert_eq!(parse_f64(b"1,5"), None);
        assert_eq!(parse_f64(&[0xff, b'1']), None);
    }
}
