//! Initial shapes. The twisted ring of (13)-(22).

use super::{Material, Rod};
use glam::{DMat3, DVec3};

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
    /// sin β of (19): -a3 p / (b r0² + a3 - a).
    pub fn sin_beta(&self, m: &Material) -> f64 {
        let r0 = self.radius;
        -m.a3 * f64::from(self.twists) / (m.b3 * r0 * r0 + m.a3 - m.a1)
    }

    /// β of (19). Assumes the isotropic case a1 = a2, b1 = b2 = b3 as the paper does;
    /// uses a = a1, b = b3.
    ///
    /// Returns NaN when (19) has no solution with r1 = r0 cos β > 0, i.e. when
    /// |sin β| >= 1 (or the denominator vanishes): no circular equilibrium
    /// exists for those moduli and twist. Callers validate scenes against this.
    pub fn beta(&self, m: &Material) -> f64 {
        let s = self.sin_beta(m);
        if s.is_finite() && s.abs() < 1.0 {
            s.asin()
        } else {
            f64::NAN
        }
    }

    /// True when [`TwistedRing::beta`] is finite, i.e. the ring can be built.
    pub fn is_buildable(&self, m: &Material) -> bool {
        self.beta(m).is_finite() && self.points >= 3 && self.radius > 0.0
    }

    /// The ring (13)-(17) with φ = p s/r0 + ε sin(s/r0) of (21)-(22).
    ///
    /// Precondition: [`TwistedRing::is_buildable`]; otherwise positions and
    /// triads are NaN (β is NaN), which the caller must have ruled out.
    pub fn build(&self, m: Material) -> Rod {
        let l = self.points;
        let r0 = self.radius;
        let ds = 2.0 * std::f64::consts::PI * r0 / l as f64;
        let beta = self.beta(&m);
        let (sb, cb) = beta.sin_cos();
        // (18): the equilibrium radius shrinks so that D3·X' = cos β·(r1/r0) balances.
        let r1 = r0 * cb;
        let z = DVec3::Z;
        let p = f64::from(self.twists);
        let mut x = Vec::with_capacity(l);
        let mut triad = Vec::with_capacity(l);
        for k in 0..l {
            let s = k as f64 * ds;
            let th = s / r0;
            let (st, ct) = th.sin_cos();
            let rhat = DVec3::new(ct, st, 0.0); // (10)
            let that = DVec3::new(-st, ct, 0.0); // (11)
            x.push(self.center + r1 * rhat); // (13)
            let d3 = cb * that + sb * z; // (14)
            let e = -sb * that + cb * z; // (15)
            let phi = p * th + self.perturbation * th.sin(); // (21)-(22)
            let (sp, cp) = phi.sin_cos();
            let d1 = cp * e + sp * rhat; // (16)
            let d2 = -sp * e + cp * rhat; // (17)
            triad.push(DMat3::from_cols(d1, d2, d3));
        }
        Rod {
            x,
            triad,
            ds,
            material: m,
        }
    }
}
