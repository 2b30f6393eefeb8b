//! §4.1 Where the figure fits: the whole figure moved within r of its prediction, then each
//! bone turned and stretched about its parent joint (formula 6's pull towards the prediction),
//! scored by what its layers change in the canvas.

use super::model::Placed;
use super::{predict::unwrap, FigureTracker};
use glam::Vec2;
use image::RgbaImage;

impl FigureTracker {
    /// Moves the whole figure, laid as `predicted`, to where `layers` fit best within `r` of
    /// there (sought every `coarse` pixels, then every pixel about the best).
    pub(super) fn place_whole(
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
        self.canvas.clear(frame, region, &self.ground);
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
        // A limb that hardly showed in the last frame may be anywhere it can turn: sought
        // all round, so it is found again where it shows.
        let hidden = self.all_round
            || self.figure.layer_of[j].is_some_and(|k| {
                self.seen[k] < self.params.wide && self.figure.layers[k].chain != self.figure.body
            });
        if hidden {
            let pi = std::f32::consts::PI;
            return (now - pi, now + pi);
        }
        let pred = unwrap((predicted[j] - predicted[p]).to_angle(), now);
        let was = unwrap((last[j] - last[p]).to_angle(), now);
        (now.min(pred).min(was) - span, now.max(pred).max(was) + span)
    }

    /// The layers the bone ending at `j` is judged by, `next` the bone beyond sought with it
    /// and `moving` every layer the turn carries.
    fn scored_layers(&self, j: usize, next: Option<usize>, moving: &[usize]) -> Vec<usize> {
        let own = self.figure.layer_of[j].map_or(0, |k| self.figure.layers[k].samples.len());
        // A bone that shows is judged by itself (and the next bone, sought with it): the bones
        // further on, carried along at their old angles, would outweigh it. One that shows
        // nothing (a hip inside the body) by everything beyond it.
        // Past a joint whose bones show nothing (the pelvis's hips), the bones beyond them
        // (the thighs) are what place it: they count too.
        let shows = |c: usize| {
            self.figure.layer_of[c].filter(|&k| !self.figure.layers[k].samples.is_empty())
        };
        let beyond = self.figure.children[j]
            .iter()
            .filter(|&&c| shows(c).is_none())
            .flat_map(|&c| self.figure.children[c].iter().filter_map(|&d| shows(d)));
        if own >= self.params.shows {
            self.figure.layer_of[j]
                .into_iter()
                .chain(next.and_then(|c| self.figure.layer_of[c]))
                .chain(beyond)
                .collect()
        } else {
            moving.to_vec()
        }
    }

    /// Turns and stretches the bone from `p` to `j` about `p`, the joints beyond it carried
    /// along, to where the figure fits best. In the first sweep a bone with one bone beyond it
    /// (a thigh and its shin) is first sought together with it, every pair of angles on a
    /// coarse grid: sought one after the other, the thigh would be laid with the shin still
    /// at its old angle.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn turn_bone(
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
        let scored = self.scored_layers(j, next, &moving);
        // The priors weigh as much as the evidence they hold against: a chain that counts for
        // little (unseen in the reference) is held as lightly as its samples pull.
        let weight: f32 = self.figure.layer_of[j].map_or(0.0, |k| {
            self.figure.layers[k]
                .samples
                .iter()
                .map(|s| s.weight.max(0.0))
                .sum()
        });
        let n = weight.max(30.0 * self.params.unseen);
        let cap = self.params.cap;
        let r = self.params.radius;
        // A limb sought again all round (`recover`) was lost where it was predicted: held
        // there by the full pull, its own pixels in the open could never outweigh it.
        let lost = if self.all_round {
            self.params.recover_pull
        } else {
            1.0
        };
        let pull = self.params.pull * cap * n / (r * r) * lost;
        let stretch = self.params.stretch * cap * n / 0.01;
        let far = (self.params.far * r).powi(2);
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
        // The scored layers the next bone's turn moves, and those only this bone's angle and
        // length move: the pair search reads the latter once per angle.
        let (turned, held): (Vec<usize>, Vec<usize>) = scored
            .iter()
            .partition(|k| next.is_some_and(|c| self.subtree_layers[c].contains(k)));
        // What the layers this bone moves cost, laid by `trial`, with its pull and stretch; then
        // what the next bone's layers cost with its pull. Coarse looks read every `stride`th
        // sample, the fine one every sample.
        let held_score = |len: f32, trial: &[Vec2], stride: usize| {
            let (sum, _) = self.change(frame, &held, trial, stride, None);
            let off = (len - rest) / rest;
            sum * stride as f32
                + pull * trial[j].distance_squared(target).min(far)
                + stretch * off * off
        };
        let turned_score = |trial: &[Vec2], stride: usize| match next {
            Some(c) => {
                let (sum, _) = self.change(frame, &turned, trial, stride, None);
                let aim = trial[j] + (predicted[c] - predicted[j]);
                sum * stride as f32 + pull * trial[c].distance_squared(aim).min(far)
            }
            None => 0.0,
        };
        let step = (2.0 / len_now).clamp(0.02, 0.1);
        let mut best = (f32::INFINITY, angle_now, len_now);
        if let (Some(c), Some((nlo, nhi))) = (next, next_range) {
            let coarse = step.max(0.08);
            let next_len = pose[c].distance(pose[j]).max(1.0);
            let next_step = (2.0 / next_len).clamp(0.02, 0.1).max(0.08);
            // Sought every `coarse` steps reading every `coarse`th sample, then every step
            // within `coarse` steps of the best.
            let coarse_by = self.params.pair_coarse.max(1);
            let stride = self.params.stride;
            // `best`: the best score, angle and turn.
            let mut grid =
                |alo: f32, ahi: f32, tlo: f32, thi: f32, by: usize, best: &mut (f32, f32, f32)| {
                    let mut angle = alo;
                    while angle <= ahi {
                        lay(angle, len_now, None, &mut trial);
                        let base = held_score(len_now, &trial, stride * by);
                        let mut turn = tlo;
                        while turn <= thi {
                            lay(angle, len_now, Some(turn), &mut trial);
                            let s = base + turned_score(&trial, stride * by);
                            if s < best.0 {
                                *best = (s, angle, turn);
                            }
                            turn += next_step * by as f32;
                        }
                        angle += coarse * by as f32;
                    }
                };
            let mut found = (f32::INFINITY, angle_now, 0.0);
            grid(lo, hi, nlo, nhi, coarse_by, &mut found);
            if coarse_by > 1 && found.0.is_finite() {
                let (a, t, k) = (found.1, found.2, coarse_by as f32);
                found.0 = f32::INFINITY;
                grid(
                    a - coarse * k,
                    a + coarse * k,
                    t - next_step * k,
                    t + next_step * k,
                    1,
                    &mut found,
                );
            }
            let turn_best = found.0.is_finite().then_some(found.2);
            best = (found.0, found.1, len_now);
            // Lay both there, and go on from there with this bone alone.
            lay(best.1, best.2, turn_best, &mut trial);
            pose.clone_from(&trial);
            return self.turn_bone(frame, pose, predicted, last, p, j, false);
        }
        let mut angle = lo;
        while angle <= hi {
            lay(angle, len_now, None, &mut trial);
            let s = held_score(len_now, &trial, self.params.stride);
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
                lay(angle, len, None, &mut trial);
                let s = held_score(len, &trial, 1);
                if s < best.0 {
                    best = (s, angle, len);
                }
            }
        }
        lay(best.1, best.2, None, &mut trial);
        pose.clone_from(&trial);
    }
}
