//! `ibrod sweep`: one scene over a grid of parameters (the paper's Figures 7
//! and 8). Each case is an ordinary run in its own directory; its final
//! centreline is classified (still a circle, growing, or buckled, with the
//! number of self-contact regions and Wr) and set against Michell's
//! criterion; the sweep writes a summary table and a montage of the final
//! shapes (rows and columns are the swept parameters).

use crate::fluid::{Backend, BackendKind};
use crate::output::{files_by_step, read_rod_csv};
use crate::render::{Frame, Renderer, RodView, draw_text, text_size};
use crate::rod::cells::{Period, distance_squared};
use crate::rod::topology;
use crate::run::{Control, Ending, Progress, RunInfo, RunStatus};
use crate::scene::{Scene, keys};
use crate::session::Session;
use anyhow::{Context, Result, bail, ensure};
use glam::{DMat3, DVec3};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

pub mod cases;

/// A parameter a sweep can vary.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Param {
    /// Any numeric scene key by its path, e.g. `fluid.viscosity` or
    /// `rod.0.clamp.0.spin` (`--set KEY=LIST`).
    Key(String),
    /// The intrinsic twist p (`rod.twists`).
    Twists,
    /// a3/a: `rod.twist_modulus` = ratio × `rod.bend_modulus`.
    TwistRatio,
    /// ε of (21)-(22) (`rod.perturbation`).
    Perturbation,
}

impl Param {
    /// Short name in tables and captions.
    pub fn symbol(&self) -> &str {
        match self {
            Param::Key(k) => k,
            Param::Twists => "p",
            Param::TwistRatio => "a3/a",
            Param::Perturbation => "eps",
        }
    }

    fn flag(&self) -> String {
        match self {
            Param::Key(k) => return format!("--set {k}="),
            Param::Twists => "--twists",
            Param::TwistRatio => "--twist-ratio",
            Param::Perturbation => "--perturbation",
        }
        .to_string()
    }

    /// Set this parameter of the scene (the first rod's, for the named ones).
    fn apply(&self, scene: &mut Scene, v: f64) -> Result<()> {
        let r = &mut scene.rod[0];
        match self {
            Param::Key(k) => return set_key(scene, k, v),
            Param::Twists => r.set_twists(v.round())?,
            Param::TwistRatio => r.twist_modulus = v * r.bend_modulus,
            Param::Perturbation => r.set_perturbation(v)?,
        }
        Ok(())
    }
}

/// Set the number at `path` (dot-separated keys and list indices, as in
/// the scene file: `fluid.viscosity`, `rod.1.bend_modulus`,
/// `rod.0.clamp.0.spin`) to `v`, through `scene::keys` (every key of
/// every table, a wrong path named with the keys that exist there); a rod
/// file's rows are kept.
pub fn set_key(scene: &mut Scene, path: &str, v: f64) -> Result<()> {
    let at = keys::get(scene, path).map_err(|e| anyhow::anyhow!("--set {e}"))?;
    ensure!(
        at.is_number(),
        "--set {path}: the value there is {at}, not a number; --set sweeps numeric keys"
    );
    keys::set(scene, path, serde_json::json!(v)).map_err(|e| anyhow::anyhow!("--set {e}"))
}

/// The values one parameter takes, with the labels the user wrote.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Axis {
    pub param: Param,
    pub values: Vec<f64>,
    pub labels: Vec<String>,
}

/// |p| beyond this is no ring the scene rules accept (the equilibrium (19)
/// fails long before), and it keeps p within `i32`.
pub const MAX_TWISTS: i32 = 1_000_000;

/// At most this many values per axis (a sweep of more is a typo).
pub const MAX_VALUES: usize = 64;

impl Axis {
    /// Parse a list such as `1..7`, `1/3,2/3,1,3/2` or `0.1,0.25`: items
    /// separated by commas, each a number, a fraction `n/d`, or an inclusive
    /// integer range `a..b`.
    pub fn parse(param: Param, text: &str) -> Result<Axis> {
        let flag = param.flag();
        let flag = flag.as_str();
        let mut values = Vec::new();
        let mut labels = Vec::new();
        for item in text.split(',').map(str::trim) {
            ensure!(
                !item.is_empty(),
                "{flag} {text}: empty item; write values separated by commas, e.g. 1..7 or 1/3,2/3,1"
            );
            if let Some((a, b)) = item.split_once("..") {
                let int = |s: &str| {
                    s.trim().parse::<i64>().map_err(|_| {
                        anyhow::anyhow!("{flag} {text}: '{item}' is not an integer range a..b")
                    })
                };
                let (a, b) = (int(a)?, int(b)?);
                ensure!(
                    a <= b,
                    "{flag} {text}: range {a}..{b} is empty (it is inclusive and needs a ≤ b)"
                );
                ensure!(
                    b.checked_sub(a).is_some_and(|d| d < MAX_VALUES as i64),
                    "{flag} {text}: range {a}..{b} has more than {MAX_VALUES} values"
                );
                for v in a..=b {
                    values.push(v as f64);
                    labels.push(v.to_string());
                }
            } else {
                let v = match item.split_once('/') {
                    Some((n, d)) => {
                        let num = |s: &str| {
                            s.trim().parse::<f64>().map_err(|_| {
                                anyhow::anyhow!("{flag} {text}: '{item}' is not a fraction n/d")
                            })
                        };
                        let (n, d) = (num(n)?, num(d)?);
                        ensure!(d != 0.0, "{flag} {text}: '{item}' divides by zero");
                        n / d
                    }
                    None => item
                        .parse::<f64>()
                        .map_err(|_| anyhow::anyhow!("{flag} {text}: '{item}' is not a number"))?,
                };
                values.push(v);
                labels.push(item.to_string());
            }
        }
        ensure!(
            values.len() <= MAX_VALUES,
            "{flag} {text}: more than {MAX_VALUES} values"
        );
        for (v, l) in values.iter().zip(&labels) {
            ensure!(v.is_finite(), "{flag} {text}: '{l}' is not finite");
            match param {
                Param::Twists => {
                    ensure!(
                        v.fract() == 0.0,
                        "{flag} {text}: '{l}' is not an integer (a closed ring needs a whole number of twists)"
                    );
                    ensure!(
                        v.abs() <= f64::from(MAX_TWISTS),
                        "{flag} {text}: '{l}' is out of range (|p| ≤ {MAX_TWISTS})"
                    );
                }
                Param::TwistRatio => ensure!(
                    *v > 0.0,
                    "{flag} {text}: '{l}' must be > 0 (a3 = ratio × a)"
                ),
                Param::Perturbation | Param::Key(_) => {}
            }
        }
        for (i, v) in values.iter().enumerate() {
            ensure!(
                !values[..i].contains(v),
                "{flag} {text}: '{}' is given twice",
                labels[i]
            );
        }
        Ok(Axis {
            param,
            values,
            labels,
        })
    }
}

/// What a final centreline looks like.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum State {
    /// Within `CIRCLE_TOLERANCE` of a plane circle and not growing.
    Circle,
    /// Still near the circle, but Wr grew by `GROWTH_FACTOR` or more over
    /// the second half of the run: an unstable ring that has not buckled yet
    /// (run longer).
    Growing,
    /// Far from the circle: the ring has buckled (coiled).
    Buckled,
    /// A rod turned by a motor that stays on the motor's axis: every point
    /// within `WHIRL_OFFSET`·L of it.
    Twirling,
    /// A motor-driven rod that has left the axis: some point farther than
    /// `WHIRL_OFFSET`·L from it (bent, precessing about it).
    Whirling,
    /// A rod under a body force and no clamp (translating steadily once
    /// settled).
    Settling,
    /// An open rod with neither: end-to-end distance ≥ `STRAIGHT_RATIO` of
    /// its length.
    Straight,
    /// An open rod bent below that.
    Bent,
}

impl State {
    pub fn as_str(self) -> &'static str {
        match self {
            State::Circle => "circle",
            State::Growing => "growing",
            State::Buckled => "buckled",
            State::Twirling => "twirling",
            State::Whirling => "whirling",
            State::Settling => "settling",
            State::Straight => "straight",
            State::Bent => "bent",
        }
    }
}

/// A centreline farther than this from its best-fit circle (as a fraction
/// of that circle's radius) has buckled. The stable rings of the paper's
/// parameters stayed within 2e-4 of the circle in our runs (32³, t = 80 s);
/// coiled ones are O(1) away.
pub const CIRCLE_TOLERANCE: f64 = 0.1;
/// A motor-driven rod whose farthest point is more than this fraction of
/// its length from the motor axis whirls.
pub const WHIRL_OFFSET: f64 = 0.05;
/// An open rod whose end-to-end distance is at least this fraction of its
/// length is straight.
pub const STRAIGHT_RATIO: f64 = 0.99;

/// |Wr| grew at least this much over the second half of the run.
pub const GROWTH_FACTOR: f64 = 4.0;
/// And is at least this large (below it, Wr is round-off of a circle: 1e-9
/// for the stable rings we measured).
pub const GROWTH_FLOOR: f64 = 1e-4;

/// The classification of one final state.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Class {
    pub state: State,
    /// Connected regions of self-contact: sets of point pairs (i, j), not
    /// neighbours along the rod, closer than the contact distance.
    pub contacts: usize,
    pub writhe: f64,
    /// max distance of a point from the best-fit circle / its radius.
    pub deviation: f64,
    pub min_distance: f64,
}

/// The largest distance of a point of the closed curve `x` from its
/// best-fit plane circle, relative to the circle's radius. The plane's
/// normal is the curve's vector area; a curve enclosing no area (a
/// figure-eight) gets infinity.
pub fn circle_deviation(x: &[DVec3]) -> f64 {
    let n = x.len();
    if n < 3 {
        return f64::INFINITY;
    }
    let c = x.iter().copied().sum::<DVec3>() / n as f64;
    let area: DVec3 = (0..n)
        .map(|i| 0.5 * (x[i] - c).cross(x[(i + 1) % n] - c))
        .sum();
    let scale = x.iter().map(|p| (*p - c).length_squared()).sum::<f64>() / n as f64;
    // NaN coordinates fail this too.
    if area.length().is_nan() || area.length() <= 1e-12 * scale {
        return f64::INFINITY;
    }
    let normal = area.normalize();
    let rho: Vec<f64> = x
        .iter()
        .map(|p| {
            let d = *p - c;
            (d - d.dot(normal) * normal).length()
        })
        .collect();
    let r = rho.iter().sum::<f64>() / n as f64;
    x.iter()
        .zip(&rho)
        .map(|(p, &q)| {
            let out = (*p - c).dot(normal);
            (out * out + (q - r) * (q - r)).sqrt() / r
        })
        .fold(0.0, f64::max)
}

/// Count the connected regions of self-contact of the closed curve `x`:
/// pairs (i, j) more than `skip` points apart along the curve and closer
/// than `distance`; two pairs belong to one region when both indices differ
/// by at most one (cyclically), so a plectoneme's strands wound along each
/// other are one region and the separate touch points of a clover are
/// several.
pub fn contact_regions(x: &[DVec3], skip: usize, distance: f64, period: Period) -> usize {
    let n = x.len();
    let sep = |i: usize, j: usize| {
        let d = i.abs_diff(j);
        d.min(n - d)
    };
    // Close pairs (i < j) as a set: memory grows with the contacts, not n².
    let mut close = std::collections::HashSet::new();
    for i in 0..n {
        for j in i + 1..n {
            if sep(i, j) > skip && distance_squared(x[i], x[j], period) < distance * distance {
                close.insert((i, j));
            }
        }
    }
    let canon = |i: usize, j: usize| if i < j { (i, j) } else { (j, i) };
    let mut pairs: Vec<(usize, usize)> = close.iter().copied().collect();
    pairs.sort_unstable();
    let mut seen = std::collections::HashSet::new();
    let mut regions = 0;
    let mut stack = Vec::new();
    for start in pairs {
        if !seen.insert(start) {
            continue;
        }
        regions += 1;
        stack.push(start);
        while let Some((i, j)) = stack.pop() {
            for di in [n - 1, 0, 1] {
                for dj in [n - 1, 0, 1] {
                    let m = canon((i + di) % n, (j + dj) % n);
                    if m.0 != m.1 && close.contains(&m) && seen.insert(m) {
                        stack.push(m);
                    }
                }
            }
        }
    }
    regions
}

/// Classify the final centreline `x`, given |Wr| at the middle of the run
/// (for telling a growing instability from a settled circle; None: not
/// known, so never *growing*). `skip` and `contact_distance` are as in
/// [`contact_regions`]; distances are taken in the minimum image of `period`.
pub fn classify(
    x: &[DVec3],
    writhe_mid: Option<f64>,
    skip: usize,
    contact_distance: f64,
    period: Period,
) -> Class {
    let deviation = circle_deviation(x);
    let writhe = topology::writhe(x);
    let state = if deviation.is_nan() || deviation >= CIRCLE_TOLERANCE {
        State::Buckled
    } else if writhe_mid.is_some_and(|mid| {
        writhe.abs() >= GROWTH_FLOOR && writhe.abs() >= GROWTH_FACTOR * mid.abs()
    }) {
        State::Growing
    } else {
        State::Circle
    };
    Class {
        state,
        contacts: contact_regions(x, skip, contact_distance, period),
        writhe,
        deviation,
        min_distance: topology::min_distance(x, skip, period),
    }
}

/// Michell's criterion for the twisted ring: the circle is unstable when
/// |p| > √3 a/a3 (section 5).
pub fn michell_unstable(twists: i32, bend: f64, twist_modulus: f64) -> bool {
    f64::from(twists.abs()) > 3f64.sqrt() * bend / twist_modulus
}

/// One case of a sweep and what became of it.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct CaseResult {
    /// Directory name under the sweep directory.
    pub name: String,
    pub row: usize,
    pub col: usize,
    pub twists: i32,
    pub twist_ratio: f64,
    pub perturbation: f64,
    /// What Michell's criterion predicts: "stable" or "unstable".
    pub michell: String,
    /// run.json's status: "completed" or "stopped: …".
    pub status: RunStatus,
    pub time: f64,
    /// The first rod's state (the one Michell's criterion is about).
    pub class: Option<Class>,
    /// Every rod's state, by name, in a scene with several rods (empty with
    /// one: `class` is then the only rod's).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub rods: Vec<RodClass>,
    pub length_drift: Option<f64>,
    pub crossings: usize,
    pub wall_s: f64,
}

/// One rod's final state in a case of several rods.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct RodClass {
    pub name: String,
    /// None when its final state was not finite.
    pub class: Option<Class>,
}

impl CaseResult {
    /// "a straight, b bent": every rod's state in a scene of several.
    pub fn rod_states(&self) -> String {
        self.rods
            .iter()
            .map(|r| {
                let state = r.class.map_or("failed", |c| c.state.as_str());
                format!("{} {state}", r.name)
            })
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// Whether the classified state agrees with Michell (growing counts as
    /// unstable); None when the run did not finish.
    pub fn agrees(&self) -> Option<bool> {
        let c = self.class?;
        (self.status == "completed" && self.michell != "n/a")
            .then(|| (c.state != State::Circle) == (self.michell == "unstable"))
    }
}

/// sweep.json: the plan and every case.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Summary {
    pub ibrod_version: String,
    pub scene_key: String,
    pub base: Scene,
    pub rows: Option<Axis>,
    pub cols: Axis,
    pub end: f64,
    pub backend: String,
    pub cases: Vec<CaseResult>,
    /// A planned sweep's cases (`--plan`): what `--case` runs and
    /// `--collect` gathers; empty (and not written) for a sweep run in one
    /// command.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub planned: Vec<cases::Planned>,
}

impl Summary {
    /// A plan's record before any case has run.
    pub fn of(plan: &Plan) -> Summary {
        Summary {
            ibrod_version: env!("CARGO_PKG_VERSION").into(),
            scene_key: plan.scene_key.clone(),
            base: plan.base.resolved(),
            rows: plan.rows.clone(),
            cols: plan.cols.clone(),
            end: plan.end,
            backend: String::new(),
            cases: Vec::new(),
            planned: Vec::new(),
        }
    }
}

/// What to sweep and how.
pub struct Plan {
    pub scene_key: String,
    pub base: Scene,
    /// One axis (a single row) or two (rows, columns).
    pub rows: Option<Axis>,
    pub cols: Axis,
    pub end: f64,
}

impl Plan {
    /// Rows are the first of the given axes (in the order twists,
    /// twist-ratio, perturbation) when two are given; one axis is one row.
    pub fn new(scene_key: &str, base: Scene, axes: Vec<Axis>, end: Option<f64>) -> Result<Plan> {
        let end = end.unwrap_or(base.time.end);
        ensure!(
            end.is_finite() && end >= base.time.dt,
            "--end {end}: must be a finite time of at least one time step ({} s)",
            base.time.dt
        );
        let mut axes = axes.into_iter();
        let (rows, cols) = match (axes.next(), axes.next(), axes.next()) {
            (None, _, _) => {
                bail!(
                    "nothing to sweep: give one or two of --twists, --twist-ratio, --perturbation, \
                     --set KEY=LIST (any numeric scene key, e.g. --set fluid.viscosity=0.005,0.01)"
                )
            }
            (Some(a), None, _) => (None, a),
            (Some(a), Some(b), None) => (Some(a), b),
            _ => bail!(
                "three parameters given: a sweep varies one or two (rows and columns of the montage)"
            ),
        };
        for axis in rows.iter().chain([&cols]) {
            if let Param::Key(k) = &axis.param {
                for v in &axis.values {
                    set_key(&mut base.clone(), k, *v)?;
                }
            }
        }
        let plan = Plan {
            scene_key: scene_key.into(),
            base,
            rows,
            cols,
            end,
        };
        let cases = plan.cases();
        for (i, (name, ..)) in cases.iter().enumerate() {
            ensure!(
                !cases[..i].iter().any(|c| &c.0 == name),
                "two cases would both be named {name} (values closer than 1e-4); give values that differ more"
            );
        }
        for (name, _, _, scene) in cases {
            scene
                .validate()
                .map_err(|p| anyhow::anyhow!("case {name}: {}", p.join("; ")))?;
        }
        Ok(plan)
    }

    fn axes(&self) -> impl Iterator<Item = &Axis> {
        self.rows.iter().chain(std::iter::once(&self.cols))
    }

    /// (name, row, col, scene) of every case, row by row.
    pub fn cases(&self) -> Vec<(String, usize, usize, Scene)> {
        let nrows = self.rows.as_ref().map_or(1, |a| a.values.len());
        let mut out = Vec::new();
        for r in 0..nrows {
            for c in 0..self.cols.values.len() {
                let mut scene = self.base.clone();
                scene.time.end = self.end;
                let mut name = Vec::new();
                for (axis, k) in self
                    .axes()
                    .zip([r, c].into_iter().skip(usize::from(self.rows.is_none())))
                {
                    // A bad key is refused when the plan is made (Plan::new).
                    let _ = axis.param.apply(&mut scene, axis.values[k]);
                    name.push(format!(
                        "{}{}",
                        short(&axis.param),
                        fmt_value(axis.values[k])
                    ));
                }
                // Every case writes its final state, whatever the scene says.
                if scene.output.rod_every == 0 {
                    scene.output.rod_every = scene.steps();
                }
                out.push((name.join("_"), r, c, scene));
            }
        }
        out
    }
}

fn short(p: &Param) -> String {
    let s = match p {
        // The last key of the path names the case: spin0.5, viscosity0.01.
        Param::Key(k) => return k.rsplit('.').next().unwrap_or(k).to_string(),
        Param::Twists => "p",
        Param::TwistRatio => "ratio",
        Param::Perturbation => "eps",
    };
    s.to_string()
}

/// A value in a directory name: at most 4 decimals, no trailing zeros
/// (`Plan::new` refuses values that this makes equal).
fn fmt_value(v: f64) -> String {
    let s = format!("{:.4}", v);
    let s = s.trim_end_matches('0').trim_end_matches('.');
    s.to_string()
}

/// Run every case of `plan` under `dir` (one run directory each) on
/// `kind`, classify and summarise. A case whose run directory already holds
/// a completed run of the same scene is not run again, so an interrupted
/// sweep continues where it stopped. A case that stops (blow-up) is
/// recorded and the sweep goes on; Ctrl-C (`stop`) ends the sweep after
/// writing the summary so far.
pub fn run(
    plan: &Plan,
    dir: &Path,
    backend: &Backend,
    force: bool,
    stop: &Control,
    progress: &mut dyn FnMut(&str, &Progress),
) -> Result<Summary> {
    run_jobs(plan, dir, backend, force, 1, stop, progress)
}

/// [`run`] with up to `jobs` cases running at once on this machine (each
/// its own run, as deterministic as alone: the results are those of one
/// at a time). With more than one job, progress is reported per case as
/// it ends.
pub fn run_jobs(
    plan: &Plan,
    dir: &Path,
    backend: &Backend,
    force: bool,
    jobs: usize,
    stop: &Control,
    progress: &mut dyn FnMut(&str, &Progress),
) -> Result<Summary> {
    prepare_dir(dir, force)?;
    same_plan(dir, plan)?;
    let cases = plan.cases();
    let mut summary = Summary::of(plan);
    let mut finals: Vec<Option<(Vec<DVec3>, Vec<DMat3>)>> = Vec::new();
    let mut interrupted = None;
    let label = |k: usize, name: &str| format!("[{}/{}] {name}", k + 1, cases.len());
    let run_one = |k: usize, progress: &mut dyn FnMut(&str, &Progress)| {
        let (name, _, _, scene) = &cases[k];
        let l = label(k, name);
        run_or_reuse(
            scene,
            &plan.scene_key,
            &dir.join(name),
            backend,
            stop,
            &mut |p| progress(&l, p),
        )
    };
    // Several at once: every case is run first (in any order), then they
    // are recorded in case order, as one at a time would.
    let mut ran: Vec<Option<Result<CaseRun>>> = if jobs > 1 {
        let slots: Vec<std::sync::Mutex<Option<Result<CaseRun>>>> =
            cases.iter().map(|_| std::sync::Mutex::new(None)).collect();
        let next = std::sync::atomic::AtomicUsize::new(0);
        std::thread::scope(|s| {
            for _ in 0..jobs.min(cases.len()) {
                s.spawn(|| {
                    loop {
                        let k = next.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
                        if k >= cases.len() || stop.stop_requested().is_some() {
                            break;
                        }
                        let r = run_one(k, &mut |_, _| {});
                        *slots[k].lock().unwrap_or_else(|e| e.into_inner()) = Some(r);
                    }
                });
            }
        });
        slots
            .into_iter()
            .map(|m| m.into_inner().unwrap_or_else(|e| e.into_inner()))
            .collect()
    } else {
        cases.iter().map(|_| None).collect()
    };
    for (k, (name, row, col, _)) in cases.iter().enumerate() {
        let case_dir = dir.join(name);
        let label = label(k, name);
        let run = match ran[k].take() {
            Some(r) => r?,
            // Not run by the jobs: a stop came first.
            None if jobs > 1 => break,
            None => run_one(k, progress)?,
        };
        if run.reused {
            log::info!(
                "{label}: reusing the completed run in {}",
                case_dir.display()
            );
        }
        match run.ending {
            Some(Ending::Interrupted(i)) => interrupted = Some(i),
            Some(Ending::Completed) | None => {}
            Some(e) => {
                if let Err(e) = e.into_result() {
                    log::error!("{label}: {e:#}");
                }
            }
        }
        let (result, last) = (run.result, run.last);
        let mut result = result;
        result.name = name.clone();
        result.row = *row;
        result.col = *col;
        if summary.backend.is_empty() {
            summary.backend = read_info(&case_dir).map(|i| i.backend).unwrap_or_default();
        }
        log::info!("{label}: {}", describe(&result));
        summary.cases.push(result);
        finals.push(last);
        write_summary(dir, &summary)?;
        if interrupted.is_some() {
            break;
        }
    }
    if interrupted.is_none() && summary.cases.len() < cases.len() {
        // The jobs stopped on a request before every case ran.
        if let Some(cause) = stop.stop_requested() {
            interrupted = Some(crate::run::Interrupted {
                step: 0,
                time: 0.0,
                dir: dir.display().to_string(),
                cause,
            });
        }
    }
    match montage(&summary, &finals, &plan.base, &dir.join("montage.png")) {
        Ok(()) => {}
        Err(e) => log::warn!("no montage.png: {e:#}"),
    }
    if let Some(i) = interrupted {
        return Err(anyhow::Error::new(i));
    }
    Ok(summary)
}

/// A sweep directory is new, empty, or an earlier sweep's (sweep.json).
fn prepare_dir(dir: &Path, force: bool) -> Result<()> {
    if dir.exists() {
        ensure!(
            dir.is_dir(),
            "output path {} is not a directory",
            dir.display()
        );
        let non_empty = std::fs::read_dir(dir)
            .with_context(|| format!("cannot list {}", dir.display()))?
            .next()
            .is_some();
        if non_empty && !force && !dir.join("sweep.json").exists() {
            bail!(
                "{} is not empty and holds no sweep.json; choose another --out or pass --force",
                dir.display()
            );
        }
    }
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))
}

/// An earlier sweep in `dir` must be this one: continuing it with other
/// parameters would overwrite its summary.
fn same_plan(dir: &Path, plan: &Plan) -> Result<()> {
    let path = dir.join("sweep.json");
    let Ok(text) = std::fs::read_to_string(&path) else {
        return Ok(());
    };
    let Ok(old) = serde_json::from_str::<Summary>(&text) else {
        bail!(
            "{} is not a sweep.json of this ibrod; choose another --out",
            path.display()
        );
    };
    let same = old.scene_key == plan.scene_key
        && old.base == plan.base.resolved()
        && old.rows == plan.rows
        && old.cols == plan.cols
        && old.end == plan.end;
    ensure!(
        same,
        "{} holds another sweep (of '{}' over {}); choose another output directory to keep its results",
        dir.display(),
        old.scene_key,
        old.rows
            .iter()
            .chain(std::iter::once(&old.cols))
            .map(|a| format!("{} = {}", a.param.symbol(), a.labels.join(",")))
            .collect::<Vec<_>>()
            .join(" × ")
    );
    Ok(())
}

/// run.json of a run directory, if it reads.
pub fn read_info(case_dir: &Path) -> Option<RunInfo> {
    let text = std::fs::read_to_string(case_dir.join("run.json")).ok()?;
    serde_json::from_str(&text).ok()
}

/// Whether a run's recorded scene is `scene`: by their records (a rod
/// file's rows are not in run.json, so a scene read back from it has
/// none, and compares by path, count and length).
pub fn same_scene(recorded: &Scene, scene: &Scene) -> bool {
    crate::run::state::scene_hash(recorded) == crate::run::state::scene_hash(scene)
}

/// The final centreline and triads of a case, when finite.
pub type Final = Option<(Vec<DVec3>, Vec<DMat3>)>;

/// The result of an earlier completed run of exactly `scene` in `case_dir`.
/// A run that ended (completed, or stopped by a blow-up: both are
/// deterministic) of exactly `scene` on `kind` in `case_dir`, read back;
/// an interrupted one is not reused.
fn reuse(case_dir: &Path, scene: &Scene, kind: BackendKind) -> Option<(CaseResult, Final)> {
    let info = read_info(case_dir)?;
    if !info.status.is_final() || !same_scene(&info.scene, scene) || info.backend_kind != kind {
        return None;
    }
    // With several rods each has its folder of snapshots.
    let resolved = scene.resolved();
    let mut finals = Vec::with_capacity(resolved.rod.len());
    for (i, r) in resolved.rod.iter().enumerate() {
        let mut rods = case_dir.join("rod");
        if resolved.rod.len() > 1 {
            rods = rods.join(r.name.as_deref().unwrap_or(&format!("rod{i}")));
        }
        let (_, last) = files_by_step(&rods, ".csv")
            .into_iter()
            .find(|(step, _)| *step == info.steps_done)?;
        finals.push(read_rod_csv(&last).ok()?);
    }
    let xs: Vec<&[DVec3]> = finals.iter().map(|(x, _)| x.as_slice()).collect();
    let classes = classify_all(&resolved, &xs, case_dir, info.time_reached);
    let result = case_result(scene, &info, classes);
    let (x, d) = finals.swap_remove(0);
    let finite = x.iter().all(|p| p.is_finite());
    Some((result, finite.then_some((x, d))))
}

/// Every rod's class (None where its state is not finite), each with the
/// |Wr| of its own diagnostics column at half the run.
fn classify_all(scene: &Scene, xs: &[&[DVec3]], case_dir: &Path, end: f64) -> Vec<RodClass> {
    let several = scene.rod.len() > 1;
    xs.iter()
        .enumerate()
        .map(|(i, x)| {
            let name = scene.rod[i]
                .name
                .clone()
                .unwrap_or_else(|| format!("rod{i}"));
            let column = if several {
                format!("{name}.writhe")
            } else {
                "writhe".into()
            };
            let finite = x.iter().all(|p| p.is_finite());
            let mid = writhe_at_half(case_dir, &column, end);
            let class = finite.then(|| classify_rod(scene, i, x, mid));
            RodClass { name, class }
        })
        .collect()
}

/// |Wr| in the diagnostics row nearest to half of `end`; None when the
/// diagnostics cannot be read or have no row between the start and the end.
fn writhe_at_half(case_dir: &Path, column: &str, end: f64) -> Option<f64> {
    let csv = case_dir.join("diagnostics.csv");
    let (Ok(t), Ok(w)) = (
        crate::output::plot::read_column(&csv, "time"),
        crate::output::plot::read_column(&csv, column),
    ) else {
        return None;
    };
    t.iter()
        .zip(&w)
        .filter(|(t, _)| **t > 0.0 && **t < end)
        .min_by(|a, b| (a.0 - end / 2.0).abs().total_cmp(&(b.0 - end / 2.0).abs()))
        .map(|(_, w)| w.abs())
}

/// Classify with the contact distance of a scene: the δ width c (points
/// whose δ supports overlap by more than half move with nearly the same
/// fluid) and neighbours within the δ support 4c skipped.
pub fn classify_scene(scene: &Scene, x: &[DVec3], writhe_mid: Option<f64>) -> Class {
    classify_rod(scene, 0, x, writhe_mid)
}

/// Points of rods in steric contact closer than this many d count as one
/// contact (their segments are closer still).
pub const CONTACT_TOUCH: f64 = 1.2;

/// [`classify_scene`] for rod `i` of the scene (each rod by its own shape,
/// δ width and drive).
pub fn classify_rod(scene: &Scene, i: usize, x: &[DVec3], writhe_mid: Option<f64>) -> Class {
    let r = &scene.rod[i];
    let c = r.delta_width.unwrap_or(scene.grid().h());
    let ds = r.ds();
    let skip = ((4.0 * c / ds).ceil() as usize).max(1);
    let period = Some(scene.domain.length);
    // Under steric contact strands rest about d apart, a little less by
    // the overlap the potential allows: points within 1.2 d touch.
    let touching = match scene.contact {
        Some(k) if r.in_contact() => c.max(CONTACT_TOUCH * k.distance),
        _ => c,
    };
    if r.shape == crate::scene::Shape::TwistedRing {
        return classify(x, writhe_mid, skip, touching, period);
    }
    classify_open(scene, i, x, skip, period)
}

/// The states of a rod that is not a twisted ring (README, "Sweeps"):
/// twirling or whirling for a motor-driven rod (by its farthest point from
/// the motor's axis, over the rod's length), settling under a body force,
/// straight or bent otherwise (by end-to-end distance over length).
/// `deviation` holds that measure; contacts are not counted.
fn classify_open(scene: &Scene, i: usize, x: &[DVec3], skip: usize, period: Period) -> Class {
    let r = &scene.rod[i];
    let length = r.ds() * r.segments() as f64;
    let closed = r.is_closed();
    let setup = scene.build_rod(i);
    let motor = setup
        .drive
        .as_ref()
        .and_then(|d| d.clamps.iter().find(|c| c.spin != 0.0).copied());
    let (state, deviation) = if let Some(m) = motor {
        let axis = m.target_triad.z_axis.normalize();
        let off = x
            .iter()
            .map(|p| {
                let d = *p - m.target_x;
                (d - d.dot(axis) * axis).length()
            })
            .fold(0.0, f64::max)
            / length;
        let s = if off.is_finite() && off <= WHIRL_OFFSET {
            State::Twirling
        } else {
            State::Whirling
        };
        (s, off)
    } else if r.body_force.is_some() && r.clamp.is_empty() {
        (State::Settling, f64::NAN)
    } else {
        let ratio = match (x.first(), x.last()) {
            (Some(a), Some(b)) if !closed => a.distance(*b) / length,
            _ => f64::NAN,
        };
        let s = if ratio >= STRAIGHT_RATIO {
            State::Straight
        } else {
            State::Bent
        };
        (s, 1.0 - ratio)
    };
    Class {
        state,
        contacts: 0,
        writhe: if closed {
            topology::writhe(x)
        } else {
            topology::writhe_open(x)
        },
        deviation,
        min_distance: topology::self_distance(x, skip, closed, period),
    }
}

fn case_result(scene: &Scene, info: &RunInfo, mut rods: Vec<RodClass>) -> CaseResult {
    let r = &scene.rod[0];
    let class = rods.first().and_then(|c| c.class);
    if rods.len() < 2 {
        rods.clear();
    }
    CaseResult {
        name: String::new(),
        row: 0,
        col: 0,
        twists: r.twists().unwrap_or(0.0) as i32,
        twist_ratio: r.twist_modulus / r.bend_modulus,
        perturbation: r.perturbation().unwrap_or(0.0),
        // Michell's criterion is about twisted rings only.
        michell: if r.shape != crate::scene::Shape::TwistedRing {
            "n/a"
        } else if michell_unstable(
            r.twists().unwrap_or(0.0) as i32,
            r.bend_modulus,
            r.twist_modulus,
        ) {
            "unstable"
        } else {
            "stable"
        }
        .into(),
        status: info.status.clone(),
        time: info.time_reached,
        class,
        rods,
        length_drift: info.length_drift,
        crossings: info.crossings.len(),
        wall_s: info.wall_seconds,
    }
}

/// What [`run_or_reuse`] did with one case.
pub struct CaseRun {
    /// Names no case yet (empty name, row and column 0).
    pub result: CaseResult,
    pub last: Final,
    /// How the run ended (None when reused); a stopped run's state up to
    /// the stop is still classified.
    pub ending: Option<Ending>,
    /// The run directory already held a completed run of this scene.
    pub reused: bool,
}

/// Run `scene` into `case_dir` (overwriting an unfinished earlier run)
/// unless it already holds a completed run of exactly this scene, which is
/// then read back instead.
pub fn run_or_reuse(
    scene: &Scene,
    key: &str,
    case_dir: &Path,
    backend: &Backend,
    stop: &Control,
    progress: &mut dyn FnMut(&Progress),
) -> Result<CaseRun> {
    if let Some((result, last)) = reuse(case_dir, scene, backend.kind) {
        return Ok(CaseRun {
            result,
            last,
            ending: None,
            reused: true,
        });
    }
    // Files of an unfinished earlier run (snapshots of other steps) must not
    // be mistaken for this run's.
    if case_dir.exists() {
        std::fs::remove_dir_all(case_dir)
            .with_context(|| format!("cannot clear {}", case_dir.display()))?;
    }
    let steps = scene.steps();
    let mut session = Session::create(key, scene, backend, steps, case_dir, true)?;
    let outcome = session.run(stop, progress);
    for u in &outcome.unwritten {
        log::warn!("could not write {u}");
    }
    let sim = &session.sim;
    let xs: Vec<&[DVec3]> = sim.rods.iter().map(|r| r.rod.x.as_slice()).collect();
    let classes = classify_all(&sim.scene, &xs, case_dir, sim.time());
    let rod = &sim.rods[0].rod;
    let finite = rod.x.iter().all(|p| p.is_finite());
    let last = finite.then(|| (rod.x.clone(), rod.triad.clone()));
    Ok(CaseRun {
        result: case_result(scene, &session.info, classes),
        last,
        ending: Some(outcome.ending),
        reused: false,
    })
}

/// One line about a case.
pub fn describe(c: &CaseResult) -> String {
    let mut s = match &c.class {
        Some(k) => format!(
            "{} at t = {:.1} s ({} contact region{}, Wr {:.3}, deviation {:.2e}); Michell: {}",
            k.state.as_str(),
            c.time,
            k.contacts,
            if k.contacts == 1 { "" } else { "s" },
            k.writhe,
            k.deviation,
            c.michell
        ),
        None => format!("no final state at t = {:.1} s", c.time),
    };
    if !c.rods.is_empty() {
        let _ = write!(s, " [rods: {}]", c.rod_states());
    }
    if c.status != "completed" {
        let _ = write!(s, " [{}]", c.status);
    }
    if c.crossings > 0 {
        let _ = write!(s, " [{} self-crossing(s)]", c.crossings);
    }
    s
}

/// summary.csv, sweep.json and summary.md (the grid of states).
fn write_summary(dir: &Path, s: &Summary) -> Result<()> {
    let mut csv = String::from(
        "case,twists,twist_ratio,perturbation,status,time,state,contacts,writhe,deviation,min_distance,\
         michell,agrees,length_drift,crossings,wall_s,rods\n",
    );
    for c in &s.cases {
        let (state, contacts, wr, dev, md) = match &c.class {
            Some(k) => (
                k.state.as_str().to_string(),
                k.contacts.to_string(),
                k.writhe.to_string(),
                k.deviation.to_string(),
                k.min_distance.to_string(),
            ),
            None => Default::default(),
        };
        let _ = writeln!(
            csv,
            "{},{},{},{},\"{}\",{},{state},{contacts},{wr},{dev},{md},{},{},{},{},{:.2},\"{}\"",
            c.name,
            c.twists,
            c.twist_ratio,
            c.perturbation,
            c.status.to_string().replace('"', "'"),
            c.time,
            c.michell,
            c.agrees().map_or(String::new(), |a| a.to_string()),
            c.length_drift.map_or(String::new(), |d| d.to_string()),
            c.crossings,
            c.wall_s,
            c.rod_states()
        );
    }
    write(&dir.join("summary.csv"), &csv)?;
    write(&dir.join("summary.md"), &grid_table(s))?;
    write(
        &dir.join("sweep.json"),
        &(serde_json::to_string_pretty(s)? + "\n"),
    )
}

fn write(path: &Path, text: &str) -> Result<()> {
    std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))
}

/// A Markdown table laid out like the montage: one cell per case with its
/// state, contact regions and Wr; a trailing `*` marks disagreement with
/// Michell's criterion.
pub fn grid_table(s: &Summary) -> String {
    let mut out = String::new();
    let corner = match &s.rows {
        Some(r) => format!("{} \\ {}", r.param.symbol(), s.cols.param.symbol()),
        None => s.cols.param.symbol().to_string(),
    };
    let _ = write!(out, "| {corner} |");
    for l in &s.cols.labels {
        let _ = write!(out, " {l} |");
    }
    out.push('\n');
    out.push_str(&"|---".repeat(s.cols.labels.len() + 1));
    out.push_str("|\n");
    let nrows = s.rows.as_ref().map_or(1, |r| r.values.len());
    for r in 0..nrows {
        let head = s
            .rows
            .as_ref()
            .map_or(String::new(), |a| a.labels[r].clone());
        let _ = write!(out, "| {head} |");
        for c in 0..s.cols.values.len() {
            let cell = s
                .cases
                .iter()
                .find(|k| k.row == r && k.col == c)
                .map_or("not run".to_string(), cell_text);
            let _ = write!(out, " {cell} |");
        }
        out.push('\n');
    }
    out
}

fn cell_text(c: &CaseResult) -> String {
    let mut s = match &c.class {
        Some(_) if !c.rods.is_empty() => c.rod_states(),
        Some(k) => format!("{} {}c Wr {:.2}", k.state.as_str(), k.contacts, k.writhe),
        None => "failed".into(),
    };
    if c.agrees() == Some(false) {
        s.push_str(" *");
    }
    if c.crossings > 0 {
        s.push_str(" (crossed)");
    }
    if c.status != "completed" {
        s.push_str(" (stopped)");
    }
    s
}

/// Tile size of one case in the montage (both views).
pub const TILE: [u32; 2] = [360, 180];
const CAPTION: u32 = 26;
const HEADER: u32 = 24;

/// The montage: one tile per case (top and oblique view of the final
/// shape) with a caption, rows and columns labelled with the parameters.
pub fn montage(s: &Summary, finals: &[Final], base: &Scene, path: &Path) -> Result<()> {
    ensure!(!s.cases.is_empty(), "no case has finished");
    // A montage of an earlier try must not pass for this one's.
    if path.exists() {
        std::fs::remove_file(path).with_context(|| format!("cannot replace {}", path.display()))?;
    }
    let ctx = crate::output::frames::render_context()?;
    let mut renderer = Renderer::new(&ctx, TILE[0], TILE[1])?;
    let row_label =
        |l: &String| format!("{} = {l}", s.rows.as_ref().map_or("", |r| r.param.symbol()));
    let row_header = s.rows.as_ref().map_or(8, |r| {
        r.labels
            .iter()
            .map(|l| text_size(&row_label(l), 2).0)
            .max()
            .unwrap_or(0)
            + 16
    });
    let nrows = s.rows.as_ref().map_or(1, |r| r.values.len()) as u32;
    let ncols = s.cols.values.len() as u32;
    let (tw, th) = (TILE[0], TILE[1] + CAPTION);
    let mut img = image::RgbaImage::from_pixel(
        row_header + ncols * tw,
        HEADER + nrows * th,
        image::Rgba([255, 255, 255, 255]),
    );
    let black = [0, 0, 0];
    for (c, l) in s.cols.labels.iter().enumerate() {
        let text = format!("{} = {l}", s.cols.param.symbol());
        let (w, _) = text_size(&text, 2);
        draw_text(
            &mut img,
            row_header + c as u32 * tw + tw.saturating_sub(w) / 2,
            4,
            &text,
            2,
            black,
        );
    }
    if let Some(rows) = &s.rows {
        for (r, l) in rows.labels.iter().enumerate() {
            let text = row_label(l);
            draw_text(
                &mut img,
                4,
                HEADER + r as u32 * th + th / 2 - 8,
                &text,
                2,
                black,
            );
        }
    }
    let base = base.resolved();
    let c = base.rod[0].delta_width.expect("resolved");
    for (case, fin) in s.cases.iter().zip(finals) {
        let (x0, y0) = (
            row_header + case.col as u32 * tw,
            HEADER + case.row as u32 * th,
        );
        if let Some((x, d)) = fin {
            let frame = Frame::new(base.domain.length, case.time)
                .with_rod(RodView {
                    positions: x,
                    triads: d,
                    closed: base.rod[0].is_closed(),
                })
                .with_tube_radius(crate::output::frames::tube_radius(c));
            let tile = renderer.render(&frame)?;
            image::imageops::overlay(&mut img, &tile, i64::from(x0), i64::from(y0));
        }
        let (line1, line2) = match &case.class {
            Some(k) => (
                format!(
                    "{}, {} contact{}",
                    k.state.as_str(),
                    k.contacts,
                    if k.contacts == 1 { "" } else { "s" }
                ),
                format!("Wr {:.2}  Michell {}", k.writhe, case.michell),
            ),
            None => (
                "no final state".into(),
                case.status.to_string().chars().take(40).collect(),
            ),
        };
        let colour = if case.agrees() == Some(false) {
            [200, 0, 0]
        } else {
            black
        };
        draw_text(&mut img, x0 + 4, y0 + TILE[1] + 2, &line1, 1, colour);
        draw_text(&mut img, x0 + 4, y0 + TILE[1] + 14, &line2, 1, colour);
    }
    crate::render::save_png(&img, path)
}

/// The text printed after a sweep.
pub fn report(s: &Summary, dir: &Path) -> String {
    let mut out = format!(
        "sweep of '{}' to t = {} s on {}: {} case(s)\n",
        s.scene_key,
        s.end,
        s.backend,
        s.cases.len()
    );
    out.push_str(&grid_table(s));
    let disagree: Vec<&str> = s
        .cases
        .iter()
        .filter(|c| c.agrees() == Some(false))
        .map(|c| c.name.as_str())
        .collect();
    if !disagree.is_empty() {
        let _ = writeln!(
            out,
            "* disagrees with Michell's criterion (p > √3 a/a3 is unstable): {}; a case near the threshold \
             grows slowly and may need a longer --end",
            disagree.join(", ")
        );
    }
    let _ = writeln!(
        out,
        "wrote {}/summary.csv, summary.md, sweep.json and montage.png",
        dir.display()
    );
    out
}

/// Where a sweep writes by default.
pub fn default_dir(key: &str) -> PathBuf {
    PathBuf::from("runs").join(format!("sweep-{}", crate::output::slug(key)))
}
