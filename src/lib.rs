//! ibrod: the generalized immersed boundary method for Kirchhoff rods with
//! twist and bend in a viscous incompressible fluid (Lim, Ferent, Wang &
//! Peskin, SIAM J. Sci. Comput. 2008; equation numbers are the paper's).
//!
//! Data flows one way each step: rod loads (CPU, f64) → fluid backend
//! (spread, solve, interpolate) → rod update. `docs/numerics.md` states the
//! numerics; `docs/architecture.md` the shape of the code.
//!
//! - `rod`: the model (Lagrangian side): rods, shapes, elasticity, topology.
//! - `fluid`: the Eulerian side: grid, δ kernel, the backend trait, the CPU
//!   and GPU backends and their selection.
//! - `device`: the GPU adapter and device, shared by the GPU backend and
//!   the renderer.
//! - `scene`: scene files and their validation.
//! - `run`: the simulation, the runner, its checks and schedule, its
//!   diagnostic row and checkpoint state.
//! - `output`: the run directory, its writers and file formats (depends
//!   on `run`, never the reverse).
//! - `session`: opening, resuming or detaching a run: the one place that
//!   joins a backend, a simulation, its writers and checks.
//! - `render`: the headless renderer.
//! - `studies`: commands built on runs (bench, converge, check-dt, sweep,
//!   movie).
//! - `cli` (feature `cli`): the command line: argument structs, the
//!   progress display, Ctrl-C and the printer for log records.

#[cfg(feature = "cli")]
pub mod cli;
pub mod device;
pub mod fluid;
pub mod output;
pub mod render;
pub mod rod;
pub mod run;
pub mod scene;
pub mod session;
pub mod studies;

pub use fluid::{FluidBackend, RodCoupling, RodVelocity};
