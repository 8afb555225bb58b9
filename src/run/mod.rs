//! A run: the simulation state and its step, and the loop that drives it.

pub mod simulation;

pub use simulation::*;
