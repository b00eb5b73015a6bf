// The image tracker's B-mode frame as a textured quad at the probe plane (the texture holds the
// displayed, sRGB-encoded 8-bit gray).

struct VsIn {
    @location(0) position: vec3<f32>,
    @location(1) uv: vec2<f32>,
};

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) uv: vec2<f32>,
};

@group(1) @binding(0) var frame: texture_2d<f32>;
@group(1) @binding(1) var frame_sampler: sampler;

@vertex
fn vs_main(in: VsIn) -> VsOut {
    var out: VsOut;
    out.clip = g.view_proj * vec4<f32>(in.position, 1.0);
    out.uv = in.uv;
    return out;
}

@fragment
fn fs_main(in: VsOut) -> @location(0) vec4<f32> {
    let shown = textureSample(frame, frame_sampler, in.uv).r;
    // Back to linear light (the sRGB curve), so the target's encoding shows the scanner's gray.
    let lo = shown / 12.92;
    let hi = pow((shown + 0.055) / 1.055, 2.4);
    let lin = select(hi, lo, shown <= 0.04045);
    return output_color(vec4<f32>(lin, lin, lin, 0.9));
}
