//! The two cameras of a frame and where they put points on the image.
//!
//! The image is split into two views side by side: the left one
//! `[0, width/2)` looks down the z axis, the right one `[width/2, width)`
//! looks at the box obliquely. Both are centred on the box centre
//! `(L/2, L/2, L/2)`.
//!
//! Top view (orthographic): with `s = min(view width, height) / (L (1 + 2 TOP_MARGIN))`
//! pixels per unit length, a point `(x, y, z)` lands at image coordinates
//! `(view_x0 + view_width/2 + (x - L/2) s, height/2 - (y - L/2) s)`, where
//! pixel `(i, j)` covers `[i, i+1) × [j, j+1)`: x to the right, y up, the
//! square `[0, L]²` filling the shorter side less a margin of `TOP_MARGIN·L`.
//!
//! Oblique view (perspective): the eye looks at the box centre from azimuth
//! `OBLIQUE_AZIMUTH_DEG` (measured from −y towards +x) and elevation
//! `OBLIQUE_ELEVATION_DEG`, z up, far enough that the box's circumscribed
//! sphere fits the shorter side.

use glam::{DMat4, DVec2, DVec3, DVec4, Mat4};

/// Margin around the box in the top view, as a fraction of L on each side.
pub const TOP_MARGIN: f64 = 0.05;
/// Azimuth of the oblique eye, degrees from −y towards +x.
pub const OBLIQUE_AZIMUTH_DEG: f64 = 30.0;
/// Elevation of the oblique eye above the xy plane, degrees.
pub const OBLIQUE_ELEVATION_DEG: f64 = 30.0;
/// Half the field of view across the shorter side of the oblique view, degrees.
const OBLIQUE_HALF_FOV_DEG: f64 = 15.0;

/// Which of the two views.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ViewKind {
    /// Left: down the z axis, orthographic.
    Top,
    /// Right: oblique, perspective.
    Oblique,
}

/// A view's rectangle on the image, in pixels.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ViewRect {
    pub x0: u32,
    pub width: u32,
    pub height: u32,
}

/// One view's camera: matrices and lighting directions, world space.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Camera {
    pub rect: ViewRect,
    pub view_proj: DMat4,
    /// Eye position (w = 1) or direction towards the eye (w = 0).
    pub eye: DVec4,
    /// Direction towards the key light.
    pub light: DVec3,
}

/// The rectangles of the two views for an image of `width × height`.
pub fn view_rects(width: u32, height: u32) -> [ViewRect; 2] {
    let left = width / 2;
    [
        ViewRect {
            x0: 0,
            width: left,
            height,
        },
        ViewRect {
            x0: left,
            width: width - left,
            height,
        },
    ]
}

/// Pixels per unit length in the top view.
pub fn top_view_scale(width: u32, height: u32, box_length: f64) -> f64 {
    let r = view_rects(width, height)[0];
    f64::from(r.width.min(r.height)) / (box_length * (1.0 + 2.0 * TOP_MARGIN))
}

/// World to view space (right-handed, the eye looking down −z).
fn look_at(eye: DVec3, target: DVec3, up: DVec3) -> DMat4 {
    let f = (target - eye).normalize();
    let s = f.cross(up).normalize();
    let u = s.cross(f);
    DMat4::from_cols(
        DVec4::new(s.x, u.x, -f.x, 0.0),
        DVec4::new(s.y, u.y, -f.y, 0.0),
        DVec4::new(s.z, u.z, -f.z, 0.0),
        DVec4::new(-s.dot(eye), -u.dot(eye), f.dot(eye), 1.0),
    )
}

/// Orthographic projection of a right-handed view space to wgpu's clip
/// space (depth 0 at `near`, 1 at `far`).
fn orthographic(left: f64, right: f64, bottom: f64, top: f64, near: f64, far: f64) -> DMat4 {
    let (w, h, d) = (right - left, top - bottom, far - near);
    DMat4::from_cols(
        DVec4::new(2.0 / w, 0.0, 0.0, 0.0),
        DVec4::new(0.0, 2.0 / h, 0.0, 0.0),
        DVec4::new(0.0, 0.0, -1.0 / d, 0.0),
        DVec4::new(-(right + left) / w, -(top + bottom) / h, -near / d, 1.0),
    )
}

/// Perspective projection of a right-handed view space to wgpu's clip
/// space (depth 0 at `near`, 1 at `far`).
fn perspective(fov_y: f64, aspect: f64, near: f64, far: f64) -> DMat4 {
    let f = 1.0 / (0.5 * fov_y).tan();
    DMat4::from_cols(
        DVec4::new(f / aspect, 0.0, 0.0, 0.0),
        DVec4::new(0.0, f, 0.0, 0.0),
        DVec4::new(0.0, 0.0, far / (near - far), -1.0),
        DVec4::new(0.0, 0.0, near * far / (near - far), 0.0),
    )
}

/// A key light up and to the left of the eye, slightly in front.
fn light_for(to_eye: DVec3, right: DVec3, up: DVec3) -> DVec3 {
    (to_eye - 0.5 * right + 0.7 * up).normalize()
}

impl Camera {
    #[cfg(test)]
    pub fn new(kind: ViewKind, width: u32, height: u32, box_length: f64) -> Camera {
        Camera::with_oblique(
            kind,
            width,
            height,
            box_length,
            OBLIQUE_AZIMUTH_DEG,
            OBLIQUE_ELEVATION_DEG,
        )
    }

    /// As `new`, with the oblique view's azimuth and elevation in degrees.
    pub fn with_oblique(
        kind: ViewKind,
        width: u32,
        height: u32,
        box_length: f64,
        azimuth_deg: f64,
        elevation_deg: f64,
    ) -> Camera {
        let rects = view_rects(width, height);
        let l = box_length;
        let c = DVec3::splat(0.5 * l);
        match kind {
            ViewKind::Top => {
                let rect = rects[0];
                let s = top_view_scale(width, height, l);
                let hw = 0.5 * f64::from(rect.width) / s;
                let hh = 0.5 * f64::from(rect.height) / s;
                let eye = c + DVec3::new(0.0, 0.0, 10.0 * l);
                let view = look_at(eye, c, DVec3::Y);
                let proj = orthographic(-hw, hw, -hh, hh, 0.0, 20.0 * l);
                Camera {
                    rect,
                    view_proj: proj * view,
                    eye: DVec4::new(0.0, 0.0, 1.0, 0.0),
                    light: light_for(DVec3::Z, DVec3::X, DVec3::Y),
                }
            }
            ViewKind::Oblique => {
                let rect = rects[1];
                let (sa, ca) = azimuth_deg.to_radians().sin_cos();
                let (se, ce) = elevation_deg.clamp(-89.0, 89.0).to_radians().sin_cos();
                let to_eye = DVec3::new(sa * ce, -ca * ce, se);
                let half = OBLIQUE_HALF_FOV_DEG.to_radians();
                // The cube's circumscribed sphere fits the field of view.
                let radius = l * 3f64.sqrt() / 2.0;
                let dist = radius / half.sin();
                let eye = c + dist * to_eye;
                let aspect = f64::from(rect.width.max(1)) / f64::from(rect.height.max(1));
                let fov_y = if aspect >= 1.0 {
                    2.0 * half
                } else {
                    2.0 * (half.tan() / aspect).atan()
                };
                let view = look_at(eye, c, DVec3::Z);
                let proj = perspective(fov_y, aspect, 0.05 * dist, dist + 20.0 * l);
                let right = DVec3::Z.cross(to_eye).normalize();
                let up = to_eye.cross(right);
                Camera {
                    rect,
                    view_proj: proj * view,
                    eye: eye.extend(1.0),
                    light: light_for(to_eye, right, up),
                }
            }
        }
    }

    pub fn view_proj_f32(&self) -> Mat4 {
        self.view_proj.as_mat4()
    }

    /// Image coordinates of a world point (see the module docs); None
    /// behind the eye.
    pub fn project(&self, p: DVec3) -> Option<DVec2> {
        let c = self.view_proj * p.extend(1.0);
        if c.w <= 0.0 {
            return None;
        }
        let ndc = c.truncate().truncate() / c.w;
        let r = self.rect;
        Some(DVec2::new(
            f64::from(r.x0) + (ndc.x + 1.0) * 0.5 * f64::from(r.width),
            (1.0 - ndc.y) * 0.5 * f64::from(r.height),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn top_view_matches_the_documented_formula() {
        let (w, h, l) = (400, 200, 10.0);
        let cam = Camera::new(ViewKind::Top, w, h, l);
        let s = top_view_scale(w, h, l);
        for p in [
            DVec3::new(5.0, 5.0, 5.0),
            DVec3::new(0.0, 10.0, 3.0),
            DVec3::new(7.5, 2.5, 9.0),
        ] {
            let got = cam.project(p).unwrap();
            let want = DVec2::new(100.0 + (p.x - 5.0) * s, 100.0 - (p.y - 5.0) * s);
            assert!((got - want).length() < 1e-9, "{got} vs {want}");
        }
    }

    #[test]
    fn projections_map_near_and_far_to_depth_0_and_1() {
        let p = perspective(1.0, 2.0, 0.5, 40.0);
        let near = p * DVec4::new(0.0, 0.0, -0.5, 1.0);
        let far = p * DVec4::new(0.0, 0.0, -40.0, 1.0);
        assert!((near.z / near.w).abs() < 1e-12 && (far.z / far.w - 1.0).abs() < 1e-12);
        let o = orthographic(-1.0, 1.0, -2.0, 2.0, 0.0, 10.0);
        assert!(
            ((o * DVec4::new(0.0, 2.0, -10.0, 1.0)) - DVec4::new(0.0, 1.0, 1.0, 1.0)).length()
                < 1e-12
        );
        let v = look_at(DVec3::new(0.0, 0.0, 5.0), DVec3::ZERO, DVec3::Y);
        assert!(
            (v * DVec4::new(1.0, 2.0, 0.0, 1.0) - DVec4::new(1.0, 2.0, -5.0, 1.0)).length() < 1e-12
        );
    }

    #[test]
    fn oblique_view_keeps_the_box_inside() {
        let (w, h, l) = (400, 200, 10.0);
        let cam = Camera::new(ViewKind::Oblique, w, h, l);
        for i in 0..8 {
            let p = DVec3::new(
                l * f64::from(i & 1),
                l * f64::from((i >> 1) & 1),
                l * f64::from((i >> 2) & 1),
            );
            let q = cam.project(p).unwrap();
            assert!(
                q.x > 200.0 && q.x < 400.0 && q.y > 0.0 && q.y < 200.0,
                "{p} -> {q}"
            );
        }
        let c = cam.project(DVec3::splat(5.0)).unwrap();
        assert!((c - DVec2::new(300.0, 100.0)).length() < 1e-9);
    }
}
