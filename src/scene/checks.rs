//! Value checks of a parsed scene. Each problem lists the keys it depends
//! on, so a key the parser could not read (and replaced by a placeholder)
//! does not produce a second, misleading message.

use super::text::{self, approx, num};
use super::{MAX_STEPS, RodSpec, Scene, Shape};
use crate::fluid::Precision;
use glam::DVec3;
use std::f64::consts::PI;

pub(super) struct Problem {
    pub deps: Vec<String>,
    pub msg: String,
}

#[derive(Default)]
struct Problems(Vec<Problem>);

impl Problems {
    fn push(&mut self, deps: &[&str], msg: String) {
        self.0.push(Problem {
            deps: deps.iter().map(|s| s.to_string()).collect(),
            msg,
        });
    }
}

fn ok_pos(v: f64) -> bool {
    v.is_finite() && v > 0.0
}

fn positive(p: &mut Problems, key: &str, v: f64) {
    if !ok_pos(v) {
        p.push(
            &[key],
            format!("{key} = {}: must be a finite number > 0", num(v)),
        );
    }
}

/// Factor kept free at both ends of a precision's range: sums over a grid
/// (an FFT of 1024³ points adds 10⁹ terms) and products of a few scaled
/// quantities must not reach overflow or the subnormals.
pub(super) const HEADROOM: f64 = 1e6;
const HEADROOM_TEXT: &str = "1e6";

/// A quantity a step forms, its value, and the keys (with values) it is made of.
type Derived = (String, f64, Vec<(String, f64)>);

/// The magnitudes a precision holds with [`HEADROOM`] to spare.
pub(super) struct Span {
    pub lo: f64,
    pub hi: f64,
    pub name: &'static str,
}

pub(super) fn span_of(p: Precision) -> Span {
    match p {
        Precision::F32 => Span {
            lo: f64::from(f32::MIN_POSITIVE) * HEADROOM,
            hi: f64::from(f32::MAX) / HEADROOM,
            name: "f32 (the GPU backend)",
        },
        Precision::F64 => Span {
            lo: f64::MIN_POSITIVE * HEADROOM,
            hi: f64::MAX / HEADROOM,
            name: "f64 (the CPU backend and the rod)",
        },
    }
}

impl Span {
    fn range(&self) -> String {
        format!("[{:.1e}, {:.1e}]", self.lo, self.hi)
    }
    fn holds(&self, a: f64) -> bool {
        a.is_finite() && a <= self.hi && (a == 0.0 || a >= self.lo)
    }
}

impl Scene {
    /// Every value problem, with the keys each depends on.
    pub(super) fn problems(&self) -> Vec<Problem> {
        let mut p = Problems::default();
        let d = &self.domain;
        positive(&mut p, "domain.length", d.length);
        if !(d.cells.is_power_of_two() && (8..=1024).contains(&d.cells)) {
            p.push(
                &["domain.cells"],
                format!(
                    "domain.cells = {}: must be a power of two in 8..=1024",
                    d.cells
                ),
            );
        }
        positive(&mut p, "fluid.density", self.fluid.density);
        positive(&mut p, "fluid.viscosity", self.fluid.viscosity);
        positive(&mut p, "time.dt", self.time.dt);
        positive(&mut p, "time.end", self.time.end);
        let (dt, end) = (self.time.dt, self.time.end);
        if ok_pos(dt) && ok_pos(end) {
            if end < dt {
                p.push(
                    &["time.end", "time.dt"],
                    format!(
                        "time.end = {}: must be at least time.dt = {}",
                        num(end),
                        num(dt)
                    ),
                );
            } else if end / dt > MAX_STEPS as f64 {
                p.push(
                    &["time.dt", "time.end"],
                    format!(
                        "time.dt = {} with time.end = {}: {} steps, above the bound of {} steps per run; \
                         raise time.dt to at least {} s or lower time.end to at most {} s",
                        num(dt),
                        num(end),
                        approx((end / dt).ceil()),
                        MAX_STEPS,
                        approx(end / MAX_STEPS as f64),
                        approx(dt * MAX_STEPS as f64)
                    ),
                );
            }
        }
        let [fw, fh] = self.output.frame_size;
        if !((16..=8192).contains(&fw) && (16..=8192).contains(&fh)) {
            p.push(&["output.frame_size"], format!("output.frame_size = [{fw}, {fh}]: width and height must each be in 16..=8192 pixels"));
        }
        if self.output.tracers > 100_000 {
            p.push(
                &["output.tracers"],
                format!(
                    "output.tracers = {}: must be at most 100000",
                    self.output.tracers
                ),
            );
        }
        if self.output.diagnostics_every == 0 {
            p.push(
                &["output.diagnostics_every"],
                "output.diagnostics_every = 0: must be at least 1 (steps between diagnostics rows)"
                    .into(),
            );
        }
        if self.rod.is_empty() {
            p.push(
                &["rod"],
                "[[rod]]: the scene has no rod; add one [[rod]] table".into(),
            );
        }
        let h = self.h();
        for (i, r) in self.rod.iter().enumerate() {
            let mut own = Problems::default();
            validate_rod(&mut own, &format!("rod[{i}]"), r, d.length, h);
            // A named rod is named in each of its messages.
            for mut q in own.0 {
                if let Some(n) = &r.name {
                    q.msg = format!("rod \"{}\": {}", text::echo(n, 40), q.msg);
                }
                p.0.push(q);
            }
        }
        names(&mut p, &self.rod);
        self.clamp_stability(&mut p, h);
        self.separation(&mut p, h);
        self.precision_into(&mut p, Precision::F64);
        p.0
    }

    /// Problems with representing the scene in precision `prec`.
    pub(super) fn precision_problems(&self, prec: Precision) -> Vec<Problem> {
        let mut p = Problems::default();
        self.precision_into(&mut p, prec);
        p.0
    }

    fn h(&self) -> f64 {
        let d = &self.domain;
        if d.length > 0.0 && d.cells > 0 {
            d.length / d.cells as f64
        } else {
            f64::NAN
        }
    }

    fn precision_into(&self, p: &mut Problems, prec: Precision) {
        let s = span_of(prec);
        let d = &self.domain;
        // Inputs first: a derived quantity is checked only when all of its
        // inputs are in range, so a bad value is blamed once, by its key.
        let mut bad: Vec<String> = Vec::new();
        let mut input = |p: &mut Problems, key: &str, v: f64, signed: bool| {
            let fine = if signed {
                !v.is_finite() || v.abs() <= s.hi
            } else {
                !ok_pos(v) || s.holds(v)
            };
            if !fine {
                bad.push(key.to_string());
                p.push(
                    &[key],
                    format!(
                        "{key} = {}: outside {}, the magnitudes {} holds with a factor {} to spare; \
                         choose a value in that range (or change units)",
                        num(v),
                        s.range(),
                        s.name,
                        HEADROOM_TEXT
                    ),
                );
            }
            !fine
        };
        input(p, "domain.length", d.length, false);
        input(p, "fluid.density", self.fluid.density, false);
        input(p, "fluid.viscosity", self.fluid.viscosity, false);
        input(p, "time.dt", self.time.dt, false);
        input(p, "time.end", self.time.end, false);
        for (i, r) in self.rod.iter().enumerate() {
            let k = |n: &str| format!("rod[{i}].{n}");
            for (key, v) in [
                ("radius", r.radius),
                ("length", r.length),
                ("turns", r.turns),
            ] {
                if let Some(v) = v {
                    input(p, &k(key), v, false);
                }
            }
            input(p, &k("bend_modulus"), r.bend_modulus, false);
            input(p, &k("twist_modulus"), r.twist_modulus, false);
            input(p, &k("shear_modulus"), r.shear_modulus, false);
            input(p, &k("stretch_modulus"), r.stretch_modulus, false);
            for (key, v) in [
                ("perturbation", r.perturbation),
                ("perturbation_phase", r.perturbation_phase),
                ("bend_perturbation", r.bend_perturbation),
                ("pitch", r.pitch),
                ("twists", r.twists),
                ("intrinsic_twist", r.intrinsic_twist),
            ] {
                if let Some(v) = v {
                    input(p, &k(key), v, true);
                }
            }
            if let Some(c) = r.delta_width {
                input(p, &k("delta_width"), c, false);
            }
            for v in r.center.unwrap_or_default() {
                if input(p, &k("center"), v, true) {
                    break;
                }
            }
            for v in r.intrinsic_curvature.unwrap_or_default() {
                if input(p, &k("intrinsic_curvature"), v, true) {
                    break;
                }
            }
        }
        let h = self.h();
        // (quantity, its value, the keys it is made of with their values)
        let mut derived: Vec<Derived> = Vec::new();
        let (l, n) = (d.length, d.cells as f64);
        let grid = vec![
            ("domain.length".to_string(), l),
            ("domain.cells".to_string(), n),
        ];
        derived.push(("the grid spacing h = length/cells".into(), h, grid.clone()));
        let (rho, mu, dt) = (self.fluid.density, self.fluid.viscosity, self.time.dt);
        derived.push((
            "ρ/Δt".into(),
            rho / dt,
            vec![("fluid.density".into(), rho), ("time.dt".into(), dt)],
        ));
        let mut g = grid.clone();
        g.insert(0, ("fluid.viscosity".into(), mu));
        derived.push(("μ/h²".into(), mu / (h * h), g));
        for (i, r) in self.rod.iter().enumerate() {
            let k = |n: &str| format!("rod[{i}].{n}");
            let ds = r.ds();
            let c = r.delta_width.unwrap_or(h);
            let nan = f64::NAN;
            // Δs is made of these keys (a helix's pitch by magnitude).
            let mut seg: Vec<(String, f64)> = match r.shape {
                Shape::TwistedRing => vec![(k("radius"), r.radius.unwrap_or(nan))],
                Shape::Straight => vec![(k("length"), r.length.unwrap_or(nan))],
                Shape::Helix => vec![
                    (k("turns"), r.turns.unwrap_or(nan)),
                    (k("radius"), r.radius.unwrap_or(nan)),
                    (k("pitch"), r.pitch.unwrap_or(nan).abs()),
                ],
                Shape::File => vec![(k("path"), r.contour_length.unwrap_or(nan))],
            };
            seg.push((k("points"), r.points as f64));
            let width = match r.delta_width {
                Some(c) => vec![(k("delta_width"), c)],
                None => grid.clone(),
            };
            derived.push(("Δs".into(), ds, seg.clone()));
            for (m, v) in [
                ("bend_modulus", r.bend_modulus),
                ("twist_modulus", r.twist_modulus),
            ] {
                let mut keys = vec![(k(m), v)];
                keys.extend(seg.iter().cloned());
                derived.push((format!("{m}/Δs²"), v / (ds * ds), keys.clone()));
                keys.extend(width.iter().cloned());
                derived.push((
                    format!("the torque density {m}/(Δs·c³) spread to the grid"),
                    v / (ds * c * c * c),
                    keys,
                ));
            }
            for (m, v) in [
                ("shear_modulus", r.shear_modulus),
                ("stretch_modulus", r.stretch_modulus),
            ] {
                let mut keys = vec![(k(m), v)];
                keys.extend(seg.iter().cloned());
                derived.push((format!("{m}/Δs"), v / ds, keys));
                let mut keys = vec![(k(m), v)];
                keys.extend(width.iter().cloned());
                derived.push((
                    format!("the force density {m}/c³ spread to the grid"),
                    v / (c * c * c),
                    keys,
                ));
            }
        }
        for (what, v, keys) in derived {
            // Inputs out of range or invalid are reported by their own checks.
            let inputs_fine = keys.iter().all(|(k, x)| !bad.contains(k) && ok_pos(*x));
            if !inputs_fine || s.holds(v.abs()) {
                continue;
            }
            let (k0, x0) = &keys[0];
            let others: Vec<String> = keys[1..]
                .iter()
                .map(|(k, x)| format!("{k} = {}", num(*x)))
                .collect();
            let names: Vec<&str> = keys.iter().map(|(k, _)| k.as_str()).collect();
            p.push(
                &names,
                format!(
                    "{k0} = {} (with {}): {what} = {} is outside {}, the magnitudes {} holds with a factor {} to spare; \
                     bring {} to ordinary magnitudes (or change units)",
                    num(*x0),
                    others.join(", "),
                    approx(v),
                    s.range(),
                    s.name,
                    HEADROOM_TEXT,
                    names.join(" / ")
                ),
            );
        }
    }
}

/// Largest rotation of the rest shape's triad from one point to the next,
/// rad: beyond it the discrete rod no longer resolves its own shape (and at
/// π the square root (41) turns ambiguous).
const MAX_TURN_PER_SEGMENT: f64 = PI / 2.0;

fn validate_rod(p: &mut Problems, key: &str, r: &RodSpec, box_len: f64, h: f64) {
    let k = |n: &str| format!("{key}.{n}");
    positive(p, &k("bend_modulus"), r.bend_modulus);
    positive(p, &k("twist_modulus"), r.twist_modulus);
    positive(p, &k("shear_modulus"), r.shear_modulus);
    positive(p, &k("stretch_modulus"), r.stretch_modulus);
    let min_points = if r.is_closed() { 8 } else { 2 };
    let what = if r.is_closed() { "a closed" } else { "an open" };
    if r.shape != Shape::File || r.data.is_some() {
        if r.points < min_points {
            p.push(
                &[&k("points")],
                format!(
                    "{key}.points = {}: must be at least {min_points} for {what} rod",
                    r.points
                ),
            );
        }
        if r.points > 1_000_000 {
            p.push(
                &[&k("points")],
                format!("{key}.points = {}: must be at most 1000000", r.points),
            );
        }
    }
    match r.shape {
        Shape::TwistedRing => {
            positive(p, &k("radius"), r.radius.unwrap_or(f64::NAN));
            let eps = r.perturbation.unwrap_or(f64::NAN);
            if !eps.is_finite() {
                p.push(
                    &[&k("perturbation")],
                    format!("{key}.perturbation = {}: must be a finite number", num(eps)),
                );
            }
            if let Some(phase) = r.perturbation_phase.filter(|v| !v.is_finite()) {
                p.push(
                    &[&k("perturbation_phase")],
                    format!(
                        "{key}.perturbation_phase = {}: must be a finite angle in radians",
                        num(phase)
                    ),
                );
            }
            if r.perturbation_mode == Some(0) {
                p.push(
                    &[&k("perturbation_mode")],
                    format!(
                        "{key}.perturbation_mode = 0: the wavenumber k of ε sin(k s/r0 − θ₀) must be a whole \
                         number ≥ 1 (1 is the paper's; leave it out for that)"
                    ),
                );
            }
            if let Some(a) = r.bend_perturbation.filter(|v| !v.is_finite()) {
                p.push(
                    &[&k("bend_perturbation")],
                    format!(
                        "{key}.bend_perturbation = {}: must be a finite lift in cm (e.g. 0.01; 0 or absent for \
                         the paper's flat ring)",
                        num(a)
                    ),
                );
            }
            if let Some(kb) = r.bend_perturbation_mode.filter(|&kb| kb < 2) {
                p.push(
                    &[&k("bend_perturbation_mode")],
                    format!(
                        "{key}.bend_perturbation_mode = {kb}: the lift A sin(k_b s/r0) must have k_b ≥ 2 (k_b = 1 \
                         only tilts the ring, k_b = 0 only shifts it); 2 is the figure-eight writhing mode"
                    ),
                );
            }
        }
        Shape::Straight => {
            positive(p, &k("length"), r.length.unwrap_or(f64::NAN));
            direction(p, &k("direction"), r.direction);
            straight_twist(p, key, r);
        }
        Shape::Helix => {
            positive(p, &k("radius"), r.radius.unwrap_or(f64::NAN));
            positive(p, &k("turns"), r.turns.unwrap_or(f64::NAN));
            let pitch = r.pitch.unwrap_or(f64::NAN);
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
            direction(p, &k("axis"), r.axis);
            let turns = r.turns.unwrap_or(f64::NAN);
            if ok_pos(turns) && r.points >= 2 {
                let phi = 2.0 * PI * turns / (r.points - 1) as f64;
                if phi >= MAX_TURN_PER_SEGMENT {
                    let need = approx((4.0 * turns).floor() + 2.0);
                    p.push(
                        &[&k("turns"), &k("points")],
                        format!(
                            "{key}.points = {} with turns = {}: {} rad about the axis per segment, \
                             more than the {} rad (a quarter turn) a resolved helix may turn; use points ≥ {need}",
                            r.points,
                            num(turns),
                            approx(phi),
                            approx(MAX_TURN_PER_SEGMENT)
                        ),
                    );
                }
            }
        }
        Shape::File => {}
    }
    intrinsic(p, key, r);
    if let Some(c) = r.center
        && c.iter().any(|v| !v.is_finite())
    {
        p.push(
            &[&k("center")],
            format!(
                "{key}.center = [{}]: every component must be finite",
                c.map(num).join(", ")
            ),
        );
    }
    if let Some(cc) = r.center
        && ok_pos(box_len)
        && cc.iter().all(|v| v.is_finite())
        && cc.iter().any(|v| !(0.0..=box_len).contains(v))
    {
        // Positions are stored unwrapped; a centre far outside the box
        // would only cost digits (at 1e300 the whole ring is one point).
        p.push(
            &[&k("center"), "domain.length"],
            format!(
                "{key}.center = [{}]: each component must lie in the box, 0..=domain.length = {} cm",
                cc.map(num).join(", "),
                num(box_len)
            ),
        );
    }
    let c = r.delta_width.unwrap_or(h);
    let c_deps = [
        k("delta_width"),
        "domain.length".into(),
        "domain.cells".into(),
    ];
    let c_deps: Vec<&str> = c_deps.iter().map(|s| s.as_str()).collect();
    if let Some(cw) = r.delta_width {
        positive(p, &k("delta_width"), cw);
    }
    if c > 0.0 && c.is_finite() && h > 0.0 && h.is_finite() {
        let ratio = c / h;
        let integer = ratio >= 1.0 - 1e-9 && (ratio - ratio.round()).abs() < 1e-9 * ratio.max(1.0);
        let half = (ratio - 0.5).abs() < 1e-9;
        if !(integer || half) {
            p.push(
                &c_deps,
                format!(
                    "{key}.delta_width = {}: c/h = {ratio:.6} with h = domain.length/domain.cells = {}; \
                     c/h must be a positive integer or 1/2 (try {} or {})",
                    num(c),
                    num(h),
                    num(h * ratio.floor().max(1.0)),
                    num(h * ratio.ceil().max(1.0))
                ),
            );
        } else if 4.0 * ratio > 64.0 {
            p.push(
                &c_deps,
                format!(
                    "{key}.delta_width = {}: the δ support would be {} points wide; at most 64 \
                     (at most 16·h = {} cm with h = domain.length/domain.cells)",
                    num(c),
                    approx(4.0 * ratio),
                    approx(16.0 * h)
                ),
            );
        }
    }
    let extent = r.extent();
    if ok_pos(extent) && ok_pos(box_len) && ok_pos(c) {
        // The rod plus its δ support must not touch its own periodic image.
        let span = extent + 4.0 * c;
        if span >= box_len {
            let shown = |v: Option<f64>| num(v.unwrap_or(f64::NAN));
            let (size_key, lead, size_rule) = match r.shape {
                Shape::TwistedRing => (
                    k("radius"),
                    format!("{} = {}", k("radius"), shown(r.radius)),
                    "2·radius + 4·delta_width < length",
                ),
                Shape::Straight => (
                    k("length"),
                    format!("{} = {}", k("length"), shown(r.length)),
                    "length + 4·delta_width < domain.length",
                ),
                Shape::Helix => (
                    k("radius"),
                    format!(
                        "{} = {} with pitch = {} and turns = {}",
                        k("radius"),
                        shown(r.radius),
                        shown(r.pitch),
                        shown(r.turns)
                    ),
                    "√((2·radius)² + (pitch·turns)²) + 4·delta_width < domain.length",
                ),
                Shape::File => (
                    k("path"),
                    format!("{} = \"{}\"", k("path"), r.path.as_deref().unwrap_or("")),
                    "the points' diameter + 4·delta_width < domain.length",
                ),
            };
            let mut deps = c_deps.clone();
            deps.push(&size_key);
            p.push(
                &deps,
                format!(
                    "{lead}: the {} rod with its δ support spans {} cm, which does not fit in the \
                     box of domain.length = {} cm (need {size_rule})",
                    r.shape.as_str(),
                    approx(span),
                    num(box_len)
                ),
            );
        }
    }
    if r.shape == Shape::TwistedRing {
        equilibrium(p, key, r);
        aliasing(p, key, r);
    }
    drive(p, key, r);
}

/// Clamps and the body force: finite, non-negative springs that do
/// something, spin only with a rotational spring, points on the rod.
fn drive(p: &mut Problems, key: &str, r: &RodSpec) {
    let k = |n: &str| format!("{key}.{n}");
    if let Some(f) = r.body_force
        && f.iter().any(|v| !v.is_finite())
    {
        p.push(
            &[&k("body_force")],
            format!(
                "{key}.body_force = [{}]: every component must be finite (dyne per cm of rod)",
                f.map(num).join(", ")
            ),
        );
    }
    for (j, c) in r.clamp.iter().enumerate() {
        let ck = |n: &str| format!("{key}.clamp[{j}].{n}");
        for (name, v) in [
            ("stiffness", c.stiffness),
            ("rotational_stiffness", c.rotational_stiffness),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                p.push(
                    &[&ck(name)],
                    format!("{} = {}: must be a finite number ≥ 0", ck(name), num(v)),
                );
            }
        }
        if c.stiffness == 0.0 && c.rotational_stiffness == 0.0 {
            p.push(
                &[&ck("stiffness"), &ck("rotational_stiffness")],
                format!(
                    "{}: stiffness and rotational_stiffness are both 0, so the clamp holds nothing; \
                     give stiffness > 0 (dyne/cm) or rotational_stiffness > 0 (dyne·cm per rad), or remove it",
                    format_args!("{key}.clamp[{j}]")
                ),
            );
        }
        if !c.spin.is_finite() {
            p.push(
                &[&ck("spin")],
                format!(
                    "{} = {}: must be a finite rate (rad/s)",
                    ck("spin"),
                    num(c.spin)
                ),
            );
        } else if c.spin != 0.0 && c.rotational_stiffness == 0.0 {
            p.push(
                &[&ck("spin"), &ck("rotational_stiffness")],
                format!(
                    "{} = {}: a motor turns the clamped triad through its rotational spring, \
                     but rotational_stiffness is 0; give rotational_stiffness > 0",
                    ck("spin"),
                    num(c.spin)
                ),
            );
        }
        let known = r.shape != Shape::File || r.data.is_some();
        if let super::ClampAt::Index(i) = c.at
            && known
            && i >= r.points
        {
            p.push(
                &[&ck("at"), &k("points")],
                format!(
                    "{} = {i}: the rod has points 0..={} (points = {}); use an index in that range, \
                     \"start\" or \"end\"",
                    ck("at"),
                    r.points.saturating_sub(1),
                    r.points
                ),
            );
        }
    }
}

/// A direction or axis: three finite components, not all zero.
fn direction(p: &mut Problems, key: &str, v: Option<[f64; 3]>) {
    let Some(v) = v else { return };
    let d = DVec3::from_array(v);
    if !(d.is_finite() && d.length() > 0.0) {
        p.push(
            &[key],
            format!(
                "{key} = [{}]: must be three finite numbers, not all 0",
                v.map(num).join(", ")
            ),
        );
    }
}

/// A straight rod's initial twist: D¹ turns 2π twists/(l − 1) per segment,
/// which must stay below half a turn or Tw aliases.
fn straight_twist(p: &mut Problems, key: &str, r: &RodSpec) {
    let Some(tw) = r.twists else { return };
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
    if r.points >= 2 && tw.abs() / (r.points - 1) as f64 >= 0.5 {
        p.push(
            &[&k("twists"), &k("points")],
            format!(
                "{key}.twists = {} with points = {}: D¹ would turn {} of a turn per segment, \
                 not less than half a turn, so the twist would alias; need |twists| < (points − 1)/2 = {} \
                 (use points ≥ {})",
                num(tw),
                r.points,
                approx(tw.abs() / (r.points - 1) as f64),
                num((r.points - 1) as f64 / 2.0),
                approx((2.0 * tw.abs()).floor() + 2.0)
            ),
        );
    }
}

/// Intrinsic strains: finite, and resolved (the rest shape turns less than
/// [`MAX_TURN_PER_SEGMENT`] per segment). A twisted ring has none: (19)
/// is the equilibrium of a rod without them.
fn intrinsic(p: &mut Problems, key: &str, r: &RodSpec) {
    let k = |n: &str| format!("{key}.{n}");
    let kappa = r.intrinsic_curvature;
    let tau = r.intrinsic_twist;
    if kappa.is_none() && tau.is_none() {
        return;
    }
    let mut fine = true;
    if let Some(c) = kappa
        && c.iter().any(|v| !v.is_finite())
    {
        fine = false;
        p.push(
            &[&k("intrinsic_curvature")],
            format!(
                "{key}.intrinsic_curvature = [{}]: κ1 and κ2 must be finite (1/cm)",
                c.map(num).join(", ")
            ),
        );
    }
    if let Some(t) = tau
        && !t.is_finite()
    {
        fine = false;
        p.push(
            &[&k("intrinsic_twist")],
            format!(
                "{key}.intrinsic_twist = {}: must be finite (rad/cm)",
                num(t)
            ),
        );
    }
    let ds = r.ds();
    if !fine || !ok_pos(ds) {
        return;
    }
    let [k1, k2] = kappa.unwrap_or_default();
    let turn = DVec3::new(k1, k2, tau.unwrap_or(0.0)).length() * ds;
    if turn >= MAX_TURN_PER_SEGMENT {
        let rate = turn / ds;
        let open = if r.is_closed() { 0.0 } else { 1.0 };
        let need =
            approx(open + (rate * ds * r.segments() as f64 / MAX_TURN_PER_SEGMENT).floor() + 1.0);
        p.push(
            &[&k("intrinsic_curvature"), &k("intrinsic_twist"), &k("points")],
            format!(
                "{key}: the intrinsic strains |(κ1, κ2, τ)| = {} per cm turn the rest shape by {} rad per \
                 segment (Δs = {} cm), more than the {} rad (a quarter turn) a resolved rod may turn; \
                 use points ≥ {need} or smaller strains",
                approx(rate),
                approx(turn),
                approx(ds),
                approx(MAX_TURN_PER_SEGMENT)
            ),
        );
    }
}

/// Names: unique, and safe as a directory name and a CSV column prefix.
fn names(p: &mut Problems, rods: &[RodSpec]) {
    let mut seen: Vec<(String, usize)> = Vec::new();
    for (i, r) in rods.iter().enumerate() {
        let name = r.name.clone().unwrap_or_else(|| format!("rod{i}"));
        if let Some(n) = &r.name {
            let ok_chars = n
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
            if n.is_empty() || n.len() > 64 || !ok_chars {
                p.push(
                    &[&format!("rod[{i}].name")],
                    format!(
                        "rod[{i}].name = \"{}\": must be 1 to 64 characters of A-Z, a-z, 0-9, _ and - \
                         (it names the rod's output folder and diagnostics columns)",
                        text::echo(n, 80)
                    ),
                );
            }
        }
        if let Some((_, j)) = seen.iter().find(|(s, _)| *s == name) {
            p.push(
                &[&format!("rod[{i}].name")],
                format!(
                    "rod[{i}].name = \"{}\": rod[{j}] has the same name; names must be unique \
                     (unnamed rods are called rod0, rod1, … in file order)",
                    text::echo(&name, 80)
                ),
            );
        }
        seen.push((name, i));
    }
}

/// How many times over its estimated explicit limit a clamp's spring may
/// be (tests/drive.rs measures the real onset at 1.5–2× the limit in the
/// inertial regime, as k Δt M = 2 predicts).
const CLAMP_LIMIT_FACTOR: f64 = 1.0;

impl Scene {
    /// A clamp's spring is explicit in time: a point displaced by δ moves
    /// back by k Δt M δ in one step, M the point's mobility over a step,
    /// which is unstable beyond k Δt M = 2. M is estimated for a blob of
    /// the δ width c as the smaller of the Stokes mobility 1/(6πμc) and the
    /// inertial Δt/(ρ (4c)³) (rotational: 1/(8πμc³), Δt/(ρ (4c)³ c²)), and
    /// k Δt M ≤ 1 is required.
    fn clamp_stability(&self, p: &mut Problems, h: f64) {
        let (mu, rho, dt) = (self.fluid.viscosity, self.fluid.density, self.time.dt);
        if ![mu, rho, dt, h].into_iter().all(ok_pos) {
            return;
        }
        for (i, r) in self.rod.iter().enumerate() {
            let c = r.delta_width.unwrap_or(h);
            if !ok_pos(c) {
                continue;
            }
            // The δ support (4c)³ is the fluid a point drags along in one
            // step; tests/drive.rs measures the onset at 1.5–2× this limit.
            let vol = (4.0 * c).powi(3);
            let m_t = (1.0 / (6.0 * PI * mu * c)).min(dt / (rho * vol));
            let m_r = (1.0 / (8.0 * PI * mu * c.powi(3))).min(dt / (rho * vol * c * c));
            for (j, cl) in r.clamp.iter().enumerate() {
                for (name, kx, m, unit) in [
                    ("stiffness", cl.stiffness, m_t, "dyne/cm"),
                    (
                        "rotational_stiffness",
                        cl.rotational_stiffness,
                        m_r,
                        "dyne·cm per rad",
                    ),
                ] {
                    let key = format!("rod[{i}].clamp[{j}].{name}");
                    let limit = CLAMP_LIMIT_FACTOR / (dt * m);
                    if kx.is_finite() && kx > limit {
                        p.push(
                            &[&key, "time.dt", "fluid.viscosity", "fluid.density"],
                            format!(
                                "{key} = {}: the spring is explicit in time and with time.dt = {} s, \
                                 fluid.viscosity = {}, fluid.density = {} and δ width c = {} cm it is stable only up to \
                                 about {} {unit} (k·Δt·mobility ≤ 1); here {}× that: lower {name} or time.dt",
                                num(kx),
                                num(dt),
                                num(mu),
                                num(rho),
                                approx(c),
                                approx(limit),
                                approx(kx / limit)
                            ),
                        );
                    }
                }
            }
        }
    }

    /// Initial rods closer to each other than the larger of their δ widths
    /// would start inside each other's δ support. Checked only once every
    /// rod is otherwise valid (the shapes must be buildable).
    fn separation(&self, p: &mut Problems, h: f64) {
        if self.rod.len() < 2 || !p.0.is_empty() {
            return;
        }
        let built = self.build_rods();
        for i in 0..built.len() {
            for j in i + 1..built.len() {
                let (a, b) = (&built[i], &built[j]);
                let c = a.delta_width.max(b.delta_width);
                let d = crate::rod::topology::min_distance_between(&a.rod.x, &b.rod.x);
                if d < c {
                    p.push(
                        &[&format!("rod[{i}]"), &format!("rod[{j}]")],
                        format!(
                            "rods \"{}\" (rod[{i}]) and \"{}\" (rod[{j}]) start {} cm apart, closer than \
                             the larger δ width c = {} cm (h = domain.length/domain.cells = {}); move them apart (center) so they are \
                             at least c apart",
                            a.name,
                            b.name,
                            approx(d),
                            approx(c),
                            approx(h)
                        ),
                    );
                }
            }
        }
    }
}

/// (19): the tilt β of D³ exists only when sin β = -a3 p / (b r0² + a3 - a)
/// has |sin β| < 1 with a positive denominator.
fn equilibrium(p: &mut Problems, key: &str, r: &RodSpec) {
    let r0 = r.radius.unwrap_or(f64::NAN);
    let twists = r.twists.unwrap_or(0.0);
    let (a, a3, b) = (r.bend_modulus, r.twist_modulus, r.stretch_modulus);
    if ![r0, a, a3, b].into_iter().all(ok_pos) {
        return;
    }
    let k = |n: &str| format!("{key}.{n}");
    let keys = [
        k("radius"),
        k("bend_modulus"),
        k("twist_modulus"),
        k("stretch_modulus"),
        k("twists"),
    ];
    let deps: Vec<&str> = keys.iter().map(|s| s.as_str()).collect();
    let limit = b * r0 * r0 + a3;
    let denom = limit - a;
    if denom.is_nan() || denom <= 0.0 {
        // The moduli, not the twist, are out of range: no twisted ring of
        // this bend modulus is an equilibrium, whatever p is.
        p.push(
            &deps,
            format!(
                "{key}.bend_modulus = {}: the twisted-ring equilibrium (19) needs \
                 stretch_modulus·radius² + twist_modulus − bend_modulus > 0, so with {key}.stretch_modulus = {}, \
                 radius = {} and twist_modulus = {} bend_modulus must be below {} (here {key}.twists = {}); \
                 lower bend_modulus or raise stretch_modulus",
                num(a),
                num(b),
                num(r0),
                num(a3),
                approx(limit),
                twists
            ),
        );
        return;
    }
    let sin_beta = -a3 * twists / denom;
    if sin_beta.is_nan() || sin_beta.abs() >= 1.0 {
        // |p| < denom/a3; the largest whole |p| strictly below it.
        let bound = denom / a3;
        let pmax = if bound > 1e12 {
            approx(bound)
        } else {
            format!("{}", (bound.ceil() - 1.0).max(0.0))
        };
        p.push(
            &deps,
            format!(
                "{key}.twists = {}: the twisted-ring equilibrium (19) needs |a3 p / (b r0² + a3 - a)| < 1, \
                 here {}; with {key}.twist_modulus = {}, stretch_modulus = {}, bend_modulus = {} and \
                 radius = {} |twists| must be at most {pmax} (lower twists or twist_modulus, or raise stretch_modulus)",
                twists,
                approx(sin_beta.abs()),
                num(a3),
                num(b),
                num(a),
                num(r0)
            ),
        );
    }
}

/// The initial D¹ turns by φ = p s/r0 + ε sin(s/r0) of (21)-(22); its angle
/// per segment is at most (|p| + |ε|)·2π/points. Tw is summed from angles
/// taken in (-π, π], so a turn of π or more per segment aliases and the
/// initial Lk comes out wrong.
fn aliasing(p: &mut Problems, key: &str, r: &RodSpec) {
    let perturbation = r.perturbation.unwrap_or(f64::NAN);
    if r.points < 8 || !perturbation.is_finite() {
        return;
    }
    let l = r.points as f64;
    let twists = r.twists.unwrap_or(0.0);
    let tw = twists.abs();
    let eps = perturbation.abs();
    if tw + eps < l / 2.0 {
        return;
    }
    let k = |n: &str| format!("{key}.{n}");
    let keys = [k("twists"), k("perturbation"), k("points")];
    let deps: Vec<&str> = keys.iter().map(|s| s.as_str()).collect();
    let turn = (tw + eps) * 2.0 * PI / l;
    let min_points = num((2.0 * (tw + eps)).floor() + 1.0);
    let (lead, fix) = if tw >= l / 2.0 {
        let pmax = (l / 2.0 - eps).ceil() - 1.0;
        (
            format!(
                "{key}.twists = {} with {key}.points = {} and perturbation = {}",
                twists,
                r.points,
                num(perturbation)
            ),
            if pmax >= 0.0 {
                format!("use points ≥ {min_points} or |twists| ≤ {pmax}")
            } else {
                format!("use points ≥ {min_points}")
            },
        )
    } else {
        (
            format!(
                "{key}.perturbation = {} with {key}.points = {} and twists = {}",
                num(perturbation),
                r.points,
                twists
            ),
            format!(
                "use points ≥ {min_points} or |perturbation| < {}",
                approx(l / 2.0 - tw)
            ),
        )
    };
    p.push(
        &deps,
        format!(
            "{lead}: D¹ may turn up to (|twists| + |perturbation|)·2π/points = {} rad per segment, \
             not less than half a turn (π), so the initial Lk would alias; \
             need |twists| + |perturbation| < points/2 = {} ({fix})",
            approx(turn),
            num(l / 2.0)
        ),
    );
}
