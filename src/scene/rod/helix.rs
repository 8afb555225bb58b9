//! `shape = "helix"`: an open helix, stress-free unless given strains.

use super::{
    Fit, Intrinsic, MAX_TURN_PER_SEGMENT, RodKeys, RodSpec, Rules, Values, check_direction,
    unit_direction,
};
use crate::rod::{Helix, Material, Rod};
use crate::scene::checks::{Problems, ok_pos, positive};
use crate::scene::text::{approx, num};
use glam::DVec3;
use std::f64::consts::PI;

/// The helix's keys beyond the common ones.
pub(super) const KEYS: &[&str] = &[
    "points",
    "radius",
    "pitch",
    "turns",
    "axis",
    "intrinsic_curvature",
    "intrinsic_twist",
];

#[derive(Clone, Debug, PartialEq)]
pub struct HelixSpec {
    /// Its radius, cm.
    pub radius: f64,
    /// cm per turn; negative = left-handed.
    pub pitch: f64,
    /// Number of turns.
    pub turns: f64,
    /// Its axis. Default z.
    pub axis: Option<[f64; 3]>,
    pub intrinsic: Intrinsic,
}

impl HelixSpec {
    /// The keys of a helix's table, and its points. A key that cannot be
    /// read stands as NaN.
    pub(super) fn read(k: &mut RodKeys) -> (HelixSpec, usize) {
        let radius = k.f64("radius", true).unwrap_or(f64::NAN);
        let points = k.points();
        let intrinsic = k.intrinsic();
        let helix = HelixSpec {
            radius,
            pitch: k.f64("pitch", true).unwrap_or(f64::NAN),
            turns: k.f64("turns", true).unwrap_or(f64::NAN),
            axis: k.vec3("axis", "[x, y, z], the helix axis"),
            intrinsic,
        };
        (helix, points)
    }
}

impl Rules for HelixSpec {
    fn closed(&self) -> bool {
        false
    }

    fn ds(&self, segments: f64) -> f64 {
        let phi = 2.0 * PI * self.turns / segments;
        (2.0 * self.radius * (0.5 * phi).sin()).hypot(self.pitch * self.turns / segments)
    }

    fn extent(&self) -> f64 {
        let h = (self.pitch * self.turns).abs();
        (2.0 * self.radius).hypot(h)
    }

    fn intrinsic(&self) -> Option<&Intrinsic> {
        Some(&self.intrinsic)
    }

    fn check(&self, p: &mut Problems, key: &str, rod: &RodSpec) {
        let k = |n: &str| format!("{key}.{n}");
        positive(p, &k("radius"), self.radius);
        positive(p, &k("turns"), self.turns);
        let pitch = self.pitch;
        if !(pitch.is_finite() && pitch != 0.0) {
            p.push(
                &[&k("pitch")],
                format!(
                    "{key}.pitch = {}: must be a finite number other than 0 \
                     (cm per turn; negative for a left-handed helix)",
                    num(pitch)
                ),
            );
        }
        check_direction(p, &k("axis"), self.axis);
        let (turns, points) = (self.turns, rod.points);
        if ok_pos(turns) && points >= 2 {
            let phi = 2.0 * PI * turns / (points - 1) as f64;
            if phi >= MAX_TURN_PER_SEGMENT {
                let need = approx((4.0 * turns).floor() + 2.0);
                p.push(
                    &[&k("turns"), &k("points")],
                    format!(
                        "{key}.points = {points} with turns = {}: {} rad about the axis per segment, \
                         more than the {} rad (a quarter turn) a resolved helix may turn; use points ≥ {need}",
                        num(turns),
                        approx(phi),
                        approx(MAX_TURN_PER_SEGMENT)
                    ),
                );
            }
        }
    }

    /// Neighbouring coils lie |pitch| apart along the axis: closer than the
    /// δ width c they sit in each other's δ support (at 0 they coincide),
    /// which two rods are refused for too.
    fn check_in_box(&self, p: &mut Problems, key: &str, rod: &RodSpec, _box_len: f64, h: f64) {
        let c = rod.delta_width.unwrap_or(h);
        let (pitch, turns) = (self.pitch, self.turns);
        if !(ok_pos(c) && ok_pos(turns) && pitch.is_finite() && pitch != 0.0) || turns <= 1.0 {
            return;
        }
        if pitch.abs() >= c {
            return;
        }
        let k = |n: &str| format!("{key}.{n}");
        p.push(
            &[&k("pitch"), &k("turns"), &k("delta_width"), "domain.length", "domain.cells"],
            format!(
                "{key}.pitch = {} with turns = {}: neighbouring coils are |pitch| = {} cm apart, closer than \
                 the δ width c = {} cm, so the coils start inside each other's δ support (as rods may not); \
                 need |pitch| ≥ c = {} cm, or turns ≤ 1",
                num(pitch),
                num(turns),
                approx(pitch.abs()),
                approx(c),
                approx(c)
            ),
        );
    }

    fn fit(&self, key: &str) -> Fit {
        Fit {
            key: format!("{key}.radius"),
            lead: format!(
                "{key}.radius = {} with pitch = {} and turns = {}",
                num(self.radius),
                num(self.pitch),
                num(self.turns)
            ),
            rule: "√((2·radius)² + (pitch·turns)²) + 4·delta_width < domain.length",
        }
    }

    fn precision_inputs(&self) -> (Values, Values) {
        let mut signed = vec![("pitch", self.pitch)];
        signed.extend(self.intrinsic.twist.map(|v| ("intrinsic_twist", v)));
        (vec![("radius", self.radius), ("turns", self.turns)], signed)
    }

    fn ds_keys(&self, key: &str) -> Vec<(String, f64)> {
        vec![
            (format!("{key}.turns"), self.turns),
            (format!("{key}.radius"), self.radius),
            (format!("{key}.pitch"), self.pitch.abs()),
        ]
    }

    fn build(&self, points: usize, m: Material, center: Option<DVec3>, _ds: f64) -> Rod {
        let center = center.expect("resolved");
        Helix {
            radius: self.radius,
            pitch: self.pitch,
            turns: self.turns,
            points,
            axis: unit_direction(self.axis.unwrap_or([0.0, 0.0, 1.0])),
            center,
        }
        .build(m)
    }
}
