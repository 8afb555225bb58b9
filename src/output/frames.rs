//! PNG frames during a run: two views, the rod as a striped tube, the
//! tracers with their trails, the simulated time. Built only when the scene
//! sets `output.frames_every`, so other scenes never open a GPU device.

use crate::device::GpuContext;
use crate::render::{Frame, Renderer, RodView};
use crate::run::{Run, Schedule, Simulation, Writer};
use anyhow::{Context, Result};
use std::path::{Path, PathBuf};

/// The tube radius drawn for a rod of δ width c: the rod's effective radius
/// is of the order of c (the paper's rod "is" the fluid inside the δ support).
pub fn tube_radius(delta_width: f64) -> f64 {
    0.5 * delta_width
}

pub fn frame_path(dir: &Path, step: u64) -> PathBuf {
    dir.join("frames").join(format!("{step:08}.png"))
}

/// Open a device for drawing: any adapter will do, the software one too.
pub fn render_context() -> Result<GpuContext> {
    GpuContext::open(crate::device::requested_name(None).as_deref()).context(
        "rendering frames needs a GPU adapter; a software one (lavapipe: apt-get install mesa-vulkan-drivers) \
         is enough, or set output.frames_every = 0",
    )
}

/// PNG frames every `every` steps: two views, the rod as a striped tube,
/// the tracers with their trails, the simulated time.
pub struct Frames {
    renderer: Renderer,
    // The renderer draws on this device; it must outlive the renderer.
    _ctx: GpuContext,
    dir: PathBuf,
    every: u64,
    glyphs: bool,
}

impl Frames {
    /// Frames of `size` into `dir` every `every` steps (and at step 0).
    pub fn new(dir: PathBuf, size: [u32; 2], every: u64, glyphs: bool) -> Result<Frames> {
        let ctx = render_context()?;
        let renderer = Renderer::new(&ctx, size[0], size[1])?;
        Ok(Frames {
            renderer,
            _ctx: ctx,
            dir,
            every,
            glyphs,
        })
    }
}

impl Writer for Frames {
    fn name(&self) -> String {
        format!("frames in {}", self.dir.display())
    }

    fn schedule(&self) -> Schedule {
        Schedule {
            every: self.every,
            at_start: true,
            ..Schedule::NEVER
        }
    }

    fn write(&mut self, run: &Run<'_>) -> Result<()> {
        let sim = run.sim;
        let frame = frame_of(sim, self.glyphs);
        let path = self.dir.join(crate::output::step_name(sim.step, "png"));
        std::fs::create_dir_all(&self.dir)?;
        self.renderer
            .render_png(&frame, &path)
            .with_context(|| format!("cannot write frame {}", path.display()))
    }
}

/// What a run's frame shows of `sim` now: every rod, the tracers with
/// their trails, the time (the Python package draws the same).
pub fn frame_of(sim: &Simulation, glyphs: bool) -> Frame<'_> {
    // One tube radius for every rod, from the widest δ: the tubes stand
    // for the rods' hydrodynamic thickness, which scales with c.
    let c = sim.rods.iter().map(|r| r.delta_width).fold(0.0, f64::max);
    let mut frame = Frame::new(sim.scene.domain.length, sim.time())
        .with_tracers(&sim.tracers, &sim.trails)
        .with_glyphs(glyphs)
        .with_tube_radius(tube_radius(c));
    for r in &sim.rods {
        frame = frame.with_rod(RodView::from(&r.rod));
    }
    frame
}
