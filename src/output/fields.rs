//! Fluid snapshots: fields/<step>.vti (velocity and vorticity) and the
//! fields.pvd series, every `fields_every` steps and at the start and end.

use super::vtk::{PvdWriter, vorticity, write_field_vti};
use super::{RunDir, step_name};
use crate::run::{Run, Schedule, Writer};
use anyhow::Result;
use std::fs;
use std::path::PathBuf;

pub struct FieldSnapshots {
    dir: PathBuf,
    pvd: PathBuf,
    schedule: Schedule,
    series: Option<PvdWriter>,
}

impl FieldSnapshots {
    pub fn new(run: &RunDir, every: u64) -> FieldSnapshots {
        FieldSnapshots {
            dir: run.join("fields"),
            pvd: run.join("fields.pvd"),
            schedule: Schedule::snapshots(every),
            series: None,
        }
    }
}

impl Writer for FieldSnapshots {
    fn name(&self) -> String {
        format!("field snapshots in {}", self.dir.display())
    }

    fn schedule(&self) -> Schedule {
        self.schedule
    }

    fn resume(&mut self, run: &Run<'_>) -> Result<()> {
        if self.pvd.exists() {
            self.series = Some(PvdWriter::open_existing(&self.pvd, run.sim.time())?);
        }
        Ok(())
    }

    fn write(&mut self, run: &Run<'_>) -> Result<()> {
        let sim = run.sim;
        let grid = sim.scene.grid();
        let u = sim.backend.download_velocity()?;
        fs::create_dir_all(&self.dir)?;
        let omega = vorticity(grid.n, grid.length, &u.c);
        let name = step_name(sim.step, "vti");
        write_field_vti(&self.dir.join(&name), grid.n, grid.length, &u.c, &omega)?;
        if self.series.is_none() {
            self.series = Some(PvdWriter::new(&self.pvd)?);
        }
        self.series
            .as_mut()
            .expect("just set")
            .add(sim.time(), &format!("fields/{name}"))
    }
}
