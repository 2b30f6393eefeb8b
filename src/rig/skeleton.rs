//! §3.2 The animation skeleton: joints and bones in the rig.json shape, checked once at the
//! boundary, and the per-bone frames (origin, direction, length) that Stage 1 moves vertices by.

use super::{Ease, Edits, RigError};
use glam::DVec2;
use serde::{Deserialize, Serialize};

/// Rest-pose joints on the template image and the bones joining them (a tree or a forest).
#[cfg_attr(test, derive(ts_rs::TS), ts(export))]
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Rig {
    pub joints: Vec<[f32; 2]>,
    pub bones: Vec<[usize; 2]>,
    /// What each chain of bones is (head, spine, arms, legs, tail), from the body outward; when
    /// absent they are told from the rest pose's shape (see [`super::roles`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(test, ts(optional))]
    pub roles: Option<super::roles::Roles>,
}

/// New positions of the rig's joints, same order, and the edits made on top of them.
#[cfg_attr(test, derive(ts_rs::TS), ts(export))]
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct Pose {
    pub joints: Vec<[f32; 2]>,
    #[serde(flatten)]
    pub edits: Edits,
}

impl Pose {
    pub fn new(joints: Vec<[f32; 2]>) -> Self {
        Pose {
            joints,
            edits: Edits::default(),
        }
    }
}

#[cfg_attr(test, derive(ts_rs::TS), ts(export))]
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct Key {
    #[cfg_attr(test, ts(type = "number"))]
    pub frame: i64,
    pub joints: Vec<[f32; 2]>,
    #[serde(flatten)]
    pub edits: Edits,
    /// How the in-betweens from this key to the next are timed (linear if absent).
    #[serde(default, skip_serializing_if = "Ease::is_linear")]
    #[cfg_attr(test, ts(optional, as = "Option<Ease>"))]
    pub ease: Ease,
}

/// Key poses at frame numbers (keys.json).
#[cfg_attr(test, derive(ts_rs::TS), ts(export))]
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Keys {
    pub keys: Vec<Key>,
}

/// Most frames one animation may have (and so the last frame a key may sit at, less one).
pub const MAX_FRAMES: usize = 10_000;
/// Most joints a rig may have: far more than a figure needs, and every gesture and in-between is
/// linear or better in them.
pub const MAX_JOINTS: usize = 1_000;

/// How far outside the picture a rest joint may be, as a share of the picture's larger side.
const REST_MARGIN: f32 = 0.25;
/// How far outside the picture a posed joint may go, in picture sides (a leap off the edge is
/// fine; a coordinate of 1e30 is a broken file).
const POSE_MARGIN: f32 = 2.0;

/// Shortest rest bone accepted, in pixels: a bone shorter than a pixel has no direction to speak
/// of, and its stretch would be noise.
const MIN_BONE_LENGTH: f64 = 1.0;

fn check_finite(joints: &[[f32; 2]]) -> Result<(), RigError> {
    match joints
        .iter()
        .position(|j| !j[0].is_finite() || !j[1].is_finite())
    {
        Some(i) => Err(RigError::NonFiniteJoint(i)),
        None => Ok(()),
    }
}

fn check_within(joints: &[[f32; 2]], width: u32, height: u32, margin: f32) -> Result<(), RigError> {
    check_finite(joints)?;
    let m = margin * width.max(height) as f32;
    let (w, h) = (width as f32, height as f32);
    match joints
        .iter()
        .position(|p| !(-m..=w + m).contains(&p[0]) || !(-m..=h + m).contains(&p[1]))
    {
        Some(i) => Err(RigError::OutsidePicture {
            joint: i,
            x: joints[i][0],
            y: joints[i][1],
            width,
            height,
        }),
        None => Ok(()),
    }
}

impl Rig {
    /// Checks indices, cycles, duplicates, finiteness and rest lengths.
    pub fn validate(&self) -> Result<(), RigError> {
        if self.bones.is_empty() {
            return Err(RigError::NoBones);
        }
        if self.joints.len() > MAX_JOINTS {
            return Err(RigError::TooManyJoints(self.joints.len()));
        }
        check_finite(&self.joints)?;
        let n = self.joints.len();
        let mut joined = super::tree::Joined::new(n);
        let mut seen = std::collections::HashMap::new();
        for (b, &[i, j]) in self.bones.iter().enumerate() {
            for joint in [i, j] {
                if joint >= n {
                    return Err(RigError::BadJointIndex {
                        bone: b,
                        joint,
                        count: n,
                    });
                }
            }
            if i == j {
                return Err(RigError::SelfBone(b));
            }
            if let Some(&other) = seen.get(&(i.min(j), i.max(j))) {
                return Err(RigError::DuplicateBone(other, b));
            }
            seen.insert((i.min(j), i.max(j)), b);
            if !joined.join(i, j) {
                return Err(RigError::Cycle(b));
            }
            if self.joint(i).distance(self.joint(j)) < MIN_BONE_LENGTH {
                return Err(RigError::ZeroLengthBone(b));
            }
        }
        if let Some(roles) = &self.roles {
            super::roles::validate(roles, n, &self.bones)?;
        }
        Ok(())
    }

    /// The rig's roles: its own, else those its rest pose's shape gives.
    pub fn roles(&self) -> super::roles::Roles {
        self.roles
            .clone()
            .unwrap_or_else(|| super::roles::assign(&self.joints, &self.bones))
    }

    /// Checks that the rest joints lie on a `width`×`height` picture (or just off its edge).
    pub fn check_fits(&self, width: u32, height: u32) -> Result<(), RigError> {
        check_within(&self.joints, width, height, REST_MARGIN)
    }

    /// Checks that a pose fits this rig and stays within reach of a `width`×`height` picture.
    pub fn check_pose_within(
        &self,
        joints: &[[f32; 2]],
        width: u32,
        height: u32,
    ) -> Result<(), RigError> {
        self.check_pose(joints)?;
        check_within(joints, width, height, POSE_MARGIN)
    }

    pub fn joint(&self, i: usize) -> DVec2 {
        to_dvec(self.joints[i])
    }

    /// Rest frames of all bones.
    pub fn rest_frames(&self) -> Vec<BoneFrame> {
        frames(&self.bones, &self.joints, None)
    }

    /// Checks that a pose fits this rig.
    pub fn check_pose(&self, joints: &[[f32; 2]]) -> Result<(), RigError> {
        if joints.len() != self.joints.len() {
            return Err(RigError::JointCount {
                got: joints.len(),
                want: self.joints.len(),
            });
        }
        check_finite(joints)
    }

    /// Bone frames of a (checked) pose. A bone collapsed to a point keeps its rest direction.
    pub fn pose_frames(&self, joints: &[[f32; 2]]) -> Vec<BoneFrame> {
        frames(&self.bones, joints, Some(&self.rest_frames()))
    }

    /// §3.5 The skeleton between two poses at `t` ∈ [0, 1]: every bone's angle relative to the
    /// bone it hangs from moves along the shorter arc (a tree's first bones: their own angle), its
    /// length linearly, and joints are rebuilt from each tree's root (its lowest-numbered joint,
    /// which moves linearly), so bones stay connected. Interpolating relative angles keeps a child
    /// that turns back against its parent by more than 90° from swinging the long way round.
    /// Joints no bone reaches move linearly.
    pub fn interpolate(&self, a: &[[f32; 2]], b: &[[f32; 2]], t: f64) -> Vec<[f32; 2]> {
        use std::f64::consts::TAU;
        let n = self.joints.len();
        let lerp = |i: usize| to_dvec(a[i]).lerp(to_dvec(b[i]), t);
        let wrap = |x: f64| x - TAU * (x / TAU).round();
        let (fa, fb) = (self.pose_frames(a), self.pose_frames(b));
        // World angle of every bone at `t`, parents first.
        let mut angle = vec![0.0; self.bones.len()];
        for (k, parent) in self.bone_tree() {
            let (ra, rb) = match parent {
                Some(p) => (
                    wrap(fa[k].angle() - fa[p].angle()),
                    wrap(fb[k].angle() - fb[p].angle()),
                ),
                None => (fa[k].angle(), fb[k].angle()),
            };
            let rel = ra + wrap(rb - ra) * t;
            angle[k] = parent.map_or(0.0, |p| angle[p]) + rel;
        }
        let mut out: Vec<Option<DVec2>> = vec![None; n];
        let mut incident: Vec<Vec<usize>> = vec![Vec::new(); n];
        for (k, &[i, j]) in self.bones.iter().enumerate() {
            incident[i].push(k);
            incident[j].push(k);
        }
        for root in 0..n {
            if out[root].is_some() {
                continue;
            }
            out[root] = Some(lerp(root));
            let mut stack = vec![root];
            while let Some(p) = stack.pop() {
                let Some(pp) = out[p] else { continue };
                for &k in &incident[p] {
                    let [i, j] = self.bones[k];
                    let q = if i == p { j } else { i };
                    if out[q].is_some() {
                        continue;
                    }
                    let length = fa[k].length + (fb[k].length - fa[k].length) * t;
                    let v = DVec2::from_angle(angle[k]) * length;
                    // The bone runs i → j; walking from j to i goes against it.
                    out[q] = Some(if i == p { pp + v } else { pp - v });
                    stack.push(q);
                }
            }
        }
        out.into_iter()
            .enumerate()
            .map(|(i, p)| {
                let p = p.unwrap_or_else(|| lerp(i));
                [p.x as f32, p.y as f32]
            })
            .collect()
    }

    /// Every bone once, each after the bone it hangs from: (bone, parent bone), walking each
    /// tree from its lowest-numbered joint. A tree's first bones have no parent.
    pub fn bone_tree(&self) -> Vec<(usize, Option<usize>)> {
        let n = self.joints.len();
        let mut joint_bones: Vec<Vec<usize>> = vec![Vec::new(); n];
        for (b, &[i, j]) in self.bones.iter().enumerate() {
            joint_bones[i].push(b);
            joint_bones[j].push(b);
        }
        let mut seen = vec![false; self.bones.len()];
        let mut order = Vec::with_capacity(self.bones.len());
        for root in 0..n {
            if joint_bones[root].iter().any(|&b| seen[b]) {
                continue;
            }
            let mut stack: Vec<(usize, Option<usize>)> = vec![(root, None)];
            while let Some((j, parent)) = stack.pop() {
                for &b in &joint_bones[j] {
                    if !seen[b] {
                        seen[b] = true;
                        order.push((b, parent));
                        let [p, q] = self.bones[b];
                        stack.push((if p == j { q } else { p }, Some(b)));
                    }
                }
            }
        }
        order
    }

    /// Joints shared by two or more bones: where joint areas form.
    pub fn shared_joints(&self) -> Vec<usize> {
        let mut count = vec![0usize; self.joints.len()];
        for &[i, j] in &self.bones {
            count[i] += 1;
            count[j] += 1;
        }
        (0..self.joints.len()).filter(|&j| count[j] >= 2).collect()
    }
}

impl Keys {
    pub fn validate(&self, rig: &Rig) -> Result<(), RigError> {
        if self.keys.is_empty() {
            return Err(RigError::NoKeys);
        }
        for (k, key) in self.keys.iter().enumerate() {
            rig.check_pose(&key.joints)
                .and_then(|()| key.edits.validate(rig))
                .map_err(|e| RigError::Key(k, Box::new(e)))?;
            if !(0..MAX_FRAMES as i64).contains(&key.frame) {
                return Err(RigError::KeyFrame(key.frame));
            }
            if k > 0 && key.frame <= self.keys[k - 1].frame {
                return Err(RigError::KeyOrder(key.frame, self.keys[k - 1].frame));
            }
        }
        Ok(())
    }
}

pub fn to_dvec(p: [f32; 2]) -> DVec2 {
    DVec2::new(f64::from(p[0]), f64::from(p[1]))
}

/// A bone as a frame: origin at its first joint, unit direction towards the second, and length.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoneFrame {
    pub origin: DVec2,
    pub dir: DVec2,
    pub length: f64,
}

impl BoneFrame {
    /// Angle of the bone direction (radians, image axes).
    pub fn angle(&self) -> f64 {
        self.dir.y.atan2(self.dir.x)
    }

    /// Point at distance `along` the bone and `across` to its left (image axes: perp = (-y, x)).
    pub fn point(&self, along: f64, across: f64) -> DVec2 {
        self.origin + self.dir * along + self.dir.perp() * across
    }

    /// Coordinates of `p` in this frame: (along, across).
    pub fn local(&self, p: DVec2) -> (f64, f64) {
        let d = p - self.origin;
        (d.dot(self.dir), d.dot(self.dir.perp()))
    }

    /// Whether `p` lies past either end of the bone (in a cap: a hand, the top of a head).
    pub fn beyond_ends(&self, p: DVec2) -> bool {
        let (along, _) = self.local(p);
        along < 0.0 || along > self.length
    }

    /// Distance from `p` to the bone segment.
    pub fn distance(&self, p: DVec2) -> f64 {
        let (a, _) = self.local(p);
        (self.point(a.clamp(0.0, self.length), 0.0) - p).length()
    }
}

fn frames(bones: &[[usize; 2]], joints: &[[f32; 2]], rest: Option<&[BoneFrame]>) -> Vec<BoneFrame> {
    bones
        .iter()
        .enumerate()
        .map(|(b, &[i, j])| {
            let (p, q) = (to_dvec(joints[i]), to_dvec(joints[j]));
            let length = p.distance(q);
            let dir = if length > 1e-9 {
                (q - p) / length
            } else {
                rest.map(|r| r[b].dir).unwrap_or(DVec2::X)
            };
            BoneFrame {
                origin: p,
                dir,
                length,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn arm() -> Rig {
        Rig {
            joints: vec![[0.0, 0.0], [10.0, 0.0], [20.0, 0.0]],
            bones: vec![[0, 1], [1, 2]],
            roles: None,
        }
    }

    #[test]
    fn a_rig_past_the_joint_limit_is_refused_before_anything_else() {
        let chain = |n: usize| Rig {
            joints: (0..n).map(|i| [i as f32 * 2.0, 0.0]).collect(),
            bones: (1..n).map(|i| [i - 1, i]).collect(),
            roles: None,
        };
        assert_eq!(chain(MAX_JOINTS).validate(), Ok(()));
        assert_eq!(
            chain(MAX_JOINTS + 1).validate(),
            Err(RigError::TooManyJoints(MAX_JOINTS + 1))
        );
    }

    #[test]
    fn valid_rig_passes_and_bad_ones_say_why() {
        assert_eq!(arm().validate(), Ok(()));
        let mut r = arm();
        r.bones.push([2, 0]);
        assert_eq!(r.validate(), Err(RigError::Cycle(2)));
        let mut r = arm();
        r.bones[1] = [1, 7];
        assert!(matches!(
            r.validate(),
            Err(RigError::BadJointIndex {
                bone: 1,
                joint: 7,
                ..
            })
        ));
        let mut r = arm();
        r.joints[2] = [10.0, 0.1];
        assert_eq!(r.validate(), Err(RigError::ZeroLengthBone(1)));
        let mut r = arm();
        r.joints[0][0] = f32::NAN;
        assert_eq!(r.validate(), Err(RigError::NonFiniteJoint(0)));
        let mut r = arm();
        r.bones.push([1, 0]);
        assert_eq!(r.validate(), Err(RigError::DuplicateBone(0, 2)));
        assert_eq!(
            Rig {
                joints: vec![[0.0, 0.0]],
                bones: vec![],
                roles: None,
            }
            .validate(),
            Err(RigError::NoBones)
        );
        assert_eq!(
            arm().check_pose(&[[0.0, 0.0]]),
            Err(RigError::JointCount { got: 1, want: 3 })
        );
        assert_eq!(arm().shared_joints(), vec![1]);
        assert_eq!(arm().check_fits(20, 20), Ok(()));
        let mut r = arm();
        r.joints[1] = [1e30, 0.0];
        assert!(matches!(
            r.check_fits(20, 20),
            Err(RigError::OutsidePicture { joint: 1, .. })
        ));
        assert!(matches!(
            arm().check_pose_within(&[[0.0, 0.0], [1e30, -1e30], [1.0, 1.0]], 20, 20),
            Err(RigError::OutsidePicture { joint: 1, .. })
        ));
        assert_eq!(
            arm().check_pose_within(&[[-30.0, 0.0], [50.0, 0.0], [1.0, 1.0]], 20, 20),
            Ok(())
        );
    }

    #[test]
    fn interpolation_turns_the_short_way_and_hits_both_ends() {
        let r = arm();
        let a = r.joints.clone();
        // The forearm turned by 170° one way is the same as −190°: halfway is 85°, not −95°.
        let c = DVec2::new(10.0, 0.0);
        let tip = c + DVec2::from_angle(170f64.to_radians()) * 10.0;
        let b = vec![a[0], a[1], [tip.x as f32, tip.y as f32]];
        assert_eq!(r.interpolate(&a, &b, 0.0), a);
        let end = r.interpolate(&a, &b, 1.0);
        assert!((to_dvec(end[2]) - tip).length() < 1e-4);
        let mid = to_dvec(r.interpolate(&a, &b, 0.5)[2]) - c;
        assert!(
            (mid.y.atan2(mid.x).to_degrees() - 85.0).abs() < 1e-3,
            "{mid}"
        );
    }

    #[test]
    fn a_child_turning_back_against_its_parent_goes_the_short_way_relative_to_it() {
        let r = arm();
        let a = r.joints.clone();
        // The upper arm turns +120° about the shoulder; the forearm turns another +120° relative
        // to it, which in world terms is 240° = −120°.
        let elbow = DVec2::from_angle(120f64.to_radians()) * 10.0;
        let tip = elbow + DVec2::from_angle(240f64.to_radians()) * 10.0;
        let b = vec![
            a[0],
            [elbow.x as f32, elbow.y as f32],
            [tip.x as f32, tip.y as f32],
        ];
        let end = r.interpolate(&a, &b, 1.0);
        assert!((to_dvec(end[2]) - tip).length() < 1e-4);
        let mid = r.interpolate(&a, &b, 0.5);
        let upper = to_dvec(mid[1]) - to_dvec(mid[0]);
        let fore = to_dvec(mid[2]) - to_dvec(mid[1]);
        // Halfway: the upper arm at 60°, the forearm 60° further round relative to it (not −120°).
        assert!(
            (upper.to_angle().to_degrees() - 60.0).abs() < 1e-3,
            "{upper}"
        );
        let rel = upper.angle_to(fore).to_degrees();
        assert!((rel - 60.0).abs() < 1e-3, "relative angle {rel}");
    }

    #[test]
    fn frames_measure_angle_and_length() {
        let r = arm();
        let f = r.pose_frames(&[[0.0, 0.0], [0.0, 10.0], [0.0, 10.0]]);
        assert!((f[0].angle() - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert_eq!(f[0].length, 10.0);
        // A collapsed bone keeps its rest direction.
        assert_eq!(f[1].dir, DVec2::X);
        let (a, c) = f[0].local(DVec2::new(-2.0, 3.0));
        assert!((a - 3.0).abs() < 1e-12 && (c - 2.0).abs() < 1e-12);
        assert!((f[0].point(a, c) - DVec2::new(-2.0, 3.0)).length() < 1e-12);
    }
}
