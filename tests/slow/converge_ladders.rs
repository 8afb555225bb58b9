//! The convergence ladders that take minutes: the reduced 16³/32³/64³
//! ladder, earlier comparison times against ladders that end there, and
//! why a one-time difference on a coarser grid is no error.

use ibrod::studies::converge::{Delta, REDUCED_DELTA_WIDTH, run_ladder};

/// The reduced ladder 16³/32³/64³ (n_r 50/100/200, Δt 0.02/0.01/0.005) with
/// the δ width fixed physically at h₃₂ = 0.3125 (c/h = 1/2, 1, 2).
///
/// Measured on the CPU backend (f64; identical with 1 and 2 rayon threads),
/// ratios ‖u_16 − u_32‖ / ‖u_32 − u_64‖ for (u, v, w) against the end time:
///
///   t = 0.25 s: 4.64  4.70 13.57      t = 0.6 s: 1.30  1.31 12.51
///   t = 0.4 s: 10.42 10.23 12.53      t = 0.75 s: 8.53  8.28  8.57
///   t = 0.5 s:  1.71  1.75 11.30      t = 1 s:    4.73  4.41 11.84
///   t = 2 s:   11.10  9.93  6.05      t = 4 s:    3.18  2.92  8.15
///   t = 8 s:    5.69  5.42  4.49
///
/// These are NOT near 2: the 16³ rung (ring radius 4h, 2-point δ) is outside
/// the asymptotic range, and at these early times ‖u_16 − u_32‖ swings with
/// the phase of the fast elastic oscillations (b = 54), so the ratio moves
/// between 1.3 and 13.6 from one sampled time to the next; the ≈ 2 at
/// t = 0.5 s for u and v is a coincidence of that swing, not first order.
/// What every sample supports is that the differences shrink under
/// refinement by a factor in [1.3, 13.6]. The band [1.2, 16] asserts that
/// (with a small margin below the smallest measured value and above the
/// largest), which catches a broken rung (ratio ≤ 1, NaN, or a blown-up
/// denominator) but is not a first-order test; that is the full ladder's job
/// (`ibrod converge --rungs 32,64,128 --end 40`).
#[test]
fn reduced_ladder_converges() {
    for end in [0.5, 2.0] {
        let r = run_ladder(
            &[16, 32, 64],
            end,
            &[ibrod::fluid::Backend::cpu()],
            Delta::width(REDUCED_DELTA_WIDTH),
            false,
        )
        .unwrap();
        assert_eq!(r.rows.len(), 3);
        assert!(r.precision.is_none());
        assert_eq!(r.ratios.len(), 1);
        let steps: Vec<u64> = r.rows.iter().map(|row| row.steps).collect();
        let want: Vec<u64> = [0.02, 0.01, 0.005]
            .iter()
            .map(|dt| (end / dt).round() as u64)
            .collect();
        assert_eq!(steps, want);
        let c_over_h: Vec<f64> = r.rows.iter().map(|row| row.delta_over_h).collect();
        assert_eq!(c_over_h, [0.5, 1.0, 2.0]);
        for row in &r.rows {
            assert!((row.final_time - end).abs() < 1e-9, "{}", row.final_time);
            assert!(row.wall_s > 0.0 && row.ms_per_step > 0.0 && row.sim_s_per_wall_s > 0.0);
        }
        assert!(r.rows[2].l2_to_next.is_none());
        for row in &r.rows[..2] {
            for d in row.l2_to_next.unwrap() {
                assert!(d.is_finite() && d > 0.0, "{d}");
            }
        }
        let ratio = r.ratios[0].ratio;
        eprintln!("t = {end}: ratios {ratio:?}");
        for q in ratio {
            assert!(
                (1.2..=16.0).contains(&q),
                "t = {end}: ratio {q} outside [1.2, 16]"
            );
        }
        // The report serializes (the --json output).
        let json = serde_json::to_string(&r).unwrap();
        assert!(json.contains("\"ratios\""));
    }
}

/// `--at`: the earlier comparisons of one ladder are those of ladders ending
/// there, bit for bit (stopping to look does not change a run), the end is
/// unchanged, every rung is sampled each second and at each comparison
/// time, and times that are not inside (0, end) and increasing are refused.
#[test]
fn earlier_comparison_times_match_ladders_that_end_there() {
    use ibrod::studies::converge::{Times, run_ladder_at};
    let ladder = |end: f64, at: &[f64]| {
        run_ladder_at(
            &[16, 32, 64],
            Times { end, at },
            &[ibrod::fluid::Backend::cpu()],
            Delta::width(REDUCED_DELTA_WIDTH),
            false,
        )
    };
    let r = ladder(1.2, &[0.5]).unwrap();
    let early = ladder(0.5, &[]).unwrap();
    let plain = ladder(1.2, &[]).unwrap();
    assert_eq!(r.earlier.len(), 1);
    let c = &r.earlier[0];
    assert_eq!(c.time, 0.5);
    let ends = |x: &ibrod::studies::converge::Report| -> Vec<Option<[f64; 3]>> {
        x.rows.iter().map(|row| row.l2_to_next).collect()
    };
    assert_eq!(c.l2_to_next, ends(&early));
    assert_eq!(c.ratios[0].ratio, early.ratios[0].ratio);
    assert_eq!(ends(&r), ends(&plain));
    for (k, row) in r.rows.iter().enumerate() {
        assert_eq!(c.norms[k], early.rows[k].norm);
        let times: Vec<f64> = row.motion.iter().map(|m| m.time).collect();
        assert_eq!(times.len(), 3, "{times:?}");
        for (t, want) in times.iter().zip([0.5, 1.0, 1.2]) {
            assert!((t - want).abs() < 1e-9, "{times:?}");
        }
        let at_half = row.motion_at(0.5).expect("a sample at 0.5 s");
        let last = early.rows[k].motion.last().expect("the early ladder's end");
        assert_eq!(at_half, *last);
        assert!(at_half.kinetic_energy > 0.0);
    }
    let text = ibrod::studies::converge::report_text(&r);
    assert!(text.contains("at earlier times"), "{text}");
    for (at, says) in [
        (vec![0.0], "between 0 and --end"),
        (vec![1.5], "between 0 and --end"),
        (vec![0.8, 0.4], "must increase"),
        (vec![0.5, 0.505], "whole number of steps of the 16³ rung"),
    ] {
        let e = format!("{:#}", ladder(1.2, &at).unwrap_err());
        assert!(e.contains(says), "{at:?}: {e}");
    }
}

/// The mechanism behind the m = 32 ratio at t = 40 s (VALIDATION.md, Table
/// 4), at CI size: the same ring's instability starts later on a coarser
/// grid, here not at all by 45 s on 16³ (ring radius 4h, c = h/2) while on
/// 32³ (c = h) it leaves the circle at about 39 s. A one-time difference
/// between the two is then the finer rung's flow itself, not an error.
/// Measured: 16³ |Wr| ≤ 8.1e-5 throughout; 32³ Wr reaches 1e-3 at 39 s;
/// at 45 s ‖u₁₆ − u₃₂‖ / ‖u₃₂‖ = 1.03.
#[test]
fn a_coarser_grid_delays_the_instability_so_a_one_time_difference_is_no_error() {
    let r = run_ladder(
        &[16, 32],
        45.0,
        &[ibrod::fluid::Backend::cpu()],
        Delta::width(REDUCED_DELTA_WIDTH),
        false,
    )
    .unwrap();
    let most = |k: usize| {
        r.rows[k]
            .motion
            .iter()
            .map(|m| m.writhe.abs())
            .fold(0.0, f64::max)
    };
    let onset = r.rows[1]
        .motion
        .iter()
        .find(|m| m.writhe.abs() >= 1e-3)
        .map(|m| m.time);
    let (d, u) = (r.rows[0].l2_to_next.unwrap(), r.rows[1].norm.unwrap());
    let rel = (d.iter().map(|x| x * x).sum::<f64>() / u.iter().map(|x| x * x).sum::<f64>()).sqrt();
    eprintln!(
        "16³ max |Wr| {:.1e}, 32³ onset {onset:?}, ‖u16 − u32‖/‖u32‖ {rel:.3}",
        most(0)
    );
    assert!(most(0) < 1e-4, "16³ left the circle: |Wr| {}", most(0));
    assert!(
        onset.is_some_and(|t| t > 30.0 && t < 45.0),
        "32³ onset {onset:?}"
    );
    assert!(rel > 0.9, "‖u16 − u32‖/‖u32‖ = {rel}");
}
