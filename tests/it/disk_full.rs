//! A full disk: the run stops naming the file it could not write, removes
//! its temporaries, still writes the final run.json, and says exactly what
//! it kept. Runs on a 200 KB tmpfs where the test may mount one (root);
//! elsewhere the same path is covered by the injected write failure in
//! tests/it/runner.rs, and this test says it was skipped.

use crate::common;

use std::path::Path;
use std::process::Command;

struct Tmpfs<'a>(&'a Path);

impl Drop for Tmpfs<'_> {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(self.0).status();
    }
}

#[test]
fn a_full_disk_stops_cleanly_and_says_what_was_kept() {
    let tmp = tempfile::tempdir().unwrap();
    let mnt = tmp.path().join("tiny");
    std::fs::create_dir(&mnt).unwrap();
    let mounted = Command::new("mount")
        .args(["-t", "tmpfs", "-o", "size=200k", "tmpfs"])
        .arg(&mnt)
        .output()
        .is_ok_and(|o| o.status.success());
    if !mounted {
        eprintln!(
            "SKIPPED a_full_disk_stops_cleanly_and_says_what_was_kept: cannot mount a tmpfs here \
             (needs root); tests/it/runner.rs injects the same failure"
        );
        return;
    }
    let _guard = Tmpfs(&mnt);
    let quick = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenes/quick.toml"),
    )
    .unwrap();
    let scene = tmp.path().join("full.toml");
    std::fs::write(
        &scene,
        quick
            .replace("rod_every = 100", "rod_every = 1")
            .replace("frames_every = 2500", "frames_every = 0"),
    )
    .unwrap();
    let out = mnt.join("run");
    let o = common::ibrod()
        .args([
            "run",
            scene.to_str().unwrap(),
            "--backend",
            "cpu",
            "--steps",
            "500",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{err}");
    assert!(err.contains("No space left on device"), "{err}");
    // The failing file is named, and so is what was kept.
    assert!(
        err.contains("cannot write") && err.contains("/rod/"),
        "{err}"
    );
    assert!(
        err.contains("kept in") && err.contains("diagnostics.csv: rows to step"),
        "{err}"
    );
    // No temporaries are left behind.
    let mut left = Vec::new();
    for d in [out.clone(), out.join("rod")] {
        for e in std::fs::read_dir(&d).unwrap() {
            let name = e.unwrap().file_name().to_string_lossy().into_owned();
            if name.contains(".tmp") {
                left.push(name);
            }
        }
    }
    assert!(left.is_empty(), "temporaries left: {left:?}");
    // The final run.json says the run stopped, not that it is running.
    let info: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
    let status = info["status"].as_str().unwrap();
    assert!(status.starts_with("stopped: cannot write"), "{status}");
}
