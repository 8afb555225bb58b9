//! The whole report (`ibrod-validation`): run the paper's quantitative checks with the current
//! code and write VALIDATION.md with the measured numbers and pictures:
//! Michell's stability boundary (Figure 7), the Figure 3 relaxation, the
//! Figure 4/5/6 final shapes, the Figure 8 ε intervals, the Figure 9
//! self-crossing, the length drift of every run, the convergence ratios and
//! speed against error. Runs go to a work directory; a run found there
//! completed with the same scene is reused, so an interrupted validation
//! continues where it stopped.

use crate::budget::Budget;
use crate::crossings;
use crate::driven;
use crate::open_rods;
use crate::report;
use crate::table4;
use anyhow::{Context, Result, bail};
use ibrod::fluid::{Backend, BackendKind};
use ibrod::output::{files_by_step, read_rod_csv};
use ibrod::render::{Frame, Renderer, RodView};
use ibrod::run::Control;
use ibrod::run::Progress;
use ibrod::scene::Scene;
use ibrod::studies::converge;
use ibrod::studies::sweep::{self, Axis, CaseResult, Final, Param, Plan, State};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Where things go.
pub struct Paths {
    /// Run directories.
    pub work: PathBuf,
    /// The report.
    pub report: PathBuf,
    /// Its pictures (linked relative to the report).
    pub images: PathBuf,
}

/// The machine, for the report's header: CPU and cores (as `ibrod bench`
/// names them), memory and the first GPU adapter.
pub fn machine() -> String {
    let mem = std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("MemTotal"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|kb| kb.parse::<f64>().ok())
        })
        .map_or("unknown memory".into(), |kb| {
            format!("{:.0} GiB", kb / 1024.0 / 1024.0)
        });
    let adapters = ibrod::device::list_adapters();
    let gpu = adapters
        .first()
        .map_or("no GPU adapter".into(), |a| a.line());
    format!(
        "{}, {mem}; GPU adapter: {gpu}",
        ibrod::studies::bench::machine_description()
    )
}

struct Ctx<'a> {
    paths: &'a Paths,
    budget: &'a Budget,
    backend: &'a Backend,
    stop: &'a Control,
    /// Every run: (name, case).
    runs: Vec<(String, CaseResult)>,
    /// One line per check for the summary at the top: (agrees with the
    /// paper, or None for a measurement without a pass mark; text).
    verdicts: Vec<(Option<bool>, String)>,
    /// The lines of the sections `--section` regenerates, by section, so
    /// the summary marks them and a regenerated section replaces its own.
    section_verdicts: Vec<(&'static str, Vec<report::Verdict>)>,
    renderer: Option<Renderer>,
    _render_ctx: Option<ibrod::device::GpuContext>,
}

impl Ctx<'_> {
    fn scene(&self, key: &str, end: f64) -> Result<Scene> {
        let mut s = report::builtin(key, Some(end), self.budget.cells)?;
        s.output.rod_every = ibrod::scene::steps_for(end, s.time.dt).div_ceil(20).max(1);
        Ok(s)
    }

    /// Run (or reuse) a built-in scene; stops other than Ctrl-C are results.
    fn run(&mut self, key: &str, scene: &Scene) -> Result<(CaseResult, Final)> {
        let dir = self.paths.work.join(key);
        log::info!(
            "validate: {key} to t = {} s in {}",
            scene.time.end,
            dir.display()
        );
        let t0 = Instant::now();
        let mut last = Instant::now();
        let mut progress = |p: &Progress| {
            if last.elapsed().as_secs_f64() >= 30.0 {
                last = Instant::now();
                log::info!("  {key}: step {}/{} t = {:.1} s", p.step, p.steps, p.time);
            }
        };
        let run = sweep::run_or_reuse(scene, key, &dir, self.backend, self.stop, &mut progress)?;
        match run.ending {
            Some(ibrod::run::Ending::Interrupted(i)) => return Err(anyhow::Error::new(i)),
            Some(e) => {
                if let Err(e) = e.into_result() {
                    log::info!("  {key}: {e:#}");
                }
            }
            None => {}
        }
        let (mut r, fin) = (run.result, run.last);
        r.name = key.into();
        log::info!(
            "  {key}: {} ({:.0} s)",
            sweep::describe(&r),
            t0.elapsed().as_secs_f64()
        );
        self.runs.push((key.into(), r.clone()));
        Ok((r, fin))
    }

    fn sweep(&mut self, name: &str, plan: &Plan) -> Result<sweep::Summary> {
        let dir = self.paths.work.join(name);
        log::info!(
            "validate: sweep {name} ({} cases) in {}",
            plan.cases().len(),
            dir.display()
        );
        let mut last = Instant::now();
        let mut progress = |label: &str, p: &Progress| {
            if last.elapsed().as_secs_f64() >= 30.0 {
                last = Instant::now();
                log::info!("  {label}: step {}/{} t = {:.1} s", p.step, p.steps, p.time);
            }
        };
        let s = sweep::run(plan, &dir, self.backend, true, self.stop, &mut progress)?;
        for c in &s.cases {
            self.runs.push((format!("{name}/{}", c.name), c.clone()));
        }
        let from = dir.join("montage.png");
        if from.exists() {
            std::fs::copy(&from, self.paths.images.join(format!("{name}-montage.png")))
                .with_context(|| format!("cannot copy {}", from.display()))?;
        }
        Ok(s)
    }

    /// Render a rod state to images/<file>; returns the Markdown link.
    fn picture(
        &mut self,
        file: &str,
        scene: &Scene,
        time: f64,
        x: &[glam::DVec3],
        d: &[glam::DMat3],
    ) -> String {
        let Some(r) = self.renderer.as_mut() else {
            return "(no picture: no GPU adapter to render with)".into();
        };
        let c = scene.resolved().rod[0].delta_width.expect("resolved");
        let frame = Frame::new(scene.domain.length, time)
            .with_rod(RodView::closed(x, d))
            .with_tube_radius(ibrod::output::frames::tube_radius(c));
        let path = self.paths.images.join(file);
        match r.render_png(&frame, &path) {
            Ok(()) => format!("![{file}]({})", self.link(&path)),
            Err(e) => format!("(no picture: {e:#})"),
        }
    }

    /// `path` relative to the report's directory.
    fn link(&self, path: &Path) -> String {
        let base = self.paths.report.parent().unwrap_or(Path::new("."));
        path.strip_prefix(base)
            .unwrap_or(path)
            .display()
            .to_string()
    }
}

/// Run every study and write the report. Returns the report's text.
pub fn run(paths: &Paths, budget: &Budget, backend: &Backend, stop: &Control) -> Result<String> {
    std::fs::create_dir_all(&paths.work)
        .with_context(|| format!("cannot create {}", paths.work.display()))?;
    std::fs::create_dir_all(&paths.images)
        .with_context(|| format!("cannot create {}", paths.images.display()))?;
    let started = Instant::now();
    let (renderer, render_ctx) = match ibrod::output::frames::render_context() {
        Ok(ctx) => match Renderer::new(&ctx, 960, 480) {
            Ok(r) => (Some(r), Some(ctx)),
            Err(e) => {
                log::warn!("no pictures: {e:#}");
                (None, None)
            }
        },
        Err(e) => {
            log::warn!("no pictures: {e:#}");
            (None, None)
        }
    };
    let mut cx = Ctx {
        paths,
        budget,
        backend,
        stop,
        runs: Vec::new(),
        verdicts: Vec::new(),
        section_verdicts: Vec::new(),
        renderer,
        _render_ctx: render_ctx,
    };
    let mut md = String::new();
    let command = format!(
        "cargo run --release -p ibrod-validation --{}{}",
        if budget.cells.is_some() {
            " --smoke"
        } else {
            ""
        },
        match backend.kind {
            BackendKind::Auto => "",
            BackendKind::Cpu => " --backend cpu",
            BackendKind::Gpu => " --backend gpu",
        }
    );
    let _ = writeln!(md, "# Validation of ibrod against the paper\n");
    let _ = writeln!(
        md,
        "Generated by `{command}` (ibrod {}) on {}. Every number below comes from a run of this code; the runs \
         are in `{}`. Fluid backend: {}.\n",
        env!("CARGO_PKG_VERSION"),
        humantime::format_rfc3339_seconds(std::time::SystemTime::now()),
        paths.work.display(),
        match backend.kind {
            BackendKind::Cpu => "the f64 CPU backend",
            BackendKind::Gpu => "the f32 GPU backend",
            BackendKind::Auto => "auto (a hardware GPU if present, else the f64 CPU backend)",
        }
    );
    let _ = writeln!(md, "Machine: {}.\n", machine());
    if budget.cells.is_some() {
        let _ = writeln!(
            md,
            "**Smoke run**: every scene at 16³ for a few steps. This checks the pipeline, not the physics.\n"
        );
    }

    let mut body = String::new();
    michell(&mut cx, &mut body)?;
    fig3(&mut cx, &mut body)?;
    shapes(&mut cx, &mut body)?;
    fig8(&mut cx, &mut body)?;
    fig9(&mut cx, &mut body)?;
    lengths(&mut cx, &mut body);
    convergence(&mut cx, &mut body)?;
    marked_section(&mut cx, &mut body, "crossings")?;
    marked_section(&mut cx, &mut body, "table4")?;
    marked_section(&mut cx, &mut body, "open-rods")?;
    marked_section(&mut cx, &mut body, "driven-rods")?;
    marked_section(&mut cx, &mut body, "contact")?;
    marked_section(&mut cx, &mut body, "microscale")?;
    marked_section(&mut cx, &mut body, "dna-ring")?;
    let _ = writeln!(md, "## Summary\n");
    md.push_str(&report::verdict_lines(&cx.verdicts));
    for (name, v) in &cx.section_verdicts {
        md.push_str(&report::summary_block(name, v));
    }
    let _ = writeln!(md);
    md.push_str(&body);
    let run_wall: f64 = cx.runs.iter().map(|(_, c)| c.wall_s).sum();
    let _ = writeln!(
        md,
        "\n---\nThe {} runs took {:.0} min of wall time when they ran (on this machine, at times sharing it \
         with other work, so their wall times are not benchmarks; the convergence tables are rerun by every \
         validation). This invocation took {:.1} min.",
        cx.runs.len(),
        run_wall / 60.0,
        started.elapsed().as_secs_f64() / 60.0
    );
    std::fs::write(&paths.report, &md)
        .with_context(|| format!("cannot write {}", paths.report.display()))?;
    Ok(md)
}

fn michell(cx: &mut Ctx, md: &mut String) -> Result<()> {
    let b = cx.budget;
    let mut base = cx.scene("quick", b.michell_end)?;
    base.output.rod_every = ibrod::scene::steps_for(b.michell_end, base.time.dt);
    let axes = vec![
        Axis::parse(Param::Twists, &b.michell_twists)?,
        Axis::parse(Param::TwistRatio, &b.michell_ratios)?,
    ];
    let plan = Plan::new("quick", base.clone(), axes, Some(b.michell_end))?;
    let s = cx.sweep("fig7", &plan)?;
    let r = &base.rod[0];
    let _ = writeln!(md, "## Michell's criterion and Figure 7\n");
    let _ = writeln!(
        md,
        "The twisted ring is unstable when p > √3·a/a3. Sweep of the `quick` scene ({}³, n_r = {}, ε = {}, a = {}, \
         b = {}) over p = {} and a3/a = {} to t = {} s (`ibrod sweep quick --twists {} --twist-ratio {} --end {}`). \
         *circle*: within {} of the best-fit circle; *growing*: still near it but Wr grew ≥ {}× over the second \
         half (unstable, not yet coiled); *buckled*: coiled. `Nc` = self-contact regions.\n",
        base.domain.cells,
        r.points,
        r.perturbation().unwrap_or(0.0),
        r.bend_modulus,
        r.shear_modulus,
        b.michell_twists,
        b.michell_ratios,
        b.michell_end,
        b.michell_twists,
        b.michell_ratios,
        b.michell_end,
        sweep::CIRCLE_TOLERANCE,
        sweep::GROWTH_FACTOR,
    );
    let _ = writeln!(md, "{}", sweep::grid_table(&s).replace("c Wr", " Nc, Wr"));
    let _ = writeln!(
        md,
        "| a3/a | √3·a/a3 | largest p on the circle | smallest p unstable | agrees with Michell |\n|---|---|---|---|---|"
    );
    for (k, label) in s.cols.labels.iter().enumerate() {
        let ratio = s.cols.values[k];
        let col: Vec<&CaseResult> = s.cases.iter().filter(|c| c.col == k).collect();
        let stable = col
            .iter()
            .filter(|c| {
                c.status == "completed" && c.class.is_some_and(|x| x.state == State::Circle)
            })
            .map(|c| c.twists)
            .max();
        let unstable = col
            .iter()
            .filter(|c| {
                c.status == "completed" && c.class.is_some_and(|x| x.state != State::Circle)
            })
            .map(|c| c.twists)
            .min();
        let agree = col.iter().all(|c| c.agrees() == Some(true));
        let _ = writeln!(
            md,
            "| {label} | {:.3} | {} | {} | {} |",
            3f64.sqrt() / ratio,
            stable.map_or("-".into(), |p| p.to_string()),
            unstable.map_or("-".into(), |p| p.to_string()),
            if agree {
                "yes".to_string()
            } else {
                "**no**".to_string()
            }
        );
    }
    let n_agree = s.cases.iter().filter(|c| c.agrees() == Some(true)).count();
    cx.verdicts.push((
        Some(n_agree == s.cases.len()),
        format!(
            "Michell's criterion: {n_agree} of {} sweep cases ({} a3/a ratios) on the predicted side of p = √3·a/a3.",
            s.cases.len(),
            s.cols.values.len()
        ),
    ));
    let disagree: Vec<String> = s
        .cases
        .iter()
        .filter(|c| c.agrees() != Some(true))
        .map(|c| format!("{} ({})", c.name, sweep::describe(c)))
        .collect();
    if !disagree.is_empty() {
        let _ = writeln!(md, "\nCases that do not agree: {}.", disagree.join("; "));
    }
    let img = cx.paths.images.join("fig7-montage.png");
    if img.exists() {
        let _ = writeln!(md, "\n![Figure 7 sweep]({})\n", cx.link(&img));
    }
    Ok(())
}

fn fig3(cx: &mut Ctx, md: &mut String) -> Result<()> {
    let scene = cx.scene("fig3", cx.budget.fig3_end)?;
    let (r, fin) = cx.run("fig3", &scene)?;
    let dir = cx.paths.work.join("fig3");
    let mut worst = (0.0, 0.0);
    for (step, path) in files_by_step(&dir.join("rod"), ".csv") {
        let (x, _) = read_rod_csv(&path)?;
        let d = sweep::circle_deviation(&x);
        if d > worst.0 {
            worst = (d, step as f64 * scene.time.dt);
        }
    }
    let relaxed = r.status == "completed" && r.class.is_some_and(|c| c.state == State::Circle);
    cx.verdicts.push((
        Some(relaxed),
        format!(
            "Figure 3 (p = 2, ε = 10): {} (largest deviation {:.3} of the radius, {:.1e} at t = {} s).",
            if relaxed { "relaxes back to the circle" } else { "does NOT relax back to the circle" },
            worst.0,
            r.class.map_or(f64::NAN, |c| c.deviation),
            r.time
        ),
    ));
    let _ = writeln!(md, "## Figure 3: a strong perturbation relaxes back\n");
    let _ = writeln!(
        md,
        "Scene `fig3` (p = 2, a3 = 2a/3, ε = 10, {}³) to t = {} s. The largest distance from the best-fit circle \
         over the snapshots was {:.3} of the radius (t = {:.1} s); at the end it is {:.2e} (Wr = {:.2e}, state \
         *{}*). Paper: the ring relaxes back to the circle.\n",
        scene.domain.cells,
        r.time,
        worst.0,
        worst.1,
        r.class.map_or(f64::NAN, |c| c.deviation),
        r.class.map_or(f64::NAN, |c| c.writhe),
        r.class.map_or("none", |c| c.state.as_str())
    );
    if let Some((x, d)) = fin {
        let pic = cx.picture("fig3-final.png", &scene, r.time, &x, &d);
        let _ = writeln!(md, "{pic}\n");
    }
    Ok(())
}

fn shapes(cx: &mut Ctx, md: &mut String) -> Result<()> {
    let _ = writeln!(md, "## Figures 4, 5, 6: final coiled shapes\n");
    let _ = writeln!(
        md,
        "a3 = 2a/3, ε = 0.001, to t = {} s. Contact regions are connected sets of point pairs closer than the δ \
         width c (neighbours within 4c along the rod excluded).\n",
        cx.budget.shapes_end
    );
    let _ = writeln!(
        md,
        "| scene | p | paper | state | contact regions | Wr | Tw | Lk | min distance / c | self-crossings |\n|---|---|---|---|---|---|---|---|---|---|"
    );
    let mut pics = Vec::new();
    let mut refined = Vec::new();
    for (key, paper, want) in [
        ("fig4", "plectoneme", 1),
        ("fig5", "three loops, three contact points", 3),
        ("fig6", "clover, four contact points", 4),
    ] {
        let scene = cx.scene(key, cx.budget.shapes_end)?;
        let (r, fin) = cx.run(key, &scene)?;
        let c = scene.resolved().rod[0].delta_width.expect("resolved");
        let tw = last_diag(&cx.paths.work.join(key), "twist");
        let crossings = crossings_text(&cx.paths.work.join(key));
        match r.class {
            Some(k) => {
                let _ = writeln!(
                    md,
                    "| {key} | {} | {paper} | {} | {} | {:.3} | {:.3} | {:.3} | {:.3} | {crossings} |",
                    r.twists,
                    k.state.as_str(),
                    k.contacts,
                    k.writhe,
                    tw,
                    tw + k.writhe,
                    k.min_distance / c
                );
            }
            None => {
                let _ = writeln!(
                    md,
                    "| {key} | {} | {paper} | {} | | | | | | |",
                    r.twists, r.status
                );
            }
        }
        let ok = r.status == "completed"
            && r.crossings == 0
            && r.class
                .is_some_and(|k| k.state == State::Buckled && k.contacts == want);
        cx.verdicts.push((
            Some(ok),
            format!(
                "{key} (p = {}): {} with {} contact region(s){}; paper: {paper}.",
                r.twists,
                r.class.map_or("no final state", |k| k.state.as_str()),
                r.class.map_or(0, |k| k.contacts),
                if r.crossings > 0 {
                    format!(", after {} self-crossing(s) ({crossings})", r.crossings)
                } else {
                    String::new()
                }
            ),
        ));
        if let Some((x, d)) = fin {
            pics.push(cx.picture(&format!("{key}-final.png"), &scene, r.time, &x, &d));
        }
        if r.crossings > 0 {
            refined.push((key, scene));
        }
    }
    let _ = writeln!(md);
    for (key, scene) in refined {
        resolution_check(cx, md, key, &scene)?;
    }
    for p in pics {
        let _ = writeln!(md, "{p}\n");
    }
    Ok(())
}

/// A run that crossed itself, again with twice the points (Δs halved, the
/// paper's remedy) to 30 s past the first crossing: does the crossing go?
fn resolution_check(cx: &mut Ctx, md: &mut String, key: &str, scene: &Scene) -> Result<()> {
    let Some(first) =
        sweep::read_info(&cx.paths.work.join(key)).and_then(|i| i.crossings.first().cloned())
    else {
        return Ok(());
    };
    let mut fine = scene.clone();
    fine.rod[0].points *= 2;
    let end = (first.time + 30.0).min(scene.time.end);
    fine.time.end = end;
    fine.output.rod_every = ibrod::scene::steps_for(end, fine.time.dt)
        .div_ceil(20)
        .max(1);
    let fine_key = format!("{key}-n{}", fine.rod[0].points);
    let (r, _) = cx.run(&fine_key, &fine)?;
    let crossings = crossings_text(&cx.paths.work.join(&fine_key));
    let _ = writeln!(
        md,
        "Resolution check: {key} crossed itself at t = {:.1} s with n_r = {}. The same scene with n_r = {} to \
         t = {:.0} s: self-crossings {crossings}; {} with {} contact region(s), Wr {:.3}, minimum distance {:.2e} cm.\n",
        first.time,
        scene.rod[0].points,
        fine.rod[0].points,
        r.time,
        r.class.map_or("no final state", |k| k.state.as_str()),
        r.class.map_or(0, |k| k.contacts),
        r.class.map_or(f64::NAN, |k| k.writhe),
        r.class.map_or(f64::NAN, |k| k.min_distance)
    );
    cx.verdicts.push((
        None,
        format!(
            "{key} with n_r = {} (twice the points) to t = {:.0} s: self-crossings {crossings}.",
            fine.rod[0].points, r.time
        ),
    ));
    Ok(())
}

/// "none", or each detected crossing as "t = 68.7 s, Lk 7 → 3".
fn crossings_text(dir: &Path) -> String {
    let list = sweep::read_info(dir)
        .map(|i| i.crossings)
        .unwrap_or_default();
    if list.is_empty() {
        return "none".into();
    }
    list.iter()
        .map(|c| {
            format!(
                "t = {:.1} s, Lk {:.0} → {:.0}",
                c.time, c.link_before, c.link_after
            )
        })
        .collect::<Vec<_>>()
        .join("; ")
}

/// The last value of a diagnostics column of a run directory.
fn last_diag(dir: &Path, column: &str) -> f64 {
    diag_column(dir, column).last().copied().unwrap_or(f64::NAN)
}

/// A diagnostics column of a run directory; empty when it cannot be read.
fn diag_column(dir: &Path, column: &str) -> Vec<f64> {
    ibrod::output::plot::read_column(&dir.join("diagnostics.csv"), column).unwrap_or_default()
}

fn fig8(cx: &mut Ctx, md: &mut String) -> Result<()> {
    let b = cx.budget;
    let base = cx.scene("fig8a", b.fig8_end)?;
    let plan = Plan::new(
        "fig8a",
        base.clone(),
        vec![Axis::parse(Param::Perturbation, &b.fig8_eps)?],
        Some(b.fig8_end),
    )?;
    let s = cx.sweep("fig8", &plan)?;
    let _ = writeln!(md, "## Figure 8: the final shape depends on ε\n");
    let _ = writeln!(
        md,
        "p = 5, a3 = 2a/3, {}³, to t = {} s (`ibrod sweep fig8a --perturbation {} --end {}`). Paper: (a) clover \
         for ε ≤ 0.175, (b) two contact points for 0.2 ≤ ε ≤ 0.275, (c) two separated sets of contact points for \
         0.3 ≤ ε ≤ 0.35, (d) plectoneme for ε ≥ 0.375.\n",
        base.domain.cells, b.fig8_end, b.fig8_eps, b.fig8_end
    );
    let _ = writeln!(
        md,
        "| ε | paper | state | contact regions | Wr | min distance |\n|---|---|---|---|---|---|"
    );
    // The paper's intervals and the contact regions of their shapes.
    let paper = |e: f64| -> (&'static str, usize) {
        if e <= 0.175 {
            ("(a) clover", 3)
        } else if e < 0.3 {
            ("(b) two contact points", 2)
        } else if e < 0.375 {
            ("(c) two separated sets of contacts", 2)
        } else {
            ("(d) plectoneme", 1)
        }
    };
    let mut matched = 0;
    for c in &s.cases {
        let (shape, want) = paper(c.perturbation);
        if c.status == "completed"
            && c.crossings == 0
            && c.class
                .is_some_and(|k| k.state == State::Buckled && k.contacts == want)
        {
            matched += 1;
        }
        match c.class {
            Some(k) => {
                let _ = writeln!(
                    md,
                    "| {} | {shape} | {} | {} | {:.3} | {:.3e} |",
                    c.perturbation,
                    k.state.as_str(),
                    k.contacts,
                    k.writhe,
                    k.min_distance
                );
            }
            None => {
                let _ = writeln!(md, "| {} | {shape} | {} | | | |", c.perturbation, c.status);
            }
        }
    }
    cx.verdicts.push((
        Some(matched == s.cases.len()),
        format!(
            "Figure 8 (p = 5, ε = {}): {matched} of {} final shapes have the contact regions of the paper's shape \
             for their ε interval (clover 3, two contact points 2, two sets 2, plectoneme 1).",
            b.fig8_eps,
            s.cases.len()
        ),
    ));
    let img = cx.paths.images.join("fig8-montage.png");
    if img.exists() {
        let _ = writeln!(md, "\n![Figure 8 sweep]({})\n", cx.link(&img));
    }
    Ok(())
}

fn fig9(cx: &mut Ctx, md: &mut String) -> Result<()> {
    let scene = cx.scene("fig9", cx.budget.fig9_end)?;
    let (r, fin) = cx.run("fig9", &scene)?;
    let dir = cx.paths.work.join("fig9");
    let info = sweep::read_info(&dir);
    let twist = diag_column(&dir, "twist");
    let tw_start = twist.first().copied().unwrap_or(f64::NAN);
    let tw_end = twist.last().copied().unwrap_or(f64::NAN);
    let _ = writeln!(md, "## Figure 9: an under-resolved ring crosses itself\n");
    let rs = &scene.rod[0];
    let _ = writeln!(
        md,
        "Scene `fig9` (p = {}, a3/a = {}, n_r = {}, {}³, Δs = {:.3} cm against c = {:.3} cm) to t = {} s.",
        rs.twists().unwrap_or(0.0),
        rs.twist_modulus / rs.bend_modulus,
        rs.points,
        scene.domain.cells,
        rs.ds(),
        scene.resolved().rod[0].delta_width.expect("resolved"),
        r.time
    );
    let crossed = info.as_ref().is_some_and(|i| !i.crossings.is_empty());
    cx.verdicts.push((
        Some(crossed),
        format!(
            "Figure 9 (p = 2, n_r = {}): {}; the paper's run crossed between t = 118 s and 136 s and Tw dropped to 0 \
             (the Self-crossing section tests one choice per run, the perturbation's phase among them).",
            rs.points,
            if crossed {
                format!("self-crossing detected ({})", crossings_text(&dir))
            } else {
                format!("no self-crossing in {} s (Tw {:.2} → {:.2})", r.time, tw_start, tw_end)
            }
        ),
    ));
    match info.as_ref().map(|i| i.crossings.as_slice()) {
        Some([]) | None => {
            let _ = writeln!(
                md,
                "**No self-crossing was detected** in this run, where the paper's crossed between t = 118 s and \
                 136 s (its frames (c) and (d)).\n"
            );
        }
        Some(list) => {
            for c in list {
                let _ = writeln!(
                    md,
                    "- self-crossing detected between steps {} and {} (t = {:.2} s): Lk {:.3} → {:.3}, minimum \
                     distance {:.3e} → {:.3e}",
                    c.after_step,
                    c.step,
                    c.time,
                    c.link_before,
                    c.link_after,
                    c.min_distance_before,
                    c.min_distance_after
                );
            }
            let _ = writeln!(md);
        }
    }
    let _ = writeln!(
        md,
        "Tw went from {:.3} at t = 0 to {:.3} at the end; final state *{}* (Wr {:.3}). Paper: after the crossing \
         the twist drops and the ring relaxes back towards the circle. The section \"Self-crossing: Figures 6 and \
         9\" below tests one discretisation choice per run, the perturbation's phase among them.\n",
        tw_start,
        tw_end,
        r.class.map_or("none", |c| c.state.as_str()),
        r.class.map_or(f64::NAN, |c| c.writhe)
    );
    if let Some((x, d)) = fin {
        let pic = cx.picture("fig9-final.png", &scene, r.time, &x, &d);
        let _ = writeln!(md, "{pic}\n");
    }
    Ok(())
}

fn lengths(cx: &mut Ctx, md: &mut String) {
    let _ = writeln!(md, "## Rod length\n");
    let worst = cx
        .runs
        .iter()
        .filter_map(|(n, c)| c.length_drift.map(|d| (n, d)))
        .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()));
    let over: Vec<String> = cx
        .runs
        .iter()
        .filter_map(|(n, c)| {
            c.length_drift
                .filter(|d| d.abs() > ibrod::run::checks::MAX_LENGTH_DRIFT)
                .map(|d| format!("{n} ({:+.2}%)", d * 100.0))
        })
        .collect();
    if let Some((_, d)) = worst {
        cx.verdicts.push((
            Some(over.is_empty()),
            format!(
                "Rod length: the largest change over {} runs is {:.3}% (paper: under 2%).",
                cx.runs.len(),
                d.abs() * 100.0
            ),
        ));
    }
    match worst {
        Some((n, d)) => {
            let _ = writeln!(
                md,
                "Largest |ΔL/L| at the end of a run, over the {} runs above: {:.3}% ({n}). The paper keeps it under 2%. {}\n",
                cx.runs.len(),
                d.abs() * 100.0,
                if over.is_empty() {
                    "Every run is within 2%.".to_string()
                } else {
                    format!("Over 2%: {}.", over.join(", "))
                }
            );
        }
        None => {
            let _ = writeln!(md, "No run reported its length.\n");
        }
    }
}

fn convergence(cx: &mut Ctx, md: &mut String) -> Result<()> {
    let _ = writeln!(
        md,
        "## Convergence (Tables 3 and 4) and speed against error\n"
    );
    let _ = writeln!(
        md,
        "The paper reports ratios ‖u_m − u_2m‖/‖u_2m − u_4m‖ of 1.86–2.22 at t = 40 s on 32³…256³. The full \
         ladder is `ibrod converge --rungs 32,64,128,256 --end 40` (hours on this machine); here:\n"
    );
    for (k, (rungs, end, width)) in cx.budget.ladders.clone().iter().enumerate() {
        let out = cx.paths.work.join(format!("converge-{k}"));
        if out.exists() {
            std::fs::remove_dir_all(&out)
                .with_context(|| format!("cannot clear {}", out.display()))?;
        }
        log::info!("validate: convergence ladder {rungs:?} to t = {end} s");
        let r = converge::run(
            rungs,
            converge::Times { end: *end, at: &[] },
            std::slice::from_ref(cx.backend),
            converge::Delta {
                width: *width,
                ..Default::default()
            },
            true,
            &out,
        )?;
        let ratios: Vec<String> = r
            .ratios
            .iter()
            .map(|q| {
                format!(
                    "m = {}: {:.2}, {:.2}, {:.2}",
                    q.m, q.ratio[0], q.ratio[1], q.ratio[2]
                )
            })
            .collect();
        let precision = r
            .precision
            .as_ref()
            .map_or("no f32-vs-f64 row".to_string(), |p| {
                format!(
                    "f32 GPU against f64 CPU on {}³: relative L² difference {:.1e}",
                    p.cells,
                    p.relative.iter().fold(0.0f64, |m, v| m.max(*v))
                )
            });
        cx.verdicts.push((
            None,
            format!(
                "Convergence ratios (u, v, w) on {} to t = {end} s: {} (paper: 1.86–2.22 at t = 40 s on 32³…256³); {precision}.",
                rungs.iter().map(|n| format!("{n}³")).collect::<Vec<_>>().join("/"),
                ratios.join("; ")
            ),
        ));
        let rung_list = rungs
            .iter()
            .map(|n| n.to_string())
            .collect::<Vec<_>>()
            .join(",");
        let _ = writeln!(
            md,
            "### Rungs {rung_list} to t = {end} s{}\n",
            width.map_or(String::new(), |c| format!(", δ width c = {c} cm"))
        );
        let _ = writeln!(
            md,
            "`ibrod converge --rungs {rung_list} --end {end}{}`\n\n```\n{}```\n",
            width.map_or(String::new(), |c| format!(" --delta-width {c}")),
            converge::report_text(&r)
        );
        let png = out.join("converge.png");
        if png.exists() {
            let dest = cx
                .paths
                .images
                .join(format!("converge-{rung_list}.png").replace(',', "-"));
            std::fs::copy(&png, &dest)?;
            let _ = writeln!(md, "![speed against error]({})\n", cx.link(&dest));
        }
    }
    let _ = writeln!(
        md,
        "The 16³ rung (ring radius 4h, 2-point δ) is outside the asymptotic range and the early-time \
         differences swing with the elastic oscillations, so its ratios are not a first-order test; see \
         tests/it/converge.rs for the measured spread."
    );
    Ok(())
}

/// The sections `--section` regenerates on their own.
pub const SECTIONS: [&str; 7] = [
    "crossings",
    "table4",
    "open-rods",
    "driven-rods",
    "contact",
    "microscale",
    "dna-ring",
];

/// A section that `--section` can regenerate, between its markers.
fn marked_section(cx: &mut Ctx, md: &mut String, name: &'static str) -> Result<()> {
    log::info!("validate: {name}");
    let s = section(name, cx.budget, &cx.paths.work, cx.backend)?;
    cx.section_verdicts.push((name, s.verdicts));
    let _ = writeln!(md, "{}\n", report::section_region(name).block(&s.markdown));
    Ok(())
}

fn section(name: &str, budget: &Budget, work: &Path, backend: &Backend) -> Result<report::Section> {
    match name {
        "crossings" => crossings::run(&budget.crossings, work, backend),
        "table4" => table4::run(&budget.table4, work, backend),
        "driven-rods" => driven::run(&budget.driven, work, backend),
        "contact" => crate::contact::run(&budget.contact, work, backend),
        "microscale" => crate::microscale::run(&budget.microscale, work, backend),
        "dna-ring" => crate::dna_ring::run(&budget.dna_ring, work, backend),
        _ => open_rods::run(&budget.open_rods, backend),
    }
}

/// Regenerate one section of an existing report in place (between its
/// markers, appended when absent); the rest of the file is kept byte for
/// byte. Returns the section's Markdown.
pub fn run_section(
    name: &str,
    paths: &Paths,
    budget: &Budget,
    backend: &Backend,
) -> Result<String> {
    if !SECTIONS.contains(&name) {
        bail!(
            "--section {name:?}: no such section; the sections that regenerate on their own are: {}",
            SECTIONS.join(", ")
        );
    }
    let report = report::read_report(&paths.report)?;
    // Refuse a broken marker pair before spending minutes on the runs.
    report::splice_section(&report, name, "")?;
    let s = section(name, budget, &paths.work, backend)?;
    // Read the report again: another section may have been written while
    // this one ran (they take minutes to hours), and its text must stay.
    let report = report::read_report(&paths.report)?;
    let out = report::splice_section(&report, name, &s.markdown)?;
    let out = report::splice_summary(&out, name, &s.verdicts);
    std::fs::write(&paths.report, &out)
        .with_context(|| format!("cannot write {}", paths.report.display()))?;
    Ok(s.markdown)
}

/// Refuse to run with nothing to validate against.
pub fn check_paths(paths: &Paths) -> Result<()> {
    if paths.report.is_dir() {
        bail!(
            "{} is a directory; give a file for the report",
            paths.report.display()
        );
    }
    Ok(())
}
