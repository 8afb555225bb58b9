//! What users see does not change by accident: the `quick` scene's outputs
//! against files recorded from the code before the runner refactor
//! (tests/golden/). On the CPU backend (f64, fixed reduction order) they
//! must be bitwise identical; on the GPU backend (f32; the files were
//! recorded on Mesa lavapipe with `--fft stockham`) within 1e-5 relative,
//! since another adapter rounds differently.
//!
//! A change that alters these outputs on purpose must say why in its
//! commit and re-record them (the commands are in tests/golden/README.md).

use std::path::{Path, PathBuf};
use std::process::Command;

fn golden(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/golden")
        .join(name)
}

fn run_quick(out: &Path, args: &[&str]) {
    let o = Command::new(env!("CARGO_BIN_EXE_ibrod"))
        .args(["run", "quick", "--out"])
        .arg(out)
        .args(args)
        .env("XDG_RUNTIME_DIR", std::env::temp_dir())
        .output()
        .expect("run ibrod");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// diagnostics.csv and rod/*.csv of `dir`, relative paths.
fn recorded_files(dir: &Path) -> Vec<PathBuf> {
    let mut v = vec![PathBuf::from("diagnostics.csv")];
    let mut rods: Vec<PathBuf> = std::fs::read_dir(dir.join("rod"))
        .expect("golden rod dir")
        .map(|e| PathBuf::from("rod").join(e.unwrap().file_name()))
        .filter(|p| p.extension().is_some_and(|e| e == "csv"))
        .collect();
    rods.sort();
    assert!(!rods.is_empty());
    v.extend(rods);
    v
}

#[test]
fn quick_on_the_cpu_is_bitwise_what_it_was() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    run_quick(&out, &["--backend", "cpu", "--steps", "1000"]);
    let want = golden("quick-cpu-1000");
    for f in recorded_files(&want) {
        let (a, b) = (std::fs::read(out.join(&f)), std::fs::read(want.join(&f)));
        let a = a.unwrap_or_else(|e| panic!("{}: {e}", f.display()));
        assert!(
            a == b.unwrap(),
            "{} differs from the recorded file",
            f.display()
        );
    }
}

/// Numbers of a CSV file, column by column (header skipped).
fn columns(path: &Path) -> Vec<Vec<f64>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut cols: Vec<Vec<f64>> = Vec::new();
    for line in text.lines().skip(1) {
        for (i, v) in line.split(',').enumerate() {
            if cols.len() <= i {
                cols.push(Vec::new());
            }
            cols[i].push(v.parse().unwrap());
        }
    }
    cols
}

#[test]
fn quick_on_the_gpu_is_within_1e5_of_what_it_was() {
    if crate::common::skip_long_gpu_test() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    run_quick(
        &out,
        &["--backend", "gpu", "--fft", "stockham", "--steps", "200"],
    );
    let want = golden("quick-gpu-200");
    let mut worst: f64 = 0.0;
    let mut at = String::new();
    for f in recorded_files(&want) {
        let (a, b) = (columns(&out.join(&f)), columns(&want.join(&f)));
        assert_eq!(a.len(), b.len(), "{}", f.display());
        let max_abs = |c: &[f64]| c.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for (col, (ca, cb)) in a.iter().zip(&b).enumerate() {
            assert_eq!(ca.len(), cb.len(), "{}", f.display());
            // Relative to the column's scale: triad components and speeds
            // pass through zero, where a pointwise ratio means nothing. Tw,
            // Wr and Lk (diagnostics columns 7-9) are in turns, relative to
            // Lk = p: Wr is ~1e-8 before buckling, so its own scale would
            // turn f32 rounding into a large ratio.
            let topo = f == Path::new("diagnostics.csv") && (7..=9).contains(&col);
            let scale = if topo { max_abs(&b[9]) } else { max_abs(cb) }.max(1e-300);
            for (x, y) in ca.iter().zip(cb) {
                let d = (x - y).abs() / scale;
                if d > worst {
                    worst = d;
                    at = format!("{} column {col}", f.display());
                }
            }
        }
    }
    // Measured: 0 on lavapipe (the adapter that recorded them), 1.6e-6 on
    // llvmpipe through OpenGL (a triad component of the last snapshot).
    eprintln!("quick on the GPU: largest relative difference {worst:e} ({at})");
    assert!(
        worst <= 1e-5,
        "largest relative difference {worst:e} in {at}"
    );
}
