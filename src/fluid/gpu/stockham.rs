//! The project's own GPU FFT: per-axis line transforms with whole lines in
//! workgroup memory and Stockham autosort stages (radix 8, then one radix-4
//! or radix-2 stage for the rest of log2 of the length).
//!
//! Forward, per component: `FftRealX` (real_in → spectrum, real-to-complex
//! along x by the half-length trick, pre/post-processing fused into the
//! kernel), then `FftLines` along y and along z, in place in the spectrum.
//! Inverse: `FftLines` along z, then y (in place; the spectrum is
//! clobbered), then `FftRealX` (spectrum → real_out). Layouts are those of
//! `super::fft`. Twiddles are one f32 table e^{-2πi m/N}, m in 0..N,
//! computed in f64 on the host. No atomics: results are deterministic.

use super::fft::{FftBuffers, GpuFft, Stamps};
use super::shaders::{self, FFT_STAGES, Shader, bindings, grid_var, wgsl_file, wgsl_struct};
use super::split::{Split, Unit};
use crate::device::GpuContext;
use anyhow::{Result, bail};
use wgpu::util::DeviceExt;

/// Threads per workgroup in both kernels (`WG` in the shaders).
pub const WORKGROUP: u32 = 64;
/// Complex values per half of the workgroup ping-pong array (`HALF`).
pub const HALF: u32 = 1024;
/// Bytes of workgroup memory both kernels declare: 2 × HALF vec2<f32>.
const WORKGROUP_BYTES: u32 = 2 * HALF * 8;
const FFT_CONSTS: &[(&str, u32)] = &[("WG", WORKGROUP), ("HALF", HALF)];

wgsl_struct! {
    /// Uniform parameters shared by both kernels (`Params`).
    pub struct Params as Params {
        /// Line length L (power of two; M = N/2 for the x pass).
        pub len: u32,
        /// Lines per workgroup; batch × len ≤ HALF.
        pub batch: u32,
        /// Number of lines.
        pub lines: u32,
        /// N/2 + 1.
        pub nh: u32,
        /// Element stride along a line (FftLines only).
        pub stride: u32,
        /// Start offset per unit of l / nh (FftLines only).
        pub outer: u32,
        /// N / L: step through the twiddle table.
        pub tw_step: u32,
        /// 0 forward, 1 inverse.
        pub inverse: u32,
    }
}

/// Lines of length `len` one workgroup transforms: enough to give every
/// thread a butterfly in each radix-8 stage (batch × len ≥ 8 × WORKGROUP),
/// and, with `strided`, at least 4 (2 at len 512) adjacent lines so that
/// the strided loads of the y and z passes read 32-byte runs.
fn batch_for(len: u32, strided: bool) -> u32 {
    let b = (8 * WORKGROUP / len).max(1);
    if strided { b.max(4.min(HALF / len)) } else { b }
}

/// A workgroup grid of at least `groups` workgroups within `max_dim` per
/// dimension; the shaders form the linear index wid.x + wid.y nwg.x and mask
/// the excess.
pub(super) fn grid(groups: u32, max_dim: u32) -> (u32, u32) {
    if groups <= max_dim {
        (groups.max(1), 1)
    } else {
        let gy = groups.div_ceil(max_dim);
        (groups.div_ceil(gy), gy)
    }
}

/// The recorded dispatches of one kernel configuration.
pub(super) struct Pass {
    pub label: &'static str,
    pub pipeline: wgpu::ComputePipeline,
    /// One dispatch per bind group (the three components, or one for a
    /// fused pass over all three).
    pub groups: Vec<wgpu::BindGroup>,
    pub grid: (u32, u32),
}

impl Pass {
    pub(super) fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        stamps: Option<wgpu::ComputePassTimestampWrites<'_>>,
    ) {
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some(self.label),
            timestamp_writes: stamps,
        });
        pass.set_pipeline(&self.pipeline);
        for g in &self.groups {
            pass.set_bind_group(0, g, &[]);
            pass.dispatch_workgroups(self.grid.0, self.grid.1, 1);
        }
    }
}

/// Drives `shaders/fft_real_x.wgsl`: the x pass, real-to-complex (forward)
/// or complex-to-real (inverse), over the N² x-lines.
pub struct FftRealX;

bindings! {
    /// fft_real_x.wgsl's bindings: the real field read as pairs, and its
    /// half spectrum.
    pub struct FftRealXBindings {
        p: Uniform = 0,
        tw: Read = 1,
        real: ReadWrite = 2,
        spec: ReadWrite = 3,
    }
}

/// fft_real_x.wgsl, between a real field and its half spectrum.
pub const FFT_REAL_X: Shader = Shader::new(
    "fft_real_x",
    wgsl_file!("fft_real_x"),
    &[FFT_STAGES],
    FFT_CONSTS,
    &[Params::LAYOUT],
    FftRealXBindings::SLOTS,
)
.with_grid(&[
    grid_var("real", "vec2<f32>", Unit::RealPair),
    grid_var("spec", "vec2<f32>", Unit::Spectrum),
]);

impl FftRealX {
    pub(super) fn params(n: u32, inverse: bool) -> Params {
        let m = n / 2;
        Params {
            len: m,
            batch: batch_for(m, false),
            lines: n * n,
            nh: m + 1,
            stride: 0,
            outer: 0,
            tw_step: 2,
            inverse: inverse as u32,
        }
    }
}

/// Drives `shaders/fft_lines.wgsl`: complex length-N line FFTs along y or z
/// over the (N/2+1) N lines of a half spectrum, in place.
pub struct FftLines;

bindings! {
    /// fft_lines.wgsl's bindings: the half spectrum, transformed in place.
    pub struct FftLinesBindings {
        p: Uniform = 0,
        tw: Read = 1,
        data: ReadWrite = 2,
    }
}

/// fft_lines.wgsl, in place over one half spectrum.
pub const FFT_LINES: Shader = Shader::new(
    "fft_lines",
    wgsl_file!("fft_lines"),
    &[FFT_STAGES],
    FFT_CONSTS,
    &[Params::LAYOUT],
    FftLinesBindings::SLOTS,
)
.with_grid(&[grid_var("data", "vec2<f32>", Unit::Spectrum)]);

impl FftLines {
    /// `axis` 1 (y) or 2 (z). Lines are numbered l = m_x + (N/2+1) m_other,
    /// so the lines of one workgroup are adjacent in m_x.
    pub(super) fn params(n: u32, axis: usize, inverse: bool) -> Params {
        let nh = n / 2 + 1;
        let (stride, outer) = match axis {
            1 => (nh, nh * n),
            _ => (nh * n, nh),
        };
        Params {
            len: n,
            batch: batch_for(n, true),
            lines: nh * n,
            nh,
            stride,
            outer,
            tw_step: 1,
            inverse: inverse as u32,
        }
    }
}

/// The Stockham GPU FFT bound to one set of `FftBuffers`.
pub struct StockhamFft {
    n: usize,
    /// x, y, z passes.
    forward: [Pass; 3],
    /// z, y, x passes.
    inverse: [Pass; 3],
    /// Kept alive for the bind groups.
    _twiddles: wgpu::Buffer,
    _uniforms: Vec<wgpu::Buffer>,
}

impl StockhamFft {
    /// Smallest and largest supported grid sizes.
    pub const MIN_N: usize = 8;
    pub const MAX_N: usize = 1024;

    /// Compile the kernels and bind them to `bufs` for an N³ grid; N must be
    /// a power of two in 8..=1024. Fails, naming the limit, when the adapter
    /// cannot run the kernels or bind buffers of this size, and when a
    /// buffer is smaller than the layout needs.
    pub fn new(ctx: &GpuContext, n: usize, bufs: FftBuffers<'_>) -> Result<Self> {
        Self::with_grid_limit(ctx, n, bufs, u32::MAX)
    }

    /// As `new`, with at most `max_per_dim` workgroups per grid dimension
    /// (further capped by the adapter's limit): small values exercise the
    /// 2D dispatch that only N = 512 needs on real limits.
    pub fn with_grid_limit(
        ctx: &GpuContext,
        n: usize,
        bufs: FftBuffers<'_>,
        max_per_dim: u32,
    ) -> Result<Self> {
        if !n.is_power_of_two() || !(Self::MIN_N..=Self::MAX_N).contains(&n) {
            bail!(
                "the Stockham GPU FFT needs N a power of two in {}..={}, got N = {n}",
                Self::MIN_N,
                Self::MAX_N
            );
        }
        let l = &ctx.limits;
        let need = |what: &str, have: u64, want: u64| -> Result<()> {
            if have < want {
                bail!(
                    "the Stockham GPU FFT at N = {n} needs {what} >= {want}, but {} offers {have}",
                    ctx.summary.name
                );
            }
            Ok(())
        };
        need(
            "max_compute_workgroup_storage_size",
            l.max_compute_workgroup_storage_size.into(),
            WORKGROUP_BYTES.into(),
        )?;
        need(
            "max_compute_invocations_per_workgroup",
            l.max_compute_invocations_per_workgroup.into(),
            WORKGROUP.into(),
        )?;
        need(
            "max_compute_workgroup_size_x",
            l.max_compute_workgroup_size_x.into(),
            WORKGROUP.into(),
        )?;
        let split = Split {
            n: n as u32,
            parts: bufs.parts()?,
        };
        need(
            "max_storage_buffers_per_shader_stage",
            l.max_storage_buffers_per_shader_stage.into(),
            (2 * split.parts + 1).into(),
        )?;
        let (real_bytes, spec_bytes) = split.chunk_bytes();
        need(
            "max_storage_buffer_binding_size",
            l.max_storage_buffer_binding_size,
            real_bytes.max(spec_bytes),
        )?;
        for (name, set, want) in [
            ("real_in", &bufs.real_in, real_bytes),
            ("spectrum", &bufs.spectrum, spec_bytes),
            ("real_out", &bufs.real_out, real_bytes),
        ] {
            for (c, chunks) in set.iter().enumerate() {
                for b in chunks.iter() {
                    if b.size() < want {
                        bail!(
                            "FFT buffer {name}[{c}] has a chunk of {} bytes; N = {n} in {} parts needs {want}",
                            b.size(),
                            split.parts
                        );
                    }
                }
            }
        }

        let dev = &ctx.device;
        let tw: Vec<[f32; 2]> = (0..n)
            .map(|m| {
                let a = -2.0 * std::f64::consts::PI * m as f64 / n as f64;
                [a.cos() as f32, a.sin() as f32]
            })
            .collect();
        let twiddles = dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("fft twiddles"),
            contents: bytemuck::cast_slice(&tw),
            usage: wgpu::BufferUsages::STORAGE,
        });
        let x_shader = &FFT_REAL_X;
        let l_shader = &FFT_LINES;
        let x_pipe = shaders::pipeline_split(ctx, x_shader, split)?;
        let l_pipe = shaders::pipeline_split(ctx, l_shader, split)?;
        let max_dim = l
            .max_compute_workgroups_per_dimension
            .min(max_per_dim)
            .max(1);
        let n32 = n as u32;
        let mut uniforms = Vec::new();
        let mut uniform = |p: &Params| {
            let b = dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("fft params"),
                contents: bytemuck::bytes_of(p),
                usage: wgpu::BufferUsages::UNIFORM,
            });
            uniforms.push(b.clone());
            b
        };
        let mut x_pass = |label: &'static str, inverse: bool, real: &[&[wgpu::Buffer]; 3]| {
            let p = FftRealX::params(n32, inverse);
            let u = uniform(&p);
            let mut groups = Vec::new();
            for (&r, &spec) in real.iter().zip(&bufs.spectrum) {
                let extra = x_shader.chunk_entries(split, &[("real", r), ("spec", spec)])?;
                groups.push(
                    FftRealXBindings {
                        p: u.as_entire_binding(),
                        tw: twiddles.as_entire_binding(),
                        real: r[0].as_entire_binding(),
                        spec: spec[0].as_entire_binding(),
                    }
                    .bind_group_with(dev, "fft", &x_pipe, extra),
                );
            }
            Ok::<_, anyhow::Error>(Pass {
                label,
                groups,
                pipeline: x_pipe.clone(),
                grid: grid(p.lines.div_ceil(p.batch), max_dim),
            })
        };
        let x_fwd = x_pass("fft x forward", false, &bufs.real_in)?;
        let x_inv = x_pass("fft x inverse", true, &bufs.real_out)?;
        let mut line_pass = |label: &'static str, axis: usize, inverse: bool| {
            let p = FftLines::params(n32, axis, inverse);
            let u = uniform(&p);
            let mut groups = Vec::new();
            for &spec in &bufs.spectrum {
                let extra = l_shader.chunk_entries(split, &[("data", spec)])?;
                groups.push(
                    FftLinesBindings {
                        p: u.as_entire_binding(),
                        tw: twiddles.as_entire_binding(),
                        data: spec[0].as_entire_binding(),
                    }
                    .bind_group_with(dev, "fft", &l_pipe, extra),
                );
            }
            Ok::<_, anyhow::Error>(Pass {
                label,
                groups,
                pipeline: l_pipe.clone(),
                grid: grid(p.lines.div_ceil(p.batch), max_dim),
            })
        };
        let y_fwd = line_pass("fft y forward", 1, false)?;
        let z_fwd = line_pass("fft z forward", 2, false)?;
        let z_inv = line_pass("fft z inverse", 2, true)?;
        let y_inv = line_pass("fft y inverse", 1, true)?;
        ctx.check()?;
        Ok(StockhamFft {
            n,
            forward: [x_fwd, y_fwd, z_fwd],
            inverse: [z_inv, y_inv, x_inv],
            _twiddles: twiddles,
            _uniforms: uniforms,
        })
    }

    /// Grid size N.
    pub fn n(&self) -> usize {
        self.n
    }

    /// The twiddle table e^{-2πi m/N}, m in 0..N.
    pub fn twiddles(&self) -> &wgpu::Buffer {
        &self._twiddles
    }

    /// Some of the forward passes (0 x, 1 y, 2 z), for a step that runs
    /// the others fused with their neighbours (`super::fused`).
    pub fn encode_forward_passes(
        &self,
        passes: std::ops::Range<usize>,
        encoder: &mut wgpu::CommandEncoder,
        stamps: Option<Stamps<'_>>,
    ) {
        Self::encode(&self.forward[passes], encoder, stamps);
    }

    /// Some of the inverse passes (0 z, 1 y, 2 x).
    pub fn encode_inverse_passes(
        &self,
        passes: std::ops::Range<usize>,
        encoder: &mut wgpu::CommandEncoder,
        stamps: Option<Stamps<'_>>,
    ) {
        Self::encode(&self.inverse[passes], encoder, stamps);
    }

    fn encode(passes: &[Pass], encoder: &mut wgpu::CommandEncoder, stamps: Option<Stamps<'_>>) {
        let last = passes.len() - 1;
        for (i, p) in passes.iter().enumerate() {
            let tw = stamps.and_then(|s| {
                let begin = (i == 0).then_some(s.begin);
                let end = (i == last).then_some(s.end);
                (begin.is_some() || end.is_some()).then_some(wgpu::ComputePassTimestampWrites {
                    query_set: s.set,
                    beginning_of_pass_write_index: begin,
                    end_of_pass_write_index: end,
                })
            });
            p.record(encoder, tw);
        }
    }
}

impl GpuFft for StockhamFft {
    fn name(&self) -> &'static str {
        "stockham"
    }

    fn encode_forward(&self, encoder: &mut wgpu::CommandEncoder, stamps: Option<Stamps<'_>>) {
        Self::encode(&self.forward, encoder, stamps);
    }

    fn encode_inverse(&self, encoder: &mut wgpu::CommandEncoder, stamps: Option<Stamps<'_>>) {
        Self::encode(&self.inverse, encoder, stamps);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_covers_and_respects_the_limit() {
        assert_eq!(grid(10, 65535), (10, 1));
        for groups in [65535u32, 65536, 131584, 262144, 1 << 20] {
            let (gx, gy) = grid(groups, 65535);
            assert!(gx <= 65535 && gy <= 65535);
            assert!(gx as u64 * gy as u64 >= groups as u64);
        }
    }

    #[test]
    fn batches_fit_workgroup_memory() {
        for len in [4u32, 8, 16, 32, 64, 128, 256, 512, 1024] {
            for strided in [false, true] {
                let t = batch_for(len, strided) * len;
                assert!((8 * WORKGROUP..=HALF).contains(&t), "{len} {strided}");
            }
        }
    }
}
