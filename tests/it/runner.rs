//! The runner and its plug-ins, each on its own: the checks on constructed
//! states, the writers' start/resume/write/finish, and the runner's
//! handling of stops, interrupts and write failures.

use ibrod::fluid::BackendKind;
use ibrod::output::Diagnostics;
use ibrod::output::diagnostics::{DiagnosticsCsv, RodRow};
use ibrod::run::checks::{self, Check, Look, Verdict};
use ibrod::run::{Control, StopCause};
use ibrod::run::{Ending, Moment, Run, RunStatus, Schedule, Simulation, StepReport, Writer};
use ibrod::scene::Scene;
use ibrod::session::Session;
use std::cell::RefCell;
use std::path::Path;
use std::rc::Rc;

use crate::common;

/// A p = 3 ring on a 16³ grid: a step costs a millisecond.
fn scene(extra_output: &str) -> Scene {
    common::small_ring_scene(
        16,
        3,
        &format!("diagnostics_every = 5\nrod_every = 10\n{extra_output}"),
    )
}

fn sim() -> Simulation {
    let s = scene("");
    let backend = s.open_fluid(&ibrod::fluid::Backend::cpu()).unwrap();
    Simulation::new(&s, backend)
}

fn look<'a>(
    sim: &'a Simulation,
    step: Option<&'a StepReport>,
    row: Option<&'a Diagnostics>,
) -> Look<'a> {
    Look {
        sim,
        step,
        row,
        length_drift: None,
    }
}

fn stop_reason(v: Verdict) -> String {
    match v {
        Verdict::Stop(b) => b.what,
        other => panic!("expected a stop, got {other:?}"),
    }
}

#[test]
fn cfl_check_stops_a_fast_rod_and_a_fast_fluid_and_says_what_dt_to_use() {
    let sim = sim();
    let h = 10.0 / 16.0;
    let fast = StepReport {
        step: 1,
        max_rod_speed: 2.0 * h / 0.01,
        applied: true,
    };
    let what = stop_reason(checks::Cfl.check(&look(&sim, Some(&fast), None)));
    assert!(
        what.contains("2.000 exceeds 1") && what.contains("below 5.000e-3 s"),
        "{what}"
    );
    let slow = StepReport {
        max_rod_speed: 0.5 * h / 0.01,
        ..fast
    };
    assert_eq!(
        checks::Cfl.check(&look(&sim, Some(&slow), None)),
        Verdict::Continue
    );
    let row = Diagnostics {
        cfl: 1.5,
        ..Diagnostics::default()
    };
    let what = stop_reason(checks::Cfl.check(&look(&sim, None, Some(&row))));
    assert!(what.contains("1.500 exceeds 1"), "{what}");
}

#[test]
fn non_finite_check_stops_an_unapplied_step_and_names_the_bad_diagnostic() {
    let sim = sim();
    let nan = StepReport {
        step: 7,
        max_rod_speed: f64::NAN,
        applied: false,
    };
    match checks::NonFinite.check(&look(&sim, Some(&nan), None)) {
        Verdict::Stop(b) => assert_eq!((b.step, b.time), (7, 0.07)),
        v => panic!("{v:?}"),
    }
    let row = Diagnostics {
        rods: vec![RodRow {
            length: 1.0,
            writhe: f64::INFINITY,
            ..RodRow::default()
        }],
        ..Diagnostics::default()
    };
    let what = stop_reason(checks::NonFinite.check(&look(&sim, None, Some(&row))));
    assert!(what.contains("writhe became inf"), "{what}");
}

#[test]
fn self_crossing_check_warns_with_a_record_on_a_jump_of_two_only() {
    let sim = sim();
    let row = |step, link| Diagnostics {
        step,
        min_distance: 0.1,
        rods: vec![RodRow {
            link: Some(link),
            min_distance: 0.1,
            ..RodRow::default()
        }],
        ..Diagnostics::default()
    };
    let mut c = checks::SelfCrossing { last: None };
    assert_eq!(
        c.check(&look(&sim, None, Some(&row(0, 5.0)))),
        Verdict::Continue
    );
    assert_eq!(
        c.check(&look(&sim, None, Some(&row(10, 5.05)))),
        Verdict::Continue
    );
    match c.check(&look(&sim, None, Some(&row(20, 3.02)))) {
        Verdict::Warn(w) => {
            let x = w.crossing.expect("a crossing record");
            assert_eq!((x.after_step, x.step), (10, 20));
            assert!(w.message.contains("passed through itself"), "{}", w.message);
        }
        v => panic!("{v:?}"),
    }
}

#[test]
fn length_drift_check_warns_only_at_the_end_and_only_above_two_percent() {
    let sim = sim();
    let mut c = checks::LengthDrift;
    let at_end = |d| Look {
        length_drift: Some(d),
        ..look(&sim, None, None)
    };
    assert!(matches!(c.check(&at_end(0.03)), Verdict::Warn(_)));
    assert_eq!(c.check(&at_end(-0.01)), Verdict::Continue);
    let row = Diagnostics::default();
    let mid_run = Look {
        length_drift: Some(0.5),
        ..look(&sim, None, Some(&row))
    };
    assert_eq!(c.check(&mid_run), Verdict::Continue);
}

fn rows_of(csv: &Path) -> Vec<u64> {
    std::fs::read_to_string(csv)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect()
}

#[test]
fn diagnostics_writer_resumes_by_appending_without_duplicate_rows() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = ibrod::output::RunDir::create(tmp.path(), true).unwrap();
    let mut sim = sim();
    let info = ibrod::run::RunInfo::new(
        "t",
        &sim.scene.clone(),
        BackendKind::Cpu,
        sim.backend.as_ref(),
        30,
    );
    let every5 = Schedule::snapshots(5);
    let mut w = DiagnosticsCsv::new(&dir, every5);
    let run0 = Run {
        sim: &sim,
        info: &info,
        row: None,
        moment: Moment::Start,
    };
    w.start(&run0).unwrap();
    for step in [0u64, 5, 10, 15] {
        sim.step = step;
        let d = sim.diagnostics();
        let run = Run {
            sim: &sim,
            info: &info,
            row: Some(&d),
            moment: Moment::Step(step),
        };
        w.write(&run).unwrap();
        // A second write of the same step (a stop at a diagnostic step) is dropped.
        w.write(&run).unwrap();
    }
    let csv = tmp.path().join("diagnostics.csv");
    assert_eq!(rows_of(&csv), [0, 5, 10, 15]);
    // Resume from a checkpoint at step 10: the row of step 15 goes.
    sim.step = 10;
    let mut w = DiagnosticsCsv::new(&dir, every5);
    let run = Run {
        sim: &sim,
        info: &info,
        row: None,
        moment: Moment::Start,
    };
    w.resume(&run).unwrap();
    assert_eq!(rows_of(&csv), [0, 5, 10]);
    for step in [15u64, 20] {
        sim.step = step;
        let d = sim.diagnostics();
        let run = Run {
            sim: &sim,
            info: &info,
            row: Some(&d),
            moment: Moment::Step(step),
        };
        w.write(&run).unwrap();
    }
    assert_eq!(rows_of(&csv), [0, 5, 10, 15, 20]);
}

/// Records what the runner calls, and can fail on a given step.
struct Recorder {
    log: Rc<RefCell<Vec<String>>>,
    schedule: Schedule,
    fail_at: Option<u64>,
    fail_finish: bool,
}

impl Writer for Recorder {
    fn name(&self) -> String {
        "recorder.txt".into()
    }
    fn schedule(&self) -> Schedule {
        self.schedule
    }
    fn start(&mut self, run: &Run<'_>) -> anyhow::Result<()> {
        self.log
            .borrow_mut()
            .push(format!("start {}", run.sim.step));
        Ok(())
    }
    fn resume(&mut self, run: &Run<'_>) -> anyhow::Result<()> {
        self.log
            .borrow_mut()
            .push(format!("resume {}", run.sim.step));
        Ok(())
    }
    fn write(&mut self, run: &Run<'_>) -> anyhow::Result<()> {
        if self.fail_at == Some(run.sim.step) {
            anyhow::bail!("No space left on device (os error 28)");
        }
        self.log
            .borrow_mut()
            .push(format!("write {}", run.sim.step));
        Ok(())
    }
    fn finish(&mut self, run: &Run<'_>) -> anyhow::Result<()> {
        self.log
            .borrow_mut()
            .push(format!("finish {} {}", run.sim.step, run.info.status));
        anyhow::ensure!(!self.fail_finish, "disk full");
        Ok(())
    }
}

fn recorder(schedule: Schedule) -> (Recorder, Rc<RefCell<Vec<String>>>) {
    let log = Rc::new(RefCell::new(Vec::new()));
    (
        Recorder {
            log: log.clone(),
            schedule,
            fail_at: None,
            fail_finish: false,
        },
        log,
    )
}

fn session_in(dir: &Path, extra_output: &str) -> Session {
    Session::create(
        "runner-test",
        &scene(extra_output),
        &ibrod::fluid::Backend::cpu(),
        10,
        dir,
        true,
    )
    .unwrap()
}

#[test]
fn a_registered_writer_gets_start_every_scheduled_step_and_finish() {
    let tmp = tempfile::tempdir().unwrap();
    let mut s = session_in(tmp.path(), "");
    let (w, log) = recorder(Schedule {
        every: 3,
        at_start: true,
        at_end: true,
        ..Schedule::NEVER
    });
    s.add_writer(Box::new(w));
    let outcome = s.run_quietly(10);
    assert!(outcome.is_completed() && outcome.unwritten.is_empty());
    assert_eq!(
        *log.borrow(),
        [
            "start 0",
            "write 0",
            "write 3",
            "write 6",
            "write 9",
            "write 10",
            "finish 10 completed"
        ]
    );
    // The built-in writers ran on their schedules too.
    assert_eq!(rows_of(&tmp.path().join("diagnostics.csv")), [0, 5, 10]);
    let info: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(tmp.path().join("run.json")).unwrap())
            .unwrap();
    assert_eq!(info["status"], "completed");
    assert!(tmp.path().join("rod/00000010.vtp").exists());
    assert!(tmp.path().join("diagnostics.png").exists());
}

/// Stops the run at a given step, as a blow-up would.
struct StopAt(u64);

impl Check for StopAt {
    fn check(&mut self, look: &Look<'_>) -> Verdict {
        match look.step {
            Some(s) if s.step == self.0 => Verdict::Stop(ibrod::run::Blowup {
                step: s.step,
                time: look.sim.time(),
                what: "test stop".into(),
            }),
            _ => Verdict::Continue,
        }
    }
}

#[test]
fn a_stop_writes_the_failing_state_and_a_final_run_json() {
    let tmp = tempfile::tempdir().unwrap();
    let mut s = session_in(tmp.path(), "");
    s.add_check(Box::new(StopAt(7)));
    let outcome = s.run_quietly(10);
    match &outcome.ending {
        Ending::Stopped(b) => assert_eq!((b.step, b.what.as_str()), (7, "test stop")),
        e => panic!("{e:?}"),
    }
    // The row and the snapshot of the failing step, off their schedules.
    assert_eq!(rows_of(&tmp.path().join("diagnostics.csv")), [0, 5, 7]);
    assert!(tmp.path().join("rod/00000007.csv").exists());
    assert!(matches!(s.info.status, RunStatus::Stopped(ref m) if m.contains("test stop")));
    let text = std::fs::read_to_string(tmp.path().join("run.json")).unwrap();
    assert!(text.contains("\"stopped: run stopped at step 7"), "{text}");
}

#[test]
fn an_interrupt_writes_a_checkpoint_and_can_be_resumed() {
    let tmp = tempfile::tempdir().unwrap();
    let mut s = session_in(tmp.path(), "");
    s.run_quietly(4).into_result().unwrap();
    let control = Control::new();
    assert!(control.stop(StopCause::Sigterm));
    // A repeated signal keeps the first cause and the stop it asked for.
    assert!(!control.stop(StopCause::Sigint));
    let outcome = s.run(&control, &mut |_| {});
    assert!(
        matches!(outcome.ending, Ending::Interrupted(ref i) if i.step == 4 && i.cause == StopCause::Sigterm)
    );
    assert!(
        s.info.status.to_string().contains("by SIGTERM at step 4"),
        "{}",
        s.info.status
    );
    assert!(tmp.path().join("checkpoints/00000004.ckpt").exists());
    assert!(s.info.status.to_string().starts_with("interrupted: "));
    drop(s);
    let mut r = Session::resume(tmp.path(), None, &ibrod::fluid::GpuOptions::default()).unwrap();
    assert_eq!(r.sim.step, 4);
    let (w, log) = recorder(Schedule::snapshots(5));
    r.add_writer(Box::new(w));
    r.run_quietly(10).into_result().unwrap();
    assert_eq!(
        *log.borrow(),
        ["resume 4", "write 5", "write 10", "finish 10 completed"]
    );
    // Step 4 ended the first call (a run to step 4), so it has its row.
    assert_eq!(rows_of(&tmp.path().join("diagnostics.csv")), [0, 4, 5, 10]);
}

#[test]
fn a_requested_checkpoint_is_written_after_the_current_step_and_the_run_goes_on() {
    let tmp = tempfile::tempdir().unwrap();
    let mut s = session_in(tmp.path(), "");
    let control = Control::new();
    let outcome = s.run(&control, &mut |p| {
        if p.step == 3 {
            control.checkpoint();
        }
    });
    assert!(outcome.is_completed(), "{:?}", outcome.ending);
    assert!(tmp.path().join("checkpoints/00000004.ckpt").exists());
    assert!(s.info.status == "completed");
    let all = ibrod::output::checkpoint::list(tmp.path());
    assert_eq!(
        all.len(),
        1,
        "checkpoint_every = 0: only the asked one, {all:?}"
    );
}

#[test]
fn a_write_failure_stops_the_run_names_the_file_and_still_finishes_the_others() {
    let tmp = tempfile::tempdir().unwrap();
    let mut s = session_in(tmp.path(), "");
    let (mut w, log) = recorder(Schedule {
        every: 1,
        ..Schedule::NEVER
    });
    w.fail_at = Some(4);
    w.fail_finish = true;
    // Registered first, so run.json (always last) records its failure.
    s.runner.writers.insert(0, Box::new(w));
    let outcome = s.run_quietly(10);
    let Ending::Failed(e) = &outcome.ending else {
        panic!("{:?}", outcome.ending)
    };
    let msg = format!("{e:#}");
    assert!(
        msg.contains("cannot write recorder.txt") && msg.contains("os error 28"),
        "{msg}"
    );
    assert_eq!(s.sim.step, 4);
    assert_eq!(outcome.unwritten.len(), 1);
    assert!(outcome.unwritten[0].starts_with("recorder.txt: disk full"));
    assert!(
        log.borrow()
            .last()
            .unwrap()
            .starts_with("finish 4 stopped: cannot write recorder.txt")
    );
    let text = std::fs::read_to_string(tmp.path().join("run.json")).unwrap();
    assert!(text.contains("recorder.txt: disk full"), "{text}");
    assert!(
        text.contains("\"stopped: cannot write recorder.txt"),
        "{text}"
    );
}

#[test]
fn run_status_round_trips_as_the_strings_run_json_has_always_held() {
    for s in [
        RunStatus::Running,
        RunStatus::Completed,
        RunStatus::Interrupted("at step 3".into()),
        RunStatus::Stopped("CFL".into()),
    ] {
        let json = serde_json::to_string(&s).unwrap();
        assert_eq!(serde_json::from_str::<RunStatus>(&json).unwrap(), s);
    }
    assert_eq!(
        serde_json::to_string(&RunStatus::Stopped("x".into())).unwrap(),
        "\"stopped: x\""
    );
    assert!(serde_json::from_str::<RunStatus>("\"paused\"").is_err());
}

#[test]
fn field_snapshots_are_written_only_when_the_scene_asks() {
    let tmp = tempfile::tempdir().unwrap();
    let mut s = session_in(tmp.path(), "fields_every = 5");
    s.run_quietly(10).into_result().unwrap();
    for step in [0, 5, 10] {
        assert!(tmp.path().join(format!("fields/{step:08}.vti")).exists());
    }
    let tmp2 = tempfile::tempdir().unwrap();
    let mut s = session_in(tmp2.path(), "");
    s.run_quietly(10).into_result().unwrap();
    assert!(!tmp2.path().join("fields").exists() && !tmp2.path().join("fields.pvd").exists());
}
