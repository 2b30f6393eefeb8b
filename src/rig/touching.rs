//! §3.2 Decomposition, where one picture holds two parts that only touch: an arm drawn against
//! the body, legs side by side. The mesh joins them, so the edges between the arm's inner side
//! and the body stretch as the arm swings out. Those edges belong to no joint: the regions at
//! their ends are of two bones that share no joint, and they lie far from the joints that link
//! those bones through the skeleton. Stage 2 leaves them out of its edge term, so it does not
//! bend the arm and the body out of shape to pull them back to length (the triangles they span
//! still stretch, as in Stage 1). Near a linking joint the two parts stay one (an armpit).

use super::skeleton::Rig;
use super::thickness::thickness;
use crate::mesh_index::Rows;
use glam::DVec2;
use std::collections::VecDeque;

/// How far from the linking joints (in the thinner limb's half-widths) an edge between two such
/// regions must be for the parts to count as only touching there.
const NEAR: f64 = 2.5;

/// Marks each of `edges` that joins two parts that only touch. `region` is each vertex's bone.
pub fn touching_edges(
    rest: &[DVec2],
    adjacency: &Rows,
    silhouette: &[bool],
    region: &[u32],
    rig: &Rig,
    edges: &[(usize, usize)],
) -> Vec<bool> {
    let bones = rig.bones.len();
    let thick = thickness(rest, adjacency, silhouette);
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
/// joined, through the bones between them.
fn linking_joints(rig: &Rig, a: usize, b: usize) -> Vec<usize> {
    let n = rig.joints.len();
    let mut next: Vec<Vec<usize>> = vec![Vec::new(); n];
    for &[i, j] in &rig.bones {
        if i < n && j < n {
            next[i].push(j);
            next[j].push(i);
        }
    }
    let mut from = vec![usize::MAX; n];
    let mut queue = VecDeque::new();
    for &j in &rig.bones[a] {
        if j < n {
            from[j] = j;
            queue.push_back(j);
        }
    }
    while let Some(j) = queue.pop_front() {
        if rig.bones[b].contains(&j) {
            let mut path = vec![j];
            let mut k = j;
            while from[k] != k {
                k = from[k];
                path.push(k);
            }
            return path;
        }
        for &m in &next[j] {
            if from[m] == usize::MAX {
                from[m] = j;
                queue.push_back(m);
            }
        }
    }
    Vec::new()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 60 × 200 px block in a 5 px grid, its left half a body's (bone 0, down the middle of
    /// it) and its right half an arm's (bone 2) hanging from a shoulder at the top right, which a
    /// clavicle (bone 1) joins to the body's top: the arm against the body along its length.
    /// Rest positions, adjacency, silhouette, each vertex's bone and the edges of a test mesh.
    type Block = (Vec<DVec2>, Rows, Vec<bool>, Vec<u32>, Vec<(usize, usize)>);

    fn block() -> Block {
        let (nx, ny) = (13usize, 41usize);
        let id = |x: usize, y: usize| (y * nx + x) as u32;
        let rest: Vec<DVec2> = (0..nx * ny)
            .map(|i| DVec2::new((i % nx) as f64 * 5.0, (i / nx) as f64 * 5.0))
            .collect();
        let mut triangles = Vec::new();
        for y in 0..ny - 1 {
            for x in 0..nx - 1 {
                triangles.push([id(x, y), id(x + 1, y), id(x + 1, y + 1)]);
                triangles.push([id(x, y), id(x + 1, y + 1), id(x, y + 1)]);
            }
        }
        let adjacency = Rows::adjacency(rest.len(), &triangles);
        let silhouette = (0..nx * ny)
            .map(|i| i % nx == 0 || i % nx == nx - 1 || i / nx == 0 || i / nx == ny - 1)
            .collect();
        let region = rest
            .iter()
            .map(|p| if p.x < 30.0 { 0 } else { 2 })
            .collect();
        let edges = adjacency.edges().collect();
        (rest, adjacency, silhouette, region, edges)
    }

    fn rig(bones: Vec<[usize; 2]>) -> Rig {
        Rig {
            joints: vec![[15.0, 0.0], [15.0, 200.0], [45.0, 0.0], [45.0, 200.0]],
            bones,
        }
    }

    #[test]
    fn an_arm_against_the_body_only_touches_it_away_from_the_shoulder() {
        let (rest, adjacency, silhouette, region, edges) = block();
        let rig = rig(vec![[0, 1], [0, 2], [2, 3]]);
        let touching = touching_edges(&rest, &adjacency, &silhouette, &region, &rig, &edges);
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
        let (rest, adjacency, silhouette, region, edges) = block();
        // The "arm" now hangs from the body's own top joint.
        let rig = rig(vec![[0, 1], [0, 2], [0, 3]]);
        let region: Vec<u32> = region.iter().map(|&b| if b == 2 { 2 } else { 0 }).collect();
        let touching = touching_edges(&rest, &adjacency, &silhouette, &region, &rig, &edges);
        assert!(touching.iter().all(|&t| !t));
    }
}
