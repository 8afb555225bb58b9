//! The slow tier: the physics runs of minutes (convergence ladders, the
//! segment-passage runs, Michell's boundary), the command-line runs that
//! are killed and resumed, and the GPU workstation check at its small size.
//! `cargo test --workspace` runs it with the fast tier (`tests/it`) and the
//! validation harness's tests; the edit loop can leave it out.

#[path = "../common/mod.rs"]
mod common;

mod contact;
mod converge_ladders;
mod gpu_check;
mod gpu_runs;
mod michell;
mod python_package;
mod resume;
mod signals;
mod slurm_sweep;
mod sweep_case_resume;
