//! A looping GIF with one palette for every frame: NeuQuant (color_quant) learns it from pixels
//! sampled across the whole animation, so colours do not shimmer from frame to frame as they do
//! with a palette per frame. Over a transparent background the last index is kept for
//! transparency and each frame is cleared before the next (disposal to background), so a limb
//! that moves leaves no ghost behind. Frames are added one at a time, so a caller can yield
//! between them.

use super::{same_size, ExportError};
use color_quant::NeuQuant;
use image::RgbaImage;

/// Pixels the palette learns from, at most (spread evenly over all frames).
const SAMPLE_PIXELS: usize = 300_000;
/// NeuQuant's sampling factor: 1 is best and slowest, 30 fastest; 10 is its usual choice.
const SAMPLE_FACTOR: i32 = 10;
/// GIF delays are in centiseconds; browsers slow anything under 2 down to 10.
const MIN_DELAY_CS: u16 = 2;
/// A pixel at least this opaque is drawn; the rest are transparent.
const ALPHA_CUT: u8 = 128;

/// One palette (and its lookup) for a whole animation.
pub struct Palette {
    quant: NeuQuant,
    /// RGB triples, the transparent index last when there is one.
    colours: Vec<u8>,
    transparent: Option<u8>,
    /// A small cache of looked-up colours: most pixels of a drawing repeat a few colours.
    cache: Vec<(u32, u8)>,
}

impl Palette {
    /// Learns a palette from all `frames`; with `transparent`, index 255 stays for transparency.
    pub fn learn(frames: &[RgbaImage], transparent: bool) -> Result<Palette, ExportError> {
        same_size(frames)?;
        let total: usize = frames.iter().map(|f| f.as_raw().len() / 4).sum();
        let step = total.div_ceil(SAMPLE_PIXELS).max(1);
        let mut sample = Vec::with_capacity(4 * (total / step + 1));
        let mut k = 0usize;
        for f in frames {
            for p in f.pixels() {
                if k.is_multiple_of(step) && p[3] >= ALPHA_CUT {
                    sample.extend_from_slice(&[p[0], p[1], p[2], 255]);
                }
                k += 1;
            }
        }
        if sample.is_empty() {
            sample.extend_from_slice(&[0, 0, 0, 255]);
        }
        let count = if transparent { 255 } else { 256 };
        let quant = NeuQuant::new(SAMPLE_FACTOR, count, &sample);
        let mut colours = quant.color_map_rgb();
        colours.resize(3 * count, 0);
        if transparent {
            colours.extend_from_slice(&[0, 0, 0]);
        }
        Ok(Palette {
            quant,
            colours,
            transparent: transparent.then_some(255),
            cache: vec![(u32::MAX, 0); 1 << 14],
        })
    }

    pub fn colours(&self) -> &[u8] {
        &self.colours
    }

    pub fn transparent(&self) -> Option<u8> {
        self.transparent
    }

    /// The palette index of every pixel.
    pub fn indices(&mut self, frame: &RgbaImage) -> Vec<u8> {
        let mut out = Vec::with_capacity(frame.as_raw().len() / 4);
        for p in frame.pixels() {
            if let (Some(t), true) = (self.transparent, p[3] < ALPHA_CUT) {
                out.push(t);
                continue;
            }
            let key = u32::from_le_bytes([p[0], p[1], p[2], 0]);
            let slot = (key.wrapping_mul(0x9E37_79B1) >> 18) as usize;
            let (k, i) = self.cache[slot];
            if k == key {
                out.push(i);
                continue;
            }
            let i = self.quant.index_of(&[p[0], p[1], p[2], 255]) as u8;
            self.cache[slot] = (key, i);
            out.push(i);
        }
        out
    }
}

/// A GIF being written frame by frame.
pub struct GifWriter {
    encoder: gif::Encoder<Vec<u8>>,
    palette: Palette,
    size: (u16, u16),
    delay: u16,
}

impl GifWriter {
    /// Starts a looping GIF of `width`×`height` frames shown `frame_ms` each.
    pub fn new(
        palette: Palette,
        width: u32,
        height: u32,
        frame_ms: u32,
    ) -> Result<Self, ExportError> {
        let side = |v: u32| {
            u16::try_from(v).map_err(|_| {
                ExportError::BadSize(format!("a GIF is at most 65535 pixels a side, got {v}"))
            })
        };
        let size = (side(width)?, side(height)?);
        let mut encoder = gif::Encoder::new(Vec::new(), size.0, size.1, palette.colours())
            .map_err(|e| ExportError::Encode(e.to_string()))?;
        encoder
            .set_repeat(gif::Repeat::Infinite)
            .map_err(|e| ExportError::Encode(e.to_string()))?;
        let delay =
            ((frame_ms + 5) / 10).clamp(u32::from(MIN_DELAY_CS), u32::from(u16::MAX)) as u16;
        Ok(GifWriter {
            encoder,
            palette,
            size,
            delay,
        })
    }

    pub fn add(&mut self, frame: &RgbaImage) -> Result<(), ExportError> {
        if frame.dimensions() != (u32::from(self.size.0), u32::from(self.size.1)) {
            return Err(ExportError::MixedSizes(
                u32::from(self.size.0),
                u32::from(self.size.1),
            ));
        }
        let indices = self.palette.indices(frame);
        let mut f = gif::Frame {
            width: self.size.0,
            height: self.size.1,
            buffer: std::borrow::Cow::Owned(indices),
            delay: self.delay,
            transparent: self.palette.transparent(),
            // Over transparency each frame replaces the last entirely; opaque frames cover it.
            dispose: if self.palette.transparent().is_some() {
                gif::DisposalMethod::Background
            } else {
                gif::DisposalMethod::Keep
            },
            ..gif::Frame::default()
        };
        f.palette = None;
        self.encoder
            .write_frame(&f)
            .map_err(|e| ExportError::Encode(e.to_string()))
    }

    pub fn finish(self) -> Result<Vec<u8>, ExportError> {
        self.encoder
            .into_inner()
            .map_err(|e| ExportError::Encode(e.to_string()))
    }
}

/// The whole GIF at once (the CLI; the page adds frames one by one).
pub fn encode(
    frames: &[RgbaImage],
    frame_ms: u32,
    transparent: bool,
) -> Result<Vec<u8>, ExportError> {
    let (w, h) = same_size(frames)?;
    let mut writer = GifWriter::new(Palette::learn(frames, transparent)?, w, h, frame_ms)?;
    for f in frames {
        writer.add(f)?;
    }
    writer.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A red square moving right over `background` (transparent when `None`).
    fn frames(background: Option<[u8; 3]>) -> Vec<RgbaImage> {
        (0..4)
            .map(|k| {
                RgbaImage::from_fn(40, 20, |x, y| {
                    if (k * 8..k * 8 + 10).contains(&x) && (5..15).contains(&y) {
                        image::Rgba([220, 30, 30, 255])
                    } else {
                        match background {
                            Some([r, g, b]) => image::Rgba([r, g, b, 255]),
                            None => image::Rgba([0, 0, 0, 0]),
                        }
                    }
                })
            })
            .collect()
    }

    fn decode(bytes: &[u8]) -> Vec<gif::Frame<'static>> {
        let mut options = gif::DecodeOptions::new();
        options.set_color_output(gif::ColorOutput::Indexed);
        let mut d = options.read_info(bytes).unwrap();
        assert!(d.global_palette().is_some());
        let mut out = Vec::new();
        while let Some(f) = d.read_next_frame().unwrap() {
            out.push(f.clone());
        }
        out
    }

    #[test]
    fn one_palette_for_all_frames_and_a_transparent_index_with_no_ghosts() {
        let bytes = encode(&frames(None), 83, true).unwrap();
        let decoded = decode(&bytes);
        assert_eq!(decoded.len(), 4);
        for (k, f) in decoded.iter().enumerate() {
            // No frame brings its own palette; every one clears to the background.
            assert!(f.palette.is_none(), "frame {k}");
            assert_eq!(f.transparent, Some(255));
            assert_eq!(f.dispose, gif::DisposalMethod::Background);
            assert_eq!(f.delay, 8);
            // Where the square was in the frame before, this frame is transparent.
            if k > 0 {
                let x = (k - 1) * 8;
                assert_eq!(f.buffer[10 * 40 + x], 255, "frame {k}");
            }
            let inside = f.buffer[10 * 40 + k * 8 + 5];
            assert_ne!(inside, 255);
        }
        // Opaque: the background colour is in the palette, no transparent index.
        let bytes = encode(&frames(Some([20, 200, 40])), 10, false).unwrap();
        let decoded = decode(&bytes);
        assert_eq!(decoded[0].transparent, None);
        assert_eq!(decoded[0].delay, MIN_DELAY_CS);
    }
}
