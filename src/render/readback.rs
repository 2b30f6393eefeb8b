//! Rendering a frame into a texture and reading its pixels back, for the CLI's images and the
//! page's exports alike. Mapping a buffer is asynchronous in the browser, so a readback is started
//! by `render` and collected by `poll` once the GPU has finished (natively `finish` waits).

use super::gpu::{RenderError, Renderer};
use super::scene::Fit;
use image::RgbaImage;
use std::sync::{Arc, Mutex};

/// Target format: plain (non-sRGB) bytes, so the texture's bytes come back out unchanged.
pub const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;

type Mapped = Arc<Mutex<Option<Result<(), wgpu::BufferAsyncError>>>>;

/// One offscreen target of a fixed size and the buffer its pixels are copied into.
pub struct Readback {
    texture: wgpu::Texture,
    buffer: wgpu::Buffer,
    size: [u32; 2],
    /// Bytes per row in the buffer (rows of a copy are 256-byte aligned).
    padded: u32,
    /// Set by the map callback; `None` while a readback is on its way.
    mapped: Mapped,
    pending: bool,
}

impl Readback {
    /// A target for the renderer's device; `size` must fit its texture limit.
    pub fn new(renderer: &Renderer, size: [u32; 2]) -> Result<Self, RenderError> {
        let device = renderer.device();
        let max = device.limits().max_texture_dimension_2d;
        let [w, h] = size;
        if w == 0 || h == 0 || w > max || h > max {
            return Err(RenderError::Readback(format!(
                "a {w}×{h} image does not fit this graphics device (1 to {max} pixels a side)"
            )));
        }
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("offscreen"),
            size: wgpu::Extent3d {
                width: w,
                height: h,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let padded = (4 * w).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT)
            * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback"),
            size: u64::from(padded) * u64::from(h),
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        Ok(Readback {
            texture,
            buffer,
            size,
            padded,
            mapped: Arc::new(Mutex::new(None)),
            pending: false,
        })
    }

    pub fn size(&self) -> [u32; 2] {
        self.size
    }

    /// Draws the renderer's scene (made for a target of this size and `FORMAT`) and starts
    /// copying it back. One readback at a time: collect it with `poll` before the next.
    pub fn render(&mut self, renderer: &Renderer, fit: &Fit, textured: bool, backdrop: bool) {
        let view = self
            .texture
            .create_view(&wgpu::TextureViewDescriptor::default());
        renderer.render(&view, fit, textured, backdrop);
        let device = renderer.device();
        let [w, h] = self.size;
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("readback"),
        });
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &self.texture,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &self.buffer,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(self.padded),
                    rows_per_image: Some(h),
                },
            },
            wgpu::Extent3d {
                width: w,
                height: h,
                depth_or_array_layers: 1,
            },
        );
        renderer.queue().submit(Some(encoder.finish()));
        if let Ok(mut m) = self.mapped.lock() {
            *m = None;
        }
        let mapped = self.mapped.clone();
        self.buffer
            .slice(..)
            .map_async(wgpu::MapMode::Read, move |r| {
                if let Ok(mut m) = mapped.lock() {
                    *m = Some(r);
                }
            });
        self.pending = true;
    }

    /// The pixels of the last `render` if the GPU has finished it (premultiplied RGBA, as
    /// drawn), else `None`: call again later.
    pub fn poll(&mut self, renderer: &Renderer) -> Result<Option<RgbaImage>, RenderError> {
        if !self.pending {
            return Err(RenderError::Readback("nothing was rendered".into()));
        }
        // Browsers resolve the mapping by themselves; native and WebGL devices need a poll.
        let _ = renderer.device().poll(wgpu::PollType::Poll);
        let done = self.mapped.lock().ok().and_then(|mut m| m.take());
        match done {
            None => Ok(None),
            Some(Err(e)) => {
                self.pending = false;
                Err(RenderError::Readback(e.to_string()))
            }
            Some(Ok(())) => {
                self.pending = false;
                self.read().map(Some)
            }
        }
    }

    /// Waits for the last `render` (native only: a browser cannot block).
    #[cfg(not(target_arch = "wasm32"))]
    pub fn finish(&mut self, renderer: &Renderer) -> Result<RgbaImage, RenderError> {
        renderer
            .device()
            .poll(wgpu::PollType::Wait {
                submission_index: None,
                timeout: None,
            })
            .map_err(|e| RenderError::Readback(e.to_string()))?;
        self.poll(renderer)?
            .ok_or_else(|| RenderError::Readback("the copy did not finish".into()))
    }

    fn read(&self) -> Result<RgbaImage, RenderError> {
        let [w, h] = self.size;
        let row = 4 * w as usize;
        let slice = self.buffer.slice(..);
        let mapped = slice
            .get_mapped_range()
            .map_err(|e| RenderError::Readback(e.to_string()))?;
        let mut out = Vec::with_capacity(row * h as usize);
        for y in 0..h as usize {
            let start = y * self.padded as usize;
            out.extend_from_slice(&mapped[start..start + row]);
        }
        drop(mapped);
        self.buffer.unmap();
        RgbaImage::from_raw(w, h, out)
            .ok_or_else(|| RenderError::Readback("wrong buffer size".into()))
    }
}
