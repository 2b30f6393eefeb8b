//! §3.5 In-betweening (formula 4): between two keys every bone's angle (shorter arc) and length
//! are interpolated, Stage 1 runs on that skeleton, and the two keys' nonlinear displacements
//! (Stage 2 and fine tuning: final shape minus Stage 1) are blended linearly on top. The
//! displacements are kept in their bones' frames so they turn with the limbs they belong to.
//! At t = 0 and t = 1 the in-between is the key itself.

use super::{DeformError, Deformer};
use crate::rig::{BoneFrame, Keys, RigError};
use glam::DVec2;

pub use crate::rig::MAX_FRAMES;

/// One frame of an animation: every vertex's position and every region's depth.
#[derive(Clone, Debug)]
pub struct Frame {
    pub positions: Vec<DVec2>,
    pub depth: Vec<f32>,
    /// The skeleton's pose in this frame (a key's joints, or their in-between).
    pub joints: Vec<[f32; 2]>,
}

/// A key ready for in-betweening.
#[derive(Clone, Debug)]
pub struct KeyShape {
    pub joints: Vec<[f32; 2]>,
    /// Final minus Stage 1 position of every vertex, as (along, across) in its bone's frame.
    offsets: Vec<DVec2>,
    pub positions: Vec<DVec2>,
}

impl Deformer {
    /// Records a key whose final shape is `positions` (Stage 2, plus any fine tuning).
    pub fn key_shape(
        &self,
        joints: &[[f32; 2]],
        positions: Vec<DVec2>,
    ) -> Result<KeyShape, DeformError> {
        self.check_joints(joints)?;
        let frames = self.rig().pose_frames(joints);
        let offsets = self.offsets(&frames, &positions);
        Ok(KeyShape {
            joints: joints.to_vec(),
            offsets,
            positions,
        })
    }

    /// The shape at `t` ∈ [0, 1] between keys `a` and `b`.
    pub fn inbetween(&self, a: &KeyShape, b: &KeyShape, t: f64) -> Vec<DVec2> {
        if t <= 0.0 {
            return a.positions.clone();
        }
        if t >= 1.0 {
            return b.positions.clone();
        }
        let joints = self.rig().interpolate(&a.joints, &b.joints, t);
        let frames = self.rig().pose_frames(&joints);
        let offsets: Vec<DVec2> = a
            .offsets
            .iter()
            .zip(&b.offsets)
            .map(|(p, q)| p.lerp(*q, t))
            .collect();
        self.with_offsets(&frames, &offsets)
    }

    /// Every vertex's displacement from Stage 1 at `frames`, as (along, across) in its bone's
    /// frame.
    fn offsets(&self, frames: &[BoneFrame], positions: &[DVec2]) -> Vec<DVec2> {
        let region = &self.decomposition().region;
        positions
            .iter()
            .zip(&self.stage1(frames))
            .zip(region)
            .map(|((p, s), &b)| {
                let f = &frames[b as usize];
                let d = *p - *s;
                DVec2::new(d.dot(f.dir), d.dot(f.dir.perp()))
            })
            .collect()
    }

    /// Stage 1 for `frames` plus per-vertex offsets given in the vertices' bone frames.
    fn with_offsets(&self, frames: &[BoneFrame], offsets: &[DVec2]) -> Vec<DVec2> {
        let region = &self.decomposition().region;
        self.stage1(frames)
            .iter()
            .enumerate()
            .map(|(v, s)| {
                let f = &frames[region[v] as usize];
                *s + f.dir * offsets[v].x + f.dir.perp() * offsets[v].y
            })
            .collect()
    }

    /// A warm start for a pose `frames` from the solution `positions` of a pose `before` (a
    /// drag's previous frame): the old solution's displacements from its Stage 1, carried in their
    /// bones' frames onto the new pose. Absolute positions would not do: a turn of the upper arm
    /// moves the elbow's joint area with it, and the old positions would lie where it was.
    pub fn carried(
        &self,
        before: &[BoneFrame],
        positions: &[DVec2],
        frames: &[BoneFrame],
    ) -> Vec<DVec2> {
        self.with_offsets(frames, &self.offsets(before, positions))
    }

    /// Every frame of an animation: one per frame number from the first key to the last, or,
    /// with `inbetweens`, that many frames between each pair of keys. Each key is solved once,
    /// warm-started from the key before it (its joint-area displacements carried onto this pose),
    /// then fine-tuned; in-betweens carry the tuning with the rest of the keys' displacements.
    /// A frame takes the depth order of the key it starts from.
    pub fn animate(
        &self,
        keys: &Keys,
        inbetweens: Option<usize>,
    ) -> Result<Vec<Frame>, DeformError> {
        keys.validate(self.rig())?;
        for (k, key) in keys.keys.iter().enumerate() {
            self.check_joints(&key.joints)
                .map_err(|e| RigError::Key(k, Box::new(e)))?;
        }
        let steps = frame_steps(keys, inbetweens)?;
        let total = steps.iter().sum::<usize>() + 1;
        let mut shapes: Vec<KeyShape> = Vec::with_capacity(keys.keys.len());
        let mut solved: Option<KeyShape> = None;
        for key in &keys.keys {
            let frames = self.rig().pose_frames(&key.joints);
            let stage1 = self.stage1(&frames);
            let warm = solved
                .as_ref()
                .map(|s| self.with_offsets(&frames, &s.offsets));
            let mut positions = self.stage2(&frames, &stage1, warm.as_deref()).positions;
            solved = Some(self.key_shape(&key.joints, positions.clone())?);
            self.tune(&frames, &mut positions, &key.edits.tune);
            shapes.push(self.key_shape(&key.joints, positions)?);
        }
        let depths: Vec<Vec<f32>> = keys.keys.iter().map(|k| self.depth_for(&k.edits)).collect();
        let mut out = Vec::with_capacity(total);
        for (k, &n) in steps.iter().enumerate() {
            for i in 0..n {
                let t = keys.keys[k].ease.apply(i as f64 / n as f64);
                let joints = match t {
                    t if t <= 0.0 => shapes[k].joints.clone(),
                    t if t >= 1.0 => shapes[k + 1].joints.clone(),
                    t => self
                        .rig()
                        .interpolate(&shapes[k].joints, &shapes[k + 1].joints, t),
                };
                out.push(Frame {
                    positions: self.inbetween(&shapes[k], &shapes[k + 1], t),
                    depth: depths[k].clone(),
                    joints,
                });
            }
        }
        if let (Some(last), Some(depth)) = (shapes.last(), depths.last()) {
            out.push(Frame {
                positions: last.positions.clone(),
                depth: depth.clone(),
                joints: last.joints.clone(),
            });
        }
        Ok(out)
    }
}

/// How many frames each pair of keys spans: `inbetweens + 1`, or the difference of their frame
/// numbers. Refused before any work when the whole would pass `MAX_FRAMES` (counted without
/// overflow: a count near `usize::MAX` must not wrap round to a short animation).
pub fn frame_steps(keys: &Keys, inbetweens: Option<usize>) -> Result<Vec<usize>, RigError> {
    let steps: Vec<usize> =
        keys.keys
            .windows(2)
            .map(|w| match inbetweens {
                Some(n) => n.saturating_add(1),
                None => usize::try_from(w[1].frame.saturating_sub(w[0].frame).max(1))
                    .unwrap_or(usize::MAX),
            })
            .collect();
    let total = steps
        .iter()
        .try_fold(1usize, |sum, &n| sum.checked_add(n))
        .unwrap_or(usize::MAX);
    if total > MAX_FRAMES {
        return Err(RigError::TooManyFrames(total, MAX_FRAMES));
    }
    Ok(steps)
}
