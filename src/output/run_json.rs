//! run.json: the run's record, rewritten whole at the start and at the end
//! (also when the run stops early), so it always says where the run stands.

use super::RunDir;
use crate::run::{Run, RunInfo, Schedule, Writer};
use anyhow::{Context, Result};
use std::path::{Path, PathBuf};

pub struct RunJson {
    path: PathBuf,
    /// The status of the last record written.
    written: Option<String>,
}

impl RunJson {
    pub fn new(dir: &RunDir) -> RunJson {
        RunJson {
            path: dir.join("run.json"),
            written: None,
        }
    }
}

/// Write `info` to `path` atomically.
pub fn write(path: &Path, info: &RunInfo) -> Result<()> {
    let text = serde_json::to_string_pretty(info)? + "\n";
    super::write_atomically(path, |w| Ok(std::io::Write::write_all(w, text.as_bytes())?))
}

/// Read a run directory's run.json.
pub fn read(dir: &Path) -> Result<RunInfo> {
    let json = dir.join("run.json");
    let text = std::fs::read_to_string(&json).map_err(|e| {
        anyhow::anyhow!(
            "{} is not a run directory (cannot read run.json: {e})",
            dir.display()
        )
    })?;
    serde_json::from_str(&text)
        .with_context(|| format!("{}: not a run.json of this ibrod", json.display()))
}

impl Writer for RunJson {
    fn name(&self) -> String {
        self.path.display().to_string()
    }

    fn schedule(&self) -> Schedule {
        Schedule::NEVER
    }

    fn start(&mut self, run: &Run<'_>) -> Result<()> {
        write(&self.path, run.info)
    }

    fn resume(&mut self, run: &Run<'_>) -> Result<()> {
        write(&self.path, run.info)
    }

    fn write(&mut self, _run: &Run<'_>) -> Result<()> {
        Ok(())
    }

    /// The final record matters most when the disk is full: if the atomic
    /// rewrite cannot get space for its temporary, rewrite in place (the old
    /// file's space is freed first).
    fn finish(&mut self, run: &Run<'_>) -> Result<()> {
        write(&self.path, run.info).or_else(|e| {
            let text = serde_json::to_string_pretty(run.info)? + "\n";
            std::fs::write(&self.path, text).map_err(|_| e)
        })?;
        self.written = Some(run.info.status.to_string());
        Ok(())
    }

    fn kept(&self) -> Option<String> {
        let status = self.written.as_deref()?;
        let short: String = status.chars().take(60).collect();
        let more = if short.len() < status.len() {
            "…"
        } else {
            ""
        };
        Some(format!("{}: status {short}{more}", self.path.display()))
    }
}
