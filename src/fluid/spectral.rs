//! The FFT solve of (57)-(58) as DESIGN.md §1 states it, and upwind advection.
