//! §3.2 Decomposition, where one picture holds two parts that only touch: an arm drawn against
//! the body, legs side by side. The mesh joins them, so the edges between the arm's inner side
//! and the body stretch as the arm swings out. Those edges belong to no joint: the regions at
//! their ends are of two bones that share no joint, and they lie far from the joints that link
//! those bones through the skeleton. Stage 2 leaves them out of its edge term, so it does not
//! bend the arm and the body out of shape to pull them back to length (the triangles they span
//! still stretch, as in Stage 1). Near a linking joint the two parts stay one (an armpit).

use super::decompose::Decomposition;
use super::skeleton::Rig;
use super::tree::walk;
use glam::DVec2;

/// How far from the linking joints (in the thinner limb's half-widths) an edge between two such
/// regions must be for the parts to count as only touching there.
const NEAR: f64 = 2.5;

/// Marks each of `edges` that joins two parts that only touch, by the regions and thickness of
/// the decomposition.
pub fn touching_edges(
    rest: &[DVec2],
    decomposition: &Decomposition,
    rig: &Rig,
    edges: &[(usize, usize)],
) -> Vec<bool> {
    let (region, thick) = (&decomposition.region, &decomposition.thickness);
    let bones = rig.bones.len();
    // Each bone's limb half-width: the median thickness over its region.
    let mut by_bone: Vec<Vec<f64>> = vec![Vec::new(); bones];
    for (v, &b) in region.iter().enumerate() {
        if let (Some(list), Some(&t)) = (by_bone.get_mut(b as usize), thick.get(v)) {
            list.push(t);
        }
    }
    let half_width: Vec<f64> = by_bone
        .iter_mut()
        .map(|t| {
            t.sort_by(f64::total_cmp);
            t.get(t.len() / 2).copied().unwrap_or(0.0)
        })
        .collect();
    let joints: Vec<DVec2> = rig
        .joints
        .iter()
        .map(|j| DVec2::new(f64::from(j[0]), f64::from(j[1])))
        .collect();
    // The linking joints of every pair of bones that share none (or none: joined throughout).
    let links: Vec<Vec<Option<Vec<usize>>>> = (0..bones)
        .map(|a| {
            (0..bones)
                .map(|b| {
                    let shared = rig.bones[a].iter().any(|j| rig.bones[b].contains(j));
                    (!shared).then(|| linking_joints(rig, a, b))
                })
                .collect()
        })
        .collect();
    edges
        .iter()
        .map(|&(i, j)| {
            let (Some(&p), Some(&q)) = (region.get(i), region.get(j)) else {
                return false;
            };
            let (p, q) = (p as usize, q as usize);
            let Some(Some(link)) = links.get(p).and_then(|row| row.get(q)) else {
                return false;
            };
            let reach = NEAR * half_width[p].min(half_width[q]);
            reach > 0.0
                && [i, j]
                    .iter()
                    .all(|&v| link.iter().all(|&k| joints[k].distance(rest[v]) > reach))
        })
        .collect()
}

/// The joints on the way through the skeleton from bone `a` to bone `b`: where the two parts are
/// joined, through the bones between them (none where no bones join them). The rig is a forest,
/// so the way is the one from the nearer of `b`'s joints up the tree walked from `a` to `a`.
fn linking_joints(rig: &Rig, a: usize, b: usize) -> Vec<usize> {
    let tree = walk(rig.joints.len(), &rig.bones, rig.bones[a]);
    let up = |from: usize| {
        let mut path = vec![from];
        let mut k = from;
        while !rig.bones[a].contains(&k) {
            k = tree.parent.get(k).copied().flatten()?.0;
            path.push(k);
        }
        Some(path)
    };
    rig.bones[b]
        .iter()
        .filter_map(|&j| up(j))
        .min_by_key(Vec::len)
        .unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh_index::Rows;
    use crate::rig::decompose::classify;
    use crate::rig::thickness::thickness;

    /// A 60 × 200 px block in a 5 px grid, its left half a body's (bone 0, down the middle of
    /// it) and its right half an arm's (bone 2) hanging from a shoulder at the top right, which a
    /// clavicle (bone 1) joins to the body's top: the arm against the body along its length.
    /// Its rest positions, decomposition and edges.
    fn block() -> (Vec<DVec2>, Decomposition, Vec<(usize, usize)>) {
        let (nx, ny) = (13usize, 41usize);
        let (rest, triangles) = crate::mesh_index::grid(nx as u32, ny as u32, 5.0);
        let adjacency = Rows::adjacency(rest.len(), &triangles);
        let silhouette: Vec<bool> = (0..nx * ny)
            .map(|i| i % nx == 0 || i % nx == nx - 1 || i / nx == 0 || i / nx == ny - 1)
            .collect();
        let region = rest
            .iter()
            .map(|p| if p.x < 30.0 { 0 } else { 2 })
            .collect();
        let thick = thickness(&rest, &adjacency, &silhouette);
        let decomposition = classify(region, &triangles, &silhouette, thick);
        (rest, decomposition, adjacency.edges().collect())
    }

    fn rig(bones: Vec<[usize; 2]>) -> Rig {
        Rig {
            joints: vec![[15.0, 0.0], [15.0, 200.0], [45.0, 0.0], [45.0, 200.0]],
            bones,
            roles: None,
        }
    }

    #[test]
    fn an_arm_against_the_body_only_touches_it_away_from_the_shoulder() {
        let (rest, decomposition, edges) = block();
        let rig = rig(vec![[0, 1], [0, 2], [2, 3]]);
        let touching = touching_edges(&rest, &decomposition, &rig, &edges);
        let region = &decomposition.region;
        let across = |&(i, j): &(usize, usize)| region[i] != region[j];
        let mut found = 0;
        for (e, &t) in edges.iter().zip(&touching) {
            let low = rest[e.0].y.min(rest[e.1].y);
            if t {
                found += 1;
                // Only between the two parts, and never near the joints that link them (the
                // limb is about 30 px across, so 2.5 half-widths is some 75 px).
                assert!(across(e), "{e:?}");
                assert!(low > 60.0, "{e:?} at {low}");
            } else if across(e) {
                // The seam down the arm's length is all touching past the shoulder's reach.
                assert!(low < 100.0, "{e:?} at {low} was kept");
            }
        }
        assert!(found > 20, "{found}");
    }

    #[test]
    fn parts_of_bones_that_share_a_joint_never_only_touch() {
        let (rest, mut decomposition, edges) = block();
        // The "arm" now hangs from the body's own top joint.
        let rig = rig(vec![[0, 1], [0, 2], [0, 3]]);
        for b in &mut decomposition.region {
            *b = if *b == 2 { 2 } else { 0 };
        }
        let touching = touching_edges(&rest, &decomposition, &rig, &edges);
        assert!(touching.iter().all(|&t| !t));
    }

    #[test]
    fn the_joints_linking_two_bones_run_through_the_tree_between_them() {
        let rig = rig(vec![[0, 1], [0, 2], [2, 3]]);
        // From the arm (2–3) to the body (0–1): the shoulder, then the body's top.
        assert_eq!(linking_joints(&rig, 2, 0), vec![0, 2]);
        assert_eq!(linking_joints(&rig, 0, 2), vec![2, 0]);
        // Bones in trees of their own are linked nowhere.
        let apart = Rig {
            joints: rig.joints.clone(),
            bones: vec![[0, 1], [2, 3]],
            roles: None,
        };
        assert!(linking_joints(&apart, 0, 1).is_empty());
    }
}
