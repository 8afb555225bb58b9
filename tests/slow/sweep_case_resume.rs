//! A case of a planned sweep stopped by SIGTERM mid-run (what Slurm sends
//! at a time limit or on preemption) keeps its checkpoint, and the same
//! `--case` again resumes it to exactly the files of the case run by the
//! one-command sweep.

use crate::common::{self, ibrod};
use std::path::Path;
use std::process::Stdio;
use std::time::{Duration, Instant};

fn rows(csv: &Path) -> usize {
    std::fs::read_to_string(csv).map_or(0, |t| t.lines().count())
}

#[test]
fn a_case_stopped_by_sigterm_resumes_to_the_uninterrupted_bits() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = tmp.path().join("ring.toml");
    std::fs::write(&scene, common::ring16_scene("case resume", 500)).unwrap();
    let axes = ["--twists", "3", "--end", "30", "--backend", "cpu"];
    let local = tmp.path().join("local");
    let o = ibrod()
        .arg("sweep")
        .arg(&scene)
        .args(axes)
        .arg("--out")
        .arg(&local)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let dir = tmp.path().join("planned");
    let o = ibrod()
        .arg("sweep")
        .arg(&scene)
        .args(axes)
        .args(["--plan", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let case = |dir: &Path| {
        ibrod()
            .args(["sweep", "--backend", "cpu", "--case", "0", "--out"])
            .arg(dir)
            .env_remove("SLURM_ARRAY_TASK_ID")
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    };
    let mut child = case(&dir);
    let csv = dir.join("p3").join("diagnostics.csv");
    let t0 = Instant::now();
    while rows(&csv) < 30 {
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "the case never started"
        );
        assert!(
            child.try_wait().unwrap().is_none(),
            "the case ended before it was signalled"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    // SAFETY: kill(2) on our own child's pid.
    unsafe { libc::kill(child.id() as i32, libc::SIGTERM) };
    let out = child.wait_with_output().unwrap();
    assert_eq!(
        out.status.code(),
        Some(143),
        "SIGTERM: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let info = std::fs::read_to_string(dir.join("p3").join("run.json")).unwrap();
    assert!(info.contains("SIGTERM"), "{info}");
    let written = rows(&csv);
    assert!(
        written < 300,
        "it ran to the end before the signal ({written} rows)"
    );
    // The same command again: resumed from the checkpoint, to the end.
    let out = case(&dir).wait_with_output().unwrap();
    let said = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "{said}");
    assert!(said.contains("resuming at step"), "{said}");
    for f in ["diagnostics.csv", "rod/00003000.csv"] {
        let (a, b) = (local.join("p3").join(f), dir.join("p3").join(f));
        assert!(
            std::fs::read(&a).unwrap() == std::fs::read(&b).unwrap(),
            "{f}: the resumed case differs from the uninterrupted one"
        );
    }
}
