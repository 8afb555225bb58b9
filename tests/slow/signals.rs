//! Signals, as a terminal, `timeout`, `kill`, Slurm and container runtimes
//! send them, at random moments of runs of driven, open and several-rod
//! scenes: however the run ends, run.json says how (and names the signal),
//! the exit code is the shell's (0, 130, 143), an interrupted run has its
//! checkpoint and diagnostics.png, and its resume gives exactly the
//! diagnostics of a run that never stopped. SIGUSR1 writes a checkpoint and
//! the run goes on.

use crate::common::{MOTOR, Rng, ibrod, straight_rod};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const STEPS: u64 = 1500;

/// A motor-driven rod beside an open free rod and a ring: every optional
/// column of diagnostics.csv, and clamps that a resume must rebuild.
fn scene(dir: &Path) -> PathBuf {
    let text = format!(
        r#"name = "signals"
[domain]
length = 4.0
cells = 16
[fluid]
density = 1.0
viscosity = 1.0
[time]
dt = 0.001
end = {end}
{a}{b}
[[rod]]
name = "ring"
shape = "twisted-ring"
radius = 0.6
points = 32
twists = 2
perturbation = 0.05
center = [2.0, 2.0, 2.0]
bend_modulus = 0.3
twist_modulus = 0.2
shear_modulus = 54.0
stretch_modulus = 54.0
[output]
diagnostics_every = 10
checkpoint_every = 400
"#,
        end = STEPS as f64 * 0.001,
        a = straight_rod("driven", 0.7, MOTOR),
        b = straight_rod("free", 3.3, ""),
    );
    let p = dir.join("signals.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn start(scene: &Path, out: &Path) -> Child {
    ibrod()
        .args(["run", scene.to_str().unwrap(), "--backend", "cpu", "--out"])
        .arg(out)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

fn signal(child: &Child, name: &str) {
    let ok = Command::new("kill")
        .args([&format!("-{name}"), &child.id().to_string()])
        .status()
        .unwrap()
        .success();
    // The process may have ended in between: that is a run that completed.
    let _ = ok;
}

fn status(out: &Path) -> String {
    let text = std::fs::read_to_string(out.join("run.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["status"].as_str().unwrap().to_string()
}

fn diagnostics(out: &Path) -> String {
    std::fs::read_to_string(out.join("diagnostics.csv")).unwrap()
}

/// Wait until the run is in its time loop (run.json written, a first row
/// past step 0), then `delay` more.
fn wait_running(child: &mut Child, out: &Path, delay: Duration) {
    let t0 = Instant::now();
    while !out.join("diagnostics.csv").exists() || diagnostics(out).lines().count() < 3 {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before it could be signalled"
        );
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "the run did not start"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    std::thread::sleep(delay);
}

#[test]
fn signals_at_random_moments_lose_nothing_and_say_how_the_run_ended() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = scene(tmp.path());
    let straight = tmp.path().join("straight");
    let o = ibrod()
        .args(["run", scene.to_str().unwrap(), "--backend", "cpu", "--out"])
        .arg(&straight)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let whole = diagnostics(&straight);
    // Each case: the signals, and the gap between them.
    let cases: &[(&str, &[&str], u64)] = &[
        (
            "SIGINT twice at once (timeout -s INT, a process group)",
            &["INT", "INT"],
            0,
        ),
        ("SIGINT twice, 30 ms apart", &["INT", "INT"], 30),
        ("SIGTERM", &["TERM"], 0),
        ("SIGTERM then SIGINT", &["TERM", "INT"], 1),
        ("SIGINT three times", &["INT", "INT", "INT"], 2),
        ("SIGUSR1 then SIGTERM", &["USR1", "TERM"], 150),
    ];
    let mut rng = Rng(0x51_6E_A1);
    for (k, (what, signals, gap)) in cases.iter().enumerate() {
        let out = tmp.path().join(format!("case{k}"));
        let mut child = start(&scene, &out);
        wait_running(
            &mut child,
            &out,
            Duration::from_millis(rng.uniform(0.0, 300.0) as u64),
        );
        for s in *signals {
            signal(&child, s);
            std::thread::sleep(Duration::from_millis(*gap));
        }
        let o = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        let code = o.status.code();
        let st = status(&out);
        let first = signals.iter().find(|s| **s != "USR1").unwrap();
        match code {
            Some(130) | Some(143) => {
                let by = if code == Some(130) {
                    "SIGINT"
                } else {
                    "SIGTERM"
                };
                assert_eq!(
                    &by[3..],
                    *first,
                    "{what}: the first stop signal names the cause"
                );
                assert!(
                    st.starts_with(&format!("interrupted: interrupted by {by} at step")),
                    "{what}: run.json says {st}"
                );
                assert!(
                    !ibrod::output::checkpoint::list(&out).is_empty(),
                    "{what}: no checkpoint"
                );
                assert!(
                    out.join("diagnostics.png").exists(),
                    "{what}: no diagnostics.png"
                );
                assert!(err.contains("ibrod resume"), "{what}: {err}");
            }
            // The run takes seconds and is signalled within 0.3 s of its
            // start: it must have been stopped, not have completed.
            other => panic!("{what}: exit {other:?}, run.json {st}: {err}"),
        }
        if signals.contains(&"USR1") {
            assert!(
                err.contains("wrote"),
                "{what}: SIGUSR1 wrote no checkpoint: {err}"
            );
            let asked = ibrod::output::checkpoint::list(&out)
                .iter()
                .any(|(s, _)| s % 400 != 0);
            assert!(asked, "{what}: no checkpoint off the schedule");
        }
        let r = ibrod().arg("resume").arg(&out).output().unwrap();
        assert!(
            r.status.success(),
            "{what}: {}",
            String::from_utf8_lossy(&r.stderr)
        );
        assert!(
            diagnostics(&out) == whole,
            "{what}: diagnostics differ from the straight run"
        );
        assert_eq!(status(&out), "completed", "{what}");
    }
}
