//! Backend selection: which fluid backend a run gets. The only module that
//! knows both backends, so neither depends on the other (nor on this).

use crate::fluid::{FluidBackend, Precision};

/// Which backend a run asks for.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum BackendKind {
    /// A hardware GPU when there is one, else the CPU backend.
    #[default]
    Auto,
    /// The f64 CPU backend (rustfft + rayon).
    Cpu,
    /// The wgpu backend (also on a software adapter such as lavapipe).
    Gpu,
}

/// GPU choices that come from the command line.
#[derive(Clone, Debug)]
pub struct GpuOptions {
    /// Substring of the adapter name (`--adapter`, else `IBROD_ADAPTER`).
    pub adapter: Option<String>,
    pub fft: crate::fluid::gpu::fluid::FftKind,
    /// How the step is laid out (`--separate-passes`).
    pub tuning: crate::fluid::gpu::fluid::Tuning,
}

impl Default for GpuOptions {
    fn default() -> Self {
        GpuOptions {
            adapter: None,
            fft: crate::fluid::gpu::fluid::FftKind::Auto,
            tuning: Default::default(),
        }
    }
}

/// The backend a command asks for: which kind, and the GPU choices that
/// apply when it is the GPU.
#[derive(Clone, Debug, Default)]
pub struct Backend {
    pub kind: BackendKind,
    pub gpu: GpuOptions,
}

impl Backend {
    /// The f64 CPU backend.
    pub fn cpu() -> Backend {
        Backend::of(BackendKind::Cpu)
    }

    /// The GPU backend on the adapter wgpu ranks first (a software one too).
    pub fn gpu() -> Backend {
        Backend::of(BackendKind::Gpu)
    }

    /// `kind` with the default GPU choices.
    pub fn of(kind: BackendKind) -> Backend {
        Backend {
            kind,
            gpu: GpuOptions::default(),
        }
    }

    /// The same GPU choices on another kind.
    pub fn with_kind(&self, kind: BackendKind) -> Backend {
        Backend {
            kind,
            gpu: self.gpu.clone(),
        }
    }
}

/// Build the backend for `params`. `auto` takes a hardware GPU when there
/// is one and the CPU otherwise; `gpu` also accepts a software adapter
/// (lavapipe), which is how the tests run the GPU code without one.
/// `admit` refuses a scene the chosen precision cannot hold, before
/// anything is allocated (`Scene::open_fluid` passes its own check).
pub fn create(
    backend: &Backend,
    params: crate::fluid::FluidParams,
    admit: &dyn Fn(Precision) -> anyhow::Result<()>,
) -> anyhow::Result<Box<dyn FluidBackend>> {
    let gpu = &backend.gpu;
    let name = crate::device::requested_name(gpu.adapter.as_deref());
    let open_cpu = || -> anyhow::Result<Box<dyn FluidBackend>> {
        admit(Precision::F64)?;
        Ok(Box::new(crate::fluid::CpuFluid::try_new(params)?))
    };
    let open_gpu = || -> anyhow::Result<Box<dyn FluidBackend>> {
        admit(Precision::F32)?;
        let ctx = crate::device::GpuContext::open(name.as_deref())?;
        Ok(Box::new(crate::fluid::gpu::fluid::GpuFluid::with_tuning(
            ctx, params, gpu.fft, gpu.tuning,
        )?))
    };
    match backend.kind {
        BackendKind::Cpu => open_cpu(),
        BackendKind::Gpu => open_gpu(),
        BackendKind::Auto => {
            // An explicitly named adapter means the user wants the GPU.
            if name.is_some() || crate::device::hardware_available() {
                open_gpu()
            } else {
                open_cpu()
            }
        }
    }
}
