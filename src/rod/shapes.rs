//! Initial shapes. The twisted ring of (13)-(22).

use super::{Material, Rod};
use glam::DVec3;

/// The twisted-ring equilibrium (13)-(19) with the perturbation (21)-(22).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwistedRing {
    /// Unstressed radius r0.
    pub radius: f64,
    /// Number of points l.
    pub points: usize,
    /// Intrinsic twist p.
    pub twists: i32,
    /// ε of (21)-(22).
    pub perturbation: f64,
    pub center: DVec3,
}

impl TwistedRing {
    /// β of (19). Assumes the isotropic case a1 = a2, b1 = b2 = b3 as the paper does;
    /// uses a = a1, b = b3.
    pub fn beta(&self, m: &Material) -> f64 {
        let _ = m;
        todo!()
    }

    pub fn build(&self, m: Material) -> Rod {
        let _ = m;
        todo!()
    }
}
