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
        planned,
        ..Summary::of(plan)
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

/// What `--slurm` puts in the job scripts.
#[derive(Clone, Debug, Default)]
pub struct SlurmOptions {
    /// Tasks running at once (`--array=0-(n-1)%M`); None: no limit.
    pub max_parallel: Option<u64>,
    pub partition: Option<String>,
    /// A time limit in any form sbatch takes (`30`, `2:00:00`, `1-0`).
    pub time: Option<String>,
    pub gpus_per_task: Option<u64>,
    pub cpus_per_task: Option<u64>,
    /// Seconds before the time limit at which a task checkpoints and
    /// requeues itself (`--signal=B:USR1@S`).
    pub signal_lead: u64,
    /// The ibrod the tasks run (default: this one), and its backend flags.
    pub ibrod: PathBuf,
    pub backend_args: Vec<String>,
}

/// Quote for a POSIX shell: one word, whatever it holds.
fn sh(s: &str) -> String {
    format!("'{}'", s.replace('\'', "'\\''"))
}

/// Write `dir/sweep.sbatch` (a job array over the planned cases) and
/// `dir/collect.sbatch` (the collection, to run after it: `afterany`).
/// Paths in them are absolute, so they run from any folder.
pub fn write_slurm(dir: &Path, s: &Summary, o: &SlurmOptions) -> Result<(PathBuf, PathBuf)> {
    let n = s.planned.len();
    ensure!(n > 0, "a planned sweep with no case has nothing to submit");
    let abs = dir
        .canonicalize()
        .with_context(|| format!("cannot find {}", dir.display()))?;
    let logs = abs.join("logs");
    std::fs::create_dir_all(&logs).with_context(|| format!("cannot create {}", logs.display()))?;
    let name = crate::output::slug(&s.scene_key);
    let mut head = String::new();
    let mut common = Vec::new();
    if let Some(p) = &o.partition {
        common.push(format!("#SBATCH --partition={p}"));
    }
    if let Some(t) = &o.time {
        common.push(format!("#SBATCH --time={t}"));
    }
    let array = match o.max_parallel {
        Some(m) => format!("0-{}%{m}", n - 1),
        None => format!("0-{}", n - 1),
    };
    head.push_str(&format!(
        "#!/bin/bash\n\
         # The {n} case(s) of the planned sweep in {dir} as one job array\n\
         # (written by `ibrod sweep --plan --slurm`). Submit it, and the collection\n\
         # after it, with `ibrod sweep --out {dir} --plan --slurm --submit`, or:\n\
         #   sbatch --dependency=afterany:$(sbatch --parsable {sweep}) {collect}\n\
         #SBATCH --job-name=ibrod-{name}\n\
         #SBATCH --array={array}\n\
         #SBATCH --output={logs}/%A_%a.log\n\
         #SBATCH --open-mode=append\n\
         #SBATCH --requeue\n\
         #SBATCH --signal=B:USR1@{lead}\n",
        dir = abs.display(),
        sweep = abs.join("sweep.sbatch").display(),
        collect = abs.join("collect.sbatch").display(),
        logs = logs.display(),
        lead = o.signal_lead,
    ));
    for c in &common {
        head.push_str(c);
        head.push('\n');
    }
    if let Some(g) = o.gpus_per_task {
        head.push_str(&format!("#SBATCH --gpus-per-task={g}\n"));
    }
    if let Some(c) = o.cpus_per_task {
        head.push_str(&format!("#SBATCH --cpus-per-task={c}\n"));
    }
    let backend = o
        .backend_args
        .iter()
        .map(|a| sh(a))
        .collect::<Vec<_>>()
        .join(" ");
    let body = format!(
        r#"set -u
ibrod={ibrod}
dir={dir}
# SIGTERM (scancel, preemption) reaches ibrod as well: it writes a checkpoint
# and exits 143; Slurm requeues a preempted task (--requeue) and the task
# resumes the case from that checkpoint. USR1 comes {lead} s before the time
# limit, to this shell only: the case is stopped with a checkpoint and this
# task requeued, to resume where it stopped.
requeue=0
trap 'requeue=1; kill -TERM "$pid" 2>/dev/null' USR1
trap 'kill -TERM "$pid" 2>/dev/null' TERM
echo "ibrod: case $SLURM_ARRAY_TASK_ID of $dir on $(hostname), job ${{SLURM_ARRAY_JOB_ID}}_${{SLURM_ARRAY_TASK_ID}}, restart ${{SLURM_RESTART_COUNT:-0}}"
"$ibrod" sweep --out "$dir" --case "$SLURM_ARRAY_TASK_ID" {backend} &
pid=$!
# A trapped signal ends `wait` early: wait again until ibrod has exited.
while :; do
  wait "$pid"
  rc=$?
  kill -0 "$pid" 2>/dev/null || break
done
if [ "$requeue" = 1 ]; then
  echo "ibrod: requeueing case $SLURM_ARRAY_TASK_ID before the time limit"
  scontrol requeue "${{SLURM_ARRAY_JOB_ID}}_${{SLURM_ARRAY_TASK_ID}}"
  exit 0
fi
exit "$rc"
"#,
        ibrod = sh(&o.ibrod.display().to_string()),
        dir = sh(&abs.display().to_string()),
        lead = o.signal_lead,
    );
    let sweep = abs.join("sweep.sbatch");
    write_script(&sweep, &(head + &body))?;
    let mut collect = format!(
        "#!/bin/bash\n\
         # Collects the planned sweep in {dir} once every task of its array has\n\
         # ended (submit with --dependency=afterany:ARRAY_JOB_ID).\n\
         #SBATCH --job-name=ibrod-{name}-collect\n\
         #SBATCH --output={logs}/collect_%j.log\n",
        dir = abs.display(),
        logs = logs.display(),
    );
    for c in &common {
        collect.push_str(c);
        collect.push('\n');
    }
    collect.push_str(&format!(
        "exec {} sweep --out {} --collect\n",
        sh(&o.ibrod.display().to_string()),
        sh(&abs.display().to_string())
    ));
    let collect_path = abs.join("collect.sbatch");
    write_script(&collect_path, &collect)?;
    Ok((sweep, collect_path))
}

fn write_script(path: &Path, text: &str) -> Result<()> {
    crate::output::write_atomically(path, |f| {
        use std::io::Write;
        f.write_all(text.as_bytes())?;
        Ok(())
    })?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o755))
            .with_context(|| format!("cannot make {} executable", path.display()))?;
    }
    Ok(())
}

/// Submit the array and then the collection (`afterany` on the array);
/// their job ids.
pub fn submit(sweep: &Path, collect: &Path) -> Result<(String, String)> {
    let array = sbatch(&[], sweep)?;
    let dep = format!("--dependency=afterany:{array}");
    let after = sbatch(&[dep.as_str()], collect)?;
    Ok((array, after))
}

fn sbatch(args: &[&str], script: &Path) -> Result<String> {
    let o = std::process::Command::new("sbatch")
        .arg("--parsable")
        .args(args)
        .arg(script)
        .output()
        .map_err(|e| {
            anyhow::anyhow!(
                "cannot run sbatch ({e}): --submit needs Slurm's sbatch on PATH; without it, copy {} to a \
                 login node and submit it there",
                script.display()
            )
        })?;
    ensure!(
        o.status.success(),
        "sbatch {} failed ({}): {}",
        script.display(),
        o.status,
        String::from_utf8_lossy(&o.stderr).trim()
    );
    let out = String::from_utf8_lossy(&o.stdout);
    // --parsable prints "id" or "id;cluster".
    let id = out.trim().split(';').next().unwrap_or("").to_string();
    ensure!(
        !id.is_empty() && id.chars().all(|c| c.is_ascii_digit()),
        "sbatch {} printed no job id: '{}'",
        script.display(),
        out.trim()
    );
    Ok(id)
}
