//! End-to-end: the `ibrod` binary on small scenes writes the files the
//! README promises, refuses to clobber, and stops cleanly on a blow-up.

use std::path::Path;
use std::process::Command;

use crate::common::{ibrod, skip_without_gpu, succeeded};

/// A 16³ ring scene small enough to run in well under a second.
fn tiny_scene(dt: f64, perturbation: f64) -> String {
    format!(
        r#"name = "tiny"
[domain]
length = 10.0
cells = 16
[fluid]
density = 1.0
viscosity = 0.01
[time]
dt = {dt}
end = 0.2
[[rod]]
shape = "twisted-ring"
radius = 2.5
points = 40
twists = 3
perturbation = {perturbation}
bend_modulus = 0.3
twist_modulus = 0.2
shear_modulus = 54.0
stretch_modulus = 54.0
[output]
diagnostics_every = 5
rod_every = 10
"#
    )
}

fn write_scene(dir: &Path, text: &str) -> std::path::PathBuf {
    let p = dir.join("tiny.toml");
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn run_writes_diagnostics_snapshots_and_run_json() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = write_scene(tmp.path(), &tiny_scene(0.01, 0.1));
    let out = tmp.path().join("out");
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
    assert!(
        o.status.success(),
        "run failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );

    let diag = std::fs::read_to_string(out.join("diagnostics.csv")).unwrap();
    let mut lines = diag.lines();
    assert_eq!(
        lines.next().unwrap(),
        "step,time,length,elastic_energy,kinetic_energy,max_speed,cfl,twist,writhe,link,min_distance"
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    // end = 0.2 s at Δt = 0.01 is 20 steps: rows at 0, 5, 10, 15, 20.
    let steps: Vec<f64> = rows.iter().map(|r| r[0]).collect();
    assert_eq!(steps, vec![0.0, 5.0, 10.0, 15.0, 20.0]);
    assert!(
        (rows[4][1] - 0.2).abs() < 1e-12,
        "time column: {}",
        rows[4][1]
    );
    for r in &rows {
        assert_eq!(r.len(), 11);
        assert!(
            r.iter().all(|v| v.is_finite()),
            "non-finite diagnostics row {r:?}"
        );
        // Lk of a p = 3 ring stays 3 without a crossing.
        assert!((r[9] - 3.0).abs() < 1e-6, "link = {}", r[9]);
    }
    assert_eq!(rows[0][4], 0.0, "fluid starts at rest");
    assert!(rows[4][4] > 0.0, "the rod set the fluid in motion");

    for step in [0, 10, 20] {
        let (x, d) = ibrod::output::read_rod_csv(&out.join(format!("rod/{step:08}.csv"))).unwrap();
        assert_eq!(x.len(), 40);
        assert_eq!(d.len(), 40);
    }
    assert!(!out.join("rod/00000005.csv").exists());

    let info: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
    assert_eq!(info["status"], "completed");
    assert_eq!(info["steps_done"], 20);
    assert_eq!(
        info["scene"]["rod"][0]["delta_width"], 0.625,
        "defaults are filled in"
    );
    assert!(info["backend"].as_str().unwrap().starts_with("cpu"));
    assert!(info["started"].is_string() && info["finished"].is_string());
    assert!(info["wall_seconds"].as_f64().unwrap() > 0.0);
}

#[test]
fn negative_numbers_after_options_reach_their_checks() {
    // Each is parsed as the option's value (not as an unknown flag '-1')
    // and refused by the check that knows why.
    let cases: [(&[&str], &str); 3] = [
        (
            &["run", "quick", "--end", "-1"],
            "--end -1: must be a finite time > 0 s",
        ),
        (
            &["sweep", "quick", "--twists", "-3,-2", "--end", "-0.5"],
            "--end -0.5: must be a finite time",
        ),
        (
            &["converge", "--bend-perturbation", "-0.01", "--end", "-2"],
            "-2",
        ),
    ];
    for (args, want) in cases {
        let o = ibrod().args(args).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{args:?} succeeded");
        assert!(
            err.contains(want) && !err.contains("unexpected argument"),
            "{args:?}: {err}"
        );
    }
}

#[test]
fn run_refuses_non_empty_output_without_force() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = write_scene(tmp.path(), &tiny_scene(0.01, 0.1));
    let out = tmp.path().join("out");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("keep.txt"), "precious").unwrap();
    let args = [
        "run",
        scene.to_str().unwrap(),
        "--backend",
        "cpu",
        "--steps",
        "2",
        "--out",
        out.to_str().unwrap(),
    ];
    let o = ibrod().args(args).output().unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("not empty") && err.contains("--force"),
        "{err}"
    );
    assert_eq!(
        std::fs::read_to_string(out.join("keep.txt")).unwrap(),
        "precious"
    );
    let o = ibrod().args(args).arg("--force").output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.join("run.json").exists());
}

#[test]
fn blow_up_stops_with_a_clear_message_and_keeps_outputs() {
    let tmp = tempfile::tempdir().unwrap();
    // Δt = 2 s with b = 54 is far beyond the explicit coupling's stability limit.
    let scene = write_scene(
        tmp.path(),
        &tiny_scene(2.0, 10.0).replace("end = 0.2", "end = 400.0"),
    );
    let out = tmp.path().join("out");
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
    assert!(
        !o.status.success(),
        "a blow-up must give a non-zero exit code"
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("run stopped at step"), "{err}");
    assert!(err.contains("CFL") || err.contains("non-finite"), "{err}");
    assert!(
        err.contains("time.dt"),
        "the message says what to change: {err}"
    );
    let diag = std::fs::read_to_string(out.join("diagnostics.csv")).unwrap();
    assert!(
        diag.lines().count() >= 3,
        "header, the initial row and the failing row are on disk:\n{diag}"
    );
    let info: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
    assert!(
        info["status"].as_str().unwrap().starts_with("stopped"),
        "{}",
        info["status"]
    );
}

#[test]
fn scenes_lists_every_builtin_and_bad_names_are_explained() {
    let o = ibrod().arg("scenes").output().unwrap();
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout);
    for key in [
        "quick",
        "fig3",
        "fig4",
        "fig5",
        "fig6",
        "fig6-clover",
        "fig8a",
        "fig8d",
        "fig9",
        "fig9-crossing",
        "converge-32",
        "converge-256",
    ] {
        assert!(
            text.lines().any(|l| l.starts_with(key)),
            "{key} missing from:\n{text}"
        );
    }
    assert!(!text.contains("invalid"), "{text}");
    let o = ibrod().args(["run", "no-such-scene"]).output().unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("no-such-scene") && err.contains("quick"),
        "{err}"
    );
}

#[test]
fn gpu_backend_runs_through_the_cli_and_records_the_adapter() {
    if skip_without_gpu() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let scene = write_scene(tmp.path(), &tiny_scene(0.01, 0.1));
    let out = tmp.path().join("out");
    let o = ibrod()
        .env("XDG_RUNTIME_DIR", "/tmp")
        .args([
            "run",
            scene.to_str().unwrap(),
            "--backend",
            "gpu",
            "--steps",
            "10",
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "GPU run failed (needs an adapter, e.g. lavapipe): {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let stdout = String::from_utf8_lossy(&o.stdout);
    let info: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
    let backend = info["backend"].as_str().unwrap();
    // --fft auto measures both FFTs and may take either; run.json says which.
    let fft = info["fft"].as_str().unwrap();
    assert!(fft == "stockham" || fft == "vkfft", "{fft}");
    assert!(
        backend.starts_with("gpu (") && backend.contains(&format!("fft {fft}")),
        "{backend}"
    );
    assert!(
        stdout.contains(backend),
        "the adapter is printed at start:\n{stdout}"
    );
    assert_eq!(info["steps_done"], 10);

    let o = ibrod()
        .env("XDG_RUNTIME_DIR", "/tmp")
        .args([
            "run",
            scene.to_str().unwrap(),
            "--backend",
            "gpu",
            "--adapter",
            "no-such-gpu",
            "--steps",
            "1",
        ])
        .args(["--out", tmp.path().join("o2").to_str().unwrap()])
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("no-such-gpu") && err.contains("available"),
        "{err}"
    );
    assert!(
        !tmp.path().join("o2").exists(),
        "nothing is written when the backend cannot start"
    );
}

#[test]
fn frames_fields_paraview_plot_render_and_movie() {
    if skip_without_gpu() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let text = tiny_scene(0.01, 0.1).replace(
        "rod_every = 10\n",
        "rod_every = 10\nframes_every = 10\nframe_size = [320, 160]\ntracers = 6\nfields_every = 20\n",
    );
    let scene = write_scene(tmp.path(), &text);
    let out = tmp.path().join("out");
    let o = ibrod()
        .env("XDG_RUNTIME_DIR", "/tmp")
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
    for step in [0, 10, 20] {
        let img = image::open(out.join(format!("frames/{step:08}.png"))).unwrap();
        assert_eq!((img.width(), img.height()), (320, 160));
    }
    // ParaView: rod series, field series, every file listed parses as XML VTK.
    let rod_pvd = std::fs::read_to_string(out.join("rod.pvd")).unwrap();
    for step in [0, 10, 20] {
        assert!(rod_pvd.contains(&format!("rod/{step:08}.vtp")), "{rod_pvd}");
        vtkio::Vtk::import(out.join(format!("rod/{step:08}.vtp"))).unwrap();
    }
    let fields_pvd = std::fs::read_to_string(out.join("fields.pvd")).unwrap();
    assert!(
        fields_pvd.contains("fields/00000000.vti") && fields_pvd.contains("fields/00000020.vti"),
        "{fields_pvd}"
    );
    vtkio::Vtk::import(out.join("fields/00000020.vti")).unwrap();
    let plot = image::open(out.join("diagnostics.png")).unwrap();
    assert!(plot.width() > 100 && plot.height() > 100);

    // Re-render with another size and glyphs.
    let again = tmp.path().join("again");
    let o = ibrod()
        .env("XDG_RUNTIME_DIR", "/tmp")
        .args([
            "render",
            out.to_str().unwrap(),
            "--size",
            "200x100",
            "--glyphs",
            "--out",
            again.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let img = image::open(again.join("00000020.png")).unwrap();
    assert_eq!((img.width(), img.height()), (200, 100));
    // Another camera for the oblique view: the right half changes, the top view does not.
    let turned = tmp.path().join("turned");
    let o = ibrod()
        .env("XDG_RUNTIME_DIR", "/tmp")
        .args([
            "render",
            out.to_str().unwrap(),
            "--size",
            "200x100",
            "--glyphs",
            "--azimuth",
            "120",
        ])
        .args(["--elevation", "-20", "--out", turned.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let a = image::open(again.join("00000020.png")).unwrap().to_rgba8();
    let b = image::open(turned.join("00000020.png")).unwrap().to_rgba8();
    let differs = |x0: u32, x1: u32| {
        (x0..x1).any(|x| (0..100).any(|y| a.get_pixel(x, y) != b.get_pixel(x, y)))
    };
    assert!(
        differs(100, 200),
        "the oblique view must move with the camera"
    );
    assert!(!differs(40, 100), "the top view must not");
    let o = ibrod()
        .args(["render", out.to_str().unwrap(), "--size", "5x5"])
        .output()
        .unwrap();
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("16..=8192"));

    // Without ffmpeg: a clear message, nothing written.
    let o = ibrod()
        .env("IBROD_FFMPEG", "/nonexistent/ffmpeg")
        .args(["movie", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("ffmpeg was not found") && err.contains("apt-get install ffmpeg"),
        "{err}"
    );
    assert!(!out.join("movie.mp4").exists());

    // With ffmpeg (CI installs it): a playable file with every frame.
    if Command::new("ffmpeg").arg("-version").output().is_ok() {
        let o = ibrod()
            .args(["movie", out.to_str().unwrap(), "--fps", "10"])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let probe = Command::new("ffprobe")
            .args([
                "-v",
                "error",
                "-count_frames",
                "-select_streams",
                "v:0",
                "-show_entries",
            ])
            .args(["stream=nb_read_frames,codec_name", "-of", "csv=p=0"])
            .arg(out.join("movie.mp4"))
            .output()
            .unwrap();
        let info = String::from_utf8_lossy(&probe.stdout);
        assert!(info.trim() == "h264,3", "ffprobe says {info}");
    } else {
        assert!(
            std::env::var("CI").is_err(),
            "CI installs ffmpeg, so the movie path must be tested there"
        );
        eprintln!(
            "SKIPPED the H.264 part of frames_fields_paraview_plot_render_and_movie: ffmpeg not found \
             (apt-get install ffmpeg)"
        );
    }
}

#[test]
fn sweep_writes_a_table_per_case_and_continues_where_it_stopped() {
    if skip_without_gpu() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let scene = write_scene(tmp.path(), &tiny_scene(0.01, 0.1));
    let out = tmp.path().join("sweep");
    let args = |extra: &[&str]| {
        let mut v = vec![
            "sweep",
            scene.to_str().unwrap(),
            "--twists",
            "1..2",
            "--twist-ratio",
            "2/3,3/2",
            "--end",
            "0.05",
            "--backend",
            "cpu",
            "--out",
            out.to_str().unwrap(),
        ];
        v.extend_from_slice(extra);
        v.into_iter().map(String::from).collect::<Vec<_>>()
    };
    let o = ibrod()
        .args(args(&[]))
        .env("XDG_RUNTIME_DIR", "/tmp")
        .output()
        .unwrap();
    let stdout = succeeded(&o);
    for case in [
        "p1_ratio0.6667",
        "p1_ratio1.5",
        "p2_ratio0.6667",
        "p2_ratio1.5",
    ] {
        assert!(out.join(case).join("run.json").is_file(), "{case}");
        assert!(out.join(case).join("diagnostics.csv").is_file(), "{case}");
    }
    let md = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(md.starts_with("| p \\ a3/a | 2/3 | 3/2 |"), "{md}");
    assert_eq!(md.lines().count(), 4, "{md}");
    let csv = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    assert_eq!(csv.lines().count(), 5, "{csv}");
    assert!(out.join("montage.png").is_file());
    assert!(stdout.contains("[4/4]"), "{stdout}");
    // Again: every case is reused.
    let o = ibrod()
        .args(args(&[]))
        .env("XDG_RUNTIME_DIR", "/tmp")
        .output()
        .unwrap();
    let stdout = succeeded(&o);
    assert_eq!(
        stdout.matches("reusing the completed run").count(),
        4,
        "{stdout}"
    );
    // Another sweep into the same directory would overwrite its summary.
    let mut other_args = args(&[]);
    other_args[5] = "1,3".into();
    let o = ibrod().args(other_args).output().unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("holds another sweep"), "{err}");
    assert!(out.join("summary.csv").is_file());
    // A directory that is not a sweep's is refused.
    let other = tmp.path().join("other");
    std::fs::create_dir_all(&other).unwrap();
    std::fs::write(other.join("keep.txt"), "x").unwrap();
    let o = ibrod()
        .args([
            "sweep",
            "quick",
            "--twists",
            "1",
            "--out",
            other.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("no sweep.json"), "{err}");
    // Bad lists name the flag and the item.
    let o = ibrod()
        .args(["sweep", "quick", "--twist-ratio", "1/3,zero"])
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("--twist-ratio") && err.contains("'zero'"),
        "{err}"
    );
}

#[test]
fn check_dt_prints_trials_and_a_verdict() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = write_scene(tmp.path(), &tiny_scene(0.02, 0.1));
    let json = tmp.path().join("dt.json");
    let o = ibrod()
        .args([
            "check-dt",
            scene.to_str().unwrap(),
            "--steps",
            "40",
            "--refine",
            "1",
            "--backend",
            "cpu",
            "--json",
            json.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let stdout = succeeded(&o);
    assert!(stdout.contains("largest stable Δt"), "{stdout}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let good = v["stable_dt"].as_f64().unwrap();
    let bad = v["unstable_dt"].as_f64().unwrap();
    assert!(good >= 0.02 && bad > good, "{v}");
    let o = ibrod()
        .args(["check-dt", "quick", "--steps", "3"])
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("at least 10 steps"));
}

#[test]
fn converge_writes_json_and_plot_and_keeps_earlier_results() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("cv");
    let args = [
        "converge",
        "--rungs",
        "16,32",
        "--end",
        "0.1",
        "--delta-width",
        "0.3125",
        "--backend",
        "cpu",
        "--no-precision",
        "--out",
        out.to_str().unwrap(),
    ];
    let o = ibrod().args(args).output().unwrap();
    succeeded(&o);
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("converge.json")).unwrap()).unwrap();
    assert_eq!(v["rows"].as_array().unwrap().len(), 2);
    assert!(v["precision"].is_null());
    assert!(out.join("converge.png").is_file());
    // A second run into the same directory would overwrite: refused.
    let o = ibrod().args(args).output().unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("exists"));
}
