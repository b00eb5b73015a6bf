//! A GPU buffer that grows (to the next power of two) when more data arrives: each primitive's
//! renderer keeps its own and reuses it frame after frame.

/// A growable GPU buffer.
pub(super) struct GrowBuffer {
    buffer: Option<wgpu::Buffer>,
    capacity: u64,
    usage: wgpu::BufferUsages,
    label: &'static str,
}

impl GrowBuffer {
    /// An empty buffer for `usage` (copies into it are added).
    pub(super) fn new(label: &'static str, usage: wgpu::BufferUsages) -> Self {
        Self {
            buffer: None,
            capacity: 0,
            usage: usage | wgpu::BufferUsages::COPY_DST,
            label,
        }
    }

    /// Make room for `bytes`; returns true if the buffer was (re)created (contents lost).
    pub(super) fn reserve(&mut self, device: &wgpu::Device, bytes: u64) -> bool {
        if self.buffer.is_some() && bytes <= self.capacity {
            return false;
        }
        let capacity = bytes.max(4096).next_power_of_two();
        self.buffer = Some(device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(self.label),
            size: capacity,
            usage: self.usage,
            mapped_at_creation: false,
        }));
        self.capacity = capacity;
        true
    }

    /// Replace the contents with `data`.
    pub(super) fn upload(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, data: &[u8]) {
        self.reserve(device, data.len() as u64);
        if let Some(b) = &self.buffer
            && !data.is_empty()
        {
            queue.write_buffer(b, 0, data);
        }
    }

    /// Write `data` at byte `offset` (the buffer holds it: [`reserve`](Self::reserve) first).
    pub(super) fn write_at(&self, queue: &wgpu::Queue, offset: u64, data: &[u8]) {
        if let Some(b) = &self.buffer {
            queue.write_buffer(b, offset, data);
        }
    }

    /// The first `bytes` of the buffer, if it has any.
    pub(super) fn slice(&self, bytes: u64) -> Option<wgpu::BufferSlice<'_>> {
        self.buffer
            .as_ref()
            .filter(|_| bytes > 0)
            .map(|b| b.slice(..bytes))
    }

    /// Draw the first `count` elements of `T` it holds with `pipeline`: as vertices, or, with
    /// `instance_vertices`, as instances of that many vertices each. Nothing when empty.
    pub(super) fn draw<T>(
        &self,
        pass: &mut wgpu::RenderPass<'_>,
        pipeline: &wgpu::RenderPipeline,
        count: u32,
        instance_vertices: Option<u32>,
    ) {
        let bytes = u64::from(count) * std::mem::size_of::<T>() as u64;
        let Some(v) = self.slice(bytes) else {
            return;
        };
        pass.set_pipeline(pipeline);
        pass.set_vertex_buffer(0, v);
        match instance_vertices {
            Some(n) => pass.draw(0..n, 0..count),
            None => pass.draw(0..count, 0..1),
        }
    }
}
