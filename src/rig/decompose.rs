//! §3.2 Decomposition: every mesh vertex is attached to a bone by region growing over the mesh
//! edges from the triangles each bone passes through (a geodesic Dijkstra, so a leg never takes
//! vertices from the other leg across a gap), then triangles are classified interior/joint and
//! vertices silhouette/interior/joint exactly as the paper defines them. "Nearest" is measured in
//! each limb's own thickness (see `thickness`) rather than in pixels: a bone that starts inside a
//! wider part (an arm inside the chest) otherwise took the side of that part as its own, and it
//! swung out with the limb into a notch. A vertex deep in a limb's drawn body beside its bone is
//! that limb's outright (an arm drawn over the chest keeps its inner half).

use super::skeleton::BoneFrame;
use super::thickness::thickness;
use crate::geom::in_triangle;
use crate::mesh_index::{Rows, TriangleGrid};
use glam::DVec2;
use serde::{Deserialize, Serialize};
use std::cmp::Reverse;
use std::collections::BinaryHeap;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TriangleClass {
    /// All three vertices belong to one bone.
    Interior,
    /// The vertices belong to different bones.
    Joint,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum VertexClass {
    /// On the contour of the character.
    Silhouette,
    /// Not on the contour, and every triangle around it is interior.
    Interior,
    /// Not on the contour, and touching a joint triangle.
    Joint,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Decomposition {
    /// Bone index of each vertex.
    pub region: Vec<u32>,
    pub triangle_class: Vec<TriangleClass>,
    pub vertex_class: Vec<VertexClass>,
    /// How thick the shape is around each vertex (see `thickness`), as the regions were grown by.
    pub thickness: Vec<f64>,
}

/// Vertices of the triangles that the bone segment passes through (sampled finely along it).
fn seeds_of(
    bone: &BoneFrame,
    vertices: &[DVec2],
    triangles: &[[u32; 3]],
    grid: &TriangleGrid,
) -> Vec<u32> {
    let step = (grid.cell() * 0.25).max(0.25);
    let n = (bone.length / step).ceil().max(1.0) as usize;
    let mut out = Vec::new();
    for k in 0..=n {
        let p = bone.point(bone.length * k as f64 / n as f64, 0.0);
        for &t in grid.candidates(p) {
            let [a, b, c] = triangles[t as usize];
            if in_triangle(
                p,
                vertices[a as usize],
                vertices[b as usize],
                vertices[c as usize],
            ) {
                out.extend_from_slice(&[a, b, c]);
            }
        }
    }
    out.sort_unstable();
    out.dedup();
    out
}

/// Attaches vertices to bones and classifies. `boundary` marks silhouette vertices.
pub fn decompose(
    vertices: &[DVec2],
    triangles: &[[u32; 3]],
    boundary: &[bool],
    adjacency: &Rows,
    bones: &[BoneFrame],
) -> Decomposition {
    let n = vertices.len();
    let grid = TriangleGrid::new(vertices, triangles);
    let mut dist = vec![f64::INFINITY; n];
    let mut region = vec![u32::MAX; n];
    let mut heap = BinaryHeap::new();
    // Distances are non-negative, so their bit patterns order like the numbers.
    let push = |v: usize,
                d: f64,
                b: u32,
                dist: &mut Vec<f64>,
                region: &mut Vec<u32>,
                heap: &mut BinaryHeap<_>| {
        if d < dist[v] {
            dist[v] = d;
            region[v] = b;
            heap.push(Reverse((d.to_bits(), v as u32, b)));
        }
    };
    // How thick the shape is around each vertex, and around each bone (the median over its middle
    // eight tenths, so a bone that starts inside a wider part takes the thickness of its own
    // limb). A label spreads at a cost of length over the lesser of its bone's thickness and the
    // shape's there: measured in its own limb's widths, a vertex goes to the limb it lies deepest
    // in (the side of a chest under an arm that starts inside it goes to the chest, not the arm),
    // and a wide body does not pour through a thin neck into the head.
    let thick = thickness(vertices, adjacency, boundary);
    let nearest = |p: DVec2| {
        grid.candidates(p)
            .iter()
            .flat_map(|&t| triangles[t as usize])
            .min_by(|&a, &b| {
                vertices[a as usize]
                    .distance(p)
                    .total_cmp(&vertices[b as usize].distance(p))
            })
    };
    let widths: Vec<f64> = bones
        .iter()
        .map(|bone| {
            let mut w: Vec<f64> = (1..10)
                .filter_map(|k| nearest(bone.point(bone.length * f64::from(k) / 10.0, 0.0)))
                .map(|v| thick[v as usize])
                .collect();
            w.sort_by(f64::total_cmp);
            w.get(w.len() / 2).copied().unwrap_or(0.0)
        })
        .collect();
    // A spread cost per unit length; no thickness known (a bone off the shape) counts as a pixel.
    let rate = |b: u32, v: usize| 1.0 / widths[b as usize].min(thick[v]).max(1.0);
    for (b, bone) in bones.iter().enumerate() {
        let mut seeds = seeds_of(bone, vertices, triangles, &grid);
        if seeds.is_empty() {
            // A bone drawn wholly outside the mesh claims the vertices it is the nearest bone to
            // (or at least the one vertex nearest to it), and grows from there like the others.
            let nearest_bone = |p: DVec2| {
                (0..bones.len())
                    .min_by(|&i, &j| bones[i].distance(p).total_cmp(&bones[j].distance(p)))
            };
            seeds = (0..n)
                .filter(|&v| nearest_bone(vertices[v]) == Some(b))
                .map(|v| v as u32)
                .collect();
            if seeds.is_empty() {
                if let Some(v) = (0..n).min_by(|&i, &j| {
                    bone.distance(vertices[i])
                        .total_cmp(&bone.distance(vertices[j]))
                }) {
                    seeds.push(v as u32);
                }
            }
        }
        for v in seeds {
            let d = bone.distance(vertices[v as usize]) * rate(b as u32, v as usize);
            push(v as usize, d, b as u32, &mut dist, &mut region, &mut heap);
        }
    }
    // A vertex within a limb's thickness of its bone, beside the bone (not past an end), is in
    // that limb's drawn body: it belongs to the bone whatever the growth would say (an arm drawn
    // over the chest keeps its inner half). Where such capsules overlap, the bone it is the
    // fewest of its thicknesses from wins; the tiny distance orders them before all growth.
    for (v, &p) in vertices.iter().enumerate() {
        let mut best: Option<(f64, u32)> = None;
        for (b, bone) in bones.iter().enumerate() {
            let (along, across) = bone.local(p);
            let w = widths[b];
            if along > 0.0 && along < bone.length && w > 0.0 && across.abs() <= w {
                let share = across.abs() / w;
                if best.is_none_or(|(s, _)| share < s) {
                    best = Some((share, b as u32));
                }
            }
        }
        if let Some((share, b)) = best {
            push(v, 1e-9 * share, b, &mut dist, &mut region, &mut heap);
        }
    }
    while let Some(Reverse((bits, v, b))) = heap.pop() {
        let (v, d) = (v as usize, f64::from_bits(bits));
        if d > dist[v] || region[v] != b {
            continue;
        }
        for &u in adjacency.row(v) {
            let u = u as usize;
            // The edge costs its length at the thinner of its two ends.
            let cost = vertices[v].distance(vertices[u]) * rate(b, v).max(rate(b, u));
            push(u, d + cost, b, &mut dist, &mut region, &mut heap);
        }
    }
    smooth_borders(&mut region, &dist, adjacency);
    // Vertices no growth reached (a separate piece of mesh): nearest bone in the plane.
    for v in 0..n {
        if region[v] == u32::MAX {
            region[v] = (0..bones.len())
                .min_by(|&i, &j| {
                    bones[i]
                        .distance(vertices[v])
                        .total_cmp(&bones[j].distance(vertices[v]))
                })
                .unwrap_or(0) as u32;
        }
    }
    classify(region, triangles, boundary, thick)
}

/// Passes of border smoothing after the growth.
const SMOOTHING_PASSES: usize = 3;

/// Region growing leaves saw-toothed borders between regions, one mesh edge deep, and every tooth
/// makes joint triangles (§3.2) that Stage 2 must solve for. A few passes in which a vertex takes
/// the region most of its neighbours have straighten them. A seed (distance 0, on its bone) keeps
/// its bone, and labels only ever spread along mesh edges, so a leg still never takes vertices
/// from the other leg across a gap.
fn smooth_borders(region: &mut [u32], dist: &[f64], adjacency: &Rows) {
    for _ in 0..SMOOTHING_PASSES {
        let before = region.to_vec();
        let mut changed = false;
        for v in 0..region.len() {
            let nbrs = adjacency.row(v);
            if dist[v] == 0.0 || before[v] == u32::MAX || nbrs.is_empty() {
                continue;
            }
            let mut counts: Vec<(u32, usize)> = Vec::new();
            for &u in nbrs {
                let b = before[u as usize];
                match counts.iter_mut().find(|c| c.0 == b) {
                    Some(c) => c.1 += 1,
                    None => counts.push((b, 1)),
                }
            }
            if let Some(&(b, k)) = counts.iter().max_by_key(|c| c.1) {
                if b != before[v] && b != u32::MAX && 2 * k > nbrs.len() {
                    region[v] = b;
                    changed = true;
                }
            }
        }
        if !changed {
            break;
        }
    }
}

/// §3.2's definitions, given the regions (and the thickness they were grown by).
pub fn classify(
    region: Vec<u32>,
    triangles: &[[u32; 3]],
    boundary: &[bool],
    thickness: Vec<f64>,
) -> Decomposition {
    let triangle_class: Vec<TriangleClass> = triangles
        .iter()
        .map(|t| {
            let r = t.map(|v| region[v as usize]);
            if r[0] == r[1] && r[1] == r[2] {
                TriangleClass::Interior
            } else {
                TriangleClass::Joint
            }
        })
        .collect();
    let mut touches_joint = vec![false; region.len()];
    for (t, c) in triangles.iter().zip(&triangle_class) {
        if *c == TriangleClass::Joint {
            for &v in t {
                touches_joint[v as usize] = true;
            }
        }
    }
    let vertex_class = (0..region.len())
        .map(|v| {
            if boundary[v] {
                VertexClass::Silhouette
            } else if touches_joint[v] {
                VertexClass::Joint
            } else {
                VertexClass::Interior
            }
        })
        .collect();
    Decomposition {
        region,
        triangle_class,
        vertex_class,
        thickness,
    }
}

#[cfg(test)]
mod tests {
    use super::super::skeleton::Rig;
    use super::*;
    use crate::template::contour::resample_closed;
    use crate::template::mesh::triangulate;

    fn mesh_of(poly: Vec<DVec2>, spacing: f64) -> (Vec<DVec2>, Vec<[u32; 3]>, Vec<bool>) {
        let m = triangulate(&[resample_closed(&poly, spacing)], spacing * spacing * 0.5).unwrap();
        let b = crate::mesh_index::on_loops(m.vertices.len(), &m.boundary);
        (m.vertices, m.triangles, b)
    }

    #[test]
    fn two_legs_with_a_thin_gap_keep_their_own_vertices() {
        // An upside-down U: two legs 4 px apart joined by a hip bar at the top.
        let p = |x: f64, y: f64| DVec2::new(x, y);
        let poly = vec![
            p(0.0, 0.0),
            p(84.0, 0.0),
            p(84.0, 200.0),
            p(44.0, 200.0),
            p(44.0, 40.0),
            p(40.0, 40.0),
            p(40.0, 200.0),
            p(0.0, 200.0),
        ];
        let (v, t, b) = mesh_of(poly, 6.0);
        let rig = Rig {
            joints: vec![[42.0, 20.0], [20.0, 195.0], [64.0, 195.0]],
            bones: vec![[0, 1], [0, 2]],
            roles: None,
        };
        let adj = Rows::adjacency(v.len(), &t);
        let d = decompose(&v, &t, &b, &adj, &rig.rest_frames());
        for (i, p) in v.iter().enumerate() {
            if p.y > 45.0 {
                let want = if p.x < 42.0 { 0 } else { 1 };
                assert_eq!(d.region[i], want, "vertex {p} went to the other leg");
            }
        }
        assert!(d.triangle_class.contains(&TriangleClass::Joint));
        assert!(d.vertex_class.contains(&VertexClass::Interior));
        // Classes follow the definitions.
        for (i, c) in d.vertex_class.iter().enumerate() {
            assert_eq!(*c == VertexClass::Silhouette, b[i]);
        }
    }

    #[test]
    fn bones_outside_the_mesh_still_get_regions() {
        let p = |x: f64, y: f64| DVec2::new(x, y);
        let (v, t, b) = mesh_of(
            vec![p(0.0, 0.0), p(100.0, 0.0), p(100.0, 20.0), p(0.0, 20.0)],
            5.0,
        );
        let rig = Rig {
            joints: vec![[-20.0, 40.0], [50.0, 40.0], [130.0, 40.0]],
            bones: vec![[0, 1], [1, 2]],
            roles: None,
        };
        let adj = Rows::adjacency(v.len(), &t);
        let d = decompose(&v, &t, &b, &adj, &rig.rest_frames());
        assert!(d.region.iter().all(|&r| r < 2));
        assert!(d.region.contains(&0) && d.region.contains(&1));
    }

    #[test]
    fn the_chest_under_a_hanging_arm_is_the_chest_and_the_arm_is_the_arm() {
        // The sample's upper arms start inside its chest: by plain distance the side of the chest
        // under each arm was the arm's, and swung out with it into a notch when the arm rose.
        let model = crate::template::build_model(
            &crate::sample::character(512),
            &crate::template::ModelParams::default(),
        )
        .unwrap();
        let rig = crate::sample::rig(512).unwrap();
        let deformer = crate::deform::Deformer::new(&model, &rig, Default::default()).unwrap();
        let (v, d) = (deformer.rest(), deformer.decomposition());
        let b: Vec<bool> = d
            .vertex_class
            .iter()
            .map(|c| *c == VertexClass::Silhouette)
            .collect();
        let (mut chest, mut arm) = (0, 0);
        for (i, p) in v.iter().enumerate() {
            // Below the left armpit (its crease is near (200, 224)): the chest's outline, and the
            // chest within 20 px of it; then the left upper arm's middle.
            let outline = b[i] && p.x > 198.0 && p.x < 212.0 && p.y > 226.0 && p.y < 245.0;
            let inside = !b[i] && p.x > 210.0 && p.x < 228.0 && p.y > 212.0 && p.y < 232.0;
            if outline || inside {
                assert_eq!(
                    d.region[i], 1,
                    "chest side {p} went to bone {}",
                    d.region[i]
                );
                chest += 1;
            }
            if p.distance(DVec2::new(181.0, 213.0)) < 8.0 {
                assert_eq!(d.region[i], 3, "upper arm {p} went to bone {}", d.region[i]);
                arm += 1;
            }
        }
        assert!(
            chest >= 4 && arm >= 1,
            "{chest} chest and {arm} arm vertices checked"
        );
    }
}
