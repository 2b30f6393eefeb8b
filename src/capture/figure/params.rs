//! §4.1 The figure tracker's settings, in one struct with defaults, so a script can sweep them
//! (`skelanim track --mode figure --set NAME=VALUE`).

use crate::capture::{parse_setting, setting_error, CaptureError};

/// The settings of the figure tracker, so that a script can sweep them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Params {
    /// Search radius r, pixels: how far from its prediction the figure is sought.
    pub radius: f32,
    /// The colour cost's cap (squared RGB levels).
    pub cap: f32,
    /// What a pixel of the figure no layer explains costs, as a share of the cap, where the
    /// backdrop is not plain.
    pub unexplained: f32,
    /// The pull towards the prediction at r, per sample, as a share of the cap.
    pub pull: f32,
    /// The pull of a bone's length towards its first length, at a tenth off, per sample.
    pub stretch: f32,
    /// How far (radians) a bone is turned beyond its last and predicted angles.
    pub span: f32,
    /// Bone sweeps a frame after the figure is placed, and how far (pixels) the whole figure
    /// is moved again before each sweep after the first.
    pub sweeps: usize,
    pub settle: f32,
    /// A jump in colour this large (RGB levels) between neighbouring pixels is an edge.
    pub edge: f32,
    /// Half-widths are kept within these, pixels.
    pub narrowest: f32,
    pub widest: f32,
    /// The spacing of a layer's samples, pixels, along and across alike.
    pub spacing: f32,
    /// Two chains whose colours are nearer than this (RGB levels) look alike.
    pub alike: f32,
    /// A pixel nearer than this (RGB levels) to a known backdrop is the backdrop's.
    pub backdrop: f32,
    /// The share of the way back to its first length a bone's predicted length is drawn.
    pub length_return: f32,
    /// The coarse searches read every `stride`th sample.
    pub stride: usize,
    /// What a sample of a chain hidden in the reference counts for.
    pub unseen: f32,
    /// What a sample of a chain hidden in the reference costs wherever it lies, a share of the
    /// cap: less than a pixel of the figure left unexplained, more than the backdrop.
    pub blind: f32,

    /// A bone with this many samples or more is judged by its own strip alone.
    pub shows: usize,
    /// A new depth order is taken where it explains the overlap this much better.
    pub reorder: f32,
    /// The shares of the velocity and the acceleration formula 7 carries on (1 and 1 are the
    /// paper's). On the tuning clips the paper's shares ran away: a bone misplaced once was
    /// predicted to turn on faster, and the whole figure spun off.
    pub velocity: f32,
    pub acceleration: f32,
    /// How many starts each frame is fitted from (1–4: the prediction, the last pose, the last
    /// pose moved as predicted, twice the predicted swing); the fit explaining it best is taken.
    pub starts: usize,
    /// A limb showing less than this share of its samples is sought all round.
    pub wide: f32,
    /// The pull towards the prediction grows no more past this many r.
    pub far: f32,
    /// Where the fits from the first two starts end within this (pixels) of each other, the
    /// others are not tried.
    pub agree: f32,
    /// A bone and the one beyond it are sought together on a grid every `pair_coarse` steps
    /// (reading every `pair_coarse`th sample), then every step about the best.
    pub pair_coarse: usize,
    /// A limb hidden in the reference takes its twin's colours (rather than costing the same
    /// wherever it lies).
    pub borrow: bool,
    /// Pixels no layer covers costing over this share of the cap against a known backdrop are
    /// the figure's, unexplained; where they add up to `recover_area` of a limb's last bone
    /// within its reach, the limb is sought again all round (0: never).
    pub recover: f32,
    pub recover_area: f32,
    /// The share of the pull towards where it was a limb sought again so keeps.
    pub recover_pull: f32,
    /// The whole-clip pass (`clip`): each limb's angles on a grid of `whole` cells all round
    /// (0: no pass), and what turning a bone by a radian between frames costs, in caps.
    pub whole: usize,
    pub smooth: f32,
    /// What a limb's path costs a radian² off the frame-by-frame track, a frame, in caps.
    pub anchor: f32,
    /// What a sample hidden in the reference counts for in the whole-clip pass.
    pub guess: f32,
    /// The most a sample costs in the whole-clip pass, a share of the cap, where the backdrop
    /// is known.
    pub ceiling: f32,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            radius: 24.0,
            cap: 3.0 * 48.0 * 48.0,
            unexplained: 0.5,
            pull: 0.1,
            stretch: 0.3,
            span: 0.5,
            sweeps: 2,
            settle: 8.0,
            edge: 28.0,
            narrowest: 1.5,
            widest: 60.0,
            spacing: 2.0,
            alike: 40.0,
            backdrop: 24.0,
            length_return: 0.2,
            reorder: 0.03,
            shows: 30,
            unseen: 0.1,
            blind: 0.3,
            stride: 2,
            velocity: 0.7,
            acceleration: 0.0,
            starts: 4,
            wide: 0.3,
            far: 1.5,
            agree: 2.0,
            pair_coarse: 2,
            borrow: true,
            recover: 0.5,
            recover_area: 0.25,
            recover_pull: 0.1,
            whole: 48,
            smooth: 20.0,
            anchor: 2.0,
            guess: 0.5,
            ceiling: 0.3,
        }
    }
}

impl Params {
    /// Sets one setting from `NAME=VALUE`.
    pub fn set(&mut self, setting: &str) -> Result<(), CaptureError> {
        let (name, v) = parse_setting(setting)?;
        match name {
            "cap" => self.cap = v.max(1.0),
            "unexplained" => self.unexplained = v,
            "pull" => self.pull = v,
            "stretch" => self.stretch = v,
            "span" => self.span = v,
            "sweeps" => self.sweeps = v as usize,
            "settle" => self.settle = v,
            "edge" => self.edge = v,
            "narrowest" => self.narrowest = v.max(0.5),
            "widest" => self.widest = v.max(1.0),
            "spacing" => self.spacing = v.max(0.5),
            "alike" => self.alike = v,
            "backdrop" => self.backdrop = v,
            "length_return" => self.length_return = v,
            "reorder" => self.reorder = v,
            "shows" => self.shows = v as usize,
            "unseen" => self.unseen = v,
            "blind" => self.blind = v,
            "stride" => self.stride = (v as usize).max(1),
            "velocity" => self.velocity = v,
            "acceleration" => self.acceleration = v,
            "starts" => self.starts = (v as usize).clamp(1, 4),
            "wide" => self.wide = v,
            "far" => self.far = v,
            "agree" => self.agree = v,
            "pair_coarse" => self.pair_coarse = (v as usize).max(1),
            "borrow" => self.borrow = v > 0.5,
            "recover" => self.recover = v,
            "recover_area" => self.recover_area = v,
            "recover_pull" => self.recover_pull = v,
            "whole" => self.whole = v as usize,
            "smooth" => self.smooth = v,
            "anchor" => self.anchor = v,
            "guess" => self.guess = v,
            "ceiling" => self.ceiling = v.max(0.01),
            _ => return Err(setting_error(setting)),
        }
        Ok(())
    }
}
