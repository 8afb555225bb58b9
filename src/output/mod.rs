//! A run directory and everything written into it. Each file format is one
//! module with its writer (a plug-in of the runner); `writers` registers
//! the ones a scene asks for.
//!
//! Every writer flushes what it has written before returning, so a run that
//! stops (blow-up, Ctrl-C, crash) leaves every row and snapshot it reported;
//! whole-file rewrites go through a temporary name (removed on failure) and
//! a rename, so a file is never left half-written under its real name.

pub mod checkpoint;
pub mod diagnostics;
pub mod fields;
pub mod frames;
pub mod markdown;
pub mod plot;
pub mod rod;
pub mod run_json;
pub mod vtk;
pub mod writers;

pub use diagnostics::{DIAGNOSTICS_HEADER, Diagnostics};
pub use rod::{ROD_HEADER, read_rod_csv, write_rod_csv};

use anyhow::{Context, Result};
use std::fs::{self, File};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// A run's output directory.
#[derive(Clone, Debug)]
pub struct RunDir {
    pub path: PathBuf,
}

impl RunDir {
    /// Create `path` (and parents). Refuses a non-empty directory unless
    /// `force`, so an earlier run's results are never overwritten by accident.
    pub fn create(path: &Path, force: bool) -> Result<RunDir> {
        if path.exists() {
            if !path.is_dir() {
                anyhow::bail!(
                    "output path {} exists and is not a directory",
                    path.display()
                );
            }
            let non_empty = fs::read_dir(path)
                .with_context(|| format!("cannot list output directory {}", path.display()))?
                .next()
                .is_some();
            if non_empty && !force {
                anyhow::bail!(
                    "output directory {} is not empty; choose another --out or pass --force to overwrite its files",
                    path.display()
                );
            }
        }
        fs::create_dir_all(path)
            .with_context(|| format!("cannot create output directory {}", path.display()))?;
        Ok(RunDir {
            path: path.to_path_buf(),
        })
    }

    /// An existing run directory (to resume it).
    pub fn existing(path: &Path) -> Result<RunDir> {
        anyhow::ensure!(path.is_dir(), "{} is not a run directory", path.display());
        Ok(RunDir {
            path: path.to_path_buf(),
        })
    }

    pub fn join(&self, name: impl AsRef<Path>) -> PathBuf {
        self.path.join(name)
    }
}

/// Write `path` whole through a temporary file in the same directory and a
/// rename; the temporary is removed when anything fails, and every error
/// names the file.
pub fn write_atomically(
    path: &Path,
    body: impl FnOnce(&mut BufWriter<File>) -> Result<()>,
) -> Result<()> {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.tmp"));
    let result = (|| {
        let file =
            File::create(&tmp).with_context(|| format!("cannot create {}", tmp.display()))?;
        let mut w = BufWriter::new(file);
        body(&mut w).with_context(|| format!("cannot write {}", path.display()))?;
        w.flush()
            .with_context(|| format!("cannot write {}", path.display()))?;
        drop(w);
        fs::rename(&tmp, path)
            .with_context(|| format!("cannot rename {} to {}", tmp.display(), path.display()))
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result
}

/// The files `<step><suffix>` in `dir` (e.g. `00000100.csv`), in step order;
/// other names are ignored, a missing directory gives none.
pub fn files_by_step(dir: &Path, suffix: &str) -> Vec<(u64, PathBuf)> {
    let mut v: Vec<(u64, PathBuf)> = fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| {
            let p = e.path();
            let step = p
                .file_name()?
                .to_str()?
                .strip_suffix(suffix)?
                .parse()
                .ok()?;
            Some((step, p))
        })
        .collect();
    v.sort();
    v
}

/// `<step>.<ext>` as every per-step file is named.
pub fn step_name(step: u64, ext: &str) -> String {
    format!("{step:08}.{ext}")
}

/// A filesystem-friendly slug of a scene name.
pub fn slug(s: &str) -> String {
    let mut out = String::new();
    for ch in s.chars() {
        if ch.is_ascii_alphanumeric() {
            out.push(ch.to_ascii_lowercase());
        } else if !out.ends_with('-') {
            out.push('-');
        }
    }
    out.trim_matches('-').to_string()
}
