//! §4.1 (robust mode) A bone laid by its limb before its joint is sought: its angle from the
//! strip of the limb between the joints (`limb::Limb`), and for a limb's end its length from
//! where the limb gives way to its end (`limb::Tip`), or both together (`limb::lay_leaf`).

use super::joints::JointTracker;
use super::limb::lay_leaf;
use glam::Vec2;
use image::RgbaImage;

/// Where a bone was laid by its limb.
pub(super) struct Laid {
    /// Where the joint is then looked for: the end of the bone laid.
    pub(super) at: Vec2,
    /// The turn the strip was sought over: from the parent, about the predicted bone, this many
    /// radians either side.
    pub(super) swept: Option<(Vec2, Vec2, f32)>,
    /// The limb was found again far from where the bone was: what the joint last looked like is
    /// then the lost place's look.
    pub(super) refound: bool,
    /// The strip's fit (0 without one) and the end's (infinite without one).
    pub(super) strip: f32,
    pub(super) tip: f32,
}

impl JointTracker {
    /// Lays joint `j`'s bone from its parent, placed at `now`, by its strip (and end) about the
    /// `predicted` place, with the search radius `r`. A joint without a strip is laid where it
    /// was predicted.
    pub(super) fn lay_bone(
        &self,
        j: usize,
        img: &RgbaImage,
        now: &[Vec2],
        predicted: Vec2,
        r: i32,
    ) -> Laid {
        let set = &self.set;
        let w_a = self.w_a;
        let joint = &self.joints[j];
        let mut laid = Laid {
            at: predicted,
            swept: None,
            refound: false,
            strip: 0.0,
            tip: f32::INFINITY,
        };
        let (Some((p, _)), Some(limb)) = (self.parent[j], &joint.limb) else {
            return laid;
        };
        // The span searched takes in the bone as it was last frame (a swing that stops or turns
        // back) and the radius beyond, or `min_span` beyond if more (a limb that sets off fast,
        // a punch from rest).
        let rel = predicted - now[p];
        let mut length = rel.length();
        let turn = Vec2::from_angle(joint.last_rel.to_angle()).angle_to(rel);
        let mut span = turn.abs() + (r as f32 / length.max(1.0)).max(set.min_span);
        let (mut a, fit) = limb.best_angle(img, now[p], rel.to_angle(), length, span, w_a);
        laid.strip = fit;
        let usual = joint.strip_typical;
        if fit > (set.strip_lost * usual).max(set.strip_lost_floor) {
            // The limb looks like itself at no angle near: its bone may have lost its angle and
            // length (a head that left the picture came back tilted and short, and its
            // template, turned with it, fitted the round of the hair). Sought all round at its
            // own length, it is kept where it fits as well as it usually does.
            let own = self.scale * joint.rest_length;
            let full = std::f32::consts::PI;
            let (b, again) = limb.best_angle(img, now[p], rel.to_angle(), own, full, w_a);
            if again <= (set.refound * usual).max(set.strip_found_floor) {
                (a, length, span) = (b, own, full);
                laid.strip = again;
                laid.refound = true;
            }
        }
        laid.swept = Some((now[p], rel, span));
        // The limb's end read for the bone's length, believed where it looks as it usually
        // does, clearly better than at the predicted length, and within the lengths a limb of
        // the figure's scale takes. Not for a limb just found again: that is laid at its own
        // length, the one its look was found at.
        if let Some(tip) = joint.tip.as_ref().filter(|_| !laid.refound) {
            let (l, fit, there) = tip.best_length(img, now[p], Vec2::from_angle(a), length, w_a);
            laid.tip = fit;
            let goal = self.scale * joint.rest_length;
            let range = (set.tip_range.0 * goal, set.tip_range.1 * goal);
            if fit <= (set.refound * joint.tip_typical).max(set.strip_found_floor)
                && fit < set.tip_better * there
                && (range.0..=range.1).contains(&l)
            {
                // The strip laid at the new length may line up at another angle (a head back in
                // the picture, its strip sought at the lost length).
                if (l - length).abs() > set.length_slack {
                    (a, laid.strip) = limb.best_angle(img, now[p], a, l, span, w_a);
                }
                length = l;
            }
            // Where the strip or the end fits worse than usual, the bone's angle and length are
            // sought together too, and taken where both fit clearly better than as laid and the
            // end fits as it usually does.
            let here_end = tip.fit(img, now[p], Vec2::from_angle(a), length, w_a);
            let here = laid.strip + here_end;
            if laid.strip > set.lay_off * usual || here_end > set.lay_off * joint.tip_typical {
                let end_ok = (set.refound * joint.tip_typical).max(set.lay_end_floor);
                let (angle, limit) = (rel.to_angle(), set.lay_better * here);
                let both = lay_leaf(
                    limb,
                    tip,
                    img,
                    now[p],
                    (angle, length, span),
                    range,
                    w_a,
                    limit,
                );
                if let Some(both) = both.filter(|l| l.end <= end_ok) {
                    (a, length) = (both.angle, both.length);
                    (laid.strip, laid.tip) = (both.strip, both.end);
                }
            }
        }
        laid.at = now[p] + Vec2::from_angle(a) * length;
        laid
    }
}
