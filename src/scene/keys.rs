//! Any key of a scene by its dotted path, as the scene file nests it
//! (`fluid.viscosity`, `rod.1.bend_modulus`, `rod.0.clamp.0.spin`): read or
//! replaced through the scene's own record (the JSON run.json holds), so
//! every key of every table is reachable without a list of them here, and
//! a wrong path is named with the keys that exist where it went wrong.
//! `sweep --set` and the Python package's `scene[key]` both go through it.

use super::Scene;
use anyhow::{Result, anyhow, bail, ensure};
use serde_json::Value;

/// The value at `path`; a key the scene leaves at its default reads as
/// null where the record keeps it, and is refused (naming the keys there)
/// where it does not.
pub fn get(scene: &Scene, path: &str) -> Result<Value> {
    let mut json = serde_json::to_value(scene)?;
    Ok(walk(&mut json, path, false)?.clone())
}

/// Replace the value at `path` with `value`, keeping the type the record
/// has there (a number for a number, a list of the same length for a
/// list); a key at its default (null in the record, or left out of it)
/// takes any value, and the record's own reading judges it (an unknown
/// key is refused there, with the keys the table takes). The caller validates the scene
/// that results ([`Scene::validate`]): this only puts the value in place.
/// A rod file's rows are kept.
pub fn set(scene: &mut Scene, path: &str, value: Value) -> Result<()> {
    refuse_derived(scene, path)?;
    let mut json = serde_json::to_value(&*scene)?;
    let at = walk(&mut json, path, true)?;
    ensure!(
        same_kind(at, &value),
        "{path}: the value there is {}, {}; {} does not fit",
        short(at),
        kind(at),
        short(&value)
    );
    let shown = short(&value);
    // An integer key stays an integer when the value is a whole number
    // (a sweep's values are f64: `--set rod.0.points=64,128`).
    *at = match value.as_f64() {
        Some(v) if (at.is_i64() || at.is_u64()) && v.fract() == 0.0 && v.abs() < 9e15 => {
            serde_json::json!(v as i64)
        }
        _ => value,
    };
    let mut next: Scene =
        serde_json::from_value(json).map_err(|e| anyhow!("{path}={shown}: {e}"))?;
    for (new, old) in next.rod.iter_mut().zip(&scene.rod) {
        new.copy_rows_from(old);
    }
    *scene = next;
    Ok(())
}

/// The value `path` names in `json`, or why there is none; with `create`
/// a last key the table does not hold is added as null.
fn walk<'j>(json: &'j mut Value, path: &str, create: bool) -> Result<&'j mut Value> {
    let mut at = json;
    let parts: Vec<&str> = path.split('.').collect();
    for (i, part) in parts.iter().enumerate() {
        let shown = if i == 0 {
            "the scene".to_string()
        } else {
            format!("[{}]", parts[..i].join("."))
        };
        at = match at {
            Value::Object(m) => {
                if create && i + 1 == parts.len() {
                    m.entry(part.to_string()).or_insert(Value::Null);
                }
                if !m.contains_key(*part) {
                    let keys: Vec<&str> = m.keys().map(|s| s.as_str()).collect();
                    bail!(
                        "{path}: {shown} has no key '{part}'; its keys are {} \
                         (a key the scene leaves at its default must be written in the scene file first)",
                        keys.join(", ")
                    );
                }
                m.get_mut(*part).expect("checked")
            }
            Value::Array(a) => {
                let len = a.len();
                let idx: usize = part.parse().map_err(|_| {
                    anyhow!("{path}: {shown} is a list; '{part}' must be an index 0..{len}")
                })?;
                ensure!(
                    idx < len,
                    "{path}: {shown} has {len} entries, no index {idx}"
                );
                &mut a[idx]
            }
            other => bail!(
                "{path}: {shown} is {}, not a table; the path ends at '{}'",
                short(other),
                parts[..i].join(".")
            ),
        };
    }
    Ok(at)
}

/// Whether `new` may replace `old` in the record.
fn same_kind(old: &Value, new: &Value) -> bool {
    match (old, new) {
        // Unset takes anything; anything may go back to its default
        // (where the key has one: the record's reading judges).
        (Value::Null, _) | (_, Value::Null) => true,
        (Value::Number(_), Value::Number(_))
        | (Value::Bool(_), Value::Bool(_))
        | (Value::String(_), Value::String(_))
        | (Value::Object(_), Value::Object(_)) => true,
        (Value::Array(a), Value::Array(b)) => {
            a.len() == b.len() && a.iter().zip(b).all(|(x, y)| same_kind(x, y))
        }
        _ => false,
    }
}

fn kind(v: &Value) -> String {
    match v {
        Value::Null => "unset".into(),
        Value::Bool(_) => "true or false".into(),
        Value::Number(_) => "a number".into(),
        Value::String(_) => "a string".into(),
        Value::Array(a) => format!("a list of {}", a.len()),
        Value::Object(_) => "a table".into(),
    }
}

/// A value as a message shows it: at most 80 characters.
fn short(v: &Value) -> String {
    super::text::echo(&v.to_string(), 80)
}

/// A key that is in a rod's record but no input of its shape (a file
/// rod's `points`), named with the keys that can be set there.
fn refuse_derived(scene: &Scene, path: &str) -> Result<()> {
    let parts: Vec<&str> = path.split('.').collect();
    let (["rod", idx, key] | ["rod", idx, key, ..]) = parts.as_slice() else {
        return Ok(());
    };
    let Some(r) = idx.parse::<usize>().ok().and_then(|i| scene.rod.get(i)) else {
        return Ok(());
    };
    let derived = r.derived_keys();
    if !derived.contains(key) {
        return Ok(());
    }
    let record = serde_json::to_value(r)?;
    let settable: Vec<&str> = record
        .as_object()
        .map(|m| {
            m.iter()
                .filter(|(k, v)| !derived.contains(&k.as_str()) && (v.is_number() || v.is_array()))
                .map(|(k, _)| k.as_str())
                .collect()
        })
        .unwrap_or_default();
    let path_key = r.file().map(|f| f.path.as_str()).unwrap_or("");
    bail!(
        "{path}: rod[{idx}] has shape = \"{}\", whose {} are read from its file \
         (rod.{idx}.path = \"{}\"), not inputs, so they cannot be set (the case would record a rod other \
         than the one run); the keys that can vary on this rod are {}; to vary its points, write one rod \
         file per point count",
        r.kind().as_str(),
        derived.join(" and "),
        super::text_echo(path_key),
        settable.join(", ")
    )
}
