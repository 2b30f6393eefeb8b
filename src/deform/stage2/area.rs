//! §3.3.3 Keeping the area during Stage 2 (the needles' promise of §3.3.2): the area the
//! silhouette encloses, and the projection of each global solution onto the linearised area
//! constraint in the system's metric.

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

/// The signed area the closed loops enclose at `x` (shoelace formula).
pub(super) fn enclosed(loops: &[Vec<u32>], x: &[DVec2]) -> f64 {
    loops
        .iter()
        .map(|l| {
            (0..l.len())
                .map(|k| x[l[k] as usize].perp_dot(x[l[(k + 1) % l.len()] as usize]))
                .sum::<f64>()
        })
        .sum::<f64>()
        * 0.5
}

impl JointSolver {
    /// Moves the global step's solution `y` (in `rhs`) to the nearest point, in the system's own
    /// metric, where the enclosed area, linearised at `x`, is `target`: with g the area's
    /// gradient, y + λ·M⁻¹g for the λ that meets it. The matrix stays the factorised one; the
    /// price is one more pair of triangular solves every `AREA_REUSE` iterations.
    pub(super) fn keep_area(
        &self,
        llt: &faer::sparse::linalg::solvers::Llt<usize, f64>,
        x: &[DVec2],
        target: f64,
        rhs: &mut Mat<f64>,
        grad: &mut Mat<f64>,
        cache: &mut AreaSolve,
    ) {
        grad.fill(0.0);
        let any = !self.contour.is_empty();
        for &(u, p, q) in &self.contour {
            let u = u as usize;
            let (p, q) = (x[p as usize], x[q as usize]);
            grad[(2 * u, 0)] = 0.5 * self.loop_sign * (q.y - p.y);
            grad[(2 * u + 1, 0)] = 0.5 * self.loop_sign * (p.x - q.x);
        }
        if !any {
            return;
        }
        let mut predicted = self.loop_sign * enclosed(&self.loops, x);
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
