//! How scene errors show what the user wrote: numbers short, echoed text
//! capped and with control characters escaped, so that a hostile or broken
//! file (a 1 MiB line, a NUL byte, 1e300) cannot flood or garble a terminal.

/// Echoed input is cut after this many characters.
pub const ECHO_CHARS: usize = 80;

/// A number as a person would write it: `0.01`, `-5`, `1e300`, `5e-324`.
///
/// Rust's `Display` for f64 never uses an exponent, so 1e300 would print
/// as 301 digits; ordinary magnitudes keep the plain form tests and users
/// expect ("domain.length = -1").
pub fn num(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 || !v.is_finite() || (1e-4..1e15).contains(&a) {
        let s = format!("{v}");
        if s.len() <= 20 {
            return s;
        }
    }
    format!("{v:e}")
}

/// A computed number to four significant digits: `3.148`, `2.086e302`.
pub fn approx(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    if (1e-4..1e15).contains(&a) {
        let decimals = (3 - a.log10().floor() as i32).max(0) as usize;
        let s = format!("{v:.decimals$}");
        let s = if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        };
        return s;
    }
    let s = format!("{v:.3e}");
    match s.split_once('e') {
        Some((m, e)) if m.contains('.') => {
            format!("{}e{e}", m.trim_end_matches('0').trim_end_matches('.'))
        }
        _ => s,
    }
}

/// `s` made safe to print: control and invisible formatting characters
/// escaped, cut after `max` characters with `…` and the size left out.
pub fn echo(s: &str, max: usize) -> String {
    let mut out = String::new();
    for (shown, (i, c)) in s.char_indices().enumerate() {
        if shown >= max {
            out.push('…');
            out.push_str(&format!(" ({} more bytes)", s.len() - i));
            return out;
        }
        push_escaped(&mut out, c);
    }
    out
}

fn push_escaped(out: &mut String, c: char) {
    match c {
        '\0' => out.push_str("\\0"),
        '\t' => out.push_str("\\t"),
        '\n' => out.push_str("\\n"),
        '\r' => out.push_str("\\r"),
        // Bidirectional overrides and zero-width characters would make the
        // echoed text read differently from the bytes in the file.
        c if c.is_control()
            || matches!(c, '\u{200b}'..='\u{200f}' | '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}' | '\u{feff}') =>
        {
            out.push_str(&format!("\\u{{{:x}}}", c as u32))
        }
        c => out.push(c),
    }
}

/// Where each line starts, so that a file with 10⁵ problems does not
/// rescan the text for each one's line number.
pub struct LineIndex<'t> {
    text: &'t str,
    starts: Vec<usize>,
}

impl<'t> LineIndex<'t> {
    pub fn new(text: &'t str) -> Self {
        let starts = std::iter::once(0)
            .chain(text.match_indices('\n').map(|(i, _)| i + 1))
            .collect();
        LineIndex { text, starts }
    }

    /// 1-based line of byte `offset`.
    pub fn line(&self, offset: usize) -> usize {
        self.starts.partition_point(|&s| s <= offset).max(1)
    }

    /// 1-based line and column (in characters) of byte `offset`.
    pub fn line_col(&self, offset: usize) -> (usize, usize) {
        let offset = floor_char_boundary(self.text, offset.min(self.text.len()));
        let line = self.line(offset);
        let start = self.starts[line - 1];
        (line, self.text[start..offset].chars().count() + 1)
    }
}

/// 1-based line and column of byte `offset` in raw bytes (for text that is
/// not valid UTF-8: the column counts bytes).
pub fn line_col_bytes(bytes: &[u8], offset: usize) -> (usize, usize) {
    let before = &bytes[..offset.min(bytes.len())];
    let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
    let start = before
        .iter()
        .rposition(|&b| b == b'\n')
        .map_or(0, |i| i + 1);
    (line, before.len() - start + 1)
}

/// The line holding byte `offset`, echoed around that point: a long line
/// shows a window with `…` at the cut ends.
pub fn snippet(text: &str, offset: usize) -> String {
    let offset = floor_char_boundary(text, offset.min(text.len()));
    let start = text[..offset].rfind('\n').map_or(0, |i| i + 1);
    let end = text[offset..].find('\n').map_or(text.len(), |i| offset + i);
    let line = &text[start..end];
    let col = text[start..offset].chars().count();
    let skip = col.saturating_sub(ECHO_CHARS / 2);
    let from = line.char_indices().nth(skip).map_or(line.len(), |(i, _)| i);
    let lead = if skip > 0 { "…" } else { "" };
    format!("{lead}{}", echo(&line[from..], ECHO_CHARS))
}

fn floor_char_boundary(s: &str, mut i: usize) -> usize {
    while i > 0 && !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// Serialise a number of turns as an integer when it is one (a twisted
/// ring's `twists`, always whole), so a ring's record keeps the exact text it
/// had when `twists` was an integer key.
pub fn serialize_turns<S: serde::Serializer>(v: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
    match v {
        Some(t) if t.fract() == 0.0 && t.abs() < 9.0e15 => s.serialize_i64(*t as i64),
        Some(t) => s.serialize_f64(*t),
        None => s.serialize_none(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line_col(text: &str, offset: usize) -> (usize, usize) {
        LineIndex::new(text).line_col(offset)
    }

    #[test]
    fn numbers_are_short() {
        assert_eq!(num(1e300), "1e300");
        assert_eq!(num(5e-324), "5e-324");
        assert_eq!(num(-1.0), "-1");
        assert_eq!(num(0.001), "0.001");
        assert_eq!(num(f64::NAN), "NaN");
        assert_eq!(num(1.5e20), "1.5e20");
        assert_eq!(approx(3.1478758388969728), "3.148");
        assert_eq!(approx(2.0860756700940906e302), "2.086e302");
        assert_eq!(approx(337.7), "337.7");
        assert_eq!(approx(1e35), "1e35");
        assert_eq!(approx(50.0), "50");
    }

    #[test]
    fn echo_escapes_and_caps() {
        assert_eq!(echo("a\0b", 80), "a\\0b");
        let long = "x".repeat(1000);
        let e = echo(&long, 80);
        assert!(
            e.starts_with(&"x".repeat(80)) && e.contains("… (920 more bytes)"),
            "{e}"
        );
    }

    #[test]
    fn positions_are_one_based() {
        assert_eq!(line_col("ab\ncd", 4), (2, 2));
        assert_eq!(line_col("ab\ncd", 2), (1, 3));
        assert_eq!(line_col("ab\ncd", 3), (2, 1));
        assert_eq!(line_col("", 0), (1, 1));
        assert_eq!(line_col_bytes(b"ab\ncd", 3), (2, 1));
    }
}
