//! The backend flags every command that runs a scene shares, documented
//! once and turned into one [`Backend`] value.

use crate::fluid::gpu::fluid::{FftKind, Tuning};
use crate::fluid::{Backend, BackendKind, GpuOptions};

/// `--backend` and the GPU choices.
#[derive(clap::Args, Clone, Debug)]
pub struct BackendArgs {
    /// Fluid backend: `auto` takes a hardware GPU when there is one and the
    /// f64 CPU backend otherwise; `gpu` also accepts a software adapter
    /// (Mesa lavapipe or llvmpipe); `cpu` is the f64 oracle.
    #[arg(long, value_enum, default_value_t = BackendKind::Auto)]
    pub backend: BackendKind,
    #[command(flatten)]
    pub gpu: GpuArgs,
}

impl BackendArgs {
    pub fn backend(&self) -> Backend {
        Backend {
            kind: self.backend,
            gpu: self.gpu.options(),
        }
    }
}

/// The GPU choices alone, for commands whose `--backend` differs (resume
/// keeps the run's backend unless told; converge takes a list).
#[derive(clap::Args, Clone, Debug)]
pub struct GpuArgs {
    /// Use the adapter whose name contains this (case-insensitive); also IBROD_ADAPTER.
    #[arg(long)]
    pub adapter: Option<String>,
    /// GPU FFT implementation.
    #[arg(long, value_enum, default_value_t = FftKind::Auto)]
    pub fft: FftKind,
    /// Run rhs, the FFT passes and the solve as separate dispatches, not the fused passes the
    /// Stockham FFT runs by default (rhs in the x pass, z with the solve: the same bits; for
    /// comparing their speed).
    #[arg(long)]
    pub separate_passes: bool,
}

impl GpuArgs {
    pub fn options(&self) -> GpuOptions {
        GpuOptions {
            adapter: self.adapter.clone(),
            fft: self.fft,
            tuning: if self.separate_passes {
                Tuning::SEPARATE
            } else {
                Default::default()
            },
        }
    }
}
