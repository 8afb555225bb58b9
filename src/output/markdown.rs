//! Marked regions of a Markdown file, `<!-- KIND:NAME -->` … `<!-- /KIND:NAME -->`.
//!
//! `ibrod bench --section` fills a region of README.md, and the validation
//! report regenerates its sections and summary lines the same way; each
//! leaves every byte outside the region as it was, so a hand-written file
//! can hold generated tables.

/// The two marker lines of one region.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Region {
    pub open: String,
    pub close: String,
}

/// Where a region is in a text.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Found {
    /// From the start of the opening marker to the end of the closing one.
    At(usize, usize),
    /// Neither marker is there.
    Absent,
    /// One marker without the other, or the closing one first: a caller
    /// must not guess which text belongs to the region.
    Broken,
}

impl Region {
    pub fn new(kind: &str, name: &str) -> Region {
        Region {
            open: format!("<!-- {kind}:{name} -->"),
            close: format!("<!-- /{kind}:{name} -->"),
        }
    }

    pub fn find(&self, text: &str) -> Found {
        match (text.find(&self.open), text.find(&self.close)) {
            (Some(a), Some(b)) if a < b => Found::At(a, b + self.close.len()),
            (None, None) => Found::Absent,
            _ => Found::Broken,
        }
    }

    /// The region holding `body`, markers included, with no newline after
    /// the closing marker.
    pub fn block(&self, body: &str) -> String {
        let nl = if body.is_empty() || body.ends_with('\n') {
            ""
        } else {
            "\n"
        };
        format!("{}\n{body}{nl}{}", self.open, self.close)
    }

    /// `text` with the region's body replaced by `body`, when the region is
    /// there (`None` when it is absent or broken: see [`Region::find`]).
    pub fn replace(&self, text: &str, body: &str) -> Option<String> {
        match self.find(text) {
            Found::At(a, b) => Some(format!("{}{}{}", &text[..a], self.block(body), &text[b..])),
            Found::Absent | Found::Broken => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn replace_keeps_every_byte_outside_the_region() {
        let r = Region::new("bench", "x");
        let t = "a ✔\n<!-- bench:x -->\nold\n<!-- /bench:x -->tail";
        assert_eq!(
            r.replace(t, "new").unwrap(),
            "a ✔\n<!-- bench:x -->\nnew\n<!-- /bench:x -->tail"
        );
        assert_eq!(r.replace(t, "new\n"), r.replace(t, "new"));
        assert_eq!(r.find("none"), Found::Absent);
        assert_eq!(r.find("<!-- /bench:x --><!-- bench:x -->"), Found::Broken);
        assert_eq!(r.find("<!-- bench:x -->"), Found::Broken);
        assert_eq!(r.replace("<!-- bench:x -->", "b"), None);
    }
}
