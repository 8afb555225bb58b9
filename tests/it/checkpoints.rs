//! Checkpoints belong to their run, and are input to be checked: a foreign
//! checkpoint is refused by resume, naming what differs; a crafted one is
//! refused before anything it sizes is allocated.

use ibrod::output::checkpoint::{self, Checkpoint};
use ibrod::scene::Scene;
use ibrod::session::Session;
use std::path::Path;

use crate::common;

fn scene(cells: usize, twists: i32) -> Scene {
    let output = "diagnostics_every = 5\nrod_every = 0\ncheckpoint_every = 5";
    common::small_ring_scene(cells, twists, output)
}

/// A run of `scene` in `dir` stopped at step 10 with checkpoints at 5 and 10.
fn stopped_run(dir: &Path, scene: &Scene) {
    let mut s = Session::create(
        "ck-test",
        scene,
        &ibrod::fluid::Backend::cpu(),
        100,
        dir,
        true,
    )
    .unwrap();
    s.run_quietly(10).into_result().unwrap();
}

fn resume_error(dir: &Path) -> String {
    match Session::resume(dir, None, &ibrod::fluid::GpuOptions::default()) {
        Ok(_) => panic!("resumed a run from a checkpoint that is not its own"),
        Err(e) => format!("{e:#}"),
    }
}

fn newest(dir: &Path) -> std::path::PathBuf {
    checkpoint::list(dir)
        .first()
        .expect("a checkpoint")
        .1
        .clone()
}

#[test]
fn a_checkpoint_of_another_grid_is_refused_naming_the_key() {
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = (tmp.path().join("a16"), tmp.path().join("b32"));
    stopped_run(&a, &scene(16, 3));
    stopped_run(&b, &scene(32, 3));
    // Drop a's newest checkpoint into b as b's newest.
    std::fs::copy(newest(&a), checkpoint::dir(&b).join("00000050.ckpt")).unwrap();
    let e = resume_error(&b);
    assert!(
        e.contains("not from this run") && e.contains("domain.cells: 32 → 16"),
        "{e}"
    );
    // Its own checkpoint still resumes.
    std::fs::remove_file(checkpoint::dir(&b).join("00000050.ckpt")).unwrap();
    let s = Session::resume(&b, None, &ibrod::fluid::GpuOptions::default()).unwrap();
    assert_eq!(s.sim.step, 10);
}

#[test]
fn a_checkpoint_of_another_scene_on_the_same_grid_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = (tmp.path().join("p3"), tmp.path().join("p2"));
    stopped_run(&a, &scene(16, 3));
    stopped_run(&b, &scene(16, 2));
    std::fs::copy(newest(&a), checkpoint::dir(&b).join("00000050.ckpt")).unwrap();
    let e = resume_error(&b);
    assert!(e.contains("rod[0].twists: 2 → 3"), "{e}");
}

/// Rewrite the newest checkpoint of `dir` with `edit` applied to it, with a
/// valid checksum (a crafted file, not a corrupt one).
fn craft(dir: &Path, edit: impl FnOnce(&mut Checkpoint)) -> Vec<u8> {
    let path = newest(dir);
    let mut ck = Checkpoint::decode(&std::fs::read(&path).unwrap()).unwrap();
    edit(&mut ck);
    ck.encode().unwrap()
}

#[test]
fn crafted_headers_are_refused_before_allocating() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    stopped_run(&dir, &scene(16, 3));
    // 4096³ cells would be a 768 GiB allocation.
    let huge = craft(&dir, |c| {
        c.header.cells = 4096;
        c.header.scene.domain.cells = 4096;
    });
    let t = std::time::Instant::now();
    let e = format!("{:#}", Checkpoint::decode(&huge).unwrap_err());
    assert!(e.contains("domain.cells = 4096"), "{e}");
    assert!(t.elapsed().as_secs_f64() < 1.0);
    let lying = craft(&dir, |c| c.header.cells = 1024);
    let e = format!("{:#}", Checkpoint::decode(&lying).unwrap_err());
    assert!(e.contains("header says 1024 cells"), "{e}");
    let backwards = craft(&dir, |c| c.header.scene.time.dt = -1.0);
    let e = format!("{:#}", Checkpoint::decode(&backwards).unwrap_err());
    assert!(e.contains("time.dt"), "{e}");
    // A header whose sizes exceed the data it carries.
    let short = craft(&dir, |c| {
        c.header.cells = 32;
        c.header.scene.domain.cells = 32;
        c.header.scene_hash.clear();
    });
    let e = format!("{:#}", Checkpoint::decode(&short).unwrap_err());
    assert!(e.contains("header promises"), "{e}");
}

#[test]
fn the_scene_hash_identifies_the_scene() {
    let (a, b) = (scene(16, 3), scene(16, 2));
    assert_eq!(
        checkpoint::scene_hash(&a),
        checkpoint::scene_hash(&a.clone())
    );
    assert_ne!(checkpoint::scene_hash(&a), checkpoint::scene_hash(&b));
    assert!(checkpoint::scene_differences(&a, &a).is_empty());
}

#[test]
fn a_checkpoint_past_the_runs_end_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    stopped_run(&dir, &scene(16, 3));
    // Valid checksum, step 10¹²: not a state this 100-step run can reach.
    let far = craft(&dir, |c| c.header.step = 1_000_000_000_000);
    std::fs::write(checkpoint::dir(&dir).join("1000000000000.ckpt"), far).unwrap();
    let e = resume_error(&dir);
    assert!(
        e.contains("holds step 1000000000000, past this run's end at step 10 "),
        "{e}"
    );
}
