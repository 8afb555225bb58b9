//! Tests of the rod module: twisted-ring equilibrium (13)-(20), the discrete
//! loads (40)-(52) against their identities and against the energy (9), the
//! principal root (42), the update (61)-(62), and the topology diagnostics.
//! Every tolerance is a measured value with head room; the measurement is
//! written beside it.

use glam::{DMat3, DQuat, DVec3};
use ibrod::rod::elastic::{half_triad, rotation_sqrt, rotation_sqrt_quat};
use ibrod::rod::topology::{gauss_segment_pair, link, linking_number, min_distance, twist, writhe};
use ibrod::rod::{Material, Rod, TwistedRing};
use std::f64::consts::PI;

use crate::common::Rng;

/// Table 2 of the paper.
fn table2() -> Material {
    Material::isotropic(0.3, 0.2, 54.0, 54.0)
}

fn ring(l: usize, p: i32, eps: f64) -> TwistedRing {
    TwistedRing::paper(2.5, l, p, eps, DVec3::new(1.0, -2.0, 0.5))
}

fn max_norm(v: &[DVec3]) -> f64 {
    v.iter().map(|a| a.length()).fold(0.0, f64::max)
}

fn orthonormality_error(d: &DMat3) -> f64 {
    let e = d.transpose() * *d - DMat3::IDENTITY;
    e.to_cols_array()
        .iter()
        .map(|x| x.abs())
        .fold(0.0, f64::max)
}

/// A smooth non-equilibrium closed rod: the twisted ring with a few random
/// Fourier modes added to X and a smooth random rotation field applied to the
/// triads (so its loads are O(1) and converge as l grows).
fn smooth_random_rod(l: usize, seed: u64) -> Rod {
    let mut rng = Rng(seed);
    let mut rod = ring(l, 3, 0.7).build(table2());
    let modes: Vec<(f64, DVec3, DVec3, DVec3, DVec3)> = (1..=3)
        .map(|m| {
            (
                m as f64,
                0.2 * rng.vec(),
                0.2 * rng.vec(),
                0.3 * rng.vec(),
                0.3 * rng.vec(),
            )
        })
        .collect();
    for k in 0..l {
        let th = 2.0 * PI * k as f64 / l as f64;
        let mut dx = DVec3::ZERO;
        let mut w = DVec3::ZERO;
        for &(m, a, b, c, d) in &modes {
            let (s, co) = (m * th).sin_cos();
            dx += a * co + b * s;
            w += c * co + d * s;
        }
        rod.x[k] += dx;
        rod.triad[k] = DMat3::from_quat(DQuat::from_scaled_axis(w)) * rod.triad[k];
    }
    rod
}

/// A rod with independent random perturbations at every point (not smooth).
fn rough_random_rod(l: usize, seed: u64) -> Rod {
    let mut rng = Rng(seed);
    let mut rod = ring(l, 2, 0.3).build(table2());
    for k in 0..l {
        rod.x[k] += 0.05 * rng.vec();
        rod.triad[k] = DMat3::from_quat(rng.rotation(0.5)) * rod.triad[k];
    }
    rod
}

// ---------------------------------------------------------------- ring

#[test]
fn ring_geometry_matches_13_to_19() {
    let m = table2();
    let r = ring(64, 3, 0.0);
    let beta = r.beta(&m);
    // (19) by hand: -0.2*3/(54*6.25 + 0.2 - 0.3)
    let sb = -0.6 / (54.0 * 6.25 - 0.1);
    assert!((beta.sin() - sb).abs() < 1e-15);
    let rod = r.build(m);
    assert_eq!(rod.points(), 64);
    assert!((rod.ds - 2.0 * PI * 2.5 / 64.0).abs() < 1e-15);
    for (x, d) in rod.x.iter().zip(&rod.triad) {
        let rel = *x - r.center;
        assert!((rel.length() - 2.5 * beta.cos()).abs() < 1e-13);
        assert!(rel.z.abs() < 1e-15);
        assert!(orthonormality_error(d) < 1e-15);
        // Right-handed: D1 × D2 = D3.
        assert!((d.x_axis.cross(d.y_axis) - d.z_axis).length() < 1e-15);
    }
    // No equilibrium when |sin β| >= 1: β is NaN, the caller must reject it.
    let bad = TwistedRing {
        radius: 0.1,
        ..ring(64, 50, 0.0)
    };
    assert!(bad.beta(&m).is_nan());
    assert!(!bad.is_buildable(&m));
    assert!(r.is_buildable(&m));
}

/// The discrete loads at the analytic equilibrium vanish at second order in
/// Δs, and F_{k+1/2} → -b sin β z of (20) at second order.
#[test]
fn equilibrium_loads_are_second_order() {
    let m = table2();
    for p in 0..=4 {
        let fz = -m.b3 * ring(8, p, 0.0).beta(&m).sin() * DVec3::Z; // (20)
        let mut prev: Option<(f64, f64, f64)> = None;
        for l in [50, 100, 200, 400] {
            let rod = ring(l, p, 0.0).build(m);
            let loads = rod.loads();
            let f = max_norm(&loads.force);
            let n = max_norm(&loads.torque);
            let df = loads
                .half_force
                .iter()
                .map(|h| (*h - fz).length())
                .fold(0.0, f64::max);
            println!("p={p} l={l}: max|f|={f:.3e} max|n|={n:.3e} max|F-F20|={df:.3e}");
            if let Some((f0, n0, df0)) = prev {
                for (name, a, b) in [("f", f0, f), ("n", n0, n), ("F", df0, df)] {
                    if a < 1e-10 {
                        // Already at round-off: p = 0 torque, measured
                        // 4e-14 (l = 50) to 7e-13 (l = 400), growing like 1/Δs².
                        assert!(b < 1e-10, "p={p} l={l} {name}: {b:e}");
                    } else {
                        // Measured 3.85 (p = 4, f, l 50→100) to 4.016;
                        // every ratio is within 0.01 of 4 at l 200→400.
                        let ratio = a / b;
                        println!("  ratio {name}: {ratio:.4}");
                        assert!(
                            (3.75..4.25).contains(&ratio),
                            "p={p} l={l} {name}: ratio {ratio}"
                        );
                    }
                }
            }
            prev = Some((f, n, df));
        }
    }
}

// ---------------------------------------------------------------- identities

/// Σ f_k = 0 and Σ (X_k × f_k + n_k) = 0 for arbitrary configurations.
#[test]
fn total_force_and_torque_vanish() {
    for seed in 0..20 {
        let l = [7, 50, 100, 333][seed as usize % 4];
        let mut rod = rough_random_rod(l, seed);
        // Move it far from the origin: the torque identity must not depend on it.
        for x in &mut rod.x {
            *x += DVec3::new(30.0, -12.0, 7.0);
        }
        let loads = rod.loads();
        let fscale = max_norm(&loads.force) * l as f64;
        let xscale = max_norm(&rod.x);
        let tscale = (max_norm(&loads.torque) + xscale * max_norm(&loads.force)) * l as f64;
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
        // Measured ≤ 3e-17 and ≤ 2e-17.
        assert!(sf.length() < 1e-14 * fscale);
        assert!(st.length() < 1e-14 * tscale);
    }
}

/// loads_into keeps its buffers when called again at the same size.
#[test]
fn loads_into_reuses_allocations() {
    let rod = rough_random_rod(200, 3);
    let mut out = rod.loads();
    let ptrs = (
        out.force.as_ptr(),
        out.torque.as_ptr(),
        out.half_force.as_ptr(),
        out.half_moment.as_ptr(),
    );
    let before = out.clone();
    rod.loads_into(&mut out);
    assert_eq!(out, before);
    assert_eq!(
        ptrs,
        (
            out.force.as_ptr(),
            out.torque.as_ptr(),
            out.half_force.as_ptr(),
            out.half_moment.as_ptr()
        )
    );
}

// ---------------------------------------------------------------- energy

fn central_difference(mut perturbed: impl FnMut(f64) -> f64, eta: f64) -> f64 {
    (perturbed(eta) - perturbed(-eta)) / (2.0 * eta)
}

/// ∂E/∂X_k = Δs f_k exactly (E depends on X only through (43)-(45)): the rod
/// applies -f_k Δs = -∂E/∂X_k to the fluid, i.e. the elastic force.
#[test]
fn force_is_minus_energy_gradient() {
    for (seed, rough) in [(1, true), (2, true), (3, false), (4, false)] {
        let l = 120;
        let rod = if rough {
            rough_random_rod(l, seed)
        } else {
            smooth_random_rod(l, seed)
        };
        let mut rng = Rng(seed + 100);
        let dx: Vec<DVec3> = (0..l).map(|_| rng.vec()).collect();
        let loads = rod.loads();
        // Δs Σ f_k·δX_k, with f = -force.
        let predicted: f64 = -rod.ds
            * loads
                .force
                .iter()
                .zip(&dx)
                .map(|(f, d)| f.dot(*d))
                .sum::<f64>();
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
        println!("force gradient seed {seed}: fd={fd:.6e} pred={predicted:.6e} rel={rel:.2e}");
        // Measured ≤ 2e-10 (finite-difference round-off; η = 1e-6).
        assert!(rel < 1e-8, "seed {seed}: rel {rel:e}");
    }
}

/// Rotating triads by small angles η ω_k changes E by -η Σ (-n_k)·ω_k Δs to
/// leading order in Δs: (46)-(48) and (52) are a consistent (not exact)
/// discretisation of the torque, so the mismatch must vanish as Δs → 0.
#[test]
fn torque_is_minus_energy_gradient() {
    let mut prev_all: Option<f64> = None;
    let mut prev_one: Option<f64> = None;
    for l in [50, 100, 200, 400] {
        let rod = smooth_random_rod(l, 7);
        let loads = rod.loads();
        // A smooth rotation field (all triads) and a single-triad rotation.
        let omega: Vec<DVec3> = (0..l)
            .map(|k| {
                let th = 2.0 * PI * k as f64 / l as f64;
                DVec3::new(th.cos(), (2.0 * th).sin(), 0.5 + 0.3 * th.sin())
            })
            .collect();
        let rotate = |fields: &[(usize, DVec3)], e: f64| {
            let mut r = rod.clone();
            for &(k, w) in fields {
                r.triad[k] = DMat3::from_quat(DQuat::from_scaled_axis(e * w)) * r.triad[k];
            }
            r.elastic_energy()
        };
        let all: Vec<(usize, DVec3)> = omega.iter().copied().enumerate().collect();
        let predicted_all: f64 = -rod.ds
            * loads
                .torque
                .iter()
                .zip(&omega)
                .map(|(n, w)| n.dot(*w))
                .sum::<f64>();
        let scale_all: f64 = rod.ds
            * loads
                .torque
                .iter()
                .zip(&omega)
                .map(|(n, w)| n.length() * w.length())
                .sum::<f64>();
        let fd_all = central_difference(|e| rotate(&all, e), 1e-6);
        let rel_all = (fd_all - predicted_all).abs() / scale_all;
        let mut rel_one: f64 = 0.0;
        for k in [0, l / 3, l / 2] {
            let w = DVec3::new(0.3, -0.8, 0.5);
            let pred = -rod.ds * loads.torque[k].dot(w);
            let fd = central_difference(|e| rotate(&[(k, w)], e), 1e-6);
            rel_one = rel_one.max((fd - pred).abs() / (rod.ds * loads.torque[k].length()));
        }
        println!("torque gradient l={l}: field rel={rel_all:.3e} one-triad rel={rel_one:.3e}");
        // Measured: field 1.43e-3, 3.65e-4, 9.17e-5, 2.30e-5 and one triad
        // 2.11e-2, 5.20e-3, 1.30e-3, 3.24e-4 for l = 50..400: second order.
        assert!(
            rel_all < 2e-3 * (50.0 / l as f64).powi(2),
            "l={l}: {rel_all:e}"
        );
        assert!(
            rel_one < 3e-2 * (50.0 / l as f64).powi(2),
            "l={l}: {rel_one:e}"
        );
        if let (Some(pa), Some(po)) = (prev_all, prev_one) {
            // Measured 3.91-3.99 (field), 4.00-4.06 (one triad) per halving.
            let (ra, ro) = (pa / rel_all, po / rel_one);
            println!("  ratios {ra:.3} {ro:.3}");
            assert!((3.7..4.3).contains(&ra), "l={l}: field ratio {ra}");
            assert!((3.7..4.3).contains(&ro), "l={l}: one-triad ratio {ro}");
        }
        prev_one = Some(rel_one);
        prev_all = Some(rel_all);
    }
}

// ---------------------------------------------------------------- (42)

fn rotation_angle(q: DQuat) -> f64 {
    2.0 * q.xyz().length().atan2(q.w.abs())
}

/// 2 atan2(|v|, w) v/|v|; glam's `to_scaled_axis` goes through acos(w) and
/// returns 0 below θ ~ 1e-8, so it cannot check the tiny-angle roots.
fn rotation_vector(q: DQuat) -> DVec3 {
    let v = q.xyz();
    let n = v.length();
    if n == 0.0 {
        DVec3::ZERO
    } else {
        v * (2.0 * n.atan2(q.w) / n)
    }
}

#[test]
fn principal_root_squares_back() {
    let mut rng = Rng(11);
    let mut angles: Vec<f64> = (0..2000).map(|_| PI * 0.5 * (rng.uni() + 1.0)).collect();
    angles.extend([0.0, 1e-12, 1e-9, 1e-6, PI - 1e-6, PI - 1e-9, PI - 1e-12, PI]);
    let mut worst_sq: f64 = 0.0;
    let mut worst_axis: f64 = 0.0;
    for &theta in &angles {
        let axis = rng.rotation(1.0).xyz().normalize_or(DVec3::X);
        let a = DMat3::from_axis_angle(axis, theta);
        let q = rotation_sqrt_quat(&a);
        let r = rotation_sqrt(&a);
        worst_sq = worst_sq.max(
            (r * r - a)
                .to_cols_array()
                .iter()
                .map(|x| x.abs())
                .fold(0.0, f64::max),
        );
        let half = rotation_angle(q);
        // Half the angle, never more than π/2 (round-off allowed at θ = π).
        assert!(half <= PI / 2.0 + 1e-12, "θ={theta}: half {half}");
        assert!((half - theta / 2.0).abs() < 1e-7, "θ={theta}: half {half}");
        // Same axis, scaled: the rotation vector of √A is half that of A.
        // For θ near π the axis sign is free (both roots are principal).
        if theta < 3.0 {
            let err = (rotation_vector(q) - 0.5 * theta * axis).length();
            worst_axis = worst_axis.max(err);
        }
        assert!(orthonormality_error(&r) < 1e-15);
    }
    println!("√A²-A max {worst_sq:.2e}, rotation-vector error max {worst_axis:.2e}");
    // Measured 1.0e-15 and 5.2e-16.
    assert!(worst_sq < 1e-14);
    assert!(worst_axis < 1e-14);
}

#[test]
fn half_triad_is_midway() {
    let mut rng = Rng(5);
    for _ in 0..200 {
        let d0 = DMat3::from_quat(rng.rotation(PI));
        let step = DMat3::from_quat(rng.rotation(3.0));
        let d1 = step * d0;
        let dh = half_triad(&d0, &d1);
        let s = dh * d0.transpose();
        // D_h = √A D_k and D_{k+1} = √A D_h: the same rotation takes k to k+1/2 to k+1.
        let e = (s * dh - d1)
            .to_cols_array()
            .iter()
            .map(|x| x.abs())
            .fold(0.0, f64::max);
        assert!(e < 1e-14, "{e:e}"); // measured ≤ 1.5e-15
        assert!(orthonormality_error(&dh) < 1e-14);
    }
}

// ---------------------------------------------------------------- advance

#[test]
fn advance_constant_rotation_composes() {
    let mut rod = ring(12, 2, 0.4).build(table2());
    let start = rod.clone();
    let w: Vec<DVec3> = (0..12)
        .map(|k| DVec3::new(0.3, -1.1, 0.7) * (k as f64 + 1.0) / 12.0)
        .collect();
    let u: Vec<DVec3> = (0..12)
        .map(|k| DVec3::new(1.0, 2.0, -0.5 * k as f64))
        .collect();
    let (steps, dt) = (10_000, 1e-4);
    for _ in 0..steps {
        rod.advance(&u, &w, dt);
    }
    let t = steps as f64 * dt;
    let mut worst_rot: f64 = 0.0;
    let mut worst_x: f64 = 0.0;
    for k in 0..12 {
        let expect = DMat3::from_quat(DQuat::from_scaled_axis(w[k] * t)) * start.triad[k];
        worst_rot = worst_rot.max(
            (rod.triad[k] - expect)
                .to_cols_array()
                .iter()
                .map(|x| x.abs())
                .fold(0.0, f64::max),
        );
        worst_x = worst_x.max((rod.x[k] - (start.x[k] + t * u[k])).length());
    }
    println!("10^4 steps vs one rotation: {worst_rot:.2e}; positions {worst_x:.2e}");
    // Measured 4.7e-13 and 2.1e-12 (|X| ~ 5: accumulated round-off of 10^4 steps).
    assert!(worst_rot < 5e-12);
    assert!(worst_x < 2e-11);
    // W = 0 is the identity, exactly.
    let before = rod.triad.clone();
    rod.advance(&[DVec3::ZERO; 12], &[DVec3::ZERO; 12], 0.1);
    assert_eq!(rod.triad, before);
    // Tiny |W| is handled without 0/0.
    rod.advance(&[DVec3::ZERO; 12], &[DVec3::splat(1e-200); 12], 1.0);
    assert!(rod.triad.iter().all(|d| d.is_finite()));
}

/// Orthonormality drift of (62) without re-orthonormalisation.
#[test]
fn advance_orthonormality_drift() {
    let mut rng = Rng(99);
    let l = 8;
    let mut rod = ring(l, 1, 0.0).build(table2());
    let u = vec![DVec3::ZERO; l];
    let mut w = vec![DVec3::ZERO; l];
    for _ in 0..100_000 {
        for wk in &mut w {
            *wk = 0.1 * rng.vec(); // |W Δt| ≤ 0.17 rad per step
        }
        rod.advance(&u, &w, 1.0);
    }
    let drift = rod
        .triad
        .iter()
        .map(orthonormality_error)
        .fold(0.0, f64::max);
    println!("orthonormality drift after 1e5 random rotations: {drift:.2e}");
    // Measured 7.4e-14 after 1e5 steps (~ a random walk of 1e-16 per step):
    // re-orthonormalisation is not needed.
    assert!(drift < 1e-12);
}

// ---------------------------------------------------------------- topology

fn closed_curve(l: usize, f: impl Fn(f64) -> DVec3) -> Vec<DVec3> {
    (0..l).map(|k| f(2.0 * PI * k as f64 / l as f64)).collect()
}

/// The exact segment-pair formula against brute-force midpoint quadrature of
/// (1/4π) ∫∫ (r1 - r2)·(dr1 × dr2)/|r1 - r2|³ (this also fixes its sign).
#[test]
fn gauss_pair_matches_quadrature() {
    let mut rng = Rng(21);
    for _ in 0..10 {
        let p1 = rng.vec();
        let p2 = rng.vec();
        let p3 = rng.vec() + DVec3::new(0.0, 0.0, 2.5);
        let p4 = rng.vec() + DVec3::new(0.0, 0.0, 2.5);
        let n = 600;
        let (d1, d2) = ((p2 - p1) / n as f64, (p4 - p3) / n as f64);
        let mut q = 0.0;
        for i in 0..n {
            let r1 = p1 + (i as f64 + 0.5) * d1;
            for j in 0..n {
                let r2 = p3 + (j as f64 + 0.5) * d2;
                let r = r1 - r2;
                q += r.dot(d1.cross(d2)) / r.length().powi(3);
            }
        }
        q /= 4.0 * PI;
        let exact = gauss_segment_pair(p1, p2, p3, p4);
        println!("pair: exact {exact:.10e} quadrature {q:.10e}");
        // Midpoint error O(1/n²): measured ≤ 3.3e-7 relative.
        assert!(
            (exact - q).abs() < 1e-5 * q.abs().max(1e-3),
            "{exact} vs {q}"
        );
    }
}

#[test]
fn hopf_link_links_once() {
    let a = closed_curve(300, |t| DVec3::new(t.cos(), t.sin(), 0.0));
    let b = closed_curve(257, |t| DVec3::new(1.0 + t.cos(), 0.0, t.sin()));
    let lk = linking_number(&a, &b);
    println!("Hopf link: {lk:.15}");
    // b crosses a's disk downwards (-z) at the origin while a turns about +z:
    // Lk = -1 with the right-hand convention. Measured |Lk + 1| < 1e-15.
    assert!((lk + 1.0).abs() < 1e-12, "{lk}");
    let b_rev: Vec<DVec3> = b.iter().rev().copied().collect();
    assert!((linking_number(&a, &b_rev) - 1.0).abs() < 1e-12);
    // Symmetric in its arguments.
    assert!((linking_number(&b, &a) - lk).abs() < 1e-12);
    // Pulled apart: unlinked.
    let far: Vec<DVec3> = b.iter().map(|p| *p + DVec3::new(3.0, 0.0, 0.0)).collect();
    assert!(linking_number(&a, &far).abs() < 1e-12);
}

/// Planar twisted rings: Wr = 0 and Lk = Tw = p, with and without the
/// perturbation (21)-(22) of the triad angle.
#[test]
fn planar_ring_link_is_p() {
    let m = table2();
    let mut worst: f64 = 0.0;
    for p in 0..=7 {
        for eps in [0.0, 1.0, 10.0] {
            for l in [100, 256] {
                let rod = ring(l, p, eps).build(m);
                let wr = writhe(&rod.x);
                let lk = link(&rod);
                assert!(wr.abs() < 1e-13, "planar writhe {wr}"); // exactly 0 here
                worst = worst.max((lk - p as f64).abs());
                assert!((lk - p as f64).abs() < 1e-9, "p={p} ε={eps} l={l}: Lk {lk}");
                assert!((twist(&rod) - lk).abs() < 1e-13);
            }
        }
    }
    println!("planar rings: max |Lk - p| = {worst:.2e}");
    // Measured 7.1e-15 (asserted per ring at 1e-9 above, as the brief asks).
}

/// A non-planar curve mapped onto itself by a reflection (y → -y with t → -t)
/// has Wr = -Wr = 0; the individual pair terms do not vanish.
#[test]
fn writhe_of_mirror_symmetric_curve_vanishes() {
    let x = closed_curve(400, |t| {
        DVec3::new(
            t.cos(),
            t.sin(),
            0.6 * (2.0 * t).cos() + 0.2 * (4.0 * t).cos(),
        )
    });
    let wr = writhe(&x);
    // Not trivially zero: a chiral curve (trefoil knot) has |Wr| well above 0.
    let y = closed_curve(400, |t| {
        DVec3::new(
            t.sin() + 2.0 * (2.0 * t).sin(),
            t.cos() - 2.0 * (2.0 * t).cos(),
            -(3.0 * t).sin(),
        )
    });
    let wr_chiral = writhe(&y);
    println!("symmetric Wr = {wr:.2e}, trefoil Wr = {wr_chiral:.4e}");
    // Measured 2e-17 and -3.354 (l = 400; no trusted reference value for this
    // parametrisation, so only |Wr| = O(1) is asserted).
    assert!(wr.abs() < 1e-13);
    assert!(wr_chiral.abs() > 1.0);
}

/// Călugăreanu–White on random smooth closed rods with a random smooth
/// framing: Tw + Wr equals the Gauss linking number of X with X + η u,
/// computed independently from the exact two-polygon formula.
#[test]
fn twist_plus_writhe_is_ribbon_linking_number() {
    let mut worst_int: f64 = 0.0;
    let mut worst_match: f64 = 0.0;
    for seed in 0..8u64 {
        let mut rng = Rng(1000 + seed);
        let l = 600;
        let q = (seed as i32 % 5) - 2; // extra full turns of the frame
        let pos_modes: Vec<(f64, DVec3, DVec3)> = (2..=4)
            .map(|m| (m as f64, 0.45 * rng.vec(), 0.45 * rng.vec()))
            .collect();
        let ang_modes: Vec<(f64, f64, f64)> =
            (1..=3).map(|m| (m as f64, rng.uni(), rng.uni())).collect();
        let x = closed_curve(l, |t| {
            let mut p = 2.5 * DVec3::new(t.cos(), t.sin(), 0.0);
            for &(m, a, b) in &pos_modes {
                p += a * (m * t).cos() + b * (m * t).sin();
            }
            p
        });
        // Frame: D3 the vertex tangent, D1 a closed parallel-transport frame
        // (holonomy α spread evenly along the rod), turned about D3 by
        // q t + a smooth random angle.
        let d3: Vec<DVec3> = (0..l)
            .map(|k| (x[(k + 1) % l] - x[(k + l - 1) % l]).normalize())
            .collect();
        let transport = |t0: DVec3, t1: DVec3, v: DVec3| {
            let axis = t0.cross(t1);
            if axis.length() < 1e-300 {
                v
            } else {
                DQuat::from_axis_angle(axis.normalize(), t0.angle_between(t1)) * v
            }
        };
        let mut bishop = vec![d3[0].any_orthonormal_vector()];
        for k in 1..l {
            bishop.push(transport(d3[k - 1], d3[k], bishop[k - 1]).normalize());
        }
        let back = transport(d3[l - 1], d3[0], bishop[l - 1]);
        let alpha = bishop[0].cross(back).dot(d3[0]).atan2(bishop[0].dot(back));
        let triad: Vec<DMat3> = (0..l)
            .map(|k| {
                let t = 2.0 * PI * k as f64 / l as f64;
                let mut psi = q as f64 * t - alpha * k as f64 / l as f64;
                for &(m, a, b) in &ang_modes {
                    psi += a * (m * t).cos() + b * (m * t).sin();
                }
                let d1 = DQuat::from_axis_angle(d3[k], psi) * bishop[k];
                DMat3::from_cols(d1, d3[k].cross(d1), d3[k])
            })
            .collect();
        let rod = Rod {
            x: x.clone(),
            triad,
            ds: 2.0 * PI * 2.5 / l as f64,
            material: table2(),
            closed: true,
            intrinsic: DVec3::ZERO,
        };
        let tw = twist(&rod);
        let wr = writhe(&rod.x);
        let eta = 1e-3;
        let ribbon: Vec<DVec3> = (0..l).map(|k| x[k] + eta * rod.triad[k].x_axis).collect();
        let lk_ribbon = linking_number(&x, &ribbon);
        let md = min_distance(&x, 10, None);
        println!(
            "seed {seed}: q={q} Tw={tw:.6} Wr={wr:.6} Tw+Wr={:.12} Lk(X, X+ηu)={lk_ribbon:.12} min dist {md:.3}",
            tw + wr
        );
        worst_int = worst_int.max((tw + wr - (tw + wr).round()).abs());
        worst_match = worst_match.max((tw + wr - lk_ribbon).abs());
        assert!(wr.abs() > 1e-3, "seed {seed}: want a non-planar curve");
        // Measured: Tw + Wr within 1.8e-15 of an integer (-2..1 over the
        // seeds, Wr from -1.38 to 1.08), equal to the ribbon's linking
        // number within 2.2e-15.
        assert!((tw + wr - lk_ribbon).abs() < 1e-12, "seed {seed}");
        assert!((lk_ribbon - lk_ribbon.round()).abs() < 1e-12);
    }
    println!("Tw+Wr: worst distance to integer {worst_int:.2e}, to ribbon Lk {worst_match:.2e}");
}

#[test]
fn min_distance_finds_closest_pair() {
    let l = 100;
    let r = 5.0;
    let mut x = closed_curve(l, |t| r * DVec3::new(t.cos(), t.sin(), 0.0));
    // Neighbours on a regular polygon: skip excludes index distances ≤ skip.
    let chord = |d: usize| 2.0 * r * (PI * d as f64 / l as f64).sin();
    assert!((min_distance(&x, 0, None) - chord(1)).abs() < 1e-13);
    assert!((min_distance(&x, 1, None) - chord(2)).abs() < 1e-13);
    assert!((min_distance(&x, 7, None) - chord(8)).abs() < 1e-13);
    // Only antipodes have cyclic distance 50; none exceeds 50.
    assert!((min_distance(&x, 49, None) - 2.0 * r).abs() < 1e-13);
    assert_eq!(min_distance(&x, 50, None), f64::INFINITY);
    // Pinch: points 25 and 75 (cyclic distance 50) pulled 0.3 apart above the centre.
    x[25] = DVec3::new(0.0, 0.2, 1.0);
    x[75] = DVec3::new(0.0, -0.1, 1.0);
    assert!((min_distance(&x, 3, None) - 0.3).abs() < 1e-15);
    assert!((min_distance(&x, 49, None) - 0.3).abs() < 1e-15);
    // The wrap-around pair (0, l-1) is a neighbour pair, not a far one.
    let mut y = closed_curve(l, |t| r * DVec3::new(t.cos(), t.sin(), 0.0));
    y[l - 1] = y[0] + DVec3::new(0.0, 0.0, 0.01);
    assert!((min_distance(&y, 0, None) - 0.01).abs() < 1e-14);
    // Next: y[l-1] (≈ y[0]) to y[1], cyclic distance 2.
    let expect = (y[1] - y[l - 1]).length();
    assert!((min_distance(&y, 1, None) - expect).abs() < 1e-15);
    assert!((expect - chord(1)).abs() < 1e-3);
}

/// Parallel diagnostics are bitwise reproducible (docs/numerics.md §13).
#[test]
fn topology_is_deterministic() {
    let rod = smooth_random_rod(700, 42);
    let w0 = writhe(&rod.x);
    let l0 = link(&rod);
    let m0 = min_distance(&rod.x, 5, None);
    for _ in 0..5 {
        assert_eq!(writhe(&rod.x).to_bits(), w0.to_bits());
        assert_eq!(link(&rod).to_bits(), l0.to_bits());
        assert_eq!(min_distance(&rod.x, 5, None).to_bits(), m0.to_bits());
    }
}

/// A known value that symmetry does not give: every simple closed curve on a
/// sphere has zero writhe. (Its Frenet frame exists everywhere since κ ≥ 1/R;
/// the total torsion of a closed spherical curve vanishes, so Wr equals the
/// integer Frenet self-linking number, and Wr is continuous along an isotopy
/// on the sphere to a great circle, where it is 0.) The polygon's vertices
/// lie on the sphere but its edges do not, so Wr → 0 at second order in Δs.
#[test]
fn writhe_of_a_spherical_curve_vanishes_at_second_order() {
    // Azimuth t is monotone, so the curve is simple; no mirror symmetry.
    let curve = |l: usize| {
        closed_curve(l, |t| {
            let z = 0.9 * (3.0 * t).sin() + 0.5 * (2.0 * t + 0.7).cos() - 0.3 * (5.0 * t).sin();
            DVec3::new(t.cos(), t.sin(), z).normalize() * 2.0
        })
    };
    let wr: Vec<f64> = [100, 200, 400, 800]
        .iter()
        .map(|&l| writhe(&curve(l)))
        .collect();
    println!("spherical curve Wr at l = 100..800: {wr:?}");
    // Measured (l = 800): |Wr| ≈ 4e-6, ratios ≈ 4 per halving.
    assert!(wr[3].abs() < 1e-4, "Wr = {}", wr[3]);
    for k in 0..3 {
        let ratio = wr[k] / wr[k + 1];
        assert!(
            (3.5..4.5).contains(&ratio),
            "ratio {ratio} at step {k}: {wr:?}"
        );
    }
    // Off the sphere the same curve has a writhe clearly above the residual,
    // so the test can tell a spherical curve from another.
    let tilted: Vec<DVec3> = curve(400)
        .iter()
        .map(|p| DVec3::new(p.x, p.y, 3.0 * p.z))
        .collect();
    // Measured 1.5e-3 at l = 400, 70× the spherical residual at the same l.
    let wr_off = writhe(&tilted);
    assert!(
        wr_off.abs() > 30.0 * wr[2].abs(),
        "off the sphere Wr = {wr_off}, on it {}",
        wr[2]
    );
}

/// A figure-eight whose two strands cross the z axis at heights ±d, framed
/// by the normal nearest to z. Moving d from + to − passes one strand
/// through the other; keeping d > 0 is only a near contact.
fn figure_eight(d: f64, l: usize) -> Rod {
    let x = closed_curve(l, |t| {
        DVec3::new(
            (2.0 * t).sin() * 2.0,
            t.sin() * 2.0,
            d * t.cos() + 0.3 * (3.0 * t).sin(),
        )
    });
    let triad = (0..l)
        .map(|k| {
            let t3 = (x[(k + 1) % l] - x[(k + l - 1) % l]).normalize();
            let d1 = (DVec3::Z - DVec3::Z.dot(t3) * t3).normalize();
            DMat3::from_cols(d1, t3.cross(d1), t3)
        })
        .collect();
    Rod {
        x,
        triad,
        ds: 4.0 * std::f64::consts::PI / l as f64,
        material: table2(),
        closed: true,
        intrinsic: DVec3::ZERO,
    }
}

#[test]
fn crossing_detector_fires_on_a_crossing_and_not_on_a_near_contact() {
    use ibrod::rod::topology::crossing;
    let l = 400;
    let above = link(&figure_eight(0.2, l));
    let below = link(&figure_eight(-0.2, l));
    let near = link(&figure_eight(0.002, l));
    println!("Lk above {above:.6}, near contact {near:.6}, below {below:.6}");
    // Lk is an integer on each side (measured within 1e-9).
    for v in [above, below, near] {
        assert!((v - v.round()).abs() < 1e-6, "Lk = {v}");
    }
    let jump = crossing(above, below).expect("passing through must be detected");
    assert_eq!(jump.abs(), 2, "one crossing changes Lk by ±2");
    assert_eq!(
        crossing(above, near),
        None,
        "a near contact that does not cross must stay silent"
    );
    assert_eq!(
        crossing(3.0000001, 2.9999998),
        None,
        "round-off is not a crossing"
    );
    assert_eq!(crossing(f64::NAN, 3.0), None);
}

// ------------------------------------------ cell-list distances, parallel writhe

/// The definition of `min_distance`, written out here as the reference the
/// cell list must match bit for bit.
fn min_distance_by_definition(x: &[DVec3], skip: usize) -> f64 {
    let l = x.len();
    let mut m = f64::INFINITY;
    for i in 0..l {
        for j in i + 1..l {
            if (j - i).min(l - (j - i)) > skip {
                m = m.min(x[i].distance_squared(x[j]));
            }
        }
    }
    m.sqrt()
}

fn between_by_definition(a: &[DVec3], b: &[DVec3]) -> f64 {
    let mut m = f64::INFINITY;
    for p in a {
        for q in b {
            m = m.min(p.distance_squared(*q));
        }
    }
    m.sqrt()
}

/// Point sets the cell list could get wrong: smooth and rough rods, a rod
/// pinched into contact, a random walk, a uniform cloud, a tight cluster
/// far from the origin, duplicated points.
fn awkward_point_sets() -> Vec<(String, Vec<DVec3>)> {
    let mut rng = Rng(0xD157);
    let mut sets = Vec::new();
    for (l, seed) in [(64, 1), (257, 2), (1500, 3)] {
        sets.push((format!("smooth {l}"), smooth_random_rod(l, seed).x));
        sets.push((format!("rough {l}"), rough_random_rod(l, seed).x));
    }
    let mut pinched = ring(400, 3, 0.0).build(table2()).x;
    let c = pinched[300];
    pinched[100] = c + DVec3::new(1e-9, 0.0, 0.0);
    sets.push(("pinched".into(), pinched));
    let mut walk = vec![DVec3::ZERO];
    for _ in 1..3000 {
        let step = 0.1 * rng.vec();
        walk.push(*walk.last().unwrap() + step);
    }
    sets.push(("random walk".into(), walk));
    sets.push(("cloud".into(), (0..800).map(|_| 3.0 * rng.vec()).collect()));
    let far = DVec3::new(1e6, -3e5, 7e5);
    sets.push((
        "far cluster".into(),
        (0..500).map(|_| far + 1e-4 * rng.vec()).collect(),
    ));
    let mut dup: Vec<DVec3> = (0..300).map(|_| rng.vec()).collect();
    dup[250] = dup[10];
    sets.push(("duplicate".into(), dup));
    sets
}

#[test]
fn min_distance_cell_list_equals_the_definition_bitwise() {
    for (name, x) in awkward_point_sets() {
        let l = x.len();
        for skip in [0, 1, 3, 8, 40, l / 2 - 1, l / 2] {
            let want = min_distance_by_definition(&x, skip);
            let got = min_distance(&x, skip, None);
            assert_eq!(
                got.to_bits(),
                want.to_bits(),
                "{name}, l = {l}, skip = {skip}: {got:e} vs {want:e}"
            );
            assert_eq!(
                ibrod::rod::topology::min_distance_exhaustive(&x, skip, None).to_bits(),
                want.to_bits()
            );
        }
    }
}

#[test]
fn min_distance_skips_non_finite_points_like_the_definition() {
    let mut x = smooth_random_rod(300, 9).x;
    x[17] = DVec3::new(f64::NAN, 0.0, 0.0);
    x[200] = DVec3::new(0.0, f64::INFINITY, 0.0);
    x[201] = DVec3::new(1e300, -1e300, 0.0);
    for skip in [0, 5, 149] {
        let want = min_distance_by_definition(&x, skip);
        assert_eq!(
            min_distance(&x, skip, None).to_bits(),
            want.to_bits(),
            "skip {skip}"
        );
        assert!(want.is_finite());
    }
}

#[test]
fn min_distance_between_equals_the_definition_bitwise() {
    use ibrod::rod::topology::min_distance_between;
    let a = smooth_random_rod(700, 21).x;
    let mut rng = Rng(77);
    let mut cases: Vec<(&str, Vec<DVec3>)> = vec![
        // Interpenetrating (same ring, other perturbation) and just apart.
        ("overlapping", smooth_random_rod(650, 22).x),
        (
            "shifted 0.05",
            a.iter().map(|p| *p + DVec3::new(0.0, 0.0, 0.05)).collect(),
        ),
        // 10⁴ spacings away: the search grows through several passes.
        (
            "far",
            a.iter()
                .map(|p| *p + DVec3::new(150.0, -80.0, 40.0))
                .collect(),
        ),
        ("cloud", (0..900).map(|_| 4.0 * rng.vec()).collect()),
        ("one point", vec![DVec3::new(0.3, 0.1, -0.2)]),
    ];
    let mut touching = smooth_random_rod(500, 23).x;
    touching[123] = a[456];
    cases.push(("touching", touching));
    for (name, b) in &cases {
        let want = between_by_definition(&a, b);
        let got = min_distance_between(&a, b, None);
        assert_eq!(got.to_bits(), want.to_bits(), "{name}: {got:e} vs {want:e}");
        // Symmetric: the same set of squared distances.
        assert_eq!(
            min_distance_between(b, &a, None).to_bits(),
            want.to_bits(),
            "{name}"
        );
    }
    assert_eq!(min_distance_between(&a, &cases[5].1, None), 0.0);
    assert_eq!(min_distance_between(&a, &[], None), f64::INFINITY);
    // A copy translated by 0.05 along z: each point's own image is 0.05 away
    // (to round-off), a neighbour's image where the rod climbs is closer.
    let d = min_distance_between(&a, &cases[1].1, None);
    assert!(d > 0.0 && d <= 0.05 + 1e-15, "{d}");
    // Far: the rods are at least |offset| - 2·(ring size ≈ 3.8) apart.
    let d = min_distance_between(&a, &cases[2].1, None);
    assert!(d > 170.0 - 8.0 && d < 180.0, "{d}");
}

/// The writhe sums exactly the terms `gauss_segment_pair` gives, in the
/// same order (rows in i, each row in j): its shared-vector shortcut changes
/// no bit.
#[test]
fn writhe_equals_the_ordered_gauss_sum_bitwise() {
    for (l, seed) in [(4, 1), (5, 2), (64, 3), (501, 4)] {
        let x = rough_random_rod(l, seed).x;
        let rows: Vec<f64> = (0..l)
            .map(|i| {
                let jmax = if i == 0 { l - 1 } else { l };
                (i + 2..jmax)
                    .map(|j| gauss_segment_pair(x[i], x[(i + 1) % l], x[j], x[(j + 1) % l]))
                    .sum::<f64>()
            })
            .collect();
        let want = 2.0 * rows.iter().sum::<f64>();
        assert_eq!(writhe(&x).to_bits(), want.to_bits(), "l = {l}");
    }
}

/// Bitwise the same on 1, 2, 3 and 8 threads (the reductions are exact
/// minima or sums in a fixed order).
#[test]
fn topology_does_not_depend_on_the_thread_count() {
    use ibrod::rod::topology::min_distance_between;
    let rod = smooth_random_rod(900, 5);
    let other = rough_random_rod(400, 6).x;
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                [
                    writhe(&rod.x),
                    link(&rod),
                    min_distance(&rod.x, 8, None),
                    min_distance_between(&rod.x, &other, None),
                ]
                .map(f64::to_bits)
            })
    };
    let one = run(1);
    for threads in [2, 3, 8] {
        assert_eq!(run(threads), one, "{threads} threads");
    }
}

/// `perturbation_phase` moves where ε sin(s/r0 − θ₀) peaks. Turned by a
/// whole number of segments, the ring is the paper's ring renumbered (with
/// D¹ turned uniformly about D³, which a rod with a1 = a2 cannot feel), so
/// its elastic energy is the same (measured equal to 1e-15 relative, and
/// to 1e-15 for half a segment too: the energy of a smooth mode sampled at
/// 100 points is that accurate). The triads themselves move.
#[test]
fn perturbation_phase_turns_the_perturbation_along_the_ring() {
    let m = Material::isotropic(0.3, 0.3, 54.0, 54.0);
    let l = 100;
    let base = TwistedRing {
        perturbation: 0.4,
        ..ring(l, 2, 0.0)
    };
    let seg = 2.0 * std::f64::consts::PI / l as f64;
    let energy = |phase: f64| {
        TwistedRing {
            perturbation_phase: phase,
            ..base
        }
        .build(m)
        .elastic_energy()
    };
    let e0 = energy(0.0);
    let whole = energy(7.0 * seg);
    eprintln!("energy: phase 0 {e0:e}, 7 segments {whole:e}");
    assert!((whole - e0).abs() < 1e-12 * e0, "{e0} {whole}");
    let d1 = |phase: f64| {
        TwistedRing {
            perturbation_phase: phase,
            ..base
        }
        .build(m)
        .triad[0]
            .x_axis
    };
    // At s = 0 the phase-0 perturbation vanishes; with θ₀ = 1 it is ε sin(−1).
    let turned = d1(0.0).angle_between(d1(1.0));
    assert!((turned - 0.4 * 1f64.sin()).abs() < 1e-9, "{turned}");
    // The perturbation is really there: the unperturbed ring has less energy.
    let flat = ring(l, 2, 0.0).build(m).elastic_energy();
    assert!(e0 > flat * (1.0 + 1e-6), "{e0} {flat}");
}

/// `perturbation_mode` k puts k waves of ε sin(k s/r0 − θ₀) on the triads;
/// `bend_perturbation` A lifts the centreline by A sin(k_b s/r0) and turns
/// the triads with it, so D³ keeps its angle to the centreline.
#[test]
fn the_twist_wave_takes_a_wavenumber_and_the_lift_bends_the_centreline() {
    let m = Material::isotropic(0.3, 0.3, 54.0, 54.0);
    let l = 120;
    let base = TwistedRing {
        perturbation: 0.3,
        ..ring(l, 3, 0.0)
    };
    let flat = TwistedRing {
        perturbation: 0.0,
        ..base
    }
    .build(m);
    // k = 2: the twist angle against the unperturbed triad is ε sin(2θ).
    let two = TwistedRing {
        perturbation_mode: 2,
        ..base
    }
    .build(m);
    for k in [7, 15, 40, 101] {
        let th = 2.0 * std::f64::consts::PI * k as f64 / l as f64;
        let got = flat.triad[k].x_axis.angle_between(two.triad[k].x_axis);
        let want = (0.3 * (2.0 * th).sin()).abs();
        assert!((got - want).abs() < 1e-9, "point {k}: {got} against {want}");
    }
    // The lift: z = A sin(2θ), the triads orthonormal and turned with the tangent.
    let a = 0.05;
    let lifted = TwistedRing {
        bend_perturbation: a,
        ..base
    }
    .build(m);
    let c = base.center;
    for k in 0..l {
        let th = 2.0 * std::f64::consts::PI * k as f64 / l as f64;
        let z = lifted.x[k].z - c.z;
        assert!(
            (z - a * (2.0 * th).sin()).abs() < 1e-12,
            "point {k}: z = {z}"
        );
        let t = lifted.triad[k];
        assert!((t.determinant() - 1.0).abs() < 1e-12);
        assert!((t.transpose() * t - glam::DMat3::IDENTITY).abs_diff_eq(glam::DMat3::ZERO, 1e-12));
        // D³ against the centreline's direction there (central difference):
        // the same angle as on the flat ring, to the difference's O(Δs²).
        let tangent = |r: &ibrod::rod::Rod| (r.x[(k + 1) % l] - r.x[(k + l - 1) % l]).normalize();
        let tilt = t.z_axis.angle_between(tangent(&lifted));
        let flat_tilt = flat.triad[k].z_axis.angle_between(tangent(&flat));
        assert!(
            (tilt - flat_tilt).abs() < 1e-4,
            "point {k}: {tilt} against {flat_tilt}"
        );
    }
    // A lift of k_b = 2 bends the ring: it stores elastic energy the flat ring does not.
    assert!(lifted.elastic_energy() > 1.001 * flat.elastic_energy());
}
