//! §3.5 The animation as a GIF with one palette for every frame: NeuQuant (color_quant) learns
//! it from pixels sampled across the whole animation, so colours do not shimmer from frame to
//! frame as they do with a palette per frame. Over a transparent background the last index is
//! kept for transparency and each frame is cleared before the next (disposal to background), so
//! a limb that moves leaves no ghost behind. Delays carry their rounding (`timing::durations`),
//! so the GIF lasts as long as the timeline; it loops, plays there and back, or once, as the
//! timeline does. Frames are written one a step, so a caller can yield between them.

use super::encode::{Encoder, Output, Plan};
use super::{same_size, ExportError};
use color_quant::NeuQuant;
use image::RgbaImage;
use serde::{Deserialize, Serialize};

/// The GIF's own export options.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct GifOptions {
    /// Each frame stored as the rectangle that changed from the one before (smaller files,
    /// the same picture).
    pub changed: bool,
    /// Colours in the palette, transparency included (2–256): fewer make a smaller file.
    pub colours: u32,
}

impl Default for GifOptions {
    fn default() -> Self {
        GifOptions {
            changed: true,
            colours: 256,
        }
    }
}

impl GifOptions {
    /// Checks the options before anything is rendered.
    pub fn validate(&self) -> Result<(), ExportError> {
        if !(2..=256).contains(&self.colours) {
            return Err(ExportError::BadSize(format!(
                "a GIF has 2 to 256 colours, got {}",
                self.colours
            )));
        }
        Ok(())
    }
}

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
    /// Learns a palette of `size` entries (2–256) from all `frames`; with `transparent`, the
    /// last index stays for transparency.
    pub fn learn(
        frames: &[RgbaImage],
        transparent: bool,
        size: u32,
    ) -> Result<Palette, ExportError> {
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
        let size = size.clamp(2, 256) as usize;
        let count = if transparent { size - 1 } else { size };
        let quant = NeuQuant::new(SAMPLE_FACTOR, count, &sample);
        let mut colours = quant.color_map_rgb();
        colours.resize(3 * count, 0);
        if transparent {
            colours.extend_from_slice(&[0, 0, 0]);
        }
        Ok(Palette {
            quant,
            colours,
            // `count` is at most 255 when there is a transparent index.
            transparent: transparent.then_some(count as u8),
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
    /// Store only the rectangle that changed.
    changed: bool,
    /// The last frame's indices, which an opaque frame's changed rectangle is found against.
    last: Option<Vec<u8>>,
}

impl GifWriter {
    /// Starts a GIF of `width`×`height` frames that plays over and over when `repeat`.
    pub fn new(
        palette: Palette,
        width: u32,
        height: u32,
        repeat: bool,
        changed: bool,
    ) -> Result<Self, ExportError> {
        let side = |v: u32| {
            u16::try_from(v).map_err(|_| {
                ExportError::BadSize(format!("a GIF is at most 65535 pixels a side, got {v}"))
            })
        };
        let size = (side(width)?, side(height)?);
        let mut encoder = gif::Encoder::new(Vec::new(), size.0, size.1, palette.colours())
            .map_err(|e| ExportError::Encode(e.to_string()))?;
        // Without the looping extension a GIF plays once.
        if repeat {
            encoder
                .set_repeat(gif::Repeat::Infinite)
                .map_err(|e| ExportError::Encode(e.to_string()))?;
        }
        Ok(GifWriter {
            encoder,
            palette,
            size,
            changed,
            last: None,
        })
    }

    /// Adds `frame`, shown for `delay_cs` centiseconds (at least 2: browsers slow shorter
    /// delays down to 10).
    pub fn add(&mut self, frame: &RgbaImage, delay_cs: u32) -> Result<(), ExportError> {
        let (w, h) = (u32::from(self.size.0), u32::from(self.size.1));
        if frame.dimensions() != (w, h) {
            return Err(ExportError::MixedSizes(w, h));
        }
        let indices = self.palette.indices(frame);
        let transparent = self.palette.transparent();
        // Over transparency each frame is cleared away after it is shown, so a frame need only
        // hold its drawn pixels; an opaque frame covers the last, so it need only hold what
        // differs from it.
        let rect = match (self.changed, transparent, &self.last) {
            (false, _, _) => Rect::whole(self.size),
            (true, Some(t), _) => Rect::around(self.size, |i| indices[i] != t),
            (true, None, Some(last)) => Rect::around(self.size, |i| indices[i] != last[i]),
            (true, None, None) => Rect::whole(self.size),
        };
        let f = gif::Frame {
            left: rect.x,
            top: rect.y,
            width: rect.w,
            height: rect.h,
            buffer: std::borrow::Cow::Owned(rect.cut(&indices, self.size.0)),
            delay: delay_cs.clamp(u32::from(MIN_DELAY_CS), u32::from(u16::MAX)) as u16,
            transparent,
            dispose: if transparent.is_some() {
                gif::DisposalMethod::Background
            } else {
                gif::DisposalMethod::Keep
            },
            palette: None,
            ..gif::Frame::default()
        };
        self.encoder
            .write_frame(&f)
            .map_err(|e| ExportError::Encode(e.to_string()))?;
        if transparent.is_none() {
            self.last = Some(indices);
        }
        Ok(())
    }

    pub fn finish(self) -> Result<Vec<u8>, ExportError> {
        self.encoder
            .into_inner()
            .map_err(|e| ExportError::Encode(e.to_string()))
    }
}

/// A frame's rectangle within the GIF's canvas.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Rect {
    x: u16,
    y: u16,
    w: u16,
    h: u16,
}

impl Rect {
    fn whole(size: (u16, u16)) -> Rect {
        Rect {
            x: 0,
            y: 0,
            w: size.0,
            h: size.1,
        }
    }

    /// The smallest rectangle holding every pixel `keep` picks (a single pixel when none: a
    /// frame still carries its delay).
    fn around(size: (u16, u16), keep: impl Fn(usize) -> bool) -> Rect {
        let (w, h) = (usize::from(size.0), usize::from(size.1));
        let (mut x0, mut y0, mut x1, mut y1) = (w, h, 0, 0);
        for y in 0..h {
            for x in 0..w {
                if keep(y * w + x) {
                    x0 = x0.min(x);
                    x1 = x1.max(x + 1);
                    y0 = y0.min(y);
                    y1 = y1.max(y + 1);
                }
            }
        }
        if x0 >= x1 {
            return Rect {
                x: 0,
                y: 0,
                w: 1,
                h: 1,
            };
        }
        // Each bound lies within the canvas, whose sides fit u16.
        let c = |v: usize| v as u16;
        Rect {
            x: c(x0),
            y: c(y0),
            w: c(x1 - x0),
            h: c(y1 - y0),
        }
    }

    fn cut(&self, indices: &[u8], width: u16) -> Vec<u8> {
        let width = usize::from(width);
        let (x, w) = (usize::from(self.x), usize::from(self.w));
        (usize::from(self.y)..usize::from(self.y) + usize::from(self.h))
            .flat_map(|row| &indices[row * width + x..row * width + x + w])
            .copied()
            .collect()
    }
}

/// The GIF encoder of an export: learns the palette from every frame, then writes the
/// playback's frames one a step.
pub struct GifEncoder {
    /// (frame, delay in cs) in the order shown.
    shown: Vec<(usize, u32)>,
    repeat: bool,
    changed: bool,
    colours: u32,
    transparent: bool,
    writer: Option<GifWriter>,
    next: usize,
}

impl GifEncoder {
    pub fn new(plan: &Plan) -> Self {
        let sequence = plan.playback.sequence(plan.count);
        let shown =
            super::timing::durations(sequence.len(), plan.fps, 100, u32::from(MIN_DELAY_CS))
                .into_iter()
                .map(|(k, d)| (sequence[k], d))
                .collect();
        GifEncoder {
            shown,
            repeat: plan.playback.repeats(),
            changed: plan.settings.gif.changed,
            colours: plan.settings.gif.colours,
            transparent: plan.settings.transparent,
            writer: None,
            next: 0,
        }
    }
}

impl Encoder for GifEncoder {
    fn step(&mut self, frames: &[RgbaImage]) -> Result<bool, ExportError> {
        let Some(writer) = &mut self.writer else {
            let (w, h) = same_size(frames)?;
            let palette = Palette::learn(frames, self.transparent, self.colours)?;
            self.writer = Some(GifWriter::new(palette, w, h, self.repeat, self.changed)?);
            return Ok(self.shown.is_empty());
        };
        if let Some(&(k, delay)) = self.shown.get(self.next) {
            let frame = frames.get(k).ok_or(ExportError::NoFrames)?;
            writer.add(frame, delay)?;
            self.next += 1;
        }
        Ok(self.next >= self.shown.len())
    }

    fn progress(&self) -> f64 {
        self.next as f64 / self.shown.len().max(1) as f64
    }

    fn finish(self: Box<Self>) -> Result<Output, ExportError> {
        let writer = self.writer.ok_or(ExportError::NoFrames)?;
        Ok(Output::file(writer.finish()?))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::export::encode::{encode, Kind};
    use crate::export::settings::ExportSettings;
    use crate::export::timing::Playback;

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

    fn plan(fps: f32, playback: Playback, transparent: bool, changed: bool) -> Plan {
        Plan {
            count: 4,
            fps,
            playback,
            settings: ExportSettings {
                transparent,
                colour: "#14c828".into(),
                gif: GifOptions {
                    changed,
                    ..GifOptions::default()
                },
                ..ExportSettings::default()
            },
            sheet_name: String::new(),
        }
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

    /// The frames as a player shows them (composed, each disposed of as it says).
    fn shown(bytes: &[u8]) -> Vec<RgbaImage> {
        use image::AnimationDecoder;
        let d = image::codecs::gif::GifDecoder::new(std::io::Cursor::new(bytes)).unwrap();
        d.into_frames().map(|f| f.unwrap().into_buffer()).collect()
    }

    #[test]
    fn one_palette_for_all_frames_and_a_transparent_index_with_no_ghosts() {
        let bytes = encode(
            Kind::Gif,
            &plan(12.0, Playback::Loop, true, false),
            &frames(None),
        )
        .unwrap()
        .file;
        let decoded = decode(&bytes);
        assert_eq!(decoded.len(), 4);
        for (k, f) in decoded.iter().enumerate() {
            // No frame brings its own palette; every one clears to the background.
            assert!(f.palette.is_none(), "frame {k}");
            assert_eq!(f.transparent, Some(255));
            assert_eq!(f.dispose, gif::DisposalMethod::Background);
            // Where the square was in the frame before, this frame is transparent.
            if k > 0 {
                let x = (k - 1) * 8;
                assert_eq!(f.buffer[10 * 40 + x], 255, "frame {k}");
            }
            let inside = f.buffer[10 * 40 + k * 8 + 5];
            assert_ne!(inside, 255);
        }
        // 12 fps carries its rounding: 8, 9, 8, 8 cs, 33 in all (4 × 1/12 s).
        let delays: Vec<u16> = decoded.iter().map(|f| f.delay).collect();
        assert_eq!(delays, [8, 9, 8, 8]);
        // Opaque: the background colour is in the palette, no transparent index.
        let bytes = encode(
            Kind::Gif,
            &plan(60.0, Playback::Loop, false, false),
            &frames(None),
        )
        .unwrap()
        .file;
        let decoded = decode(&bytes);
        assert_eq!(decoded[0].transparent, None);
        // 60 fps: a GIF shows at most 50 a second, so a frame is left out and the time kept.
        let total: u32 = decoded.iter().map(|f| u32::from(f.delay)).sum();
        assert_eq!(total, 7);
        assert!(decoded.iter().all(|f| f.delay >= MIN_DELAY_CS));
        // Four colours: a palette of four, the last one transparent.
        let mut few = plan(12.0, Playback::Loop, true, false);
        few.settings.gif.colours = 4;
        let bytes = encode(Kind::Gif, &few, &frames(None)).unwrap().file;
        let d = gif::DecodeOptions::new().read_info(&bytes[..]).unwrap();
        assert_eq!(d.global_palette().map(|p| p.len()), Some(12));
        assert_eq!(decode(&bytes)[0].transparent, Some(3));
        few.settings.gif.colours = 1;
        assert!(encode(Kind::Gif, &few, &frames(None)).is_err());
    }

    #[test]
    fn the_timeline_s_playback_is_the_gif_s() {
        let looping = |bytes: &[u8]| {
            let d = gif::DecodeOptions::new().read_info(bytes).unwrap();
            d.repeat()
        };
        let make = |p: Playback| {
            encode(Kind::Gif, &plan(10.0, p, true, false), &frames(None))
                .unwrap()
                .file
        };
        let once = make(Playback::Once);
        // No looping extension: browsers play it once (the decoder's default is one play).
        assert!(!once.windows(11).any(|w| w == b"NETSCAPE2.0"));
        assert_eq!(looping(&make(Playback::Loop)), gif::Repeat::Infinite);
        let pingpong = make(Playback::Pingpong);
        assert_eq!(looping(&pingpong), gif::Repeat::Infinite);
        let decoded = decode(&pingpong);
        assert_eq!(decoded.len(), 6);
        // There and back: the fifth frame is the third again.
        assert_eq!(decoded[4].buffer, decoded[2].buffer);
    }

    #[test]
    fn changed_rectangles_show_the_same_frames_in_a_smaller_file() {
        for background in [None, Some([20, 200, 40])] {
            let f = frames(background);
            let t = background.is_none();
            let whole = encode(Kind::Gif, &plan(12.0, Playback::Loop, t, false), &f)
                .unwrap()
                .file;
            let cut = encode(Kind::Gif, &plan(12.0, Playback::Loop, t, true), &f)
                .unwrap()
                .file;
            assert!(
                cut.len() < whole.len(),
                "{} against {}",
                cut.len(),
                whole.len()
            );
            let (a, b) = (shown(&whole), shown(&cut));
            assert_eq!(a.len(), 4);
            assert_eq!(a, b, "background {background:?}");
            // The frames after the first are only the square's rectangle.
            let decoded = decode(&cut);
            assert!(decoded[1].width < 40 && decoded[1].height <= 10);
        }
    }
}
