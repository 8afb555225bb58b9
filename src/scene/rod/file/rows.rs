//! `shape = "file"` rods: points, and optionally triads, from a CSV in the
//! rod snapshot format (`x,y,z` or `x,y,z,d1x,…,d3z`, one row per point), so
//! any snapshot a run wrote can start a new one.
//!
//! A scene is often someone else's, and its `path` may name any file: only
//! a regular file is opened (never blocking on a FIFO), at most
//! [`MAX_FILE_BYTES`] are read whatever size the file claims, and nothing
//! of its content is echoed until its header proved it a rod file (after
//! that, short escaped excerpts of a bad row only).

use super::RodData;
use crate::scene::text::echo;
use glam::{DMat3, DVec3};
use std::io::Read;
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

/// Smallest cosine between a given D³ and the centreline's tangent (60°):
/// the shear moduli keep a running rod's D³ within a few degrees of its
/// tangent, so a snapshot is far inside; at 90° the twist of the first row
/// is NaN and Lk comes out as nonsense.
const MIN_D3_TANGENT_COS: f64 = 0.5;

/// Largest turn of the centreline from one segment to the next, rad (a
/// quarter turn, as for the rest shape: `MAX_TURN_PER_SEGMENT`): beyond it
/// the discrete rod does not resolve its own shape, and a path that doubles
/// back (anti-parallel segments) has no tangent at the turn.
const MAX_PATH_TURN: f64 = std::f64::consts::FRAC_PI_2;

/// Characters of a bad row echoed once the header proved a rod file.
const ROW_ECHO: usize = 40;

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
    // The reader's errors name positions, not content; the text is UTF-8.
    let records: Vec<csv::StringRecord> = csv
        .records()
        .collect::<Result<_, _>>()
        .map_err(|e| format!("cannot read {shown} as CSV: {e}"))?;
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
    let mut line = Vec::new();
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
        line.push(row);
        if cols == 12 {
            triad.push(frame(&v, row, &shown)?);
        }
    }
    checked(
        x,
        (cols == 12).then_some(triad),
        line,
        closed,
        &shown,
        "line",
    )
}

/// A rod's points (and triads) given in memory (the Python package's
/// `Scene.add_rod`), checked as a rod file's rows are; `shown` names them
/// in messages, and a row is its 0-based index.
pub(super) fn from_memory(
    x: Vec<DVec3>,
    triad: Option<Vec<DMat3>>,
    closed: bool,
    shown: &str,
) -> Result<RodData, String> {
    if let Some(t) = &triad
        && t.len() != x.len()
    {
        return Err(format!(
            "{shown}: {} triads for {} points; give one triad per point, or none",
            t.len(),
            x.len()
        ));
    }
    for (k, p) in x.iter().enumerate() {
        if !p.is_finite() {
            return Err(format!(
                "{shown} row {k}: every value must be finite, got {p}"
            ));
        }
        if k > 0 && x[k - 1] == *p {
            return Err(format!(
                "{shown} row {k}: the same point as the row before; consecutive points must differ"
            ));
        }
    }
    if let Some(t) = &triad {
        for (k, d) in t.iter().enumerate() {
            let v: Vec<f64> = std::iter::repeat_n(0.0, 3)
                .chain(d.to_cols_array())
                .collect();
            frame(&v, k as u64, shown).map_err(|e| e.replacen(" line ", " row ", 1))?;
        }
    }
    let line = (0..x.len() as u64).collect();
    checked(x, triad, line, closed, shown, "row")
}

/// The checks on a rod's rows as a whole; `word` is what a row is called
/// in messages ("line" of a file, "row" of an array).
fn checked(
    x: Vec<DVec3>,
    triad: Option<Vec<DMat3>>,
    line: Vec<u64>,
    closed: bool,
    shown: &str,
    word: &str,
) -> Result<RodData, String> {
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
    if closed && collinear(&x) {
        return Err(format!(
            "{shown}: closed = true, but all {} points lie on one straight line, so the closed rod \
             would run back over itself; a closed rod's points must go round a loop (or leave closed out \
             for an open rod)",
            x.len()
        ));
    }
    path_turns(&x, &line, closed, shown, word)?;
    if let Some(t) = &triad {
        d3_along_tangent(&x, t, &line, closed, shown, word)?;
    }
    Ok(RodData { x, triad, line })
}

/// Whether every point lies on the line through the first point and the
/// one farthest from it (to round-off of the extent).
fn collinear(x: &[DVec3]) -> bool {
    let far = x
        .iter()
        .copied()
        .max_by(|a, b| {
            a.distance_squared(x[0])
                .total_cmp(&b.distance_squared(x[0]))
        })
        .unwrap_or(x[0]);
    // In units of the extent, so tiny or huge coordinates do not underflow
    // or overflow the products (those are refused by size elsewhere).
    let size = (far - x[0]).abs().max_element();
    if !(size > 0.0 && size.is_finite()) {
        return true;
    }
    let unit = |p: DVec3| (p - x[0]) / size;
    let Some(t) = unit(far).try_normalize() else {
        return true;
    };
    x.iter().all(|p| unit(*p).cross(t).length() <= 1e-9)
}

/// Segment k → k+1 as a unit vector (the points differ: checked on
/// reading), scaled first so a segment of 1e-300 cm still has a direction.
fn chord(x: &[DVec3], k: usize) -> DVec3 {
    let l = x.len();
    let d = x[(k + 1) % l] - x[k];
    (d / d.abs().max_element()).normalize_or_zero()
}

/// The centreline must not turn by [`MAX_PATH_TURN`] or more at a point.
fn path_turns(
    x: &[DVec3],
    line: &[u64],
    closed: bool,
    shown: &str,
    word: &str,
) -> Result<(), String> {
    let l = x.len();
    let inner = if closed { 0..l } else { 1..l - 1 };
    for k in inner {
        let prev = chord(x, (k + l - 1) % l);
        let next = chord(x, k);
        let turn = prev.dot(next).clamp(-1.0, 1.0).acos();
        if turn >= MAX_PATH_TURN {
            let (a, b) = (line[(k + l - 1) % l], line[(k + 1) % l]);
            return Err(format!(
                "{shown} {word} {}: the path turns by {:.1}° at this point (from the segment from {word} {a} \
                 to the one to {word} {b}){}; a rod may turn less than {:.0}° from one segment to the next \
                 (more points along the bend, or remove the point where the path doubles back)",
                line[k],
                turn.to_degrees(),
                if turn > 0.99 * std::f64::consts::PI {
                    ", so it doubles back on itself"
                } else {
                    ""
                },
                MAX_PATH_TURN.to_degrees()
            ));
        }
    }
    Ok(())
}

/// A given D³ must follow the centreline: within 60° of the tangent (the
/// mean of the chords on either side, as `frame_along` takes it).
fn d3_along_tangent(
    x: &[DVec3],
    triad: &[DMat3],
    line: &[u64],
    closed: bool,
    shown: &str,
    word: &str,
) -> Result<(), String> {
    let l = x.len();
    for k in 0..l {
        let (prev, next) = match (closed, k) {
            (true, _) => (chord(x, (k + l - 1) % l), chord(x, k)),
            (false, 0) => (chord(x, 0), chord(x, 0)),
            (false, k) if k + 1 == l => (chord(x, k - 1), chord(x, k - 1)),
            (false, k) => (chord(x, k - 1), chord(x, k)),
        };
        let t = (prev + next).try_normalize().unwrap_or(next);
        let cos = triad[k].z_axis.dot(t);
        if cos < MIN_D3_TANGENT_COS {
            return Err(format!(
                "{shown} {word} {}: D³ is {:.1}° from the centreline's tangent at this point; D³ must follow \
                 the rod, within {:.0}° of the tangent (a snapshot's is within a few degrees); fix the d3 \
                 columns or leave the d columns out to get a twist-free frame along the points",
                line[k],
                cos.clamp(-1.0, 1.0).acos().to_degrees(),
                MIN_D3_TANGENT_COS.acos().to_degrees()
            ));
        }
    }
    Ok(())
}

/// The file's text: only a regular file is opened, and at most
/// [`MAX_FILE_BYTES`] are read, counted as they are read (the size a file
/// claims is not trusted: `/dev/zero` and `/proc` files claim 0).
fn read_capped(path: &Path, shown: &str) -> Result<String, String> {
    let meta = std::fs::metadata(path).map_err(|e| format!("cannot read {shown}: {e}"))?;
    not_regular(&meta, shown)?;
    let f = open_nonblocking(path).map_err(|e| format!("cannot read {shown}: {e}"))?;
    // The path may have been replaced between the two looks: what was
    // opened is what counts.
    not_regular(
        &f.metadata()
            .map_err(|e| format!("cannot read {shown}: {e}"))?,
        shown,
    )?;
    let mut bytes = Vec::new();
    f.take(MAX_FILE_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| format!("cannot read {shown}: {e}"))?;
    if bytes.len() as u64 > MAX_FILE_BYTES {
        return Err(format!(
            "{shown} is more than the {MAX_FILE_BYTES} bytes a rod file may be \
             (a million points at full precision is about 250 MB)"
        ));
    }
    // Not echoed: a file that is not text is no rod file.
    String::from_utf8(bytes).map_err(|e| {
        format!(
            "{shown} is not UTF-8 text (the first invalid byte is at offset {}), so it is no rod file; \
             a rod file is a CSV with the header x,y,z or {ROD_HEADER}",
            e.utf8_error().valid_up_to()
        )
    })
}

/// Refuse what is not a regular file (a FIFO would block, a device never
/// ends), by what it is.
fn not_regular(meta: &std::fs::Metadata, shown: &str) -> Result<(), String> {
    if meta.is_file() {
        return Ok(());
    }
    let ft = meta.file_type();
    let what = if ft.is_dir() {
        "a directory"
    } else if is_fifo(&ft) {
        "a FIFO (named pipe)"
    } else if is_device(&ft) {
        "a device"
    } else {
        "not a regular file"
    };
    Err(format!(
        "{shown} is {what}; a rod file must be a regular file (a CSV of points), \
         so pipes, sockets and devices are refused"
    ))
}

#[cfg(unix)]
fn is_fifo(ft: &std::fs::FileType) -> bool {
    use std::os::unix::fs::FileTypeExt;
    ft.is_fifo() || ft.is_socket()
}

#[cfg(not(unix))]
fn is_fifo(_: &std::fs::FileType) -> bool {
    false
}

#[cfg(unix)]
fn is_device(ft: &std::fs::FileType) -> bool {
    use std::os::unix::fs::FileTypeExt;
    ft.is_char_device() || ft.is_block_device()
}

#[cfg(not(unix))]
fn is_device(_: &std::fs::FileType) -> bool {
    false
}

/// Open for reading without blocking: a FIFO swapped in after the
/// metadata check must not hang the open (a regular file ignores the flag).
#[cfg(unix)]
fn open_nonblocking(path: &Path) -> std::io::Result<std::fs::File> {
    use std::os::unix::fs::OpenOptionsExt;
    std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NONBLOCK)
        .open(path)
}

#[cfg(not(unix))]
fn open_nonblocking(path: &Path) -> std::io::Result<std::fs::File> {
    std::fs::File::open(path)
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
        // Not echoed: until the header is a rod file's, the file may be
        // anyone's (/etc/passwd, /proc/self/environ).
        _ => Err(format!(
            "{shown} line {}: header must be 'x,y,z' or '{}', so this is no rod file \
             (its content is not shown: until its header is a rod file's, a file may be anyone's)",
            line_of(header),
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
                echo(&as_written(r), ROW_ECHO)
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
            echo(&as_written(r), ROW_ECHO)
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
