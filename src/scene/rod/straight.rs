//! `shape = "straight"`: an open straight rod, optionally pre-twisted and
//! with intrinsic strains.

use super::{Fit, Intrinsic, RodKeys, RodSpec, Rules, Values, check_direction, unit_direction};
use crate::rod::{Material, Rod, Straight};
use crate::scene::checks::{Problems, positive};
use crate::scene::text::{approx, num};
use glam::DVec3;

/// The straight rod's keys beyond the common ones.
pub(super) const KEYS: &[&str] = &[
    "points",
    "length",
    "direction",
    "twists",
    "intrinsic_curvature",
    "intrinsic_twist",
];

#[derive(Clone, Debug, PartialEq)]
pub struct StraightSpec {
    /// Contour length, cm.
    pub length: f64,
    /// Its direction. Default x.
    pub direction: Option<[f64; 3]>,
    /// The initial twist, turns over its length (default 0).
    pub twists: Option<f64>,
    pub intrinsic: Intrinsic,
}

impl StraightSpec {
    /// The keys of a straight rod's table, and its points. A length that
    /// cannot be read stands as NaN.
    pub(super) fn read(k: &mut RodKeys) -> (StraightSpec, usize) {
        let twists = k.f64("twists", false);
        let points = k.points();
        let intrinsic = k.intrinsic();
        let length = k.f64("length", true).unwrap_or(f64::NAN);
        let direction = k.vec3("direction", "[x, y, z], the rod's direction");
        let rod = StraightSpec {
            length,
            direction,
            twists,
            intrinsic,
        };
        (rod, points)
    }

    /// D¹ turns 2π twists/(l − 1) per segment, which must stay below half a
    /// turn or Tw aliases.
    fn check_twist(&self, p: &mut Problems, key: &str, points: usize) {
        let Some(tw) = self.twists else { return };
        let k = |n: &str| format!("{key}.{n}");
        if !tw.is_finite() {
            p.push(
                &[&k("twists")],
                format!(
                    "{key}.twists = {}: must be a finite number of turns",
                    num(tw)
                ),
            );
            return;
        }
        if points >= 2 && tw.abs() / (points - 1) as f64 >= 0.5 {
            p.push(
                &[&k("twists"), &k("points")],
                format!(
                    "{key}.twists = {} with points = {}: D¹ would turn {} of a turn per segment, \
                     not less than half a turn, so the twist would alias; need |twists| < (points − 1)/2 = {} \
                     (use points ≥ {})",
                    num(tw),
                    points,
                    approx(tw.abs() / (points - 1) as f64),
                    num((points - 1) as f64 / 2.0),
                    approx((2.0 * tw.abs()).floor() + 2.0)
                ),
            );
        }
    }
}

impl Rules for StraightSpec {
    fn closed(&self) -> bool {
        false
    }

    fn ds(&self, segments: f64) -> f64 {
        self.length / segments
    }

    fn extent(&self) -> f64 {
        self.length
    }

    fn intrinsic(&self) -> Option<&Intrinsic> {
        Some(&self.intrinsic)
    }

    fn check(&self, p: &mut Problems, key: &str, rod: &RodSpec) {
        positive(p, &format!("{key}.length"), self.length);
        check_direction(p, &format!("{key}.direction"), self.direction);
        self.check_twist(p, key, rod.points);
    }

    fn fit(&self, key: &str) -> Fit {
        Fit {
            key: format!("{key}.length"),
            lead: format!("{key}.length = {}", num(self.length)),
            rule: "length + 4·delta_width < domain.length",
        }
    }

    fn precision_inputs(&self) -> (Values, Values) {
        let mut signed: Vec<(&str, f64)> = self.twists.map(|v| ("twists", v)).into_iter().collect();
        signed.extend(self.intrinsic.twist.map(|v| ("intrinsic_twist", v)));
        (vec![("length", self.length)], signed)
    }

    fn ds_keys(&self, key: &str) -> Vec<(String, f64)> {
        vec![(format!("{key}.length"), self.length)]
    }

    fn build(&self, points: usize, m: Material, center: Option<DVec3>, _ds: f64) -> Rod {
        let center = center.expect("resolved");
        Straight {
            length: self.length,
            points,
            direction: unit_direction(self.direction.unwrap_or([1.0, 0.0, 0.0])),
            twists: self.twists.unwrap_or(0.0),
            center,
        }
        .build(m)
    }
}
