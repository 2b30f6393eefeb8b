//! §3.2 How thick the shape is around each vertex, for the decomposition: the radius of the
//! largest disc inside the silhouette that covers the vertex (a torso's vertices get the torso's
//! width out to near its outline, not their distance to it; an arm's get the arm's; a neck's the
//! neck's).
//! Distances run along mesh edges, so a disc never reaches across a gap in the shape.

use crate::mesh_index::Rows;
use glam::DVec2;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// Geodesic distances over the mesh edges from the `sources` (each at distance 0), stopping past
/// `limit`; writes into `dist` (set to infinity beforehand) and lists what it reached in `touched`.
fn spread(
    vertices: &[DVec2],
    adjacency: &Rows,
    sources: impl Iterator<Item = usize>,
    limit: f64,
    dist: &mut [f64],
    touched: &mut Vec<usize>,
) {
    let mut heap = BinaryHeap::new();
    for s in sources {
        dist[s] = 0.0;
        touched.push(s);
        heap.push(Reverse((0u64, s as u32)));
    }
    // Distances are non-negative, so their bit patterns order like the numbers.
    while let Some(Reverse((bits, v))) = heap.pop() {
        let (v, d) = (v as usize, f64::from_bits(bits));
        if d > dist[v] {
            continue;
        }
        for &u in adjacency.row(v) {
            let u = u as usize;
            let e = d + vertices[v].distance(vertices[u]);
            if e < dist[u] && e <= limit {
                if dist[u].is_infinite() {
                    touched.push(u);
                }
                dist[u] = e;
                heap.push(Reverse((e.to_bits(), u as u32)));
            }
        }
    }
}

/// For every vertex, the radius of the largest disc (centred on a vertex, its radius that
/// vertex's distance to the silhouette) that covers it. `boundary` marks silhouette vertices.
pub fn thickness(vertices: &[DVec2], adjacency: &Rows, boundary: &[bool]) -> Vec<f64> {
    let n = vertices.len();
    let mut depth = vec![f64::INFINITY; n];
    let mut touched = Vec::new();
    let silhouette = (0..n).filter(|&v| boundary[v]);
    spread(
        vertices,
        adjacency,
        silhouette,
        f64::INFINITY,
        &mut depth,
        &mut touched,
    );
    // Without a silhouette (or for a piece it does not reach) the depth stays unknown: 0 then.
    for d in &mut depth {
        if !d.is_finite() {
            *d = 0.0;
        }
    }
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| depth[b].total_cmp(&depth[a]));
    let mut thick = depth.clone();
    // For each vertex, the disc that covers it best so far: its radius and how far in it lies.
    // A vertex whose own disc lies inside that one adds nothing and is not spread from.
    let mut inside = vec![(0.0f64, f64::INFINITY); n];
    let mut dist = vec![f64::INFINITY; n];
    for &c in &order {
        let r = depth[c];
        let (radius, from) = inside[c];
        // Only discs on the shape's ridge (no neighbour deeper) are spread: a disc off it lies
        // almost wholly in a deeper neighbour's, and spreading every one triples the
        // precompute (BENCHMARKS.md, "Numbers moved out of the code").
        let ridge = adjacency.row(c).iter().all(|&u| depth[u as usize] <= r);
        if r <= 0.0 || !ridge || from + r <= radius {
            continue;
        }
        touched.clear();
        spread(
            vertices,
            adjacency,
            std::iter::once(c),
            r,
            &mut dist,
            &mut touched,
        );
        for &v in &touched {
            if r > thick[v] {
                thick[v] = r;
            }
            if r - dist[v] > inside[v].0 - inside[v].1 {
                inside[v] = (r, dist[v]);
            }
            dist[v] = f64::INFINITY;
        }
    }
    thick
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::template::contour::resample_closed;
    use crate::template::mesh::triangulate;

    #[test]
    fn a_wide_body_is_thick_nearly_to_its_edge_and_a_thin_neck_stays_thin() {
        // A 120-wide body with a 20-wide neck on top.
        let p = |x: f64, y: f64| DVec2::new(x, y);
        let poly = vec![
            p(0.0, 60.0),
            p(50.0, 60.0),
            p(50.0, 0.0),
            p(70.0, 0.0),
            p(70.0, 60.0),
            p(120.0, 60.0),
            p(120.0, 180.0),
            p(0.0, 180.0),
        ];
        let m = triangulate(&[resample_closed(&poly, 4.0)], 8.0).unwrap();
        let b = crate::mesh_index::on_loops(m.vertices.len(), &m.boundary);
        let adj = Rows::adjacency(m.vertices.len(), &m.triangles);
        let t = thickness(&m.vertices, &adj, &b);
        for (v, q) in m.vertices.iter().enumerate() {
            if q.y > 100.0 && q.y < 140.0 && q.x > 10.0 && q.x < 110.0 {
                // The body's inscribed disc (radius about 60) covers it out to near its outline,
                // where the distance to the outline alone would be as little as 10.
                assert!(t[v] > 45.0, "body vertex {q}: {}", t[v]);
            }
            if q.y < 30.0 {
                assert!(t[v] < 13.0, "neck vertex {q}: {}", t[v]);
            }
        }
    }
}
