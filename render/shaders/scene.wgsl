// FABCO feedback view: thick screen-space lines, shaded meshes and a pixel-space overlay.
// All colours are linear light; the target format does the sRGB encoding.

struct Globals {
    view_proj: mat4x4<f32>,
    // Viewport size in pixels (xy), unused (zw).
    viewport_px: vec4<f32>,
    // Direction towards the light (xyz), world frame.
    light_dir: vec4<f32>,
};

@group(0) @binding(0) var<uniform> g: Globals;

struct VsOut {
    @builtin(position) pos: vec4<f32>,
    @location(0) color: vec4<f32>,
    @location(1) normal: vec3<f32>,
};

// ---- thick lines: one instance per segment, six vertices (two triangles) each ----

struct LineIn {
    @location(0) p0: vec3<f32>,
    @location(1) p1: vec3<f32>,
    @location(2) c0: vec4<f32>,
    @location(3) c1: vec4<f32>,
    @location(4) width_px: f32,
};

@vertex
fn vs_line(@builtin(vertex_index) vi: u32, l: LineIn) -> VsOut {
    var along = array<f32, 6>(0.0, 1.0, 1.0, 0.0, 1.0, 0.0);
    var side = array<f32, 6>(-1.0, -1.0, 1.0, -1.0, 1.0, 1.0);
    let a = g.view_proj * vec4<f32>(l.p0, 1.0);
    let b = g.view_proj * vec4<f32>(l.p1, 1.0);
    let half_vp = 0.5 * g.viewport_px.xy;
    let sa = a.xy / a.w * half_vp;
    let sb = b.xy / b.w * half_vp;
    let d = sb - sa;
    let len = length(d);
    var dir = vec2<f32>(1.0, 0.0);
    if (len > 1e-6) {
        dir = d / len;
    }
    let normal = vec2<f32>(-dir.y, dir.x);
    let t = along[vi];
    let clip = mix(a, b, t);
    // Extend each segment by half its width at both ends so consecutive segments join.
    let offset_px = normal * side[vi] * 0.5 * l.width_px + dir * (2.0 * t - 1.0) * 0.5 * l.width_px;
    var out: VsOut;
    out.pos = vec4<f32>(clip.xy + offset_px / half_vp * clip.w, clip.z, clip.w);
    out.color = mix(l.c0, l.c1, t);
    out.normal = vec3<f32>(0.0, 0.0, 1.0);
    return out;
}

@fragment
fn fs_flat(in: VsOut) -> @location(0) vec4<f32> {
    return in.color;
}

// ---- meshes: triangle lists with normals, two-sided Lambert shading ----

struct MeshIn {
    @location(0) pos: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) color: vec4<f32>,
};

@vertex
fn vs_mesh(v: MeshIn) -> VsOut {
    var out: VsOut;
    out.pos = g.view_proj * vec4<f32>(v.pos, 1.0);
    out.color = v.color;
    out.normal = v.normal;
    return out;
}

@fragment
fn fs_mesh(in: VsOut) -> @location(0) vec4<f32> {
    let n = normalize(in.normal);
    let lambert = abs(dot(n, normalize(g.light_dir.xyz)));
    return vec4<f32>(in.color.rgb * (0.4 + 0.6 * lambert), in.color.a);
}

// ---- overlay: triangles in pixel coordinates (origin top left), drawn last ----

struct OverlayIn {
    @location(0) pos_px: vec2<f32>,
    @location(1) color: vec4<f32>,
};

@vertex
fn vs_overlay(v: OverlayIn) -> VsOut {
    var out: VsOut;
    let ndc = vec2<f32>(v.pos_px.x / g.viewport_px.x * 2.0 - 1.0, 1.0 - v.pos_px.y / g.viewport_px.y * 2.0);
    out.pos = vec4<f32>(ndc, 0.0, 1.0);
    out.color = v.color;
    out.normal = vec3<f32>(0.0, 0.0, 1.0);
    return out;
}
