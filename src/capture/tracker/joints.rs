//! §4.1 The joint-by-joint tracker (the paper's mode and the robust mode): what it keeps of each
//! joint between frames, and one frame's step, joint after joint from the rig's hub out.

use super::limb::{Limb, Tip};
use super::params::Params;
use super::predict::{bone_angle, place_on_limb};
use super::search::round;
use super::template::{grown, Template};
use super::{Mode, TrackParams};
use crate::capture::background::plain_border;
use crate::capture::{CaptureError, Init, TrackedFrame};
use crate::template::mask::{border_colour, key_out};
use glam::Vec2;
use image::RgbaImage;
use std::rc::Rc;

/// What the tracker keeps of one joint between frames.
pub(super) struct Joint {
    /// The rectangle's half sizes (grown while plain, in robust mode).
    pub(super) half: (i32, i32),
    /// The paper's template: the joint's rectangle in the frame before.
    pub(super) current: Template,
    /// Where the joint was in the reference frame and its bone's angle then, so that the
    /// reference template can be cut turned with the limb.
    pub(super) first: (Vec2, f32),
    /// The same in the last frame it was seen in, and that frame.
    pub(super) last: (Vec2, f32),
    pub(super) last_image: Rc<RgbaImage>,
    /// Where it last sat on its limb (from its parent), and the angle of its parent's bone then
    /// (None where the parent is the root).
    pub(super) last_rel: Vec2,
    pub(super) last_turn: Option<f32>,
    /// Its bone's length in the reference frame (0 for the root).
    pub(super) rest_length: f32,
    /// For how many frames it has been hidden.
    pub(super) hidden: u32,
    /// A running mean of its colour cost while it is seen.
    pub(super) typical: f32,
    /// The same of its limb strip's fit, and of its limb end's.
    pub(super) strip_typical: f32,
    pub(super) tip_typical: f32,
    /// How well its template has been fitting since the first frame (infinite before any), and
    /// for how many frames in a row it has been held as partly covered (`occlusion`).
    pub(super) settled: f32,
    pub(super) unsure: u32,
    /// Whether it was marked on the figure (not on a plain backdrop), so that it is sought only
    /// on the figure.
    pub(super) on_figure: bool,
    /// The strip along its bone as first seen (robust mode; None for the root and bones too
    /// short), to find the bone's angle before the joint is sought.
    pub(super) limb: Option<Limb>,
    /// For a joint at a limb's end (no bone hangs from it), how the limb ends there.
    pub(super) tip: Option<Tip>,
    /// Its last three positions.
    pub(super) history: Vec<Vec2>,
}

/// The tracker between frames: each joint's templates and recent motion, and the order joints
/// are sought in. `step` tracks one more frame, so a caller can report progress and stop between
/// frames.
pub struct JointTracker {
    pub(super) params: TrackParams,
    /// The robust mode's settings (`params.robust`).
    pub(super) set: Params,
    /// Formula 5's weights: `w_a = 1/255²`, `w_b = 1/r²`.
    pub(super) w_a: f32,
    pub(super) w_b: f32,
    /// The reference frame.
    pub(super) reference: Rc<RgbaImage>,
    pub(super) joints: Vec<Joint>,
    /// The figure's size now against then (its bones' total length), last frame.
    pub(super) scale: f32,
    pub(super) order: Vec<usize>,
    pub(super) parent: Vec<Option<(usize, usize)>>,
}

/// What one frame's search gave a joint, for what the tracker learns after the frame.
#[derive(Clone, Copy, Default)]
pub(super) struct Outcome {
    pub(super) colour: f32,
    pub(super) confidence: f32,
    /// Its limb strip's fit (0 for a joint without one) and its end's (infinite without one).
    pub(super) strip: f32,
    pub(super) tip: f32,
    /// Held at its prediction as partly covered: what it looks like there is not its look.
    pub(super) held: bool,
}

impl JointTracker {
    /// Starts again at a frame where the joints are known to be at `joints` (a correction): the
    /// templates are cut there, so the corrected frame becomes the reference. The motion is
    /// predicted afresh from there: the frames before a correction are the ones the tracker may
    /// have got wrong, and a velocity taken from them would throw the search off.
    /// `init` gives the rectangles' sizes and the bones.
    pub fn resume(
        reference: &RgbaImage,
        init: &Init,
        joints: &[[f32; 2]],
        params: TrackParams,
    ) -> Result<Self, CaptureError> {
        let set = params.robust;
        let n = init.rects.len();
        let r = params.radius as i32;
        let start: Vec<Vec2> = joints.iter().map(|p| Vec2::new(p[0], p[1])).collect();
        let half: Vec<(i32, i32)> = init
            .rects
            .iter()
            .zip(&start)
            .map(|(q, at)| {
                let half = (
                    ((q.w - 1.0) / 2.0).floor().max(1.0) as i32,
                    ((q.h - 1.0) / 2.0).floor().max(1.0) as i32,
                );
                match params.mode {
                    Mode::Paper => half,
                    Mode::Robust | Mode::Figure => grown(reference, round(*at), half, &set),
                }
            })
            .collect();
        // Parents first, so a joint can be predicted from where its parent has just been found,
        // from the figure's hub out: the joint every other one hangs from is then the one least
        // likely to be hidden or leave the picture (a head rising out of the top took every
        // joint with it when the tree began there).
        let starts = crate::rig::tree::hub_first(n, &init.bones);
        let tree = crate::rig::tree::walk(n, &init.bones, starts);
        let image = Rc::new(reference.clone());
        let figure = plain_border(reference)
            .then(|| key_out(reference, border_colour(reference), set.figure_tolerance));
        let robust = params.mode == Mode::Robust;
        let is_leaf = |j: usize| !tree.parent.iter().any(|q| q.is_some_and(|q| q.0 == j));
        let joints = (0..n)
            .map(|j| {
                let at = start[j];
                let seen = (at, bone_angle(tree.parent[j], &start, j));
                let (last_rel, last_turn) = place_on_limb(&tree.parent, &start, j);
                let (x, y) = round(at);
                let on_figure = figure
                    .as_ref()
                    .is_some_and(|m| m.at(i64::from(x), i64::from(y)));
                let h = half[j];
                let (limb, tip) = match tree.parent[j].filter(|_| robust) {
                    Some((p, _)) => {
                        let across = h.0.max(h.1) as f32;
                        let limb = Limb::cut(reference, start[p], at, across, set.limb);
                        let across = h.0.min(h.1) as f32 / 2.0;
                        let tip = is_leaf(j)
                            .then(|| Tip::cut(reference, start[p], at, across, set.limb))
                            .flatten();
                        (limb, tip)
                    }
                    None => (None, None),
                };
                Joint {
                    half: h,
                    current: Template::cut(reference, round(at), h, set.sparse_half),
                    first: seen,
                    last: seen,
                    last_image: image.clone(),
                    last_rel,
                    last_turn,
                    rest_length: tree.parent[j].map_or(0.0, |(p, _)| at.distance(start[p])),
                    hidden: 0,
                    typical: set.hidden_cost / set.refound / 2.0,
                    strip_typical: set.strip_found_floor / set.refound,
                    tip_typical: set.strip_found_floor / set.refound,
                    settled: f32::INFINITY,
                    unsure: 0,
                    on_figure,
                    limb,
                    tip,
                    history: vec![at],
                }
            })
            .collect();
        Ok(JointTracker {
            params,
            set,
            w_a: 1.0 / (255.0f32 * 255.0),
            w_b: 1.0 / (r * r) as f32,
            reference: image,
            joints,
            scale: 1.0,
            order: tree.order,
            parent: tree.parent,
        })
    }

    /// The joints where tracking starts (the reference frame), fully confident.
    pub fn reference(&self) -> TrackedFrame {
        TrackedFrame {
            joints: self
                .joints
                .iter()
                .map(|j| j.history.last().map_or([0.0, 0.0], |p| [p.x, p.y]))
                .collect(),
            confidence: vec![1.0; self.joints.len()],
        }
    }

    /// Finds every joint in the next frame, parents first.
    pub fn step(&mut self, img: &RgbaImage) -> TrackedFrame {
        let n = self.joints.len();
        // Over a plain backdrop, a joint is never on it: a match there is a miss, however well
        // a plain template (the inside of a hand) matches a backdrop of a like colour.
        let figure = (self.params.mode == Mode::Robust && plain_border(img))
            .then(|| key_out(img, border_colour(img), self.set.figure_tolerance));
        let on_figure = |c: (i32, i32)| match &figure {
            Some(m) => m.at(i64::from(c.0), i64::from(c.1)),
            None => true,
        };
        let mut now = vec![Vec2::ZERO; n];
        let mut outcomes = vec![Outcome::default(); n];
        for k in 0..self.order.len() {
            let j = self.order[k];
            let (found, outcome) = self.seek(j, img, &now, &on_figure);
            now[j] = found;
            if outcome.held {
                // Where it is held is where it sits on its limb if it is hidden next.
                let joint = &mut self.joints[j];
                (joint.last_rel, joint.last_turn) = place_on_limb(&self.parent, &now, j);
            }
            outcomes[j] = outcome;
        }
        self.learn(img, &now, &outcomes);
        TrackedFrame {
            joints: now.iter().map(|p| [p.x, p.y]).collect(),
            confidence: outcomes.iter().map(|o| o.confidence).collect(),
        }
    }

    /// Finds joint `j` in `img`, its parents placed at `now`: where it is predicted, its bone
    /// laid by its limb, matched there, and held where it is partly covered.
    fn seek(
        &mut self,
        j: usize,
        img: &RgbaImage,
        now: &[Vec2],
        on_figure: &dyn Fn((i32, i32)) -> bool,
    ) -> (Vec2, Outcome) {
        let reach = self.reach(j);
        let predicted = self.predict(j, now);
        let laid = self.lay_bone(j, img, now, predicted, reach.0);
        let (colour, found, predicted) = self.look(j, img, now, &laid, reach, on_figure);
        let (found, held) = self.hold(j, (colour, found), (predicted, laid.refound, laid.tip), now);
        let outcome = Outcome {
            colour,
            confidence: (-colour / self.set.confidence_scale()).exp(),
            strip: laid.strip,
            tip: laid.tip,
            held,
        };
        (found, outcome)
    }
}
