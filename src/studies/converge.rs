//! `ibrod converge`: the paper's convergence study (section 5, Tables 3 and
//! 4). The same physical problem is run on a ladder of grids (N³ with n_r
//! and Δt scaled with h), the final velocity fields are compared in the
//! discrete L² norm on the nodes common to consecutive grids, and the ratios
//! ‖u_m − u_2m‖ / ‖u_2m − u_4m‖ are reported per component (≈ 2 for first
//! order; the paper reports 1.86–2.22 at t = 40 s).

use crate::fluid::VectorField;
use crate::fluid::delta::KernelShape;
use crate::fluid::{Advection, Backend, BackendKind, Precision};
use crate::run::Schedule;
use crate::scene::{Scene, steps_for};
use crate::session::Session;
use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};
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
    for (name, field, n) in [("coarse", coarse, n_coarse), ("fine", fine, n_fine)] {
        for (d, c) in field.c.iter().enumerate() {
            if c.len() != n.pow(3) {
                bail!(
                    "{name} field component {d} has {} values, expected {n}³ = {}",
                    c.len(),
                    n.pow(3)
                );
            }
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

/// Per component, the discrete L² norm sqrt(Σ |u|² h³) of a field on its
/// own N³ grid (N from the field's length): the size a difference from
/// [`l2_common`] is read against.
pub fn l2_norm(u: &VectorField, length: f64) -> [f64; 3] {
    let n = (u.c[0].len() as f64).cbrt().round();
    let h = length / n;
    let h3 = h * h * h; // as in l2_common, so the two agree to the bit
    u.c.each_ref()
        .map(|c| (c.iter().map(|x| x * x).sum::<f64>() * h3).sqrt())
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

/// What a ladder changes in its rung scenes: the δ, one physical width for
/// every rung (None: the scenes' h₆₄) and φ on the rungs where c = h/2
/// (where the 4-point φ breaks (38)); the advection form of every rung
/// (the paper's upwind by default); and a seed of the writhing mode, the
/// ring lifted by A sin(2s/r0) (`rod.bend_perturbation`; the paper has
/// none, so its rungs leave the circle from their discretisations' seeds).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Delta {
    pub width: Option<f64>,
    pub coarse_kernel: KernelShape,
    pub advection: Advection,
    pub bend_perturbation: Option<f64>,
}

impl Delta {
    pub fn width(width: f64) -> Delta {
        Delta {
            width: Some(width),
            ..Delta::default()
        }
    }

    /// Rung `n`'s scene to `end` as this ladder runs it.
    pub fn rung_scene(&self, n: usize, end: f64) -> Result<Scene> {
        let mut s = rung_scene(n, end, self.width)?;
        // The coarse kernel is the point of the option: rungs where c = h/2,
        // where the 4-point φ breaks (37)-(38), take it.
        let h = s.grid().h();
        let c = s.rod[0].delta_width.unwrap_or(h);
        if (c / h - 0.5).abs() < 1e-9 {
            s.domain.delta_kernel = self.coarse_kernel;
        }
        s.fluid.advection = self.advection;
        if self.bend_perturbation.is_some() {
            s.rod[0].ring_mut().expect("a ring").bend_perturbation = self.bend_perturbation;
        }
        Ok(s)
    }
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RungRow {
    pub cells: usize,
    pub points: usize,
    pub dt: f64,
    pub delta_width: f64,
    /// δ width in meshwidths (c/h).
    pub delta_over_h: f64,
    /// φ of the δ kernel.
    #[serde(default)]
    pub kernel: KernelShape,
    /// The form of u·∇u.
    #[serde(default, skip_serializing_if = "Advection::is_upwind")]
    pub advection: Advection,
    /// A of the seed A sin(2s/r0), cm (None: the paper's ring).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bend_perturbation: Option<f64>,
    pub backend: String,
    pub precision: Precision,
    pub steps: u64,
    pub final_time: f64,
    pub wall_s: f64,
    pub ms_per_step: f64,
    pub sim_s_per_wall_s: f64,
    /// ‖u_N − u_2N‖ per component on the common nodes (None on the finest rung).
    pub l2_to_next: Option<[f64; 3]>,
    /// ‖u_N‖ per component at the end: the size a difference is read against.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub norm: Option<[f64; 3]>,
    /// How far the rung's ring has moved, every second and at each
    /// comparison time: a difference between rungs means little when one
    /// ring has left the circle and the other has not.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub motion: Vec<Motion>,
}

/// A rung's state at one time: the fluid's kinetic energy and the ring's
/// writhe (0 on the circle).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Motion {
    pub time: f64,
    pub kinetic_energy: f64,
    pub writhe: f64,
}

impl RungRow {
    /// The motion sample at time `t`, if one was taken there.
    pub fn motion_at(&self, t: f64) -> Option<Motion> {
        motion_at(&self.motion, t)
    }
}

/// The sample of `motion` at time `t`, if one was taken there.
pub fn motion_at(motion: &[Motion], t: f64) -> Option<Motion> {
    motion
        .iter()
        .copied()
        .find(|m| (m.time - t).abs() <= 1e-9 * t.abs().max(1.0))
}

/// The writhe that marks a ring leaving the circle: far above the initial
/// state's (|Wr| < 1e-4 in the first seconds on every rung) and far below
/// a coiled ring's (order 1).
pub const ONSET_WRITHE: f64 = 1e-3;

/// The first time |writhe| reaches [`ONSET_WRITHE`], interpolated in
/// ln|Wr| between the motion samples (linearly when one is zero).
pub fn onset(m: &[Motion]) -> Option<f64> {
    let i = m.iter().position(|x| x.writhe.abs() >= ONSET_WRITHE)?;
    if i == 0 {
        return Some(m[0].time);
    }
    let (a, b) = (m[i - 1], m[i]);
    let (wa, wb) = (a.writhe.abs(), b.writhe.abs());
    let f = if wa > 0.0 {
        (ONSET_WRITHE / wa).ln() / (wb / wa).ln()
    } else {
        (ONSET_WRITHE - wa) / (wb - wa)
    };
    Some(a.time + f * (b.time - a.time))
}

/// The growth rate σ of the flow between `t1` and `t2` from its kinetic
/// energy (KE ∝ e^(2σt) while the ring is near the circle).
pub fn growth_rate(m: &[Motion], t1: f64, t2: f64) -> Option<f64> {
    let (a, z) = (motion_at(m, t1)?, motion_at(m, t2)?);
    Some((z.kinetic_energy / a.kinetic_energy).ln() / (2.0 * (t2 - t1)))
}

/// The ladder's differences at one comparison time before the end, in the
/// layout of the end's: `l2_to_next[i]` and `norms[i]` belong to `rows[i]`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Comparison {
    pub time: f64,
    pub l2_to_next: Vec<Option<[f64; 3]>>,
    pub norms: Vec<Option<[f64; 3]>>,
    pub ratios: Vec<RatioRow>,
}

impl RungRow {
    /// ‖u_N − u_2N‖ over all three components: the error estimate of this
    /// rung in the speed-against-error plot.
    pub fn error(&self) -> Option<f64> {
        self.l2_to_next.map(norm3)
    }
}

/// The three components' norms combined: sqrt(u² + v² + w²).
pub fn norm3(d: [f64; 3]) -> f64 {
    (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RatioRow {
    pub backend: String,
    /// The coarsest grid m of the triple m, 2m, 4m.
    pub m: usize,
    /// ‖u_m − u_2m‖ / ‖u_2m − u_4m‖ per component.
    pub ratio: [f64; 3],
}

/// The f32 GPU result against the f64 CPU result on one rung: precision
/// error beside discretisation error.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct PrecisionRow {
    pub cells: usize,
    pub f64_backend: String,
    pub f32_backend: String,
    /// ‖u_f32 − u_f64‖ per component on the rung's grid.
    pub l2: [f64; 3],
    /// The same over ‖u_f64‖ per component.
    pub relative: [f64; 3],
    pub f32_wall_s: f64,
    /// ‖u_N − u_2N‖ of the f64 run on this rung, when the ladder has one.
    pub discretization: Option<[f64; 3]>,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Report {
    pub ibrod_version: String,
    pub end: f64,
    pub length: f64,
    /// Every rung of every backend, backend by backend.
    pub rows: Vec<RungRow>,
    pub ratios: Vec<RatioRow>,
    pub precision: Option<PrecisionRow>,
    /// Why there is no precision row, when there is none.
    pub precision_note: Option<String>,
    /// The same comparison at earlier times (`--at`), earliest first.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub earlier: Vec<Comparison>,
}

/// Seconds of simulated time between a rung's motion samples.
pub const MOTION_EVERY_S: f64 = 1.0;

/// Run one rung to the scene's end; its row (no L² yet) and final velocity.
pub fn run_rung(scene: &Scene, backend: &Backend) -> Result<(RungRow, VectorField)> {
    let (row, mut u) = run_rung_at(scene, backend, &[])?;
    let last = u.pop().expect("run_rung_at returns the final field");
    Ok((row, last))
}

/// Run one rung to the scene's end, keeping the velocity at each time of
/// `at` (increasing, inside (0, end)) and at the end, in that order. The
/// stops do not change the run: stepping to t₁ and then on to the end is the
/// same sequence of steps as going straight to the end.
pub fn run_rung_at(
    scene: &Scene,
    backend: &Backend,
    at: &[f64],
) -> Result<(RungRow, Vec<VectorField>)> {
    let n = scene.domain.cells;
    let end = scene.time.end;
    let dt = scene.time.dt;
    let mut session = Session::detached(scene, backend, Schedule::NEVER)
        .with_context(|| format!("convergence rung {n}³"))?;
    let name = session.sim.backend.describe();
    let precision = session.sim.backend.precision();
    let steps = steps_for(end, dt);
    // A comparison is between the rungs at one time, so each time must be a
    // whole number of every rung's steps.
    if let Some(t) = at.iter().find(|&&t| {
        let k = t / dt;
        (k - k.round()).abs() > 1e-6 * k.max(1.0)
    }) {
        bail!(
            "--at {t}: not a whole number of steps of the {n}³ rung (Δt = {dt} s); \
             use times that are multiples of the coarsest rung's Δt"
        );
    }
    let keep: Vec<u64> = at.iter().map(|&t| steps_for(t, dt)).collect();
    if keep.windows(2).any(|w| w[1] <= w[0])
        || keep.first() == Some(&0)
        || keep.last().is_some_and(|&s| s >= steps)
    {
        bail!(
            "comparison times {at:?} s do not fall on distinct steps between 0 and the end of the {n}³ rung \
             (Δt = {dt} s): space them at least Δt apart"
        );
    }
    let mut stops: Vec<u64> = (1..)
        .map(|k| steps_for(k as f64 * MOTION_EVERY_S, dt))
        .take_while(|&s| s < steps)
        .chain(keep.iter().copied())
        .chain([steps])
        .collect();
    stops.sort_unstable();
    stops.dedup();
    let length = scene.domain.length;
    let mut fields = Vec::new();
    let mut motion = Vec::new();
    let t0 = Instant::now();
    for stop in stops {
        session
            .run_quietly(stop)
            .into_result()
            .with_context(|| format!("convergence rung {n}³ on {name}"))?;
        let d = session.sim.diagnostics();
        motion.push(Motion {
            time: d.time,
            kinetic_energy: d.kinetic_energy,
            writhe: d.rods.iter().map(|r| r.writhe).sum(),
        });
        if keep.contains(&stop) || stop == steps {
            fields.push(session.sim.backend.download_velocity()?);
        }
    }
    let wall = t0.elapsed().as_secs_f64();
    let sim = &session.sim;
    let u = fields.last().expect("the end is always a stop");
    let h = scene.grid().h();
    let c = scene.rod[0].delta_width.unwrap_or(h);
    let row = RungRow {
        cells: n,
        points: scene.rod[0].points,
        dt,
        delta_width: c,
        delta_over_h: c / h,
        kernel: scene.domain.delta_kernel,
        advection: scene.fluid.advection,
        bend_perturbation: scene.rod[0].bend_perturbation(),
        backend: name,
        precision,
        steps,
        final_time: sim.time(),
        wall_s: wall,
        ms_per_step: wall * 1e3 / steps.max(1) as f64,
        sim_s_per_wall_s: sim.time() / wall,
        l2_to_next: None,
        norm: Some(l2_norm(u, length)),
        motion,
    };
    Ok((row, fields))
}

/// Run each rung to `end` seconds on each backend of `kinds` and compare
/// the final velocities. Consecutive rungs must double (32, 64, 128: each
/// grid's nodes lie on the next); ratios come from consecutive triples.
/// With `precision`, the coarsest rung also runs on whichever of the f64
/// CPU and f32 GPU backends `kinds` lacks, and the two are compared.
pub fn run_ladder(
    rungs: &[usize],
    end: f64,
    backends: &[Backend],
    delta: Delta,
    precision: bool,
) -> Result<Report> {
    run_ladder_at(rungs, Times { end, at: &[] }, backends, delta, precision)
}

/// When a ladder compares its rungs: at `end`, and at each earlier time of
/// `at` (increasing, inside (0, end)).
#[derive(Clone, Copy, Debug)]
pub struct Times<'a> {
    pub end: f64,
    pub at: &'a [f64],
}

/// [`run_ladder`], comparing the rungs also at each earlier time of `at`
/// (increasing, inside (0, end)): the paper compares at one time, t = 40 s,
/// and what a difference at one time measures depends on where each rung's
/// ring is in its motion then.
pub fn run_ladder_at(
    rungs: &[usize],
    times: Times,
    backends: &[Backend],
    delta: Delta,
    precision: bool,
) -> Result<Report> {
    let Times { end, at } = times;
    if let Some(a) = delta.bend_perturbation.filter(|a| !a.is_finite()) {
        bail!("--bend-perturbation {a}: must be a finite lift in cm (e.g. 0.01)");
    }
    if let Some(&n) = rungs.iter().find(|n| !RUNGS.contains(n)) {
        bail!(
            "no convergence rung {n}: the allowed rungs are {}",
            RUNGS.map(|r| r.to_string()).join(", ")
        );
    }
    if rungs.len() < 2 {
        bail!("a convergence ladder needs at least two rungs (three for ratios)");
    }
    if backends.is_empty() {
        bail!("no backend given");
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
    if !(end.is_finite() && end > 0.0) {
        bail!("--end {end}: must be a finite time > 0 s");
    }
    check_times(at, end)?;
    let scenes: Vec<Scene> = rungs
        .iter()
        .map(|&n| {
            delta.rung_scene(n, end).with_context(|| {
                if n == 16 && delta.width.is_none() {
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
    let mut rows: Vec<RungRow> = Vec::new();
    let mut ratios = Vec::new();
    let mut earlier: Vec<Comparison> = at
        .iter()
        .map(|&time| Comparison {
            time,
            l2_to_next: Vec::new(),
            norms: Vec::new(),
            ratios: Vec::new(),
        })
        .collect();
    // The coarsest rung's field of each backend, for the precision row.
    let mut coarsest: Vec<(Precision, usize, VectorField)> = Vec::new();
    for backend in backends {
        let first = rows.len();
        let mut prev: Option<Vec<VectorField>> = None;
        for scene in &scenes {
            let (row, fields) = run_rung_at(scene, backend, at)?;
            let (u, before) = fields.split_last().expect("the end's field");
            for (c, f) in earlier.iter_mut().zip(before) {
                c.norms.push(Some(l2_norm(f, length)));
                c.l2_to_next.push(None);
            }
            if let Some(p) = prev.take() {
                let k = rows.len() - 1;
                let (pu, pbefore) = p.split_last().expect("the end's field");
                rows[k].l2_to_next = Some(l2_common(pu, rows[k].cells, u, row.cells, length)?);
                for ((c, pf), f) in earlier.iter_mut().zip(pbefore).zip(before) {
                    c.l2_to_next[k] = Some(l2_common(pf, rows[k].cells, f, row.cells, length)?);
                }
            }
            if rows.len() == first {
                coarsest.push((row.precision, first, u.clone()));
            }
            rows.push(row);
            prev = Some(fields);
        }
        for i in first..rows.len().saturating_sub(2) {
            let backend = &rows[i].backend;
            let m = rows[i].cells;
            if let Some(q) = ratio(rows[i].l2_to_next, rows[i + 1].l2_to_next) {
                ratios.push(RatioRow {
                    backend: backend.clone(),
                    m,
                    ratio: q,
                });
            }
            for c in &mut earlier {
                if let Some(q) = ratio(c.l2_to_next[i], c.l2_to_next[i + 1]) {
                    c.ratios.push(RatioRow {
                        backend: backend.clone(),
                        m,
                        ratio: q,
                    });
                }
            }
        }
    }
    let (mut precision_row, mut precision_note) = (None, None);
    if precision {
        for want in [Precision::F64, Precision::F32] {
            if coarsest.iter().any(|c| c.0 == want) {
                continue;
            }
            let kind = match want {
                Precision::F64 => BackendKind::Cpu,
                Precision::F32 => BackendKind::Gpu,
            };
            match run_rung(&scenes[0], &backends[0].with_kind(kind)) {
                Ok((row, u)) => {
                    coarsest.push((row.precision, rows.len(), u));
                    rows.push(row);
                    for c in &mut earlier {
                        c.l2_to_next.push(None);
                        c.norms.push(None);
                    }
                }
                Err(e) => precision_note = Some(format!("no f32-vs-f64 row: {e:#}")),
            }
        }
        let f64_run = coarsest.iter().find(|c| c.0 == Precision::F64);
        let f32_run = coarsest.iter().find(|c| c.0 == Precision::F32);
        if (f64_run.is_none() || f32_run.is_none()) && precision_note.is_none() {
            precision_note =
                Some("no f32-vs-f64 row: the runs did not give one f64 and one f32 field".into());
        }
        if let (Some((_, i64r, u64f)), Some((_, i32r, u32f))) = (f64_run, f32_run) {
            let n = rows[*i64r].cells;
            let l2 = l2_common(u32f, n, u64f, n, length)?;
            let size = l2_norm(u64f, length);
            precision_row = Some(PrecisionRow {
                cells: n,
                f64_backend: rows[*i64r].backend.clone(),
                f32_backend: rows[*i32r].backend.clone(),
                l2,
                relative: [l2[0] / size[0], l2[1] / size[1], l2[2] / size[2]],
                f32_wall_s: rows[*i32r].wall_s,
                discretization: rows[*i64r].l2_to_next,
            });
        }
    }
    Ok(Report {
        ibrod_version: env!("CARGO_PKG_VERSION").into(),
        end,
        length,
        rows,
        ratios,
        precision: precision_row,
        precision_note,
        earlier,
    })
}

fn ratio(a: Option<[f64; 3]>, b: Option<[f64; 3]>) -> Option<[f64; 3]> {
    let (a, b) = (a?, b?);
    Some([a[0] / b[0], a[1] / b[1], a[2] / b[2]])
}

/// Earlier comparison times must lie inside (0, end), increase, and fall on
/// distinct steps of every rung (the coarsest Δt decides): each names one
/// field per rung.
fn check_times(at: &[f64], end: f64) -> Result<()> {
    for &t in at {
        if !(t.is_finite() && t > 0.0 && t < end) {
            bail!("--at {t}: each comparison time must lie between 0 and --end {end} s");
        }
    }
    for w in at.windows(2) {
        if w[1] <= w[0] {
            bail!("--at {},{}: comparison times must increase", w[0], w[1]);
        }
    }
    Ok(())
}

/// The per-rung table, the ratio table (the paper's Table 4) and the
/// precision row.
pub fn report_text(r: &Report) -> String {
    use std::fmt::Write as _;
    let mut o = String::new();
    let _ = writeln!(
        o,
        "convergence study to t = {} s (domain L = {})",
        r.end, r.length
    );
    if let Some(a) = r
        .rows
        .first()
        .map(|row| row.advection)
        .filter(|a| !a.is_upwind())
    {
        let _ = writeln!(o, "advection: {} (not the paper's upwind)", a.name());
    }
    if let Some(a) = r.rows.first().and_then(|row| row.bend_perturbation) {
        let _ = writeln!(
            o,
            "seed: every ring lifted by {a} sin(2s/r0) cm (rod.bend_perturbation; the paper's ring has none)"
        );
    }
    let _ = writeln!(
        o,
        "{:>5} {:>6} {:>9} {:>9} {:>5} {:>10} {:>7} {:>9} {:>9} {:>9} {:>11} {:>11} {:>11}  backend",
        "cells",
        "points",
        "dt",
        "delta c",
        "c/h",
        "kernel",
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
        let _ = writeln!(
            o,
            "{:>5} {:>6} {:>9} {:>9} {:>5} {:>10} {:>7} {:>9.2} {:>9.2} {:>9.4} {d}  {}",
            row.cells,
            row.points,
            row.dt,
            row.delta_width,
            row.delta_over_h,
            row.kernel.name(),
            row.steps,
            row.wall_s,
            row.ms_per_step,
            row.sim_s_per_wall_s,
            row.backend
        );
    }
    let _ = writeln!(
        o,
        "(‖Δ‖: L² difference to the next finer rung on their common nodes)"
    );
    if r.ratios.is_empty() {
        let _ = writeln!(o, "no ratios: give three or more rungs");
    } else {
        let _ = writeln!(
            o,
            "convergence ratios ‖u_m − u_2m‖ / ‖u_2m − u_4m‖ (≈ 2 for first order):"
        );
        let _ = writeln!(o, "{:>5} {:>9} {:>9} {:>9}  backend", "m", "u", "v", "w");
        for q in &r.ratios {
            let _ = writeln!(
                o,
                "{:>5} {:>9.4} {:>9.4} {:>9.4}  {}",
                q.m, q.ratio[0], q.ratio[1], q.ratio[2], q.backend
            );
        }
    }
    if !r.earlier.is_empty() {
        let _ = writeln!(
            o,
            "at earlier times: ratios, and each rung's kinetic energy and writhe then (the ring's motion):"
        );
        let _ = writeln!(
            o,
            "{:>7} {:>5} {:>9} {:>9} {:>9}  {:>33}  {:>24}  backend",
            "t s", "m", "u", "v", "w", "kinetic energy m / 2m / 4m", "writhe m / 2m / 4m"
        );
        for c in &r.earlier {
            for q in &c.ratios {
                let triple: Vec<&RungRow> = r
                    .rows
                    .iter()
                    .filter(|row| row.backend == q.backend)
                    .skip_while(|row| row.cells != q.m)
                    .take(3)
                    .collect();
                let col = |f: fn(&Motion) -> f64, prec: usize| {
                    triple
                        .iter()
                        .map(|row| {
                            row.motion_at(c.time)
                                .map_or("-".into(), |m| format!("{:.prec$e}", f(&m)))
                        })
                        .collect::<Vec<_>>()
                        .join(" / ")
                };
                let _ = writeln!(
                    o,
                    "{:>7} {:>5} {:>9.4} {:>9.4} {:>9.4}  {:>33}  {:>24}  {}",
                    c.time,
                    q.m,
                    q.ratio[0],
                    q.ratio[1],
                    q.ratio[2],
                    col(|m| m.kinetic_energy, 2),
                    col(|m| m.writhe, 1),
                    q.backend
                );
            }
        }
    }
    if let Some(p) = &r.precision {
        let _ = writeln!(
            o,
            "precision on {}³: ‖u_f32 − u_f64‖ = {:.3e} {:.3e} {:.3e} (relative {:.2e} {:.2e} {:.2e}), {} against {}",
            p.cells,
            p.l2[0],
            p.l2[1],
            p.l2[2],
            p.relative[0],
            p.relative[1],
            p.relative[2],
            p.f32_backend,
            p.f64_backend
        );
        if let Some(d) = p.discretization {
            let _ = writeln!(
                o,
                "  beside the discretisation difference ‖u_{} − u_{}‖ = {:.3e} {:.3e} {:.3e}: precision is {:.1e} of it",
                p.cells,
                2 * p.cells,
                d[0],
                d[1],
                d[2],
                norm3(p.l2) / norm3(d)
            );
        }
    }
    if let Some(n) = &r.precision_note {
        let _ = writeln!(o, "{n}");
    }
    o
}

/// The speed-against-error points: one per rung with an error estimate and
/// backend, plus the f32-vs-f64 difference at the f32 run's wall time.
pub fn cost_points(r: &Report) -> Vec<crate::output::plot::CostPoint> {
    let mut v: Vec<crate::output::plot::CostPoint> = r
        .rows
        .iter()
        .filter_map(|row| {
            Some(crate::output::plot::CostPoint {
                series: short_backend(&row.backend),
                label: format!("{}³", row.cells),
                wall_s: row.wall_s,
                error: row.error()?,
            })
        })
        .collect();
    if let Some(p) = &r.precision {
        v.push(crate::output::plot::CostPoint {
            series: "f32 - f64 (precision)".into(),
            label: format!("{}³", p.cells),
            wall_s: p.f32_wall_s,
            error: norm3(p.l2),
        });
    }
    v
}

/// "cpu (f64, 2 threads)" stays; "gpu (llvmpipe (LLVM …)…, fft stockham,
/// f32)" becomes "gpu llvmpipe f32": a legend entry, not a description.
fn short_backend(name: &str) -> String {
    match name.strip_prefix("gpu (") {
        Some(rest) => {
            let adapter = rest
                .split(" (")
                .next()
                .unwrap_or(rest)
                .trim_end_matches(')');
            format!("gpu {adapter} f32")
        }
        None => name.to_string(),
    }
}

/// The `ibrod converge` command: run, print, and write converge.json and
/// converge.png into `out`.
pub fn run(
    rungs: &[usize],
    times: Times,
    backends: &[Backend],
    delta: Delta,
    precision: bool,
    out: &Path,
) -> Result<Report> {
    // Check the directory before hours of computing, not after.
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let json = out.join("converge.json");
    let png = out.join("converge.png");
    for f in [&json, &png] {
        if f.exists() {
            bail!(
                "{} exists; choose another --out so earlier results are kept",
                f.display()
            );
        }
    }
    let report = run_ladder_at(rungs, times, backends, delta, precision)?;
    log::info!("{}", report_text(&report).trim_end_matches('\n'));
    std::fs::write(&json, serde_json::to_string_pretty(&report)? + "\n")
        .with_context(|| format!("cannot write {}", json.display()))?;
    log::info!("wrote {}", json.display());
    let title = format!(
        "Speed against error at t = {} s (error of N³: |u_N - u_2N|)",
        report.end
    );
    match crate::output::plot::plot_error_vs_cost(&cost_points(&report), &title, &png) {
        Ok(()) => log::info!("wrote {}", png.display()),
        Err(e) => log::warn!("no {}: {e:#}", png.display()),
    }
    Ok(report)
}
