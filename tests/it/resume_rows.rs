//! A resume never loses a row a completed step wrote, and every writer's
//! header names each field its rows have: for clamped, driven, open and
//! several-rod scenes (each optional column set), interrupted and resumed,
//! resumed after completing, and from files written before the clamp
//! columns were named.

use crate::common::{MOTOR, straight_rod as straight};
use ibrod::fluid::{Backend, GpuOptions};
use ibrod::run::{Control, StopCause};
use ibrod::scene::Scene;
use ibrod::session::Session;
use std::path::Path;

const STEPS: u64 = 60;

const RING: &str = r#"
[[rod]]
name = "ring"
shape = "twisted-ring"
radius = 0.8
points = 40
twists = 2
perturbation = 0.05
center = [2.0, 2.0, 2.0]
bend_modulus = 0.3
twist_modulus = 0.2
shear_modulus = 54.0
stretch_modulus = 54.0
"#;

fn scene(rods: &str) -> Scene {
    let text = format!(
        r#"name = "resume rows"
[domain]
length = 4.0
cells = 16
[fluid]
density = 1.0
viscosity = 1.0
[time]
dt = 0.001
end = 1.0
{rods}
[output]
diagnostics_every = 5
checkpoint_every = 10
"#
    );
    Scene::from_toml(&text, "resume-rows.toml").unwrap_or_else(|e| panic!("{e}"))
}

/// The scenes with each optional column: a motor-driven rod, two driven
/// rods, an open rod beside a ring.
fn scenes() -> Vec<(&'static str, Scene)> {
    vec![
        ("one clamped rod", scene(&straight("rod", 2.0, MOTOR))),
        (
            "two driven rods",
            scene(&(straight("a", 1.0, MOTOR) + &straight("b", 3.0, MOTOR))),
        ),
        (
            "an open rod and a ring",
            scene(&(straight("open", 0.6, "") + RING)),
        ),
    ]
}

/// Run `scene` into `dir`, stopping (as Ctrl-C does) once `stop_at` is
/// passed, or to the end.
fn run(scene: &Scene, dir: &Path, stop_at: Option<u64>) {
    let mut s = Session::create("resume-rows", scene, &Backend::cpu(), STEPS, dir, true).unwrap();
    let control = Control::new();
    let outcome = s.run(&control, &mut |p| {
        if stop_at.is_some_and(|k| p.step >= k) {
            control.stop(StopCause::Sigint);
        }
    });
    assert_eq!(
        outcome.is_completed(),
        stop_at.is_none(),
        "{:?}",
        outcome.ending
    );
}

fn resume(dir: &Path) {
    let mut s = Session::resume(dir, None, &GpuOptions::default()).unwrap();
    let outcome = s.run(&Control::new(), &mut |_| {});
    assert!(outcome.is_completed(), "{:?}", outcome.ending);
}

fn csv(dir: &Path) -> String {
    std::fs::read_to_string(dir.join("diagnostics.csv")).unwrap()
}

/// The header names as many fields as every row has, and names the clamp
/// columns when the scene has clamps.
fn assert_header_fits(what: &str, text: &str, clamps: bool) {
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    let n = header.split(',').count();
    for (i, l) in lines.enumerate() {
        assert_eq!(
            l.split(',').count(),
            n,
            "{what}: row {} has other fields than the header '{header}'",
            i + 1
        );
    }
    assert_eq!(header.contains("clamp0_fx"), clamps, "{what}: {header}");
}

#[test]
fn an_interrupted_run_with_clamps_or_several_rods_resumes_without_losing_rows() {
    for (what, scene) in scenes() {
        let tmp = tempfile::tempdir().unwrap();
        let (a, b) = (tmp.path().join("straight"), tmp.path().join("stopped"));
        run(&scene, &a, None);
        let whole = csv(&a);
        assert_header_fits(what, &whole, what != "an open rod and a ring");
        assert_eq!(whole.lines().count() as u64, STEPS / 5 + 2, "{what}");
        // Stopped at step 27: the checkpoint is the stop's own (27); rows
        // to 25 were written and must all survive the resume.
        run(&scene, &b, Some(27));
        let before = csv(&b);
        assert!(before.lines().count() > 5, "{what}: {before}");
        resume(&b);
        assert!(csv(&b) == whole, "{what}:\n{}\n---\n{whole}", csv(&b));
        // Resuming the completed run changes nothing.
        resume(&b);
        assert!(csv(&b) == whole, "{what}: a second resume changed the file");
    }
}

#[test]
fn a_resume_after_the_newest_checkpoint_is_lost_recomputes_only_later_rows() {
    let (_, scene) = scenes().remove(1);
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = (tmp.path().join("straight"), tmp.path().join("stopped"));
    run(&scene, &a, None);
    run(&scene, &b, Some(48));
    // Lose the newest checkpoint (as a corrupt file would be): the resume
    // starts from step 40, and the row of step 45 is written again.
    let all = ibrod::output::checkpoint::list(&b);
    assert_eq!(all.iter().map(|c| c.0).collect::<Vec<_>>(), [48, 40]);
    std::fs::remove_file(&all[0].1).unwrap();
    assert!(csv(&b).lines().any(|l| l.starts_with("45,")));
    resume(&b);
    assert!(csv(&b) == csv(&a));
}

#[test]
fn a_file_whose_header_lacks_the_clamp_columns_is_repaired_not_cut() {
    let (_, scene) = scenes().remove(0);
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = (tmp.path().join("straight"), tmp.path().join("old"));
    run(&scene, &a, None);
    run(&scene, &b, Some(27));
    // What ibrod wrote before the header named the clamp columns.
    let text = csv(&b);
    let (header, rows) = text.split_once('\n').unwrap();
    let old: Vec<&str> = header
        .split(',')
        .filter(|k| !k.starts_with("clamp"))
        .collect();
    assert!(old.len() < header.split(',').count());
    std::fs::write(
        b.join("diagnostics.csv"),
        format!("{}\n{rows}", old.join(",")),
    )
    .unwrap();
    resume(&b);
    assert!(csv(&b) == csv(&a));
}

#[test]
fn a_damaged_row_refuses_the_resume_naming_the_line_and_keeps_the_file() {
    let (_, scene) = scenes().remove(0);
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    run(&scene, &dir, Some(27));
    let mut lines: Vec<String> = csv(&dir).lines().map(String::from).collect();
    lines[3] = "15,0.015,1.0".into();
    let damaged = lines.join("\n") + "\n";
    std::fs::write(dir.join("diagnostics.csv"), &damaged).unwrap();
    let err = match Session::resume(&dir, None, &GpuOptions::default()) {
        Ok(_) => panic!("a damaged diagnostics.csv was accepted"),
        Err(e) => format!("{e:#}"),
    };
    assert!(err.contains("diagnostics.csv line 4"), "{err}");
    assert!(csv(&dir) == damaged, "the file was changed");
}

#[test]
fn a_torn_last_line_is_dropped_and_rewritten() {
    let (_, scene) = scenes().remove(2);
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = (tmp.path().join("straight"), tmp.path().join("torn"));
    run(&scene, &a, None);
    run(&scene, &b, Some(27));
    let mut text = csv(&b);
    text.push_str("30,0.03,0.1");
    std::fs::write(b.join("diagnostics.csv"), text).unwrap();
    resume(&b);
    assert!(csv(&b) == csv(&a));
}
