//! A scene's record — the JSON in run.json and checkpoint headers, whose
//! bytes the checkpoint's scene hash is taken of, and its TOML form — must
//! not change when the scene types are reorganised: a run directory written
//! by an older ibrod must still resume. tests/fixtures/scene_records.json
//! holds the records the code before the rod-spec refactor wrote for every
//! built-in scene and for the scenes in tests/fixtures/scenes (every key of
//! every shape); this test compares today's with them byte for byte.
//!
//! Regenerate (only on purpose, when the format is meant to change) with
//! `IBROD_WRITE_SCENE_RECORDS=1 cargo test --test scene_records`.

use ibrod::output::checkpoint::scene_hash;
use ibrod::scene::{BUILTIN, Scene};
use serde_json::{Value, json};
use std::path::Path;

const FIXTURE: &str = "tests/fixtures/scene_records.json";
const SCENES: &str = "tests/fixtures/scenes";

/// Every scene the fixture covers, by key.
fn scenes() -> Vec<(String, Scene)> {
    let mut out: Vec<(String, Scene)> = BUILTIN
        .iter()
        .map(|(k, _)| (k.to_string(), Scene::load(k).unwrap().1))
        .collect();
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join(SCENES);
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    for f in files {
        let (key, scene) = Scene::load(f.to_str().unwrap()).unwrap_or_else(|e| panic!("{e:#}"));
        out.push((format!("fixtures/{key}"), scene));
    }
    out
}

/// The records of one scene, as the fixture stores them.
fn records(scene: &Scene) -> Value {
    let resolved = scene.resolved();
    json!({
        "json": serde_json::to_string_pretty(scene).unwrap(),
        "json_resolved": serde_json::to_string_pretty(&resolved).unwrap(),
        "json_compact_resolved": serde_json::to_string(&resolved).unwrap(),
        "toml": toml::to_string(scene).unwrap(),
        "toml_resolved": toml::to_string(&resolved).unwrap(),
        "scene_hash": scene_hash(scene),
    })
}

#[test]
fn scene_records_are_byte_identical_to_the_recorded_ones() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(FIXTURE);
    let now: serde_json::Map<String, Value> = scenes()
        .into_iter()
        .map(|(k, s)| (k, records(&s)))
        .collect();
    if std::env::var_os("IBROD_WRITE_SCENE_RECORDS").is_some() {
        let text = serde_json::to_string_pretty(&Value::Object(now)).unwrap() + "\n";
        std::fs::write(&path, text).unwrap();
        return;
    }
    let then: serde_json::Map<String, Value> =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let keys = |m: &serde_json::Map<String, Value>| m.keys().cloned().collect::<Vec<_>>();
    assert_eq!(keys(&now), keys(&then), "the set of scenes changed");
    for (key, want) in &then {
        let got = &now[key];
        for (what, w) in want.as_object().unwrap() {
            let g = &got[what];
            assert!(
                g == w,
                "{key}: the {what} record changed\n--- recorded\n{}\n--- now\n{}",
                w.as_str().unwrap_or_default(),
                g.as_str().unwrap_or_default()
            );
        }
    }
}

/// The recorded JSON reads back (as run.json and checkpoint headers are
/// read on resume) into the same scene, which writes the same bytes again.
#[test]
fn recorded_scenes_read_back_and_write_the_same_bytes() {
    if std::env::var_os("IBROD_WRITE_SCENE_RECORDS").is_some() {
        return; // the other test is rewriting the fixture
    }
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(FIXTURE);
    let then: serde_json::Map<String, Value> =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let now: std::collections::HashMap<String, Scene> = scenes().into_iter().collect();
    for (key, want) in &then {
        for what in ["json", "json_resolved"] {
            let text = want[what].as_str().unwrap();
            let back: Scene =
                serde_json::from_str(text).unwrap_or_else(|e| panic!("{key} {what}: {e}"));
            assert_eq!(
                serde_json::to_string_pretty(&back).unwrap(),
                text,
                "{key}: {what} does not round-trip"
            );
            assert!(
                back.validate().is_ok(),
                "{key}: {what} reads back invalid: {:?}",
                back.validate()
            );
        }
        let text = want["toml_resolved"].as_str().unwrap();
        let back: Scene = toml::from_str(text).unwrap_or_else(|e| panic!("{key} toml: {e}"));
        assert_eq!(
            toml::to_string(&back).unwrap(),
            text,
            "{key}: toml round-trip"
        );
        // What was read back is the resolved scene (a file rod's rows are
        // not recorded, so compare the record, not the rows).
        assert_eq!(
            serde_json::to_value(&back).unwrap(),
            serde_json::to_value(now[key].resolved()).unwrap(),
            "{key}"
        );
    }
}

/// A record holds its shape's keys only, and those the shape needs: one
/// that does not (no ibrod ever wrote such a record) is refused by name.
#[test]
fn a_record_with_another_shapes_key_or_without_a_needed_one_is_refused() {
    let (_, quick) = Scene::load("quick").unwrap();
    let mut rec = serde_json::to_value(&quick.rod[0]).unwrap();
    rec["length"] = json!(2.0);
    let e = serde_json::from_value::<ibrod::scene::RodSpec>(rec)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("`length` is not a key of shape = \"twisted-ring\""),
        "{e}"
    );
    let (_, helix) = Scene::load("helix-rest").unwrap();
    let mut rec = serde_json::to_value(&helix.rod[0]).unwrap();
    rec.as_object_mut().unwrap().remove("pitch");
    let e = serde_json::from_value::<ibrod::scene::RodSpec>(rec)
        .unwrap_err()
        .to_string();
    assert!(e.contains("shape = \"helix\" needs `pitch`"), "{e}");
}
