//! §3.3.3 Keeping the area during Stage 2 (the needles' promise of §3.3.2): the area a joint
//! area's triangles cover, and the projection of each global solution onto the linearised area
//! constraint in the system's metric. Each joint area holds its own area, so a joint that loses
//! some cannot make it up by bulging another one far away.

use super::*;

/// One edge of a joint area's rim: its ends, their unknown numbers (`u32::MAX` where fixed), and
/// its weight in the (undoubled) shoelace sum.
pub(super) struct RimEdge {
    ends: [u32; 2],
    unknowns: [u32; 2],
    weight: f64,
}

impl JointSolver {
    /// Whether moving the unknowns can change the area at all: only silhouette vertices do.
    pub(super) fn moves_area(&self) -> bool {
        !self.contour_nbrs.is_empty()
    }

    /// The outline of the triangles this solver moves, for their area: each edge with its
    /// weight, the sum over the moving triangles on it of their rest orientation times the way
    /// they run along it. Inside the joint area two triangles cancel on every edge, so only its
    /// rim is left (silhouette edges and the edges to fixed vertices): the area is the shoelace
    /// sum over the rim, and only silhouette unknowns are on it, so each iteration reads a few
    /// edges per silhouette vertex instead of every moving triangle.
    pub(super) fn rim_of(
        triangles: &[[u32; 3]],
        signs: &[f64],
        unknown_of: &[u32],
    ) -> Vec<RimEdge> {
        let mut weight: HashMap<(u32, u32), f64> = HashMap::new();
        for (t, &sign) in triangles.iter().zip(signs) {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                let (key, way) = if a < b { ((a, b), 1.0) } else { ((b, a), -1.0) };
                *weight.entry(key).or_insert(0.0) += 0.5 * sign * way;
            }
        }
        let mut rim: Vec<RimEdge> = weight
            .into_iter()
            .filter(|&(_, w)| w != 0.0)
            .map(|((a, b), weight)| RimEdge {
                ends: [a, b],
                unknowns: [unknown_of[a as usize], unknown_of[b as usize]],
                weight,
            })
            .collect();
        // A fixed order, so the sum comes out the same on every run.
        rim.sort_unstable_by_key(|e| e.ends);
        rim
    }

    /// The area the triangles this solver moves cover at `x`, a crossed triangle counting
    /// against it (as it does in the area the silhouette encloses), and its gradient with respect
    /// to the unknowns, written into `grad` (x, y interleaved per unknown).
    pub(super) fn area_gradient(&self, x: &[DVec2], grad: &mut [f64]) -> f64 {
        grad.fill(0.0);
        let mut area = 0.0;
        for e in &self.rim {
            let (a, b) = (x[e.ends[0] as usize], x[e.ends[1] as usize]);
            area += e.weight * a.perp_dot(b);
            // a × b changes with a as b turned back a right angle, and with b as a turned on.
            let [ua, ub] = e.unknowns;
            if ua != u32::MAX {
                grad[2 * ua as usize] += e.weight * b.y;
                grad[2 * ua as usize + 1] -= e.weight * b.x;
            }
            if ub != u32::MAX {
                grad[2 * ub as usize] -= e.weight * a.y;
                grad[2 * ub as usize + 1] += e.weight * a.x;
            }
        }
        area
    }

    /// Moves the global step's solution y (column 0 of `solved`) to the nearest point, in the
    /// system's own metric, where the moving triangles' area, linearised at `x`, is `target`:
    /// with g the area's gradient there (`grad`, and `area` the area at `x`), y + λ·M⁻¹g for the λ
    /// that meets it. M⁻¹g is column 1 of `solved`: the global step solves it with y, one pass of
    /// the triangular solves for both, so the matrix stays the factorised one.
    pub(super) fn project_area(
        &self,
        x: &[DVec2],
        target: f64,
        area: f64,
        grad: &[f64],
        solved: &mut Mat<f64>,
    ) {
        if solved.ncols() < 2 {
            return;
        }
        let mut predicted = area;
        let mut curvature = 0.0;
        for (k, &v) in self.unknowns.iter().enumerate() {
            let p = x[v as usize];
            let (gx, gy) = (grad[2 * k], grad[2 * k + 1]);
            predicted += gx * (solved[(2 * k, 0)] - p.x) + gy * (solved[(2 * k + 1, 0)] - p.y);
            curvature += gx * solved[(2 * k, 1)] + gy * solved[(2 * k + 1, 1)];
        }
        if curvature > 1e-12 && (target - predicted).is_finite() {
            let lambda = (target - predicted) / curvature;
            for i in 0..solved.nrows() {
                let step = lambda * solved[(i, 1)];
                solved[(i, 0)] += step;
            }
        }
    }
}
