//! §4.1 Joint tracking of the whole figure at once. The reference frame's figure is cut into
//! layers, one strip of pixels per bone (`model`), each in its limb chain's depth; every frame,
//! the figure is laid where constant acceleration (formula 7, on the root's position and on each
//! bone's angle and length) puts it, moved as a whole within r of there, and then each bone is
//! turned and stretched about its parent joint, carrying the bones beyond it, to where the
//! layers drawn in depth order explain the frame best (`canvas`), with the paper's pull towards
//! the prediction (`w_b·D_g`, formula 6). Two layers never explain one pixel, so two limbs that
//! look alike cannot both settle on the one in front, and a limb behind the body, matched only
//! where it shows, keeps to its predicted swing where it does not. Which chain is in front is
//! tried again each frame where two overlap. Where two alike limbs overlap, nothing in the
//! picture tells them apart: they keep their sides by their motion, and their joints are
//! marked unsure.

mod canvas;
mod model;
#[cfg(test)]
mod tests;

use super::{CaptureError, Init, TrackedFrame};
use crate::capture::background::plain_border;
use crate::template::mask::border_colour;
use canvas::{bounds, Backdrop, Canvas};
use glam::Vec2;
use image::RgbaImage;
use model::{Figure, Placed};

/// The settings of the figure tracker, so that a script can sweep them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Params {
    /// Search radius r, pixels: how far from its prediction the figure is sought.
    pub radius: f32,
    /// The colour cost's cap (squared RGB levels).
    pub cap: f32,
    /// What a pixel of the figure no layer explains costs, as a share of the cap, where the
    /// backdrop is not plain.
    pub unexplained: f32,
    /// The pull towards the prediction at r, per sample, as a share of the cap.
    pub pull: f32,
    /// The pull of a bone's length towards its first length, at a tenth off, per sample.
    pub stretch: f32,
    /// How far (radians) a bone is turned beyond its last and predicted angles.
    pub span: f32,
    /// Bone sweeps a frame after the figure is placed, and how far (pixels) the whole figure
    /// is moved again before each sweep after the first.
    pub sweeps: usize,
    pub settle: f32,
    /// A jump in colour this large (RGB levels) between neighbouring pixels is an edge.
    pub edge: f32,
    /// Half-widths are kept within these, pixels.
    pub narrowest: f32,
    pub widest: f32,
    /// The spacing of a layer's samples, pixels, along and across alike.
    pub spacing: f32,
    /// Two chains whose colours are nearer than this (RGB levels) look alike.
    pub alike: f32,
    /// The share of the way back to its first length a bone's predicted length is drawn.
    pub length_return: f32,
    /// The coarse searches read every `stride`th sample.
    pub stride: usize,
    /// What a sample of a chain hidden in the reference counts for.
    pub unseen: f32,
    /// A bone with this many samples or more is judged by its own strip alone.
    pub shows: usize,
    /// A new depth order is taken where it explains the overlap this much better.
    pub reorder: f32,
    /// The shares of the velocity and the acceleration formula 7 carries on (1 and 1 are the
    /// paper's). On the tuning clips the paper's shares ran away: a bone misplaced once was
    /// predicted to turn on faster, and the whole figure spun off.
    pub velocity: f32,
    pub acceleration: f32,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            radius: 24.0,
            cap: 3.0 * 48.0 * 48.0,
            unexplained: 0.5,
            pull: 0.1,
            stretch: 0.3,
            span: 0.5,
            sweeps: 2,
            settle: 8.0,
            edge: 28.0,
            narrowest: 1.5,
            widest: 60.0,
            spacing: 2.0,
            alike: 40.0,
            length_return: 0.2,
            reorder: 0.03,
            shows: 30,
            unseen: 0.1,
            stride: 2,
            velocity: 0.7,
            acceleration: 0.0,
        }
    }
}

impl Params {
    /// Sets one setting from `NAME=VALUE`.
    pub fn set(&mut self, setting: &str) -> Result<(), CaptureError> {
        let bad = || {
            CaptureError::Track(format!(
                "{setting:?} is not NAME=VALUE with a known NAME and a number"
            ))
        };
        let (name, value) = setting.split_once('=').ok_or_else(bad)?;
        let v: f32 = value.trim().parse().map_err(|_| bad())?;
        if !v.is_finite() || v < 0.0 {
            return Err(bad());
        }
        match name.trim() {
            "radius" => self.radius = v,
            "cap" => self.cap = v,
            "unexplained" => self.unexplained = v,
            "pull" => self.pull = v,
            "stretch" => self.stretch = v,
            "span" => self.span = v,
            "sweeps" => self.sweeps = v as usize,
            "settle" => self.settle = v,
            "edge" => self.edge = v,
            "narrowest" => self.narrowest = v,
            "widest" => self.widest = v,
            "spacing" => self.spacing = v.max(0.5),
            "alike" => self.alike = v,
            "length_return" => self.length_return = v,
            "reorder" => self.reorder = v,
            "shows" => self.shows = v as usize,
            "unseen" => self.unseen = v,
            "stride" => self.stride = (v as usize).max(1),
            "velocity" => self.velocity = v,
            "acceleration" => self.acceleration = v,
            _ => return Err(bad()),
        }
        Ok(())
    }
}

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
}

/// What the figure tracker took the backdrop to be.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BackdropSeen {
    /// One colour, the border's.
    Plain,
    /// Still: the median of the frames, subtracted.
    Still,
    /// Neither: a pixel no layer covers costs a fixed share of a mismatch.
    Unknown,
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

/// An angle brought within π of `near`.
fn unwrap(a: f32, near: f32) -> f32 {
    let tau = std::f32::consts::TAU;
    near + (a - near + std::f32::consts::PI).rem_euclid(tau) - std::f32::consts::PI
}

/// Formula 7 with T = 1 on a sequence of values: the last plus its velocity plus half its
/// acceleration, each times its share (`keep`: velocity, acceleration).
fn ahead(v: &[f32], keep: (f32, f32)) -> f32 {
    match v {
        [.., a, b, c] => {
            let (v1, v0) = (c - b, b - a);
            c + v1 * keep.0 + (v1 - v0) * 0.5 * keep.1
        }
        [.., b, c] => c + (c - b) * keep.0,
        [.., c] => *c,
        [] => 0.0,
    }
}

impl FigureTracker {
    /// Starts at `reference`, where the joints are at `joints` (the rectangles' centres, or a
    /// correction); `init` gives the bones and the rectangles' sizes.
    pub fn new(
        reference: &RgbaImage,
        init: &Init,
        joints: &[[f32; 2]],
        params: Params,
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
        let figure = Figure::cut(reference, &at, &init.bones, &sides, &params);
        let backdrop = if plain_border(reference) {
            let c = border_colour(reference);
            Backdrop::Plain([f32::from(c[0]), f32::from(c[1]), f32::from(c[2])])
        } else {
            Backdrop::Unknown(params.cap * params.unexplained)
        };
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

    /// Takes the backdrop from the whole sequence where it is still (§4.1's background
    /// subtraction): the per-pixel median of the frames, where the frames' borders match it.
    /// A plain backdrop is kept as its colour; a moving one stays unknown.
    pub fn see_backdrop(&mut self, frames: &[RgbaImage]) {
        if !matches!(self.backdrop, Backdrop::Unknown(_)) || frames.len() < 3 {
            return;
        }
        let median = crate::capture::background::median(frames);
        if median.dimensions() != (self.width, self.height) {
            return;
        }
        let step = (frames.len() / 8).max(1);
        let still = frames
            .iter()
            .step_by(step)
            .all(|f| border_match(f, &median) >= 0.8);
        if still {
            self.backdrop = Backdrop::Still(std::rc::Rc::new(median));
        }
    }

    /// Where formula 7 puts the figure: the root by its position, every bone by its angle and
    /// length, laid out from the root.
    fn predict(&self) -> Vec<Vec2> {
        let last = &self.history[self.history.len() - 1];
        let mut out = last.clone();
        for &j in &self.figure.order {
            match self.figure.parent[j] {
                None => {
                    let xs: Vec<f32> = self.history.iter().map(|h| h[j].x).collect();
                    let ys: Vec<f32> = self.history.iter().map(|h| h[j].y).collect();
                    let keep = (self.params.velocity, self.params.acceleration);
                    out[j] = Vec2::new(ahead(&xs, keep), ahead(&ys, keep));
                }
                Some(p) => {
                    let (angle, len) = self.bone_ahead(p, j);
                    out[j] = out[p] + Vec2::from_angle(angle) * len;
                }
            }
        }
        out
    }

    /// A bone's next angle (unwrapped, by constant angular acceleration) and length (the last,
    /// drawn back towards its first).
    fn bone_ahead(&self, p: usize, j: usize) -> (f32, f32) {
        let mut angles: Vec<f32> = Vec::with_capacity(self.history.len());
        for h in &self.history {
            let a = (h[j] - h[p]).to_angle();
            angles.push(match angles.last() {
                Some(&prev) => unwrap(a, prev),
                None => a,
            });
        }
        let last = &self.history[self.history.len() - 1];
        let len = last[p].distance(last[j]);
        let rest = self.figure.rest[j];
        let keep = (self.params.velocity, self.params.acceleration);
        (
            ahead(&angles, keep),
            len + (rest - len) * self.params.length_return,
        )
    }

    /// Tracks the next frame.
    pub fn step(&mut self, frame: &RgbaImage) -> TrackedFrame {
        if frame.dimensions() != (self.width, self.height) {
            // Checked before tracking starts; a frame of another size keeps the last pose.
            let last = self.history[self.history.len() - 1].clone();
            return self.output(&last, vec![0.0; last.len()]);
        }
        let predicted = self.predict();
        let last = self.history[self.history.len() - 1].clone();
        // The body first (the limbs, laid at their predicted angles, may be well off), then
        // each bone, then the whole figure again a little and each bone again.
        let body = self.chain_layers(self.figure.body);
        let all: Vec<usize> = (0..self.figure.layers.len()).collect();
        let mut pose = self.place_whole(frame, &predicted, &body, self.params.radius, 3);
        let order = self.figure.order.clone();
        for sweep in 0..self.params.sweeps {
            if sweep > 0 {
                pose = self.place_whole(frame, &pose, &all, self.params.settle, 2);
            }
            for &j in &order {
                if let Some(p) = self.figure.parent[j] {
                    if self.figure.fixed[j].is_none() {
                        self.turn_bone(frame, &mut pose, &predicted, &last, p, j, sweep == 0);
                    }
                    if self.figure.layers[self.figure.layer_of[j].unwrap_or(0)].chain
                        == self.figure.body
                    {
                        self.figure.carry_fixed(&mut pose, &self.subtree);
                    }
                }
            }
        }
        self.reorder(frame, &pose);
        let confidence = self.confidence(frame, &pose);
        self.history.push(pose.clone());
        if self.history.len() > 3 {
            self.history.remove(0);
        }
        self.output(&pose, confidence)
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
        self.canvas.clear(frame, region, &self.backdrop, cap);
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
                sum += s.weight * (canvas::cost(raw, fi, &s.colour, cap) - c.cost[at]);
                count += s.weight;
            }
        }
        (sum, count)
    }

    /// Moves the whole figure, laid as `predicted`, to where `layers` fit best within `r` of
    /// there (sought every `coarse` pixels, then every pixel about the best).
    fn place_whole(
        &mut self,
        frame: &RgbaImage,
        predicted: &[Vec2],
        layers: &[usize],
        r: f32,
        coarse: i32,
    ) -> Vec<Vec2> {
        let all: Vec<usize> = layers.to_vec();
        let region = self.region(&all, predicted, r + 2.0);
        // Which samples show, the figure laid as predicted.
        self.draw_others(frame, predicted, &[], region);
        let visible: Vec<Vec<bool>> = all
            .iter()
            .map(|&k| {
                let l = &self.figure.layers[k];
                let placed = Placed::of(l, predicted);
                let depth = self.figure.depth_of(k);
                l.samples
                    .iter()
                    .map(|s| {
                        let p = placed.at(s);
                        self.canvas
                            .index(p.x as i32, p.y as i32)
                            .is_some_and(|at| self.canvas.depth[at] <= depth)
                    })
                    .collect()
            })
            .collect();
        let cap = self.params.cap;
        self.canvas.clear(frame, region, &self.backdrop, cap);
        let weight: f32 = visible
            .iter()
            .map(|v| v.iter().filter(|&&b| b).count() as f32)
            .sum();
        let pull = self.params.pull * cap * weight / (r * r);
        let moved = |t: Vec2| predicted.iter().map(|p| *p + t).collect::<Vec<_>>();
        let mut best = (f32::INFINITY, Vec2::ZERO);
        let try_at = |t: Vec2, stride: usize, best: &mut (f32, Vec2)| {
            let (sum, _) = self.change(frame, &all, &moved(t), stride, Some(&visible));
            let score = sum * stride as f32 + pull * t.length_squared();
            if score < best.0 {
                *best = (score, t);
            }
        };
        let ri = r.ceil() as i32;
        for dy in (-ri..=ri).step_by(coarse as usize) {
            for dx in (-ri..=ri).step_by(coarse as usize) {
                let t = Vec2::new(dx as f32, dy as f32);
                if t.length() <= r {
                    try_at(t, 2, &mut best);
                }
            }
        }
        let centre = best.1;
        best.0 = f32::INFINITY;
        for dy in -coarse..=coarse {
            for dx in -coarse..=coarse {
                try_at(centre + Vec2::new(dx as f32, dy as f32), 1, &mut best);
            }
        }
        moved(best.1)
    }

    /// The angles a bone from `p` to `j` is sought over: in the first sweep from its last angle
    /// to past its predicted one, in later ones only about where it is. Unwrapped about its
    /// angle now.
    fn angle_range(
        &self,
        pose: &[Vec2],
        predicted: &[Vec2],
        last: &[Vec2],
        p: usize,
        j: usize,
        first: bool,
    ) -> (f32, f32) {
        let now = (pose[j] - pose[p]).to_angle();
        let span = self.params.span;
        if !first {
            return (now - span * 0.3, now + span * 0.3);
        }
        let pred = unwrap((predicted[j] - predicted[p]).to_angle(), now);
        let was = unwrap((last[j] - last[p]).to_angle(), now);
        (now.min(pred).min(was) - span, now.max(pred).max(was) + span)
    }

    /// Turns and stretches the bone from `p` to `j` about `p`, the joints beyond it carried
    /// along, to where the figure fits best. In the first sweep a bone with one bone beyond it
    /// (a thigh and its shin) is first sought together with it, every pair of angles on a
    /// coarse grid: sought one after the other, the thigh would be laid with the shin still
    /// at its old angle.
    #[allow(clippy::too_many_arguments)]
    fn turn_bone(
        &mut self,
        frame: &RgbaImage,
        pose: &mut Vec<Vec2>,
        predicted: &[Vec2],
        last: &[Vec2],
        p: usize,
        j: usize,
        first: bool,
    ) {
        let moving = self.subtree_layers[j].clone();
        if moving.is_empty() {
            return;
        }
        let a = pose[p];
        let len_now = pose[j].distance(a).max(1.0);
        let angle_now = (pose[j] - a).to_angle();
        let (lo, hi) = self.angle_range(pose, predicted, last, p, j, first);
        let target = a + (predicted[j] - predicted[p]);
        let rest = self.figure.rest[j].max(1.0);
        // The one bone beyond, if it shows: sought with this one in the first sweep.
        let next = match self.figure.children[j].as_slice() {
            [c] if first
                && self.figure.layer_of[*c]
                    .is_some_and(|k| !self.figure.layers[k].samples.is_empty()) =>
            {
                Some(*c)
            }
            _ => None,
        };
        let next_range = next.map(|c| self.angle_range(pose, predicted, last, j, c, true));
        let reach = (len_now * 1.2) * (hi - lo).min(std::f32::consts::PI)
            + len_now * 0.2
            + next.map_or(0.0, |c| {
                pose[c].distance(pose[j]) * 1.2 * std::f32::consts::PI
            });
        let region = self.region(&moving, pose, reach + 2.0);
        self.draw_others(frame, pose, &moving, region);
        let own = self.figure.layer_of[j].map_or(0, |k| self.figure.layers[k].samples.len());
        // A bone that shows is judged by itself (and the next bone, sought with it): the bones
        // further on, carried along at their old angles, would outweigh it. One that shows
        // nothing (a hip inside the body) by everything beyond it.
        let scored: Vec<usize> = if own >= self.params.shows {
            self.figure.layer_of[j]
                .into_iter()
                .chain(next.and_then(|c| self.figure.layer_of[c]))
                .collect()
        } else {
            moving.clone()
        };
        let n = (own.max(30)) as f32;
        let cap = self.params.cap;
        let r = self.params.radius;
        let pull = self.params.pull * cap * n / (r * r);
        let stretch = self.params.stretch * cap * n / 0.01;
        let subtree = self.subtree[j].clone();
        let next_subtree = next.map(|c| self.subtree[c].clone()).unwrap_or_default();
        let mut trial = pose.clone();
        // The pose with this bone at `angle` and `len`, and the next at `turn` if given.
        let lay = |angle: f32, len: f32, turn: Option<f32>, trial: &mut Vec<Vec2>| {
            let b = a + Vec2::from_angle(angle) * len;
            let t = b - pose[j];
            for &q in &subtree {
                trial[q] = pose[q] + t;
            }
            if let (Some(c), Some(turn)) = (next, turn) {
                let to = b + Vec2::from_angle(turn) * pose[c].distance(pose[j]);
                let t = to - trial[c];
                for &q in &next_subtree {
                    trial[q] += t;
                }
            }
        };
        // Coarse looks read every `stride`th sample, the fine one every sample.
        let score =
            |angle: f32, len: f32, turn: Option<f32>, trial: &mut Vec<Vec2>, stride: usize| {
                lay(angle, len, turn, trial);
                let (sum, _) = self.change(frame, &scored, trial, stride, None);
                let sum = sum * stride as f32;
                let off = (len - rest) / rest;
                let b = trial[j];
                let mut prior = pull * b.distance_squared(target) + stretch * off * off;
                if let Some(c) = next {
                    prior += pull * trial[c].distance_squared(b + (predicted[c] - predicted[j]));
                }
                sum + prior
            };
        let step = (2.0 / len_now).clamp(0.02, 0.1);
        let mut best = (f32::INFINITY, angle_now, len_now);
        if let (Some(c), Some((nlo, nhi))) = (next, next_range) {
            let coarse = step.max(0.08);
            let next_len = pose[c].distance(pose[j]).max(1.0);
            let next_step = (2.0 / next_len).clamp(0.02, 0.1).max(0.08);
            let mut turn_best = None;
            let mut angle = lo;
            while angle <= hi {
                let mut turn = nlo;
                while turn <= nhi {
                    let s = score(angle, len_now, Some(turn), &mut trial, self.params.stride);
                    if s < best.0 {
                        best = (s, angle, len_now);
                        turn_best = Some(turn);
                    }
                    turn += next_step;
                }
                angle += coarse;
            }
            // Lay both there, and go on from there with this bone alone.
            lay(best.1, best.2, turn_best, &mut trial);
            pose.clone_from(&trial);
            return self.turn_bone(frame, pose, predicted, last, p, j, false);
        }
        let mut angle = lo;
        while angle <= hi {
            let s = score(angle, len_now, None, &mut trial, self.params.stride);
            if s < best.0 {
                best = (s, angle, len_now);
            }
            angle += step;
        }
        let centre = best.1;
        for da in -4..=4 {
            for dl in -2..=2 {
                let angle = centre + da as f32 * step * 0.25;
                // A bone is seen shortened (turned out of the picture), but never past these.
                let len = (len_now * (1.0 + dl as f32 * 0.04)).clamp(rest * 0.5, rest * 1.3);
                let s = score(angle, len, None, &mut trial, 1);
                if s < best.0 {
                    best = (s, angle, len);
                }
            }
        }
        lay(best.1, best.2, None, &mut trial);
        pose.clone_from(&trial);
    }

    /// The total cost over `region` with every layer drawn.
    fn total(&mut self, frame: &RgbaImage, pose: &[Vec2], region: (i32, i32, i32, i32)) -> f32 {
        self.draw_others(frame, pose, &[], region);
        self.canvas.cost.iter().sum()
    }

    /// Tries each pair of overlapping chains the other way round in depth, and keeps the order
    /// that explains the frame better by more than `reorder`.
    fn reorder(&mut self, frame: &RgbaImage, pose: &[Vec2]) {
        let chains = self.figure.depth.len();
        let body = self.figure.body;
        for a in 0..chains {
            for b in a + 1..chains {
                let la: Vec<usize> = self.chain_layers(a);
                let lb: Vec<usize> = self.chain_layers(b);
                if la.is_empty() || lb.is_empty() || !self.overlap(&la, &lb, pose) {
                    continue;
                }
                let both: Vec<usize> = la.iter().chain(&lb).copied().collect();
                let region = self.region(&both, pose, 1.0);
                let now = self.total(frame, pose, region);
                let kept = self.figure.depth.clone();
                let d = &mut self.figure.depth;
                if a == body {
                    d[b] = if d[b] > 0.0 { -1.0 } else { 1.0 };
                } else if b == body {
                    d[a] = if d[a] > 0.0 { -1.0 } else { 1.0 };
                } else if d[a] == d[b] {
                    d[a] += 0.25;
                } else {
                    d.swap(a, b);
                }
                let other = self.total(frame, pose, region);
                if other >= now * (1.0 - self.params.reorder) {
                    self.figure.depth = kept;
                }
            }
        }
    }

    fn chain_layers(&self, c: usize) -> Vec<usize> {
        (0..self.figure.layers.len())
            .filter(|&k| {
                self.figure.layers[k].chain == c && !self.figure.layers[k].samples.is_empty()
            })
            .collect()
    }

    /// Whether any sample of `la` falls on a layer of `lb`.
    fn overlap(&self, la: &[usize], lb: &[usize], pose: &[Vec2]) -> bool {
        let placed_b: Vec<Placed> = lb
            .iter()
            .map(|&k| Placed::of(&self.figure.layers[k], pose))
            .collect();
        la.iter().any(|&k| {
            let l = &self.figure.layers[k];
            let placed = Placed::of(l, pose);
            l.samples
                .iter()
                .step_by(3)
                .filter(|s| s.weight >= 0.0)
                .any(|s| {
                    let q = placed.at(s);
                    lb.iter().zip(&placed_b).any(|(&m, pm)| {
                        self.figure.layers[m]
                            .sample_at(pm, q)
                            .is_some_and(|t| t.weight >= 0.0)
                    })
                })
        })
    }

    /// Each joint's confidence: the share of its bone's samples that show and how well they
    /// match; the joints of two alike chains whose last bones overlap are unsure (nothing in the
    /// picture tells which is which there).
    fn confidence(&mut self, frame: &RgbaImage, pose: &[Vec2]) -> Vec<f32> {
        let n = pose.len();
        let all: Vec<usize> = (0..self.figure.layers.len()).collect();
        let region = self.region(&all, pose, 1.0);
        self.draw_others(frame, pose, &[], region);
        let raw = frame.as_raw();
        let fw = frame.width() as usize;
        let cap = self.params.cap;
        let mut layer_conf = vec![None; self.figure.layers.len()];
        for (k, l) in self.figure.layers.iter().enumerate() {
            let placed = Placed::of(l, pose);
            let depth = self.figure.depth_of(k);
            let (mut total, mut shown, mut fit) = (0.0, 0.0, 0.0);
            for s in l.samples.iter().filter(|s| s.weight > 0.0) {
                total += s.weight;
                let q = placed.at(s);
                let Some(at) = self.canvas.index(q.x as i32, q.y as i32) else {
                    continue;
                };
                if self.canvas.depth[at] <= depth && q.x >= 0.0 && q.y >= 0.0 {
                    shown += s.weight;
                    let fi = (q.y as usize * fw + q.x as usize) * 4;
                    fit += s.weight * (1.0 - canvas::cost(raw, fi, &s.colour, cap) / cap);
                }
            }
            if total > 0.0 {
                let seen = shown / total;
                let matched = if shown > 0.0 { fit / shown } else { 0.0 };
                layer_conf[k] = Some((0.3 + 0.7 * seen) * matched);
            }
        }
        let mut out = vec![1.0f32; n];
        for &j in &self.figure.order {
            let own = self.figure.layer_of[j].and_then(|k| layer_conf[k]);
            // A joint with no samples of its own (inside the body) is as sure as the bones
            // beyond it.
            let beyond = self.subtree_layers[j]
                .iter()
                .filter_map(|&k| layer_conf[k])
                .fold(None, |m: Option<f32>, c| Some(m.map_or(c, |m| m.max(c))));
            out[j] = own.or(beyond).unwrap_or(0.5).clamp(0.0, 1.0);
        }
        for (a, b) in self.alike_pairs() {
            let la = self.chain_layers(a);
            let lb = self.chain_layers(b);
            // Their last bones: two legs always meet at the hips.
            let ends = |l: &[usize]| l.last().map(|&k| vec![k]).unwrap_or_default();
            if self.overlap(&ends(&la), &ends(&lb), pose) {
                for k in la.iter().chain(&lb) {
                    let j = self.figure.layers[*k].to;
                    out[j] = out[j].min(0.3);
                }
            }
        }
        out
    }

    /// Pairs of chains with as many layers and colours alike: a figure's left and right limbs.
    fn alike_pairs(&self) -> Vec<(usize, usize)> {
        let chains = self.figure.depth.len();
        let mut out = Vec::new();
        for a in 0..chains {
            for b in a + 1..chains {
                if a == self.figure.body || b == self.figure.body {
                    continue;
                }
                let (la, lb) = (self.chain_layers(a), self.chain_layers(b));
                let d: f32 = (0..3)
                    .map(|c| (self.figure.own[a][c] - self.figure.own[b][c]).powi(2))
                    .sum();
                if !la.is_empty() && la.len() == lb.len() && d < self.params.alike.powi(2) {
                    out.push((a, b));
                }
            }
        }
        out
    }
}
