//! `ibrod bench`: ms per step of a backend on the paper's ring at several
//! grid sizes, printed as a table (and JSON), next to the time of the six
//! 3D real FFTs a step needs — the floor a step cannot go below.

use crate::backend::{BackendKind, create};
use crate::scene::{BUILTIN, Scene};
use crate::sim::Simulation;
use anyhow::{Context, Result};
use serde::Serialize;
use std::path::Path;
use std::time::Instant;

#[derive(Clone, Debug, Serialize)]
pub struct BenchRow {
    pub cells: usize,
    pub points: usize,
    pub backend: String,
    pub steps: usize,
    pub median_ms_per_step: f64,
    pub min_ms_per_step: f64,
    pub steps_per_second: f64,
    /// Median time of the six 3D real FFTs of one step on the same machine.
    pub six_ffts_ms: f64,
    /// median step / six FFTs.
    pub step_over_ffts: f64,
}

#[derive(Clone, Debug, Serialize)]
pub struct BenchReport {
    pub ibrod_version: String,
    pub machine: String,
    pub rows: Vec<BenchRow>,
}

/// The benchmark scene at N³: the convergence-study ring (p = 3, ε = 0.1,
/// a = a3 = 0.3), with δ width h and the requested number of points.
pub fn scene_for(cells: usize, points: usize) -> Result<Scene> {
    let base = BUILTIN
        .iter()
        .find(|(k, _)| *k == "converge-64")
        .expect("built-in")
        .1;
    let mut s = Scene::from_toml(base, "converge-64")?;
    s.domain.cells = cells;
    s.rod[0].points = points;
    s.rod[0].delta_width = None;
    s.time.dt = 0.01;
    s.validate().map_err(|p| {
        anyhow::anyhow!(
            "benchmark scene at {cells}³ with {points} points: {}",
            p.join("; ")
        )
    })?;
    Ok(s)
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

pub fn run(
    kind: BackendKind,
    cells: &[usize],
    points: &[usize],
    steps: usize,
    json: Option<&Path>,
) -> Result<()> {
    if steps == 0 {
        anyhow::bail!("--steps 0: need at least one timed step");
    }
    if !points.is_empty() && points.len() != cells.len() {
        anyhow::bail!(
            "--points has {} values but --cells has {}; give one per size or none",
            points.len(),
            cells.len()
        );
    }
    let machine = machine_description();
    println!("ibrod bench on {machine}");
    println!(
        "{:>6} {:>7} {:>28} {:>12} {:>12} {:>10} {:>12} {:>10}",
        "cells", "points", "backend", "ms/step", "min ms", "steps/s", "6 FFTs ms", "step/FFTs"
    );
    let mut rows = Vec::new();
    for (i, &n) in cells.iter().enumerate() {
        let np = points.get(i).copied().unwrap_or((100 * n / 32).max(8));
        let scene = scene_for(n, np)?;
        let backend = create(kind, &scene)?;
        let name = backend.describe();
        let mut sim = Simulation::new(&scene, backend);
        for _ in 0..3 {
            sim.step().context("warm-up step")?;
        }
        let mut times = Vec::with_capacity(steps);
        for _ in 0..steps {
            let t = Instant::now();
            sim.step().context("timed step")?;
            times.push(t.elapsed().as_secs_f64() * 1e3);
        }
        let min = times.iter().copied().fold(f64::INFINITY, f64::min);
        let med = median(&mut times);
        let ffts = crate::fluid::spectral::time_six_ffts_ms(scene.grid(), steps.clamp(3, 20));
        let row = BenchRow {
            cells: n,
            points: np,
            backend: name,
            steps,
            median_ms_per_step: med,
            min_ms_per_step: min,
            steps_per_second: 1e3 / med,
            six_ffts_ms: ffts,
            step_over_ffts: med / ffts,
        };
        println!(
            "{:>6} {:>7} {:>28} {:>12.3} {:>12.3} {:>10.1} {:>12.3} {:>10.2}",
            row.cells,
            row.points,
            row.backend,
            row.median_ms_per_step,
            row.min_ms_per_step,
            row.steps_per_second,
            row.six_ffts_ms,
            row.step_over_ffts
        );
        rows.push(row);
    }
    if let Some(path) = json {
        let report = BenchReport {
            ibrod_version: env!("CARGO_PKG_VERSION").into(),
            machine,
            rows,
        };
        std::fs::write(path, serde_json::to_string_pretty(&report)? + "\n")
            .with_context(|| format!("cannot write {}", path.display()))?;
        println!("wrote {}", path.display());
    }
    Ok(())
}

/// CPU model and core count, for the table's heading.
pub fn machine_description() -> String {
    let model = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string())
        })
        .unwrap_or_else(|| std::env::consts::ARCH.to_string());
    let cores = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    format!("{model}, {cores} cores")
}
