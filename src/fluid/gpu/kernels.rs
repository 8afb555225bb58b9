//! One small Rust type per WGSL kernel in `shaders/`: the pipeline, its
//! bind group over the backend's buffers, and how it is dispatched.

use crate::device::GpuContext;
use anyhow::Result;
use bytemuck::{Pod, Zeroable};
use wgpu::util::DeviceExt;

/// The device buffers of one fluid grid and its rod points.
pub struct GridBuffers {
    pub n: usize,
    /// uⁿ, N³ f32 per component, x-fastest.
    pub u: [wgpu::Buffer; 3],
    /// Fixed-point f_b (i32) from spreading, overwritten in place by r (f32 bits).
    pub f: [wgpu::Buffer; 3],
    /// Half spectra, (N/2+1) N² vec2<f32> per component.
    pub spec: [wgpu::Buffer; 3],
    /// Per-step upload: [`RodHeader`] then one [`GpuPoint`] per point.
    pub rod: wgpu::Buffer,
    /// U_k, W_k as two vec4 per point.
    pub out: wgpu::Buffer,
    /// Capacity of `rod` and `out`, in points.
    pub capacity: usize,
}

/// Header of the per-step rod upload (matches `Rod` in the shaders).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct RodHeader {
    pub scale: f32,
    pub inv_scale: f32,
    pub points: u32,
    pub _pad: u32,
}

/// One rod point as the kernels read it (matches `Point` in the shaders).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuPoint {
    /// First node of the δ support, wrapped into 0..N.
    pub first: [u32; 4],
    /// X/h − first per axis, from f64 on the host.
    pub frac: [f32; 4],
    /// −f_k (xyz) and Δs (w).
    pub force: [f32; 4],
    /// −n_k.
    pub torque: [f32; 4],
}

pub const STORAGE: wgpu::BufferUsages = wgpu::BufferUsages::STORAGE
    .union(wgpu::BufferUsages::COPY_SRC)
    .union(wgpu::BufferUsages::COPY_DST);

impl GridBuffers {
    pub fn new(ctx: &GpuContext, n: usize, capacity: usize) -> GridBuffers {
        let n3 = (n * n * n) as u64;
        let nh = (n / 2 + 1) as u64;
        let make = |label: &str, size: u64| {
            ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size,
                usage: STORAGE,
                mapped_at_creation: false,
            })
        };
        let three = |label: &str, size: u64| {
            [
                make(&format!("{label}.x"), size),
                make(&format!("{label}.y"), size),
                make(&format!("{label}.z"), size),
            ]
        };
        GridBuffers {
            n,
            u: three("u", 4 * n3),
            f: three("f_b/r", 4 * n3),
            spec: three("spectrum", 8 * nh * n as u64 * n as u64),
            rod: make("rod", rod_bytes(capacity)),
            out: make("U,W", 32 * capacity.max(1) as u64),
            capacity,
        }
    }

    /// Bytes the grid buffers of an N³ run occupy on the device.
    pub fn grid_bytes(n: usize) -> u64 {
        let n3 = (n * n * n) as u64;
        let nh = (n / 2 + 1) as u64;
        3 * (4 * n3) + 3 * (4 * n3) + 3 * (8 * nh * (n * n) as u64)
    }

    /// The largest single buffer of an N³ run (a half spectrum).
    pub fn largest_buffer(n: usize) -> u64 {
        8 * (n / 2 + 1) as u64 * (n * n) as u64
    }
}

pub fn rod_bytes(capacity: usize) -> u64 {
    (std::mem::size_of::<RodHeader>() + std::mem::size_of::<GpuPoint>() * capacity.max(1)) as u64
}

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

fn uniform<T: Pod>(ctx: &GpuContext, label: &str, v: &T) -> wgpu::Buffer {
    ctx.device
        .create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(label),
            contents: bytemuck::bytes_of(v),
            usage: wgpu::BufferUsages::UNIFORM,
        })
}

fn bind(
    ctx: &GpuContext,
    label: &str,
    pipeline: &wgpu::ComputePipeline,
    buffers: &[&wgpu::Buffer],
) -> wgpu::BindGroup {
    let entries: Vec<wgpu::BindGroupEntry> = buffers
        .iter()
        .enumerate()
        .map(|(i, b)| wgpu::BindGroupEntry {
            binding: i as u32,
            resource: b.as_entire_binding(),
        })
        .collect();
    ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some(label),
        layout: &pipeline.get_bind_group_layout(0),
        entries: &entries,
    })
}

/// A compiled kernel with its bind group and grid of workgroups.
pub struct Kernel {
    pub label: &'static str,
    pipeline: wgpu::ComputePipeline,
    bind_group: wgpu::BindGroup,
    // Keeps the kernel's uniform parameters alive with the bind group.
    _params: wgpu::Buffer,
    groups: (u32, u32),
}

impl Kernel {
    pub fn encode(&self, pass: &mut wgpu::ComputePass<'_>) {
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &self.bind_group, &[]);
        pass.dispatch_workgroups(self.groups.0, self.groups.1, 1);
    }
}

/// Static parameters shared by spread.wgsl and interpolate.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
struct CouplingParams {
    n: u32,
    support: u32,
    _pad0: u32,
    _pad1: u32,
    h: f32,
    inv_c: f32,
    h_over_c: f32,
    /// spread: unused (Δs travels per point); interpolate: h³.
    last: f32,
}

/// One workgroup per rod point over its grown δ support: what spreading and
/// interpolation have in common.
fn per_point(
    ctx: &GpuContext,
    label: &'static str,
    source: &str,
    params: CouplingParams,
    buffers: &[&wgpu::Buffer],
    points: usize,
) -> Result<Kernel> {
    let pipeline = ctx.pipeline(label, source)?;
    let params = uniform(ctx, label, &params);
    let mut all = vec![&params];
    all.extend_from_slice(buffers);
    let bind_group = bind(ctx, label, &pipeline, &all);
    let groups = fold(
        points as u32,
        ctx.limits.max_compute_workgroups_per_dimension,
    );
    Ok(Kernel {
        label,
        pipeline,
        bind_group,
        _params: params,
        groups,
    })
}

fn coupling_params(b: &GridBuffers, h: f64, c: f64, support: usize, last: f32) -> CouplingParams {
    CouplingParams {
        n: b.n as u32,
        support: support as u32,
        h: h as f32,
        inv_c: (1.0 / c) as f32,
        h_over_c: (h / c) as f32,
        last,
        ..Default::default()
    }
}

/// spread.wgsl: force and torque of every point onto f_b (53).
pub fn spread(
    ctx: &GpuContext,
    b: &GridBuffers,
    h: f64,
    c: f64,
    support: usize,
    points: usize,
) -> Result<Kernel> {
    let source = concat!(
        include_str!("../../../shaders/spread.wgsl"),
        include_str!("../../../shaders/delta_weights.wgsl.inc")
    );
    let params = coupling_params(b, h, c, support, 0.0);
    per_point(
        ctx,
        "spread",
        source,
        params,
        &[&b.rod, &b.f[0], &b.f[1], &b.f[2]],
        points,
    )
}

/// interpolate.wgsl: U and W at every point (59)-(60).
pub fn interpolate(
    ctx: &GpuContext,
    b: &GridBuffers,
    h: f64,
    c: f64,
    support: usize,
    points: usize,
) -> Result<Kernel> {
    let source = concat!(
        include_str!("../../../shaders/interpolate.wgsl"),
        include_str!("../../../shaders/delta_weights.wgsl.inc")
    );
    let params = coupling_params(b, h, c, support, (h * h * h) as f32);
    per_point(
        ctx,
        "interpolate",
        source,
        params,
        &[&b.rod, &b.u[0], &b.u[1], &b.u[2], &b.out],
        points,
    )
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
struct RhsParams {
    n: u32,
    _pad: [u32; 3],
    rho_over_dt: f32,
    rho: f32,
    inv_h: f32,
    _pad3: f32,
}

/// rhs.wgsl: r = (ρ/Δt) u − ρ (u·∇±) u + f_b, in place over f_b (57).
pub fn rhs(ctx: &GpuContext, b: &GridBuffers, h: f64, density: f64, dt: f64) -> Result<Kernel> {
    let pipeline = ctx.pipeline("rhs", include_str!("../../../shaders/rhs.wgsl"))?;
    let p = RhsParams {
        n: b.n as u32,
        rho_over_dt: (density / dt) as f32,
        rho: density as f32,
        inv_h: (1.0 / h) as f32,
        ..Default::default()
    };
    let params = uniform(ctx, "rhs.params", &p);
    let bind_group = bind(
        ctx,
        "rhs",
        &pipeline,
        &[
            &params, &b.u[0], &b.u[1], &b.u[2], &b.f[0], &b.f[1], &b.f[2], &b.rod,
        ],
    );
    let cells = (b.n * b.n * b.n) as u32;
    let groups = fold(
        cells.div_ceil(256),
        ctx.limits.max_compute_workgroups_per_dimension,
    );
    Ok(Kernel {
        label: "rhs",
        pipeline,
        bind_group,
        _params: params,
        groups,
    })
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
struct SolveParams {
    n: u32,
    nh: u32,
    _pad: [u32; 2],
    rho_over_dt: f32,
    mu: f32,
    inv_n3: f32,
    _pad2: f32,
}

/// solve.wgsl: Helmholtz solve and projection per mode (docs/numerics.md §7). Owns
/// the symbol tables g(m), λ(m), computed in f64.
pub struct Solve {
    pub kernel: Kernel,
    _tables: [wgpu::Buffer; 2],
}

pub fn solve(
    ctx: &GpuContext,
    b: &GridBuffers,
    h: f64,
    density: f64,
    viscosity: f64,
    dt: f64,
) -> Result<Solve> {
    let n = b.n;
    let pipeline = ctx.pipeline("solve", include_str!("../../../shaders/solve.wgsl"))?;
    let (g, lam) = crate::fluid::cpu::spectral::symbols(&crate::fluid::Grid::new(n, h * n as f64));
    let g32: Vec<f32> = g.iter().map(|&v| v as f32).collect();
    let l32: Vec<f32> = lam.iter().map(|&v| v as f32).collect();
    let table = |label: &str, v: &[f32]| {
        ctx.device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: bytemuck::cast_slice(v),
                usage: wgpu::BufferUsages::STORAGE,
            })
    };
    let tg = table("g(m)", &g32);
    let tl = table("λ(m)", &l32);
    let p = SolveParams {
        n: n as u32,
        nh: (n / 2 + 1) as u32,
        rho_over_dt: (density / dt) as f32,
        mu: viscosity as f32,
        inv_n3: (1.0 / (n * n * n) as f64) as f32,
        ..Default::default()
    };
    let params = uniform(ctx, "solve.params", &p);
    let bind_group = bind(
        ctx,
        "solve",
        &pipeline,
        &[&params, &tg, &tl, &b.spec[0], &b.spec[1], &b.spec[2]],
    );
    let modes = ((n / 2 + 1) * n * n) as u32;
    let groups = fold(
        modes.div_ceil(256),
        ctx.limits.max_compute_workgroups_per_dimension,
    );
    Ok(Solve {
        kernel: Kernel {
            label: "solve",
            pipeline,
            bind_group,
            _params: params,
            groups,
        },
        _tables: [tg, tl],
    })
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
struct ReduceParams {
    cells: u32,
    groups: u32,
    _pad: [u32; 2],
}

/// reduce.wgsl: partial Σ|u|² and max|u|² for diagnostics.
pub struct Reduce {
    pub kernel: Kernel,
    pub partial: wgpu::Buffer,
    pub groups: u32,
}

pub fn reduce(ctx: &GpuContext, b: &GridBuffers) -> Result<Reduce> {
    let pipeline = ctx.pipeline("reduce", include_str!("../../../shaders/reduce.wgsl"))?;
    let cells = (b.n * b.n * b.n) as u32;
    // Enough groups to fill a large GPU, few enough to read back in one go.
    let groups = cells.div_ceil(256).clamp(1, 1024);
    let p = ReduceParams {
        cells,
        groups,
        _pad: [0; 2],
    };
    let params = uniform(ctx, "reduce.params", &p);
    let partial = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("reduce.partial"),
        size: 8 * groups as u64,
        usage: STORAGE,
        mapped_at_creation: false,
    });
    let bind_group = bind(
        ctx,
        "reduce",
        &pipeline,
        &[&params, &b.u[0], &b.u[1], &b.u[2], &partial],
    );
    Ok(Reduce {
        kernel: Kernel {
            label: "reduce",
            pipeline,
            bind_group,
            _params: params,
            groups: (groups, 1),
        },
        partial,
        groups,
    })
}
