//! A sweep as a directory of cases: `--plan` writes the plan and the
//! scenes and runs nothing, `--case K` (or SLURM_ARRAY_TASK_ID) runs one
//! case, `--collect` gathers them into what the one-command sweep writes,
//! bit for bit; `--jobs N` runs the one-command sweep's cases at once to
//! the same bits.

use crate::common::{self, same_sweep_results as same_results};
use std::path::Path;
use std::process::Output;

const AXES: [&str; 8] = [
    "--twists",
    "2,3",
    "--set",
    "fluid.viscosity=0.01,0.02",
    "--end",
    "0.3",
    "--backend",
    "cpu",
];

fn sweep(scene: &Path, out: &Path, extra: &[&str]) -> Output {
    common::ibrod()
        .arg("sweep")
        .arg(scene)
        .args(AXES)
        .arg("--out")
        .arg(out)
        .args(extra)
        .env_remove("SLURM_ARRAY_TASK_ID")
        .output()
        .unwrap()
}

fn planned(out: &Path, extra: &[&str], env: Option<&str>) -> Output {
    let mut c = common::ibrod();
    c.args(["sweep", "--backend", "cpu", "--out"])
        .arg(out)
        .args(extra)
        .env_remove("SLURM_ARRAY_TASK_ID");
    if let Some(task) = env {
        c.env("SLURM_ARRAY_TASK_ID", task);
    }
    c.output().unwrap()
}

fn names(out: &Path) -> Vec<String> {
    common::sweep_case_names(out, "planned")
}

#[test]
fn a_planned_sweep_run_case_by_case_collects_to_the_one_command_sweep() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = tmp.path().join("ring16.toml");
    std::fs::write(&scene, common::ring16_scene("sweep cases", 10)).unwrap();
    let local = tmp.path().join("local");
    common::succeeded(&sweep(&scene, &local, &[]));

    let dir = tmp.path().join("planned");
    let text = common::succeeded(&sweep(&scene, &dir, &["--plan"]));
    let cases = names(&dir);
    assert_eq!(cases.len(), 4, "{text}");
    for (k, name) in cases.iter().enumerate() {
        assert!(text.contains(name), "{text}");
        assert!(dir.join("scenes").join(format!("{name}.toml")).is_file());
        assert!(!dir.join(name).exists(), "--plan ran case {k}");
    }
    // Cases 0 and 1 by --case (index, then name), 2 as array task 2.
    common::succeeded(&planned(&dir, &["--case", "0"], None));
    common::succeeded(&planned(&dir, &["--case", &cases[1]], None));
    common::succeeded(&planned(&dir, &[], Some("2")));
    // Case 3 has not run: collect says so and fails, and writes the rest.
    let o = planned(&dir, &["--collect"], None);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "collect with a case missing succeeded");
    assert!(err.contains(&cases[3]) && err.contains("not run"), "{err}");
    assert!(err.contains("1 of 4 case(s) missing or failed"), "{err}");
    common::succeeded(&planned(&dir, &[], Some("3")));
    common::succeeded(&planned(&dir, &["--collect"], None));
    same_results(&local, &dir, &cases);

    // A completed case is left as it is.
    let before = std::fs::read(dir.join(&cases[0]).join("run.json")).unwrap();
    let text = common::succeeded(&planned(&dir, &["--case", "0"], None));
    assert!(text.contains("already ended"), "{text}");
    assert_eq!(
        before,
        std::fs::read(dir.join(&cases[0]).join("run.json")).unwrap()
    );
}

#[test]
fn jobs_run_cases_at_once_to_the_same_bits() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = tmp.path().join("ring16.toml");
    std::fs::write(&scene, common::ring16_scene("sweep cases", 10)).unwrap();
    let one = tmp.path().join("one");
    let two = tmp.path().join("two");
    common::succeeded(&sweep(&scene, &one, &[]));
    common::succeeded(&sweep(&scene, &two, &["--jobs", "2"]));
    let cases = common::sweep_case_names(&one, "cases");
    assert_eq!(cases.len(), 4);
    same_results(&one, &two, &cases);
}

#[test]
fn planned_sweeps_refuse_what_they_cannot_do() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = tmp.path().join("ring16.toml");
    std::fs::write(&scene, common::ring16_scene("sweep cases", 10)).unwrap();
    let dir = tmp.path().join("planned");
    common::succeeded(&sweep(&scene, &dir, &["--plan"]));
    let fails = |o: Output, want: &str| {
        let err = String::from_utf8_lossy(&o.stderr).into_owned();
        assert!(!o.status.success(), "accepted; wanted: {want}");
        assert!(err.contains(want), "{err}");
    };
    fails(planned(&dir, &["--case", "9"], None), "no case '9'");
    fails(
        common::ibrod()
            .args(["sweep", "--case", "0"])
            .env_remove("SLURM_ARRAY_TASK_ID")
            .output()
            .unwrap(),
        "--case needs --out DIR",
    );
    // An edited case scene is not the planned case.
    let name = &names(&dir)[0];
    let file = dir.join("scenes").join(format!("{name}.toml"));
    let text = std::fs::read_to_string(&file).unwrap();
    std::fs::write(&file, text.replace("viscosity = 0.01", "viscosity = 0.03")).unwrap();
    fails(
        planned(&dir, &["--case", "0"], None),
        "the case's scene changed after the plan",
    );
    // A one-command sweep has no cases to run one by one.
    let local = tmp.path().join("local");
    common::succeeded(&sweep(&scene, &local, &[]));
    fails(planned(&local, &["--collect"], None), "not a planned one");
    // Another plan in the same directory is refused, this one accepted again.
    let o = common::ibrod()
        .arg("sweep")
        .arg(&scene)
        .args(["--twists", "4", "--end", "0.3", "--plan", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    fails(o, "holds another sweep");
    // The job scripts' flags without --slurm, and malformed ones.
    for (extra, want) in [
        (
            &["--plan", "--max-parallel", "2"][..],
            "only shape the Slurm job scripts",
        ),
        (
            &["--slurm", "--time", "2h"][..],
            "--time 2h: a Slurm time limit",
        ),
        (
            &["--slurm", "--partition", "gpu;rm"][..],
            "--partition gpu;rm: a partition name",
        ),
        (&["--slurm", "--max-parallel", "0"][..], "--max-parallel"),
    ] {
        fails(sweep(&scene, &tmp.path().join("slurm-flags"), extra), want);
    }
    assert!(!tmp.path().join("slurm-flags").join("sweep.sbatch").exists());
}

#[test]
fn a_planned_case_finds_its_rod_file_from_its_own_folder() {
    let tmp = tempfile::tempdir().unwrap();
    let src = tmp.path().join("scene");
    std::fs::create_dir_all(&src).unwrap();
    let ring: String = (0..48)
        .map(|k| {
            let t = std::f64::consts::TAU * k as f64 / 48.0;
            format!("{},{},5\n", 5.0 + 2.0 * t.cos(), 5.0 + 2.0 * t.sin())
        })
        .collect();
    std::fs::write(src.join("ring.csv"), format!("x,y,z\n{ring}")).unwrap();
    let text = common::ring16_scene("sweep cases", 10).replace(
        "shape = \"twisted-ring\"\nradius = 2.5\npoints = 60\ntwists = 3\nperturbation = 0.1\n",
        "shape = \"file\"\npath = \"ring.csv\"\nclosed = true\n",
    );
    assert!(text.contains("ring.csv"));
    std::fs::write(src.join("file.toml"), text).unwrap();
    let dir = tmp.path().join("elsewhere").join("planned");
    let o = common::ibrod()
        .arg("sweep")
        .arg(src.join("file.toml"))
        .args([
            "--set",
            "fluid.viscosity=0.01,0.02",
            "--end",
            "0.1",
            "--plan",
            "--out",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    common::succeeded(&o);
    let case = std::fs::read_to_string(dir.join("scenes").join(format!("{}.toml", names(&dir)[0])))
        .unwrap();
    assert!(case.contains("../../../scene/ring.csv"), "{case}");
    for k in ["0", "1"] {
        common::succeeded(&planned(&dir, &["--case", k], None));
    }
    common::succeeded(&planned(&dir, &["--collect"], None));
}
