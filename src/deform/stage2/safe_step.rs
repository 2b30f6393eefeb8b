//! §3.3.3 Steps that never fold the mesh: each step is cut back vertex by vertex wherever a
//! triangle would flip or be squeezed too far, folds are counted against the rest orientation, and
//! a fold the iterations settle into is relaxed towards its neighbours and solved again.

use super::*;

/// Buffers a flip-safe step reuses from one iteration to the next.
#[derive(Default)]
pub(super) struct StepScratch {
    least: Vec<f64>,
    bad: Vec<usize>,
    around: Vec<usize>,
    cut_in: Vec<u32>,
    listed_in: Vec<u32>,
}

impl JointSolver {
    /// Moves the unknowns of `x` by `step` (both `step` and `share` by unknown number), each
    /// vertex as far as keeps every triangle that is upright at `x` upright: the vertices of a
    /// triangle that would flip or nearly flip have their share of the step halved until none
    /// does (all shares at 0 is the old, valid state). Returns the longest move.
    pub(super) fn safe_move(
        &self,
        x: &mut [DVec2],
        step: &mut [DVec2],
        share: &mut [f64],
        scratch: &mut StepScratch,
    ) -> f64 {
        share.fill(1.0);
        let StepScratch {
            least,
            bad,
            around,
            cut_in,
            listed_in,
        } = scratch;
        // Where triangle `k` would be with these shares of the step, as its upright doubled area.
        let after = |k: usize, share: &[f64]| {
            let (t, us) = (&self.tri_vertices[k], &self.tri_unknowns[k]);
            let at = |i: usize| {
                let p = x[t[i] as usize];
                match us[i] {
                    u32::MAX => p,
                    u => p + step[u as usize] * share[u as usize],
                }
            };
            let a = at(0);
            (at(1) - a).perp_dot(at(2) - a) * self.tri_sign[k]
        };
        // The least (doubled, upright) area each triangle may keep after the step: shrinking to
        // a fiftieth in one step is as far as a triangle may go, and below 1% of its rest area it
        // may not shrink further at all, so that repeated squeezes cannot wear it down to
        // nothing. A triangle already crossed is not held (it may only come upright).
        least.clear();
        bad.clear();
        for k in 0..self.tri_vertices.len() {
            let before = self.upright(k, x);
            let floor = if before > 0.0 {
                (0.02 * before).max(before.min(self.tri_floor[k]))
            } else {
                f64::NEG_INFINITY
            };
            least.push(floor);
            if after(k, share) < floor {
                bad.push(k);
            }
        }
        // The round that last cut each unknown and last listed each triangle, so each is handled
        // once a round (cheaper than sorting and deduplicating the lists).
        cut_in.clear();
        cut_in.resize(self.unknowns.len(), 0);
        listed_in.clear();
        listed_in.resize(self.tri_vertices.len(), 0);
        // Halving a dozen times, then zeroing: each round after that stops at least one more
        // vertex, so the loop ends, at worst with every vertex back where it was.
        let mut pass = 0u32;
        while !bad.is_empty() {
            pass += 1;
            // Cut the shares of the offending triangles' vertices, then check again only the
            // triangles around the vertices that changed.
            around.clear();
            for &k in bad.iter() {
                for &u in &self.tri_unknowns[k] {
                    if u == u32::MAX || share[u as usize] <= 0.0 || cut_in[u as usize] == pass {
                        continue;
                    }
                    let s = &mut share[u as usize];
                    cut_in[u as usize] = pass;
                    *s = if pass < 12 && *s > 1e-3 {
                        *s * 0.5
                    } else {
                        0.0
                    };
                    for &t in self.vtri.row(u as usize) {
                        if listed_in[t as usize] != pass {
                            listed_in[t as usize] = pass;
                            around.push(t as usize);
                        }
                    }
                }
            }
            bad.clear();
            bad.extend(
                around
                    .iter()
                    .copied()
                    .filter(|&k| after(k, share) < least[k]),
            );
        }
        let mut moved = 0.0f64;
        for (k, &v) in self.unknowns.iter().enumerate() {
            let d = step[k] * share[k];
            moved = moved.max(d.length());
            x[v as usize] += d;
        }
        moved
    }

    /// Twice the area of moving triangle `k` at `x`, positive while it keeps its rest orientation.
    pub(super) fn upright(&self, k: usize, x: &[DVec2]) -> f64 {
        doubled_area(&self.tri_vertices[k], x) * self.tri_sign[k]
    }

    /// Flipped triangles among those Stage 2 moves (flat or not-a-number ones too).
    pub fn inverted(&self, x: &[DVec2]) -> usize {
        (0..self.tri_vertices.len())
            .filter(|&k| !stands(self.upright(k, x)))
            .count()
    }

    pub(super) fn untangle(&self, x: &mut [DVec2]) {
        let mut free: Vec<u32> = Vec::new();
        for (k, t) in self.tri_vertices.iter().enumerate() {
            if !stands(self.upright(k, x)) {
                for &v in t {
                    free.push(v);
                    free.extend(self.neighbours(v));
                }
            }
        }
        // Two rings: a fold is wider than the triangles that show it.
        let ring: Vec<u32> = free
            .iter()
            .flat_map(|&v| self.neighbours(v).iter().copied())
            .collect();
        free.extend(ring);
        free.sort_unstable();
        free.dedup();
        free.retain(|&v| self.unknown_of[v as usize] != u32::MAX);
        for _ in 0..UNTANGLE_SWEEPS {
            for &v in &free {
                // Silhouette vertices relax along the contour, the others within the mesh.
                if let Some(&(p, q)) = self.contour_nbrs.get(&v) {
                    x[v as usize] = (x[p as usize] + x[q as usize]) * 0.5;
                    continue;
                }
                let nb = self.neighbours(v);
                if !nb.is_empty() {
                    x[v as usize] =
                        nb.iter().map(|&u| x[u as usize]).sum::<DVec2>() / nb.len() as f64;
                }
            }
        }
    }
}
