//! §4.2 Which joints of a BVH skeleton are the performer's head, hands and feet, and the chains
//! of a figure (`rig::roles`) read from them: the spine from the hips up to where the arms
//! branch, the head from there up, each arm from there to its hand and each leg from the hips to
//! its foot. The five ends are found by name in the common conventions (Mixamo's
//! `mixamorig:LeftHand`, CMU's `LeftFoot`, Rokoko's, Biovision's, 3ds Max's `Bip01 L Hand`), by
//! the tree's shape where the names say nothing, or as the user names them. Fingers and toes lie
//! past the ends and are left out; joints that sit on their parent (CMU's `LHipJoint`) collapse;
//! however many spine joints a file has, they are one chain, spread along the rig's spine.

use super::parse::Bvh;
use super::pose::rest;
use super::view::side;
use super::BvhError;
use crate::rig::body::Exits;
use crate::rig::roles::{Role, Roles};
use glam::DVec3;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// An end of the performer's figure.
#[cfg_attr(test, derive(ts_rs::TS), ts(export))]
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum End {
    Head,
    LeftHand,
    RightHand,
    LeftFoot,
    RightFoot,
}

impl End {
    pub const ALL: [End; 5] = [
        End::Head,
        End::LeftHand,
        End::RightHand,
        End::LeftFoot,
        End::RightFoot,
    ];

    /// The name in a mapping (`head=Head` on the command line, the page's mapping panel).
    pub fn name(self) -> &'static str {
        match self {
            End::Head => "head",
            End::LeftHand => "left_hand",
            End::RightHand => "right_hand",
            End::LeftFoot => "left_foot",
            End::RightFoot => "right_foot",
        }
    }

    pub fn from_name(name: &str) -> Option<End> {
        End::ALL.into_iter().find(|e| e.name() == name)
    }

    /// The rig role whose chain ends here.
    pub fn role(self) -> Role {
        match self {
            End::Head => Role::Head,
            End::LeftHand => Role::ArmLeft,
            End::RightHand => Role::ArmRight,
            End::LeftFoot => Role::LegLeft,
            End::RightFoot => Role::LegRight,
        }
    }
}

/// The user's names for ends (the file's joint names), and which ends were found how.
pub type Mapping = BTreeMap<End, String>;

/// The words a joint's name is made of, lower case, its side and any namespace taken off:
/// `mixamorig:LeftForeArm` → (left, "forearm"), `Bip01 R Calf` → (right, "calf"),
/// `lhumerus` → (left, "humerus").
pub(super) fn word(name: &str) -> (Option<bool>, String) {
    let base = name.rsplit([':', '|']).next().unwrap_or(name);
    let mut sided = side(base);
    let mut parts: Vec<String> = base
        .split([' ', '_', '.', '-'])
        .filter(|p| !p.is_empty())
        .map(str::to_ascii_lowercase)
        .collect();
    // 3ds Max's biped: "Bip01 L Thigh".
    if let Some(k) = parts.iter().position(|p| p == "l" || p == "r") {
        sided = sided.or(Some(parts[k] == "l"));
        parts.remove(k);
    }
    parts.retain(|p| !p.starts_with("bip") && p != "l" && p != "r");
    let mut w: String = parts.concat();
    for (prefix, left) in [("left", true), ("right", false)] {
        if let Some(rest) = w.strip_prefix(prefix) {
            sided = sided.or(Some(left));
            w = rest.to_string();
        }
    }
    // A side as a bare first letter: CMU's "LHipJoint", its ASF names' "lhumerus", "rfoot".
    let capital = base.len() > 1
        && matches!(base.as_bytes()[0], b'L' | b'R')
        && base.as_bytes()[1].is_ascii_uppercase();
    if (capital || (sided.is_none() && KNOWN.contains(&w.get(1..).unwrap_or("")))) && w.len() > 1 {
        if let Some(left) = match w.as_bytes()[0] {
            b'l' => Some(true),
            b'r' => Some(false),
            _ => None,
        } {
            sided = Some(left);
            w = w[1..].to_string();
        }
    }
    for s in ["left", "right"] {
        if let Some(rest) = w.strip_suffix(s) {
            w = rest.to_string();
        }
    }
    (sided, w)
}

const HANDS: [&str; 3] = ["hand", "wrist", "palm"];
const FEET: [&str; 2] = ["foot", "ankle"];
const HEADS: [&str; 1] = ["head"];
/// Words that say a joint's part, to read a side off a bare first letter.
const KNOWN: [&str; 12] = [
    "hand", "wrist", "foot", "ankle", "humerus", "radius", "femur", "tibia", "clavicle",
    "shoulder", "hip", "hipjoint",
];

/// The ends the names give.
fn by_name(bvh: &Bvh) -> BTreeMap<End, usize> {
    let mut out = BTreeMap::new();
    for (j, joint) in bvh.joints.iter().enumerate() {
        if joint.end_site {
            continue;
        }
        let (s, w) = word(&joint.name);
        let end = if HEADS.contains(&w.as_str()) && s.is_none() {
            End::Head
        } else if HANDS.contains(&w.as_str()) {
            match s {
                Some(true) => End::LeftHand,
                Some(false) => End::RightHand,
                None => continue,
            }
        } else if FEET.contains(&w.as_str()) {
            match s {
                Some(true) => End::LeftFoot,
                Some(false) => End::RightFoot,
                None => continue,
            }
        } else {
            continue;
        };
        // The first in the file wins (a hand before its fingers' "hand…" joints).
        out.entry(end).or_insert(j);
    }
    out
}

/// The joints' children.
fn children(bvh: &Bvh) -> Vec<Vec<usize>> {
    let mut c = vec![Vec::new(); bvh.joints.len()];
    for (j, joint) in bvh.joints.iter().enumerate() {
        if let Some(p) = joint.parent {
            c[p].push(j);
        }
    }
    c
}

/// From `j` down through joints with one child, to the first that branches (a hand with its
/// fingers) or ends; then back up past bones much shorter than the limb's longest (toes, a hand's
/// end site), so the end is the wrist or the ankle.
fn tip(j: usize, kids: &[Vec<usize>], at: &[DVec3]) -> usize {
    let mut path = vec![j];
    while let [only] = kids[*path.last().unwrap_or(&j)].as_slice() {
        path.push(*only);
    }
    let lengths: Vec<f64> = path
        .windows(2)
        .map(|w| at[w[0]].distance(at[w[1]]))
        .collect();
    let longest = lengths.iter().copied().fold(0.0, f64::max);
    while path.len() > 1 && lengths[path.len() - 2] < SHORT * longest {
        path.pop();
    }
    *path.last().unwrap_or(&j)
}

/// A bone this much shorter than its limb's longest is a toe or a finger, past the limb's end.
const SHORT: f64 = 0.45;

/// The ends the tree's shape gives, in the rest pose: from the root, the branches that go down are
/// the legs and the one that goes up the spine; where the spine branches, the branch that goes
/// on up is the head and the two across it the arms; the performer's left is the file's +X (the
/// BVH convention: Y up, facing +Z) unless twins named left and right say otherwise.
fn by_shape(bvh: &Bvh, up: DVec3, left: DVec3) -> BTreeMap<End, usize> {
    let at = rest(bvh);
    let kids = children(bvh);
    let mut out = BTreeMap::new();
    let Some(root) = bvh.joints.iter().position(|j| j.parent.is_none()) else {
        return out;
    };
    let h = |j: usize| (at[j] - at[root]).dot(up);
    let lateral = |j: usize| (at[j] - at[root]).dot(left);
    let mut legs: Vec<usize> = Vec::new();
    let mut spine = None;
    for &c in &kids[root] {
        let t = tip(c, &kids, &at);
        if h(t) < 0.0 {
            legs.push(t);
        } else if spine.is_none_or(|s| h(t) > h(s)) {
            spine = Some(c);
        }
    }
    sides(&mut out, &legs, lateral, [End::LeftFoot, End::RightFoot]);
    let Some(mut hub) = spine else {
        return out;
    };
    while let [only] = kids[hub].as_slice() {
        hub = *only;
    }
    let branches: Vec<usize> = kids[hub].iter().map(|&c| tip(c, &kids, &at)).collect();
    let head = branches
        .iter()
        .copied()
        .filter(|&t| (at[t] - at[hub]).dot(up) > (at[t] - at[hub]).dot(left).abs())
        .max_by(|&a, &b| h(a).total_cmp(&h(b)));
    if let Some(t) = head {
        out.insert(End::Head, t);
    }
    let arms: Vec<usize> = branches.into_iter().filter(|&t| Some(t) != head).collect();
    sides(&mut out, &arms, lateral, [End::LeftHand, End::RightHand]);
    out
}

/// The two ends furthest out on either side, the one on the performer's left first.
fn sides(
    out: &mut BTreeMap<End, usize>,
    ends: &[usize],
    lateral: impl Fn(usize) -> f64,
    [l, r]: [End; 2],
) {
    let left = ends
        .iter()
        .copied()
        .filter(|&t| lateral(t) > 0.0)
        .max_by(|&a, &b| lateral(a).total_cmp(&lateral(b)));
    let right = ends
        .iter()
        .copied()
        .filter(|&t| lateral(t) < 0.0)
        .min_by(|&a, &b| lateral(a).total_cmp(&lateral(b)));
    if let Some(t) = left {
        out.insert(l, t);
    }
    if let Some(t) = right {
        out.insert(r, t);
    }
}

/// The performer's figure: each role's chain of BVH joints (from the body outward, the spine from
/// the hips up), where each limb leaves the body, and each end's joint and how it was found.
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    pub roles: Roles,
    pub exits: Exits,
    pub ends: BTreeMap<End, usize>,
    /// Ends the names did not give, found by the tree's shape instead.
    pub by_shape: Vec<End>,
}

impl Figure {
    /// The figure of `bvh`, its ends named by `mapping` where it names them; `up` and `left` are
    /// the performer's axes (`view::axes`).
    pub fn of(bvh: &Bvh, mapping: &Mapping, up: DVec3, left: DVec3) -> Result<Figure, BvhError> {
        let mut ends = BTreeMap::new();
        for (end, name) in mapping {
            let j = bvh
                .joints
                .iter()
                .position(|j| &j.name == name)
                .ok_or_else(|| {
                    BvhError::Parts(format!(
                        "the file has no joint called {name:?} for the {}",
                        end.name().replace('_', " ")
                    ))
                })?;
            ends.insert(*end, j);
        }
        for (end, j) in by_name(bvh) {
            ends.entry(end).or_insert(j);
        }
        let mut found_by_shape = Vec::new();
        if ends.len() < End::ALL.len() {
            for (end, j) in by_shape(bvh, up, left) {
                if !ends.contains_key(&end) && !ends.values().any(|&k| k == j) {
                    ends.insert(end, j);
                    found_by_shape.push(end);
                }
            }
        }
        let limbs = ends.keys().filter(|e| **e != End::Head).count();
        if limbs == 0 {
            return Err(BvhError::Parts(
                "no arm or leg could be told in the file's skeleton: name its hands and feet \
                 (the mapping)"
                    .into(),
            ));
        }
        let at = rest(bvh);
        let path = |to: usize| {
            let mut p = vec![to];
            while let Some(q) = bvh.joints[*p.last().unwrap_or(&to)].parent {
                p.push(q);
            }
            p.reverse();
            p
        };
        let common = |ends: &[usize]| -> Option<usize> {
            let paths: Vec<Vec<usize>> = ends.iter().map(|&e| path(e)).collect();
            let first = paths.first()?;
            let mut last = None;
            for (k, &j) in first.iter().enumerate() {
                if paths.iter().all(|p| p.get(k) == Some(&j)) {
                    last = Some(j);
                } else {
                    break;
                }
            }
            last
        };
        let get = |e: End| ends.get(&e).copied();
        let feet: Vec<usize> = [End::LeftFoot, End::RightFoot]
            .into_iter()
            .filter_map(get)
            .collect();
        let upper: Vec<usize> = [End::Head, End::LeftHand, End::RightHand]
            .into_iter()
            .filter_map(get)
            .collect();
        let root = path(*ends.values().next().unwrap_or(&0))[0];
        // The hips: where the legs part (the root with one leg or none).
        let hips = if feet.len() == 2 {
            common(&feet).unwrap_or(root)
        } else {
            root
        };
        // The chest: where the arms and the head part.
        let chest = if upper.len() >= 2 {
            common(&upper).unwrap_or(hips)
        } else {
            upper
                .first()
                .and_then(|&e| path(e).into_iter().rev().nth(3))
                .unwrap_or(hips)
        };
        // A chain from `from` down to `to` (from must be above it), joints sitting on the one
        // before them left out.
        let size = at.iter().map(|p| p.distance(at[root])).fold(0.0, f64::max);
        let chain = |from: usize, to: usize| -> Option<Vec<usize>> {
            let p = path(to);
            let k = p.iter().position(|&j| j == from)?;
            let mut c = vec![p[k]];
            for &j in &p[k + 1..] {
                if at[j].distance(at[*c.last().unwrap_or(&j)]) > 1e-6 * size.max(1e-9) {
                    c.push(j);
                } else if j == to {
                    c.pop();
                    c.push(j);
                }
            }
            (c.len() >= 2).then_some(c)
        };
        let mut roles = Roles::new();
        let mut exits = Exits::new();
        if let Some(spine) = chain(hips, chest) {
            roles.insert(Role::Spine, spine);
        }
        if let Some(head) = get(End::Head) {
            // The head's own bone runs on to the top of the head (its end site) where there is one.
            let kids = children(bvh);
            let mut top = head;
            while let [only] = kids[top].as_slice() {
                top = *only;
            }
            if let Some(c) = chain(chest, top).or_else(|| chain(chest, head)) {
                roles.insert(Role::Head, c);
            }
        }
        for (end, from) in [
            (End::LeftHand, chest),
            (End::RightHand, chest),
            (End::LeftFoot, hips),
            (End::RightFoot, hips),
        ] {
            let Some(c) = get(end).and_then(|e| chain(from, e)) else {
                continue;
            };
            // The limb starts two bones up from its end (the shoulder, the hip joint); bones
            // before it (a collar, a hip bone) are inside the body.
            if c.len() >= 4 {
                exits.insert(end.role(), c.len() - 3);
            }
            roles.insert(end.role(), c);
        }
        // Ends whose chains cannot be read (a hand that is not below the chest) are no limbs.
        if !roles
            .keys()
            .any(|r| End::ALL.iter().any(|e| *e != End::Head && e.role() == *r))
        {
            return Err(BvhError::Parts(
                "no arm or leg could be told in the file's skeleton: name its hands and feet \
                 (the mapping)"
                    .into(),
            ));
        }
        Ok(Figure {
            roles,
            exits,
            ends,
            by_shape: found_by_shape,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_in_each_convention_give_their_part_and_side() {
        for (name, side, w) in [
            ("mixamorig:LeftForeArm", Some(true), "forearm"),
            ("mixamorig:RightHand", Some(false), "hand"),
            ("LHipJoint", Some(true), "hipjoint"),
            ("RightUpLeg", Some(false), "upleg"),
            ("Bip01 L Hand", Some(true), "hand"),
            ("Bip01 R Foot", Some(false), "foot"),
            ("lhumerus", Some(true), "humerus"),
            ("rfoot", Some(false), "foot"),
            ("hand_l", Some(true), "hand"),
            ("Foot.R", Some(false), "foot"),
            ("Head", None, "head"),
            ("Hips", None, "hips"),
            ("LeftHandThumb1", Some(true), "handthumb1"),
        ] {
            assert_eq!(word(name), (side, w.to_string()), "{name}");
        }
    }
}
