// Scene shader of the headless renderer (src/render/). One vertex format
// serves three kinds of primitive, so a frame is one vertex and one index
// buffer drawn once per view:
//   kind 0: lit surface (the rod tube). aux = outward normal,
//           extra.x = angle around the tube in turns (0 = D1 side),
//           extra.y = 1 where the D1 stripe is painted.
//   kind 1: screen-space disc vertex (tracer dots). extra = offset in pixels.
//   kind 2: screen-space thick line (box edges, trails, D1 glyphs).
//           aux = the segment's other endpoint, extra.x = side (±1),
//           extra.y = how far (in half widths) the end extends past the
//           endpoint, width = half width in pixels.
// Screen-space kinds get their pixel size from the view's viewport, so the
// same geometry is correct in both views.

struct View {
    view_proj: mat4x4<f32>,
    // xyz: eye position (w = 1, perspective) or direction towards the eye
    // (w = 0, orthographic).
    eye: vec4<f32>,
    // Direction towards the key light, world space.
    light: vec4<f32>,
    // Viewport width and height in pixels.
    viewport: vec4<f32>,
    // Colour of the D1 stripe (linear RGB) and its half width in turns (w).
    stripe: vec4<f32>,
};

@group(0) @binding(0) var<uniform> view: View;

struct VertexIn {
    @location(0) pos: vec3<f32>,
    @location(1) kind: f32,
    @location(2) aux: vec3<f32>,
    @location(3) width: f32,
    @location(4) color: vec4<f32>,
    @location(5) extra: vec2<f32>,
};

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) color: vec4<f32>,
    @location(3) extra: vec2<f32>,
    @location(4) @interpolate(flat) kind: f32,
};

fn to_pixels(c: vec4<f32>) -> vec2<f32> {
    return c.xy / c.w * 0.5 * view.viewport.xy;
}

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
    var out: VertexOut;
    var clip = view.view_proj * vec4<f32>(v.pos, 1.0);
    let px_to_ndc = 2.0 / view.viewport.xy;
    if (v.kind > 1.5) {
        let other = view.view_proj * vec4<f32>(v.aux, 1.0);
        let d = to_pixels(other) - to_pixels(clip);
        let len = length(d);
        var along = vec2<f32>(1.0, 0.0);
        if (len > 1e-6) {
            along = d / len;
        }
        let perp = vec2<f32>(-along.y, along.x);
        // Widen sideways; opaque lines also extend past the endpoint by the
        // half width so that consecutive segments join without notches.
        let off = (perp * v.extra.x - along * v.extra.y) * v.width;
        clip = vec4<f32>(clip.xy + off * px_to_ndc * clip.w, clip.zw);
    } else if (v.kind > 0.5) {
        clip = vec4<f32>(clip.xy + v.extra * px_to_ndc * clip.w, clip.zw);
    }
    out.clip = clip;
    out.world = v.pos;
    out.normal = v.aux;
    out.color = v.color;
    out.extra = v.extra;
    out.kind = v.kind;
    return out;
}

@fragment
fn fs_main(f: VertexOut) -> @location(0) vec4<f32> {
    if (f.kind > 0.5) {
        return f.color;
    }
    var base = f.color.rgb;
    if (f.extra.y > 0.5) {
        // Distance in turns from the D1 side; the seam sits at 0 ≡ 1.
        let u = fract(f.extra.x);
        let dist = min(u, 1.0 - u);
        if (dist < view.stripe.w) {
            base = view.stripe.rgb;
        }
    }
    var to_eye = normalize(view.eye.xyz);
    if (view.eye.w > 0.5) {
        to_eye = normalize(view.eye.xyz - f.world);
    }
    var n = normalize(f.normal);
    if (dot(n, to_eye) < 0.0) {
        n = -n;
    }
    let l = normalize(view.light.xyz);
    let diffuse = max(dot(n, l), 0.0);
    // A weak fill light from the eye keeps the shadowed side readable.
    let fill = max(dot(n, to_eye), 0.0);
    let h = normalize(l + to_eye);
    let spec = pow(max(dot(n, h), 0.0), 40.0);
    let shade = 0.22 + 0.62 * diffuse + 0.22 * fill;
    let rgb = base * shade + vec3<f32>(0.35 * spec);
    return vec4<f32>(rgb, f.color.a);
}
