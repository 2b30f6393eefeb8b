//! §4.1 Background subtraction: which pixels of a captured frame are the moving character. Two
//! models, because captured clips come in two kinds: a still background behind a moving
//! character (the per-pixel median over the sequence is the background, whatever its texture),
//! and a plain background whose colour drifts from frame to frame (each frame's own border colour
//! is keyed out, as the picture mask does). The first frame's mask is cut out of the first frame so
//! the template model can give its curve skeleton as the guide for placing the joints.

use crate::template::mask::{border_colour, key_out, Mask};
use image::{Rgba, RgbaImage};
use serde::{Deserialize, Serialize};

/// How many frames, evenly spread, the median is taken over: enough for a clip where the
/// character covers any one pixel less than half the time, and bounded in cost.
const MEDIAN_FRAMES: usize = 31;

#[cfg_attr(test, derive(ts_rs::TS), ts(export))]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BackgroundKind {
    /// The per-pixel median over the sequence.
    #[default]
    Median,
    /// Each frame's border colour.
    Border,
}

/// A background model for one sequence.
pub struct Background {
    kind: BackgroundKind,
    /// The median picture (empty for `Border`).
    median: RgbaImage,
}

impl Background {
    pub fn new(frames: &[RgbaImage], kind: BackgroundKind) -> Background {
        let median = match kind {
            BackgroundKind::Median => median(frames),
            BackgroundKind::Border => RgbaImage::new(0, 0),
        };
        Background { kind, median }
    }

    pub fn kind(&self) -> BackgroundKind {
        self.kind
    }

    /// The character's pixels in `frame`: farther than `tolerance` (RGB distance, 0–441) from
    /// the background.
    pub fn mask(&self, frame: &RgbaImage, tolerance: f32) -> Mask {
        let (w, h) = (frame.width() as usize, frame.height() as usize);
        match self.kind {
            BackgroundKind::Border => key_out(frame, border_colour(frame), tolerance),
            BackgroundKind::Median if self.median.dimensions() == frame.dimensions() => {
                let tol2 = tolerance * tolerance;
                let (a, b) = (frame.as_raw(), self.median.as_raw());
                let data = (0..w * h)
                    .map(|i| {
                        let d: f32 = (0..3)
                            .map(|c| (f32::from(a[4 * i + c]) - f32::from(b[4 * i + c])).powi(2))
                            .sum();
                        u8::from(d > tol2)
                    })
                    .collect();
                Mask {
                    width: w,
                    height: h,
                    data,
                }
            }
            BackgroundKind::Median => Mask::new(w, h),
        }
    }
}

/// The per-pixel, per-channel median of (up to `MEDIAN_FRAMES` of) the frames.
pub(crate) fn median(frames: &[RgbaImage]) -> RgbaImage {
    let Some(first) = frames.first() else {
        return RgbaImage::new(0, 0);
    };
    let (w, h) = first.dimensions();
    let step = frames.len().div_ceil(MEDIAN_FRAMES).max(1);
    let picked: Vec<&RgbaImage> = frames
        .iter()
        .step_by(step)
        .filter(|f| f.dimensions() == (w, h))
        .collect();
    let mut values = Vec::with_capacity(picked.len());
    let mut out = RgbaImage::new(w, h);
    for (i, px) in out.pixels_mut().enumerate() {
        let mut p = [0u8, 0, 0, 255];
        for (c, v) in p.iter_mut().take(3).enumerate() {
            values.clear();
            values.extend(picked.iter().map(|f| f.as_raw()[4 * i + c]));
            values.sort_unstable();
            *v = values[values.len() / 2];
        }
        *px = Rgba(p);
    }
    out
}

/// Whether nine in ten of the frame's border pixels are within a small distance of its border
/// colour: a plain background.
pub fn plain_border(f: &RgbaImage) -> bool {
    let (w, h) = f.dimensions();
    let key = border_colour(f);
    let near = |x: u32, y: u32| {
        let p = f.get_pixel(x, y);
        (0..3)
            .map(|c| (f32::from(p[c]) - f32::from(key[c])).powi(2))
            .sum::<f32>()
            < 24.0 * 24.0
    };
    let mut total = 0u32;
    let mut plain = 0u32;
    for x in 0..w {
        for y in [0, h - 1] {
            total += 1;
            plain += u32::from(near(x, y));
        }
    }
    for y in 0..h {
        for x in [0, w - 1] {
            total += 1;
            plain += u32::from(near(x, y));
        }
    }
    plain * 10 >= total * 9
}

/// `frame` with everything outside `mask` made transparent: a picture the template model takes
/// as it is (its alpha separates the character).
pub fn cut_out(frame: &RgbaImage, mask: &Mask) -> RgbaImage {
    let mut out = frame.clone();
    for (i, p) in out.pixels_mut().enumerate() {
        if mask.data.get(i).copied().unwrap_or(0) == 0 {
            p.0 = [0, 0, 0, 0];
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A bar moving across a background: textured and still, or plain with a colour that drifts.
    fn clip(drifting: bool) -> (Vec<RgbaImage>, Vec<Mask>) {
        let (w, h) = (120u32, 80u32);
        let mut frames = Vec::new();
        let mut truth = Vec::new();
        for t in 0..24u32 {
            let (cx, cy) = (14.0 + 4.0 * t as f32, 40.0);
            let inside = |x: u32, y: u32| {
                let along = (x as f32 - cx).clamp(-12.0, 12.0);
                (x as f32 - cx - along).hypot(y as f32 - cy) < 9.0
            };
            frames.push(RgbaImage::from_fn(w, h, |x, y| {
                if inside(x, y) {
                    Rgba([200, 30, 40, 255])
                } else if drifting {
                    let v = (60 + 7 * t) as u8;
                    Rgba([v, 200 - v / 2, 120, 255])
                } else {
                    let v = ((x * 7 + y * 13) % 50) as u8;
                    Rgba([150 + v, 190, 140 + v / 2, 255])
                }
            }));
            truth.push(Mask::from_fn(w as usize, h as usize, |x, y| {
                inside(x as u32, y as u32)
            }));
        }
        (frames, truth)
    }

    fn overlap(a: &Mask, b: &Mask) -> f64 {
        let both = a
            .data
            .iter()
            .zip(&b.data)
            .filter(|(a, b)| **a == 1 && **b == 1)
            .count();
        let either = a
            .data
            .iter()
            .zip(&b.data)
            .filter(|(a, b)| **a == 1 || **b == 1)
            .count();
        both as f64 / either.max(1) as f64
    }

    #[test]
    fn the_median_finds_a_character_moving_over_a_textured_background() {
        let (frames, truth) = clip(false);
        let bg = Background::new(&frames, BackgroundKind::Median);
        for t in [0, 11, 23] {
            let m = bg.mask(&frames[t], 48.0);
            assert!(overlap(&m, &truth[t]) > 0.95, "frame {t}");
        }
    }

    #[test]
    fn the_border_key_follows_a_drifting_background_colour_where_the_median_cannot() {
        let (frames, truth) = clip(true);
        let border = Background::new(&frames, BackgroundKind::Border);
        let median = Background::new(&frames, BackgroundKind::Median);
        for t in [0, 23] {
            assert!(overlap(&border.mask(&frames[t], 48.0), &truth[t]) > 0.95);
            assert!(overlap(&median.mask(&frames[t], 48.0), &truth[t]) < 0.5);
        }
    }

    #[test]
    fn the_cut_out_first_frame_builds_a_template_model() {
        let (frames, truth) = clip(false);
        let bg = Background::new(&frames, BackgroundKind::Median);
        let picture = cut_out(&frames[0], &bg.mask(&frames[0], 48.0));
        assert_eq!(picture.get_pixel(0, 0)[3], 0);
        assert_eq!(picture.get_pixel(30, 40)[3], 255);
        let model = crate::build_model(&picture, &crate::ModelParams::default()).unwrap();
        assert!(!model.skeleton.polylines.is_empty());
        assert!(truth[0].count() > 300);
    }
}
