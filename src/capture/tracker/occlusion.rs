//! §4.1 (robust mode) Occlusion: a joint partly covered (a hand over a hip) is held where its
//! parent and bone put it; and after each frame, what the tracker learns of a joint seen (its
//! templates, its place on its limb, how well it usually fits) and keeps of one hidden.

use super::joints::{JointTracker, Outcome};
use super::predict::{bone_angle, place_on_limb};
use super::search::round;
use super::template::Template;
use super::Mode;
use glam::Vec2;
use image::RgbaImage;
use std::rc::Rc;

impl JointTracker {
    /// Joint `j` matched at `found` with colour cost `colour`, about `predicted`, its bone laid
    /// with `tip_fit` at its end: the place it takes, and whether it is held there as partly
    /// covered.
    ///
    /// A joint whose place nothing but its template tells (no strip) and whose template fits far
    /// worse than it has been fitting is partly covered (a hand over a hip): what still shows of
    /// it fits best off its place, so it keeps the place its parent and bone predict, and what it
    /// looks like there is not taken as its look. The same at a limb's end whose end does not
    /// look like itself either (a hand over the thigh, the backdrop round it now the trousers):
    /// its template slides up the forearm to where the skin still meets the backdrop, so it
    /// keeps its bone's predicted length, at the angle it matched at. Held for up to
    /// `unsure_frames` in a row: past them its look has changed for good and the match stands.
    pub(super) fn hold(
        &mut self,
        j: usize,
        (colour, found): (f32, Vec2),
        (predicted, refound, tip_fit): (Vec2, bool, f32),
        now: &[Vec2],
    ) -> (Vec2, bool) {
        let set = self.set;
        let robust = self.params.mode == Mode::Robust;
        let parent = self.parent[j];
        let joint = &mut self.joints[j];
        let unsure_at = |k: f32| {
            robust
                && colour <= set.hidden_cost
                && colour > (k * joint.settled).max(set.unsure_floor)
                && joint.unsure < set.unsure_frames
        };
        let unsure = parent.is_some() && joint.limb.is_none() && unsure_at(set.unsure);
        let end_unsure = !refound
            && joint.tip.is_some()
            && tip_fit > (set.refound * joint.tip_typical).max(set.strip_found_floor)
            && unsure_at(set.end_unsure);
        if unsure {
            joint.unsure += 1;
            return (predicted, true);
        }
        if let (true, Some((p, _))) = (end_unsure, parent) {
            let length = predicted.distance(now[p]);
            joint.unsure += 1;
            return (now[p] + (found - now[p]).normalize_or_zero() * length, true);
        }
        if colour <= set.hidden_cost {
            // Held as long as it may be, it takes the match, and how it fits there as usual. A
            // match far worse than the settled fit does not count towards it: a hand sliding
            // over a hip a little more each frame raised it as fast as the cost rose, and the
            // hip was never held.
            let fresh = !joint.settled.is_finite() || joint.unsure >= set.unsure_frames;
            if fresh {
                joint.settled = colour;
            } else if colour <= set.strip_lost * joint.settled {
                joint.settled += set.typical_rate * (colour - joint.settled);
            }
            joint.unsure = 0;
        }
        (found, false)
    }

    /// After a frame whose joints are at `now`: each joint's recent motion, the figure's scale,
    /// and each joint's template for the next frame, the paper's this match, the robust mode's
    /// the last frame the joint was seen in (kept while it is hidden or held), with how it
    /// usually fits.
    pub(super) fn learn(&mut self, img: &RgbaImage, now: &[Vec2], outcomes: &[Outcome]) {
        let set = self.set;
        for (joint, &p) in self.joints.iter_mut().zip(now) {
            joint.history.push(p);
            if joint.history.len() > 3 {
                joint.history.remove(0);
            }
        }
        let total: f32 = self.joints.iter().map(|j| j.rest_length).sum();
        if total > 0.0 {
            let now_total: f32 = (0..now.len())
                .filter_map(|j| self.parent[j].map(|(p, _)| now[j].distance(now[p])))
                .sum();
            self.scale = now_total / total;
        }
        let seen = (-set.hidden_cost / set.confidence_scale()).exp();
        let image = Rc::new(img.clone());
        for (j, outcome) in outcomes.iter().enumerate() {
            let angle = bone_angle(self.parent[j], now, j);
            let place = place_on_limb(&self.parent, now, j);
            let joint = &mut self.joints[j];
            match self.params.mode {
                Mode::Paper => {
                    joint.current = Template::cut(img, round(now[j]), joint.half, set.sparse_half)
                }
                Mode::Robust if outcome.held => {}
                Mode::Robust if outcome.confidence > seen => {
                    joint.last = (now[j], angle);
                    joint.last_image = image.clone();
                    (joint.last_rel, joint.last_turn) = place;
                    joint.hidden = 0;
                    joint.typical += set.typical_rate * (outcome.colour - joint.typical);
                    learn_fit(&mut joint.strip_typical, outcome.strip, &set);
                    learn_fit(&mut joint.tip_typical, outcome.tip, &set);
                }
                Mode::Robust | Mode::Figure => joint.hidden += 1,
            }
        }
    }
}

/// Moves how a strip or a limb's end usually fits (`usual`) towards this frame's `fit`. A fit that
/// has lost its limb does not count, or it would soon be how it usually fits and never be sought
/// again.
fn learn_fit(usual: &mut f32, fit: f32, set: &super::params::Params) {
    if fit <= (set.strip_lost * *usual).max(set.strip_lost_floor) {
        *usual += set.typical_rate * (fit - *usual);
    }
}
