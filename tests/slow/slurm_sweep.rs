//! A planned sweep on a real Slurm: a single-node cluster of Debian's
//! slurm-wlm and munge started here (tests/slurm/cluster.sh), a 4-case
//! sweep submitted with `--submit` as a job array and collected after it
//! (`afterany`), bitwise the same sweep run locally; then a task warned of
//! its time limit (USR1 to its batch shell, as `--signal=B:USR1@…` sends
//! it) checkpoints, requeues itself and resumes to the uninterrupted bits.
//!
//! Where Slurm cannot be started (not installed, not root) the test says
//! so loudly and passes, unless `IBROD_REQUIRE_SLURM=1` (set by `.ci/run`
//! after installing it), where it fails instead.

use crate::common::{self, ibrod, same_sweep_results};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

fn required() -> bool {
    std::env::var("IBROD_REQUIRE_SLURM").is_ok_and(|v| v.trim() == "1")
}

fn shown(o: &Output) -> String {
    format!(
        "{}\n{}{}",
        o.status,
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// The cluster's daemons, stopped when the test ends however it ends.
struct Cluster {
    script: PathBuf,
    state: tempfile::TempDir,
}

impl Drop for Cluster {
    fn drop(&mut self) {
        let _ = Command::new("bash")
            .arg(&self.script)
            .arg("stop")
            .arg(self.state.path())
            .output();
    }
}

fn start() -> Option<Cluster> {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/slurm/cluster.sh");
    let state = tempfile::tempdir().unwrap();
    let o = Command::new("bash")
        .arg(&script)
        .arg("start")
        .arg(state.path())
        .output()
        .unwrap();
    let cluster = Cluster { script, state };
    if o.status.success() {
        return Some(cluster);
    }
    let why = shown(&o);
    if required() {
        panic!("a single-node Slurm could not be started, and IBROD_REQUIRE_SLURM=1:\n{why}");
    }
    eprintln!(
        "SKIPPED the Slurm sweep test: a single-node Slurm could not be started here ({}); \
         `.ci/run` installs slurm-wlm and munge and sets IBROD_REQUIRE_SLURM=1 to fail instead",
        why.trim()
    );
    None
}

fn sweep(scene: &Path, axes: &[&str], out: &Path, extra: &[&str]) -> Output {
    ibrod()
        .arg("sweep")
        .arg(scene)
        .args(axes)
        .args(["--backend", "cpu", "--out"])
        .arg(out)
        .args(extra)
        .env_remove("SLURM_ARRAY_TASK_ID")
        .output()
        .unwrap()
}

/// The array's and the collection's job ids from `--submit`'s line.
fn job_ids(o: &Output) -> (String, String) {
    let text = String::from_utf8_lossy(&o.stdout);
    let line = text
        .lines()
        .find(|l| l.contains("submitted the array as job"))
        .unwrap_or_else(|| panic!("no job ids:\n{}", shown(o)));
    let ids: Vec<&str> = line
        .split(|c: char| !c.is_ascii_digit())
        .filter(|s| !s.is_empty())
        .collect();
    (ids[0].to_string(), ids[1].to_string())
}

/// Wait until none of `jobs` is in the queue.
fn wait_for(jobs: &[&str], limit: Duration) {
    let t0 = Instant::now();
    loop {
        let o = Command::new("squeue")
            .args(["-h", "-o", "%i %T", "-j", &jobs.join(",")])
            .output()
            .unwrap();
        let left = String::from_utf8_lossy(&o.stdout).trim().to_string();
        // squeue refuses ids that left the queue long ago: that is done too.
        if left.is_empty() || !o.status.success() {
            return;
        }
        assert!(
            t0.elapsed() < limit,
            "jobs still queued after {limit:?}: {left}"
        );
        std::thread::sleep(Duration::from_millis(500));
    }
}

fn rows(csv: &Path) -> usize {
    std::fs::read_to_string(csv).map_or(0, |t| t.lines().count())
}

#[test]
fn a_sweep_runs_as_a_slurm_job_array_and_survives_a_requeue() {
    let Some(_cluster) = start() else { return };
    let tmp = tempfile::tempdir().unwrap();
    let scene = tmp.path().join("ring16.toml");
    std::fs::write(&scene, common::ring16_scene("slurm sweep", 1000)).unwrap();

    // Four cases through the array, collected by the dependent job.
    let axes = [
        "--twists",
        "2,3",
        "--set",
        "fluid.viscosity=0.01,0.02",
        "--end",
        "0.3",
    ];
    let local = tmp.path().join("local");
    let o = sweep(&scene, &axes, &local, &[]);
    assert!(o.status.success(), "{}", shown(&o));
    let dir = tmp.path().join("slurm");
    let o = sweep(&scene, &axes, &dir, &["--submit", "--max-parallel", "2"]);
    assert!(o.status.success(), "{}", shown(&o));
    let (array, collect) = job_ids(&o);
    assert!(
        std::fs::read_to_string(dir.join("sweep.sbatch"))
            .unwrap()
            .contains("#SBATCH --array=0-3%2")
    );
    wait_for(&[&array, &collect], Duration::from_secs(300));
    let log = std::fs::read_to_string(dir.join("logs").join(format!("collect_{collect}.log")))
        .unwrap_or_default();
    assert!(log.contains("wrote"), "the collection did not run: {log}");
    let cases = common::sweep_case_names(&local, "cases");
    assert_eq!(cases.len(), 4);
    same_sweep_results(&local, &dir, &cases);

    // One long case, warned of its time limit mid-run.
    let axes = ["--twists", "3", "--end", "100"];
    let local = tmp.path().join("local-long");
    let o = sweep(&scene, &axes, &local, &[]);
    assert!(o.status.success(), "{}", shown(&o));
    let dir = tmp.path().join("slurm-long");
    let o = sweep(&scene, &axes, &dir, &["--submit"]);
    assert!(o.status.success(), "{}", shown(&o));
    let (array, collect) = job_ids(&o);
    let csv = dir.join("p3").join("diagnostics.csv");
    let t0 = Instant::now();
    while rows(&csv) < 50 {
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "the task never started"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    let task = format!("{array}_0");
    let o = Command::new("scancel")
        .args(["--signal=USR1", "--batch", &task])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", shown(&o));
    wait_for(&[&array, &collect], Duration::from_secs(300));
    let log = std::fs::read_to_string(dir.join("logs").join(format!("{task}.log"))).unwrap();
    assert!(
        log.contains("requeueing case 0") && log.contains("restart 1"),
        "{log}"
    );
    assert!(log.contains("resuming at step"), "{log}");
    let info: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("p3").join("run.json")).unwrap())
            .unwrap();
    assert_eq!(info["status"], "completed", "{info}");
    assert!(!info["resumed_at"].as_array().unwrap().is_empty(), "{info}");
    same_sweep_results(&local, &dir, &["p3".to_string()]);
}
