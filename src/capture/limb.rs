//! §4.1 (robust mode) A limb's look along its bone, for finding the bone's angle before its end
//! joint is sought: a joint rectangle inside a plain limb (an elbow in a plain sleeve) matches all
//! along an arc, and a limb that swings fast or turns back leaves its joint outside the search
//! disc, but the strip from the parent to the joint lines up at one angle only.

use super::pixels;
use super::tracker::PLAIN_SPREAD;
use glam::Vec2;
use image::RgbaImage;

/// The share of the bone next to the parent left out: it turns inside the parent's body (a
/// shoulder inside the shirt), which does not turn with it.
const FROM: f32 = 0.25;
/// Pixels between the strip's samples, along and across, at the least; a long or wide strip is
/// read at about `SAMPLES` places along and across (its outline, not its every pixel, lines it up).
const STEP: f32 = 2.0;
const SAMPLES: f32 = 12.0;
/// Bones shorter than this (pixels) are too short for their angle to be read from the strip.
const SHORTEST: f32 = 8.0;
/// The pull towards the predicted angle, in colour cost at the edge of the searched span: a
/// tie-breaker, since a strip off its limb differs by far more.
const PULL: f32 = 0.01;

/// The colours of the strip along a bone as first seen.
pub(crate) struct Limb {
    /// Each sample's place: its share of the way from the parent to the joint, and its offset
    /// across the bone in pixels.
    at: Vec<(f32, f32)>,
    rgb: Vec<[f32; 3]>,
    /// Samples per row along the bone (the early exit checks row by row).
    row: usize,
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
    pub(crate) fn cut(img: &RgbaImage, parent: Vec2, joint: Vec2, across: f32) -> Option<Limb> {
        let length = (joint - parent).length();
        if !(length >= SHORTEST && across.is_finite() && across >= 1.0) {
            return None;
        }
        let mut across = across;
        loop {
            let limb = Self::cut_at(img, parent, joint, across);
            if pixels::spread(&limb.rgb, &[]) >= PLAIN_SPREAD && limb.edges_off_middle() {
                return Some(limb);
            }
            if across >= length / 2.0 {
                return None;
            }
            across = (across * 1.5).min(length / 2.0);
        }
    }

    fn cut_at(img: &RgbaImage, parent: Vec2, joint: Vec2, across: f32) -> Limb {
        let bone = joint - parent;
        let length = bone.length();
        let reach = (1.0 - FROM) * length;
        let steps_along = (reach / STEP).min(SAMPLES).ceil().max(1.0) as usize;
        let gap = (across / SAMPLES * 2.0).max(STEP);
        let steps_across = (across / gap).floor() as i32;
        let perp = bone.perp() / length;
        let mut at = Vec::new();
        for i in 0..=steps_along {
            let share = FROM + (1.0 - FROM) * i as f32 / steps_along as f32;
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
        self.row > 1 && off(0) >= PLAIN_SPREAD && off(last) >= PLAIN_SPREAD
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
        let step = 1.0 / length.max(SHORTEST);
        let span = span.max(step);
        let cost = |a: f32, limit: f32| {
            let pull = PULL * ((a - angle) / span).powi(2);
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

/// How far before and past a leaf joint its end's look is read, as a share of the bone.
const TIP_REACH: f32 = 0.3;
/// The least and most a leaf bone's length may change in one frame by its end's look, as shares of
/// its predicted length.
const TIP_SHORTEST: f32 = 0.75;
const TIP_LONGEST: f32 = 1.25;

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
}

impl Tip {
    /// The samples along the bone from `parent` to `joint`, `TIP_REACH` of its length either side
    /// of the joint, on its line and `across` pixels either side of it. None for a bone too short,
    /// or where the end looks like the limb before it (nothing there tells a length).
    pub(crate) fn cut(img: &RgbaImage, parent: Vec2, joint: Vec2, across: f32) -> Option<Tip> {
        let bone = joint - parent;
        let length = bone.length();
        if !(length >= SHORTEST && across.is_finite() && across >= 0.0) {
            return None;
        }
        let reach = TIP_REACH * length;
        let steps = (reach / STEP).ceil().max(1.0) as i32;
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
        (apart >= PLAIN_SPREAD).then_some(tip)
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
    /// did, within `TIP_SHORTEST`–`TIP_LONGEST` of `length`, sought a pixel at a time with a
    /// slight pull towards `length` (the strip's `PULL` at the ends of the range), refined to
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
        if !length.is_finite() || length < SHORTEST {
            return (length, f32::INFINITY, f32::INFINITY);
        }
        let (lo, hi) = (TIP_SHORTEST * length, TIP_LONGEST * length);
        let span = (hi - length).max(length - lo);
        let cost = |l: f32| {
            w_a * self.distance(img, parent, dir, l) + PULL * ((l - length) / span).powi(2)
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
        let sub = super::tracker::parabola(k.checked_sub(1).and_then(near), least, near(k + 1));
        let best = lo + k as f32 + sub;
        (
            best,
            w_a * self.distance(img, parent, dir, best),
            w_a * self.distance(img, parent, dir, length),
        )
    }
}

/// Pixels between the lengths a leaf bone is laid at when its angle and length are sought
/// together.
const LAY_STEP: f32 = 3.0;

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
/// together (their fits added), over the lengths within `TIP_SHORTEST`–`TIP_LONGEST` of
/// `length` (as laid so far) and inside `range`, `LAY_STEP` apart, each at the strip's best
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
    let lo = (TIP_SHORTEST * length).max(range.0);
    let hi = (TIP_LONGEST * length).min(range.1);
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
        l += LAY_STEP;
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A part `half` px either side of the line from `start` along `dir` for `length` px,
    /// coloured by `fill` at each distance along it, on white.
    fn part(
        start: Vec2,
        dir: Vec2,
        (length, half): (f32, f32),
        fill: impl Fn(f32) -> [u8; 3],
    ) -> RgbaImage {
        RgbaImage::from_fn(140, 140, |x, y| {
            let d = Vec2::new(x as f32, y as f32) - start;
            let (along, across) = (d.dot(dir), d.perp_dot(dir).abs());
            if (0.0..=length).contains(&along) && across <= half {
                let [r, g, b] = fill(along);
                image::Rgba([r, g, b, 255])
            } else {
                image::Rgba([255, 255, 255, 255])
            }
        })
    }

    /// A grey bar 12 px wide from (50, 60) at `angle`, 60 px long, on white.
    fn bar(angle: f32) -> RgbaImage {
        part(
            Vec2::new(50.0, 60.0),
            Vec2::from_angle(angle),
            (60.0, 6.0),
            |_| [90, 90, 90],
        )
    }

    #[test]
    fn finds_the_angle_of_a_plain_bar_that_turned_back() {
        let parent = Vec2::new(50.0, 60.0);
        let limb = Limb::cut(
            &bar(0.2),
            parent,
            parent + Vec2::from_angle(0.2) * 55.0,
            10.0,
        )
        .expect("a long bone");
        // The bar turned back by 0.35 rad while the prediction went on by 0.2: the truth is
        // 0.55 rad (30 px at the joint) from the predicted angle, inside the span.
        let (found, _) = limb.best_angle(&bar(-0.15), parent, 0.4, 55.0, 0.7, 1.0 / 65025.0);
        assert!((found + 0.15).abs() < 0.03, "found {found}");
    }

    /// A grey box 40 px wide and 80 px tall standing on (70, 120) and turned by `angle` from
    /// upright, with a dark band across it (a visor), on white.
    fn head(angle: f32) -> RgbaImage {
        let up = Vec2::from_angle(-std::f32::consts::FRAC_PI_2 + angle);
        part(Vec2::new(70.0, 120.0), up, (80.0, 20.0), |along| {
            if (50.0..=60.0).contains(&along) {
                [30, 30, 60]
            } else {
                [150, 150, 150]
            }
        })
    }

    #[test]
    fn a_strip_inside_a_wide_part_widens_past_its_outline_and_finds_its_turn() {
        let parent = Vec2::new(70.0, 120.0);
        let top = parent + Vec2::new(0.0, -78.0);
        // Cut ±7 px wide, the strip is not plain (it crosses the band) but lies inside the box.
        assert!(!Limb::cut_at(&head(0.0), parent, top, 7.0).edges_off_middle());
        let limb = Limb::cut(&head(0.0), parent, top, 7.0).expect("a long bone");
        assert!(limb.edges_off_middle());
        let widest = limb.at.iter().map(|a| a.1.abs()).fold(0.0, f32::max);
        assert!(widest > 20.0, "{widest}");
        // Turned by 0.12 rad (9 px at the top), from a prediction of no turn.
        let upright = -std::f32::consts::FRAC_PI_2;
        let (found, _) = limb.best_angle(&head(0.12), parent, upright, 78.0, 0.4, 1.0 / 65025.0);
        assert!(
            (found - upright - 0.12).abs() < 0.03,
            "found {}",
            found - upright
        );
    }

    #[test]
    fn refuses_bones_too_short_or_strips_too_thin() {
        let img = bar(0.0);
        let p = Vec2::new(50.0, 60.0);
        assert!(Limb::cut(&img, p, p + Vec2::new(4.0, 0.0), 10.0).is_none());
        assert!(Limb::cut(&img, p, p + Vec2::new(40.0, 0.0), f32::NAN).is_none());
        assert!(Limb::cut(&img, p, p + Vec2::new(40.0, 0.0), 0.0).is_none());
    }

    #[test]
    fn a_short_bone_inside_a_part_whose_strip_meets_one_outline_gets_no_strip() {
        // A hip 30 px into a wide orange torso, near its bottom edge with a purple leg below: the
        // strip, widened to half the bone's length, takes in the edge and the leg on one side
        // only, so what it lines up by is the leg's, not the bone's.
        let img = RgbaImage::from_fn(200, 200, |_, y| match y {
            0..=111 => image::Rgba([230, 130, 40, 255]),
            112..=114 => image::Rgba([30, 30, 40, 255]),
            _ => image::Rgba([120, 70, 160, 255]),
        });
        let (pelvis, hip) = (Vec2::new(100.0, 98.0), Vec2::new(72.0, 106.0));
        assert!(Limb::cut(&img, pelvis, hip, 6.0).is_none());
        // The same bone along a limb with its outline on both sides does get one.
        let limb = RgbaImage::from_fn(200, 200, |_, y| match y {
            95..=109 => image::Rgba([230, 130, 40, 255]),
            92..=94 | 110..=112 => image::Rgba([30, 30, 40, 255]),
            _ => image::Rgba([255, 255, 255, 255]),
        });
        let (a, b) = (Vec2::new(100.0, 102.0), Vec2::new(70.0, 102.0));
        assert!(Limb::cut(&limb, a, b, 6.0).is_some());
    }

    /// A blue shin 12 px wide from (20, 60) along x, `shin` px long, into a brown shoe 30 px
    /// long, on white.
    fn leg(shin: f32) -> RgbaImage {
        part(
            Vec2::new(20.0, 60.0),
            Vec2::X,
            (shin + 30.0, 6.0),
            |along| {
                if along < shin {
                    [60, 70, 120]
                } else {
                    [120, 70, 40]
                }
            },
        )
    }

    #[test]
    fn a_limb_end_finds_the_bone_shortened_where_its_colour_gives_way() {
        let parent = Vec2::new(20.0, 60.0);
        let tip = Tip::cut(&leg(70.0), parent, parent + Vec2::new(70.0, 0.0), 3.0)
            .expect("the shin gives way to the shoe");
        // Seen end on, the shin is 58 px long; predicted at 66, the end is found where it is.
        let (length, fit, there) =
            tip.best_length(&leg(58.0), parent, Vec2::X, 66.0, 1.0 / 65025.0);
        assert!((length - 58.0).abs() < 1.0, "length {length}");
        assert!(fit < 0.2 * there, "{fit} vs {there}");
        // A plain bar has no end to read a length from.
        let start = Vec2::new(50.0, 60.0);
        assert!(Tip::cut(&bar(0.0), start, start + Vec2::new(40.0, 0.0), 3.0).is_none());
    }

    /// An outlined blue shin from the knee at (60, 20) at `angle`, `shin` px long, into a brown
    /// shoe that reaches out 24 px to the left of its end, on cream.
    fn shin_into_shoe(angle: f32, shin: f32) -> RgbaImage {
        let knee = Vec2::new(60.0, 20.0);
        let dir = Vec2::from_angle(angle);
        let ankle = knee + dir * shin;
        RgbaImage::from_fn(140, 140, |x, y| {
            let p = Vec2::new(x as f32, y as f32);
            let d = p - knee;
            let (along, across) = (d.dot(dir), d.perp_dot(dir).abs());
            let in_shoe = (p.y - ankle.y - 6.0).abs() <= 9.0
                && (ankle.x - 24.0..=ankle.x + 9.0).contains(&p.x);
            let c = if in_shoe {
                [120, 70, 40]
            } else if (0.0..=shin).contains(&along) && across <= 6.0 {
                [60, 70, 140]
            } else if (0.0..=shin).contains(&along) && across <= 8.0 {
                [20, 20, 20]
            } else {
                [240, 232, 216]
            };
            image::Rgba([c[0], c[1], c[2], 255])
        })
    }

    #[test]
    fn a_shin_seen_shortened_is_laid_by_its_strip_and_end_together() {
        use std::f32::consts::FRAC_PI_2;
        let knee = Vec2::new(60.0, 20.0);
        let w_a = 1.0 / 65025.0;
        let rest = shin_into_shoe(FRAC_PI_2 + 0.15, 70.0);
        let ankle = knee + Vec2::from_angle(FRAC_PI_2 + 0.15) * 70.0;
        let limb = Limb::cut(&rest, knee, ankle, 6.0).expect("an outlined shin");
        let tip = Tip::cut(&rest, knee, ankle, 3.0).expect("the shin gives way to the shoe");
        // Seen end on the shin is 50 px long and has turned back to upright; predicted as it was.
        let now = shin_into_shoe(FRAC_PI_2, 50.0);
        let predicted = (FRAC_PI_2 + 0.15, 64.0, 0.4);
        let laid = lay_leaf(&limb, &tip, &now, knee, predicted, (35.0, 90.0), w_a, 1.0)
            .expect("some pair fits");
        assert!(
            (laid.angle - FRAC_PI_2).abs() < 0.04,
            "angle {}",
            laid.angle
        );
        assert!((laid.length - 50.0).abs() <= 2.0, "length {}", laid.length);
        // Nothing fits below a limit of no cost at all.
        assert!(lay_leaf(&limb, &tip, &now, knee, predicted, (35.0, 90.0), w_a, 0.0).is_none());
    }
}
