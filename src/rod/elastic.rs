//! Rod elasticity: half-point triads (40)-(42), internal force and moment
//! (43)-(50), applied loads (51)-(52), energy (9), and the update (59), (61)-(62).

use super::Rod;
use glam::DVec3;

/// Loads of one rod at one time level.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Loads {
    /// `-f_k` of (51): force density the rod applies to the fluid.
    pub force: Vec<DVec3>,
    /// `-n_k` of (52): torque density the rod applies to the fluid.
    pub torque: Vec<DVec3>,
    /// F_{k+1/2} of (49), index k holds the value at k + 1/2.
    pub half_force: Vec<DVec3>,
    /// N_{k+1/2} of (50), index k holds the value at k + 1/2.
    pub half_moment: Vec<DVec3>,
}

impl Rod {
    pub fn points(&self) -> usize {
        self.x.len()
    }

    /// Compute all loads into `out` (resized), reusing its allocations.
    pub fn loads_into(&self, out: &mut Loads) {
        let _ = out;
        todo!("(40)-(52)")
    }

    pub fn loads(&self) -> Loads {
        let mut l = Loads::default();
        self.loads_into(&mut l);
        l
    }

    /// Discrete elastic energy (9) at the half points, times Δs.
    pub fn elastic_energy(&self) -> f64 {
        todo!()
    }

    /// Σ |X_{k+1} - X_k|.
    pub fn length(&self) -> f64 {
        todo!()
    }

    /// X += Δt U (59); D ← R(W/|W|, |W|Δt) D (61)-(62).
    pub fn advance(&mut self, u: &[DVec3], w: &[DVec3], dt: f64) {
        let _ = (u, w, dt);
        todo!()
    }
}
