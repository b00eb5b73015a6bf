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

// Corner `vi` (0–35) of the 6 faces × 2 triangles of the box `lo`–`hi`, from bit patterns. The
// faces wind counter-clockwise seen from inside, so culling back faces keeps the far walls
// (with the eye inside the box too).
fn box_corner(vi: u32, lo: vec3<f32>, hi: vec3<f32>) -> vec3<f32> {
    var faces = array<vec4<u32>, 6>(
        vec4<u32>(0u, 2u, 6u, 4u), // x = min
        vec4<u32>(1u, 5u, 7u, 3u), // x = max
        vec4<u32>(0u, 4u, 5u, 1u), // y = min
        vec4<u32>(2u, 3u, 7u, 6u), // y = max
        vec4<u32>(0u, 1u, 3u, 2u), // z = min
        vec4<u32>(4u, 6u, 7u, 5u), // z = max
    );
    var tri = array<u32, 6>(0u, 1u, 2u, 0u, 2u, 3u);
    let f = faces[vi / 6u];
    let corner = f[tri[vi % 6u]];
    return vec3<f32>(
        select(lo.x, hi.x, (corner & 1u) != 0u),
        select(lo.y, hi.y, (corner & 2u) != 0u),
        select(lo.z, hi.z, (corner & 4u) != 0u),
    );
}

// Corner `vi` of the tissue block: drawn by the tissue pass and by the scale-up of its coarse
// picture while the camera moves.
fn block_corner(vi: u32) -> vec3<f32> {
    return box_corner(vi, g.block_min.xyz, g.block_max.xyz);
}
