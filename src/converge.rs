//! `ibrod converge`: the paper's convergence study (section 5, Tables 3 and
//! 4). The same physical problem is run on a ladder of grids (N³ with n_r
//! and Δt scaled with h), the final velocity fields are compared in the
//! discrete L² norm on the nodes common to consecutive grids, and the ratios
//! ‖u_m − u_2m‖ / ‖u_2m − u_4m‖ are reported per component (≈ 2 for first
//! order; the paper reports 1.86–2.22 at t = 40 s).

use crate::backend::{BackendKind, GpuOptions, create};
use crate::fluid::VectorField;
use crate::scene::{Scene, steps_for};
use crate::sim::Simulation;
use anyhow::{Context, Result, bail};
use serde::Serialize;
use std::path::Path;
use std::time::Instant;

/// Rungs with a built-in scene `converge-N`, plus 16 (derived from 32).
pub const RUNGS: [usize; 5] = [16, 32, 64, 128, 256];

/// The physical δ width the reduced CI ladder (16³/32³/64³) uses: h at 32³,
/// so c/h = 1/2, 1, 2 on the three grids (h₆₄ would be h/4 at 16³, invalid).
pub const REDUCED_DELTA_WIDTH: f64 = 0.3125;

/// Per component, the discrete L² norm of `coarse − fine` on the nodes common
/// to both grids (the coarse nodes; the fine index is the coarse index times
/// n_fine/n_coarse), weighted by h_coarse³: sqrt(Σ |Δ|² h³).
pub fn l2_common(
    coarse: &VectorField,
    n_coarse: usize,
    fine: &VectorField,
    n_fine: usize,
    length: f64,
) -> Result<[f64; 3]> {
    if n_coarse == 0 || n_fine < n_coarse || n_fine % n_coarse != 0 {
        bail!(
            "grids {n_coarse}³ and {n_fine}³: the fine size must be a positive multiple of the coarse size"
        );
    }
    let r = n_fine / n_coarse;
    for d in 0..3 {
        if coarse.c[d].len() != n_coarse.pow(3) {
            bail!(
                "coarse field component {d} has {} values, expected {}³ = {}",
                coarse.c[d].len(),
                n_coarse,
                n_coarse.pow(3)
            );
        }
        if fine.c[d].len() != n_fine.pow(3) {
            bail!(
                "fine field component {d} has {} values, expected {}³ = {}",
                fine.c[d].len(),
                n_fine,
                n_fine.pow(3)
            );
        }
    }
    let h = length / n_coarse as f64;
    let w = h * h * h;
    let mut out = [0.0; 3];
    for (d, o) in out.iter_mut().enumerate() {
        let (a, b) = (&coarse.c[d], &fine.c[d]);
        let mut s = 0.0;
        for k in 0..n_coarse {
            for j in 0..n_coarse {
                for i in 0..n_coarse {
                    let ic = i + n_coarse * (j + n_coarse * k);
                    let ifn = i * r + n_fine * (j * r + n_fine * (k * r));
                    let e = a[ic] - b[ifn];
                    s += e * e;
                }
            }
        }
        *o = (s * w).sqrt();
    }
    Ok(out)
}

/// The scene of one rung: `converge-N`, or for N = 16 one derived from
/// `converge-32` (50 points, Δt = 0.02). `delta_width` overrides the scene's
/// physical δ width.
pub fn rung_scene(n: usize, end: f64, delta_width: Option<f64>) -> Result<Scene> {
    let mut scene = match n {
        16 => {
            let (_, mut s) = Scene::load("converge-32")?;
            s.name = "Convergence rung 16^3 (derived from converge-32)".into();
            s.domain.cells = 16;
            s.rod[0].points = 50;
            s.time.dt = 0.02;
            s
        }
        32 | 64 | 128 | 256 => Scene::load(&format!("converge-{n}"))?.1,
        _ => bail!(
            "no convergence rung {n}: the allowed rungs are {}",
            RUNGS.map(|r| r.to_string()).join(", ")
        ),
    };
    scene.time.end = end;
    if let Some(c) = delta_width {
        scene.rod[0].delta_width = Some(c);
    }
    scene
        .validate()
        .map_err(|p| anyhow::anyhow!("{}", p.join("; ")))?;
    Ok(scene)
}

#[derive(Clone, Debug, Serialize)]
pub struct RungRow {
    pub cells: usize,
    pub points: usize,
    pub dt: f64,
    pub delta_width: f64,
    /// δ width in meshwidths (c/h).
    pub delta_over_h: f64,
    pub backend: String,
    pub steps: u64,
    pub final_time: f64,
    pub wall_s: f64,
    pub ms_per_step: f64,
    pub sim_s_per_wall_s: f64,
    /// ‖u_N − u_2N‖ per component on the common nodes (None on the finest rung).
    pub l2_to_next: Option<[f64; 3]>,
}

#[derive(Clone, Debug, Serialize)]
pub struct RatioRow {
    /// The coarsest grid m of the triple m, 2m, 4m.
    pub m: usize,
    /// ‖u_m − u_2m‖ / ‖u_2m − u_4m‖ per component.
    pub ratio: [f64; 3],
}

#[derive(Clone, Debug, Serialize)]
pub struct Report {
    pub ibrod_version: String,
    pub end: f64,
    pub length: f64,
    pub rows: Vec<RungRow>,
    pub ratios: Vec<RatioRow>,
}

/// Run each rung to `end` seconds and compare the final velocities.
/// Consecutive rungs must double (32, 64, 128: each grid's nodes lie on the
/// next); ratios come from consecutive triples.
pub fn run_ladder(
    rungs: &[usize],
    end: f64,
    kind: BackendKind,
    gpu: &GpuOptions,
    delta_width: Option<f64>,
) -> Result<Report> {
    if let Some(&n) = rungs.iter().find(|n| !RUNGS.contains(n)) {
        bail!(
            "no convergence rung {n}: the allowed rungs are {}",
            RUNGS.map(|r| r.to_string()).join(", ")
        );
    }
    if rungs.len() < 2 {
        bail!("a convergence ladder needs at least two rungs (three for ratios)");
    }
    for w in rungs.windows(2) {
        if w[1] != 2 * w[0] {
            bail!(
                "rungs {} and {}: each rung must double the previous one (e.g. 32,64,128)",
                w[0],
                w[1]
            );
        }
    }
    let scenes: Vec<Scene> = rungs
        .iter()
        .map(|&n| {
            rung_scene(n, end, delta_width).with_context(|| {
                if n == 16 && delta_width.is_none() {
                    format!(
                        "the 16³ rung needs a wider δ: pass --delta-width {REDUCED_DELTA_WIDTH} (h at 32³)"
                    )
                } else {
                    format!("convergence rung {n}³")
                }
            })
        })
        .collect::<Result<_>>()?;
    let length = scenes[0].domain.length;
    if scenes.iter().any(|s| s.domain.length != length) {
        bail!("the rungs' domains differ in length");
    }
    let mut rows = Vec::new();
    let mut fields = Vec::new();
    for scene in &scenes {
        let n = scene.domain.cells;
        let backend = create(kind, scene, gpu)?;
        let name = backend.describe();
        let mut sim = Simulation::new(scene, backend);
        let steps = steps_for(end, scene.time.dt);
        let t0 = Instant::now();
        for _ in 0..steps {
            sim.step()
                .with_context(|| format!("convergence rung {n}³"))?;
        }
        let wall = t0.elapsed().as_secs_f64();
        let u = sim.backend.download_velocity()?;
        let h = scene.grid().h();
        let c = scene.rod[0].delta_width.unwrap_or(h);
        rows.push(RungRow {
            cells: n,
            points: scene.rod[0].points,
            dt: scene.time.dt,
            delta_width: c,
            delta_over_h: c / h,
            backend: name,
            steps,
            final_time: sim.time(),
            wall_s: wall,
            ms_per_step: wall * 1e3 / steps.max(1) as f64,
            sim_s_per_wall_s: sim.time() / wall,
            l2_to_next: None,
        });
        fields.push(u);
    }
    for i in 0..rows.len() - 1 {
        let d = l2_common(
            &fields[i],
            rows[i].cells,
            &fields[i + 1],
            rows[i + 1].cells,
            length,
        )?;
        rows[i].l2_to_next = Some(d);
    }
    let mut ratios = Vec::new();
    for i in 0..rows.len().saturating_sub(2) {
        let (a, b) = (rows[i].l2_to_next.unwrap(), rows[i + 1].l2_to_next.unwrap());
        ratios.push(RatioRow {
            m: rows[i].cells,
            ratio: [a[0] / b[0], a[1] / b[1], a[2] / b[2]],
        });
    }
    Ok(Report {
        ibrod_version: env!("CARGO_PKG_VERSION").into(),
        end,
        length,
        rows,
        ratios,
    })
}

/// Print the per-rung table and the ratio table (the paper's Table 4).
pub fn print_report(r: &Report) {
    println!(
        "convergence study to t = {} s (domain L = {})",
        r.end, r.length
    );
    println!(
        "{:>5} {:>6} {:>9} {:>9} {:>5} {:>7} {:>9} {:>9} {:>9} {:>11} {:>11} {:>11}",
        "cells",
        "points",
        "dt",
        "delta c",
        "c/h",
        "steps",
        "wall s",
        "ms/step",
        "sim s/s",
        "‖Δu‖",
        "‖Δv‖",
        "‖Δw‖"
    );
    for row in &r.rows {
        let d = row
            .l2_to_next
            .map(|d| format!("{:>11.4e} {:>11.4e} {:>11.4e}", d[0], d[1], d[2]))
            .unwrap_or_else(|| format!("{:>11} {:>11} {:>11}", "-", "-", "-"));
        println!(
            "{:>5} {:>6} {:>9} {:>9} {:>5} {:>7} {:>9.2} {:>9.2} {:>9.4} {d}",
            row.cells,
            row.points,
            row.dt,
            row.delta_width,
            row.delta_over_h,
            row.steps,
            row.wall_s,
            row.ms_per_step,
            row.sim_s_per_wall_s
        );
    }
    if let Some(b) = r.rows.first() {
        println!("backend: {}", b.backend);
    }
    println!("(‖Δ‖: L² difference to the next finer rung on their common nodes)");
    if r.ratios.is_empty() {
        println!("no ratios: give three or more rungs");
        return;
    }
    println!("convergence ratios ‖u_m − u_2m‖ / ‖u_2m − u_4m‖ (≈ 2 for first order):");
    println!("{:>5} {:>9} {:>9} {:>9}", "m", "u", "v", "w");
    for q in &r.ratios {
        println!(
            "{:>5} {:>9.4} {:>9.4} {:>9.4}",
            q.m, q.ratio[0], q.ratio[1], q.ratio[2]
        );
    }
}

/// The `ibrod converge` command: run, print, and write JSON when asked.
pub fn run(
    rungs: &[usize],
    end: f64,
    kind: BackendKind,
    gpu: &GpuOptions,
    delta_width: Option<f64>,
    json: Option<&Path>,
) -> Result<()> {
    let report = run_ladder(rungs, end, kind, gpu, delta_width)?;
    print_report(&report);
    if let Some(path) = json {
        std::fs::write(path, serde_json::to_string_pretty(&report)? + "\n")
            .with_context(|| format!("cannot write {}", path.display()))?;
        println!("wrote {}", path.display());
    }
    Ok(())
}
