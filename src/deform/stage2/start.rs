//! §3.3.3 A starting shape for Stage 2: a smooth rotation field over the joint area (bone angles
//! interpolated harmonically), applied to the target edges and solved once.

use super::*;

impl JointSolver {
    /// A starting shape from a smooth field of rotations: `turn` gives every vertex its bone's
    /// rotation (radians, unwrapped along the bone tree); the unknowns take the harmonic
    /// interpolation of their fixed neighbours' turns, each target edge is rotated by the mean turn
    /// of its ends, and one global step places the unknowns. Rotations that change gradually
    /// across a joint describe a bend without the crossed triangles of Stage 1.
    pub fn field_start(&self, stage1: &[DVec2], targets: &[DVec2], turn: &[f64]) -> Vec<DVec2> {
        let mut x = stage1.to_vec();
        let (Some(llt), Some(field)) = (&self.llt, &self.field_llt) else {
            return x;
        };
        let n = self.unknowns.len();
        let mut theta = turn.to_vec();
        let mut rhs = Mat::<f64>::zeros(n, 1);
        for (k, &v) in self.unknowns.iter().enumerate() {
            rhs[(k, 0)] = ANCHOR * turn[v as usize]
                + self
                    .neighbours(v)
                    .iter()
                    .filter(|&&u| self.unknown_of[u as usize] == u32::MAX)
                    .map(|&u| turn[u as usize])
                    .sum::<f64>();
        }
        field.solve_in_place(rhs.as_mut());
        for (k, &v) in self.unknowns.iter().enumerate() {
            theta[v as usize] = rhs[(k, 0)];
        }
        let dirs: Vec<DVec2> = self
            .edges
            .iter()
            .zip(targets)
            .map(|(&(i, j), t)| {
                let a = 0.5 * (theta[i as usize] + theta[j as usize]);
                DVec2::from_angle(a).rotate(t.normalize_or_zero())
            })
            .collect();
        let lengths: Vec<f64> = targets.iter().map(|t| t.length()).collect();
        let mut out = Mat::<f64>::zeros(2 * n, 1);
        if self.global_step(llt, &self.base(stage1), &dirs, &lengths, &mut out) {
            for (k, &v) in self.unknowns.iter().enumerate() {
                let p = DVec2::new(out[(2 * k, 0)], out[(2 * k + 1, 0)]);
                if p.is_finite() {
                    x[v as usize] = p;
                }
            }
        }
        x
    }
}
