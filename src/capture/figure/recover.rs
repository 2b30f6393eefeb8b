//! §4.1 A limb found again where the figure shows and no layer explains it: a far arm that swung
//! out from behind the body faster than its search reached is left behind the body, where it
//! costs nothing, while its pixels out in the open go unexplained. Where the backdrop is known,
//! such pixels within a limb's reach have the limb sought again all round its joint, and the
//! figure is kept that way where it then explains the frame better as a whole.

use super::canvas::Backdrop;
use super::FigureTracker;
use glam::Vec2;
use image::RgbaImage;

/// A limb chain as the second look sees it.
struct LimbChain {
    /// The joint it hangs from, and its bones (parent, joint) from there out.
    root: usize,
    bones: Vec<(usize, usize)>,
    /// How far its end reaches, and the least unexplained area within reach worth a search.
    reach: f32,
    area: f32,
}

impl FigureTracker {
    /// `pose` with each limb chain (one at a time) sought again all round where pixels of the
    /// figure no layer explains lie within its reach; the pose that explains the frame best.
    pub(super) fn recover(
        &mut self,
        frame: &RgbaImage,
        pose: Vec<Vec2>,
        last: &[Vec2],
    ) -> Vec<Vec2> {
        // Where the backdrop is not known, a pixel no layer covers costs a set share: nothing
        // tells the figure's from the backdrop's.
        if matches!(self.backdrop, Backdrop::Unknown(_)) || self.params.recover <= 0.0 {
            return pose;
        }
        let limbs: Vec<LimbChain> = (0..self.figure.depth.len())
            .filter(|&c| c != self.figure.body)
            .filter_map(|c| {
                let bones: Vec<(usize, usize)> = self
                    .chain_layers(c)
                    .into_iter()
                    .filter(|&k| !self.figure.layers[k].patch)
                    .map(|k| (self.figure.layers[k].from, self.figure.layers[k].to))
                    .collect();
                let &(root, _) = bones.first()?;
                let reach: f32 = bones.iter().map(|&(_, j)| self.figure.rest[j]).sum();
                // The least area that is worth a search: a share of the chain's last bone's.
                let end = self.figure.layer_of[bones.last()?.1]?;
                let l = &self.figure.layers[end];
                let area = l.samples.len() as f32 * l.step * l.step * self.params.recover_area;
                Some(LimbChain {
                    root,
                    bones,
                    reach: reach * 1.2,
                    area,
                })
            })
            .collect();
        let Some(longest) = limbs.iter().map(|l| l.reach).reduce(f32::max) else {
            return pose;
        };
        let all: Vec<usize> = (0..self.figure.layers.len()).collect();
        let region = self.region(&all, &pose, longest);
        let base = self.total(frame, &pose, region);
        let above = self.params.recover * self.params.cap;
        let lost = self.unexplained(above);
        let fw = frame.width() as usize;
        // A limb that shows in the open is where its pixels are; one left behind another
        // part, where it costs nothing, may have been left there.
        let hidden: Vec<bool> = limbs
            .iter()
            .map(|limb| {
                let (mut total, mut shown) = (0.0, 0.0);
                for &(_, j) in &limb.bones {
                    let Some(k) = self.figure.layer_of[j] else {
                        continue;
                    };
                    for (s, at) in self.showing(k, &pose, fw) {
                        total += s.weight;
                        shown += if at.is_some() { s.weight } else { 0.0 };
                    }
                }
                shown < self.params.wide * 2.0 * total
            })
            .collect();
        let mut best = (base, pose.clone());
        for (
            LimbChain {
                root,
                bones,
                reach,
                area,
            },
            hidden,
        ) in limbs.into_iter().zip(hidden)
        {
            let near = lost
                .iter()
                .filter(|q| q.distance(pose[root]) <= reach)
                .count();
            if !hidden || (near as f32) < area {
                continue;
            }
            let mut trial = pose.clone();
            self.all_round = true;
            for &(p, j) in &bones {
                if self.figure.fixed[j].is_none() {
                    let around = trial.clone();
                    self.turn_bone(frame, &mut trial, &around, last, p, j, true);
                }
            }
            self.all_round = false;
            // Kept only where it explains a good share of what was unexplained near it.
            let cost = self.total(frame, &trial, region) + 0.5 * near as f32 * above;
            if cost < best.0 {
                best = (cost, trial);
            }
        }
        best.1
    }

    /// The pixels of the canvas as drawn that no layer covers and that cost more than `above`
    /// against the backdrop, and whose neighbours two pixels away do too (not the edge of a
    /// layer a little narrower than its limb).
    fn unexplained(&self, above: f32) -> Vec<Vec2> {
        let c = &self.canvas;
        let open = |x: i32, y: i32| {
            c.index(x, y)
                .is_some_and(|at| c.depth[at] == f32::NEG_INFINITY && c.cost[at] > above)
        };
        let mut out = Vec::new();
        for y in c.y0..c.y0 + c.h {
            for x in c.x0..c.x0 + c.w {
                if open(x, y)
                    && open(x - 2, y)
                    && open(x + 2, y)
                    && open(x, y - 2)
                    && open(x, y + 2)
                {
                    out.push(Vec2::new(x as f32 + 0.5, y as f32 + 0.5));
                }
            }
        }
        out
    }
}
