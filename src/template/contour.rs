//! §3.1 Silhouette detection: marching squares over the foreground mask gives closed polygons
//! (one outer loop and one per hole), which are then simplified and resampled at the user's
//! sampling density ("distributing discrete points allows the polygon to be triangulated").

use super::mask::Mask;
use glam::DVec2;
use std::collections::HashMap;

/// Shoelace area in image coordinates (y down); the sign tells the orientation.
pub fn signed_area(poly: &[DVec2]) -> f64 {
    let n = poly.len();
    (0..n)
        .map(|i| {
            let (a, b) = (poly[i], poly[(i + 1) % n]);
            a.x * b.y - b.x * a.y
        })
        .sum::<f64>()
        * 0.5
}

/// Crossing points live on the edge between two pixel centres; this names them exactly.
/// `horizontal` edges join (x,y)-(x+1,y), vertical ones (x,y)-(x,y+1); x,y may be -1 (padding).
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
struct EdgeId {
    x: i32,
    y: i32,
    horizontal: bool,
}

impl EdgeId {
    fn point(self) -> DVec2 {
        // Pixel (x,y) has its centre at (x+0.5, y+0.5): crossings sit on the pixel borders.
        if self.horizontal {
            DVec2::new(f64::from(self.x) + 1.0, f64::from(self.y) + 0.5)
        } else {
            DVec2::new(f64::from(self.x) + 0.5, f64::from(self.y) + 1.0)
        }
    }
}

/// Marching squares. Returns closed loops (first point not repeated) with the outer loop first,
/// positive area, and holes after it with negative area. Diagonal saddles are split, i.e. the
/// foreground is 4-connected, which matches the component labelling of the mask.
pub fn marching_squares(mask: &Mask) -> Vec<Vec<DVec2>> {
    let (w, h) = (mask.width as i64, mask.height as i64);
    let mut next: HashMap<EdgeId, EdgeId> = HashMap::new();
    for y in -1..h {
        for x in -1..w {
            // Corners of the cell: a=(x,y) b=(x+1,y) c=(x+1,y+1) d=(x,y+1).
            let a = mask.at(x, y);
            let b = mask.at(x + 1, y);
            let c = mask.at(x + 1, y + 1);
            let d = mask.at(x, y + 1);
            let n = u8::from(a) + u8::from(b) + u8::from(c) + u8::from(d);
            if n == 0 || n == 4 {
                continue;
            }
            let (xi, yi) = (x as i32, y as i32);
            let top = EdgeId {
                x: xi,
                y: yi,
                horizontal: true,
            };
            let bottom = EdgeId {
                x: xi,
                y: yi + 1,
                horizontal: true,
            };
            let left = EdgeId {
                x: xi,
                y: yi,
                horizontal: false,
            };
            let right = EdgeId {
                x: xi + 1,
                y: yi,
                horizontal: false,
            };
            let corner = |i: usize| -> DVec2 {
                let (dx, dy) = [(0, 0), (1, 0), (1, 1), (0, 1)][i];
                DVec2::new((x + dx) as f64 + 0.5, (y + dy) as f64 + 0.5)
            };
            let fg = [a, b, c, d];
            // Edges of the cell in ring order, each between corners i and i+1.
            let ring = [top, right, bottom, left];
            let crossings: Vec<usize> = (0..4).filter(|&i| fg[i] != fg[(i + 1) % 4]).collect();
            let mut emit = |p: EdgeId, q: EdgeId, f: DVec2| {
                // Orient so the foreground corner lies on the same side of every segment.
                let (pp, qp) = (p.point(), q.point());
                if (qp - pp).perp_dot(f - pp) > 0.0 {
                    next.insert(p, q);
                } else {
                    next.insert(q, p);
                }
            };
            if crossings.len() == 2 {
                let f = (0..4).find(|&i| fg[i]).map(corner).unwrap_or_default();
                emit(ring[crossings[0]], ring[crossings[1]], f);
            } else {
                // Saddle: cut off each foreground corner on its own.
                for i in (0..4).filter(|&i| fg[i]) {
                    let before = ring[(i + 3) % 4];
                    let after = ring[i];
                    emit(before, after, corner(i));
                }
            }
        }
    }
    let mut loops: Vec<Vec<DVec2>> = Vec::new();
    // Walk in a deterministic order so results do not depend on hash order.
    let mut starts: Vec<EdgeId> = next.keys().copied().collect();
    starts.sort_unstable_by_key(|e| (e.y, e.x, e.horizontal));
    for s in starts {
        if !next.contains_key(&s) {
            continue;
        }
        let mut poly = Vec::new();
        let mut cur = s;
        while let Some(n) = next.remove(&cur) {
            poly.push(cur.point());
            cur = n;
        }
        if poly.len() >= 3 {
            loops.push(square_corners(&poly));
        }
    }
    // One component means one outer loop: the largest; orient it positive and holes negative.
    if let Some(outer) = (0..loops.len()).max_by(|&i, &j| {
        signed_area(&loops[i])
            .abs()
            .total_cmp(&signed_area(&loops[j]).abs())
    }) {
        loops.swap(0, outer);
        for (k, l) in loops.iter_mut().enumerate() {
            let positive = signed_area(l) > 0.0;
            if positive != (k == 0) {
                l.reverse();
            }
        }
    }
    loops
}

/// Marching squares cuts every pixel corner with a half-pixel diagonal; where two straight runs
/// of at least two pixels meet at a right angle the corner is real, so put it back. Without this,
/// simplification keeps the cut ends and shaves a sliver off every straight side.
fn square_corners(poly: &[DVec2]) -> Vec<DVec2> {
    let n = poly.len();
    let run = |i: usize| {
        let (d0, d1) = (poly[i] - poly[(i + n - 1) % n], poly[(i + 1) % n] - poly[i]);
        d0 == d1 && ((d0.x == 0.0) != (d0.y == 0.0))
    };
    // Start inside a straight run so that no cut wraps around the end of the list.
    let Some(start) = (0..n).find(|&i| run(i)) else {
        return poly.to_vec();
    };
    let poly: Vec<DVec2> = poly[start..]
        .iter()
        .chain(&poly[..start])
        .copied()
        .collect();
    let step = |i: usize| poly[(i + 1) % n] - poly[i % n];
    let axis = |d: DVec2| (d.x == 0.0) != (d.y == 0.0);
    let mut out = Vec::with_capacity(n);
    let mut i = 0;
    while i < n {
        // Steps i-2, i-1 run one way, i is the cut, i+1 and i+2 run at a right angle.
        let (b2, b1, cut, a1, a2) = (
            step(i + n - 2),
            step(i + n - 1),
            step(i),
            step(i + 1),
            step(i + 2),
        );
        if i + 1 < n
            && axis(b1)
            && b1 == b2
            && !axis(cut)
            && axis(a1)
            && a1 == a2
            && b1.dot(a1) == 0.0
        {
            let (p, q) = (poly[i], poly[i + 1]);
            // The corner lies on the line of the run before (through p) and the run after (through q).
            out.push(if b1.x == 0.0 {
                DVec2::new(p.x, q.y)
            } else {
                DVec2::new(q.x, p.y)
            });
            i += 2;
        } else {
            out.push(poly[i]);
            i += 1;
        }
    }
    out
}

/// Douglas–Peucker on an open polyline: keeps both ends and every point farther than `tol`
/// from the simplified line.
pub fn simplify_open(poly: &[DVec2], tol: f64) -> Vec<DVec2> {
    let n = poly.len();
    if n < 3 {
        return poly.to_vec();
    }
    let mut keep = vec![false; n];
    keep[0] = true;
    keep[n - 1] = true;
    let mut stack = vec![(0usize, n - 1)];
    while let Some((i, j)) = stack.pop() {
        if j <= i + 1 {
            continue;
        }
        let (a, b) = (poly[i], poly[j]);
        let mut best = (0.0, i);
        for (k, &p) in poly.iter().enumerate().take(j).skip(i + 1) {
            let d = crate::geom::segment_distance(p, a, b);
            if d > best.0 {
                best = (d, k);
            }
        }
        if best.0 > tol {
            keep[best.1] = true;
            stack.push((i, best.1));
            stack.push((best.1, j));
        }
    }
    poly.iter()
        .zip(&keep)
        .filter(|(_, &k)| k)
        .map(|(p, _)| *p)
        .collect()
}

/// Douglas–Peucker on a closed loop, anchored at point 0 and the point farthest from it.
pub fn simplify_closed(poly: &[DVec2], tol: f64) -> Vec<DVec2> {
    let n = poly.len();
    if n < 4 || tol <= 0.0 {
        return poly.to_vec();
    }
    let far = (1..n)
        .max_by(|&i, &j| {
            poly[i]
                .distance_squared(poly[0])
                .total_cmp(&poly[j].distance_squared(poly[0]))
        })
        .unwrap_or(n / 2);
    let mut first = simplify_open(&poly[..=far], tol);
    let mut second: Vec<DVec2> = poly[far..].to_vec();
    second.push(poly[0]);
    let second = simplify_open(&second, tol);
    first.pop();
    first.extend_from_slice(&second[..second.len() - 1]);
    // Point 0 was kept only as an anchor; drop it if it sits on the line through its neighbours.
    if first.len() > 3 {
        let (a, p, b) = (first[first.len() - 1], first[0], first[1]);
        if crate::geom::segment_distance(p, a, b) <= tol {
            first.remove(0);
        }
    }
    first
}

/// Splits every edge longer than `spacing` into equal pieces no longer than `spacing`.
pub fn resample_closed(poly: &[DVec2], spacing: f64) -> Vec<DVec2> {
    let n = poly.len();
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        let pieces = (a.distance(b) / spacing).ceil().max(1.0) as usize;
        for k in 0..pieces {
            out.push(a.lerp(b, k as f64 / pieces as f64));
        }
    }
    out
}

fn orient(a: DVec2, b: DVec2, c: DVec2) -> f64 {
    (b - a).perp_dot(c - a)
}

fn segments_cross(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> bool {
    let (o1, o2) = (orient(a, b, c), orient(a, b, d));
    let (o3, o4) = (orient(c, d, a), orient(c, d, b));
    if o1 * o2 < 0.0 && o3 * o4 < 0.0 {
        return true;
    }
    // Touching or collinear overlap also breaks the constrained triangulation.
    let on = |p: DVec2, q: DVec2, r: DVec2, o: f64| {
        o == 0.0
            && r.x >= p.x.min(q.x)
            && r.x <= p.x.max(q.x)
            && r.y >= p.y.min(q.y)
            && r.y <= p.y.max(q.y)
    };
    on(a, b, c, o1) || on(a, b, d, o2) || on(c, d, a, o3) || on(c, d, b, o4)
}

/// True if any two edges of the loops cross or touch (edges sharing an endpoint in one loop excepted).
/// A uniform grid keeps this near linear in the number of edges.
pub fn loops_intersect(loops: &[Vec<DVec2>]) -> bool {
    let edges: Vec<(usize, usize, DVec2, DVec2)> = loops
        .iter()
        .enumerate()
        .flat_map(|(li, l)| {
            let n = l.len();
            (0..n).map(move |i| (li, i, l[i], l[(i + 1) % n]))
        })
        .collect();
    if edges.is_empty() {
        return false;
    }
    let mean_len = edges.iter().map(|e| e.2.distance(e.3)).sum::<f64>() / edges.len() as f64;
    let cell = mean_len.max(1e-6) * 2.0;
    let key = |p: DVec2| ((p.x / cell).floor() as i64, (p.y / cell).floor() as i64);
    let mut grid: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
    for (k, e) in edges.iter().enumerate() {
        let (lo, hi) = (e.2.min(e.3), e.2.max(e.3));
        let (k0, k1) = (key(lo), key(hi));
        for gx in k0.0..=k1.0 {
            for gy in k0.1..=k1.1 {
                grid.entry((gx, gy)).or_default().push(k);
            }
        }
    }
    for bucket in grid.values() {
        for (ii, &i) in bucket.iter().enumerate() {
            for &j in &bucket[ii + 1..] {
                let (ei, ej) = (&edges[i], &edges[j]);
                if ei.0 == ej.0 {
                    let n = loops[ei.0].len();
                    if (ei.1 + 1) % n == ej.1 || (ej.1 + 1) % n == ei.1 {
                        continue;
                    }
                }
                if segments_cross(ei.2, ei.3, ej.2, ej.3) {
                    return true;
                }
            }
        }
    }
    false
}

/// The silhouette polygons ready for triangulation: simplified with a tolerance tied to the
/// density, resampled at the density, tiny holes dropped; never self-intersecting.
pub fn silhouette(mask: &Mask, density: f64) -> Vec<Vec<DVec2>> {
    let raw = marching_squares(mask);
    // Holes too small to hold a triangle at this density would only make slivers.
    let min_hole = 0.5 * density * density;
    let raw: Vec<Vec<DVec2>> = raw
        .into_iter()
        .enumerate()
        .filter(|(k, l)| *k == 0 || signed_area(l).abs() >= min_hole)
        .map(|(_, l)| l)
        .collect();
    let mut tol = (density * 0.08).clamp(0.6, 2.0);
    loop {
        let simplified: Vec<Vec<DVec2>> = raw
            .iter()
            .map(|l| resample_closed(&simplify_closed(l, tol), density))
            .filter(|l| l.len() >= 3)
            .collect();
        // Marching-squares loops never cross, so falling back to them always terminates.
        if tol <= 0.0 || !loops_intersect(&simplified) {
            return simplified;
        }
        tol = if tol > 0.3 { tol * 0.5 } else { 0.0 };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn disk(r: f64) -> Mask {
        let s = (2.0 * r + 10.0) as usize;
        let c = s as f64 / 2.0;
        Mask::from_fn(s, s, |x, y| {
            (x as f64 + 0.5 - c).hypot(y as f64 + 0.5 - c) <= r
        })
    }

    #[test]
    fn disk_area_within_one_percent() {
        for r in [20.0, 60.0, 150.0] {
            let loops = marching_squares(&disk(r));
            assert_eq!(loops.len(), 1);
            let a = signed_area(&loops[0]);
            let exact = std::f64::consts::PI * r * r;
            assert!(
                (a - exact).abs() / exact < 0.01,
                "r={r} area={a} exact={exact}"
            );
        }
    }

    #[test]
    fn rectangle_with_hole_gives_two_opposite_loops() {
        let m = Mask::from_fn(50, 40, |x, y| {
            (5..45).contains(&x)
                && (5..35).contains(&y)
                && !((15..30).contains(&x) && (12..25).contains(&y))
        });
        let loops = marching_squares(&m);
        assert_eq!(loops.len(), 2);
        let (a0, a1) = (signed_area(&loops[0]), signed_area(&loops[1]));
        assert!(a0 > 0.0 && a1 < 0.0);
        // Loops run through pixel-border midpoints, cutting each corner by half a pixel.
        // Corners of long straight runs are restored exactly.
        assert!((a0 - 40.0 * 30.0).abs() < 1e-9, "{a0}");
        assert!((a1 + 15.0 * 13.0).abs() < 1e-9, "{a1}");
        assert_eq!((a0 + a1).round() as usize, m.count());
    }

    #[test]
    fn l_shape_is_one_loop_with_six_corners_after_simplify() {
        let m = Mask::from_fn(40, 40, |x, y| {
            (4..14).contains(&x) && (4..36).contains(&y)
                || (4..34).contains(&x) && (26..36).contains(&y)
        });
        let loops = marching_squares(&m);
        assert_eq!(loops.len(), 1);
        let s = simplify_closed(&loops[0], 0.6);
        assert_eq!(s.len(), 6, "{s:?}");
        let area = signed_area(&s);
        assert!((area - m.count() as f64).abs() < 1e-9, "{area}");
        assert!(!loops_intersect(&[s]));
    }

    #[test]
    fn saddle_pixels_make_separate_loops() {
        // Two pixels touching diagonally are two 4-connected pieces.
        let m = Mask::from_fn(4, 4, |x, y| (x, y) == (1, 1) || (x, y) == (2, 2));
        let loops = marching_squares(&m);
        assert_eq!(loops.len(), 2);
        assert!(!loops_intersect(&loops));
    }

    #[test]
    fn resampling_respects_spacing() {
        let sq = vec![
            DVec2::new(0.0, 0.0),
            DVec2::new(100.0, 0.0),
            DVec2::new(100.0, 100.0),
            DVec2::new(0.0, 100.0),
        ];
        let r = resample_closed(&sq, 10.0);
        assert_eq!(r.len(), 40);
        for i in 0..r.len() {
            assert!(r[i].distance(r[(i + 1) % r.len()]) <= 10.0 + 1e-9);
        }
    }

    #[test]
    fn crossing_detected() {
        let bow = vec![
            DVec2::new(0.0, 0.0),
            DVec2::new(10.0, 10.0),
            DVec2::new(10.0, 0.0),
            DVec2::new(0.0, 10.0),
        ];
        assert!(loops_intersect(&[bow]));
    }
}
