//! `ibrod.Simulation`, its rods, and `ibrod.run`: the library's run loop
//! (its checks, its step) behind Python, the state as numpy arrays.
//!
//! Every array handed out is a copy of the state at that moment (one copy,
//! into a buffer numpy then owns): stepping never changes an array already
//! given, and nothing is copied per step (`fluid_velocity()` copies the grid
//! only when called).

use crate::convert::{owned, read_vectors, triads, vectors};
use crate::scene::Scene;
use crate::signals::interruptible;
use crate::{SimulationError, error};
use glam::DVec3;
use ibrod::device::GpuContext;
use ibrod::fluid::gpu::fluid::FftKind;
use ibrod::fluid::{Backend, BackendKind, GpuOptions};
use ibrod::output::{checkpoint, frames, writers};
use ibrod::render::{self, Renderer};
use ibrod::run::{Ending, Outcome, Schedule, Simulation as Inner, checks};
use ibrod::session::Session;
use numpy::{PyArray, PyReadonlyArray2};
use pyo3::exceptions::{PyIndexError, PyKeyError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};
use std::path::{Path, PathBuf};

/// The backend `backend`, `adapter` and `fft` name, as `--backend`,
/// `--adapter` and `--fft` do.
fn backend(kind: &str, adapter: Option<String>, fft: Option<&str>) -> PyResult<Backend> {
    let kind = match kind {
        "auto" => BackendKind::Auto,
        "cpu" => BackendKind::Cpu,
        "gpu" => BackendKind::Gpu,
        other => {
            return Err(PyValueError::new_err(format!(
                "backend = '{other}': the backends are 'auto' (a hardware GPU if there is one, else the \
                 CPU), 'cpu' (the f64 oracle) and 'gpu' (also a software adapter)"
            )));
        }
    };
    let fft = match fft.unwrap_or("auto") {
        "auto" => FftKind::Auto,
        "stockham" => FftKind::Stockham,
        "vkfft" => FftKind::Vkfft,
        other => {
            return Err(PyValueError::new_err(format!(
                "fft = '{other}': the GPU FFTs are 'auto', 'stockham' (ibrod's own) and 'vkfft'"
            )));
        }
    };
    Ok(Backend {
        kind,
        gpu: GpuOptions {
            adapter,
            fft,
            ..Default::default()
        },
    })
}

/// The library's stop or failure as the exception a caller can catch.
fn ending(outcome: Outcome) -> PyResult<()> {
    match outcome.ending {
        Ending::Completed => Ok(()),
        // Only a signal handler stops a run from here, and its exception
        // is raised in its place.
        Ending::Interrupted(i) => Err(SimulationError::new_err(i.to_string())),
        Ending::Stopped(b) => Err(SimulationError::new_err(b.to_string())),
        Ending::Failed(e) => Err(error(e)),
    }
}

/// A device and the renderer drawing on it (the device must outlive it).
struct Drawing {
    renderer: Renderer,
    _ctx: GpuContext,
}

/// A simulation of a scene, stepped from Python: the same step, checks
/// (on the same diagnostic rows) and state as `ibrod run`, without its
/// output files.
#[pyclass(module = "ibrod", unsendable)]
pub struct Simulation {
    session: Session,
    drawing: Option<Drawing>,
}

impl Simulation {
    fn sim(&self) -> &Inner {
        &self.session.sim
    }

    /// The command line's checks on its diagnostic rows' schedule, so a
    /// run stops (or warns) at the step and for the reason `ibrod run`
    /// would, and costs what its steps cost; only the files are left out.
    fn wrap(mut sim: Inner, kind: BackendKind, key: &str) -> Simulation {
        sim.scene_key = key.to_string();
        // The end of a `step(n)` call is no end of the run: no extra row
        // there (a row's writhe is the dearest thing a step of `quick` does).
        let rows = Schedule {
            at_end: false,
            ..writers::row_schedule(&sim.scene)
        };
        let mut session = Session::detached_from(sim, kind, rows);
        session.runner.checks = checks::standard(None);
        Simulation {
            session,
            drawing: None,
        }
    }
}

#[pymethods]
impl Simulation {
    /// A simulation of `scene` at its initial state, the fluid at rest, on
    /// `backend`: "auto" (a hardware GPU if there is one, else the CPU),
    /// "cpu" (f64) or "gpu" (f32; a software adapter too); `adapter`
    /// picks a GPU by a part of its name, `fft` the GPU FFT.
    #[new]
    #[pyo3(signature = (scene, backend = "auto", adapter = None, fft = None))]
    fn new(
        scene: &Scene,
        backend: &str,
        adapter: Option<String>,
        fft: Option<&str>,
    ) -> PyResult<Simulation> {
        let b = self::backend(backend, adapter, fft)?;
        for w in scene.inner.warnings() {
            log::warn!(target: "ibrod", "{w}");
        }
        let fluid = scene.inner.open_fluid(&b).map_err(error)?;
        let sim = Inner::new(&scene.inner, fluid);
        Ok(Simulation::wrap(sim, b.kind, &scene.key))
    }

    /// Continue from a checkpoint: a file `Simulation.checkpoint` wrote, or
    /// a run directory (`ibrod run`'s, `ibrod.run`'s), whose newest intact
    /// checkpoint is taken. On the backend it ran on (f64 CPU or f32 GPU)
    /// the continuation is bitwise that of an uninterrupted run.
    #[staticmethod]
    #[pyo3(signature = (path, backend = "auto", adapter = None, fft = None))]
    fn resume(
        path: PathBuf,
        backend: &str,
        adapter: Option<String>,
        fft: Option<&str>,
    ) -> PyResult<Simulation> {
        let b = self::backend(backend, adapter, fft)?;
        let ck = if path.is_dir() {
            let (ck, notes) = checkpoint::read_newest(&path).map_err(error)?;
            for n in notes {
                log::warn!(target: "ibrod", "{n}");
            }
            ck
        } else {
            let bytes = std::fs::read(&path).map_err(|e| {
                SimulationError::new_err(format!("cannot read checkpoint {}: {e}", path.display()))
            })?;
            checkpoint::Checkpoint::decode(&bytes)
                .map_err(|e| error(e.context(format!("checkpoint {}", path.display()))))?
        };
        let saved = ck.header.precision;
        let fluid = ck.header.scene.open_fluid(&b).map_err(error)?;
        if fluid.precision() != saved {
            log::warn!(
                target: "ibrod",
                "the checkpoint holds {saved:?} fields and the {} backend {:?}; the continuation is not \
                 bitwise identical to an uninterrupted run",
                fluid.describe(),
                fluid.precision()
            );
        }
        let key = ck.header.scene_key.clone();
        let sim = Inner::from_checkpoint(ck, fluid).map_err(error)?;
        Ok(Simulation::wrap(sim, b.kind, &key))
    }

    /// Take `n` steps (default 1) with the GIL released. Ctrl-C raises
    /// KeyboardInterrupt after the step it came in; the state is then that
    /// of a whole number of steps. A state that stops being finite, a
    /// CFL number past the bound, or a failing backend raises
    /// `SimulationError` and leaves the last finite state.
    #[pyo3(signature = (n = 1))]
    fn step(&mut self, py: Python<'_>, n: u64) -> PyResult<()> {
        let end = self.sim().step.checked_add(n).ok_or_else(|| {
            PyValueError::new_err(format!("step({n}): past the largest step count"))
        })?;
        ibrod::scene::check_step_count(n, &format!("step({n})")).map_err(error)?;
        let s = &mut self.session;
        let outcome = interruptible(py, |control, poll| {
            s.runner
                .run(&mut s.sim, &mut s.info, end, control, &mut |_| poll())
        })?;
        ending(outcome)
    }

    /// Simulated time, s (steps × Δt).
    #[getter]
    fn time(&self) -> f64 {
        self.sim().time()
    }

    /// Steps taken.
    #[getter]
    fn steps(&self) -> u64 {
        self.sim().step
    }

    /// The scene this simulation runs (a copy).
    #[getter]
    fn scene(&self) -> Scene {
        Scene {
            key: self.sim().scene_key.clone(),
            inner: self.sim().scene.clone(),
            base: PathBuf::new(),
        }
    }

    /// The fluid backend, as run.json records it ("cpu (f64, 2 threads)").
    #[getter]
    fn backend(&self) -> String {
        self.sim().backend.describe()
    }

    /// The rods, in scene order; also by name: `sim.rods["ring"]`.
    #[getter]
    fn rods(slf: &Bound<'_, Self>) -> Rods {
        Rods {
            sim: slf.clone().unbind(),
        }
    }

    /// The fluid velocity uⁿ, cm/s, as an (N, N, N, 3) float64 array:
    /// `u[i, j, k]` is the velocity at the grid point (i h, j h, k h), axes
    /// x, y, z in that order. A copy of the grid, made on each call.
    fn fluid_velocity<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<Bound<'py, PyArray<f64, numpy::Ix4>>> {
        let sim = self.sim();
        let v = sim.backend.download_velocity().map_err(error)?;
        let n = sim.scene.domain.cells;
        let mut flat = vec![0.0; n * n * n * 3];
        // The backend's fields are x-fastest (i + n (j + n k)); numpy's
        // C order wants the last axis fastest.
        let mut at = 0;
        for i in 0..n {
            for j in 0..n {
                for k in 0..n {
                    let g = i + n * (j + n * k);
                    for c in 0..3 {
                        flat[at] = v.c[c][g];
                        at += 1;
                    }
                }
            }
        }
        Ok(owned(py, flat, [n, n, n, 3]))
    }

    /// The diagnostics.csv row of the present state, as a dict from the
    /// column name to its value (None where the file has an empty field).
    fn diagnostics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (k, v) in self.sim().diagnostics().columns() {
            match v {
                Some(x) if k == "step" => d.set_item(k, x as u64)?,
                Some(x) => d.set_item(k, x)?,
                None => d.set_item(k, py.None())?,
            }
        }
        Ok(d)
    }

    /// Write everything the next step needs to `path` (written whole or
    /// not at all); `Simulation.resume(path)` continues from it. External
    /// forces and torques are the caller's: they are not saved.
    fn checkpoint(&self, path: PathBuf) -> PyResult<()> {
        let bytes = self
            .sim()
            .checkpoint()
            .and_then(|ck| ck.encode())
            .map_err(error)?;
        ibrod::output::write_atomically(&path, |f| {
            use std::io::Write;
            f.write_all(&bytes)?;
            f.flush()?;
            f.get_ref().sync_all()?;
            Ok(())
        })
        .map_err(|e| error(e.context(format!("cannot write checkpoint {}", path.display()))))
    }

    /// The frame `ibrod run` would write now, as an (H, W, 4) uint8 RGBA
    /// array; `size` = (width, height), default the scene's
    /// `output.frame_size`. Needs a GPU adapter (a software one will do).
    #[pyo3(signature = (size = None))]
    fn render<'py>(
        &mut self,
        py: Python<'py>,
        size: Option<(u32, u32)>,
    ) -> PyResult<Bound<'py, PyArray<u8, numpy::Ix3>>> {
        let img = self.draw(size)?;
        let (w, h) = img.dimensions();
        let arr =
            numpy::ndarray::Array::from_shape_vec((h as usize, w as usize, 4), img.into_raw())
                .expect("an RGBA image holds 4 bytes a pixel");
        Ok(numpy::IntoPyArray::into_pyarray(arr, py))
    }

    /// The frame as PNG bytes, the file `ibrod run` writes (notebooks show
    /// a simulation through this).
    fn _repr_png_<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
        let img = self.draw(None)?;
        let png = render::encode_png(&img).map_err(error)?;
        Ok(PyBytes::new(py, &png))
    }

    fn __repr__(&self) -> String {
        let s = self.sim();
        format!(
            "ibrod.Simulation('{}' at step {}, t = {} s, on {})",
            s.scene_key,
            s.step,
            s.time(),
            s.backend.describe()
        )
    }
}

impl Simulation {
    fn draw(&mut self, size: Option<(u32, u32)>) -> PyResult<image::RgbaImage> {
        let [dw, dh] = self.session.sim.scene.output.frame_size;
        let (w, h) = size.unwrap_or((dw, dh));
        if !(16..=8192).contains(&w) || !(16..=8192).contains(&h) {
            return Err(PyValueError::new_err(format!(
                "size = ({w}, {h}): width and height must be 16 to 8192 pixels"
            )));
        }
        if self
            .drawing
            .as_ref()
            .is_none_or(|d| d.renderer.size() != (w, h))
        {
            let ctx = frames::render_context().map_err(error)?;
            let renderer = Renderer::new(&ctx, w, h).map_err(error)?;
            self.drawing = Some(Drawing {
                renderer,
                _ctx: ctx,
            });
        }
        let frame = frames::frame_of(&self.session.sim, false);
        let d = self.drawing.as_mut().expect("opened above");
        d.renderer.render(&frame).map_err(error)
    }
}

/// The rods of a simulation, in scene order, by index or by name.
#[pyclass(module = "ibrod", unsendable)]
pub struct Rods {
    sim: Py<Simulation>,
}

#[derive(FromPyObject)]
enum RodKey {
    Index(isize),
    Name(String),
}

#[pymethods]
impl Rods {
    fn __len__(&self, py: Python<'_>) -> usize {
        self.sim.borrow(py).sim().rods.len()
    }

    fn __getitem__(&self, py: Python<'_>, key: RodKey) -> PyResult<Rod> {
        let s = self.sim.borrow(py);
        let rods = &s.sim().rods;
        let index = match key {
            RodKey::Index(i) => {
                let n = rods.len() as isize;
                let j = if i < 0 { i + n } else { i };
                if !(0..n).contains(&j) {
                    return Err(PyIndexError::new_err(format!(
                        "rod {i}: the scene has {n} rod(s)"
                    )));
                }
                j as usize
            }
            RodKey::Name(name) => rods.iter().position(|r| r.name == name).ok_or_else(|| {
                let names: Vec<&str> = rods.iter().map(|r| r.name.as_str()).collect();
                PyKeyError::new_err(format!(
                    "no rod named '{name}'; the rods are {}",
                    names.join(", ")
                ))
            })?,
        };
        Ok(Rod {
            sim: self.sim.clone_ref(py),
            index,
        })
    }

    fn __iter__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let n = self.__len__(py);
        let rods = (0..n)
            .map(|index| Rod {
                sim: self.sim.clone_ref(py),
                index,
            })
            .collect::<Vec<_>>();
        pyo3::types::PyList::new(py, rods)?
            .try_iter()
            .map(|i| i.into_any())
    }

    /// The rods' names, in scene order.
    fn names(&self, py: Python<'_>) -> Vec<String> {
        let s = self.sim.borrow(py);
        s.sim().rods.iter().map(|r| r.name.clone()).collect()
    }
}

/// One rod of a simulation: its state as arrays (copies), and the loads
/// the caller puts on it.
#[pyclass(module = "ibrod", unsendable)]
pub struct Rod {
    sim: Py<Simulation>,
    index: usize,
}

impl Rod {
    fn with<T>(&self, py: Python<'_>, f: impl FnOnce(&ibrod::run::simulation::SimRod) -> T) -> T {
        let s = self.sim.borrow(py);
        f(&s.sim().rods[self.index])
    }

    /// Set (or clear, with None) one of the rod's external point loads.
    fn set_load(
        &self,
        py: Python<'_>,
        value: Option<&Bound<'_, PyAny>>,
        what: &str,
        slot: fn(&mut ibrod::run::simulation::SimRod) -> &mut Option<Vec<DVec3>>,
    ) -> PyResult<()> {
        let mut s = self.sim.borrow_mut(py);
        let r = &mut s.session.sim.rods[self.index];
        let n = r.rod.x.len();
        let v = match value {
            None => None,
            Some(v) if v.is_none() => None,
            Some(v) => {
                let a: PyReadonlyArray2<'_, f64> = v.extract().map_err(|_| {
                    PyTypeError::new_err(format!(
                        "{what}: a float64 array of shape ({n}, 3) is needed, or None to remove it"
                    ))
                })?;
                Some(read_vectors(&a, Some(n), what)?)
            }
        };
        *slot(r) = v;
        Ok(())
    }
}

#[pymethods]
impl Rod {
    #[getter]
    fn name(&self, py: Python<'_>) -> String {
        self.with(py, |r| r.name.clone())
    }

    /// Whether the last point joins the first.
    #[getter]
    fn closed(&self, py: Python<'_>) -> bool {
        self.with(py, |r| r.rod.closed)
    }

    /// Δs, the unstressed length per segment, cm.
    #[getter]
    fn ds(&self, py: Python<'_>) -> f64 {
        self.with(py, |r| r.rod.ds)
    }

    fn __len__(&self, py: Python<'_>) -> usize {
        self.with(py, |r| r.rod.x.len())
    }

    /// X_k, cm, (n, 3) float64 (unwrapped: a rod that crossed the periodic
    /// box is not folded back).
    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray<f64, numpy::Ix2>> {
        self.with(py, |r| vectors(py, &r.rod.x))
    }

    /// The triads, (n, 3, 3) float64: `triads[k, a]` is D^(a+1) at point k
    /// (D³ along the rod).
    #[getter]
    fn triads<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray<f64, numpy::Ix3>> {
        self.with(py, |r| triads(py, &r.rod.triad))
    }

    /// U_k, cm/s, (n, 3): the interpolated fluid velocity the last step
    /// moved the points with (zeros before the first step).
    #[getter]
    fn velocities<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray<f64, numpy::Ix2>> {
        self.with(py, |r| last_or_zeros(py, &r.last_velocity.u, r.rod.x.len()))
    }

    /// W_k, rad/s, (n, 3): the interpolated angular velocity the last step
    /// turned the triads with (zeros before the first step).
    #[getter]
    fn angular_velocities<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray<f64, numpy::Ix2>> {
        self.with(py, |r| last_or_zeros(py, &r.last_velocity.w, r.rod.x.len()))
    }

    /// External point forces F_k, dyne, (n, 3), applied every step until
    /// changed (as the density F_k/Δs, as a clamp's force is); None: none.
    #[getter]
    fn get_external_force<'py>(
        &self,
        py: Python<'py>,
    ) -> Option<Bound<'py, PyArray<f64, numpy::Ix2>>> {
        self.with(py, |r| r.external_force.as_ref().map(|f| vectors(py, f)))
    }

    #[setter]
    fn set_external_force(&self, py: Python<'_>, value: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        self.set_load(py, value, "external_force", |r| &mut r.external_force)
    }

    /// External point torques N_k, dyne·cm, (n, 3), applied every step
    /// until changed; None: none.
    #[getter]
    fn get_external_torque<'py>(
        &self,
        py: Python<'py>,
    ) -> Option<Bound<'py, PyArray<f64, numpy::Ix2>>> {
        self.with(py, |r| r.external_torque.as_ref().map(|f| vectors(py, f)))
    }

    #[setter]
    fn set_external_torque(
        &self,
        py: Python<'_>,
        value: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        self.set_load(py, value, "external_torque", |r| &mut r.external_torque)
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        self.with(py, |r| {
            format!(
                "ibrod.Rod('{}', {} points, {})",
                r.name,
                r.rod.x.len(),
                if r.rod.closed { "closed" } else { "open" }
            )
        })
    }
}

fn last_or_zeros<'py>(
    py: Python<'py>,
    v: &[DVec3],
    n: usize,
) -> Bound<'py, PyArray<f64, numpy::Ix2>> {
    if v.len() == n {
        vectors(py, v)
    } else {
        vectors(py, &vec![DVec3::ZERO; n])
    }
}

/// Run `scene` exactly as `ibrod run` does, into `out`: the same files
/// (diagnostics, rod snapshots, frames, checkpoints, run.json). `steps` or
/// `end` (s) end it early; `force` writes into a non-empty folder. Ctrl-C
/// stops it with a checkpoint (`ibrod resume OUT` continues) and raises
/// KeyboardInterrupt. Returns the run's record (run.json) as a dict.
#[pyfunction]
#[pyo3(signature = (scene, out, backend = "auto", adapter = None, fft = None, steps = None, end = None, force = false))]
#[allow(clippy::too_many_arguments)]
pub fn run<'py>(
    py: Python<'py>,
    scene: &Scene,
    out: PathBuf,
    backend: &str,
    adapter: Option<String>,
    fft: Option<&str>,
    steps: Option<u64>,
    end: Option<f64>,
    force: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let b = self::backend(backend, adapter, fft)?;
    let s = &scene.inner;
    let n = match (steps, end) {
        (Some(_), Some(_)) => {
            return Err(PyValueError::new_err("give steps or end, not both"));
        }
        (Some(n), None) => {
            ibrod::scene::check_step_count(n, &format!("steps = {n}")).map_err(error)?;
            n
        }
        (None, Some(t)) => {
            if !(t.is_finite() && t > 0.0) {
                return Err(PyValueError::new_err(format!(
                    "end = {t}: must be a finite time > 0 s"
                )));
            }
            let n = ibrod::scene::steps_for(t, s.time.dt);
            ibrod::scene::check_step_count(n, &format!("end = {t} with time.dt = {} s", s.time.dt))
                .map_err(error)?;
            n
        }
        (None, None) => s.steps(),
    };
    for w in s.warnings() {
        log::warn!(target: "ibrod", "{w}");
    }
    let mut session = Session::create(&scene.key, s, &b, n, &out, force).map_err(error)?;
    log::info!(
        target: "ibrod",
        "scene '{}' ({}), {n} steps on {}, writing to {}",
        scene.key,
        s.name,
        session.sim.backend.describe(),
        out.display()
    );
    let outcome = interruptible(py, |control, poll| session.run(control, &mut |_| poll()))?;
    let unwritten = outcome.unwritten.clone();
    ending(outcome)?;
    if !unwritten.is_empty() {
        return Err(SimulationError::new_err(format!(
            "the run completed but these outputs could not be written: {}",
            unwritten.join("; ")
        )));
    }
    run_json(py, &out)
}

/// The run's record, run.json, as a dict.
fn run_json<'py>(py: Python<'py>, out: &Path) -> PyResult<Bound<'py, PyAny>> {
    let text = std::fs::read_to_string(out.join("run.json")).map_err(|e| {
        SimulationError::new_err(format!(
            "cannot read {}: {e}",
            out.join("run.json").display()
        ))
    })?;
    let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| {
        SimulationError::new_err(format!("{}: {e}", out.join("run.json").display()))
    })?;
    crate::convert::to_py(py, &v)
}

/// The GPU adapters wgpu finds (software ones such as lavapipe included),
/// each a dict of its name, backend, device type, driver and limits.
#[pyfunction]
pub fn adapters<'py>(py: Python<'py>) -> PyResult<Vec<Bound<'py, PyAny>>> {
    ibrod::device::list_adapters()
        .iter()
        .map(|a| {
            let v = serde_json::to_value(a).map_err(|e| SimulationError::new_err(e.to_string()))?;
            crate::convert::to_py(py, &v)
        })
        .collect()
}
