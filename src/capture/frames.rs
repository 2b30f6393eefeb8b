//! §4.1 The input sequence: every frame of an animated GIF composed onto the full canvas (the
//! decoder applies offsets and every disposal method), with its delay, or a list of still images
//! of one size. The frame count, the total pixels and each frame's own size are read from the
//! GIF's frame descriptors before any frame is decoded, so a huge or forged file is refused with
//! a message instead of exhausting memory.

use super::CaptureError;
use crate::template::mask::{check_size, decode_image};
use image::{AnimationDecoder, RgbaImage};
use std::io::Cursor;

/// Most frames a sequence may have.
pub const MAX_FRAMES: usize = 2000;
/// Most pixels over all frames (about 1.6 GB of RGBA at most).
pub const MAX_TOTAL_PIXELS: u64 = 400_000_000;
/// Browsers show delays under 2 centiseconds as 10; so does this.
const MIN_DELAY_MS: u32 = 20;
const SHORT_DELAY_MS: u32 = 100;

/// A decoded sequence: frames of one size and each one's delay (ms).
#[derive(Clone, Debug)]
pub struct Frames {
    pub images: Vec<RgbaImage>,
    pub delays_ms: Vec<u32>,
}

impl Frames {
    pub fn size(&self) -> (u32, u32) {
        self.images.first().map_or((0, 0), |f| f.dimensions())
    }
}

fn err(e: impl std::fmt::Display) -> CaptureError {
    CaptureError::Frames(e.to_string())
}

/// Decodes an animated GIF (a still picture of another format is one frame).
pub fn decode(bytes: &[u8]) -> Result<Frames, CaptureError> {
    decode_within(bytes, MAX_TOTAL_PIXELS)
}

/// `decode` with a tighter limit on the pixels of all frames (the page keeps two copies, one
/// for showing and one in the tracking worker).
pub fn decode_within(bytes: &[u8], max_pixels: u64) -> Result<Frames, CaptureError> {
    let max_pixels = max_pixels.min(MAX_TOTAL_PIXELS);
    let is_gif = bytes.starts_with(b"GIF87a") || bytes.starts_with(b"GIF89a");
    if !is_gif {
        let img = decode_image(bytes).map_err(err)?;
        return Ok(Frames {
            images: vec![img],
            delays_ms: vec![SHORT_DELAY_MS],
        });
    }
    let mut decoder = image::codecs::gif::GifDecoder::new(Cursor::new(bytes)).map_err(err)?;
    let (w, h) = image::ImageDecoder::dimensions(&decoder);
    check_size(w, h).map_err(err)?;
    scan_gif(bytes, w, h, max_pixels)?;
    // And what the decoder may allocate for one frame, whatever the descriptors said.
    let mut limits = image::Limits::default();
    limits.max_alloc = Some(u64::from(w) * u64::from(h) * 16);
    image::ImageDecoder::set_limits(&mut decoder, limits).map_err(err)?;
    let mut images = Vec::new();
    let mut delays_ms = Vec::new();
    for frame in decoder.into_frames() {
        let frame = frame.map_err(err)?;
        let (n, d) = frame.delay().numer_denom_ms();
        let ms = n.checked_div(d).unwrap_or(0);
        delays_ms.push(if ms < MIN_DELAY_MS {
            SHORT_DELAY_MS
        } else {
            ms
        });
        images.push(frame.into_buffer());
    }
    if images.is_empty() {
        return Err(CaptureError::Frames("the GIF has no frames".into()));
    }
    Ok(Frames { images, delays_ms })
}

/// Reads every frame descriptor of a `w`×`h` GIF without decoding a pixel: refuses more than
/// [`MAX_FRAMES`] frames or `max_pixels` in all, and a frame larger than the canvas (which no
/// encoder writes, and whose buffer the decoder would allocate at its claimed size).
fn scan_gif(bytes: &[u8], w: u32, h: u32, max_pixels: u64) -> Result<(), CaptureError> {
    let mut options = gif::DecodeOptions::new();
    options.skip_frame_decoding(true);
    let mut decoder = options.read_info(Cursor::new(bytes)).map_err(err)?;
    let per_frame = u64::from(w) * u64::from(h);
    let mut count = 0u64;
    // Each descriptor as it comes, before its data is read (skipped, not decoded).
    while let Some(frame) = decoder.next_frame_info().map_err(err)? {
        count += 1;
        if count > MAX_FRAMES as u64 || count * per_frame > max_pixels {
            return Err(CaptureError::Frames(format!(
                "the sequence is too long: at most {MAX_FRAMES} frames and {} megapixels in all",
                max_pixels / 1_000_000
            )));
        }
        if u32::from(frame.width) > w || u32::from(frame.height) > h {
            return Err(CaptureError::Frames(format!(
                "frame {count} claims {}×{} pixels, more than the GIF's {w}×{h}",
                frame.width, frame.height
            )));
        }
    }
    Ok(())
}

/// A sequence from still images (in the order given), all of one size.
pub fn from_images(files: &[Vec<u8>]) -> Result<Frames, CaptureError> {
    from_images_within(files, MAX_TOTAL_PIXELS)
}

/// `from_images` with a tighter limit on the pixels of all images.
pub fn from_images_within(files: &[Vec<u8>], max_pixels: u64) -> Result<Frames, CaptureError> {
    let max_pixels = max_pixels.min(MAX_TOTAL_PIXELS);
    if files.is_empty() {
        return Err(CaptureError::Frames(
            "there are no images in the sequence".into(),
        ));
    }
    if files.len() > MAX_FRAMES {
        return Err(CaptureError::Frames(format!(
            "the sequence is too long: at most {MAX_FRAMES} frames"
        )));
    }
    let mut images: Vec<RgbaImage> = Vec::with_capacity(files.len());
    let mut total = 0u64;
    for (k, bytes) in files.iter().enumerate() {
        let img =
            decode_image(bytes).map_err(|e| CaptureError::Frames(format!("image {k}: {e}")))?;
        if let Some(first) = images.first() {
            if img.dimensions() != first.dimensions() {
                return Err(CaptureError::Frames(format!(
                    "image {k} is {}×{}, the first is {}×{}: a sequence has one size",
                    img.width(),
                    img.height(),
                    first.width(),
                    first.height()
                )));
            }
        }
        total += u64::from(img.width()) * u64::from(img.height());
        if total > max_pixels {
            return Err(CaptureError::Frames(format!(
                "the sequence is too large: at most {} megapixels in all",
                max_pixels / 1_000_000
            )));
        }
        images.push(img);
    }
    let delays_ms = vec![SHORT_DELAY_MS; images.len()];
    Ok(Frames { images, delays_ms })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A GIF whose later frames are small patches at offsets, with "keep" and "background"
    /// disposal, so only a composing decoder gets the full frames right.
    fn patched_gif() -> Vec<u8> {
        let mut out = Vec::new();
        {
            let palette = [255u8, 255, 255, 200, 20, 20, 20, 20, 200, 0, 0, 0];
            let mut e = gif::Encoder::new(&mut out, 20, 10, &palette).unwrap();
            let full = gif::Frame {
                width: 20,
                height: 10,
                buffer: std::borrow::Cow::Owned(vec![0; 200]),
                delay: 1,
                ..gif::Frame::default()
            };
            e.write_frame(&full).unwrap();
            // A red 4×4 patch at (2, 3), kept.
            let red = gif::Frame {
                left: 2,
                top: 3,
                width: 4,
                height: 4,
                buffer: std::borrow::Cow::Owned(vec![1; 16]),
                delay: 5,
                dispose: gif::DisposalMethod::Background,
                ..gif::Frame::default()
            };
            e.write_frame(&red).unwrap();
            // A blue patch at (12, 3); the red one was disposed to the background.
            let blue = gif::Frame {
                left: 12,
                top: 3,
                width: 4,
                height: 4,
                buffer: std::borrow::Cow::Owned(vec![2; 16]),
                delay: 5,
                dispose: gif::DisposalMethod::Keep,
                ..gif::Frame::default()
            };
            e.write_frame(&blue).unwrap();
            // A red patch at (8, 0) to be undone ("previous"), then one pixel that disposes as
            // it likes ("any").
            let undone = gif::Frame {
                left: 8,
                top: 0,
                width: 3,
                height: 3,
                buffer: std::borrow::Cow::Owned(vec![1; 9]),
                delay: 5,
                dispose: gif::DisposalMethod::Previous,
                ..gif::Frame::default()
            };
            e.write_frame(&undone).unwrap();
            let dot = gif::Frame {
                left: 0,
                top: 9,
                width: 1,
                height: 1,
                buffer: std::borrow::Cow::Owned(vec![3; 1]),
                delay: 5,
                dispose: gif::DisposalMethod::Any,
                ..gif::Frame::default()
            };
            e.write_frame(&dot).unwrap();
        }
        out
    }

    #[test]
    fn gif_frames_are_composed_with_offsets_and_disposal_and_short_delays_raised() {
        let f = decode(&patched_gif()).unwrap();
        assert_eq!(f.images.len(), 5);
        assert_eq!(f.size(), (20, 10));
        assert_eq!(f.delays_ms, vec![SHORT_DELAY_MS, 50, 50, 50, 50]);
        let px = |k: usize, x: u32, y: u32| f.images[k].get_pixel(x, y).0;
        assert_eq!(px(1, 3, 4)[..3], [200, 20, 20]);
        assert_eq!(px(1, 13, 4)[..3], [255, 255, 255]);
        assert_eq!(px(2, 13, 4)[..3], [20, 20, 200]);
        // The red patch is gone after its disposal.
        assert_ne!(px(2, 3, 4)[..3], [200, 20, 20]);
        // The "previous" patch shows in its frame and is undone in the next, the kept blue
        // patch staying throughout; the last pixel lands at its offset.
        assert_eq!(px(3, 9, 1)[..3], [200, 20, 20]);
        assert_eq!(px(3, 13, 4)[..3], [20, 20, 200]);
        assert_eq!(px(4, 9, 1)[..3], [255, 255, 255]);
        assert_eq!(px(4, 13, 4)[..3], [20, 20, 200]);
        assert_eq!(px(4, 0, 9)[..3], [0, 0, 0]);
        assert!(decode(b"GIF89a broken").is_err());
        // A limit of two frames' pixels stops the five-frame GIF with a message.
        let Err(e) = decode_within(&patched_gif(), 400) else {
            panic!("the limit was not kept")
        };
        assert!(e.to_string().contains("megapixels"), "{e}");
        assert!(from_images(&[]).is_err());
    }

    #[test]
    fn a_frame_claiming_more_pixels_than_its_canvas_is_refused_before_decoding() {
        // Found by fuzz/ (gif): a 24×24 GIF whose second frame claims 65,512×65,511 pixels; the
        // decoder took 20 s and 4 GB on it.
        let bytes = include_bytes!("../../tests/fuzz-regressions/gif-frame-larger-than-canvas.gif");
        let Err(e) = decode(bytes) else {
            panic!("a forged frame size was decoded")
        };
        assert!(e.to_string().contains("more than the GIF's 24×24"), "{e}");
    }
}
