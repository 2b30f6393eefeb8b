//! Native rendering without a window (CLI `--png`, image tests): the same renderer drawing into a
//! texture that is copied back to memory. A software adapter such as llvmpipe is enough.

use super::gpu::{RenderError, Renderer};
use super::scene::{model_overlay, textured, Fit, ViewOptions};
use crate::template::Model;
use image::RgbaImage;

/// Target format: plain (non-sRGB) bytes, so the texture's bytes come back out unchanged.
const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;

/// Opens the default native adapter and device.
pub fn native_renderer() -> Result<Renderer, RenderError> {
    let instance =
        wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    let adapter =
        pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions::default()))
            .map_err(|e| RenderError::NoAdapter(e.to_string()))?;
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        label: Some("skelanim"),
        required_limits: adapter.limits(),
        ..Default::default()
    }))
    .map_err(|e| RenderError::Device(e.to_string()))?;
    Ok(Renderer::new(device, queue, FORMAT))
}

/// Draws the model over its picture at `size` pixels and returns the pixels. `rest` are the
/// texture positions of the model's vertices (the model's own vertices if it is not deformed).
pub fn render_model(
    renderer: &mut Renderer,
    model: &Model,
    rest: &[[f32; 2]],
    picture: &RgbaImage,
    view: &ViewOptions,
    size: [u32; 2],
) -> Result<RgbaImage, RenderError> {
    let fit = Fit::contain([model.width, model.height], size, 0.0);
    let image = [model.width, model.height];
    renderer.set_image(picture);
    renderer.set_mesh(
        &textured(&model.vertices, rest, image),
        &model.triangles,
        image,
    );
    renderer.set_overlay(&model_overlay(model, view, &fit, 1.0));
    render_to_image(renderer, &fit, view.texture, view.backdrop)
}

/// Renders one frame into an offscreen texture and reads it back.
pub fn render_to_image(
    renderer: &Renderer,
    fit: &Fit,
    textured: bool,
    backdrop: bool,
) -> Result<RgbaImage, RenderError> {
    let device = renderer.device();
    let [w, h] = fit.target;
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
    let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
    renderer.render(&view, fit, textured, backdrop);

    // Rows of a texture-to-buffer copy must be 256-byte aligned.
    let row = 4 * w;
    let padded =
        row.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("readback"),
        size: u64::from(padded) * u64::from(h),
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
        label: Some("readback"),
    });
    encoder.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo {
            texture: &texture,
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
    renderer.queue().submit(Some(encoder.finish()));
    let slice = buffer.slice(..);
    let (tx, rx) = std::sync::mpsc::channel();
    slice.map_async(wgpu::MapMode::Read, move |r| {
        let _ = tx.send(r);
    });
    device
        .poll(wgpu::PollType::Wait {
            submission_index: None,
            timeout: None,
        })
        .map_err(|e| RenderError::Readback(e.to_string()))?;
    rx.recv()
        .map_err(|e| RenderError::Readback(e.to_string()))?
        .map_err(|e| RenderError::Readback(e.to_string()))?;
    let mapped = slice
        .get_mapped_range()
        .map_err(|e| RenderError::Readback(e.to_string()))?;
    let mut out = Vec::with_capacity((row * h) as usize);
    for y in 0..h as usize {
        let start = y * padded as usize;
        out.extend_from_slice(&mapped[start..start + row as usize]);
    }
    drop(mapped);
    buffer.unmap();
    RgbaImage::from_raw(w, h, out).ok_or_else(|| RenderError::Readback("wrong buffer size".into()))
}
