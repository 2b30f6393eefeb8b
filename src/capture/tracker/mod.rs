//! §4.1 Joint tracking (formulas 5–7). Each joint's rectangle is a colour template; in every frame
//! the joint is sought within radius r of where constant acceleration puts it, at the lowest cost
//! `w_a·D_c + w_b·D_g` (`w_a = 1/255²` on the mean squared RGB difference, `w_b = 1/r²` on the
//! squared distance from the prediction).
//!
//! `Mode::Paper` is exactly that, matching against the previous frame, but for one addition in
//! both modes: the prediction is kept within r of the picture (see `search`). `Mode::Robust` (the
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
//! bone put it (`unsure`, in `occlusion`). A limb's end whose template and end both fit far worse than they have
//! been (a hand over the thigh, the backdrop round it now the trousers) keeps its bone's
//! predicted length: its template slid up the plain forearm to where skin still met the
//! backdrop. A hidden joint keeps its bend to its parent's bone.
//!
//! The parts: the settings (`params`), what is kept of each joint and one frame's step
//! (`joints`), the prediction (`predict`), the templates (`template`), the bone laid by its limb
//! (`bone`, `limb`), the search (`search`) and occlusion (`occlusion`). How the robust mode
//! measures on the tool's own characters is in BENCHMARKS.md.

mod bone;
mod joints;
mod limb;
mod occlusion;
mod params;
mod predict;
mod search;
mod template;
#[cfg(test)]
pub(crate) mod tests;

pub use joints::JointTracker;
pub use params::{LimbParams, Params};

use super::figure::{BackdropSeen, FigureTracker, Params as FigureParams};
use super::{CaptureError, Init, Track, TrackedFrame};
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
    /// The robust mode's settings.
    pub robust: Params,
    /// The figure mode's settings (its radius is `radius`).
    pub figure: FigureParams,
}

impl Default for TrackParams {
    fn default() -> Self {
        TrackParams {
            radius: DEFAULT_RADIUS,
            mode: Mode::Robust,
            robust: Params::default(),
            figure: FigureParams::default(),
        }
    }
}

/// The search radius used unless another is asked for: on the sample's clips the robust mode's
/// error falls from r = 16 to r = 24 and hardly beyond, for a little more time (BENCHMARKS.md,
/// "Numbers moved out of the code").
pub const DEFAULT_RADIUS: u32 = 24;
/// Largest search radius accepted.
pub const MAX_RADIUS: u32 = 200;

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

    /// Once every frame is tracked (`frames`, from the reference on, tracked as `track`): the
    /// figure mode chooses each limb's path over the whole clip (`figure::clip`).
    pub fn finish(&mut self, frames: &[RgbaImage], track: &mut [TrackedFrame]) {
        if let Tracker::Figure(t) = self {
            t.settle_clip(frames, track);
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
    // The rectangles' sizes set the templates (their centres are the first frame's joints):
    // each as Init::validate has it, within the picture.
    let side = w.max(h) as f32;
    if let Some(k) = init.rects.iter().position(|r| {
        !(r.w.is_finite()
            && r.h.is_finite()
            && (3.0..=side).contains(&r.w)
            && (3.0..=side).contains(&r.h))
    }) {
        return Err(CaptureError::Init(format!(
            "rectangle {k} must have sides of 3 to {side} pixels"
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
    tracker.finish(frames, &mut out);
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
    tracker.finish(&frames[from..], &mut out[from..]);
    Ok(Track {
        frames: out,
        backdrop: tracker.backdrop(),
    })
}
