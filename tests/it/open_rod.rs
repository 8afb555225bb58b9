//! Open rods and intrinsic strains: the loads of (43)-(52) with free ends
//! and a stress-free shape (κ1, κ2, τ), against their identities, against
//! the energy (9), and the stress-free shapes (helices of both handedness,
//! the straight rod). Measured values are written beside every tolerance.

use glam::{DMat3, DQuat, DVec3};
use ibrod::rod::topology::{self, twist};
use ibrod::rod::{Helix, Material, Rod, Straight, frame_along};
use std::f64::consts::PI;

use crate::common::Rng;

fn material() -> Material {
    Material::isotropic(0.3, 0.2, 54.0, 54.0)
}

fn max_norm(v: &[DVec3]) -> f64 {
    v.iter().map(|a| a.length()).fold(0.0, f64::max)
}

/// A smooth open rod far from equilibrium: a helix with smooth random
/// displacements and rotations (modes cos(mπs), which a free end allows)
/// and random intrinsic strains.
fn smooth_open_rod(l: usize, seed: u64) -> Rod {
    let mut rng = Rng(seed);
    let mut rod = Helix {
        radius: 0.8,
        pitch: 1.3,
        turns: 1.5,
        points: l,
        axis: DVec3::new(0.2, 0.3, 1.0),
        center: DVec3::new(3.0, -1.0, 2.0),
    }
    .build(material());
    let modes: Vec<(f64, DVec3, DVec3)> = (1..=3)
        .map(|m| (m as f64, 0.15 * rng.vec(), 0.3 * rng.vec()))
        .collect();
    for k in 0..l {
        let s = k as f64 / (l - 1) as f64;
        let (mut dx, mut w) = (DVec3::ZERO, DVec3::ZERO);
        for &(m, a, c) in &modes {
            let co = (m * PI * s).cos();
            dx += a * co;
            w += c * co;
        }
        rod.x[k] += dx;
        rod.triad[k] = DMat3::from_quat(DQuat::from_scaled_axis(w)) * rod.triad[k];
    }
    rod.intrinsic = rng.vec();
    rod
}

/// Independent random perturbations at every point, random strains.
fn rough_open_rod(l: usize, seed: u64) -> Rod {
    let mut rng = Rng(seed);
    let mut rod = Straight {
        length: 3.0,
        points: l,
        direction: DVec3::new(1.0, 0.5, -0.2),
        twists: 0.7,
        center: DVec3::new(30.0, -12.0, 7.0),
    }
    .build(material());
    for k in 0..l {
        rod.x[k] += 0.05 * rng.vec();
        rod.triad[k] = DMat3::from_quat(rng.rotation(0.5)) * rod.triad[k];
    }
    rod.intrinsic = 2.0 * rng.vec();
    rod
}

#[test]
fn open_rod_total_force_and_torque_vanish() {
    for seed in 0..20 {
        let l = [2, 3, 17, 100, 333][seed as usize % 5];
        let rod = rough_open_rod(l, seed);
        let loads = rod.loads();
        let fscale = max_norm(&loads.force) * l as f64;
        let tscale =
            (max_norm(&loads.torque) + max_norm(&rod.x) * max_norm(&loads.force)) * l as f64;
        let sf: DVec3 = loads.force.iter().sum();
        let st: DVec3 = rod
            .x
            .iter()
            .zip(&loads.force)
            .zip(&loads.torque)
            .map(|((x, f), n)| x.cross(*f) + *n)
            .sum();
        println!(
            "seed {seed} l={l}: |Σf|/scale={:.2e} |Σ(X×f+n)|/scale={:.2e}",
            sf.length() / fscale,
            st.length() / tscale
        );
        // Measured ≤ 6.2e-17 and ≤ 5.9e-17.
        assert!(sf.length() < 1e-14 * fscale, "seed {seed}");
        assert!(st.length() < 1e-14 * tscale, "seed {seed}");
        // Free ends: nothing beyond the last segment.
        assert_eq!(loads.half_force[l - 1], DVec3::ZERO);
        assert_eq!(loads.half_moment[l - 1], DVec3::ZERO);
    }
}

fn central_difference(mut perturbed: impl FnMut(f64) -> f64, eta: f64) -> f64 {
    (perturbed(eta) - perturbed(-eta)) / (2.0 * eta)
}

/// ∂E/∂X_k = Δs f_k to round-off for open rods with intrinsic strains too
/// (κ0 does not depend on X).
#[test]
fn open_rod_force_is_minus_energy_gradient() {
    for seed in 1..=4 {
        let l = 90;
        let rod = if seed % 2 == 0 {
            rough_open_rod(l, seed)
        } else {
            smooth_open_rod(l, seed)
        };
        let mut rng = Rng(seed + 100);
        let dx: Vec<DVec3> = (0..l).map(|_| rng.vec()).collect();
        let loads = rod.loads();
        let dot = |f: &[DVec3]| -> f64 { f.iter().zip(&dx).map(|(f, d)| f.dot(*d)).sum() };
        let predicted = -rod.ds * dot(&loads.force);
        let scale: f64 = rod.ds
            * loads
                .force
                .iter()
                .zip(&dx)
                .map(|(f, d)| f.length() * d.length())
                .sum::<f64>();
        let fd = central_difference(
            |e| {
                let mut r = rod.clone();
                for (x, d) in r.x.iter_mut().zip(&dx) {
                    *x += e * *d;
                }
                r.elastic_energy()
            },
            1e-6,
        );
        let rel = (fd - predicted).abs() / scale;
        println!("seed {seed}: fd={fd:.6e} pred={predicted:.6e} rel={rel:.2e}");
        // Measured ≤ 3e-10 (finite-difference round-off at η = 1e-6).
        assert!(rel < 1e-8, "seed {seed}: rel {rel:e}");
    }
}

/// Rotating the triads changes E by −Σ n_k·ω_k Δs to second order in Δs
/// for an open rod with intrinsic strains, as for the closed rod.
#[test]
fn open_rod_torque_matches_the_energy_to_second_order() {
    let mut prev: Option<f64> = None;
    for l in [50, 100, 200, 400] {
        let rod = smooth_open_rod(l, 7);
        let loads = rod.loads();
        let omega: Vec<DVec3> = (0..l)
            .map(|k| {
                let s = PI * k as f64 / (l - 1) as f64;
                DVec3::new(s.cos(), (2.0 * s).cos(), 0.5 + 0.3 * s.sin())
            })
            .collect();
        let predicted: f64 = -rod.ds
            * loads
                .torque
                .iter()
                .zip(&omega)
                .map(|(n, w)| n.dot(*w))
                .sum::<f64>();
        let scale: f64 = rod.ds
            * loads
                .torque
                .iter()
                .zip(&omega)
                .map(|(n, w)| n.length() * w.length())
                .sum::<f64>();
        let fd = central_difference(
            |e| {
                let mut r = rod.clone();
                for (d, w) in r.triad.iter_mut().zip(&omega) {
                    *d = DMat3::from_quat(DQuat::from_scaled_axis(e * *w)) * *d;
                }
                r.elastic_energy()
            },
            1e-6,
        );
        let rel = (fd - predicted).abs() / scale;
        println!("l={l}: torque vs energy rel={rel:.3e}");
        if let Some(p) = prev {
            let ratio = p / rel;
            println!("  ratio {ratio:.3}");
            // Measured 4.10, 4.05, 4.02 (l 50→400).
            assert!((3.6..4.4).contains(&ratio), "l={l}: ratio {ratio}");
        }
        prev = Some(rel);
    }
}

/// The default helix (its own discrete strains as intrinsic ones) is
/// stress-free to round-off, both handednesses, any axis.
#[test]
fn default_helix_is_stress_free_to_round_off() {
    for pitch in [1.5, -1.5, 0.2] {
        let h = Helix {
            radius: 0.5,
            pitch,
            turns: 3.0,
            points: 80,
            axis: DVec3::new(1.0, -2.0, 0.5),
            center: DVec3::new(5.0, 5.0, 5.0),
        };
        let rod = h.build(material());
        let loads = rod.loads();
        let scale = material().b3 + material().a1 / (rod.ds * rod.ds);
        let (f, n) = (max_norm(&loads.force), max_norm(&loads.torque));
        println!("pitch {pitch}: max|f|={f:.2e} max|n|={n:.2e} (scale {scale:.1e})");
        // Measured ≤ 1.3e-13 and 3.3e-15 of the scale.
        assert!(f < 1e-11 * scale && n < 1e-11 * scale, "pitch {pitch}");
        // Handedness: τ has the sign of the pitch; κ2 = R c², κ1 = 0.
        assert_eq!(rod.intrinsic.z.signum(), pitch.signum());
        assert!(rod.intrinsic.x.abs() < 1e-12);
        // The discrete strains approach the continuum ones at O(φ²):
        // measured |Δ|/|κ| = 1.0e-3 = φ²/57 at φ = 0.239 (pitch ±1.5).
        let c = h.continuum_strains();
        let phi = h.step_angle();
        let rel = (rod.intrinsic - c).length() / c.length();
        println!(
            "  discrete vs continuum strains: {rel:.2e} (φ² = {:.2e})",
            phi * phi
        );
        assert!(rel < 0.1 * phi * phi, "{:?} {:?}", rod.intrinsic, c);
        // One screw motion apart: equal chords Δs, equal second chords.
        let c2 = rod.x[0].distance(rod.x[2]);
        for k in 0..78 {
            assert!((rod.x[k].distance(rod.x[k + 1]) - rod.ds).abs() < 1e-12);
            assert!((rod.x[k].distance(rod.x[k + 2]) - c2).abs() < 1e-12);
        }
        // Distance from the axis is R: |X_k - X_{k+2}| = 2R sin φ in the plane
        // of the turn, with the axial advance 2pφ.
        let (phi, p) = (h.step_angle(), pitch / (2.0 * PI));
        let want = (2.0 * 0.5 * phi.sin()).hypot(2.0 * p * phi);
        assert!((c2 - want).abs() < 1e-12, "{c2} {want}");
    }
}

/// With the continuum strains κ2 = R/(R² + p²), τ = p/(R² + p²) instead,
/// the internal stresses F, N and the interior load densities vanish at
/// second order in Δs (ratios ≈ 4 per halving); the end densities, which
/// are a point load N/Δs at a free end, at first order (ratio ≈ 2).
#[test]
fn helix_with_continuum_strains_is_stress_free_at_second_order() {
    for pitch in [1.5, -1.5] {
        let mut prev: Option<[f64; 4]> = None;
        for l in [40, 80, 160, 320] {
            let h = Helix {
                radius: 0.5,
                pitch,
                turns: 2.0,
                points: l,
                axis: DVec3::Z,
                center: DVec3::ZERO,
            };
            let mut rod = h.build(material());
            rod.intrinsic = h.continuum_strains();
            let loads = rod.loads();
            let stress =
                max_norm(&loads.half_force[..l - 1]).max(max_norm(&loads.half_moment[..l - 1]));
            let inner = max_norm(&loads.force[1..l - 1]).max(max_norm(&loads.torque[1..l - 1]));
            let ends = [0, l - 1]
                .iter()
                .map(|&k| loads.force[k].length().max(loads.torque[k].length()))
                .fold(0.0, f64::max);
            let now = [stress, inner, ends, 0.0];
            println!(
                "pitch {pitch} l={l}: max|F,N|={stress:.3e} interior={inner:.3e} ends={ends:.3e}"
            );
            if let Some(p) = prev {
                let r = [p[0] / stress, p[1] / inner, p[2] / ends];
                println!(
                    "  ratios stress {:.3} interior {:.3} ends {:.3}",
                    r[0], r[1], r[2]
                );
                // Measured stress and interior 4.11, 4.05, 4.03, ends 2.04,
                // 2.02, 2.01 (l 40→320), both handednesses.
                assert!((3.8..4.2).contains(&r[0]), "stress ratio {}", r[0]);
                assert!((3.8..4.2).contains(&r[1]), "interior ratio {}", r[1]);
                assert!((1.9..2.1).contains(&r[2]), "end ratio {}", r[2]);
            }
            prev = Some(now);
        }
    }
}

/// A straight rod with κ = τ = 0 and no twist carries no load at all; one
/// with uniform twist carries only the end moments a3·2π twists/L.
#[test]
fn straight_rod_loads() {
    let s = Straight {
        length: 4.0,
        points: 41,
        direction: DVec3::new(0.0, 1.0, 1.0),
        twists: 0.0,
        center: DVec3::splat(5.0),
    };
    let rod = s.build(material());
    let loads = rod.loads();
    // Round-off of the positions only (|X| ≈ 9, Δs = 0.1): measured
    // max|f| = 6.8e-12, max|n| = 1.1e-14.
    println!(
        "straight: {:.2e} {:.2e}",
        max_norm(&loads.force),
        max_norm(&loads.torque)
    );
    assert!(max_norm(&loads.force) < 1e-9 && max_norm(&loads.torque) < 1e-9);
    let rod = Straight { twists: 1.5, ..s }.build(material());
    let loads = rod.loads();
    let tau = 2.0 * PI * 1.5 / 4.0;
    let d3 = s.direction.normalize();
    // Interior: uniform twist is an equilibrium; at the ends ±N3/Δs along D³.
    assert!(max_norm(&loads.torque[1..40]) < 1e-9);
    let end = loads.torque[0].dot(d3) * rod.ds;
    let twist_moment = material().a3 * (2.0 * (0.5 * tau * rod.ds).sin() / rod.ds);
    assert!((end - twist_moment).abs() < 1e-12, "{end} {twist_moment}");
    // Tw of the open rod counts the l − 2 joints between segment midpoints.
    assert!(
        (twist(&rod) - 1.5 * 39.0 / 40.0).abs() < 1e-12,
        "{}",
        twist(&rod)
    );
}

/// A file rod without triads gets a frame with D³ along the tangent and no
/// twist of its own.
#[test]
fn frame_along_a_polyline_is_twist_free_and_tangent() {
    let x: Vec<DVec3> = (0..60)
        .map(|k| {
            let t = k as f64 * 0.1;
            DVec3::new(t.cos(), t.sin(), 0.3 * t)
        })
        .collect();
    let triad = frame_along(&x, false);
    for k in 1..59 {
        let t = (x[k + 1] - x[k - 1]).normalize();
        assert!(triad[k].z_axis.dot(t) > 0.999, "k={k}");
        let e = triad[k].transpose() * triad[k] - DMat3::IDENTITY;
        assert!(e.to_cols_array().iter().all(|v| v.abs() < 1e-12));
    }
    let rod = Rod {
        x,
        triad,
        ds: 0.1,
        material: material(),
        closed: false,
        intrinsic: DVec3::ZERO,
    };
    // Parallel transport: the twist is that of transport between point and
    // half-point frames only, measured 2e-4 turns over the rod.
    assert!(twist(&rod).abs() < 1e-2, "Tw = {}", twist(&rod));
}

/// Open-rod distances use the plain index distance; between rods, one cell
/// list over all rods gives the all-pairs minimum exactly.
#[test]
fn open_self_distance_and_distance_across_rods() {
    let mut rng = Rng(5);
    let x: Vec<DVec3> = (0..300).map(|_| 3.0 * rng.vec()).collect();
    for skip in [1, 5, 40] {
        let fast = topology::self_distance(&x, skip, false, None);
        let slow = topology::self_distance_exhaustive(&x, skip, false, None);
        assert_eq!(fast.to_bits(), slow.to_bits(), "skip {skip}");
    }
    // An open rod's two ends are far apart in index even when they touch.
    let u: Vec<DVec3> = (0..100)
        .map(|k| {
            let t = 2.0 * PI * k as f64 / 100.0;
            DVec3::new(t.cos(), t.sin(), 0.0)
        })
        .collect();
    let open = topology::self_distance(&u, 4, false, None);
    let closed = topology::self_distance(&u, 4, true, None);
    assert!(open < closed, "{open} {closed}");
    let rods: Vec<Vec<DVec3>> = (0..5)
        .map(|i| {
            (0..80)
                .map(|_| 2.0 * rng.vec() + DVec3::X * i as f64)
                .collect()
        })
        .collect();
    let refs: Vec<&[DVec3]> = rods.iter().map(|r| r.as_slice()).collect();
    let across = topology::min_distance_across(&refs, None);
    let mut want = f64::INFINITY;
    for i in 0..5 {
        for j in i + 1..5 {
            want = want.min(topology::min_distance_between_exhaustive(
                &rods[i], &rods[j], None,
            ));
        }
    }
    assert_eq!(across.to_bits(), want.to_bits());
}
