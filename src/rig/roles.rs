//! §4.2 What each part of a skeleton is, so a motion goes onto a rig of another shape: the bones
//! fall into chains (runs of bones whose inner joints join exactly two), and chains get roles —
//! head, spine, left and right arm and leg, the four legs and the tail of an animal — from their
//! place in the rest pose (picture y down; "left" is the character's own left, on the viewer's
//! right, as for a figure facing the viewer). A rig may name them itself (`"roles"` in rig.json),
//! and then those are used.

use super::RigError;
use glam::Vec2;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The part a chain of bones plays.
#[cfg_attr(test, derive(ts_rs::TS), ts(export))]
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Role {
    Head,
    Spine,
    ArmLeft,
    ArmRight,
    LegLeft,
    LegRight,
    LegFrontLeft,
    LegFrontRight,
    LegBackLeft,
    LegBackRight,
    Tail,
}

impl Role {
    pub const ALL: [Role; 11] = [
        Role::Head,
        Role::Spine,
        Role::ArmLeft,
        Role::ArmRight,
        Role::LegLeft,
        Role::LegRight,
        Role::LegFrontLeft,
        Role::LegFrontRight,
        Role::LegBackLeft,
        Role::LegBackRight,
        Role::Tail,
    ];

    /// The name in rig.json and in messages.
    pub fn name(self) -> &'static str {
        match self {
            Role::Head => "head",
            Role::Spine => "spine",
            Role::ArmLeft => "arm_left",
            Role::ArmRight => "arm_right",
            Role::LegLeft => "leg_left",
            Role::LegRight => "leg_right",
            Role::LegFrontLeft => "leg_front_left",
            Role::LegFrontRight => "leg_front_right",
            Role::LegBackLeft => "leg_back_left",
            Role::LegBackRight => "leg_back_right",
            Role::Tail => "tail",
        }
    }
}

impl Role {
    /// The role of a name in rig.json, if it is one.
    pub fn from_name(name: &str) -> Option<Role> {
        Role::ALL.into_iter().find(|r| r.name() == name)
    }

    /// The part that moves like this one on a body of the other kind, for a motion that has no
    /// chain of this role: an animal's front legs swing as a figure's arms do, its back legs as
    /// a figure's legs, and the other way round.
    pub fn stand_in(self) -> Option<Role> {
        Some(match self {
            Role::ArmLeft => Role::LegFrontLeft,
            Role::ArmRight => Role::LegFrontRight,
            Role::LegLeft => Role::LegBackLeft,
            Role::LegRight => Role::LegBackRight,
            Role::LegFrontLeft => Role::ArmLeft,
            Role::LegFrontRight => Role::ArmRight,
            Role::LegBackLeft => Role::LegLeft,
            Role::LegBackRight => Role::LegRight,
            Role::Head | Role::Spine | Role::Tail => return None,
        })
    }
}

/// Each role's chain: its joints in order from the body outward (the spine from the hips up).
pub type Roles = BTreeMap<Role, Vec<usize>>;

/// A chain of bones as the page shows it: its joints, its role if it has one, and where along
/// it (halfway, in the pose given) its name is written.
#[cfg_attr(test, derive(ts_rs::TS), ts(export))]
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Part {
    pub joints: Vec<usize>,
    pub role: Option<Role>,
    pub at: [f32; 2],
}

/// Every chain of a rig with its role, halfway along each in the pose `joints`.
pub fn parts(roles: &Roles, joints: &[[f32; 2]], bones: &[[usize; 2]]) -> Vec<Part> {
    chains(joints.len(), bones)
        .into_iter()
        .map(|c| {
            let p: Vec<Vec2> = c.iter().map(|&j| at(joints, j)).collect();
            let length: f32 = p.windows(2).map(|w| w[0].distance(w[1])).sum();
            let mut left = length / 2.0;
            let mut mid = p[0];
            for w in p.windows(2) {
                let d = w[0].distance(w[1]);
                if d >= left {
                    mid = w[0].lerp(w[1], if d > 0.0 { left / d } else { 0.0 });
                    break;
                }
                left -= d;
            }
            Part {
                role: role_of(roles, &c),
                joints: c,
                at: mid.into(),
            }
        })
        .collect()
}

/// The chains of a forest of bones: maximal runs whose inner joints join exactly two bones, each
/// from a joint that does not (a hub or an end) along its bones.
pub fn chains(n: usize, bones: &[[usize; 2]]) -> Vec<Vec<usize>> {
    let mut nbrs = vec![Vec::new(); n];
    for &[a, b] in bones {
        if a < n && b < n {
            nbrs[a].push(b);
            nbrs[b].push(a);
        }
    }
    let mut used = std::collections::HashSet::new();
    let mut out = Vec::new();
    for start in 0..n {
        if nbrs[start].len() == 2 {
            continue;
        }
        for &first in &nbrs[start] {
            if used.contains(&(start.min(first), start.max(first))) {
                continue;
            }
            let mut chain = vec![start, first];
            used.insert((start.min(first), start.max(first)));
            while nbrs[*chain.last().unwrap_or(&start)].len() == 2 {
                let (prev, at) = (chain[chain.len() - 2], chain[chain.len() - 1]);
                let Some(&next) = nbrs[at].iter().find(|&&j| j != prev) else {
                    break;
                };
                if !used.insert((at.min(next), at.max(next))) {
                    break;
                }
                chain.push(next);
            }
            out.push(chain);
        }
    }
    out
}

/// Checks a rig's own roles: joints that exist, each chain a run of the rig's bones.
pub fn validate(roles: &Roles, joints: usize, bones: &[[usize; 2]]) -> Result<(), RigError> {
    let bone = |a: usize, b: usize| {
        bones
            .iter()
            .any(|&[x, y]| (x, y) == (a, b) || (x, y) == (b, a))
    };
    for (role, chain) in roles {
        if chain.len() < 2 {
            return Err(RigError::BadRole(format!(
                "the role {} needs at least two joints (one bone)",
                role.name()
            )));
        }
        if let Some(&j) = chain.iter().find(|&&j| j >= joints) {
            return Err(RigError::BadRole(format!(
                "the role {} names joint {j}, but the rig has {joints} joints",
                role.name()
            )));
        }
        if let Some(w) = chain.windows(2).find(|w| !bone(w[0], w[1])) {
            return Err(RigError::BadRole(format!(
                "the role {} runs from joint {} to joint {}, which no bone joins",
                role.name(),
                w[0],
                w[1]
            )));
        }
    }
    Ok(())
}

fn at(joints: &[[f32; 2]], j: usize) -> Vec2 {
    Vec2::from(joints[j])
}

/// Roles from the rest pose's shape. A chain that ends in a tip hangs from the body: the one
/// reaching highest and upward is the head; those reaching down are legs (two for a figure
/// standing, four for an animal seen from the side, front ones on the head's side); a figure's
/// other tips are its arms, an animal's tip opposite its head its tail; the chain between the
/// legs' hub and the head's or arms' hub is the spine. Chains that fit none have no role.
pub fn assign(joints: &[[f32; 2]], bones: &[[usize; 2]]) -> Roles {
    let n = joints.len();
    let mut degree = vec![0usize; n];
    for &[a, b] in bones {
        if a < n && b < n {
            degree[a] += 1;
            degree[b] += 1;
        }
    }
    let mut roles = Roles::new();
    let all = chains(n, bones);
    // Chains from a hub out to a tip.
    let mut limbs: Vec<Vec<usize>> = all
        .iter()
        .filter_map(|c| {
            let (first, last) = (c[0], c[c.len() - 1]);
            match (degree[first] == 1, degree[last] == 1) {
                (false, true) => Some(c.clone()),
                (true, false) => Some(c.iter().rev().copied().collect()),
                _ => None,
            }
        })
        .collect();
    if limbs.len() < 2 {
        return roles;
    }
    let reach = |c: &Vec<usize>| at(joints, c[c.len() - 1]) - at(joints, c[0]);
    let centre = joints.iter().map(|&p| Vec2::from(p)).sum::<Vec2>() / n.max(1) as f32;
    // The head: reaching up more than sideways, the highest tip.
    let head = limbs
        .iter()
        .enumerate()
        .filter(|(_, c)| {
            let d = reach(c);
            d.y < 0.0 && d.y.abs() > d.x.abs()
        })
        .min_by(|a, b| {
            at(joints, a.1[a.1.len() - 1])
                .y
                .total_cmp(&at(joints, b.1[b.1.len() - 1]).y)
        })
        .map(|(k, _)| k);
    let head = head.map(|k| limbs.remove(k));
    // Legs: reaching down more than sideways.
    let (mut legs, rest): (Vec<Vec<usize>>, Vec<Vec<usize>>) = limbs.into_iter().partition(|c| {
        let d = reach(c);
        d.y > 0.0 && d.y > d.x.abs()
    });
    let tip_x = |c: &Vec<usize>| at(joints, c[c.len() - 1]).x;
    legs.sort_by(|a, b| tip_x(a).total_cmp(&tip_x(b)));
    let head_x = head.as_ref().map(|c| at(joints, c[0]).x);
    let mut others = rest;
    if legs.len() >= 4 {
        // An animal: keep the four legs furthest apart in pairs, front on the head's side.
        let front_is_right = head_x.is_some_and(|x| x > centre.x);
        let (a, b) = (legs.remove(0), legs.remove(0));
        let d = legs.pop();
        let c = legs.pop();
        if let (Some(c), Some(d)) = (c, d) {
            let (back, front) = if front_is_right {
                ([a, b], [c, d])
            } else {
                ([d, c], [b, a])
            };
            // Nearer the head counts as the left (the far side in a view from the right).
            let [bl, br] = back;
            let [fl, fr] = front;
            roles.insert(Role::LegBackLeft, br);
            roles.insert(Role::LegBackRight, bl);
            roles.insert(Role::LegFrontLeft, fr);
            roles.insert(Role::LegFrontRight, fl);
        }
        others.append(&mut legs);
        if let Some(hx) = head_x {
            // The tail: the tip furthest from the head's side.
            let tail = others
                .iter()
                .enumerate()
                .max_by(|a, b| (tip_x(a.1) - hx).abs().total_cmp(&(tip_x(b.1) - hx).abs()))
                .filter(|(_, c)| (tip_x(c) - hx).abs() > (centre.x - hx).abs())
                .map(|(k, _)| k);
            if let Some(k) = tail {
                roles.insert(Role::Tail, others.remove(k));
            }
        }
    } else if legs.len() >= 2 {
        let right = legs.remove(0);
        let left = legs.pop().unwrap_or_default();
        roles.insert(Role::LegRight, right);
        roles.insert(Role::LegLeft, left);
        others.append(&mut legs);
        // Arms: the tips furthest out on either side.
        others.sort_by(|a, b| tip_x(a).total_cmp(&tip_x(b)));
        if others.len() >= 2 {
            let (r, l) = (&others[0], &others[others.len() - 1]);
            if tip_x(r) < centre.x && tip_x(l) > centre.x {
                roles.insert(Role::ArmRight, r.clone());
                roles.insert(Role::ArmLeft, l.clone());
            }
        }
    }
    if let Some(h) = head {
        roles.insert(Role::Head, h);
    }
    // The spine: a chain between two hubs, from the legs' hub to the head's (or the arms').
    let hips = [Role::LegLeft, Role::LegBackLeft]
        .iter()
        .find_map(|r| roles.get(r))
        .map(|c| c[0]);
    let top = [Role::Head, Role::ArmLeft, Role::LegFrontLeft]
        .iter()
        .find_map(|r| roles.get(r))
        .map(|c| c[0]);
    if let (Some(hips), Some(top)) = (hips, top) {
        if hips != top {
            if let Some(c) = all.iter().find(|c| {
                let (a, b) = (c[0], c[c.len() - 1]);
                (a, b) == (hips, top) || (a, b) == (top, hips)
            }) {
                let spine = if c[0] == hips {
                    c.clone()
                } else {
                    c.iter().rev().copied().collect()
                };
                roles.insert(Role::Spine, spine);
            }
        }
    }
    roles
}

/// The chain that bone `b` lies on (see [`chains`]), or `None` for a bone the rig lacks.
pub fn chain_of_bone(n: usize, bones: &[[usize; 2]], b: usize) -> Option<Vec<usize>> {
    let &[x, y] = bones.get(b)?;
    chains(n, bones).into_iter().find(|c| {
        c.windows(2)
            .any(|w| (w[0], w[1]) == (x, y) || (w[0], w[1]) == (y, x))
    })
}

/// Whether two chains run over the same joints, either way round.
fn same_chain(a: &[usize], b: &[usize]) -> bool {
    a == b || a.iter().rev().eq(b.iter())
}

/// The role a chain plays in `roles`, if any.
pub fn role_of(roles: &Roles, chain: &[usize]) -> Option<Role> {
    roles
        .iter()
        .find(|(_, c)| same_chain(c, chain))
        .map(|(&r, _)| r)
}

/// `roles` with `chain` given `role` (or none): a role belongs to one chain and a chain plays one
/// role, so whatever held either before lets go. The chain is turned to run as roles do — from
/// the body out to a tip, the spine from its lower end up (picture y down).
pub fn with_role(
    roles: &Roles,
    joints: &[[f32; 2]],
    bones: &[[usize; 2]],
    chain: &[usize],
    role: Option<Role>,
) -> Roles {
    let mut out: Roles = roles
        .iter()
        .filter(|&(&r, c)| Some(r) != role && !same_chain(c, chain))
        .map(|(&r, c)| (r, c.clone()))
        .collect();
    let (Some(role), Some(&first), Some(&last)) = (role, chain.first(), chain.last()) else {
        return out;
    };
    let degree = |j: usize| bones.iter().filter(|b| b.contains(&j)).count();
    let y = |j: usize| joints.get(j).map_or(0.0, |p| p[1]);
    let backwards = if role == Role::Spine {
        y(first) < y(last)
    } else {
        degree(first) == 1 && degree(last) != 1
    };
    let mut c = chain.to_vec();
    if backwards {
        c.reverse();
    }
    out.insert(role, c);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_samples_chains_get_the_roles_of_a_standing_figure() {
        let rig = crate::sample::rig(512).unwrap();
        let roles = assign(&rig.joints, &rig.bones);
        assert_eq!(roles[&Role::Head], vec![1, 0]);
        assert_eq!(roles[&Role::Spine], vec![2, 1]);
        // The sample's joints 3–5 are on the viewer's left: the character's right arm.
        assert_eq!(roles[&Role::ArmRight], vec![1, 3, 4, 5]);
        assert_eq!(roles[&Role::ArmLeft], vec![1, 6, 7, 8]);
        assert_eq!(roles[&Role::LegRight], vec![2, 9, 10, 11]);
        assert_eq!(roles[&Role::LegLeft], vec![2, 12, 13, 14]);
        assert!(validate(&roles, rig.joints.len(), &rig.bones).is_ok());
    }

    #[test]
    fn an_animal_seen_from_the_side_has_four_legs_a_head_and_a_tail() {
        // Body from the hips (0) to the shoulders (1); head up and to the right; a tail back.
        let joints = [
            [100.0, 100.0],
            [200.0, 100.0],
            [230.0, 60.0],
            [95.0, 150.0],
            [92.0, 190.0],
            [110.0, 150.0],
            [112.0, 190.0],
            [190.0, 150.0],
            [188.0, 190.0],
            [210.0, 150.0],
            [212.0, 190.0],
            [60.0, 90.0],
        ];
        let bones = [
            [0, 1],
            [1, 2],
            [0, 3],
            [3, 4],
            [0, 5],
            [5, 6],
            [1, 7],
            [7, 8],
            [1, 9],
            [9, 10],
            [0, 11],
        ];
        let roles = assign(&joints, &bones);
        assert_eq!(roles[&Role::Head], vec![1, 2]);
        assert_eq!(roles[&Role::Tail], vec![0, 11]);
        assert_eq!(roles[&Role::Spine], vec![0, 1]);
        let legs: Vec<usize> = [
            Role::LegBackLeft,
            Role::LegBackRight,
            Role::LegFrontLeft,
            Role::LegFrontRight,
        ]
        .iter()
        .map(|r| roles[r][1])
        .collect();
        assert_eq!(legs, vec![5, 3, 9, 7]);
    }

    #[test]
    fn every_chain_is_a_part_named_halfway_along_it() {
        // A hub (0) with a two-bone arm to the right, a one-bone leg down and a head up.
        let joints = [
            [0.0, 0.0],
            [10.0, 0.0],
            [30.0, 0.0],
            [0.0, 40.0],
            [0.0, -20.0],
        ];
        let bones = [[0, 1], [1, 2], [0, 3], [0, 4]];
        let mut roles = Roles::new();
        roles.insert(Role::ArmLeft, vec![0, 1, 2]);
        let parts = parts(&roles, &joints, &bones);
        assert_eq!(parts.len(), 3);
        let arm = parts.iter().find(|p| p.joints == [0, 1, 2]).unwrap();
        assert_eq!((arm.role, arm.at), (Some(Role::ArmLeft), [15.0, 0.0]));
        let leg = parts.iter().find(|p| p.joints == [0, 3]).unwrap();
        assert_eq!((leg.role, leg.at), (None, [0.0, 20.0]));
        assert_eq!(chain_of_bone(5, &bones, 7), None);
    }

    #[test]
    fn naming_a_chain_moves_the_role_to_it_and_turns_it_outward() {
        let rig = crate::sample::rig(512).unwrap();
        let roles = assign(&rig.joints, &rig.bones);
        // Bone 3–4 lies on the right arm's chain.
        let b = rig
            .bones
            .iter()
            .position(|&b| b == [3, 4] || b == [4, 3])
            .unwrap();
        let chain = chain_of_bone(rig.joints.len(), &rig.bones, b).unwrap();
        assert!(same_chain(&chain, &[1, 3, 4, 5]));
        assert_eq!(role_of(&roles, &chain), Some(Role::ArmRight));
        // Called the left arm, it is; the chain that was the left arm has no role now.
        let tip_first: Vec<usize> = vec![5, 4, 3, 1];
        let named = with_role(
            &roles,
            &rig.joints,
            &rig.bones,
            &tip_first,
            Some(Role::ArmLeft),
        );
        assert_eq!(named[&Role::ArmLeft], vec![1, 3, 4, 5]);
        assert!(!named.contains_key(&Role::ArmRight));
        assert_eq!(role_of(&named, &[1, 6, 7, 8]), None);
        assert!(validate(&named, rig.joints.len(), &rig.bones).is_ok());
        // Named nothing, it lets go of its role; the spine runs from its lower end up.
        let none = with_role(&named, &rig.joints, &rig.bones, &chain, None);
        assert_eq!(role_of(&none, &chain), None);
        let spine = with_role(&none, &rig.joints, &rig.bones, &[1, 2], Some(Role::Spine));
        assert_eq!(spine[&Role::Spine], vec![2, 1]);
    }

    #[test]
    fn a_rigs_own_roles_are_checked() {
        let bones = [[0, 1], [1, 2]];
        let ok: Roles = [(Role::ArmLeft, vec![0, 1, 2])].into();
        assert!(validate(&ok, 3, &bones).is_ok());
        let missing: Roles = [(Role::ArmLeft, vec![0, 1, 7])].into();
        assert!(validate(&missing, 3, &bones)
            .unwrap_err()
            .to_string()
            .contains("joint 7"));
        let unjoined: Roles = [(Role::Head, vec![0, 2])].into();
        assert!(validate(&unjoined, 3, &bones).is_err());
    }
}
