//! Initial shapes: the twisted ring of (13)-(22), straight open rods, open
//! helices, and a frame for a polyline read from a file.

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
    /// θ₀ in ε sin(k s/r0 − θ₀): where along the ring the perturbation
    /// peaks, 0 in the paper. For a ring with a1 = a2 a phase is the
    /// perturbation turned about the ring's axis against the fixed points
    /// and lattice.
    pub perturbation_phase: f64,
    /// k in ε sin(k s/r0 − θ₀), 1 in the paper. The paper's k = 1 twist
    /// wave drives no writhing mode at first order (the unstable modes of a
    /// twisted ring have k ≥ 2), so the ring leaves the circle from
    /// whatever seed the discretisation supplies; k = 2 seeds the
    /// figure-eight mode itself.
    pub perturbation_mode: usize,
    /// A: the centreline lifted out of the ring's plane by A sin(k_b s/r0)
    /// (0 in the paper). Unlike the twist wave, a lift of k_b ≥ 2 is a
    /// writhing mode, so it sets how the ring leaves the circle instead of
    /// the discretisation's seed.
    pub bend_perturbation: f64,
    /// k_b of the lift (2: the figure-eight mode).
    pub bend_mode: usize,
    pub center: DVec3,
}

impl TwistedRing {
    /// The paper's ring: ε sin(s/r0) of (21)-(22) with phase 0, no lift.
    pub fn paper(
        radius: f64,
        points: usize,
        twists: i32,
        perturbation: f64,
        center: DVec3,
    ) -> Self {
        TwistedRing {
            radius,
            points,
            twists,
            perturbation,
            perturbation_phase: 0.0,
            perturbation_mode: 1,
            bend_perturbation: 0.0,
            bend_mode: 2,
            center,
        }
    }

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

    /// The ring (13)-(17) with φ = p s/r0 + ε sin(k s/r0 − θ₀) of (21)-(22)
    /// (the paper's k = 1, θ₀ = 0), lifted by A sin(k_b s/r0) when A ≠ 0.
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
            let wave = self.perturbation_mode as f64;
            let d3 = cb * that + sb * z; // (14)
            let e = -sb * that + cb * z; // (15)
            let phi = p * th + self.perturbation * (wave * th - self.perturbation_phase).sin(); // (21)-(22)
            let (sp, cp) = phi.sin_cos();
            let d1 = cp * e + sp * rhat; // (16)
            let d2 = -sp * e + cp * rhat; // (17)
            let mut frame = DMat3::from_cols(d1, d2, d3);
            let mut at = self.center + r1 * rhat; // (13)
            if self.bend_perturbation != 0.0 {
                // The lift tilts the centreline by dz/ds; the triad turns
                // with it (the smallest rotation), keeping the shear angle β
                // of (14).
                let kb = self.bend_mode as f64;
                let a = self.bend_perturbation;
                at += a * (kb * th).sin() * z;
                let slope = a * kb / r1 * (kb * th).cos();
                let tilt = glam::DQuat::from_rotation_arc(that, (that + slope * z).normalize());
                frame = DMat3::from_quat(tilt) * frame;
            }
            x.push(at);
            triad.push(frame);
        }
        Rod::closed(x, triad, ds, m)
    }
}

/// D¹ at the start of a rod along unit `d`: the box axis z projected normal
/// to d, or x when the rod is within 25° of z (so the projection is never
/// short).
fn first_normal(d: DVec3) -> DVec3 {
    let e = if d.z.abs() < 0.9 { DVec3::Z } else { DVec3::X };
    (e - e.dot(d) * d).normalize()
}

/// An open straight rod of `points` points, centroid `center`, along unit
/// `direction`, with D¹ turned about D³ by `twists` full turns over its
/// length (uniformly, φ_k = 2π twists k/(l − 1)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Straight {
    pub length: f64,
    pub points: usize,
    pub direction: DVec3,
    pub twists: f64,
    pub center: DVec3,
}

impl Straight {
    /// Δs = length/(l − 1) (caller validates l ≥ 2, length > 0, |d| > 0).
    pub fn build(&self, m: Material) -> Rod {
        let l = self.points;
        let d3 = self.direction.normalize();
        let ds = self.length / (l - 1) as f64;
        let e1 = first_normal(d3);
        let e2 = d3.cross(e1);
        let start = self.center - 0.5 * self.length * d3;
        let mut x = Vec::with_capacity(l);
        let mut triad = Vec::with_capacity(l);
        for k in 0..l {
            x.push(start + (k as f64 * ds) * d3);
            let phi = 2.0 * std::f64::consts::PI * self.twists * k as f64 / (l - 1) as f64;
            let (sp, cp) = phi.sin_cos();
            let d1 = cp * e1 + sp * e2;
            triad.push(DMat3::from_cols(d1, d3.cross(d1), d3));
        }
        Rod {
            x,
            triad,
            ds,
            material: m,
            closed: false,
            intrinsic: DVec3::ZERO,
        }
    }
}

/// An open helix: radius R, pitch P per turn (negative: left-handed),
/// `turns` turns about unit `axis`, centroid `center`.
///
/// The points lie exactly on the helix at equal angles φ = 2π turns/(l − 1)
/// apart, so consecutive points differ by one screw motion (rotation φ
/// about the axis, advance Pφ/2π along it). The triads are chosen so that
/// the discrete shear and stretch strains (43)-(45) vanish exactly: D¹ is
/// the inward normal and D³ the chord direction turned back by φ/2, so the
/// half-point triad (42) has D³ along the chord; Δs is the chord. Every
/// segment then has the same curvature strains (46)-(48), which
/// [`Helix::build`] sets as the intrinsic ones: the discrete helix is
/// stress-free to round-off. They differ from the continuum
/// κ1 = 0, κ2 = R/(R² + p²), τ = p/(R² + p²) (p = P/2π) by O(φ²)
/// (tests/it/open_rod.rs measures φ²/57 relative; docs/numerics.md §16).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Helix {
    pub radius: f64,
    pub pitch: f64,
    pub turns: f64,
    pub points: usize,
    pub axis: DVec3,
    pub center: DVec3,
}

impl Helix {
    /// Angle per segment about the axis.
    pub fn step_angle(&self) -> f64 {
        2.0 * std::f64::consts::PI * self.turns / (self.points - 1) as f64
    }

    /// The continuum strains (κ1, κ2, τ) = (0, R, p)/(R² + p²).
    pub fn continuum_strains(&self) -> DVec3 {
        let p = self.pitch / (2.0 * std::f64::consts::PI);
        let r = self.radius;
        DVec3::new(0.0, r, p) / (r * r + p * p)
    }

    /// The helix with its own discrete strains as intrinsic ones.
    pub fn build(&self, m: Material) -> Rod {
        let l = self.points;
        let phi = self.step_angle();
        let r = self.radius;
        let p = self.pitch / (2.0 * std::f64::consts::PI);
        let chord_t = 2.0 * r * (0.5 * phi).sin(); // tangential part of a chord
        let chord_z = p * phi; // axial part
        let ds = chord_t.hypot(chord_z);
        let to_world = glam::DQuat::from_rotation_arc(DVec3::Z, self.axis.normalize());
        let mut x = Vec::with_capacity(l);
        let mut triad = Vec::with_capacity(l);
        for k in 0..l {
            let th = k as f64 * phi;
            let (st, ct) = th.sin_cos();
            x.push(DVec3::new(r * ct, r * st, p * th));
            let d3 = DVec3::new(-chord_t * st, chord_t * ct, chord_z) / ds;
            let d1 = DVec3::new(-ct, -st, 0.0);
            triad.push(DMat3::from_cols(d1, d3.cross(d1), d3));
        }
        let centroid = x.iter().sum::<DVec3>() / l as f64;
        let rot = DMat3::from_quat(to_world);
        for (xk, dk) in x.iter_mut().zip(triad.iter_mut()) {
            *xk = self.center + rot * (*xk - centroid);
            *dk = rot * *dk;
        }
        let mut rod = Rod {
            x,
            triad,
            ds,
            material: m,
            closed: false,
            intrinsic: DVec3::ZERO,
        };
        let strains = rod.curvature_strains();
        rod.intrinsic = strains.iter().sum::<DVec3>() / strains.len().max(1) as f64;
        rod
    }
}

/// Triads for a polyline that comes without them: D³ along the discrete
/// tangent (the mean of the neighbouring chord directions; the one chord at
/// a free end) and D¹ parallel transported from point to point, starting
/// from [`first_normal`], so the frame has no twist of its own. Every
/// consecutive pair of points must differ (the caller checks).
pub fn frame_along(x: &[DVec3], closed: bool) -> Vec<DMat3> {
    let l = x.len();
    let chord = |k: usize| (x[(k + 1) % l] - x[k]).normalize();
    let tangent = |k: usize| {
        let (prev, next) = match (closed, k) {
            (true, _) => (chord((k + l - 1) % l), chord(k)),
            (false, 0) => (chord(0), chord(0)),
            (false, k) if k + 1 == l => (chord(k - 1), chord(k - 1)),
            (false, k) => (chord(k - 1), chord(k)),
        };
        (prev + next).try_normalize().unwrap_or(next)
    };
    let mut out = Vec::with_capacity(l);
    let mut t = tangent(0);
    let mut d1 = first_normal(t);
    for k in 0..l {
        let tk = tangent(k);
        if k > 0 {
            // Minimal rotation taking t to tk, applied to D¹.
            let q = glam::DQuat::from_rotation_arc(t, tk);
            d1 = q * d1;
            d1 = (d1 - d1.dot(tk) * tk).normalize();
        }
        t = tk;
        out.push(DMat3::from_cols(d1, tk.cross(d1), tk));
    }
    out
}
