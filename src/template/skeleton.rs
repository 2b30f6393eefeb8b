//! §3.2 Skeletonization: the curve skeleton by 2D thinning of the mask (Zhang–Suen, driven by a
//! list of boundary candidates so the cost follows the shape rather than the image), turned into a
//! graph whose endpoints and branch points are offered to the user as joint suggestions.

use super::contour::simplify_open;
use super::mask::Mask;
use glam::DVec2;
use serde::{Deserialize, Serialize};

/// The curve skeleton as the CLI and page report it, in image pixels.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct CurveSkeleton {
    pub polylines: Vec<Vec<[f32; 2]>>,
    pub endpoints: Vec<[f32; 2]>,
    pub branches: Vec<[f32; 2]>,
}

impl CurveSkeleton {
    /// The same skeleton with every point multiplied by `k` (from working to picture pixels).
    pub fn scaled(mut self, k: f32) -> Self {
        if k == 1.0 {
            return self;
        }
        let scale = |p: &mut [f32; 2]| *p = [p[0] * k, p[1] * k];
        self.polylines.iter_mut().flatten().for_each(scale);
        self.endpoints.iter_mut().for_each(scale);
        self.branches.iter_mut().for_each(scale);
        self
    }
}

/// A mask padded by one background pixel on each side, so neighbour lookups never leave it.
struct Grid {
    w: usize,
    h: usize,
    px: Vec<u8>,
}

impl Grid {
    fn from_mask(m: &Mask) -> Self {
        let (w, h) = (m.width + 2, m.height + 2);
        let mut px = vec![0u8; w * h];
        for y in 0..m.height {
            px[(y + 1) * w + 1..(y + 1) * w + 1 + m.width]
                .copy_from_slice(&m.data[y * m.width..(y + 1) * m.width]);
        }
        Grid { w, h, px }
    }

    /// Offsets of P2..P9 in Zhang–Suen order: N, NE, E, SE, S, SW, W, NW.
    fn ring(&self) -> [isize; 8] {
        let w = self.w as isize;
        [-w, -w + 1, 1, w + 1, w, w - 1, -1, -w - 1]
    }

    fn neighbours(&self, i: usize, ring: &[isize; 8]) -> [u8; 8] {
        let mut p = [0u8; 8];
        for k in 0..8 {
            p[k] = self.px[(i as isize + ring[k]) as usize];
        }
        p
    }

    fn pos(&self, i: usize) -> DVec2 {
        // Back to image pixels: undo the padding and move to the pixel centre.
        DVec2::new((i % self.w) as f64 - 0.5, (i / self.w) as f64 - 0.5)
    }
}

fn transitions(p: &[u8; 8]) -> u32 {
    (0..8).filter(|&k| p[k] == 0 && p[(k + 1) % 8] != 0).count() as u32
}

fn count(p: &[u8; 8]) -> u32 {
    p.iter().map(|&v| u32::from(v != 0)).sum()
}

/// Zhang–Suen thinning to an 8-connected curve one pixel wide, then removal of staircase corners.
pub fn thin(mask: &Mask) -> Mask {
    let mut g = Grid::from_mask(mask);
    let _ = thin_grid(&mut g);
    let mut out = Mask::new(mask.width, mask.height);
    for y in 0..mask.height {
        for x in 0..mask.width {
            out.data[y * mask.width + x] = g.px[(y + 1) * g.w + x + 1];
        }
    }
    out
}

/// Thins in place and returns the skeleton pixels in raster order.
fn thin_grid(g: &mut Grid) -> Vec<usize> {
    let ring = g.ring();
    let n = g.px.len();
    let mut cand: Vec<usize> = (0..n)
        .filter(|&i| {
            g.px[i] != 0
                && ring
                    .iter()
                    .step_by(2)
                    .any(|&o| g.px[(i as isize + o) as usize] == 0)
        })
        .collect();
    let mut stamp = vec![0u32; n];
    let mut gen = 0u32;
    loop {
        let mut changed = false;
        for sub in 0..2 {
            let del: Vec<usize> = cand
                .iter()
                .copied()
                .filter(|&i| {
                    if g.px[i] == 0 {
                        return false;
                    }
                    let p = g.neighbours(i, &ring);
                    let b = count(&p);
                    if !(2..=6).contains(&b) || transitions(&p) != 1 {
                        return false;
                    }
                    let (n_, e, s, w) = (p[0], p[2], p[4], p[6]);
                    if sub == 0 {
                        n_ * e * s == 0 && e * s * w == 0
                    } else {
                        n_ * e * w == 0 && n_ * s * w == 0
                    }
                })
                .collect();
            if del.is_empty() {
                continue;
            }
            changed = true;
            for &i in &del {
                g.px[i] = 0;
            }
            // Only pixels next to a deletion can become deletable: that keeps the work on the front.
            gen += 1;
            let mut next = Vec::with_capacity(cand.len());
            let mut keep = |j: usize, next: &mut Vec<usize>| {
                if g.px[j] != 0 && stamp[j] != gen {
                    stamp[j] = gen;
                    next.push(j);
                }
            };
            for &i in &cand {
                keep(i, &mut next);
            }
            for &i in &del {
                for &o in &ring {
                    keep((i as isize + o) as usize, &mut next);
                }
            }
            cand = next;
        }
        if !changed {
            break;
        }
    }
    // Every surviving pixel was a candidate at some point (it had a deleted or background
    // neighbour), so the skeleton is what is left of the candidates.
    cand.retain(|&i| g.px[i] != 0);
    cand.sort_unstable();
    // Zhang–Suen leaves two-pixel staircases: drop every pixel whose neighbours stay one
    // 8-connected piece without it and that has two 4-neighbours at a right angle.
    for &i in &cand {
        let p = g.neighbours(i, &ring);
        if count(&p) >= 2 && neighbour_pieces(&p) == 1 {
            let (n_, e, s, w) = (p[0] != 0, p[2] != 0, p[4] != 0, p[6] != 0);
            if (n_ || s) && (e || w) {
                g.px[i] = 0;
            }
        }
    }
    cand.retain(|&i| g.px[i] != 0);
    cand
}

/// Number of 8-connected pieces among the ring of neighbours (P2..P9). Ring neighbours touch,
/// and so do two 4-neighbours at a right angle, which are diagonal to each other.
fn neighbour_pieces(p: &[u8; 8]) -> u32 {
    let mut parent: [usize; 8] = [0, 1, 2, 3, 4, 5, 6, 7];
    fn root(parent: &mut [usize; 8], mut a: usize) -> usize {
        while parent[a] != a {
            a = parent[a];
        }
        a
    }
    for a in 0..8 {
        for step in [1, 2] {
            let b = (a + step) % 8;
            if p[a] != 0 && p[b] != 0 && (step == 1 || a % 2 == 0) {
                let (ra, rb) = (root(&mut parent, a), root(&mut parent, b));
                parent[ra] = rb;
            }
        }
    }
    (0..8)
        .filter(|&a| p[a] != 0 && root(&mut parent, a) == a)
        .count() as u32
}

/// Chamfer (3-4) distance to the background, in pixels, over the padded grid.
fn distance_transform(g: &Grid) -> Vec<f32> {
    let (w, h) = (g.w, g.h);
    let big = u32::MAX / 4;
    let mut d: Vec<u32> = g.px.iter().map(|&v| if v != 0 { big } else { 0 }).collect();
    for y in 1..h - 1 {
        for x in 1..w - 1 {
            let i = y * w + x;
            if d[i] == 0 {
                continue;
            }
            let m = (d[i - 1] + 3)
                .min(d[i - w] + 3)
                .min(d[i - w - 1] + 4)
                .min(d[i - w + 1] + 4);
            d[i] = d[i].min(m);
        }
    }
    for y in (1..h - 1).rev() {
        for x in (1..w - 1).rev() {
            let i = y * w + x;
            if d[i] == 0 {
                continue;
            }
            let m = (d[i + 1] + 3)
                .min(d[i + w] + 3)
                .min(d[i + w + 1] + 4)
                .min(d[i + w - 1] + 4);
            d[i] = d[i].min(m);
        }
    }
    d.into_iter().map(|v| v as f32 / 3.0).collect()
}

struct Node {
    pos: DVec2,
    /// Largest inscribed radius at the node: how far a spur must reach to be a real limb.
    radius: f64,
}

struct Edge {
    a: usize,
    b: usize,
    pts: Vec<DVec2>,
    alive: bool,
}

impl Edge {
    fn length(&self) -> f64 {
        self.pts.windows(2).map(|w| w[0].distance(w[1])).sum()
    }
}

/// Thins the mask and reads the skeleton graph: polylines between endpoints and branch points,
/// with short spurs (boundary noise shorter than the local thickness) pruned away.
pub fn curve_skeleton(mask: &Mask) -> CurveSkeleton {
    let mut g = Grid::from_mask(mask);
    let dt = distance_transform(&g);
    let skel = thin_grid(&mut g);
    let ring = g.ring();
    let n = g.px.len();
    let on = |i: usize| g.px[i] != 0;
    let nbrs = |i: usize| {
        ring.iter()
            .map(move |&o| (i as isize + o) as usize)
            .filter(|&j| g.px[j] != 0)
    };
    let mut degree = vec![0u8; n];
    for &i in &skel {
        degree[i] = nbrs(i).count() as u8;
    }
    let is_node = |i: usize| on(i) && degree[i] != 2;

    // Cluster node pixels (junction pixels touch each other) into graph nodes.
    // u32 rather than usize: this array spans the whole (padded) picture.
    const NONE: u32 = u32::MAX;
    let mut node_of = vec![NONE; n];
    let mut nodes: Vec<Node> = Vec::new();
    for &s in &skel {
        if !is_node(s) || node_of[s] != NONE {
            continue;
        }
        let id = nodes.len();
        let mut stack = vec![s];
        node_of[s] = id as u32;
        let (mut sum, mut k, mut r) = (DVec2::ZERO, 0.0, 0.0f64);
        while let Some(i) = stack.pop() {
            sum += g.pos(i);
            k += 1.0;
            r = r.max(f64::from(dt[i]));
            // Endpoints never merge with a neighbour; junction pixels merge with junction pixels.
            if degree[i] >= 3 {
                for j in nbrs(i) {
                    if degree[j] >= 3 && node_of[j] == NONE {
                        node_of[j] = id as u32;
                        stack.push(j);
                    }
                }
            }
        }
        nodes.push(Node {
            pos: sum / k,
            radius: r,
        });
    }

    let mut edges: Vec<Edge> = Vec::new();
    let mut visited = vec![false; n];
    for &s in &skel {
        if node_of[s] == NONE {
            continue;
        }
        for v in nbrs(s) {
            if node_of[v] != NONE {
                if node_of[v] != node_of[s] && s < v {
                    edges.push(Edge {
                        a: node_of[s] as usize,
                        b: node_of[v] as usize,
                        pts: vec![g.pos(s), g.pos(v)],
                        alive: true,
                    });
                }
                continue;
            }
            if visited[v] {
                continue;
            }
            let mut pts = vec![g.pos(s), g.pos(v)];
            visited[v] = true;
            let (mut prev, mut cur) = (s, v);
            let mut end = None;
            loop {
                let mut step = None;
                for j in nbrs(cur) {
                    if j == prev {
                        continue;
                    }
                    if node_of[j] != NONE {
                        end = Some(j);
                        break;
                    }
                    if !visited[j] {
                        step = Some(j);
                    }
                }
                if let Some(e) = end {
                    pts.push(g.pos(e));
                    break;
                }
                let Some(j) = step else { break };
                visited[j] = true;
                pts.push(g.pos(j));
                prev = cur;
                cur = j;
            }
            let b = end.map(|e| node_of[e]).unwrap_or(node_of[s]) as usize;
            edges.push(Edge {
                a: node_of[s] as usize,
                b,
                pts,
                alive: true,
            });
        }
    }
    // Rings with no node at all (a skeleton around a hole): one closed polyline each.
    let mut rings: Vec<Vec<DVec2>> = Vec::new();
    for &s in &skel {
        if visited[s] || node_of[s] != NONE {
            continue;
        }
        let mut pts = vec![g.pos(s)];
        visited[s] = true;
        let mut cur = s;
        while let Some(j) = nbrs(cur).find(|&j| !visited[j]) {
            visited[j] = true;
            pts.push(g.pos(j));
            cur = j;
        }
        pts.push(g.pos(s));
        rings.push(pts);
    }

    prune(&mut nodes, &mut edges);
    assemble(&nodes, &edges, rings)
}

/// The pruned graph as polylines meeting exactly at their nodes, and its endpoints and branch
/// points.
fn assemble(nodes: &[Node], edges: &[Edge], rings: Vec<Vec<DVec2>>) -> CurveSkeleton {
    let mut out = CurveSkeleton::default();
    let mut degree = vec![0usize; nodes.len()];
    for e in edges.iter().filter(|e| e.alive) {
        degree[e.a] += 1;
        degree[e.b] += 1;
        let mut pts = e.pts.clone();
        // Polylines meet exactly at the node positions.
        if let Some(p) = pts.first_mut() {
            *p = nodes[e.a].pos;
        }
        if let Some(p) = pts.last_mut() {
            *p = nodes[e.b].pos;
        }
        out.polylines.push(to_f32(&simplify_open(&pts, 1.0)));
    }
    for r in rings {
        out.polylines.push(to_f32(&simplify_open(&r, 1.0)));
    }
    for (i, node) in nodes.iter().enumerate() {
        let p = [node.pos.x as f32, node.pos.y as f32];
        match degree[i] {
            1 => out.endpoints.push(p),
            d if d >= 3 => out.branches.push(p),
            _ => {}
        }
    }
    // A blob that thins to a single point still offers that point as a joint.
    if out.polylines.is_empty() && out.endpoints.is_empty() {
        if let Some(node) = nodes.first() {
            out.endpoints.push([node.pos.x as f32, node.pos.y as f32]);
        }
    }
    out
}

fn to_f32(p: &[DVec2]) -> Vec<[f32; 2]> {
    p.iter().map(|v| [v.x as f32, v.y as f32]).collect()
}

/// Removes end branches shorter than the inscribed radius at their junction (they come from
/// bumps in the outline, not from limbs) and joins the pieces left at nodes of degree two.
fn prune(nodes: &mut [Node], edges: &mut Vec<Edge>) {
    for _ in 0..32 {
        let mut degree = vec![0usize; nodes.len()];
        for e in edges.iter().filter(|e| e.alive) {
            degree[e.a] += 1;
            degree[e.b] += 1;
        }
        let mut removed = false;
        for e in edges.iter_mut().filter(|e| e.alive) {
            let (_end, junction) = if degree[e.a] == 1 && degree[e.b] >= 3 {
                (e.a, e.b)
            } else if degree[e.b] == 1 && degree[e.a] >= 3 {
                (e.b, e.a)
            } else {
                continue;
            };
            if e.length() <= 1.5 * nodes[junction].radius + 2.0 && degree[junction] >= 3 {
                e.alive = false;
                degree[e.a] -= 1;
                degree[e.b] -= 1;
                removed = true;
            }
        }
        // Join the two edges at every node of degree two.
        for v in 0..nodes.len() {
            let at: Vec<usize> = (0..edges.len())
                .filter(|&k| edges[k].alive && (edges[k].a == v || edges[k].b == v))
                .collect();
            if at.len() != 2 || edges[at[0]].a == edges[at[0]].b {
                continue;
            }
            let (i, j) = (at[0], at[1]);
            let mut first = std::mem::take(&mut edges[i].pts);
            let (mut fa, mut fb) = (edges[i].a, edges[i].b);
            if fb != v {
                first.reverse();
                std::mem::swap(&mut fa, &mut fb);
            }
            let mut second = std::mem::take(&mut edges[j].pts);
            let mut sb = edges[j].b;
            if edges[j].a != v {
                second.reverse();
                sb = edges[j].a;
            }
            first.extend_from_slice(&second[1.min(second.len())..]);
            edges[i] = Edge {
                a: fa,
                b: sb,
                pts: first,
                alive: true,
            };
            edges[j].alive = false;
            removed = true;
        }
        if !removed {
            break;
        }
    }
    edges.retain(|e| e.alive);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plus(size: usize, arm: usize) -> Mask {
        let c = size / 2;
        Mask::from_fn(size, size, |x, y| {
            let inx = x.abs_diff(c) <= arm;
            let iny = y.abs_diff(c) <= arm;
            (inx && (10..size - 10).contains(&y)) || (iny && (10..size - 10).contains(&x))
        })
    }

    #[test]
    fn plus_has_four_endpoints_and_one_branch() {
        for (size, arm) in [(81, 6), (120, 10), (200, 15)] {
            let s = curve_skeleton(&plus(size, arm));
            assert_eq!(s.endpoints.len(), 4, "size {size}: {:?}", s.endpoints);
            assert_eq!(s.branches.len(), 1, "size {size}: {:?}", s.branches);
            assert_eq!(s.polylines.len(), 4);
            let c = size as f32 / 2.0;
            let b = s.branches[0];
            assert!((b[0] - c).abs() < 2.0 && (b[1] - c).abs() < 2.0, "{b:?}");
        }
    }

    #[test]
    fn thinning_is_one_pixel_wide_and_inside() {
        let m = Mask::from_fn(60, 30, |x, y| (5..55).contains(&x) && (8..22).contains(&y));
        let t = thin(&m);
        assert!(t.count() > 30);
        for y in 0..30 {
            for x in 0..60 {
                if t.at(x, y) {
                    assert!(m.at(x, y));
                    // No 2×2 block survives.
                    assert!(!(t.at(x + 1, y) && t.at(x, y + 1) && t.at(x + 1, y + 1)));
                }
            }
        }
        let s = curve_skeleton(&m);
        assert_eq!(s.endpoints.len(), 2);
        assert_eq!(s.branches.len(), 0);
    }

    #[test]
    fn ring_gives_a_closed_polyline() {
        let m = Mask::from_fn(80, 80, |x, y| {
            let d = (x as f64 - 40.0).hypot(y as f64 - 40.0);
            (20.0..32.0).contains(&d)
        });
        let s = curve_skeleton(&m);
        assert_eq!(s.endpoints.len(), 0);
        assert_eq!(s.polylines.len(), 1);
        let p = &s.polylines[0];
        assert_eq!(p.first(), p.last());
    }
}
