//! Cheap (16³) checks behind the driven-rod rows of VALIDATION.md: a stiff
//! rod settles faster end-on than broadside, by the ratio its rigid
//! mobility predicts; the box's mean velocity stays at round-off; the U of
//! a settling flexible rod deepens with the elasto-gravitation number.

use glam::DVec3;
use ibrod::fluid::Backend;
use ibrod_validation::budget::Driven as Budget;
use ibrod_validation::{driven, flexible_u, whirling};

/// End time of the 16³ settling runs, s (2500 steps; the box's slowest
/// mode relaxes in ρB²/(4π²μ) = 1.6 s).
const T_SETTLE: f64 = 5.0;
/// End-on / broadside speed of those runs, measured.
const RATIO_RUN: f64 = 1.847;
/// ζ⊥/ζ∥ of the rigid δ rod at 16³ (c = h = 0.5 cm, box 8 cm), measured.
const RATIO_RIGID: f64 = 1.6577;
/// End time of the 16³ flexible runs, s.
const T_FLEX: f64 = 20.0;
/// Least deflection ratio soft (A = 0.4, B = 16) / stiff (A = 6.4, B = 1)
/// at t = T_FLEX; measured 2.562 (deflections/L 0.02243 and 0.00876).
const FLEX_MIN: f64 = 2.0;
/// |run/model − 1| allowed for the B = 1/4 run at 16³: measured −5.3%
/// (Δs = c/4 here, so more load patterns the grid cannot see ride on the
/// rigid loads; at 32³, Δs = c/2, the runs meet the model within 1%).
const FLEX_MODEL: f64 = 0.08;
/// |U∞(2L box)/U∞(4L box) − 1| after Hasimoto's correction, L = 2 cm:
/// measured 5.3% broadside and 6.6% end-on, against 45% and 24% raw (the
/// next term, ∝ (L/B)², is a quarter of that at 4L).
const HASIMOTO_2L: f64 = 0.08;

fn budget16() -> Budget {
    Budget {
        cells: Some(16),
        ..Budget::smoke()
    }
}

#[test]
fn end_on_settles_faster_than_broadside() {
    let b = budget16();
    let end = T_SETTLE;
    let broad = driven::settle(
        &driven::scene("sediment-broadside", &b).unwrap(),
        end,
        &Backend::cpu(),
    )
    .unwrap();
    let endon = driven::settle(
        &driven::scene("sediment-endon", &b).unwrap(),
        end,
        &Backend::cpu(),
    )
    .unwrap();
    assert!(
        broad.speed > 0.0 && endon.speed > 0.0,
        "{broad:?} {endon:?}"
    );
    let ratio = endon.speed / broad.speed;
    eprintln!("settle16: {broad:?} {endon:?} ratio {ratio}");
    // Measured at 16³, t = T_SETTLE: 1.847 (speeds 0.01268 and 0.006866 cm/s;
    // the rigid mobility of the same rod with its torques gives 1.881, with
    // forces alone 1.658, see rigid_mobility_ratio_at_16).
    assert!(
        (ratio - RATIO_RUN).abs() < 0.05,
        "end-on / broadside = {ratio}, measured {RATIO_RUN}"
    );
    // The driven scene holds mode 0 at zero: measured 1.2e-19 and 2.4e-20 cm/s.
    assert!(broad.box_mean < 1e-12 && endon.box_mean < 1e-12);
}

#[test]
fn rigid_mobility_ratio_at_16() {
    let (h, points, ds) = (0.5, 33, 0.125);
    let (zp_torque, zp) = driven::rigid_drag(16, h, points, ds, DVec3::Z, 1.0).unwrap();
    let (zl_torque, zl) = driven::rigid_drag(16, h, points, ds, DVec3::X, 1.0).unwrap();
    // With the torques of a rod whose triads do not turn (the generalized IB
    // rod's rigid motion) the ratio is the runs' (RATIO_RUN); along the axis
    // no torque couples.
    let with_torque = zp_torque / zl_torque;
    eprintln!("rigid16 with torques: {zp_torque} {zl_torque} {with_torque}");
    assert!((zl_torque / zl - 1.0).abs() < 1e-12, "{zl_torque} {zl}");
    // Measured 1.8810 against the runs' 1.847.
    assert!(
        (with_torque - RATIO_RUN).abs() < 0.03 * RATIO_RUN,
        "with torques ζ⊥/ζ∥ = {with_torque}"
    );
    // Measured: ζ⊥/ζ∥ = 12.4206/7.4927 = 1.6577 at 16³ (h = c = 0.5 cm, box 8 cm) from forces alone.
    let r = zp / zl;
    eprintln!("rigid16: {zp} {zl} {r}");
    assert!((r - RATIO_RIGID).abs() < 0.01, "ζ⊥/ζ∥ = {r}");
}

/// Hasimoto's correction takes the settling speed in a box of 2L and of
/// 4L to the same unbounded speed (the sedimentation row uses it at 4L).
#[test]
fn hasimoto_correction_agrees_across_boxes() {
    use ibrod_validation::open_rods::unbounded_speed;
    let (h, ds, points, f) = (0.25, 0.125, 17, 0.1);
    let weight = f * (points - 1) as f64 * ds;
    let loaded = points as f64 * ds;
    let mut speeds = Vec::new();
    for cells in [16, 32] {
        for e in [DVec3::Z, DVec3::X] {
            let (z, _) = driven::rigid_drag(cells, h, points, ds, e, 1.0).unwrap();
            let raw = weight / (z * loaded);
            speeds.push((raw, unbounded_speed(raw, weight, 1.0, cells as f64 * h)));
        }
    }
    eprintln!("hasimoto: {speeds:?}");
    for k in 0..2 {
        let (small, large) = (speeds[k], speeds[k + 2]);
        // The raw speeds differ by tens of percent; corrected, by little.
        assert!(large.0 / small.0 > 1.1, "{small:?} {large:?}");
        assert!(
            (large.1 / small.1 - 1.0).abs() < HASIMOTO_2L,
            "{small:?} {large:?}"
        );
    }
}

#[test]
fn flexible_u_deepens_with_b() {
    let b = budget16();
    let soft = driven::flexible(&b, 0.4, T_FLEX, &Backend::cpu()).unwrap();
    let stiff = driven::flexible(&b, 6.4, T_FLEX, &Backend::cpu()).unwrap();
    // Ends above the middle: a U, not an arch.
    assert!(stiff.deflection > 0.0, "{stiff:?}");
    let r = soft.deflection / stiff.deflection;
    eprintln!("flex16: {soft:?} {stiff:?} {r}");
    assert!(r > FLEX_MIN, "deflection ratio soft/stiff = {r}");
    // A stiffer run (B = 1/4, steady by t = T_FLEX) against the model's
    // weakly flexible U on the same grid, the rod's axis on grid nodes as
    // the run starts.
    let stiffest = driven::flexible(&b, 25.6, T_FLEX, &Backend::cpu()).unwrap();
    let sc = driven::scene("sediment-flexible", &b).unwrap();
    let mut rod = sc.build_rod(0).rod;
    rod.material.a1 = 25.6;
    rod.material.a2 = 25.6;
    let rigid =
        driven::rigid_loads(16, 0.5, rod.points(), rod.ds, DVec3::NEG_Z, 1.0, [0.0, 0.0]).unwrap();
    let (coef, u) = flexible_u::u_coefficient(&rod, 0.1, &rigid).unwrap();
    let run = stiffest.deflection / stiffest.b_number;
    eprintln!("flex16 model: {coef:.4e} (U {u:.5}) run {stiffest:?} {run:.4e}");
    assert!(
        (run / coef - 1.0).abs() < FLEX_MODEL,
        "run {run} model {coef}"
    );
    assert!(
        (stiffest.speed / u - 1.0).abs() < 0.02,
        "{} {u}",
        stiffest.speed
    );
}

/// The Jacobian of the straight rod's loads: symmetric, with the rigid
/// translation and turn in the plane as its null space.
#[test]
fn the_u_models_jacobian_has_the_rigid_modes_as_null_space() {
    let sc = driven::scene("sediment-flexible", &budget16()).unwrap();
    let rod = sc.build_rod(0).rod;
    let j = flexible_u::plane_jacobian(&rod);
    let l = rod.points();
    let x0 = rod.x[0].x;
    // Translation along z: every height +1, no turn. Turn about y by θ: the
    // heights −θ(x − x₀), every triad turned by θ.
    let shift: Vec<f64> = (0..2 * l).map(|i| f64::from(u8::from(i < l))).collect();
    let turn: Vec<f64> = (0..2 * l)
        .map(|i| if i < l { -(rod.x[i].x - x0) } else { 1.0 })
        .collect();
    let scale = j.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    for v in [shift, turn] {
        let r = j
            .iter()
            .map(|row| row.iter().zip(&v).map(|(a, b)| a * b).sum::<f64>().abs())
            .fold(0.0, f64::max);
        assert!(r < 1e-6 * scale, "|J v| = {r:e} against {scale:e}");
    }
}

/// Growth runs at 16³ (c = h = 0.5 cm: ζ_r ≈ 10.5 dyne·s, so ω ζ_r L²/A =
/// 16.8 ω with the study's A = 10), to T_GROWTH s, with Δt = 4 ms (the
/// explicit bounds at c = 0.5 cm allow it).
const T_GROWTH: f64 = 40.0;

fn growth16(rate: f64) -> whirling::Growth {
    let mut base = driven::whirl_scene(&Budget::full(), rate).unwrap();
    base.time.dt = 0.004;
    let sc = whirling::growth_scene(&base, 16, whirling::GROWTH_SEED, rate).unwrap();
    whirling::growth_run(&sc, T_GROWTH, whirling::EVERY, &Backend::cpu()).unwrap()
}

/// The method of the whirling row: σ < 0 below the 16³ crossing (between
/// 0.2 and 0.4 rad/s in the study: σ = −0.013 and +0.014 s⁻¹) and σ > 0
/// above it, with the runs linear throughout.
#[test]
fn growth_rate_changes_sign_across_the_16_cubed_threshold() {
    let slow = growth16(0.15);
    let fast = growth16(0.5);
    let (ms, mf) = (
        slow.free_mode(whirling::FIT_FROM)
            .expect("a fit below onset"),
        fast.free_mode(whirling::FIT_FROM)
            .expect("a fit above onset"),
    );
    eprintln!("growth16: {ms:?} {mf:?}");
    assert!(
        ms.sigma < -0.005 && ms.halves.0 < 0.0 && ms.halves.1 < 0.0,
        "{ms:?}"
    );
    assert!(
        mf.sigma > 0.005 && mf.halves.0 > 0.0 && mf.halves.1 > 0.0,
        "{mf:?}"
    );
    // Precessing in the motor's sense, slowly against ω.
    assert!(mf.nu > 0.0 && mf.nu < 0.25, "{mf:?}");
    assert!(slow.max_r(0.0) < whirling::LINEAR && fast.linear_until() > 30.0);
    let (wc, err) = whirling::crossing(&[(0.15, ms), (0.5, mf)]).unwrap();
    assert!(wc > 0.15 && wc < 0.5 && err >= 0.0, "{wc} ± {err}");
}

/// The fit recovers σ and ν of a synthetic signal built like a run's: a
/// forced response at ω, the slow bending mode, its faster polarisation,
/// a fast mode and a neutral component at 4ω/3.
#[test]
fn the_free_mode_fit_recovers_a_synthetic_signal() {
    let (w, every) = (1.5, whirling::EVERY);
    let terms: [(f64, f64, f64); 4] = [
        (0.0044, 0.0735, 1e-9),
        (-0.09, -0.2, 2e-9),
        (-0.45, 0.1, 5e-9),
        (0.0, 4.0 * w / 3.0, 1e-10),
    ];
    let tip: Vec<(f64, f64)> = (0..=600)
        .map(|k| {
            let t = k as f64 * every;
            let (mut a, mut b) = (2e-7 * (w * t).cos(), 2e-7 * (w * t).sin());
            for (s, nu, c) in terms {
                a += c * (s * t).exp() * (nu * t).cos();
                b += c * (s * t).exp() * (nu * t).sin();
            }
            (a, b)
        })
        .collect();
    let g = whirling::Growth {
        cells: 0,
        rate: w,
        every,
        tip,
        stretch: 0.0,
        moment: vec![],
        base_torque: 0.0,
        wall: 0.0,
    };
    let m = g.free_mode(whirling::FIT_FROM).unwrap();
    // Measured: σ off by 1e-6, ν by 1e-5 (the runs' own spreads are 1e-4).
    assert!((m.sigma - 0.0044).abs() < 1e-5, "{m:?}");
    assert!((m.nu - 0.0735).abs() < 5e-5, "{m:?}");
    assert!(m.spread() < 1e-5, "{m:?}");
}

use crate::{common, validation};

#[test]
fn validate_section_driven_rods_rewrites_only_its_markers() {
    let tmp = tempfile::tempdir().unwrap();
    let report = tmp.path().join("VALIDATION.md");
    let before =
        "# Report\n\n<!-- validate:open-rods -->\nopen kept\n<!-- /validate:open-rods -->\n\n";
    let after = "\n## Later\n";
    std::fs::write(
        &report,
        format!(
            "{before}<!-- validate:driven-rods -->\nstale\n<!-- /validate:driven-rods -->{after}"
        ),
    )
    .unwrap();
    let o = validation()
        .args([
            "--smoke",
            "--backend",
            "cpu",
            "--section",
            "driven-rods",
            "--report",
        ])
        .arg(&report)
        .arg("--work")
        .arg(tmp.path().join("work"))
        .env("XDG_RUNTIME_DIR", "/tmp")
        .output()
        .unwrap();
    common::succeeded(&o);
    let md = std::fs::read_to_string(&report).unwrap();
    assert!(md.starts_with(before) && md.ends_with(after), "{md}");
    assert!(!md.contains("stale") && md.contains("## Driven rods") && md.contains("Whirling"));
    assert_eq!(md.matches("<!-- validate:driven-rods -->").count(), 1);
}
