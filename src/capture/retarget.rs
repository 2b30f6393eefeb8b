//! §4.2 Retargeting (formulas 7–8, the second pair so numbered): every bone of the tracked
//! skeleton passes on its length ratio `l_t / l_{t−1}` and angle increment `α_t − α_{t−1}` from
//! frame to frame, and the target rig's bone takes them on from its rest pose:
//! `l'_t = l'_{t−1}·Δl`, `α'_t = α'_{t−1} + Δα`. The root joint follows the source root's
//! displacement, scaled by the ratio of the two skeletons' sizes. A target with the same bones
//! (the same joint pairs, or the same tree numbered otherwise) takes them bone for bone; one of
//! another shape chain by chain (`chains`).

use super::chains::{lay_out, retarget_chains, ChainRetarget};
use super::mapping::{map_joints, Skeleton};
use super::{CaptureError, Track, TrackedFrame};
use crate::rig::body::{Anatomy, Exits};
use crate::rig::roles::assign;
use crate::rig::{Key, Keys, Rig};
use glam::DVec2;
use serde::{Deserialize, Serialize};

fn wrap(a: f64) -> f64 {
    DVec2::from_angle(a).to_angle()
}

fn vec(p: [f32; 2]) -> DVec2 {
    DVec2::new(f64::from(p[0]), f64::from(p[1]))
}

/// What a target bone takes from the source bone (or stretch of chain) it follows.
#[cfg_attr(test, derive(ts_rs::TS), ts(export))]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Follow {
    /// Formula 7 as the paper has it: the source's angle increments, added to the target's own
    /// rest pose (a drawing keeps the way it was drawn; a limb drawn level takes a raise from
    /// hanging past the vertical).
    #[default]
    Turns,
    /// The source's directions: each bone points as the source's does in every frame, at its
    /// own length times the source's stretch (the pose is the motion's, whatever the drawing's
    /// rest pose; the first frame already moves the limbs to the motion's start).
    Directions,
}

impl Follow {
    /// The name in the CLI and the page.
    pub fn from_name(name: &str) -> Option<Follow> {
        match name {
            "turns" => Some(Follow::Turns),
            "directions" => Some(Follow::Directions),
            _ => None,
        }
    }
}

/// The target's poses, one key per tracked frame, for a track whose skeleton has `bones`. A
/// target whose joints are numbered otherwise is matched joint to joint first (`mapping`); one of
/// another shape takes the motion chain by chain (`chains`).
/// `target_exits` says where the target's limbs leave its body (`rig::body`; empty where its
/// silhouette is not known).
pub fn retarget(
    track: &Track,
    bones: &[[usize; 2]],
    target: &Rig,
    target_exits: &Exits,
    follow: Follow,
) -> Result<Keys, CaptureError> {
    retarget_any(
        track,
        (bones, &Anatomy::default()),
        target,
        target_exits,
        follow,
    )
    .map(|r| r.keys)
}

/// As [`retarget`], for a source skeleton whose parts are `source.1` (its roles told from its
/// first frame's shape where it names none, and then a target of the same shape taken bone for
/// bone), and which of the target's parts the motion had nothing for.
pub fn retarget_any(
    track: &Track,
    (bones, parts): (&[[usize; 2]], &Anatomy),
    target: &Rig,
    target_exits: &Exits,
    follow: Follow,
) -> Result<ChainRetarget, CaptureError> {
    let named = !parts.roles.is_empty();
    match if named {
        None
    } else {
        same_shape(track, bones, target, follow)?
    } {
        Some(keys) => Ok(ChainRetarget {
            keys,
            unmatched: Vec::new(),
        }),
        None => {
            let Some(first) = track.frames.first() else {
                return Err(CaptureError::Retarget("the track has no frames".into()));
            };
            let source = Anatomy {
                roles: if named {
                    parts.roles.clone()
                } else {
                    assign(&first.joints, bones)
                },
                exits: parts.exits.clone(),
            };
            let target_parts = Anatomy {
                roles: target.roles(),
                exits: target_exits.clone(),
            };
            retarget_chains(track, &source, target, &target_parts, follow)
        }
    }
}

/// Formulas 7–8 where the target has the tracked skeleton's shape (`None` where it has not).
fn same_shape(
    track: &Track,
    bones: &[[usize; 2]],
    target: &Rig,
    follow: Follow,
) -> Result<Option<Keys>, CaptureError> {
    let Some(first) = track.frames.first() else {
        return Err(CaptureError::Retarget("the track has no frames".into()));
    };
    let n = first.joints.len();
    if track
        .frames
        .iter()
        .any(|f| f.joints.len() != n || f.joints.iter().flatten().any(|v| !v.is_finite()))
    {
        return Err(CaptureError::Retarget(
            "every tracked frame needs one finite position per joint".into(),
        ));
    }
    // Every tracked bone must be a bone of the target (either way round): the bone vectors are
    // read off the joints, so the direction a rig stores a bone in does not matter.
    let same = |a: &[usize; 2], b: &[usize; 2]| a == b || (a[0] == b[1] && a[1] == b[0]);
    let matched = bones
        .iter()
        .all(|b| target.bones.iter().any(|t| same(t, b)));
    let topology_differs = target.joints.len() != n || target.bones.len() != bones.len();
    if matched && !topology_differs {
        return same_bones(track, bones, target, follow).map(Some);
    }
    let Some(map) = map_joints(
        &Skeleton {
            joints: &first.joints,
            bones,
        },
        &Skeleton {
            joints: &target.joints,
            bones: &target.bones,
        },
    ) else {
        return Ok(None);
    };
    // The track renumbered into the target's joints.
    let renumbered = Track {
        frames: track
            .frames
            .iter()
            .map(|f| {
                let mut joints = vec![[0.0; 2]; n];
                let mut confidence = vec![0.0; n];
                for (j, &m) in map.iter().enumerate() {
                    joints[m] = f.joints[j];
                    confidence[m] = f.confidence.get(j).copied().unwrap_or(1.0);
                }
                TrackedFrame { joints, confidence }
            })
            .collect(),
        backdrop: track.backdrop,
    };
    let bones: Vec<[usize; 2]> = bones.iter().map(|&[a, b]| [map[a], map[b]]).collect();
    same_bones(&renumbered, &bones, target, follow).map(Some)
}

/// Formulas 7–8 for a target that has the tracked bones (with `Follow::Directions`, each bone's
/// angle is the source bone's own in every frame instead).
fn same_bones(
    track: &Track,
    bones: &[[usize; 2]],
    target: &Rig,
    follow: Follow,
) -> Result<Keys, CaptureError> {
    let Some(first) = track.frames.first() else {
        return Err(CaptureError::Retarget("the track has no frames".into()));
    };
    let n = first.joints.len();
    if bones.is_empty() {
        return Err(CaptureError::Retarget(
            "the tracked skeleton has no bones".into(),
        ));
    }
    let bone = |f: &[[f32; 2]], [a, b]: [usize; 2]| vec(f[b]) - vec(f[a]);
    let size = |f: &[[f32; 2]]| bones.iter().map(|&b| bone(f, b).length()).sum::<f64>();
    let source_size = size(&first.joints);
    let target_size = size(&target.joints);
    if source_size < 1e-6 || target_size < 1e-6 {
        return Err(CaptureError::Retarget("a skeleton has no length".into()));
    }
    let scale = target_size / source_size;
    // Formula 8's state: each bone's target length and angle, from the target at rest.
    let mut length: Vec<f64> = bones
        .iter()
        .map(|&b| bone(&target.joints, b).length())
        .collect();
    let mut angle: Vec<f64> = bones
        .iter()
        .map(|&b| bone(&target.joints, b).to_angle())
        .collect();
    // Joints placed parents first from the first bone's first joint (a tree of the bones).
    let root = bones[0][0];
    let tree = crate::rig::tree::walk(n, bones, [root]);
    let mut keys = Vec::with_capacity(track.frames.len());
    let mut prev = &first.joints;
    for (t, f) in track.frames.iter().enumerate() {
        if t > 0 {
            for (m, &b) in bones.iter().enumerate() {
                // Formula 7: the source bone's length ratio and angle increment.
                let (now, before) = (bone(&f.joints, b), bone(prev, b));
                let ratio = if before.length() > 1e-9 {
                    now.length() / before.length()
                } else {
                    1.0
                };
                length[m] *= ratio;
                angle[m] += wrap(now.to_angle() - before.to_angle());
            }
            prev = &f.joints;
        }
        if follow == Follow::Directions {
            for (m, &b) in bones.iter().enumerate() {
                let now = bone(&f.joints, b);
                if now.length() > 1e-9 {
                    angle[m] = now.to_angle();
                }
            }
        }
        let root_at =
            vec(target.joints[root]) + (vec(f.joints[root]) - vec(first.joints[root])) * scale;
        let joints = lay_out(&tree, bones, &target.joints, root, root_at, |m| {
            DVec2::from_angle(angle[m]) * length[m]
        });
        keys.push(Key {
            frame: t as i64,
            joints,
            ..Default::default()
        });
    }
    Ok(Keys { keys })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::capture::TrackedFrame;

    fn frame(j: &[[f32; 2]]) -> TrackedFrame {
        TrackedFrame {
            joints: j.to_vec(),
            confidence: vec![1.0; j.len()],
        }
    }

    #[test]
    fn following_directions_each_bone_points_as_the_sources_does_at_its_own_length() {
        let track = Track {
            frames: vec![
                frame(&[[0.0, 0.0], [10.0, 0.0], [20.0, 0.0]]),
                frame(&[[0.0, 0.0], [0.0, 10.0], [10.0, 10.0]]),
            ],
            backdrop: None,
        };
        let bones = [[0usize, 1], [1, 2]];
        // Drawn otherwise: the first bone down, the second up and to the left.
        let target = Rig {
            joints: vec![[100.0, 100.0], [100.0, 120.0], [80.0, 100.0]],
            bones: vec![[0, 1], [1, 2]],
            roles: None,
        };
        let v = |p: [f32; 2]| DVec2::new(f64::from(p[0]), f64::from(p[1]));
        let keys = retarget(&track, &bones, &target, &Exits::new(), Follow::Directions).unwrap();
        for (t, key) in keys.keys.iter().enumerate() {
            for &[a, b] in &bones {
                let want =
                    (v(track.frames[t].joints[b]) - v(track.frames[t].joints[a])).normalize();
                let got = v(key.joints[b]) - v(key.joints[a]);
                let rest = (v(target.joints[b]) - v(target.joints[a])).length();
                assert!(
                    want.angle_to(got).abs() < 1e-4,
                    "frame {t} bone {a}-{b}: {got}"
                );
                assert!((got.length() - rest).abs() < 1e-3);
            }
        }
        // Following turns, the first frame is the target's own rest pose instead.
        let turns = retarget(&track, &bones, &target, &Exits::new(), Follow::Turns).unwrap();
        assert_eq!(turns.keys[0].joints, target.joints);
    }

    #[test]
    fn every_bone_takes_on_the_length_ratio_and_angle_increment_of_formulas_7_and_8() {
        // A source arm that stretches its forearm and turns both bones over three frames.
        let track = Track {
            frames: vec![
                frame(&[[0.0, 0.0], [10.0, 0.0], [20.0, 0.0]]),
                frame(&[[1.0, 0.0], [11.0, 0.0], [11.0, 15.0]]),
                frame(&[[2.0, 1.0], [2.0, 11.0], [-10.0, 11.0]]),
            ],
            backdrop: None,
        };
        let bones = [[0usize, 1], [1, 2]];
        // The target: twice the size, the second bone stored the other way round.
        let target = Rig {
            joints: vec![[100.0, 100.0], [100.0, 120.0], [130.0, 120.0]],
            bones: vec![[0, 1], [2, 1]],
            roles: None,
        };
        let keys = retarget(&track, &bones, &target, &Exits::new(), Follow::Turns).unwrap();
        assert_eq!(keys.keys.len(), 3);
        assert_eq!(keys.keys[0].joints, target.joints);
        let v = |p: [f32; 2]| DVec2::new(f64::from(p[0]), f64::from(p[1]));
        let b = |f: &[[f32; 2]], [a, c]: [usize; 2]| v(f[c]) - v(f[a]);
        for t in 1..3 {
            for &bone in &bones {
                let (s1, s0) = (
                    b(&track.frames[t].joints, bone),
                    b(&track.frames[t - 1].joints, bone),
                );
                let (g1, g0) = (
                    b(&keys.keys[t].joints, bone),
                    b(&keys.keys[t - 1].joints, bone),
                );
                assert!((g1.length() / g0.length() - s1.length() / s0.length()).abs() < 1e-5);
                let turn = |x: DVec2, y: DVec2| wrap(x.to_angle() - y.to_angle());
                assert!((turn(g1, g0) - turn(s1, s0)).abs() < 1e-5, "frame {t}");
            }
        }
        // The root moves by the source root's displacement times the size ratio (50/20 here).
        let root = v(keys.keys[2].joints[0]) - v(target.joints[0]);
        assert!(
            (root - DVec2::new(2.0, 1.0) * 2.5).length() < 1e-4,
            "{root:?}"
        );
        // The same target with its joints numbered otherwise (joint j is now perm[j]) gives the
        // same poses, renumbered.
        let perm = [1, 2, 0];
        let renumbered = Rig {
            joints: vec![target.joints[2], target.joints[0], target.joints[1]],
            bones: vec![[1, 2], [0, 2]],
            roles: None,
        };
        let again = retarget(&track, &bones, &renumbered, &Exits::new(), Follow::Turns).unwrap();
        for (k, r) in keys.keys.iter().zip(&again.keys) {
            for (j, &m) in perm.iter().enumerate() {
                let (a, b) = (v(k.joints[j]), v(r.joints[m]));
                assert!(a.distance(b) < 1e-4, "{a} {b}");
            }
        }
        // Another shape of tree with no part in common (a lone arm's chain has no role) is
        // refused with a message.
        let other = Rig {
            joints: vec![[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [0.0, 5.0]],
            bones: vec![[0, 1], [0, 2], [0, 3]],
            roles: None,
        };
        let err = retarget(&track, &bones, &other, &Exits::new(), Follow::Turns)
            .unwrap_err()
            .to_string();
        assert!(err.contains("no part in common"), "{err}");
    }
}
