//! The state a run can be continued from, and what identifies the run it
//! belongs to. How it is laid out in a file is `output::checkpoint`'s.

use crate::fluid::{Precision, VectorField};
use crate::scene::Scene;
use glam::{DMat3, DVec3};
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Header {
    pub step: u64,
    pub scene_key: String,
    /// [`scene_hash`] of `scene`: what identifies the run a checkpoint
    /// belongs to (empty in checkpoints written before it was recorded).
    #[serde(default)]
    pub scene_hash: String,
    pub scene: Scene,
    pub precision: Precision,
    pub cells: usize,
    pub points: usize,
    pub tracers: usize,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Checkpoint {
    pub header: Header,
    pub x: Vec<DVec3>,
    pub triad: Vec<DMat3>,
    pub velocity: VectorField,
    pub tracers: Vec<DVec3>,
    pub trails: Vec<Vec<DVec3>>,
}

/// A stable hash (FNV-1a, 64 bit) of a scene's canonical form: the
/// resolved scene as JSON, keys in declaration order.
pub fn scene_hash(scene: &Scene) -> String {
    let json = serde_json::to_vec(&scene.resolved()).expect("a scene serialises");
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in json {
        h ^= b as u64;
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// The keys whose values differ between two scenes, as `key: a → b`.
pub fn scene_differences(a: &Scene, b: &Scene) -> Vec<String> {
    fn walk(prefix: &str, a: &serde_json::Value, b: &serde_json::Value, out: &mut Vec<String>) {
        use serde_json::Value::{Array, Object};
        match (a, b) {
            (Object(x), Object(y)) => {
                let mut keys: Vec<&String> = x.keys().chain(y.keys()).collect();
                keys.dedup();
                for k in keys {
                    let null = serde_json::Value::Null;
                    let key = if prefix.is_empty() {
                        k.clone()
                    } else {
                        format!("{prefix}.{k}")
                    };
                    walk(
                        &key,
                        x.get(k).unwrap_or(&null),
                        y.get(k).unwrap_or(&null),
                        out,
                    );
                }
            }
            (Array(x), Array(y)) if x.len() == y.len() && x.iter().any(|v| v.is_object()) => {
                for (i, (p, q)) in x.iter().zip(y).enumerate() {
                    walk(&format!("{prefix}[{i}]"), p, q, out);
                }
            }
            _ if a != b => out.push(format!("{prefix}: {a} → {b}")),
            _ => {}
        }
    }
    let (Ok(x), Ok(y)) = (
        serde_json::to_value(a.resolved()),
        serde_json::to_value(b.resolved()),
    ) else {
        return vec!["the scenes cannot be compared".into()];
    };
    let mut out = Vec::new();
    walk("", &x, &y, &mut out);
    out
}
