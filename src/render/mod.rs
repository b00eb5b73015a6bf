//! The GPU scene renderer (wgpu + WGSL): draws a [`crate::scene::SceneSnapshot`] into a texture.
//!
//! The same [`SceneRenderer`] draws the app's 3D viewport and the offscreen PNG of
//! `needlesteer render` ([`Offscreen`]). World units are mm (x lateral, y deflection,
//! z insertion depth); the y and x axes are drawn exaggerated by
//! [`RenderOptions::exaggeration`] (the "display space"), z is never scaled.
//!
//! Passes, in one render pass: the tissue block and all its layers in ONE full-block pass
//! that computes the layer tints per pixel (plus the mm grid on the back walls); the opaque
//! meshes (needle tube, bevel glyph, target sphere); the translucent lit shells of the
//! obstacles and their margins; translucent flat geometry (ultrasound plane, sliding-surface
//! ribbon); screen-space lines with a width in pixels and analytic
//! anti-aliasing (block and layer outlines, desired path or plan with its fading re-plans, crosshair, axis triad, labels).

mod camera;
mod display;
mod error;
mod flat_renderer;
mod font;
mod geometry;
mod gpu;
mod grow_buffer;
mod image_quad;
mod line_renderer;
mod lines;
mod mesh_renderer;
mod moving_tissue;
mod obstacle_renderer;
mod obstacles;
mod offscreen;
mod options;
mod overlay;
mod pipelines;
mod renderer;
mod tissue_pass;
mod tube;
mod tube_renderer;

pub use camera::{Camera, ViewPreset};
pub use display::DisplaySpace;
pub use error::RenderError;
pub use moving_tissue::MOVING_SCALE;
pub use offscreen::{OFFSCREEN_FORMAT, Offscreen, target_texture};
pub use options::RenderOptions;
pub use renderer::{PreparedFrame, SceneRenderer};
