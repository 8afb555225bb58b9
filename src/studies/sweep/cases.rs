//! A sweep as a directory of cases, for a scheduler's job array:
//! `--plan` checks every case and writes its scene and the plan
//! (sweep.json) without running anything; `--case K` runs one case into
//! its own directory (resuming from its own checkpoint, leaving a
//! completed one as it is), so array tasks can run anywhere and in any
//! order; `--collect` builds the summary, the table and the montage from
//! the case directories and names the cases missing or failed.
//!
//! A case depends only on its scene file: nothing in it names the machine
//! or the task that ran it, so the collected results are those of the
//! one-command sweep, bit for bit.

use super::{Plan, Summary, montage, read_info, reuse, same_scene, write_summary};
use crate::fluid::{Backend, BackendKind};
use crate::run::state::scene_hash;
use crate::run::{Control, Outcome, Progress};
use crate::scene::{Scene, ShapeSpec};
use crate::session::Session;
use anyhow::{Context, Result, bail, ensure};
use serde::{Deserialize, Serialize};
use std::path::{Component, Path, PathBuf};

/// One case of a planned sweep, as sweep.json lists it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Planned {
    pub index: usize,
    pub name: String,
    pub row: usize,
    pub col: usize,
    /// Its scene file, relative to the sweep directory.
    pub scene: String,
    /// `run::state::scene_hash` of that scene: a file edited after the
    /// plan is refused.
    pub scene_hash: String,
}

/// Where a planned sweep keeps its case scenes.
const SCENES: &str = "scenes";

/// Check every case of `plan` and write `dir/sweep.json` (the axes and the
/// cases with their scenes' hashes) and `dir/scenes/<case>.toml`; run
/// nothing. `base_dir` is the folder the base scene's rod files are
/// relative to. A directory that holds this same plan is planned again
/// (its cases' runs are kept); another plan there is refused.
pub fn plan_dir(plan: &Plan, dir: &Path, base_dir: &Path, force: bool) -> Result<Summary> {
    super::prepare_dir(dir, force)?;
    super::same_plan(dir, plan)?;
    let scenes = dir.join(SCENES);
    std::fs::create_dir_all(&scenes)
        .with_context(|| format!("cannot create {}", scenes.display()))?;
    let mut planned = Vec::new();
    for (index, (name, row, col, scene)) in plan.cases().into_iter().enumerate() {
        // Its rod files' paths as seen from scenes/ (the rows are the same).
        let scene = moved(&scene, base_dir, &scenes)?;
        let text = scene.to_toml().with_context(|| format!("case {name}"))?;
        let file = scenes.join(format!("{name}.toml"));
        crate::output::write_atomically(&file, |f| {
            use std::io::Write;
            f.write_all(text.as_bytes())?;
            Ok(())
        })?;
        // What --case will read: it must be this case's scene.
        let back = read_case_scene(dir, &format!("{SCENES}/{name}.toml"))?;
        ensure!(
            back.resolved() == scene.resolved(),
            "case {name}: its scene file does not read back to the case's scene (a bug: please report it)"
        );
        planned.push(Planned {
            index,
            scene: format!("{SCENES}/{name}.toml"),
            name,
            row,
            col,
            scene_hash: scene_hash(&scene),
        });
    }
    let summary = Summary {
        ibrod_version: env!("CARGO_PKG_VERSION").into(),
        scene_key: plan.scene_key.clone(),
        base: plan.base.resolved(),
        rows: plan.rows.clone(),
        cols: plan.cols.clone(),
        end: plan.end,
        backend: String::new(),
        cases: Vec::new(),
        planned,
    };
    write_json(dir, &summary)?;
    Ok(summary)
}

/// `scene` with its rod files' paths made relative to `to` (they were
/// relative to `from`), so the case file finds them from its own folder.
fn moved(scene: &Scene, from: &Path, to: &Path) -> Result<Scene> {
    let mut s = scene.clone();
    for (i, r) in s.rod.iter_mut().enumerate() {
        if let ShapeSpec::File(f) = &mut r.shape {
            let file = from.join(&f.path);
            let file = file
                .canonicalize()
                .with_context(|| format!("rod[{i}].path: cannot find {}", file.display()))?;
            let to = to
                .canonicalize()
                .with_context(|| format!("cannot find {}", to.display()))?;
            f.path = relative(&file, &to).display().to_string();
        }
    }
    Ok(s)
}

/// The path of `file` seen from the folder `dir` (both absolute).
fn relative(file: &Path, dir: &Path) -> PathBuf {
    let a: Vec<Component> = file.components().collect();
    let b: Vec<Component> = dir.components().collect();
    let common = a.iter().zip(&b).take_while(|(x, y)| x == y).count();
    let mut out = PathBuf::new();
    for _ in common..b.len() {
        out.push("..");
    }
    for c in &a[common..] {
        out.push(c.as_os_str());
    }
    out
}

fn write_json(dir: &Path, s: &Summary) -> Result<()> {
    let path = dir.join("sweep.json");
    let text = serde_json::to_string_pretty(s)? + "\n";
    crate::output::write_atomically(&path, |f| {
        use std::io::Write;
        f.write_all(text.as_bytes())?;
        Ok(())
    })
}

/// A planned sweep's record, or why `dir` holds none.
pub fn read_plan(dir: &Path) -> Result<Summary> {
    let path = dir.join("sweep.json");
    let text = std::fs::read_to_string(&path).with_context(|| {
        format!(
            "{} has no sweep.json: plan the sweep first (ibrod sweep SCENE … --out {} --plan)",
            dir.display(),
            dir.display()
        )
    })?;
    let s: Summary = serde_json::from_str(&text)
        .with_context(|| format!("{} is not a sweep.json of this ibrod", path.display()))?;
    ensure!(
        !s.planned.is_empty(),
        "{} is a sweep run in one command, not a planned one: it lists no cases to run one by one; \
         plan it with --plan (the same axes and --out) to run its cases with --case",
        path.display()
    );
    Ok(s)
}

fn read_case_scene(dir: &Path, file: &str) -> Result<Scene> {
    let path = dir.join(file);
    let bytes = std::fs::read(&path).with_context(|| format!("cannot read {}", path.display()))?;
    Ok(Scene::from_bytes_in(
        &bytes,
        &path.display().to_string(),
        path.parent().unwrap_or(dir),
    )?)
}

/// The case `key` names (its index, or its name), with its scene as the
/// plan recorded it.
pub fn find_case(s: &Summary, dir: &Path, key: &str) -> Result<(Planned, Scene)> {
    let found = match key.trim().parse::<usize>() {
        Ok(i) => s.planned.get(i),
        Err(_) => s.planned.iter().find(|p| p.name == key),
    };
    let Some(p) = found else {
        let names: Vec<String> = s
            .planned
            .iter()
            .map(|p| format!("{} {}", p.index, p.name))
            .collect();
        bail!(
            "no case '{key}' in {}: the cases are {} (an index 0..{} or a name)",
            dir.join("sweep.json").display(),
            names.join(", "),
            s.planned.len()
        );
    };
    let scene = read_case_scene(dir, &p.scene)?;
    ensure!(
        scene_hash(&scene) == p.scene_hash,
        "{}: the case's scene changed after the plan (hash {} there, {} planned); plan the sweep again \
         rather than edit a case",
        dir.join(&p.scene).display(),
        scene_hash(&scene),
        p.scene_hash
    );
    Ok((p.clone(), scene))
}

/// What `--case` did.
pub enum CaseDone {
    /// The case directory already held its completed (or stopped) run.
    AlreadyDone(String),
    /// Ran (fresh or resumed) to its end, or was stopped or interrupted.
    Ran(Outcome),
}

/// Run case `key` of the planned sweep in `dir` into `dir/<case>`: resume
/// it from its newest checkpoint when it has one (bitwise, as `ibrod
/// resume`), leave it when it already ended, else run it from the start.
pub fn run_case(
    dir: &Path,
    key: &str,
    backend: &Backend,
    stop: &Control,
    progress: &mut dyn FnMut(&Progress),
) -> Result<(Planned, CaseDone)> {
    let s = read_plan(dir)?;
    let (p, scene) = find_case(&s, dir, key)?;
    let case_dir = dir.join(&p.name);
    if let Some(info) = read_info(&case_dir)
        && same_scene(&info.scene, &scene)
    {
        if info.status.is_final() {
            return Ok((p, CaseDone::AlreadyDone(info.status.to_string())));
        }
        if !crate::output::checkpoint::list(&case_dir).is_empty() {
            // Its own backend unless told otherwise (`auto` is no choice).
            let kind = match backend.kind {
                BackendKind::Auto => None,
                k => Some(k),
            };
            let mut session = Session::resume(&case_dir, kind, &backend.gpu)?;
            for n in &session.notes {
                log::warn!("{n}");
            }
            log::info!(
                "case {}: resuming at step {} of {}",
                p.name,
                session.sim.step,
                session.info.end_step
            );
            let outcome = session.run(stop, progress);
            return Ok((p, CaseDone::Ran(outcome)));
        }
    }
    // Nothing of this case to keep: files of another or unfinished run
    // must not be mistaken for this one's.
    if case_dir.exists() {
        std::fs::remove_dir_all(&case_dir)
            .with_context(|| format!("cannot clear {}", case_dir.display()))?;
    }
    let mut session = Session::create(
        &s.scene_key,
        &scene,
        backend,
        scene.steps(),
        &case_dir,
        true,
    )?;
    let outcome = session.run(stop, progress);
    Ok((p, CaseDone::Ran(outcome)))
}

/// What `--collect` found.
pub struct Collected {
    pub summary: Summary,
    /// Cases with no ended run: (name, why).
    pub missing: Vec<(String, String)>,
}

/// Build summary.csv, summary.md, sweep.json's results and montage.png of
/// the planned sweep in `dir` from its case directories.
pub fn collect(dir: &Path) -> Result<Collected> {
    let plan = read_plan(dir)?;
    let mut summary = Summary {
        cases: Vec::new(),
        backend: String::new(),
        ..plan.clone()
    };
    let mut finals = Vec::new();
    let mut missing = Vec::new();
    for p in &plan.planned {
        let (_, scene) = find_case(&plan, dir, &p.index.to_string())?;
        let case_dir = dir.join(&p.name);
        let Some(info) = read_info(&case_dir) else {
            missing.push((p.name.clone(), "not run (no run.json)".into()));
            continue;
        };
        if !same_scene(&info.scene, &scene) {
            missing.push((p.name.clone(), "its run.json is of another scene".into()));
            continue;
        }
        let Some((mut result, last)) = reuse(&case_dir, &scene, info.backend_kind) else {
            missing.push((p.name.clone(), format!("not ended ({})", info.status)));
            continue;
        };
        if !matches!(info.status, crate::run::RunStatus::Completed) {
            missing.push((p.name.clone(), info.status.to_string()));
        }
        result.name = p.name.clone();
        result.row = p.row;
        result.col = p.col;
        if summary.backend.is_empty() {
            summary.backend = info.backend.clone();
        }
        summary.cases.push(result);
        finals.push(last);
    }
    write_summary(dir, &summary)?;
    let base = plan.base.clone();
    if let Err(e) = montage(&summary, &finals, &base, &dir.join("montage.png")) {
        log::warn!("no montage.png: {e:#}");
    }
    Ok(Collected { summary, missing })
}
