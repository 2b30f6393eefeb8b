//! §3.4 Fine tuning after the two stages. A sketch curve reshapes a stretch of silhouette: its
//! ends are the contour vertices nearest the curve's two ends, and every vertex between them keeps
//! its needle's angle to its bone while the needle's length changes to put the vertex on the curve
//! (the vertices inside the limb on that side scale their needles the same way, so the flesh
//! follows its outline). Point dragging moves the vertex nearest the pointer to where it is let go.

use super::Deformer;
use crate::geom::ray_segment;
use crate::rig::{skeleton::to_dvec, BoneFrame, Tune};
use glam::DVec2;

/// One side of one bone: its region and whether the side is to the bone's left.
type Side = (u32, bool);

/// A needle may grow or shrink at most this much in one sketch.
const MAX_RATIO: f64 = 20.0;

impl Deformer {
    /// Applies the gestures in order to `positions` (the deformed shape for bone `frames`).
    pub fn tune(&self, frames: &[BoneFrame], positions: &mut [DVec2], tunes: &[Tune]) {
        for t in tunes {
            match t {
                Tune::Curve(points) => {
                    let curve: Vec<DVec2> = points.iter().map(|&p| to_dvec(p)).collect();
                    self.sketch(frames, positions, &curve);
                }
                Tune::Drag { from, to, radius } => {
                    drag(positions, to_dvec(*from), to_dvec(*to), f64::from(*radius));
                }
            }
        }
    }

    fn sketch(&self, frames: &[BoneFrame], positions: &mut [DVec2], curve: &[DVec2]) {
        let (Some(&first), Some(&last)) = (curve.first(), curve.last()) else {
            return;
        };
        let loops = self.loops();
        // The contour vertex nearest the curve's start, then the one nearest its end on that loop.
        let all = loops.iter().flatten().map(|&v| v as usize);
        let Some(start) = nearest(positions, all, first) else {
            return;
        };
        let Some(l) = loops.iter().find(|l| l.contains(&(start as u32))) else {
            return;
        };
        let Some(end) = nearest(positions, l.iter().map(|&v| v as usize), last) else {
            return;
        };
        let segment = shorter_run(l, start as u32, end as u32);
        let region = &self.decomposition().region;
        // Each segment vertex: its needle (origin on the posed bone line, unit direction) and the
        // ratio of the new needle length to the old, where the needle's ray meets the curve.
        let needle = |v: usize| {
            let f = &frames[region[v] as usize];
            let origin = f.origin + f.dir * (positions[v] - f.origin).dot(f.dir);
            let d = positions[v] - origin;
            (origin, d.length(), d.try_normalize())
        };
        let mut ratios: Vec<Option<f64>> = segment
            .iter()
            .map(|&v| {
                let (origin, length, dir) = needle(v as usize);
                let dir = dir?;
                let hit = ray_hit(origin, dir, length, curve)?;
                (length > 1e-9).then(|| (hit / length).clamp(1.0 / MAX_RATIO, MAX_RATIO))
            })
            .collect();
        fill_gaps(&mut ratios);
        // Per region and side of its bone: (along, ratio) samples, sorted by along.
        let mut samples: Vec<(Side, Vec<(f64, f64)>)> = Vec::new();
        for (&v, r) in segment.iter().zip(&ratios) {
            let Some(r) = *r else { continue };
            let v = v as usize;
            let b = region[v];
            let (along, across) = frames[b as usize].local(positions[v]);
            let key = (b, across >= 0.0);
            match samples.iter_mut().find(|(k, _)| *k == key) {
                Some((_, s)) => s.push((along, r)),
                None => samples.push((key, vec![(along, r)])),
            }
        }
        for (_, s) in &mut samples {
            s.sort_by(|a, b| a.0.total_cmp(&b.0));
        }
        for (v, p) in positions.iter_mut().enumerate() {
            let b = region[v];
            let f = &frames[b as usize];
            let (along, across) = f.local(*p);
            let Some((_, s)) = samples.iter().find(|(k, _)| *k == (b, across >= 0.0)) else {
                continue;
            };
            // Only the flesh beside the reshaped stretch follows it.
            let (lo, hi) = (s[0].0, s[s.len() - 1].0);
            if along < lo || along > hi {
                continue;
            }
            let ratio = interpolate(s, along);
            let moved = f.point(along, across * ratio);
            if moved.is_finite() {
                *p = moved;
            }
        }
    }
}

/// The vertex nearest `from` moves to `to`; vertices within `radius` of it move by the same offset
/// scaled by (1 − (d/r)²)², which is 1 at the grabbed vertex and flat at the rim.
fn drag(positions: &mut [DVec2], from: DVec2, to: DVec2, radius: f64) {
    let Some(v) = nearest(positions, 0..positions.len(), from) else {
        return;
    };
    let centre = positions[v];
    let offset = to - centre;
    if radius > 0.0 {
        for p in positions.iter_mut() {
            let q = p.distance(centre) / radius;
            if q < 1.0 {
                let w = (1.0 - q * q).powi(2);
                *p += offset * w;
            }
        }
    }
    positions[v] = to;
}

/// The vertex among `candidates` nearest `p`.
fn nearest(
    positions: &[DVec2],
    candidates: impl Iterator<Item = usize>,
    p: DVec2,
) -> Option<usize> {
    candidates.min_by(|&a, &b| {
        positions[a]
            .distance_squared(p)
            .total_cmp(&positions[b].distance_squared(p))
    })
}

/// The vertices of closed loop `l` from `a` to `b` the shorter way round, both included.
fn shorter_run(l: &[u32], a: u32, b: u32) -> Vec<u32> {
    let n = l.len();
    let (Some(i), Some(j)) = (
        l.iter().position(|&v| v == a),
        l.iter().position(|&v| v == b),
    ) else {
        return Vec::new();
    };
    let forward = (j + n - i) % n;
    if forward <= n - forward {
        (0..=forward).map(|k| l[(i + k) % n]).collect()
    } else {
        (0..=n - forward).map(|k| l[(i + n - k) % n]).collect()
    }
}

/// Distance along the ray `origin + s·dir` (s > 0) to the curve crossing nearest `near`.
fn ray_hit(origin: DVec2, dir: DVec2, near: f64, curve: &[DVec2]) -> Option<f64> {
    curve
        .windows(2)
        .filter_map(|w| ray_segment(origin, dir, w[0], w[1]))
        .min_by(|a, b| (a - near).abs().total_cmp(&(b - near).abs()))
}

/// Vertices whose needle missed the curve take the ratio interpolated between their neighbours
/// along the segment (or the nearest one's at the ends).
fn fill_gaps(r: &mut [Option<f64>]) {
    let known: Vec<usize> = (0..r.len()).filter(|&k| r[k].is_some()).collect();
    let (Some(&first), Some(&last)) = (known.first(), known.last()) else {
        return;
    };
    for k in 0..r.len() {
        if r[k].is_some() {
            continue;
        }
        r[k] = if k < first {
            r[first]
        } else if k > last {
            r[last]
        } else {
            let hi = known.partition_point(|&i| i < k);
            let (i, j) = (known[hi - 1], known[hi]);
            let (a, b) = (r[i].unwrap_or(1.0), r[j].unwrap_or(1.0));
            Some(a + (b - a) * (k - i) as f64 / (j - i) as f64)
        };
    }
}

/// Piecewise-linear interpolation of sorted (x, y) samples at `x`.
fn interpolate(s: &[(f64, f64)], x: f64) -> f64 {
    let k = s.partition_point(|p| p.0 < x);
    if k == 0 {
        return s[0].1;
    }
    if k >= s.len() {
        return s[s.len() - 1].1;
    }
    let ((x0, y0), (x1, y1)) = (s[k - 1], s[k]);
    if x1 - x0 < 1e-12 {
        y1
    } else {
        y0 + (y1 - y0) * (x - x0) / (x1 - x0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_drag_with_a_radius_moves_the_neighbourhood_smoothly() {
        let mut p: Vec<DVec2> = (0..11).map(|k| DVec2::new(k as f64, 0.0)).collect();
        drag(&mut p, DVec2::new(5.1, 0.0), DVec2::new(5.0, 4.0), 4.0);
        assert_eq!(p[5], DVec2::new(5.0, 4.0));
        // Symmetric, decreasing away from the grab, untouched at and past the radius.
        assert!((p[4].y - p[6].y).abs() < 1e-12);
        assert!(p[4].y < 4.0 && p[3].y < p[4].y && p[3].y > 0.0);
        assert_eq!(p[1].y, 0.0);
        assert_eq!(p[9].y, 0.0);
        let mut q: Vec<DVec2> = (0..11).map(|k| DVec2::new(k as f64, 0.0)).collect();
        drag(&mut q, DVec2::new(5.0, 0.0), DVec2::new(5.0, 4.0), 0.0);
        assert_eq!(q.iter().filter(|v| v.y != 0.0).count(), 1);
    }

    #[test]
    fn runs_go_the_shorter_way_round() {
        let l = [0, 1, 2, 3, 4, 5, 6, 7];
        assert_eq!(shorter_run(&l, 1, 3), vec![1, 2, 3]);
        assert_eq!(shorter_run(&l, 1, 7), vec![1, 0, 7]);
    }

    #[test]
    fn rays_meet_the_curve_and_gaps_fill() {
        let curve = [DVec2::new(-5.0, 3.0), DVec2::new(5.0, 3.0)];
        let hit = ray_hit(DVec2::ZERO, DVec2::Y, 2.0, &curve);
        assert!((hit.unwrap_or(0.0) - 3.0).abs() < 1e-12);
        assert!(ray_hit(DVec2::ZERO, -DVec2::Y, 2.0, &curve).is_none());
        let mut r = vec![None, Some(1.0), None, Some(2.0), None];
        fill_gaps(&mut r);
        assert_eq!(
            r,
            vec![Some(1.0), Some(1.0), Some(1.5), Some(2.0), Some(2.0)]
        );
    }
}
