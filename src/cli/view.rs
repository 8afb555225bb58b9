//! The commands that show what is there: render, movie, scenes, info.

use crate::scene::{BUILTIN, Scene};
use anyhow::Result;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct RenderArgs {
    /// The run directory.
    dir: PathBuf,
    /// Frame size WIDTHxHEIGHT.
    #[arg(long, default_value = "1280x640", value_parser = parse_size)]
    size: [u32; 2],
    /// Draw D¹ glyphs at the rod points.
    #[arg(long)]
    glyphs: bool,
    /// Azimuth of the oblique (right) view, degrees from −y towards +x.
    #[arg(long, default_value_t = 30.0, allow_hyphen_values = true)]
    azimuth: f64,
    /// Elevation of the oblique view, degrees (|elevation| ≤ 89).
    #[arg(long, default_value_t = 30.0, allow_hyphen_values = true)]
    elevation: f64,
    /// Where to write the PNGs (default: DIR/frames).
    #[arg(long)]
    out: Option<PathBuf>,
}

impl RenderArgs {
    pub fn exec(self) -> Result<()> {
        let n = crate::studies::movie::rerender(
            &self.dir,
            self.out.as_deref(),
            self.size,
            self.glyphs,
            (self.azimuth, self.elevation),
        )?;
        println!("ibrod: rendered {n} frames");
        Ok(())
    }
}

#[derive(clap::Args)]
pub struct MovieArgs {
    /// The run directory.
    dir: PathBuf,
    /// Frames per second.
    #[arg(long, default_value_t = 30, value_parser = clap::value_parser!(u32).range(1..=240))]
    fps: u32,
    /// Output file (default: DIR/movie.mp4).
    #[arg(long)]
    out: Option<PathBuf>,
}

impl MovieArgs {
    pub fn exec(self) -> Result<()> {
        let output = self.out.unwrap_or_else(|| self.dir.join("movie.mp4"));
        let ffmpeg = std::env::var("IBROD_FFMPEG").unwrap_or_else(|_| "ffmpeg".into());
        crate::studies::movie::encode(&self.dir.join("frames"), &output, self.fps, &ffmpeg)?;
        println!("ibrod: wrote {}", output.display());
        Ok(())
    }
}

fn parse_size(s: &str) -> Result<[u32; 2], String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("'{s}': expected WIDTHxHEIGHT, e.g. 1280x640"))?;
    let p = |v: &str| {
        v.trim()
            .parse::<u32>()
            .map_err(|_| format!("'{s}': {v} is not a pixel count"))
    };
    let size = [p(w)?, p(h)?];
    if size.iter().any(|&v| !(16..=8192).contains(&v)) {
        return Err(format!("'{s}': width and height must each be in 16..=8192"));
    }
    Ok(size)
}

pub fn scenes() {
    for (key, text) in BUILTIN {
        match Scene::from_toml(text, key) {
            Ok(s) => println!(
                "{key:<19} {:>4}³  n_r = {:<5} Δt = {:<8} end = {:<6} {}",
                s.domain.cells,
                s.rod.iter().map(|r| r.points).sum::<usize>(),
                s.time.dt,
                s.time.end,
                s.name
            ),
            Err(e) => println!("{key:<19} (invalid: {e})"),
        }
    }
}

pub fn info() {
    println!("ibrod {}", env!("CARGO_PKG_VERSION"));
    println!("backends:");
    println!(
        "  cpu   f64, rustfft/realfft, {} rayon threads (set RAYON_NUM_THREADS to change)",
        rayon::current_num_threads()
    );
    let adapters = crate::device::list_adapters();
    if adapters.is_empty() {
        println!("  gpu   unavailable: {}", crate::device::NO_ADAPTER_HELP);
        return;
    }
    println!(
        "  gpu   f32, wgpu; adapters (best first; --adapter NAME or IBROD_ADAPTER picks one):"
    );
    for a in adapters {
        println!("        {}", a.line());
        println!(
            "          max buffer {} MiB, max storage binding {} MiB, {} storage buffers/stage, \
             {} workgroups/dim, {} invocations/group, {} B workgroup memory, timestamps {}",
            a.max_buffer_size >> 20,
            a.max_storage_buffer_binding_size >> 20,
            a.max_storage_buffers_per_shader_stage,
            a.max_compute_workgroups_per_dimension,
            a.max_compute_invocations_per_workgroup,
            a.max_compute_workgroup_storage_size,
            if a.timestamp_queries { "yes" } else { "no" }
        );
        println!("          {}", grid_fit_line(&a));
    }
}

/// How the large GPU grids bind on adapter `a`: bytes per grid and the
/// z-slab split its binding limits need (the card's memory, which wgpu
/// does not report, is checked when a run allocates).
fn grid_fit_line(a: &crate::device::AdapterSummary) -> String {
    use crate::fluid::gpu::{kernels::GridBuffers, split::Split};
    let limit = a.max_storage_buffer_binding_size.min(a.max_buffer_size);
    let grids: Vec<String> = [256usize, 512, 1024]
        .iter()
        .map(|&n| {
            let bytes = GridBuffers::grid_bytes(n) as f64 / (1u64 << 30) as f64;
            match Split::plan(n, limit, a.max_storage_buffers_per_shader_stage, &a.name) {
                Ok(s) if s.parts == 1 => format!("{n}³ {bytes:.2} GiB whole"),
                Ok(s) => format!("{n}³ {bytes:.2} GiB in {} z-slabs", s.parts),
                Err(_) => match Split::fitting(n, limit) {
                    Ok(s) => format!(
                        "{n}³ {bytes:.2} GiB not bindable ({} z-slabs need {} storage buffers)",
                        s.parts,
                        s.storage_buffers_needed()
                    ),
                    Err(_) => format!("{n}³ {bytes:.2} GiB not bindable"),
                },
            }
        })
        .collect();
    format!(
        "grids ({:.1} B/cell at 512³): {}",
        GridBuffers::bytes_per_cell(512),
        grids.join(", ")
    )
}
