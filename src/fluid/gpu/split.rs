//! Grid fields in z-slab chunks, so the largest grid is set by the card's
//! memory and not by its per-binding limit.
//!
//! One component of a field (N³ f32, or a half spectrum of (N/2+1) N²
//! vec2<f32>) may be larger than `max_storage_buffer_binding_size`: a 1024³
//! velocity component is 4 GiB, one byte over what a u32 binding size can
//! say. Such a field is stored as `parts` buffers of N/parts whole z-planes
//! each, in the unsplit layout: element i lives in chunk i / chunk_len at
//! i mod chunk_len. Kernels reach grid fields only through accessors
//! generated per split (`super::shaders`), so the same kernel text runs
//! split and unsplit; with one part the accessors are plain indexing and
//! the generated source is what it was before splitting existed.
//!
//! A scene whose grid fits one binding pays nothing: `parts` is 1.

use super::buffers::STORAGE;
use crate::device::GpuContext;
use anyhow::{Result, bail};

/// How the grid fields of an N³ run are cut: `parts` z-slabs per component.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Split {
    pub n: u32,
    pub parts: u32,
}

/// What one element of a grid binding is, which sets its chunk length.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Unit {
    /// One f32 (or i32) of a real field: N³ per component.
    Real,
    /// Two consecutive reals read as one vec2 (the x pass of the FFT).
    RealPair,
    /// One vec2<f32> of a half spectrum: (N/2+1) N² per component.
    Spectrum,
}

impl Split {
    /// No split: one buffer per component.
    pub fn whole(n: usize) -> Split {
        Split {
            n: n as u32,
            parts: 1,
        }
    }

    /// Elements of `unit` in one chunk.
    pub fn chunk_len(&self, unit: Unit) -> u64 {
        let n = self.n as u64;
        let planes = n / self.parts as u64;
        match unit {
            Unit::Real => n * n * planes,
            Unit::RealPair => n * n * planes / 2,
            Unit::Spectrum => (n / 2 + 1) * n * planes,
        }
    }

    /// Bytes of one chunk of a real field and of a half spectrum.
    pub fn chunk_bytes(&self) -> (u64, u64) {
        (
            4 * self.chunk_len(Unit::Real),
            8 * self.chunk_len(Unit::Spectrum),
        )
    }

    /// The fewest z-slabs (a power of two) whose chunks each fit `limit`
    /// bytes, or an error naming the limit when even one z-plane does not.
    pub fn fitting(n: usize, limit: u64) -> Result<Split> {
        let mut s = Split::whole(n);
        while s.chunk_bytes().1 > limit {
            if s.parts as usize >= n {
                bail!(
                    "one z-plane of a {n}³ half spectrum is {} bytes, more than the {limit} bytes one storage \
                     binding may hold: use a smaller grid or --backend cpu",
                    s.chunk_bytes().1
                );
            }
            s.parts *= 2;
        }
        Ok(s)
    }

    /// The split for an N³ grid on `ctx`, under `limit` bytes per binding
    /// if given (tests force a split on small grids this way), else the
    /// adapter's own limits.
    pub fn for_device(ctx: &GpuContext, n: usize, limit: Option<u64>) -> Result<Split> {
        let l = &ctx.limits;
        let device_limit = l.max_storage_buffer_binding_size.min(l.max_buffer_size);
        Split::plan(
            n,
            limit.map_or(device_limit, |x| x.min(device_limit)),
            l.max_storage_buffers_per_shader_stage,
            &ctx.summary.name,
        )
    }

    /// The fewest parts under `limit` bytes per binding, refused (naming
    /// the numbers) when its kernels would bind more than `storage_buffers`
    /// storage buffers in one stage on the adapter called `adapter`.
    pub fn plan(n: usize, limit: u64, storage_buffers: u32, adapter: &str) -> Result<Split> {
        let s = Split::fitting(n, limit)?;
        let need = s.storage_buffers_needed();
        if need > storage_buffers {
            bail!(
                "a {n}³ grid on {adapter} must be split into {} chunks per field (at most {limit} bytes per \
                 storage binding), which needs {need} storage buffers in one shader stage; the adapter allows \
                 {storage_buffers}: use a smaller grid or --backend cpu",
                s.parts,
            );
        }
        Ok(s)
    }

    /// Storage buffers of the kernel that binds the most grid fields: rhs
    /// reads u and rewrites f_b, three components each, plus the rod header.
    pub fn storage_buffers_needed(&self) -> u32 {
        6 * self.parts + 1
    }
}

/// One component of a grid field as `parts` buffers of whole z-planes.
pub struct Field {
    pub chunks: Vec<wgpu::Buffer>,
}

impl Field {
    /// Allocate `parts` chunks of `chunk_bytes` each.
    pub fn new(ctx: &GpuContext, label: &str, parts: u32, chunk_bytes: u64) -> Field {
        let chunks = (0..parts)
            .map(|c| {
                ctx.device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some(&if parts == 1 {
                        label.to_owned()
                    } else {
                        format!("{label}[{c}]")
                    }),
                    size: chunk_bytes,
                    usage: STORAGE,
                    mapped_at_creation: false,
                })
            })
            .collect();
        Field { chunks }
    }

    /// The first chunk: the whole field when unsplit.
    pub fn first(&self) -> &wgpu::Buffer {
        &self.chunks[0]
    }

    /// Total bytes over all chunks.
    pub fn size(&self) -> u64 {
        self.chunks.iter().map(|c| c.size()).sum()
    }

    /// Record zeroing every chunk.
    pub fn clear(&self, enc: &mut wgpu::CommandEncoder) {
        for c in &self.chunks {
            enc.clear_buffer(c, 0, None);
        }
    }

    /// Write `bytes` (the unsplit layout, at most the field's size) from
    /// the start of the field, across chunk boundaries.
    pub fn write(&self, queue: &wgpu::Queue, bytes: &[u8]) {
        let mut rest = bytes;
        for c in &self.chunks {
            if rest.is_empty() {
                break;
            }
            let take = rest.len().min(c.size() as usize);
            queue.write_buffer(c, 0, &rest[..take]);
            rest = &rest[take..];
        }
    }

    /// Record copying the whole field, chunk after chunk, into `dst` from
    /// byte 0 (the unsplit layout).
    pub fn copy_to(&self, enc: &mut wgpu::CommandEncoder, dst: &wgpu::Buffer) {
        let mut at = 0;
        for c in &self.chunks {
            enc.copy_buffer_to_buffer(c, 0, dst, at, c.size());
            at += c.size();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chunks_tile_the_fields() {
        for n in [8usize, 32, 512, 1024] {
            for parts in [1u32, 2, 4, 8] {
                let s = Split { n: n as u32, parts };
                let n3 = (n * n * n) as u64;
                assert_eq!(s.chunk_len(Unit::Real) * parts as u64, n3);
                assert_eq!(s.chunk_len(Unit::RealPair) * 2 * parts as u64, n3);
                assert_eq!(
                    s.chunk_len(Unit::Spectrum) * parts as u64,
                    (n as u64 / 2 + 1) * (n * n) as u64
                );
            }
        }
    }

    #[test]
    fn the_fewest_parts_under_the_limit() {
        // 512³: a half spectrum is 257·512²·8 = 539 MB: one part under 4 GiB,
        // 8 under wgpu's default 128 MiB.
        assert_eq!(Split::fitting(512, u32::MAX as u64).unwrap().parts, 1);
        assert_eq!(Split::fitting(512, 128 << 20).unwrap().parts, 8);
        // 1024³: a velocity component alone is 4 GiB, over any u32 size.
        let s = Split::fitting(1024, u32::MAX as u64).unwrap();
        assert_eq!(s.parts, 2);
        assert!(s.chunk_bytes().0 <= u32::MAX as u64);
        let err = Split::fitting(64, 1000).unwrap_err().to_string();
        assert!(err.contains("one z-plane") && err.contains("1000"), "{err}");
    }
}
