//! §4.1 The figure drawn back to front over a region of the frame, and what each pixel costs
//! there: the colour difference between the frame and the layer in front (or the backdrop where
//! no layer is). A layer being fitted is then scored by what it changes: only where it would
//! be in front, its colour difference in place of the pixel's cost without it. So two layers
//! never both explain one pixel, a layer behind another is matched only where it shows, and a
//! limb's own pixels left to the backdrop cost what they do not match.

use super::model::{Figure, Layer, Placed, Sample};
use crate::template::mask::Mask;
use glam::Vec2;
use image::RgbaImage;

/// The robust colour cost of a pixel against a colour: the squared RGB difference, capped so
/// that a pixel of something not modelled (a prop, a shadow) costs no more than a mismatch.
#[inline]
pub(super) fn cost(img: &[u8], i: usize, c: &[f32; 3], cap: f32) -> f32 {
    let d0 = f32::from(img[i]) - c[0];
    let d1 = f32::from(img[i + 1]) - c[1];
    let d2 = f32::from(img[i + 2]) - c[2];
    (d0 * d0 + d1 * d1 + d2 * d2).min(cap)
}

/// What a pixel no layer covers costs: its difference from a plain backdrop, or a fixed
/// share of the cap where the backdrop is not known.
#[derive(Clone, Debug)]
pub(super) enum Backdrop {
    Plain([f32; 3]),
    /// A still backdrop: the per-pixel median of the frames, alpha 0 where it is not known.
    Still(std::rc::Rc<RgbaImage>),
    Unknown(f32),
}

/// What each pixel of `frame` costs where no layer covers it, row by row; where the backdrop is
/// not known, `unknown` of the cap.
pub(super) fn ground(frame: &RgbaImage, backdrop: &Backdrop, cap: f32, unknown: f32) -> Vec<f32> {
    let raw = frame.as_raw();
    let n = (frame.width() * frame.height()) as usize;
    match backdrop {
        Backdrop::Plain(c) => (0..n).map(|i| cost(raw, i * 4, c, cap)).collect(),
        Backdrop::Still(b) => {
            let q = b.as_raw();
            (0..n)
                .map(|i| match q[i * 4 + 3] {
                    // Not known (the figure stood there): a fixed share, as if unknown.
                    0 => cap * unknown,
                    _ => cost(raw, i * 4, &[0, 1, 2].map(|c| f32::from(q[i * 4 + c])), cap),
                })
                .collect()
        }
        Backdrop::Unknown(c) => vec![*c; n],
    }
}

/// A pixel of [`figure_mask`] where the backdrop is not known.
pub(super) const UNKNOWN: u8 = 2;

/// The figure's pixels in `reference` (1): those farther than `tolerance` (RGB levels) from a
/// known backdrop; [`UNKNOWN`] where the backdrop is not known there, and none where it is
/// not known at all.
pub(super) fn figure_mask(
    reference: &RgbaImage,
    backdrop: &Backdrop,
    tolerance: f32,
) -> Option<Mask> {
    let raw = reference.as_raw();
    let far = |i: usize, c: &[f32; 3]| cost(raw, i * 4, c, f32::INFINITY) > tolerance * tolerance;
    let (w, h) = (reference.width() as usize, reference.height() as usize);
    let data = match backdrop {
        Backdrop::Plain(c) => (0..w * h).map(|i| u8::from(far(i, c))).collect(),
        Backdrop::Still(b) => {
            let q = b.as_raw();
            (0..w * h)
                .map(|i| match q[i * 4 + 3] {
                    0 => UNKNOWN,
                    _ => u8::from(far(i, &[0, 1, 2].map(|c| f32::from(q[i * 4 + c])))),
                })
                .collect()
        }
        Backdrop::Unknown(_) => return None,
    };
    Some(Mask {
        width: w,
        height: h,
        data,
    })
}

/// A region of the frame with, per pixel, the depth of the layer in front (−∞ where none) and
/// the pixel's cost.
pub(super) struct Canvas {
    pub x0: i32,
    pub y0: i32,
    pub w: i32,
    pub h: i32,
    pub depth: Vec<f32>,
    pub cost: Vec<f32>,
    /// While kept (`Some`), every pixel drawn over, with its depth and cost before: `undo`
    /// puts them back.
    pub journal: Option<Vec<(usize, f32, f32)>>,
}

impl Canvas {
    pub fn new() -> Canvas {
        Canvas {
            x0: 0,
            y0: 0,
            w: 0,
            h: 0,
            depth: Vec::new(),
            cost: Vec::new(),
            journal: None,
        }
    }

    /// Puts back every pixel drawn since the journal was started, and stops keeping it.
    pub fn undo(&mut self) {
        if let Some(j) = self.journal.take() {
            for &(at, depth, cost) in j.iter().rev() {
                self.depth[at] = depth;
                self.cost[at] = cost;
            }
        }
    }

    /// Index into the region of pixel `(x, y)`, if it is inside.
    #[inline]
    pub fn index(&self, x: i32, y: i32) -> Option<usize> {
        let (dx, dy) = (x - self.x0, y - self.y0);
        (dx >= 0 && dy >= 0 && dx < self.w && dy < self.h).then(|| (dy * self.w + dx) as usize)
    }

    /// Clears the region `[x0, x1) × [y0, y1)` (clipped to the frame) to the backdrop's cost,
    /// `ground` (the frame's cost against the backdrop, row by row).
    pub fn clear(
        &mut self,
        frame: &RgbaImage,
        (x0, y0, x1, y1): (i32, i32, i32, i32),
        ground: &[f32],
    ) {
        let (fw, fh) = (frame.width() as i32, frame.height() as i32);
        self.x0 = x0.clamp(0, fw);
        self.y0 = y0.clamp(0, fh);
        self.w = (x1.clamp(0, fw) - self.x0).max(0);
        self.h = (y1.clamp(0, fh) - self.y0).max(0);
        let n = (self.w * self.h) as usize;
        self.depth.clear();
        self.depth.resize(n, f32::NEG_INFINITY);
        self.cost.clear();
        for y in self.y0..self.y0 + self.h {
            let start = (y * fw + self.x0) as usize;
            self.cost
                .extend_from_slice(&ground[start..start + self.w as usize]);
        }
    }

    /// Draws layer `k` of `figure` laid by `joints` where it is in front of what is drawn.
    pub fn draw(
        &mut self,
        frame: &RgbaImage,
        figure: &Figure,
        k: usize,
        joints: &[Vec2],
        cap: f32,
    ) {
        let layer = &figure.layers[k];
        if layer.samples.is_empty() {
            return;
        }
        let depth = figure.depth_of(k);
        let placed = Placed::of(layer, joints);
        let (lo, hi) = bounds(layer, &placed);
        let fw = frame.width() as usize;
        let raw = frame.as_raw();
        let (x_lo, x_hi) = (
            (lo.x.floor() as i32).max(self.x0),
            (hi.x.ceil() as i32 + 1).min(self.x0 + self.w),
        );
        let n = placed.dir.perp();
        for y in (lo.y.floor() as i32).max(self.y0)..(hi.y.ceil() as i32 + 1).min(self.y0 + self.h)
        {
            // Only the pixels of this row within the strip's width of its axis (a pixel or
            // two over: `sample_at` decides each), not the whole box of a slanting strip.
            let (from, to) = if n.x.abs() > 1e-3 {
                let c = (y as f32 + 0.5 - placed.a.y) * n.y;
                let e0 = placed.a.x + (-layer.half_width - c) / n.x;
                let e1 = placed.a.x + (layer.half_width - c) / n.x;
                (
                    (e0.min(e1).floor() as i32 - 1).max(x_lo),
                    (e0.max(e1).ceil() as i32 + 1).min(x_hi),
                )
            } else {
                (x_lo, x_hi)
            };
            for x in from..to {
                let Some(at) = self.index(x, y) else { continue };
                if self.depth[at] > depth {
                    continue;
                }
                let p = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
                if let Some(s) = layer.sample_at(&placed, p).filter(|s| s.weight >= 0.0) {
                    if let Some(j) = self.journal.as_mut() {
                        j.push((at, self.depth[at], self.cost[at]));
                    }
                    self.depth[at] = depth;
                    self.cost[at] = layer.cost(raw, (y as usize * fw + x as usize) * 4, s, cap);
                }
            }
        }
    }
}

/// The box round a placed layer.
pub(super) fn bounds(layer: &Layer, placed: &Placed) -> (Vec2, Vec2) {
    let ends = [
        placed.at(&corner(0.0, -1.0, layer)),
        placed.at(&corner(0.0, 1.0, layer)),
        placed.at(&corner(1.0, -1.0, layer)),
        placed.at(&corner(1.0, 1.0, layer)),
    ];
    let lo = ends
        .iter()
        .fold(Vec2::splat(f32::INFINITY), |m, p| m.min(*p));
    let hi = ends
        .iter()
        .fold(Vec2::splat(f32::NEG_INFINITY), |m, p| m.max(*p));
    (lo, hi)
}

fn corner(along: f32, side: f32, layer: &Layer) -> Sample {
    let past = if layer.patch {
        if along > 0.5 {
            layer.half_width
        } else {
            -layer.half_width
        }
    } else if along > 0.5 {
        layer.cap as f32 * layer.step
    } else {
        -(layer.cap as f32) * layer.step
    };
    Sample {
        along,
        past,
        across: side * layer.half_width,
        colour: [0.0; 3],
        weight: 0.0,
        ceiling: f32::INFINITY,
    }
}
