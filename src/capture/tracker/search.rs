//! §4.1 Formula 5's search: each joint's place, the lowest `w_a·D_c + w_b·D_g` within r of its
//! prediction; in robust mode only on the figure and near its bone's length, looked for again
//! farther out where the match is poor, and corrected against the reference template alone.

use super::bone::Laid;
use super::joints::JointTracker;
use super::template::Template;
use super::{Mode, MAX_RADIUS};
use crate::capture::pixels::parabola;
use glam::Vec2;
use image::RgbaImage;

/// The pixels within `r` of `centre`, row by row.
fn disc(centre: (i32, i32), r: i32) -> impl Iterator<Item = (i32, i32)> {
    (-r..=r).flat_map(move |dy| {
        (-r..=r)
            .filter(move |dx| dx * dx + dy * dy <= r * r)
            .map(move |dx| (centre.0 + dx, centre.1 + dy))
    })
}

/// The wider second look of the robust mode: of the places within `wide` of `predicted` whose
/// colour cost (`colour_at`, which may stop counting past the bound it is given) is under
/// `limit`, the one with the least colour cost plus a pull towards the prediction worth the
/// hidden cost at the edge of the disc; so the nearest place that looks like the joint wins over
/// one that looks a little better far off. `near` is the first look's match (colour cost and
/// place), ranked the same way: a place farther out is taken only where it beats that match by
/// more than its pull (a robot's neck, whose surroundings changed as the arms rose, matched
/// 1.5 times worse than usual where it was, and was taken for the like grey of the head's
/// bottom 27 px up). Returns the colour cost and place found, or None to keep the first look's.
pub(super) fn nearest_likeness(
    hidden_cost: f32,
    predicted: Vec2,
    wide: i32,
    limit: f32,
    near: Option<(f32, (i32, i32))>,
    colour_at: impl Fn((i32, i32), f32) -> f32,
) -> Option<(f32, (i32, i32))> {
    let pull = hidden_cost / (wide * wide).max(1) as f32;
    let far_of =
        |c: (i32, i32)| pull * Vec2::new(c.0 as f32, c.1 as f32).distance_squared(predicted);
    let mut seen = (
        near.map_or(f32::INFINITY, |(colour, c)| colour + far_of(c)),
        None,
    );
    for c in disc(round(predicted), wide) {
        let far = far_of(c);
        if far < seen.0 {
            let colour = colour_at(c, limit.min(seen.0 - far));
            if colour < limit && colour + far < seen.0 {
                seen = (colour + far, Some((colour, c)));
            }
        }
    }
    seen.1
}

pub(super) fn round(p: Vec2) -> (i32, i32) {
    (p.x.round() as i32, p.y.round() as i32)
}

impl JointTracker {
    /// The search radius and `w_b` for joint `j`: a joint hidden for a while is sought farther
    /// out and with less trust in the prediction, so it is found again when it comes out from
    /// behind the other limb.
    pub(super) fn reach(&self, j: usize) -> (i32, f32) {
        let radius = self.params.radius;
        let gone = self.joints[j].hidden.min(4);
        if gone > 0 {
            let r = (radius as f32 * (1.0 + 0.5 * gone as f32)).min(MAX_RADIUS as f32) as i32;
            (r, 1.0 / ((r * r) as f32 * (1.0 + gone as f32)))
        } else {
            (radius as i32, self.w_b)
        }
    }

    /// The template joint `j` is matched with, its bone laid to `at`: the paper's last match,
    /// or (robust mode) the reference and the last frame it was seen in, both turned to the
    /// bone's angle and mixed (the reference alone for a limb just found again).
    fn template_for(&self, j: usize, now: &[Vec2], at: Vec2, refound: bool) -> Template {
        let joint = &self.joints[j];
        if self.params.mode == Mode::Paper {
            return joint.current.clone();
        }
        let sparse = self.set.sparse_half;
        let angle = self.parent[j].map_or(0.0, |(p, _)| (at - now[p]).to_angle());
        let (c0, a0) = joint.first;
        let (c1, a1) = joint.last;
        let first = Template::cut_turned(&self.reference, c0, joint.half, angle - a0, sparse);
        if refound {
            return first;
        }
        let recent = Template::cut_turned(&joint.last_image, c1, joint.half, angle - a1, sparse);
        first.mix(&recent, self.set.first_weight)
    }

    /// Joint `j`'s match in `img`, its bone laid as `laid` and its parents placed at `now`: the
    /// colour cost there (infinite where nothing was allowed), the place, and the prediction as
    /// searched about (kept within the radius of the picture).
    pub(super) fn look(
        &self,
        j: usize,
        img: &RgbaImage,
        now: &[Vec2],
        laid: &Laid,
        (r, w_b): (i32, f32),
        on_figure: &dyn Fn((i32, i32)) -> bool,
    ) -> (f32, Vec2, Vec2) {
        let set = &self.set;
        let w_a = self.w_a;
        let robust = self.params.mode == Mode::Robust;
        let joint = &self.joints[j];
        let template = self.template_for(j, now, laid.at, laid.refound);
        // Robust mode: a joint with a parent is sought only at a distance from it within
        // `length_band` of its bone's last length (bones change length slowly: a joint that
        // jumps off its bone has matched another part of the limb, a leg crossing the other);
        // for a limb just found again, of the bone laid there.
        let bone = match self.parent[j].filter(|_| robust) {
            Some((p, _)) if laid.refound => Some((now[p], laid.at - now[p])),
            Some((p, _)) => Some((now[p], joint.last_rel)),
            None => None,
        };
        let on_bone = |c: (i32, i32)| {
            bone.is_none_or(|(p, rel)| {
                let length = rel.length();
                let d = Vec2::new(c.0 as f32, c.1 as f32).distance(p);
                (d - length).abs() <= (set.length_band * length).max(set.length_slack)
            })
        };
        let allowed = |c: (i32, i32)| (!joint.on_figure || on_figure(c)) && on_bone(c);
        // A joint is not sought more than the radius off the picture: out there nothing can be
        // matched, and a motion carried on (a figure jumping out of the top) would run away by
        // thousands of pixels and take its limbs with it.
        let margin = r as f32;
        let predicted = laid.at.clamp(
            Vec2::splat(-margin),
            Vec2::new(img.width() as f32 + margin, img.height() as f32 + margin),
        );
        let centre = round(predicted);
        let geometric =
            |c: (i32, i32)| w_b * Vec2::new(c.0 as f32, c.1 as f32).distance_squared(predicted);
        let mut best = (f32::INFINITY, 0.0f32, centre);
        for c in disc(centre, r) {
            let g = geometric(c);
            if g >= best.0 || !allowed(c) {
                continue;
            }
            // Only a colour cost that beats the best so far matters.
            let colour = w_a * template.distance(img, c, (best.0 - g) / w_a);
            if colour + g < best.0 {
                best = (colour + g, colour, c);
            }
        }
        if !best.0.is_finite() {
            // Nothing on the figure within reach.
            best.1 = f32::INFINITY;
        }
        // A match much worse than the joint usually gives may be the limb's edge reached from a
        // prediction that lags (the first frame, a swing turning back): look again.
        let poor = best.1 > (set.poor * joint.typical).max(set.poor_floor);
        if robust && (best.1 > set.hidden_cost || poor) {
            // Nothing near the prediction looks like the joint as well as it usually does. If
            // something farther out (up to twice the radius) does, and better than the match,
            // the prediction was wrong (a sudden move), not the joint hidden. Of the places that
            // look like it, the nearest wins, by a pull that is worth the hidden cost at the edge
            // of the wider search: a head's top edge, slightly redrawn, is not swapped for the
            // like edge of its visor 46 px away.
            let wide = (2 * r).min(MAX_RADIUS as i32);
            let limit = set.hidden_cost.min(set.refound * joint.typical).min(best.1);
            // A joint with a limb is not looked for past the turn its strip was sought over:
            // out there its bone would swing further in a frame than any limb was expected to (a
            // shoulder whose look has changed, taken for the other one).
            let in_sweep = |c: (i32, i32)| {
                laid.swept.is_none_or(|(p, rel, span)| {
                    rel.angle_to(Vec2::new(c.0 as f32, c.1 as f32) - p).abs() <= span
                })
            };
            let colour_at = |c: (i32, i32), bound: f32| {
                if allowed(c) && in_sweep(c) {
                    w_a * template.distance(img, c, bound / w_a)
                } else {
                    f32::INFINITY
                }
            };
            // A first match that is only poor, not hidden, is a candidate too; a hidden one
            // gives way to any likeness farther out (a joint coming out from behind a limb).
            let near = (best.1 <= set.hidden_cost).then_some((best.1, best.2));
            let hidden = set.hidden_cost;
            if let Some((colour, c)) =
                nearest_likeness(hidden, predicted, wide, limit, near, colour_at)
            {
                best = (colour + geometric(c), colour, c);
            }
        }
        let (_, colour, mut c) = best;
        let mut found = Vec2::new(c.0 as f32, c.1 as f32);
        if robust && colour <= set.hidden_cost {
            // Drift correction: the reference template alone, close to the match, turned to the
            // bone's angle there (the predicted angle turned it wrong when the prediction was
            // off), a few times over while the match still moves.
            let (c0, a0) = joint.first;
            // Towards where its parent and bone put it, or for the root where it was (its
            // prediction is only its motion carried on, which overshoots where it turns back).
            // Pulled towards where it was, a joint on a moving figure is held back: a hip
            // without a strip lagged the falling figure by the anchor's reach a frame.
            let toward = match (self.parent[j], joint.history.last()) {
                (None, Some(&last)) => (last, set.anchor_pull),
                _ => (predicted, set.limb_pull),
            };
            for _ in 0..set.anchor_rounds {
                let angle = self.parent[j].map_or(0.0, |(p, _)| {
                    (Vec2::new(c.0 as f32, c.1 as f32) - now[p]).to_angle()
                });
                let first = Template::cut_turned(
                    &self.reference,
                    c0,
                    joint.half,
                    angle - a0,
                    set.sparse_half,
                );
                let Some((moved, sub)) = self.anchor(img, &first, c, toward, &allowed) else {
                    break;
                };
                c = (c.0 + moved.0, c.1 + moved.1);
                found = Vec2::new(c.0 as f32, c.1 as f32) + sub;
                if moved == (0, 0) {
                    break;
                }
            }
        } else if robust {
            // Hidden (another limb is in front): it keeps its place on the limb as last seen,
            // moving and turning with its parent (extrapolating its swing runs away).
            found = self.kept_place(j, now).unwrap_or(predicted);
        }
        (colour, found, predicted)
    }

    /// The best match of `template` within `anchor_reach` of `c` that `allowed` lets through,
    /// with a pull towards `toward` of `share` times the search's, so that where it fits equally
    /// well (along a plain edge, or all over a plain shirt) the joint stays where its limb puts
    /// it, or where it was for a joint without one. Returns the whole pixel step there and the
    /// sub-pixel offset beyond it; None if nothing in reach is allowed.
    pub(super) fn anchor(
        &self,
        img: &RgbaImage,
        template: &Template,
        c: (i32, i32),
        (toward, share): (Vec2, f32),
        allowed: &dyn Fn((i32, i32)) -> bool,
    ) -> Option<((i32, i32), Vec2)> {
        let reach = self.set.anchor_reach;
        let side = (2 * reach + 1) as usize;
        let at = |dx: i32, dy: i32| ((dy + reach) as usize) * side + (dx + reach) as usize;
        let mut local = vec![f32::INFINITY; side * side];
        let mut least = (f32::INFINITY, (0, 0));
        for dy in -reach..=reach {
            for dx in -reach..=reach {
                let q = (c.0 + dx, c.1 + dy);
                if !allowed(q) {
                    continue;
                }
                let off = Vec2::new(q.0 as f32, q.1 as f32) - toward;
                let pull = share * self.w_b * off.length_squared();
                // Only a cost that beats the best so far matters here.
                let v = self.w_a * template.distance(img, q, (least.0 - pull) / self.w_a) + pull;
                local[at(dx, dy)] = v;
                if v < least.0 {
                    least = (v, (dx, dy));
                }
            }
        }
        if !least.0.is_finite() {
            return None;
        }
        let (dx, dy) = least.1;
        // The best one's four neighbours in full, for the sub-pixel fit.
        for (ex, ey) in [(-1, 0), (1, 0), (0, -1), (0, 1)] {
            let (x, y) = (dx + ex, dy + ey);
            let q = (c.0 + x, c.1 + y);
            if x.abs() <= reach && y.abs() <= reach && !local[at(x, y)].is_finite() && allowed(q) {
                let off = Vec2::new(q.0 as f32, q.1 as f32) - toward;
                local[at(x, y)] = self.w_a * template.distance(img, q, f32::INFINITY)
                    + share * self.w_b * off.length_squared();
            }
        }
        let near = |ex: i32, ey: i32| {
            let (x, y) = (dx + ex, dy + ey);
            (x.abs() <= reach && y.abs() <= reach)
                .then(|| local[at(x, y)])
                .filter(|v| v.is_finite())
        };
        let sub = Vec2::new(
            parabola(near(-1, 0), least.0, near(1, 0)),
            parabola(near(0, -1), least.0, near(0, 1)),
        );
        Some(((dx, dy), sub))
    }
}
