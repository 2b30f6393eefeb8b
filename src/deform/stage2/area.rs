//! §3.3.3 Keeping the area during Stage 2 (the needles' promise of §3.3.2): the area a joint
//! area's triangles cover, and the projection of each global solution onto the linearised area
//! constraint in the system's metric. Each joint area holds its own area, so a joint that loses
//! some cannot make it up by bulging another one far away.

use super::*;

impl JointSolver {
    /// Whether moving the unknowns can change the area at all: only silhouette vertices do.
    pub(super) fn moves_area(&self) -> bool {
        !self.contour_nbrs.is_empty()
    }

    /// The area the triangles this solver moves cover at `x`, a crossed triangle counting
    /// against it (as it does in the area the silhouette encloses), and its gradient with respect
    /// to the unknowns, written into `grad` (x, y interleaved per unknown).
    pub(super) fn area_gradient(&self, x: &[DVec2], grad: &mut [f64]) -> f64 {
        grad.fill(0.0);
        let mut area = 0.0;
        let moving = self.tri_vertices.iter().zip(&self.tri_unknowns);
        for ((t, us), &sign) in moving.zip(&self.tri_sign) {
            let (a, b, c) = (x[t[0] as usize], x[t[1] as usize], x[t[2] as usize]);
            area += 0.5 * sign * (b - a).perp_dot(c - a);
            // The (doubled) area's gradient at each corner: the opposite side turned a right
            // angle.
            for (&u, d) in us.iter().zip([b - c, c - a, a - b]) {
                if u != u32::MAX {
                    grad[2 * u as usize] += 0.5 * sign * d.y;
                    grad[2 * u as usize + 1] -= 0.5 * sign * d.x;
                }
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
