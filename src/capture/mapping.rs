//! §4.2 Which tracked joint is which joint of the target rig, when the two skeletons have the
//! same shape of tree but number their joints differently (a rig drawn by hand, an automatic
//! rig, a motion from the library). The trees are matched as rooted trees (canonical forms of
//! their subtrees), every joint of the target tried as the root; where several children have the
//! same kind of subtree (a left and a right arm), the one whose bone points the same way relative
//! to its parent's bone is taken, and of all matchings the one whose bones turn least against
//! each other wins.

use glam::Vec2;
use std::collections::HashMap;

/// A skeleton: joint positions and bones (pairs of joints).
pub struct Skeleton<'a> {
    pub joints: &'a [[f32; 2]],
    pub bones: &'a [[usize; 2]],
}

impl Skeleton<'_> {
    fn neighbours(&self) -> Vec<Vec<usize>> {
        let mut out = vec![Vec::new(); self.joints.len()];
        for &[a, b] in self.bones {
            if a < out.len() && b < out.len() {
                out[a].push(b);
                out[b].push(a);
            }
        }
        out
    }

    fn at(&self, j: usize) -> Vec2 {
        Vec2::new(self.joints[j][0], self.joints[j][1])
    }
}

/// The tree hung from `root`: each joint's parent and children.
struct Rooted {
    parent: Vec<Option<usize>>,
    children: Vec<Vec<usize>>,
    /// A canonical name of each joint's subtree (equal names, equal shapes).
    code: Vec<u32>,
}

fn hang(nbrs: &[Vec<usize>], root: usize, names: &mut HashMap<Vec<u32>, u32>) -> Option<Rooted> {
    let n = nbrs.len();
    let mut parent = vec![None; n];
    let mut children = vec![Vec::new(); n];
    let mut order = vec![root];
    let mut seen = vec![false; n];
    seen[root] = true;
    let mut k = 0;
    while k < order.len() {
        let j = order[k];
        k += 1;
        for &c in &nbrs[j] {
            if !seen[c] {
                seen[c] = true;
                parent[c] = Some(j);
                children[j].push(c);
                order.push(c);
            }
        }
    }
    if order.len() != n {
        return None;
    }
    let mut code = vec![0u32; n];
    for &j in order.iter().rev() {
        let mut kids: Vec<u32> = children[j].iter().map(|&c| code[c]).collect();
        kids.sort_unstable();
        let next = names.len() as u32;
        code[j] = *names.entry(kids).or_insert(next);
    }
    Some(Rooted {
        parent,
        children,
        code,
    })
}

/// The angle of the bone into `j` against its parent's bone (or against the x axis at the root's
/// children), in radians.
fn turn(s: &Skeleton, tree: &Rooted, j: usize) -> f32 {
    let Some(p) = tree.parent[j] else {
        return 0.0;
    };
    let bone = s.at(j) - s.at(p);
    let before = tree.parent[p].map_or(Vec2::X, |g| s.at(p) - s.at(g));
    before.angle_to(bone)
}

fn difference(a: f32, b: f32) -> f32 {
    Vec2::from_angle(a).angle_to(Vec2::from_angle(b)).abs()
}

/// Matches the subtree of source joint `s` to that of target joint `t` (same code), filling `map`
/// and returning the summed angle difference.
fn pair(
    src: (&Skeleton, &Rooted),
    dst: (&Skeleton, &Rooted),
    s: usize,
    t: usize,
    map: &mut [usize],
) -> f32 {
    map[s] = t;
    let mut cost = difference(turn(src.0, src.1, s), turn(dst.0, dst.1, t));
    let mut free: Vec<usize> = dst.1.children[t].clone();
    // Children with a unique kind of subtree pair up by kind; among children of the same kind,
    // greedily by the closest turn (groups are small: two arms, two legs).
    let mut kids: Vec<usize> = src.1.children[s].clone();
    kids.sort_by_key(|&c| src.1.code[c]);
    for c in kids {
        let Some((k, _)) = free
            .iter()
            .enumerate()
            .filter(|(_, &d)| dst.1.code[d] == src.1.code[c])
            .map(|(k, &d)| (k, difference(turn(src.0, src.1, c), turn(dst.0, dst.1, d))))
            .min_by(|a, b| a.1.total_cmp(&b.1))
        else {
            return f32::INFINITY;
        };
        let d = free.swap_remove(k);
        cost += pair(src, dst, c, d, map);
    }
    cost
}

/// Most joints matched: the matching recurses down the tree, and a deeper one is no
/// character's skeleton.
pub const MAX_MATCHED_JOINTS: usize = 1000;

/// For every source joint, the target joint it is; `None` when the two trees differ in shape
/// (or either is not one connected tree, or has more than `MAX_MATCHED_JOINTS` joints).
pub fn map_joints(source: &Skeleton, target: &Skeleton) -> Option<Vec<usize>> {
    let n = source.joints.len();
    if n == 0
        || n > MAX_MATCHED_JOINTS
        || target.joints.len() != n
        || source.bones.len() != target.bones.len()
    {
        return None;
    }
    if source.bones.len() + 1 != n {
        return None;
    }
    let mut names = HashMap::new();
    let (sn, tn) = (source.neighbours(), target.neighbours());
    let src = hang(&sn, 0, &mut names)?;
    let mut best: Option<(f32, Vec<usize>)> = None;
    for root in 0..n {
        let dst = hang(&tn, root, &mut names)?;
        if dst.code[root] != src.code[0] {
            continue;
        }
        let mut map = vec![usize::MAX; n];
        let cost = pair((source, &src), (target, &dst), 0, root, &mut map);
        if cost.is_finite() && best.as_ref().is_none_or(|b| cost < b.0) {
            best = Some((cost, map));
        }
    }
    best.map(|b| b.1)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A stick figure: pelvis 0, neck 1, head 2, arms 3–4 (left) and 5–6 (right), legs 7–8
    /// (left) and 9–10 (right).
    fn figure() -> (Vec<[f32; 2]>, Vec<[usize; 2]>) {
        let joints = vec![
            [50.0, 60.0],
            [50.0, 30.0],
            [50.0, 15.0],
            [35.0, 40.0],
            [25.0, 55.0],
            [65.0, 40.0],
            [75.0, 55.0],
            [42.0, 85.0],
            [40.0, 110.0],
            [58.0, 85.0],
            [60.0, 110.0],
        ];
        let bones = vec![
            [0, 1],
            [1, 2],
            [1, 3],
            [3, 4],
            [1, 5],
            [5, 6],
            [0, 7],
            [7, 8],
            [0, 9],
            [9, 10],
        ];
        (joints, bones)
    }

    #[test]
    fn a_renumbered_figure_maps_back_with_left_and_right_kept() {
        let (joints, bones) = figure();
        // Number the target's joints in another order.
        let perm = [6, 3, 0, 10, 1, 8, 2, 4, 9, 5, 7];
        let mut tj = vec![[0.0; 2]; joints.len()];
        for (i, &p) in perm.iter().enumerate() {
            tj[p] = joints[i];
        }
        let tb: Vec<[usize; 2]> = bones.iter().map(|&[a, b]| [perm[b], perm[a]]).collect();
        let map = map_joints(
            &Skeleton {
                joints: &joints,
                bones: &bones,
            },
            &Skeleton {
                joints: &tj,
                bones: &tb,
            },
        )
        .unwrap();
        assert_eq!(map, perm.to_vec());
    }

    #[test]
    fn other_shapes_of_tree_are_not_matched() {
        let (joints, bones) = figure();
        let mut other = bones.clone();
        // The right hand hangs from the left hand instead: same counts, another tree.
        other[5] = [4, 6];
        assert!(map_joints(
            &Skeleton {
                joints: &joints,
                bones: &bones,
            },
            &Skeleton {
                joints: &joints,
                bones: &other,
            },
        )
        .is_none());
        assert!(map_joints(
            &Skeleton {
                joints: &joints,
                bones: &bones,
            },
            &Skeleton {
                joints: &joints[..10],
                bones: &bones[..9],
            },
        )
        .is_none());
    }
}
