//! Scene files: TOML, one scene per file, CGS units (README, "Scene files").
//!
//! Parsing rejects unknown keys; [`Scene::validate`] rejects every value
//! outside its range before any work starts, naming the key, the value and
//! the allowed range. All problems are reported at once so a user fixes a
//! file in one pass.

use crate::fluid::Grid;
use crate::rod::{Material, TwistedRing};
use glam::DVec3;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::path::Path;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    pub name: String,
    pub domain: Domain,
    pub fluid: Fluid,
    pub time: Time,
    pub rod: Vec<RodSpec>,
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
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fluid {
    /// ρ, g/cm³.
    pub density: f64,
    /// μ, g/(cm·s).
    pub viscosity: f64,
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Time {
    /// Δt, s.
    pub dt: f64,
    /// Simulated end time, s.
    pub end: f64,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Shape {
    #[serde(rename = "twisted-ring")]
    TwistedRing,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RodSpec {
    pub shape: Shape,
    /// Unstressed radius r0, cm.
    pub radius: f64,
    /// Number of rod points l (n_r in the paper).
    pub points: usize,
    /// Intrinsic twist p (full turns of D¹ about the ring).
    pub twists: i32,
    /// ε of (21)-(22).
    pub perturbation: f64,
    /// a = a1 = a2, dyne·cm².
    pub bend_modulus: f64,
    /// a3, dyne·cm².
    pub twist_modulus: f64,
    /// b1 = b2, dyne.
    pub shear_modulus: f64,
    /// b3, dyne.
    pub stretch_modulus: f64,
    /// Ring centre, cm. Default: the box centre.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub center: Option<[f64; 3]>,
    /// Physical width c of δ_c (36), cm. Default: h.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub delta_width: Option<f64>,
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
    ("fig8a", include_str!("../assets/scenes/fig8a.toml")),
    ("fig8b", include_str!("../assets/scenes/fig8b.toml")),
    ("fig8c", include_str!("../assets/scenes/fig8c.toml")),
    ("fig8d", include_str!("../assets/scenes/fig8d.toml")),
    ("fig9", include_str!("../assets/scenes/fig9.toml")),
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

impl Scene {
    /// Parse and validate TOML text. `source_name` names the file in errors.
    pub fn from_toml(text: &str, source_name: &str) -> Result<Scene, SceneError> {
        let scene: Scene = toml::from_str(text).map_err(|e| SceneError {
            source_name: source_name.to_string(),
            problems: vec![e.to_string().trim_end().replace('\n', "\n    ")],
        })?;
        scene.validate().map_err(|problems| SceneError {
            source_name: source_name.to_string(),
            problems,
        })?;
        Ok(scene)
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
        if !path.exists() {
            let names: Vec<&str> = BUILTIN.iter().map(|(k, _)| *k).collect();
            anyhow::bail!(
                "no scene named '{name_or_path}': it is neither a built-in scene ({}) nor an existing file",
                names.join(", ")
            );
        }
        let text = std::fs::read_to_string(path)
            .map_err(|e| anyhow::anyhow!("cannot read scene file {}: {e}", path.display()))?;
        let key = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "scene".into());
        Ok((key, Scene::from_toml(&text, &path.display().to_string())?))
    }

    pub fn grid(&self) -> Grid {
        Grid::new(self.domain.cells, self.domain.length)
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
        for r in &mut s.rod {
            r.center.get_or_insert(centre);
            r.delta_width.get_or_insert(h);
        }
        s
    }

    /// Check every value; return one message per problem.
    pub fn validate(&self) -> Result<(), Vec<String>> {
        let mut p = Vec::new();
        let d = &self.domain;
        positive(&mut p, "domain.length", d.length);
        if !(d.cells.is_power_of_two() && (8..=1024).contains(&d.cells)) {
            p.push(format!(
                "domain.cells = {}: must be a power of two in 8..=1024",
                d.cells
            ));
        }
        positive(&mut p, "fluid.density", self.fluid.density);
        positive(&mut p, "fluid.viscosity", self.fluid.viscosity);
        positive(&mut p, "time.dt", self.time.dt);
        positive(&mut p, "time.end", self.time.end);
        if self.time.dt > 0.0 && self.time.end > 0.0 && self.time.end < self.time.dt {
            p.push(format!(
                "time.end = {}: must be at least time.dt = {}",
                self.time.end, self.time.dt
            ));
        }
        let [fw, fh] = self.output.frame_size;
        if !((16..=8192).contains(&fw) && (16..=8192).contains(&fh)) {
            p.push(format!("output.frame_size = [{fw}, {fh}]: width and height must each be in 16..=8192 pixels"));
        }
        if self.output.tracers > 100_000 {
            p.push(format!(
                "output.tracers = {}: must be at most 100000",
                self.output.tracers
            ));
        }
        if self.output.diagnostics_every == 0 {
            p.push(
                "output.diagnostics_every = 0: must be at least 1 (steps between diagnostics rows)"
                    .into(),
            );
        }
        match self.rod.len() {
            0 => p.push("[[rod]]: the scene has no rod; add one [[rod]] table".into()),
            1 => {}
            n => p.push(format!(
                "[[rod]]: {n} rods given; this version simulates exactly one rod per scene"
            )),
        }
        let h = if d.length > 0.0 && d.cells > 0 {
            d.length / d.cells as f64
        } else {
            f64::NAN
        };
        for (i, r) in self.rod.iter().enumerate() {
            validate_rod(&mut p, &format!("rod[{i}]"), r, d.length, h);
        }
        if p.is_empty() { Ok(()) } else { Err(p) }
    }

    /// The material and shape of rod `i` (the scene must be valid).
    pub fn rod_setup(&self, i: usize) -> (TwistedRing, Material, f64) {
        let r = &self.resolved().rod[i];
        let m = Material::isotropic(
            r.bend_modulus,
            r.twist_modulus,
            r.shear_modulus,
            r.stretch_modulus,
        );
        let ring = TwistedRing {
            radius: r.radius,
            points: r.points,
            twists: r.twists,
            perturbation: r.perturbation,
            center: DVec3::from_array(r.center.expect("resolved")),
        };
        (ring, m, r.delta_width.expect("resolved"))
    }

    /// Warnings that do not stop a run but that a user should see.
    pub fn warnings(&self) -> Vec<String> {
        let mut w = Vec::new();
        let h = self.grid().h();
        for (i, r) in self.resolved().rod.iter().enumerate() {
            let c = r.delta_width.unwrap_or(h);
            if (c / h - 0.5).abs() < 1e-9 {
                w.push(format!(
                    "rod[{i}].delta_width = h/2: the 2-point δ does not satisfy the moment identities (37)-(38), \
                     so total force and torque are transferred only approximately"
                ));
            }
            let ds = 2.0 * std::f64::consts::PI * r.radius / r.points as f64;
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

pub fn steps_for(end: f64, dt: f64) -> u64 {
    // A relative slack so end = 300, dt = 0.01 is 30000 steps, not 30001.
    ((end / dt) * (1.0 - 1e-12)).ceil().max(0.0) as u64
}

fn positive(p: &mut Vec<String>, key: &str, v: f64) {
    if !(v.is_finite() && v > 0.0) {
        p.push(format!("{key} = {v}: must be a finite number > 0"));
    }
}

fn validate_rod(p: &mut Vec<String>, key: &str, r: &RodSpec, box_len: f64, h: f64) {
    positive(p, &format!("{key}.radius"), r.radius);
    positive(p, &format!("{key}.bend_modulus"), r.bend_modulus);
    positive(p, &format!("{key}.twist_modulus"), r.twist_modulus);
    positive(p, &format!("{key}.shear_modulus"), r.shear_modulus);
    positive(p, &format!("{key}.stretch_modulus"), r.stretch_modulus);
    if r.points < 8 {
        p.push(format!("{key}.points = {}: must be at least 8", r.points));
    }
    if r.points > 1_000_000 {
        p.push(format!(
            "{key}.points = {}: must be at most 1000000",
            r.points
        ));
    }
    if !r.perturbation.is_finite() {
        p.push(format!(
            "{key}.perturbation = {}: must be a finite number",
            r.perturbation
        ));
    }
    if let Some(c) = r.center
        && c.iter().any(|v| !v.is_finite())
    {
        p.push(format!(
            "{key}.center = {c:?}: every component must be finite"
        ));
    }
    let c = r.delta_width.unwrap_or(h);
    if let Some(cw) = r.delta_width {
        positive(p, &format!("{key}.delta_width"), cw);
    }
    if c > 0.0 && h > 0.0 && h.is_finite() {
        let ratio = c / h;
        let integer = ratio >= 1.0 - 1e-9 && (ratio - ratio.round()).abs() < 1e-9 * ratio.max(1.0);
        let half = (ratio - 0.5).abs() < 1e-9;
        if !(integer || half) {
            p.push(format!(
                "{key}.delta_width = {c}: c/h = {ratio:.6} with h = {h}; c/h must be a positive integer or 1/2 \
                 (try {} or {})",
                h * ratio.floor().max(1.0),
                h * ratio.ceil().max(1.0)
            ));
        } else if 4.0 * ratio > 64.0 {
            p.push(format!(
                "{key}.delta_width = {c}: the δ support would be {} points wide; at most 64",
                4.0 * ratio
            ));
        }
    }
    if r.radius > 0.0 && box_len > 0.0 && c > 0.0 {
        // The ring plus its δ support must not touch its own periodic image.
        let extent = 2.0 * r.radius + 4.0 * c;
        if extent >= box_len {
            p.push(format!(
                "{key}.radius = {}: the ring with its δ support spans {extent} cm, which does not fit in the \
                 box of domain.length = {box_len} cm (need 2·radius + 4·delta_width < length)",
                r.radius
            ));
        }
    }
    // (19): the tilt β of D³ exists only when |sin β| < 1.
    if r.radius > 0.0 && r.stretch_modulus > 0.0 {
        let denom = r.stretch_modulus * r.radius * r.radius + r.twist_modulus - r.bend_modulus;
        let sin_beta = -r.twist_modulus * r.twists as f64 / denom;
        if !(denom > 0.0 && sin_beta.abs() < 1.0) {
            p.push(format!(
                "{key}.twists = {}: the twisted-ring equilibrium (19) needs |a3 p / (b r0² + a3 - a)| < 1 with \
                 b r0² + a3 - a > 0; here it is {sin_beta:.4} (raise stretch_modulus or lower twists)",
                r.twists
            ));
        }
    }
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
