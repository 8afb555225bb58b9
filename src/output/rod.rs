//! Rod snapshots: rod/<step>.csv (full f64, the format `ibrod render` and
//! shape files read) and rod/<step>.vtp with the rod.pvd series for
//! ParaView. With several rods each has its own rod/<name>/<step>.csv and
//! the one rod/<step>.vtp holds them all.

use super::vtk::{PvdWriter, RodSnapshot, write_rod_vtp, write_rods_vtp};
use super::{RunDir, step_name};
use crate::rod::Rod;
use crate::run::{Run, Schedule, Writer};
use anyhow::{Context, Result};
use std::fs::{self, File};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Snapshots are written in the rod-file format, so one can start a run.
pub use crate::scene::ROD_HEADER;

/// Rod snapshot: one row per point, full f64 precision (Rust's shortest
/// round-trip formatting, so parsing the file gives back the same bits).
pub fn write_rod_csv(path: &Path, rod: &Rod) -> Result<()> {
    let mut w = BufWriter::new(File::create(path)?);
    writeln!(w, "{ROD_HEADER}")?;
    for (x, d) in rod.x.iter().zip(&rod.triad) {
        let (a, b, c) = (d.x_axis, d.y_axis, d.z_axis);
        writeln!(
            w,
            "{},{},{},{},{},{},{},{},{},{},{},{}",
            x.x, x.y, x.z, a.x, a.y, a.z, b.x, b.y, b.z, c.x, c.y, c.z
        )?;
    }
    w.flush()?;
    Ok(())
}

/// Parse a rod snapshot back: (positions, triads).
pub fn read_rod_csv(path: &Path) -> Result<(Vec<glam::DVec3>, Vec<glam::DMat3>)> {
    let text =
        fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    // Numbers as the writer wrote them: no quoting, no trimming; the row
    // length is checked here, with the line.
    let mut csv = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .quoting(false)
        .from_reader(text.as_bytes());
    let mut records = csv.records();
    let header = match records.next().transpose()? {
        Some(h) => h.iter().collect::<Vec<_>>().join(","),
        None => String::new(),
    };
    if header != ROD_HEADER {
        anyhow::bail!(
            "{}: header is '{header}', expected '{ROD_HEADER}'",
            path.display()
        );
    }
    let mut xs = Vec::new();
    let mut ds = Vec::new();
    for r in records {
        let r = r?;
        let line = r.position().map_or(0, |p| p.line());
        let v: Vec<f64> = r
            .iter()
            .map(|s| s.parse::<f64>())
            .collect::<Result<_, _>>()
            .with_context(|| format!("{} line {line}: not a number", path.display()))?;
        if v.len() != 12 {
            anyhow::bail!(
                "{} line {line}: {} columns, expected 12",
                path.display(),
                v.len()
            );
        }
        xs.push(glam::DVec3::new(v[0], v[1], v[2]));
        ds.push(glam::DMat3::from_cols(
            glam::DVec3::new(v[3], v[4], v[5]),
            glam::DVec3::new(v[6], v[7], v[8]),
            glam::DVec3::new(v[9], v[10], v[11]),
        ));
    }
    Ok((xs, ds))
}

/// rod/<step>.csv and rod/<step>.vtp every `rod_every` steps, at the start,
/// at the end and at a blow-up; U and W of the step when it has them.
pub struct RodSnapshots {
    dir: PathBuf,
    pvd: PathBuf,
    schedule: Schedule,
    series: Option<PvdWriter>,
    last: Option<u64>,
}

impl RodSnapshots {
    pub fn new(run: &RunDir, every: u64) -> RodSnapshots {
        RodSnapshots {
            dir: run.join("rod"),
            pvd: run.join("rod.pvd"),
            schedule: Schedule::snapshots(every).on_blowup(),
            series: None,
            last: None,
        }
    }
}

impl RodSnapshots {
    /// rod/<name>/ for each rod of a scene with several.
    fn rod_dirs(&self, run: &Run<'_>) -> Result<()> {
        if run.sim.rods.len() > 1 {
            for r in &run.sim.rods {
                fs::create_dir_all(self.dir.join(&r.name))?;
            }
        }
        Ok(())
    }
}

impl Writer for RodSnapshots {
    fn name(&self) -> String {
        format!("rod snapshots in {}", self.dir.display())
    }

    fn schedule(&self) -> Schedule {
        self.schedule
    }

    fn start(&mut self, run: &Run<'_>) -> Result<()> {
        fs::create_dir_all(&self.dir)?;
        self.rod_dirs(run)?;
        self.series = Some(PvdWriter::new(&self.pvd)?);
        Ok(())
    }

    fn resume(&mut self, run: &Run<'_>) -> Result<()> {
        fs::create_dir_all(&self.dir)?;
        self.rod_dirs(run)?;
        self.series = Some(PvdWriter::open_existing(&self.pvd, run.sim.time())?);
        self.last = Some(run.sim.step);
        Ok(())
    }

    fn write(&mut self, run: &Run<'_>) -> Result<()> {
        let (sim, step) = (run.sim, run.sim.step);
        if self.last == Some(step) {
            return Ok(());
        }
        let several = sim.rods.len() > 1;
        for r in &sim.rods {
            let dir = if several {
                self.dir.join(&r.name)
            } else {
                self.dir.clone()
            };
            let csv = dir.join(step_name(step, "csv"));
            write_rod_csv(&csv, &r.rod)
                .with_context(|| format!("cannot write {}", csv.display()))?;
        }
        // Step 0 has no velocity yet: the fluid is at rest.
        let snaps: Vec<RodSnapshot<'_>> = sim
            .rods
            .iter()
            .map(|r| {
                let v = (step > 0)
                    .then_some(&r.last_velocity)
                    .filter(|v| v.u.len() == r.rod.x.len());
                RodSnapshot {
                    x: &r.rod.x,
                    triad: &r.rod.triad,
                    u: v.map(|v| v.u.as_slice()),
                    w: v.map(|v| v.w.as_slice()),
                    ds: r.rod.ds,
                    closed: r.rod.closed,
                }
            })
            .collect();
        let name = step_name(step, "vtp");
        let vtp = self.dir.join(&name);
        let written = if several {
            write_rods_vtp(&vtp, &snaps)
        } else {
            write_rod_vtp(&vtp, &snaps[0])
        };
        written.with_context(|| format!("cannot write {}", vtp.display()))?;
        if let Some(s) = &mut self.series {
            s.add(sim.time(), &format!("rod/{name}"))?;
        }
        self.last = Some(step);
        Ok(())
    }

    fn kept(&self) -> Option<String> {
        self.last
            .map(|s| format!("{}: snapshots to step {s}", self.dir.display()))
    }
}
