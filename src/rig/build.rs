//! §3.2 "The user locates the joints either on the curve skeleton or the mesh vertices": the edits
//! that build a rig by hand. Each returns a new rig (the document keeps the old one for undo) and
//! refuses what would break it — a bone from a joint to itself, a bone twice, a cycle.

use super::{Rig, RigError};
use crate::template::Model;

fn dist2(a: [f32; 2], b: [f32; 2]) -> f32 {
    (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)
}

/// Where a click at `p` puts a joint: on a suggested joint (a curve-skeleton endpoint or branch
/// point) within `radius`, else on a mesh vertex within half of it, else at `p`.
pub fn snap(model: &Model, p: [f32; 2], radius: f32) -> [f32; 2] {
    let suggestions = model
        .skeleton
        .endpoints
        .iter()
        .chain(&model.skeleton.branches);
    nearest_within(suggestions, p, radius)
        .or_else(|| nearest_within(model.vertices.iter(), p, radius * 0.5))
        .unwrap_or(p)
}

fn nearest_within<'a>(
    points: impl Iterator<Item = &'a [f32; 2]>,
    p: [f32; 2],
    radius: f32,
) -> Option<[f32; 2]> {
    points
        .copied()
        .filter(|q| dist2(*q, p) <= radius * radius)
        .min_by(|a, b| dist2(*a, p).total_cmp(&dist2(*b, p)))
}

/// The joint nearest `p` within `radius`.
pub fn joint_at(joints: &[[f32; 2]], p: [f32; 2], radius: f32) -> Option<usize> {
    (0..joints.len())
        .filter(|&j| dist2(joints[j], p) <= radius * radius)
        .min_by(|&a, &b| dist2(joints[a], p).total_cmp(&dist2(joints[b], p)))
}

/// The point of segment `a`–`b` nearest `p`.
pub fn nearest_on_segment(p: [f32; 2], a: [f32; 2], b: [f32; 2]) -> [f32; 2] {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let l2 = dx * dx + dy * dy;
    let t = if l2 > 0.0 {
        (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    [a[0] + t * dx, a[1] + t * dy]
}

/// The bone nearest `p` within `radius` (distance to the segment).
pub fn bone_at(rig: &Rig, p: [f32; 2], radius: f32) -> Option<usize> {
    let d = |&[a, b]: &[usize; 2]| dist2(nearest_on_segment(p, rig.joints[a], rig.joints[b]), p);
    (0..rig.bones.len())
        .filter(|&b| d(&rig.bones[b]) <= radius * radius)
        .min_by(|&a, &b| d(&rig.bones[a]).total_cmp(&d(&rig.bones[b])))
}

pub fn add_joint(rig: &Rig, p: [f32; 2]) -> (Rig, usize) {
    let mut r = rig.clone();
    r.joints.push(p);
    let j = r.joints.len() - 1;
    (r, j)
}

pub fn move_joint(rig: &Rig, j: usize, p: [f32; 2]) -> Rig {
    let mut r = rig.clone();
    if let Some(q) = r.joints.get_mut(j) {
        *q = p;
    }
    r
}

/// Removes joint `j` and its bones; later joints move down one index.
pub fn delete_joint(rig: &Rig, j: usize) -> Rig {
    let mut r = rig.clone();
    if j >= r.joints.len() {
        return r;
    }
    r.joints.remove(j);
    r.bones.retain(|b| !b.contains(&j));
    // Its chains changed: their roles are told from the shape again.
    r.roles = None;
    for b in &mut r.bones {
        for k in b.iter_mut() {
            if *k > j {
                *k -= 1;
            }
        }
    }
    r
}

/// A bone from joint `a` to `b`, if it keeps the rig a forest.
pub fn add_bone(rig: &Rig, a: usize, b: usize) -> Result<Rig, RigError> {
    let mut r = rig.clone();
    r.bones.push([a, b]);
    r.roles = None;
    r.validate()?;
    Ok(r)
}

pub fn delete_bone(rig: &Rig, b: usize) -> Rig {
    let mut r = rig.clone();
    if b < r.bones.len() {
        r.bones.remove(b);
        r.roles = None;
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn joints_and_bones_come_and_go_without_breaking_indices() {
        let r = Rig {
            joints: vec![],
            bones: vec![],
            roles: None,
        };
        let (r, a) = add_joint(&r, [0.0, 0.0]);
        let (r, b) = add_joint(&r, [10.0, 0.0]);
        let (r, c) = add_joint(&r, [20.0, 0.0]);
        let r = add_bone(&r, a, b).unwrap();
        let r = add_bone(&r, b, c).unwrap();
        assert!(matches!(add_bone(&r, c, a), Err(RigError::Cycle(_))));
        assert!(matches!(add_bone(&r, a, a), Err(RigError::SelfBone(_))));
        assert!(matches!(
            add_bone(&r, b, a),
            Err(RigError::DuplicateBone(..))
        ));
        assert_eq!(joint_at(&r.joints, [9.0, 1.0], 3.0), Some(1));
        assert_eq!(joint_at(&r.joints, [5.0, 5.0], 3.0), None);
        assert_eq!(bone_at(&r, [15.0, 1.0], 3.0), Some(1));
        let d = delete_joint(&r, a);
        assert_eq!(d.joints, vec![[10.0, 0.0], [20.0, 0.0]]);
        assert_eq!(d.bones, vec![[0, 1]]);
        let d = delete_bone(&r, 0);
        assert_eq!(d.bones, vec![[1, 2]]);
        let m = move_joint(&r, 2, [30.0, 5.0]);
        assert_eq!(m.joints[2], [30.0, 5.0]);
    }

    #[test]
    fn clicks_snap_to_suggestions_then_vertices() {
        let model =
            crate::template::build_model(&crate::sample::character(256), &Default::default())
                .unwrap();
        let e = model.skeleton.endpoints[0];
        assert_eq!(snap(&model, [e[0] + 3.0, e[1]], 8.0), e);
        let v = model.vertices[model.vertices.len() / 2];
        let s = snap(&model, [v[0] + 0.5, v[1]], 4.0);
        assert!(model.vertices.contains(&s) || model.skeleton.endpoints.contains(&s));
        assert_eq!(snap(&model, [-50.0, -50.0], 4.0), [-50.0, -50.0]);
    }
}
