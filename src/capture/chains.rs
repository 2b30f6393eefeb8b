//! §4.2 Retargeting onto a rig of another shape (formulas 7–8 spread along chains): the source's
//! and the target's chains are paired by role (`rig::roles`), and each target bone takes on the
//! turn and stretch of the stretch of source chain it covers — the same share of the chain's
//! length at rest — frame after frame. Where the two chains have as many bones, bone k follows
//! bone k exactly as formulas 7–8 say; a two-bone target arm under a three-bone source arm
//! follows the chords of the source arm's first and second halves; a three-bone target leg
//! under a one-bone source leg turns as one piece with it. Target parts with no counterpart keep
//! their rest angles and lengths and move with what they hang from; an animal's legs with no
//! counterpart take a figure's arms and legs (`Role::stand_in`), and the other way round. The root (the hips, or the
//! first part both have) follows the source's, scaled by the skeletons' sizes.

use super::retarget::Follow;
use super::{CaptureError, Track};
use crate::rig::body::Anatomy;
use crate::rig::roles::{Role, Roles};
use crate::rig::{Key, Keys, Rig};
use glam::DVec2;

fn wrap(a: f64) -> f64 {
    DVec2::from_angle(a).to_angle()
}

fn vec(p: [f32; 2]) -> DVec2 {
    DVec2::new(f64::from(p[0]), f64::from(p[1]))
}

/// The motion on the target and the target's parts it had nothing for.
#[derive(Clone, Debug)]
pub struct ChainRetarget {
    pub keys: Keys,
    /// Target roles the source has no chain for (they stay at rest).
    pub unmatched: Vec<Role>,
}

/// Where a target chain's joint sits on the source chain: a source bone and how far along it.
#[derive(Clone, Copy)]
struct Place {
    bone: usize,
    along: f64,
}

fn chain_length(joints: &[[f32; 2]], chain: &[usize]) -> Vec<f64> {
    let mut cum = vec![0.0];
    for w in chain.windows(2) {
        let last = cum[cum.len() - 1];
        cum.push(last + vec(joints[w[0]]).distance(vec(joints[w[1]])));
    }
    cum
}

/// The source places of every joint of a target chain: joint k on joint k where the chains have
/// as many bones, else at the same share of the chain's rest length.
fn share(src_rest: &[[f32; 2]], src: &[usize], dst_rest: &[[f32; 2]], dst: &[usize]) -> Vec<Place> {
    let (ns, nd) = (src.len() - 1, dst.len() - 1);
    if ns == 0 {
        // No source stretch (a chain with no collar bone under one that has it): the target's
        // stretch has no turn to follow and keeps its rest.
        return vec![
            Place {
                bone: 0,
                along: 0.0
            };
            nd + 1
        ];
    }
    if ns == nd {
        return (0..=nd)
            .map(|k| Place {
                bone: k.min(ns - 1),
                along: if k == ns { 1.0 } else { 0.0 },
            })
            .collect();
    }
    let cs = chain_length(src_rest, src);
    let cd = chain_length(dst_rest, dst);
    let (ts, td) = (cs[ns].max(1e-9), cd[nd].max(1e-9));
    cd.iter()
        .map(|&d| {
            let u = d / td * ts;
            let bone = (0..ns).find(|&b| u <= cs[b + 1]).unwrap_or(ns - 1);
            let len = (cs[bone + 1] - cs[bone]).max(1e-9);
            Place {
                bone,
                along: ((u - cs[bone]) / len).clamp(0.0, 1.0),
            }
        })
        .collect()
}

/// The source places of every joint of a target chain, the stretch inside the body (up to the
/// chain's exit, `rig::body`) and the limb each spread over their counterparts: the target's
/// collar follows the source's collar and its limb the source's limb, whatever their lengths.
/// `es` and `ed` are the source's and the target's exits (0 where a chain has no collar).
fn places(
    src_rest: &[[f32; 2]],
    (src, es): (&[usize], usize),
    dst_rest: &[[f32; 2]],
    (dst, ed): (&[usize], usize),
) -> Vec<Place> {
    let (es, ed) = (
        es.min(src.len().saturating_sub(2)),
        ed.min(dst.len().saturating_sub(2)),
    );
    let mut at = share(src_rest, &src[..=es], dst_rest, &dst[..=ed]);
    at.pop();
    at.extend(
        share(src_rest, &src[es..], dst_rest, &dst[ed..])
            .into_iter()
            .map(|p| Place {
                bone: p.bone + es,
                along: p.along,
            }),
    );
    at
}

/// A target bone driven by a source chain: the places its two ends sit at, whether the chain
/// runs the way the bone is stored, and whether it turns even when bones follow directions.
#[derive(Clone, Copy)]
struct Drive<'a> {
    src: &'a [usize],
    from: Place,
    to: Place,
    forward: bool,
    /// The first bone of a limb that leaves a hub it shares with its twin (a drawing's legs
    /// from one point under the body) under a source limb that starts off the hub (a hip
    /// joint): pointed as the source's, both twins would lie on one line; turned, it keeps the
    /// splay it was drawn with.
    turns: bool,
}

fn point(frame: &[[f32; 2]], chain: &[usize], p: Place) -> DVec2 {
    let (a, b) = (vec(frame[chain[p.bone]]), vec(frame[chain[p.bone + 1]]));
    a + (b - a) * p.along
}

/// A pose from its root's place and every bone's vector (from its first joint to its second),
/// laid out along `tree` (walked from `root` over `bones`); joints in other trees than the
/// root's keep their `rest` places.
pub(super) fn lay_out(
    tree: &crate::rig::tree::JointTree,
    bones: &[[usize; 2]],
    rest: &[[f32; 2]],
    root: usize,
    root_at: DVec2,
    vector: impl Fn(usize) -> DVec2,
) -> Vec<[f32; 2]> {
    let mut joints: Vec<Option<DVec2>> = vec![None; rest.len()];
    joints[root] = Some(root_at);
    for &j in &tree.order {
        let Some((p, m)) = tree.parent[j] else {
            continue;
        };
        let d = vector(m);
        joints[j] = joints[p].map(|q| if bones[m][1] == j { q + d } else { q - d });
    }
    joints
        .iter()
        .zip(rest)
        .map(|(p, r)| {
            let p = p.unwrap_or_else(|| vec(*r));
            [p.x as f32, p.y as f32]
        })
        .collect()
}

/// The chain roles in the order the root is looked for.
const ROOTS: [Role; 11] = [
    Role::Spine,
    Role::LegLeft,
    Role::LegRight,
    Role::LegBackLeft,
    Role::LegBackRight,
    Role::Head,
    Role::ArmLeft,
    Role::ArmRight,
    Role::LegFrontLeft,
    Role::LegFrontRight,
    Role::Tail,
];

/// A target chain and the source chain that drives it, each with its exit from the body.
struct Pair<'a> {
    role: Role,
    src: &'a [usize],
    src_exit: usize,
    dst: &'a [usize],
    dst_exit: usize,
}

/// Every target chain with a source chain to follow: the one of its role, else of its stand-in's
/// (a figure's arms for an animal's front legs, and so on).
fn pairs<'a>(source: &'a Anatomy, target: &'a Anatomy) -> Vec<Pair<'a>> {
    target
        .roles
        .iter()
        .filter_map(|(role, dst)| {
            let from = if source.roles.contains_key(role) {
                *role
            } else {
                role.stand_in().filter(|r| source.roles.contains_key(r))?
            };
            Some(Pair {
                role: *role,
                src: source.roles.get(&from)?,
                src_exit: source.exit(from),
                dst,
                dst_exit: target.exit(*role),
            })
        })
        .collect()
}

/// What drives each target bone: the places on its source chain its two ends sit at (see
/// `places`), for every target chain `pairs` pairs with a source chain (the source at rest in
/// `source_rest`).
fn drives<'a>(
    pairs: &[Pair<'a>],
    source_rest: &[[f32; 2]],
    target: &Rig,
) -> Vec<Option<Drive<'a>>> {
    let bone_of = |a: usize, b: usize| {
        target
            .bones
            .iter()
            .position(|&[x, y]| (x, y) == (a, b) || (x, y) == (b, a))
    };
    let mut drive: Vec<Option<Drive>> = vec![None; target.bones.len()];
    // Limbs that leave the body from one joint with another limb.
    let shared = |p: &Pair| {
        let limb = |r: Role| !matches!(r, Role::Spine | Role::Head | Role::Tail);
        limb(p.role)
            && pairs
                .iter()
                .any(|q| q.role != p.role && limb(q.role) && q.dst[0] == p.dst[0])
    };
    for p in pairs {
        let (src, dst) = (p.src, p.dst);
        let at = places(
            source_rest,
            (src, p.src_exit),
            &target.joints,
            (dst, p.dst_exit),
        );
        for k in 0..dst.len() - 1 {
            if let Some(m) = bone_of(dst[k], dst[k + 1]) {
                // Whether the chord runs the way the bone is stored.
                let forward = target.bones[m][0] == dst[k];
                drive[m] = Some(Drive {
                    src,
                    from: at[k],
                    to: at[k + 1],
                    forward,
                    turns: k == 0 && p.dst_exit == 0 && p.src_exit > 0 && shared(p),
                });
            }
        }
    }
    drive
}

/// Formulas 7–8 along chains paired by role (see the module's note). `frames[0]` is the pose
/// the increments are counted from (the source's rest); its key is the target's rest.
pub fn retarget_chains(
    track: &Track,
    source: &Anatomy,
    target: &Rig,
    target_parts: &Anatomy,
    follow: Follow,
) -> Result<ChainRetarget, CaptureError> {
    let Some(first) = track.frames.first() else {
        return Err(CaptureError::Retarget("the track has no frames".into()));
    };
    let names = |r: &Roles| r.keys().map(|k| k.name()).collect::<Vec<_>>().join(", ");
    let pairs = pairs(source, target_parts);
    let (source_roles, target_roles) = (&source.roles, &target_parts.roles);
    if pairs.is_empty() {
        return Err(CaptureError::Retarget(format!(
            "the motion and the rig have no part in common (the motion's parts: {}; the rig's: {})",
            if source_roles.is_empty() {
                "none found".into()
            } else {
                names(source_roles)
            },
            if target_roles.is_empty() {
                "none found: no head, arm, leg or tail shows in its shape — is the character \
                 found whole? Fix the mask, or name the parts by hand"
                    .into()
            } else {
                names(target_roles)
            },
        )));
    }
    let n = first.joints.len();
    if pairs.iter().any(|p| p.src.iter().any(|&j| j >= n)) {
        return Err(CaptureError::Retarget(
            "a part of the motion names a joint it does not have".into(),
        ));
    }
    let unmatched = target_roles
        .keys()
        .filter(|r| !pairs.iter().any(|p| p.role == **r))
        .copied()
        .collect();
    let size = |joints: &[[f32; 2]], chains: &mut dyn Iterator<Item = &[usize]>| {
        chains
            .map(|c| chain_length(joints, c).last().copied().unwrap_or(0.0))
            .sum::<f64>()
    };
    let source_size = size(&first.joints, &mut pairs.iter().map(|p| p.src));
    let target_size = size(&target.joints, &mut pairs.iter().map(|p| p.dst));
    if source_size < 1e-6 || target_size < 1e-6 {
        return Err(CaptureError::Retarget("a skeleton has no length".into()));
    }
    let scale = target_size / source_size;
    // Each target bone: its rest angle and length, and, if a chain drives it, the two source
    // places its ends sit at.
    let rest_vec =
        |m: usize| vec(target.joints[target.bones[m][1]]) - vec(target.joints[target.bones[m][0]]);
    let drive = drives(&pairs, &first.joints, target);
    let chord = |f: &[[f32; 2]], m: usize| {
        drive[m].map(|d| {
            let c = point(f, d.src, d.to) - point(f, d.src, d.from);
            if d.forward {
                c
            } else {
                -c
            }
        })
    };
    let root_role = ROOTS
        .iter()
        .copied()
        .find(|r| pairs.iter().any(|p| p.role == *r))
        .unwrap_or(pairs[0].role);
    let (src_root, dst_root) = pairs
        .iter()
        .find(|p| p.role == root_role)
        .map(|p| (p.src[0], p.dst[0]))
        .unwrap_or((pairs[0].src[0], pairs[0].dst[0]));
    let tree = crate::rig::tree::walk(target.joints.len(), &target.bones, [dst_root]);
    let mut turn = vec![0.0f64; target.bones.len()];
    let mut keys = Vec::with_capacity(track.frames.len());
    let mut prev = &first.joints;
    for (t, f) in track.frames.iter().enumerate() {
        if f.joints.len() != n || f.joints.iter().flatten().any(|v| !v.is_finite()) {
            return Err(CaptureError::Retarget(
                "every tracked frame needs one finite position per joint".into(),
            ));
        }
        let mut vectors: Vec<DVec2> = (0..target.bones.len()).map(rest_vec).collect();
        for (m, v) in vectors.iter_mut().enumerate() {
            let (Some(now), Some(before), Some(rest)) =
                (chord(&f.joints, m), chord(prev, m), chord(&first.joints, m))
            else {
                continue;
            };
            // Formula 7 frame to frame (so a turn past half a circle is followed), formula 8 on.
            if t > 0 {
                turn[m] += wrap(now.to_angle() - before.to_angle());
            }
            let ratio = if rest.length() > 1e-9 {
                now.length() / rest.length()
            } else {
                1.0
            };
            let turns = drive[m].is_some_and(|d| d.turns);
            *v = match follow {
                Follow::Directions if now.length() > 1e-9 && !turns => {
                    DVec2::from_angle(now.to_angle()) * v.length() * ratio
                }
                _ => DVec2::from_angle(turn[m]).rotate(*v) * ratio,
            };
        }
        prev = &f.joints;
        let root_at = vec(target.joints[dst_root])
            + (vec(f.joints[src_root]) - vec(first.joints[src_root])) * scale;
        let joints = lay_out(
            &tree,
            &target.bones,
            &target.joints,
            dst_root,
            root_at,
            |m| vectors[m],
        );
        keys.push(Key {
            frame: t as i64,
            joints,
            ..Default::default()
        });
    }
    Ok(ChainRetarget {
        keys: Keys { keys },
        unmatched,
    })
}

/// How far, at most, a bone of `target` in `keys` strays from formula 7's angle increment of the
/// stretch of source chain it follows (the whole bone where the chains have as many bones), in
/// degrees: the check that the limbs move as in the source. `frames` are the source's poses,
/// one per key, each measured from `rest`, as the keys are from the target's rest. `None` if
/// the two share no part.
pub fn turn_error(
    rest: &[[f32; 2]],
    frames: &[super::TrackedFrame],
    source: &Anatomy,
    target: &Rig,
    target_parts: &Anatomy,
    keys: &Keys,
) -> Option<f64> {
    let angle = |f: &[[f32; 2]], a: usize, b: usize| (vec(f[b]) - vec(f[a])).to_angle();
    let mut worst: Option<f64> = None;
    for p in pairs(source, target_parts) {
        let (src, dst) = (p.src, p.dst);
        if src.iter().any(|&j| j >= rest.len()) || dst.iter().any(|&j| j >= target.joints.len()) {
            continue;
        }
        let at = places(rest, (src, p.src_exit), &target.joints, (dst, p.dst_exit));
        for k in 0..dst.len() - 1 {
            let chord =
                |f: &[[f32; 2]]| (point(f, src, at[k + 1]) - point(f, src, at[k])).to_angle();
            for (frame, key) in frames.iter().zip(&keys.keys) {
                if frame.joints.len() != rest.len() || key.joints.len() != target.joints.len() {
                    return None;
                }
                let want = wrap(chord(&frame.joints) - chord(rest));
                let got = wrap(
                    angle(&key.joints, dst[k], dst[k + 1])
                        - angle(&target.joints, dst[k], dst[k + 1]),
                );
                let e = wrap(want - got).abs().to_degrees();
                worst = Some(worst.map_or(e, |w| w.max(e)));
            }
        }
    }
    worst
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::capture::TrackedFrame;
    use crate::rig::roles::assign;

    fn frame(j: Vec<[f32; 2]>) -> TrackedFrame {
        let n = j.len();
        TrackedFrame {
            joints: j,
            confidence: vec![1.0; n],
        }
    }

    /// A standing figure: hips 0, neck 1, head 2; arms from the neck and legs from the hips, each
    /// of `arm` and `leg` bones, straight.
    fn figure(arm: usize, leg: usize, at: DVec2, size: f64) -> Rig {
        let mut joints = vec![
            at,
            at + DVec2::new(0.0, -size),
            at + DVec2::new(0.0, -1.4 * size),
        ];
        let mut bones = vec![[0, 1], [1, 2]];
        let limb = |joints: &mut Vec<DVec2>,
                    bones: &mut Vec<[usize; 2]>,
                    from: usize,
                    dir: DVec2,
                    count: usize| {
            let mut last = from;
            for k in 1..=count {
                joints.push(joints[from] + dir * (size * k as f64 / count as f64));
                bones.push([last, joints.len() - 1]);
                last = joints.len() - 1;
            }
        };
        limb(&mut joints, &mut bones, 1, DVec2::new(-0.8, 0.45), arm);
        limb(&mut joints, &mut bones, 1, DVec2::new(0.8, 0.45), arm);
        limb(&mut joints, &mut bones, 0, DVec2::new(-0.3, 0.95), leg);
        limb(&mut joints, &mut bones, 0, DVec2::new(0.3, 0.95), leg);
        Rig {
            joints: joints.iter().map(|p| [p.x as f32, p.y as f32]).collect(),
            bones,
            roles: None,
        }
    }

    /// The rig's joints with every bone of the chain `role` turned by `a` about its first joint.
    fn turned(rig: &Rig, roles: &Roles, role: Role, a: f64) -> Vec<[f32; 2]> {
        let mut j = rig.joints.clone();
        let chain = &roles[&role];
        let pivot = vec(j[chain[0]]);
        for &k in &chain[1..] {
            let p = pivot + DVec2::from_angle(a).rotate(vec(j[k]) - pivot);
            j[k] = [p.x as f32, p.y as f32];
        }
        j
    }

    #[test]
    fn following_directions_a_limb_drawn_otherwise_points_as_the_sources_does() {
        let src = figure(3, 3, DVec2::new(200.0, 300.0), 100.0);
        let drawn = figure(2, 1, DVec2::new(500.0, 500.0), 150.0);
        let (sr, dr) = (
            assign(&src.joints, &src.bones),
            assign(&drawn.joints, &drawn.bones),
        );
        // The target's left arm is drawn 40° higher than the source's.
        let dst = Rig {
            joints: turned(&drawn, &dr, Role::ArmLeft, -0.7),
            ..drawn.clone()
        };
        let raised = turned(&src, &sr, Role::ArmLeft, -std::f64::consts::FRAC_PI_3);
        let track = Track {
            frames: vec![frame(src.joints.clone()), frame(raised.clone())],
            backdrop: None,
        };
        let out = by_roles(&track, &sr, &dst, &dr, Follow::Directions).unwrap();
        let arm = &sr[&Role::ArmLeft];
        let want = (vec(raised[arm[arm.len() - 1]]) - vec(raised[arm[0]])).to_angle();
        let chain = &dr[&Role::ArmLeft];
        for w in chain.windows(2) {
            let got = (vec(out.keys.keys[1].joints[w[1]]) - vec(out.keys.keys[1].joints[w[0]]))
                .to_angle();
            assert!(
                wrap(got - want).abs().to_degrees() < 0.1,
                "{}° want {}°",
                got.to_degrees(),
                want.to_degrees()
            );
        }
        // Following turns, it is 40° off that (its own rest plus the source's raise).
        let turns = by_roles(&track, &sr, &dst, &dr, Follow::Turns).unwrap();
        let w = &chain[..2];
        let got = (vec(turns.keys.keys[1].joints[w[1]]) - vec(turns.keys.keys[1].joints[w[0]]))
            .to_angle();
        assert!((wrap(got - want).abs().to_degrees() - 40.1).abs() < 0.5);
    }

    #[test]
    fn chains_of_other_lengths_turn_as_the_source_chain_turns() {
        // A source with three-bone arms and legs; a target with two-bone arms and one-bone legs.
        let src = figure(3, 3, DVec2::new(200.0, 300.0), 100.0);
        let dst = figure(2, 1, DVec2::new(500.0, 500.0), 150.0);
        let (sr, dr) = (
            assign(&src.joints, &src.bones),
            assign(&dst.joints, &dst.bones),
        );
        assert_eq!(sr.len(), 6, "{sr:?}");
        assert_eq!(dr.len(), 6, "{dr:?}");
        // The source raises its left arm 60° as one piece and swings its right leg 20°.
        let raised = turned(&src, &sr, Role::ArmLeft, -std::f64::consts::FRAC_PI_3);
        let mut swung = src.clone();
        swung.joints = raised;
        let both = turned(&swung, &sr, Role::LegRight, 0.349);
        let track = Track {
            frames: vec![frame(src.joints.clone()), frame(both)],
            backdrop: None,
        };
        let out = by_roles(&track, &sr, &dst, &dr, Follow::Turns).unwrap();
        assert!(out.unmatched.is_empty());
        let k = &out.keys.keys;
        assert_eq!(k[0].joints, dst.joints);
        // Every bone of the target's left arm turned by 60°, its right leg by 20°, the rest not.
        let angle = |f: &[[f32; 2]], [a, b]: [usize; 2]| (vec(f[b]) - vec(f[a])).to_angle();
        for (m, &b) in dst.bones.iter().enumerate() {
            let d = wrap(angle(&k[1].joints, b) - angle(&dst.joints, b)).to_degrees();
            let in_chain = |r: Role| {
                dr[&r]
                    .windows(2)
                    .any(|w| (w[0], w[1]) == (b[0], b[1]) || (w[1], w[0]) == (b[0], b[1]))
            };
            let want = if in_chain(Role::ArmLeft) {
                -60.0
            } else if in_chain(Role::LegRight) {
                20.0
            } else {
                0.0
            };
            assert!((d - want).abs() < 0.1, "bone {m}: {d}° want {want}°");
            let len = |f: &[[f32; 2]]| (vec(f[b[1]]) - vec(f[b[0]])).length();
            assert!((len(&k[1].joints) / len(&dst.joints) - 1.0).abs() < 1e-4);
        }
    }

    #[test]
    fn parts_with_no_counterpart_stay_at_rest_and_are_named() {
        let src = figure(2, 2, DVec2::new(200.0, 300.0), 100.0);
        let dst = figure(2, 2, DVec2::new(200.0, 300.0), 100.0);
        let mut sr = assign(&src.joints, &src.bones);
        sr.remove(&Role::ArmLeft);
        let dr = assign(&dst.joints, &dst.bones);
        let track = Track {
            frames: vec![frame(src.joints.clone()), frame(src.joints.clone())],
            backdrop: None,
        };
        let out = by_roles(&track, &sr, &dst, &dr, Follow::Turns).unwrap();
        assert_eq!(out.unmatched, vec![Role::ArmLeft]);
        // Nothing in common at all is refused with the parts named.
        let none: Roles = [(Role::Tail, vec![0, 1])].into();
        let err = by_roles(&track, &none, &dst, &dr, Follow::Turns)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("no part in common") && err.contains("tail"),
            "{err}"
        );
    }

    /// `retarget_chains` between rigs whose chains all start at their limb.
    fn by_roles(
        track: &Track,
        source: &Roles,
        target: &Rig,
        target_roles: &Roles,
        follow: Follow,
    ) -> Result<ChainRetarget, CaptureError> {
        retarget_chains(
            track,
            &source.clone().into(),
            target,
            &target_roles.clone().into(),
            follow,
        )
    }

    /// The angle of `joints`' bone `a`–`b`.
    fn angle(joints: &[[f32; 2]], a: usize, b: usize) -> f64 {
        (vec(joints[b]) - vec(joints[a])).to_angle()
    }

    #[test]
    fn a_collar_follows_a_collar_and_a_limb_the_limb() {
        // The source's arms are a collar bone inside the body and a two-bone limb (exit 1); it
        // raises its left limb 60° about the shoulder, the collar still.
        let src = figure(3, 3, DVec2::new(200.0, 300.0), 100.0);
        let sr = assign(&src.joints, &src.bones);
        let arm = sr[&Role::ArmLeft].clone();
        let mut raised = src.joints.clone();
        let pivot = vec(raised[arm[1]]);
        for &k in &arm[2..] {
            let p = pivot
                + DVec2::from_angle(-std::f64::consts::FRAC_PI_3).rotate(vec(raised[k]) - pivot);
            raised[k] = [p.x as f32, p.y as f32];
        }
        let track = Track {
            frames: vec![frame(src.joints.clone()), frame(raised)],
            backdrop: None,
        };
        let with_collars = |roles: &Roles| Anatomy {
            roles: roles.clone(),
            exits: [(Role::ArmLeft, 1), (Role::ArmRight, 1)]
                .into_iter()
                .collect(),
        };
        let source = with_collars(&sr);
        let turn = |keys: &Keys, joints: &[[f32; 2]], a: usize, b: usize| {
            wrap(angle(&keys.keys[1].joints, a, b) - angle(joints, a, b)).to_degrees()
        };
        // A target arm of two bones, no collar: both bones are the limb and turn with it.
        let bare = figure(2, 1, DVec2::new(500.0, 500.0), 150.0);
        let br = assign(&bare.joints, &bare.bones);
        let out =
            retarget_chains(&track, &source, &bare, &br.clone().into(), Follow::Turns).unwrap();
        for w in br[&Role::ArmLeft].windows(2) {
            let t = turn(&out.keys, &bare.joints, w[0], w[1]);
            assert!((t + 60.0).abs() < 0.5, "bone {w:?} turned {t:.1}°");
        }
        // A target with a collar too: its collar stays, its limb turns 60°.
        let collared = figure(3, 1, DVec2::new(500.0, 500.0), 150.0);
        let cr = assign(&collared.joints, &collared.bones);
        let out = retarget_chains(
            &track,
            &source,
            &collared,
            &with_collars(&cr),
            Follow::Turns,
        )
        .unwrap();
        let chain = &cr[&Role::ArmLeft];
        assert!(turn(&out.keys, &collared.joints, chain[0], chain[1]).abs() < 0.5);
        for w in chain[1..].windows(2) {
            let t = turn(&out.keys, &collared.joints, w[0], w[1]);
            assert!((t + 60.0).abs() < 0.5, "bone {w:?} turned {t:.1}°");
        }
        // A source with no collar under a target with one: the collar has nothing to follow
        // and keeps its rest.
        let plain = retarget_chains(
            &track,
            &sr.clone().into(),
            &collared,
            &with_collars(&cr),
            Follow::Turns,
        )
        .unwrap();
        assert!(turn(&plain.keys, &collared.joints, chain[0], chain[1]).abs() < 0.5);
    }
}
