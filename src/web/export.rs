//! §3.5 Exporting the animation from the page: every frame of the timeline drawn by a second
//! renderer on the viewport's device into an offscreen target at the chosen size and
//! background, read back, then encoded (GIF with one palette, or a sprite sheet with its atlas).
//! Each call does one frame's worth of work, so the page stays responsive and can cancel.

use crate::deform::depth;
use crate::doc::Document;
use crate::export::frames_zip::FramesZip;
use crate::export::png_rows::PngRows;
use crate::export::{check_size, frame_ms, gif, sheet, unpremultiply, ExportError};
use crate::render::readback::{Readback, FORMAT};
use crate::render::scene::textured;
use crate::render::{Fit, RenderError, Renderer};
use image::RgbaImage;

/// Most bytes of frames an export may hold at once.
const MAX_EXPORT_BYTES: u64 = 768_000_000;

#[derive(Debug, thiserror::Error)]
pub enum Failure {
    #[error(transparent)]
    Export(#[from] ExportError),
    #[error(transparent)]
    Render(#[from] RenderError),
}

/// What an export makes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Kind {
    Gif,
    Sheet,
    /// PNG frames in a zip.
    Frames,
    /// The frames themselves, for the page's video encoder.
    Pixels,
}

enum Stage {
    Rendering,
    Encoding(Box<gif::GifWriter>, usize),
    /// The sheet's PNG being written, band by band, and its atlas.
    Sheet(Box<PngRows>, String),
    /// The zip of PNG frames being filled, and the next frame to add.
    Zipping(Box<FramesZip>, usize),
    Done(Vec<u8>, Option<String>),
}

pub struct Export {
    kind: Kind,
    renderer: Renderer,
    target: Readback,
    fit: Fit,
    frames: Vec<i64>,
    /// Frames drawn so far, and those read back (one behind while a readback is on its way).
    drawn: usize,
    images: Vec<RgbaImage>,
    transparent: bool,
    frame_ms: u32,
    stage: Stage,
}

impl Export {
    /// Sets up an export of every frame of the timeline at `size` over `background` (None is
    /// transparent), with a renderer on `device`.
    pub fn new(
        doc: &Document,
        device: wgpu::Device,
        queue: wgpu::Queue,
        kind: Kind,
        size: [u32; 2],
        background: Option<[u8; 3]>,
    ) -> Result<Export, Failure> {
        check_size(size[0], size[1])?;
        // Every frame is kept until the end (one palette, one sheet): refuse what would not fit
        // in the page's memory rather than run out halfway.
        let frames = u64::from(doc.timeline().length);
        let bytes = frames * u64::from(size[0]) * u64::from(size[1]) * 4;
        if bytes > MAX_EXPORT_BYTES {
            return Err(Failure::Export(ExportError::BadSize(format!(
                "{frames} frames at {}×{} would need {:.1} GB; choose a smaller size or fewer frames (up to {} MB)",
                size[0],
                size[1],
                bytes as f64 / 1e9,
                MAX_EXPORT_BYTES / 1_000_000
            ))));
        }
        let mut renderer = Renderer::new(device, queue, FORMAT);
        let target = Readback::new(&renderer, size)?;
        let m = doc.model();
        renderer.set_shared_image(doc.picture_shared());
        renderer.set_mesh(
            &textured(&m.vertices, &m.vertices, [m.width, m.height]),
            &m.triangles,
            [m.width, m.height],
        );
        renderer.set_overlay(&[]);
        renderer.set_background(background);
        let timeline = doc.timeline();
        Ok(Export {
            kind,
            renderer,
            target,
            fit: Fit::contain([m.width, m.height], size, 0.0),
            frames: (0..i64::from(timeline.length)).collect(),
            drawn: 0,
            images: Vec::new(),
            transparent: background.is_none(),
            frame_ms: frame_ms(timeline.fps),
            stage: Stage::Rendering,
        })
    }

    /// Does the next piece of work; returns how far the export is, 0 to 1 (1: `result` is ready).
    pub fn step(&mut self, doc: &Document) -> Result<f64, Failure> {
        let n = self.frames.len();
        match &mut self.stage {
            Stage::Rendering => {
                if self.drawn > self.images.len() {
                    match self.target.poll(&self.renderer)? {
                        None => return Ok(self.progress()),
                        Some(mut img) => {
                            if self.transparent {
                                unpremultiply(&mut img);
                            }
                            self.images.push(img);
                        }
                    }
                }
                if self.images.len() < n {
                    self.draw(doc, self.frames[self.images.len()]);
                } else {
                    self.stage = match self.kind {
                        Kind::Gif => {
                            let palette = gif::Palette::learn(&self.images, self.transparent)?;
                            let [w, h] = self.target.size();
                            Stage::Encoding(
                                Box::new(gif::GifWriter::new(palette, w, h, self.frame_ms)?),
                                0,
                            )
                        }
                        Kind::Frames => Stage::Zipping(Box::default(), 0),
                        Kind::Pixels => Stage::Done(Vec::new(), None),
                        Kind::Sheet => {
                            let (img, atlas) =
                                sheet::sprite_sheet(&self.images, "sheet.png", self.frame_ms)?;
                            Stage::Sheet(Box::new(PngRows::new(img)?), atlas)
                        }
                    };
                }
            }
            Stage::Encoding(writer, next) => {
                if let Some(img) = self.images.get(*next) {
                    writer.add(img)?;
                    *next += 1;
                    return Ok(self.progress());
                }
                // Every frame is in: the file is finished below.
                if let Stage::Encoding(writer, _) =
                    std::mem::replace(&mut self.stage, Stage::Rendering)
                {
                    self.stage = Stage::Done(writer.finish()?, None);
                }
            }
            Stage::Zipping(zip, next) => {
                if let Some(img) = self.images.get(*next) {
                    zip.add(img)?;
                    *next += 1;
                    return Ok(self.progress());
                }
                if let Stage::Zipping(zip, _) = std::mem::replace(&mut self.stage, Stage::Rendering)
                {
                    self.stage = Stage::Done(zip.finish()?, None);
                }
            }
            Stage::Sheet(rows, atlas) => {
                if rows.step()? {
                    let bytes = rows.bytes().unwrap_or_default();
                    let atlas = std::mem::take(atlas);
                    self.stage = Stage::Done(bytes, Some(atlas));
                }
            }
            Stage::Done(..) => {}
        }
        Ok(self.progress())
    }

    /// The file (and for a sheet, its atlas) once `step` has reached 1.
    pub fn result(&self) -> Option<(&[u8], Option<&str>)> {
        match &self.stage {
            Stage::Done(bytes, atlas) => Some((bytes, atlas.as_deref())),
            _ => None,
        }
    }

    /// Frame `k` as rendered (straight alpha), once rendering is over.
    pub fn frame(&self, k: usize) -> Option<&RgbaImage> {
        matches!(self.stage, Stage::Done(..))
            .then(|| self.images.get(k))
            .flatten()
    }

    fn progress(&self) -> f64 {
        let n = self.frames.len().max(1) as f64;
        match &self.stage {
            Stage::Rendering => 0.7 * self.images.len() as f64 / n,
            // Short of 1 until the file is finished.
            Stage::Encoding(_, k) | Stage::Zipping(_, k) => 0.7 + 0.29 * *k as f64 / n,
            Stage::Sheet(rows, _) => 0.7 + 0.29 * rows.progress(),
            Stage::Done(..) => 1.0,
        }
    }

    fn draw(&mut self, doc: &Document, frame: i64) {
        let m = doc.model();
        let shape = doc.shape_at(frame);
        let positions: Vec<[f32; 2]> = if shape.positions.len() == m.vertices.len() {
            shape
                .positions
                .iter()
                .map(|p| [p.x as f32, p.y as f32])
                .collect()
        } else {
            m.vertices.clone()
        };
        let order = match (doc.deformer(), doc.depth_at(frame)) {
            (Ok(d), Some(depth)) => {
                depth::draw_order(&m.triangles, &d.decomposition().region, &depth)
            }
            _ => m.triangles.clone(),
        };
        self.renderer
            .set_vertices(&textured(&positions, &m.vertices, [m.width, m.height]));
        self.renderer.set_triangles(&order);
        self.target.render(&self.renderer, &self.fit, true, false);
        self.drawn += 1;
    }
}
