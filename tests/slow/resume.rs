//! Checkpoints and resume: a run killed with SIGKILL (or interrupted with
//! Ctrl-C) and resumed gives exactly the outputs of a run that never
//! stopped — also when the newest checkpoint is corrupt.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::common::ibrod;

const STEPS: u64 = 2000;

fn scene(dir: &Path) -> PathBuf {
    let text = r#"name = "resume test"
[domain]
length = 10.0
cells = 16
[fluid]
density = 1.0
viscosity = 0.01
[time]
dt = 0.01
end = 20.0
[[rod]]
shape = "twisted-ring"
radius = 2.5
points = 40
twists = 3
perturbation = 0.5
bend_modulus = 0.3
twist_modulus = 0.2
shear_modulus = 54.0
stretch_modulus = 54.0
[output]
diagnostics_every = 25
rod_every = 250
checkpoint_every = 100
tracers = 8
"#;
    let p = dir.join("resume.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn run_straight(scene: &Path, out: &Path) {
    let o = ibrod()
        .args([
            "run",
            scene.to_str().unwrap(),
            "--backend",
            "cpu",
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// Start a run and SIGKILL it once a checkpoint at or after `after` exists.
fn run_and_kill(scene: &Path, out: &Path, after: u64) {
    let mut child = ibrod()
        .args([
            "run",
            scene.to_str().unwrap(),
            "--backend",
            "cpu",
            "--out",
            out.to_str().unwrap(),
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    loop {
        let newest = ibrod::output::checkpoint::list(out)
            .first()
            .map(|c| c.0)
            .unwrap_or(0);
        if newest >= after {
            break;
        }
        if let Some(status) = child.try_wait().unwrap() {
            panic!("the run ended ({status}) before it could be killed; make the scene longer");
        }
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "no checkpoint appeared"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap(); // SIGKILL on Unix
    child.wait().unwrap();
    let newest = ibrod::output::checkpoint::list(out)[0].0;
    assert!(
        newest < STEPS,
        "killed too late to test anything (newest checkpoint {newest})"
    );
}

fn resume(out: &Path) -> String {
    let o = ibrod()
        .args(["resume", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "resume failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn assert_same_outputs(a: &Path, b: &Path) {
    let da = std::fs::read_to_string(a.join("diagnostics.csv")).unwrap();
    let db = std::fs::read_to_string(b.join("diagnostics.csv")).unwrap();
    assert_eq!(
        da.lines().count(),
        (STEPS / 25 + 2) as usize,
        "header + one row per 25 steps incl. step 0"
    );
    assert!(
        da == db,
        "diagnostics differ:\n--- straight\n{da}\n--- resumed\n{db}"
    );
    for step in (0..=STEPS).step_by(250) {
        let f = format!("rod/{step:08}.csv");
        assert!(
            std::fs::read(a.join(&f)).unwrap() == std::fs::read(b.join(&f)).unwrap(),
            "{f} differs"
        );
    }
    // The final fluid state too: the last checkpoints hold it bit for bit.
    let ca = ibrod::output::checkpoint::read_newest(a).unwrap().0;
    let cb = ibrod::output::checkpoint::read_newest(b).unwrap().0;
    assert_eq!(ca.header.step, STEPS);
    assert!(
        ca == cb,
        "final checkpoints (rod, fluid velocity, tracers) differ"
    );
    let info: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(b.join("run.json")).unwrap()).unwrap();
    assert_eq!(info["status"], "completed");
    assert_eq!(info["steps_done"], STEPS);
    assert!(!info["resumed_at"].as_array().unwrap().is_empty());
}

#[test]
fn killed_run_resumes_bitwise_identically() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = scene(tmp.path());
    let straight = tmp.path().join("straight");
    let killed = tmp.path().join("killed");
    run_straight(&scene, &straight);
    run_and_kill(&scene, &killed, 500);
    resume(&killed);
    assert_same_outputs(&straight, &killed);
}

#[test]
fn corrupt_newest_checkpoint_falls_back_to_the_previous_one() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = scene(tmp.path());
    let straight = tmp.path().join("straight");
    let killed = tmp.path().join("killed");
    run_straight(&scene, &straight);
    run_and_kill(&scene, &killed, 600);
    let all = ibrod::output::checkpoint::list(&killed);
    assert!(all.len() >= 2, "two checkpoints are kept: {all:?}");
    let (newest_step, newest) = all[0].clone();
    let mut bytes = std::fs::read(&newest).unwrap();
    let mid = bytes.len() / 2;
    bytes[mid] ^= 0x40;
    std::fs::write(&newest, &bytes).unwrap();
    assert!(
        ibrod::output::checkpoint::Checkpoint::decode(&bytes).is_err(),
        "the checksum must catch a flipped bit"
    );
    let err = resume(&killed);
    assert!(
        err.contains("skipping checkpoint") && err.contains(&format!("{newest_step:08}")),
        "{err}"
    );
    assert_same_outputs(&straight, &killed);
}

#[test]
fn ctrl_c_writes_a_checkpoint_and_exits_cleanly() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = scene(tmp.path());
    let straight = tmp.path().join("straight");
    let out = tmp.path().join("interrupted");
    run_straight(&scene, &straight);
    let child = ibrod()
        .args([
            "run",
            scene.to_str().unwrap(),
            "--backend",
            "cpu",
            "--out",
            out.to_str().unwrap(),
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while ibrod::output::checkpoint::list(&out).is_empty() {
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "no checkpoint appeared"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let o = child.wait_with_output().unwrap();
    assert_eq!(
        o.status.code(),
        Some(130),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("interrupted") && err.contains("ibrod resume"),
        "{err}"
    );
    let info: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
    assert!(
        info["status"].as_str().unwrap().starts_with("interrupted"),
        "{}",
        info["status"]
    );
    resume(&out);
    assert_same_outputs(&straight, &out);
}

#[test]
fn resume_without_checkpoints_is_a_clear_error() {
    let tmp = tempfile::tempdir().unwrap();
    let o = ibrod()
        .args(["resume", tmp.path().to_str().unwrap()])
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("run.json"));
}
