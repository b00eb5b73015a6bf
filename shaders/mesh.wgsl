// Lit opaque meshes: the needle tube, the bevel glyph, the target sphere. On a software
// adapter (no MSAA) the silhouette is anti-aliased analytically from how edge-on the surface
// is (alpha from n·v over its screen derivative).

struct VsIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) color: vec4<f32>,
};

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) color: vec4<f32>,
};

@vertex
fn vs_main(in: VsIn) -> VsOut {
    var out: VsOut;
    out.clip = g.view_proj * vec4<f32>(in.position, 1.0);
    out.world = in.position;
    out.normal = in.normal;
    out.color = in.color;
    return out;
}

@fragment
fn fs_main(in: VsOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    var v: vec3<f32>;
    if (g.eye.w > 0.5) {
        // Orthographic: the view direction is the same everywhere.
        let a = g.inv_view_proj * vec4<f32>(0.0, 0.0, 0.0, 1.0);
        let b = g.inv_view_proj * vec4<f32>(0.0, 0.0, 1.0, 1.0);
        v = normalize(a.xyz / a.w - b.xyz / b.w);
    } else {
        v = normalize(g.eye.xyz - in.world);
    }
    var n = normalize(in.normal);
    let ndv_raw = dot(n, v);
    let cover = clamp(abs(ndv_raw) / max(fwidth(ndv_raw), 1e-5) * 1.2, 0.0, 1.0);
    if (!front) { n = -n; }
    let l = normalize(g.light.xyz);
    let diff = max(dot(n, l), 0.0);
    let h = normalize(l + v);
    let spec = pow(max(dot(n, h), 0.0), 40.0) * 0.35;
    let rim = pow(1.0 - abs(dot(n, v)), 3.0) * 0.15;
    let rgb = in.color.rgb * (0.30 + 0.75 * diff) + vec3<f32>(spec + rim);
    var alpha = in.color.a;
    if (g.light.w > 0.5) { alpha = alpha * cover; }
    return output_color(vec4<f32>(rgb, alpha));
}
