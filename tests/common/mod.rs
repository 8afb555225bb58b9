//! Helpers shared by the integration tests: seeded randomness, the test
//! rings, the `ibrod` binary, error norms, and the one rule for tests that
//! need a GPU adapter ([`skip_without_gpu`]).
//!
//! Each test binary includes this module (`tests/it`, `tests/slow`, the
//! validation harness's tests); no binary uses every helper.
#![allow(dead_code)]

use glam::{DMat3, DQuat, DVec3};
use ibrod::fluid::{Grid, VectorField};
use rustfft::num_complex::Complex64;
use std::f64::consts::TAU;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

/// splitmix64: small, seedable, dependency-free randomness.
pub struct Rng(pub u64);

impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [a, b).
    pub fn uniform(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * ((self.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
    }

    /// Uniform in [-1, 1).
    pub fn uni(&mut self) -> f64 {
        self.uniform(-1.0, 1.0)
    }

    /// Each component uniform in [-1, 1).
    pub fn vec(&mut self) -> DVec3 {
        DVec3::new(self.uni(), self.uni(), self.uni())
    }

    /// Each component uniform in [a, b).
    pub fn vec_in(&mut self, a: f64, b: f64) -> DVec3 {
        DVec3::new(self.uniform(a, b), self.uniform(a, b), self.uniform(a, b))
    }

    /// `len` values uniform in [-1, 1).
    pub fn values(&mut self, len: usize) -> Vec<f64> {
        (0..len).map(|_| self.uni()).collect()
    }

    /// A field on `grid` with every value uniform in [-1, 1).
    pub fn field(&mut self, grid: &Grid) -> VectorField {
        let mut f = VectorField::zeros(grid);
        for c in &mut f.c {
            for v in c.iter_mut() {
                *v = self.uni();
            }
        }
        f
    }

    /// A rotation about a random axis, angle uniform in [0, max_angle).
    pub fn rotation(&mut self, max_angle: f64) -> DQuat {
        let axis = loop {
            let v = self.vec();
            let n = v.length();
            if n > 0.1 && n < 1.0 {
                break v / n;
            }
        };
        DQuat::from_axis_angle(axis, 0.5 * (self.uni() + 1.0) * max_angle)
    }
}

/// A planar circle of `n` points about `centre` in the z = centre.z plane,
/// with D3 the tangent, D1 = `d1(φ, e_r)` at polar angle φ (e_r the radial
/// unit vector) and D2 = D3 × D1.
pub fn ring(
    n: usize,
    radius: f64,
    centre: DVec3,
    d1: impl Fn(f64, DVec3) -> DVec3,
) -> (Vec<DVec3>, Vec<DMat3>) {
    (0..n)
        .map(|k| {
            let phi = TAU * k as f64 / n as f64;
            let (s, c) = phi.sin_cos();
            let er = DVec3::new(c, s, 0.0);
            let d3 = DVec3::new(-s, c, 0.0);
            let d1 = d1(phi, er);
            (centre + radius * er, DMat3::from_cols(d1, d3.cross(d1), d3))
        })
        .unzip()
}

/// The `ibrod` binary of this build. Only the `ibrod` package's tests
/// have it (cargo names it to them); the validation harness's tests share
/// this module for its other helpers.
pub fn ibrod() -> Command {
    match option_env!("CARGO_BIN_EXE_ibrod") {
        Some(path) => Command::new(path),
        None => panic!("only the ibrod package's tests run the ibrod binary"),
    }
}

/// Assert that a command succeeded (showing both streams if not) and
/// return its stdout.
pub fn succeeded(o: &std::process::Output) -> String {
    let stdout = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(
        o.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    stdout
}

/// max |a - b| / max |b|.
pub fn rel_err_c(a: &[Complex64], b: &[Complex64]) -> f64 {
    assert_eq!(a.len(), b.len());
    let scale = b.iter().map(|z| z.norm()).fold(0.0, f64::max);
    let err = a
        .iter()
        .zip(b)
        .map(|(p, q)| (p - q).norm())
        .fold(0.0, f64::max);
    err / scale
}

/// max |a - b| / max |b|.
pub fn rel_err(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    let scale = b.iter().map(|z| z.abs()).fold(0.0, f64::max);
    let err = a
        .iter()
        .zip(b)
        .map(|(p, q)| (p - q).abs())
        .fold(0.0, f64::max);
    err / scale
}

/// max over the grid of |value|.
pub fn max_abs(f: &VectorField) -> f64 {
    f.c.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()))
}

/// Whether `IBROD_REQUIRE_GPU=1`: a test that needs an adapter then fails
/// instead of skipping (CI sets it once lavapipe is installed).
pub fn gpu_required() -> bool {
    std::env::var("IBROD_REQUIRE_GPU").is_ok_and(|v| v.trim() == "1")
}

/// Why this machine offers no adapter, or None when it offers one. Probed
/// once per test binary.
pub fn no_gpu_reason() -> Option<&'static str> {
    static REASON: OnceLock<Option<String>> = OnceLock::new();
    REASON
        .get_or_init(|| {
            if !ibrod::device::list_adapters().is_empty() {
                return None;
            }
            // The variables that hide drivers are the likely cause; name them.
            let env: Vec<String> = [
                "WGPU_BACKEND",
                "VK_ICD_FILENAMES",
                "VK_DRIVER_FILES",
                "__EGL_VENDOR_LIBRARY_FILENAMES",
            ]
            .iter()
            .filter_map(|k| std::env::var(k).ok().map(|v| format!("{k}={v}")))
            .collect();
            Some(if env.is_empty() {
                "wgpu found no Vulkan, GL, Metal or DX12 adapter".to_string()
            } else {
                format!(
                    "wgpu found no Vulkan, GL, Metal or DX12 adapter with {}",
                    env.join(" ")
                )
            })
        })
        .as_deref()
}

/// Call first in every test that needs a GPU adapter:
/// `if common::skip_without_gpu() { return; }`. With an adapter it returns
/// false. Without one it says so on the terminal (straight to stderr, which
/// the test harness does not capture) and returns true, or panics when
/// `IBROD_REQUIRE_GPU=1`. A machine with an adapter that then fails to open
/// a device still fails the test: only a missing adapter is skipped.
pub fn skip_without_gpu() -> bool {
    let Some(why) = no_gpu_reason() else {
        return false;
    };
    // libtest names each test's thread after the test.
    let current = std::thread::current();
    let test = current.name().unwrap_or("a GPU test");
    if gpu_required() {
        panic!("{test} needs a GPU adapter and IBROD_REQUIRE_GPU=1: no GPU adapter ({why})");
    }
    let _ = writeln!(
        std::io::stderr(),
        "SKIPPED {test}: no GPU adapter ({why}); install mesa-vulkan-drivers or set \
         IBROD_REQUIRE_GPU=1 to fail instead"
    );
    true
}

/// Call first, instead of [`skip_without_gpu`], in a GPU test that takes
/// seconds on Vulkan lavapipe: on a machine whose best adapter is OpenGL
/// (llvmpipe, what a machine without a Vulkan driver has) the same kernels
/// run about ten times slower, so there it is skipped, loudly, and the GL
/// path is shown by the renderer's tests, the kernels against the CPU
/// oracle and the short command-line runs. `IBROD_LONG_GL=1` runs it there
/// anyway.
pub fn skip_long_gpu_test() -> bool {
    if skip_without_gpu() {
        return true;
    }
    let adapters = ibrod::device::list_adapters();
    let Some(best) = adapters.first() else {
        return false;
    };
    if !best.backend.eq_ignore_ascii_case("gl")
        || std::env::var("IBROD_LONG_GL").is_ok_and(|v| v.trim() == "1")
    {
        return false;
    }
    let current = std::thread::current();
    let test = current.name().unwrap_or("a long GPU test");
    let _ = writeln!(
        std::io::stderr(),
        "SKIPPED {test}: a long GPU test, and the only adapter is OpenGL ({}), about ten times slower \
         than Vulkan lavapipe; the GL path is checked by the renderer, the kernels against the CPU \
         oracle and the short runs. Install mesa-vulkan-drivers, or set IBROD_LONG_GL=1 to run it here",
        best.name
    );
    true
}

/// A small scene for tests of the run machinery: a p = `twists` ring of
/// 32 points (a = a3 = 0.3) on an `cells`³ grid, Δt = 0.01 s, with
/// `output` as the body of its `[output]` table.
pub fn small_ring_scene(cells: usize, twists: i32, output: &str) -> ibrod::scene::Scene {
    let text = format!(
        r#"
name = "small test ring"
[domain]
length = 10.0
cells = {cells}
[fluid]
density = 1.0
viscosity = 0.01
[time]
dt = 0.01
end = 1.0
[[rod]]
shape = "twisted-ring"
radius = 2.5
points = 32
twists = {twists}
perturbation = 0.1
bend_modulus = 0.3
twist_modulus = 0.3
shear_modulus = 54.0
stretch_modulus = 54.0
[output]
{output}
"#
    );
    ibrod::scene::Scene::from_toml(&text, "small-ring").expect("a valid test scene")
}

/// max over points of the largest component of |a − b|.
pub fn max_vec_diff(a: &[DVec3], b: &[DVec3]) -> f64 {
    a.iter()
        .zip(b)
        .fold(0.0, |m, (x, y)| m.max((*x - *y).abs().max_element()))
}

/// A small ring scene with real loads, for whole-step comparisons.
pub fn ring_scene(n: usize) -> ibrod::scene::Scene {
    let text = ibrod::scene::BUILTIN
        .iter()
        .find(|(k, _)| *k == "quick")
        .unwrap()
        .1;
    let mut s = ibrod::scene::Scene::from_toml(text, "quick").unwrap();
    s.domain.cells = n;
    s
}

/// A `[[rod]]` table of a straight rod along z (2 cm, 17 points, a slight
/// intrinsic curvature so it does not stay straight by symmetry) centred
/// at (2, `y`, 2) in a 4 cm box, with `extra` appended (a clamp table).
/// The driven, open and several-rod scenes of the resume and signal tests.
pub fn straight_rod(name: &str, y: f64, extra: &str) -> String {
    format!(
        r#"
[[rod]]
name = "{name}"
shape = "straight"
points = 17
length = 2.0
center = [2.0, {y}, 2.0]
direction = [0.0, 0.0, 1.0]
bend_modulus = 1.0
twist_modulus = 1.0
shear_modulus = 300.0
stretch_modulus = 300.0
intrinsic_curvature = [0.01, 0.0]
{extra}
"#
    )
}

/// A motor at a rod's start (append to [`straight_rod`]).
pub const MOTOR: &str = r#"
[[rod.clamp]]
at = "start"
stiffness = 10.0
rotational_stiffness = 20.0
spin = 2.0
"#;

/// The top of a test scene file: a 10 cm box of 32³ cells, the paper's
/// fluid and Δt; `[[rod]]` tables follow.
pub const SCENE_HEAD: &str = r#"
name = "test scene"
[domain]
length = 10.0
cells = 32
[fluid]
density = 1.0
viscosity = 0.01
[time]
dt = 0.01
end = 1.0
"#;

/// The paper's moduli, as rod-table lines.
pub const SCENE_MATERIAL: &str =
    "bend_modulus = 0.3\ntwist_modulus = 0.2\nshear_modulus = 54.0\nstretch_modulus = 54.0\n";

/// The viscous dissipation rate μ Σ u·(−Δ_h u) h³ of the fluid now, with
/// the 7-point Laplacian the solve uses (erg/s).
pub fn viscous_dissipation(sim: &ibrod::run::Simulation) -> f64 {
    let u = sim.backend.download_velocity().unwrap();
    let grid = sim.scene.grid();
    let (n, h) = (grid.n, grid.h());
    let at = |c: &Vec<f64>, i: usize, j: usize, k: usize| c[(i % n) + n * ((j % n) + n * (k % n))];
    let mut sum = 0.0;
    for c in &u.c {
        for k in 0..n {
            for j in 0..n {
                for i in 0..n {
                    let v = at(c, i, j, k);
                    let lap = at(c, i + 1, j, k)
                        + at(c, i + n - 1, j, k)
                        + at(c, i, j + 1, k)
                        + at(c, i, j + n - 1, k)
                        + at(c, i, j, k + 1)
                        + at(c, i, j, k + n - 1)
                        - 6.0 * v;
                    sum -= v * lap / (h * h);
                }
            }
        }
    }
    sim.scene.fluid.viscosity * sum * h * h * h
}

/// Backward Euler's own energy loss over one step, ρ|uⁿ⁺¹ − uⁿ|² h³ / 2 (erg).
pub fn backward_euler_loss(before: &VectorField, after: &VectorField, rho: f64, h3: f64) -> f64 {
    let du2: f64 = (0..3)
        .map(|c| {
            before.c[c]
                .iter()
                .zip(&after.c[c])
                .map(|(a, b)| (b - a) * (b - a))
                .sum::<f64>()
        })
        .sum();
    0.5 * rho * du2 * h3
}

/// Every file of a case directory but run.json (its clock times differ)
/// and checkpoints (a case that was stopped and resumed keeps its own).
pub fn case_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                if p.file_name().unwrap() != "checkpoints" {
                    stack.push(p);
                }
            } else if p.file_name().unwrap() != "run.json" {
                out.push(p.strip_prefix(dir).unwrap().to_path_buf());
            }
        }
    }
    out.sort();
    out
}

/// summary.csv without its wall-time column.
pub fn summary_without_wall(dir: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(dir.join("summary.csv")).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let wall = head.iter().position(|h| *h == "wall_s").unwrap();
    std::iter::once(head.join(","))
        .chain(lines.map(|l| {
            let mut f: Vec<&str> = l.split(',').collect();
            f.remove(wall);
            f.join(",")
        }))
        .collect()
}

/// Two sweep directories hold the same results: every case's files (but
/// run.json) byte for byte, summary.csv but its wall times, summary.md
/// and montage.png.
pub fn same_sweep_results(a: &Path, b: &Path, cases: &[String]) {
    for name in cases {
        let (x, y) = (a.join(name), b.join(name));
        let fx = case_files(&x);
        assert_eq!(fx, case_files(&y), "{name}: the same files");
        assert!(fx.iter().any(|f| f.starts_with("rod")), "{name}: {fx:?}");
        for f in fx {
            assert!(
                std::fs::read(x.join(&f)).unwrap() == std::fs::read(y.join(&f)).unwrap(),
                "{name}/{}: not the same bytes",
                f.display()
            );
        }
    }
    assert_eq!(summary_without_wall(a), summary_without_wall(b));
    // montage.png needs a GPU adapter (a software one will do): where one
    // was drawn, so was the other, the same.
    for f in ["summary.md", "sweep.json", "montage.png"] {
        let (x, y) = (std::fs::read(a.join(f)), std::fs::read(b.join(f)));
        assert_eq!(x.is_ok(), y.is_ok(), "{f} in one only");
        if f != "sweep.json" {
            assert!(x.ok() == y.ok(), "{f} differs");
        }
    }
}

/// `quick`'s ring on a 16³ grid with 60 points (a sweep case of a few
/// hundred steps takes a second), its rod snapshots every `rod_every`.
pub fn ring16_scene(name: &str, rod_every: u64) -> String {
    format!(
        r#"
name = "{name}"
[domain]
length = 10.0
cells = 16
[fluid]
density = 1.0
viscosity = 0.01
[time]
dt = 0.01
end = 100.0
[[rod]]
shape = "twisted-ring"
radius = 2.5
points = 60
twists = 3
perturbation = 0.1
bend_modulus = 0.3
twist_modulus = 0.2
shear_modulus = 54.0
stretch_modulus = 54.0
[output]
diagnostics_every = 10
rod_every = {rod_every}
"#
    )
}

/// The case names in a sweep directory's sweep.json, from its `list`
/// ("cases": the results; "planned": a planned sweep's cases).
pub fn sweep_case_names(dir: &Path, list: &str) -> Vec<String> {
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("sweep.json")).unwrap()).unwrap();
    json[list]
        .as_array()
        .unwrap_or_else(|| panic!("{}: no '{list}' list", dir.display()))
        .iter()
        .map(|c| c["name"].as_str().unwrap().to_string())
        .collect()
}
