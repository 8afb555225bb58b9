//! Commands built on runs: benchmarks, convergence, time-step search,
//! parameter sweeps, the validation report, and movies.

pub mod bench;
pub mod checkdt;
pub mod converge;
pub mod crossings;
pub mod driven;
pub mod movie;
pub mod open_rods;
pub mod placement;
pub mod sweep;
pub mod table4;
pub mod validate;
