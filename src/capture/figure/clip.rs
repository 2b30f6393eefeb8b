//! §4.1 Each limb over the whole clip at once. Frame by frame, a limb that hides behind the body
//! can only follow its prediction, and comes out again wherever that led; with every frame in
//! hand, a limb's path is chosen as a whole instead. Each frame scores every way the limb can
//! lie about the joint it hangs from (its two bones on a grid of angles all round, scored by
//! what its layers change with the rest of the figure drawn as tracked); the path through the
//! frames cheapest in those scores, plus a cost for turning between frames and a lighter one for
//! leaving the frame-by-frame track, is found exactly (dynamic programming: the turn cost is a
//! squared angle, separable by bone, so each frame's minimum over the last frame's states is two
//! distance transforms on a circle). Where the limb shows, its pixels decide; where it hides,
//! every angle scores alike and the path turns as evenly as it can from where the limb went in
//! to where it comes out. The path is refined off the grid and kept only where it explains the
//! clip better than the track it replaces.

use super::{canvas, FigureTracker};
use crate::capture::TrackedFrame;
use glam::Vec2;
use image::RgbaImage;
use std::f32::consts::{PI, TAU};

/// A limb as the whole-clip pass sees it: the two bones it turns, from the joint it hangs from
/// out, the layers each moves (the first bone's own, then all the second carries) and both.
struct Limb {
    bones: [(usize, usize); 2],
    own: [Vec<usize>; 2],
    layers: Vec<usize>,
}

/// The angles of a limb's two bones.
type Angles = [f32; 2];

/// `a − b` brought within ±π.
fn wrapped(a: f32, b: f32) -> f32 {
    (a - b + PI).rem_euclid(TAU) - PI
}

/// `w` times the squared turn from `x` to `y`, both bones.
fn turn(x: Angles, y: Angles, w: f32) -> f32 {
    w * (wrapped(x[0], y[0]).powi(2) + wrapped(x[1], y[1]).powi(2))
}

/// The squared-turn distance transform on a circle of `input.len()` cells: `out[i] = min_j
/// input[j] + w·d(i, j)²`, and the `j` that gives it (a few dozen cells: every pair is tried).
fn spread(input: &[f32], w: f32, out: &mut [f32], from: &mut [u16]) {
    let step = TAU / input.len() as f32;
    for (i, (o, f)) in out.iter_mut().zip(from.iter_mut()).enumerate() {
        let mut best = (f32::INFINITY, 0u16);
        for (j, &v) in input.iter().enumerate() {
            let c = v + w * wrapped(i as f32 * step, j as f32 * step).powi(2);
            if c < best.0 {
                best = (c, j as u16);
            }
        }
        *o = best.0;
        *f = best.1;
    }
}

/// The cheapest path through `scores` (frames 1.., each `n`² cells: first bone's cell times `n`
/// plus the second's), frame 0's angles being `start` and a turn of `d` radians between frames
/// costing `w·d²` a bone. The cell of each frame, frame 0's unused.
fn cheapest_path(scores: &[Vec<f32>], n: usize, start: Angles, w: f32) -> Vec<usize> {
    let step = TAU / n as f32;
    let cells = n * n;
    let at = |s: usize| [(s / n) as f32 * step, (s % n) as f32 * step];
    let Some(first) = scores.get(1) else {
        return vec![0; scores.len()];
    };
    let mut cost: Vec<f32> = (0..cells)
        .map(|s| first[s] + turn(at(s), start, w))
        .collect();
    // Where each cell of each frame came from: its first bone's cell, then the second's.
    let mut back: Vec<(Vec<u16>, Vec<u16>)> = vec![(Vec::new(), Vec::new()); scores.len()];
    let (mut row_in, mut row_out, mut row_from) = (vec![0.0; n], vec![0.0; n], vec![0u16; n]);
    let mut mid = vec![0.0f32; cells];
    for t in 2..scores.len() {
        let mut from_b = vec![0u16; cells];
        for a in 0..n {
            let row = a * n..(a + 1) * n;
            spread(
                &cost[row.clone()],
                w,
                &mut mid[row.clone()],
                &mut from_b[row],
            );
        }
        let mut from_a = vec![0u16; cells];
        for b in 0..n {
            for a in 0..n {
                row_in[a] = mid[a * n + b];
            }
            spread(&row_in, w, &mut row_out, &mut row_from);
            for a in 0..n {
                cost[a * n + b] = row_out[a] + scores[t][a * n + b];
                from_a[a * n + b] = row_from[a];
            }
        }
        back[t] = (from_a, from_b);
    }
    let mut s = (0..cells)
        .min_by(|&x, &y| cost[x].total_cmp(&cost[y]))
        .unwrap_or(0);
    let mut path = vec![0usize; scores.len()];
    for t in (1..scores.len()).rev() {
        path[t] = s;
        if t >= 2 {
            let (from_a, from_b) = &back[t];
            let a = from_a[s] as usize;
            s = a * n + from_b[a * n + s % n] as usize;
        }
    }
    path
}

impl FigureTracker {
    /// The limbs the pass turns: every chain but the body's with two bones that are not fixed
    /// to the body (its first two). A head on its neck (one bone) is left as tracked: it hides
    /// nothing the frame-by-frame fit misses, and here it flips about its joint behind the
    /// body, where it costs nothing.
    fn clip_limbs(&self) -> Vec<Limb> {
        (0..self.figure.depth.len())
            .filter(|&c| c != self.figure.body)
            .filter_map(|c| {
                let bones: Vec<(usize, usize)> = self
                    .chain_layers(c)
                    .iter()
                    .map(|&k| &self.figure.layers[k])
                    .filter(|l| !l.patch && self.figure.fixed[l.to].is_none())
                    .map(|l| (l.from, l.to))
                    .take(2)
                    .collect();
                let bones: [(usize, usize); 2] = bones.try_into().ok()?;
                let second = self.subtree_layers[bones[1].1].clone();
                let layers = self.subtree_layers[bones[0].1].clone();
                let first = layers
                    .iter()
                    .copied()
                    .filter(|k| !second.contains(k))
                    .collect();
                Some(Limb {
                    bones,
                    own: [first, second],
                    layers,
                })
            })
            .collect()
    }

    /// `pose` with the bone `(p, j)` turned to `angle` (its length kept), carrying its subtree.
    fn turned(&self, pose: &mut [Vec2], (p, j): (usize, usize), angle: f32) {
        let a = pose[p];
        let rot = Vec2::from_angle(angle - (pose[j] - a).to_angle());
        for &q in &self.subtree[j] {
            pose[q] = a + rot.rotate(pose[q] - a);
        }
    }

    fn limb_angles(limb: &Limb, pose: &[Vec2]) -> Angles {
        limb.bones.map(|(p, j)| (pose[j] - pose[p]).to_angle())
    }

    /// Frame `t` of the clip as the tracker saw it: its depth order and its pixels' cost
    /// against the backdrop.
    fn at_frame(&mut self, frame: &RgbaImage, t: usize) {
        if let Some(d) = self.depth_log.get(t) {
            self.figure.depth.clone_from(d);
        }
        self.ground = canvas::ground(
            frame,
            &self.backdrop,
            self.params.cap,
            self.params.unexplained,
        );
    }

    /// Draws everything but `limb` on frame `t` of the clip, laid as `pose`, over its reach.
    fn clip_canvas(&mut self, frame: &RgbaImage, t: usize, pose: &[Vec2], limb: &Limb) {
        self.at_frame(frame, t);
        let reach: f32 = limb
            .layers
            .iter()
            .map(|&k| {
                let l = &self.figure.layers[k];
                pose[l.to].distance(pose[l.from]) + l.half_width + l.cap as f32 * l.step
            })
            .sum::<f32>()
            + 2.0;
        let r = reach.ceil() as i32;
        let root = pose[limb.bones[0].0];
        let (x, y) = (root.x as i32, root.y as i32);
        self.canvas
            .clear(frame, (x - r, y - r, x + r + 1, y + r + 1), &self.ground);
        for k in 0..self.figure.layers.len() {
            if !limb.layers.contains(&k) {
                self.canvas
                    .draw(frame, &self.figure, k, pose, self.params.cap);
            }
        }
    }

    /// What bone `b` of `limb`, laid by `trial`, changes in the canvas, every `stride`th sample.
    fn bone_change(
        &self,
        frame: &RgbaImage,
        limb: &Limb,
        b: usize,
        trial: &[Vec2],
        stride: usize,
    ) -> f32 {
        self.change(frame, &limb.own[b], trial, stride, None).0 * stride as f32
    }

    /// Draws the first bone of `limb` laid by `trial` (undone by `canvas.undo`), so that the
    /// second cannot explain its pixels again: scored apart, a shin laid back over its own
    /// thigh cost no more than lying where it is.
    fn draw_first(&mut self, frame: &RgbaImage, limb: &Limb, trial: &[Vec2]) {
        self.canvas.journal = Some(Vec::new());
        for &k in &limb.own[0] {
            self.canvas
                .draw(frame, &self.figure, k, trial, self.params.cap);
        }
    }

    /// What `limb` laid at `angles` costs against the canvas, every sample.
    fn limb_cost(&mut self, frame: &RgbaImage, limb: &Limb, pose: &[Vec2], angles: Angles) -> f32 {
        let mut trial = pose.to_vec();
        self.turned(&mut trial, limb.bones[0], angles[0]);
        let first = self.bone_change(frame, limb, 0, &trial, 1);
        self.draw_first(frame, limb, &trial);
        self.turned(&mut trial, limb.bones[1], angles[1]);
        let second = self.bone_change(frame, limb, 1, &trial, 1);
        self.canvas.undo();
        first + second
    }

    /// Every frame's scores of `limb` on the grid of `n` angles a bone (frames 1..), each with
    /// what leaving the frame-by-frame track costs.
    fn clip_scores(
        &mut self,
        frames: &[RgbaImage],
        poses: &[Vec<Vec2>],
        limb: &Limb,
        n: usize,
    ) -> Vec<Vec<f32>> {
        let step = TAU / n as f32;
        let stride = self.params.stride;
        let anchor = self.params.anchor * self.params.cap;
        let mut out = vec![Vec::new()];
        for (t, (frame, pose)) in frames.iter().zip(poses).enumerate().skip(1) {
            self.clip_canvas(frame, t, pose, limb);
            let held = Self::limb_angles(limb, pose);
            let mut scores = vec![0.0f32; n * n];
            let mut trial = pose.clone();
            for a in 0..n {
                self.turned(&mut trial, limb.bones[0], a as f32 * step);
                let first = self.bone_change(frame, limb, 0, &trial, stride);
                self.draw_first(frame, limb, &trial);
                let mut second = trial.clone();
                for b in 0..n {
                    let at = [a as f32 * step, b as f32 * step];
                    self.turned(&mut second, limb.bones[1], at[1]);
                    scores[a * n + b] = first
                        + self.bone_change(frame, limb, 1, &second, stride)
                        + turn(at, held, anchor);
                }
                self.canvas.undo();
            }
            out.push(scores);
        }
        out
    }

    /// `path` refined off the grid: each frame's angles sought within a cell of it, every
    /// sample, with the turn cost to the frame before (as refined) and the one after (on the
    /// grid). The angles, and the refined path's cost against the track's own.
    fn refine_path(
        &mut self,
        frames: &[RgbaImage],
        poses: &[Vec<Vec2>],
        limb: &Limb,
        path: &[usize],
    ) -> (Vec<Angles>, f32, f32) {
        let n = self.params.whole;
        let step = TAU / n as f32;
        let w = self.params.smooth * self.params.cap;
        let anchor = self.params.anchor * self.params.cap;
        let cell = |s: usize| [(s / n) as f32 * step, (s % n) as f32 * step];
        let offsets: Vec<f32> = (-2..=2).map(|i| i as f32 * step / 4.0).collect();
        let mut angles = vec![Self::limb_angles(limb, &poses[0])];
        let (mut new, mut old) = (0.0, 0.0);
        for t in 1..poses.len() {
            let frame = &frames[t];
            self.clip_canvas(frame, t, &poses[t], limb);
            let centre = cell(path[t]);
            let next = path.get(t + 1).map(|&s| cell(s));
            let prev = angles[t - 1];
            let held = Self::limb_angles(limb, &poses[t]);
            let mut best = (f32::INFINITY, centre, 0.0);
            for &da in &offsets {
                for &db in &offsets {
                    let x = [centre[0] + da, centre[1] + db];
                    let own = self.limb_cost(frame, limb, &poses[t], x) + turn(x, prev, w);
                    let c = own + turn(x, held, anchor) + next.map_or(0.0, |q| turn(x, q, w));
                    if c < best.0 {
                        best = (c, x, own + turn(x, held, anchor));
                    }
                }
            }
            new += best.2;
            let was = Self::limb_angles(limb, &poses[t - 1]);
            old += self.limb_cost(frame, limb, &poses[t], held) + turn(held, was, w);
            angles.push(best.1);
        }
        (angles, new, old)
    }

    /// Each limb's path chosen over the whole clip (`frames`, from the reference on, tracked as
    /// `track`) where it explains the clip better than the frame-by-frame track; the
    /// confidences anew.
    pub(crate) fn settle_clip(&mut self, frames: &[RgbaImage], track: &mut [TrackedFrame]) {
        let n = self.params.whole;
        if n < 8 || track.len() < 3 || frames.len() < track.len() {
            return;
        }
        let kept_depth = self.figure.depth.clone();
        let kept_layers = self.figure.layers.clone();
        // A sample covered in the reference has the chain's own colour, guessed, and counts for
        // nothing frame by frame; here it counts for `guess` (a forearm that hung behind the
        // body in the reference is otherwise credited only for the few samples that showed),
        // and, where the backdrop is known, it costs at most `ceiling` of the cap: a limb whose
        // colours were guessed wrong still gains on the figure's pixels no layer explains, and
        // loses on the backdrop.
        let ceiling = match self.backdrop {
            canvas::Backdrop::Unknown(_) => f32::INFINITY,
            _ => self.params.ceiling * self.params.cap,
        };
        let guess = self.params.guess;
        let samples = self.figure.layers.iter_mut().flat_map(|l| &mut l.samples);
        for s in samples.filter(|s| (0.0..1.0).contains(&s.weight)) {
            s.weight = s.weight.max(guess);
            s.ceiling = ceiling;
        }
        let mut poses: Vec<Vec<Vec2>> = track
            .iter()
            .map(|f| f.joints.iter().map(|p| Vec2::new(p[0], p[1])).collect())
            .collect();
        let w = self.params.smooth * self.params.cap;
        for limb in self.clip_limbs() {
            let scores = self.clip_scores(frames, &poses, &limb, n);
            let start = Self::limb_angles(&limb, &poses[0]);
            let path = cheapest_path(&scores, n, start, w);
            let (angles, new, old) = self.refine_path(frames, &poses, &limb, &path);
            if new < old {
                for (pose, a) in poses.iter_mut().zip(angles).skip(1) {
                    self.turned(pose, limb.bones[0], a[0]);
                    self.turned(pose, limb.bones[1], a[1]);
                }
            }
        }
        self.figure.layers = kept_layers;
        for (t, (frame, pose)) in frames.iter().zip(&poses).enumerate().skip(1) {
            self.at_frame(frame, t);
            let confidence = self.confidence(frame, pose);
            track[t] = self.output(pose, confidence);
        }
        self.figure.depth = kept_depth;
    }
}
