//! Native rendering without a window (CLI `--png`, image tests): the same renderer drawing into a
//! texture that is copied back to memory. A software adapter such as llvmpipe is enough.

use super::gpu::{RenderError, Renderer};
use super::readback::{Readback, FORMAT};
use super::scene::{model_overlay, textured, Fit, ViewOptions};
use crate::template::Model;
use image::RgbaImage;

/// Opens the default native adapter and device.
pub fn native_device() -> Result<(wgpu::Device, wgpu::Queue), RenderError> {
    let instance =
        wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    let adapter =
        pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions::default()))
            .map_err(|e| RenderError::NoAdapter(e.to_string()))?;
    pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        label: Some("skelanim"),
        required_limits: adapter.limits(),
        ..Default::default()
    }))
    .map_err(|e| RenderError::Device(e.to_string()))
}

/// A renderer on the default native device.
pub fn native_renderer() -> Result<Renderer, RenderError> {
    let (device, queue) = native_device()?;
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
    let mut target = Readback::new(renderer, fit.target)?;
    target.render(renderer, fit, textured, backdrop);
    target.finish(renderer)
}
