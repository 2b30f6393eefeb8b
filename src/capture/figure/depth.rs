//! §4.1 Self-occlusion (the paper's Fig. 7): which limb chain is in front where two overlap,
//! tried again each frame, and each joint's confidence, lowered where two alike limbs overlap.

use super::model::{Placed, Sample};
use super::{canvas, FigureTracker};
use glam::Vec2;
use image::RgbaImage;

impl FigureTracker {
    /// The total cost over `region` with every layer drawn.
    pub(super) fn total(
        &mut self,
        frame: &RgbaImage,
        pose: &[Vec2],
        region: (i32, i32, i32, i32),
    ) -> f32 {
        self.draw_others(frame, pose, &[], region);
        self.canvas.cost.iter().sum()
    }

    /// Tries each pair of overlapping chains the other way round in depth, and keeps the order
    /// that explains the frame better by more than `reorder`.
    pub(super) fn reorder(&mut self, frame: &RgbaImage, pose: &[Vec2]) {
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

    /// Each sample of layer `k` that counts, laid by `pose`, with its pixel's index into a
    /// frame `fw` wide where it shows in front of the canvas as drawn.
    pub(super) fn showing<'a>(
        &'a self,
        k: usize,
        pose: &[Vec2],
        fw: usize,
    ) -> impl Iterator<Item = (&'a Sample, Option<usize>)> + 'a {
        let l = &self.figure.layers[k];
        let placed = Placed::of(l, pose);
        let depth = self.figure.depth_of(k);
        let c = &self.canvas;
        l.samples.iter().filter(|s| s.weight > 0.0).map(move |s| {
            let q = placed.at(s);
            let front = c
                .index(q.x as i32, q.y as i32)
                .is_some_and(|at| c.depth[at] <= depth && q.x >= 0.0 && q.y >= 0.0);
            (s, front.then(|| (q.y as usize * fw + q.x as usize) * 4))
        })
    }

    pub(super) fn chain_layers(&self, c: usize) -> Vec<usize> {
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
    pub(super) fn confidence(&mut self, frame: &RgbaImage, pose: &[Vec2]) -> Vec<f32> {
        let n = pose.len();
        let all: Vec<usize> = (0..self.figure.layers.len()).collect();
        let region = self.region(&all, pose, 1.0);
        self.draw_others(frame, pose, &[], region);
        let raw = frame.as_raw();
        let fw = frame.width() as usize;
        let cap = self.params.cap;
        let mut layer_conf = vec![None; self.figure.layers.len()];
        for (k, conf) in layer_conf.iter_mut().enumerate() {
            let (mut total, mut shown, mut fit) = (0.0, 0.0, 0.0);
            for (s, at) in self.showing(k, pose, fw) {
                total += s.weight;
                if let Some(fi) = at {
                    shown += s.weight;
                    fit += s.weight * (1.0 - canvas::cost(raw, fi, &s.colour, cap) / cap);
                }
            }
            if total > 0.0 {
                let seen = shown / total;
                self.seen[k] = seen;
                let matched = if shown > 0.0 { fit / shown } else { 0.0 };
                *conf = Some((0.3 + 0.7 * seen) * matched);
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
