//! GPU FFTs behind one small trait, so the step encoder does not know which
//! implementation runs (`--fft auto|stockham|vkfft`).
//!
//! Layouts (shared with the CPU oracle's real-space layout):
//! - real fields: N³ f32, x-fastest, `i + N (j + N k)`;
//! - half spectra: (N/2 + 1) N² complex f32 (`vec2<f32>`), m_x fastest,
//!   `m_x + (N/2 + 1) (m_y + N m_z)`, m_x in 0..=N/2.
//!
//! The implementations (`super::stockham`, `super::vkfft`) depend on this
//! module, never the reverse.

use crate::device::GpuContext;

/// The buffers one FFT plan is bound to: three components each, every
/// component as its z-slab chunks (one buffer unless the grid is split,
/// `super::split`).
pub struct FftBuffers<'a> {
    /// Forward input (N³ f32 each); may be overwritten by the forward pass.
    pub real_in: [&'a [wgpu::Buffer]; 3],
    /// Half spectra ((N/2+1) N² vec2<f32> each): forward output, inverse input
    /// (which the inverse may overwrite).
    pub spectrum: [&'a [wgpu::Buffer]; 3],
    /// Inverse output (N³ f32 each).
    pub real_out: [&'a [wgpu::Buffer]; 3],
}

impl FftBuffers<'_> {
    /// The chunks per component, the same for every buffer, or an error.
    pub fn parts(&self) -> anyhow::Result<u32> {
        let parts = self.real_in[0].len();
        for (name, set) in [
            ("real_in", &self.real_in),
            ("spectrum", &self.spectrum),
            ("real_out", &self.real_out),
        ] {
            for (c, chunks) in set.iter().enumerate() {
                anyhow::ensure!(
                    chunks.len() == parts && parts > 0,
                    "FFT buffer {name}[{c}] has {} chunks, real_in[0] {parts}",
                    chunks.len()
                );
            }
        }
        Ok(parts as u32)
    }
}

/// Timestamp query indices for the first and last pass of a transform.
#[derive(Clone, Copy)]
pub struct Stamps<'a> {
    pub set: &'a wgpu::QuerySet,
    pub begin: u32,
    pub end: u32,
}

pub trait GpuFft {
    fn name(&self) -> &'static str;
    /// Record the three forward real-to-complex 3D transforms (unnormalised).
    fn encode_forward(&self, encoder: &mut wgpu::CommandEncoder, stamps: Option<Stamps<'_>>);
    /// Record the three inverse complex-to-real transforms, unnormalised:
    /// inverse(forward(x)) = N³ x.
    fn encode_inverse(&self, encoder: &mut wgpu::CommandEncoder, stamps: Option<Stamps<'_>>);
}

#[allow(dead_code)]
fn _object_safe(_: &dyn GpuFft, _: &GpuContext) {}
