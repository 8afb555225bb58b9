//! The GPU backend: wgpu compute kernels for spreading, the right-hand side,
//! the FFT solve and interpolation, behind the same `FluidBackend` trait as
//! the CPU oracle. Fields are f32 on the device, in the CPU's layout.

pub mod buffers;
pub mod fft;
pub mod floor;
pub mod fluid;
pub mod fused;
pub mod kernels;
pub mod registry;
pub mod shaders;
pub mod split;
pub mod stockham;
pub mod vkfft;
