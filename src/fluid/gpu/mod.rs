//! The GPU backend: wgpu compute kernels for spreading, the right-hand side,
//! the FFT solve and interpolation, behind the same `FluidBackend` trait as
//! the CPU oracle. Fields are f32 on the device, in the CPU's layout.
//!
//! The modules are declared top-down, and each uses only modules declared
//! below it, so none imports one that imports it back: the backend and
//! what it is measured against; the registry, the one module that knows
//! every kernel; the passes around the FFT and the FFTs behind their
//! trait; the fluid kernels; and under them all the shader machinery, the
//! split of grid fields into z-slabs and the buffer helpers, which know no
//! kernel.

pub mod fluid;

pub mod floor;

pub mod registry;

pub mod fused;
pub mod stockham;
pub mod vkfft;

pub mod fft;

pub mod kernels;

pub mod shaders;

pub mod split;

pub mod buffers;
