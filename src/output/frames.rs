//! Observers the scene asks for beyond diagnostics and rod snapshots:
//! rendered frames and fluid field snapshots. Each is built only when its
//! `[output]` key is set, so a scene pays for nothing it does not write.

use crate::device::GpuContext;
use crate::output::RunDir;
use crate::render::{Frame, Renderer, RodView};
use crate::run::{Observer, Simulation};
use anyhow::{Context, Result};
use std::path::{Path, PathBuf};

/// The observers `sim.scene.output` enables.
pub fn for_scene(sim: &Simulation) -> Result<Vec<Box<dyn Observer>>> {
    let out = sim.scene.output;
    let mut v: Vec<Box<dyn Observer>> = Vec::new();
    if out.frames_every > 0 {
        let [w, h] = out.frame_size;
        v.push(Box::new(Frames::new(w, h, out.frames_every, false)?));
    }
    Ok(v)
}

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
    every: u64,
    glyphs: bool,
}

impl Frames {
    pub fn new(width: u32, height: u32, every: u64, glyphs: bool) -> Result<Frames> {
        let ctx = render_context()?;
        let renderer = Renderer::new(&ctx, width, height)?;
        Ok(Frames {
            renderer,
            _ctx: ctx,
            every,
            glyphs,
        })
    }
}

impl Observer for Frames {
    fn observe(&mut self, sim: &Simulation, dir: &RunDir) -> Result<()> {
        if sim.step % self.every != 0 {
            return Ok(());
        }
        let frame = Frame::new(sim.scene.domain.length, sim.time())
            .with_rod(RodView::closed(&sim.rod.x, &sim.rod.triad))
            .with_tracers(&sim.tracers, &sim.trails)
            .with_glyphs(self.glyphs)
            .with_tube_radius(tube_radius(sim.delta_width));
        let path = frame_path(&dir.path, sim.step);
        std::fs::create_dir_all(path.parent().expect("frames dir"))?;
        self.renderer
            .render_png(&frame, &path)
            .with_context(|| format!("cannot write frame {}", path.display()))
    }
}
