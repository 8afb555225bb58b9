//! Why Table 4's coarse rung lags, for `--section table4`: a δ two
//! nodes wide (c = h/2, whatever its φ) is not translation invariant, so
//! the rod's drag and the ring's instability depend on where the ring sits
//! on the lattice; and the paper's perturbation (21)-(22), a k = 1 twist
//! wave, drives no writhing mode, so each rung's ring leaves the circle
//! from its own discretisation's seed. Three measurements: the kernel's
//! interaction strength c·h·Σw² across a cell, the drag of each rung's rod
//! with its axis on nodes and midway, and the first two rungs' rings moved
//! by half a cell or given twice the points.

use crate::open_rods::{DragSetup, rotational_drag, translational_drag};
use anyhow::{Context, Result};
use glam::DVec3;
use ibrod::fluid::Backend;
use ibrod::fluid::delta::{DeltaKernel, KernelShape};
use ibrod::scene::Scene;
use ibrod::studies::converge::{self, Motion};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::Path;

/// c·h·Σ_j w_j² of the 1-D weights about `x` (w_j = φ((jh − x)/c)/c): how
/// strongly a point interacts with itself through the grid. Peskin's kernels
/// hold it constant in x (the sum-of-squares condition), which makes the
/// interaction of a point with itself independent of where it sits.
pub fn interaction_strength(kernel: &DeltaKernel, x: f64) -> f64 {
    let s = kernel.stencil(x);
    kernel.c * kernel.h * s.w[..s.len].iter().map(|w| w * w).sum::<f64>()
}

/// The least and largest [`interaction_strength`] over `samples` positions
/// across one cell (any cell: the weights repeat with period h).
pub fn interaction_range(kernel: &DeltaKernel, samples: usize) -> (f64, f64) {
    (0..samples)
        .map(|i| interaction_strength(kernel, kernel.h * i as f64 / samples as f64))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        })
}

/// The drag of a rung's rod: a straight rod of the ring's Δs and δ in the
/// ring's box, with its axis on grid nodes and midway between them. The
/// ring's elastic forces are the same on every rung, so its motion differs
/// between rungs by what the grid makes of the rod.
#[derive(Clone, Debug, PartialEq)]
pub struct RungDrag {
    pub cells: usize,
    pub kernel: KernelShape,
    pub c_over_h: f64,
    /// ζ_r at mid-rod, axis on nodes and midway (dyne·s).
    pub rotational: [f64; 2],
    /// ζ_⊥ at mid-rod, axis on nodes and midway (dyne·s/cm²).
    pub perpendicular: [f64; 2],
}

impl RungDrag {
    /// How much the larger placement's ζ_r and ζ_⊥ exceed the smaller's.
    pub fn placement_spread(&self) -> [f64; 2] {
        let spread = |v: [f64; 2]| v[0].max(v[1]) / v[0].min(v[1]) - 1.0;
        [spread(self.rotational), spread(self.perpendicular)]
    }
}

/// [`RungDrag`] of each rung scene, and of its c = h/2 rung with the hat
/// too (which keeps (37)-(38) but is just as wide).
pub fn rung_drags(scenes: &[Scene]) -> Result<Vec<RungDrag>> {
    let mut rows = Vec::new();
    for scene in scenes {
        let scene = scene.resolved();
        let r = &scene.rod[0];
        let n = scene.domain.cells;
        let l = scene.domain.length;
        let h = l / n as f64;
        let c = r.delta_width.context("resolved scenes have a δ width")?;
        let ds = r.ds();
        let points = ((0.5 * l) / ds).floor() as usize + 1;
        let mut kernels = vec![scene.domain.delta_kernel];
        if (c / h - 0.5).abs() < 1e-9 && !kernels.contains(&KernelShape::Hat) {
            kernels.push(KernelShape::Hat);
        }
        for kernel in kernels {
            let (mut rot, mut perp) = ([0.0; 2], [0.0; 2]);
            for (i, offset) in [[0.0, 0.0], [0.5, 0.5]].into_iter().enumerate() {
                let s = DragSetup {
                    cells: n,
                    h,
                    c,
                    ds,
                    points,
                    offset,
                    viscosity: scene.fluid.viscosity,
                    kernel,
                };
                rot[i] = rotational_drag(&s)?.mid;
                perp[i] = translational_drag(&s, DVec3::Y)?.mid;
            }
            rows.push(RungDrag {
                cells: n,
                kernel,
                c_over_h: c / h,
                rotational: rot,
                perpendicular: perp,
            });
        }
    }
    Ok(rows)
}

/// What a placement run changes in its rung's scene.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Variant {
    /// The ladder's ring.
    AsLadder,
    /// The ring's centre moved by h/2 along each axis (its own grid's h).
    Moved,
    /// Twice the ring's points (Δs halved).
    TwicePoints,
}

impl Variant {
    pub fn label(self) -> &'static str {
        match self {
            Variant::AsLadder => "as in the ladder",
            Variant::Moved => "centre moved by h/2 in x, y, z",
            Variant::TwicePoints => "twice the points",
        }
    }

    pub fn apply(self, scene: &Scene) -> Scene {
        let mut s = scene.resolved();
        let h = s.grid().h();
        match self {
            Variant::AsLadder => {}
            Variant::Moved => {
                let c = s.rod[0].center.get_or_insert([0.0; 3]);
                for x in c.iter_mut() {
                    *x += 0.5 * h;
                }
            }
            Variant::TwicePoints => s.rod[0].points *= 2,
        }
        s
    }
}

/// One rung's ring run with one [`Variant`], its motion sampled each second.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct PlacementRow {
    pub cells: usize,
    pub variant: Variant,
    pub delta_over_h: f64,
    pub points: usize,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bend_perturbation: Option<f64>,
    pub end: f64,
    pub motion: Vec<Motion>,
    pub wall_s: f64,
}

impl PlacementRow {
    pub fn onset(&self) -> Option<f64> {
        converge::onset(&self.motion)
    }

    pub fn growth_rate(&self, t1: f64, t2: f64) -> Option<f64> {
        converge::growth_rate(&self.motion, t1, t2)
    }

    pub fn at(&self, t: f64) -> Option<Motion> {
        converge::motion_at(&self.motion, t)
    }
}

/// Run each scene with each variant, reusing `file` when it holds the same
/// runs.
pub fn placement_rows(
    file: &Path,
    runs: &[(Scene, Variant)],
    backend: &Backend,
) -> Result<Vec<PlacementRow>> {
    let want: Vec<(usize, Variant, usize, Option<f64>, f64, f64)> = runs
        .iter()
        .map(|(s, v)| {
            let t = v.apply(s);
            let h = t.grid().h();
            let c = t.rod[0].delta_width.unwrap_or(h);
            (
                t.domain.cells,
                *v,
                t.rod[0].points,
                t.rod[0].bend_perturbation(),
                t.time.end,
                c / h,
            )
        })
        .collect();
    let fits = |rows: &[PlacementRow]| {
        rows.len() == want.len()
            && rows.iter().zip(&want).all(|(r, w)| {
                (r.cells, r.variant, r.points, r.bend_perturbation, r.end)
                    == (w.0, w.1, w.2, w.3, w.4)
                    && (r.delta_over_h - w.5).abs() < 1e-9
            })
    };
    crate::report::cached(file, fits, || {
        let mut rows = Vec::new();
        for (scene, v) in runs {
            let s = v.apply(scene);
            log::info!(
                "validate: {}³ ring, {}, to t = {} s",
                s.domain.cells,
                v.label(),
                s.time.end
            );
            let t0 = std::time::Instant::now();
            let (row, _) = converge::run_rung_at(&s, backend, &[])?;
            let h = s.grid().h();
            rows.push(PlacementRow {
                cells: s.domain.cells,
                variant: *v,
                delta_over_h: s.rod[0].delta_width.unwrap_or(h) / h,
                points: s.rod[0].points,
                bend_perturbation: s.rod[0].bend_perturbation(),
                end: s.time.end,
                motion: row.motion,
                wall_s: t0.elapsed().as_secs_f64(),
            });
        }
        Ok(rows)
    })
}

/// The kernel table: c·h·Σw² across a cell for each φ and c/h a ladder uses.
pub fn kernel_table(md: &mut String) -> Result<()> {
    let _ = writeln!(
        md,
        "| φ | c/h | c·h·Σw² across a cell (least – largest) | largest / least |\n|---|---|---|---|"
    );
    for (shape, ratio) in [
        (KernelShape::FourPoint, 0.5),
        (KernelShape::Hat, 0.5),
        (KernelShape::FourPoint, 1.0),
        (KernelShape::FourPoint, 2.0),
        (KernelShape::Hat, 1.0),
    ] {
        let k = DeltaKernel::with_shape(ratio, 1.0, shape)?;
        let (lo, hi) = interaction_range(&k, 64);
        let _ = writeln!(
            md,
            "| {} | {ratio} | {lo:.4} – {hi:.4} | {:.3} |",
            shape.name(),
            hi / lo
        );
    }
    let _ = writeln!(md);
    Ok(())
}

/// The drag table.
pub fn drag_table(md: &mut String, drags: &[RungDrag]) {
    let _ = writeln!(
        md,
        "| grid | φ | c/h | ζ_r on nodes / midway (dyne·s) | spread | ζ_⊥ on nodes / midway (dyne·s/cm²) | spread |\n\
         |---|---|---|---|---|---|---|"
    );
    for d in drags {
        let [sr, sp] = d.placement_spread();
        let _ = writeln!(
            md,
            "| {}³ | {} | {} | {:.5} / {:.5} | {:.1}% | {:.5} / {:.5} | {:.1}% |",
            d.cells,
            d.kernel.name(),
            d.c_over_h,
            d.rotational[0],
            d.rotational[1],
            100.0 * sr,
            d.perpendicular[0],
            d.perpendicular[1],
            100.0 * sp
        );
    }
    let _ = writeln!(md);
}

/// The placement table: onset, growth rate and the state at the end.
pub fn placement_table(md: &mut String, rows: &[PlacementRow], rates: (f64, f64)) {
    let (t1, t2) = rates;
    let window = if t1 > 0.0 {
        format!(" over {t1}–{t2} s")
    } else {
        String::new()
    };
    let _ = writeln!(
        md,
        "| grid | c/h | seed A (cm) | ring | points | onset (s) | σ{window} (1/s) | writhe at the end | kinetic energy at the end | wall s |\n\
         |---|---|---|---|---|---|---|---|---|---|"
    );
    for r in rows {
        let end = r.at(r.end);
        let _ = writeln!(
            md,
            "| {}³ | {} | {} | {} | {} | {} | {} | {} | {} | {:.0} |",
            r.cells,
            r.delta_over_h,
            r.bend_perturbation.map_or("–".into(), |a| a.to_string()),
            r.variant.label(),
            r.points,
            r.onset()
                .map_or(format!("not by {} s", r.end), |t| format!("{t:.1}")),
            r.growth_rate(t1, t2)
                .map_or("–".into(), |s| format!("{s:.3}")),
            end.map_or("–".into(), |m| format!("{:.2e}", m.writhe)),
            end.map_or("–".into(), |m| format!("{:.2e}", m.kinetic_energy)),
            r.wall_s
        );
    }
    let _ = writeln!(md);
}
