//! §4.1 Formula 7, where each joint is looked for: constant acceleration for the paper's mode and
//! the root; for a joint with a parent (robust mode), its bone carried on against its parent's
//! bone by constant angular acceleration, from where its parent has just been found.

use super::joints::JointTracker;
use super::Mode;
use glam::Vec2;

/// Formula 7 with T = 1: the last position plus its velocity plus half its acceleration.
pub(super) fn constant_acceleration(history: &[Vec2]) -> Vec2 {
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
pub(super) fn swing_on(history: &[Vec2]) -> Vec2 {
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

/// The angle of the bone from a joint's parent to it (0 for a joint without a parent).
pub(super) fn bone_angle(parent: Option<(usize, usize)>, joints: &[Vec2], j: usize) -> f32 {
    parent.map_or(0.0, |(p, _)| (joints[j] - joints[p]).to_angle())
}

/// The angle of the bone a joint's parent hangs from (None where the parent is the root).
pub(super) fn parent_bone_angle(
    parent: &[Option<(usize, usize)>],
    joints: &[Vec2],
    j: usize,
) -> Option<f32> {
    let (p, _) = parent[j]?;
    let (q, _) = parent[p]?;
    Some((joints[p] - joints[q]).to_angle())
}

/// Where joint `j` sits on its limb at `joints`: from its parent, and its parent's bone angle.
pub(super) fn place_on_limb(
    parent: &[Option<(usize, usize)>],
    joints: &[Vec2],
    j: usize,
) -> (Vec2, Option<f32>) {
    (
        parent[j].map_or(Vec2::ZERO, |(p, _)| joints[j] - joints[p]),
        parent_bone_angle(parent, joints, j),
    )
}

impl JointTracker {
    /// Where joint `j` is looked for, its parents already placed at `now`.
    pub(super) fn predict(&self, j: usize, now: &[Vec2]) -> Vec2 {
        let joint = &self.joints[j];
        let own = constant_acceleration(&joint.history);
        let (Mode::Robust, Some((p, _))) = (self.params.mode, self.parent[j]) else {
            return own;
        };
        // The joint moves with its parent, keeping its bone's angle to the parent's bone and its
        // length (bones change length slowly, so a hidden joint swings on with its limb): a hip
        // turns with the spine. Where its limb's strip can tell the bone's angle, the bone also
        // turns on as it has been turning against its parent's (constant angular acceleration);
        // where nothing can (a plain strip, a hip inside the shirt), carrying on a turn that a
        // plain template matched anywhere along only feeds it, and the hips turned up into the
        // shirt while the figure fell.
        let parent = &self.joints[p].history;
        let rel: Vec<Vec2> = joint
            .history
            .iter()
            .zip(parent)
            .map(|(a, b)| *a - *b)
            .collect();
        let turned = |rel: &[Vec2]| match joint.limb {
            Some(_) => swing_on(rel),
            None => rel.last().copied().unwrap_or_default(),
        };
        let swing = match self.parent[p] {
            Some((q, _)) => {
                // Each past bone in its parent bone's frame, and back into the parent bone's
                // frame now.
                let relative: Vec<Vec2> = rel
                    .iter()
                    .zip(parent.iter().zip(&self.joints[q].history))
                    .map(|(r, (a, b))| Vec2::from_angle(-(*a - *b).to_angle()).rotate(*r))
                    .collect();
                Vec2::from_angle((now[p] - now[q]).to_angle()).rotate(turned(&relative))
            }
            None => turned(&rel),
        };
        // Its length drawn a little back towards the bone's first length (times the figure's
        // scale since): a plain joint (a knee in plain trousers) would otherwise slide along its
        // limb a little every frame and never come back.
        let length = swing.length();
        let goal = self.scale * joint.rest_length;
        now[p] + swing.normalize_or_zero() * (length + self.set.length_return * (goal - length))
    }

    /// Where joint `j` sits while it cannot be seen: on its limb as last seen, turned with its
    /// parent's bone since (an arm swinging on with a hand hidden keeps its elbow's bend; kept
    /// in the picture's frame, the hand stayed behind as the forearm swung on).
    pub(super) fn kept_place(&self, j: usize, now: &[Vec2]) -> Option<Vec2> {
        let (p, _) = self.parent[j]?;
        let joint = &self.joints[j];
        let turn = match (joint.last_turn, parent_bone_angle(&self.parent, now, j)) {
            (Some(then), Some(angle)) => angle - then,
            _ => 0.0,
        };
        Some(now[p] + Vec2::from_angle(turn).rotate(joint.last_rel))
    }
}
