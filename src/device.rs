//! Adapter choice and device creation.
//!
//! A hardware adapter is preferred; without one the software adapter
//! (Mesa lavapipe through Vulkan, or llvmpipe through GL) runs the same
//! kernels, which is how the tests exercise the GPU path on CPU-only
//! machines. The device is opened with the adapter's own limits: wgpu's
//! defaults (128 MiB bindings, 8 storage buffers per stage) are far too low
//! for FFTs and large grids.

use anyhow::{Context, Result, bail};
use std::sync::{Arc, Mutex};

/// What a user needs to know about one adapter.
#[derive(Clone, Debug, serde::Serialize)]
pub struct AdapterSummary {
    pub name: String,
    pub backend: String,
    pub device_type: String,
    pub driver: String,
    pub driver_info: String,
    /// A CPU (software) adapter such as lavapipe or llvmpipe.
    pub software: bool,
    pub max_buffer_size: u64,
    pub max_storage_buffer_binding_size: u64,
    pub max_storage_buffers_per_shader_stage: u32,
    pub max_compute_workgroups_per_dimension: u32,
    pub max_compute_invocations_per_workgroup: u32,
    pub max_compute_workgroup_storage_size: u32,
    pub timestamp_queries: bool,
}

impl AdapterSummary {
    fn of(a: &wgpu::Adapter) -> Self {
        let i = a.get_info();
        let l = a.limits();
        AdapterSummary {
            name: i.name.clone(),
            backend: format!("{:?}", i.backend),
            device_type: format!("{:?}", i.device_type),
            driver: i.driver.clone(),
            driver_info: i.driver_info.clone(),
            software: i.device_type == wgpu::DeviceType::Cpu,
            max_buffer_size: l.max_buffer_size,
            max_storage_buffer_binding_size: l.max_storage_buffer_binding_size,
            max_storage_buffers_per_shader_stage: l.max_storage_buffers_per_shader_stage,
            max_compute_workgroups_per_dimension: l.max_compute_workgroups_per_dimension,
            max_compute_invocations_per_workgroup: l.max_compute_invocations_per_workgroup,
            max_compute_workgroup_storage_size: l.max_compute_workgroup_storage_size,
            timestamp_queries: a.features().contains(wgpu::Features::TIMESTAMP_QUERY),
        }
    }

    /// One line for logs and `ibrod info`.
    pub fn line(&self) -> String {
        format!(
            "{} ({}, {}{}, driver {} {})",
            self.name,
            self.backend,
            self.device_type,
            if self.software { ", software" } else { "" },
            self.driver,
            self.driver_info
        )
    }
}

/// The message for a machine with no adapter at all.
pub const NO_ADAPTER_HELP: &str = "no GPU adapter found (not even a software one). Install Mesa's \
lavapipe software Vulkan driver with `apt-get install mesa-vulkan-drivers libvulkan1`, or run on the \
CPU with `--backend cpu`, which needs no adapter";

/// The backends probed: Vulkan, GL, Metal and DX12, or those named by
/// wgpu's own `WGPU_BACKEND` (e.g. `vulkan`, `gl`, comma-separated).
fn backends() -> wgpu::Backends {
    (wgpu::Backends::VULKAN | wgpu::Backends::GL | wgpu::Backends::METAL | wgpu::Backends::DX12)
        .with_env()
}

/// Mesa's window-system code (libwayland's connect) prints "XDG_RUNTIME_DIR
/// is invalid or not set" on each probe when the variable is unset or not an
/// absolute path (a shell without a login session, a container, CI), although
/// compute and off-screen drawing need no window system. With any absolute
/// path it only fails to find a socket there, silently; so before the first
/// probe point it at a directory that does not exist and that no one but
/// root can create, and leave nothing behind.
fn quiet_window_system() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        if cfg!(any(windows, target_vendor = "apple")) {
            return;
        }
        let set = std::env::var_os("XDG_RUNTIME_DIR")
            .is_some_and(|d| std::path::Path::new(&d).is_absolute());
        if !set {
            // SAFETY: std's own readers of the environment take its lock; the
            // C readers (Mesa, the Vulkan loader) run inside wgpu calls, and
            // this runs before this process's first one.
            unsafe { std::env::set_var("XDG_RUNTIME_DIR", NO_RUNTIME_DIR) };
        }
    });
}

/// What XDG_RUNTIME_DIR is set to when it was unset: under `/nonexistent`,
/// the directory Debian and others reserve as never existing.
pub const NO_RUNTIME_DIR: &str = "/nonexistent/ibrod-no-window-system";

fn instance() -> wgpu::Instance {
    quiet_window_system();
    wgpu::Instance::new(wgpu::InstanceDescriptor {
        backends: backends(),
        ..wgpu::InstanceDescriptor::new_without_display_handle()
    })
}

fn rank(a: &wgpu::Adapter) -> (u8, u8) {
    let i = a.get_info();
    let ty = match i.device_type {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Other => 3,
        wgpu::DeviceType::Cpu => 4,
    };
    // Compute through Vulkan/Metal/DX12 before GL, which lacks timestamps
    // and has lower limits.
    let be = if i.backend == wgpu::Backend::Gl { 1 } else { 0 };
    (ty, be)
}

fn all_adapters(instance: &wgpu::Instance) -> Vec<wgpu::Adapter> {
    let mut v = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()));
    v.sort_by_key(rank);
    v
}

/// Every adapter this machine offers, best first.
pub fn list_adapters() -> Vec<AdapterSummary> {
    all_adapters(&instance())
        .iter()
        .map(AdapterSummary::of)
        .collect()
}

/// Whether a hardware (non-software) adapter exists: what `--backend auto` asks.
pub fn hardware_available() -> bool {
    list_adapters().iter().any(|a| !a.software)
}

/// The adapter name requested by `--adapter` or, failing that, `IBROD_ADAPTER`.
pub fn requested_name(arg: Option<&str>) -> Option<String> {
    arg.map(str::to_string).or_else(|| {
        std::env::var("IBROD_ADAPTER")
            .ok()
            .filter(|s| !s.is_empty())
    })
}

/// An open device on the chosen adapter.
pub struct GpuContext {
    pub adapter: wgpu::Adapter,
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub summary: AdapterSummary,
    pub limits: wgpu::Limits,
    pub timestamps: bool,
    /// Validation or out-of-memory errors the device reported outside an
    /// error scope; checked after each submission so they surface as errors
    /// of the step, never as a panic.
    errors: Arc<Mutex<Vec<String>>>,
}

impl GpuContext {
    /// Open the adapter whose description contains `name` (case-insensitive;
    /// the name, backend and driver as `ibrod info` prints them, so "gl"
    /// picks llvmpipe through OpenGL), or the best one when `name` is None.
    pub fn open(name: Option<&str>) -> Result<GpuContext> {
        let instance = instance();
        let adapters = all_adapters(&instance);
        if adapters.is_empty() {
            bail!("{NO_ADAPTER_HELP}");
        }
        let adapter = match name {
            None => adapters.into_iter().next().expect("non-empty"),
            Some(want) => {
                let lower = want.to_lowercase();
                let names: Vec<String> = adapters
                    .iter()
                    .map(|a| AdapterSummary::of(a).line())
                    .collect();
                match adapters
                    .into_iter()
                    .find(|a| AdapterSummary::of(a).line().to_lowercase().contains(&lower))
                {
                    Some(a) => a,
                    None => bail!(
                        "no adapter matches '{want}' (from --adapter or IBROD_ADAPTER); available:\n  {}",
                        names.join("\n  ")
                    ),
                }
            }
        };
        let summary = AdapterSummary::of(&adapter);
        let timestamps = summary.timestamp_queries;
        let limits = adapter.limits();
        let features = if timestamps {
            wgpu::Features::TIMESTAMP_QUERY
        } else {
            wgpu::Features::empty()
        };
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("ibrod"),
            required_features: features,
            required_limits: limits.clone(),
            experimental_features: wgpu::ExperimentalFeatures::disabled(),
            memory_hints: wgpu::MemoryHints::Performance,
            trace: wgpu::Trace::Off,
        }))
        .with_context(|| format!("cannot open a device on {}", summary.line()))?;
        let errors = Arc::new(Mutex::new(Vec::new()));
        let sink = errors.clone();
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            sink.lock().expect("error sink").push(e.to_string());
        }));
        Ok(GpuContext {
            adapter,
            device,
            queue,
            summary,
            limits,
            timestamps,
            errors,
        })
    }

    /// Err with every device error reported since the last call.
    pub fn check(&self) -> Result<()> {
        let mut e = self.errors.lock().expect("error sink");
        if e.is_empty() {
            return Ok(());
        }
        let all = e.join("\n");
        e.clear();
        bail!(
            "the GPU device reported an error on {}:\n{all}",
            self.summary.name
        )
    }

    /// Wait until the queue is idle.
    pub fn wait(&self) -> Result<()> {
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .context("waiting for the GPU")?;
        Ok(())
    }

    /// Compile a WGSL source into a compute pipeline (entry point `main`),
    /// with an explicit layout derived by wgpu from the shader.
    pub fn pipeline(&self, label: &str, source: &str) -> Result<wgpu::ComputePipeline> {
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let module = self
            .device
            .create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(label),
                source: wgpu::ShaderSource::Wgsl(source.into()),
            });
        let pipeline = self
            .device
            .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(label),
                layout: None,
                module: &module,
                entry_point: Some("main"),
                compilation_options: Default::default(),
                cache: None,
            });
        if let Some(e) = pollster::block_on(scope.pop()) {
            bail!(
                "shader {label} failed to compile on {}: {e}",
                self.summary.name
            );
        }
        Ok(pipeline)
    }
}
