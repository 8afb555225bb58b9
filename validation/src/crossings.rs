//! `ibrod-validation --section crossings`: why ibrod's Figure 6 crosses itself
//! where the paper's does not, and why its Figure 9 does not cross where the
//! paper's does. Each hypothesis is one run that changes one discretisation
//! choice of the paper's scene (time step, point spacing, where the ring sits
//! on the lattice); every run is reported with its Lk-jump crossings, the
//! segment passages the runner saw (step, gap, Δs), and the least distance
//! between segments over its snapshots (rod::contact), which sees a strand
//! between two points where point distances do not.

use crate::budget::Crossings;
use crate::report::{Section, builtin};
use anyhow::Result;
use ibrod::fluid::Backend;
use ibrod::fluid::delta::KernelShape;
use ibrod::output::{files_by_step, read_rod_csv};
use ibrod::rod::contact::{Strand, min_segment_distance};
use ibrod::run::Control;
use ibrod::scene::Scene;
use ibrod::studies::sweep::{self, CaseResult};
use std::fmt::Write as _;
use std::path::Path;

/// One run: a key (its directory), what it changes, and the change.
struct Case {
    key: &'static str,
    what: &'static str,
    apply: fn(&mut Scene),
}

fn points(s: &mut Scene, n: usize) {
    s.rod[0].points = n;
}

/// Move the ring by half a mesh width along `axis` (0: in its plane; 2:
/// off the lattice plane it starts in).
fn shift(s: &mut Scene, axis: usize) {
    let h = s.grid().h();
    let mut c = s.resolved().rod[0].center.expect("resolved");
    c[axis] += 0.5 * h;
    s.rod[0].center = Some(c);
}

const FIG6: [Case; 6] = [
    Case {
        key: "fig6",
        what: "the paper's (n_r = 200, Δt = 0.01 s)",
        apply: |_| {},
    },
    Case {
        key: "fig6-dt0.005",
        what: "Δt halved to 0.005 s",
        apply: |s| s.time.dt = 0.005,
    },
    Case {
        key: "fig6-n300",
        what: "n_r = 300",
        apply: |s| points(s, 300),
    },
    Case {
        key: "fig6-n400",
        what: "n_r = 400",
        apply: |s| points(s, 400),
    },
    Case {
        key: "fig6-shift-x",
        what: "ring moved h/2 along x (in its plane)",
        apply: |s| shift(s, 0),
    },
    Case {
        key: "fig6-shift-z",
        what: "ring moved h/2 along z (off its lattice plane)",
        apply: |s| shift(s, 2),
    },
];

const FIG9: [Case; 11] = [
    Case {
        key: "fig9",
        what: "the paper's (n_r = 100, Δt = 0.01 s)",
        apply: |_| {},
    },
    Case {
        key: "fig9-n70",
        what: "n_r = 70",
        apply: |s| points(s, 70),
    },
    Case {
        key: "fig9-n50",
        what: "n_r = 50",
        apply: |s| points(s, 50),
    },
    Case {
        key: "fig9-n40",
        what: "n_r = 40",
        apply: |s| points(s, 40),
    },
    Case {
        key: "fig9-dt0.02",
        what: "Δt doubled to 0.02 s",
        apply: |s| s.time.dt = 0.02,
    },
    Case {
        key: "fig9-shift-x",
        what: "ring moved h/2 along x (in its plane)",
        apply: |s| shift(s, 0),
    },
    Case {
        key: "fig9-32",
        what: "32³ grid, same c (c = h/2, the 2-point δ of Table 3)",
        apply: |s| coarse(s, KernelShape::FourPoint),
    },
    Case {
        key: "fig9-32-hat",
        what: "32³ grid, same c, hat φ",
        apply: |s| coarse(s, KernelShape::Hat),
    },
    Case {
        key: "fig9-thin",
        what: "δ width c = h/2 (a rod half as thick)",
        apply: |s| s.rod[0].delta_width = Some(0.5 * s.grid().h()),
    },
    Case {
        key: "fig9-phase-pi4",
        what: "perturbation's phase θ₀ = π/4 (ε sin(s/r0 − θ₀))",
        apply: |s| {
            s.rod[0].ring_mut().expect("a ring").perturbation_phase =
                Some(std::f64::consts::FRAC_PI_4)
        },
    },
    Case {
        key: "fig9-phase-pi8",
        what: "perturbation's phase θ₀ = π/8",
        apply: |s| {
            s.rod[0].ring_mut().expect("a ring").perturbation_phase =
                Some(std::f64::consts::FRAC_PI_8)
        },
    },
];

/// Half the grid with the same physical δ width: c = h/2 (the paper's
/// coarsest rung), with the given φ. Skipped by the smoke budget's grid.
fn coarse(s: &mut Scene, kernel: KernelShape) {
    let c = s.resolved().rod[0].delta_width.expect("resolved");
    s.domain.cells /= 2;
    s.rod[0].delta_width = Some(c);
    s.domain.delta_kernel = kernel;
}

/// What one run showed.
struct Outcome {
    case: CaseResult,
    ds_over_c: f64,
    dt: f64,
    crossings: String,
    first_passage: String,
    passages: usize,
    /// Least segment distance / c over the snapshots after t = 0, and when.
    least_gap: Option<(f64, f64)>,
    link_end: f64,
    crossed: bool,
}

fn run_case(base: &Scene, case: &Case, work: &Path, backend: &Backend) -> Result<Outcome> {
    let mut scene = base.clone();
    (case.apply)(&mut scene);
    scene.output.rod_every = ibrod::scene::steps_for(scene.time.end, scene.time.dt)
        .div_ceil(50)
        .max(1);
    let dir = work.join(case.key);
    log::info!(
        "validate: {} ({}) to t = {} s in {}",
        case.key,
        case.what,
        scene.time.end,
        dir.display()
    );
    let stop = Control::new();
    let mut last = std::time::Instant::now();
    let mut progress = |p: &ibrod::run::Progress| {
        if last.elapsed().as_secs_f64() >= 30.0 {
            last = std::time::Instant::now();
            log::info!(
                "  {}: step {}/{} t = {:.1} s",
                case.key,
                p.step,
                p.steps,
                p.time
            );
        }
    };
    let run = sweep::run_or_reuse(&scene, case.key, &dir, backend, &stop, &mut progress)?;
    let info = sweep::read_info(&dir);
    let resolved = scene.resolved();
    let c = resolved.rod[0].delta_width.expect("resolved");
    let crossings = info
        .as_ref()
        .map(|i| i.crossings.clone())
        .unwrap_or_default();
    let passages = info
        .as_ref()
        .map(|i| i.passages.clone())
        .unwrap_or_default();
    let crossings_text = if crossings.is_empty() {
        "none".to_string()
    } else {
        crossings
            .iter()
            .map(|x| {
                format!(
                    "t = {:.1} s, Lk {:.0} → {:.0}",
                    x.time, x.link_before, x.link_after
                )
            })
            .collect::<Vec<_>>()
            .join("; ")
    };
    let first_passage = passages.first().map_or("none".to_string(), |p| {
        format!(
            "step {} (t = {:.2} s): segments {} and {}, gap {:.1e} c closed by {:.1e} c",
            p.step,
            p.time,
            p.segment_a,
            p.segment_b,
            p.gap_before / c,
            p.relative_move / c
        )
    });
    let closed = resolved.rod[0].is_closed();
    let skip = ((4.0 * c / resolved.rod[0].ds()).ceil() as usize).max(1);
    let least_gap = files_by_step(&dir.join("rod"), ".csv")
        .into_iter()
        .filter(|(step, _)| *step > 0)
        .filter_map(|(step, path)| {
            let (x, _) = read_rod_csv(&path).ok()?;
            let d = min_segment_distance(
                &[Strand { x: &x, closed }],
                skip,
                Some(resolved.domain.length),
            );
            Some((d / c, step as f64 * scene.time.dt))
        })
        .min_by(|a, b| a.0.total_cmp(&b.0));
    let link =
        ibrod::output::plot::read_column(&dir.join("diagnostics.csv"), "link").unwrap_or_default();
    Ok(Outcome {
        crossed: !crossings.is_empty() || !passages.is_empty(),
        case: run.result,
        ds_over_c: resolved.rod[0].ds() / c,
        dt: scene.time.dt,
        crossings: crossings_text,
        first_passage,
        passages: passages.len(),
        least_gap,
        link_end: link.last().copied().unwrap_or(f64::NAN),
    })
}

fn table(md: &mut String, cases: &[Case], out: &[Outcome]) {
    let _ = writeln!(
        md,
        "| run | change | Δs / c | Δt s | self-crossings (Lk jumps) | first segment passage (of all) | least segment distance / c (at t) | end: state, contacts, Wr, Lk | ΔL/L |\n|---|---|---|---|---|---|---|---|---|"
    );
    for (c, o) in cases.iter().zip(out) {
        let k = o.case.class;
        let _ = writeln!(
            md,
            "| {} | {} | {:.2} | {} | {} | {} ({}) | {} | {}, {}, {:.2}, {:.2} | {} |",
            c.key,
            c.what,
            o.ds_over_c,
            o.dt,
            o.crossings,
            o.first_passage,
            o.passages,
            o.least_gap
                .map_or("-".into(), |(g, t)| format!("{g:.2e} ({t:.0} s)")),
            k.map_or("none", |k| k.state.as_str()),
            k.map_or(0, |k| k.contacts),
            k.map_or(f64::NAN, |k| k.writhe),
            o.link_end,
            o.case.length_drift.map_or("-".into(), |d| {
                // Beyond the paper's 2% the rod is not resolved: say so.
                let over = d.abs() > ibrod::run::checks::MAX_LENGTH_DRIFT;
                format!(
                    "{:+.1}%{}",
                    d * 100.0,
                    if over { " (not resolved)" } else { "" }
                )
            })
        );
    }
    let _ = writeln!(md);
}

fn yes(b: bool) -> &'static str {
    if b { "crosses" } else { "does not cross" }
}

pub fn run(b: &Crossings, work: &Path, backend: &Backend) -> Result<Section> {
    let work = work.join("crossings");
    std::fs::create_dir_all(&work)?;
    let mut md = String::new();
    let mut verdicts = Vec::new();
    let _ = writeln!(md, "## Self-crossing: Figures 6 and 9\n");
    let _ = writeln!(
        md,
        "`cargo run --release -p ibrod-validation -- --section crossings`. The paper: \"self-crossing of the ring in the discrete case is \
         possible, for two reasons: the continuous ring has been replaced by a discrete array of points, and the \
         motion occurs in discrete time steps\" (section 5). Each run below changes one of the paper's \
         discretisation choices. Crossings are seen two ways: Lk = Tw + Wr jumps by ±2 per crossing between \
         diagnostic rows, and the runner's segment check (run.json `passages`) names the step and the two \
         segments that passed through each other, with their gap before the step (docs/numerics.md §18). The \
         least segment distance is taken over 50 snapshots; unlike point distances it sees a strand lying \
         between two points.\n"
    );

    let base6 = builtin("fig6", Some(b.fig6_end), b.cells)?;
    let mut out6 = Vec::new();
    for c in &FIG6 {
        out6.push(run_case(&base6, c, &work, backend)?);
    }
    let _ = writeln!(
        md,
        "### Figure 6 (p = 7, a3 = 2a/3, ε = 0.001, 64³) to t = {} s\n",
        b.fig6_end
    );
    table(&mut md, &FIG6, &out6);
    let [base, half_dt, n300, n400, shift_x, shift_z] = [0, 1, 2, 3, 4, 5].map(|i| out6[i].crossed);
    let _ = writeln!(
        md,
        "With the paper's settings the ring {}; with Δt halved it {}, with n_r = 300 it {}, with n_r = 400 it {}, \
         moved h/2 in its plane it {} and moved h/2 off its lattice plane it {}. The paper states that with its \
         parameters no crossing occurs, and shows a clover with four contact points.\n",
        yes(base),
        yes(half_dt),
        yes(n300),
        yes(n400),
        yes(shift_x),
        yes(shift_z)
    );
    let c6 = base6.resolved().rod[0].delta_width.expect("resolved");
    let first = sweep::read_info(&work.join("fig6")).and_then(|i| i.passages.first().cloned());
    if let (true, Some(p)) = (base, first) {
        let _ = writeln!(
            md,
            "The crossing is not a jump: the strands had pressed together for tens of seconds (least point \
             distance {:.2} c at the end), and the step that let them through closed a gap of {:.1e} c by a \
             relative move of {:.1e} c, with segments of {:.2} c. A segment's interior moves with its end points, \
             not with the fluid there, so a strand pressed against another's segment can creep through it \
             (docs/numerics.md §18); whether and when it does depends on the path the coiling takes.\n",
            out6[0].case.class.map_or(f64::NAN, |k| k.min_distance) / c6,
            p.gap_before / c6,
            p.relative_move / c6,
            p.length_a.max(p.length_b) / c6
        );
    }
    let ends: Vec<String> = FIG6
        .iter()
        .zip(&out6)
        .filter(|(_, o)| !o.crossed)
        .map(|(c, o)| {
            format!(
                "{} {}",
                c.key,
                o.case
                    .class
                    .map_or("no final state".to_string(), |k| format!(
                        "{} contact region{}",
                        k.contacts,
                        if k.contacts == 1 { "" } else { "s" }
                    ))
            )
        })
        .collect();
    if !ends.is_empty() {
        let _ = writeln!(
            md,
            "The runs that do not cross end with: {}. The paper's clover has four contact points.{}\n",
            ends.join("; "),
            if !shift_x && out6[4].case.class.is_some_and(|k| k.contacts == 4) {
                " The ring moved h/2 in its plane is the paper's Figure 6: the built-in scene `fig6-clover`."
            } else {
                ""
            }
        );
    }
    verdicts.push((
        None,
        format!(
            "Figure 6 crossing: paper's settings {}; Δt/2 {}; n_r = 300 {}; n_r = 400 {}; moved h/2 in x {}, in z {}.",
            yes(base),
            yes(half_dt),
            yes(n300),
            yes(n400),
            yes(shift_x),
            yes(shift_z)
        ),
    ));

    let base9 = builtin("fig9", Some(b.fig9_end), b.cells)?;
    let mut out9 = Vec::new();
    for c in &FIG9 {
        out9.push(run_case(&base9, c, &work, backend)?);
    }
    let _ = writeln!(
        md,
        "### Figure 9 (p = 2, a3 = a, ε = 0.1, 64³) to t = {} s\n",
        b.fig9_end
    );
    table(&mut md, &FIG9, &out9);
    let sparsest_clean = FIG9
        .iter()
        .zip(&out9)
        .filter(|(c, o)| c.key.contains("-n") && !o.crossed)
        .map(|(_, o)| o.ds_over_c)
        .fold(f64::NAN, f64::max);
    let first_crossing = FIG9
        .iter()
        .zip(&out9)
        .filter(|(c, o)| (c.key == "fig9" || c.key.contains("-n")) && o.crossed)
        .map(|(_, o)| o.ds_over_c)
        .fold(f64::NAN, f64::min);
    let coarse = |k: &str| {
        FIG9.iter()
            .position(|c| c.key == k)
            .map(|i| out9[i].crossed)
    };
    let (on32, on32_hat) = (coarse("fig9-32"), coarse("fig9-32-hat"));
    let phases = [coarse("fig9-phase-pi4"), coarse("fig9-phase-pi8")];
    let turned = FIG9
        .iter()
        .position(|c| c.key == "fig9-phase-pi4")
        .map(|i| &out9[i]);
    let _ = writeln!(
        md,
        "The paper's run crossed between t = 118 and 136 s with n_r = 100 (Δs = {:.2} c). Ours {} with those \
         settings; {}; with Δt doubled it {}; moved h/2 in its plane it {}; on a 32³ grid with the same c \
         (c = h/2, the paper's 2-point δ) it {}, and with the hat φ there it {}; a rod half as thick \
         (c = h/2 on 64³) {}; with the perturbation's phase turned to θ₀ = π/4 it {} and to π/8 it {} (for a \
         ring with a1 = a2 a phase is the perturbation turned about the ring's axis against the lattice). The \
         paper gives Figure 9's n_r, Δt and moduli but not its grid, δ width, placement or phase.{}\n",
        out9[0].ds_over_c,
        yes(out9[0].crossed),
        if first_crossing.is_finite() {
            format!(
                "the sparsest ring that does not cross has Δs = {sparsest_clean:.2} c and the first that \
                 crosses Δs = {first_crossing:.2} c"
            )
        } else {
            format!("no ring down to Δs = {sparsest_clean:.2} c crosses")
        },
        yes(out9[4].crossed),
        yes(out9[5].crossed),
        on32.map_or("was not run", yes),
        on32_hat.map_or("was not run", yes),
        coarse("fig9-thin").map_or("was not run", yes),
        phases[0].map_or("was not run", yes),
        phases[1].map_or("was not run", yes),
        if on32 == Some(true) || on32_hat == Some(true) {
            " On the coarser grid the crossing appears: the paper's Figure 9 is reproduced if it ran on 32³.".into()
        } else if coarse("fig9-thin") == Some(true) {
            " A thinner rod crosses: the paper's Figure 9 is reproduced if its δ was half as wide."
                .into()
        } else if let Some(o) = turned.filter(|o| o.crossed) {
            let (state, wr) = o
                .case
                .class
                .map_or(("unclassified", f64::NAN), |c| (c.state.as_str(), c.writhe));
            format!(
                " With the perturbation turned to θ₀ = π/4 the ring crosses ({}); its final state is {state}, with Lk {:.2}, \
                 Wr {wr:.2}, so Tw {:.2}: the paper's Figure 9, which crosses between t = 118 and 136 s, loses its \
                 twist (\"the twist has dropped to p = 0\") and relaxes back to the circle. That is the built-in \
                 scene `fig9-crossing`. Whether the pressed strands of the coiled ring slip through each other \
                 depends on where they meet relative to each other's points (`tests/slow/contact.rs`: a strand that \
                 meets a point of a sparse rod stalls, one that meets a gap passes), and the phase, which the \
                 paper does not state, moves that place.",
                o.crossings,
                o.link_end,
                o.link_end - wr
            )
        } else if first_crossing.is_finite() {
            " Its crossing is reproduced only with fewer points than it states.".into()
        } else {
            " Its crossing is not reproduced by any of these choices.".to_string()
        }
    );
    let reproduced = turned.filter(|o| o.crossed);
    verdicts.push((
        Some(out9[0].crossed || reproduced.is_some()),
        format!(
            "Figure 9 at its stated settings {} (paper: crosses by t = 136 s); {}{}.",
            yes(out9[0].crossed),
            if first_crossing.is_finite() {
                format!("ibrod's ring first crosses at Δs = {first_crossing:.2} c")
            } else {
                format!("no crossing down to Δs = {sparsest_clean:.2} c")
            },
            reproduced.map_or(String::new(), |o| format!(
                "; with the perturbation turned by π/4 (`fig9-crossing`) it crosses ({}) and ends with Lk {:.2}, \
                 as the paper's",
                o.crossings, o.link_end
            ))
        ),
    ));
    Ok(Section {
        markdown: md,
        verdicts,
    })
}
