//! The `ibrod` command line: parse, call the library, report.

use anyhow::Result;
use clap::{Parser, Subcommand};
use ibrod::fluid::gpu::fluid::FftKind;
use ibrod::fluid::{BackendKind, GpuOptions};
use ibrod::output::slug;
use ibrod::run::{Ending, Interrupted, Progress, Session};
use ibrod::scene::{BUILTIN, Scene, check_step_count, num, steps_for};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Instant, SystemTime};

#[derive(Parser)]
#[command(
    name = "ibrod",
    version,
    about = "Elastic rods with twist and bend in a viscous fluid (generalized IB method)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scene: a built-in name (see `ibrod scenes`) or a path to a TOML file.
    Run {
        /// Scene name or file.
        #[arg(default_value = "quick")]
        scene: String,
        /// Output directory (default: ./runs/<scene>-<start time>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Fluid backend: auto takes a hardware GPU if present, else the CPU.
        #[arg(long, value_enum, default_value_t = BackendKind::Auto)]
        backend: BackendKind,
        #[command(flatten)]
        gpu: GpuArgs,
        /// Stop at this simulated time (s) instead of the scene's time.end.
        #[arg(long, conflicts_with = "steps")]
        end: Option<f64>,
        /// Take exactly this many steps.
        #[arg(long)]
        steps: Option<u64>,
        /// Write into a non-empty output directory.
        #[arg(long)]
        force: bool,
    },
    /// Continue a stopped run (Ctrl-C, kill, crash) from its newest checkpoint.
    Resume {
        /// The run directory.
        dir: PathBuf,
        /// Backend for the continuation (default: the one the run used).
        #[arg(long, value_enum)]
        backend: Option<BackendKind>,
        #[command(flatten)]
        gpu: GpuArgs,
    },
    /// Re-render frames from the rod snapshots of a finished run.
    Render {
        /// The run directory.
        dir: PathBuf,
        /// Frame size WIDTHxHEIGHT.
        #[arg(long, default_value = "1280x640", value_parser = parse_size)]
        size: [u32; 2],
        /// Draw D¹ glyphs at the rod points.
        #[arg(long)]
        glyphs: bool,
        /// Azimuth of the oblique (right) view, degrees from −y towards +x.
        #[arg(long, default_value_t = 30.0, allow_hyphen_values = true)]
        azimuth: f64,
        /// Elevation of the oblique view, degrees (|elevation| ≤ 89).
        #[arg(long, default_value_t = 30.0, allow_hyphen_values = true)]
        elevation: f64,
        /// Where to write the PNGs (default: DIR/frames).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Encode a run's frames into an MP4 with ffmpeg.
    Movie {
        /// The run directory.
        dir: PathBuf,
        /// Frames per second.
        #[arg(long, default_value_t = 30, value_parser = clap::value_parser!(u32).range(1..=240))]
        fps: u32,
        /// Output file (default: DIR/movie.mp4).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// List the built-in scenes.
    Scenes,
    /// Version and available backends.
    Info,
    /// Measure ms per step of a backend on a twisted ring at several grid sizes.
    Bench {
        #[arg(long, value_enum, default_value_t = BackendKind::Auto)]
        backend: BackendKind,
        #[command(flatten)]
        gpu: GpuArgs,
        /// Grid sizes N (N³ cells), comma separated.
        #[arg(long, value_delimiter = ',', default_value = "32,64")]
        cells: Vec<usize>,
        /// Rod points per size, comma separated (default: 100·N/32, as in the paper's Table 3).
        #[arg(long, value_delimiter = ',')]
        points: Vec<usize>,
        /// Rings per scene, comma separated: each size is measured with each
        /// count (rings on a lattice, each of radius ≤ 0.3·L/m, the same Δs).
        #[arg(long, value_delimiter = ',', default_value = "1")]
        rings: Vec<usize>,
        /// Timed steps per size (after 3 warm-up steps).
        #[arg(long, default_value_t = 20)]
        steps: usize,
        /// Also write the results as JSON.
        #[arg(long)]
        json: Option<PathBuf>,
        /// Also write the results as Markdown (machine line, command, tables).
        #[arg(long)]
        markdown: Option<PathBuf>,
        /// Replace the section between `<!-- bench:NAME -->` and `<!-- /bench:NAME -->`
        /// of the --markdown file (e.g. README.md) instead of writing the whole file.
        #[arg(long, requires = "markdown")]
        section: Option<String>,
    },
    /// The paper's convergence study (Tables 3 and 4): run a ladder of grids, compare velocities in L².
    Converge {
        /// Grid sizes N (N³ cells), comma separated, each double the previous (16, 32, 64, 128, 256).
        #[arg(long, value_delimiter = ',', default_value = "32,64,128")]
        rungs: Vec<usize>,
        /// Compare the velocity fields at this simulated time (s); the paper uses 40.
        #[arg(long, default_value_t = 40.0)]
        end: f64,
        /// Also compare at these earlier times (s), comma separated and increasing (e.g. 10,20,30): a one-time
        /// difference means little when the rungs' rings are at different stages of their motion.
        #[arg(long, value_delimiter = ',')]
        at: Vec<f64>,
        /// Backends, comma separated: each runs the whole ladder (e.g. cpu,gpu).
        #[arg(long, value_enum, value_delimiter = ',', default_value = "auto")]
        backend: Vec<BackendKind>,
        #[command(flatten)]
        gpu: GpuArgs,
        /// Physical δ width c for every rung (default: the scenes' h₆₄; use 0.3125 with a 16³ rung).
        #[arg(long)]
        delta_width: Option<f64>,
        /// φ of the δ kernel on rungs where c = h/2 (the 4-point φ breaks (37)-(38) there; the hat keeps them).
        #[arg(long, value_enum, default_value = "four-point")]
        coarse_kernel: ibrod::fluid::delta::KernelShape,
        /// The form of u·∇u on every rung (the paper's is upwind, first order in h).
        #[arg(long, value_enum, default_value = "upwind")]
        advection: ibrod::fluid::Advection,
        /// Lift every rung's ring out of its plane by A sin(2s/r0), cm: a seed of the figure-eight mode larger
        /// than the discretisation's own, so the rungs leave the circle together (the paper's ring has none).
        #[arg(long)]
        bend_perturbation: Option<f64>,
        /// Skip the f32 GPU against f64 CPU comparison on the coarsest rung.
        #[arg(long)]
        no_precision: bool,
        /// Directory for converge.json and converge.png (default: ./runs/converge-<start time>).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Run a scene over a grid of parameters, classify each final shape, write a table and a montage.
    Sweep {
        /// Base scene name or file.
        #[arg(default_value = "quick")]
        scene: String,
        /// Intrinsic twists p: e.g. 1..7 or 2,3,5.
        #[arg(long)]
        twists: Option<String>,
        /// Twist-to-bend modulus ratios a3/a: e.g. 1/3,2/3,1,3/2.
        #[arg(long)]
        twist_ratio: Option<String>,
        /// Perturbation amplitudes ε: e.g. 0.1,0.2,0.3,0.4.
        #[arg(long)]
        perturbation: Option<String>,
        /// Any numeric scene key by its path, and its values: e.g.
        /// `--set rod.0.clamp.0.spin=0.5,1,2,4` or `--set fluid.viscosity=0.005,0.01`
        /// (at most two axes in all).
        #[arg(long = "set", value_name = "KEY=LIST")]
        set: Vec<String>,
        /// Simulated time of every case (default: the scene's time.end).
        #[arg(long)]
        end: Option<f64>,
        /// Output directory (default: ./runs/sweep-<scene>); a sweep there is continued.
        #[arg(long)]
        out: Option<PathBuf>,
        #[arg(long, value_enum, default_value_t = BackendKind::Auto)]
        backend: BackendKind,
        #[command(flatten)]
        gpu: GpuArgs,
        /// Use a non-empty directory that holds no earlier sweep.
        #[arg(long)]
        force: bool,
    },
    /// Find the largest stable time step of a scene by short trial runs.
    CheckDt {
        /// Scene name or file.
        #[arg(default_value = "quick")]
        scene: String,
        /// Steps per trial.
        #[arg(long, default_value_t = 400)]
        steps: u64,
        /// Bisections of the stable/unstable bracket.
        #[arg(long, default_value_t = 3)]
        refine: u32,
        #[arg(long, value_enum, default_value_t = BackendKind::Auto)]
        backend: BackendKind,
        #[command(flatten)]
        gpu: GpuArgs,
        /// Also write the trials as JSON.
        #[arg(long)]
        json: Option<PathBuf>,
    },
    /// Run the paper's checks with this code and write VALIDATION.md (about 4.5 hours on 2 cores).
    Validate {
        /// Directory for the runs; completed runs found there are reused.
        #[arg(long, default_value = "runs/validation")]
        work: PathBuf,
        /// The report to write.
        #[arg(long, default_value = "VALIDATION.md")]
        report: PathBuf,
        /// Directory for the report's pictures.
        #[arg(long, default_value = "assets/validation")]
        images: PathBuf,
        /// Every study at toy size (16³, a few steps): checks the pipeline in seconds, not the physics.
        #[arg(long)]
        smoke: bool,
        /// Regenerate only this section of the existing report, in place (between its
        /// `<!-- validate:NAME -->` markers; appended when absent): crossings, table4, open-rods, driven-rods.
        #[arg(long, value_name = "NAME")]
        section: Option<String>,
        #[arg(long, value_enum, default_value_t = BackendKind::Auto)]
        backend: BackendKind,
        #[command(flatten)]
        gpu: GpuArgs,
    },
}

#[derive(clap::Args, Clone)]
struct GpuArgs {
    /// Use the adapter whose name contains this (case-insensitive); also IBROD_ADAPTER.
    #[arg(long)]
    adapter: Option<String>,
    /// GPU FFT implementation.
    #[arg(long, value_enum, default_value_t = FftKind::Auto)]
    fft: FftKind,
    /// Run rhs, the FFT passes and the solve as separate dispatches, not the fused passes the
    /// Stockham FFT runs by default (rhs in the x pass, z with the solve: the same bits; for
    /// comparing their speed).
    #[arg(long)]
    separate_passes: bool,
}

impl GpuArgs {
    fn options(&self) -> GpuOptions {
        GpuOptions {
            adapter: self.adapter.clone(),
            fft: self.fft,
            tuning: if self.separate_passes {
                ibrod::fluid::gpu::fluid::Tuning::SEPARATE
            } else {
                Default::default()
            },
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Run {
            scene,
            out,
            backend,
            gpu,
            end,
            steps,
            force,
        } => run(&scene, out, backend, &gpu.options(), end, steps, force),
        Command::Resume { dir, backend, gpu } => resume(&dir, backend, &gpu.options()),
        Command::Render {
            dir,
            size,
            glyphs,
            azimuth,
            elevation,
            out,
        } => ibrod::studies::movie::rerender(
            &dir,
            out.as_deref(),
            size,
            glyphs,
            (azimuth, elevation),
        )
        .map(|n| println!("ibrod: rendered {n} frames")),
        Command::Movie { dir, fps, out } => {
            let output = out.unwrap_or_else(|| dir.join("movie.mp4"));
            let ffmpeg = std::env::var("IBROD_FFMPEG").unwrap_or_else(|_| "ffmpeg".into());
            ibrod::studies::movie::encode(&dir.join("frames"), &output, fps, &ffmpeg)
                .map(|()| println!("ibrod: wrote {}", output.display()))
        }
        Command::Scenes => {
            scenes();
            Ok(())
        }
        Command::Info => {
            info();
            Ok(())
        }
        Command::Bench {
            backend,
            gpu,
            cells,
            points,
            rings,
            steps,
            json,
            markdown,
            section,
        } => ibrod::studies::bench::run(
            backend,
            &gpu.options(),
            &cells,
            &points,
            &rings,
            steps,
            &ibrod::studies::bench::BenchOutputs {
                json: json.as_deref(),
                markdown: markdown.as_deref(),
                section: section.as_deref(),
            },
        ),
        Command::Converge {
            rungs,
            end,
            at,
            backend,
            gpu,
            delta_width,
            coarse_kernel,
            advection,
            bend_perturbation,
            no_precision,
            out,
        } => ibrod::studies::converge::run(
            &rungs,
            ibrod::studies::converge::Times { end, at: &at },
            &backend,
            &gpu.options(),
            ibrod::studies::converge::Delta {
                width: delta_width,
                coarse_kernel,
                advection,
                bend_perturbation,
            },
            !no_precision,
            &out.unwrap_or_else(|| stamped("converge")),
        )
        .map(|_| ()),
        Command::Sweep {
            scene,
            twists,
            twist_ratio,
            perturbation,
            set,
            end,
            out,
            backend,
            gpu,
            force,
        } => set_axes(&set).and_then(|extra| {
            sweep(
                &scene,
                [
                    (ibrod::studies::sweep::Param::Twists, twists),
                    (ibrod::studies::sweep::Param::TwistRatio, twist_ratio),
                    (ibrod::studies::sweep::Param::Perturbation, perturbation),
                ]
                .into_iter()
                .chain(extra)
                .collect(),
                end,
                out,
                backend,
                &gpu.options(),
                force,
            )
        }),
        Command::CheckDt {
            scene,
            steps,
            refine,
            backend,
            gpu,
            json,
        } => check_dt(
            &scene,
            steps,
            refine,
            backend,
            &gpu.options(),
            json.as_deref(),
        ),
        Command::Validate {
            work,
            report,
            images,
            smoke,
            section,
            backend,
            gpu,
        } => validate(
            work,
            report,
            images,
            smoke,
            section,
            backend,
            &gpu.options(),
        ),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        // Ctrl-C is not an error: the run can go on (exit code 130, as shells expect).
        Err(e) if interrupted(&e) => {
            eprintln!("ibrod: {e:#}");
            ExitCode::from(130)
        }
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn interrupted(e: &anyhow::Error) -> bool {
    e.downcast_ref::<Interrupted>().is_some()
}

/// ./runs/<name>-<start time>: a default output path that never collides
/// with an earlier run's.
fn stamped(name: &str) -> PathBuf {
    let stamp = humantime::format_rfc3339_seconds(SystemTime::now())
        .to_string()
        .replace([':', '-'], "");
    PathBuf::from("runs").join(format!("{name}-{}", stamp.trim_end_matches('Z')))
}

fn parse_size(s: &str) -> Result<[u32; 2], String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("'{s}': expected WIDTHxHEIGHT, e.g. 1280x640"))?;
    let p = |v: &str| {
        v.trim()
            .parse::<u32>()
            .map_err(|_| format!("'{s}': {v} is not a pixel count"))
    };
    let size = [p(w)?, p(h)?];
    if size.iter().any(|&v| !(16..=8192).contains(&v)) {
        return Err(format!("'{s}': width and height must each be in 16..=8192"));
    }
    Ok(size)
}

fn scenes() {
    for (key, text) in BUILTIN {
        match Scene::from_toml(text, key) {
            Ok(s) => println!(
                "{key:<19} {:>4}³  n_r = {:<5} Δt = {:<8} end = {:<6} {}",
                s.domain.cells,
                s.rod.iter().map(|r| r.points).sum::<usize>(),
                s.time.dt,
                s.time.end,
                s.name
            ),
            Err(e) => println!("{key:<19} (invalid: {e})"),
        }
    }
}

fn info() {
    println!("ibrod {}", env!("CARGO_PKG_VERSION"));
    println!("backends:");
    println!(
        "  cpu   f64, rustfft/realfft, {} rayon threads (set RAYON_NUM_THREADS to change)",
        rayon::current_num_threads()
    );
    let adapters = ibrod::device::list_adapters();
    if adapters.is_empty() {
        println!("  gpu   unavailable: {}", ibrod::device::NO_ADAPTER_HELP);
        return;
    }
    println!(
        "  gpu   f32, wgpu; adapters (best first; --adapter NAME or IBROD_ADAPTER picks one):"
    );
    for a in adapters {
        println!("        {}", a.line());
        println!(
            "          max buffer {} MiB, max storage binding {} MiB, {} storage buffers/stage, \
             {} workgroups/dim, {} invocations/group, {} B workgroup memory, timestamps {}",
            a.max_buffer_size >> 20,
            a.max_storage_buffer_binding_size >> 20,
            a.max_storage_buffers_per_shader_stage,
            a.max_compute_workgroups_per_dimension,
            a.max_compute_invocations_per_workgroup,
            a.max_compute_workgroup_storage_size,
            if a.timestamp_queries { "yes" } else { "no" }
        );
        println!("          {}", grid_fit_line(&a));
    }
}

/// How the large GPU grids bind on adapter `a`: bytes per grid and the
/// z-slab split its binding limits need (the card's memory, which wgpu
/// does not report, is checked when a run allocates).
fn grid_fit_line(a: &ibrod::device::AdapterSummary) -> String {
    use ibrod::fluid::gpu::{kernels::GridBuffers, split::Split};
    let limit = a.max_storage_buffer_binding_size.min(a.max_buffer_size);
    let grids: Vec<String> = [256usize, 512, 1024]
        .iter()
        .map(|&n| {
            let bytes = GridBuffers::grid_bytes(n) as f64 / (1u64 << 30) as f64;
            match Split::plan(n, limit, a.max_storage_buffers_per_shader_stage, &a.name) {
                Ok(s) if s.parts == 1 => format!("{n}³ {bytes:.2} GiB whole"),
                Ok(s) => format!("{n}³ {bytes:.2} GiB in {} z-slabs", s.parts),
                Err(_) => match Split::fitting(n, limit) {
                    Ok(s) => format!(
                        "{n}³ {bytes:.2} GiB not bindable ({} z-slabs need {} storage buffers)",
                        s.parts,
                        s.storage_buffers_needed()
                    ),
                    Err(_) => format!("{n}³ {bytes:.2} GiB not bindable"),
                },
            }
        })
        .collect();
    format!(
        "grids ({:.1} B/cell at 512³): {}",
        GridBuffers::bytes_per_cell(512),
        grids.join(", ")
    )
}

fn run(
    scene_arg: &str,
    out: Option<PathBuf>,
    backend: BackendKind,
    gpu: &GpuOptions,
    end: Option<f64>,
    steps: Option<u64>,
    force: bool,
) -> Result<()> {
    let (key, scene) = Scene::load(scene_arg)?;
    let steps = match (steps, end) {
        (Some(n), _) => {
            check_step_count(n, &format!("--steps {n}"))?;
            n
        }
        (None, Some(t)) => {
            if !(t.is_finite() && t > 0.0) {
                anyhow::bail!("--end {}: must be a finite time > 0 s", num(t));
            }
            let n = steps_for(t, scene.time.dt);
            let what = format!("--end {} with time.dt = {} s", num(t), num(scene.time.dt));
            check_step_count(n, &what)?;
            n
        }
        (None, None) => scene.steps(),
    };
    let out = out.unwrap_or_else(|| stamped(&slug(&key)));
    for w in scene.warnings() {
        eprintln!("warning: {w}");
    }
    let mut session = Session::create(&key, &scene, backend, gpu, steps, &out, force)?;
    println!(
        "ibrod: scene '{key}' ({}), {steps} steps on {}",
        scene.name,
        session.sim.backend.describe()
    );
    println!("ibrod: writing to {}", out.display());
    drive(&mut session, steps)
}

/// Continue a stopped run from its newest intact checkpoint, appending to
/// the same outputs.
fn resume(run_dir: &std::path::Path, backend: Option<BackendKind>, gpu: &GpuOptions) -> Result<()> {
    let mut session = Session::resume(run_dir, backend, gpu)?;
    for n in &session.notes {
        eprintln!("warning: {n}");
    }
    let info = &session.info;
    println!(
        "ibrod: resuming '{}' at step {} (t = {} s) to step {} on {}",
        info.scene_key,
        session.sim.step,
        session.sim.time(),
        info.end_step,
        info.backend
    );
    let end = info.end_step;
    drive(&mut session, end)
}

/// Set by Ctrl-C; the time loop checkpoints and stops when it sees it.
static STOP: AtomicBool = AtomicBool::new(false);

/// Ctrl-C sets STOP; a second Ctrl-C (while the checkpoint is written)
/// exits at once.
fn catch_ctrlc() {
    let _ = ctrlc::set_handler(|| {
        if STOP.swap(true, Ordering::SeqCst) {
            std::process::exit(130);
        }
    });
}

/// The time loop with a progress bar (or log lines) and Ctrl-C handling.
fn drive(session: &mut Session, end_step: u64) -> Result<()> {
    catch_ctrlc();
    let first = session.sim.step;
    let interactive = std::io::stderr().is_terminal();
    let bar = interactive.then(|| {
        let b = ProgressBar::new(end_step);
        b.set_position(first);
        b.set_style(
            ProgressStyle::with_template(
                "{bar:30} {pos}/{len} steps  t = {msg} s  {per_sec}  ETA {eta}",
            )
            .expect("valid template"),
        );
        b
    });
    let t0 = Instant::now();
    let mut last_log = Instant::now();
    let mut report = |p: &Progress| {
        if let Some(b) = &bar {
            b.set_position(p.step);
            b.set_message(format!("{:.2}", p.time));
        } else if last_log.elapsed().as_secs_f64() >= 10.0 || p.step == p.steps {
            last_log = Instant::now();
            let rate = (p.step - first) as f64 / t0.elapsed().as_secs_f64().max(1e-9);
            let eta = (p.steps - p.step) as f64 / rate.max(1e-9);
            eprintln!(
                "step {}/{}  t = {:.3} s  {rate:.1} steps/s  ETA {eta:.0} s",
                p.step, p.steps, p.time
            );
        }
    };
    let outcome = session.run(end_step, &STOP, &mut report);
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let info = &session.info;
    let dir = session
        .dir
        .as_ref()
        .map(|d| d.path.display().to_string())
        .unwrap_or_default();
    let drift = info.length_drift.unwrap_or(0.0) * 100.0;
    println!(
        "ibrod: at step {} (t = {:.4} s) after {:.1} s ({:.1} steps/s); rod length changed by {drift:+.3}%",
        info.steps_done, info.time_reached, info.wall_seconds, info.steps_per_second
    );
    println!("ibrod: outputs in {dir}");
    for u in &outcome.unwritten {
        eprintln!("ibrod: could not write {u}");
    }
    if !matches!(outcome.ending, Ending::Completed) {
        eprintln!("ibrod: kept in {dir}:");
        for k in &outcome.kept {
            eprintln!("  {k}");
        }
    }
    if outcome.is_completed() && !outcome.unwritten.is_empty() {
        anyhow::bail!(
            "the run completed but {} output(s) could not be written (listed above)",
            outcome.unwritten.len()
        );
    }
    outcome.into_result()
}

/// `--set KEY=LIST` arguments as sweep axes.
fn set_axes(set: &[String]) -> Result<Vec<(ibrod::studies::sweep::Param, Option<String>)>> {
    set.iter()
        .map(|s| {
            let Some((k, list)) = s.split_once('=') else {
                anyhow::bail!(
                    "--set {s}: write KEY=LIST, e.g. --set fluid.viscosity=0.005,0.01 or --set rod.0.clamp.0.spin=1..4"
                );
            };
            Ok((
                ibrod::studies::sweep::Param::Key(k.trim().to_string()),
                Some(list.to_string()),
            ))
        })
        .collect()
}

fn sweep(
    scene_arg: &str,
    axes: Vec<(ibrod::studies::sweep::Param, Option<String>)>,
    end: Option<f64>,
    out: Option<PathBuf>,
    backend: BackendKind,
    gpu: &GpuOptions,
    force: bool,
) -> Result<()> {
    use ibrod::studies::sweep::{Axis, Plan};
    let (key, scene) = Scene::load(scene_arg)?;
    let axes = axes
        .into_iter()
        .filter_map(|(p, t)| t.map(|t| Axis::parse(p, &t)))
        .collect::<Result<Vec<_>>>()?;
    let plan = Plan::new(&key, scene, axes, end)?;
    let dir = out.unwrap_or_else(|| ibrod::studies::sweep::default_dir(&key));
    catch_ctrlc();
    println!(
        "ibrod: sweep of '{key}', {} case(s) to t = {} s, writing to {}",
        plan.cases().len(),
        plan.end,
        dir.display()
    );
    let mut last_log = Instant::now();
    let mut progress = |label: &str, p: &Progress| {
        if last_log.elapsed().as_secs_f64() >= 15.0 {
            last_log = Instant::now();
            eprintln!("{label}: step {}/{}  t = {:.2} s", p.step, p.steps, p.time);
        }
    };
    match ibrod::studies::sweep::run(&plan, &dir, backend, gpu, force, &STOP, &mut progress) {
        Ok(summary) => {
            print!("{}", ibrod::studies::sweep::report(&summary, &dir));
            let stopped: Vec<&str> = summary
                .cases
                .iter()
                .filter(|c| c.status != "completed")
                .map(|c| c.name.as_str())
                .collect();
            if stopped.is_empty() {
                Ok(())
            } else {
                anyhow::bail!(
                    "{} case(s) stopped before the end: {} (see their run.json)",
                    stopped.len(),
                    stopped.join(", ")
                )
            }
        }
        Err(e) if interrupted(&e) => {
            eprintln!(
                "ibrod: run the same command again to continue the sweep in {}",
                dir.display()
            );
            Err(e)
        }
        Err(e) => Err(e),
    }
}

fn check_dt(
    scene_arg: &str,
    steps: u64,
    refine: u32,
    backend: BackendKind,
    gpu: &GpuOptions,
    json: Option<&std::path::Path>,
) -> Result<()> {
    let (key, scene) = Scene::load(scene_arg)?;
    println!(
        "ibrod: trial runs of '{key}' ({}³, {} points), {steps} steps each, from Δt = {} s",
        scene.domain.cells,
        scene.rod.iter().map(|r| r.points).sum::<usize>(),
        scene.time.dt
    );
    ibrod::studies::checkdt::print_trial_header();
    let outcome = ibrod::studies::checkdt::search(
        &scene,
        steps,
        refine,
        backend,
        gpu,
        &mut ibrod::studies::checkdt::print_trial,
    )?;
    println!("{}", ibrod::studies::checkdt::verdict(&outcome, steps));
    if let Some(path) = json {
        std::fs::write(path, serde_json::to_string_pretty(&outcome)? + "\n")
            .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", path.display()))?;
        println!("wrote {}", path.display());
    }
    Ok(())
}

fn validate(
    work: PathBuf,
    report: PathBuf,
    images: PathBuf,
    smoke: bool,
    section: Option<String>,
    backend: BackendKind,
    gpu: &GpuOptions,
) -> Result<()> {
    use ibrod::studies::validate::{Budget, Paths};
    let paths = Paths {
        work,
        report,
        images,
    };
    ibrod::studies::validate::check_paths(&paths)?;
    let budget = if smoke {
        Budget::smoke()
    } else {
        Budget::full()
    };
    if let Some(name) = section {
        ibrod::studies::validate::run_section(&name, &paths, &budget, backend, gpu)?;
        println!("ibrod: wrote section {name} of {}", paths.report.display());
        return Ok(());
    }
    catch_ctrlc();
    match ibrod::studies::validate::run(&paths, &budget, backend, gpu, &STOP) {
        Ok(_) => {
            println!("ibrod: wrote {}", paths.report.display());
            Ok(())
        }
        Err(e) if interrupted(&e) => {
            eprintln!(
                "ibrod: run the same command again to continue; completed runs in {} are reused",
                paths.work.display()
            );
            Err(e)
        }
        Err(e) => Err(e),
    }
}
