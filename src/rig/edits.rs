//! §3.4 What the user adds to a key pose after the skeleton has placed it: a depth per decomposed
//! region (which part is in front where parts overlap) and fine-tuning gestures (sketch curves
//! that reshape the silhouette, dragged vertices). They are stored as the gestures themselves, in
//! pose.json and in each key of keys.json, so a key keeps them when the mesh is rebuilt.

use super::{Rig, RigError};
use serde::{Deserialize, Serialize};

/// Most points one sketch curve may have, and most gestures one key may hold.
pub const MAX_CURVE_POINTS: usize = 100_000;
pub const MAX_TUNES: usize = 10_000;

#[cfg_attr(test, derive(ts_rs::TS), ts(export))]
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
#[serde(default)]
pub struct Edits {
    /// Depth of each bone's region, larger in front; `None` leaves the automatic order (parts
    /// further down a chain of bones in front of the parts they hang from).
    #[serde(skip_serializing_if = "Option::is_none")]
    #[cfg_attr(test, ts(optional))]
    pub depth: Option<Vec<f32>>,
    /// Fine-tuning gestures, applied in order after Stage 2.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    #[cfg_attr(test, ts(optional, as = "Option<Vec<Tune>>"))]
    pub tune: Vec<Tune>,
}

#[cfg_attr(test, derive(ts_rs::TS), ts(export))]
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(rename_all = "lowercase")]
pub enum Tune {
    /// A sketched curve: the silhouette between the contour points nearest its two ends moves
    /// onto it, each vertex along its needle.
    Curve(Vec<[f32; 2]>),
    /// The vertex nearest `from` (in the deformed shape) moves to `to`; with a `radius`, the
    /// vertices within it follow with a smooth falloff, so a long drag is no spike.
    Drag {
        from: [f32; 2],
        to: [f32; 2],
        #[serde(default, skip_serializing_if = "is_zero")]
        radius: f32,
    },
}

fn is_zero(r: &f32) -> bool {
    *r == 0.0
}

impl Edits {
    pub fn is_empty(&self) -> bool {
        self.depth.is_none() && self.tune.is_empty()
    }

    /// Checks the edits against the rig: one finite depth per bone, finite gesture points.
    pub fn validate(&self, rig: &Rig) -> Result<(), RigError> {
        if let Some(depth) = &self.depth {
            if depth.len() != rig.bones.len() {
                return Err(RigError::BadEdit(format!(
                    "\"depth\" has {} values but the rig has {} bones",
                    depth.len(),
                    rig.bones.len()
                )));
            }
            if depth.iter().any(|d| !d.is_finite()) {
                return Err(RigError::BadEdit(
                    "\"depth\" values must be finite numbers".into(),
                ));
            }
        }
        if self.tune.len() > MAX_TUNES {
            return Err(RigError::BadEdit(format!(
                "{} fine-tuning gestures; the limit is {MAX_TUNES}",
                self.tune.len()
            )));
        }
        let finite = |p: &[f32; 2]| p[0].is_finite() && p[1].is_finite();
        for (k, t) in self.tune.iter().enumerate() {
            let ok = match t {
                Tune::Curve(points) => {
                    if points.len() < 2 || points.len() > MAX_CURVE_POINTS {
                        return Err(RigError::BadEdit(format!(
                            "sketch curve {k} needs between 2 and {MAX_CURVE_POINTS} points, it has {}",
                            points.len()
                        )));
                    }
                    points.iter().all(finite)
                }
                Tune::Drag { from, to, radius } => {
                    finite(from) && finite(to) && radius.is_finite() && *radius >= 0.0
                }
            };
            if !ok {
                return Err(RigError::BadEdit(format!(
                    "fine-tuning gesture {k} has a coordinate that is not a finite number"
                )));
            }
        }
        Ok(())
    }
}
