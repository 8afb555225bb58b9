//! Why Table 4's coarse rung lags, at CI size: a δ two nodes wide (c = h/2)
//! is not translation invariant, so the rod's drag and the ring's motion
//! depend on where the ring sits on the lattice; with c ≥ h and the
//! writhing mode seeded they do not. The measured values are written
//! beside each tolerance.

use ibrod::fluid::Backend;
use ibrod::fluid::delta::{DeltaKernel, KernelShape};
use ibrod::studies::converge::{self, run_rung_at};
use ibrod_validation::open_rods::{DragSetup, rotational_drag, translational_drag};
use ibrod_validation::placement::{Variant, interaction_range};

/// c·h·Σw² per axis: constant (0.375) for the 4-point φ at c/h = 1 and 2,
/// a factor 2 across a cell (1/2 at a node, 1/4 midway) at c/h = 1/2 for
/// both φ, as it must be for any δ two nodes wide.
#[test]
fn a_two_node_delta_cannot_keep_the_sum_of_squares() {
    for ratio in [1.0, 2.0] {
        let k = DeltaKernel::with_shape(ratio, 1.0, KernelShape::FourPoint).unwrap();
        let (lo, hi) = interaction_range(&k, 64);
        assert!(hi - lo < 1e-12, "c/h = {ratio}: {lo} – {hi}");
        assert!((lo - 0.375).abs() < 1e-12, "c/h = {ratio}: {lo}");
    }
    for shape in [KernelShape::FourPoint, KernelShape::Hat] {
        let k = DeltaKernel::with_shape(0.5, 1.0, shape).unwrap();
        let (lo, hi) = interaction_range(&k, 64);
        assert!(
            (lo - 0.25).abs() < 1e-12 && (hi - 0.5).abs() < 1e-12,
            "{shape:?}: {lo} – {hi}"
        );
    }
}

/// A straight rod of the 32³ ring's Δs: at c = h/2 its drag changes with
/// where its axis sits (on nodes or midway) by about 2× for rotation and
/// 1.5× for translation, with either φ; at c = h by under 2%.
#[test]
fn at_half_a_cell_the_rods_drag_depends_on_where_it_sits() {
    let h = 10.0 / 32.0;
    let spread = |c: f64, kernel: KernelShape| {
        let drag = |offset| {
            let s = DragSetup {
                cells: 32,
                h,
                c,
                ds: 0.157,
                points: 32,
                offset,
                viscosity: 0.01,
                kernel,
            };
            (
                rotational_drag(&s).unwrap().mid,
                translational_drag(&s, glam::DVec3::Y).unwrap().mid,
            )
        };
        let ((r0, t0), (r1, t1)) = (drag([0.0, 0.0]), drag([0.5, 0.5]));
        (r1 / r0, t1 / t0)
    };
    for kernel in [KernelShape::FourPoint, KernelShape::Hat] {
        // Measured 2.253 and 1.486 (4-point), 2.253 and 1.487 (hat).
        let (rot, trans) = spread(0.5 * h, kernel);
        eprintln!("c = h/2, {kernel:?}: ζ_r midway/on nodes {rot:.3}, ζ_⊥ {trans:.3}");
        assert!(rot > 1.8 && trans > 1.3, "{kernel:?}: {rot} {trans}");
    }
    // Measured 1.016 and 1.008.
    let (rot, trans) = spread(h, KernelShape::FourPoint);
    eprintln!("c = h: ζ_r midway/on nodes {rot:.3}, ζ_⊥ {trans:.3}");
    assert!(
        (rot - 1.0).abs() < 0.03 && (trans - 1.0).abs() < 0.02,
        "{rot} {trans}"
    );
}

/// The 32³ ring of Table 4 to t = 20 s, as in the ladder and with its
/// centre moved by h/2. At c = h/2 with the paper's perturbation the move
/// changes the ring's writhe twentyfold (measured 5.3e-5 against 2.6e-6):
/// the lattice, not the physics, seeds and shapes its instability. With
/// c = h and the writhing mode seeded (A = 0.01 cm) it changes it by 8.5%.
#[test]
fn at_half_a_cell_the_rings_motion_depends_on_where_it_sits() {
    let cpu = Backend::cpu();
    let writhe_at_end = |width: Option<f64>, seed: Option<f64>, v: Variant| {
        let mut s = converge::rung_scene(32, 20.0, width).unwrap();
        s.rod[0].ring_mut().unwrap().bend_perturbation = seed;
        let (row, _) = run_rung_at(&v.apply(&s), &cpu, &[]).unwrap();
        row.motion.last().unwrap().writhe
    };
    let paper = [Variant::AsLadder, Variant::Moved].map(|v| writhe_at_end(None, None, v));
    let seeded =
        [Variant::AsLadder, Variant::Moved].map(|v| writhe_at_end(Some(0.3125), Some(0.01), v));
    eprintln!("writhe at 20 s: paper c = h/2 {paper:?}, seeded c = h {seeded:?}");
    assert!((paper[0] / paper[1]).abs() > 5.0, "{paper:?}");
    assert!((seeded[0] / seeded[1] - 1.0).abs() < 0.2, "{seeded:?}");
}
