//! Headless renderer: PNG frames of rods, tracers and the periodic box.
//!
//! Each frame has two views side by side (see [`camera`] for the exact
//! mapping): on the left the box seen down the z axis (orthographic), on the
//! right an oblique perspective view. The rod is a lit tube whose
//! cross-section follows D1/D2, with a stripe along the D1 side so that
//! twist is visible; tracers are red dots with fading trails; the simulated
//! time is written in the top-left corner. Geometry is built on the CPU each
//! frame, drawn with 4× MSAA and a depth buffer into an sRGB texture, and
//! read back into an [`image::RgbaImage`].

pub mod camera;
mod mesh;
mod text;

pub use camera::{
    OBLIQUE_AZIMUTH_DEG, OBLIQUE_ELEVATION_DEG, TOP_MARGIN, ViewKind, ViewRect, top_view_scale,
    view_rects,
};
pub use mesh::{STRIPE_HALF_WIDTH, TUBE_SEGMENTS};
pub use text::{draw_text, text_size};

use crate::device::GpuContext;
use crate::rod::Rod;
use anyhow::{Context, Result, bail, ensure};
use camera::Camera;
use glam::{DMat3, DVec2, DVec3};
use image::RgbaImage;
use mesh::{Mesh, PixelSizes, Vertex, linear_rgba};
use std::path::Path;

/// Default image size of a frame: two square 640×640 views.
pub const DEFAULT_WIDTH: u32 = 1280;
pub const DEFAULT_HEIGHT: u32 = 640;
/// Default tube radius as a fraction of the box length L.
pub const DEFAULT_TUBE_RADIUS_FRACTION: f64 = 0.01;
/// MSAA sample count.
pub const SAMPLES: u32 = 4;
/// Scale of the 8×8 font for the time label.
pub const LABEL_SCALE: u32 = 2;
/// Offset in pixels of the time label's top-left corner.
pub const LABEL_ORIGIN: (u32, u32) = (8, 8);

const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;
const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// One rod to draw: a curve of points with their triads (columns D1, D2, D3).
#[derive(Clone, Copy, Debug)]
pub struct RodView<'a> {
    pub positions: &'a [DVec3],
    pub triads: &'a [DMat3],
    /// Whether the last point connects to the first.
    pub closed: bool,
}

impl<'a> RodView<'a> {
    /// A closed rod (the simulator's rods are closed curves).
    pub fn closed(positions: &'a [DVec3], triads: &'a [DMat3]) -> Self {
        RodView {
            positions,
            triads,
            closed: true,
        }
    }
}

impl<'a> From<&'a Rod> for RodView<'a> {
    /// Closed or open as the rod is (open rods get end caps).
    fn from(rod: &'a Rod) -> Self {
        RodView {
            positions: &rod.x,
            triads: &rod.triad,
            closed: rod.closed,
        }
    }
}

/// Everything drawn in one frame.
#[derive(Clone, Debug)]
pub struct Frame<'a> {
    /// Edge length L of the periodic box [0, L]³.
    pub box_length: f64,
    /// Rods, unwrapped positions drawn as given.
    pub rods: Vec<RodView<'a>>,
    /// Draw D1 as short line glyphs along each rod.
    pub glyphs: bool,
    /// Current tracer positions.
    pub tracers: &'a [DVec3],
    /// Trail of each tracer, oldest to newest (trail i belongs to tracer i;
    /// missing or empty trails draw no trail). Jumps longer than L/2 in any
    /// coordinate (periodic wrap) break the trail.
    pub trails: &'a [Vec<DVec3>],
    /// Simulated time, written on the frame as `t = 12.34 s`.
    pub time: f64,
    /// Tube radius; None for `DEFAULT_TUBE_RADIUS_FRACTION · L`.
    pub tube_radius: Option<f64>,
}

impl<'a> Frame<'a> {
    /// An empty frame of box length L at time t.
    pub fn new(box_length: f64, time: f64) -> Self {
        Frame {
            box_length,
            rods: Vec::new(),
            glyphs: false,
            tracers: &[],
            trails: &[],
            time,
            tube_radius: None,
        }
    }

    pub fn with_rod(mut self, rod: impl Into<RodView<'a>>) -> Self {
        self.rods.push(rod.into());
        self
    }

    pub fn with_tracers(mut self, tracers: &'a [DVec3], trails: &'a [Vec<DVec3>]) -> Self {
        self.tracers = tracers;
        self.trails = trails;
        self
    }

    pub fn with_glyphs(mut self, glyphs: bool) -> Self {
        self.glyphs = glyphs;
        self
    }

    pub fn with_tube_radius(mut self, radius: f64) -> Self {
        self.tube_radius = Some(radius);
        self
    }

    /// The tube radius drawn.
    pub fn tube_radius(&self) -> f64 {
        self.tube_radius
            .unwrap_or(DEFAULT_TUBE_RADIUS_FRACTION * self.box_length)
    }

    /// The label written on the frame.
    pub fn label(&self) -> String {
        format!("t = {:.2} s", self.time)
    }

    fn validate(&self) -> Result<()> {
        let l = self.box_length;
        ensure!(
            l.is_finite() && l > 0.0,
            "box length must be positive and finite, got {l}"
        );
        let r = self.tube_radius();
        ensure!(
            r.is_finite() && r > 0.0,
            "tube radius must be positive and finite, got {r}"
        );
        for (k, rod) in self.rods.iter().enumerate() {
            ensure!(
                rod.positions.len() == rod.triads.len(),
                "rod {k}: {} positions but {} triads",
                rod.positions.len(),
                rod.triads.len()
            );
            ensure!(
                rod.positions.len() >= 2,
                "rod {k}: needs at least 2 points, has {}",
                rod.positions.len()
            );
            if let Some(i) = (0..rod.positions.len())
                .find(|&i| !(rod.positions[i].is_finite() && rod.triads[i].is_finite()))
            {
                bail!(
                    "rod {k}: point {i} is not finite (position {}, triad columns {}, {}, {})",
                    rod.positions[i],
                    rod.triads[i].x_axis,
                    rod.triads[i].y_axis,
                    rod.triads[i].z_axis
                );
            }
        }
        ensure!(
            self.tracers.iter().all(|p| p.is_finite())
                && self.trails.iter().flatten().all(|p| p.is_finite()),
            "tracer positions or trails are not finite"
        );
        Ok(())
    }
}

/// Colours of the frame, sRGB bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Style {
    pub background: [u8; 3],
    pub tube: [u8; 3],
    pub stripe: [u8; 3],
    pub box_edges: [u8; 3],
    pub tracer: [u8; 3],
    pub glyph: [u8; 3],
    pub text: [u8; 3],
}

impl Default for Style {
    fn default() -> Self {
        Style {
            background: [255, 255, 255],
            tube: [40, 90, 200],
            stripe: [255, 214, 40],
            box_edges: [110, 110, 110],
            tracer: [220, 25, 25],
            glyph: [20, 150, 70],
            text: [0, 0, 0],
        }
    }
}

/// Uniforms of one view; matches `View` in render_scene.wgsl.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct ViewUniform {
    view_proj: [f32; 16],
    eye: [f32; 4],
    light: [f32; 4],
    viewport: [f32; 4],
    stripe: [f32; 4],
}

/// Offset of the second view's uniforms; a multiple of every adapter's
/// `min_uniform_buffer_offset_alignment` (at most 256).
const UNIFORM_STRIDE: u64 = 256;

/// Renders frames of a fixed size. Owns its targets and grows its geometry
/// buffers as needed; one per movie.
pub struct Renderer {
    device: wgpu::Device,
    queue: wgpu::Queue,
    width: u32,
    height: u32,
    /// Colours; may be changed between frames.
    pub style: Style,
    /// Azimuth and elevation (degrees) of the oblique view; may be changed
    /// between frames. Elevation is clamped to ±89° (z stays up).
    pub oblique: (f64, f64),
    opaque: wgpu::RenderPipeline,
    translucent: wgpu::RenderPipeline,
    uniforms: wgpu::Buffer,
    bind_groups: [wgpu::BindGroup; 2],
    msaa_view: wgpu::TextureView,
    resolve: wgpu::Texture,
    resolve_view: wgpu::TextureView,
    depth_view: wgpu::TextureView,
    readback: wgpu::Buffer,
    padded_row: u32,
    vertices: Option<(wgpu::Buffer, u64)>,
    indices: Option<(wgpu::Buffer, u64)>,
}

impl Renderer {
    /// A renderer of `width × height` frames on `ctx`'s device. Errors when
    /// either side is 0 (or the width below 2: each view needs a column) or
    /// above the adapter's `max_texture_dimension_2d`.
    pub fn new(ctx: &GpuContext, width: u32, height: u32) -> Result<Self> {
        let max = ctx.limits.max_texture_dimension_2d;
        if width < 2 || height == 0 || width > max || height > max {
            bail!(
                "cannot render {width}×{height} frames on {}: width must be 2..={max} and \
                 height 1..={max} pixels (max_texture_dimension_2d of the adapter)",
                ctx.summary.name
            );
        }
        let padded_row = (width * 4).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT)
            * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let readback_size = u64::from(padded_row) * u64::from(height);
        if readback_size > ctx.limits.max_buffer_size {
            bail!(
                "cannot render {width}×{height} frames on {}: the read-back buffer of {readback_size} \
                 bytes exceeds max_buffer_size {}",
                ctx.summary.name,
                ctx.limits.max_buffer_size
            );
        }
        let device = ctx.device.clone();
        let queue = ctx.queue.clone();
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);

        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("render_scene"),
            source: wgpu::ShaderSource::Wgsl(
                include_str!("../../shaders/render_scene.wgsl").into(),
            ),
        });
        let bgl = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("render view"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: wgpu::BufferSize::new(
                        std::mem::size_of::<ViewUniform>() as u64
                    ),
                },
                count: None,
            }],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("render"),
            bind_group_layouts: &[Some(&bgl)],
            immediate_size: 0,
        });
        let pipeline = |label: &str, translucent: bool| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(&layout),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some("vs_main"),
                    compilation_options: Default::default(),
                    buffers: &[wgpu::VertexBufferLayout {
                        array_stride: std::mem::size_of::<Vertex>() as u64,
                        step_mode: wgpu::VertexStepMode::Vertex,
                        attributes: &mesh::VERTEX_ATTRIBUTES,
                    }],
                },
                primitive: wgpu::PrimitiveState {
                    topology: wgpu::PrimitiveTopology::TriangleList,
                    cull_mode: None,
                    ..Default::default()
                },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    depth_write_enabled: Some(!translucent),
                    depth_compare: Some(wgpu::CompareFunction::LessEqual),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: wgpu::MultisampleState {
                    count: SAMPLES,
                    mask: !0,
                    alpha_to_coverage_enabled: false,
                },
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some("fs_main"),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format: COLOR_FORMAT,
                        blend: Some(if translucent {
                            wgpu::BlendState::ALPHA_BLENDING
                        } else {
                            wgpu::BlendState::REPLACE
                        }),
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        let opaque = pipeline("render opaque", false);
        let translucent = pipeline("render translucent", true);

        let uniforms = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("render views"),
            size: 2 * UNIFORM_STRIDE,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let bind_group = |k: u64| {
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("render view"),
                layout: &bgl,
                entries: &[wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                        buffer: &uniforms,
                        offset: k * UNIFORM_STRIDE,
                        size: wgpu::BufferSize::new(std::mem::size_of::<ViewUniform>() as u64),
                    }),
                }],
            })
        };
        let bind_groups = [bind_group(0), bind_group(1)];

        let size = wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        };
        let texture = |label: &str, samples: u32, format, usage| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size,
                mip_level_count: 1,
                sample_count: samples,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let msaa = texture(
            "render msaa",
            SAMPLES,
            COLOR_FORMAT,
            wgpu::TextureUsages::RENDER_ATTACHMENT,
        );
        let resolve = texture(
            "render resolve",
            1,
            COLOR_FORMAT,
            wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        );
        let depth = texture(
            "render depth",
            SAMPLES,
            DEPTH_FORMAT,
            wgpu::TextureUsages::RENDER_ATTACHMENT,
        );
        let readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("render readback"),
            size: readback_size,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        if let Some(e) = pollster::block_on(scope.pop()) {
            bail!("cannot set up the renderer on {}: {e}", ctx.summary.name);
        }
        Ok(Renderer {
            msaa_view: msaa.create_view(&Default::default()),
            resolve_view: resolve.create_view(&Default::default()),
            depth_view: depth.create_view(&Default::default()),
            device,
            queue,
            width,
            height,
            style: Style::default(),
            oblique: (OBLIQUE_AZIMUTH_DEG, OBLIQUE_ELEVATION_DEG),
            opaque,
            translucent,
            uniforms,
            bind_groups,
            resolve,
            readback,
            padded_row,
            vertices: None,
            indices: None,
        })
    }

    /// A renderer of the default size, 1280×640.
    pub fn with_default_size(ctx: &GpuContext) -> Result<Self> {
        Renderer::new(ctx, DEFAULT_WIDTH, DEFAULT_HEIGHT)
    }

    pub fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    /// Image coordinates of world point `p` in one view of a frame with box
    /// length L (continuous; pixel (i, j) covers [i, i+1) × [j, j+1)).
    /// None when the point is behind the eye.
    pub fn project(&self, view: ViewKind, box_length: f64, p: DVec3) -> Option<DVec2> {
        Camera::with_oblique(
            view,
            self.width,
            self.height,
            box_length,
            self.oblique.0,
            self.oblique.1,
        )
        .project(p)
    }

    /// Where the time label is drawn: (x, y, width, height) in pixels,
    /// including its backing plate.
    pub fn label_rect(&self, frame: &Frame<'_>) -> (u32, u32, u32, u32) {
        let (w, h) = text_size(&frame.label(), LABEL_SCALE);
        let pad = 2 * LABEL_SCALE;
        (
            LABEL_ORIGIN.0 - pad,
            LABEL_ORIGIN.1 - pad,
            w + 2 * pad,
            h + 2 * pad,
        )
    }

    fn ensure_buffer(
        device: &wgpu::Device,
        slot: &mut Option<(wgpu::Buffer, u64)>,
        need: u64,
        usage: wgpu::BufferUsages,
        label: &str,
    ) {
        if slot.as_ref().is_some_and(|(_, cap)| *cap >= need) {
            return;
        }
        let cap = need.next_power_of_two().max(1 << 16);
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: cap,
            usage: usage | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        *slot = Some((buffer, cap));
    }

    /// Draw one frame and read it back.
    pub fn render(&mut self, frame: &Frame<'_>) -> Result<RgbaImage> {
        frame.validate()?;
        let mesh = Mesh::build(frame, &self.style, PixelSizes::for_height(self.height));
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);

        let vbytes: &[u8] = bytemuck::cast_slice(&mesh.vertices);
        let indices: Vec<u32> = mesh
            .opaque
            .iter()
            .chain(&mesh.translucent)
            .copied()
            .collect();
        let ibytes: &[u8] = bytemuck::cast_slice(&indices);
        Self::ensure_buffer(
            &self.device,
            &mut self.vertices,
            vbytes.len() as u64,
            wgpu::BufferUsages::VERTEX,
            "render vertices",
        );
        Self::ensure_buffer(
            &self.device,
            &mut self.indices,
            ibytes.len() as u64,
            wgpu::BufferUsages::INDEX,
            "render indices",
        );
        let (vbuf, _) = self.vertices.as_ref().expect("allocated");
        let (ibuf, _) = self.indices.as_ref().expect("allocated");
        if !vbytes.is_empty() {
            self.queue.write_buffer(vbuf, 0, vbytes);
        }
        if !ibytes.is_empty() {
            self.queue.write_buffer(ibuf, 0, ibytes);
        }

        let stripe = linear_rgba(self.style.stripe, STRIPE_HALF_WIDTH);
        let cameras = [ViewKind::Top, ViewKind::Oblique].map(|k| {
            Camera::with_oblique(
                k,
                self.width,
                self.height,
                frame.box_length,
                self.oblique.0,
                self.oblique.1,
            )
        });
        for (k, cam) in cameras.iter().enumerate() {
            let u = ViewUniform {
                view_proj: cam.view_proj_f32().to_cols_array(),
                eye: cam.eye.as_vec4().to_array(),
                light: cam.light.as_vec3().extend(0.0).to_array(),
                viewport: [cam.rect.width as f32, cam.rect.height as f32, 0.0, 0.0],
                stripe,
            };
            self.queue.write_buffer(
                &self.uniforms,
                k as u64 * UNIFORM_STRIDE,
                bytemuck::bytes_of(&u),
            );
        }

        let bg = linear_rgba(self.style.background, 1.0);
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("render frame"),
            });
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("render frame"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &self.msaa_view,
                    depth_slice: None,
                    resolve_target: Some(&self.resolve_view),
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color {
                            r: f64::from(bg[0]),
                            g: f64::from(bg[1]),
                            b: f64::from(bg[2]),
                            a: 1.0,
                        }),
                        store: wgpu::StoreOp::Discard,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &self.depth_view,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(1.0),
                        store: wgpu::StoreOp::Discard,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            let n_opaque = mesh.opaque.len() as u32;
            let n_all = indices.len() as u32;
            if n_all > 0 {
                pass.set_vertex_buffer(0, vbuf.slice(..));
                pass.set_index_buffer(ibuf.slice(..), wgpu::IndexFormat::Uint32);
                for (k, cam) in cameras.iter().enumerate() {
                    let r = cam.rect;
                    pass.set_viewport(r.x0 as f32, 0.0, r.width as f32, r.height as f32, 0.0, 1.0);
                    pass.set_scissor_rect(r.x0, 0, r.width, r.height);
                    pass.set_bind_group(0, &self.bind_groups[k], &[]);
                    pass.set_pipeline(&self.opaque);
                    pass.draw_indexed(0..n_opaque, 0, 0..1);
                    if n_all > n_opaque {
                        pass.set_pipeline(&self.translucent);
                        pass.draw_indexed(n_opaque..n_all, 0, 0..1);
                    }
                }
                // The scissor must cover the whole frame when the pass ends:
                // wgpu's GL backend resolves the MSAA target there with
                // glBlitFramebuffer, which obeys the scissor test, so with the
                // last view's rect still set only that view (the right half)
                // was resolved and the top view stayed transparent. Vulkan's
                // resolve ignores the scissor, so this changes nothing there.
                pass.set_scissor_rect(0, 0, self.width, self.height);
            }
        }
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &self.resolve,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &self.readback,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(self.padded_row),
                    rows_per_image: Some(self.height),
                },
            },
            wgpu::Extent3d {
                width: self.width,
                height: self.height,
                depth_or_array_layers: 1,
            },
        );
        self.queue.submit([encoder.finish()]);
        if let Some(e) = pollster::block_on(scope.pop()) {
            bail!("rendering a frame failed: {e}");
        }

        let (tx, rx) = std::sync::mpsc::channel();
        self.readback.map_async(wgpu::MapMode::Read, .., move |r| {
            let _ = tx.send(r);
        });
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .context("waiting for the frame")?;
        rx.recv()
            .context("the read-back mapping was dropped")?
            .context("cannot map the read-back buffer")?;
        let row = (self.width * 4) as usize;
        let mut pixels = Vec::with_capacity(row * self.height as usize);
        {
            let data = self.readback.get_mapped_range(..);
            for y in 0..self.height as usize {
                let start = y * self.padded_row as usize;
                pixels.extend_from_slice(&data[start..start + row]);
            }
        }
        self.readback.unmap();
        let mut img = RgbaImage::from_raw(self.width, self.height, pixels)
            .context("read-back size mismatch")?;

        let (x, y, w, h) = self.label_rect(frame);
        text::fill_rect(&mut img, x, y, w, h, self.style.background, 0.8);
        draw_text(
            &mut img,
            LABEL_ORIGIN.0,
            LABEL_ORIGIN.1,
            &frame.label(),
            LABEL_SCALE,
            self.style.text,
        );
        Ok(img)
    }

    /// Render one frame straight to a PNG file.
    pub fn render_png(&mut self, frame: &Frame<'_>, path: impl AsRef<Path>) -> Result<()> {
        let img = self.render(frame)?;
        save_png(&img, path)
    }
}

/// An image as the bytes of the PNG file [`save_png`] writes.
pub fn encode_png(img: &RgbaImage) -> Result<Vec<u8>> {
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Png)
        .context("cannot encode the frame as PNG")?;
    Ok(out.into_inner())
}

/// Write an image as PNG.
pub fn save_png(img: &RgbaImage, path: impl AsRef<Path>) -> Result<()> {
    let path = path.as_ref();
    img.save_with_format(path, image::ImageFormat::Png)
        .with_context(|| format!("cannot write {}", path.display()))
}
