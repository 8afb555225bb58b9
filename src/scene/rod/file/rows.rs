//! `shape = "file"` rods: points, and optionally triads, from a CSV in the
//! rod snapshot format (`x,y,z` or `x,y,z,d1x,…,d3z`, one row per point), so
//! any snapshot a run wrote can start a new one.

use super::RodData;
use crate::scene::text::echo;
use glam::{DMat3, DVec3};
use std::path::Path;

/// The columns of a rod file with triads, which are the columns of a rod
/// snapshot (`output::rod` writes them), so any snapshot can start a run.
pub const ROD_HEADER: &str = "x,y,z,d1x,d1y,d1z,d2x,d2y,d2z,d3x,d3y,d3z";

/// Largest rod file read (a million points at full precision is ~250 MB;
/// the points bound of a rod is 10⁶).
const MAX_FILE_BYTES: u64 = 512 << 20;

/// How far from orthonormal and right-handed a given triad may be: the
/// snapshot writer's shortest round-trip digits are exact, so anything
/// larger is a different file format or hand-made data.
const TRIAD_TOLERANCE: f64 = 1e-6;

/// Read and check the file; an error is one line naming the file, the row
/// and what to do.
pub(super) fn read(path: &Path, closed: bool) -> Result<RodData, String> {
    let shown = echo(&path.display().to_string(), 200);
    let text = read_capped(path, &shown)?;
    // Numbers only: no quoting, so a field is exactly what stands between
    // the commas; rows may have any length (checked below, with the line).
    let mut csv = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .quoting(false)
        .from_reader(text.as_bytes());
    let records: Vec<csv::StringRecord> = csv
        .records()
        .collect::<Result<_, _>>()
        .map_err(|e| format!("cannot read {shown}: {e}"))?;
    // Lines of blanks are skipped (empty ones the reader skips itself).
    let mut rows = records
        .into_iter()
        .filter(|r| !(r.len() == 1 && r[0].trim().is_empty()));
    let Some(header) = rows.next() else {
        return Err(format!(
            "{shown} is empty; it needs a header x,y,z[,d1x,…,d3z] and one row per point"
        ));
    };
    let cols = columns(&header, &shown)?;
    let mut x = Vec::new();
    let mut triad = Vec::new();
    for r in rows {
        let row = line_of(&r);
        let v = numbers(&r, cols, &shown)?;
        let p = DVec3::new(v[0], v[1], v[2]);
        if x.last() == Some(&p) {
            return Err(format!(
                "{shown} line {row}: the same point as the line before; consecutive points must differ"
            ));
        }
        x.push(p);
        if cols == 12 {
            triad.push(frame(&v, row, &shown)?);
        }
    }
    let need = if closed { 8 } else { 2 };
    if x.len() < need {
        return Err(format!(
            "{shown} has {} points; {} rod needs at least {need}",
            x.len(),
            if closed { "a closed" } else { "an open" }
        ));
    }
    if closed && x.first() == x.last() {
        return Err(format!(
            "{shown}: the last point repeats the first; a closed rod lists each point once \
             (the segment back to the first point is implied by closed = true)"
        ));
    }
    Ok(RodData {
        x,
        triad: (cols == 12).then_some(triad),
    })
}

/// The file's text, refused past [`MAX_FILE_BYTES`].
fn read_capped(path: &Path, shown: &str) -> Result<String, String> {
    let meta = std::fs::metadata(path).map_err(|e| format!("cannot read {shown}: {e}"))?;
    if meta.len() > MAX_FILE_BYTES {
        return Err(format!(
            "{shown} is {} bytes, more than the {MAX_FILE_BYTES} bytes a rod file may be",
            meta.len()
        ));
    }
    std::fs::read_to_string(path).map_err(|e| format!("cannot read {shown}: {e}"))
}

/// The 1-based line a row starts on.
fn line_of(r: &csv::StringRecord) -> u64 {
    r.position().map_or(0, |p| p.line())
}

/// A row as it was written (what stands between its commas).
fn as_written(r: &csv::StringRecord) -> String {
    r.iter().collect::<Vec<_>>().join(",")
}

/// 3 or 12, by the header.
fn columns(header: &csv::StringRecord, shown: &str) -> Result<usize, String> {
    let names: Vec<&str> = header.iter().map(str::trim).collect();
    let full = ROD_HEADER.split(',').collect::<Vec<_>>();
    match names.as_slice() {
        n if n == &full[..3] => Ok(3),
        n if n == full.as_slice() => Ok(12),
        _ => Err(format!(
            "{shown} line {}: header '{}' must be 'x,y,z' or '{}'",
            line_of(header),
            echo(&as_written(header), 120),
            ROD_HEADER
        )),
    }
}

/// The row's `cols` finite numbers.
fn numbers(r: &csv::StringRecord, cols: usize, shown: &str) -> Result<Vec<f64>, String> {
    let row = line_of(r);
    let v: Vec<f64> = r
        .iter()
        .map(|s| s.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| {
            format!(
                "{shown} line {row}: '{}' is not {cols} numbers",
                echo(&as_written(r), 80)
            )
        })?;
    if v.len() != cols {
        return Err(format!(
            "{shown} line {row}: {} columns, the header has {cols}",
            v.len()
        ));
    }
    if v.iter().any(|a| !a.is_finite()) {
        return Err(format!(
            "{shown} line {row}: every value must be finite, got '{}'",
            echo(&as_written(r), 80)
        ));
    }
    Ok(v)
}

/// D1, D2, D3 of a 12-column row: orthonormal and right-handed.
fn frame(v: &[f64], row: u64, shown: &str) -> Result<DMat3, String> {
    let d = DMat3::from_cols(
        DVec3::new(v[3], v[4], v[5]),
        DVec3::new(v[6], v[7], v[8]),
        DVec3::new(v[9], v[10], v[11]),
    );
    let off = (d.transpose() * d - DMat3::IDENTITY)
        .to_cols_array()
        .iter()
        .fold(0.0f64, |m, a| m.max(a.abs()));
    if off > TRIAD_TOLERANCE || d.determinant() < 0.0 {
        return Err(format!(
            "{shown} line {row}: D1, D2, D3 must be orthonormal and right-handed \
             (|DᵀD − I| = {off:.1e}, det = {:.3}); leave the d columns out to get a twist-free frame",
            d.determinant()
        ));
    }
    Ok(d)
}
