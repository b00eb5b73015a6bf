// The tissue drawn at reduced resolution while the camera moves, scaled up to the frame: the
// block's far faces again (the tissue covers nothing else; the clear colour is outside it), each
// pixel the nearest coarse texel (a texel fetch costs a software rasteriser a third of a
// filtered sample, and the picture is refined as soon as the camera rests).

@group(1) @binding(0) var low: texture_2d<f32>;

@vertex
fn vs_main(@builtin(vertex_index) vi: u32) -> @builtin(position) vec4<f32> {
    return g.view_proj * vec4<f32>(block_corner(vi), 1.0);
}

@fragment
fn fs_main(@builtin(position) pos: vec4<f32>) -> @location(0) vec4<f32> {
    let dims = textureDimensions(low);
    let p = min(vec2<u32>(pos.xy * vec2<f32>(dims) * g.viewport.zw), dims - vec2<u32>(1u));
    return textureLoad(low, p, 0);
}
