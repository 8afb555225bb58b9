//! Where every compute shader's source comes from: one registry of the
//! kernels in `shaders/`, and [`source`], the one function that assembles
//! what the device compiles. tests/shaders.rs validates exactly that output
//! with naga, so the build and the test cannot drift apart.
//!
//! A kernel's source is, in order:
//! 1. declarations generated from Rust: its constants (workgroup sizes,
//!    array bounds) and every struct the host writes into its buffers;
//! 2. its `shaders/NAME.wgsl` file;
//! 3. the shared parts it uses (`shaders/*.wgsl.inc`), appended (WGSL has
//!    no includes, and module-scope declarations may come in any order).
//!
//! Shared structs are declared once, in Rust, and *generated* into the WGSL
//! rather than declared twice and compared: a single declaration cannot
//! disagree with itself, whereas a checked pair still has to be edited in
//! step by hand. What generation cannot guarantee is that WGSL's layout
//! rules (a `vec4` aligned to 16, a uniform struct's padding) place each
//! member where `#[repr(C)]` does; tests/shaders.rs compares naga's member
//! offsets and sizes with `offset_of!`/`size_of` for every struct of every
//! kernel.
//!
//! Bindings stay declared in the WGSL (their types are the shader's
//! business); each kernel's Rust binding type (see [`bindings!`]) names
//! them, and the same test compares names, indices and access with naga's
//! reflection of the module's global variables.

use anyhow::{Result, anyhow};

/// A Rust type that is also a WGSL type of the same size and meaning.
pub trait WgslType {
    const WGSL: &'static str;
}

impl WgslType for f32 {
    const WGSL: &'static str = "f32";
}
impl WgslType for u32 {
    const WGSL: &'static str = "u32";
}
impl WgslType for i32 {
    const WGSL: &'static str = "i32";
}
impl WgslType for [f32; 4] {
    const WGSL: &'static str = "vec4<f32>";
}
impl WgslType for [u32; 4] {
    const WGSL: &'static str = "vec4<u32>";
}

/// One member of a struct shared with WGSL, at its Rust offset.
#[derive(Clone, Copy, Debug)]
pub struct Field {
    pub name: &'static str,
    pub wgsl: &'static str,
    pub offset: usize,
}

/// A struct shared between the host and the shaders: its WGSL name and
/// members, and its Rust size (`None` for a WGSL struct ending in a
/// runtime-sized array, which has no Rust counterpart of fixed size).
#[derive(Clone, Copy, Debug)]
pub struct Layout {
    pub wgsl: &'static str,
    pub fields: &'static [Field],
    pub size: Option<usize>,
}

impl Layout {
    /// The WGSL declaration of this struct.
    pub fn declaration(&self) -> String {
        let mut s = format!("struct {} {{\n", self.wgsl);
        for f in self.fields {
            s.push_str(&format!("    {}: {},\n", f.name, f.wgsl));
        }
        s.push_str("}\n");
        s
    }
}

/// Declares a `#[repr(C)]` Pod struct shared with WGSL, with a `LAYOUT`
/// from which its WGSL declaration is generated:
/// `wgsl_struct! { pub struct RustName as WgslName { pub a: f32, ... } }`.
macro_rules! wgsl_struct {
    (
        $(#[$m:meta])*
        $vis:vis struct $name:ident as $wgsl:ident {
            $($(#[$fm:meta])* pub $field:ident : $fty:ty,)*
        }
    ) => {
        $(#[$m])*
        #[repr(C)]
        #[derive(Clone, Copy, Debug, Default, bytemuck::Pod, bytemuck::Zeroable)]
        $vis struct $name {
            $($(#[$fm])* pub $field: $fty,)*
        }

        impl $name {
            /// This struct as the shaders declare it (generated from here).
            pub const LAYOUT: $crate::fluid::gpu::shaders::Layout = $crate::fluid::gpu::shaders::Layout {
                wgsl: stringify!($wgsl),
                fields: &[$($crate::fluid::gpu::shaders::Field {
                    name: stringify!($field),
                    wgsl: <$fty as $crate::fluid::gpu::shaders::WgslType>::WGSL,
                    offset: std::mem::offset_of!($name, $field),
                },)*],
                size: Some(std::mem::size_of::<$name>()),
            };
        }
    };
}
pub(crate) use wgsl_struct;

/// How a kernel accesses one binding.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Access {
    Uniform,
    Read,
    ReadWrite,
}

/// One binding of group 0, by the name of its WGSL global variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Slot {
    pub name: &'static str,
    pub binding: u32,
    pub access: Access,
}

/// Declares a kernel's bindings as a struct with one named resource per
/// WGSL global variable, so buffers are bound by name, not by position:
/// `bindings! { pub struct SpreadBindings { p: Uniform = 0, rod: Read = 1 } }`.
/// A missing or misspelt name is a compile error; `SLOTS` lists the
/// (name, index, access) that tests/shaders.rs checks against the WGSL.
macro_rules! bindings {
    (
        $(#[$m:meta])*
        pub struct $name:ident { $($field:ident : $access:ident = $idx:literal),* $(,)? }
    ) => {
        $(#[$m])*
        pub struct $name<'a> {
            $(pub $field: wgpu::BindingResource<'a>,)*
        }

        impl $name<'_> {
            pub const SLOTS: &'static [$crate::fluid::gpu::shaders::Slot] = &[$($crate::fluid::gpu::shaders::Slot {
                name: stringify!($field),
                binding: $idx,
                access: $crate::fluid::gpu::shaders::Access::$access,
            },)*];

            /// The bind group of these resources for group 0 of `pipeline`.
            pub fn bind_group(
                self,
                device: &wgpu::Device,
                label: &str,
                pipeline: &wgpu::ComputePipeline,
            ) -> wgpu::BindGroup {
                device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some(label),
                    layout: &pipeline.get_bind_group_layout(0),
                    entries: &[$(wgpu::BindGroupEntry {
                        binding: $idx,
                        resource: self.$field,
                    },)*],
                })
            }
        }
    };
}
pub(crate) use bindings;

/// One compute shader: its file, the shared parts appended to it, the
/// declarations generated into it, and its bindings.
#[derive(Clone, Copy, Debug)]
pub struct Shader {
    /// Registry name, also the pipeline label: the file stem.
    pub name: &'static str,
    /// `shaders/NAME.wgsl`.
    pub file: &'static str,
    body: &'static str,
    /// Shared parts appended after the body: (file name, text).
    pub parts: &'static [(&'static str, &'static str)],
    /// `const NAME: u32 = VALUE;` generated from Rust.
    pub consts: &'static [(&'static str, u32)],
    /// Structs generated from Rust, in declaration order.
    pub structs: &'static [Layout],
    /// Group-0 bindings as the Rust side binds them.
    pub bindings: &'static [Slot],
    /// Compute entry points the Rust side creates pipelines for.
    pub entry_points: &'static [&'static str],
}

impl Shader {
    /// The WGSL the device compiles: generated declarations, the file, its parts.
    pub fn source(&self) -> String {
        let mut s = String::from(
            "// Generated from Rust by src/fluid/gpu/shaders.rs (declarations shared with the host).\n",
        );
        for (name, value) in self.consts {
            s.push_str(&format!("const {name}: u32 = {value}u;\n"));
        }
        for l in self.structs {
            s.push_str(&l.declaration());
        }
        s.push_str(&format!("\n// {}\n", self.file));
        s.push_str(self.body);
        for (name, text) in self.parts {
            s.push_str(&format!("\n// {name}\n"));
            s.push_str(text);
        }
        s
    }
}

const DELTA_WEIGHTS: (&str, &str) = (
    "delta_weights.wgsl.inc",
    include_str!("../../../shaders/delta_weights.wgsl.inc"),
);
const FFT_STAGES: (&str, &str) = (
    "fft_stages.wgsl.inc",
    include_str!("../../../shaders/fft_stages.wgsl.inc"),
);

macro_rules! wgsl_file {
    ($name:literal) => {
        (
            concat!($name, ".wgsl"),
            include_str!(concat!("../../../shaders/", $name, ".wgsl")),
        )
    };
}

const fn shader(
    name: &'static str,
    (file, body): (&'static str, &'static str),
    parts: &'static [(&'static str, &'static str)],
    consts: &'static [(&'static str, u32)],
    structs: &'static [Layout],
    bindings: &'static [Slot],
) -> Shader {
    Shader {
        name,
        file,
        body,
        parts,
        consts,
        structs,
        bindings,
        entry_points: &["main"],
    }
}

/// Every compute shader of the project (the renderer's `render_*.wgsl`
/// are not compute kernels and live with src/render).
pub const SHADERS: &[Shader] = {
    use super::kernels as k;
    use super::stockham as s;
    use super::vkfft as v;
    // One δ support grown by one node per side (delta::MAX_SUPPORT + 2).
    const MAX_GROWN: (&str, u32) = ("MAX_GROWN", crate::fluid::delta::MAX_SUPPORT as u32 + 2);
    const POINT_WG: (&str, u32) = ("WG", k::POINT_WORKGROUP);
    const CELL_WG: (&str, u32) = ("WG", k::CELL_WORKGROUP);
    const FFT_CONSTS: &[(&str, u32)] = &[("WG", s::WORKGROUP), ("HALF", s::HALF)];
    &[
        shader(
            "spread",
            wgsl_file!("spread"),
            &[DELTA_WEIGHTS],
            &[POINT_WG, MAX_GROWN],
            &[
                k::CouplingParams::LAYOUT,
                k::GpuPoint::LAYOUT,
                k::RodHeader::LAYOUT,
                k::ROD,
            ],
            k::SpreadBindings::SLOTS,
        ),
        shader(
            "interpolate",
            wgsl_file!("interpolate"),
            &[DELTA_WEIGHTS],
            &[POINT_WG, MAX_GROWN],
            &[
                k::CouplingParams::LAYOUT,
                k::GpuPoint::LAYOUT,
                k::RodHeader::LAYOUT,
                k::ROD,
            ],
            k::InterpolateBindings::SLOTS,
        ),
        shader(
            "rhs",
            wgsl_file!("rhs"),
            &[],
            &[CELL_WG],
            &[k::RhsParams::LAYOUT, k::RodHeader::LAYOUT],
            k::RhsBindings::SLOTS,
        ),
        shader(
            "solve",
            wgsl_file!("solve"),
            &[],
            &[CELL_WG],
            &[k::SolveParams::LAYOUT],
            k::SolveBindings::SLOTS,
        ),
        shader(
            "reduce",
            wgsl_file!("reduce"),
            &[],
            &[CELL_WG],
            &[k::ReduceParams::LAYOUT],
            k::ReduceBindings::SLOTS,
        ),
        shader(
            "fft_real_x",
            wgsl_file!("fft_real_x"),
            &[FFT_STAGES],
            FFT_CONSTS,
            &[s::Params::LAYOUT],
            s::FftRealXBindings::SLOTS,
        ),
        shader(
            "fft_lines",
            wgsl_file!("fft_lines"),
            &[FFT_STAGES],
            FFT_CONSTS,
            &[s::Params::LAYOUT],
            s::FftLinesBindings::SLOTS,
        ),
        Shader {
            entry_points: &["main", "unpack"],
            ..shader(
                "vkfft_pack",
                wgsl_file!("vkfft_pack"),
                &[],
                &[("WG", v::PACK_WG)],
                &[],
                v::PackBindings::SLOTS,
            )
        },
    ]
};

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

/// The compute pipeline of `shader`'s entry point `main`.
pub fn pipeline(
    ctx: &crate::device::GpuContext,
    shader: &'static Shader,
) -> Result<wgpu::ComputePipeline> {
    ctx.pipeline(shader.name, &shader.source())
}
