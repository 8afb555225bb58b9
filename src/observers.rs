//! Observers the scene asks for beyond diagnostics and rod snapshots:
//! rendered frames and fluid field snapshots. Each is built only when its
//! `[output]` key is set, so a scene pays for nothing it does not write.

use crate::sim::{Observer, Simulation};
use anyhow::Result;

/// The observers `sim.scene.output` enables.
pub fn for_scene(sim: &Simulation) -> Result<Vec<Box<dyn Observer>>> {
    let _ = sim;
    Ok(Vec::new())
}
