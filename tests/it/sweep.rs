//! `ibrod sweep`: parameter lists, the final-state classifier on synthetic
//! curves, and Michell's stability boundary on a 32³ grid.

use glam::DVec3;
use ibrod::scene::Scene;
use ibrod::studies::sweep::{
    Axis, CIRCLE_TOLERANCE, Param, Plan, State, circle_deviation, classify, contact_regions,
    michell_unstable,
};
use std::f64::consts::TAU;

use crate::common;

fn circle(n: usize, r: f64) -> Vec<DVec3> {
    (0..n)
        .map(|i| {
            let t = TAU * i as f64 / n as f64;
            DVec3::new(5.0 + r * t.cos(), 5.0 + r * t.sin(), 5.0)
        })
        .collect()
}

#[test]
fn axis_lists_ranges_and_fractions() {
    let a = Axis::parse(Param::Twists, "1..4").unwrap();
    assert_eq!(a.values, [1.0, 2.0, 3.0, 4.0]);
    assert_eq!(a.labels, ["1", "2", "3", "4"]);
    let a = Axis::parse(Param::TwistRatio, "1/3, 2/3,1,3/2").unwrap();
    assert_eq!(a.values, [1.0 / 3.0, 2.0 / 3.0, 1.0, 1.5]);
    assert_eq!(a.labels, ["1/3", "2/3", "1", "3/2"]);
    let a = Axis::parse(Param::Perturbation, "0.1,0.25,2..3").unwrap();
    assert_eq!(a.values, [0.1, 0.25, 2.0, 3.0]);
    for (param, text, says) in [
        (Param::Twists, "5..2", "empty"),
        (Param::Twists, "1,,2", "empty item"),
        (Param::Twists, "1.5", "not an integer"),
        (Param::Twists, "3000000000", "out of range"),
        (Param::Twists, "1..x", "integer range"),
        (Param::Twists, "0..100", "more than 64"),
        (
            Param::Twists,
            "-9223372036854775808..9223372036854775807",
            "more than 64",
        ),
        (Param::TwistRatio, "0", "> 0"),
        (Param::TwistRatio, "-1/3", "> 0"),
        (Param::TwistRatio, "1/0", "divides by zero"),
        (Param::TwistRatio, "a/3", "fraction"),
        (Param::Perturbation, "0.1,0.1", "twice"),
        (Param::Perturbation, "nan", "finite"),
        (Param::Perturbation, "abc", "not a number"),
    ] {
        let e = Axis::parse(param, text).unwrap_err().to_string();
        assert!(e.contains(says), "{text}: {e}");
        assert!(e.contains(text), "the error names the input: {e}");
    }
}

#[test]
fn plans_take_one_or_two_axes_and_check_every_case() {
    let (_, quick) = Scene::load("quick").unwrap();
    let p = |t: &str| Axis::parse(Param::Twists, t).unwrap();
    let r = |t: &str| Axis::parse(Param::TwistRatio, t).unwrap();
    let e = Plan::new("quick", quick.clone(), vec![], None)
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("nothing to sweep"), "{e}");
    let three = vec![
        p("1"),
        r("1"),
        Axis::parse(Param::Perturbation, "0.1").unwrap(),
    ];
    let e = Plan::new("quick", quick.clone(), three, None)
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("three parameters"), "{e}");
    let e = Plan::new("quick", quick.clone(), vec![p("1")], Some(-1.0))
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("--end -1"), "{e}");

    let plan = Plan::new(
        "quick",
        quick.clone(),
        vec![p("2..3"), r("1/3,3/2")],
        Some(1.0),
    )
    .unwrap();
    let cases = plan.cases();
    let names: Vec<&str> = cases.iter().map(|c| c.0.as_str()).collect();
    assert_eq!(
        names,
        [
            "p2_ratio0.3333",
            "p2_ratio1.5",
            "p3_ratio0.3333",
            "p3_ratio1.5"
        ]
    );
    let (_, row, col, s) = &cases[3];
    assert_eq!((*row, *col), (1, 1));
    assert_eq!(s.rod[0].twists(), Some(3.0));
    assert!((s.rod[0].twist_modulus - 1.5 * s.rod[0].bend_modulus).abs() < 1e-15);
    assert_eq!(s.time.end, 1.0);
    // Everything else is the base scene's.
    assert_eq!(s.domain, quick.domain);
    assert_eq!(s.rod[0].perturbation(), quick.rod[0].perturbation());

    // One axis is one row of columns.
    let plan = Plan::new("quick", quick.clone(), vec![r("1,2")], None).unwrap();
    assert!(plan.rows.is_none());
    assert_eq!(plan.cases().len(), 2);

    // Values that would share a directory name are refused.
    let e = Plan::new(
        "quick",
        quick.clone(),
        vec![Axis::parse(Param::Perturbation, "0.00001,0.00002").unwrap()],
        None,
    )
    .err()
    .unwrap()
    .to_string();
    assert!(e.contains("both be named eps0"), "{e}");

    // A case the scene rules reject is named before anything runs.
    let mut bad = quick.clone();
    bad.rod[0].ring_mut().unwrap().radius = 4.9;
    let e = Plan::new("quick", bad, vec![p("1")], None)
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("case p1") && e.contains("radius"), "{e}");
}

#[test]
fn michell_threshold() {
    // √3 a/a3 with a3/a = 2/3 is 2.598: p = 2 stable, 3 unstable (the
    // paper's "p = 0, 1, 2 stable, p ≥ 3 unstable" for Table 2).
    assert!(!michell_unstable(2, 0.3, 0.2));
    assert!(michell_unstable(3, 0.3, 0.2));
    assert!(michell_unstable(-3, 0.3, 0.2));
    // a3/a = 3/2: threshold 1.155.
    assert!(!michell_unstable(1, 0.2, 0.3));
    assert!(michell_unstable(2, 0.2, 0.3));
}

#[test]
fn circle_deviation_of_circles_ellipses_and_figure_eights() {
    assert!(circle_deviation(&circle(100, 2.5)) < 1e-14);
    // A tilted circle is still a circle.
    let tilt = glam::DMat3::from_rotation_x(0.7) * glam::DMat3::from_rotation_z(0.3);
    let tilted: Vec<DVec3> = circle(100, 2.5).iter().map(|p| tilt * *p).collect();
    assert!(circle_deviation(&tilted) < 1e-13);
    // Ellipse with semi-axes 1 ± e: the mean radius is ≈ 1, the deviation ≈ e.
    let e = 0.05;
    let ellipse: Vec<DVec3> = (0..400)
        .map(|i| {
            let t = TAU * i as f64 / 400.0;
            DVec3::new((1.0 + e) * t.cos(), (1.0 - e) * t.sin(), 0.0)
        })
        .collect();
    let d = circle_deviation(&ellipse);
    assert!((d - e).abs() < 2e-3, "{d}");
    // A planar figure-eight encloses no net area.
    let eight: Vec<DVec3> = (0..200)
        .map(|i| {
            let t = TAU * i as f64 / 200.0;
            DVec3::new(t.sin(), (2.0 * t).sin() / 2.0, 0.0)
        })
        .collect();
    assert_eq!(circle_deviation(&eight), f64::INFINITY);
    // Out of plane: a ring with a bump of 0.3 r is 0.3 away.
    let mut bump = circle(100, 1.0);
    bump[10].z += 0.3;
    let d = circle_deviation(&bump);
    assert!((d - 0.3).abs() < 0.01, "{d}");
}

/// A closed curve of two long strands at distance `gap` joined by two
/// half-circle ends (a flattened ring, like a plectoneme's core).
fn two_strands(n_side: usize, length: f64, gap: f64) -> Vec<DVec3> {
    let mut v = Vec::new();
    let r = gap / 2.0;
    let n_end = 12;
    for i in 0..n_side {
        v.push(DVec3::new(length * i as f64 / n_side as f64, -r, 0.0));
    }
    for i in 0..n_end {
        let t = -TAU / 4.0 + TAU / 2.0 * i as f64 / n_end as f64;
        v.push(DVec3::new(length + r * t.cos(), r * t.sin(), 0.0));
    }
    for i in 0..n_side {
        v.push(DVec3::new(
            length * (1.0 - i as f64 / n_side as f64),
            r,
            0.0,
        ));
    }
    for i in 0..n_end {
        let t = TAU / 4.0 + TAU / 2.0 * i as f64 / n_end as f64;
        v.push(DVec3::new(r * t.cos(), r * t.sin(), 0.0));
    }
    v
}

#[test]
fn contact_regions_count_connected_touches() {
    // A circle touches nothing.
    assert_eq!(contact_regions(&circle(100, 2.5), 8, 0.3, None), 0);
    // Two strands along each other are one region, however long.
    let s = two_strands(60, 6.0, 0.1);
    assert_eq!(contact_regions(&s, 8, 0.3, None), 1);
    // Apart by more than the contact distance: none.
    let far = two_strands(60, 6.0, 1.0);
    assert_eq!(contact_regions(&far, 8, 0.3, None), 0);
    // Pinch the far strands together at two separate places: two regions.
    let mut pinched = far.clone();
    let n_side = 60;
    let n_end = 12;
    for k in [15usize, 45] {
        // Point k of the lower strand and its partner on the upper strand.
        let partner = n_side + n_end + (n_side - k);
        for d in 0..3 {
            pinched[k + d].y = -0.04;
            pinched[partner - d].y = 0.04;
        }
    }
    assert_eq!(contact_regions(&pinched, 8, 0.3, None), 2);
    // Neighbours along the rod (within `skip` points, 4 contact distances
    // of arc as the sweep uses) are never contacts, however dense.
    let dense = circle(2000, 1.0);
    let skip = (4.0 * 0.3 / (TAU / 2000.0)).ceil() as usize;
    assert_eq!(contact_regions(&dense, skip, 0.3, None), 0);
    assert!(
        contact_regions(&dense, skip / 8, 0.3, None) > 0,
        "a too small skip sees the neighbours"
    );
}

#[test]
fn classify_circle_growing_and_buckled() {
    let ring = circle(100, 2.5);
    let c = classify(&ring, None, 8, 0.3, None);
    assert_eq!(c.state, State::Circle);
    assert_eq!(c.contacts, 0);
    assert!(c.writhe.abs() < 1e-12, "{}", c.writhe);

    // A ring wound by a small helix (3 turns of radius 0.05 r about the
    // circle: a chiral coil, Wr ≈ 3(1 − cos atan 0.15) ≈ 0.03) whose Wr has
    // grown from much smaller: an instability on its way.
    let wavy: Vec<DVec3> = (0..200)
        .map(|i| {
            let t = TAU * i as f64 / 200.0;
            let rho = 2.5 + 0.125 * (3.0 * t).cos();
            DVec3::new(rho * t.cos(), rho * t.sin(), 0.125 * (3.0 * t).sin())
        })
        .collect();
    let w = classify(&wavy, None, 16, 0.3, None);
    assert!(w.deviation < CIRCLE_TOLERANCE, "{}", w.deviation);
    let wr = w.writhe.abs();
    assert!(wr > 1e-4, "test curve must have some writhe: {wr}");
    assert_eq!(
        classify(&wavy, Some(wr / 10.0), 16, 0.3, None).state,
        State::Growing
    );
    assert_eq!(classify(&wavy, Some(wr / 10.0), 16, 0.3, None).contacts, 0);
    // Without a mid-run Wr, growth is not claimed.
    assert_eq!(w.state, State::Circle);
    // The same shape with Wr not growing is a (perturbed) circle.
    assert_eq!(
        classify(&wavy, Some(wr), 16, 0.3, None).state,
        State::Circle
    );

    // Two strands (a flattened, coiled ring) have buckled, one contact.
    let b = classify(&two_strands(60, 6.0, 0.1), None, 8, 0.3, None);
    assert_eq!(b.state, State::Buckled);
    assert_eq!(b.contacts, 1);
    assert!(b.min_distance < 0.11, "{}", b.min_distance);
}

/// `--set KEY=LIST` sweeps any numeric key by its path: here a motor's
/// rate. Each case's run.json records its value, the cases are named by the
/// key's last part, and a motor-driven rod is classified as twirling or
/// whirling. Wrong paths are refused naming the keys that exist.
#[test]
fn set_sweeps_any_numeric_key_by_its_path() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("spin");
    let o = common::ibrod()
        .args([
            "sweep",
            "whirl",
            "--set",
            "rod.0.clamp.0.spin=0.5,2",
            "--set",
            "fluid.viscosity=1,2",
            "--end",
            "0.01",
            "--backend",
            "cpu",
            "--out",
        ])
        .arg(&out)
        .env("WGPU_BACKEND", "none")
        .output()
        .unwrap();
    let text = common::succeeded(&o);
    assert!(text.contains("twirling"), "{text}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("sweep.json")).unwrap()).unwrap();
    let names: Vec<&str> = json["cases"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["name"].as_str().unwrap())
        .collect();
    assert_eq!(
        names,
        [
            "spin0.5_viscosity1",
            "spin0.5_viscosity2",
            "spin2_viscosity1",
            "spin2_viscosity2"
        ]
    );
    let info: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("spin2_viscosity1").join("run.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(info["scene"]["rod"][0]["clamp"][0]["spin"], 2.0);
    assert_eq!(info["scene"]["fluid"]["viscosity"], 1.0);
    for (set, want) in [
        (
            "rod.0.clamp.0.spinn=1",
            "has no key 'spinn'; its keys are at, rotational_stiffness, spin, stiffness",
        ),
        ("rod.3.length=1", "has 1 entries, no index 3"),
        ("fluid.viscosity", "write KEY=LIST"),
        ("rod.0.points=1.5", "--set rod.0.points=1.5"),
        ("rod.0.shape=1", "not a number"),
    ] {
        let o = common::ibrod()
            .args([
                "sweep",
                "whirl",
                "--set",
                set,
                "--end",
                "0.01",
                "--backend",
                "cpu",
                "--out",
            ])
            .arg(dir.path().join("bad"))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{set} was accepted");
        assert!(err.contains(want), "--set {set}: {err}");
    }
}

/// The states of rods that are not rings, by the README's criteria.
#[test]
fn driven_and_open_rods_are_classified_by_their_own_states() {
    use ibrod::studies::sweep::{State, WHIRL_OFFSET, classify_scene};
    let load = |k: &str| ibrod::scene::Scene::load(k).unwrap().1;
    let whirl = load("whirl");
    let x = whirl.build_rod(0).rod.x;
    assert_eq!(classify_scene(&whirl, &x, None).state, State::Twirling);
    // Bend the free half off the motor axis (z) by 2 × the threshold.
    let bent: Vec<_> = x
        .iter()
        .enumerate()
        .map(|(k, p)| *p + glam::DVec3::X * (2.0 * WHIRL_OFFSET * 4.0 * (k as f64 / 32.0).powi(2)))
        .collect();
    let c = classify_scene(&whirl, &bent, None);
    assert_eq!(c.state, State::Whirling);
    assert!(
        (c.deviation - 2.0 * WHIRL_OFFSET).abs() < 1e-12,
        "{}",
        c.deviation
    );
    let settle = load("sediment-broadside");
    let x = settle.build_rod(0).rod.x;
    assert_eq!(classify_scene(&settle, &x, None).state, State::Settling);
    let open = load("twist-release");
    let x = open.build_rod(0).rod.x;
    assert_eq!(classify_scene(&open, &x, None).state, State::Straight);
    let arc: Vec<_> = (0..33)
        .map(|k| {
            let a = k as f64 / 32.0 * 4.0;
            glam::DVec3::new(a.cos(), a.sin(), 0.0)
        })
        .collect();
    assert_eq!(classify_scene(&open, &arc, None).state, State::Bent);
}
