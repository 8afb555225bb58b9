//! Device buffers and dispatch sizes as every part of the backend makes
//! them: the usage flags of a storage buffer, a uniform buffer holding one
//! value, and a 1-D workgroup count folded into the per-dimension limit.
//! Nothing here knows a kernel, so every module above may use it.

use crate::device::GpuContext;
use bytemuck::Pod;
use wgpu::util::DeviceExt;

/// Usage of every storage buffer the backend allocates: bound by kernels,
/// cleared and written from the host, and copied out for readback.
pub const STORAGE: wgpu::BufferUsages = wgpu::BufferUsages::STORAGE
    .union(wgpu::BufferUsages::COPY_SRC)
    .union(wgpu::BufferUsages::COPY_DST);

/// Workgroup counts for a 1-D problem of `groups` groups, folded into 2-D
/// when it exceeds the per-dimension limit; shaders linearise it back with
/// `@builtin(num_workgroups)`.
pub fn fold(groups: u32, max_dim: u32) -> (u32, u32) {
    if groups <= max_dim {
        (groups.max(1), 1)
    } else {
        (max_dim, groups.div_ceil(max_dim))
    }
}

/// A uniform buffer holding `v`, rewritable (a fused pass's hold-mean flag).
pub(super) fn uniform<T: Pod>(ctx: &GpuContext, label: &str, v: &T) -> wgpu::Buffer {
    ctx.device
        .create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(label),
            contents: bytemuck::bytes_of(v),
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        })
}
