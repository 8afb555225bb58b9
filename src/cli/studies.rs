//! The commands built on many runs: bench, converge, sweep, check-dt.

use super::{BackendArgs, CONTROL, GpuArgs, catch_signals, in_loop, interrupted, stamped};
use crate::fluid::{Advection, BackendKind, delta::KernelShape};
use crate::run::Progress;
use crate::scene::Scene;
use crate::studies::{bench, checkdt, converge, sweep};
use anyhow::{Context, Result};
use std::path::PathBuf;
use std::time::Instant;

#[derive(clap::Args)]
pub struct BenchArgs {
    #[command(flatten)]
    backend: BackendArgs,
    /// Grid sizes N (N³ cells), comma separated.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "32,64",
        allow_negative_numbers = true
    )]
    cells: Vec<usize>,
    /// Rod points per size, comma separated (default: 100·N/32, as in the paper's Table 3).
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
    points: Vec<usize>,
    /// Rings per scene, comma separated: each size is measured with each
    /// count (rings on a lattice, each of radius ≤ 0.3·L/m, the same Δs).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "1",
        allow_negative_numbers = true
    )]
    rings: Vec<usize>,
    /// Timed steps per size (after 3 warm-up steps).
    #[arg(long, default_value_t = 20, allow_negative_numbers = true)]
    steps: usize,
    /// Also measure each size with thermal noise (`[thermal]`): with inertia
    /// (ρ > 0, Crank–Nicolson) and in the Stokes limit (ρ = 0, with the
    /// drift's two probe solves), next to the deterministic step.
    #[arg(long)]
    thermal: bool,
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
}

impl BenchArgs {
    pub fn exec(self) -> Result<()> {
        bench::run(
            &self.backend.backend(),
            &self.cells,
            &self.points,
            &self.rings,
            if self.thermal {
                &[
                    bench::Regime::Deterministic,
                    bench::Regime::ThermalInertial,
                    bench::Regime::ThermalStokes,
                ]
            } else {
                &[bench::Regime::Deterministic]
            },
            self.steps,
            &bench::BenchOutputs {
                json: self.json.as_deref(),
                markdown: self.markdown.as_deref(),
                section: self.section.as_deref(),
            },
        )
    }
}

#[derive(clap::Args)]
pub struct ConvergeArgs {
    /// Grid sizes N (N³ cells), comma separated, each double the previous (16, 32, 64, 128, 256).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "32,64,128",
        allow_negative_numbers = true
    )]
    rungs: Vec<usize>,
    /// Compare the velocity fields at this simulated time (s); the paper uses 40.
    #[arg(long, default_value_t = 40.0, allow_negative_numbers = true)]
    end: f64,
    /// Also compare at these earlier times (s), comma separated and increasing (e.g. 10,20,30): a one-time
    /// difference means little when the rungs' rings are at different stages of their motion.
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
    at: Vec<f64>,
    /// Backends, comma separated: each runs the whole ladder (e.g. cpu,gpu).
    #[arg(long, value_enum, value_delimiter = ',', default_value = "auto")]
    backend: Vec<BackendKind>,
    #[command(flatten)]
    gpu: GpuArgs,
    /// Physical δ width c for every rung (default: the scenes' h₆₄; use 0.3125 with a 16³ rung).
    #[arg(long, allow_negative_numbers = true)]
    delta_width: Option<f64>,
    /// φ of the δ kernel on rungs where c = h/2 (the 4-point φ breaks (37)-(38) there; the hat keeps them).
    #[arg(long, value_enum, default_value = "four-point")]
    coarse_kernel: KernelShape,
    /// The form of u·∇u on every rung (the paper's is upwind, first order in h).
    #[arg(long, value_enum, default_value = "upwind")]
    advection: Advection,
    /// Lift every rung's ring out of its plane by A sin(2s/r0), cm: a seed of the figure-eight mode larger
    /// than the discretisation's own, so the rungs leave the circle together (the paper's ring has none).
    #[arg(long, allow_negative_numbers = true)]
    bend_perturbation: Option<f64>,
    /// Skip the f32 GPU against f64 CPU comparison on the coarsest rung.
    #[arg(long)]
    no_precision: bool,
    /// Directory for converge.json and converge.png (default: ./runs/converge-<start time>).
    #[arg(long)]
    out: Option<PathBuf>,
}

impl ConvergeArgs {
    pub fn exec(self) -> Result<()> {
        let gpu = self.gpu.options();
        let backends: Vec<_> = self
            .backend
            .iter()
            .map(|&kind| crate::fluid::Backend {
                kind,
                gpu: gpu.clone(),
            })
            .collect();
        converge::run(
            &self.rungs,
            converge::Times {
                end: self.end,
                at: &self.at,
            },
            &backends,
            converge::Delta {
                width: self.delta_width,
                coarse_kernel: self.coarse_kernel,
                advection: self.advection,
                bend_perturbation: self.bend_perturbation,
            },
            !self.no_precision,
            &self.out.unwrap_or_else(|| stamped("converge")),
        )
        .map(|_| ())
    }
}

#[derive(clap::Args)]
pub struct SweepArgs {
    /// Base scene name or file.
    #[arg(default_value = "quick")]
    scene: String,
    /// Intrinsic twists p: e.g. 1..7 or 2,3,5.
    #[arg(long, allow_hyphen_values = true)]
    twists: Option<String>,
    /// Twist-to-bend modulus ratios a3/a: e.g. 1/3,2/3,1,3/2.
    #[arg(long, allow_hyphen_values = true)]
    twist_ratio: Option<String>,
    /// Perturbation amplitudes ε: e.g. 0.1,0.2,0.3,0.4.
    #[arg(long, allow_hyphen_values = true)]
    perturbation: Option<String>,
    /// Any numeric scene key by its path, and its values: e.g.
    /// `--set rod.0.clamp.0.spin=0.5,1,2,4` or `--set fluid.viscosity=0.005,0.01`
    /// (at most two axes in all).
    #[arg(long = "set", value_name = "KEY=LIST")]
    set: Vec<String>,
    /// Simulated time of every case (default: the scene's time.end).
    #[arg(long, allow_negative_numbers = true)]
    end: Option<f64>,
    /// Output directory (default: ./runs/sweep-<scene>); a sweep there is continued.
    #[arg(long)]
    out: Option<PathBuf>,
    #[command(flatten)]
    backend: BackendArgs,
    /// Use a non-empty directory that holds no earlier sweep.
    #[arg(long)]
    force: bool,
    /// Check every case and write the plan (sweep.json) and each case's
    /// scene (scenes/<case>.toml) into --out; run nothing.
    #[arg(long, conflicts_with_all = ["case", "collect"])]
    plan: bool,
    /// Run one case of the planned sweep in --out (its index or name) into
    /// its own directory, resuming from its checkpoint; default: the job
    /// array's SLURM_ARRAY_TASK_ID when no axes are given.
    #[arg(long, value_name = "K", conflicts_with = "collect")]
    case: Option<String>,
    /// Gather the planned sweep in --out from its case directories:
    /// summary.csv, summary.md, sweep.json's results, montage.png; exits
    /// non-zero naming every case missing or failed.
    #[arg(long)]
    collect: bool,
    /// Cases to run at once on this machine (the one-command sweep).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..=64))]
    jobs: u64,
    /// With the plan, write DIR/sweep.sbatch (a Slurm job array over the
    /// cases) and DIR/collect.sbatch (the collection after it).
    #[arg(long, conflicts_with_all = ["case", "collect"])]
    slurm: bool,
    /// Submit both with sbatch (the collection `afterany` the array) and
    /// print their job ids; implies --slurm.
    #[arg(long, conflicts_with_all = ["case", "collect"])]
    submit: bool,
    /// Array tasks running at once (`--array=0-(n-1)%M`).
    #[arg(long, value_name = "M", value_parser = clap::value_parser!(u64).range(1..))]
    max_parallel: Option<u64>,
    /// Slurm partition of the array and the collection.
    #[arg(long)]
    partition: Option<String>,
    /// Slurm time limit of each task (`30`, `2:00:00`, `1-0`).
    #[arg(long, value_name = "LIMIT")]
    time: Option<String>,
    /// GPUs per array task (sbatch --gpus-per-task).
    #[arg(long, value_name = "G", value_parser = clap::value_parser!(u64).range(1..))]
    gpus_per_task: Option<u64>,
    /// CPUs per array task (sbatch --cpus-per-task).
    #[arg(long, value_name = "C", value_parser = clap::value_parser!(u64).range(1..))]
    cpus_per_task: Option<u64>,
    /// Seconds before a task's time limit at which it checkpoints and
    /// requeues itself.
    #[arg(long, value_name = "S", default_value_t = 120, value_parser = clap::value_parser!(u64).range(1..=65535))]
    signal_lead: u64,
}

impl SweepArgs {
    /// `--set KEY=LIST` as (KEY, LIST), refused by form before the scene
    /// is read.
    fn set_pairs(&self) -> Result<Vec<(String, String)>> {
        self.set
            .iter()
            .map(|s| match s.split_once('=') {
                Some((k, list)) => Ok((k.trim().to_string(), list.to_string())),
                None => anyhow::bail!(
                    "--set {s}: write KEY=LIST, e.g. --set fluid.viscosity=0.005,0.01 or --set rod.0.clamp.0.spin=1..4"
                ),
            })
            .collect()
    }

    /// The axes in the order the flags name them: the three named ones,
    /// then each `--set`.
    fn axes(&self, sets: Vec<(String, String)>) -> Result<Vec<sweep::Axis>> {
        let named = [
            (sweep::Param::Twists, self.twists.clone()),
            (sweep::Param::TwistRatio, self.twist_ratio.clone()),
            (sweep::Param::Perturbation, self.perturbation.clone()),
        ];
        named
            .into_iter()
            .filter_map(|(p, t)| t.map(|t| (p, t)))
            .chain(sets.into_iter().map(|(k, l)| (sweep::Param::Key(k), l)))
            .map(|(p, t)| sweep::Axis::parse(p, &t))
            .collect()
    }

    /// Whether any axis is given.
    fn has_axes(&self) -> bool {
        self.twists.is_some()
            || self.twist_ratio.is_some()
            || self.perturbation.is_some()
            || !self.set.is_empty()
    }

    /// The planned sweep's directory, which --case and --collect need.
    fn planned_dir(&self, what: &str) -> Result<PathBuf> {
        self.out.clone().ok_or_else(|| {
            anyhow::anyhow!("{what} needs --out DIR, the directory of the planned sweep (ibrod sweep … --out DIR --plan)")
        })
    }

    pub fn exec(self) -> Result<()> {
        let array_task = std::env::var("SLURM_ARRAY_TASK_ID")
            .ok()
            .filter(|v| !v.trim().is_empty());
        let case = match (&self.case, array_task) {
            (Some(k), _) => Some(k.clone()),
            (None, Some(t)) if !self.has_axes() && !self.plan && !self.collect => Some(t),
            _ => None,
        };
        if let Some(k) = case {
            return self.run_case(&k);
        }
        if self.collect {
            return self.collect();
        }
        let sets = self.set_pairs()?;
        let (key, scene) = Scene::load(&self.scene)?;
        let axes = self.axes(sets)?;
        let plan = sweep::Plan::new(&key, scene, axes, self.end)?;
        let dir = self.out.clone().unwrap_or_else(|| sweep::default_dir(&key));
        self.check_slurm_flags()?;
        if self.plan || self.slurm || self.submit {
            // Rod files are relative to the scene file's folder.
            let path = std::path::Path::new(&self.scene);
            let base_dir = if path.exists() {
                path.parent().map(PathBuf::from).unwrap_or_default()
            } else {
                PathBuf::new()
            };
            let base_dir = if base_dir.as_os_str().is_empty() {
                PathBuf::from(".")
            } else {
                base_dir
            };
            let s = sweep::cases::plan_dir(&plan, &dir, &base_dir, self.force)?;
            println!(
                "ibrod: planned the sweep of '{key}' in {}: {} case(s) to t = {} s",
                dir.display(),
                s.planned.len(),
                plan.end
            );
            for p in &s.planned {
                println!("  {:>3}  {}  ({})", p.index, p.name, p.scene);
            }
            if !(self.slurm || self.submit) {
                println!(
                    "ibrod: run each with `ibrod sweep --out {} --case K` (K = 0..{}), then `ibrod sweep --out {} --collect`",
                    dir.display(),
                    s.planned.len().saturating_sub(1),
                    dir.display()
                );
                return Ok(());
            }
            let (array, collect) = sweep::cases::write_slurm(&dir, &s, &self.slurm_options()?)?;
            println!("ibrod: wrote {} and {}", array.display(), collect.display());
            if self.submit {
                let (a, c) = sweep::cases::submit(&array, &collect)?;
                println!(
                    "ibrod: submitted the array as job {a} and the collection as job {c} (afterany:{a})"
                );
                println!(
                    "ibrod: watch with `squeue -j {a},{c}`; logs in {}; results in {}/summary.md",
                    dir.join("logs").display(),
                    dir.display()
                );
            } else {
                println!(
                    "ibrod: submit with `sbatch --dependency=afterany:$(sbatch --parsable {}) {}`",
                    array.display(),
                    collect.display()
                );
            }
            return Ok(());
        }
        catch_signals();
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
        let backend = self.backend.backend();
        let jobs = self.jobs as usize;
        match in_loop(|| {
            sweep::run_jobs(
                &plan,
                &dir,
                &backend,
                self.force,
                jobs,
                &CONTROL,
                &mut progress,
            )
        }) {
            Ok(summary) => {
                print!("{}", sweep::report(&summary, &dir));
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
            Err(e) if interrupted(&e).is_some() => {
                eprintln!(
                    "ibrod: run the same command again to continue the sweep in {}",
                    dir.display()
                );
                Err(e)
            }
            Err(e) => Err(e),
        }
    }
}

impl SweepArgs {
    /// `--case K`: one case of the planned sweep, with the run's signals
    /// (SIGTERM and SIGINT checkpoint and stop; SIGUSR1 checkpoints and
    /// goes on).
    fn run_case(&self, key: &str) -> Result<()> {
        let dir = self.planned_dir("--case")?;
        catch_signals();
        let backend = self.backend.backend();
        let mut last_log = Instant::now();
        let mut progress = |p: &Progress| {
            if last_log.elapsed().as_secs_f64() >= 15.0 {
                last_log = Instant::now();
                eprintln!("step {}/{}  t = {:.2} s", p.step, p.steps, p.time);
            }
        };
        let (p, done) =
            in_loop(|| sweep::cases::run_case(&dir, key, &backend, &CONTROL, &mut progress))?;
        let case_dir = dir.join(&p.name);
        match done {
            sweep::cases::CaseDone::AlreadyDone(status) => {
                println!(
                    "ibrod: case {} ({}) already ended ({status}) in {}; left as it is",
                    p.index,
                    p.name,
                    case_dir.display()
                );
                Ok(())
            }
            sweep::cases::CaseDone::Ran(outcome) => {
                for u in &outcome.unwritten {
                    eprintln!("ibrod: could not write {u}");
                }
                let r = outcome.into_result();
                match &r {
                    Ok(()) => println!(
                        "ibrod: case {} ({}) completed in {}",
                        p.index,
                        p.name,
                        case_dir.display()
                    ),
                    Err(e) if interrupted(e).is_some() => eprintln!(
                        "ibrod: case {} ({}) stopped with a checkpoint; the same command resumes it",
                        p.index, p.name
                    ),
                    Err(_) => {}
                }
                r
            }
        }
    }

    /// The job scripts' flags do nothing without --slurm: refused, not
    /// ignored; a time limit is checked for sbatch's forms here, before
    /// anything is written.
    fn check_slurm_flags(&self) -> Result<()> {
        let given: Vec<&str> = [
            ("--max-parallel", self.max_parallel.is_some()),
            ("--partition", self.partition.is_some()),
            ("--time", self.time.is_some()),
            ("--gpus-per-task", self.gpus_per_task.is_some()),
            ("--cpus-per-task", self.cpus_per_task.is_some()),
        ]
        .into_iter()
        .filter_map(|(f, on)| on.then_some(f))
        .collect();
        if !(given.is_empty() || self.slurm || self.submit) {
            anyhow::bail!(
                "{} only shape the Slurm job scripts: add --slurm (write them) or --submit (write and submit them)",
                given.join(", ")
            );
        }
        if let Some(t) = &self.time {
            let ok = !t.is_empty()
                && t.chars()
                    .all(|c| c.is_ascii_digit() || c == ':' || c == '-')
                && t.split([':', '-']).all(|p| !p.is_empty());
            anyhow::ensure!(
                ok,
                "--time {}: a Slurm time limit is minutes, MM:SS, HH:MM:SS, D-HH, D-HH:MM or D-HH:MM:SS (e.g. 30, 2:00:00, 1-0)",
                crate::scene::text_echo(t)
            );
        }
        if let Some(p) = &self.partition {
            anyhow::ensure!(
                !p.is_empty()
                    && p.chars()
                        .all(|c| c.is_ascii_alphanumeric() || "_-.,".contains(c)),
                "--partition {}: a partition name is letters, digits, '_', '-', '.' (several with ',')",
                crate::scene::text_echo(p)
            );
        }
        Ok(())
    }

    /// The job scripts' settings from the flags: this ibrod, its backend.
    fn slurm_options(&self) -> Result<sweep::cases::SlurmOptions> {
        use clap::ValueEnum;
        let b = &self.backend;
        let name = |v: Option<clap::builder::PossibleValue>| v.map(|p| p.get_name().to_string());
        let mut args = vec!["--backend".to_string()];
        args.extend(name(b.backend.to_possible_value()));
        if let Some(a) = &b.gpu.adapter {
            args.extend(["--adapter".to_string(), a.clone()]);
        }
        args.push("--fft".into());
        args.extend(name(b.gpu.fft.to_possible_value()));
        if b.gpu.separate_passes {
            args.push("--separate-passes".into());
        }
        Ok(sweep::cases::SlurmOptions {
            max_parallel: self.max_parallel,
            partition: self.partition.clone(),
            time: self.time.clone(),
            gpus_per_task: self.gpus_per_task,
            cpus_per_task: self.cpus_per_task,
            signal_lead: self.signal_lead,
            ibrod: std::env::current_exe()
                .context("cannot find this ibrod's path for the job scripts")?,
            backend_args: args,
        })
    }

    /// `--collect`: the summary of the planned sweep's case directories.
    fn collect(&self) -> Result<()> {
        let dir = self.planned_dir("--collect")?;
        let c = sweep::cases::collect(&dir)?;
        print!("{}", sweep::report(&c.summary, &dir));
        if c.missing.is_empty() {
            return Ok(());
        }
        for (name, why) in &c.missing {
            eprintln!("  {name}: {why}");
        }
        anyhow::bail!(
            "{} of {} case(s) missing or failed (listed above); run them with --case and collect again",
            c.missing.len(),
            c.summary.planned.len()
        )
    }
}

#[derive(clap::Args)]
pub struct CheckDtArgs {
    /// Scene name or file.
    #[arg(default_value = "quick")]
    scene: String,
    /// Steps per trial.
    #[arg(long, default_value_t = 400, allow_negative_numbers = true)]
    steps: u64,
    /// Bisections of the stable/unstable bracket.
    #[arg(long, default_value_t = 3, allow_negative_numbers = true)]
    refine: u32,
    #[command(flatten)]
    backend: BackendArgs,
    /// Also write the trials as JSON.
    #[arg(long)]
    json: Option<PathBuf>,
}

impl CheckDtArgs {
    pub fn exec(self) -> Result<()> {
        let (key, scene) = Scene::load(&self.scene)?;
        let steps = self.steps;
        println!(
            "ibrod: trial runs of '{key}' ({}³, {} points), {steps} steps each, from Δt = {} s",
            scene.domain.cells,
            scene.rod.iter().map(|r| r.points).sum::<usize>(),
            scene.time.dt
        );
        println!("{}", checkdt::trial_header());
        let outcome = checkdt::search(
            &scene,
            steps,
            self.refine,
            &self.backend.backend(),
            &mut |t| println!("{}", checkdt::trial_row(t)),
        )?;
        println!("{}", checkdt::verdict(&outcome, steps));
        if let Some(path) = &self.json {
            std::fs::write(path, serde_json::to_string_pretty(&outcome)? + "\n")
                .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", path.display()))?;
            println!("wrote {}", path.display());
        }
        Ok(())
    }
}
