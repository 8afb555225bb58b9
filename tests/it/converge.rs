//! The convergence study (`ibrod converge`): the L²-on-common-nodes
//! comparison on analytic fields, and a reduced 16³/32³/64³ ladder on the CPU.

use ibrod::fluid::VectorField;
use ibrod::studies::converge::{Delta, REDUCED_DELTA_WIDTH, l2_common, run_ladder, rung_scene};
use std::f64::consts::PI;

use crate::common::skip_without_gpu;

const L: f64 = 10.0;

/// u_N at node (i h, j h, k h), h = L/N: a smooth field plus an error
/// e(h) = C·h^p (different C per component), in x-fastest layout.
fn field(n: usize, p: i32) -> VectorField {
    let h = L / n as f64;
    let err = h.powi(p);
    let mut c = [
        Vec::with_capacity(n * n * n),
        Vec::with_capacity(n * n * n),
        Vec::with_capacity(n * n * n),
    ];
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                let (x, y, z) = (i as f64 * h, j as f64 * h, k as f64 * h);
                let s = (2.0 * PI * x / L).sin() * (2.0 * PI * y / L).cos();
                c[0].push(s + 0.3 * err);
                c[1].push((2.0 * PI * z / L).sin() - 1.7 * err);
                c[2].push(s * (2.0 * PI * z / L).cos() + 0.01 * err);
            }
        }
    }
    VectorField { c }
}

fn ratios(p: i32) -> [f64; 3] {
    let (a, b, c) = (field(8, p), field(16, p), field(32, p));
    let d1 = l2_common(&a, 8, &b, 16, L).unwrap();
    let d2 = l2_common(&b, 16, &c, 32, L).unwrap();
    [d1[0] / d2[0], d1[1] / d2[1], d1[2] / d2[2]]
}

#[test]
fn first_order_error_gives_ratio_two() {
    // The smooth part is sampled exactly at the common nodes, so the
    // difference is C(h − h/2) everywhere and the ratio is exactly 2.
    for r in ratios(1) {
        assert!((r - 2.0).abs() < 1e-12, "ratio {r}");
    }
}

#[test]
fn second_order_error_gives_ratio_four() {
    for r in ratios(2) {
        assert!((r - 4.0).abs() < 1e-12, "ratio {r}");
    }
}

#[test]
fn l2_common_value_and_weighting() {
    // Constant difference d on the 8³ common nodes: sqrt(8³ d² h³) = d L^{3/2}.
    let (a, b) = (field(8, 1), field(16, 1));
    let d = l2_common(&a, 8, &b, 16, L).unwrap();
    let h8 = L / 8.0;
    let dh = h8 - h8 / 2.0;
    for (got, c) in d.iter().zip([0.3, 1.7, 0.01]) {
        let want = c * dh * L.powf(1.5);
        assert!(
            (got - want).abs() < 1e-12 * want.max(1.0),
            "{got} vs {want}"
        );
    }
    // Identical fields: zero.
    assert_eq!(l2_common(&a, 8, &a, 8, L).unwrap(), [0.0; 3]);
}

#[test]
fn l2_common_rejects_bad_sizes() {
    let (a, b) = (field(8, 1), field(16, 1));
    // Not a multiple.
    let e = l2_common(&a, 8, &field(12, 1), 12, L).unwrap_err();
    assert!(e.to_string().contains("multiple"), "{e}");
    // Fine coarser than coarse.
    assert!(l2_common(&b, 16, &a, 8, L).is_err());
    // Sizes that do not match the fields.
    let e = l2_common(&a, 8, &b, 32, L).unwrap_err();
    assert!(e.to_string().contains("expected"), "{e}");
    let e = l2_common(&b, 8, &b, 16, L).unwrap_err();
    assert!(e.to_string().contains("expected"), "{e}");
    assert!(l2_common(&a, 0, &b, 16, L).is_err());
}

#[test]
fn rung_scenes() {
    let e = rung_scene(48, 1.0, None).unwrap_err().to_string();
    assert!(e.contains("16, 32, 64, 128, 256"), "{e}");
    // 16³ with the scenes' c = h₆₄ = h/4 is not an allowed δ width.
    let e = rung_scene(16, 1.0, None).unwrap_err().to_string();
    assert!(e.contains("delta_width"), "{e}");
    let s = rung_scene(16, 1.0, Some(REDUCED_DELTA_WIDTH)).unwrap();
    assert_eq!((s.domain.cells, s.rod[0].points, s.time.dt), (16, 50, 0.02));
    for (n, pts, dt) in [(32, 100, 0.01), (64, 200, 0.005), (128, 400, 0.0025)] {
        let s = rung_scene(n, 1.0, None).unwrap();
        assert_eq!((s.domain.cells, s.rod[0].points, s.time.dt), (n, pts, dt));
        assert_eq!(s.rod[0].delta_width, Some(0.15625));
    }
    let e = run_ladder(
        &[16, 64],
        0.1,
        &[ibrod::fluid::Backend::cpu()],
        Delta::default(),
        false,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("double"), "{e}");
}

/// The f32 GPU run against the f64 CPU run on the coarsest rung, and the
/// speed-against-error points. Measured on lavapipe (Stockham FFT) at 16³
/// to t = 0.5 s: ‖u_f32 − u_f64‖ / ‖u_f64‖ = 4.3e-6, 4.4e-6, 1.3e-6 per
/// component, 2.6e-6 of the 16³–32³ discretisation difference; the bounds
/// are 10× those.
#[test]
fn precision_row_and_cost_points() {
    if skip_without_gpu() {
        return;
    }
    let r = run_ladder(
        &[16, 32],
        0.5,
        &[ibrod::fluid::Backend::cpu()],
        Delta::width(REDUCED_DELTA_WIDTH),
        true,
    )
    .unwrap();
    assert!(r.precision_note.is_none(), "{:?}", r.precision_note);
    // The ladder's two CPU rungs and the GPU run of the coarsest one.
    assert_eq!(r.rows.len(), 3);
    assert_eq!(r.rows[2].cells, 16);
    assert_eq!(r.rows[2].precision, ibrod::fluid::Precision::F32);
    let p = r.precision.as_ref().expect("precision row");
    assert_eq!(p.cells, 16);
    for q in p.relative {
        assert!(q > 0.0 && q < 5e-5, "relative f32 error {q}");
    }
    let d = p.discretization.expect("16³ has a finer rung");
    let ratio = p.l2.iter().map(|x| x * x).sum::<f64>().sqrt()
        / d.iter().map(|x| x * x).sum::<f64>().sqrt();
    assert!(
        ratio < 3e-5,
        "precision error is {ratio} of the discretisation error"
    );
    let pts = ibrod::studies::converge::cost_points(&r);
    // One point per rung with a finer neighbour, plus the precision point.
    assert_eq!(pts.len(), 2, "{pts:?}");
    assert_eq!(pts[0].label, "16³");
    assert!(pts.iter().all(|q| q.wall_s > 0.0 && q.error > 0.0));
    let tmp = tempfile::tempdir().unwrap();
    let png = tmp.path().join("cost.png");
    ibrod::output::plot::plot_error_vs_cost(&pts, "test", &png).unwrap();
    let img = image::open(&png).unwrap();
    assert_eq!((img.width(), img.height()), (1000, 720));
    let text = ibrod::studies::converge::report_text(&r);
    assert!(text.contains("precision on 16³"), "{text}");
}

#[test]
fn cost_plot_rejects_points_a_log_axis_cannot_show() {
    let tmp = tempfile::tempdir().unwrap();
    let pts = [ibrod::output::plot::CostPoint {
        series: "cpu".into(),
        label: "32³".into(),
        wall_s: 0.0,
        error: 1.0,
    }];
    let e = ibrod::output::plot::plot_error_vs_cost(&pts, "t", &tmp.path().join("x.png"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("positive"), "{e}");
    assert!(!tmp.path().join("x.png").exists());
}

/// `--advection`: every rung runs in the form asked for, the rows and the
/// report say so, and the result differs from the upwind ladder's.
#[test]
fn a_ladder_runs_every_rung_in_the_advection_form_asked_for() {
    use ibrod::fluid::Advection;
    let ladder = |advection| {
        run_ladder(
            &[16, 32],
            0.2,
            &[ibrod::fluid::Backend::cpu()],
            Delta {
                advection,
                ..Delta::width(REDUCED_DELTA_WIDTH)
            },
            false,
        )
        .unwrap()
    };
    let central = ladder(Advection::Central);
    let up = ladder(Advection::Upwind);
    assert!(
        central
            .rows
            .iter()
            .all(|r| r.advection == Advection::Central)
    );
    assert!(up.rows.iter().all(|r| r.advection == Advection::Upwind));
    let text = ibrod::studies::converge::report_text(&central);
    assert!(text.contains("advection: central"), "{text}");
    assert!(!ibrod::studies::converge::report_text(&up).contains("advection:"));
    assert_ne!(central.rows[0].l2_to_next, up.rows[0].l2_to_next);
}

/// `--bend-perturbation`: every rung's ring is lifted, the rows and the
/// report say so, the result differs from the flat ring's, and a lift that
/// is not a finite number is refused with the option's name.
#[test]
fn a_ladder_seeds_every_rungs_ring_when_asked() {
    let ladder = |bend_perturbation| {
        run_ladder(
            &[16, 32],
            0.1,
            &[ibrod::fluid::Backend::cpu()],
            Delta {
                bend_perturbation,
                ..Delta::width(REDUCED_DELTA_WIDTH)
            },
            false,
        )
    };
    let seeded = ladder(Some(0.01)).unwrap();
    let flat = ladder(None).unwrap();
    assert!(
        seeded
            .rows
            .iter()
            .all(|r| r.bend_perturbation == Some(0.01))
    );
    assert!(flat.rows.iter().all(|r| r.bend_perturbation.is_none()));
    let text = ibrod::studies::converge::report_text(&seeded);
    assert!(text.contains("seed: every ring lifted by 0.01"), "{text}");
    assert!(!ibrod::studies::converge::report_text(&flat).contains("seed:"));
    assert_ne!(seeded.rows[0].l2_to_next, flat.rows[0].l2_to_next);
    let e = ladder(Some(f64::NAN)).unwrap_err().to_string();
    assert!(
        e.contains("--bend-perturbation") && e.contains("finite"),
        "{e}"
    );
}
