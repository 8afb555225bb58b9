//! Scene fuzzing: malformed scenes mutated from the built-in ones (closed,
//! open, driven and several-rod scenes) must be refused cleanly (no panic,
//! every problem names a key, a line, the byte offset or the size cap,
//! nothing raw or huge echoed) or be valid scenes whose initial rod builds
//! with the right link. Checkpoints of a driven, an open and a closed rod
//! in one run, with flipped bits, truncated or with an edited header under
//! a valid checksum, must be refused cleanly or be unchanged. (Signals are
//! fuzzed in `tests/slow/signals.rs`, non-regular rod files in
//! `scene_refusals.rs`.)
//!
//! Seeded and deterministic; part of `cargo test` with a few hundred cases.
//! A larger run, outside CI:
//!
//! ```text
//! IBROD_FUZZ_CASES=20000 cargo test --release --test fuzz -- --nocapture
//! ```
//!
//! (`IBROD_FUZZ_SEED` picks another sequence.) The counts by category are
//! printed with `--nocapture`.

use ibrod::fluid::Precision;
use ibrod::output::checkpoint::Checkpoint;
use ibrod::scene::{BUILTIN, MAX_SCENE_BYTES, MAX_STEPS, Scene};
use std::collections::BTreeMap;
use std::panic::{AssertUnwindSafe, catch_unwind};

/// SplitMix64: small, seedable, good enough to pick mutations.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
    fn pick<'a, T>(&mut self, xs: &'a [T]) -> &'a T {
        &xs[self.below(xs.len())]
    }
}

const WRONG_TYPES: &[&str] = &[
    "\"x\"",
    "\"\"",
    "true",
    "[1, 2]",
    "[]",
    "{ a = 1 }",
    "1979-05-27T07:32:00Z",
    "2.5",
    "-3",
    "[[1], [2]]",
];

const EXTREMES: &[&str] = &[
    "1e300",
    "-1e300",
    "1e-300",
    "5e-324",
    "0",
    "-0.0",
    "nan",
    "+inf",
    "-inf",
    "9223372036854775807",
    "-9223372036854775808",
    "1e38",
    "1e-38",
    "3.5e38",
    "1e39",
    "1e9",
    "1e15",
    "4294967296",
    "-1",
    "1e-30",
    "1.7976931348623157e308",
    "2147483648",
    "100000000",
    "0x7fffffff",
    "1e400",
    "65536",
    "1_000",
];

/// Values at and past the bounds a rod key has beyond its type: aliasing
/// modes (≥ points/2), lifts and coils that leave the box or coincide,
/// vectors whose length overflows (issue 23, items 6, 7, 9, 13).
const BOUNDS: &[(&str, &str)] = &[
    ("perturbation_mode", "1000"),
    ("perturbation_mode", "4294967295"),
    ("perturbation_mode", "50"),
    ("perturbation_mode", "3"),
    ("bend_perturbation_mode", "1000"),
    ("bend_perturbation_mode", "100"),
    ("bend_perturbation", "16.0"),
    ("bend_perturbation", "1e300"),
    ("bend_perturbation", "0.5"),
    ("pitch", "1e-300"),
    ("pitch", "0.01"),
    ("axis", "[1e300, 1e300, 0.0]"),
    ("axis", "[1e-300, 0.0, 0.0]"),
    ("direction", "[1e308, 1e308, 1e308]"),
    ("body_force", "[1e300, 0.0, 0.0]"),
    ("body_force", "[1e308, 1e308, 1e308]"),
    ("body_force", "[0.0, 0.0, -0.1]"),
];

const BAD_BYTES: &[&[u8]] = &[
    &[0xFF],
    &[0xC3],
    &[0xED, 0xA0, 0x80],
    &[0xF8, 0x88, 0x80, 0x80, 0x80],
    &[0x80],
    &[0xE2, 0x82],
];

const CONTROL: &[&str] = &["\0", "\x1b[31m", "\x07", "\r", "\u{202e}", "\x7f"];

/// Every key and table a message may name.
const KEYS: &[&str] = &[
    "name",
    "domain",
    "fluid",
    "time",
    "rod",
    "output",
    "length",
    "cells",
    "density",
    "viscosity",
    "dt",
    "end",
    "shape",
    "radius",
    "points",
    "twists",
    "perturbation",
    "bend_modulus",
    "twist_modulus",
    "shear_modulus",
    "stretch_modulus",
    "center",
    "delta_width",
    "diagnostics_every",
    "rod_every",
    "frames_every",
    "frame_size",
    "tracers",
    "fields_every",
    "checkpoint_every",
    "intrinsic_curvature",
    "intrinsic_twist",
    "direction",
    "pitch",
    "turns",
    "axis",
    "path",
    "closed",
    "unknown key",
];

struct Case {
    category: &'static str,
    bytes: Vec<u8>,
    /// A single key whose value was changed: a refusal must name it.
    key: Option<String>,
}

fn key_of(line: &str) -> Option<&str> {
    let (k, _) = line.split_once('=')?;
    let k = k.trim();
    (!k.is_empty() && !k.starts_with('#') && !k.starts_with('['))
        .then_some(k)
        .filter(|k| k.chars().all(|c| c.is_ascii_alphanumeric() || c == '_'))
}

fn key_lines(lines: &[String]) -> Vec<usize> {
    (0..lines.len())
        .filter(|&i| key_of(&lines[i]).is_some())
        .collect()
}

fn headers(lines: &[String]) -> Vec<usize> {
    (0..lines.len())
        .filter(|&i| lines[i].trim_start().starts_with('['))
        .collect()
}

fn section(lines: &[String], start: usize) -> std::ops::Range<usize> {
    let end = (start + 1..lines.len())
        .find(|&i| lines[i].trim_start().starts_with('['))
        .unwrap_or(lines.len());
    start..end
}

fn join(lines: &[String]) -> Vec<u8> {
    let mut s = lines.join("\n");
    s.push('\n');
    s.into_bytes()
}

/// One mutation of `lines`; returns its category and the key it changed.
fn mutate(
    rng: &mut Rng,
    lines: &mut Vec<String>,
    allow_big: bool,
) -> (&'static str, Option<String>) {
    let keys = key_lines(lines);
    let heads = headers(lines);
    if keys.is_empty() || heads.is_empty() {
        // Earlier mutations left nothing to change: add a stray key.
        lines.push("stray = 1".into());
        return ("unknown key", None);
    }
    match rng.below(if allow_big { 13 } else { 11 }) {
        0 => {
            let i = *rng.pick(&keys);
            lines.remove(i);
            ("delete key", None)
        }
        1 => {
            let r = section(lines, *rng.pick(&heads));
            lines.drain(r);
            ("delete table", None)
        }
        2 => {
            let i = *rng.pick(&keys);
            let k = key_of(&lines[i]).unwrap().to_string();
            lines[i] = format!("{k} = {}", rng.pick(WRONG_TYPES));
            ("wrong type", Some(k))
        }
        3 | 4 => {
            let i = *rng.pick(&keys);
            let k = key_of(&lines[i]).unwrap().to_string();
            lines[i] = format!("{k} = {}", rng.pick(EXTREMES));
            ("extreme value", Some(k))
        }
        5 => {
            let n = rng.below(6);
            let v: Vec<String> = (0..n).map(|_| format!("{}", 1 + rng.below(8))).collect();
            let (k, table) = if rng.below(2) == 0 {
                ("center", "[[rod]]")
            } else {
                ("frame_size", "[output]")
            };
            let line = format!("{k} = [{}]", v.join(", "));
            match lines.iter().position(|l| l.trim() == table) {
                Some(h) => lines.insert(h + 1, line),
                None => lines.push(format!("{table}\n{line}")),
            }
            ("array length", Some(k.to_string()))
        }
        6 => {
            let r = section(lines, *rng.pick(&heads));
            let copy: Vec<String> = lines[r].to_vec();
            let at = if rng.below(2) == 0 { lines.len() } else { 0 };
            for (j, l) in copy.into_iter().enumerate() {
                lines.insert(at + j, l);
            }
            ("duplicate table", None)
        }
        7 => {
            let i = *rng.pick(&keys);
            let l = lines[i].clone();
            lines.insert(i + 1, l);
            ("duplicate key", None)
        }
        8 => {
            let i = rng.below(lines.len());
            let c = rng.pick(CONTROL).to_string();
            let pos = rng.next() as usize;
            let l = &mut lines[i];
            let at = (0..=l.len())
                .filter(|&j| l.is_char_boundary(j))
                .nth(pos % (l.chars().count() + 1))
                .unwrap_or(0);
            l.insert_str(at, &c);
            ("control character", None)
        }
        9 => {
            // Cut the text, or swap two lines' values.
            if rng.below(2) == 0 {
                let text = lines.join("\n");
                let mut at = rng.below(text.len());
                while !text.is_char_boundary(at) {
                    at -= 1;
                }
                *lines = text[..at].lines().map(String::from).collect();
                ("truncated", None)
            } else {
                let (a, b) = (*rng.pick(&keys), *rng.pick(&keys));
                let va = lines[a].split_once('=').unwrap().1.to_string();
                let vb = lines[b].split_once('=').unwrap().1.to_string();
                let (ka, kb) = (key_of(&lines[a]).unwrap(), key_of(&lines[b]).unwrap());
                let (ka, kb) = (ka.to_string(), kb.to_string());
                lines[a] = format!("{ka} ={vb}");
                lines[b] = format!("{kb} ={va}");
                ("swapped values", None)
            }
        }
        10 => {
            // A bound of a rod key, in the first rod's table.
            let (k, v) = *rng.pick(BOUNDS);
            let line = format!("{k} = {v}");
            match lines.iter().position(|l| l.trim() == "[[rod]]") {
                Some(h) => lines.insert(h + 1, line),
                None => lines.push(format!("[[rod]]\n{line}")),
            }
            ("rod bound", Some(k.to_string()))
        }
        _ => {
            // Long lines: a few hundred KiB stay under the size cap and must
            // not be echoed whole; over 1 MiB is refused by size.
            let n = if rng.below(3) == 0 {
                MAX_SCENE_BYTES + rng.below(1 << 20)
            } else {
                100_000 + rng.below(300_000)
            };
            if rng.below(4) == 0 {
                // Many short lines instead: tens of thousands of problems.
                let at = rng.below(lines.len() + 1);
                let many: Vec<String> = (0..20_000 + rng.below(40_000))
                    .map(|j| format!("k{j} = {j}"))
                    .collect();
                lines.splice(at..at, many);
                return ("many lines", None);
            }
            let fill = "z".repeat(n);
            let i = rng.below(lines.len() + 1);
            let line = match rng.below(4) {
                0 => format!("# {fill}"),
                1 => format!("{fill} = 1"),
                2 => format!("bogus = \"{fill}"),
                _ => format!("x = {fill}"),
            };
            lines.insert(i, line);
            ("huge line", None)
        }
    }
}

fn generate(rng: &mut Rng) -> Case {
    let (_, text) = *rng.pick(BUILTIN);
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    if rng.below(8) == 0 {
        // Bad bytes: not UTF-8 at a random offset.
        let mut b = join(&lines);
        let at = rng.below(b.len());
        let bad = rng.pick(BAD_BYTES);
        b.splice(at..at, bad.iter().copied());
        return Case {
            category: "invalid UTF-8",
            bytes: b,
            key: None,
        };
    }
    let n = if rng.below(4) == 0 {
        2 + rng.below(3)
    } else {
        1
    };
    let mut category = "";
    let mut key = None;
    for j in 0..n {
        let (c, k) = mutate(rng, &mut lines, n == 1);
        if lines.is_empty() {
            lines.push(String::new());
        }
        category = c;
        key = if j == 0 { k } else { None };
    }
    Case {
        category: if n > 1 { "combined" } else { category },
        bytes: join(&lines),
        key,
    }
}

/// What is wrong with a refusal, if anything.
fn check_refusal(msg: &str, key: Option<&str>) -> Result<(), String> {
    if msg.len() > 64 * 1024 {
        return Err(format!("message of {} bytes", msg.len()));
    }
    if let Some(c) = msg
        .chars()
        .find(|&c| c != '\n' && (c.is_control() || c == '\u{202e}'))
    {
        return Err(format!("raw control character {c:?} in the message"));
    }
    let digits = msg
        .split(|c: char| !c.is_ascii_digit())
        .map(str::len)
        .max()
        .unwrap_or(0);
    if digits > 25 {
        return Err(format!("a number of {digits} digits"));
    }
    let problems: Vec<&str> = msg.lines().filter(|l| l.starts_with("  - ")).collect();
    if problems.is_empty() {
        return Err("no problem listed".into());
    }
    for p in &problems {
        if p.len() > 2000 {
            return Err(format!("a problem of {} bytes", p.len()));
        }
        let named = KEYS.iter().any(|k| p.contains(k))
            || p.contains("line ")
            || p.contains("byte offset")
            || p.contains("1 MiB")
            || p.contains("more problems");
        if !named {
            return Err(format!("problem names no key: {p}"));
        }
    }
    if let Some(k) = key
        && !msg.contains(k)
    {
        return Err(format!("the changed key {k} is not named"));
    }
    Ok(())
}

/// What is wrong with an accepted scene, if anything.
fn check_accepted(s: &Scene) -> Result<(), String> {
    s.validate()
        .map_err(|p| format!("accepted but invalid: {p:?}"))?;
    s.validate_for_precision(Precision::F64)
        .map_err(|e| format!("accepted but not f64: {e}"))?;
    // May refuse; must not panic.
    let _ = s.validate_for_precision(Precision::F32);
    if s.steps() > MAX_STEPS {
        return Err(format!("{} steps accepted", s.steps()));
    }
    let _ = s.warnings();
    let _ = s.resolved();
    let r = &s.rod[0];
    if r.points <= 400 && s.domain.cells <= 64 {
        let rod = s.build_rod(0).rod;
        if !rod.x.iter().all(|x| x.is_finite()) {
            return Err("initial rod not finite".into());
        }
        // The ring is planar (Wr = 0) so Lk = Tw = twists exactly when
        // no segment aliases; no accepted case of 2 × 20 000 came near 1e-6.
        let lk = ibrod::rod::topology::link(&rod);
        let twists = r.twists().unwrap_or(0.0);
        let ring = r.shape == ibrod::scene::Shape::TwistedRing;
        // A mode at or past points/2 aliases (issue 23, item 6).
        if let Some(g) = r.ring() {
            for k in [g.perturbation_mode, g.bend_perturbation_mode]
                .into_iter()
                .flatten()
            {
                if 2 * k >= r.points {
                    return Err(format!("mode {k} accepted with {} points", r.points));
                }
            }
        }
        if ring && (lk - twists).abs() > 1e-6 {
            return Err(format!("initial Lk = {lk}, twists = {twists}"));
        }
    }
    Ok(())
}

#[test]
fn mutated_scenes_are_refused_cleanly_or_valid() {
    let cases: usize = std::env::var("IBROD_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(400);
    let seed: u64 = std::env::var("IBROD_FUZZ_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(0x1b0d_2026);
    let mut rng = Rng(seed);
    let mut counts: BTreeMap<&str, [usize; 2]> = BTreeMap::new();
    let mut failures = Vec::new();
    let t0 = std::time::Instant::now();
    for n in 0..cases {
        let case = generate(&mut rng);
        // Panics are caught and counted; keep their messages out of the log.
        let hook = std::panic::take_hook();
        std::panic::set_hook(Box::new(|_| {}));
        let outcome = catch_unwind(AssertUnwindSafe(|| {
            match Scene::from_bytes(&case.bytes, "fuzz.toml") {
                Ok(s) => (true, check_accepted(&s)),
                Err(e) => (false, check_refusal(&e.to_string(), case.key.as_deref())),
            }
        }));
        std::panic::set_hook(hook);
        let (accepted, verdict) = outcome.unwrap_or_else(|p| {
            let why = p
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default();
            (false, Err(format!("panicked: {why}")))
        });
        counts.entry(case.category).or_default()[usize::from(accepted)] += 1;
        if let Err(why) = verdict {
            let shown =
                String::from_utf8_lossy(&case.bytes[..case.bytes.len().min(1500)]).into_owned();
            failures.push(format!("case {n} ({}): {why}\n{shown}", case.category));
        }
    }
    let (mut refused, mut accepted) = (0, 0);
    println!(
        "fuzz: {cases} cases, seed {seed}, {:.1} s",
        t0.elapsed().as_secs_f64()
    );
    println!("{:<20} {:>8} {:>8}", "category", "refused", "accepted");
    for (c, [r, a]) in &counts {
        println!("{c:<20} {r:>8} {a:>8}");
        refused += r;
        accepted += a;
    }
    println!("{:<20} {refused:>8} {accepted:>8}", "total");
    let mut reasons: BTreeMap<String, usize> = BTreeMap::new();
    for f in &failures {
        let why = f
            .lines()
            .next()
            .unwrap_or("")
            .split_once("): ")
            .map_or("", |x| x.1);
        *reasons.entry(why.chars().take(100).collect()).or_default() += 1;
    }
    for (why, n) in &reasons {
        println!("FAILED {n:>5}  {why}");
    }
    assert!(
        failures.is_empty(),
        "{} of {cases} cases failed; the first:\n{}",
        failures.len(),
        failures[..failures.len().min(3)].join("\n----\n")
    );
    // The generator must exercise both outcomes.
    assert!(refused > cases / 4 && accepted > cases / 20, "{counts:?}");
}

/// A motor-driven rod, an open free rod and a ring: a checkpoint of every
/// kind of rod the scene format has, several in one file.
const CHECKPOINTED: &str = r#"name = "checkpoint fuzz"
[domain]
length = 4.0
cells = 8
[fluid]
density = 1.0
viscosity = 1.0
[time]
dt = 0.001
end = 1.0
[[rod]]
name = "driven"
shape = "straight"
points = 9
length = 1.5
center = [2.0, 0.8, 2.0]
direction = [0.0, 0.0, 1.0]
bend_modulus = 1.0
twist_modulus = 1.0
shear_modulus = 100.0
stretch_modulus = 100.0
[[rod.clamp]]
at = "start"
stiffness = 10.0
rotational_stiffness = 20.0
spin = 2.0
[[rod]]
name = "free"
shape = "straight"
points = 9
length = 1.5
center = [2.0, 3.2, 2.0]
direction = [1.0, 0.0, 0.0]
bend_modulus = 1.0
twist_modulus = 1.0
shear_modulus = 100.0
stretch_modulus = 100.0
[[rod]]
name = "ring"
shape = "twisted-ring"
radius = 0.5
points = 20
twists = 2
perturbation = 0.05
bend_modulus = 0.3
twist_modulus = 0.2
shear_modulus = 54.0
stretch_modulus = 54.0
center = [2.0, 2.0, 2.0]
[output]
diagnostics_every = 5
checkpoint_every = 5
"#;

/// Rewrite a checkpoint's JSON header with one number changed, with the
/// length and checksum fixed up: a file that passes the checksum and must
/// be judged by what it says.
fn edit_header(bytes: &[u8], rng: &mut Rng) -> (Vec<u8>, String) {
    let hlen = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    let mut header: serde_json::Value = serde_json::from_slice(&bytes[16..16 + hlen]).unwrap();
    // Every number in the header, by its JSON pointer.
    fn numbers(v: &serde_json::Value, at: String, out: &mut Vec<String>) {
        match v {
            serde_json::Value::Number(_) => out.push(at),
            serde_json::Value::Array(a) => {
                for (i, x) in a.iter().enumerate() {
                    numbers(x, format!("{at}/{i}"), out);
                }
            }
            serde_json::Value::Object(o) => {
                for (k, x) in o {
                    numbers(x, format!("{at}/{k}"), out);
                }
            }
            _ => {}
        }
    }
    let mut all = Vec::new();
    numbers(&header, String::new(), &mut all);
    let at = rng.pick(&all).clone();
    let new: serde_json::Value = match rng.below(5) {
        0 => 0.into(),
        1 => (-1).into(),
        2 => serde_json::json!(1e300),
        3 => serde_json::json!(u64::MAX),
        _ => {
            let old = header.pointer(&at).and_then(|v| v.as_f64()).unwrap_or(1.0);
            serde_json::json!(old * 2.0 + 1.0)
        }
    };
    let edit = format!("{at} = {new}");
    *header.pointer_mut(&at).unwrap() = new;
    let h = serde_json::to_vec(&header).unwrap();
    let mut out = bytes[..12].to_vec();
    out.extend_from_slice(&(h.len() as u32).to_le_bytes());
    out.extend_from_slice(&h);
    out.extend_from_slice(&bytes[16 + hlen..bytes.len() - 4]);
    let crc = crc32fast::hash(&out);
    out.extend_from_slice(&crc.to_le_bytes());
    (out, edit)
}

#[test]
fn mutated_checkpoints_of_driven_open_and_several_rod_runs_resume_or_are_refused_cleanly() {
    let scene = Scene::from_toml(CHECKPOINTED, "checkpoint-fuzz.toml").unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    let mut s = ibrod::session::Session::create(
        "fuzz",
        &scene,
        &ibrod::fluid::Backend::cpu(),
        1000,
        &dir,
        true,
    )
    .unwrap();
    s.run_quietly(10).into_result().unwrap();
    drop(s);
    let all = ibrod::output::checkpoint::list(&dir);
    let (newest_step, newest) = all[0].clone();
    assert_eq!(newest_step, 10);
    // Only the mutated one: no intact checkpoint to fall back to.
    std::fs::remove_file(&all[1].1).unwrap();
    let good = std::fs::read(&newest).unwrap();
    let mut rng = Rng(0xC4EC_4901);
    let mut counts: BTreeMap<&str, (usize, usize)> = BTreeMap::new();
    for _ in 0..150 {
        let mut edit = String::new();
        let (what, bytes) = match rng.below(3) {
            0 => {
                let mut b = good.clone();
                for _ in 0..1 + rng.below(4) {
                    let i = rng.below(b.len());
                    b[i] ^= 1 << rng.below(8);
                }
                ("flipped bits", b)
            }
            1 => ("truncated", good[..rng.below(good.len())].to_vec()),
            _ => {
                let (b, e) = edit_header(&good, &mut rng);
                edit = e;
                ("edited header", b)
            }
        };
        std::fs::write(&newest, &bytes).unwrap();
        let opened = catch_unwind(AssertUnwindSafe(|| {
            ibrod::session::Session::resume(&dir, None, &ibrod::fluid::GpuOptions::default())
                .map(|s| s.sim.step)
                .map_err(|e| format!("{e:#}"))
        }));
        let entry = counts.entry(what).or_default();
        match opened {
            Err(_) => panic!("{what}: resume panicked"),
            // Only an edit that changes nothing (a value written as it
            // was, 0 for 0.0) may be accepted.
            Ok(Ok(step)) => {
                assert_eq!(step, 10, "{what}: resumed at step {step}");
                let same =
                    Checkpoint::decode(&bytes).unwrap() == Checkpoint::decode(&good).unwrap();
                assert!(same, "{what}: a changed checkpoint was accepted ({edit})");
                entry.0 += 1;
            }
            Ok(Err(e)) => {
                assert!(e.len() < 2000, "{what}: a {}-byte message", e.len());
                entry.1 += 1;
            }
        }
    }
    std::fs::write(&newest, &good).unwrap();
    println!("checkpoint fuzz (resumed, refused): {counts:?}");
    assert!(
        counts.values().map(|c| c.1).sum::<usize>() > 0,
        "{counts:?}"
    );
}
