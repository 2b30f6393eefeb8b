//! §3.5 Every export format behind one trait: an encoder takes the rendered frames (all of them,
//! in timeline order: a GIF's palette and a sheet need the whole animation) and makes its file a
//! piece at a time, so the page can yield between pieces and the CLI runs it to the end.

use super::settings::ExportSettings;
use super::timing::Playback;
use super::{apng, frames_zip, gif, sheet, ExportError};
use image::RgbaImage;

/// What an export makes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Gif,
    /// Animated PNG: full alpha and exact delays.
    Apng,
    /// One PNG with every frame and its atlas.
    Sheet,
    /// PNG frames in a zip.
    Frames,
    /// The frames themselves (the page's video encoder takes them).
    Pixels,
}

impl Kind {
    pub fn parse(name: &str) -> Result<Kind, ExportError> {
        Ok(match name {
            "gif" => Kind::Gif,
            "apng" => Kind::Apng,
            "sheet" => Kind::Sheet,
            "frames" => Kind::Frames,
            "pixels" => Kind::Pixels,
            other => {
                return Err(ExportError::BadSize(format!(
                    "there is no export called {other:?} (gif, apng, sheet, frames, pixels)"
                )))
            }
        })
    }
}

/// What every encoder is told: the timeline's frames, rate and playback, and the settings.
#[derive(Clone, Debug)]
pub struct Plan {
    /// Frames on the timeline (each rendered once; a ping-pong shows some twice).
    pub count: usize,
    pub fps: f32,
    pub playback: Playback,
    pub settings: ExportSettings,
    /// The sheet's file name, as its atlas refers to it.
    pub sheet_name: String,
}

/// A finished export: the file, and for a sprite sheet its atlas (JSON).
#[derive(Clone, Debug, Default)]
pub struct Output {
    pub file: Vec<u8>,
    pub atlas: Option<String>,
}

impl Output {
    pub fn file(file: Vec<u8>) -> Output {
        Output { file, atlas: None }
    }
}

pub trait Encoder {
    /// Does the next piece of work with every rendered frame at hand; true once it is whole.
    fn step(&mut self, frames: &[RgbaImage]) -> Result<bool, ExportError>;
    /// How far it is, 0 to 1.
    fn progress(&self) -> f64;
    /// The file, once `step` has returned true.
    fn finish(self: Box<Self>) -> Result<Output, ExportError>;
}

/// The encoder for `kind`.
pub fn encoder(kind: Kind, plan: &Plan) -> Result<Box<dyn Encoder>, ExportError> {
    plan.settings.validate()?;
    Ok(match kind {
        Kind::Gif => Box::new(gif::GifEncoder::new(plan)),
        Kind::Apng => Box::new(apng::ApngEncoder::new(plan)),
        Kind::Sheet => Box::new(sheet::SheetEncoder::new(plan)),
        Kind::Frames => Box::<frames_zip::FramesZip>::default(),
        Kind::Pixels => Box::new(Nothing),
    })
}

/// `kind` made from `frames` in one go (the CLI and the tests; the page steps).
pub fn encode(kind: Kind, plan: &Plan, frames: &[RgbaImage]) -> Result<Output, ExportError> {
    let mut e = encoder(kind, plan)?;
    while !e.step(frames)? {}
    e.finish()
}

/// The "pixels" export: the frames are the result.
struct Nothing;

impl Encoder for Nothing {
    fn step(&mut self, _: &[RgbaImage]) -> Result<bool, ExportError> {
        Ok(true)
    }

    fn progress(&self) -> f64 {
        1.0
    }

    fn finish(self: Box<Self>) -> Result<Output, ExportError> {
        Ok(Output::default())
    }
}
