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
fn two_rods_on_top_of_each_other_are_refused_naming_both() {
    let q = quick();
    let start = q.find("[[rod]]").unwrap();
    let end = q.find("[output]").unwrap();
    let two = format!("{}{}{}", &q[..end], &q[start..end], &q[end..]);
    let e = error_of(&two);
    assert!(
        e.contains("\"rod0\" (rod[0])") && e.contains("\"rod1\" (rod[1])"),
        "{e}"
    );
    assert!(e.contains("closer than the larger δ width"), "{e}");
}

// ---- Robustness (issue 12): every problem at once, named keys, safe echo. ----

use ibrod::fluid::Precision;
use ibrod::scene::{MAX_SCENE_BYTES, MAX_STEPS, check_step_count};

fn bytes_error(bytes: &[u8]) -> String {
    match Scene::from_bytes(bytes, "test.toml") {
        Ok(_) => panic!("bytes were accepted"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn type_errors_unknown_keys_and_values_are_all_reported_together() {
    let q = quick().replace("viscosity = 0.01", "viscosity = 0.01\nviscosty = 0.02");
    let q = with(&q, "twists", "2.5");
    let q = with(&q, "shape", "\"square\"");
    let q = with(&q, "cells", "48");
    let q = with(&q, "dt", "\"fast\"");
    let q = q.replace("points = 100", "points = 100\ncenter = [5, 5, 5, 5]");
    let e = error_of(&q);
    for want in [
        "fluid.viscosty: unknown key",
        "did you mean `viscosity`",
        "rod[0].twists = 2.5",
        "rod[0].shape = \"square\"",
        "time.dt = \"fast\": must be a number, not a string",
        "rod[0].center = [5, 5, 5, 5]",
        "domain.cells = 48: must be a power of two",
    ] {
        assert!(e.contains(want), "'{want}' missing from:\n{e}");
    }
    // A key that could not be read does not also fail a value check that
    // uses a placeholder for it (time.end ≥ time.dt, the step bound).
    assert!(!e.contains("time.end"), "{e}");
}

#[test]
fn several_syntax_errors_are_reported_with_their_lines() {
    let q = with(&with(&quick(), "length", "10.0.0"), "viscosity", "= 0.01");
    let e = error_of(&q);
    let lines: Vec<usize> = q
        .lines()
        .enumerate()
        .filter(|(_, l)| l.contains("10.0.0") || l.contains("= = 0.01"))
        .map(|(i, _)| i + 1)
        .collect();
    assert_eq!(lines.len(), 2);
    for l in lines {
        assert!(e.contains(&format!("line {l}")), "line {l} not named:\n{e}");
    }
}

#[test]
fn missing_keys_and_misused_tables_are_named() {
    let q = quick().replace("viscosity = 0.01\n", "");
    let e = error_of(&q);
    assert!(e.contains("fluid.viscosity is missing"), "{e}");
    let e = error_of(&quick().replace("[[rod]]", "[rod]"));
    assert!(e.contains("[[rod]]") && e.contains("not [rod]"), "{e}");
    let e = error_of(&quick().replace("[domain]\n", "domain = 3\n[d]\n"));
    assert!(e.contains("domain = 3: must be a table"), "{e}");
}

#[test]
fn a_huge_bend_modulus_is_blamed_on_bend_modulus() {
    let e = error_of(&with(&quick(), "bend_modulus", "1e300"));
    assert!(e.contains("rod[0].bend_modulus = 1e300"), "{e}");
    // b r0² + a3 = 54·2.5² + 0.2 = 337.7: the bound the user can act on.
    assert!(e.contains("must be below 337.7"), "{e}");
    assert!(!e.contains("0.0000"), "{e}");
}

#[test]
fn too_much_twist_for_the_moduli_names_the_largest_allowed() {
    // denom = 54·6.25 + 0.2 − 0.3 = 337.4; |p| < 337.4/0.2 = 1687.
    let q = with(&with(&quick(), "twists", "1700"), "points", "4000");
    let e = error_of(&q);
    assert!(
        e.contains("rod[0].twists = 1700") && e.contains("at most 1686"),
        "{e}"
    );
}

#[test]
fn arrays_of_the_wrong_length_are_refused() {
    let add = |line: &str| {
        quick().replace(
            "stretch_modulus = 54.0",
            &format!("stretch_modulus = 54.0\n{line}"),
        )
    };
    let e = error_of(&add("center = [5, 5, 5, 5]"));
    assert!(
        e.contains("rod[0].center") && e.contains("exactly 3") && e.contains("it has 4"),
        "{e}"
    );
    let e = error_of(&add("center = [5, 5]"));
    assert!(e.contains("it has 2"), "{e}");
    let e = error_of(&add("center = [5, \"x\", 5]"));
    assert!(e.contains("rod[0].center") && e.contains("number"), "{e}");
    let e = error_of(&quick().replace("rod_every = 100", "rod_every = 100\nframe_size = [320]"));
    assert!(
        e.contains("output.frame_size") && e.contains("exactly 2"),
        "{e}"
    );
    let ok = add("center = [5, 5, 4.5]");
    let s = Scene::from_toml(&ok, "t").unwrap();
    assert_eq!(s.rod[0].center, Some([5.0, 5.0, 4.5]));
}

/// Lk of the initial ring built from a scene (skipping validation).
fn initial_link(twists: i32, points: usize, perturbation: f64) -> f64 {
    let mut s = Scene::from_toml(&quick(), "q").unwrap();
    s.rod[0].ring_mut().unwrap().twists = f64::from(twists);
    s.rod[0].points = points;
    s.rod[0].ring_mut().unwrap().perturbation = perturbation;
    ibrod::rod::topology::link(&s.build_rod(0).rod)
}

#[test]
fn twist_aliasing_is_refused_naming_both_keys() {
    // Why the bound: at twists ≥ points/2 the built ring's Lk is wrong.
    let aliased = initial_link(50, 100, 0.0);
    assert!((aliased - 50.0).abs() > 0.5, "Lk = {aliased}");
    let e = error_of(&with(&quick(), "twists", "50"));
    assert!(
        e.contains("rod[0].twists = 50")
            && e.contains("rod[0].points = 100")
            && e.contains("points/2 = 50")
            && e.contains("|twists| ≤ 49"),
        "{e}"
    );
    let e = error_of(&with(&quick(), "perturbation", "1000"));
    assert!(
        e.contains("rod[0].perturbation = 1000")
            && e.contains("rod[0].points = 100")
            && e.contains("points ≥ 2011"),
        "{e}"
    );
    // Just inside the bound the scene is accepted and Lk is right.
    let q = with(&with(&quick(), "twists", "49"), "perturbation", "0.5");
    Scene::from_toml(&q, "t").unwrap();
    let lk = initial_link(49, 100, 0.5);
    // Measured |Lk − 49| = 7e-15 (planar ring: Wr = 0, Tw = p); at twists = 50 Lk is −2.
    assert!((lk - 49.0).abs() < 1e-6, "Lk = {lk}");
}

#[test]
fn echoed_input_is_capped_escaped_and_short() {
    // A 512 KiB unknown key: named, but cut after 80 characters.
    let key = "k".repeat(512 * 1024);
    let e = error_of(&quick().replace("[fluid]", &format!("[fluid]\n{key} = 1")));
    assert!(e.len() < 2000, "{} bytes of message", e.len());
    assert!(
        e.contains("unknown key") && e.contains("…"),
        "{}",
        &e[..500]
    );
    // A syntax error on a long line shows a window of it.
    let e = error_of(&quick().replace("[fluid]", &format!("[fluid]\nx = {key}")));
    assert!(e.len() < 2000, "{} bytes of message", e.len());
    // Huge and tiny numbers in short form, never 300 digits.
    let e = error_of(&with(&quick(), "density", "-1e300"));
    assert!(e.contains("fluid.density = -1e300"), "{e}");
    assert!(!e.contains("0000000000"), "{e}");
    // A NUL byte is escaped, never printed raw.
    let e = error_of(&with(&quick(), "name", "\"a\0b\""));
    assert!(!e.contains('\0') && e.contains("\\0"), "{e}");
}

#[test]
fn a_ten_megabyte_line_is_refused_by_size_without_echo() {
    let big = format!("{}\nname2 = \"{}\"\n", quick(), "x".repeat(10 << 20));
    let e = error_of(&big);
    assert!(
        e.contains("1 MiB") && e.len() < 1000,
        "{}",
        &e[..e.len().min(1000)]
    );
}

#[test]
fn non_utf8_input_names_the_byte_offset() {
    let mut b = quick().into_bytes();
    let at = b.iter().position(|&c| c == b'[').unwrap() + 3;
    b.insert(at, 0xFF);
    let e = bytes_error(&b);
    assert!(
        e.contains(&format!("byte offset {at}")) && e.contains("0xFF") && e.contains("UTF-8"),
        "{e}"
    );
}

#[test]
fn scene_files_are_read_with_a_size_cap() {
    let t = std::time::Instant::now();
    let e = Scene::load("/dev/zero").unwrap_err().to_string();
    assert!(e.contains("1 MiB"), "{e}");
    // Measured 0.8 ms: a bounded read, not a read to exhaustion.
    assert!(t.elapsed().as_secs_f64() < 5.0, "{:?}", t.elapsed());
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("big.toml");
    let mut text = quick();
    text.push_str(&format!("# {}\n", "c".repeat(MAX_SCENE_BYTES)));
    std::fs::write(&path, text).unwrap();
    let e = Scene::load(path.to_str().unwrap()).unwrap_err().to_string();
    assert!(e.contains("1 MiB") && e.contains("big.toml"), "{e}");
    let ok = dir.path().join("ok.toml");
    std::fs::write(&ok, quick()).unwrap();
    assert_eq!(Scene::load(ok.to_str().unwrap()).unwrap().0, "ok");
}

#[test]
fn step_counts_above_the_bound_are_refused() {
    let e = error_of(&with(&quick(), "dt", "1e-30"));
    assert!(
        e.contains("time.dt = 1e-30")
            && e.contains("time.end = 100")
            && e.contains(&MAX_STEPS.to_string()),
        "{e}"
    );
    // 100 s / 1e-7 s = 1e9 steps: exactly at the bound, accepted.
    let s = Scene::from_toml(&with(&quick(), "dt", "1e-7"), "t").unwrap();
    assert!(s.steps() <= MAX_STEPS, "{}", s.steps());
    let e = check_step_count(u64::MAX, "--end 1e30 with time.dt = 0.01")
        .unwrap_err()
        .to_string();
    assert!(e.contains("--end 1e30") && e.contains("bound"), "{e}");
    let e = check_step_count(MAX_STEPS + 1, "--steps")
        .unwrap_err()
        .to_string();
    assert!(e.contains("--steps") && e.contains("1000000001"), "{e}");
    check_step_count(MAX_STEPS, "--steps").unwrap();
}

#[test]
fn values_outside_the_backend_precision_are_refused() {
    for (key, value, named) in [
        ("dt", "1e-300", "time.dt = 1e-300"),
        ("density", "1e300", "fluid.density = 1e300"),
        ("density", "1e-300", "fluid.density = 1e-300"),
        // Small, not large: a modulus of 1e40 is refused in f64 too, as a
        // unit mistake 10⁶ past what an explicit step holds (issue 23).
        ("shear_modulus", "1e-40", "rod[0].shear_modulus = 1e-40"),
    ] {
        let mut text = with(&quick(), key, value);
        if key == "dt" {
            // Few enough steps for the step bound: 1e-296 s / 1e-300 s.
            text = with(&text, "end", "1e-296");
        }
        // f64 holds these (or another check refuses them); f32 must not.
        let e = match Scene::from_toml(&text, "t") {
            Ok(s) => {
                s.validate_for_precision(Precision::F64).unwrap();
                s.validate_for_precision(Precision::F32)
                    .unwrap_err()
                    .to_string()
            }
            Err(e) => panic!("{key} = {value} refused in f64:\n{e}"),
        };
        assert!(
            e.contains(named) && e.contains("f32") && e.contains("3.4e32"),
            "{e}"
        );
    }
    // A product out of range: ρ/Δt = 1e35 with both inputs representable.
    let s = Scene::from_toml(&with(&with(&quick(), "dt", "1e-5"), "density", "1e30"), "t").unwrap();
    let e = s
        .validate_for_precision(Precision::F32)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("ρ/Δt") && e.contains("fluid.density = 1e30"),
        "{e}"
    );
    // The f64 bound itself: a subnormal Δt.
    let e = error_of(&with(&quick(), "dt", "5e-324"));
    assert!(e.contains("time.dt = 5e-324") && e.contains("f64"), "{e}");
    let mut s = Scene::from_toml(&quick(), "q").unwrap();
    s.time.dt = 5e-324;
    let e = s
        .validate_for_precision(Precision::F64)
        .unwrap_err()
        .to_string();
    assert!(e.contains("time.dt = 5e-324"), "{e}");
    for (k, text) in BUILTIN {
        let s = Scene::from_toml(text, k).unwrap();
        s.validate_for_precision(Precision::F32)
            .unwrap_or_else(|e| panic!("{k}: {e}"));
    }
}

#[test]
fn a_file_of_many_problems_is_refused_fast_with_a_capped_list() {
    // ~1 MiB of unknown keys: 80 000 problems, 50 listed.
    let mut q = quick();
    for i in 0..80_000 {
        q.push_str(&format!("k{i} = 1\n"));
    }
    assert!(q.len() < MAX_SCENE_BYTES, "{}", q.len());
    let t = std::time::Instant::now();
    let e = error_of(&q);
    // Measured 0.4 s in the dev profile.
    assert!(t.elapsed().as_secs_f64() < 10.0, "{:?}", t.elapsed());
    assert!(
        e.contains("… and 79950 more problems"),
        "{}",
        &e[e.len() - 300..]
    );
    assert_eq!(e.lines().filter(|l| l.starts_with("  - ")).count(), 51);
}

#[test]
fn many_syntax_errors_are_listed_up_to_twenty_then_summarised() {
    let mut q = quick();
    for _ in 0..30 {
        q.push_str("= 1\n");
    }
    let e = error_of(&q);
    let listed = e.matches("TOML syntax at line").count();
    assert_eq!(listed, 20, "{e}");
    assert!(e.contains("more syntax errors, from line"), "{e}");
}

/// `domain.delta_kernel`: "hat" is read and kept through the record (so a
/// checkpoint or a sweep case has it); a scene without it is unchanged in
/// its record; anything else is refused naming the key and the kernels.
#[test]
fn delta_kernel_is_read_and_bad_values_named() {
    use ibrod::fluid::delta::KernelShape;
    let q = quick();
    let hat = with(&q, "cells", "32\ndelta_kernel = \"hat\"");
    let s = Scene::from_toml(&hat, "hat.toml").unwrap();
    assert_eq!(s.domain.delta_kernel, KernelShape::Hat);
    let json = serde_json::to_string(&s).unwrap();
    assert!(json.contains("\"delta_kernel\":\"hat\""), "{json}");
    let plain = serde_json::to_string(&Scene::from_toml(&q, "quick").unwrap()).unwrap();
    assert!(!plain.contains("delta_kernel"), "{plain}");
    for (value, says) in [("\"tophat\"", "unknown kernel"), ("4", "in quotes")] {
        let e = error_of(&with(&q, "cells", &format!("32\ndelta_kernel = {value}")));
        assert!(
            e.contains("domain.delta_kernel") && e.contains(says) && e.contains("\"hat\""),
            "{value}: {e}"
        );
    }
}

/// `fluid.advection`: "central" and "off" are read and kept through the
/// record; a scene without the key keeps the paper's upwind form and an
/// unchanged record; anything else is refused naming the key and the forms.
#[test]
fn advection_is_read_and_bad_values_named() {
    use ibrod::fluid::Advection;
    let q = quick();
    for (value, want) in [("central", Advection::Central), ("off", Advection::Off)] {
        let text = with(&q, "viscosity", &format!("0.01\nadvection = \"{value}\""));
        let s = Scene::from_toml(&text, "adv.toml").unwrap();
        assert_eq!(s.fluid.advection, want);
        let json = serde_json::to_string(&s).unwrap();
        assert!(
            json.contains(&format!("\"advection\":\"{value}\"")),
            "{json}"
        );
    }
    let plain = Scene::from_toml(&q, "quick").unwrap();
    assert_eq!(plain.fluid.advection, Advection::Upwind);
    let json = serde_json::to_string(&plain).unwrap();
    assert!(!json.contains("advection"), "{json}");
    for (value, says) in [("\"centre\"", "unknown form"), ("true", "in quotes")] {
        let e = error_of(&with(
            &q,
            "viscosity",
            &format!("0.01\nadvection = {value}"),
        ));
        assert!(
            e.contains("fluid.advection") && e.contains(says) && e.contains("\"central\""),
            "{value}: {e}"
        );
    }
}

/// `fig9-crossing` is the validated run `fig9-phase-pi4`: the paper's
/// Figure 9 scene with θ₀ = π/4 and nothing else changed but the name.
#[test]
fn fig9_crossing_is_fig9_with_the_perturbation_turned_by_a_quarter_pi() {
    let (_, mut want) = Scene::load("fig9").unwrap();
    let (_, got) = Scene::load("fig9-crossing").unwrap();
    want.rod[0].ring_mut().unwrap().perturbation_phase = Some(std::f64::consts::FRAC_PI_4);
    want.name = got.name.clone();
    assert_eq!(got.resolved(), want.resolved());
}

/// `perturbation_phase` is kept through the record and must be a finite
/// number; it belongs to twisted rings only.
#[test]
fn perturbation_phase_is_read_and_bad_values_named() {
    let q = quick();
    let text = with(&q, "perturbation", "0.1\nperturbation_phase = 0.5");
    let s = Scene::from_toml(&text, "phase.toml").unwrap();
    assert_eq!(s.rod[0].ring().unwrap().perturbation_phase, Some(0.5));
    let json = serde_json::to_string(&s).unwrap();
    assert!(json.contains("\"perturbation_phase\":0.5"), "{json}");
    for (value, says) in [("nan", "finite angle"), ("\"a\"", "must be a number")] {
        let e = error_of(&with(
            &q,
            "perturbation",
            &format!("0.1\nperturbation_phase = {value}"),
        ));
        assert!(
            e.contains("perturbation_phase") && e.contains(says),
            "{value}: {e}"
        );
    }
}

/// `perturbation_mode` (k of the twist wave, ≥ 1) and `bend_perturbation`
/// with `bend_perturbation_mode` (the lift A sin(k_b s/r0), k_b ≥ 2) are
/// kept through the record; bad values are named with what to write.
#[test]
fn the_perturbation_wavenumber_and_the_lift_are_read_and_bad_values_named() {
    let q = quick();
    let text = with(
        &q,
        "perturbation",
        "0.1\nperturbation_mode = 2\nbend_perturbation = 0.01\nbend_perturbation_mode = 3",
    );
    let s = Scene::from_toml(&text, "seed.toml").unwrap();
    assert_eq!(s.rod[0].ring().unwrap().perturbation_mode, Some(2));
    assert_eq!(s.rod[0].bend_perturbation(), Some(0.01));
    assert_eq!(s.rod[0].ring().unwrap().bend_perturbation_mode, Some(3));
    let json = serde_json::to_string(&s).unwrap();
    assert!(json.contains("\"bend_perturbation\":0.01"), "{json}");
    let plain = serde_json::to_string(&Scene::from_toml(&q, "quick").unwrap()).unwrap();
    assert!(!plain.contains("bend_perturbation") && !plain.contains("perturbation_mode"));
    for (extra, key, says) in [
        ("perturbation_mode = 0", "perturbation_mode", "≥ 1"),
        (
            "perturbation_mode = 1.5",
            "perturbation_mode",
            "whole number",
        ),
        ("bend_perturbation = nan", "bend_perturbation", "finite"),
        (
            "bend_perturbation = 0.01\nbend_perturbation_mode = 1",
            "bend_perturbation_mode",
            "k_b ≥ 2",
        ),
    ] {
        let e = error_of(&with(&q, "perturbation", &format!("0.1\n{extra}")));
        assert!(e.contains(key) && e.contains(says), "{extra}: {e}");
    }
}
