// Screen-space lines: each instance is a segment expanded to a quad of its width in pixels
// (plus a 1 px feather); the fragment shader computes the distance to the segment in pixels
// and turns it into coverage (analytic anti-aliasing, round caps), so lines look the same
// with or without MSAA.

struct Inst {
    @location(0) a: vec3<f32>,
    @location(1) width: f32,
    @location(2) b: vec3<f32>,
    @location(3) screen: f32,
    @location(4) color: vec4<f32>,
};

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) local: vec2<f32>,            // along (px from a), across (px)
    @location(1) @interpolate(flat) len_hw: vec2<f32>, // segment length, half width (px)
    @location(2) color: vec4<f32>,
};

// Clip-space position -> (pixel xy with y up, ndc depth).
fn to_px(c: vec4<f32>) -> vec3<f32> {
    let ndc = c.xyz / c.w;
    return vec3<f32>((ndc.xy * 0.5 + 0.5) * g.viewport.xy, ndc.z);
}

@vertex
fn vs_main(@builtin(vertex_index) vi: u32, inst: Inst) -> VsOut {
    var pa: vec3<f32>;
    var pb: vec3<f32>;
    var out: VsOut;
    if (inst.screen > 0.5) {
        pa = vec3<f32>(inst.a.x, g.viewport.y - inst.a.y, 0.0);
        pb = vec3<f32>(inst.b.x, g.viewport.y - inst.b.y, 0.0);
    } else {
        var ca = g.view_proj * vec4<f32>(inst.a, 1.0);
        var cb = g.view_proj * vec4<f32>(inst.b, 1.0);
        let eps = 1e-4;
        if (ca.w < eps && cb.w < eps) {
            out.clip = vec4<f32>(2.0, 2.0, 2.0, 1.0);
            return out;
        }
        // Clip against the plane w = eps so a segment through the eye stays finite.
        if (ca.w < eps) { ca = mix(ca, cb, (eps - ca.w) / (cb.w - ca.w)); }
        if (cb.w < eps) { cb = mix(cb, ca, (eps - cb.w) / (ca.w - cb.w)); }
        pa = to_px(ca);
        pb = to_px(cb);
    }
    let d = pb.xy - pa.xy;
    let len = length(d);
    var dir = vec2<f32>(1.0, 0.0);
    if (len > 1e-4) { dir = d / len; }
    let nrm = vec2<f32>(-dir.y, dir.x);
    let hw = max(inst.width * 0.5, 0.5);
    let ext = hw + 1.0;
    var corners = array<vec2<f32>, 6>(
        vec2<f32>(0.0, -1.0), vec2<f32>(1.0, -1.0), vec2<f32>(1.0, 1.0),
        vec2<f32>(0.0, -1.0), vec2<f32>(1.0, 1.0), vec2<f32>(0.0, 1.0),
    );
    let c = corners[vi];
    let along = select(-ext, len + ext, c.x > 0.5);
    let across = c.y * ext;
    let px = pa.xy + dir * along + nrm * across;
    let z = select(pa.z, pb.z, c.x > 0.5);
    let ndc = px * g.viewport.zw * 2.0 - 1.0;
    out.clip = vec4<f32>(ndc, clamp(z, 0.0, 1.0), 1.0);
    out.local = vec2<f32>(along, across);
    out.len_hw = vec2<f32>(len, hw);
    out.color = inst.color;
    return out;
}

@fragment
fn fs_main(in: VsOut) -> @location(0) vec4<f32> {
    let u = in.local.x;
    let beyond = max(max(-u, u - in.len_hw.x), 0.0);
    let dist = length(vec2<f32>(beyond, in.local.y));
    let cover = clamp(in.len_hw.y + 0.5 - dist, 0.0, 1.0);
    if (cover <= 0.0) { discard; }
    return output_color(vec4<f32>(in.color.rgb, in.color.a * cover));
}
