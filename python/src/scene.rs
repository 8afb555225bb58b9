//! `ibrod.Scene`: a validated scene, read and changed key by key.

use crate::convert::{read_triads, read_vectors, to_json, to_py};
use crate::{SceneError, error};
use ibrod::scene::{self, Scene as Inner};
use numpy::{PyReadonlyArray2, PyReadonlyArray3};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

/// A scene: the rods, the fluid, the box, the time and the outputs, as a
/// scene file gives them, always valid (a change that would make it
/// invalid raises `SceneError` and leaves it as it was).
#[pyclass(module = "ibrod", from_py_object)]
#[derive(Clone)]
pub struct Scene {
    /// The name runs record (a built-in's, or the file's stem).
    pub key: String,
    pub inner: Inner,
    /// Where the scene's rod files are found (the scene file's folder).
    pub base: PathBuf,
}

fn scene_error(e: impl std::fmt::Display) -> PyErr {
    SceneError::new_err(e.to_string())
}

#[pymethods]
impl Scene {
    /// A scene shipped with ibrod, by name (`ibrod.builtins()` lists them).
    #[staticmethod]
    fn builtin(name: &str) -> PyResult<Scene> {
        if !scene::BUILTIN.iter().any(|(k, _)| *k == name) {
            let names: Vec<&str> = scene::BUILTIN.iter().map(|(k, _)| *k).collect();
            return Err(SceneError::new_err(format!(
                "no built-in scene named '{name}'; the built-in scenes are {}",
                names.join(", ")
            )));
        }
        Scene::load(PathBuf::from(name))
    }

    /// A scene file (TOML); its rod files are read relative to its folder.
    /// A built-in scene's name is accepted too, as by `ibrod run`.
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Scene> {
        let shown = path.to_string_lossy().into_owned();
        let (key, inner) = Inner::load(&shown).map_err(error)?;
        let base = if scene::BUILTIN.iter().any(|(k, _)| *k == shown) {
            PathBuf::new()
        } else {
            path.parent().map(PathBuf::from).unwrap_or_default()
        };
        Ok(Scene { key, inner, base })
    }

    /// A scene from TOML text; `name` is the key its runs record, and rod
    /// files are read relative to `base` (default: the current folder).
    #[staticmethod]
    #[pyo3(signature = (text, name = "scene", base = None))]
    fn from_toml(text: &str, name: &str, base: Option<PathBuf>) -> PyResult<Scene> {
        let base = base.unwrap_or_default();
        let inner = Inner::from_toml_in(text, name, &base).map_err(scene_error)?;
        Ok(Scene {
            key: name.to_string(),
            inner,
            base,
        })
    }

    /// The scene as TOML text that `Scene.from_toml` reads back to this
    /// scene (defaults left out).
    fn to_toml(&self) -> PyResult<String> {
        self.inner.to_toml().map_err(scene_error)
    }

    /// The value at a key path, as `ibrod sweep --set` names it:
    /// `"fluid.viscosity"`, `"rod.0.twists"`, `"rod.0.clamp.1.spin"`.
    fn __getitem__<'py>(&self, py: Python<'py>, key: &str) -> PyResult<Bound<'py, PyAny>> {
        let v = scene::keys::get(&self.inner, key).map_err(scene_error)?;
        to_py(py, &v)
    }

    /// Set the value at a key path; the scene is validated as a scene file
    /// is, and left unchanged (with `SceneError` naming the key) if the new
    /// value is wrong.
    fn __setitem__(&mut self, key: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
        let v = to_json(value)?;
        let mut next = self.inner.clone();
        scene::keys::set(&mut next, key, v).map_err(scene_error)?;
        next.validate().map_err(|problems| {
            scene_error(scene::SceneError {
                source_name: format!(
                    "with {key} = {}",
                    value.repr().map_or_else(|_| "?".into(), |r| r.to_string())
                ),
                problems,
            })
        })?;
        self.inner = next;
        Ok(())
    }

    /// Add a rod whose centreline is `positions` ((n, 3), cm), with
    /// `triads` ((n, 3, 3), `t[k, a]` = D^(a+1)) or None for a twist-free
    /// frame along the points; `closed` joins the last point to the first.
    /// The other keys of a rod table (`bend_modulus`, `twist_modulus`,
    /// `shear_modulus`, `stretch_modulus`, `name`, `delta_width`,
    /// `body_force`, `clamp`, …) are given by name. Checked as a rod file
    /// is; nothing is added when something is wrong. `replace` (an index
    /// or a rod's name) puts it in that rod's place instead of last.
    #[pyo3(signature = (positions, triads = None, closed = false, replace = None, **keys))]
    fn add_rod(
        &mut self,
        positions: PyReadonlyArray2<'_, f64>,
        triads: Option<PyReadonlyArray3<'_, f64>>,
        closed: bool,
        replace: Option<&Bound<'_, PyAny>>,
        keys: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<()> {
        let replace = match replace {
            None => None,
            Some(r) => Some(self.rod_index(r)?),
        };
        let x = read_vectors(&positions, None, "positions")?;
        let t = triads.map(|t| read_triads(&t, "triads")).transpose()?;
        let map = match keys {
            Some(k) => match to_json(k.as_any())? {
                serde_json::Value::Object(m) => m,
                _ => unreachable!("a dict converts to a table"),
            },
            None => serde_json::Map::new(),
        };
        self.inner
            .add_rod_points(map, x, t, closed, replace)
            .map_err(scene_error)
    }

    /// The scene's name (`name = …` in the file).
    #[getter]
    fn name(&self) -> String {
        self.inner.name.clone()
    }

    /// The key runs of this scene record (a built-in's name, a file's stem).
    #[getter]
    fn key(&self) -> String {
        self.key.clone()
    }

    /// Steps to the scene's `time.end`.
    #[getter]
    fn steps(&self) -> u64 {
        self.inner.steps()
    }

    /// What ibrod would warn about this scene before running it.
    fn warnings(&self) -> Vec<String> {
        self.inner.warnings()
    }

    /// An independent copy.
    fn copy(&self) -> Scene {
        self.clone()
    }

    fn __eq__(&self, other: &Scene) -> bool {
        self.inner == other.inner
    }

    fn __repr__(&self) -> String {
        format!(
            "ibrod.Scene('{}': {} rod(s), {}³ cells, {} steps)",
            self.key,
            self.inner.rod.len(),
            self.inner.domain.cells,
            self.inner.steps()
        )
    }
}

impl Scene {
    /// A rod of the scene by index (negative from the end) or by name.
    fn rod_index(&self, key: &Bound<'_, PyAny>) -> PyResult<usize> {
        let rods = &self.inner.rod;
        let n = rods.len();
        if let Ok(i) = key.extract::<isize>() {
            let j = if i < 0 { i + n as isize } else { i };
            return usize::try_from(j).ok().filter(|&j| j < n).ok_or_else(|| {
                pyo3::exceptions::PyIndexError::new_err(format!(
                    "rod {i}: the scene has {n} rod(s)"
                ))
            });
        }
        let name: String = key.extract()?;
        let names: Vec<String> = (0..n)
            .map(|i| rods[i].name.clone().unwrap_or_else(|| format!("rod{i}")))
            .collect();
        names.iter().position(|m| *m == name).ok_or_else(|| {
            pyo3::exceptions::PyKeyError::new_err(format!(
                "no rod named '{name}'; the rods are {}",
                names.join(", ")
            ))
        })
    }
}

/// The names of the scenes shipped with ibrod.
#[pyfunction]
pub fn builtins() -> Vec<&'static str> {
    scene::BUILTIN.iter().map(|(k, _)| *k).collect()
}
