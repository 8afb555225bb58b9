//! `ibrod-validation --section table4`: the paper's convergence ladder at its
//! own comparison time (32³/64³/128³ to t = 40 s), once with the 4-point φ
//! scaled to c = h/2 on the 32³ rung (where (37)-(38) fail), once with the
//! hat there (which keeps them) and once with central advection, beside
//! Table 4's ratios; the 4-point ladder is compared at earlier times too.
//! Rows of minutes rerun the first two rungs with one choice changed (Δt
//! halved, the advection form) and measure where the ring sits
//! ([`placement`]); a last ladder seeds the writhing mode with c ≥ h on
//! every rung. A ladder whose converge.json is already in the work
//! directory, for the same rungs, times and [`converge::Delta`], is reused
//! (each takes about 50 min on 2 cores).

use crate::budget::Table4;
use crate::placement::{self, PlacementRow, Variant};
use crate::report::{Section, cached};
use anyhow::{Context, Result};
use ibrod::fluid::delta::KernelShape;
use ibrod::fluid::{Advection, Backend};
use ibrod::studies::converge::{self, Report, norm3};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::Path;

/// The paper's Table 4 ratios (u, v, w) for m = 32 and m = 64.
pub const PAPER: [(usize, [f64; 3]); 2] = [
    (32, [2.2210, 1.8568, 2.0194]),
    (64, [1.9599, 1.9991, 2.0937]),
];

/// A saved ladder of these rungs, end, earlier times and [`converge::Delta`]
/// (δ width, coarse kernel, advection form, seed), if there is one.
fn saved(dir: &Path, b: &Table4, delta: &converge::Delta, at: &[f64]) -> Option<Report> {
    let text = std::fs::read_to_string(dir.join("converge.json")).ok()?;
    let r: Report = serde_json::from_str(&text).ok()?;
    let rungs: Vec<usize> = r.rows.iter().map(|row| row.cells).collect();
    let coarse = r.rows.first()?;
    let half = (coarse.delta_over_h - 0.5).abs() < 1e-9;
    let width_ok = delta
        .width
        .is_none_or(|c| (coarse.delta_width - c).abs() < 1e-12);
    let times: Vec<f64> = r.earlier.iter().map(|c| c.time).collect();
    let same = r.end == b.end
        && rungs == b.rungs
        && times == at
        && coarse.advection == delta.advection
        && coarse.bend_perturbation == delta.bend_perturbation;
    (same && width_ok && (!half || coarse.kernel == delta.coarse_kernel)).then_some(r)
}

/// The ladder's directory under `work`: by coarse kernel, by advection form
/// where it is not the paper's, and "seeded" for a seeded ring.
fn ladder_dir(work: &Path, delta: &converge::Delta) -> std::path::PathBuf {
    let mut name = format!("table4-{}", delta.coarse_kernel.name());
    if !delta.advection.is_upwind() {
        name += &format!("-{}", delta.advection.name());
    }
    if delta.bend_perturbation.is_some() {
        name += "-seeded";
    }
    work.join(name)
}

/// The 4-point ladder of the paper's ring with `kernel` on the c = h/2 rung
/// and `advection` on every rung.
fn paper_delta(b: &Table4, kernel: KernelShape, advection: Advection) -> converge::Delta {
    converge::Delta {
        width: b.delta_width,
        coarse_kernel: kernel,
        advection,
        bend_perturbation: None,
    }
}

fn ladder(
    b: &Table4,
    work: &Path,
    backend: &Backend,
    delta: converge::Delta,
    at: &[f64],
) -> Result<Report> {
    let dir = ladder_dir(work, &delta);
    if let Some(r) = saved(&dir, b, &delta, at) {
        log::info!("validate: reusing the ladder in {}", dir.display());
        return Ok(r);
    }
    if dir.exists() {
        std::fs::remove_dir_all(&dir).with_context(|| format!("cannot clear {}", dir.display()))?;
    }
    log::info!(
        "validate: ladder {:?} to t = {} s, {} φ at c = h/2, {} advection{}",
        b.rungs,
        b.end,
        delta.coarse_kernel.name(),
        delta.advection.name(),
        delta
            .bend_perturbation
            .map_or(String::new(), |a| format!(", seed {a} cm"))
    );
    let times = converge::Times { end: b.end, at };
    converge::run(
        &b.rungs,
        times,
        std::slice::from_ref(backend),
        delta,
        false,
        &dir,
    )
}

/// ‖u(Δt) − u(Δt/2)‖ on one grid at the ladder's end: the time-step part
/// of a rung's error, to set beside its mesh part ‖u_m − u_2m‖.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct TimeStepRow {
    cells: usize,
    dt: f64,
    end: f64,
    /// The rung's δ width and seed (absent in rows saved before they were
    /// recorded: the paper's ladder).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    delta_width: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    bend_perturbation: Option<f64>,
    l2: [f64; 3],
    wall_s: f64,
}

/// The ladder's first two rungs and their scenes: the rows that rerun a
/// rung with one choice changed use these (the finest is too costly).
fn first_rungs(b: &Table4) -> Result<Vec<(usize, ibrod::scene::Scene)>> {
    ladder_rungs(
        b,
        &paper_delta(b, KernelShape::FourPoint, Advection::Upwind),
        2,
    )
}

/// The first `count` rungs of the ladder `delta`, with their scenes.
fn ladder_rungs(
    b: &Table4,
    delta: &converge::Delta,
    count: usize,
) -> Result<Vec<(usize, ibrod::scene::Scene)>> {
    b.rungs
        .iter()
        .take(count)
        .map(|&n| Ok((n, delta.rung_scene(n, b.end)?)))
        .collect()
}

/// The Δt-halving rows for the first two rungs of a ladder (`want`, from
/// [`ladder_rungs`]), reused from `file` when it
/// holds the same grids, steps, end, δ width and seed.
fn time_step_rows(
    b: &Table4,
    file: &Path,
    want: &[(usize, ibrod::scene::Scene)],
    backend: &Backend,
) -> Result<Vec<TimeStepRow>> {
    let fits = |rows: &[TimeStepRow]| {
        rows.len() == want.len()
            && rows.iter().zip(want).all(|(r, (n, s))| {
                r.cells == *n
                    && r.dt == s.time.dt
                    && r.end == b.end
                    && r.delta_width
                        .is_none_or(|c| Some(c) == s.rod[0].delta_width)
                    && r.bend_perturbation == s.rod[0].bend_perturbation()
            })
    };
    cached(file, fits, || {
        let mut rows = Vec::new();
        for (n, scene) in want {
            log::info!(
                "validate: {n}³ with Δt = {} and Δt/2 to t = {} s{}",
                scene.time.dt,
                b.end,
                scene.rod[0]
                    .bend_perturbation()
                    .map_or(String::new(), |a| format!(", seed {a} cm"))
            );
            let t0 = std::time::Instant::now();
            let (_, u) = converge::run_rung(scene, backend)?;
            let mut half = scene.clone();
            half.time.dt *= 0.5;
            let (_, u2) = converge::run_rung(&half, backend)?;
            rows.push(TimeStepRow {
                cells: *n,
                dt: scene.time.dt,
                end: b.end,
                delta_width: scene.rod[0].delta_width,
                bend_perturbation: scene.rod[0].bend_perturbation(),
                l2: converge::l2_common(&u, *n, &u2, *n, scene.domain.length)?,
                wall_s: t0.elapsed().as_secs_f64(),
            });
        }
        Ok(rows)
    })
}

/// ‖u_upwind − u_form‖ on one grid at the ladder's end: what the paper's
/// first-order upwind form contributes to a rung's error, to set beside
/// ‖u_m − u_2m‖ (central differences are second order).
#[derive(Clone, Debug, Serialize, Deserialize)]
struct AdvectionRow {
    cells: usize,
    form: Advection,
    end: f64,
    l2: [f64; 3],
    wall_s: f64,
}

const OTHER_FORMS: [Advection; 2] = [Advection::Central, Advection::Off];

/// The first two rungs with central advection and with none, against the
/// upwind run, reused from `work/table4-advection/rows.json` when it holds
/// the same grids, forms and end.
fn advection_rows(b: &Table4, work: &Path, backend: &Backend) -> Result<Vec<AdvectionRow>> {
    let want = first_rungs(b)?;
    let fits = |rows: &[AdvectionRow]| {
        let expect: Vec<(usize, Advection)> = want
            .iter()
            .flat_map(|(n, _)| OTHER_FORMS.map(|f| (*n, f)))
            .collect();
        rows.len() == expect.len()
            && rows
                .iter()
                .zip(&expect)
                .all(|(r, (n, f))| r.cells == *n && r.form == *f && r.end == b.end)
    };
    cached(
        &work.join("table4-advection").join("rows.json"),
        fits,
        || {
            let mut rows = Vec::new();
            for (n, scene) in &want {
                log::info!(
                    "validate: {n}³ with upwind, central and no advection to t = {} s",
                    b.end
                );
                let (_, u) = converge::run_rung(scene, backend)?;
                for form in OTHER_FORMS {
                    let t0 = std::time::Instant::now();
                    let mut other = scene.clone();
                    other.fluid.advection = form;
                    let (_, v) = converge::run_rung(&other, backend)?;
                    rows.push(AdvectionRow {
                        cells: *n,
                        form,
                        end: b.end,
                        l2: converge::l2_common(&u, *n, &v, *n, scene.domain.length)?,
                        wall_s: t0.elapsed().as_secs_f64(),
                    });
                }
            }
            Ok(rows)
        },
    )
}

fn triple(v: [f64; 3]) -> String {
    format!("{:.2} / {:.2} / {:.2}", v[0], v[1], v[2])
}

pub fn run(b: &Table4, work: &Path, backend: &Backend) -> Result<Section> {
    // The rows of minutes first, so a failure shows before the hour-long ladders.
    let dt_rows = time_step_rows(
        b,
        &work.join("table4-dt").join("rows.json"),
        &first_rungs(b)?,
        backend,
    )?;
    let seeded_dt_rows = time_step_rows(
        b,
        &work.join("table4-dt-seeded").join("rows.json"),
        &ladder_rungs(b, &seeded_delta(b), 2)?,
        backend,
    )?;
    let adv_rows = advection_rows(b, work, backend)?;
    let place = placement_runs(b, work, backend)?;
    let paper = paper_delta(b, KernelShape::FourPoint, Advection::Upwind);
    let scenes: Vec<_> = ladder_rungs(b, &paper, b.rungs.len())?
        .into_iter()
        .map(|(_, s)| s)
        .collect();
    let drags = placement::rung_drags(&scenes)?;
    // Only the paper's kernel is compared at earlier times too.
    let four = ladder(
        b,
        work,
        backend,
        paper_delta(b, KernelShape::FourPoint, Advection::Upwind),
        &b.at,
    )?;
    let hat = ladder(
        b,
        work,
        backend,
        paper_delta(b, KernelShape::Hat, Advection::Upwind),
        &[],
    )?;
    // Whether the upwind form's first-order error is what the finer rungs'
    // difference is made of: the same ladder with central differences.
    let central = ladder(
        b,
        work,
        backend,
        paper_delta(b, KernelShape::FourPoint, Advection::Central),
        &b.at,
    )?;
    // The same ladder with c ≥ h on every rung and the writhing mode seeded.
    let seeded = ladder(b, work, backend, seeded_delta(b), &b.at)?;
    let mut md = String::new();
    let rungs = b
        .rungs
        .iter()
        .map(|n| n.to_string())
        .collect::<Vec<_>>()
        .join(",");
    let _ = writeln!(
        md,
        "## Table 4 at the paper's time: rungs {rungs} to t = {} s\n",
        b.end
    );
    let _ = writeln!(
        md,
        "The paper's ratios ‖u_m − u_2m‖/‖u_2m − u_4m‖ are about 2 (first order). Its Table 3 gives the 32³ rung a \
         \"2-point\" δ: the support 4c of the 64³ rung's 4-point δ, two nodes wide, so c = h/2 there, where the \
         4-point φ of (36) breaks (37)-(38) (the paper requires c/h to be an integer for them). The hat \
         φ(r) = (1 − |r|/2)/2 has the same support and keeps them exactly (`domain.delta_kernel = \"hat\"`, \
         `ibrod converge --coarse-kernel hat`). Both ladders below change only that rung's kernel; the 64³ and \
         128³ rungs use the paper's φ.\n"
    );
    let _ = writeln!(
        md,
        "| δ on the c = h/2 rung | ‖u_m − u_2m‖ (u / v / w) | ‖u_2m − u_4m‖ | ratio m = {} | paper m = 32 |\n|---|---|---|---|---|",
        b.rungs[0]
    );
    let mut ratios = Vec::new();
    for (name, r) in [("4-point φ, scaled", &four), ("hat", &hat)] {
        let (Some(a), Some(q)) = (r.rows.first().and_then(|x| x.l2_to_next), r.ratios.first())
        else {
            continue;
        };
        let next = r
            .rows
            .get(1)
            .and_then(|x| x.l2_to_next)
            .unwrap_or([f64::NAN; 3]);
        ratios.push((name, q.ratio));
        let _ = writeln!(
            md,
            "| {name} | {} | {} | {} | {} |",
            a.map(|v| format!("{v:.3}")).join(" / "),
            next.map(|v| format!("{v:.3}")).join(" / "),
            triple(q.ratio),
            triple(PAPER[0].1)
        );
    }
    let _ = writeln!(md);
    // The time step alone: halve Δt on a rung's own grid.
    let _ = writeln!(
        md,
        "The time step alone: each of the first two rungs again with Δt halved, on its own grid. A first-order \
         time error at Δt is about twice ‖u(Δt) − u(Δt/2)‖; the ladder's own differences ‖u_m − u_2m‖ (4-point φ) \
         carry mesh and time-step error together.\n\n\
         | grid | Δt (s) | ‖u(Δt) − u(Δt/2)‖ (u / v / w) | ‖u_m − u_2m‖ of the ladder | time part / ladder difference | wall s |\n|---|---|---|---|---|---|"
    );
    time_step_table(&mut md, &dt_rows, &four);
    advection_table(&mut md, &adv_rows, &four);
    central_table(&mut md, &four, &central);
    timing_table(
        &mut md,
        b,
        &four,
        "The time of comparison: the 4-point ladder compared also at earlier times (`ibrod converge --at`), with \
         each rung's fluid kinetic energy and ring writhe then (writhe 0 is the circle). The paper chose t = 40 s \
         as \"roughly halfway to its final configuration\", with \"significant motion still underway\".",
    );
    why_the_coarse_rung_lags(&mut md, b, &drags, &place)?;
    seeded_text(&mut md, b, &seeded, &seeded_dt_rows);
    let _ = writeln!(
        md,
        "The m = 64 ratio of the paper's ladder needs the 256³ rung (`ibrod converge --rungs 64,128,256 --end 40`, \
         for a GPU); the paper's is {}.\n",
        triple(PAPER[1].1)
    );
    let seeded_name = format!(
        "seeded ring, c = {} on every rung",
        seeded_delta(b).width.unwrap_or(f64::NAN)
    );
    for (name, r) in [
        ("4-point φ scaled to c = h/2", &four),
        ("hat at c = h/2", &hat),
        ("central advection, 4-point φ scaled to c = h/2", &central),
        (seeded_name.as_str(), &seeded),
    ] {
        let _ = writeln!(md, "{name}:\n\n```\n{}```\n", converge::report_text(r));
    }
    let mean = |v: [f64; 3]| (v[0] + v[1] + v[2]) / 3.0;
    let line = ratios
        .iter()
        .map(|(n, v)| format!("{n}: {}", triple(*v)))
        .collect::<Vec<_>>()
        .join("; ");
    if let [(_, f), (_, h)] = ratios.as_slice() {
        let closer = (mean(*h) - 2.0).abs() < (mean(*f) - 2.0).abs();
        let _ = writeln!(
            md,
            "With the hat on the coarse rung the mean ratio is {:.2} against {:.2} with the scaled 4-point φ \
             (paper: {:.2}): the moment-keeping kernel {} the ladder toward the paper's first order.\n",
            mean(*h),
            mean(*f),
            mean(PAPER[0].1),
            if closer { "moves" } else { "does not move" }
        );
    }
    Ok(Section {
        markdown: md,
        verdicts: vec![(
            None,
            format!(
                "Table 4 ladder {rungs} to t = {} s, ratios m = {} (u / v / w): {line}; seeded ring with c ≥ h: {} \
                 (paper m = 32: {}).",
                b.end,
                b.rungs[0],
                seeded
                    .ratios
                    .first()
                    .map_or("–".into(), |q| triple(q.ratio)),
                triple(PAPER[0].1)
            ),
        )],
    })
}

/// The advection rows beside the ladder's differences.
fn advection_table(md: &mut String, rows: &[AdvectionRow], four: &Report) {
    let _ = writeln!(
        md,
        "The advection form alone: each of the first two rungs again with central differences (second order) and \
         with no u·∇u term, on its own grid, against the paper's upwind run. The upwind form's own first-order \
         error is about ‖u_upwind − u_central‖.\n\n\
         | grid | form | ‖u_upwind − u_form‖ (u / v / w) | ‖u_m − u_2m‖ of the ladder | form part / ladder difference | wall s |\n|---|---|---|---|---|---|"
    );
    let mut central_share: Vec<(usize, f64)> = Vec::new();
    for r in rows {
        let i = four.rows.iter().position(|x| x.cells == r.cells);
        let ladder_diff = i.and_then(|i| four.rows[i].l2_to_next);
        let share = ladder_diff.map(|d| std::array::from_fn::<f64, 3, _>(|c| r.l2[c] / d[c]));
        if let (Advection::Central, Some(s)) = (r.form, share) {
            central_share.push((r.cells, s.iter().copied().fold(0.0, f64::max)));
        }
        let _ = writeln!(
            md,
            "| {}³ | {} | {} | {} | {} | {:.0} |",
            r.cells,
            r.form.name(),
            r.l2.map(|v| format!("{v:.3e}")).join(" / "),
            ladder_diff.map_or("–".into(), |d| d.map(|v| format!("{v:.3}")).join(" / ")),
            share.map_or("–".into(), |s| s.map(|v| format!("{v:.3}")).join(" / ")),
            r.wall_s
        );
    }
    if !central_share.is_empty() {
        let each = central_share
            .iter()
            .map(|(n, s)| format!("{:.1}% on {n}³", 100.0 * s))
            .collect::<Vec<_>>()
            .join(" and ");
        let worst = central_share.iter().map(|(_, s)| *s).fold(0.0, f64::max);
        let _ = writeln!(
            md,
            "\nReplacing upwind by central differences moves u by {each} of the ladder's difference (the largest \
             component): {}.\n",
            if worst < 0.25 {
                "the upwind form's first-order error is not what the ladder's differences are made of"
            } else {
                "the upwind form's first-order error is a large part of the ladder's differences"
            }
        );
    }
}

/// The upwind and central ladders side by side, at the end and at each
/// earlier time both have.
fn central_table(md: &mut String, up: &Report, central: &Report) {
    let (Some(m), true) = (
        up.rows.first().map(|r| r.cells),
        up.rows.len() >= 3 && central.rows.len() >= 3,
    ) else {
        return;
    };
    let (m2, m4) = (2 * m, 4 * m);
    let _ = writeln!(
        md,
        "The whole ladder with central advection (`ibrod converge --advection central`), beside the upwind one. \
         If the upwind form's first-order error were most of the upwind ladder's differences, the central \
         ladder's differences would be much smaller.\n\n\
         | t (s) | ‖u_{m2} − u_{m4}‖ upwind (u / v / w) | ‖u_{m2} − u_{m4}‖ central | central / upwind | ratio m = {m} upwind | ratio m = {m} central |\n|---|---|---|---|---|---|"
    );
    // (t, ‖u_2m − u_4m‖ upwind, central, ratio m upwind, central)
    type Pair = (Option<[f64; 3]>, Option<[f64; 3]>);
    let mut at: Vec<(f64, Pair, Pair)> = Vec::new();
    for c in &up.earlier {
        if let Some(d) = central.earlier.iter().find(|d| d.time == c.time) {
            at.push((
                c.time,
                (
                    c.l2_to_next.get(1).copied().flatten(),
                    d.l2_to_next.get(1).copied().flatten(),
                ),
                (
                    c.ratios.first().map(|q| q.ratio),
                    d.ratios.first().map(|q| q.ratio),
                ),
            ));
        }
    }
    at.push((
        up.end,
        (up.rows[1].l2_to_next, central.rows[1].l2_to_next),
        (
            up.ratios.first().map(|q| q.ratio),
            central.ratios.first().map(|q| q.ratio),
        ),
    ));
    let three =
        |v: Option<[f64; 3]>| v.map_or("–".into(), |v| v.map(|x| format!("{x:.2e}")).join(" / "));
    let mut end_share = None;
    for (t, (a, c), (qa, qc)) in &at {
        let share = match (a, c) {
            (Some(a), Some(c)) => Some(norm3(*c) / norm3(*a)),
            _ => None,
        };
        if *t == up.end {
            end_share = share;
        }
        let _ = writeln!(
            md,
            "| {t} | {} | {} | {} | {} | {} |",
            three(*a),
            three(*c),
            share.map_or("–".into(), |s| format!("{s:.2}")),
            qa.map_or("–".into(), triple),
            qc.map_or("–".into(), triple)
        );
    }
    if let Some(s) = end_share {
        let _ = writeln!(
            md,
            "\nAt t = {} s the central ladder's ‖u_{m2} − u_{m4}‖ is {s:.2} of the upwind one's: {}.\n",
            up.end,
            if s < 0.5 {
                "the upwind form's first-order error is most of the finer rungs' difference. An error of first \
                 order that dominates gives ratios of 2, the paper's m = 64 ratios; the 256³ rung (GPU) would \
                 show whether ibrod's m = 64 ratio is that"
            } else {
                "the upwind form's first-order error is not what the finer rungs' difference is made of"
            }
        );
    }
}

/// Where each rung's ring is in its motion at each comparison time, with
/// the ratio there: a difference at one time is an error estimate only when
/// the rungs are at the same stage.
fn timing_table(md: &mut String, b: &Table4, four: &Report, intro: &str) {
    let m = match four.rows.first() {
        Some(r) if four.rows.len() >= 3 => r.cells,
        _ => return,
    };
    // (time, ratio, ‖u_m − u_2m‖ / ‖u_2m‖, the three rungs' norms-by-index)
    let mut at: Vec<(f64, Option<[f64; 3]>, Option<f64>)> = Vec::new();
    for c in &four.earlier {
        let rel = match (
            c.l2_to_next.first().copied().flatten(),
            c.norms.get(1).copied().flatten(),
        ) {
            (Some(d), Some(u)) => Some(norm3(d) / norm3(u)),
            _ => None,
        };
        at.push((c.time, c.ratios.first().map(|q| q.ratio), rel));
    }
    let rel_end = match (four.rows[0].l2_to_next, four.rows[1].norm) {
        (Some(d), Some(u)) => Some(norm3(d) / norm3(u)),
        _ => None,
    };
    at.push((four.end, four.ratios.first().map(|q| q.ratio), rel_end));
    let _ = writeln!(
        md,
        "{intro}\n\n\
         | t (s) | ratio m = {m} (u / v / w) | ‖u_{m} − u_{}‖ / ‖u_{}‖ | kinetic energy {} | writhe {} |\n|---|---|---|---|---|",
        2 * m,
        2 * m,
        four.rows
            .iter()
            .take(3)
            .map(|r| format!("{}³", r.cells))
            .collect::<Vec<_>>()
            .join(" / "),
        four.rows
            .iter()
            .take(3)
            .map(|r| format!("{}³", r.cells))
            .collect::<Vec<_>>()
            .join(" / "),
    );
    let col = |t: f64, f: fn(&converge::Motion) -> f64| {
        four.rows
            .iter()
            .take(3)
            .map(|r| {
                r.motion_at(t)
                    .map_or("–".into(), |x| format!("{:.2e}", f(&x)))
            })
            .collect::<Vec<_>>()
            .join(" / ")
    };
    for (t, q, rel) in &at {
        let _ = writeln!(
            md,
            "| {t} | {} | {} | {} | {} |",
            q.map_or("–".into(), triple),
            rel.map_or("–".into(), |v| format!("{v:.3}")),
            col(*t, |x| x.kinetic_energy),
            col(*t, |x| x.writhe)
        );
    }
    let _ = writeln!(md);
    // The growth rate of each rung's instability over the 10 s before the
    // last comparison: KE ∝ e^{2σt} while the ring is near the circle.
    let (t1, t2) = (b.end - 15.0, b.end - 5.0);
    if t1 > 0.0 {
        let rates: Vec<(usize, f64)> = four
            .rows
            .iter()
            .take(3)
            .filter_map(|r| Some((r.cells, converge::growth_rate(&r.motion, t1, t2)?)))
            .collect();
        if rates.len() == 3 {
            let _ = writeln!(
                md,
                "Growth rate σ of the instability from the kinetic energy between t = {t1} and {t2} s \
                 (KE ∝ e^(2σt)): {}.\n",
                rates
                    .iter()
                    .map(|(n, s)| format!("{s:.3}/s on {n}³"))
                    .collect::<Vec<_>>()
                    .join(", ")
            );
        }
    }
    // When each rung's ring leaves the circle: its writhe first reaching
    // ONSET_WRITHE, interpolated in ln|Wr| between the 1 s samples.
    let onset_wr = converge::ONSET_WRITHE;
    let onsets: Vec<Option<f64>> = four
        .rows
        .iter()
        .take(3)
        .map(|r| converge::onset(&r.motion))
        .collect();
    if let [Some(a), Some(b2), Some(c)] = onsets[..] {
        let (m2, m4) = (2 * m, 4 * m);
        let _ = writeln!(
            md,
            "Onset, the time the writhe first reaches {onset_wr}: {a:.1} s on {m}³, {b2:.1} s on {m2}³, {c:.1} s on \
             {m4}³. The onset moves by {:.1} s from {m}³ to {m2}³ and by {:.1} s from {m2}³ to {m4}³: {}.\n",
            a - b2,
            b2 - c,
            match (a - b2) / (b2 - c) {
                q if q < 0.0 => format!(
                    "it is not monotone in h (the {m2}³ ring leaves the circle first), so these rungs are not in \
                     the asymptotic range of the onset time"
                ),
                q => format!(
                    "a ratio of {q:.2} (2 for an onset converging at first order, 4 at second)"
                ),
            }
        );
    } else if onsets.iter().any(Option::is_some) {
        let each = four
            .rows
            .iter()
            .take(3)
            .zip(&onsets)
            .map(|(r, t)| {
                t.map_or(format!("not by {} s on {}³", four.end, r.cells), |t| {
                    format!("{t:.1} s on {}³", r.cells)
                })
            })
            .collect::<Vec<_>>()
            .join(", ");
        let _ = writeln!(
            md,
            "Onset, the time the writhe first reaches {onset_wr}: {each}.\n"
        );
    }
    let end_ke: Vec<f64> = four
        .rows
        .iter()
        .take(3)
        .filter_map(|r| r.motion_at(four.end).map(|x| x.kinetic_energy))
        .collect();
    if let ([k0, k1, ..], Some(rel)) = (end_ke.as_slice(), rel_end) {
        let (m2, m4) = (2 * m, 4 * m);
        let reading = if rel > 0.7 && k0 / k1 < 0.1 {
            format!(
                "the {m}³ ring has not yet left the circle while the finer ones are buckling, so the m = {m} \
                 ratio sets the {m2}³ flow itself against the {m2}³–{m4}³ difference. It is not an order of \
                 convergence; it measures how much later the {m}³ ring's instability grows"
            )
        } else if rel > 0.7 {
            format!(
                "the {m}³–{m2}³ difference is as large as the flow itself, so the rungs are outside the \
                 asymptotic range and the ratio is not an order of convergence"
            )
        } else {
            "the rungs are at comparable stages of the motion, so the ratio is an error ratio"
                .to_string()
        };
        let _ = writeln!(
            md,
            "At t = {} s the {m}³ ring's flow has {:.2}% of the {m2}³ ring's kinetic energy, and ‖u_{m} − u_{m2}‖ \
             is {:.2} of ‖u_{m2}‖: {reading}.\n",
            four.end,
            100.0 * k0 / k1,
            rel,
        );
    }
}

/// The seed of the seeded ladder, cm: A of the lift A sin(2s/r0), 0.4% of
/// the ring's radius, well above the discretisation's own seeds (the rungs'
/// writhe is ≤ 4e-5 at 15 s without it) and small enough to start linear.
pub const SEED: f64 = 0.01;

/// The seeded ladder: the paper's rungs with c = h of the coarsest (so
/// c/h ≥ 1 on every rung) and the ring lifted by [`SEED`].
fn seeded_delta(b: &Table4) -> converge::Delta {
    let length = converge::rung_scene(b.rungs[0], b.end, b.delta_width)
        .map_or(f64::NAN, |s| s.domain.length);
    converge::Delta {
        width: Some(length / b.rungs[0] as f64),
        coarse_kernel: KernelShape::FourPoint,
        advection: Advection::Upwind,
        bend_perturbation: Some(SEED),
    }
}

/// The placement runs: the paper's ring on the first two rungs as in the
/// ladder, moved by half a cell and with twice the points; the seeded ring
/// on the coarsest rung as in the ladder and moved.
fn placement_runs(b: &Table4, work: &Path, backend: &Backend) -> Result<Vec<PlacementRow>> {
    let mut runs = Vec::new();
    for (_, s) in first_rungs(b)? {
        for v in [Variant::AsLadder, Variant::Moved, Variant::TwicePoints] {
            runs.push((s.clone(), v));
        }
    }
    let (_, seeded) = ladder_rungs(b, &seeded_delta(b), 1)?.remove(0);
    for v in [Variant::AsLadder, Variant::Moved] {
        runs.push((seeded.clone(), v));
    }
    placement::placement_rows(
        &work.join("table4-placement").join("rows.json"),
        &runs,
        backend,
    )
}

/// The section on translation invariance and the seed.
fn why_the_coarse_rung_lags(
    md: &mut String,
    b: &Table4,
    drags: &[placement::RungDrag],
    place: &[PlacementRow],
) -> Result<()> {
    let m = b.rungs[0];
    let _ = writeln!(
        md,
        "### Why the {m}³ rung lags: a δ two nodes wide is not translation invariant\n\n\
         The immersed boundary literature asks more of φ than (37)-(38): Peskin's kernels also keep \
         Σ_j φ(r − j)² independent of r, so that a point interacts with itself through the grid alike wherever it \
         sits (C. S. Peskin, \"The immersed boundary method\", Acta Numerica 11 (2002) 479–517, §6, \
         doi:10.1017/S0962492902000077; Y. Bao, J. Kaye and C. S. Peskin, J. Comput. Phys. 316 (2016) 139–144, \
         build kernels for this \"grid translational invariance\"). A δ that spans two nodes cannot keep it, \
         whatever its φ: with weights w₀ + w₁ = 1 on the two nodes, w₀² + w₁² is 1 at a node and 1/2 midway. \
         ibrod's kernels, c·h·Σw² per axis over 64 positions across a cell:\n"
    );
    placement::kernel_table(md)?;
    let _ = writeln!(
        md,
        "Each rung's rod straightened (the ring's Δs and δ in the ring's box; steady Stokes solves as in the \
         open-rod rows), with its axis on grid nodes and midway between them:\n"
    );
    placement::drag_table(md, drags);
    let half: Vec<&placement::RungDrag> = drags
        .iter()
        .filter(|d| (d.c_over_h - 0.5).abs() < 1e-9)
        .collect();
    let whole: Vec<&placement::RungDrag> = drags.iter().filter(|d| d.c_over_h >= 1.0).collect();
    let worst = |ds: &[&placement::RungDrag], i: usize| {
        ds.iter()
            .map(|d| d.placement_spread()[i])
            .fold(0.0, f64::max)
    };
    if !half.is_empty() && !whole.is_empty() {
        let _ = writeln!(
            md,
            "At c = h/2 the rod's rotational drag changes by up to {:.0}% and its translational drag by {:.0}% with \
             where it sits, with either φ; at c/h ≥ 1 by at most {:.1}% and {:.1}%. A ring's points sweep every \
             placement, so on the c = h/2 rung its drag varies along it with the lattice.\n",
            100.0 * worst(&half, 0),
            100.0 * worst(&half, 1),
            100.0 * worst(&whole, 0),
            100.0 * worst(&whole, 1)
        );
    }
    let (t1, t2) = (b.end - 15.0, b.end - 5.0);
    let _ = writeln!(
        md,
        "The ring: the first two rungs' rings as in the ladder, with their centre moved by half their own cell, \
         and with twice the points; then the seeded ring below on the {m}³ rung with c = h. Onset: the writhe \
         first reaching {}.\n",
        converge::ONSET_WRITHE
    );
    placement::placement_table(md, place, (t1, t2));
    let find = |cells: usize, v: Variant, seeded: bool| {
        place
            .iter()
            .find(|r| r.cells == cells && r.variant == v && r.bend_perturbation.is_some() == seeded)
    };
    let end_ke = |r: Option<&PlacementRow>| r.and_then(|r| r.at(r.end)).map(|x| x.kinetic_energy);
    let change = |cells: usize, seeded: bool| match (
        end_ke(find(cells, Variant::AsLadder, seeded)),
        end_ke(find(cells, Variant::Moved, seeded)),
    ) {
        (Some(a), Some(z)) => Some((
            a.max(z) / a.min(z),
            find(cells, Variant::AsLadder, seeded)?.delta_over_h,
        )),
        _ => None,
    };
    let m2 = b.rungs.get(1).copied().unwrap_or(2 * m);
    if let (Some((f1, q1)), Some((f2, q2))) = (change(m, false), change(m2, false)) {
        let seeded = change(m, true).map_or(String::new(), |(f, q)| {
            format!(
                "; the seeded ring at c/h = {q} changes it by a factor {f:.2} when moved, so where the ring sits \
                 stops mattering once c ≥ h and a seed larger than the discretisation's sets the motion"
            )
        });
        let _ = writeln!(
            md,
            "Moving the ring by half a cell changes the kinetic energy at t = {} s by a factor {f1:.1} on {m}³ \
             (c/h = {q1}) and {f2:.2} on {m2}³ (c/h = {q2}){seeded}. On the c = h/2 rung the lattice decides \
             when the ring leaves the circle, so the stage of that rung's ring at t = {} s, and the m = {m} ratio \
             with it, depend on where the ring sits, which the paper does not state.\n",
            b.end, b.end
        );
    }
    Ok(())
}

/// The seeded ladder's text and timing table.
fn seeded_text(md: &mut String, b: &Table4, seeded: &Report, dt_rows: &[TimeStepRow]) {
    let d = seeded_delta(b);
    let c = d.width.unwrap_or(f64::NAN);
    let ratios: Vec<String> = seeded
        .rows
        .iter()
        .map(|r| format!("{}", r.delta_over_h))
        .collect();
    let _ = writeln!(
        md,
        "### A ladder that converges: the writhing mode seeded, c ≥ h on every rung\n\n\
         The paper's perturbation (21)-(22) turns the triads of the circle by ε sin(s/r0). For a1 = a2 that is a \
         twist wave: its moment a3τ D³ acts along the centreline and exerts no bending force at first order, and \
         k = 1 is no writhing mode (a circle's unstable modes have k ≥ 2, the k = 1 lift is a tilt). So the ring \
         leaves the circle from whatever seed its discretisation supplies, and when it does is not a converging \
         quantity. Lifting the ring by A sin(2s/r0) (`rod.bend_perturbation = A`) seeds the figure-eight mode \
         itself. With A = {} cm and c = {c} on every rung (c/h = {}), `ibrod converge --rungs {} --end {} \
         --delta-width {c} --bend-perturbation {}`:\n",
        d.bend_perturbation.unwrap_or(f64::NAN),
        ratios.join(", "),
        b.rungs
            .iter()
            .map(|n| n.to_string())
            .collect::<Vec<_>>()
            .join(","),
        b.end,
        d.bend_perturbation.unwrap_or(f64::NAN),
    );
    timing_table(
        md,
        b,
        seeded,
        "The seeded ladder compared at the same times, with each rung's kinetic energy and writhe.",
    );
    let _ = writeln!(
        md,
        "Its first two rungs again with Δt halved, on their own grids:\n\n\
         | grid | Δt (s) | ‖u(Δt) − u(Δt/2)‖ (u / v / w) | ‖u_m − u_2m‖ of the ladder | time part / ladder difference | wall s |\n|---|---|---|---|---|---|"
    );
    time_step_table(md, dt_rows, seeded);
    let mean = |v: [f64; 3]| (v[0] + v[1] + v[2]) / 3.0;
    let series: Vec<(f64, f64)> = seeded
        .earlier
        .iter()
        .filter_map(|c| Some((c.time, mean(c.ratios.first()?.ratio))))
        .chain(seeded.ratios.first().map(|q| (seeded.end, mean(q.ratio))))
        .collect();
    if let Some(&(_, at_end)) = series.last() {
        let near = |order: f64, tol: f64| -> String {
            let t: Vec<String> = series
                .iter()
                .filter(|(_, r)| (r - order).abs() <= tol)
                .map(|(t, _)| format!("{t} s"))
                .collect();
            if t.is_empty() {
                "no comparison time".into()
            } else {
                t.join(", ")
            }
        };
        let (lo, hi) = series
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), (_, r)| {
                (lo.min(*r), hi.max(*r))
            });
        let reading = if (at_end - 2.0).abs() <= 0.5 {
            "With the rungs leaving the circle together, the ladder converges at first order, as the paper's did."
        } else if (at_end - 4.0).abs() <= 1.0 {
            "With the rungs leaving the circle together, the differences shrink about fourfold per halving of h: \
             at these rungs ibrod converges at about second order, faster than the paper's first order. With the \
             δ width fixed, the spatial operators are second order in h; the first-order parts of the scheme \
             (Δt ∝ h, the upwind form) must be the smaller at these rungs for the ratio to be near 4 (the Δt rows \
             above measure the time step's), and would set the order on finer grids. The paper's ratios of 2 at m = 32 came from a ladder \
             whose coarse rung is the c = h/2 one above, whose stage at t = 40 s depends on where its ring sits."
        } else {
            "Even seeded, the ratio at the end is not near 2 or 4; see the table for the stages."
        };
        let _ = writeln!(
            md,
            "Mean ratio m = {} at t = {} s: {at_end:.2}, and {lo:.2} to {hi:.2} over the comparison times (paper, its \
             own ladder: {:.2}); within 0.5 of 2 at {}, within 1 of 4 at {}. {reading}\n",
            b.rungs[0],
            seeded.end,
            mean(PAPER[0].1),
            near(2.0, 0.5),
            near(4.0, 1.0),
        );
    }
}

/// The Δt rows beside the ladder's differences at the end, and what share
/// of them the time step is.
fn time_step_table(md: &mut String, dt_rows: &[TimeStepRow], four: &Report) {
    let mut time_share = Vec::new();
    for (i, t) in dt_rows.iter().enumerate() {
        let ladder_diff = four.rows.get(i).and_then(|x| x.l2_to_next);
        let share = ladder_diff.map(|d| std::array::from_fn::<f64, 3, _>(|c| 2.0 * t.l2[c] / d[c]));
        if let Some(s) = share {
            time_share.push((t.cells, s));
        }
        let _ = writeln!(
            md,
            "| {}³ | {} | {} | {} | {} | {:.0} |",
            t.cells,
            t.dt,
            t.l2.map(|v| format!("{v:.3e}")).join(" / "),
            ladder_diff.map_or("–".into(), |d| d.map(|v| format!("{v:.3}")).join(" / ")),
            share.map_or("–".into(), |s| s.map(|v| format!("{v:.3}")).join(" / ")),
            t.wall_s
        );
    }
    if !time_share.is_empty() {
        let worst = |s: &[f64; 3]| s.iter().copied().fold(0.0, f64::max);
        let each = time_share
            .iter()
            .map(|(n, s)| format!("{:.2}% on {n}³", 100.0 * worst(s)))
            .collect::<Vec<_>>()
            .join(" and ");
        let all = time_share.iter().map(|(_, s)| worst(s)).fold(0.0, f64::max);
        let _ = writeln!(
            md,
            "\nThe time-step error (2‖u(Δt) − u(Δt/2)‖) is at most {each} of the ladder's difference: {}.\n",
            if all < 0.25 {
                "the time step is not what the ladder's differences are made of"
            } else {
                "the time step is a large part of the ladder's differences"
            }
        );
    }
}
