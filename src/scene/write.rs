//! A scene back as a scene file: what `Scene::from_toml` reads to the same
//! scene. A sweep's case files and the Python package's `to_toml` write
//! it; the text is the record run.json keeps, less what a file does not
//! say (defaults left unset, a rod file's derived point count and length).

use super::Scene;
use anyhow::{Result, bail};
use serde_json::Value;

impl Scene {
    /// The scene as TOML that reads back ([`Scene::from_toml_in`] with the
    /// same base folder) to this scene. A rod whose points were given in
    /// memory (no file path) cannot be written: its points are no key.
    pub fn to_toml(&self) -> Result<String> {
        for (i, r) in self.rod.iter().enumerate() {
            if let Some(f) = r.file()
                && f.path.is_empty()
            {
                bail!(
                    "rod[{i}] was given as points in memory, not as a file, so the scene has no text for \
                     it; write its points to a rod file (x,y,z[,d1x,…,d3z] rows) and name it in \
                     rod.{i}.path"
                );
            }
        }
        let mut json = serde_json::to_value(self)?;
        if let Some(Value::Array(rods)) = json.get_mut("rod") {
            for (r, spec) in rods.iter_mut().zip(&self.rod) {
                if let Value::Object(m) = r {
                    for k in spec.derived_keys() {
                        m.remove(*k);
                    }
                }
            }
        }
        strip_nulls(&mut json);
        // The tables in the order a person writes them (the record's map
        // is alphabetical): what, where, how long, which rods, then the rest.
        let Value::Object(mut top) = json else {
            bail!("a scene's record is a table");
        };
        let mut out = String::new();
        for key in [
            "name", "domain", "fluid", "time", "rod", "contact", "thermal", "output",
        ] {
            if let Some(v) = top.remove(key) {
                let one = serde_json::Map::from_iter([(key.to_string(), v)]);
                out.push_str(&toml::to_string(&one)?);
                out.push('\n');
            }
        }
        anyhow::ensure!(
            top.is_empty(),
            "the scene's record has tables the writer does not know: {:?}",
            top.keys().collect::<Vec<_>>()
        );
        Ok(out)
    }
}

impl Scene {
    /// Add a rod whose points (and, optionally, triads D¹ D² D³ as
    /// columns) are given in memory: a `shape = "file"` rod without a file,
    /// its rows checked as a rod file's, the rest of its table (`keys`:
    /// moduli, name, clamps, …, as a scene file writes them) read as the
    /// file's, and the scene with it validated. Nothing is added when
    /// something is wrong. `replace`: the index of a rod it takes the place
    /// of (in bounds: the caller checks), else it is added last.
    pub fn add_rod_points(
        &mut self,
        keys: serde_json::Map<String, Value>,
        x: Vec<glam::DVec3>,
        triad: Option<Vec<glam::DMat3>>,
        closed: bool,
        replace: Option<usize>,
    ) -> Result<(), super::SceneError> {
        let i = replace.unwrap_or(self.rod.len());
        let err = |problems: Vec<String>| super::SceneError {
            source_name: format!(
                "with rod[{i}] {}",
                if replace.is_some() {
                    "replaced"
                } else {
                    "added"
                }
            ),
            problems,
        };
        let mut record = keys;
        for k in ["shape", "path", "points", "closed", "contour_length"] {
            if record.contains_key(k) {
                return Err(err(vec![format!(
                    "rod[{i}]: `{k}` comes from the points given, not from the keys"
                )]));
            }
        }
        record.insert("shape".into(), Value::from("file"));
        record.insert("path".into(), Value::from(""));
        record.insert("closed".into(), Value::from(closed));
        record.insert("points".into(), Value::from(x.len()));
        let mut spec: super::RodSpec = serde_json::from_value(Value::Object(record))
            .map_err(|e| err(vec![format!("rod[{i}]: {e}")]))?;
        let shown = format!("rod[{i}]'s points");
        let super::ShapeSpec::File(f) = &mut spec.shape else {
            unreachable!("shape = \"file\" was set above")
        };
        spec.points = f.take_rows(x, triad, &shown).map_err(|e| err(vec![e]))?;
        let mut next = self.clone();
        match replace {
            Some(k) => next.rod[k] = spec,
            None => next.rod.push(spec),
        }
        next.validate().map_err(err)?;
        *self = next;
        Ok(())
    }
}

/// TOML has no null: an unset key is one left out.
fn strip_nulls(v: &mut Value) {
    match v {
        Value::Object(m) => {
            m.retain(|_, x| !x.is_null());
            m.values_mut().for_each(strip_nulls);
        }
        Value::Array(a) => a.iter_mut().for_each(strip_nulls),
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::super::BUILTIN;
    use super::*;

    #[test]
    fn every_builtin_scene_reads_back_from_its_own_toml() {
        for (k, text) in BUILTIN {
            let s = Scene::from_toml(text, k).unwrap();
            let t = s.to_toml().unwrap();
            let back = Scene::from_toml(&t, k).unwrap_or_else(|e| panic!("{k}: {e}\n{t}"));
            assert_eq!(back, s, "{k}:\n{t}");
            // And the record is the same: what run.json and the scene hash see.
            assert_eq!(
                serde_json::to_value(&back).unwrap(),
                serde_json::to_value(&s).unwrap(),
                "{k}"
            );
        }
    }
}
