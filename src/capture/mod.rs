//! §4 Motion capture: the frames of a moving character (an animated GIF, fully composed, or a set
//! of images), its joints tracked from rectangles marked on the first frame (§4.1), and the motion
//! retargeted onto another character's rig (§4.2). The file formats are init.json (the rectangles
//! and bones) and track.json (the tracked joints and their confidence per frame).

pub mod background;
pub mod bvh;
pub mod chains;
pub mod figure;
pub mod frames;
pub mod ground;
pub mod library;
pub mod mapping;
mod pixels;
pub mod retarget;
pub mod synthetic;
pub mod tracker;

use serde::{Deserialize, Serialize};

#[derive(Debug, thiserror::Error)]
pub enum CaptureError {
    #[error("{0}")]
    Frames(String),
    #[error("{0}")]
    Init(String),
    #[error("{0}")]
    Track(String),
    #[error("{0}")]
    Retarget(String),
}

/// A `NAME=VALUE` setting of a tracker (`skelanim track --set`): its name, trimmed, and its
/// value, a finite number not below 0.
pub(crate) fn parse_setting(setting: &str) -> Result<(&str, f32), CaptureError> {
    let (name, value) = setting
        .split_once('=')
        .ok_or_else(|| setting_error(setting))?;
    match value.trim().parse::<f32>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok((name.trim(), v)),
        _ => Err(setting_error(setting)),
    }
}

/// The one message for a setting that is not `NAME=VALUE` with a known name and a number.
pub(crate) fn setting_error(setting: &str) -> CaptureError {
    CaptureError::Track(format!(
        "{setting:?} is not NAME=VALUE with a known NAME and a number"
    ))
}

/// A joint's rectangle on the first frame: centre and size (pixels).
#[cfg_attr(test, derive(ts_rs::TS), ts(export))]
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
pub struct Rect {
    pub x: f32,
    pub y: f32,
    pub w: f32,
    pub h: f32,
}

impl Rect {
    /// A `side`×`side` square centred on the whole pixel nearest `(x, y)`.
    pub fn square(x: f32, y: f32, side: f32) -> Rect {
        Rect {
            x: x.round(),
            y: y.round(),
            w: side,
            h: side,
        }
    }
}

/// init.json: one rectangle per joint on the first frame and the bones joining them.
#[cfg_attr(test, derive(ts_rs::TS), ts(export))]
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Init {
    pub rects: Vec<Rect>,
    pub bones: Vec<[usize; 2]>,
}

/// One tracked frame: every joint's position and how sure the tracker is of it (0 to 1).
#[cfg_attr(test, derive(ts_rs::TS), ts(export))]
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct TrackedFrame {
    pub joints: Vec<[f32; 2]>,
    pub confidence: Vec<f32>,
}

/// track.json.
#[cfg_attr(test, derive(ts_rs::TS), ts(export))]
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Track {
    pub frames: Vec<TrackedFrame>,
    /// What the figure mode took the backdrop to be (§4.1's background subtraction).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(test, ts(optional))]
    pub backdrop: Option<figure::BackdropSeen>,
}

impl Init {
    /// Checks the rectangles against a `width`×`height` frame and the bones against them.
    pub fn validate(&self, width: u32, height: u32) -> Result<(), CaptureError> {
        if self.rects.is_empty() {
            return Err(CaptureError::Init(
                "init.json has no joint rectangles".into(),
            ));
        }
        for (k, r) in self.rects.iter().enumerate() {
            let finite = [r.x, r.y, r.w, r.h].iter().all(|v| v.is_finite());
            if !finite || r.w < 3.0 || r.h < 3.0 {
                return Err(CaptureError::Init(format!(
                    "rectangle {k} must have a finite centre and sides of at least 3 pixels"
                )));
            }
            let (x0, y0) = (r.x - r.w / 2.0, r.y - r.h / 2.0);
            let (x1, y1) = (r.x + r.w / 2.0, r.y + r.h / 2.0);
            if x0 < 0.0 || y0 < 0.0 || x1 > width as f32 || y1 > height as f32 {
                return Err(CaptureError::Init(format!(
                    "rectangle {k} at ({}, {}) reaches outside the {width}×{height} frame",
                    r.x, r.y
                )));
            }
        }
        for (a, ra) in self.rects.iter().enumerate() {
            for (b, rb) in self.rects.iter().enumerate().skip(a + 1) {
                let inside = |p: &Rect, q: &Rect| {
                    (p.x - q.x).abs() + p.w / 2.0 <= q.w / 2.0
                        && (p.y - q.y).abs() + p.h / 2.0 <= q.h / 2.0
                };
                if inside(ra, rb) || inside(rb, ra) {
                    return Err(CaptureError::Init(format!(
                        "rectangles {a} and {b} cover each other: each joint needs its own"
                    )));
                }
            }
        }
        let n = self.rects.len();
        // The joints are tracked parents first along the bones, so the bones must be a forest:
        // a bone between two joints already joined closes a cycle.
        let mut joined = crate::rig::tree::Joined::new(n);
        for (k, &[a, b]) in self.bones.iter().enumerate() {
            if a >= n || b >= n || a == b {
                return Err(CaptureError::Init(format!(
                    "bone {k} joins rectangles {a} and {b}, but there are {n} rectangles"
                )));
            }
            if !joined.join(a, b) {
                return Err(CaptureError::Init(format!(
                    "bone {k} ({a}–{b}) closes a loop: a skeleton's bones branch but never join \
                     up again"
                )));
            }
        }
        Ok(())
    }
}
