//! Scene files with open rods, helices, rod files and several rods: every
//! new key's bad values are refused naming the key, the rod and the
//! allowed range; good files build the rods they describe.

use ibrod::scene::{Scene, Shape};
use std::io::Write;

use crate::common::{SCENE_HEAD as HEAD, SCENE_MATERIAL as MATERIAL};

fn straight(extra: &str) -> String {
    format!(
        "{HEAD}[[rod]]\nname = \"filament\"\nshape = \"straight\"\npoints = 40\nlength = 4.0\n{MATERIAL}{extra}"
    )
}

fn helix(extra: &str) -> String {
    format!(
        "{HEAD}[[rod]]\nname = \"flagellum\"\nshape = \"helix\"\npoints = 70\nradius = 0.5\npitch = 1.5\nturns = 3.0\n{MATERIAL}{extra}"
    )
}

/// In the (last) rod table, replace the line starting with `key =` (or
/// append it).
fn set(text: &str, key: &str, value: &str) -> String {
    let at = text.rfind("[[rod]]").expect("a rod table");
    let (head, rod) = text.split_at(at);
    let mut done = false;
    let mut out: Vec<String> = rod
        .lines()
        .map(|l| {
            if !done && l.trim_start().starts_with(&format!("{key} =")) {
                done = true;
                format!("{key} = {value}")
            } else {
                l.to_string()
            }
        })
        .collect();
    if !done {
        out.push(format!("{key} = {value}"));
    }
    format!("{head}{}\n", out.join("\n"))
}

fn error_of(text: &str) -> String {
    match Scene::from_toml(text, "test.toml") {
        Ok(_) => panic!("scene was accepted:\n{text}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn good_open_shapes_build_what_they_say() {
    let s = Scene::from_toml(
        &straight("twists = 1.25\ndirection = [0.0, 1.0, 0.0]\n"),
        "t",
    )
    .unwrap();
    let r = s.build_rod(0);
    assert_eq!(r.name, "filament");
    assert!(!r.rod.closed);
    assert_eq!(r.rod.points(), 40);
    assert!((r.rod.ds - 4.0 / 39.0).abs() < 1e-15);
    assert!((r.rod.length() - 4.0).abs() < 1e-12);
    let centroid: glam::DVec3 = r.rod.x.iter().sum::<glam::DVec3>() / 40.0;
    assert!((centroid - glam::DVec3::splat(5.0)).length() < 1e-12);
    assert!((r.rod.x[39] - r.rod.x[0]).normalize().dot(glam::DVec3::Y) > 1.0 - 1e-12);
    let s = Scene::from_toml(&helix("intrinsic_twist = 0.5\n"), "t").unwrap();
    let r = s.build_rod(0);
    // Given strains replace the helix's own.
    assert_eq!(r.rod.intrinsic, glam::DVec3::new(0.0, 0.0, 0.5));
    assert_eq!(s.rod[0].shape, Shape::Helix);
    // Default names and δ widths are recorded by resolved().
    let two = format!(
        "{}\n[[rod]]\nshape = \"straight\"\npoints = 10\nlength = 2.0\ncenter = [5.0, 5.0, 8.0]\n{MATERIAL}",
        helix("")
    );
    let s = Scene::from_toml(&two, "t").unwrap().resolved();
    assert_eq!(s.rod[1].name.as_deref(), Some("rod1"));
}

#[test]
fn bad_values_of_new_keys_name_the_key_the_rod_and_the_range() {
    let cases: Vec<(String, &str, &str)> = vec![
        (
            set(&helix(""), "pitch", "0.0"),
            "rod[0].pitch = 0",
            "other than 0",
        ),
        (set(&helix(""), "turns", "-1.0"), "rod[0].turns = -1", "> 0"),
        (set(&helix(""), "turns", "0.0"), "rod[0].turns = 0", "> 0"),
        (
            set(&helix(""), "radius", "nan"),
            "rod[0].radius = NaN",
            "> 0",
        ),
        (
            set(&helix(""), "axis", "[0.0, 0.0, 0.0]"),
            "rod[0].axis = [0, 0, 0]",
            "not all 0",
        ),
        (
            set(&helix(""), "points", "10"),
            "rod[0].points = 10",
            "points ≥ 14",
        ),
        (
            set(&straight(""), "length", "-2.0"),
            "rod[0].length = -2",
            "> 0",
        ),
        (
            set(&straight(""), "length", "0.0"),
            "rod[0].length = 0",
            "> 0",
        ),
        (
            set(&straight(""), "points", "1"),
            "rod[0].points = 1",
            "at least 2",
        ),
        (
            set(&straight(""), "direction", "[0.0, 0.0, 0.0]"),
            "rod[0].direction",
            "not all 0",
        ),
        (
            set(&straight(""), "twists", "25.0"),
            "rod[0].twists = 25",
            "need |twists| < (points − 1)/2 = 19.5",
        ),
        (
            set(&straight(""), "twists", "nan"),
            "rod[0].twists = NaN",
            "finite",
        ),
        (
            set(&straight(""), "intrinsic_curvature", "[0.0, 50.0]"),
            "intrinsic strains",
            "use points ≥",
        ),
        (
            set(&straight(""), "intrinsic_twist", "inf"),
            "rod[0].intrinsic_twist = inf",
            "finite",
        ),
        (
            set(&straight(""), "intrinsic_curvature", "[1.0]"),
            "rod[0].intrinsic_curvature",
            "exactly 2",
        ),
        (
            set(&straight(""), "length", "9.5"),
            "rod[0].length = 9.5",
            "does not fit",
        ),
        (set(&straight(""), "name", "\"a/b\""), "rod[0].name", "A-Z"),
        (
            set(&straight(""), "pitch", "1.0"),
            "rod[0].pitch: not a key of shape = \"straight\"",
            "its keys are",
        ),
        (
            set(&straight(""), "radius", "1.0"),
            "rod[0].radius: not a key",
            "length",
        ),
        (
            set(&straight(""), "shape", "\"spiral\""),
            "rod[0].shape",
            "\"helix\"",
        ),
    ];
    for (text, key, range) in cases {
        let e = error_of(&text);
        assert!(e.contains(key), "error does not name '{key}':\n{e}");
        assert!(e.contains(range), "error for '{key}' lacks '{range}':\n{e}");
        assert!(
            e.contains("rod \"filament\": ")
                || e.contains("rod \"flagellum\": ")
                || key.ends_with(".name"),
            "the rod's name is missing:\n{e}"
        );
    }
}

#[test]
fn several_rods_duplicate_names_and_overlaps_are_refused_naming_both() {
    let a = straight("center = [5.0, 5.0, 5.0]\n");
    let body = a.split("[[rod]]").nth(1).unwrap();
    let dup = format!(
        "{a}[[rod]]{}",
        body.replace("center = [5.0, 5.0, 5.0]", "center = [5.0, 5.0, 8.0]")
    );
    let e = error_of(&dup);
    assert!(
        e.contains("rod[1].name = \"filament\": rod[0] has the same name"),
        "{e}"
    );
    let close = format!(
        "{a}[[rod]]{}",
        body.replace("\"filament\"", "\"other\"")
            .replace("center = [5.0, 5.0, 5.0]", "center = [5.0, 5.0, 5.1]")
    );
    let e = error_of(&close);
    assert!(
        e.contains("\"filament\" (rod[0]) and \"other\" (rod[1])"),
        "{e}"
    );
    assert!(
        e.contains("closer than the larger δ width c = 0.3125"),
        "{e}"
    );
    // Far enough apart: accepted, and each rod keeps its own δ width.
    let apart = format!(
        "{a}[[rod]]{}delta_width = 0.625\n",
        body.replace("\"filament\"", "\"other\"")
            .replace("center = [5.0, 5.0, 5.0]", "center = [5.0, 5.0, 7.0]")
    );
    let s = Scene::from_toml(&apart, "t").unwrap();
    let rods = s.build_rods();
    assert_eq!((rods[0].delta_width, rods[1].delta_width), (0.3125, 0.625));
}

#[test]
fn a_twisted_ring_refuses_open_rod_keys_and_keeps_its_record() {
    let quick = ibrod::scene::BUILTIN
        .iter()
        .find(|(k, _)| *k == "quick")
        .unwrap()
        .1;
    let e = error_of(&quick.replace(
        "perturbation = 0.1",
        "perturbation = 0.1\nintrinsic_twist = 1.0",
    ));
    assert!(
        e.contains("rod[0].intrinsic_twist: not a key of shape = \"twisted-ring\""),
        "{e}"
    );
    // The record of a ring is what it was before open rods: twists stays an integer.
    let s = Scene::from_toml(quick, "q").unwrap();
    let json = serde_json::to_string(&s.rod[0]).unwrap();
    assert!(json.starts_with("{\"shape\":\"twisted-ring\",\"radius\":2.5,\"points\":100,\"twists\":5,\"perturbation\":0.1,"), "{json}");
}

fn write_file(dir: &std::path::Path, name: &str, text: &str) {
    let mut f = std::fs::File::create(dir.join(name)).unwrap();
    f.write_all(text.as_bytes()).unwrap();
}

#[test]
fn file_rods_read_points_and_triads_relative_to_the_scene() {
    let dir = tempfile::tempdir().unwrap();
    let pts: String = (0..20)
        .map(|k| {
            format!(
                "{},{},5.0\n",
                3.0 + 0.2 * k as f64,
                5.0 + 0.1 * (k as f64).sin()
            )
        })
        .collect();
    write_file(dir.path(), "rod.csv", &format!("x,y,z\n{pts}"));
    let scene = format!("{HEAD}[[rod]]\nshape = \"file\"\npath = \"rod.csv\"\n{MATERIAL}");
    write_file(dir.path(), "scene.toml", &scene);
    let (_, s) = Scene::load(dir.path().join("scene.toml").to_str().unwrap()).unwrap();
    assert_eq!(s.rod[0].points, 20);
    let r = s.build_rod(0).rod;
    assert!(!r.closed);
    assert!((r.ds * 19.0 - s.rod[0].file().unwrap().contour_length.unwrap()).abs() < 1e-12);
    // A snapshot written by a run reads back with its triads, bit for bit.
    let snap = dir.path().join("snap.csv");
    ibrod::output::rod::write_rod_csv(&snap, &r).unwrap();
    let scene2 = scene.replace("rod.csv", "snap.csv");
    write_file(dir.path(), "scene2.toml", &scene2);
    let (_, s2) = Scene::load(dir.path().join("scene2.toml").to_str().unwrap()).unwrap();
    let r2 = s2.build_rod(0).rod;
    assert_eq!(
        (r2.x.clone(), r2.triad.clone()),
        (r.x.clone(), r.triad.clone())
    );

    // Problems with the file name the key, the file and the line.
    let bad = |text: &str| {
        write_file(dir.path(), "bad.csv", text);
        let sc = scene.replace("rod.csv", "bad.csv");
        write_file(dir.path(), "bad.toml", &sc);
        Scene::load(dir.path().join("bad.toml").to_str().unwrap())
            .unwrap_err()
            .to_string()
    };
    let e = bad("x,y\n1,2\n");
    assert!(
        e.contains("rod[0].path = \"bad.csv\"") && e.contains("line 1: header"),
        "{e}"
    );
    let e = bad("x,y,z\n1,2,3\n1,2,nan\n");
    assert!(e.contains("line 3") && e.contains("finite"), "{e}");
    let e = bad("x,y,z\n1,2,3\n");
    assert!(
        e.contains("has 1 points") && e.contains("at least 2"),
        "{e}"
    );
    let e = bad("x,y,z\n1,2,3\n1,2,3\n4,5,6\n");
    assert!(
        e.contains("line 3") && e.contains("consecutive points must differ"),
        "{e}"
    );
    let e = bad("x,y,z\n1,2,3\n1,two,3\n");
    assert!(e.contains("line 3") && e.contains("not 3 numbers"), "{e}");
    let twelve = ibrod::output::rod::ROD_HEADER;
    let e = bad(&format!(
        "{twelve}\n0,0,0,1,0,0,0,1,0,0,0,2\n1,0,0,1,0,0,0,1,0,0,0,1\n"
    ));
    assert!(e.contains("line 2") && e.contains("orthonormal"), "{e}");
    let missing = scene.replace("rod.csv", "nowhere.csv");
    write_file(dir.path(), "missing.toml", &missing);
    let e = Scene::load(dir.path().join("missing.toml").to_str().unwrap())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("rod[0].path = \"nowhere.csv\"") && e.contains("cannot read"),
        "{e}"
    );
    // A closed file rod needs 8 points.
    let closed = scene.replace("path = \"rod.csv\"", "path = \"small.csv\"\nclosed = true");
    write_file(
        dir.path(),
        "small.csv",
        "x,y,z\n0,0,0\n1,0,0\n1,1,0\n0,1,0\n",
    );
    write_file(dir.path(), "closed.toml", &closed);
    let e = Scene::load(dir.path().join("closed.toml").to_str().unwrap())
        .unwrap_err()
        .to_string();
    assert!(e.contains("a closed rod needs at least 8"), "{e}");
}
