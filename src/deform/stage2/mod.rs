//! §3.3.3 Stage 2, nonlinear deformation in the joint areas: the joint-area vertices are the
//! unknowns, everything else stays where Stage 1 put it. The energy is
//! `w1·Σ‖RSI Laplacian residual‖² + w2·Σ(|edge| − target)²`. The RSI Laplacian term is linear once
//! its two coefficients come from the rest shape; the edge term is solved in constant-matrix
//! Gauss–Newton form (edge vector minus target length times a unit direction), so the normal
//! matrix depends only on the rig and the mesh. It is factorised once (faer sparse Cholesky) and
//! every iteration is a right-hand side and two triangular solves.
//!
//! While some triangle is crossed, the unit direction of each edge comes from the rotation that
//! best fits its triangles' current shape to their target shape (as in as-rigid-as-possible
//! solvers) rather than from the edge alone: Stage 1 leaves crossed triangles on the inside of a
//! bent joint, and an edge's own direction would keep them crossed, while a fitted rotation always
//! describes an upright triangle. Once every triangle is upright, each edge takes its own
//! direction: the global step then minimises a majoriser of the edge term, and the energy falls
//! faster (on the sample's bent arm, 15 iterations to an energy of 366 instead of 21 to 394; on
//! the slender limb, 890 instead of 978).
//! The iterations start from a fold-free guess (see `blend`), and every step is cut back vertex
//! by vertex wherever it would flip a triangle, so they never add a fold. Each global solution is
//! also moved onto the linearised area constraint (with the same factor: the area gradient is a
//! second right-hand side of the same pair of triangular solves), which keeps the area Stage 1
//! means to give the joint area's triangles. Each joint area (a connected group of unknowns) is a solver of its own: they share
//! no edge, so each converges and keeps its area apart. If a fold is left anyway, the iterations
//! are re-run without the area constraint and then with the folded neighbourhood relaxed; the
//! best of Stage 1 and every settled state (fewest flipped triangles, then lowest energy) is
//! returned.
//!
//! Edges between two parts that only touch in the picture (an arm drawn against the body, see
//! `rig::touching`) are left out of the edge term, and the triangles on them out of the area
//! held: pulling them back to length bent the arm, the shoulders and the neck out of shape (a
//! robot raising its arms had its neck drawn to a spike), and holding their area squeezed the
//! torso to make up for their stretch.
//!
//! The parts: `system` (the rows, the normal matrix and its factorisation, the energy, fitted
//! directions, one global solve), `area` (the area constraint), `safe_step` (steps that never
//! fold, fold counting and untangling), `start` (the rotation-field start); this file holds the
//! solver's data and the iteration that ties them together.

mod area;
mod safe_step;
mod start;
mod system;

use safe_step::StepScratch;

use super::{doubled_area, stands, DeformError};
use faer::linalg::solvers::Solve;
use faer::sparse::{SparseColMat, Triplet};
use faer::{Mat, Side};
use glam::DVec2;
use std::collections::HashMap;

/// Pulls every unknown weakly towards its Stage 1 position so the system is positive definite
/// even for a joint area that touches no fixed vertex.
const ANCHOR: f64 = 1e-6;
/// How often a fold left by the iterations is relaxed and re-solved, and how many smoothing
/// sweeps each relaxation makes.
const UNTANGLE_ROUNDS: usize = 8;
const UNTANGLE_SWEEPS: usize = 8;
/// The iterations have settled when no vertex moves more than this (pixels) in one: far below
/// what can be seen.
const MIN_MOVE: f64 = 0.02;
/// Iterations in a row without a real improvement after which they stop while some triangle is
/// still crossed (untangling can stall and then go on). Once all are upright one is enough: each
/// global step then minimises a majoriser of the energy, so an iteration that does not lower it
/// means the area projection and the flip-safe cut are holding it where it is (on the slender
/// limb, 7 iterations instead of 9 to the same energy; over 150 random poses of it, 24% fewer
/// iterations for 0.05% more energy).
const STALL: usize = 3;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stage2Params {
    /// Weight of the RSI Laplacian (silhouette shape) term; normalised with `w_edge` to sum to 1.
    pub w_laplacian: f64,
    /// Weight of the edge-length (local area) term.
    pub w_edge: f64,
    pub max_iterations: usize,
    /// Stop a joint area's iterations when one lowers the pose's energy by less than this fraction
    /// of it.
    pub tolerance: f64,
    /// Relax and re-solve folds the iterations settle into (off only to time bare iterations).
    pub untangle: bool,
    /// Keep the area the joint area's triangles cover at their rest area (which the needles keep
    /// region by region): squeezing the inside of a bend then bulges the joint instead of losing
    /// area.
    pub keep_area: bool,
}

impl Default for Stage2Params {
    fn default() -> Self {
        Stage2Params {
            w_laplacian: 0.5,
            w_edge: 0.5,
            max_iterations: 100,
            tolerance: 1e-3,
            untangle: true,
            keep_area: true,
        }
    }
}

#[derive(Clone, Debug)]
pub struct Stage2Result {
    /// Positions of all vertices.
    pub positions: Vec<DVec2>,
    /// The most iterations any joint area took (they are solved one after another).
    pub iterations: usize,
    pub converged: bool,
    /// Energy of the Stage 1 positions and of the result (never higher).
    pub energy_stage1: f64,
    pub energy: f64,
    /// The vertices this pose solved for, and those of them off the silhouette.
    pub unknowns: usize,
    pub joint_vertices: usize,
    /// Triangles left inverted: those the joint areas move, counted by their solvers, and the
    /// few no joint area moves that Stage 1 carries piecewise (across a bone's end). Every other
    /// triangle lies in one piece of one region, which Stage 1 only turns and scales by positive
    /// factors, so it stays upright; the property tests check the count against the whole mesh.
    pub inverted: usize,
}

impl Stage2Result {
    /// Stage 1 as it is, when there was nothing Stage 2 could solve (`inverted` counted by the
    /// caller over the whole mesh: no joint area says which triangles Stage 1 folded).
    pub fn unsolved(stage1: &[DVec2], inverted: usize) -> Self {
        Stage2Result {
            positions: stage1.to_vec(),
            iterations: 0,
            converged: true,
            energy_stage1: f64::NAN,
            energy: f64::NAN,
            unknowns: 0,
            joint_vertices: 0,
            inverted,
        }
    }
}

/// How one joint area's solve went (its positions are written in place).
#[derive(Clone, Copy, Debug)]
pub struct Solved {
    pub iterations: usize,
    pub converged: bool,
    pub energy_stage1: f64,
    pub energy: f64,
    /// Its moving triangles left inverted.
    pub inverted: usize,
}

/// The factorised problem of one joint area (a connected set of unknowns) on one mesh.
pub struct JointSolver {
    /// Unknown index of each vertex, or `u32::MAX` if the vertex is fixed.
    unknown_of: Vec<u32>,
    unknowns: Vec<u32>,
    /// Edges with at least one unknown end: (i, j).
    edges: Vec<(u32, u32)>,
    /// Triangles with an unknown vertex, as their three edges: (edge, +1 if it runs a→b in the
    /// triangle's order, −1 if reversed).
    triangles: Vec<[(u32, f64); 3]>,
    /// The same triangles by vertex, with the sign of their rest orientation.
    tri_vertices: Vec<[u32; 3]>,
    /// Their vertices' unknown numbers (`u32::MAX` where fixed), so a step reads them directly.
    tri_unknowns: Vec<[u32; 3]>,
    tri_sign: Vec<f64>,
    /// The smallest (doubled) area a step may squeeze each of them to: 1% of its rest area.
    tri_floor: Vec<f64>,
    /// Neighbours of each unknown (rows by unknown number), and the moving triangles around it.
    nbr: crate::mesh_index::Rows,
    vtri: crate::mesh_index::Rows,
    /// The rim of the moving triangles whose area is held, for the area they cover, and those
    /// triangles.
    rim: Vec<area::RimEdge>,
    held: Vec<[u32; 3]>,
    /// Neighbours along the silhouette of each silhouette vertex Stage 2 moves.
    contour_nbrs: HashMap<u32, (u32, u32)>,
    /// RSI Laplacian rows (target 0), entries `lap_start[r]..lap_start[r + 1]` of `lap_entries`:
    /// (vertex, coordinate, coefficient, unknown variable or `u32::MAX` if the vertex is fixed).
    lap_start: Vec<u32>,
    lap_entries: Vec<(u32, u8, f64, u32)>,
    /// The unknown number of each edge's ends (`u32::MAX` where fixed).
    edge_unknowns: Vec<(u32, u32)>,
    llt: Option<faer::sparse::linalg::solvers::Llt<usize, f64>>,
    /// The graph Laplacian over the unknowns (one scalar per vertex), for smooth rotation fields.
    field_llt: Option<faer::sparse::linalg::solvers::Llt<usize, f64>>,
    w_lap: f64,
    w_edge: f64,
    params: Stage2Params,
}

/// What one solve aims at: the Stage 1 positions (where the fixed vertices stay), the target edge
/// vectors, and the fixed vertices' share of the right-hand side.
#[derive(Clone, Copy)]
struct Goal<'a> {
    stage1: &'a [DVec2],
    targets: &'a [DVec2],
    base: &'a [f64],
    /// The area the joint area's triangles are held at.
    area: f64,
    /// The energy of the rest of the pose, which the tolerance is also a fraction of.
    others: f64,
}

impl JointSolver {
    /// The triangles it moves (those with an unknown vertex).
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.tri_vertices
    }

    /// The moving triangles whose area is held (those whose every edge is held to length).
    pub fn held_triangles(&self) -> &[[u32; 3]] {
        &self.held
    }

    pub fn edges(&self) -> &[(u32, u32)] {
        &self.edges
    }

    /// Solves from the Stage 1 positions `stage1` (all vertices) with one target edge vector per
    /// `edges()` entry, in rest orientation (running from the edge's first to its second vertex).
    /// `x` (all vertices) holds where the iterations begin at this solver's unknowns and Stage 1
    /// at the fixed vertices they touch; the result is written to the unknowns alone, so one
    /// buffer serves every joint area of a pose. The result is never worse than Stage 1.
    /// `area` is what this joint area's triangles should cover (held when `keep_area` is set).
    /// The iterations stop once one lowers the energy by less than the tolerance times the whole
    /// pose's: this joint area's so far plus `others`, the energy of the pose's other joint areas
    /// (0 for a solver that is the whole problem).
    pub fn solve(
        &self,
        stage1: &[DVec2],
        targets: &[DVec2],
        x: &mut [DVec2],
        area: f64,
        others: f64,
    ) -> Solved {
        let energy_stage1 = self.energy(stage1, targets);
        let mut result = Solved {
            iterations: 0,
            converged: true,
            energy_stage1,
            energy: energy_stage1,
            inverted: 0,
        };
        let Some(llt) = &self.llt else {
            self.place(stage1, x);
            result.inverted = self.inverted(stage1);
            return result;
        };
        for &v in &self.unknowns {
            if !x[v as usize].is_finite() {
                x[v as usize] = stage1[v as usize];
            }
        }
        let base = self.base(stage1);
        let goal = Goal {
            stage1,
            targets,
            base: &base,
            area,
            others: if others.is_finite() {
                others.max(0.0)
            } else {
                0.0
            },
        };
        // Candidates are ranked by inverted triangles, then energy; Stage 1 is the fallback.
        let mut best = (self.inverted(stage1), energy_stage1, self.gather(stage1));
        let start = self.gather(x);
        let mut keep_area = self.params.keep_area;
        for round in 0..=UNTANGLE_ROUNDS {
            let budget = self.params.max_iterations;
            let (iterations, converged, energy) = self.iterate(llt, x, &goal, budget, keep_area);
            result.iterations += iterations;
            result.converged = converged;
            let inverted = self.inverted(x);
            // Fewer inverted triangles always win, then lower energy: a fold-free result beats
            // a folded Stage 1 even at a higher energy.
            if energy.is_finite() && (inverted, energy) < (best.0, best.1) {
                best = (inverted, energy, self.gather(x));
            }
            if inverted == 0 || round == UNTANGLE_ROUNDS || !self.params.untangle {
                break;
            }
            if keep_area {
                // Holding the area can hold a fold that the free iterations undo: try those
                // from the same start first.
                keep_area = false;
                self.scatter(&start, x);
            } else {
                // A fold the iterations settled into: relax the vertices around the flipped
                // triangles towards their neighbours, then iterate again.
                self.untangle(x);
            }
        }
        self.scatter(&best.2, x);
        result.energy = best.1;
        result.inverted = best.0;
        result
    }

    /// Copies this solver's unknowns from `from` (all vertices) into `x`.
    pub fn place(&self, from: &[DVec2], x: &mut [DVec2]) {
        for &v in &self.unknowns {
            x[v as usize] = from[v as usize];
        }
    }

    /// The unknowns' positions in `x`, in unknown order.
    fn gather(&self, x: &[DVec2]) -> Vec<DVec2> {
        self.unknowns.iter().map(|&v| x[v as usize]).collect()
    }

    /// Puts positions in unknown order back at their vertices in `x`.
    fn scatter(&self, values: &[DVec2], x: &mut [DVec2]) {
        for (&v, &p) in self.unknowns.iter().zip(values) {
            x[v as usize] = p;
        }
    }

    /// Local–global iterations from `x` (updated in place); returns (iterations, converged, energy).
    fn iterate(
        &self,
        llt: &faer::sparse::linalg::solvers::Llt<usize, f64>,
        x: &mut [DVec2],
        goal: &Goal,
        max_iterations: usize,
        keep_area: bool,
    ) -> (usize, bool, f64) {
        let Goal {
            stage1,
            targets,
            base,
            area: area_target,
            others,
        } = *goal;
        let n = 2 * self.unknowns.len();
        // Column 0 takes the global step; column 1, while the area is held, the area gradient,
        // so one pass of the triangular solves gives both the step and its area correction.
        let keep_area = keep_area && self.moves_area();
        let mut rhs = Mat::<f64>::zeros(n, if keep_area { 2 } else { 1 });
        let mut grad = vec![0.0; if keep_area { n } else { 0 }];
        let lengths: Vec<f64> = targets.iter().map(|t| t.length()).collect();
        let units: Vec<DVec2> = targets.iter().map(|t| t.normalize_or_zero()).collect();
        let mut dirs = vec![DVec2::ZERO; targets.len()];
        let mut step = vec![DVec2::ZERO; self.unknowns.len()];
        let mut share = vec![1.0; self.unknowns.len()];
        let mut scratch = StepScratch::default();
        // The steps that keep triangles upright, and the area they keep, do not always lower the
        // energy, so the iterations keep the lowest-energy state they pass through and stop once
        // it has not improved by the tolerance for a few iterations (or nothing moves any more).
        let mut best = (f64::INFINITY, Vec::with_capacity(self.unknowns.len()));
        let mut stalled = 0;
        let mut iterations = 0;
        let mut converged = false;
        let mut upright = self.inverted(x) == 0;
        while iterations < max_iterations {
            iterations += 1;
            self.directions(x, targets, &units, stage1, upright, &mut dirs);
            let area = if keep_area {
                let area = self.area_gradient(x, &mut grad);
                for (i, &g) in grad.iter().enumerate() {
                    rhs[(i, 1)] = g;
                }
                area
            } else {
                0.0
            };
            if !self.global_step(llt, base, &dirs, &lengths, &mut rhs) {
                break;
            }
            if keep_area {
                self.project_area(x, area_target, area, &grad, &mut rhs);
            }
            for (k, &v) in self.unknowns.iter().enumerate() {
                step[k] = DVec2::new(rhs[(2 * k, 0)], rhs[(2 * k + 1, 0)]) - x[v as usize];
            }
            // Go only as far as keeps every upright triangle upright: a start without folds
            // then never gains one.
            let moved = self.safe_move(x, &mut step, &mut share, &mut scratch);
            // A step never turns an upright triangle over, so once all are, all stay.
            upright = upright || self.inverted(x) == 0;
            let energy = self.energy(x, targets);
            if !energy.is_finite() {
                break;
            }
            let improved =
                !best.0.is_finite() || energy < best.0 - self.params.tolerance * (best.0 + others);
            if improved {
                stalled = 0;
            } else {
                stalled += 1;
            }
            if energy < best.0 {
                best.0 = energy;
                best.1.clear();
                best.1.extend(self.unknowns.iter().map(|&v| x[v as usize]));
            }
            let patience = if upright { 1 } else { STALL };
            if stalled >= patience || moved < MIN_MOVE {
                converged = true;
                break;
            }
        }
        if best.1.len() == self.unknowns.len() {
            for (&v, &p) in self.unknowns.iter().zip(&best.1) {
                x[v as usize] = p;
            }
        }
        (iterations, converged, best.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An n×n grid of points 10 px apart, two triangles a cell, its outline as the one loop, and
    /// every vertex right of the first column unknown (so the fixed column holds it in place).
    /// Rest positions, triangles, outline loops and the unknown mask of a test mesh.
    type Mesh = (Vec<DVec2>, Vec<[u32; 3]>, Vec<Vec<u32>>, Vec<bool>);

    fn grid(n: u32) -> Mesh {
        let id = |x: u32, y: u32| y * n + x;
        let (rest, tris) = crate::mesh_index::grid(n, n, 10.0);
        let mut ring: Vec<u32> = (0..n).map(|x| id(x, 0)).collect();
        ring.extend((1..n).map(|y| id(n - 1, y)));
        ring.extend((0..n - 1).rev().map(|x| id(x, n - 1)));
        ring.extend((1..n - 1).rev().map(|y| id(0, y)));
        let unknown = (0..n * n).map(|i| i % n != 0).collect();
        (rest, tris, vec![ring], unknown)
    }

    fn solver(n: u32) -> (JointSolver, Vec<DVec2>) {
        solver_without(n, None)
    }

    /// The grid's solver with one edge left out of the edge term (as between parts that only
    /// touch).
    fn solver_without(n: u32, left_out: Option<(usize, usize)>) -> (JointSolver, Vec<DVec2>) {
        let (rest, tris, loops, unknown) = grid(n);
        let mut edges: Vec<(usize, usize)> = tris
            .iter()
            .flat_map(|t| (0..3).map(move |k| (t[k].min(t[(k + 1) % 3]), t[k].max(t[(k + 1) % 3]))))
            .map(|(a, b)| (a as usize, b as usize))
            .collect();
        edges.sort_unstable();
        edges.dedup();
        edges.retain(|&e| Some(e) != left_out);
        let s = JointSolver::new(
            &rest,
            edges.into_iter(),
            &tris,
            &loops,
            &unknown,
            Stage2Params::default(),
        )
        .unwrap();
        (s, rest)
    }

    #[test]
    fn a_safe_step_never_flips_a_triangle() {
        let (s, rest) = solver(4);
        let mut x = rest.clone();
        // Throw one inner vertex far past its neighbours and another the other way.
        let mut step = vec![DVec2::ZERO; s.unknowns.len()];
        step[s.unknown_of[5] as usize] = DVec2::new(35.0, 12.0);
        step[s.unknown_of[10] as usize] = DVec2::new(-30.0, -25.0);
        let mut share = vec![1.0; s.unknowns.len()];
        assert!(s.inverted(&x) == 0);
        let moved = s.safe_move(&mut x, &mut step, &mut share, &mut StepScratch::default());
        assert_eq!(s.inverted(&x), 0);
        assert!(moved > 0.0 && moved < 35.0f64.hypot(12.0), "{moved}");
        // And every moving triangle keeps at least a fiftieth of its area.
        for k in 0..s.tri_vertices.len() {
            assert!(s.upright(k, &x) >= 0.02 * s.upright(k, &rest) - 1e-9);
        }
    }

    #[test]
    fn the_rim_gives_the_moving_triangles_area_and_its_gradient_even_folded() {
        let (s, rest) = solver(5);
        // Shake every vertex and throw one inner vertex across its neighbours, folding some.
        let mut x: Vec<DVec2> = rest
            .iter()
            .enumerate()
            .map(|(i, p)| *p + DVec2::new((i as f64 * 1.3).sin(), (i as f64 * 0.9).cos()) * 2.0)
            .collect();
        x[12] += DVec2::new(17.0, 9.0);
        assert!(s.inverted(&x) > 0);
        let by_triangle = |x: &[DVec2]| -> f64 {
            (0..s.tri_vertices.len())
                .map(|k| 0.5 * s.upright(k, x))
                .sum()
        };
        let n = 2 * s.unknowns.len();
        let mut grad = vec![0.0; n];
        let area = s.area_gradient(&x, &mut grad);
        assert!((area - by_triangle(&x)).abs() < 1e-9, "{area}");
        let h = 1e-5;
        for (k, &v) in s.unknowns.iter().enumerate() {
            for c in 0..2 {
                let (mut up, mut down) = (x.clone(), x.clone());
                up[v as usize][c] += h;
                down[v as usize][c] -= h;
                let slope = (by_triangle(&up) - by_triangle(&down)) / (2.0 * h);
                assert!(
                    (slope - grad[2 * k + c]).abs() < 1e-6,
                    "vertex {v}: {slope}"
                );
            }
        }
        // The inner edges cancel: the rim is shorter than the list of moving triangles.
        assert!(s.rim.len() < s.tri_vertices.len());
    }

    #[test]
    fn a_triangle_on_an_edge_left_out_of_the_edge_term_is_left_out_of_the_area_held() {
        // The inner edge between vertices 6 and 12 of a 5×5 grid (a cell's diagonal).
        let (whole, rest) = solver(5);
        let (cut, _) = solver_without(5, Some((6, 12)));
        assert_eq!(cut.edges().len(), whole.edges().len() - 1);
        // Both triangles on it (one cell of 10 × 10 px) still move and are kept upright, but their
        // area is not held.
        assert_eq!(cut.triangles().len(), whole.triangles().len());
        assert_eq!(cut.held_triangles().len(), whole.held_triangles().len() - 2);
        let on_it = |t: &[u32; 3]| t.contains(&6) && t.contains(&12);
        assert!(cut.held_triangles().iter().all(|t| !on_it(t)));
        let area = |s: &JointSolver| s.area_gradient(&rest, &mut vec![0.0; 2 * s.unknowns.len()]);
        assert!((area(&whole) - 1600.0).abs() < 1e-9);
        assert!((area(&cut) - 1500.0).abs() < 1e-9, "{}", area(&cut));
    }

    #[test]
    fn the_area_projection_meets_the_area_to_first_order() {
        let (s, rest) = solver(5);
        let Some(llt) = &s.llt else {
            panic!("no factorisation")
        };
        let n = 2 * s.unknowns.len();
        // A proposed solution that shrinks the grid about its centre by 10%, and beside it the
        // area gradient at rest solved through the system, as the global step leaves them.
        let centre = DVec2::new(20.0, 20.0);
        let mut solved = Mat::<f64>::zeros(n, 2);
        let mut grad = vec![0.0; n];
        let at_rest = s.area_gradient(&rest, &mut grad);
        for (k, &v) in s.unknowns.iter().enumerate() {
            let p = centre + (rest[v as usize] - centre) * 0.9;
            solved[(2 * k, 0)] = p.x;
            solved[(2 * k + 1, 0)] = p.y;
            solved[(2 * k, 1)] = grad[2 * k];
            solved[(2 * k + 1, 1)] = grad[2 * k + 1];
        }
        {
            let mut column = solved.col_mut(1).as_mat_mut();
            llt.solve_in_place(column.as_mut());
        }
        let area_of = |y: &Mat<f64>| {
            let mut at = rest.clone();
            for (k, &v) in s.unknowns.iter().enumerate() {
                at[v as usize] = DVec2::new(y[(2 * k, 0)], y[(2 * k + 1, 0)]);
            }
            s.area_gradient(&at, &mut vec![0.0; n])
        };
        // Every triangle of the grid moves, so their area is the one its outline encloses.
        let target = at_rest;
        assert!((target - 1600.0).abs() < 1e-9, "{target}");
        let before = (area_of(&solved) - target).abs();
        s.project_area(&rest, target, at_rest, &grad, &mut solved);
        let after = (area_of(&solved) - target).abs();
        // The area is linear in each coordinate, so what is left is second order: tiny.
        assert!(before > 50.0, "{before}");
        assert!(after < 0.02 * before, "{after} of {before}");
    }

    #[test]
    fn the_global_step_minimises_the_energy_it_is_built_from() {
        let (s, rest) = solver(4);
        let Some(llt) = &s.llt else {
            panic!("no factorisation")
        };
        // Stage 1 somewhere else than rest, edge directions and lengths of no particular shape.
        let stage1: Vec<DVec2> = rest
            .iter()
            .enumerate()
            .map(|(i, p)| *p + DVec2::new((i as f64).sin() * 3.0, (i as f64 * 0.7).cos() * 2.0))
            .collect();
        let dirs: Vec<DVec2> = (0..s.edges.len())
            .map(|k| DVec2::from_angle(k as f64 * 0.37))
            .collect();
        let lengths: Vec<f64> = (0..s.edges.len()).map(|k| 8.0 + (k % 5) as f64).collect();
        let base = s.base(&stage1);
        let n = 2 * s.unknowns.len();
        let mut rhs = Mat::<f64>::zeros(n, 1);
        assert!(s.global_step(llt, &base, &dirs, &lengths, &mut rhs));
        // The quadratic the normal matrix comes from, written out densely from its definition.
        let quadratic = |y: &[f64]| {
            let mut x = stage1.clone();
            for (k, &v) in s.unknowns.iter().enumerate() {
                x[v as usize] = DVec2::new(y[2 * k], y[2 * k + 1]);
            }
            let mut e = 0.0;
            for row in s.lap_rows() {
                let r: f64 = row
                    .iter()
                    .map(|&(v, c, a, _)| a * x[v as usize][c as usize])
                    .sum();
                e += s.w_lap * r * r;
            }
            for (k, &(i, j)) in s.edges.iter().enumerate() {
                let r = x[i as usize] - x[j as usize] + dirs[k] * lengths[k];
                e += s.w_edge * r.length_squared();
            }
            for (k, &v) in s.unknowns.iter().enumerate() {
                let d = DVec2::new(y[2 * k], y[2 * k + 1]) - stage1[v as usize];
                e += ANCHOR * d.length_squared();
            }
            e
        };
        let y: Vec<f64> = (0..n).map(|i| rhs[(i, 0)]).collect();
        let h = 1e-4;
        for i in 0..n {
            let (mut up, mut down) = (y.clone(), y.clone());
            up[i] += h;
            down[i] -= h;
            let slope = (quadratic(&up) - quadratic(&down)) / (2.0 * h);
            assert!(slope.abs() < 1e-5, "coordinate {i}: slope {slope}");
        }
    }
}
