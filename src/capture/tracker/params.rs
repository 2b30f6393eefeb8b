//! §4.1 The robust mode's settings, in one struct with defaults, so a script can sweep them
//! (`skelanim track --mode robust --set NAME=VALUE`). What each one decides, and why it is
//! where it is, is said where it is used; how the values were measured is in BENCHMARKS.md.

use crate::capture::{parse_setting, setting_error, CaptureError};

/// The robust mode's settings. The paper's mode has none but the radius (formulas 5–7).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Params {
    /// The share of the first frame's template in the one matched: the first frame's alone
    /// does not follow a turning limb, the last match's alone drifts.
    pub first_weight: f32,
    /// A colour cost (`w_a·D_c`) above this means the joint is hidden: the prediction stands.
    /// Confidence falls off with the colour cost on half this scale.
    pub hidden_cost: f32,
    /// A joint lost near its prediction is taken as found elsewhere only where it matches within
    /// this many times its usual colour cost (a running mean at `typical_rate`).
    pub refound: f32,
    /// A match whose colour cost is over this many times the joint's usual one (and over the
    /// floor) is looked for again farther out.
    pub poor: f32,
    pub poor_floor: f32,
    /// How far from the backdrop's colour a pixel must be to be the figure's (RGB levels).
    pub figure_tolerance: f32,
    /// The rate of every running mean of how well something usually fits.
    pub typical_rate: f32,
    /// A rectangle grows by half its size at a time, up to this many times, while it is plain.
    pub max_growth: i32,
    /// Templates with half sizes over this are compared every other pixel.
    pub sparse_half: i32,
    /// The drift correction (the template update problem's): the match is moved to the best of
    /// the reference template alone within `anchor_reach` pixels, up to `anchor_rounds` times,
    /// since the mixed template carries the last frame's error with it. Its pull, as a share of
    /// the search's, is `anchor_pull` towards where the root was, and `limb_pull` towards the end
    /// of a bone laid by its strip: the reference alone does not know how the limbs beside it
    /// have turned since (the forearm about the elbow), and pulled less it slid along the arc.
    pub anchor_reach: i32,
    pub anchor_pull: f32,
    pub limb_pull: f32,
    pub anchor_rounds: usize,
    /// A joint is sought only within this share of its bone's last length from its parent's
    /// distance (or `length_slack` pixels, whichever is more).
    pub length_band: f32,
    pub length_slack: f32,
    /// A strip fitting this many times worse than usual, and worse than the floor, may have lost
    /// its limb; it is found again within `refound` times its usual fit or the found floor. The
    /// usual fit differs by a hundred times between limbs, so no one level would do; a fit past
    /// `strip_lost` times it does not count towards it, or a head out of the picture for a dozen
    /// frames raises its usual fit to the lost one's and is never sought again.
    pub strip_lost: f32,
    pub strip_lost_floor: f32,
    pub strip_found_floor: f32,
    /// The least angle (radians) a bone's strip is sought beyond where the bone was.
    pub min_span: f32,
    /// The share of the way back to its first length (times the figure's scale) a bone's
    /// predicted length is drawn each frame.
    pub length_return: f32,
    /// A limb's end sets its bone's length only where it fits by this share of its fit at the
    /// predicted length or better, and within `tip_range` of the first length times the scale:
    /// a limb seen end on shortens by far more than it lengthens.
    pub tip_better: f32,
    pub tip_range: (f32, f32),
    /// A leaf bone whose strip or end fits `lay_off` times worse than usual is also laid by both
    /// together, and taken there under `lay_better` of their fits as laid, its end within
    /// `refound` times its usual fit (or `lay_end_floor`, lower than the strips' floor, or a
    /// shin hidden behind the other leg is laid short at the other leg's shoe). Sought only where
    /// something fits worse than usual, since each length lays the strip again.
    pub lay_off: f32,
    pub lay_better: f32,
    pub lay_end_floor: f32,
    /// A joint without a strip fitting `unsure` times worse than its template has been fitting
    /// (and worse than the floor) is partly covered and held, for up to `unsure_frames` frames;
    /// a limb's end whose end fits badly too, at `end_unsure` times (a second sign, so a lesser
    /// worsening will do). The settled fit is its own running mean from the first frame on: the
    /// usual colour cost starts high and takes a dozen frames to come down to a plain joint's.
    pub unsure: f32,
    pub end_unsure: f32,
    pub unsure_floor: f32,
    pub unsure_frames: u32,
    /// The limb strips' and ends' own settings (`limb`).
    pub limb: LimbParams,
}

/// How a limb's strip and end are read (`limb::Limb`, `limb::Tip`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LimbParams {
    /// A patch whose colours spread less than this (weighted RMS, levels) is plain: a joint's
    /// rectangle grows, a strip widens, and an end that differs from its limb by less tells
    /// no length.
    pub plain_spread: f32,
    /// The share of the bone next to the parent left out of its strip.
    pub from: f32,
    /// Pixels between a strip's samples at the least, and about how many places it is read at
    /// along and across.
    pub step: f32,
    pub samples: f32,
    /// Bones shorter than this (pixels) are too short to read an angle or an end from.
    pub shortest: f32,
    /// The pull towards the predicted angle (and length), in colour cost at the span's edge.
    pub pull: f32,
    /// How far before and past a leaf joint its end is read, as a share of the bone.
    pub tip_reach: f32,
    /// The least and most a leaf bone's length may change in a frame by its end's look.
    pub tip_shortest: f32,
    pub tip_longest: f32,
    /// Pixels between the lengths a leaf bone is laid at by its strip and end together.
    pub lay_step: f32,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            first_weight: 0.5,
            hidden_cost: 0.08,
            refound: 2.0,
            poor: 1.5,
            poor_floor: 0.01,
            figure_tolerance: 24.0,
            typical_rate: 0.2,
            max_growth: 3,
            sparse_half: 10,
            anchor_reach: 3,
            anchor_pull: 0.05,
            limb_pull: 0.3,
            anchor_rounds: 3,
            length_band: 0.25,
            length_slack: 3.0,
            strip_lost: 4.0,
            strip_lost_floor: 0.01,
            strip_found_floor: 0.005,
            min_span: 0.4,
            length_return: 0.2,
            tip_better: 0.7,
            tip_range: (0.5, 1.25),
            lay_off: 1.5,
            lay_better: 0.9,
            lay_end_floor: 0.002,
            unsure: 6.0,
            end_unsure: 4.0,
            unsure_floor: 0.002,
            unsure_frames: 24,
            limb: LimbParams::default(),
        }
    }
}

impl Default for LimbParams {
    fn default() -> Self {
        LimbParams {
            plain_spread: 12.0,
            from: 0.25,
            step: 2.0,
            samples: 12.0,
            shortest: 8.0,
            pull: 0.01,
            tip_reach: 0.3,
            tip_shortest: 0.75,
            tip_longest: 1.25,
            lay_step: 3.0,
        }
    }
}

impl Params {
    /// Confidence falls off with the colour cost on this scale (about 0.14 at the hidden cost).
    pub(super) fn confidence_scale(&self) -> f32 {
        self.hidden_cost / 2.0
    }

    /// Sets one setting from `NAME=VALUE` (the field's name; `tip_range` as `tip_range_lo` and
    /// `tip_range_hi`, the limb's as `limb.NAME`).
    pub fn set(&mut self, setting: &str) -> Result<(), CaptureError> {
        let (name, v) = parse_setting(setting)?;
        let count = |v: f32| v as usize;
        let limb = &mut self.limb;
        match name {
            "first_weight" => self.first_weight = v.min(1.0),
            "hidden_cost" => self.hidden_cost = v.max(1e-6),
            "refound" => self.refound = v,
            "poor" => self.poor = v,
            "poor_floor" => self.poor_floor = v,
            "figure_tolerance" => self.figure_tolerance = v,
            "typical_rate" => self.typical_rate = v.min(1.0),
            "max_growth" => self.max_growth = (v as i32).clamp(1, 8),
            "sparse_half" => self.sparse_half = v as i32,
            "anchor_reach" => self.anchor_reach = (v as i32).min(16),
            "anchor_pull" => self.anchor_pull = v,
            "limb_pull" => self.limb_pull = v,
            "anchor_rounds" => self.anchor_rounds = count(v).min(16),
            "length_band" => self.length_band = v,
            "length_slack" => self.length_slack = v,
            "strip_lost" => self.strip_lost = v,
            "strip_lost_floor" => self.strip_lost_floor = v,
            "strip_found_floor" => self.strip_found_floor = v,
            "min_span" => self.min_span = v.min(std::f32::consts::PI),
            "length_return" => self.length_return = v.min(1.0),
            "tip_better" => self.tip_better = v,
            "tip_range_lo" => self.tip_range.0 = v,
            "tip_range_hi" => self.tip_range.1 = v,
            "lay_off" => self.lay_off = v,
            "lay_better" => self.lay_better = v,
            "lay_end_floor" => self.lay_end_floor = v,
            "unsure" => self.unsure = v,
            "end_unsure" => self.end_unsure = v,
            "unsure_floor" => self.unsure_floor = v,
            "unsure_frames" => self.unsure_frames = v.min(1e6) as u32,
            "limb.plain_spread" => limb.plain_spread = v,
            "limb.from" => limb.from = v.min(0.9),
            "limb.step" => limb.step = v.max(0.5),
            "limb.samples" => limb.samples = v.max(1.0),
            "limb.shortest" => limb.shortest = v.max(1.0),
            "limb.pull" => limb.pull = v,
            "limb.tip_reach" => limb.tip_reach = v.clamp(0.05, 1.0),
            "limb.tip_shortest" => limb.tip_shortest = v.min(1.0),
            "limb.tip_longest" => limb.tip_longest = v.max(1.0),
            "limb.lay_step" => limb.lay_step = v.max(0.5),
            _ => return Err(setting_error(setting)),
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_setting_is_set_by_name_and_a_wrong_one_is_refused() {
        let mut p = Params::default();
        p.set("unsure_frames=12").unwrap();
        p.set("limb.lay_step=2").unwrap();
        p.set(" tip_range_hi = 1.5").unwrap();
        assert_eq!(p.unsure_frames, 12);
        assert_eq!(p.limb.lay_step, 2.0);
        assert_eq!(p.tip_range.1, 1.5);
        for bad in ["nope=1", "unsure", "unsure=x", "unsure=-1", "unsure=NaN"] {
            assert!(p.set(bad).is_err(), "{bad}");
        }
    }
}
