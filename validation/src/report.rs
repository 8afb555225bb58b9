//! What every section of VALIDATION.md shares: its result type, the marked
//! regions a section and its summary lines are regenerated in, the cache of
//! rows that take minutes to compute, and the one way a section changes a
//! built-in scene.

use anyhow::{Context, Result, bail};
use ibrod::output::markdown::{Found, Region};
use ibrod::scene::Scene;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// One summary line: agrees with the literature (None: a measurement
/// without a pass mark), and its text.
pub type Verdict = (Option<bool>, String);

/// What a section measured: its Markdown (without markers) and its lines
/// for the summary at the top of the report.
pub struct Section {
    pub markdown: String,
    pub verdicts: Vec<Verdict>,
}

/// The region a regenerable section lives in.
pub fn section_region(name: &str) -> Region {
    Region::new("validate", name)
}

/// The region of a section's lines in the summary.
fn summary_region(name: &str) -> Region {
    Region::new("summary", name)
}

/// `report` with section `name` replaced by `body`, or with the section
/// appended when its markers are absent. Everything outside the markers is
/// left byte for byte.
pub fn splice_section(report: &str, name: &str, body: &str) -> Result<String> {
    let region = section_region(name);
    match region.find(report) {
        Found::At(..) => Ok(region.replace(report, body).unwrap_or_default()),
        Found::Absent => {
            let sep = if report.is_empty() || report.ends_with("\n\n") {
                ""
            } else if report.ends_with('\n') {
                "\n"
            } else {
                "\n\n"
            };
            Ok(format!("{report}{sep}{}\n", region.block(body)))
        }
        Found::Broken => bail!(
            "the report has an unmatched or misordered {} / {} pair; fix or remove the markers and run again",
            region.open,
            region.close
        ),
    }
}

/// The summary's bullet lines.
pub fn verdict_lines(v: &[Verdict]) -> String {
    v.iter()
        .map(|(ok, line)| {
            let mark = match ok {
                Some(true) => "✔",
                Some(false) => "✘",
                None => "•",
            };
            format!("- {mark} {line}\n")
        })
        .collect()
}

/// A section's summary lines between their markers, as the full report
/// writes them.
pub fn summary_block(name: &str, v: &[Verdict]) -> String {
    summary_region(name).block(&verdict_lines(v)) + "\n"
}

/// `report` with the summary lines of section `name` replaced by `v`:
/// between its summary markers, or, where a report written before the
/// markers has none, at the end of the summary list. A report without a
/// summary is left as it is.
pub fn splice_summary(report: &str, name: &str, v: &[Verdict]) -> String {
    let region = summary_region(name);
    if let Found::At(..) = region.find(report) {
        return region
            .replace(report, &verdict_lines(v))
            .unwrap_or_default();
    }
    let block = summary_block(name, v);
    let Some(start) = report.find("\n## Summary\n") else {
        return report.to_string();
    };
    // The list ends at the blank line before the next heading.
    let after = start + "\n## Summary\n".len();
    match report[after..].find("\n\n## ") {
        Some(i) => {
            let at = after + i + 1;
            format!("{}{block}{}", &report[..at], &report[at..])
        }
        None => format!("{report}{block}"),
    }
}

/// The report's text; empty when it does not exist yet.
pub fn read_report(path: &Path) -> Result<String> {
    match std::fs::read_to_string(path) {
        Ok(t) => Ok(t),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(String::new()),
        Err(e) => Err(e).with_context(|| format!("cannot read {}", path.display())),
    }
}

/// Rows saved in `file` when `fits` accepts them, else `compute`d and saved:
/// each row set takes minutes, and sections are regenerated one at a time.
pub fn cached<T: Serialize + for<'de> Deserialize<'de>>(
    file: &Path,
    fits: impl Fn(&[T]) -> bool,
    compute: impl FnOnce() -> Result<Vec<T>>,
) -> Result<Vec<T>> {
    if let Ok(text) = std::fs::read_to_string(file)
        && let Ok(rows) = serde_json::from_str::<Vec<T>>(&text)
        && fits(&rows)
    {
        log::info!("validate: reusing the rows in {}", file.display());
        return Ok(rows);
    }
    let rows = compute()?;
    if let Some(dir) = file.parent() {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    std::fs::write(file, serde_json::to_string_pretty(&rows)? + "\n")
        .with_context(|| format!("cannot write {}", file.display()))?;
    Ok(rows)
}

/// One cached row in `dir/name.json`: recomputed unless the file holds one
/// made with `key`.
pub fn cached_one<T: Serialize + for<'de> Deserialize<'de> + Clone>(
    dir: &Path,
    name: &str,
    key: &str,
    compute: impl FnOnce() -> Result<T>,
) -> Result<T> {
    let rows = cached(
        &dir.join(format!("{name}.json")),
        |r: &[(String, T)]| r.len() == 1 && r[0].0 == key,
        || {
            log::info!("validate: {name}");
            Ok(vec![(key.to_string(), compute()?)])
        },
    )?;
    Ok(rows[0].1.clone())
}

/// A built-in scene as a section runs it: to `end` when given, and on a
/// `cells`³ grid when given (the smoke budget), where each rod's δ width
/// falls back to the new h so the kernel still fits the grid.
pub fn builtin(key: &str, end: Option<f64>, cells: Option<usize>) -> Result<Scene> {
    let (_, mut s) = Scene::load(key)?;
    if let Some(e) = end {
        s.time.end = e;
    }
    if let Some(n) = cells {
        s.domain.cells = n;
        for r in &mut s.rod {
            r.delta_width = None;
        }
    }
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splice_replaces_only_between_markers() {
        let r = "# A\n\ntext\n<!-- validate:x -->\nold\n<!-- /validate:x -->\ntail\n";
        let out = splice_section(r, "x", "new").unwrap();
        assert_eq!(
            out,
            "# A\n\ntext\n<!-- validate:x -->\nnew\n<!-- /validate:x -->\ntail\n"
        );
        let again = splice_section(&out, "x", "new\n").unwrap();
        assert_eq!(again, out);
    }

    #[test]
    fn splice_appends_when_absent_and_refuses_half_pairs() {
        let out = splice_section("# A\n", "x", "b\n").unwrap();
        assert_eq!(out, "# A\n\n<!-- validate:x -->\nb\n<!-- /validate:x -->\n");
        let err = splice_section("<!-- /validate:x --> <!-- validate:x -->", "x", "b")
            .unwrap_err()
            .to_string();
        assert!(err.contains("validate:x"), "{err}");
    }

    /// A regenerated section replaces its own summary lines: between their
    /// markers, or at the end of the summary list of a report written
    /// before the markers existed; the other lines stay byte for byte.
    #[test]
    fn a_regenerated_section_replaces_its_summary_lines() {
        let old = "# R\n\n## Summary\n\n- ✔ one\n- ✘ two\n\n## Body\n\ntext\n";
        let v = vec![(None, "new line".to_string())];
        let once = splice_summary(old, "table4", &v);
        assert_eq!(
            once,
            "# R\n\n## Summary\n\n- ✔ one\n- ✘ two\n<!-- summary:table4 -->\n- • new line\n\
             <!-- /summary:table4 -->\n\n## Body\n\ntext\n"
        );
        let twice = splice_summary(&once, "table4", &[(Some(true), "newer".to_string())]);
        assert!(
            twice.contains("- ✔ newer\n<!-- /summary:table4 -->\n\n## Body"),
            "{twice}"
        );
        assert!(
            !twice.contains("new line") && twice.contains("- ✘ two\n"),
            "{twice}"
        );
        assert_eq!(splice_summary("no summary\n", "table4", &v), "no summary\n");
    }
}
