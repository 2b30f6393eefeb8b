//! §4.1 (robust mode) A limb's look along its bone, for finding the bone's angle before its end
//! joint is sought: a joint rectangle inside a plain limb (an elbow in a plain sleeve) matches all
//! along an arc, and a limb that swings fast or turns back leaves its joint outside the search
//! disc, but the strip from the parent to the joint lines up at one angle only.
//!
//! The settings (`LimbParams`): a strip leaves out the share `from` of the bone next to the parent
//! (it turns inside the parent's body, a shoulder inside the shirt, which does not turn with it);
//! its samples are `step` pixels apart at the least, a long or wide strip read at about `samples`
//! places along and across (its outline, not its every pixel, lines it up); bones shorter than
//! `shortest` are too short to read an angle from; and `pull` towards the predicted angle, in
//! colour cost at the edge of the span searched, is a tie-breaker, since a strip off its limb
//! differs by far more.

use super::params::LimbParams;
use crate::capture::pixels::{self, parabola};
use glam::Vec2;
use image::RgbaImage;

/// The colours of the strip along a bone as first seen.
pub(crate) struct Limb {
    /// Each sample's place: its share of the way from the parent to the joint, and its offset
    /// across the bone in pixels.
    at: Vec<(f32, f32)>,
    rgb: Vec<[f32; 3]>,
    /// Samples per row along the bone (the early exit checks row by row).
    row: usize,
    set: LimbParams,
}

impl Limb {
    /// The strip from `parent` to `joint`, at least `across` pixels either side of the bone and
    /// widened (up to half the bone's length) until it is not plain and its two edges both look
    /// unlike its middle line, so that it takes in the limb's outline on both sides, which turns
    /// with the bone. A strip inside a plain limb (a spine inside a plain shirt) lines up at any
    /// angle it stays inside at; one inside a wide part that is not plain lines up by what is
    /// inside, which need not turn with the bone: the robot's head strip (±7 px inside a wide
    /// head, over a collar that the raised arms reshape) fitted best 0.1 rad off, and the head's
    /// top slid 15–30 px along its flat edge in jumping jacks. None where even at half the bone's
    /// length across no strip takes in an outline on both sides, as for a bone too short to read
    /// an angle from or a limb too plain: what such a strip lines up by need not turn with the
    /// bone either. The widest strip that was not plain was kept before, and a robot's hip, 25 px
    /// into the torso's bottom, was turned by its strip of torso, edge and leg tops as the legs
    /// spread, and shortened by a quarter (jumping jacks, mean / p95 2.2 / 10.8 px, now 1.0 / 3.4).
    pub(crate) fn cut(
        img: &RgbaImage,
        parent: Vec2,
        joint: Vec2,
        across: f32,
        set: LimbParams,
    ) -> Option<Limb> {
        let length = (joint - parent).length();
        if !(length >= set.shortest && across.is_finite() && across >= 1.0) {
            return None;
        }
        let mut across = across;
        loop {
            let limb = Self::cut_at(img, parent, joint, across, set);
            if pixels::spread(&limb.rgb, &[]) >= set.plain_spread && limb.edges_off_middle() {
                return Some(limb);
            }
            if across >= length / 2.0 {
                return None;
            }
            across = (across * 1.5).min(length / 2.0);
        }
    }

    fn cut_at(img: &RgbaImage, parent: Vec2, joint: Vec2, across: f32, set: LimbParams) -> Limb {
        let bone = joint - parent;
        let length = bone.length();
        let reach = (1.0 - set.from) * length;
        let steps_along = (reach / set.step).min(set.samples).ceil().max(1.0) as usize;
        let gap = (across / set.samples * 2.0).max(set.step);
        let steps_across = (across / gap).floor() as i32;
        let perp = bone.perp() / length;
        let mut at = Vec::new();
        for i in 0..=steps_along {
            let share = set.from + (1.0 - set.from) * i as f32 / steps_along as f32;
            for k in -steps_across..=steps_across {
                at.push((share, k as f32 * gap));
            }
        }
        let rgb = at
            .iter()
            .map(|&(share, off)| pixels::between(img, parent + bone * share + perp * off))
            .collect();
        Limb {
            at,
            rgb,
            row: (2 * steps_across + 1) as usize,
            set,
        }
    }

    /// Whether the strip's outermost samples on each side differ from its middle line (RMS over
    /// the bone, levels) by as much as a plain patch may spread: its edges are off the limb.
    fn edges_off_middle(&self) -> bool {
        let (middle, last) = (self.row / 2, self.row - 1);
        let off = |edge: usize| {
            let rows = self.rgb.chunks(self.row);
            let n = rows.len().max(1) as f32;
            let sum: f32 = rows
                .map(|r| {
                    (0..3)
                        .map(|c| (r[edge][c] - r[middle][c]).powi(2))
                        .sum::<f32>()
                        / 3.0
                })
                .sum();
            (sum / n).sqrt()
        };
        let plain = self.set.plain_spread;
        self.row > 1 && off(0) >= plain && off(last) >= plain
    }

    /// The mean squared colour difference (per channel) of the strip laid from `parent` along
    /// `bone`; infinity once it is sure to pass `limit`.
    fn distance(&self, img: &RgbaImage, parent: Vec2, bone: Vec2, limit: f32) -> f32 {
        let perp = bone.perp().normalize_or_zero();
        let cap = limit * 3.0 * self.at.len() as f32;
        let mut sum = 0.0f32;
        for (places, colours) in self.at.chunks(self.row).zip(self.rgb.chunks(self.row)) {
            for (&(share, off), t) in places.iter().zip(colours) {
                let p = pixels::between(img, parent + bone * share + perp * off);
                sum += (0..3).map(|k| (p[k] - t[k]).powi(2)).sum::<f32>();
            }
            if sum > cap {
                return f32::INFINITY;
            }
        }
        sum / (3.0 * self.at.len() as f32)
    }

    /// The bone's angle within `span` radians of `angle` that lays the strip from `parent`
    /// (at `length`) best, at the lowest `w_a`·colour difference plus a slight pull towards
    /// `angle`: sought a pixel at the joint apart, every other one first. With it, the colour
    /// difference there (`w_a`·the mean squared difference per channel).
    pub(crate) fn best_angle(
        &self,
        img: &RgbaImage,
        parent: Vec2,
        angle: f32,
        length: f32,
        span: f32,
        w_a: f32,
    ) -> (f32, f32) {
        self.best_angle_below(img, parent, angle, length, span, w_a, f32::INFINITY)
            .unwrap_or((angle, f32::INFINITY))
    }

    /// `best_angle`, where only a cost (colour and pull) below `limit` counts: None if none is.
    /// Most of the strips laid then stop after a few rows.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn best_angle_below(
        &self,
        img: &RgbaImage,
        parent: Vec2,
        angle: f32,
        length: f32,
        span: f32,
        w_a: f32,
        limit: f32,
    ) -> Option<(f32, f32)> {
        let step = 1.0 / length.max(self.set.shortest);
        let span = span.max(step);
        let cost = |a: f32, limit: f32| {
            let pull = self.set.pull * ((a - angle) / span).powi(2);
            if pull >= limit {
                return f32::INFINITY;
            }
            w_a * self.distance(
                img,
                parent,
                Vec2::from_angle(a) * length,
                (limit - pull) / w_a,
            ) + pull
        };
        let steps = (span / step).ceil() as i32;
        let mut best = (limit, angle);
        for k in (-steps..=steps).step_by(2) {
            let a = angle + k as f32 * step;
            let c = cost(a, best.0);
            if c < best.0 {
                best = (c, a);
            }
        }
        if best.0 >= limit {
            return None;
        }
        let around = best.1;
        for a in [around - step, around + step] {
            let c = cost(a, best.0);
            if c < best.0 {
                best = (c, a);
            }
        }
        let colour = w_a
            * self.distance(
                img,
                parent,
                Vec2::from_angle(best.1) * length,
                f32::INFINITY,
            );
        Some((best.1, colour))
    }
}

/// The look along a leaf bone across its end joint (a shin into its shoe, a forearm into its
/// hand), for the bone's length: the strip lines a limb up by its outline, which a plain limb has
/// all along, so it tells the bone's angle but not where along it the limb ends, and a joint
/// template inside a plain shoe matches all over it. A limb seen end on (a shin as the knee comes
/// forward in a squat) is shorter in the picture, while its end looks as before: where the limb's
/// colour gives way to the end's is where the joint is.
pub(crate) struct Tip {
    /// Each sample's place: pixels along the bone from the joint (negative before it) and across.
    at: Vec<(f32, f32)>,
    rgb: Vec<[f32; 3]>,
    set: LimbParams,
}

impl Tip {
    /// The samples along the bone from `parent` to `joint`, `tip_reach` of its length either side
    /// of the joint, on its line and `across` pixels either side of it. None for a bone too short,
    /// or where the end looks like the limb before it (nothing there tells a length).
    pub(crate) fn cut(
        img: &RgbaImage,
        parent: Vec2,
        joint: Vec2,
        across: f32,
        set: LimbParams,
    ) -> Option<Tip> {
        let bone = joint - parent;
        let length = bone.length();
        if !(length >= set.shortest && across.is_finite() && across >= 0.0) {
            return None;
        }
        let reach = set.tip_reach * length;
        let steps = (reach / set.step).ceil().max(1.0) as i32;
        let mut at = Vec::new();
        for i in -steps..=steps {
            for off in [-across, 0.0, across] {
                at.push((i as f32 * reach / steps as f32, off));
            }
        }
        let tip = Tip {
            rgb: at
                .iter()
                .map(|&(along, off)| Self::place(img, parent, bone / length, length, along, off))
                .collect(),
            at,
            set,
        };
        let side = |before: bool| -> Vec<[f32; 3]> {
            tip.at
                .iter()
                .zip(&tip.rgb)
                .filter(|((along, _), _)| (*along < 0.0) == before && *along != 0.0)
                .map(|(_, c)| *c)
                .collect()
        };
        let mean = |c: &[[f32; 3]]| {
            let n = c.len().max(1) as f32;
            [0, 1, 2].map(|k| c.iter().map(|v| v[k]).sum::<f32>() / n)
        };
        let (a, b) = (mean(&side(true)), mean(&side(false)));
        let apart = ((0..3).map(|k| (a[k] - b[k]).powi(2)).sum::<f32>() / 3.0).sqrt();
        (apart >= set.plain_spread).then_some(tip)
    }

    fn place(
        img: &RgbaImage,
        parent: Vec2,
        dir: Vec2,
        length: f32,
        along: f32,
        off: f32,
    ) -> [f32; 3] {
        pixels::between(img, parent + dir * (length + along) + dir.perp() * off)
    }

    /// The mean squared colour difference (per channel) with the bone laid from `parent` along
    /// the unit `dir` at `length`.
    fn distance(&self, img: &RgbaImage, parent: Vec2, dir: Vec2, length: f32) -> f32 {
        let sum: f32 = self
            .at
            .iter()
            .zip(&self.rgb)
            .map(|(&(along, off), t)| {
                let p = Self::place(img, parent, dir, length, along, off);
                (0..3).map(|k| (p[k] - t[k]).powi(2)).sum::<f32>()
            })
            .sum();
        sum / (3.0 * self.at.len() as f32)
    }

    /// `w_a`·the colour difference with the bone laid from `parent` along the unit `dir` at `length`.
    pub(crate) fn fit(
        &self,
        img: &RgbaImage,
        parent: Vec2,
        dir: Vec2,
        length: f32,
        w_a: f32,
    ) -> f32 {
        w_a * self.distance(img, parent, dir, length)
    }

    /// The bone's length along the unit `dir` from `parent` at which its end looks most as it
    /// did, within `tip_shortest`–`tip_longest` of `length`, sought a pixel at a time with a
    /// slight pull towards `length` (the strip's `pull` at the ends of the range), refined to
    /// a fraction of a pixel. With it, the colour difference there and at `length` itself
    /// (`w_a`·the mean squared difference per channel): how much better the new length fits.
    pub(crate) fn best_length(
        &self,
        img: &RgbaImage,
        parent: Vec2,
        dir: Vec2,
        length: f32,
        w_a: f32,
    ) -> (f32, f32, f32) {
        let set = self.set;
        if !length.is_finite() || length < set.shortest {
            return (length, f32::INFINITY, f32::INFINITY);
        }
        let (lo, hi) = (set.tip_shortest * length, set.tip_longest * length);
        let span = (hi - length).max(length - lo);
        let cost = |l: f32| {
            w_a * self.distance(img, parent, dir, l) + set.pull * ((l - length) / span).powi(2)
        };
        let steps = (hi - lo).ceil() as i32;
        let mut costs = Vec::with_capacity(steps as usize + 1);
        for k in 0..=steps {
            costs.push(cost(lo + k as f32));
        }
        let Some((k, &least)) = costs.iter().enumerate().min_by(|a, b| a.1.total_cmp(b.1)) else {
            return (length, f32::INFINITY, f32::INFINITY);
        };
        let near = |i: usize| costs.get(i).copied();
        let sub = parabola(k.checked_sub(1).and_then(near), least, near(k + 1));
        let best = lo + k as f32 + sub;
        (
            best,
            w_a * self.distance(img, parent, dir, best),
            w_a * self.distance(img, parent, dir, length),
        )
    }
}

/// A leaf bone laid by its strip and its end together: its angle and length, and the two fits
/// there (`w_a`·the mean squared colour difference per channel).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Laid {
    pub angle: f32,
    pub length: f32,
    pub strip: f32,
    pub end: f32,
}

/// The angle and length of a leaf bone from `parent` at which its strip and its end fit best
/// together (their fits added), over the lengths within `tip_shortest`–`tip_longest` of
/// `length` (as laid so far) and inside `range`, `lay_step` apart, each at the strip's best
/// angle within `span` of `angle`. None unless some fits below `limit`. Sought one after the
/// other, a strip laid at a length that reaches past the limb's end (a shin seen shortened in a
/// squat, laid into its shoe) lines up at the wrong angle, and the end read along that line then
/// gives the wrong length, each error feeding the other: the sample's deepest squat put the shin
/// 20° out and 10 px long, where the two fits together are least within a step (3°, 3 px) of it
/// on a grid printed there.
#[allow(clippy::too_many_arguments)]
pub(crate) fn lay_leaf(
    limb: &Limb,
    tip: &Tip,
    img: &RgbaImage,
    parent: Vec2,
    (angle, length, span): (f32, f32, f32),
    range: (f32, f32),
    w_a: f32,
    limit: f32,
) -> Option<Laid> {
    let set = tip.set;
    let lo = (set.tip_shortest * length).max(range.0);
    let hi = (set.tip_longest * length).min(range.1);
    let mut best: Option<Laid> = None;
    let mut below = limit;
    let mut l = lo;
    while l <= hi {
        // The end's fit is never negative, so a strip that alone fits worse than the best pair
        // so far is given up after a few rows.
        if let Some((a, strip)) = limb.best_angle_below(img, parent, angle, l, span, w_a, below) {
            let end = tip.fit(img, parent, Vec2::from_angle(a), l, w_a);
            if strip + end < below {
                below = strip + end;
                best = Some(Laid {
                    angle: a,
                    length: l,
                    strip,
                    end,
                });
            }
        }
        l += set.lay_step;
    }
    best
}

#[cfg(test)]
#[path = "limb_tests.rs"]
mod tests;
