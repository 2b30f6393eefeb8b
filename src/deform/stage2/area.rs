//! §3.3.3 Keeping the area during Stage 2 (the needles' promise of §3.3.2): the area a joint
//! area's triangles cover, and the projection of each global solution onto the linearised area
//! constraint in the system's metric. Each joint area holds its own area, so a joint that loses
//! some cannot make it up by bulging another one far away.

use super::*;

/// M⁻¹ times the area gradient of a recent iteration, and how many iterations ago it was solved.
pub(super) struct AreaSolve {
    solved: Mat<f64>,
    age: usize,
}

/// How many iterations one solved M⁻¹g serves the area constraint.
impl AreaSolve {
    pub(super) fn new(n: usize) -> Self {
        AreaSolve {
            solved: Mat::<f64>::zeros(n, 1),
            age: 0,
        }
    }
}

pub(super) const AREA_REUSE: usize = 4;

impl JointSolver {
    /// The area the triangles this solver moves cover at `x`, a crossed triangle counting
    /// against it (as it does in the area the silhouette encloses).
    pub(super) fn moving_area(&self, x: &[DVec2]) -> f64 {
        0.5 * (0..self.tri_vertices.len())
            .map(|k| self.upright(k, x))
            .sum::<f64>()
    }

    /// Moves the global step's solution `y` (in `rhs`) to the nearest point, in the system's own
    /// metric, where the moving triangles' area, linearised at `x`, is `target`: with g the
    /// area's gradient, y + λ·M⁻¹g for the λ that meets it. The gradient is nonzero only at
    /// silhouette vertices: an inner vertex moving within its triangles leaves their total as it
    /// is. The matrix stays the factorised one; the price is one more pair of triangular solves
    /// every `AREA_REUSE` iterations.
    pub(super) fn keep_area(
        &self,
        llt: &faer::sparse::linalg::solvers::Llt<usize, f64>,
        x: &[DVec2],
        target: f64,
        rhs: &mut Mat<f64>,
        grad: &mut Mat<f64>,
        cache: &mut AreaSolve,
    ) {
        if self.contour_nbrs.is_empty() {
            // No silhouette vertex moves, so the area cannot change.
            return;
        }
        grad.fill(0.0);
        for (t, &sign) in self.tri_vertices.iter().zip(&self.tri_sign) {
            let [a, b, c] = t.map(|v| x[v as usize]);
            // The (doubled) area's gradient at each corner: the opposite side turned a right
            // angle.
            for (v, g) in t.iter().zip([b - c, c - a, a - b]) {
                let u = self.unknown_of[*v as usize];
                if u != u32::MAX {
                    grad[(2 * u as usize, 0)] += 0.5 * sign * g.y;
                    grad[(2 * u as usize + 1, 0)] -= 0.5 * sign * g.x;
                }
            }
        }
        let mut predicted = self.moving_area(x);
        for (k, &v) in self.unknowns.iter().enumerate() {
            let d = DVec2::new(rhs[(2 * k, 0)], rhs[(2 * k + 1, 0)]) - x[v as usize];
            predicted += grad[(2 * k, 0)] * d.x + grad[(2 * k + 1, 0)] * d.y;
        }
        // M⁻¹g changes little from one iteration to the next, so it is solved afresh only every
        // few; λ always uses the current g, so the linearised area is met exactly either way.
        let dot =
            |a: &Mat<f64>, b: &Mat<f64>| (0..a.nrows()).map(|i| a[(i, 0)] * b[(i, 0)]).sum::<f64>();
        let mut curvature = dot(grad, &cache.solved);
        if cache.age == 0 || cache.age >= AREA_REUSE || curvature <= 1e-12 {
            cache.solved.copy_from(&*grad);
            llt.solve_in_place(cache.solved.as_mut());
            cache.age = 0;
            curvature = dot(grad, &cache.solved);
        }
        cache.age += 1;
        if curvature > 1e-12 && (target - predicted).is_finite() {
            let lambda = (target - predicted) / curvature;
            for i in 0..rhs.nrows() {
                rhs[(i, 0)] += lambda * cache.solved[(i, 0)];
            }
        }
    }
}
