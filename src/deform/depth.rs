//! §3.4 Depth adjustment: after a deformation the mesh is checked for parts that overlap (triangles
//! of different regions covering the same place), every region has a depth, clicking a region
//! gives all of its vertices the chosen depth, and triangles are drawn back to front by depth.

use crate::geom::in_triangle;
use crate::mesh_index::TriangleGrid;
use crate::rig::Rig;
use glam::DVec2;
use std::collections::HashMap;

/// Overlap has to be deeper than this fraction of the triangles' size to count, so triangles that
/// merely touch along an edge do not.
const TOUCH: f64 = 1e-6;

/// The automatic depth of every bone's region: its distance, in bones, from the root of its tree,
/// so a hand is in front of the forearm, the forearm in front of the upper arm, and limbs in front
/// of the body they hang from.
pub fn automatic(rig: &Rig) -> Vec<f32> {
    let mut depth = vec![0.0f32; rig.bones.len()];
    for (b, parent) in rig.bone_tree() {
        depth[b] = parent.map_or(0.0, |p| depth[p] + 1.0);
    }
    depth
}

/// The region a triangle belongs to for drawing and picking: the one most of its vertices have
/// (its first vertex's if all three differ).
fn triangle_region(t: &[u32; 3], region: &[u32]) -> u32 {
    let [a, b, c] = t.map(|v| region[v as usize]);
    if b == c {
        b
    } else {
        a
    }
}

/// Per-vertex depth for a per-region depth.
pub fn vertex_depth(region: &[u32], depth: &[f32]) -> Vec<f32> {
    region
        .iter()
        .map(|&r| depth.get(r as usize).copied().unwrap_or(0.0))
        .collect()
}

/// The triangles in drawing order: back to front by the mean depth of their vertices, and at the
/// same depth region by region, so two parts that overlap at one depth (a hand over a thigh, each
/// its bone's distance from the root) draw one whole over the other rather than in shards of
/// each, as the mesh happens to order them; within a region they keep their order.
pub fn draw_order(triangles: &[[u32; 3]], region: &[u32], depth: &[f32]) -> Vec<[u32; 3]> {
    let vd = vertex_depth(region, depth);
    let mut keyed: Vec<(f32, u32, [u32; 3])> = triangles
        .iter()
        .map(|t| {
            let mean = t.iter().map(|&v| vd[v as usize]).sum::<f32>() / 3.0;
            (mean, triangle_region(t, region), *t)
        })
        .collect();
    keyed.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    keyed.into_iter().map(|(_, _, t)| t).collect()
}

/// Pairs of regions (smaller first) whose triangles overlap in `positions`, each with how many
/// triangle pairs overlap. Triangles sharing a vertex are neighbours, not an overlap.
pub fn overlaps(
    positions: &[DVec2],
    triangles: &[[u32; 3]],
    region: &[u32],
) -> Vec<((u32, u32), usize)> {
    let mut count: HashMap<(u32, u32), usize> = HashMap::new();
    for (s, t) in overlapping_triangles(positions, triangles, region) {
        let (rs, rt) = (
            triangle_region(&triangles[s as usize], region),
            triangle_region(&triangles[t as usize], region),
        );
        *count.entry((rs.min(rt), rs.max(rt))).or_default() += 1;
    }
    let mut out: Vec<((u32, u32), usize)> = count.into_iter().collect();
    out.sort_unstable();
    out
}

/// The pairs of triangles of different regions that overlap in `positions` (indices into
/// `triangles`), each pair once: what the page highlights after a pose.
pub fn overlapping_triangles(
    positions: &[DVec2],
    triangles: &[[u32; 3]],
    region: &[u32],
) -> Vec<(u32, u32)> {
    if triangles.is_empty() {
        return Vec::new();
    }
    let boxes: Vec<(DVec2, DVec2)> = triangles
        .iter()
        .map(|t| {
            let p = t.map(|v| positions[v as usize]);
            (p[0].min(p[1]).min(p[2]), p[0].max(p[1]).max(p[2]))
        })
        .collect();
    let grid = TriangleGrid::new(positions, triangles);
    let mut pairs: Vec<(u32, u32)> = Vec::new();
    for (cell_key, list) in grid.cells() {
        for (n, &s) in list.iter().enumerate() {
            for &t in &list[n + 1..] {
                let (ts, tt) = (&triangles[s as usize], &triangles[t as usize]);
                let (rs, rt) = (triangle_region(ts, region), triangle_region(tt, region));
                if rs == rt || ts.iter().any(|v| tt.contains(v)) {
                    continue;
                }
                let (bs, bt) = (boxes[s as usize], boxes[t as usize]);
                // Test each pair once: in the cell holding the low corner of the boxes' overlap.
                if grid.cell_of(bs.0.max(bt.0)) != cell_key {
                    continue;
                }
                let p = ts.map(|v| positions[v as usize]);
                let q = tt.map(|v| positions[v as usize]);
                if triangles_overlap(&p, &q) {
                    pairs.push((s.min(t), s.max(t)));
                }
            }
        }
    }
    pairs.sort_unstable();
    pairs
}

/// Whether two triangles' interiors overlap (separating axes: the six edge normals).
fn triangles_overlap(p: &[DVec2; 3], q: &[DVec2; 3]) -> bool {
    let scale = (p[1] - p[0])
        .length()
        .max((q[1] - q[0]).length())
        .max(1e-12);
    for tri in [p, q] {
        for k in 0..3 {
            let axis = (tri[(k + 1) % 3] - tri[k]).perp();
            let range = |t: &[DVec2; 3]| {
                t.iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                        let d = axis.dot(*v);
                        (lo.min(d), hi.max(d))
                    })
            };
            let ((a0, a1), (b0, b1)) = (range(p), range(q));
            if a1.min(b1) - a0.max(b0) <= TOUCH * scale * axis.length() {
                return false;
            }
        }
    }
    true
}

/// The region drawn on top at `point`: the front-most triangle containing it, else the region of
/// the nearest vertex. `None` for an empty mesh.
pub fn pick(
    positions: &[DVec2],
    triangles: &[[u32; 3]],
    region: &[u32],
    depth: &[f32],
    point: DVec2,
) -> Option<u32> {
    let order = draw_order(triangles, region, depth);
    let inside = order.iter().rev().find(|t| {
        let [a, b, c] = t.map(|v| positions[v as usize]);
        in_triangle(point, a, b, c)
    });
    if let Some(t) = inside {
        return Some(triangle_region(t, region));
    }
    positions
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.distance(point).total_cmp(&b.1.distance(point)))
        .map(|(v, _)| region[v])
}

/// Brings a region in front of every other: its depth becomes one more than the largest.
pub fn to_front(depth: &mut [f32], region: u32) {
    let top = depth.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    if let Some(d) = depth.get_mut(region as usize) {
        *d = top + 1.0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quad(x: f64, y: f64) -> Vec<DVec2> {
        vec![
            DVec2::new(x, y),
            DVec2::new(x + 10.0, y),
            DVec2::new(x + 10.0, y + 10.0),
            DVec2::new(x, y + 10.0),
        ]
    }

    #[test]
    fn parts_at_one_depth_draw_whole_not_in_shards() {
        // Triangles of two regions at the same depth, interleaved in the mesh's order.
        let triangles: Vec<[u32; 3]> = (0..6).map(|k| [3 * k, 3 * k + 1, 3 * k + 2]).collect();
        let region: Vec<u32> = (0..18).map(|v| (v / 3) % 2).collect();
        let order = draw_order(&triangles, &region, &[1.0, 1.0]);
        let regions: Vec<u32> = order.iter().map(|t| region[t[0] as usize]).collect();
        assert_eq!(regions, [0, 0, 0, 1, 1, 1]);
        // Depth still comes first, and a region keeps its own order.
        let order = draw_order(&triangles, &region, &[2.0, 1.0]);
        assert_eq!(order[..3], [triangles[1], triangles[3], triangles[5]]);
    }

    #[test]
    fn two_squares_overlap_only_when_they_do() {
        let tris = vec![[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7]];
        let region = vec![0, 0, 0, 0, 1, 1, 1, 1];
        let apart = [quad(0.0, 0.0), quad(10.0, 0.0)].concat();
        assert!(overlaps(&apart, &tris, &region).is_empty(), "touching");
        let over = [quad(0.0, 0.0), quad(5.0, 5.0)].concat();
        let o = overlaps(&over, &tris, &region);
        assert_eq!(o.len(), 1);
        assert_eq!(o[0].0, (0, 1));
        // The later region is drawn on top; bringing region 0 forward makes it the one picked.
        let mut depth = vec![0.0, 1.0];
        assert_eq!(
            pick(&over, &tris, &region, &depth, DVec2::new(7.0, 7.0)),
            Some(1)
        );
        to_front(&mut depth, 0);
        assert_eq!(
            pick(&over, &tris, &region, &depth, DVec2::new(7.0, 7.0)),
            Some(0)
        );
        let order = draw_order(&tris, &region, &depth);
        assert_eq!(&order[2..], &tris[..2]);
    }

    #[test]
    fn automatic_depth_follows_the_chains() {
        let rig = Rig {
            joints: vec![[0.0, 0.0], [0.0, 10.0], [0.0, 20.0], [10.0, 0.0]],
            bones: vec![[0, 1], [1, 2], [0, 3]],
            roles: None,
        };
        assert_eq!(automatic(&rig), vec![0.0, 1.0, 0.0]);
    }
}
