//! `ibrod bench`: ms per step of a backend on the paper's ring at several
//! grid sizes, printed as a table (and JSON), next to the time of the six
//! 3D real FFTs a step needs — the floor a step cannot go below.

use crate::fluid::{BackendKind, GpuOptions, create};
use crate::scene::{BUILTIN, Scene};
use crate::run::Simulation;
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
    /// Host time of the rod loads (40)-(52) alone, part of every step.
    pub rod_loads_ms: f64,
    /// Median time of the six 3D real FFTs of one step with the CPU
    /// backend's plans on this machine (the CPU step's floor).
    pub cpu_six_ffts_ms: f64,
    /// Bytes a step must move through grid memory (DESIGN.md §4).
    pub bytes_per_step: u64,
    /// bytes_per_step / median step time.
    pub effective_gb_per_s: f64,
    /// Device time per phase of the median-ranked step (GPU with timestamps).
    pub phases_ms: Vec<(String, f64)>,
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
    gpu: &GpuOptions,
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
    let mut rows = Vec::new();
    for (i, &n) in cells.iter().enumerate() {
        let np = points.get(i).copied().unwrap_or((100 * n / 32).max(8));
        let scene = scene_for(n, np)?;
        let mut backend = create(kind, &scene, gpu)?;
        let name = backend.describe();
        let profiled = backend.enable_profiling().is_ok();
        let bytes = backend.bytes_per_step();
        let mut sim = Simulation::new(&scene, backend);
        for _ in 0..3 {
            sim.step().context("warm-up step")?;
        }
        let mut times = Vec::with_capacity(steps);
        let mut phases: Vec<Vec<(String, f64)>> = Vec::with_capacity(steps);
        for _ in 0..steps {
            let t = Instant::now();
            sim.step().context("timed step")?;
            times.push(t.elapsed().as_secs_f64() * 1e3);
            if profiled {
                phases.push(sim.backend.phase_times());
            }
        }
        let min = times.iter().copied().fold(f64::INFINITY, f64::min);
        let mut sorted = times.clone();
        let med = median(&mut sorted);
        // The phases of the step whose time is the median.
        let mid = times
            .iter()
            .position(|&t| t == sorted[sorted.len() / 2])
            .unwrap_or(0);
        let phases_ms = phases.get(mid).cloned().unwrap_or_default();
        let mut loads = sim.rod.loads();
        let t = Instant::now();
        for _ in 0..steps {
            sim.rod.loads_into(&mut loads);
        }
        let rod_loads_ms = t.elapsed().as_secs_f64() * 1e3 / steps as f64;
        let ffts = crate::fluid::cpu::spectral::time_six_ffts_ms(scene.grid(), steps.clamp(3, 20));
        rows.push(BenchRow {
            cells: n,
            points: np,
            backend: name,
            steps,
            median_ms_per_step: med,
            min_ms_per_step: min,
            steps_per_second: 1e3 / med,
            rod_loads_ms,
            cpu_six_ffts_ms: ffts,
            bytes_per_step: bytes,
            effective_gb_per_s: bytes as f64 / (med * 1e-3) / 1e9,
            phases_ms,
        });
    }
    let mut backends: Vec<&str> = rows.iter().map(|r| r.backend.as_str()).collect();
    backends.dedup();
    for b in backends {
        println!("backend: {b}");
    }
    println!(
        "{:>6} {:>7} {:>10} {:>10} {:>9} {:>10} {:>12} {:>10} {:>9}",
        "cells",
        "points",
        "ms/step",
        "min ms",
        "steps/s",
        "loads ms",
        "CPU 6FFT ms",
        "MB/step",
        "GB/s"
    );
    for r in &rows {
        println!(
            "{:>6} {:>7} {:>10.3} {:>10.3} {:>9.1} {:>10.3} {:>12.3} {:>10.1} {:>9.2}",
            r.cells,
            r.points,
            r.median_ms_per_step,
            r.min_ms_per_step,
            r.steps_per_second,
            r.rod_loads_ms,
            r.cpu_six_ffts_ms,
            r.bytes_per_step as f64 / 1e6,
            r.effective_gb_per_s
        );
    }
    if rows.iter().any(|r| !r.phases_ms.is_empty()) {
        println!("device time per phase (ms, timestamp queries):");
        for r in rows.iter().filter(|r| !r.phases_ms.is_empty()) {
            let parts: Vec<String> = r
                .phases_ms
                .iter()
                .map(|(k, v)| format!("{k} {v:.3}"))
                .collect();
            let total: f64 = r.phases_ms.iter().map(|(_, v)| v).sum();
            println!(
                "  {:>4}³: {}  (sum {total:.3}; rest of the step is upload, read-back and host)",
                r.cells,
                parts.join(", ")
            );
        }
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
