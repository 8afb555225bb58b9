//! Scene validation: every class of bad value is rejected before any work,
//! with a message that names the key, the value and the allowed range.

use ibrod::scene::{BUILTIN, Scene};

fn quick() -> String {
    BUILTIN
        .iter()
        .find(|(k, _)| *k == "quick")
        .unwrap()
        .1
        .to_string()
}

/// Replace the first line starting with `key =` by `key = value`.
fn with(text: &str, key: &str, value: &str) -> String {
    let mut done = false;
    let out: Vec<String> = text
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
    assert!(done, "test setup: key {key} not in scene");
    out.join("\n")
}

fn error_of(text: &str) -> String {
    match Scene::from_toml(text, "test.toml") {
        Ok(_) => panic!("scene was accepted:\n{text}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn quick_scene_parses_with_expected_values() {
    let s = Scene::from_toml(&quick(), "quick").unwrap();
    assert_eq!(s.domain.cells, 32);
    assert_eq!(s.rod[0].points, 100);
    let r = s.resolved();
    assert_eq!(r.rod[0].center, Some([5.0, 5.0, 5.0]));
    assert_eq!(r.rod[0].delta_width, Some(10.0 / 32.0));
}

#[test]
fn bad_values_name_their_key_and_range() {
    let q = quick();
    let cases = [
        (with(&q, "cells", "48"), "domain.cells = 48", "power of two"),
        (with(&q, "cells", "2048"), "domain.cells = 2048", "8..=1024"),
        (with(&q, "cells", "4"), "domain.cells = 4", "8..=1024"),
        (with(&q, "length", "-1.0"), "domain.length = -1", "> 0"),
        (with(&q, "viscosity", "0.0"), "fluid.viscosity = 0", "> 0"),
        (with(&q, "density", "nan"), "fluid.density = NaN", "finite"),
        (with(&q, "dt", "0.0"), "time.dt = 0", "> 0"),
        (
            with(&q, "end", "0.001"),
            "time.end = 0.001",
            "at least time.dt",
        ),
        (with(&q, "points", "4"), "rod[0].points = 4", "at least 8"),
        (
            with(&q, "bend_modulus", "-0.3"),
            "rod[0].bend_modulus = -0.3",
            "> 0",
        ),
        (
            with(&q, "twist_modulus", "0"),
            "rod[0].twist_modulus = 0",
            "> 0",
        ),
        (
            with(&q, "shear_modulus", "-5"),
            "rod[0].shear_modulus = -5",
            "> 0",
        ),
        (
            with(&q, "stretch_modulus", "0"),
            "rod[0].stretch_modulus = 0",
            "> 0",
        ),
        (
            with(&q, "radius", "4.8"),
            "rod[0].radius = 4.8",
            "does not fit",
        ),
        (
            with(&q, "diagnostics_every", "0"),
            "output.diagnostics_every = 0",
            "at least 1",
        ),
    ];
    for (text, key, range) in cases {
        let e = error_of(&text);
        assert!(e.contains(key), "error does not name '{key}':\n{e}");
        assert!(
            e.contains(range),
            "error for '{key}' does not give the range '{range}':\n{e}"
        );
    }
}

#[test]
fn delta_width_must_be_integer_or_half_multiple_of_h() {
    let q = quick(); // h = 0.3125
    let add = |c: &str| {
        q.replace(
            "stretch_modulus = 54.0",
            &format!("stretch_modulus = 54.0\ndelta_width = {c}"),
        )
    };
    for ok in ["0.3125", "0.625", "0.15625"] {
        Scene::from_toml(&add(ok), "t").unwrap_or_else(|e| panic!("c = {ok} rejected: {e}"));
    }
    let e = error_of(&add("0.4"));
    assert!(
        e.contains("rod[0].delta_width = 0.4") && e.contains("positive integer or 1/2"),
        "{e}"
    );
    let e = error_of(&add("-0.3125"));
    assert!(e.contains("rod[0].delta_width = -0.3125"), "{e}");
}

#[test]
fn unknown_keys_and_wrong_types_are_rejected_with_the_key() {
    let q = quick();
    let e = error_of(&q.replace("viscosity = 0.01", "viscosity = 0.01\nviscosty = 0.02"));
    assert!(e.contains("viscosty"), "{e}");
    let e = error_of(&with(&q, "twists", "2.5"));
    assert!(e.contains("twists"), "{e}");
    let e = error_of(&with(&q, "shape", "\"square\""));
    assert!(e.contains("shape") || e.contains("square"), "{e}");
    let e = error_of("name = \"x\"\n");
    assert!(e.contains("domain"), "missing section must be named: {e}");
}

#[test]
fn impossible_equilibrium_is_rejected() {
    // (19): |sin β| = a3 p / (b r0² + a3 - a) must stay below 1.
    let q = with(&with(&quick(), "stretch_modulus", "0.01"), "twists", "40");
    let e = error_of(&q);
    assert!(
        e.contains("rod[0].twists = 40") && e.contains("(19)"),
        "{e}"
    );
}

#[test]
fn all_problems_are_reported_at_once() {
    let q = with(&with(&quick(), "cells", "30"), "points", "3");
    let e = error_of(&q);
    assert!(
        e.contains("domain.cells") && e.contains("rod[0].points"),
        "{e}"
    );
}

#[test]
fn two_rods_are_refused_clearly() {
    let q = quick();
    let start = q.find("[[rod]]").unwrap();
    let end = q.find("[output]").unwrap();
    let two = format!("{}{}{}", &q[..end], &q[start..end], &q[end..]);
    let e = error_of(&two);
    assert!(e.contains("2 rods"), "{e}");
}
