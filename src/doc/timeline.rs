//! §3.5 The document's timeline: keys at frame numbers, the current frame, the in-betweens shown
//! between keys (formula 4, timed by each key's easing) and the commands that set, move, copy
//! and delete keys. Solved keys are kept for the deformer they were solved with, so scrubbing and
//! playback cost one Stage 1 and a blend of displacements per frame.

use super::{rest_shape, DocError, Document, Shape};
use crate::deform::posed::{FrameSource, PosedFrame};
use crate::deform::{depth, Deformer, KeyShape};
pub use crate::export::timing::Playback;
use crate::rig::{Ease, Key, Keys, Pose, RigError, MAX_FRAMES};
use serde::{Deserialize, Serialize};

/// Playback settings, saved with the project.
#[cfg_attr(test, derive(ts_rs::TS), ts(export))]
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Timeline {
    /// Frames per second.
    pub fps: f32,
    /// Frames on the timeline (at least one past the last key).
    pub length: u32,
    /// How the animation plays: over and over, there and back, or once. Exports follow it.
    pub playback: Playback,
}

impl Default for Timeline {
    fn default() -> Self {
        Timeline {
            fps: 12.0,
            length: 24,
            playback: Playback::Loop,
        }
    }
}

/// Fastest and slowest playback offered.
pub const FPS_RANGE: (f32, f32) = (1.0, 60.0);

impl Timeline {
    pub fn validate(&self) -> Result<(), DocError> {
        if !(self.fps.is_finite() && (FPS_RANGE.0..=FPS_RANGE.1).contains(&self.fps)) {
            return Err(DocError::Json(format!(
                "the frame rate must be between {} and {} frames a second, got {}",
                FPS_RANGE.0, FPS_RANGE.1, self.fps
            )));
        }
        if !(1..=MAX_FRAMES as u32).contains(&self.length) {
            return Err(DocError::Json(format!(
                "the timeline must have between 1 and {MAX_FRAMES} frames, got {}",
                self.length
            )));
        }
        Ok(())
    }
}

/// A key solved under the current deformer: its Stage 2 (iterations, unknowns) and its shape.
pub(super) struct SolvedKey {
    key: Key,
    counts: (usize, usize),
    shape: KeyShape,
}

/// Where the current frame lies among the keys.
pub(super) enum Around {
    /// No keys at all.
    None,
    /// On key `k`, or before the first or after the last, which hold their key.
    Hold(usize),
    /// Between keys `a` and `a + 1`, at the in-between parameter `t` (eased).
    Between(usize, usize, f64),
}

impl Document {
    /// The key at the current frame.
    pub(super) fn key_here(&self) -> Option<&Key> {
        self.state.keys.iter().find(|k| k.frame == self.frame)
    }

    pub(super) fn around(&self) -> Around {
        around(&self.state.keys, self.frame)
    }

    pub fn frame(&self) -> i64 {
        self.frame
    }

    pub fn timeline(&self) -> Timeline {
        self.state.timeline
    }

    /// How many keys there are.
    pub fn key_count(&self) -> usize {
        self.state.keys.len()
    }

    /// The keys as keys.json has them.
    pub fn keys(&self) -> Keys {
        Keys {
            keys: self.state.keys.clone(),
        }
    }

    /// Shows frame `frame` (no undo step): its key, or the in-between there.
    pub fn go_to(&mut self, frame: i64) -> Result<(), DocError> {
        let frame = frame.clamp(0, i64::from(self.state.timeline.length) - 1);
        if frame != self.frame {
            self.frame = frame;
            self.committed = self.committed_shape();
            self.shape = self.committed.clone();
        }
        Ok(())
    }

    /// Makes the pose on screen a key at the current frame (an in-between becomes a key as it
    /// is shown). Nothing happens on a key.
    pub fn set_key(&mut self) -> Result<(), DocError> {
        if self.key_here().is_some() {
            return Ok(());
        }
        let pose = self.pose_or_rest()?;
        self.set_pose(Some(pose), "Set a key")
    }

    /// Removes the key at `frame`.
    pub fn delete_key(&mut self, frame: i64) -> Result<(), DocError> {
        let mut s = self.state.clone();
        s.keys.retain(|k| k.frame != frame);
        self.command("Delete a key", s)
    }

    /// Moves (or with `copy`, copies) the key at `from` to `to`, replacing any key there.
    pub fn move_key(&mut self, from: i64, to: i64, copy: bool) -> Result<(), DocError> {
        self.check_frame(to)?;
        let mut s = self.state.clone();
        let Some(i) = s.keys.iter().position(|k| k.frame == from) else {
            return Err(DocError::Json(format!("there is no key at frame {from}")));
        };
        let mut key = s.keys[i].clone();
        if !copy {
            s.keys.remove(i);
        }
        key.frame = to;
        s.keys.retain(|k| k.frame != to);
        let at = s.keys.partition_point(|k| k.frame < to);
        s.keys.insert(at, key);
        self.command(if copy { "Copy a key" } else { "Move a key" }, s)
    }

    /// How the in-betweens after the key at `frame` are timed.
    pub fn set_ease(&mut self, frame: i64, ease: Ease) -> Result<(), DocError> {
        let mut s = self.state.clone();
        let Some(k) = s.keys.iter_mut().find(|k| k.frame == frame) else {
            return Err(DocError::Json(format!("there is no key at frame {frame}")));
        };
        k.ease = ease;
        self.command("Change the timing", s)
    }

    /// Frame rate and length; the length never cuts off a key.
    pub fn set_timeline(&mut self, timeline: Timeline) -> Result<(), DocError> {
        timeline.validate()?;
        if let Some(last) = self.state.keys.last() {
            if i64::from(timeline.length) <= last.frame {
                return Err(DocError::Json(format!(
                    "a key sits at frame {}; the timeline must be longer than that",
                    last.frame
                )));
            }
        }
        let mut s = self.state.clone();
        s.timeline = timeline;
        self.command("Change the timeline", s)?;
        self.go_to(self.frame)
    }

    /// Replaces every key (a keys.json opened in the page): checked against the rig first.
    pub fn set_keys(&mut self, keys: Keys) -> Result<(), DocError> {
        let d = self.deformer()?;
        keys.validate(d.rig())?;
        for (k, key) in keys.keys.iter().enumerate() {
            d.check_joints(&key.joints)
                .map_err(|e| RigError::Key(k, Box::new(e)))?;
        }
        let mut s = self.state.clone();
        // The timeline ends at the last key, as `skelanim animate` renders it.
        if let Some(last) = keys.keys.last() {
            s.timeline.length = last.frame as u32 + 1;
        }
        s.keys = keys.keys;
        self.command("Open keys", s)?;
        let frame = self.frame.min(i64::from(self.state.timeline.length) - 1);
        self.go_to(frame)
    }

    /// Puts a motion on the character (§4.2): its poses as keys, one a frame, at its rate, on a
    /// timeline just long enough; one undo step.
    pub fn apply_motion(&mut self, keys: Keys, fps: f32) -> Result<(), DocError> {
        let d = self.deformer()?;
        keys.validate(d.rig())?;
        for (k, key) in keys.keys.iter().enumerate() {
            d.check_joints(&key.joints)
                .map_err(|e| RigError::Key(k, Box::new(e)))?;
        }
        let length = keys.keys.last().map_or(1, |k| k.frame as u32 + 1);
        let timeline = Timeline {
            fps: fps.clamp(1.0, 60.0),
            length,
            ..self.state.timeline
        };
        timeline.validate()?;
        let mut s = self.state.clone();
        s.timeline = timeline;
        s.keys = keys.keys;
        self.command("Apply motion", s)?;
        self.go_to(0)
    }

    fn check_frame(&self, frame: i64) -> Result<(), DocError> {
        if (0..i64::from(self.state.timeline.length)).contains(&frame) {
            Ok(())
        } else {
            Err(DocError::Json(format!(
                "frame {frame} is off the timeline (0 to {})",
                self.state.timeline.length - 1
            )))
        }
    }

    /// The shape at the current frame, from the committed keys.
    pub(super) fn committed_shape(&self) -> Shape {
        self.shape_at(self.frame)
    }

    /// Frame `frame` of the timeline as every renderer draws it: the shape there (as
    /// `shape_at`) with its triangles back to front by that frame's depths (§3.4).
    pub fn posed_frame(&self, frame: i64) -> PosedFrame {
        let shape = self.shape_at(frame);
        match (&self.deformer, self.depth_at(frame)) {
            (Some(d), Some(depth)) if shape.positions.len() == self.model.vertices.len() => {
                d.posed(&shape.positions, &depth)
            }
            _ => PosedFrame {
                positions: self.model.vertices.clone(),
                order: self.model.triangles.clone(),
            },
        }
    }

    /// The shape at any frame: a key solved in full (both stages, its fine tuning, the overlap
    /// check), an in-between of the solved keys around it, or the rest mesh without keys.
    pub fn shape_at(&self, frame: i64) -> Shape {
        let Some(d) = &self.deformer else {
            return rest_shape(&self.model);
        };
        let keys = &self.state.keys;
        let solved = match around(keys, frame) {
            Around::None => return rest_shape(&self.model),
            Around::Hold(k) => self.solve_key(d, &keys[k]).map(|(s, shape)| Shape {
                stage2_iterations: s.0,
                unknowns: s.1,
                overlapping: overlapping(d, &shape.positions),
                positions: shape.positions,
                joints: keys[k].joints.clone(),
                refined: true,
            }),
            Around::Between(a, b, t) => self
                .solve_key(d, &keys[a])
                .and_then(|(_, ka)| Ok((ka, self.solve_key(d, &keys[b])?.1)))
                .map(|(ka, kb)| {
                    let positions = d.inbetween(&ka, &kb, t);
                    Shape {
                        overlapping: overlapping(d, &positions),
                        positions,
                        joints: d.rig().interpolate(&ka.joints, &kb.joints, t),
                        refined: true,
                        ..Shape::default()
                    }
                }),
        };
        // The keys were checked on the way in; a failure here leaves the rest shape.
        solved.unwrap_or_else(|_| rest_shape(&self.model))
    }

    /// A key's final shape, solved once per deformer: (Stage 2 iterations, unknowns) and the
    /// key ready for in-betweening.
    fn solve_key(&self, d: &Deformer, key: &Key) -> Result<((usize, usize), KeyShape), DocError> {
        let same = |k: &Key| same_pose(k, key);
        if let Some(s) = self.solved.borrow().iter().find(|s| same(&s.key)) {
            return Ok((s.counts, s.shape.clone()));
        }
        let out = d.deform(&Pose {
            joints: key.joints.clone(),
            edits: key.edits.clone(),
        })?;
        let counts = (out.stage2.iterations, out.stage2.unknowns);
        let shape = d.key_shape(&key.joints, out.positions)?;
        let mut cache = self.solved.borrow_mut();
        // Keys no longer in the document go; a few stay for undo and for drags over a key.
        cache.retain(|s| self.state.keys.iter().any(|k| same_pose(k, &s.key)));
        cache.push(SolvedKey {
            key: key.clone(),
            counts,
            shape: shape.clone(),
        });
        Ok((counts, shape))
    }
}

/// Two keys with the same joints and edits have the same solved shape (timing aside).
fn same_pose(a: &Key, b: &Key) -> bool {
    a.joints == b.joints && a.edits == b.edits
}

/// Triangles of different regions that overlap (§3.4), each once.
fn overlapping(d: &Deformer, positions: &[glam::DVec2]) -> Vec<u32> {
    let pairs = depth::overlapping_triangles(positions, d.triangles(), &d.decomposition().region);
    let mut out: Vec<u32> = pairs.iter().flat_map(|&(s, t)| [s, t]).collect();
    out.sort_unstable();
    out.dedup();
    out
}

/// Where `frame` lies among `keys` (in frame order).
pub(super) fn around(keys: &[Key], frame: i64) -> Around {
    let after = keys.partition_point(|k| k.frame <= frame);
    match (after.checked_sub(1), keys.get(after)) {
        (None, None) => Around::None,
        (Some(a), _) if keys[a].frame == frame => Around::Hold(a),
        (None, Some(_)) => Around::Hold(0),
        (Some(a), None) => Around::Hold(a),
        (Some(a), Some(b)) => {
            let span = (b.frame - keys[a].frame) as f64;
            let t = (frame - keys[a].frame) as f64 / span;
            Around::Between(a, after, keys[a].ease.apply(t))
        }
    }
}

impl FrameSource for Document {
    /// Every frame of the timeline.
    fn frame_count(&self) -> usize {
        self.state.timeline.length as usize
    }

    fn posed_frame(&self, k: usize) -> PosedFrame {
        Document::posed_frame(self, k as i64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rig::posing;
    use crate::ModelParams;

    #[test]
    fn opened_keys_end_the_timeline_at_their_last_key_and_every_frame_draws_every_triangle() {
        let mut d = Document::sample(ModelParams::default()).unwrap();
        let rig = d.rig().cloned().unwrap();
        let raised = posing::drag_joint(&rig, &rig.joints, 8, [470.0, 140.0], false).unwrap();
        let key = |frame: i64, joints: &[[f32; 2]]| Key {
            frame,
            joints: joints.to_vec(),
            ..Default::default()
        };
        assert_eq!(d.timeline().length, 24);
        d.set_keys(Keys {
            keys: vec![key(0, &rig.joints), key(12, &raised)],
        })
        .unwrap();
        // As `skelanim animate` renders it: 13 frames, not the 24 the timeline had.
        assert_eq!(d.timeline().length, 13);
        let mut triangles = d.model().triangles.clone();
        triangles.sort_unstable();
        for f in [0, 6, 12] {
            let posed = d.posed_frame(f);
            assert_eq!(posed.positions.len(), d.model().vertices.len());
            let mut order = posed.order.clone();
            order.sort_unstable();
            assert_eq!(order, triangles, "frame {f}");
        }
        assert_ne!(d.posed_frame(0).positions, d.posed_frame(12).positions);
        assert_eq!(FrameSource::frame_count(&d), 13);
    }

    fn gap(a: &[glam::DVec2], b: &[glam::DVec2]) -> f64 {
        a.iter()
            .zip(b)
            .map(|(p, q)| p.distance(*q))
            .fold(0.0, f64::max)
    }

    /// The sample with the right hand raised at frame 6 and the rest pose keyed at frame 0.
    fn two_keys() -> Document {
        let mut d = Document::sample(ModelParams::default()).unwrap();
        let rig = d.rig().cloned().unwrap();
        d.set_key().unwrap();
        d.go_to(6).unwrap();
        let raised = posing::drag_joint(&rig, &rig.joints, 5, [90.0, 200.0], false).unwrap();
        d.set_joints(raised, "Move a joint").unwrap();
        d
    }

    #[test]
    fn frames_between_keys_are_in_betweens_and_undo_takes_keys_back() {
        let mut d = two_keys();
        assert_eq!(d.summary().keys, vec![0, 6]);
        let raised = d.shape().positions.clone();
        d.go_to(0).unwrap();
        let rest = d.shape().positions.clone();
        assert!(d.summary().keyed);
        d.go_to(3).unwrap();
        assert!(!d.summary().keyed);
        let middle = d.shape().positions.clone();
        assert!(gap(&middle, &rest) > 5.0 && gap(&middle, &raised) > 5.0);
        // Past the last key the last key holds; a hold keeps the first key until the second.
        d.go_to(20).unwrap();
        assert!(gap(&d.shape().positions, &raised) < 1e-9);
        d.set_ease(0, Ease::Hold).unwrap();
        d.go_to(5).unwrap();
        assert!(gap(&d.shape().positions, &rest) < 1e-9);
        // An ease-in starts slower than linear.
        d.set_ease(0, Ease::EaseIn).unwrap();
        d.go_to(2).unwrap();
        let eased = gap(&d.shape().positions, &rest);
        d.set_ease(0, Ease::Linear).unwrap();
        assert!(eased < gap(&d.shape().positions, &rest));
        // Setting a key on an in-between keeps it as shown.
        d.go_to(3).unwrap();
        d.set_key().unwrap();
        assert_eq!(d.summary().keys, vec![0, 3, 6]);
        let mean = d
            .shape()
            .positions
            .iter()
            .zip(&middle)
            .map(|(p, q)| p.distance(*q))
            .sum::<f64>()
            / middle.len() as f64;
        assert!(mean < 1.0, "{mean}");
        assert!(d.undo().unwrap());
        assert_eq!(d.summary().keys, vec![0, 6]);
    }

    #[test]
    fn keys_move_copy_and_delete_and_bad_frames_are_refused() {
        let mut d = two_keys();
        d.move_key(6, 10, false).unwrap();
        assert_eq!(d.summary().keys, vec![0, 10]);
        d.move_key(0, 20, true).unwrap();
        assert_eq!(d.summary().keys, vec![0, 10, 20]);
        d.delete_key(10).unwrap();
        assert_eq!(d.summary().keys, vec![0, 20]);
        let before = d.keys();
        assert!(d.move_key(0, 24, false).is_err());
        assert!(d.move_key(5, 7, false).is_err());
        assert!(d
            .set_timeline(Timeline {
                fps: 12.0,
                length: 10,
                ..Timeline::default()
            })
            .is_err());
        assert!(d
            .set_timeline(Timeline {
                fps: f32::NAN,
                length: 30,
                ..Timeline::default()
            })
            .is_err());
        let mut wrong = before.clone();
        wrong.keys[0].joints.pop();
        assert!(d.set_keys(wrong).is_err());
        assert_eq!(d.keys(), before);
        // Moving a rest joint keeps the keys; removing the rig drops them, and undo brings them
        // back.
        let mut rig = d.rig().cloned().unwrap();
        rig.joints[5][1] += 4.0;
        d.set_rig(Some(rig), "Move a joint").unwrap();
        assert_eq!(d.keys(), before);
        d.set_rig(None, "Remove the rig").unwrap();
        assert!(d.keys().keys.is_empty());
        d.undo().unwrap();
        assert_eq!(d.keys(), before);
    }
}
