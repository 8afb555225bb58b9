//! Scenes with several rods and open rods, end to end: the rods interact
//! through the fluid, symmetric pairs stay symmetric, the outputs hold every
//! rod (per-rod snapshots, per-rod diagnostics columns, one .vtp), a
//! checkpoint round-trips every rod, and the GPU agrees with the CPU on a
//! mixed helix-and-ring scene.

use glam::DVec3;
use ibrod::fluid::gpu::fluid::FftKind;
use ibrod::fluid::{BackendKind, GpuOptions};
use ibrod::run::{Schedule, Session};
use ibrod::scene::Scene;

mod common;
use common::{ibrod, skip_without_gpu, succeeded};

fn builtin(name: &str) -> Scene {
    Scene::load(name).unwrap().1
}

fn run(scene: &Scene, kind: BackendKind, steps: u64) -> Session {
    let opts = GpuOptions {
        adapter: None,
        fft: FftKind::Stockham,
        ..Default::default()
    };
    let mut s = Session::detached(scene, kind, &opts, Schedule::NEVER).unwrap();
    s.run_quietly(steps).into_result().unwrap();
    s
}

fn max_diff(a: &[DVec3], b: &[DVec3], shift: DVec3) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (*y - *x - shift).length())
        .fold(0.0, f64::max)
}

/// Half a box apart, the pair is L/2-periodic: the upper ring's path is
/// the lower one's translate to round-off. Alone, the lower ring moves
/// differently: the rings interact.
#[test]
fn two_rings_half_a_box_apart_move_as_translates_and_interact() {
    let pair = builtin("two-rings");
    let steps = 60;
    let s = run(&pair, BackendKind::Cpu, steps);
    let (lower, upper) = (&s.sim.rods[0].rod, &s.sim.rods[1].rod);
    let start = pair.build_rod(0).rod;
    let moved = max_diff(&start.x, &lower.x, DVec3::ZERO);
    let translate = max_diff(&lower.x, &upper.x, DVec3::new(0.0, 0.0, 5.0));
    let tw = max_diff(
        &lower.triad.iter().map(|d| d.x_axis).collect::<Vec<_>>(),
        &upper.triad.iter().map(|d| d.x_axis).collect::<Vec<_>>(),
        DVec3::ZERO,
    );
    let mut alone = pair.clone();
    alone.rod.truncate(1);
    let a = run(&alone, BackendKind::Cpu, steps);
    let coupling = max_diff(&a.sim.rods[0].rod.x, &lower.x, DVec3::ZERO);
    println!(
        "after {steps} steps: moved {moved:.3e} cm, translate error {translate:.2e} cm, \
         D1 {tw:.2e}, pair vs alone {coupling:.3e} cm"
    );
    // Measured: moved 9.4e-4 cm, translate 5.4e-15 cm (X) and 7.6e-15 (D1),
    // pair vs alone 4.9e-6 cm (5e-3 of the motion).
    assert!(moved > 1e-4);
    assert!(translate < 1e-12 && tw < 1e-12, "{translate:e} {tw:e}");
    assert!(coupling > 1e-3 * moved, "{coupling:e}");
}

/// `ibrod run` of a two-rod scene writes per-rod snapshots, per-rod
/// diagnostics columns and one .vtp with every rod and a `rod` cell array.
#[test]
fn several_rods_write_per_rod_outputs() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("pair");
    succeeded(
        &ibrod()
            .args([
                "run",
                "two-rings",
                "--backend",
                "cpu",
                "--steps",
                "20",
                "--out",
            ])
            .arg(&out)
            .env("WGPU_BACKEND", "none")
            .output()
            .unwrap(),
    );
    let csv = std::fs::read_to_string(out.join("diagnostics.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert_eq!(
        header,
        "step,time,elastic_energy,kinetic_energy,max_speed,cfl,min_distance,\
         lower.length,lower.twist,lower.writhe,lower.link,lower.min_distance,\
         upper.length,upper.twist,upper.writhe,upper.link,upper.min_distance"
    );
    let last = csv.lines().last().unwrap();
    let v: Vec<f64> = last.split(',').map(|x| x.parse().unwrap()).collect();
    // Lk of each ring is its p = 4; the rings are 5 cm apart, less the
    // two radii' tilt: the system min_distance is the rings' own.
    assert!(
        (v[10] - 4.0).abs() < 1e-6 && (v[15] - 4.0).abs() < 1e-6,
        "{last}"
    );
    assert_eq!(v[6], v[11].min(v[16]).min(v[6]));
    for rod in ["lower", "upper"] {
        for step in ["00000000", "00000020"] {
            let p = out.join("rod").join(rod).join(format!("{step}.csv"));
            let (x, _) = ibrod::output::read_rod_csv(&p).unwrap();
            assert_eq!(x.len(), 80, "{}", p.display());
        }
    }
    let vtp = std::fs::read_to_string(out.join("rod").join("00000020.vtp")).unwrap();
    assert!(
        vtp.contains("NumberOfPoints=\"160\""),
        "points of both rods"
    );
    assert!(
        vtp.contains("NumberOfLines=\"160\""),
        "80 segments per closed ring"
    );
    assert!(vtp.contains("Name=\"rod\""), "the rod cell array");
    // The snapshot of a single open rod: l − 1 segments, end_to_end column,
    // link left empty.
    let open = dir.path().join("open");
    succeeded(
        &ibrod()
            .args([
                "run",
                "twist-release",
                "--backend",
                "cpu",
                "--steps",
                "10",
                "--out",
            ])
            .arg(&open)
            .env("WGPU_BACKEND", "none")
            .output()
            .unwrap(),
    );
    let csv = std::fs::read_to_string(open.join("diagnostics.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "step,time,length,elastic_energy,kinetic_energy,max_speed,cfl,twist,writhe,link,min_distance,end_to_end"
    );
    let row: Vec<&str> = lines.last().unwrap().split(',').collect();
    assert_eq!(row[9], "", "an open rod has no Lk");
    assert!(
        (row[11].parse::<f64>().unwrap() - 4.0).abs() < 1e-3,
        "{row:?}"
    );
    let vtp = std::fs::read_to_string(open.join("rod").join("00000010.vtp")).unwrap();
    assert!(vtp.contains("NumberOfPoints=\"33\"") && vtp.contains("NumberOfLines=\"32\""));
}

/// A checkpoint holds every rod; resuming rebuilds each with its own Δs,
/// material and intrinsic strains, and continues bit for bit.
#[test]
fn checkpoints_round_trip_every_rod() {
    let quick = builtin("quick");
    let mut scene = quick.clone();
    let mut tail = builtin("helix-rest").rod[0].clone();
    tail.name = Some("tail".into());
    tail.helix_mut().unwrap().pitch = -1.0;
    tail.center = Some([5.0, 5.0, 8.0]);
    tail.intrinsic_mut().unwrap().twist = Some(0.5);
    scene.rod.push(tail);
    scene.validate().unwrap();
    let s = run(&scene, BackendKind::Cpu, 5);
    let ck = s.sim.checkpoint().unwrap();
    let fluid = ibrod::fluid::create(BackendKind::Cpu, &scene, &GpuOptions::default()).unwrap();
    let mut resumed = ibrod::run::Simulation::from_checkpoint(ck, fluid).unwrap();
    for (a, b) in s.sim.rods.iter().zip(&resumed.rods) {
        assert_eq!(a.name, b.name);
        assert_eq!(a.rod, b.rod);
    }
    let mut cont = s;
    for _ in 0..3 {
        cont.sim.step().unwrap();
        resumed.step().unwrap();
    }
    for (a, b) in cont.sim.rods.iter().zip(&resumed.rods) {
        assert_eq!(a.rod.x, b.rod.x, "{}", a.name);
    }
}

/// GPU (f32) against the CPU oracle (f64) on a mixed scene: a helix of δ
/// width 2h and a ring of width h, several steps.
#[test]
fn gpu_matches_cpu_on_a_helix_and_a_ring() {
    if skip_without_gpu() {
        return;
    }
    let mut scene = builtin("helix-rest");
    let ring = builtin("quick").rod[0].clone();
    scene.rod[0].delta_width = Some(2.0 * scene.grid().h());
    scene.rod[0].center = Some([5.0, 5.0, 2.5]);
    // The helix is stress-free; give it a kick through its strains.
    scene.rod[0].intrinsic_mut().unwrap().twist = Some(1.0);
    let mut ring = ring;
    ring.center = Some([5.0, 5.0, 7.0]);
    scene.rod.push(ring);
    scene.validate().unwrap();
    let steps = 20;
    let cpu = run(&scene, BackendKind::Cpu, steps);
    let gpu = run(&scene, BackendKind::Gpu, steps);
    for (c, g) in cpu.sim.rods.iter().zip(&gpu.sim.rods) {
        let start = scene.build_rod(0).rod;
        let moved = if c.name == "helix" {
            max_diff(&start.x, &c.rod.x, DVec3::ZERO)
        } else {
            max_diff(&scene.build_rod(1).rod.x, &c.rod.x, DVec3::ZERO)
        };
        let err = max_diff(&c.rod.x, &g.rod.x, DVec3::ZERO);
        println!(
            "{}: moved {moved:.3e} cm, GPU − CPU {err:.2e} cm ({:.2e} of the motion)",
            c.name,
            err / moved
        );
        // Measured on lavapipe: helix 8.0e-7, ring 1.5e-6 of the motion.
        assert!(err < 1e-3 * moved, "{}: {err:e} of {moved:e}", c.name);
    }
}

/// `ibrod render` redraws a run of several rods (each from its own folder)
/// and of an open rod (drawn open).
#[test]
fn render_redraws_runs_of_several_and_of_open_rods() {
    if skip_without_gpu() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    for (scene, steps) in [("two-rings", "10"), ("twist-release", "10")] {
        let out = dir.path().join(scene);
        succeeded(
            &ibrod()
                .args(["run", scene, "--backend", "cpu", "--steps", steps, "--out"])
                .arg(&out)
                .output()
                .unwrap(),
        );
        let frames = dir.path().join(format!("{scene}-frames"));
        let text = succeeded(
            &ibrod()
                .arg("render")
                .arg(&out)
                .arg("--out")
                .arg(&frames)
                .output()
                .unwrap(),
        );
        assert!(text.contains("rendered 2 frames"), "{scene}: {text}");
        for step in ["00000000", "00000010"] {
            let png = image::open(frames.join(format!("{step}.png"))).unwrap();
            assert!(png.width() > 0, "{scene} {step}");
        }
    }
}
