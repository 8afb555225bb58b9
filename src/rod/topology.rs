//! Topology and geometry diagnostics of a closed rod: twist, writhe, link,
//! minimum self-distance.

use super::Rod;
use glam::DVec3;

/// Tw from the triads (D¹ projected normal to the centreline, parallel transported).
pub fn twist(rod: &Rod) -> f64 {
    let _ = rod;
    todo!()
}

/// Wr of the closed polygon `x` (discrete Gauss integral).
pub fn writhe(x: &[DVec3]) -> f64 {
    let _ = x;
    todo!()
}

/// Minimum |X_i - X_j| over pairs whose index distance (mod l) exceeds `skip`.
pub fn min_distance(x: &[DVec3], skip: usize) -> f64 {
    let _ = (x, skip);
    todo!()
}
