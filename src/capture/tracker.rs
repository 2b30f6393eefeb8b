//! §4.1 Joint tracking (formulas 5–7). Each joint's rectangle is a colour template; in every frame
//! the joint is sought within radius r of where constant acceleration puts it, at the lowest cost
//! `w_a·D_c + w_b·D_g` (`w_a = 1/255²` on the mean squared RGB difference, `w_b = 1/r²` on the
//! squared distance from the prediction).
//!
//! `Mode::Paper` is exactly that, matching against the previous frame, but for one addition in
//! both modes: the prediction is kept within r of the picture (see `step`). `Mode::Robust` (the
//! default) keeps the same cost but adds what the paper lacks where limbs cross and turn: joints
//! are tracked parents first and predicted from their parent's new position and their bone's
//! recent motion, the template mixes the first frame's with the last match (no drift, but it
//! follows a turning limb), a match whose colour cost says the joint is hidden falls back on the
//! prediction, the best offset is refined to sub-pixel precision, and every joint gets a
//! confidence per frame. Over a plain backdrop, a joint marked on the figure is sought only on
//! the figure: a plain template (the inside of a hand) otherwise matches a backdrop of a like
//! colour where the hand was.
//!
//! `Mode::Figure` is the whole figure at once (`capture::figure`): `Tracker` is either kind.
//!
//! A rectangle too plain to place its joint (a square inside a plain hand, which fits anywhere
//! along the forearm) grows until it takes in an outline. Before a joint with a parent is sought,
//! its bone's angle is found from the strip of the limb between them (`limb`), searched from the
//! bone as it was to past where its swing puts it, so a limb that swings fast, sets off or turns
//! back is met where it is; the joint is sought about the end of the bone laid there (its length
//! drawn a fifth of the way back to the first frame's, times the figure's scale), only at a
//! distance from its parent near the bone's length. Each match is then corrected against the
//! reference template alone, turned to the bone's angle at the match and pulled towards the
//! limb, so the mixed template's memory of last frame's error does not drift; a match much worse
//! than the joint usually gives is sought again out to twice the radius, though not past the
//! turn its limb's strip was sought over. A strip that fits far worse than it usually does is
//! sought all round at its bone's own length, and where it fits as it usually does again, the
//! joint is sought there with the reference template alone (a head back in the picture after a
//! jump). Grown templates are compared every other pixel.
//!
//! Joints are tracked from the rig's hub out (the joint with the most bones: a figure's neck),
//! so the head, which is the first to leave the picture, is a leaf rather than the joint every
//! other one hangs from.
//!
//! A joint at a limb's end (a foot, a hand, the head's top) has its bone's length read from how
//! the limb ends there (`limb::Tip`): where the shin's colour gives way to the shoe's. The strip
//! tells the angle but not the length, and bones were taken to keep theirs, so a shin seen
//! shortened (a squat: a third shorter, its shoe past it grown by as much, the paper's needles)
//! kept its length and put the foot up to 24 px down inside the shoe. Where the strip or the end
//! fits worse than usual, the angle and the length are also sought together (`limb::lay_leaf`):
//! sought one after the other, a strip laid too long into the shoe lined up 20° out and the end
//! read along it stayed too long.
//!
//! A joint that has no strip (a hip inside the shorts) and whose template fits far worse than it
//! has been fitting is taken as partly covered (a hand over it) and kept where its parent and
//! bone put it (`UNSURE`). A limb's end whose template and end both fit far worse than they have
//! been (a hand over the thigh, the backdrop round it now the trousers) keeps its bone's
//! predicted length: its template slid up the plain forearm to where skin still met the
//! backdrop. A hidden joint keeps its bend to its parent's bone.
//!
//! On clips rendered from the deformer (`scripts/track-heldout.py`, r = 24, the default backdrop),
//! mean / 95th percentile: the sample waving 0.6 / 1.6 px, jumping jacks 1.0 / 2.6, kicks
//! 1.5 / 4.3, walk 1.1 / 2.6, jump 1.0 / 3.1, squats 1.9 / 5.1 and run 2.3 / 6.9; a second
//! character (a boxy robot, its arms drawn against its body) jacks 1.1 / 3.5, kicks 2.3 / 7.3,
//! walk 1.2 / 3.8, squats 1.8 / 6.7, run 2.1 / 6.6, jump 1.1 / 5.1. The same clips over five
//! other backdrops with other squares (`BACKGROUND=dce6ee SIDE=21`, `d8e8d0 SIDE=17`, `f0dcdc
//! SIDE=19`, `e0e8f0 SIDE=23`, `f4ece0 SIDE=13`) are all within 3 / 8 but one: the robot's run
//! with 13 px squares (4.7 / 16.7: its arms swing over the torso, the spine's strip is lost and
//! the pelvis, laid at the angle that strip still fits best, swings 20 px from side to side and
//! takes a leg with it). Over one more (`ece4f4 SIDE=25`), rendered after the last change and
//! never tuned on, all 13 are (the sample's run 2.4 / 7.0, its squats 2.2 / 6.0).

use super::background::plain_border;
use super::figure::{BackdropSeen, FigureTracker, Params as FigureParams};
use super::limb::{self, Limb, Tip};
use super::pixels;
use super::{CaptureError, Init, Track, TrackedFrame};
use crate::template::mask::{border_colour, key_out};
use glam::Vec2;
use image::RgbaImage;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    Paper,
    Robust,
    /// The whole figure at once, as layers (`capture::figure`).
    Figure,
}

#[derive(Clone, Copy, Debug)]
pub struct TrackParams {
    /// Search radius r, pixels.
    pub radius: u32,
    pub mode: Mode,
    /// The figure mode's settings (its radius is `radius`).
    pub figure: FigureParams,
}

impl Default for TrackParams {
    fn default() -> Self {
        TrackParams {
            radius: DEFAULT_RADIUS,
            mode: Mode::Robust,
            figure: FigureParams::default(),
        }
    }
}

/// The search radius used unless another is asked for: on the sample's clips the robust mode's
/// error falls from r = 16 to r = 24 (kicks, mean / p95: 3.3 / 10.8 → 1.8 / 5.3 px) and hardly
/// beyond, at 8–21% more time on three of four clips (the fourth, jacks, was faster).
pub const DEFAULT_RADIUS: u32 = 24;
/// Largest search radius accepted.
pub const MAX_RADIUS: u32 = 200;
/// In robust mode, the share of the first frame's template in the one matched.
const FIRST_WEIGHT: f32 = 0.5;
/// A colour cost (`w_a·D_c`) above this means the joint is hidden: the prediction stands.
const HIDDEN_COST: f32 = 0.08;
/// A joint lost near its prediction is taken as found elsewhere in the search disc only where it
/// matches within this many times its usual colour cost (a running mean at this rate).
const REFOUND: f32 = 2.0;
/// A match whose colour cost is over this many times the joint's usual one (and over the floor)
/// is looked for again farther out.
const POOR: f32 = 1.5;
const POOR_FLOOR: f32 = 0.01;
/// How far from the backdrop's colour a pixel must be to be the figure's.
const FIGURE_TOLERANCE: f32 = 24.0;
const TYPICAL_RATE: f32 = 0.2;
/// In robust mode, a rectangle whose colours spread less than this (weighted RMS, levels) is too
/// plain to place its joint (a square inside a plain hand matches anywhere along the forearm):
/// it grows by half its size at a time, up to `MAX_GROWTH` times, until it takes in an outline.
pub(super) const PLAIN_SPREAD: f32 = 12.0;
const MAX_GROWTH: i32 = 3;
/// Templates with half sizes over this are compared every other pixel.
const SPARSE_HALF: i32 = 10;
/// In robust mode the match with the mixed template is moved to the best match of the reference
/// template alone within this many pixels, the reference turned to the bone's angle at the match
/// (up to `ANCHOR_ROUNDS` times while it moves): the recent template carries the last frame's
/// error with it and the predicted angle may be off; the reference does not drift (the template
/// update problem's drift correction). Its pull towards where the joint was last frame is
/// `ANCHOR_PULL` of the search's; for a joint with a limb strip, towards the end of the bone
/// laid at the strip's angle, `LIMB_PULL`: the reference alone does not know how the limbs
/// beside it have turned since (the forearm about the elbow), and pulled less it slid off along
/// the arc.
const ANCHOR_REACH: i32 = 3;
const ANCHOR_PULL: f32 = 0.05;
const LIMB_PULL: f32 = 0.3;
const ANCHOR_ROUNDS: usize = 3;
/// In robust mode a joint is sought only where its distance from its parent is within this share
/// of its bone's last length (or `LENGTH_SLACK` pixels, whichever is more).
const LENGTH_BAND: f32 = 0.25;
const LENGTH_SLACK: f32 = 3.0;
/// A limb strip that fits this many times worse than it usually does (`w_a`·colour difference,
/// a running mean at `TYPICAL_RATE`), and worse than the floor, may have lost its limb; it is
/// taken as found again elsewhere only within `REFOUND` times its usual fit (or the floor). The
/// usual fit differs by a hundred times between limbs (a plain sleeve, a robot's arm reshaped at
/// the shoulder), so no one level would do. A fit past `STRIP_LOST` times the usual one does not
/// count towards it: a head out of the picture for a dozen frames had raised its usual fit to the
/// lost one's, so the strip was not sought again when the head came back.
const STRIP_LOST: f32 = 4.0;
const STRIP_LOST_FLOOR: f32 = 0.01;
const STRIP_FOUND_FLOOR: f32 = 0.005;
/// The least angle (radians) a bone's strip is sought beyond where the bone was last frame.
const MIN_SPAN: f32 = 0.4;
/// The share of the way back to its first length (times the figure's scale) a bone's predicted
/// length is drawn each frame.
const LENGTH_RETURN: f32 = 0.2;
/// A limb's end (`limb::Tip`) sets its bone's length only where it fits at that length by this
/// share of its fit at the predicted one or better, and within `TIP_RANGE` of the bone's first
/// length times the figure's scale. A limb seen end on shortens by far more than it lengthens:
/// the robot's forearm, its elbow lost in a jump (older renders, torn shoulders), was drawn out to
/// 1.45 times its length to reach its hand, and the arm lost its place a few frames on (mean /
/// p95 13.0 / 97.9 px; 3.8 / 23.9 with the range, 5.0 / 31.0 without the ends).
const TIP_BETTER: f32 = 0.7;
const TIP_RANGE: (f32, f32) = (0.5, 1.25);
/// A leaf bone whose strip or end fits `LAY_OFF` times worse than usual (`strip_typical`,
/// `tip_typical`) is also laid by both together (`limb::lay_leaf`), and taken there where the two
/// fits add up to under `LAY_BETTER` of theirs as laid and its end fits within `REFOUND` times
/// its usual fit (or `LAY_END_FLOOR`). Measured over 82 held-out renders (13 clips in each of six
/// backdrop and square settings, and the squats in four more), mean / p95 averaged over them:
/// 1.64 / 5.34 px before, 1.58 / 5.01 with;
/// the sample's squats with 19 px squares over three backdrops 2.52–2.61 / 9.85–10.70 before,
/// 2.16–2.33 / 5.92–7.39 with, and with 13 px squares 2.39 / 10.62 → 1.90 / 5.63. The end's
/// floor is lower than the strips' (`STRIP_FOUND_FLOOR`): at 0.005 a shin hidden behind the
/// other leg in the sample's run was laid 13 px short at the other leg's shoe (p95 7.64 against
/// 6.70 before). Sought only where something fits worse than usual (about a third of the
/// squat's leaf bones), since each length lays the strip again.
const LAY_OFF: f32 = 1.5;
const LAY_BETTER: f32 = 0.9;
const LAY_END_FLOOR: f32 = 0.002;
/// A joint without a strip whose match fits `UNSURE` times worse than its template has been
/// fitting (a running mean from the first frame on, at `TYPICAL_RATE`, of the matches no more
/// than `STRIP_LOST` times worse than it), and worse than the floor,
/// is taken as partly covered and kept at its prediction, for up to `UNSURE_FRAMES` frames in a
/// row; past them its look has changed for good and the match stands. The usual colour cost
/// (`typical`) starts at a tenth of the hidden cost and takes a dozen frames to come down to a
/// plain joint's, so it cannot tell: the sample's hip fitted at 0.0001 for ten frames, then at
/// 0.004–0.006 under a hand for twelve, below a typical still at 0.003, and slid 20 px up the
/// shirt and took the leg with it.
const UNSURE: f32 = 6.0;
/// The same for a limb's end (`end_unsure` in `step`): a second sign, its end not looking like
/// itself, is asked for too, so a lesser worsening will do. On the sample's run (its hands over
/// its thighs) at 3, 4 or 6 times: mean / p95 2.18 / 6.19, 2.34 / 6.70, 2.30 / 7.42 px (3.31 /
/// 9.88 before); the robot's run over another backdrop, near the target's edge on its crossing
/// legs: 2.95, 2.93 and 3.01 mean.
const END_UNSURE: f32 = 4.0;
const UNSURE_FLOOR: f32 = 0.002;
const UNSURE_FRAMES: u32 = 24;
/// Confidence falls off with the colour cost on this scale (about 0.14 at the hidden cost).
const CONFIDENCE_SCALE: f32 = HIDDEN_COST / 2.0;

/// Moves how a strip or a limb's end usually fits (`usual`) towards this frame's `fit`. A fit that
/// has lost its limb does not count, or it would soon be how it usually fits and never be sought
/// again.
fn learn_fit(usual: &mut f32, fit: f32) {
    if fit <= (STRIP_LOST * *usual).max(STRIP_LOST_FLOOR) {
        *usual += TYPICAL_RATE * (fit - *usual);
    }
}

/// A template: the RGB values of a rectangle, row by row, and its half sizes.
#[derive(Clone)]
struct Template {
    half: (i32, i32),
    /// RGB and a fourth lane of 0, so a pixel's difference is one four-lane operation.
    rgb: Vec<[f32; 4]>,
    /// Per-pixel weights with a mean of 1: all 1 for the paper's plain mean, or (robust mode)
    /// more in the middle, where the joint is, than at the edges, the background.
    weight: Vec<f32>,
}

/// A Gaussian over the rectangle, its sigma half the half-size, scaled to a mean of 1.
fn centre_weights(half: (i32, i32)) -> Vec<f32> {
    let (sx, sy) = (
        (half.0 as f32 / 2.0).max(1.0),
        (half.1 as f32 / 2.0).max(1.0),
    );
    let mut w = Vec::with_capacity(((2 * half.0 + 1) * (2 * half.1 + 1)) as usize);
    for dy in -half.1..=half.1 {
        for dx in -half.0..=half.0 {
            let (u, v) = (dx as f32 / sx, dy as f32 / sy);
            w.push((-0.5 * (u * u + v * v)).exp());
        }
    }
    let mean = w.iter().sum::<f32>() / w.len() as f32;
    w.iter_mut().for_each(|x| *x /= mean);
    w
}

/// How much the colours of the rectangle around `centre` spread about their mean (weighted RMS
/// over the three channels, with the robust mode's centre weights).
fn spread(img: &RgbaImage, centre: (i32, i32), half: (i32, i32)) -> f32 {
    pixels::spread(&Template::cut(img, centre, half).rgb, &centre_weights(half))
}

/// The rectangle's half sizes, grown while it is too plain (see `PLAIN_SPREAD`).
fn grown(img: &RgbaImage, centre: (i32, i32), half: (i32, i32)) -> (i32, i32) {
    let step = ((half.0 + 1) / 2, (half.1 + 1) / 2);
    let mut h = half;
    while spread(img, centre, h) < PLAIN_SPREAD && h.0 + step.0 <= MAX_GROWTH * half.0 {
        h = (h.0 + step.0, h.1 + step.1);
    }
    h
}

/// The sub-pixel offset of a minimum `z` between its neighbours `m` and `p` (a parabola's vertex).
pub(super) fn parabola(m: Option<f32>, z: f32, p: Option<f32>) -> f32 {
    match (m, p) {
        (Some(m), Some(p)) if m + p - 2.0 * z > 1e-9 => {
            (0.5 * (m - p) / (m + p - 2.0 * z)).clamp(-0.5, 0.5)
        }
        _ => 0.0,
    }
}

/// A colour as a template's four lanes.
fn lanes([r, g, b]: [f32; 3]) -> [f32; 4] {
    [r, g, b, 0.0]
}

impl Template {
    fn cut(img: &RgbaImage, centre: (i32, i32), half: (i32, i32)) -> Template {
        let mut rgb = Vec::with_capacity(((2 * half.0 + 1) * (2 * half.1 + 1)) as usize);
        for dy in -half.1..=half.1 {
            for dx in -half.0..=half.0 {
                rgb.push(lanes(pixels::at(img, centre.0 + dx, centre.1 + dy)));
            }
        }
        let weight = vec![1.0; rgb.len()];
        Template { half, rgb, weight }
    }

    /// The rectangle around `centre` turned by `angle`, sampled bilinearly: the template of a
    /// joint whose limb has turned by `angle` since the picture was taken.
    fn cut_turned(img: &RgbaImage, centre: Vec2, half: (i32, i32), angle: f32) -> Template {
        let turn = Vec2::from_angle(angle);
        let mut rgb = Vec::with_capacity(((2 * half.0 + 1) * (2 * half.1 + 1)) as usize);
        for dy in -half.1..=half.1 {
            for dx in -half.0..=half.0 {
                rgb.push(lanes(pixels::between(
                    img,
                    centre + turn.rotate(Vec2::new(dx as f32, dy as f32)),
                )));
            }
        }
        Template {
            half,
            rgb,
            weight: centre_weights(half),
        }
    }

    fn mix(&self, other: &Template, w: f32) -> Template {
        let rgb = self
            .rgb
            .iter()
            .zip(&other.rgb)
            .map(|(a, b)| [0, 1, 2, 3].map(|c| w * a[c] + (1.0 - w) * b[c]))
            .collect();
        Template {
            half: self.half,
            rgb,
            weight: self.weight.clone(),
        }
    }

    /// D_c: the mean over the rectangle of the squared colour difference, the three channels
    /// weighted equally (w_r = w_g = w_b = 1/3). Gives up (returning infinity) once the mean is
    /// sure to pass `limit`: most offsets of a search lose early.
    fn distance(&self, img: &RgbaImage, centre: (i32, i32), limit: f32) -> f32 {
        let (hw, hh) = self.half;
        // A large (grown) template is read every other pixel: its outline, not its every pixel,
        // is what places it, and the search costs a quarter.
        let stride = if hw.min(hh) > SPARSE_HALF { 2 } else { 1 };
        let inside = centre.0 - hw >= 0
            && centre.1 - hh >= 0
            && centre.0 + hw < img.width() as i32
            && centre.1 + hh < img.height() as i32;
        // The pixels read: every `stride`-th of each row and column, both ends included.
        let total = (2 * hw as usize / stride + 1) * (2 * hh as usize / stride + 1);
        let cap = limit * 3.0 * total as f32;
        let row = img.width() as usize * 4;
        let raw = img.as_raw();
        let width = (2 * hw + 1) as usize;
        // Four running sums, one per byte of a pixel (the fourth, alpha against 0, is dropped):
        // the same operation on all four lanes, which the compiler makes one vector operation.
        let mut sum = [0.0f32; 4];
        for dy in (-hh..=hh).step_by(stride) {
            let base = (dy + hh) as usize * width;
            let colours = self.rgb[base..base + width].iter().step_by(stride);
            let weights = self.weight[base..base + width].iter().step_by(stride);
            if inside {
                let start = (centre.1 + dy) as usize * row + (centre.0 - hw) as usize * 4;
                let pixels = raw[start..start + width * 4]
                    .chunks_exact(4)
                    .step_by(stride);
                for ((p, t), &w) in pixels.zip(colours).zip(weights) {
                    for c in 0..4 {
                        let d = f32::from(p[c]) - t[c];
                        sum[c] += w * d * d;
                    }
                }
            } else {
                let dxs = (-hw..=hw).step_by(stride);
                for ((dx, t), &w) in dxs.zip(colours).zip(weights) {
                    let p = pixels::at(img, centre.0 + dx, centre.1 + dy);
                    for c in 0..3 {
                        let d = p[c] - t[c];
                        sum[c] += w * d * d;
                    }
                }
            }
            if sum[0] + sum[1] + sum[2] > cap {
                return f32::INFINITY;
            }
        }
        (sum[0] + sum[1] + sum[2]) / (3.0 * total as f32)
    }
}

/// Formula 7 with T = 1: the last position plus its velocity plus half its acceleration.
fn constant_acceleration(history: &[Vec2]) -> Vec2 {
    match history {
        [.., a, b, c] => {
            let (v1, v0) = (*c - *b, *b - *a);
            *c + v1 + (v1 - v0) * 0.5
        }
        [.., b, c] => *c + (*c - *b),
        [.., c] => *c,
        [] => Vec2::ZERO,
    }
}

/// A bone's next vector from its last few: its angle by constant angular acceleration (formula
/// 7 on the unwrapped angle), its length as it last was.
fn swing_on(history: &[Vec2]) -> Vec2 {
    let Some(last) = history.last() else {
        return Vec2::ZERO;
    };
    let mut angles = Vec::with_capacity(history.len());
    for (k, v) in history.iter().enumerate() {
        let a = if k == 0 {
            v.to_angle()
        } else {
            let prev: f32 = angles[k - 1];
            prev + Vec2::from_angle(prev).angle_to(*v)
        };
        angles.push(a);
    }
    let turn = match angles.as_slice() {
        [.., a, b, c] => {
            let (v1, v0) = (c - b, b - a);
            c + v1 + (v1 - v0) * 0.5
        }
        [.., b, c] => c + (c - b),
        [.., c] => *c,
        [] => 0.0,
    };
    Vec2::from_angle(turn) * last.length()
}

/// A frame the joints were seen in: the picture, and each joint's position and bone angle.
struct Seen {
    image: std::rc::Rc<RgbaImage>,
    joints: Vec<(Vec2, f32)>,
}

/// The angle of the bone from a joint's parent to it (0 for a joint without a parent).
fn bone_angle(parent: Option<(usize, usize)>, joints: &[Vec2], j: usize) -> f32 {
    parent.map_or(0.0, |(p, _)| (joints[j] - joints[p]).to_angle())
}

/// The angle of the bone a joint's parent hangs from (None where the parent is the root).
fn parent_bone_angle(parent: &[Option<(usize, usize)>], joints: &[Vec2], j: usize) -> Option<f32> {
    let (p, _) = parent[j]?;
    let (q, _) = parent[p]?;
    Some((joints[p] - joints[q]).to_angle())
}

/// Where joint `j` sits on its limb at `joints`: from its parent, and its parent's bone angle.
fn place_on_limb(
    parent: &[Option<(usize, usize)>],
    joints: &[Vec2],
    j: usize,
) -> (Vec2, Option<f32>) {
    (
        parent[j].map_or(Vec2::ZERO, |(p, _)| joints[j] - joints[p]),
        parent_bone_angle(parent, joints, j),
    )
}

/// The tracker between frames: the templates, the joints' recent positions and the order they are
/// sought in. `step` tracks one more frame, so a caller can report progress and stop between
/// frames.
pub struct JointTracker {
    params: TrackParams,
    w_a: f32,
    w_b: f32,
    half: Vec<(i32, i32)>,
    /// The paper's templates: each joint's rectangle in the frame before.
    current: Vec<Template>,
    /// The robust mode's: the reference frame and the last frame each joint was seen in, with
    /// where it was and its bone's angle then, so templates can be cut turned with the limb.
    reference: Seen,
    last: Vec<(Vec2, f32)>,
    last_image: Vec<std::rc::Rc<RgbaImage>>,
    /// Where each joint last sat on its limb (from its parent), the angle of its parent's bone
    /// then (None where the parent is the root), and for how many frames since it has been
    /// hidden.
    last_rel: Vec<Vec2>,
    last_turn: Vec<Option<f32>>,
    /// Each joint's bone length in the reference frame (0 for the root), and the figure's size
    /// now against then (its bones' total length), last frame.
    rest_length: Vec<f32>,
    scale: f32,
    hidden: Vec<u32>,
    /// A running mean of each joint's colour cost while it is seen.
    typical: Vec<f32>,
    /// The same of its limb strip's fit.
    strip_typical: Vec<f32>,
    /// How well each joint's limb end usually fits (as `strip_typical`).
    tip_typical: Vec<f32>,
    /// How well each joint's template has been fitting since the first frame (infinite before
    /// any), for `UNSURE`.
    settled: Vec<f32>,
    /// Frames in a row each joint has been held by `UNSURE`.
    unsure: Vec<u32>,
    /// Whether each joint was marked on the figure (not on a plain backdrop), so that it is
    /// sought only on the figure.
    on_figure: Vec<bool>,
    /// The robust mode's strip along each joint's bone as first seen (None for the root and
    /// bones too short), to find the bone's angle before the joint is sought.
    limbs: Vec<Option<Limb>>,
    /// For a joint at a limb's end (no bone hangs from it), how the limb ends there.
    tips: Vec<Option<Tip>>,
    order: Vec<usize>,
    parent: Vec<Option<(usize, usize)>>,
    history: Vec<Vec<Vec2>>,
}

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
fn nearest_likeness(
    predicted: Vec2,
    wide: i32,
    limit: f32,
    near: Option<(f32, (i32, i32))>,
    colour_at: impl Fn((i32, i32), f32) -> f32,
) -> Option<(f32, (i32, i32))> {
    let pull = HIDDEN_COST / (wide * wide).max(1) as f32;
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

fn round(p: Vec2) -> (i32, i32) {
    (p.x.round() as i32, p.y.round() as i32)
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
        let n = init.rects.len();
        let r = params.radius as i32;
        let half: Vec<(i32, i32)> = init
            .rects
            .iter()
            .map(|q| {
                (
                    ((q.w - 1.0) / 2.0).floor().max(1.0) as i32,
                    ((q.h - 1.0) / 2.0).floor().max(1.0) as i32,
                )
            })
            .collect();
        let start: Vec<Vec2> = joints.iter().map(|p| Vec2::new(p[0], p[1])).collect();
        let half: Vec<(i32, i32)> = match params.mode {
            Mode::Paper => half,
            Mode::Robust | Mode::Figure => (0..n)
                .map(|j| grown(reference, round(start[j]), half[j]))
                .collect(),
        };
        let current: Vec<Template> = (0..n)
            .map(|j| Template::cut(reference, round(start[j]), half[j]))
            .collect();
        // Parents first, so a joint can be predicted from where its parent has just been found,
        // from the figure's hub out: the joint every other one hangs from is then the one least
        // likely to be hidden or leave the picture (a head rising out of the top took every
        // joint with it when the tree began there).
        let starts = crate::rig::tree::hub_first(n, &init.bones);
        let tree = crate::rig::tree::walk(n, &init.bones, starts);
        let history: Vec<Vec<Vec2>> = start.iter().map(|&p| vec![p]).collect();
        let seen: Vec<(Vec2, f32)> = (0..n)
            .map(|j| (start[j], bone_angle(tree.parent[j], &start, j)))
            .collect();
        let places: Vec<_> = (0..n)
            .map(|j| place_on_limb(&tree.parent, &start, j))
            .collect();
        let image = std::rc::Rc::new(reference.clone());
        let figure = plain_border(reference)
            .then(|| key_out(reference, border_colour(reference), FIGURE_TOLERANCE));
        let on_figure = start
            .iter()
            .map(|p| {
                let (x, y) = round(*p);
                figure
                    .as_ref()
                    .is_some_and(|m| m.at(i64::from(x), i64::from(y)))
            })
            .collect();
        let limbs = (0..n)
            .map(|j| match (params.mode, tree.parent[j]) {
                (Mode::Robust, Some((p, _))) => {
                    let across = half[j].0.max(half[j].1) as f32;
                    Limb::cut(reference, start[p], start[j], across)
                }
                _ => None,
            })
            .collect();
        let tips = (0..n)
            .map(|j| match (params.mode, tree.parent[j]) {
                (Mode::Robust, Some((p, _)))
                    if !tree.parent.iter().any(|q| q.is_some_and(|q| q.0 == j)) =>
                {
                    let across = half[j].0.min(half[j].1) as f32 / 2.0;
                    Tip::cut(reference, start[p], start[j], across)
                }
                _ => None,
            })
            .collect();
        Ok(JointTracker {
            limbs,
            tips,
            on_figure,
            params,
            w_a: 1.0 / (255.0f32 * 255.0),
            w_b: 1.0 / (r * r) as f32,
            half,
            current,
            reference: Seen {
                image: image.clone(),
                joints: seen.clone(),
            },
            last_rel: places.iter().map(|p| p.0).collect(),
            last_turn: places.iter().map(|p| p.1).collect(),
            rest_length: (0..n)
                .map(|j| tree.parent[j].map_or(0.0, |(p, _)| start[j].distance(start[p])))
                .collect(),
            scale: 1.0,
            hidden: vec![0; n],
            typical: vec![HIDDEN_COST / REFOUND / 2.0; n],
            strip_typical: vec![STRIP_FOUND_FLOOR / REFOUND; n],
            tip_typical: vec![STRIP_FOUND_FLOOR / REFOUND; n],
            settled: vec![f32::INFINITY; n],
            unsure: vec![0; n],
            last: seen,
            last_image: vec![image; n],
            order: tree.order,
            parent: tree.parent,
            history,
        })
    }

    /// Where joint `j` sits while it cannot be seen: on its limb as last seen, turned with its
    /// parent's bone since (an arm swinging on with a hand hidden keeps its elbow's bend; kept
    /// in the picture's frame, the hand stayed behind as the forearm swung on).
    fn kept_place(&self, j: usize, now: &[Vec2]) -> Option<Vec2> {
        let (p, _) = self.parent[j]?;
        let turn = match (self.last_turn[j], parent_bone_angle(&self.parent, now, j)) {
            (Some(then), Some(angle)) => angle - then,
            _ => 0.0,
        };
        Some(now[p] + Vec2::from_angle(turn).rotate(self.last_rel[j]))
    }

    /// The joints where tracking starts (the reference frame), fully confident.
    pub fn reference(&self) -> TrackedFrame {
        TrackedFrame {
            joints: self
                .history
                .iter()
                .map(|h| h.last().map_or([0.0, 0.0], |p| [p.x, p.y]))
                .collect(),
            confidence: vec![1.0; self.history.len()],
        }
    }

    /// The best match of `template` within `ANCHOR_REACH` of `c` that `allowed` lets through,
    /// with a pull towards `toward` of `share` times the search's, so that where it fits equally
    /// well (along a plain edge, or all over a plain shirt) the joint stays where its limb puts
    /// it, or where it was for a joint without one. Returns the whole pixel step there and the
    /// sub-pixel offset beyond it; None if nothing in reach is allowed.
    fn anchor(
        &self,
        img: &RgbaImage,
        template: &Template,
        c: (i32, i32),
        (toward, share): (Vec2, f32),
        allowed: &dyn Fn((i32, i32)) -> bool,
    ) -> Option<((i32, i32), Vec2)> {
        let reach = ANCHOR_REACH;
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

    /// Finds every joint in the next frame.
    pub fn step(&mut self, img: &RgbaImage) -> TrackedFrame {
        let params = self.params;
        let n = self.history.len();
        let w_a = self.w_a;
        // Over a plain backdrop, a joint is never on it: a match there is a miss, however well
        // a plain template (the inside of a hand) matches a backdrop of a like colour.
        let figure = (params.mode == Mode::Robust && plain_border(img))
            .then(|| key_out(img, border_colour(img), FIGURE_TOLERANCE));
        let on_figure = |c: (i32, i32)| match &figure {
            Some(m) => m.at(i64::from(c.0), i64::from(c.1)),
            None => true,
        };
        let mut now = vec![Vec2::ZERO; n];
        let mut confidence = vec![0.0f32; n];
        let mut colours = vec![0.0f32; n];
        // Each limb strip's fit (0 for a joint without one).
        let mut fits = vec![0.0f32; n];
        let mut tip_fits = vec![f32::INFINITY; n];
        // Joints held at their prediction by `UNSURE`: what they look like there is not theirs.
        let mut held = vec![false; n];
        for &j in &self.order {
            // A joint hidden for a while is sought farther out and with less trust in the
            // prediction, so it is found again when it comes out from behind the other limb.
            let gone = self.hidden[j].min(4);
            let (r, w_b) = if gone > 0 {
                let r = (params.radius as f32 * (1.0 + 0.5 * gone as f32)).min(MAX_RADIUS as f32)
                    as i32;
                (r, 1.0 / ((r * r) as f32 * (1.0 + gone as f32)))
            } else {
                (params.radius as i32, self.w_b)
            };
            let history = &self.history;
            let own = constant_acceleration(&history[j]);
            let predicted = match (params.mode, self.parent[j]) {
                (Mode::Robust, Some((p, _))) => {
                    // The joint moves with its parent, keeping its bone's angle to the parent's
                    // bone and its length (bones change length slowly, so a hidden joint swings
                    // on with its limb): a hip turns with the spine. Where its limb's strip can
                    // tell the bone's angle, the bone also turns on as it has been turning
                    // against its parent's (constant angular acceleration); where nothing can (a
                    // plain strip, a hip inside the shirt), carrying on a turn that a plain
                    // template matched anywhere along only feeds it, and the hips turned up into
                    // the shirt while the figure fell.
                    let rel: Vec<Vec2> = history[j]
                        .iter()
                        .zip(&history[p])
                        .map(|(a, b)| *a - *b)
                        .collect();
                    let turned = |rel: &[Vec2]| match self.limbs[j] {
                        Some(_) => swing_on(rel),
                        None => rel.last().copied().unwrap_or_default(),
                    };
                    let swing = match self.parent[p] {
                        Some((q, _)) => {
                            // Each past bone in its parent bone's frame, and back into the
                            // parent bone's frame now.
                            let relative: Vec<Vec2> = rel
                                .iter()
                                .zip(history[p].iter().zip(&history[q]))
                                .map(|(r, (a, b))| {
                                    Vec2::from_angle(-(*a - *b).to_angle()).rotate(*r)
                                })
                                .collect();
                            Vec2::from_angle((now[p] - now[q]).to_angle()).rotate(turned(&relative))
                        }
                        None => turned(&rel),
                    };
                    // Its length drawn a little back towards the bone's first length (times
                    // the figure's scale since): a plain joint (a knee in plain trousers) would
                    // otherwise slide along its limb a little every frame and never come back.
                    let length = swing.length();
                    let goal = self.scale * self.rest_length[j];
                    now[p] + swing.normalize_or_zero() * (length + LENGTH_RETURN * (goal - length))
                }
                _ => own,
            };
            // The bone's angle from its strip: the joint is then sought about the end of the
            // bone laid there. The span searched takes in the bone as it was last frame (a swing
            // that stops or turns back) and the radius beyond, or `MIN_SPAN` beyond if more (a
            // limb that sets off fast, a punch from rest).
            let mut swept = None;
            // Whether the limb was found again far from where the bone was: what the joint
            // last looked like is then the lost place's look.
            let mut refound = false;
            let predicted = match (self.parent[j], &self.limbs[j]) {
                (Some((p, _)), Some(limb)) => {
                    let rel = predicted - now[p];
                    let mut length = rel.length();
                    let turn = Vec2::from_angle(self.last_rel[j].to_angle()).angle_to(rel);
                    let mut span = turn.abs() + (r as f32 / length.max(1.0)).max(MIN_SPAN);
                    let (mut a, fit) =
                        limb.best_angle(img, now[p], rel.to_angle(), length, span, w_a);
                    fits[j] = fit;
                    let usual = self.strip_typical[j];
                    if fit > (STRIP_LOST * usual).max(STRIP_LOST_FLOOR) {
                        // The limb looks like itself at no angle near: its bone may have lost
                        // its angle and length (a head that left the picture came back tilted
                        // and short, and its template, turned with it, fitted the round of the
                        // hair). Sought all round at its own length, it is kept where it fits
                        // as well as it usually does.
                        let own = self.scale * self.rest_length[j];
                        let full = std::f32::consts::PI;
                        let (b, again) =
                            limb.best_angle(img, now[p], rel.to_angle(), own, full, w_a);
                        if again <= (REFOUND * usual).max(STRIP_FOUND_FLOOR) {
                            (a, length, span) = (b, own, full);
                            fits[j] = again;
                            refound = true;
                        }
                    }
                    swept = Some((now[p], rel, span));
                    // The limb's end read for the bone's length, believed where it looks as it
                    // usually does, clearly better than at the predicted length, and within the
                    // lengths a limb of the figure's scale takes. Not for a limb just found
                    // again: that is laid at its own length, the one its look was found at.
                    if let Some(tip) = self.tips[j].as_ref().filter(|_| !refound) {
                        let (l, fit, there) =
                            tip.best_length(img, now[p], Vec2::from_angle(a), length, w_a);
                        tip_fits[j] = fit;
                        let goal = self.scale * self.rest_length[j];
                        if fit <= (REFOUND * self.tip_typical[j]).max(STRIP_FOUND_FLOOR)
                            && fit < TIP_BETTER * there
                            && (TIP_RANGE.0 * goal..=TIP_RANGE.1 * goal).contains(&l)
                        {
                            // The strip laid at the new length may line up at another angle (a
                            // head back in the picture, its strip sought at the lost length).
                            if (l - length).abs() > LENGTH_SLACK {
                                (a, fits[j]) = limb.best_angle(img, now[p], a, l, span, w_a);
                            }
                            length = l;
                        }
                        // Where the strip or the end fits worse than usual, the bone's angle and
                        // length are sought together too, and taken where both fit clearly
                        // better than as laid and the end fits as it usually does.
                        let here_end = tip.fit(img, now[p], Vec2::from_angle(a), length, w_a);
                        let here = fits[j] + here_end;
                        if fits[j] > LAY_OFF * usual || here_end > LAY_OFF * self.tip_typical[j] {
                            let range = (TIP_RANGE.0 * goal, TIP_RANGE.1 * goal);
                            let end_ok = (REFOUND * self.tip_typical[j]).max(LAY_END_FLOOR);
                            let (angle, limit) = (rel.to_angle(), LAY_BETTER * here);
                            let laid = limb::lay_leaf(
                                limb,
                                tip,
                                img,
                                now[p],
                                (angle, length, span),
                                range,
                                w_a,
                                limit,
                            );
                            if let Some(laid) = laid.filter(|l| l.end <= end_ok) {
                                (a, length) = (laid.angle, laid.length);
                                (fits[j], tip_fits[j]) = (laid.strip, laid.end);
                            }
                        }
                    }
                    now[p] + Vec2::from_angle(a) * length
                }
                _ => predicted,
            };
            let template = match params.mode {
                Mode::Paper => self.current[j].clone(),
                Mode::Robust | Mode::Figure => {
                    // Both templates turned to the bone's predicted angle.
                    let angle =
                        self.parent[j].map_or(0.0, |(p, _)| (predicted - now[p]).to_angle());
                    let (c0, a0) = self.reference.joints[j];
                    let (c1, a1) = self.last[j];
                    let half = self.half[j];
                    let first = Template::cut_turned(&self.reference.image, c0, half, angle - a0);
                    if refound {
                        first
                    } else {
                        let recent =
                            Template::cut_turned(&self.last_image[j], c1, half, angle - a1);
                        first.mix(&recent, FIRST_WEIGHT)
                    }
                }
            };
            // Robust mode: a joint with a parent is sought only at a distance from it within
            // `LENGTH_BAND` of its bone's last length (bones change length slowly: a joint that
            // jumps off its bone has matched another part of the limb, a leg crossing the other).
            let bone = match (params.mode, self.parent[j]) {
                // (Or, for a limb just found again, of the bone laid there.)
                (Mode::Robust, Some((p, _))) if refound => Some((now[p], predicted - now[p])),
                (Mode::Robust, Some((p, _))) => Some((now[p], self.last_rel[j])),
                _ => None,
            };
            let on_bone = |c: (i32, i32)| {
                bone.is_none_or(|(p, rel)| {
                    let length = rel.length();
                    let d = Vec2::new(c.0 as f32, c.1 as f32).distance(p);
                    (d - length).abs() <= (LENGTH_BAND * length).max(LENGTH_SLACK)
                })
            };
            let allowed = |c: (i32, i32)| (!self.on_figure[j] || on_figure(c)) && on_bone(c);
            // A joint is not sought more than the radius off the picture: out there nothing can
            // be matched, and a motion carried on (a figure jumping out of the top) would run
            // away by thousands of pixels and take its limbs with it.
            let margin = r as f32;
            let predicted = predicted.clamp(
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
            // A match much worse than the joint usually gives may be the limb's edge reached
            // from a prediction that lags (the first frame, a swing turning back): look again.
            let poor = best.1 > (POOR * self.typical[j]).max(POOR_FLOOR);
            if params.mode == Mode::Robust && (best.1 > HIDDEN_COST || poor) {
                // Nothing near the prediction looks like the joint as well as it usually does. If
                // something farther out (up to twice the radius) does, and better than the match,
                // the prediction was wrong (a sudden move), not the joint hidden.
                // Of the places that look like it, the nearest wins, by a pull that is worth the
                // hidden cost at the edge of the wider search: a head's top edge, slightly redrawn,
                // is not swapped for the like edge of its visor 46 px away.
                let wide = (2 * r).min(MAX_RADIUS as i32);
                let limit = HIDDEN_COST.min(REFOUND * self.typical[j]).min(best.1);
                // A joint with a limb is not looked for past the turn its strip was sought
                // over: out there its bone would swing further in a frame than any limb was
                // expected to (a shoulder whose look has changed, taken for the other one).
                let in_sweep = |c: (i32, i32)| {
                    swept.is_none_or(|(p, rel, span): (Vec2, Vec2, f32)| {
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
                let near = (best.1 <= HIDDEN_COST).then_some((best.1, best.2));
                if let Some((colour, c)) = nearest_likeness(predicted, wide, limit, near, colour_at)
                {
                    best = (colour + geometric(c), colour, c);
                }
            }
            let (_, colour, mut c) = best;
            let mut found = Vec2::new(c.0 as f32, c.1 as f32);
            if params.mode == Mode::Robust && colour <= HIDDEN_COST {
                // Drift correction: the reference template alone, close to the match, turned to
                // the bone's angle there (the predicted angle turned it wrong when the
                // prediction was off), a few times over while the match still moves.
                let (c0, a0) = self.reference.joints[j];
                // Towards where its parent and bone put it, or for the root where it was (its
                // prediction is only its motion carried on, which overshoots where it turns
                // back). Pulled towards where it was, a joint on a moving figure is held back:
                // a hip without a strip lagged the falling figure by the anchor's reach a frame.
                let toward = match (self.parent[j], self.history[j].last()) {
                    (None, Some(&last)) => (last, ANCHOR_PULL),
                    _ => (predicted, LIMB_PULL),
                };
                for _ in 0..ANCHOR_ROUNDS {
                    let angle = self.parent[j].map_or(0.0, |(p, _)| {
                        (Vec2::new(c.0 as f32, c.1 as f32) - now[p]).to_angle()
                    });
                    let first =
                        Template::cut_turned(&self.reference.image, c0, self.half[j], angle - a0);
                    let Some((moved, sub)) = self.anchor(img, &first, c, toward, &allowed) else {
                        break;
                    };
                    c = (c.0 + moved.0, c.1 + moved.1);
                    found = Vec2::new(c.0 as f32, c.1 as f32) + sub;
                    if moved == (0, 0) {
                        break;
                    }
                }
            } else if params.mode == Mode::Robust {
                // Hidden (another limb is in front): it keeps its place on the limb as last
                // seen, moving and turning with its parent (extrapolating its swing runs away).
                found = self.kept_place(j, &now).unwrap_or(predicted);
            }
            // A joint whose place nothing but its template tells (no strip) and whose template
            // fits far worse than it has been fitting is partly covered (a hand over a hip): what
            // still shows of it fits best off its place, so it keeps the place its parent and
            // bone predict, and what it looks like there is not taken as its look.
            let unsure_at = |k: f32| {
                params.mode == Mode::Robust
                    && colour <= HIDDEN_COST
                    && colour > (k * self.settled[j]).max(UNSURE_FLOOR)
                    && self.unsure[j] < UNSURE_FRAMES
            };
            let unsure = self.parent[j].is_some() && self.limbs[j].is_none() && unsure_at(UNSURE);
            // The same at a limb's end whose end does not look like itself either (a hand over
            // the thigh, the backdrop round it now the trousers): its template slides up the
            // forearm to where the skin still meets the backdrop, so it keeps its bone's
            // predicted length, at the angle it matched at.
            let end_unsure = !refound
                && self.tips[j].is_some()
                && tip_fits[j] > (REFOUND * self.tip_typical[j]).max(STRIP_FOUND_FLOOR)
                && unsure_at(END_UNSURE);
            if unsure {
                found = predicted;
                self.unsure[j] += 1;
                held[j] = true;
            } else if let (true, Some((p, _))) = (end_unsure, self.parent[j]) {
                let length = predicted.distance(now[p]);
                found = now[p] + (found - now[p]).normalize_or_zero() * length;
                self.unsure[j] += 1;
                held[j] = true;
            } else if colour <= HIDDEN_COST {
                // Held as long as it may be, it takes the match, and how it fits there as usual.
                // A match far worse than the settled fit does not count towards it: a hand
                // sliding over a hip a little more each frame raised it as fast as the cost
                // rose, and the hip was never held.
                let fresh = !self.settled[j].is_finite() || self.unsure[j] >= UNSURE_FRAMES;
                if fresh {
                    self.settled[j] = colour;
                } else if colour <= STRIP_LOST * self.settled[j] {
                    self.settled[j] += TYPICAL_RATE * (colour - self.settled[j]);
                }
                self.unsure[j] = 0;
            }
            confidence[j] = (-colour / CONFIDENCE_SCALE).exp();
            colours[j] = colour;
            now[j] = found;
            if held[j] {
                // Where it is held is where it sits on its limb if it is hidden next.
                (self.last_rel[j], self.last_turn[j]) = place_on_limb(&self.parent, &now, j);
            }
        }
        for (history, &p) in self.history.iter_mut().zip(&now) {
            history.push(p);
            if history.len() > 3 {
                history.remove(0);
            }
        }
        let total: f32 = self.rest_length.iter().sum();
        if total > 0.0 {
            let now_total: f32 = (0..n)
                .filter_map(|j| self.parent[j].map(|(p, _)| now[j].distance(now[p])))
                .sum();
            self.scale = now_total / total;
        }
        let image = std::rc::Rc::new(img.clone());
        for j in 0..n {
            // The template for the next frame: this match (paper), or, in robust mode, the last
            // frame the joint was seen in (kept while it is hidden).
            match params.mode {
                Mode::Paper => self.current[j] = Template::cut(img, round(now[j]), self.half[j]),
                Mode::Robust if held[j] => {}
                Mode::Robust if confidence[j] > (-HIDDEN_COST / CONFIDENCE_SCALE).exp() => {
                    self.last[j] = (now[j], bone_angle(self.parent[j], &now, j));
                    self.last_image[j] = image.clone();
                    (self.last_rel[j], self.last_turn[j]) = place_on_limb(&self.parent, &now, j);
                    self.hidden[j] = 0;
                    self.typical[j] += TYPICAL_RATE * (colours[j] - self.typical[j]);
                    learn_fit(&mut self.strip_typical[j], fits[j]);
                    learn_fit(&mut self.tip_typical[j], tip_fits[j]);
                }
                Mode::Robust | Mode::Figure => self.hidden[j] += 1,
            }
        }
        TrackedFrame {
            joints: now.iter().map(|p| [p.x, p.y]).collect(),
            confidence,
        }
    }
}

/// A tracker of either kind: joint by joint (the paper's and the robust mode) or the whole
/// figure at once.
pub enum Tracker {
    Joints(Box<JointTracker>),
    Figure(Box<FigureTracker>),
}

impl Tracker {
    /// Starts at the first of `frames`, whose joints are the centres of `init`'s rectangles
    /// (checked against the frame). The figure mode reads the backdrop from all of `frames`.
    pub fn new(
        frames: &[RgbaImage],
        init: &Init,
        params: TrackParams,
    ) -> Result<Self, CaptureError> {
        let Some(first) = frames.first() else {
            return Err(CaptureError::Track("there are no frames to track".into()));
        };
        let (w, h) = first.dimensions();
        init.validate(w, h)?;
        let joints: Vec<[f32; 2]> = init.rects.iter().map(|q| [q.x, q.y]).collect();
        Self::resume(frames, 0, init, &joints, params)
    }

    /// Starts again at frame `from` of `frames`, where the joints are known to be at `joints`
    /// (a correction).
    pub fn resume(
        frames: &[RgbaImage],
        from: usize,
        init: &Init,
        joints: &[[f32; 2]],
        params: TrackParams,
    ) -> Result<Self, CaptureError> {
        let Some(reference) = frames.get(from) else {
            return Err(CaptureError::Track(format!(
                "frame {from} is not in the {}-frame sequence",
                frames.len()
            )));
        };
        check_start(reference, init, joints, params.radius)?;
        match params.mode {
            Mode::Figure => {
                let figure = FigureParams {
                    radius: params.radius as f32,
                    ..params.figure
                };
                Ok(Tracker::Figure(Box::new(FigureTracker::new(
                    reference, init, joints, figure, frames,
                )?)))
            }
            _ => Ok(Tracker::Joints(Box::new(JointTracker::resume(
                reference, init, joints, params,
            )?))),
        }
    }

    pub fn reference(&self) -> TrackedFrame {
        match self {
            Tracker::Joints(t) => t.reference(),
            Tracker::Figure(t) => t.reference(),
        }
    }

    /// What the figure mode took the backdrop to be (none for the joint modes).
    pub fn backdrop(&self) -> Option<BackdropSeen> {
        match self {
            Tracker::Joints(_) => None,
            Tracker::Figure(t) => Some(t.backdrop()),
        }
    }

    pub fn step(&mut self, img: &RgbaImage) -> TrackedFrame {
        match self {
            Tracker::Joints(t) => t.step(img),
            Tracker::Figure(t) => t.step(img),
        }
    }
}

/// Checks the radius, and the joints a tracker starts from against the reference frame.
fn check_start(
    reference: &RgbaImage,
    init: &Init,
    joints: &[[f32; 2]],
    radius: u32,
) -> Result<(), CaptureError> {
    if !(1..=MAX_RADIUS).contains(&radius) {
        return Err(CaptureError::Track(format!(
            "the search radius must be 1 to {MAX_RADIUS} pixels, got {radius}"
        )));
    }
    let n = init.rects.len();
    let (w, h) = reference.dimensions();
    let inside = |p: &[f32; 2]| {
        p.iter().all(|v| v.is_finite())
            && (0.0..w as f32).contains(&p[0])
            && (0.0..h as f32).contains(&p[1])
    };
    if joints.len() != n || !joints.iter().all(inside) {
        return Err(CaptureError::Track(format!(
            "a frame to track from needs {n} joints inside its {w}×{h} picture"
        )));
    }
    if let Some(k) = init
        .bones
        .iter()
        .position(|&[a, b]| a >= n || b >= n || a == b)
    {
        return Err(CaptureError::Init(format!(
            "bone {k} does not join two of the {n} rectangles"
        )));
    }
    Ok(())
}

fn same_size(frames: &[RgbaImage]) -> Result<(), CaptureError> {
    let Some(first) = frames.first() else {
        return Err(CaptureError::Track("there are no frames to track".into()));
    };
    if frames.iter().any(|f| f.dimensions() != first.dimensions()) {
        return Err(CaptureError::Track(
            "the frames are not all one size".into(),
        ));
    }
    Ok(())
}

/// Refuses a sequence of fewer than two frames: tracking follows the joints from frame to frame.
pub fn enough_frames(count: usize) -> Result<(), CaptureError> {
    if count < 2 {
        return Err(CaptureError::Track(format!(
            "the sequence has {count} frame{}: tracking follows the joints from frame to frame, \
             so it needs two or more",
            if count == 1 { "" } else { "s" }
        )));
    }
    Ok(())
}

/// Tracks every joint of `init` through `frames` (the first frame is where the rectangles are).
pub fn track(
    frames: &[RgbaImage],
    init: &Init,
    params: TrackParams,
) -> Result<Track, CaptureError> {
    same_size(frames)?;
    enough_frames(frames.len())?;
    let mut tracker = Tracker::new(frames, init, params)?;
    let mut out = vec![tracker.reference()];
    out.extend(frames[1..].iter().map(|img| tracker.step(img)));
    Ok(Track {
        frames: out,
        backdrop: tracker.backdrop(),
    })
}

/// A correction (§4.1, last paragraph): frame `from` of `track` has its joints moved to `joints`;
/// the frames before it stay, it becomes the new reference and every later frame is tracked again.
pub fn track_from(
    frames: &[RgbaImage],
    init: &Init,
    track: &Track,
    from: usize,
    joints: &[[f32; 2]],
    params: TrackParams,
) -> Result<Track, CaptureError> {
    same_size(frames)?;
    if from >= frames.len() || from > track.frames.len() {
        return Err(CaptureError::Track(format!(
            "frame {from} is not in the {}-frame sequence",
            frames.len()
        )));
    }
    let kept = &track.frames[..from];
    let mut tracker = Tracker::resume(frames, from, init, joints, params)?;
    let mut out = kept.to_vec();
    out.push(tracker.reference());
    out.extend(frames[from + 1..].iter().map(|img| tracker.step(img)));
    Ok(Track {
        frames: out,
        backdrop: tracker.backdrop(),
    })
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::capture::Rect;
    use crate::geom::segment_distance_f32 as segment_distance;

    #[test]
    fn the_colour_cost_is_the_weighted_mean_squared_difference_inside_at_edges_and_sparse() {
        // A busy picture with alpha that varies (the fourth lane must not count).
        let img = RgbaImage::from_fn(40, 30, |x, y| {
            image::Rgba([
                (x * 37 % 251) as u8,
                (y * 53 % 241) as u8,
                ((x * y) % 199) as u8,
                (x * 11 % 256) as u8,
            ])
        });
        let other = RgbaImage::from_fn(40, 30, |x, y| {
            image::Rgba([(x * 7) as u8, (y * 5) as u8, 90, 255])
        });
        // Written out: every `stride`-th pixel of the rectangle, the edge repeated outside.
        let expected = |t: &Template, centre: (i32, i32), stride: usize| {
            let (hw, hh) = t.half;
            let (mut sum, mut count) = (0.0f64, 0usize);
            for dy in (-hh..=hh).step_by(stride) {
                for dx in (-hw..=hw).step_by(stride) {
                    let k = ((dy + hh) * (2 * hw + 1) + dx + hw) as usize;
                    let p = pixels::at(&img, centre.0 + dx, centre.1 + dy);
                    let w = f64::from(t.weight[k]);
                    sum += (0..3)
                        .map(|c| w * f64::from(p[c] - t.rgb[k][c]).powi(2))
                        .sum::<f64>();
                    count += 1;
                }
            }
            sum / (3.0 * count as f64)
        };
        for (half, stride) in [((3, 2), 1), ((12, 11), 2)] {
            let plain = Template::cut(&other, (20, 15), half);
            let weighted = Template::cut_turned(&other, Vec2::new(20.0, 15.0), half, 0.3);
            for t in [&plain, &weighted] {
                for centre in [(20, 15), (1, 2), (38, 28), (-3, 15), (20, 40)] {
                    let got = f64::from(t.distance(&img, centre, f32::INFINITY));
                    let want = expected(t, centre, stride);
                    assert!(
                        (got - want).abs() <= 1e-4 * want,
                        "{got} {want} at {centre:?}"
                    );
                    // Past a limit it gives up; under it, it does not.
                    assert_eq!(t.distance(&img, centre, (want * 0.5) as f32), f32::INFINITY);
                    assert!(t.distance(&img, centre, (want * 1.01) as f32).is_finite());
                }
            }
        }
    }

    /// A two-bone arm on a striped background swinging over `n` frames: a red shoulder, a green
    /// elbow and a blue hand, each a disc of radius 7 with a dark ring, joined by grey bars. Returns
    /// the frames and the true joint positions.
    pub(crate) fn swinging_arm(n: usize) -> (Vec<RgbaImage>, Vec<[Vec2; 3]>) {
        let (w, h) = (200u32, 160u32);
        let mut frames = Vec::new();
        let mut truth = Vec::new();
        for t in 0..n {
            let s = t as f32 / n as f32;
            let shoulder = Vec2::new(60.0 + 20.0 * s, 80.0);
            let a1 = -0.6 + 1.2 * s;
            let elbow = shoulder + Vec2::from_angle(a1) * 55.0;
            let hand = elbow + Vec2::from_angle(a1 + 0.9 - 1.4 * s) * 45.0;
            let joints = [shoulder, elbow, hand];
            let colours = [[220u8, 40, 40], [40, 200, 60], [40, 60, 220]];
            let img = RgbaImage::from_fn(w, h, |x, y| {
                let p = Vec2::new(x as f32, y as f32);
                for (k, c) in joints.iter().enumerate() {
                    let d = p.distance(*c);
                    if d < 5.0 {
                        let [r, g, b] = colours[k];
                        return image::Rgba([r, g, b, 255]);
                    }
                    if d < 7.0 {
                        return image::Rgba([30, 30, 30, 255]);
                    }
                }
                for (a, b) in [(shoulder, elbow), (elbow, hand)] {
                    if segment_distance(p, a, b) < 4.0 {
                        return image::Rgba([150, 150, 150, 255]);
                    }
                }
                let stripe = if (x / 10 + y / 10) % 2 == 0 { 235 } else { 215 };
                image::Rgba([stripe, stripe, 200, 255])
            });
            frames.push(img);
            truth.push(joints);
        }
        (frames, truth)
    }

    pub(crate) fn arm_init(truth: &[Vec2; 3]) -> Init {
        squares(truth, &[[0, 1], [1, 2]])
    }

    /// 15 px squares on `joints`, joined by `bones`.
    pub(crate) fn squares(joints: &[Vec2], bones: &[[usize; 2]]) -> Init {
        Init {
            rects: joints
                .iter()
                .map(|p| Rect::square(p.x, p.y, 15.0))
                .collect(),
            bones: bones.to_vec(),
        }
    }

    /// The robust mode at `radius`.
    fn robust(radius: u32) -> TrackParams {
        TrackParams {
            radius,
            mode: Mode::Robust,
            ..TrackParams::default()
        }
    }

    fn errors(track: &Track, truth: &[[Vec2; 3]]) -> Vec<f32> {
        track
            .frames
            .iter()
            .zip(truth)
            .flat_map(|(f, t)| {
                f.joints
                    .iter()
                    .zip(t)
                    .map(|(j, g)| Vec2::new(j[0], j[1]).distance(*g))
            })
            .collect()
    }

    #[test]
    fn the_wider_look_takes_the_nearest_likeness_not_the_best_far_off() {
        // The robot's run: its head's top edge, slightly redrawn, matches at 0.003 six pixels
        // from the prediction; the like edge of its visor matches better, 0.0015, 46 px away.
        let predicted = Vec2::new(100.0, 50.0);
        let near = (106, 50);
        let visor = (100, 96);
        let cost = |near_cost: f32| {
            move |c: (i32, i32), _bound: f32| match c {
                c if c == near => near_cost,
                c if c == visor => 0.0015,
                _ => 1.0,
            }
        };
        let found = nearest_likeness(predicted, 48, 0.004, None, cost(0.003));
        assert_eq!(found, Some((0.003, near)));
        // Without a near likeness the far one is the joint (a sudden move), and nothing under
        // the limit is no find at all (the joint is hidden).
        assert_eq!(
            nearest_likeness(predicted, 48, 0.004, None, cost(0.02)),
            Some((0.0015, visor))
        );
        assert_eq!(
            nearest_likeness(predicted, 48, 0.001, None, cost(0.02)),
            None
        );
        // Nothing past the wider disc is looked at.
        assert_eq!(
            nearest_likeness(predicted, 40, 0.004, None, cost(0.02)),
            None
        );
        // The first look's match, 1.5 times worse than usual beside the prediction, stands
        // against the better one 46 px off, whose pull is worth more than the difference; one
        // as good 10 px off beats it.
        let first = Some((0.02, (101, 50)));
        assert_eq!(
            nearest_likeness(predicted, 48, 0.03, first, cost(1.0)),
            None
        );
        let close = |c: (i32, i32), _bound: f32| if c == (100, 60) { 0.0015 } else { 1.0 };
        assert_eq!(
            nearest_likeness(predicted, 48, 0.03, first, close),
            Some((0.0015, (100, 60)))
        );
    }

    #[test]
    fn the_wider_look_does_not_swing_a_bone_past_its_strips_sweep() {
        // A root (red) and a child (green), joined by a grey bar 40 px long. From frame 1 the
        // child's colours change (a poor match where it is) and a like part (the child as it
        // was, a stub of bar on its left) stands 40 px above the root: 57 px from the child,
        // inside the wider look, on the bone's length but 90° round from it.
        let (root, child, like) = (
            Vec2::new(60.0, 100.0),
            Vec2::new(100.0, 100.0),
            Vec2::new(60.0, 60.0),
        );
        let frame = |changed: bool| {
            RgbaImage::from_fn(180, 160, |x, y| {
                let p = Vec2::new(x as f32, y as f32);
                let disc = |c: Vec2, colour: [u8; 3]| {
                    let d = p.distance(c);
                    (d < 5.0)
                        .then_some(colour)
                        .or((d < 7.0).then_some([30, 30, 30]))
                };
                let bar = |a: Vec2, b: Vec2| {
                    p.y >= a.y - 3.0 && p.y <= a.y + 3.0 && p.x >= a.x && p.x <= b.x
                };
                let green = if changed {
                    [200, 200, 60]
                } else {
                    [40, 200, 60]
                };
                let c = disc(root, [220, 40, 40])
                    .or(disc(child, green))
                    .or(changed.then(|| disc(like, [40, 200, 60])).flatten())
                    .or(
                        (bar(root, child) || (changed && bar(like - Vec2::new(20.0, 0.0), like)))
                            .then_some([130, 130, 130]),
                    )
                    .unwrap_or([240, 232, 216]);
                image::Rgba([c[0], c[1], c[2], 255])
            })
        };
        let frames = [frame(false), frame(true), frame(true)];
        let t = track(&frames, &squares(&[root, child], &[[0, 1]]), robust(32)).unwrap();
        for f in &t.frames[1..] {
            let found = Vec2::new(f.joints[1][0], f.joints[1][1]);
            assert!(found.distance(child) < 3.0, "the child went to {found}");
        }
    }

    #[test]
    fn a_joint_nothing_places_moves_with_its_parent_on_a_falling_figure() {
        // A red disc atop a wide plain blue band, and a joint 40 px down inside the band: its
        // strip and its rectangle are plain (it fits anywhere up and down the band), so only its
        // parent and its bone place it. The figure falls 6 px a frame.
        let fall = 6.0;
        let frame = |t: usize| {
            let top = Vec2::new(80.0, 30.0 + fall * t as f32);
            RgbaImage::from_fn(160, 260, |x, y| {
                let p = Vec2::new(x as f32, y as f32);
                let d = p.distance(top);
                let c = if d < 5.0 {
                    [220, 40, 40]
                } else if d < 7.0 {
                    [30, 30, 30]
                } else if (p.x - top.x).abs() < 34.0 && p.y > top.y && p.y < top.y + 140.0 {
                    [60, 90, 200]
                } else {
                    [240, 232, 216]
                };
                image::Rgba([c[0], c[1], c[2], 255])
            })
        };
        let frames: Vec<RgbaImage> = (0..12).map(frame).collect();
        let init = squares(&[Vec2::new(80.0, 30.0), Vec2::new(80.0, 70.0)], &[[0, 1]]);
        let t = track(&frames, &init, robust(24)).unwrap();
        for (k, f) in t.frames.iter().enumerate() {
            let truth = Vec2::new(80.0, 70.0 + fall * k as f32);
            let found = Vec2::new(f.joints[1][0], f.joints[1][1]);
            assert!(
                found.distance(truth) < 2.0,
                "frame {k}: {found}, not {truth}"
            );
        }
    }

    /// A neck (red) with a body below it ending in a hip (blue) and a round head above it (skin,
    /// outlined, with a dark crown at its top, the joint), standing still; and where a head that
    /// left the top of the picture came back: its bone tilted by 0.6 rad and a fifth short, 30 px
    /// from the crown, past the search radius and the strip's sweep.
    struct Standing {
        neck: Vec2,
        head: Vec2,
        hip: Vec2,
        crown: Vec2,
        lost: Vec2,
    }

    impl Standing {
        fn new() -> Self {
            let neck = Vec2::new(100.0, 120.0);
            Standing {
                neck,
                head: neck - Vec2::new(0.0, 28.0),
                hip: neck + Vec2::new(0.0, 60.0),
                crown: neck - Vec2::new(0.0, 50.0),
                lost: neck + Vec2::from_angle(-std::f32::consts::FRAC_PI_2 - 0.6) * 40.0,
            }
        }

        /// The colour at `p`, with the head or (`whole` false) without it.
        fn colour(&self, p: Vec2, whole: bool) -> [u8; 3] {
            let h = p.distance(self.head);
            if whole && h < 20.0 && p.y < self.head.y - 12.0 {
                [90, 60, 30]
            } else if whole && h < 20.0 {
                [245, 205, 170]
            } else if whole && h < 22.0 {
                [30, 30, 30]
            } else if p.distance(self.neck) < 6.0 {
                [220, 40, 40]
            } else if p.distance(self.hip) < 6.0 {
                [40, 60, 220]
            } else if (p.x - 100.0).abs() < 5.0 && p.y > self.head.y && p.y < self.hip.y {
                [120, 120, 120]
            } else {
                [240, 232, 216]
            }
        }

        /// The whole figure, or the head out of the picture with the crown's look where the
        /// lost bone ends (as a visor's edge looked like the head's top).
        fn image(&self, whole: bool) -> RgbaImage {
            RgbaImage::from_fn(200, 220, |x, y| {
                let p = Vec2::new(x as f32, y as f32);
                let d = p - self.lost;
                let c = if !whole && d.x.abs() <= 9.0 && d.y.abs() <= 9.0 {
                    self.colour(self.crown + d, true)
                } else {
                    self.colour(p, whole)
                };
                image::Rgba([c[0], c[1], c[2], 255])
            })
        }

        /// A tracker that has followed the standing figure for three frames.
        fn tracked(&self) -> JointTracker {
            let img = self.image(true);
            let init = squares(&[self.neck, self.crown, self.hip], &[[0, 1], [0, 2]]);
            let joints: Vec<[f32; 2]> = init.rects.iter().map(|q| [q.x, q.y]).collect();
            let mut tracker = JointTracker::resume(&img, &init, &joints, robust(24)).unwrap();
            for _ in 0..3 {
                tracker.step(&img);
            }
            tracker
        }

        /// Puts the head's bone where it was lost.
        fn lose(&self, tracker: &mut JointTracker) {
            tracker.history[1] = vec![self.lost; 3];
            tracker.last_rel[1] = self.lost - self.neck;
            tracker.last[1].0 = self.lost;
        }
    }

    #[test]
    fn a_bone_that_has_lost_its_angle_and_length_is_found_again_by_its_strip() {
        let figure = Standing::new();
        let mut tracker = figure.tracked();
        figure.lose(&mut tracker);
        let f = tracker.step(&figure.image(true));
        let found = Vec2::new(f.joints[1][0], f.joints[1][1]);
        let crown = figure.crown;
        assert!(found.distance(crown) < 2.0, "{found}, not {crown}");
    }

    #[test]
    fn a_strip_lost_for_several_frames_is_still_sought_when_its_limb_is_back() {
        // While the head is out of the picture the joint is matched at the crown's look where
        // the lost bone ends (and, once that fits far worse than the crown did, held there at
        // its bone's predicted length, which draws back towards the first length: up to 5 px
        // out), while its strip fits nowhere; then the whole head is back.
        let figure = Standing::new();
        let (whole, gone) = (figure.image(true), figure.image(false));
        let mut tracker = figure.tracked();
        figure.lose(&mut tracker);
        let usual = tracker.strip_typical[1];
        for _ in 0..8 {
            let f = tracker.step(&gone);
            let at = Vec2::new(f.joints[1][0], f.joints[1][1]);
            assert!(
                at.distance(figure.lost) < 6.0,
                "{at}: the joint left the lost bone's end"
            );
        }
        // Its strip's usual fit is still the limb's, so the strip is sought all round as soon
        // as the head is back, and the joint found there.
        assert!(
            tracker.strip_typical[1] < 2.0 * usual,
            "{} from {usual}",
            tracker.strip_typical[1]
        );
        let f = tracker.step(&whole);
        let found = Vec2::new(f.joints[1][0], f.joints[1][1]);
        let crown = figure.crown;
        assert!(found.distance(crown) < 6.0, "{found}, not {crown}");
    }

    #[test]
    fn both_modes_follow_a_swinging_arm_and_robust_is_within_a_pixel_or_two() {
        let (frames, truth) = swinging_arm(30);
        let init = arm_init(&truth[0]);
        for mode in [Mode::Paper, Mode::Robust] {
            let t = track(
                &frames,
                &init,
                TrackParams {
                    radius: 16,
                    mode,
                    ..TrackParams::default()
                },
            )
            .unwrap();
            assert_eq!(t.frames.len(), 30);
            let e = errors(&t, &truth);
            let mean = e.iter().sum::<f32>() / e.len() as f32;
            let worst = e.iter().copied().fold(0.0, f32::max);
            if mode == Mode::Robust {
                assert!(
                    mean < 1.5 && worst < 4.0,
                    "{mode:?}: mean {mean}, worst {worst}"
                );
                let least = t
                    .frames
                    .iter()
                    .flat_map(|f| f.confidence.iter().copied())
                    .fold(1.0f32, f32::min);
                eprintln!("robust: mean {mean} worst {worst} least confidence {least}");
                assert!(least > 0.2, "{least}");
            } else {
                eprintln!("paper: mean {mean} worst {worst}");
                assert!(mean < 4.0, "{mode:?}: mean {mean}, worst {worst}");
            }
        }
    }

    /// A plain arm (one grey, outlined, no marks at its joints) over a plain backdrop, its upper
    /// arm swinging up at 12° a frame for 8 frames and back down, the forearm bending as it goes:
    /// the elbow moves 12 px a frame and turns back at 24 px from where constant motion puts it,
    /// the hand up to 20 px a frame.
    fn plain_arm_turning_back() -> (Vec<RgbaImage>, Vec<[Vec2; 3]>) {
        let shoulder = Vec2::new(70.0, 130.0);
        let mut frames = Vec::new();
        let mut truth = Vec::new();
        for t in 0..17 {
            let up = 8.0 - (t as f32 - 8.0).abs();
            let a1 = -0.3 - up * 12f32.to_radians();
            let elbow = shoulder + Vec2::from_angle(a1) * 60.0;
            let hand = elbow + Vec2::from_angle(a1 + 0.6 - up * 0.05) * 50.0;
            let img = RgbaImage::from_fn(220, 200, |x, y| {
                let p = Vec2::new(x as f32, y as f32);
                let d = [(shoulder, elbow), (elbow, hand)]
                    .iter()
                    .map(|&(a, b)| segment_distance(p, a, b))
                    .fold(f32::INFINITY, f32::min);
                if d < 7.0 {
                    image::Rgba([150, 150, 150, 255])
                } else if d < 9.0 {
                    image::Rgba([40, 40, 40, 255])
                } else {
                    image::Rgba([240, 236, 225, 255])
                }
            });
            frames.push(img);
            truth.push([shoulder, elbow, hand]);
        }
        (frames, truth)
    }

    #[test]
    fn robust_mode_follows_a_plain_arm_that_swings_fast_and_turns_back() {
        let (frames, truth) = plain_arm_turning_back();
        let init = arm_init(&truth[0]);
        let t = track(&frames, &init, TrackParams::default()).unwrap();
        let mut e = errors(&t, &truth);
        e.sort_by(f32::total_cmp);
        let mean = e.iter().sum::<f32>() / e.len() as f32;
        let p95 = e[e.len() * 95 / 100];
        eprintln!("plain arm turning back: mean {mean:.2} px, p95 {p95:.2} px");
        assert!(mean <= 3.0 && p95 <= 8.0, "mean {mean}, p95 {p95}");
    }

    /// A figure standing still over a plain backdrop: a blue shirt from the neck down to the
    /// pelvis, dark shorts below it with the hip inside them (a short bone from the pelvis that
    /// no strip can read, its square at the shirt's hem), a thigh on to the knee; from frame 4 to
    /// 16 a skin-coloured hand rests over the hip's square, covering its outer half. Joints: neck,
    /// pelvis, hip, knee.
    fn hand_over_the_hip() -> (Vec<RgbaImage>, [Vec2; 4]) {
        let (neck, pelvis) = (Vec2::new(100.0, 40.0), Vec2::new(100.0, 130.0));
        let hip = pelvis + Vec2::new(-14.0, 6.0);
        let knee = hip + Vec2::new(-6.0, 60.0);
        let frames = (0..20)
            .map(|t| {
                RgbaImage::from_fn(200, 220, |x, y| {
                    let p = Vec2::new(x as f32, y as f32);
                    let hand =
                        (4..=16).contains(&t) && p.distance(hip + Vec2::new(-8.0, 0.0)) < 9.0;
                    let body = (p.x - 100.0).abs() < 30.0 && (neck.y..hip.y + 10.0).contains(&p.y);
                    let thigh = segment_distance(p, hip, knee) < 10.0;
                    let c = if hand {
                        [245, 205, 170]
                    } else if body && p.y < pelvis.y {
                        [70, 120, 210]
                    } else if body || thigh {
                        [60, 60, 90]
                    } else {
                        [240, 232, 216]
                    };
                    image::Rgba([c[0], c[1], c[2], 255])
                })
            })
            .collect();
        (frames, [neck, pelvis, hip, knee])
    }

    #[test]
    fn a_hip_partly_covered_by_a_hand_keeps_its_place_by_its_parent() {
        // What shows of the hip's square under the hand fits best off the hip; with nothing but
        // its template to place it, the hip is kept where its bone from the pelvis puts it.
        let (frames, truth) = hand_over_the_hip();
        let init = squares(&truth, &[[0, 1], [1, 2], [2, 3]]);
        let t = track(&frames, &init, TrackParams::default()).unwrap();
        let worst = t
            .frames
            .iter()
            .map(|f| Vec2::new(f.joints[2][0], f.joints[2][1]).distance(truth[2]))
            .fold(0.0, f32::max);
        assert!(worst < 2.0, "the hip strayed {worst} px");
    }

    /// A leg over a plain backdrop: a plain grey thigh from the hip down to the knee, a plain blue
    /// shin, outlined, turning a little, and a plain brown shoe past its end; over 12 frames the
    /// shin is seen shortened from 60 px to 40 and back (a squat seen from the front), the shoe
    /// unchanged. Joints: hip, knee, ankle.
    fn shortening_shin() -> (Vec<RgbaImage>, Vec<[Vec2; 3]>) {
        let hip = Vec2::new(100.0, 30.0);
        let knee = hip + Vec2::new(0.0, 60.0);
        let mut frames = Vec::new();
        let mut truth = Vec::new();
        for t in 0..13 {
            let shin = 60.0 - 20.0 * (1.0 - (t as f32 - 6.0).abs() / 6.0);
            let dir = Vec2::from_angle(std::f32::consts::FRAC_PI_2 + 0.02 * t as f32);
            let ankle = knee + dir * shin;
            frames.push(RgbaImage::from_fn(200, 200, |x, y| {
                let p = Vec2::new(x as f32, y as f32);
                let (thigh, leg, shoe) = (
                    segment_distance(p, hip, knee),
                    segment_distance(p, knee, ankle),
                    segment_distance(p, ankle, ankle + dir * 14.0 + dir.perp() * 10.0),
                );
                let c = if shoe < 9.0 {
                    [120, 70, 40]
                } else if leg < 8.0 {
                    [60, 70, 140]
                } else if thigh < 9.0 {
                    [130, 130, 130]
                } else if shoe < 10.0 || leg < 9.0 || thigh < 10.0 {
                    [20, 20, 20]
                } else {
                    [240, 232, 216]
                };
                image::Rgba([c[0], c[1], c[2], 255])
            }));
            truth.push([hip, knee, ankle]);
        }
        (frames, truth)
    }

    #[test]
    fn robust_mode_follows_a_shin_seen_shortened_into_its_shoe() {
        // The ankle's square is half shin, half shoe: it fits all over the plain shoe, and the
        // strip of plain shin lines up at any length, so only how the limb ends tells where the
        // ankle is (the bone kept its length before, and the ankle went 8 px down the shoe).
        let (frames, truth) = shortening_shin();
        let init = arm_init(&truth[0]);
        let t = track(&frames, &init, TrackParams::default()).unwrap();
        let worst = t
            .frames
            .iter()
            .zip(&truth)
            .map(|(f, g)| Vec2::new(f.joints[2][0], f.joints[2][1]).distance(g[2]))
            .fold(0.0, f32::max);
        assert!(worst < 3.0, "the ankle strayed {worst} px");
    }

    #[test]
    fn robust_mode_follows_the_arm_through_a_zoom() {
        // The camera closes in: every frame of the swinging arm magnified about (100, 80), from
        // 1× to 1.4×, so the discs, bars and bones all grow.
        let (base, truth) = swinging_arm(30);
        let centre = Vec2::new(100.0, 80.0);
        let zoom = |t: usize| 1.0 + 0.4 * t as f32 / 29.0;
        let frames: Vec<RgbaImage> = base
            .iter()
            .enumerate()
            .map(|(t, img)| {
                RgbaImage::from_fn(img.width(), img.height(), |x, y| {
                    let p = centre + (Vec2::new(x as f32, y as f32) - centre) / zoom(t);
                    let (px, py) = (p.x.round() as i32, p.y.round() as i32);
                    *img.get_pixel(
                        px.clamp(0, img.width() as i32 - 1) as u32,
                        py.clamp(0, img.height() as i32 - 1) as u32,
                    )
                })
            })
            .collect();
        let truth: Vec<[Vec2; 3]> = truth
            .iter()
            .enumerate()
            .map(|(t, j)| j.map(|p| centre + (p - centre) * zoom(t)))
            .collect();
        let init = arm_init(&truth[0]);
        let t = track(&frames, &init, TrackParams::default()).unwrap();
        let mut e = errors(&t, &truth);
        e.sort_by(f32::total_cmp);
        let mean = e.iter().sum::<f32>() / e.len() as f32;
        let p95 = e[e.len() * 95 / 100];
        eprintln!("zoom: mean {mean} p95 {p95}");
        assert!(mean <= 3.0 && p95 <= 8.0, "mean {mean}, p95 {p95}");
    }

    #[test]
    fn a_correction_becomes_the_reference_and_tracking_recovers_from_it() {
        // The arm jumps 30 px left at frame 15, beyond even the second look (twice the radius).
        let (mut frames, mut truth) = swinging_arm(30);
        for t in 15..30 {
            let old = frames[t].clone();
            frames[t] = RgbaImage::from_fn(old.width(), old.height(), |x, y| {
                *old.get_pixel((x + 30).min(old.width() - 1), y)
            });
            for p in &mut truth[t] {
                p.x -= 30.0;
            }
        }
        let init = arm_init(&truth[0]);
        let params = TrackParams {
            radius: 12,
            ..TrackParams::default()
        };
        let lost = track(&frames, &init, params).unwrap();
        let after = |t: &Track| {
            let e = errors(
                &Track {
                    frames: t.frames[16..].to_vec(),
                    backdrop: None,
                },
                &truth[16..],
            );
            e.iter().sum::<f32>() / e.len() as f32
        };
        assert!(after(&lost) > 10.0, "{}", after(&lost));
        let fixed: Vec<[f32; 2]> = truth[15].iter().map(|p| [p.x, p.y]).collect();
        let mended = track_from(&frames, &init, &lost, 15, &fixed, params).unwrap();
        assert_eq!(mended.frames.len(), 30);
        assert_eq!(mended.frames[..15], lost.frames[..15]);
        assert_eq!(mended.frames[15].joints, fixed);
        assert!(after(&mended) < 2.0, "{}", after(&mended));
        // A correction outside the picture or past the end is refused.
        assert!(track_from(&frames, &init, &lost, 30, &fixed, params).is_err());
        let outside = vec![[-5.0, 3.0]; 3];
        assert!(track_from(&frames, &init, &lost, 4, &outside, params).is_err());
        let mut broken = init.clone();
        broken.bones.push([1, 7]);
        assert!(track_from(&frames, &broken, &lost, 4, &fixed, params).is_err());
    }

    #[test]
    fn bad_rectangles_radii_and_frames_are_refused() {
        let (frames, truth) = swinging_arm(3);
        let mut init = arm_init(&truth[0]);
        assert!(track(
            &frames,
            &init,
            TrackParams {
                radius: 0,
                mode: Mode::Paper,
                ..TrackParams::default()
            }
        )
        .is_err());
        init.rects[0].x = -40.0;
        assert!(track(&frames, &init, TrackParams::default()).is_err());
        let mut init = arm_init(&truth[0]);
        init.bones.push([0, 9]);
        assert!(track(&frames, &init, TrackParams::default()).is_err());
        let mut init = arm_init(&truth[0]);
        init.rects[1] = init.rects[0];
        assert!(track(&frames, &init, TrackParams::default()).is_err());
        assert!(track(&[], &arm_init(&truth[0]), TrackParams::default()).is_err());
    }
}
