//! §3.5 An animation leaving the tool. `job` renders the document's frames (one frame pipeline
//! for the page and the CLI) and hands them to an encoder behind one trait (`encode`): a GIF
//! with one palette, an APNG, a sprite sheet with an atlas engines read, or PNG frames in a zip.
//! The encoders are pure pixels in, bytes out; no web types anywhere here.

pub mod apng;
pub mod encode;
pub mod frames_zip;
pub mod gif;
pub mod job;
pub mod png_rows;
pub mod settings;
pub mod sheet;
pub mod timing;

use image::RgbaImage;

/// Largest side of an exported frame.
pub const MAX_SIDE: u32 = 4096;

#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    #[error("{0}")]
    BadSize(String),
    #[error("there are no frames to export")]
    NoFrames,
    #[error("the frames are not all {0}×{1} pixels")]
    MixedSizes(u32, u32),
    #[error("cannot encode: {0}")]
    Encode(String),
}

/// Checks an export size before anything is rendered.
pub fn check_size(width: u32, height: u32) -> Result<(), ExportError> {
    if width == 0 || height == 0 || width > MAX_SIDE || height > MAX_SIDE {
        return Err(ExportError::BadSize(format!(
            "the export size must be 1 to {MAX_SIDE} pixels a side, got {width}×{height}"
        )));
    }
    Ok(())
}

/// Turns premultiplied pixels (as rendered over a transparent background) into straight alpha,
/// as PNG and GIF expect.
pub fn unpremultiply(img: &mut RgbaImage) {
    for p in img.pixels_mut() {
        let a = u32::from(p[3]);
        if a > 0 && a < 255 {
            for c in 0..3 {
                p[c] = ((u32::from(p[c]) * 255 + a / 2) / a).min(255) as u8;
            }
        }
    }
}

fn same_size(frames: &[RgbaImage]) -> Result<(u32, u32), ExportError> {
    let first = frames.first().ok_or(ExportError::NoFrames)?;
    let size = first.dimensions();
    if frames.iter().any(|f| f.dimensions() != size) {
        return Err(ExportError::MixedSizes(size.0, size.1));
    }
    Ok(size)
}
