//! The files of a run directory: diagnostics.csv, rod/<step>.csv, run.json.
//!
//! Every writer flushes what it has written before returning, so a run that
//! stops (blow-up, Ctrl-C, crash) leaves every row and snapshot it reported.

pub mod checkpoint;
pub mod frames;
pub mod plot;
pub mod vtk;

use crate::rod::Rod;
use anyhow::{Context, Result};
use serde::Serialize;
use std::fs::{self, File};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// One row of diagnostics.csv (DESIGN.md §1).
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

pub const ROD_HEADER: &str = "x,y,z,d1x,d1y,d1z,d2x,d2y,d2z,d3x,d3y,d3z";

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
}

/// A run's output directory.
pub struct RunDir {
    pub path: PathBuf,
    diagnostics: BufWriter<File>,
    /// rod.pvd: the ParaView series of rod/<step>.vtp.
    rod_series: crate::output::vtk::PvdWriter,
    /// fields.pvd, opened with the first field snapshot.
    field_series: Option<crate::output::vtk::PvdWriter>,
    /// Δt, to put times on the ParaView series.
    dt: f64,
}

impl RunDir {
    /// Create `path` (and parents). Refuses a non-empty directory unless
    /// `force`, so an earlier run's results are never overwritten by accident.
    pub fn create(path: &Path, force: bool, dt: f64) -> Result<RunDir> {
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
        fs::create_dir_all(path.join("rod"))
            .with_context(|| format!("cannot create output directory {}", path.display()))?;
        let file = File::create(path.join("diagnostics.csv"))
            .with_context(|| format!("cannot create {}", path.join("diagnostics.csv").display()))?;
        let mut diagnostics = BufWriter::new(file);
        writeln!(diagnostics, "{DIAGNOSTICS_HEADER}")?;
        diagnostics.flush()?;
        let rod_series = crate::output::vtk::PvdWriter::new(path.join("rod.pvd"))?;
        Ok(RunDir {
            path: path.to_path_buf(),
            diagnostics,
            rod_series,
            field_series: None,
            dt,
        })
    }

    /// Reopen a run directory to continue from `step`: diagnostics rows of
    /// later steps (written after the checkpoint, before the stop) are
    /// dropped so the resumed run appends without duplicates or gaps.
    pub fn resume(path: &Path, step: u64, dt: f64) -> Result<RunDir> {
        let csv = path.join("diagnostics.csv");
        let text =
            fs::read_to_string(&csv).with_context(|| format!("cannot read {}", csv.display()))?;
        let mut kept = String::new();
        for (i, line) in text.lines().enumerate() {
            let keep = if i == 0 {
                if line != DIAGNOSTICS_HEADER {
                    anyhow::bail!("{}: unexpected header '{line}'", csv.display());
                }
                true
            } else {
                // A torn last line (killed mid-write) does not parse: drop it.
                matches!(line.split(',').next().and_then(|v| v.parse::<u64>().ok()), Some(s) if s <= step)
                    && line.split(',').count() == DIAGNOSTICS_HEADER.split(',').count()
            };
            if keep {
                kept.push_str(line);
                kept.push('\n');
            }
        }
        let tmp = path.join("diagnostics.csv.tmp");
        fs::write(&tmp, kept)?;
        fs::rename(&tmp, &csv)?;
        fs::create_dir_all(path.join("rod"))?;
        let file = fs::OpenOptions::new().append(true).open(&csv)?;
        let t = step as f64 * dt;
        let rod_series = crate::output::vtk::PvdWriter::open_existing(path.join("rod.pvd"), t)?;
        let fields = path.join("fields.pvd");
        let field_series = if fields.exists() {
            Some(crate::output::vtk::PvdWriter::open_existing(fields, t)?)
        } else {
            None
        };
        Ok(RunDir {
            path: path.to_path_buf(),
            diagnostics: BufWriter::new(file),
            rod_series,
            field_series,
            dt,
        })
    }

    /// The last row of diagnostics.csv, if any (what a resumed run continues from).
    pub fn last_diagnostics(&self) -> Option<Diagnostics> {
        let text = fs::read_to_string(self.path.join("diagnostics.csv")).ok()?;
        let v: Vec<f64> = text
            .lines()
            .skip(1)
            .last()?
            .split(',')
            .map(|x| x.parse().ok())
            .collect::<Option<_>>()?;
        (v.len() >= 11).then(|| Diagnostics {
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

    pub fn write_diagnostics(&mut self, d: &Diagnostics) -> Result<()> {
        writeln!(self.diagnostics, "{}", d.csv_row())?;
        self.diagnostics
            .flush()
            .context("cannot write diagnostics.csv")?;
        Ok(())
    }

    pub fn rod_snapshot_path(&self, step: u64) -> PathBuf {
        self.path.join("rod").join(format!("{step:08}.csv"))
    }

    /// Rod snapshot at `step`: rod/<step>.csv (full f64) and rod/<step>.vtp
    /// for ParaView, with U and W of the step when given, added to rod.pvd.
    pub fn write_rod(
        &mut self,
        step: u64,
        rod: &Rod,
        velocity: Option<&crate::fluid::RodVelocity>,
    ) -> Result<()> {
        let path = self.rod_snapshot_path(step);
        write_rod_csv(&path, rod).with_context(|| format!("cannot write {}", path.display()))?;
        let v = velocity.filter(|v| v.u.len() == rod.x.len());
        let snap = crate::output::vtk::RodSnapshot {
            x: &rod.x,
            triad: &rod.triad,
            u: v.map(|v| v.u.as_slice()),
            w: v.map(|v| v.w.as_slice()),
            ds: rod.ds,
            closed: true,
        };
        let name = format!("{step:08}.vtp");
        let vtp = self.path.join("rod").join(&name);
        crate::output::vtk::write_rod_vtp(&vtp, &snap)
            .with_context(|| format!("cannot write {}", vtp.display()))?;
        self.rod_series
            .add(step as f64 * self.dt, &format!("rod/{name}"))
    }

    /// Fluid snapshot at `step`: fields/<step>.vti (velocity, vorticity),
    /// added to fields.pvd.
    pub fn write_fields(
        &mut self,
        step: u64,
        grid: &crate::fluid::Grid,
        u: &crate::fluid::VectorField,
    ) -> Result<()> {
        let dir = self.path.join("fields");
        fs::create_dir_all(&dir)?;
        let omega = crate::output::vtk::vorticity(grid.n, grid.length, &u.c);
        let name = format!("{step:08}.vti");
        crate::output::vtk::write_field_vti(&dir.join(&name), grid.n, grid.length, &u.c, &omega)?;
        if self.field_series.is_none() {
            self.field_series = Some(crate::output::vtk::PvdWriter::new(self.path.join("fields.pvd"))?);
        }
        self.field_series
            .as_mut()
            .expect("just set")
            .add(step as f64 * self.dt, &format!("fields/{name}"))
    }

    /// run.json, rewritten whole each time (at start and at the end).
    pub fn write_run_json<T: Serialize>(&self, info: &T) -> Result<()> {
        let path = self.path.join("run.json");
        let tmp = self.path.join("run.json.tmp");
        fs::write(&tmp, serde_json::to_string_pretty(info)? + "\n")?;
        fs::rename(&tmp, &path).with_context(|| format!("cannot write {}", path.display()))?;
        Ok(())
    }
}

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
    let mut lines = text.lines();
    let header = lines.next().unwrap_or_default();
    if header != ROD_HEADER {
        anyhow::bail!(
            "{}: header is '{header}', expected '{ROD_HEADER}'",
            path.display()
        );
    }
    let mut xs = Vec::new();
    let mut ds = Vec::new();
    for (i, line) in lines.enumerate() {
        let v: Vec<f64> = line
            .split(',')
            .map(|s| s.parse::<f64>())
            .collect::<Result<_, _>>()
            .with_context(|| format!("{} line {}: not a number", path.display(), i + 2))?;
        if v.len() != 12 {
            anyhow::bail!(
                "{} line {}: {} columns, expected 12",
                path.display(),
                i + 2,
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
