// Shared by every pipeline (prepended with concat!/include_str!): the per-frame uniforms.
// Keep in sync with src/render/gpu.rs (Globals).

struct Globals {
    view_proj: mat4x4<f32>,
    inv_view_proj: mat4x4<f32>,
    eye: vec4<f32>,          // xyz eye (display units), w = 1 orthographic
    viewport: vec4<f32>,     // width, height, 1/width, 1/height (px)
    light: vec4<f32>,        // xyz towards the light, w = 1: shader anti-aliasing of silhouettes
    block_min: vec4<f32>,    // w = exaggeration
    block_max: vec4<f32>,    // w = 1: draw the grid
    background: vec4<f32>,
    params: vec4<f32>,       // x layer count, y encode sRGB, z grid step y/x (display), w grid step z (mm)
    layer_start: array<vec4<f32>, 2>,
    layer_end: array<vec4<f32>, 2>,
    layer_tint: array<vec4<f32>, 8>,
};

@group(0) @binding(0) var<uniform> g: Globals;

// Linear to sRGB when the target is not an sRGB format (the hardware encodes otherwise).
fn output_color(c: vec4<f32>) -> vec4<f32> {
    if (g.params.y > 0.5) {
        let lo = c.rgb * 12.92;
        let hi = 1.055 * pow(max(c.rgb, vec3<f32>(0.0)), vec3<f32>(1.0 / 2.4)) - 0.055;
        return vec4<f32>(select(hi, lo, c.rgb <= vec3<f32>(0.0031308)), c.a);
    }
    return c;
}
