//! Versioned binary checkpoints: everything the next step needs, so a
//! resumed run is bitwise identical to one that never stopped.
//!
//! Layout (little endian):
//!   b"IBRODCK\0" · version u32 · header length u32 · header (JSON) ·
//!   rod X (3l f64) · triads (9l f64, columns D¹ D² D³) ·
//!   velocity (3N³, f32 or f64 as the backend holds it) ·
//!   tracers (3T f64) · per tracer: trail length u32, trail (3 f64 each) ·
//!   CRC-32 of everything before it.
//! Files are written to a temporary name and renamed, so a crash never
//! leaves a half-written checkpoint under the real name; the CRC catches
//! truncation and corruption anyway, and then the previous one is used.

use crate::fluid::Precision;
use crate::fluid::{Grid, VectorField};
use anyhow::{Context, Result, bail, ensure};
use glam::{DMat3, DVec3};
use std::path::{Path, PathBuf};

pub use crate::run::state::{Checkpoint, Header, scene_differences, scene_hash};

const MAGIC: &[u8; 8] = b"IBRODCK\0";
pub const VERSION: u32 = 1;
/// How many checkpoints a run keeps.
pub const KEEP: usize = 2;

fn put_f64s(out: &mut Vec<u8>, v: impl IntoIterator<Item = f64>) {
    for x in v {
        out.extend_from_slice(&x.to_le_bytes());
    }
}

fn put_vec3s(out: &mut Vec<u8>, v: &[DVec3]) {
    put_f64s(out, v.iter().flat_map(|p| p.to_array()));
}

impl Checkpoint {
    pub fn encode(&self) -> Result<Vec<u8>> {
        let h = &self.header;
        ensure!(
            self.x.len() == h.points && self.triad.len() == h.points,
            "checkpoint: rod arrays disagree with the header"
        );
        ensure!(
            self.tracers.len() == h.tracers && self.trails.len() == h.tracers,
            "checkpoint: tracer arrays disagree"
        );
        let header = serde_json::to_vec(h)?;
        let mut out = Vec::new();
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&VERSION.to_le_bytes());
        out.extend_from_slice(&(header.len() as u32).to_le_bytes());
        out.extend_from_slice(&header);
        put_vec3s(&mut out, &self.x);
        put_f64s(&mut out, self.triad.iter().flat_map(|d| d.to_cols_array()));
        for c in &self.velocity.c {
            match h.precision {
                // f32 → f64 → f32 is exact, so a GPU state round-trips bitwise.
                Precision::F32 => c
                    .iter()
                    .for_each(|&v| out.extend_from_slice(&(v as f32).to_le_bytes())),
                Precision::F64 => put_f64s(&mut out, c.iter().copied()),
            }
        }
        put_vec3s(&mut out, &self.tracers);
        for t in &self.trails {
            out.extend_from_slice(&(t.len() as u32).to_le_bytes());
            put_vec3s(&mut out, t);
        }
        let crc = crc32fast::hash(&out);
        out.extend_from_slice(&crc.to_le_bytes());
        Ok(out)
    }

    pub fn decode(bytes: &[u8]) -> Result<Checkpoint> {
        ensure!(
            bytes.len() >= 20,
            "file is too short ({} bytes) to be a checkpoint",
            bytes.len()
        );
        let (body, crc) = bytes.split_at(bytes.len() - 4);
        let stored = u32::from_le_bytes(crc.try_into().expect("4 bytes"));
        ensure!(
            crc32fast::hash(body) == stored,
            "checksum mismatch: the file is truncated or corrupt"
        );
        let mut r = Reader { b: body, at: 0 };
        ensure!(r.take(8)? == MAGIC, "not an ibrod checkpoint (bad magic)");
        let version = r.u32()?;
        ensure!(
            version == VERSION,
            "checkpoint version {version}; this ibrod reads version {VERSION}"
        );
        let hlen = r.u32()? as usize;
        let header: Header = serde_json::from_slice(r.take(hlen)?).context("checkpoint header")?;
        check_header(&header, body.len() - r.at)?;
        let x = r.vec3s(header.points)?;
        let mut triad = Vec::with_capacity(header.points);
        for _ in 0..header.points {
            let mut a = [0.0; 9];
            for v in &mut a {
                *v = r.f64()?;
            }
            triad.push(DMat3::from_cols_array(&a));
        }
        let grid = Grid::new(header.cells, header.scene.domain.length);
        let mut velocity = VectorField::zeros(&grid);
        for c in &mut velocity.c {
            for v in c.iter_mut() {
                *v = match header.precision {
                    Precision::F32 => {
                        f32::from_le_bytes(r.take(4)?.try_into().expect("4 bytes")) as f64
                    }
                    Precision::F64 => r.f64()?,
                };
            }
        }
        let tracers = r.vec3s(header.tracers)?;
        let mut trails = Vec::with_capacity(header.tracers);
        for _ in 0..header.tracers {
            let len = r.u32()? as usize;
            trails.push(r.vec3s(len)?);
        }
        ensure!(
            r.at == body.len(),
            "{} unexpected bytes after the data",
            body.len() - r.at
        );
        Ok(Checkpoint {
            header,
            x,
            triad,
            velocity,
            tracers,
            trails,
        })
    }
}

/// A checkpoint is input like a scene: its header is checked before
/// anything it sizes is allocated, so a crafted or foreign file is refused
/// with the reason instead of exhausting memory or running backwards.
fn check_header(h: &Header, data_bytes: usize) -> Result<()> {
    h.scene
        .validate()
        .map_err(|p| anyhow::anyhow!("its scene is invalid: {}", p.join("; ")))?;
    let s = &h.scene;
    ensure!(
        h.cells == s.domain.cells,
        "header says {} cells per side but its scene has domain.cells = {}",
        h.cells,
        s.domain.cells
    );
    let points: usize = s.rod.iter().map(|r| r.points).sum();
    ensure!(
        h.points == points,
        "header says {} rod points but its scene's rods have {points}",
        h.points
    );
    ensure!(
        h.tracers == s.output.tracers,
        "header says {} tracers but its scene has output.tracers = {}",
        h.tracers,
        s.output.tracers
    );
    if !h.scene_hash.is_empty() {
        ensure!(
            h.scene_hash == scene_hash(s),
            "its scene does not match the scene hash it records"
        );
    }
    let word = match h.precision {
        Precision::F32 => 4u128,
        Precision::F64 => 8,
    };
    // Everything but the trails, whose lengths are read as they come.
    let fixed = (h.points as u128) * 12 * 8
        + 3 * (h.cells as u128).pow(3) * word
        + (h.tracers as u128) * (3 * 8 + 4);
    ensure!(
        fixed <= data_bytes as u128,
        "header promises {fixed} bytes of data ({}³ cells, {} points, {} tracers) but the file holds {data_bytes}",
        h.cells,
        h.points,
        h.tracers
    );
    Ok(())
}

struct Reader<'a> {
    b: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8]> {
        ensure!(self.at + n <= self.b.len(), "checkpoint ends early");
        let s = &self.b[self.at..self.at + n];
        self.at += n;
        Ok(s)
    }
    fn u32(&mut self) -> Result<u32> {
        Ok(u32::from_le_bytes(
            self.take(4)?.try_into().expect("4 bytes"),
        ))
    }
    fn f64(&mut self) -> Result<f64> {
        Ok(f64::from_le_bytes(
            self.take(8)?.try_into().expect("8 bytes"),
        ))
    }
    fn vec3s(&mut self, n: usize) -> Result<Vec<DVec3>> {
        (0..n)
            .map(|_| Ok(DVec3::new(self.f64()?, self.f64()?, self.f64()?)))
            .collect()
    }
}

pub fn dir(run: &Path) -> PathBuf {
    run.join("checkpoints")
}

fn path_for(run: &Path, step: u64) -> PathBuf {
    dir(run).join(format!("{step:08}.ckpt"))
}

/// Every checkpoint file of a run, newest first.
pub fn list(run: &Path) -> Vec<(u64, PathBuf)> {
    let mut v = crate::output::files_by_step(&dir(run), ".ckpt");
    v.reverse();
    v
}

/// Write atomically (temporary file, fsync, rename) and keep the newest [`KEEP`].
pub fn write(run: &Path, ck: &Checkpoint) -> Result<PathBuf> {
    let d = dir(run);
    std::fs::create_dir_all(&d).with_context(|| format!("cannot create {}", d.display()))?;
    let path = path_for(run, ck.header.step);
    let bytes = ck.encode()?;
    crate::output::write_atomically(&path, |f| {
        use std::io::Write;
        f.write_all(&bytes)?;
        f.flush()?;
        f.get_ref().sync_all()?;
        Ok(())
    })?;
    for (_, old) in list(run).into_iter().skip(KEEP) {
        let _ = std::fs::remove_file(old);
    }
    Ok(path)
}

/// The newest checkpoint that reads back intact; each one skipped is
/// reported in the returned messages.
pub fn read_newest(run: &Path) -> Result<(Checkpoint, Vec<String>)> {
    let mut notes = Vec::new();
    let all = list(run);
    if all.is_empty() {
        bail!(
            "{} has no checkpoints; only runs with output.checkpoint_every > 0 (or stopped with Ctrl-C) can be resumed",
            run.display()
        );
    }
    for (_, path) in all {
        match std::fs::read(&path)
            .map_err(anyhow::Error::from)
            .and_then(|b| Checkpoint::decode(&b))
        {
            Ok(ck) => return Ok((ck, notes)),
            Err(e) => notes.push(format!("skipping checkpoint {}: {e:#}", path.display())),
        }
    }
    bail!(
        "no readable checkpoint in {}:\n  {}",
        dir(run).display(),
        notes.join("\n  ")
    )
}

/// Checkpoints every `checkpoint_every` steps (the newest [`KEEP`] kept),
/// and always when the run is interrupted, so Ctrl-C can be resumed.
pub struct Checkpoints {
    run: PathBuf,
    schedule: crate::run::Schedule,
}

impl Checkpoints {
    pub fn new(dir: &crate::output::RunDir, every: u64) -> Checkpoints {
        Checkpoints {
            run: dir.path.clone(),
            schedule: crate::run::Schedule {
                every,
                on_interrupt: true,
                ..crate::run::Schedule::NEVER
            },
        }
    }
}

impl crate::run::Writer for Checkpoints {
    fn name(&self) -> String {
        format!("checkpoints in {}", dir(&self.run).display())
    }

    fn schedule(&self) -> crate::run::Schedule {
        self.schedule
    }

    fn write(&mut self, run: &crate::run::Run<'_>) -> Result<()> {
        let path = write(&self.run, &run.sim.checkpoint()?)?;
        if matches!(
            run.moment,
            crate::run::Moment::Stop(crate::run::StopKind::Interrupt)
                | crate::run::Moment::Checkpoint(_)
        ) {
            // Beside the interrupt message, not in the results on stdout.
            log::info!(target: "stderr", "ibrod: wrote {}", path.display());
        }
        Ok(())
    }

    fn kept(&self) -> Option<String> {
        list(&self.run)
            .first()
            .map(|(s, _)| format!("{}: newest at step {s}", dir(&self.run).display()))
    }
}
