//! §3.5 The one export pipeline of the page and the CLI: each frame of a [`FrameSource`] (the
//! document's timeline, or frames solved beforehand) is drawn by a renderer of its own on the
//! given device into an offscreen target at the export's size and background, read back, and
//! the whole animation handed to the chosen encoder. Every call of `step` does one frame's worth
//! of work, so the page stays responsive and can cancel; the CLI runs it to the end.

use super::encode::{encoder, Encoder, Kind, Output, Plan};
use super::{unpremultiply, ExportError};
use crate::deform::posed::FrameSource;
use crate::render::readback::{Readback, FORMAT};
use crate::render::scene::textured;
use crate::render::{Fit, RenderError, Renderer};
use crate::template::Model;
use image::RgbaImage;
use std::sync::Arc;

/// Most bytes of frames an export may hold at once (every frame is kept until the end: one
/// palette, one sheet).
pub const MAX_EXPORT_BYTES: u64 = 768_000_000;

#[derive(Debug, thiserror::Error)]
pub enum Failure {
    #[error(transparent)]
    Export(#[from] ExportError),
    #[error(transparent)]
    Render(#[from] RenderError),
}

/// Checks an export before anything is opened or drawn: its settings, and that every frame
/// fits in memory at once.
pub fn check(plan: &Plan) -> Result<(), ExportError> {
    plan.settings.validate()?;
    if plan.count == 0 {
        return Err(ExportError::NoFrames);
    }
    let s = &plan.settings;
    let bytes = plan.count as u64 * u64::from(s.width) * u64::from(s.height) * 4;
    if bytes > MAX_EXPORT_BYTES {
        return Err(ExportError::BadSize(format!(
            "{} frames at {}×{} would need {:.1} GB; choose a smaller size or fewer frames (up to {} MB)",
            plan.count,
            s.width,
            s.height,
            bytes as f64 / 1e9,
            MAX_EXPORT_BYTES / 1_000_000
        )));
    }
    Ok(())
}

pub struct ExportJob {
    renderer: Renderer,
    target: Readback,
    fit: Fit,
    /// The model's rest vertices (the texture's coordinates) and the picture's size.
    rest: Vec<[f32; 2]>,
    image: [u32; 2],
    count: usize,
    /// Frames drawn so far, and those read back (one behind while a readback is on its way).
    drawn: usize,
    images: Vec<RgbaImage>,
    transparent: bool,
    encoder: Option<Box<dyn Encoder>>,
    result: Option<Output>,
}

impl ExportJob {
    /// An export of `plan.count` frames of `model` over `picture` as `kind`, drawn on `device`.
    pub fn new(
        device: wgpu::Device,
        queue: wgpu::Queue,
        model: &Model,
        picture: Arc<RgbaImage>,
        kind: Kind,
        plan: &Plan,
    ) -> Result<ExportJob, Failure> {
        check(plan)?;
        let encoder = encoder(kind, plan)?;
        let s = &plan.settings;
        let size = [s.width, s.height];
        let background = s.background()?;
        let mut renderer = Renderer::new(device, queue, FORMAT);
        let target = Readback::new(&renderer, size)?;
        let image = [model.width, model.height];
        renderer.set_shared_image(picture);
        renderer.set_mesh(
            &textured(&model.vertices, &model.vertices, image),
            &model.triangles,
            image,
        );
        renderer.set_overlay(&[]);
        renderer.set_background(background);
        Ok(ExportJob {
            renderer,
            target,
            fit: Fit::contain(image, size, 0.0),
            rest: model.vertices.clone(),
            image,
            count: plan.count,
            drawn: 0,
            images: Vec::with_capacity(plan.count),
            transparent: background.is_none(),
            encoder: Some(encoder),
            result: None,
        })
    }

    /// Does the next piece of work; how far the export is, 0 to 1 (1: `result` is ready).
    /// With `wait` (native only) a readback is waited for rather than polled.
    pub fn step(&mut self, source: &dyn FrameSource, wait: bool) -> Result<f64, Failure> {
        if self.images.len() < self.count {
            if self.drawn > self.images.len() {
                match self.collect(wait)? {
                    None => return Ok(self.progress()),
                    Some(mut img) => {
                        if self.transparent {
                            unpremultiply(&mut img);
                        }
                        self.images.push(img);
                    }
                }
            }
            if self.drawn < self.count {
                self.draw(source);
            }
            return Ok(self.progress());
        }
        if let Some(e) = &mut self.encoder {
            if e.step(&self.images)? {
                if let Some(e) = self.encoder.take() {
                    self.result = Some(e.finish()?);
                }
            }
        }
        Ok(self.progress())
    }

    /// Runs the export to the end (native: readbacks are waited for).
    #[cfg(not(target_arch = "wasm32"))]
    pub fn run(mut self, source: &dyn FrameSource) -> Result<(Output, Vec<RgbaImage>), Failure> {
        while self.step(source, true)? < 1.0 {}
        let out = self.result.take().unwrap_or_default();
        Ok((out, self.images))
    }

    /// The file once `step` has reached 1.
    pub fn result(&self) -> Option<&Output> {
        self.result.as_ref()
    }

    /// Frame `k` as rendered (straight alpha over transparency), once rendering is over.
    pub fn frame(&self, k: usize) -> Option<&RgbaImage> {
        (self.images.len() == self.count)
            .then(|| self.images.get(k))
            .flatten()
    }

    fn progress(&self) -> f64 {
        if self.result.is_some() {
            return 1.0;
        }
        let rendered = self.images.len() as f64 / self.count.max(1) as f64;
        let encoded = self.encoder.as_ref().map_or(1.0, |e| e.progress());
        // Short of 1 until the file is finished.
        0.7 * rendered + 0.29 * if rendered < 1.0 { 0.0 } else { encoded }
    }

    #[allow(unused_variables)]
    fn collect(&mut self, wait: bool) -> Result<Option<RgbaImage>, RenderError> {
        #[cfg(not(target_arch = "wasm32"))]
        if wait {
            return self.target.finish(&self.renderer).map(Some);
        }
        self.target.poll(&self.renderer)
    }

    fn draw(&mut self, source: &dyn FrameSource) {
        let mut f = source.posed_frame(self.drawn);
        if f.positions.len() != self.rest.len() {
            f.positions.clone_from(&self.rest);
        }
        self.renderer
            .set_vertices(&textured(&f.positions, &self.rest, self.image));
        self.renderer.set_triangles(&f.order);
        self.target.render(&self.renderer, &self.fit, true, false);
        self.drawn += 1;
    }
}
