//! Scene files: TOML, one scene per file, CGS units (README, "Scene files").
//!
//! Parsing rejects unknown keys, wrong types and wrong array lengths;
//! [`Scene::validate`] rejects every value outside its range before any work
//! starts, naming the key, the value and the allowed range. All problems are
//! reported at once so a user fixes a file in one pass. What is echoed back
//! is capped and escaped, numbers are printed short.

use crate::fluid::Precision;
use crate::fluid::delta::KernelShape;
use crate::fluid::{Advection, Grid};
use crate::rod::Rod;
use crate::rod::drive::Drive;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::io::Read;
use std::path::Path;

mod checks;
mod contact;
pub mod keys;
mod parse;
mod rod;
mod text;
mod thermal;
mod walk;
mod write;

pub use contact::ContactSpec;
pub use rod::ROD_HEADER;
pub use rod::{
    ClampAt, ClampSpec, FileSpec, HelixSpec, Intrinsic, RingSpec, RodData, RodEnd, RodSpec, Shape,
    ShapeSpec, StraightSpec,
};
pub use text::{approx, num};
pub use thermal::{Integrator, ThermalSpec};

/// `s` escaped and capped for an error message (what scene errors echo).
pub(crate) fn text_echo(s: &str) -> String {
    text::echo(s, 120)
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    pub name: String,
    pub domain: Domain,
    pub fluid: Fluid,
    pub time: Time,
    pub rod: Vec<RodSpec>,
    /// Steric contact between every rod (`[contact]`); None: rods pass
    /// through each other as the discrete IB rod can.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contact: Option<ContactSpec>,
    /// Thermal fluctuations (`[thermal]`); None: a deterministic fluid.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub thermal: Option<ThermalSpec>,
    #[serde(default)]
    pub output: Output,
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Domain {
    /// Edge of the periodic cube, cm.
    pub length: f64,
    /// Grid points per direction.
    pub cells: usize,
    /// φ of the δ kernel (36): the paper's 4-point φ (default) or the hat,
    /// which keeps (37)-(38) at c = h/2 (docs/numerics.md §18).
    #[serde(default, skip_serializing_if = "KernelShape::is_four_point")]
    pub delta_kernel: KernelShape,
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fluid {
    /// ρ, g/cm³.
    pub density: f64,
    /// μ, g/(cm·s).
    pub viscosity: f64,
    /// The form of ρ (u·∇) u in (57): the paper's upwind unless a scene says.
    #[serde(default, skip_serializing_if = "Advection::is_upwind")]
    pub advection: Advection,
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Time {
    /// Δt, s.
    pub dt: f64,
    /// Simulated end time, s.
    pub end: f64,
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Output {
    /// Steps between rows of diagnostics.csv (≥ 1).
    #[serde(default = "default_diagnostics_every")]
    pub diagnostics_every: u64,
    /// Steps between rod snapshots; 0 writes none.
    #[serde(default = "default_rod_every")]
    pub rod_every: u64,
    /// Steps between rendered PNG frames; 0 (default) renders none.
    #[serde(default)]
    pub frames_every: u64,
    /// Frame size in pixels, [width, height].
    #[serde(default = "default_frame_size")]
    pub frame_size: [u32; 2],
    /// Fluid markers seeded near the rod and advected with the
    /// interpolated velocity; 0 (default) for none.
    #[serde(default)]
    pub tracers: usize,
    /// Steps between fluid velocity/vorticity snapshots (.vti); 0: none.
    #[serde(default)]
    pub fields_every: u64,
    /// Steps between checkpoints (the last two are kept); 0: none.
    #[serde(default)]
    pub checkpoint_every: u64,
    /// How a row gets a closed rod's writhe. Left out of the serialized
    /// scene at its default, so run.json and the scene hash of every scene
    /// that does not set it stay what they were.
    #[serde(default, skip_serializing_if = "WritheMethod::is_auto")]
    pub writhe: WritheMethod,
}

/// `output.writhe`: the writhe of a closed rod in each diagnostics row.
/// Open rods have no Lk and always take the exact sum.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum WritheMethod {
    /// Exact up to [`WritheMethod::EXACT_UP_TO`] points, link above: every
    /// scene that could run before the link method existed keeps its
    /// exact sum, bit for bit, and longer closed rods become possible.
    #[default]
    #[serde(rename = "auto")]
    Auto,
    /// The exact O(l²) Gauss sum (`rod::topology::writhe`).
    #[serde(rename = "exact")]
    Exact,
    /// Wr = Lk − Tw with Lk the exact integer of `rod::linking::link`, O(l).
    #[serde(rename = "link")]
    Link,
}

impl WritheMethod {
    pub const NAMES: &'static str = "\"auto\" (default), \"exact\" or \"link\"";

    /// Under "auto", closed rods of up to this many points take the exact
    /// sum: the point cap before the link method, so no scene that ran
    /// before changes.
    pub const EXACT_UP_TO: usize = 20_000;

    pub fn is_auto(&self) -> bool {
        *self == WritheMethod::Auto
    }

    pub fn name(&self) -> &'static str {
        match self {
            WritheMethod::Auto => "auto",
            WritheMethod::Exact => "exact",
            WritheMethod::Link => "link",
        }
    }

    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "auto" => Some(WritheMethod::Auto),
            "exact" => Some(WritheMethod::Exact),
            "link" => Some(WritheMethod::Link),
            _ => None,
        }
    }

    /// Whether a rod of `points` points, closed or not, gets Wr = Lk − Tw.
    pub fn uses_link(&self, points: usize, closed: bool) -> bool {
        closed
            && match self {
                WritheMethod::Auto => points > Self::EXACT_UP_TO,
                WritheMethod::Exact => false,
                WritheMethod::Link => true,
            }
    }
}

fn default_diagnostics_every() -> u64 {
    10
}
fn default_rod_every() -> u64 {
    100
}
fn default_frame_size() -> [u32; 2] {
    [1280, 640]
}

impl Default for Output {
    fn default() -> Self {
        Output {
            diagnostics_every: default_diagnostics_every(),
            rod_every: default_rod_every(),
            frames_every: 0,
            frame_size: default_frame_size(),
            tracers: 0,
            fields_every: 0,
            checkpoint_every: 0,
            writhe: WritheMethod::Auto,
        }
    }
}

/// Every problem found in a scene, one line each.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub struct SceneError {
    pub source_name: String,
    pub problems: Vec<String>,
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "scene {} is invalid:", self.source_name)?;
        for p in &self.problems {
            writeln!(f, "  - {p}")?;
        }
        Ok(())
    }
}

/// Scenes shipped in the binary so they work from any directory.
pub const BUILTIN: &[(&str, &str)] = &[
    ("quick", include_str!("../assets/scenes/quick.toml")),
    ("fig3", include_str!("../assets/scenes/fig3.toml")),
    ("fig4", include_str!("../assets/scenes/fig4.toml")),
    ("fig5", include_str!("../assets/scenes/fig5.toml")),
    ("fig6", include_str!("../assets/scenes/fig6.toml")),
    (
        "fig6-contact",
        include_str!("../assets/scenes/fig6-contact.toml"),
    ),
    (
        "fig6-clover",
        include_str!("../assets/scenes/fig6-clover.toml"),
    ),
    ("fig8a", include_str!("../assets/scenes/fig8a.toml")),
    ("fig8b", include_str!("../assets/scenes/fig8b.toml")),
    ("fig8c", include_str!("../assets/scenes/fig8c.toml")),
    ("fig8d", include_str!("../assets/scenes/fig8d.toml")),
    ("fig9", include_str!("../assets/scenes/fig9.toml")),
    (
        "fig9-crossing",
        include_str!("../assets/scenes/fig9-crossing.toml"),
    ),
    (
        "fig9-contact",
        include_str!("../assets/scenes/fig9-contact.toml"),
    ),
    (
        "helix-rest",
        include_str!("../assets/scenes/helix-rest.toml"),
    ),
    (
        "twist-release",
        include_str!("../assets/scenes/twist-release.toml"),
    ),
    ("curl", include_str!("../assets/scenes/curl.toml")),
    ("two-rings", include_str!("../assets/scenes/two-rings.toml")),
    ("collide", include_str!("../assets/scenes/collide.toml")),
    (
        "plectoneme",
        include_str!("../assets/scenes/plectoneme.toml"),
    ),
    ("whirl", include_str!("../assets/scenes/whirl.toml")),
    (
        "brownian-rod",
        include_str!("../assets/scenes/brownian-rod.toml"),
    ),
    ("dna-ring", include_str!("../assets/scenes/dna-ring.toml")),
    ("flagellum", include_str!("../assets/scenes/flagellum.toml")),
    (
        "sediment-broadside",
        include_str!("../assets/scenes/sediment-broadside.toml"),
    ),
    (
        "sediment-endon",
        include_str!("../assets/scenes/sediment-endon.toml"),
    ),
    (
        "sediment-flexible",
        include_str!("../assets/scenes/sediment-flexible.toml"),
    ),
    (
        "converge-32",
        include_str!("../assets/scenes/converge-32.toml"),
    ),
    (
        "converge-64",
        include_str!("../assets/scenes/converge-64.toml"),
    ),
    (
        "converge-128",
        include_str!("../assets/scenes/converge-128.toml"),
    ),
    (
        "converge-256",
        include_str!("../assets/scenes/converge-256.toml"),
    ),
];

/// Largest scene file read: real scenes are a few hundred bytes, and a
/// bounded read keeps `/dev/zero` or a stray binary from exhausting memory.
pub const MAX_SCENE_BYTES: usize = 1 << 20;

/// Most time steps one run may ask for: 10⁹ steps of even the smallest
/// 8³ grid take days, so more is a unit mistake (Δt in ms for s, say), and
/// it keeps step counters far from u64 saturation.
pub const MAX_STEPS: u64 = 1_000_000_000;

/// Problems listed in one message; the rest are counted.
const MAX_PROBLEMS: usize = 50;

fn too_large(len: usize) -> String {
    format!(
        "the scene is {} bytes or more, larger than the 1 MiB ({MAX_SCENE_BYTES} bytes) cap for scene files; \
         a scene is a small TOML text (see the built-in ones with `ibrod scenes`)",
        len
    )
}

/// Refuse a step count above [`MAX_STEPS`]. `what` says where the count came
/// from (e.g. "--steps 5000000000" or "--end 1e12 with time.dt = 0.01"),
/// so the message names what to change.
pub fn check_step_count(steps: u64, what: &str) -> anyhow::Result<()> {
    if steps > MAX_STEPS {
        let n = if steps == u64::MAX {
            "at least 1.8e19".to_string()
        } else {
            steps.to_string()
        };
        anyhow::bail!(
            "{what}: {n} steps is above the bound of {MAX_STEPS} steps per run; \
             ask for fewer steps (a shorter end time or a larger time.dt)"
        );
    }
    Ok(())
}

impl Scene {
    /// Parse and validate TOML text. `source_name` names the file in errors.
    ///
    /// Every syntax error the parser can get past, every unknown key, wrong
    /// type and wrong array length, and then every value problem of what
    /// could be read, all in one [`SceneError`].
    ///
    /// A `shape = "file"` rod's path is taken relative to the current
    /// directory; [`Scene::load`] takes it relative to the scene file.
    pub fn from_toml(text: &str, source_name: &str) -> Result<Scene, SceneError> {
        Scene::from_toml_in(text, source_name, Path::new(""))
    }

    /// [`Scene::from_toml`] with rod files relative to `base`.
    pub fn from_toml_in(text: &str, source_name: &str, base: &Path) -> Result<Scene, SceneError> {
        let err = |problems: Vec<String>| SceneError {
            source_name: text::echo(source_name, 200),
            problems,
        };
        if text.len() > MAX_SCENE_BYTES {
            return Err(err(vec![too_large(text.len())]));
        }
        let mut parsed = parse::parse(text);
        let mut problems = std::mem::take(&mut parsed.problems);
        for (i, r) in parsed.scene.rod.iter_mut().enumerate() {
            let key = format!("rod[{i}].path");
            let ShapeSpec::File(f) = &mut r.shape else {
                continue;
            };
            if parsed.broken.contains(&key) {
                continue;
            }
            match f.load(base) {
                Ok(points) => r.points = points,
                Err(why) => {
                    problems.push(format!("{key} = \"{}\": {why}", text::echo(&f.path, 120)));
                    parsed.broken.insert(key);
                }
            }
        }
        problems.extend(
            parsed
                .scene
                .problems()
                .into_iter()
                .filter(|p| !p.deps.iter().any(|d| parsed.broken.contains(d)))
                .map(|p| p.msg),
        );
        if problems.is_empty() {
            return Ok(parsed.scene);
        }
        if problems.len() > MAX_PROBLEMS {
            let more = problems.len() - MAX_PROBLEMS;
            problems.truncate(MAX_PROBLEMS);
            problems.push(format!("… and {more} more problems"));
        }
        Err(err(problems))
    }

    /// Parse and validate raw file contents: they must be UTF-8 and at most
    /// [`MAX_SCENE_BYTES`].
    pub fn from_bytes(bytes: &[u8], source_name: &str) -> Result<Scene, SceneError> {
        Scene::from_bytes_in(bytes, source_name, Path::new(""))
    }

    /// [`Scene::from_bytes`] with rod files relative to `base`.
    pub fn from_bytes_in(
        bytes: &[u8],
        source_name: &str,
        base: &Path,
    ) -> Result<Scene, SceneError> {
        let err = |p: String| SceneError {
            source_name: text::echo(source_name, 200),
            problems: vec![p],
        };
        if bytes.len() > MAX_SCENE_BYTES {
            return Err(err(too_large(bytes.len())));
        }
        match std::str::from_utf8(bytes) {
            Ok(t) => Scene::from_toml_in(t, source_name, base),
            Err(e) => {
                let off = e.valid_up_to();
                let (line, col) = text::line_col_bytes(bytes, off);
                Err(err(format!(
                    "not UTF-8 text: the first invalid byte (0x{:02X}) is at byte offset {off} \
                     (line {line}, byte {col} of the line); save the scene as UTF-8",
                    bytes[off]
                )))
            }
        }
    }

    /// A built-in scene by name, or a path to a TOML file.
    pub fn load(name_or_path: &str) -> anyhow::Result<(String, Scene)> {
        if let Some((key, text)) = BUILTIN.iter().find(|(k, _)| *k == name_or_path) {
            return Ok((
                key.to_string(),
                Scene::from_toml(text, &format!("built-in '{key}'"))?,
            ));
        }
        let path = Path::new(name_or_path);
        let shown = text::echo(&path.display().to_string(), 200);
        if !path.exists() {
            let names: Vec<&str> = BUILTIN.iter().map(|(k, _)| *k).collect();
            anyhow::bail!(
                "no scene named '{shown}': it is neither a built-in scene ({}) nor an existing file",
                names.join(", ")
            );
        }
        let bytes = read_capped(path)
            .map_err(|e| anyhow::anyhow!("cannot read scene file {shown}: {e}"))?;
        let key = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "scene".into());
        let base = path.parent().unwrap_or(Path::new(""));
        Ok((
            key,
            Scene::from_bytes_in(&bytes, &path.display().to_string(), base)?,
        ))
    }

    pub fn grid(&self) -> Grid {
        Grid::new(self.domain.cells, self.domain.length)
    }

    /// What the fluid backend is told of this scene.
    pub fn fluid_params(&self) -> crate::fluid::FluidParams {
        crate::fluid::FluidParams {
            grid: self.grid(),
            density: self.fluid.density,
            viscosity: self.fluid.viscosity,
            dt: self.time.dt,
            advection: self.fluid.advection,
            thermal: self.thermal(),
        }
    }

    /// The fluid backend this validated scene runs on, refused before
    /// anything is allocated where the backend's precision cannot hold it.
    pub fn open_fluid(
        &self,
        backend: &crate::fluid::Backend,
    ) -> anyhow::Result<Box<dyn crate::fluid::FluidBackend>> {
        crate::fluid::create(backend, self.fluid_params(), &|p| {
            self.validate_for_precision(p)
        })
    }

    /// Number of time steps to reach `time.end` (the last step may overshoot
    /// by less than one Δt).
    pub fn steps(&self) -> u64 {
        steps_for(self.time.end, self.time.dt)
    }

    /// The scene with every default filled in: what run.json records.
    pub fn resolved(&self) -> Scene {
        let mut s = self.clone();
        let h = self.grid().h();
        let centre = [self.domain.length / 2.0; 3];
        for (i, r) in s.rod.iter_mut().enumerate() {
            // A file rod without a centre keeps its points where the file
            // has them (box coordinates); one with a centre is moved there.
            if r.kind() != Shape::File {
                r.center.get_or_insert(centre);
            }
            r.delta_width.get_or_insert(h);
            r.name.get_or_insert_with(|| format!("rod{i}"));
        }
        if let Some(k) = self.default_contact_stiffness()
            && let Some(c) = &mut s.contact
        {
            c.stiffness.get_or_insert(k);
        }
        s
    }

    /// Check every value; return one message per problem.
    ///
    /// Includes the f64 bounds ([`Scene::validate_for_precision`] with
    /// `Precision::F64`): the rod is f64 on every backend.
    pub fn validate(&self) -> Result<(), Vec<String>> {
        let p: Vec<String> = self.problems().into_iter().map(|p| p.msg).collect();
        if p.is_empty() { Ok(()) } else { Err(p) }
    }

    /// Refuse a scene whose values, or the products a step forms from them
    /// (ρ/Δt, μ/h², moduli/Δs², force densities on the grid), do not fit
    /// precision `p` with a factor 10⁶ to spare at both ends. Call it on a
    /// valid scene once the backend, and so its precision, is known: f32 on
    /// the GPU holds far less than the f64 that [`Scene::validate`] checks.
    pub fn validate_for_precision(&self, p: Precision) -> anyhow::Result<()> {
        let problems: Vec<String> = self
            .precision_problems(p)
            .into_iter()
            .map(|p| format!("  - {}", p.msg))
            .collect();
        if problems.is_empty() {
            return Ok(());
        }
        anyhow::bail!(
            "scene '{}' cannot run in {}:\n{}",
            text::echo(&self.name, 80),
            checks::span_of(p).name,
            problems.join("\n")
        )
    }

    /// Every rod of a valid scene, built in its initial state.
    pub fn build_rods(&self) -> Vec<RodSetup> {
        (0..self.rod.len()).map(|i| self.build_rod(i)).collect()
    }

    /// Rod `i` of a valid scene in its initial state. A file rod whose rows
    /// were not read (a scene taken from a checkpoint) comes without points:
    /// the caller supplies the state.
    pub fn build_rod(&self, i: usize) -> RodSetup {
        let s = self.resolved();
        let r = &s.rod[i];
        let rod = r.build();
        let drive = r.drive(&rod);
        RodSetup {
            name: r.name.clone().expect("resolved"),
            rod,
            delta_width: r.delta_width.expect("resolved"),
            drive,
        }
    }

    /// Whether any rod is open (diagnostics then carry end-to-end columns).
    pub fn has_open_rods(&self) -> bool {
        self.rod.iter().any(|r| !r.is_closed())
    }

    /// Warnings that do not stop a run but that a user should see.
    pub fn warnings(&self) -> Vec<String> {
        let mut w = Vec::new();
        let h = self.grid().h();
        for (i, r) in self.resolved().rod.iter().enumerate() {
            let c = r.delta_width.unwrap_or(h);
            if (c / h - 0.5).abs() < 1e-9 {
                let moments = if self.domain.delta_kernel == crate::fluid::delta::KernelShape::Hat {
                    ""
                } else {
                    "; the 4-point φ there also breaks the moment identities (37)-(38), so total force and \
                     torque are transferred only approximately"
                };
                w.push(format!(
                    "rod[{i}].delta_width = h/2: a δ two nodes wide is not translation invariant, so the rod's \
                     drag changes with where it sits on the lattice (about 2× for rotation between a node and \
                     midway); use delta_width ≥ h for results that do not depend on the rod's placement{moments}"
                ));
            }
            let ds = r.ds();
            if ds > c {
                w.push(format!(
                    "rod[{i}]: Δs = {ds:.4} cm exceeds the δ width c = {c:.4} cm; the paper keeps Δs ≈ c/2 \
                     (use more points) or the rod may leak fluid through itself and self-cross"
                ));
            }
        }
        w
    }
}

/// One rod of a scene as built: its name, state and δ width.
#[derive(Clone, Debug, PartialEq)]
pub struct RodSetup {
    pub name: String,
    pub rod: Rod,
    pub delta_width: f64,
    /// Clamps, motors and body force; None for a free rod.
    pub drive: Option<Drive>,
}

/// Read at most [`MAX_SCENE_BYTES`] + 1 bytes: the size a file claims is not
/// trusted (`/dev/zero` and pipes claim 0).
fn read_capped(path: &Path) -> std::io::Result<Vec<u8>> {
    let f = std::fs::File::open(path)?;
    let mut bytes = Vec::new();
    f.take(MAX_SCENE_BYTES as u64 + 1).read_to_end(&mut bytes)?;
    Ok(bytes)
}

pub fn steps_for(end: f64, dt: f64) -> u64 {
    // A relative slack so end = 300, dt = 0.01 is 30000 steps, not 30001.
    ((end / dt) * (1.0 - 1e-12)).ceil().max(0.0) as u64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_scenes_are_valid() {
        for (k, text) in BUILTIN {
            Scene::from_toml(text, k).unwrap_or_else(|e| panic!("{e}"));
        }
    }

    #[test]
    fn steps_rounds_exact_ratios_down() {
        assert_eq!(steps_for(300.0, 0.01), 30000);
        assert_eq!(steps_for(1.0, 0.3), 4);
    }
}
