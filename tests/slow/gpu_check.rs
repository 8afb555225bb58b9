//! scripts/gpu-check.sh --small: the GPU workstation check's whole pipeline
//! at toy sizes on whatever adapter exists (lavapipe in CI), so everything
//! but the hardware's numbers is proven before a GPU machine is at hand.

use std::path::Path;
use std::process::Command;

fn json(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn gpu_check_small_writes_every_output_and_they_parse() {
    if crate::common::skip_long_gpu_test() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("check");
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/gpu-check.sh");
    let o = Command::new("bash")
        .arg(&script)
        .args(["--small", "--bin", env!("CARGO_BIN_EXE_ibrod"), "--out"])
        .arg(&out)
        .output()
        .expect("run gpu-check.sh");
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    let summary = json(&out.join("summary.json"));
    assert_eq!(summary["small"], true);
    assert_eq!(summary["failed"].as_array().unwrap().len(), 0, "{summary}");
    // Ours fuses passes across the FFT unless asked not to; the bench says
    // which layout each row ran, and the modelled bytes differ.
    let mut bytes = Vec::new();
    for (variant, fft, fused) in [
        ("stockham", "stockham", true),
        ("stockham-separate", "stockham", false),
        ("vkfft", "vkfft", false),
    ] {
        let b = json(&out.join(format!("bench-{variant}.json")));
        let rows = b["rows"].as_array().unwrap();
        assert_eq!(rows.len(), 2, "{variant}: {b}");
        for r in rows {
            assert!(r["median_ms_per_step"].as_f64().unwrap() > 0.0);
            let backend = r["backend"].as_str().unwrap();
            assert!(backend.contains(&format!("fft {fft}")), "{backend}");
            assert_eq!(
                backend.contains("with rhs in the x pass and z in the solve"),
                fused,
                "{backend}"
            );
        }
        bytes.push(rows[1]["bytes_per_step"].as_u64().unwrap());
    }
    assert!(bytes[0] < bytes[1] && bytes[1] == bytes[2], "{bytes:?}");
    let c = json(&out.join("converge/converge.json"));
    assert!(!c["rows"].as_array().unwrap().is_empty(), "{c}");
    assert!(out.join("converge/converge.png").exists());
    // The same scene on both backends ends in the same state (a short run:
    // the f32/f64 difference is far below these digits).
    for b in ["fig_gpu", "fig_cpu"] {
        let link = summary[b]["link"].as_f64().unwrap();
        assert!((link - 5.0).abs() < 1e-6, "{b}: {}", summary[b]);
    }
    assert!(summary["frames"].as_u64().unwrap() >= 1);
    let md = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(
        md.contains("| 32³ |") && md.contains("| gpu |") && md.contains("| cpu |"),
        "{md}"
    );
}
