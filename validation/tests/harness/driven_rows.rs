//! Cheap (16³) checks behind the driven-rod rows of VALIDATION.md: a stiff
//! rod settles faster end-on than broadside, by the ratio its rigid
//! mobility predicts; the box's mean velocity stays at round-off; the U of
//! a settling flexible rod deepens with the elasto-gravitation number.

use glam::DVec3;
use ibrod::fluid::Backend;
use ibrod_validation::budget::Driven as Budget;
use ibrod_validation::driven;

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
}

/// Whirl runs at 16³ (c = h = 0.5 cm: ζ_r ≈ 10.5 dyne·s, so ω ζ_r L²/A =
/// 16.8 ω with the study's A = 10), to t = T_WHIRL.
const T_WHIRL: f64 = 20.0;

#[test]
fn slow_motor_twirls() {
    let w = driven::whirl(&budget16(), 0.25, T_WHIRL, &Backend::cpu()).unwrap();
    eprintln!("whirl16 slow: {w:?}");
    // Measured: largest late r_end/L = 4.4e-4 (ω ζ_r L²/A ≈ 4).
    assert!(!w.whirls() && w.late_max() < 0.01, "{w:?}");
}

#[test]
fn fast_motor_whirls() {
    let w = driven::whirl(&budget16(), 2.0, T_WHIRL, &Backend::cpu()).unwrap();
    eprintln!("whirl16 fast: {w:?}");
    // Measured: r_end/L = 0.0129, 0.0820, 0.1060 at t = 15, 17.5, 20 s
    // (ω ζ_r L²/A ≈ 34); largest length change 1.04%.
    assert!(w.whirls(), "{w:?}");
    assert!(w.stretch < 0.02, "{w:?}");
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
        .env("XDG_RUNTIME_DIR", "/tmp")
        .output()
        .unwrap();
    common::succeeded(&o);
    let md = std::fs::read_to_string(&report).unwrap();
    assert!(md.starts_with(before) && md.ends_with(after), "{md}");
    assert!(!md.contains("stale") && md.contains("## Driven rods") && md.contains("Whirling"));
    assert_eq!(md.matches("<!-- validate:driven-rods -->").count(), 1);
}
