//! CPU geometry of one frame: the rod tubes, the box outline, tracers and
//! their trails, D1 glyphs. See shaders/render_scene.wgsl for the meaning of
//! each vertex field per kind.

use super::{Frame, RodView, Style};
use glam::{DVec3, Vec3};

/// Points around the tube's cross-section.
pub const TUBE_SEGMENTS: usize = 12;
/// Half width of the D1 stripe, in turns around the tube.
pub const STRIPE_HALF_WIDTH: f32 = 0.09;

const KIND_SURFACE: f32 = 0.0;
const KIND_DISC: f32 = 1.0;
const KIND_LINE: f32 = 2.0;

#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Vertex {
    pub pos: [f32; 3],
    pub kind: f32,
    pub aux: [f32; 3],
    pub width: f32,
    pub color: [f32; 4],
    pub extra: [f32; 2],
}

pub const VERTEX_ATTRIBUTES: [wgpu::VertexAttribute; 6] = wgpu::vertex_attr_array![
    0 => Float32x3,
    1 => Float32,
    2 => Float32x3,
    3 => Float32,
    4 => Float32x4,
    5 => Float32x2,
];

/// sRGB byte to linear intensity.
pub fn srgb_to_linear(c: u8) -> f32 {
    let c = f32::from(c) / 255.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

pub fn linear_rgba(c: [u8; 3], alpha: f32) -> [f32; 4] {
    [
        srgb_to_linear(c[0]),
        srgb_to_linear(c[1]),
        srgb_to_linear(c[2]),
        alpha,
    ]
}

fn f3(v: DVec3) -> [f32; 3] {
    let v: Vec3 = v.as_vec3();
    v.to_array()
}

/// Geometry of one frame: opaque triangles first, then translucent ones
/// (drawn after, without depth writes).
#[derive(Default)]
pub struct Mesh {
    pub vertices: Vec<Vertex>,
    pub opaque: Vec<u32>,
    pub translucent: Vec<u32>,
}

/// Sizes in pixels of the screen-space primitives, from the image height.
#[derive(Clone, Copy, Debug)]
pub struct PixelSizes {
    pub box_half_width: f32,
    pub trail_half_width: f32,
    pub glyph_half_width: f32,
    pub dot_radius: f32,
}

impl PixelSizes {
    pub fn for_height(height: u32) -> Self {
        let k = height as f32 / 640.0;
        PixelSizes {
            box_half_width: (1.0 * k).max(0.6),
            trail_half_width: (1.6 * k).max(0.8),
            glyph_half_width: (1.2 * k).max(0.6),
            dot_radius: (4.0 * k).max(2.0),
        }
    }
}

impl Mesh {
    fn push(&mut self, v: Vertex) -> u32 {
        let i = self.vertices.len() as u32;
        self.vertices.push(v);
        i
    }

    /// A screen-space line from a to b, as one quad.
    #[allow(clippy::too_many_arguments)]
    fn line(
        &mut self,
        a: DVec3,
        b: DVec3,
        half_width: f32,
        color_a: [f32; 4],
        color_b: [f32; 4],
        extend: f32,
        translucent: bool,
    ) {
        let mk = |p: DVec3, q: DVec3, side: f32, color: [f32; 4]| Vertex {
            pos: f3(p),
            kind: KIND_LINE,
            aux: f3(q),
            width: half_width,
            color,
            extra: [side, extend],
        };
        // At b the direction towards the other end is reversed, so is the side.
        let i0 = self.push(mk(a, b, -1.0, color_a));
        let i1 = self.push(mk(a, b, 1.0, color_a));
        let i2 = self.push(mk(b, a, 1.0, color_b));
        let i3 = self.push(mk(b, a, -1.0, color_b));
        let list = if translucent {
            &mut self.translucent
        } else {
            &mut self.opaque
        };
        list.extend_from_slice(&[i0, i1, i2, i0, i2, i3]);
    }

    /// A screen-space disc of `radius` pixels centred at p.
    fn disc(&mut self, p: DVec3, radius: f32, color: [f32; 4]) {
        const N: usize = 12;
        let mk = |off: [f32; 2]| Vertex {
            pos: f3(p),
            kind: KIND_DISC,
            aux: [0.0; 3],
            width: 0.0,
            color,
            extra: off,
        };
        let centre = self.push(mk([0.0, 0.0]));
        let first = self.vertices.len() as u32;
        for k in 0..N {
            let a = std::f32::consts::TAU * k as f32 / N as f32;
            self.push(mk([radius * a.cos(), radius * a.sin()]));
        }
        for k in 0..N as u32 {
            let next = (k + 1) % N as u32;
            self.opaque
                .extend_from_slice(&[centre, first + k, first + next]);
        }
    }

    /// The tube around one rod: rings whose cross-section frame follows
    /// D1/D2 (projected perpendicular to the discrete tangent), so twist
    /// shows as the stripe winding around.
    fn tube(&mut self, rod: &RodView<'_>, radius: f64, color: [f32; 4]) {
        let x = rod.positions;
        let n = x.len();
        let ring = TUBE_SEGMENTS + 1; // the seam is duplicated for the stripe coordinate
        let base = self.vertices.len() as u32;
        let mut frames = Vec::with_capacity(n);
        for i in 0..n {
            let (prev, next) = if rod.closed {
                (x[(i + n - 1) % n], x[(i + 1) % n])
            } else {
                (x[i.saturating_sub(1)], x[(i + 1).min(n - 1)])
            };
            let d3 = rod.triads[i].col(2);
            let t = (next - prev)
                .try_normalize()
                .unwrap_or(d3.normalize_or(DVec3::Z));
            let d1 = rod.triads[i].col(0);
            let d1 = (d1 - d1.dot(t) * t)
                .try_normalize()
                .unwrap_or_else(|| t.any_orthonormal_vector());
            let d2 = t.cross(d1);
            frames.push((t, d1, d2));
            for k in 0..ring {
                let u = k as f32 / TUBE_SEGMENTS as f32;
                let phi = std::f64::consts::TAU * k as f64 / TUBE_SEGMENTS as f64;
                let normal = phi.cos() * d1 + phi.sin() * d2;
                self.vertices.push(Vertex {
                    pos: f3(x[i] + radius * normal),
                    kind: KIND_SURFACE,
                    aux: f3(normal),
                    width: 0.0,
                    color,
                    extra: [u, 1.0],
                });
            }
        }
        let segments = if rod.closed { n } else { n - 1 };
        for i in 0..segments {
            let a = base + (i * ring) as u32;
            let b = base + (((i + 1) % n) * ring) as u32;
            for k in 0..TUBE_SEGMENTS as u32 {
                let (a0, a1, b0, b1) = (a + k, a + k + 1, b + k, b + k + 1);
                self.opaque.extend_from_slice(&[a0, b0, a1, a1, b0, b1]);
            }
        }
        if !rod.closed {
            for (i, sign) in [(0, -1.0), (n - 1, 1.0)] {
                let (t, d1, d2) = frames[i];
                let normal = sign * t;
                let mk = |p: DVec3| Vertex {
                    pos: f3(p),
                    kind: KIND_SURFACE,
                    aux: f3(normal),
                    width: 0.0,
                    color,
                    extra: [0.5, 0.0],
                };
                let centre = self.push(mk(x[i]));
                let first = self.vertices.len() as u32;
                for k in 0..TUBE_SEGMENTS {
                    let phi = std::f64::consts::TAU * k as f64 / TUBE_SEGMENTS as f64;
                    self.push(mk(x[i] + radius * (phi.cos() * d1 + phi.sin() * d2)));
                }
                for k in 0..TUBE_SEGMENTS as u32 {
                    let next = (k + 1) % TUBE_SEGMENTS as u32;
                    self.opaque
                        .extend_from_slice(&[centre, first + k, first + next]);
                }
            }
        }
    }

    pub fn build(frame: &Frame<'_>, style: &Style, px: PixelSizes) -> Mesh {
        let mut m = Mesh::default();
        let l = frame.box_length;
        let radius = frame.tube_radius();

        let tube = linear_rgba(style.tube, 1.0);
        for rod in &frame.rods {
            m.tube(rod, radius, tube);
        }

        if frame.glyphs {
            let glyph = linear_rgba(style.glyph, 1.0);
            for rod in &frame.rods {
                let stride = rod.positions.len().div_ceil(64).max(1);
                for i in (0..rod.positions.len()).step_by(stride) {
                    let d1 = rod.triads[i].col(0).normalize_or_zero();
                    let a = rod.positions[i] + radius * d1;
                    let b = a + 5.0 * radius * d1;
                    m.line(a, b, px.glyph_half_width, glyph, glyph, 1.0, false);
                    m.disc(b, 1.6 * px.glyph_half_width + 0.5, glyph);
                }
            }
        }

        let edge = linear_rgba(style.box_edges, 1.0);
        for i in 0..8u32 {
            for axis in 0..3 {
                if i & (1 << axis) != 0 {
                    continue;
                }
                let corner = |j: u32| {
                    DVec3::new(
                        l * f64::from(j & 1),
                        l * f64::from((j >> 1) & 1),
                        l * f64::from((j >> 2) & 1),
                    )
                };
                m.line(
                    corner(i),
                    corner(i | (1 << axis)),
                    px.box_half_width,
                    edge,
                    edge,
                    1.0,
                    false,
                );
            }
        }

        let tracer = linear_rgba(style.tracer, 1.0);
        for (i, &p) in frame.tracers.iter().enumerate() {
            m.disc(p, px.dot_radius, tracer);
            let Some(trail) = frame.trails.get(i) else {
                continue;
            };
            let mut pts: Vec<DVec3> = trail.clone();
            if pts.last() != Some(&p) {
                pts.push(p);
            }
            let count = pts.len();
            let alpha = |k: usize| 0.1 + 0.75 * (k + 1) as f32 / count as f32;
            for k in 1..count {
                let (a, b) = (pts[k - 1], pts[k]);
                // A jump across the periodic box is not a path: break there.
                if (b - a).abs().max_element() > 0.5 * l {
                    continue;
                }
                let mut ca = tracer;
                ca[3] = alpha(k - 1);
                let mut cb = tracer;
                cb[3] = alpha(k);
                m.line(a, b, px.trail_half_width, ca, cb, 0.0, true);
            }
        }
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DMat3;

    #[test]
    fn closed_tube_has_one_quad_per_segment_and_face() {
        let n = 10;
        let x: Vec<DVec3> = (0..n)
            .map(|i| {
                let t = std::f64::consts::TAU * i as f64 / n as f64;
                DVec3::new(t.cos(), t.sin(), 0.0)
            })
            .collect();
        let q: Vec<DMat3> = (0..n)
            .map(|i| {
                let t = std::f64::consts::TAU * i as f64 / n as f64;
                let d3 = DVec3::new(-t.sin(), t.cos(), 0.0);
                DMat3::from_cols(DVec3::Z, d3.cross(DVec3::Z), d3)
            })
            .collect();
        let frame = Frame::new(4.0, 0.0).with_rod(RodView::closed(&x, &q));
        let m = Mesh::build(&frame, &Style::default(), PixelSizes::for_height(100));
        // tube: n*(12+1) vertices, n*12*2 triangles; box: 12 quads.
        assert_eq!(m.vertices.len(), n * 13 + 12 * 4);
        assert_eq!(m.opaque.len(), n * 12 * 6 + 12 * 6);
        assert!(m.translucent.is_empty());
        // Ring vertex 0 sits on the D1 side (here +z) at the tube radius.
        let r = frame.tube_radius() as f32;
        assert!((m.vertices[0].pos[2] - r).abs() < 1e-6);
    }
}
