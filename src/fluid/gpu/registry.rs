//! Every compute kernel of the backend, by name. Each kernel declares its
//! own [`Shader`] beside its bindings and compiles it from there; this is
//! the one module that knows them all, so it sits above every kernel and
//! none depends on it. tests/it/shaders.rs validates every source listed here
//! and checks that every `shaders/*.wgsl` file is listed, so a kernel left
//! out cannot go unvalidated.

use super::shaders::Shader;
use super::{fused, kernels, stockham, vkfft};
use anyhow::{Result, anyhow};

/// Every compute shader of the project (the renderer's `render_*.wgsl`
/// are not compute kernels and live with src/render).
pub const SHADERS: &[Shader] = &[
    kernels::SPREAD,
    kernels::INTERPOLATE,
    kernels::RHS,
    kernels::SOLVE,
    kernels::REDUCE,
    stockham::FFT_REAL_X,
    stockham::FFT_LINES,
    fused::FFT_Z_SOLVE,
    fused::FFT_RHS_X,
    vkfft::VKFFT_PACK,
];

/// The registered shader called `name`.
pub fn shader_named(name: &str) -> Result<&'static Shader> {
    SHADERS.iter().find(|s| s.name == name).ok_or_else(|| {
        anyhow!(
            "no compute shader named {name:?}; the registered ones are {:?}",
            SHADERS.iter().map(|s| s.name).collect::<Vec<_>>()
        )
    })
}

/// The WGSL source of the compute shader `name`, exactly as the device
/// compiles it.
pub fn source(name: &str) -> Result<String> {
    Ok(shader_named(name)?.source())
}
