//! [`Offscreen`]: a headless device plus a colour texture, for the `render` command, tests
//! and benchmarks. Prefers a hardware adapter and falls back to a software one (lavapipe).

use super::camera::Camera;
use super::error::RenderError;
use super::options::RenderOptions;
use super::renderer::SceneRenderer;
use crate::scene::SceneSnapshot;

/// Colour format of the offscreen texture (sRGB, so PNG bytes are display-ready).
pub const OFFSCREEN_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;

/// A headless renderer with its own device and colour texture.
pub struct Offscreen {
    device: wgpu::Device,
    queue: wgpu::Queue,
    info: wgpu::AdapterInfo,
    renderer: SceneRenderer,
    texture: wgpu::Texture,
    view: wgpu::TextureView,
    size: [u32; 2],
}

fn rank(t: wgpu::DeviceType) -> u8 {
    match t {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Other => 3,
        wgpu::DeviceType::Cpu => 4,
    }
}

fn check_size(size: [u32; 2], max: u32) -> Result<(), RenderError> {
    if size[0] == 0 || size[1] == 0 {
        return Err(RenderError::ZeroSize {
            width: size[0],
            height: size[1],
        });
    }
    if size[0] > max || size[1] > max {
        return Err(RenderError::TooLarge {
            width: size[0],
            height: size[1],
            max,
        });
    }
    Ok(())
}

impl Offscreen {
    /// A device (hardware preferred, software fallback) and a `size` px colour texture.
    /// `WGPU_BACKEND` (e.g. `vulkan`) restricts the backends tried.
    pub fn new(size: [u32; 2]) -> Result<Self, RenderError> {
        if size[0] == 0 || size[1] == 0 {
            return Err(RenderError::ZeroSize {
                width: size[0],
                height: size[1],
            });
        }
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
        desc.backends = wgpu::Backends::from_env().unwrap_or(wgpu::Backends::all());
        let instance = wgpu::Instance::new(desc);
        let mut adapters = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()));
        adapters.sort_by_key(|a| rank(a.get_info().device_type));
        let tried = adapters
            .iter()
            .map(|a| a.get_info().name)
            .collect::<Vec<_>>();
        let adapter = match adapters.into_iter().next() {
            Some(a) => a,
            None => pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
                power_preference: wgpu::PowerPreference::HighPerformance,
                force_fallback_adapter: true,
                compatible_surface: None,
                apply_limit_buckets: false,
            }))
            .map_err(|e| RenderError::NoAdapter {
                detail: format!(
                    "backends {:?}: {e}; adapters seen: {}",
                    desc_backends(),
                    tried.len()
                ),
            })?,
        };
        let info = adapter.get_info();
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("needlesteer offscreen"),
            required_features: wgpu::Features::empty(),
            required_limits: wgpu::Limits::downlevel_defaults().using_resolution(adapter.limits()),
            ..Default::default()
        }))
        .map_err(|e| RenderError::Device(format!("{} ({:?}): {e}", info.name, info.backend)))?;
        check_size(size, device.limits().max_texture_dimension_2d)?;
        let samples = SceneRenderer::preferred_sample_count(&info);
        let renderer = SceneRenderer::new(&device, OFFSCREEN_FORMAT, samples);
        let (texture, view) = Self::make_texture(&device, size);
        Ok(Self {
            device,
            queue,
            info,
            renderer,
            texture,
            view,
            size,
        })
    }

    fn make_texture(device: &wgpu::Device, size: [u32; 2]) -> (wgpu::Texture, wgpu::TextureView) {
        let texture = target_texture(
            device,
            "needlesteer offscreen colour",
            size,
            wgpu::TextureUsages::empty(),
        );
        let view = texture.create_view(&Default::default());
        (texture, view)
    }

    /// The adapter in use (name, backend, device type).
    pub fn adapter_info(&self) -> &wgpu::AdapterInfo {
        &self.info
    }

    /// The device, for callers that draw more into the texture.
    pub fn device(&self) -> &wgpu::Device {
        &self.device
    }

    /// The queue, for callers that draw more into the texture.
    pub fn queue(&self) -> &wgpu::Queue {
        &self.queue
    }

    /// The texture size, px.
    pub fn size(&self) -> [u32; 2] {
        self.size
    }

    /// The renderer (e.g. to query the sample count).
    pub fn renderer(&self) -> &SceneRenderer {
        &self.renderer
    }

    /// Resize the colour texture; a zero or too large size is refused and the old size kept.
    pub fn resize(&mut self, size: [u32; 2]) -> Result<(), RenderError> {
        check_size(size, self.device.limits().max_texture_dimension_2d)?;
        if size != self.size {
            let (texture, view) = Self::make_texture(&self.device, size);
            self.texture = texture;
            self.view = view;
            self.size = size;
        }
        Ok(())
    }

    /// Render a frame and wait until the GPU has finished it (no read-back).
    pub fn render(
        &mut self,
        snapshot: &SceneSnapshot,
        camera: &Camera,
        options: &RenderOptions,
    ) -> Result<(), RenderError> {
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("needlesteer offscreen frame"),
            });
        self.renderer.render(
            &self.device,
            &self.queue,
            &mut encoder,
            &self.texture,
            snapshot,
            camera,
            options,
        );
        let index = self.queue.submit([encoder.finish()]);
        self.device
            .poll(wgpu::PollType::Wait {
                submission_index: Some(index),
                timeout: None,
            })
            .map_err(|e| RenderError::Device(format!("waiting for the frame: {e}")))?;
        Ok(())
    }

    /// The texture's pixels as tightly packed RGBA8 (sRGB), rows top to bottom.
    pub fn read_rgba(&self) -> Result<Vec<u8>, RenderError> {
        let [w, h] = self.size;
        let row = w * 4;
        let padded =
            row.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let buffer = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("needlesteer read-back"),
            size: padded as u64 * h as u64,
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        let mut encoder = self.device.create_command_encoder(&Default::default());
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &self.texture,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &buffer,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(padded),
                    rows_per_image: Some(h),
                },
            },
            wgpu::Extent3d {
                width: w,
                height: h,
                depth_or_array_layers: 1,
            },
        );
        let index = self.queue.submit([encoder.finish()]);
        let (tx, rx) = std::sync::mpsc::channel();
        buffer.slice(..).map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        self.device
            .poll(wgpu::PollType::Wait {
                submission_index: Some(index),
                timeout: None,
            })
            .map_err(|e| RenderError::Device(format!("waiting for the read-back: {e}")))?;
        match rx.recv() {
            Ok(Ok(())) => {}
            Ok(Err(e)) => {
                return Err(RenderError::Device(format!(
                    "mapping the read-back buffer: {e}"
                )));
            }
            Err(_) => return Err(RenderError::Device("the read-back was never mapped".into())),
        }
        let mut out = Vec::with_capacity((row * h) as usize);
        {
            let data = buffer
                .slice(..)
                .get_mapped_range()
                .map_err(|e| RenderError::Device(format!("reading the read-back buffer: {e}")))?;
            for y in 0..h as usize {
                let start = y * padded as usize;
                out.extend_from_slice(&data[start..start + row as usize]);
            }
        }
        buffer.unmap();
        Ok(out)
    }

    /// Write the texture to a PNG file.
    pub fn save_png(&self, path: &std::path::Path) -> Result<(), RenderError> {
        let pixels = self.read_rgba()?;
        let name = path.display().to_string();
        let file = std::fs::File::create(path).map_err(|cause| RenderError::Io {
            path: name.clone(),
            cause,
        })?;
        let mut enc = png::Encoder::new(std::io::BufWriter::new(file), self.size[0], self.size[1]);
        enc.set_color(png::ColorType::Rgba);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
        let png_err = |e: png::EncodingError| RenderError::Png {
            path: name.clone(),
            message: e.to_string(),
        };
        let mut writer = enc.write_header().map_err(png_err)?;
        writer.write_image_data(&pixels).map_err(png_err)?;
        writer.finish().map_err(png_err)?;
        Ok(())
    }
}

fn desc_backends() -> wgpu::Backends {
    wgpu::Backends::from_env().unwrap_or(wgpu::Backends::all())
}

/// A colour texture of `size` px in [`OFFSCREEN_FORMAT`] that [`SceneRenderer::render`] draws
/// into with its tissue cache (`RENDER_ATTACHMENT | COPY_SRC | COPY_DST`, plus `extra_usage`,
/// e.g. `TEXTURE_BINDING` for a texture an app shows).
pub fn target_texture(
    device: &wgpu::Device,
    label: &str,
    size: [u32; 2],
    extra_usage: wgpu::TextureUsages,
) -> wgpu::Texture {
    super::gpu::texture_2d(
        device,
        label,
        size,
        OFFSCREEN_FORMAT,
        wgpu::TextureUsages::RENDER_ATTACHMENT
            | wgpu::TextureUsages::COPY_SRC
            | wgpu::TextureUsages::COPY_DST
            | extra_usage,
    )
}
