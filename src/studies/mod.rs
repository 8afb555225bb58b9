//! Commands built on runs: benchmarks, convergence, time-step search,
//! parameter sweeps and movies. The report that reproduces the paper
//! (VALIDATION.md) is built outside the product, by the `ibrod-validation`
//! workspace member.

pub mod bench;
pub mod checkdt;
pub mod converge;
pub mod movie;
pub mod sweep;
