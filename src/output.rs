//! File formats of a run directory.
