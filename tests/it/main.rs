//! The fast tier: every unit, kernel and short-run check of the product,
//! in one test binary (one link against wgpu and naga instead of one per
//! file). `cargo test --test it` runs it alone in the edit loop; the long
//! physics runs are in `tests/slow/`, and `cargo test --workspace` runs
//! both with the validation harness's own tests.

#[path = "../common/mod.rs"]
mod common;

mod bench;
mod checkdt;
mod checkpoints;
mod cli;
mod converge;
mod disk_full;
mod drive;
mod fluid;
mod fuzz;
mod golden;
mod gpu;
mod gpu_fft;
mod gpu_layout;
mod gpu_mixed_delta;
mod gpu_thermal;
mod gpu_vkfft;
mod old_run_resumes;
mod open_rod;
mod periodic;
mod plot;
mod render;
mod resources;
mod resume_rows;
mod rod;
mod runner;
mod scene;
mod scene_records;
mod scene_refusals;
mod scene_shapes;
mod several_rods;
mod shaders;
mod steric;
mod sweep;
mod sweep_cases;
mod thermal;
mod vtk;
mod writhe_method;
