//! diagnostics.csv: one row per diagnostic step (docs/numerics.md §11).

use super::RunDir;
use crate::run::{Run, Schedule, Writer};
use anyhow::{Context, Result};
use serde::Serialize;
use std::fs::{self, File};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// One row of diagnostics.csv.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Diagnostics {
    pub step: u64,
    pub time: f64,
    pub length: f64,
    pub elastic_energy: f64,
    pub kinetic_energy: f64,
    pub max_speed: f64,
    pub cfl: f64,
    pub twist: f64,
    pub writhe: f64,
    pub link: f64,
    pub min_distance: f64,
}

pub const DIAGNOSTICS_HEADER: &str =
    "step,time,length,elastic_energy,kinetic_energy,max_speed,cfl,twist,writhe,link,min_distance";

const COLUMNS: usize = 11;

impl Diagnostics {
    fn csv_row(&self) -> String {
        format!(
            "{},{},{},{},{},{},{},{},{},{},{}",
            self.step,
            self.time,
            self.length,
            self.elastic_energy,
            self.kinetic_energy,
            self.max_speed,
            self.cfl,
            self.twist,
            self.writhe,
            self.link,
            self.min_distance
        )
    }

    fn parse(line: &str) -> Option<Diagnostics> {
        let v: Vec<f64> = line
            .split(',')
            .map(|x| x.parse().ok())
            .collect::<Option<_>>()?;
        (v.len() == COLUMNS).then(|| Diagnostics {
            step: v[0] as u64,
            time: v[1],
            length: v[2],
            elastic_energy: v[3],
            kinetic_energy: v[4],
            max_speed: v[5],
            cfl: v[6],
            twist: v[7],
            writhe: v[8],
            link: v[9],
            min_distance: v[10],
        })
    }
}

/// The last row of `csv` at or before `step` (what a resumed run continues from).
pub fn last_row_until(csv: &Path, step: u64) -> Option<Diagnostics> {
    let text = fs::read_to_string(csv).ok()?;
    text.lines()
        .skip(1)
        .filter_map(Diagnostics::parse)
        .take_while(|d| d.step <= step)
        .last()
}

/// Writes the runner's diagnostic rows, each flushed as it is written.
pub struct DiagnosticsCsv {
    path: PathBuf,
    schedule: Schedule,
    file: Option<BufWriter<File>>,
    /// The step of the last row written (a stop at a diagnostic step must
    /// not write its row twice).
    last: Option<u64>,
}

impl DiagnosticsCsv {
    pub fn new(dir: &RunDir, rows: Schedule) -> DiagnosticsCsv {
        DiagnosticsCsv {
            path: dir.join("diagnostics.csv"),
            schedule: rows,
            file: None,
            last: None,
        }
    }
}

impl Writer for DiagnosticsCsv {
    fn name(&self) -> String {
        self.path.display().to_string()
    }

    fn schedule(&self) -> Schedule {
        self.schedule
    }

    fn start(&mut self, _run: &Run<'_>) -> Result<()> {
        let mut w = BufWriter::new(File::create(&self.path)?);
        writeln!(w, "{DIAGNOSTICS_HEADER}")?;
        w.flush()?;
        self.file = Some(w);
        Ok(())
    }

    /// Rows of later steps (written after the checkpoint, before the stop)
    /// are dropped, and a torn last line (killed mid-write) too, so the
    /// resumed run appends without duplicates or gaps.
    fn resume(&mut self, run: &Run<'_>) -> Result<()> {
        let step = run.sim.step;
        let text = fs::read_to_string(&self.path)
            .with_context(|| format!("cannot read {}", self.path.display()))?;
        let mut lines = text.lines();
        let header = lines.next().unwrap_or_default();
        if header != DIAGNOSTICS_HEADER {
            anyhow::bail!("{}: unexpected header '{header}'", self.path.display());
        }
        let mut kept = format!("{DIAGNOSTICS_HEADER}\n");
        for line in lines {
            let keep = matches!(line.split(',').next().and_then(|v| v.parse::<u64>().ok()), Some(s) if s <= step)
                && line.split(',').count() == COLUMNS;
            if keep {
                kept.push_str(line);
                kept.push('\n');
            }
        }
        super::write_atomically(&self.path, |w| Ok(w.write_all(kept.as_bytes())?))?;
        let file = fs::OpenOptions::new().append(true).open(&self.path)?;
        self.file = Some(BufWriter::new(file));
        self.last = Some(step);
        Ok(())
    }

    fn write(&mut self, run: &Run<'_>) -> Result<()> {
        let (Some(d), Some(f)) = (run.row, self.file.as_mut()) else {
            return Ok(());
        };
        if self.last == Some(d.step) {
            return Ok(());
        }
        writeln!(f, "{}", d.csv_row())?;
        f.flush()?;
        self.last = Some(d.step);
        Ok(())
    }

    fn kept(&self) -> Option<String> {
        self.last
            .map(|s| format!("{}: rows to step {s}", self.path.display()))
    }
}
