//! The Python package as a user installs it: a virtual environment,
//! `pip install ./python` (maturin builds the extension in this
//! workspace's target folder, so only the binding and the library without
//! its `cli` feature are compiled), then the package's pytest suite, which
//! compares it bitwise with this build's `ibrod` binary.
//!
//! Without Python 3, its venv module or PyPI (for maturin, numpy and
//! pytest) the test says so loudly and passes, unless
//! `IBROD_REQUIRE_PYTHON=1` (set by `.ci/run`), where it fails instead.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn required() -> bool {
    std::env::var("IBROD_REQUIRE_PYTHON").is_ok_and(|v| v.trim() == "1")
}

/// Skip (loudly) or fail, as the variable says.
fn unavailable(why: &str) {
    if required() {
        panic!("the Python package test needs {why}, and IBROD_REQUIRE_PYTHON=1");
    }
    eprintln!(
        "SKIPPED the Python package test: {why}; install python3 with its venv module (Debian: \
         python3-venv) and reach PyPI, or set IBROD_REQUIRE_PYTHON=1 to fail instead"
    );
}

fn run(c: &mut Command) -> Output {
    c.output()
        .unwrap_or_else(|e| panic!("cannot start {c:?}: {e}"))
}

fn shown(o: &Output) -> String {
    format!(
        "status {}\n--- stdout\n{}\n--- stderr\n{}",
        o.status,
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// A virtual environment with pytest (kept in target/ between runs: only
/// the package is reinstalled), or why there is none.
fn venv(root: &Path) -> Result<PathBuf, String> {
    let python = std::env::var("IBROD_PYTHON").unwrap_or_else(|_| "python3".into());
    let dir = root.join("target").join("python-test-venv");
    let bin = dir.join("bin").join("python");
    if !bin.exists() {
        let o = Command::new(&python)
            .args(["-m", "venv"])
            .arg(&dir)
            .output()
            .map_err(|e| format!("{python} ({e})"))?;
        if !o.status.success() {
            let _ = std::fs::remove_dir_all(&dir);
            return Err(format!("`{python} -m venv` to work:\n{}", shown(&o)));
        }
    }
    let o = run(Command::new(&bin).args([
        "-m",
        "pip",
        "install",
        "--quiet",
        "--disable-pip-version-check",
        "pytest",
        "numpy",
    ]));
    if !o.status.success() {
        return Err(format!("pytest and numpy from PyPI:\n{}", shown(&o)));
    }
    Ok(bin)
}

#[test]
fn the_python_package_installs_and_passes_its_tests() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let python = match venv(root) {
        Ok(p) => p,
        Err(why) => return unavailable(&why),
    };
    // What a user types, in the venv: `pip install ./python`.
    let o = run(Command::new(&python)
        .args([
            "-m",
            "pip",
            "install",
            "--quiet",
            "--disable-pip-version-check",
            "--force-reinstall",
            "--no-deps",
        ])
        .arg(root.join("python"))
        // maturin must not try to download a toolchain: this one builds it.
        .env("MATURIN_NO_INSTALL_RUST", "1"));
    assert!(
        o.status.success(),
        "pip install ./python failed:\n{}",
        shown(&o)
    );
    // Out of the source tree, so `import ibrod` is the installed package.
    let work = tempfile::tempdir().unwrap();
    let o = run(Command::new(&python)
        .args(["-m", "pytest", "-q", "-rs", "-p", "no:cacheprovider"])
        .arg(root.join("python").join("tests"))
        .current_dir(work.path())
        .env("IBROD_BIN", env!("CARGO_BIN_EXE_ibrod"))
        .env("IBROD_REPO", root));
    let out = shown(&o);
    eprintln!("{out}");
    assert!(
        o.status.success(),
        "the package's pytest suite failed:\n{out}"
    );
    assert!(
        String::from_utf8_lossy(&o.stdout).contains(" passed"),
        "pytest ran no test:\n{out}"
    );
}
