//! A run directory written by an older ibrod resumes with this one.
//!
//! tests/fixtures/resume/run is what ibrod 5207f6f (before the rod specs
//! were split by shape) wrote for tests/fixtures/resume/scene.toml — a
//! twisted ring and an open file rod, 40 steps, a checkpoint every 20 —
//! with its newest checkpoint (step 40) taken out, as after a crash that
//! lost it, and the diagnostics PNG left out to keep the fixture small.
//! Everything else is that uninterrupted run's output. Resuming continues
//! from step 20 (reading the old run.json and checkpoint header, whose
//! scene hash the old code computed) to step 40, and must write exactly
//! the bytes the old code wrote: the same diagnostics, the same snapshots,
//! and a step-40 checkpoint identical to the one taken out (expected.json
//! holds its size and CRC), header — the scene record — included.

use std::path::Path;

use crate::common::ibrod;

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let target = to.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &target);
        } else {
            std::fs::copy(e.path(), target).unwrap();
        }
    }
}

#[test]
fn a_run_written_before_the_rod_spec_refactor_resumes_bitwise() {
    let fixture = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/resume");
    let expected: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(fixture.join("expected.json")).unwrap())
            .unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("run");
    copy_dir(&fixture.join("run"), &run);
    let read = |f: &str| std::fs::read(run.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
    // The uninterrupted run's outputs, before the resume rewrites them.
    let outputs = [
        "diagnostics.csv",
        "rod.pvd",
        "rod/00000040.vtp",
        "rod/ring/00000040.csv",
        "rod/wire/00000040.csv",
    ];
    let before: Vec<Vec<u8>> = outputs.iter().map(|f| read(f)).collect();
    let old_info = String::from_utf8(read("run.json")).unwrap();
    // Rows after the checkpoint are dropped on resume: make that visible.
    assert!(String::from_utf8_lossy(&before[0]).contains("\n40,0.4,"));

    let o = ibrod()
        .args(["resume", run.to_str().unwrap()])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "resume failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(stdout.contains("at step 20 "), "{stdout}");

    for (f, want) in outputs.iter().zip(&before) {
        assert!(read(f) == *want, "{f} differs from the uninterrupted run's");
    }
    let ck = read("checkpoints/00000040.ckpt");
    assert_eq!(
        ck.len() as u64,
        expected["final_checkpoint_bytes"].as_u64().unwrap(),
        "the step-40 checkpoint's size changed"
    );
    let crc: String = ck[ck.len() - 4..]
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();
    assert_eq!(
        crc,
        expected["final_checkpoint_crc32_le"].as_str().unwrap(),
        "the step-40 checkpoint's bytes changed"
    );
    let (newest, _) = ibrod::output::checkpoint::read_newest(&run).unwrap();
    assert_eq!(newest.header.step, 40);

    let info: serde_json::Value =
        serde_json::from_str(&String::from_utf8(read("run.json")).unwrap()).unwrap();
    assert_eq!(info["status"], "completed");
    assert_eq!(info["steps_done"], 40);
    assert_eq!(info["resumed_at"], serde_json::json!([20]));
    // run.json is rewritten by this code: its scene block is byte for byte
    // the old one.
    let block = |t: &str| {
        let a = t.find("\"scene\": {").unwrap();
        let b = t.find("\"backend_kind\"").unwrap();
        t[a..b].to_string()
    };
    let new_info = String::from_utf8(read("run.json")).unwrap();
    assert_eq!(block(&new_info), block(&old_info));
}
