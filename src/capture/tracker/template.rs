//! §4.1 Formula 5's colour term: a joint's template, the colours of its rectangle, and D_c, the
//! mean squared colour difference with the picture at a place.

use super::params::Params;
use crate::capture::pixels;
use glam::Vec2;
use image::RgbaImage;

/// A template: the RGB values of a rectangle, row by row, and its half sizes.
#[derive(Clone)]
pub(super) struct Template {
    pub(super) half: (i32, i32),
    /// RGB and a fourth lane of 0, so a pixel's difference is one four-lane operation.
    pub(super) rgb: Vec<[f32; 4]>,
    /// Per-pixel weights with a mean of 1: all 1 for the paper's plain mean, or (robust mode)
    /// more in the middle, where the joint is, than at the edges, the background.
    pub(super) weight: Vec<f32>,
    /// Every how many pixels it is compared: a large (grown) template every other one, since its
    /// outline, not its every pixel, places it, and the search then costs a quarter.
    stride: usize,
}

/// A Gaussian over the rectangle, its sigma half the half-size, scaled to a mean of 1.
fn centre_weights(half: (i32, i32)) -> Vec<f32> {
    let (sx, sy) = (
        (half.0 as f32 / 2.0).max(1.0),
        (half.1 as f32 / 2.0).max(1.0),
    );
    let mut w = Vec::with_capacity(((2 * half.0 + 1) * (2 * half.1 + 1)) as usize);
    for dy in -half.1..=half.1 {
        for dx in -half.0..=half.0 {
            let (u, v) = (dx as f32 / sx, dy as f32 / sy);
            w.push((-0.5 * (u * u + v * v)).exp());
        }
    }
    let mean = w.iter().sum::<f32>() / w.len() as f32;
    w.iter_mut().for_each(|x| *x /= mean);
    w
}

/// How much the colours of the rectangle around `centre` spread about their mean (weighted RMS
/// over the three channels, with the robust mode's centre weights).
fn spread(img: &RgbaImage, centre: (i32, i32), half: (i32, i32)) -> f32 {
    pixels::spread(
        &Template::cut(img, centre, half, 0).rgb,
        &centre_weights(half),
    )
}

/// The rectangle's half sizes, grown while it is too plain (`plain_spread`: a square inside a
/// plain hand matches anywhere along the forearm), by half its size at a time up to `max_growth`
/// times, until it takes in an outline.
pub(super) fn grown(
    img: &RgbaImage,
    centre: (i32, i32),
    half: (i32, i32),
    set: &Params,
) -> (i32, i32) {
    let step = ((half.0 + 1) / 2, (half.1 + 1) / 2);
    let mut h = half;
    while spread(img, centre, h) < set.limb.plain_spread && h.0 + step.0 <= set.max_growth * half.0
    {
        h = (h.0 + step.0, h.1 + step.1);
    }
    h
}

/// A colour as a template's four lanes.
fn lanes([r, g, b]: [f32; 3]) -> [f32; 4] {
    [r, g, b, 0.0]
}

impl Template {
    /// The rectangle around `centre`, compared every other pixel where both half sizes are over
    /// `sparse_half`.
    pub(super) fn cut(
        img: &RgbaImage,
        centre: (i32, i32),
        half: (i32, i32),
        sparse_half: i32,
    ) -> Template {
        let mut rgb = Vec::with_capacity(((2 * half.0 + 1) * (2 * half.1 + 1)) as usize);
        for dy in -half.1..=half.1 {
            for dx in -half.0..=half.0 {
                rgb.push(lanes(pixels::at(img, centre.0 + dx, centre.1 + dy)));
            }
        }
        let weight = vec![1.0; rgb.len()];
        Template {
            half,
            rgb,
            weight,
            stride: stride(half, sparse_half),
        }
    }

    /// The rectangle around `centre` turned by `angle`, sampled bilinearly: the template of a
    /// joint whose limb has turned by `angle` since the picture was taken.
    pub(super) fn cut_turned(
        img: &RgbaImage,
        centre: Vec2,
        half: (i32, i32),
        angle: f32,
        sparse_half: i32,
    ) -> Template {
        let turn = Vec2::from_angle(angle);
        let mut rgb = Vec::with_capacity(((2 * half.0 + 1) * (2 * half.1 + 1)) as usize);
        for dy in -half.1..=half.1 {
            for dx in -half.0..=half.0 {
                rgb.push(lanes(pixels::between(
                    img,
                    centre + turn.rotate(Vec2::new(dx as f32, dy as f32)),
                )));
            }
        }
        Template {
            half,
            rgb,
            weight: centre_weights(half),
            stride: stride(half, sparse_half),
        }
    }

    pub(super) fn mix(&self, other: &Template, w: f32) -> Template {
        let rgb = self
            .rgb
            .iter()
            .zip(&other.rgb)
            .map(|(a, b)| [0, 1, 2, 3].map(|c| w * a[c] + (1.0 - w) * b[c]))
            .collect();
        Template {
            half: self.half,
            rgb,
            weight: self.weight.clone(),
            stride: self.stride,
        }
    }

    /// D_c: the mean over the rectangle of the squared colour difference, the three channels
    /// weighted equally (w_r = w_g = w_b = 1/3). Gives up (returning infinity) once the mean is
    /// sure to pass `limit`: most offsets of a search lose early.
    pub(super) fn distance(&self, img: &RgbaImage, centre: (i32, i32), limit: f32) -> f32 {
        let (hw, hh) = self.half;
        let stride = self.stride;
        let inside = centre.0 - hw >= 0
            && centre.1 - hh >= 0
            && centre.0 + hw < img.width() as i32
            && centre.1 + hh < img.height() as i32;
        // The pixels read: every `stride`-th of each row and column, both ends included.
        let total = (2 * hw as usize / stride + 1) * (2 * hh as usize / stride + 1);
        let cap = limit * 3.0 * total as f32;
        let row = img.width() as usize * 4;
        let raw = img.as_raw();
        let width = (2 * hw + 1) as usize;
        // Four running sums, one per byte of a pixel (the fourth, alpha against 0, is dropped):
        // the same operation on all four lanes, which the compiler makes one vector operation.
        let mut sum = [0.0f32; 4];
        for dy in (-hh..=hh).step_by(stride) {
            let base = (dy + hh) as usize * width;
            let colours = self.rgb[base..base + width].iter().step_by(stride);
            let weights = self.weight[base..base + width].iter().step_by(stride);
            if inside {
                let start = (centre.1 + dy) as usize * row + (centre.0 - hw) as usize * 4;
                let pixels = raw[start..start + width * 4]
                    .chunks_exact(4)
                    .step_by(stride);
                for ((p, t), &w) in pixels.zip(colours).zip(weights) {
                    for c in 0..4 {
                        let d = f32::from(p[c]) - t[c];
                        sum[c] += w * d * d;
                    }
                }
            } else {
                let dxs = (-hw..=hw).step_by(stride);
                for ((dx, t), &w) in dxs.zip(colours).zip(weights) {
                    let p = pixels::at(img, centre.0 + dx, centre.1 + dy);
                    for c in 0..3 {
                        let d = p[c] - t[c];
                        sum[c] += w * d * d;
                    }
                }
            }
            if sum[0] + sum[1] + sum[2] > cap {
                return f32::INFINITY;
            }
        }
        (sum[0] + sum[1] + sum[2]) / (3.0 * total as f32)
    }
}

/// 2 where both half sizes are over `sparse_half`, else 1.
fn stride(half: (i32, i32), sparse_half: i32) -> usize {
    if half.0.min(half.1) > sparse_half {
        2
    } else {
        1
    }
}
