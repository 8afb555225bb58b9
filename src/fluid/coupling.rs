//! Spreading (53) and interpolation (59)-(60) between rod points and the grid.
