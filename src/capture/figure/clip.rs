//! §4.1 Each limb over the whole clip at once. Frame by frame, a limb that hides behind the body
//! can only follow its prediction, and comes out again wherever that led; with every frame in
//! hand, a limb's path is chosen as a whole instead: each frame scores every way the limb can
//! lie about the joint it hangs from (its one or two bones on a grid of angles all round,
//! scored by what its layers change with the rest of the figure drawn as tracked), and the path
//! through the frames that is cheapest in those scores plus a cost for turning between frames
//! is found exactly (dynamic programming, the turn cost a squared angle, so each frame's
//! minimum over the last frame's states is a distance transform). Where the limb shows, its
//! pixels decide; where it is hidden every angle scores alike, and the path turns as evenly as
//! it can from where the limb went in to where it comes out. The path is then refined off the
//! grid and kept only where it explains the clip better than the track it replaces.

use super::{canvas, FigureTracker};
use crate::capture::TrackedFrame;
use glam::Vec2;
use image::RgbaImage;
use std::f32::consts::{PI, TAU};

/// A limb as the whole-clip pass sees it: the bones it turns (one or two, from the joint it
/// hangs from out) and the layers each moves.
struct Limb {
    bones: Vec<(usize, usize)>,
    /// The layers only the first bone moves, and those the second moves.
    own: Vec<Vec<usize>>,
    layers: Vec<usize>,
}

/// `a − b` brought within ±π.
fn wrapped(a: f32, b: f32) -> f32 {
    (a - b + PI).rem_euclid(TAU) - PI
}

/// The squared-turn distance transform on a circle of `n` cells: `out[i] = min_j in[j] +
/// w·d(i, j)²`, with the `j` that gives it (n is a few dozen: every pair is tried).
fn spread(input: &[f32], w: f32, out: &mut [f32], from: &mut [u16]) {
    let n = input.len();
    let step = TAU / n as f32;
    for i in 0..n {
        let mut best = (f32::INFINITY, 0u16);
        for (j, &v) in input.iter().enumerate() {
            let d = wrapped(i as f32 * step, j as f32 * step);
            let c = v + w * d * d;
            if c < best.0 {
                best = (c, j as u16);
            }
        }
        out[i] = best.0;
        from[i] = best.1;
    }
}

impl FigureTracker {
    /// The limbs the pass turns: every chain but the body's, by its bones that are not fixed to
    /// the body (the first two from its root).
    fn clip_limbs(&self) -> Vec<Limb> {
        (0..self.figure.depth.len())
            .filter(|&c| c != self.figure.body)
            .filter_map(|c| {
                let layers = self.chain_layers(c);
                let bones: Vec<(usize, usize)> = layers
                    .iter()
                    .map(|&k| &self.figure.layers[k])
                    .filter(|l| !l.patch && self.figure.fixed[l.to].is_none())
                    .map(|l| (l.from, l.to))
                    .take(2)
                    .collect();
                // A limb: two bones that turn (a head on its neck, one bone, hides nothing
                // the frame-by-frame fit misses, and flips about its joint where it does).
                if bones.len() < 2 {
                    return None;
                }
                let first = bones[0];
                let second: Vec<usize> = bones
                    .get(1)
                    .map(|&(_, j)| self.subtree_layers[j].clone())
                    .unwrap_or_default();
                let own1: Vec<usize> = self.subtree_layers[first.1]
                    .iter()
                    .copied()
                    .filter(|k| !second.contains(k))
                    .collect();
                let layers = self.subtree_layers[first.1].clone();
                Some(Limb {
                    own: vec![own1, second],
                    bones,
                    layers,
                })
            })
            .collect()
    }

    /// `pose` with the bone `(p, j)` turned to `angle` (its length kept), carrying its subtree.
    fn turned(&self, pose: &mut [Vec2], (p, j): (usize, usize), angle: f32) {
        let a = pose[p];
        let now = (pose[j] - a).to_angle();
        let rot = Vec2::from_angle(angle - now);
        for &q in &self.subtree[j] {
            pose[q] = a + rot.rotate(pose[q] - a);
        }
    }

    /// The angles of `limb`'s bones in `pose`.
    fn limb_angles(limb: &Limb, pose: &[Vec2]) -> Vec<f32> {
        limb.bones
            .iter()
            .map(|&(p, j)| (pose[j] - pose[p]).to_angle())
            .collect()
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

    /// Draws everything but `limb` on frame `t` of the clip, laid as `pose`, over the limb's reach.
    fn clip_canvas(&mut self, frame: &RgbaImage, t: usize, pose: &[Vec2], limb: &Limb) {
        self.at_frame(frame, t);
        let root = limb.bones[0].0;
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
        let (x, y) = (pose[root].x as i32, pose[root].y as i32);
        self.canvas
            .clear(frame, (x - r, y - r, x + r + 1, y + r + 1), &self.ground);
        for k in 0..self.figure.layers.len() {
            if !limb.layers.contains(&k) {
                self.canvas
                    .draw(frame, &self.figure, k, pose, self.params.cap);
            }
        }
    }

    /// What `limb` laid at `angles` costs against the canvas, every `stride`th sample.
    fn limb_cost(
        &mut self,
        frame: &RgbaImage,
        limb: &Limb,
        pose: &[Vec2],
        angles: &[f32],
        stride: usize,
    ) -> f32 {
        let mut trial = pose.to_vec();
        let mut sum = 0.0;
        self.canvas.journal = Some(Vec::new());
        for (b, &bone) in limb.bones.iter().enumerate() {
            self.turned(&mut trial, bone, angles[b]);
            sum += self.change(frame, &limb.own[b], &trial, stride, None).0 * stride as f32;
            // Drawn, so the next bone cannot explain its pixels again.
            for &k in &limb.own[b] {
                self.canvas
                    .draw(frame, &self.figure, k, &trial, self.params.cap);
            }
        }
        self.canvas.undo();
        sum
    }

    /// Every frame's scores of `limb` on the grid, frames 1.. of the clip: `n` angles a bone.
    fn clip_scores(
        &mut self,
        frames: &[RgbaImage],
        poses: &[Vec<Vec2>],
        limb: &Limb,
        n: usize,
    ) -> Vec<Vec<f32>> {
        let step = TAU / n as f32;
        let two = limb.bones.len() == 2;
        let stride = self.params.stride;
        let mut out = Vec::with_capacity(poses.len());
        out.push(Vec::new());
        for t in 1..poses.len() {
            let frame = &frames[t];
            self.clip_canvas(frame, t, &poses[t], limb);
            let mut scores = vec![0.0f32; if two { n * n } else { n }];
            let mut trial = poses[t].clone();
            for a in 0..n {
                self.turned(&mut trial, limb.bones[0], a as f32 * step);
                let first =
                    self.change(frame, &limb.own[0], &trial, stride, None).0 * stride as f32;
                if !two {
                    scores[a] = first;
                    continue;
                }
                // The first bone drawn, so the second cannot explain its pixels again.
                self.canvas.journal = Some(Vec::new());
                for &k in &limb.own[0] {
                    self.canvas
                        .draw(frame, &self.figure, k, &trial, self.params.cap);
                }
                let mut second = trial.clone();
                for b in 0..n {
                    self.turned(&mut second, limb.bones[1], b as f32 * step);
                    scores[a * n + b] = first
                        + self.change(frame, &limb.own[1], &second, stride, None).0 * stride as f32;
                }
                self.canvas.undo();
            }
            // Held lightly to the frame-by-frame track: where nothing shows, every angle
            // scores alike, and the track's prediction is the better guess than any.
            let held = Self::limb_angles(limb, &poses[t]);
            let w = self.params.anchor * self.params.cap;
            for (s, v) in scores.iter_mut().enumerate() {
                let (a, b) = if two { (s / n, s % n) } else { (s, 0) };
                *v += w * wrapped(a as f32 * step, held[0]).powi(2);
                if two {
                    *v += w * wrapped(b as f32 * step, held[1]).powi(2);
                }
            }
            out.push(scores);
        }
        out
    }

    /// The cheapest path through the grid: frame 0's angles are `start`, each turn of a bone by
    /// `d` radians between frames costs `w·d²`. The cells chosen, frames 1...
    fn cheapest_path(
        scores: &[Vec<f32>],
        n: usize,
        two: bool,
        start: &[f32],
        w: f32,
    ) -> Vec<usize> {
        let step = TAU / n as f32;
        let frames = scores.len();
        let states = if two { n * n } else { n };
        let angle = |c: usize| c as f32 * step;
        // Frame 1 from the reference's exact angles.
        let mut cost: Vec<f32> = (0..states)
            .map(|s| {
                let (a, b) = if two { (s / n, s % n) } else { (s, 0) };
                let mut c = scores[1][s] + w * wrapped(angle(a), start[0]).powi(2);
                if two {
                    c += w * wrapped(angle(b), start[1]).powi(2);
                }
                c
            })
            .collect();
        // For each later frame, where each state came from: over the second bone, then the first.
        let mut back: Vec<(Vec<u16>, Vec<u16>)> = vec![(Vec::new(), Vec::new()); frames];
        let mut row_in = vec![0.0f32; n];
        let mut row_out = vec![0.0f32; n];
        let mut row_from = vec![0u16; n];
        for t in 2..frames {
            let mut from_b = vec![0u16; states];
            let mut mid = vec![0.0f32; states];
            if two {
                for a in 0..n {
                    spread(&cost[a * n..(a + 1) * n], w, &mut row_out, &mut row_from);
                    mid[a * n..(a + 1) * n].copy_from_slice(&row_out);
                    from_b[a * n..(a + 1) * n].copy_from_slice(&row_from);
                }
            } else {
                mid.copy_from_slice(&cost);
            }
            let mut from_a = vec![0u16; states];
            let inner = if two { n } else { 1 };
            for b in 0..inner {
                for a in 0..n {
                    row_in[a] = mid[a * inner + b];
                }
                spread(&row_in, w, &mut row_out, &mut row_from);
                for a in 0..n {
                    cost[a * inner + b] = row_out[a] + scores[t][a * inner + b];
                    from_a[a * inner + b] = row_from[a];
                }
            }
            back[t] = (from_a, from_b);
        }
        let mut s = (0..states)
            .min_by(|&x, &y| cost[x].total_cmp(&cost[y]))
            .unwrap_or(0);
        let mut path = vec![0usize; frames];
        for t in (1..frames).rev() {
            path[t] = s;
            if t >= 2 {
                let (from_a, from_b) = &back[t];
                let inner = if two { n } else { 1 };
                let b = s % inner;
                let a = from_a[s] as usize;
                s = if two {
                    let b0 = from_b[a * n + b] as usize;
                    a * n + b0
                } else {
                    a
                };
            }
        }
        path
    }

    /// Each limb's path over the whole clip (frames `frames`, tracked as `track`), where it
    /// explains the clip better than the frame-by-frame track; the confidences anew.
    pub(crate) fn settle_clip(&mut self, frames: &[RgbaImage], track: &mut [TrackedFrame]) {
        let n = self.params.whole;
        if n < 8 || track.len() < 3 || frames.len() < track.len() {
            return;
        }
        let kept_depth = self.figure.depth.clone();
        let mut poses: Vec<Vec<Vec2>> = track
            .iter()
            .map(|f| f.joints.iter().map(|p| Vec2::new(p[0], p[1])).collect())
            .collect();
        let w = self.params.smooth * self.params.cap;
        let step = TAU / n as f32;
        for limb in self.clip_limbs() {
            let two = limb.bones.len() == 2;
            let scores = self.clip_scores(frames, &poses, &limb, n);
            let start = Self::limb_angles(&limb, &poses[0]);
            let path = Self::cheapest_path(&scores, n, two, &start, w);
            // Off the grid: each frame's angles sought within a cell, every sample, with the
            // turn cost to the frame before (as refined) and the one after (as on the grid).
            let cell = |s: usize| -> Vec<f32> {
                if two {
                    vec![(s / n) as f32 * step, (s % n) as f32 * step]
                } else {
                    vec![s as f32 * step]
                }
            };
            let turn = |x: &[f32], y: &[f32]| -> f32 {
                x.iter()
                    .zip(y)
                    .map(|(a, b)| wrapped(*a, *b).powi(2))
                    .sum::<f32>()
                    * w
            };
            let mut new_angles: Vec<Vec<f32>> = vec![start.clone()];
            let (mut new_total, mut old_total) = (0.0, 0.0);
            for t in 1..poses.len() {
                let frame = &frames[t];
                self.clip_canvas(frame, t, &poses[t], &limb);
                let centre = cell(path[t]);
                let next = path.get(t + 1).map(|&s| cell(s));
                let prev = new_angles[t - 1].clone();
                let held = Self::limb_angles(&limb, &poses[t]);
                let anchor = self.params.anchor / self.params.smooth.max(1e-6);
                let score = |me: &mut Self, x: &[f32]| {
                    me.limb_cost(frame, &limb, &poses[t], x, 1)
                        + turn(x, &held) * anchor
                        + turn(x, &prev)
                        + next.as_ref().map_or(0.0, |q| turn(x, q))
                };
                let mut best = (f32::INFINITY, centre.clone());
                let k = 4;
                let offsets: Vec<f32> = (-k..=k).map(|i| i as f32 * step / k as f32).collect();
                let mut trial = centre.clone();
                for &da in &offsets {
                    trial[0] = centre[0] + da;
                    for &db in if two {
                        &offsets[..]
                    } else {
                        &offsets[k as usize..=k as usize]
                    } {
                        if two {
                            trial[1] = centre[1] + db;
                        }
                        let c = score(self, &trial);
                        if c < best.0 {
                            best = (c, trial.clone());
                        }
                    }
                }
                new_total += self.limb_cost(frame, &limb, &poses[t], &best.1, 1)
                    + turn(&best.1, &prev)
                    + turn(&best.1, &held) * anchor;
                let old = Self::limb_angles(&limb, &poses[t]);
                let old_prev = Self::limb_angles(&limb, &poses[t - 1]);
                old_total +=
                    self.limb_cost(frame, &limb, &poses[t], &old, 1) + turn(&old, &old_prev);
                new_angles.push(best.1);
            }
            if new_total < old_total {
                for (t, angles) in new_angles.iter().enumerate().skip(1) {
                    for (b, &bone) in limb.bones.iter().enumerate() {
                        let mut p = poses[t].clone();
                        self.turned(&mut p, bone, angles[b]);
                        poses[t] = p;
                    }
                }
            }
        }
        for t in 1..poses.len() {
            self.at_frame(&frames[t], t);
            let confidence = self.confidence(&frames[t], &poses[t]);
            track[t] = self.output(&poses[t], confidence);
        }
        self.figure.depth = kept_depth;
    }
}
