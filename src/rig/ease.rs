//! §3.5 Timing of an in-between: the paper moves t linearly from one key to the next; animators
//! also want slow-ins, slow-outs and holds, so each key says how the segment after it is timed.

use serde::{Deserialize, Serialize};

/// How t runs over the frames from one key to the next.
#[cfg_attr(test, derive(ts_rs::TS), ts(export))]
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum Ease {
    /// The paper's even steps.
    #[default]
    Linear,
    /// Starts slowly and speeds up into the next key.
    EaseIn,
    /// Leaves the key fast and slows into the next.
    EaseOut,
    /// Slow at both ends.
    EaseInOut,
    /// Stays on the key until the next one (a step).
    Hold,
}

impl Ease {
    pub const ALL: [Ease; 5] = [
        Ease::Linear,
        Ease::EaseIn,
        Ease::EaseOut,
        Ease::EaseInOut,
        Ease::Hold,
    ];

    /// The in-between parameter for a share `t` ∈ [0, 1] of the segment's frames: cubic curves
    /// with zero slope at the slow end(s), so a move starts or settles without a jolt.
    pub fn apply(self, t: f64) -> f64 {
        let t = t.clamp(0.0, 1.0);
        match self {
            Ease::Linear => t,
            Ease::EaseIn => t * t * t,
            Ease::EaseOut => 1.0 - (1.0 - t).powi(3),
            Ease::EaseInOut => t * t * (3.0 - 2.0 * t),
            Ease::Hold => {
                if t < 1.0 {
                    0.0
                } else {
                    1.0
                }
            }
        }
    }

    pub fn is_linear(&self) -> bool {
        *self == Ease::Linear
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_ease_runs_from_the_key_to_the_next_without_going_back() {
        for e in Ease::ALL {
            assert_eq!(e.apply(0.0), 0.0, "{e:?}");
            assert_eq!(e.apply(1.0), 1.0, "{e:?}");
            let mut last = 0.0;
            for i in 1..=100 {
                let v = e.apply(f64::from(i) / 100.0);
                assert!(v >= last && v <= 1.0, "{e:?} at {i}: {v}");
                last = v;
            }
        }
        assert!(Ease::EaseIn.apply(0.25) < 0.25 && Ease::EaseOut.apply(0.25) > 0.25);
        assert_eq!(Ease::Hold.apply(0.99), 0.0);
        assert!((Ease::EaseInOut.apply(0.5) - 0.5).abs() < 1e-12);
    }
}
