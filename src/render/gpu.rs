//! GPU-side data layouts shared with the WGSL shaders (keep in sync with `shaders/*.wgsl`).

use bytemuck::{Pod, Zeroable};

/// Most layers the tissue pass shades individually; deeper layers share the last tint.
pub const MAX_LAYERS: usize = 8;

/// Per-frame uniforms (`Globals` in every shader).
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct Globals {
    /// Display space → clip.
    pub view_proj: [[f32; 4]; 4],
    /// Clip → display space.
    pub inv_view_proj: [[f32; 4]; 4],
    /// Eye position (display units); w = 1 for an orthographic camera.
    pub eye: [f32; 4],
    /// Viewport width, height (px) and their inverses.
    pub viewport: [f32; 4],
    /// Light direction (towards the light); w = 1 to anti-alias mesh silhouettes in the shader.
    pub light: [f32; 4],
    /// Block minimum corner (display units); w = exaggeration.
    pub block_min: [f32; 4],
    /// Block maximum corner (display units); w = 1 to draw the mm grid.
    pub block_max: [f32; 4],
    /// Background colour, linear RGBA.
    pub background: [f32; 4],
    /// x = layer count, y = 1 to encode sRGB in the shader (non-sRGB target), z = grid minor
    /// spacing in y/x (display units), w = grid minor spacing in z (mm).
    pub params: [f32; 4],
    /// Layer start depths, mm (4 per vec4).
    pub layer_start: [[f32; 4]; 2],
    /// Layer end depths, mm.
    pub layer_end: [[f32; 4]; 2],
    /// Layer tints, linear RGBA (alpha = opacity per 40 mm of tissue crossed).
    pub layer_tint: [[f32; 4]; MAX_LAYERS],
}

/// A lit mesh vertex (display space).
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct MeshVertex {
    /// Position, display units.
    pub position: [f32; 3],
    /// Unit normal.
    pub normal: [f32; 3],
    /// Linear RGBA.
    pub color: [f32; 4],
}

/// One obstacle shell to ray-cast (an instance of `shell.wgsl`): the points within `radius`
/// of the segment `from`–`to`, world mm (a sphere when they coincide).
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct ShellInstance {
    /// Segment start, world mm.
    pub from: [f32; 3],
    /// Radius, mm.
    pub radius: f32,
    /// Segment end, world mm.
    pub to: [f32; 3],
    /// Unused (keeps `color` 16-byte aligned).
    pub pad: f32,
    /// Linear RGBA (alpha blended).
    pub color: [f32; 4],
}

/// An unlit translucent vertex (display space).
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct FlatVertex {
    /// Position, display units.
    pub position: [f32; 3],
    /// Linear RGBA (alpha blended).
    pub color: [f32; 4],
}

/// One screen-space line segment (an instance: 6 vertices expand it to a quad).
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct LineInstance {
    /// Start: display units, or pixels (x right, y down) when `screen` = 1.
    pub a: [f32; 3],
    /// Width, px.
    pub width: f32,
    /// End, same space as `a`.
    pub b: [f32; 3],
    /// 1 = `a`/`b` are pixel coordinates; 0 = display space.
    pub screen: f32,
    /// Linear RGBA.
    pub color: [f32; 4],
}

/// A single-sample 2-D texture of `size` pixels (one mip level).
pub fn texture_2d(
    device: &wgpu::Device,
    label: &str,
    size: [u32; 2],
    format: wgpu::TextureFormat,
    usage: wgpu::TextureUsages,
) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d {
            width: size[0],
            height: size[1],
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage,
        view_formats: &[],
    })
}
