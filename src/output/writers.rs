//! The writers a scene asks for, in the order they run each step. Adding
//! an output is one module with a `Writer` and one line here; a scene that
//! does not ask for an output never builds its writer.

use super::RunDir;
use super::checkpoint::Checkpoints;
use super::diagnostics::DiagnosticsCsv;
use super::fields::FieldSnapshots;
use super::frames::Frames;
use super::plot::DiagnosticsPlot;
use super::rod::RodSnapshots;
use super::run_json::RunJson;
use crate::run::{Schedule, Writer};
use crate::scene::Scene;
use anyhow::Result;

pub type Writers = Vec<Box<dyn Writer>>;

/// When the run computes a diagnostic row: every `diagnostics_every` steps,
/// at the start, at the end and at a blow-up (the failing state).
pub fn row_schedule(scene: &Scene) -> Schedule {
    Schedule {
        on_blowup: true,
        ..Schedule::snapshots(scene.output.diagnostics_every)
    }
}

/// Every writer of a run of `scene` in `dir`, and warnings about outputs
/// that cannot be made here (frames without a GPU adapter: the run is worth
/// more than its pictures, so it goes on without them and says so).
pub fn for_scene(scene: &Scene, dir: &RunDir) -> Result<(Writers, Vec<String>)> {
    let out = &scene.output;
    let mut w: Writers = Vec::new();
    w.push(Box::new(DiagnosticsCsv::new(dir, row_schedule(scene))));
    if out.rod_every > 0 {
        w.push(Box::new(RodSnapshots::new(dir, out.rod_every)));
    }
    if out.fields_every > 0 {
        w.push(Box::new(FieldSnapshots::new(dir, out.fields_every)));
    }
    let mut warnings = Vec::new();
    if out.frames_every > 0 {
        match Frames::new(dir.join("frames"), out.frame_size, out.frames_every, false) {
            Ok(frames) => w.push(Box::new(frames)),
            Err(_) if crate::device::list_adapters().is_empty() => warnings.push(
                "no frames are written: there is no GPU adapter to draw them (Mesa's software one is \
                 enough: apt-get install mesa-vulkan-drivers libvulkan1); set output.frames_every = 0 \
                 to run without frames and without this warning"
                    .into(),
            ),
            Err(e) => warnings.push(format!("no frames are written: {e:#}")),
        }
    }
    w.push(Box::new(Checkpoints::new(dir, out.checkpoint_every)));
    w.push(Box::new(DiagnosticsPlot::new(dir)));
    // Last, so its final version records what the others could not write.
    w.push(Box::new(RunJson::new(dir)));
    Ok((w, warnings))
}
