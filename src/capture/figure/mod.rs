//! §4.1 Joint tracking of the whole figure at once. The reference frame's figure is cut into
//! layers, one strip of pixels per bone (`model`), each in its limb chain's depth; every frame,
//! the figure is laid where constant acceleration (formula 7, on the root's position and on each
//! bone's angle and length) puts it, moved as a whole within r of there, and then each bone is
//! turned and stretched about its parent joint, carrying the bones beyond it, to where the
//! layers drawn in depth order explain the frame best (`canvas`), with the paper's pull towards
//! the prediction (`w_b·D_g`, formula 6), which grows no more past 1.5 r. Each frame is fitted so
//! from several starts (the prediction, the last pose, and two more) and the fit whose layers
//! explain the frame best is taken: a greedy fit from the prediction alone, once a bone was
//! misread, stays in the wrong minimum. A limb that hardly showed in the last frame is sought all
//! round its joint, so it is found again where it shows; so is a limb left mostly hidden where
//! pixels of the figure that no layer explains lie within its reach (`recover`). Two layers
//! never explain one pixel, so two limbs that look alike cannot both settle on the one in
//! front, and a limb behind the body, matched only where it shows, keeps to its predicted swing
//! where it does not. Which chain is in front is tried again each frame where two overlap. Where
//! two alike limbs overlap, nothing in the picture tells them apart: they keep their sides by
//! their motion, and their joints are marked unsure. Once every frame is tracked, each limb's
//! path is chosen again over the whole clip at once (`clip`).

mod canvas;
mod clip;
mod depth;
mod model;
mod params;
mod predict;
mod recover;
mod search;
#[cfg(test)]
mod tests;

use super::{CaptureError, Init, TrackedFrame};
use crate::capture::background::plain_border;
use crate::geom::segment_distance_f32;
use crate::template::mask::border_colour;
use canvas::{bounds, Backdrop, Canvas};
use glam::Vec2;
use image::RgbaImage;
use model::{Figure, Placed};
pub use params::Params;

pub struct FigureTracker {
    params: Params,
    figure: Figure,
    backdrop: Backdrop,
    /// The last few frames' joints, oldest first.
    history: Vec<Vec<Vec2>>,
    canvas: Canvas,
    /// Every joint of each joint's subtree (itself first), and the layers on them.
    subtree: Vec<Vec<usize>>,
    subtree_layers: Vec<Vec<usize>>,
    width: u32,
    height: u32,
    reference: TrackedFrame,
    /// This frame's cost against the backdrop, per pixel.
    ground: Vec<f32>,
    /// The share of each layer's samples that showed in the last frame.
    seen: Vec<f32>,
    /// Every bone turned now is sought all round (`recover`).
    all_round: bool,
    /// Each frame's depth order, the reference's first.
    depth_log: Vec<Vec<f32>>,
}

/// What the figure tracker took the backdrop to be.
#[cfg_attr(test, derive(ts_rs::TS), ts(export))]
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BackdropSeen {
    /// One colour, the border's.
    Plain,
    /// Still: the median of the frames, subtracted.
    Still,
    /// Neither: a pixel no layer covers costs a fixed share of a mismatch.
    Unknown,
}

impl BackdropSeen {
    /// How a person would say it.
    pub fn describe(self) -> &'static str {
        match self {
            BackdropSeen::Plain => "a plain backdrop, subtracted",
            BackdropSeen::Still => "a still backdrop (the frames' median), subtracted",
            BackdropSeen::Unknown => "a moving backdrop, not subtracted",
        }
    }
}

/// Whether every joint of `a` lies within `d` pixels of the same joint of `b`.
fn within(a: &[Vec2], b: &[Vec2], d: f32) -> bool {
    a.iter().zip(b).all(|(p, q)| p.distance(*q) < d)
}

/// The share of `frame`'s border pixels within a small distance of `backdrop`'s.
fn border_match(frame: &RgbaImage, backdrop: &RgbaImage) -> f32 {
    let (w, h) = frame.dimensions();
    let (a, b) = (frame.as_raw(), backdrop.as_raw());
    let mut total = 0u32;
    let mut near = 0u32;
    let mut look = |x: u32, y: u32| {
        let i = ((y * w + x) * 4) as usize;
        let d: i32 = (0..3)
            .map(|c| (i32::from(a[i + c]) - i32::from(b[i + c])).pow(2))
            .sum();
        total += 1;
        near += u32::from(d < 24 * 24);
    };
    for x in 0..w {
        look(x, 0);
        look(x, h - 1);
    }
    for y in 0..h {
        look(0, y);
        look(w - 1, y);
    }
    near as f32 / total.max(1) as f32
}

/// Marks (alpha 0) the pixels of a median backdrop that are not known: on the figure's bones in
/// `reference` (as wide as it reads across each), where the median still shows the figure as
/// it stands there (one that moves little over the sequence stays in its median).
fn hide_figure(
    median: &mut RgbaImage,
    reference: &RgbaImage,
    bones: &[[Vec2; 2]],
    params: &Params,
) {
    let (w, h) = reference.dimensions();
    let near = params.backdrop * params.backdrop;
    for &[a, b] in bones {
        // As wide as the figure reads across the bone, the backdrop not known.
        let reach =
            model::half_width(reference, a, b, params, None).unwrap_or(params.narrowest) + 2.0;
        let lo = (a.min(b) - Vec2::splat(reach)).max(Vec2::ZERO);
        let hi = (a.max(b) + Vec2::splat(reach)).min(Vec2::new(w as f32, h as f32));
        for y in lo.y as u32..hi.y as u32 {
            for x in lo.x as u32..hi.x as u32 {
                let p = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
                let (m, r) = (median.get_pixel(x, y), reference.get_pixel(x, y));
                let d: f32 = (0..3)
                    .map(|c| (f32::from(m[c]) - f32::from(r[c])).powi(2))
                    .sum();
                if m[3] != 0 && d < near && segment_distance_f32(p, a, b) <= reach {
                    median.get_pixel_mut(x, y)[3] = 0;
                }
            }
        }
    }
}

/// What `reference`'s backdrop is (§4.1's background subtraction): one colour where its
/// border is plain; where the sequence's frames all match their per-pixel median at the border,
/// that median, whatever its texture; otherwise unknown.
fn see_backdrop(
    reference: &RgbaImage,
    sequence: &[RgbaImage],
    bones: &[[Vec2; 2]],
    params: &Params,
) -> Backdrop {
    if plain_border(reference) {
        let c = border_colour(reference);
        return Backdrop::Plain([f32::from(c[0]), f32::from(c[1]), f32::from(c[2])]);
    }
    let unknown = Backdrop::Unknown(params.cap * params.unexplained);
    if sequence.len() < 3 {
        return unknown;
    }
    let median = crate::capture::background::median(sequence);
    if median.dimensions() != reference.dimensions() {
        return unknown;
    }
    let step = (sequence.len() / 8).max(1);
    let still = sequence
        .iter()
        .step_by(step)
        .all(|f| border_match(f, &median) >= 0.8);
    if still {
        let mut median = median;
        hide_figure(&mut median, reference, bones, params);
        Backdrop::Still(std::rc::Rc::new(median))
    } else {
        unknown
    }
}

impl FigureTracker {
    /// Starts at `reference`, where the joints are at `joints` (the rectangles' centres, or a
    /// correction); `init` gives the bones and the rectangles' sizes, `sequence` (every frame)
    /// the backdrop where it is still.
    pub fn new(
        reference: &RgbaImage,
        init: &Init,
        joints: &[[f32; 2]],
        params: Params,
        sequence: &[RgbaImage],
    ) -> Result<Self, CaptureError> {
        let (w, h) = reference.dimensions();
        if joints.len() != init.rects.len() {
            return Err(CaptureError::Track(format!(
                "the correction has {} joints, the skeleton {}",
                joints.len(),
                init.rects.len()
            )));
        }
        if joints
            .iter()
            .any(|p| !p[0].is_finite() || !p[1].is_finite())
        {
            return Err(CaptureError::Track(
                "a joint's position is not a number".into(),
            ));
        }
        let at: Vec<Vec2> = joints.iter().map(|p| Vec2::new(p[0], p[1])).collect();
        let sides: Vec<f32> = init.rects.iter().map(|r| r.w.min(r.h)).collect();
        let bones: Vec<[Vec2; 2]> = init
            .bones
            .iter()
            .filter(|[a, b]| a.max(b) < &at.len())
            .map(|&[a, b]| [at[a], at[b]])
            .collect();
        let backdrop = see_backdrop(reference, sequence, &bones, &params);
        let mask = canvas::figure_mask(reference, &backdrop, params.backdrop);
        let figure = Figure::cut(reference, &at, &init.bones, &sides, &params, mask.as_ref());
        let n = at.len();
        let mut subtree: Vec<Vec<usize>> = (0..n).map(|j| vec![j]).collect();
        for &j in figure.order.iter().rev() {
            if let Some(p) = figure.parent[j] {
                let below = subtree[j].clone();
                subtree[p].extend(below);
            }
        }
        let subtree_layers = subtree
            .iter()
            .map(|s| s.iter().filter_map(|&j| figure.layer_of[j]).collect())
            .collect();
        let layer_count = figure.layers.len();
        let depth_log = vec![figure.depth.clone()];
        Ok(FigureTracker {
            params,
            figure,
            backdrop,
            history: vec![at],
            canvas: Canvas::new(),
            subtree,
            subtree_layers,
            width: w,
            height: h,
            reference: TrackedFrame {
                joints: joints.to_vec(),
                confidence: vec![1.0; n],
            },
            ground: Vec::new(),
            seen: vec![1.0; layer_count],
            all_round: false,
            depth_log,
        })
    }

    pub fn reference(&self) -> TrackedFrame {
        self.reference.clone()
    }

    /// What a pixel no layer covers was taken to look like.
    pub fn backdrop(&self) -> BackdropSeen {
        match self.backdrop {
            Backdrop::Plain(_) => BackdropSeen::Plain,
            Backdrop::Still(_) => BackdropSeen::Still,
            Backdrop::Unknown(_) => BackdropSeen::Unknown,
        }
    }

    /// Tracks the next frame.
    pub fn step(&mut self, frame: &RgbaImage) -> TrackedFrame {
        if frame.dimensions() != (self.width, self.height) {
            // Checked before tracking starts; a frame of another size keeps the last pose.
            let last = self.history[self.history.len() - 1].clone();
            return self.output(&last, vec![0.0; last.len()]);
        }
        self.ground = canvas::ground(
            frame,
            &self.backdrop,
            self.params.cap,
            self.params.unexplained,
        );
        // The figure fitted from each start; the fit that explains the frame best is taken.
        let last = self.history[self.history.len() - 1].clone();
        let mut fits: Vec<Vec<Vec2>> = Vec::new();
        for start in self.starts() {
            let pose = self.fit(frame, &start, &last);
            // Where the first two starts end alike, the frame has one clear minimum.
            let agree = fits.len() == 1 && within(&fits[0], &pose, self.params.agree);
            fits.push(pose);
            if agree {
                break;
            }
        }
        let all: Vec<usize> = (0..self.figure.layers.len()).collect();
        let region = fits
            .iter()
            .map(|f| self.region(&all, f, 1.0))
            .reduce(|a, b| (a.0.min(b.0), a.1.min(b.1), a.2.max(b.2), a.3.max(b.3)))
            .unwrap_or((0, 0, 0, 0));
        let mut pose = last.clone();
        let mut best = f32::INFINITY;
        for f in fits {
            let cost = self.total(frame, &f, region);
            if cost < best {
                best = cost;
                pose = f;
            }
        }
        let pose = self.recover(frame, pose, &last);
        self.reorder(frame, &pose);
        self.depth_log.push(self.figure.depth.clone());
        let confidence = self.confidence(frame, &pose);
        self.history.push(pose.clone());
        if self.history.len() > 3 {
            self.history.remove(0);
        }
        self.output(&pose, confidence)
    }

    /// Where each fit of a frame starts, the first `starts` of: the prediction; where the
    /// figure was, standing still (a bone misplaced in the last frames is predicted to swing
    /// on the wrong way); the figure moved as predicted, its bones as they were; and every
    /// bone swinging on twice as far as predicted (a fast motion).
    fn starts(&self) -> Vec<Vec<Vec2>> {
        let predicted = self.predict();
        let last = &self.history[self.history.len() - 1];
        let t = self
            .figure
            .order
            .first()
            .map_or(Vec2::ZERO, |&root| predicted[root] - last[root]);
        let starts = [
            predicted,
            last.clone(),
            last.iter().map(|p| *p + t).collect(),
            self.predict_by(2.0 * self.params.velocity),
        ];
        // A start within a pixel of an earlier one (a figure standing still) would fit alike.
        let mut distinct: Vec<Vec<Vec2>> = Vec::with_capacity(starts.len());
        for s in starts.into_iter().take(self.params.starts.max(1)) {
            if !distinct.iter().any(|d| within(d, &s, 1.0)) {
                distinct.push(s);
            }
        }
        distinct
    }

    /// The figure fitted to `frame` from `predicted` (the prior's centre), `last` the pose of
    /// the frame before.
    fn fit(&mut self, frame: &RgbaImage, predicted: &[Vec2], last: &[Vec2]) -> Vec<Vec2> {
        // The body first (the limbs, laid at their predicted angles, may be well off), then
        // each bone, then the whole figure again a little and each bone again.
        let body = self.chain_layers(self.figure.body);
        let all: Vec<usize> = (0..self.figure.layers.len()).collect();
        let mut pose = self.place_whole(frame, predicted, &body, self.params.radius, 3);
        let order = self.figure.order.clone();
        for sweep in 0..self.params.sweeps {
            if sweep > 0 {
                pose = self.place_whole(frame, &pose, &all, self.params.settle, 2);
            }
            for &j in &order {
                if let Some(p) = self.figure.parent[j] {
                    if self.figure.fixed[j].is_none() {
                        self.turn_bone(frame, &mut pose, predicted, last, p, j, sweep == 0);
                    }
                    let on_body = self.figure.layer_of[j]
                        .and_then(|k| self.figure.layers.get(k))
                        .is_some_and(|l| l.chain == self.figure.body);
                    if on_body {
                        self.figure.carry_fixed(&mut pose, &self.subtree);
                    }
                }
            }
        }
        pose
    }

    fn output(&self, pose: &[Vec2], confidence: Vec<f32>) -> TrackedFrame {
        TrackedFrame {
            joints: pose.iter().map(|p| [p.x, p.y]).collect(),
            confidence,
        }
    }

    /// The box round `layers` laid by `pose`, grown by `margin`.
    fn region(&self, layers: &[usize], pose: &[Vec2], margin: f32) -> (i32, i32, i32, i32) {
        let mut lo = Vec2::splat(f32::INFINITY);
        let mut hi = Vec2::splat(f32::NEG_INFINITY);
        for &k in layers {
            let l = &self.figure.layers[k];
            let (a, b) = bounds(l, &Placed::of(l, pose));
            lo = lo.min(a);
            hi = hi.max(b);
        }
        if !lo.is_finite() || !hi.is_finite() {
            return (0, 0, 0, 0);
        }
        (
            (lo.x - margin).floor() as i32,
            (lo.y - margin).floor() as i32,
            (hi.x + margin).ceil() as i32 + 1,
            (hi.y + margin).ceil() as i32 + 1,
        )
    }

    /// Draws every layer but `skip` over `region`.
    fn draw_others(
        &mut self,
        frame: &RgbaImage,
        pose: &[Vec2],
        skip: &[usize],
        region: (i32, i32, i32, i32),
    ) {
        let cap = self.params.cap;
        self.canvas.clear(frame, region, &self.ground);
        for k in 0..self.figure.layers.len() {
            if !skip.contains(&k) {
                self.canvas.draw(frame, &self.figure, k, pose, cap);
            }
        }
    }

    /// What `layers` laid by `pose` change in the canvas's cost, where they are in front, every
    /// `stride`th sample; `visible` (per layer, per sample) limits it to the samples that show.
    fn change(
        &self,
        frame: &RgbaImage,
        layers: &[usize],
        pose: &[Vec2],
        stride: usize,
        visible: Option<&[Vec<bool>]>,
    ) -> (f32, f32) {
        let raw = frame.as_raw();
        let fw = frame.width() as usize;
        let cap = self.params.cap;
        let c = &self.canvas;
        let mut sum = 0.0;
        let mut count = 0.0;
        for (n, &k) in layers.iter().enumerate() {
            let l = &self.figure.layers[k];
            let placed = Placed::of(l, pose);
            let depth = self.figure.depth_of(k);
            for (i, s) in l.samples.iter().enumerate().step_by(stride) {
                if s.weight <= 0.0 || visible.is_some_and(|v| !v[n][i]) {
                    continue;
                }
                let p = placed.at(s);
                let Some(at) = c.index(p.x as i32, p.y as i32) else {
                    continue;
                };
                if c.depth[at] > depth || p.x < 0.0 || p.y < 0.0 {
                    continue;
                }
                let fi = (p.y as usize * fw + p.x as usize) * 4;
                sum += s.weight * (l.cost(raw, fi, s, cap) - c.cost[at]);
                count += s.weight;
            }
        }
        (sum, count)
    }
}
