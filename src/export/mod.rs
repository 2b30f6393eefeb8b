//! §3.5 An animation leaving the tool: its frames, rendered by the page's (or the CLI's) renderer,
//! written as a looping GIF with one palette for the whole animation, or as a sprite sheet with
//! an atlas that game engines read. Pure pixels in, bytes out: no GPU and no web types here.

pub mod frames_zip;
pub mod gif;
pub mod png_rows;
pub mod sheet;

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

/// The frame delay in milliseconds at a frame rate.
pub fn frame_ms(fps: f32) -> u32 {
    (1000.0 / f64::from(fps.clamp(1.0, 100.0))).round() as u32
}

fn same_size(frames: &[RgbaImage]) -> Result<(u32, u32), ExportError> {
    let first = frames.first().ok_or(ExportError::NoFrames)?;
    let size = first.dimensions();
    if frames.iter().any(|f| f.dimensions() != size) {
        return Err(ExportError::MixedSizes(size.0, size.1));
    }
    Ok(size)
}
