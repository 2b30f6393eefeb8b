//! §3.3.3 Stage 2, nonlinear deformation in the joint areas: the joint-area vertices are the
//! unknowns, everything else stays where Stage 1 put it. The energy is
//! `w1·Σ‖RSI Laplacian residual‖² + w2·Σ(|edge| − target)²`. The RSI Laplacian term is linear once
//! its two coefficients come from the rest shape; the edge term is solved in constant-matrix
//! Gauss–Newton form (edge vector minus target length times a unit direction), so the normal
//! matrix depends only on the rig and the mesh. It is factorised once (faer sparse Cholesky) and
//! every iteration is a right-hand side and two triangular solves.
//!
//! The unit direction of each edge comes from the rotation that best fits its triangles' current
//! shape to their target shape (as in as-rigid-as-possible solvers) rather than from the edge
//! alone: Stage 1 leaves crossed triangles on the inside of a bent joint, and an edge's own
//! direction would keep them crossed, while a fitted rotation always describes an upright triangle.
//! The iterations start from a fold-free guess (see `blend`), and every step is cut back vertex
//! by vertex wherever it would flip a triangle, so they never add a fold. Each global solution is
//! also moved onto the linearised area constraint (with the same factor; its extra solve is
//! redone only every few iterations), which keeps the area Stage 1 kept. If a fold is left
//! anyway, the iterations are re-run without the area constraint and then with the folded
//! neighbourhood relaxed; the best of Stage 1 and every settled state (fewest flipped triangles,
//! then lowest energy) is returned.

use super::{doubled_area, DeformError};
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
/// Iterations in a row without a real improvement after which they stop.
const STALL: usize = 3;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stage2Params {
    /// Weight of the RSI Laplacian (silhouette shape) term; normalised with `w_edge` to sum to 1.
    pub w_laplacian: f64,
    /// Weight of the edge-length (local area) term.
    pub w_edge: f64,
    pub max_iterations: usize,
    /// Stop when an iteration lowers the energy by less than this fraction.
    pub tolerance: f64,
    /// Relax and re-solve folds the iterations settle into (off only to time bare iterations).
    pub untangle: bool,
    /// Keep the area the silhouette encloses at its rest area (which the needles keep region by
    /// region): squeezing the inside of a bend then bulges the joint instead of losing area.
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
    pub iterations: usize,
    pub converged: bool,
    /// Energy of the Stage 1 positions and of the result (never higher).
    pub energy_stage1: f64,
    pub energy: f64,
    /// The vertices this pose solved for, and those of them off the silhouette.
    pub unknowns: usize,
    pub joint_vertices: usize,
}

impl Stage2Result {
    /// Stage 1 as it is, when there was nothing Stage 2 could solve.
    pub fn unsolved(stage1: &[DVec2]) -> Self {
        Stage2Result {
            positions: stage1.to_vec(),
            iterations: 0,
            converged: true,
            energy_stage1: f64::NAN,
            energy: f64::NAN,
            unknowns: 0,
            joint_vertices: 0,
        }
    }
}

/// The factorised joint-area problem for one rig on one mesh.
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
    tri_sign: Vec<f64>,
    /// The smallest (doubled) area a step may squeeze each of them to: 1% of its rest area.
    tri_floor: Vec<f64>,
    /// Neighbours of each unknown, in compressed rows indexed by unknown number.
    nbr_start: Vec<u32>,
    nbr_list: Vec<u32>,
    /// The moving triangles around each unknown, the same way.
    vtri_start: Vec<u32>,
    vtri_list: Vec<u32>,
    /// Neighbours along the silhouette of each silhouette vertex Stage 2 moves.
    contour_nbrs: HashMap<u32, (u32, u32)>,
    /// The same as (unknown number, previous, next), in loop order.
    contour: Vec<(u32, u32, u32)>,
    /// The silhouette loops, and the sign that makes the area they enclose at rest positive.
    loops: Vec<Vec<u32>>,
    loop_sign: f64,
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

fn rsi_coefficients(prev: DVec2, v: DVec2, next: DVec2) -> (f64, f64) {
    // δ = v − (prev+next)/2 = a·t + b·perp(t) with t = next − prev: invariant to rotation and scale.
    let t = next - prev;
    let len2 = t.length_squared().max(1e-12);
    let d = v - (prev + next) * 0.5;
    (d.dot(t) / len2, d.dot(t.perp()) / len2)
}

/// M⁻¹ times the area gradient of a recent iteration, and how many iterations ago it was solved.
struct AreaSolve {
    solved: Mat<f64>,
    age: usize,
}

/// How many iterations one solved M⁻¹g serves the area constraint.
const AREA_REUSE: usize = 4;

/// What one solve aims at: the Stage 1 positions (where the fixed vertices stay), the target edge
/// vectors, and the fixed vertices' share of the right-hand side.
#[derive(Clone, Copy)]
struct Goal<'a> {
    stage1: &'a [DVec2],
    targets: &'a [DVec2],
    base: &'a [f64],
    /// The area the silhouette is held at.
    area: f64,
}

/// The signed area the closed loops enclose at `x` (shoelace formula).
fn enclosed(loops: &[Vec<u32>], x: &[DVec2]) -> f64 {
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

/// The sparse Cholesky factor of the symmetric matrix whose lower triangle is `triplets`.
fn cholesky(
    n: usize,
    triplets: &[Triplet<usize, usize, f64>],
) -> Result<faer::sparse::linalg::solvers::Llt<usize, f64>, DeformError> {
    SparseColMat::<usize, f64>::try_new_from_triplets(n, n, triplets)
        .map_err(|e| DeformError::Solver(format!("{e:?}")))?
        .sp_cholesky(Side::Lower)
        .map_err(|e| DeformError::Solver(format!("{e:?}")))
}

impl JointSolver {
    /// `unknown[v]` says which vertices move; `loops` are the silhouette loops (vertex indices).
    pub fn new(
        rest: &[DVec2],
        edges_all: impl Iterator<Item = (usize, usize)>,
        mesh_triangles: &[[u32; 3]],
        loops: &[Vec<u32>],
        unknown: &[bool],
        params: Stage2Params,
    ) -> Result<Self, DeformError> {
        let valid = |w: f64| w.is_finite() && w >= 0.0;
        if !valid(params.w_laplacian)
            || !valid(params.w_edge)
            || params.w_laplacian + params.w_edge <= 0.0
        {
            return Err(DeformError::BadParams(
                "Stage 2 weights must be non-negative and not both zero".into(),
            ));
        }
        let sum = params.w_laplacian + params.w_edge;
        let (w_lap, w_edge) = (params.w_laplacian / sum, params.w_edge / sum);
        let mut unknown_of = vec![u32::MAX; rest.len()];
        let mut unknowns = Vec::new();
        for (v, &u) in unknown.iter().enumerate() {
            if u {
                unknown_of[v] = unknowns.len() as u32;
                unknowns.push(v as u32);
            }
        }
        let edges: Vec<(u32, u32)> = edges_all
            .filter(|&(i, j)| unknown[i] || unknown[j])
            .map(|(i, j)| (i as u32, j as u32))
            .collect();
        let edge_index: HashMap<(u32, u32), u32> = edges
            .iter()
            .enumerate()
            .map(|(k, &e)| (e, k as u32))
            .collect();
        let moving: Vec<[u32; 3]> = mesh_triangles
            .iter()
            .filter(|t| t.iter().any(|&v| unknown[v as usize]))
            .copied()
            .collect();
        let rest_area: Vec<f64> = moving.iter().map(|t| doubled_area(t, rest)).collect();
        let tri_sign = rest_area.iter().map(|a| a.signum()).collect();
        let tri_floor = rest_area.iter().map(|a| 0.01 * a.abs()).collect();
        let triangles = moving
            .iter()
            .filter_map(|t| {
                let side = |a: u32, b: u32| {
                    edge_index
                        .get(&(a, b))
                        .map(|&k| (k, 1.0))
                        .or_else(|| edge_index.get(&(b, a)).map(|&k| (k, -1.0)))
                };
                Some([side(t[0], t[1])?, side(t[1], t[2])?, side(t[2], t[0])?])
            })
            .collect();
        let var = |v: u32, c: u8| match unknown_of[v as usize] {
            u32::MAX => u32::MAX,
            u => 2 * u + u32::from(c),
        };
        let mut lap_start = vec![0u32];
        let mut lap_entries = Vec::new();
        if w_lap > 0.0 {
            for l in loops {
                let n = l.len();
                for k in 0..n {
                    let (p, v, q) = (l[(k + n - 1) % n], l[k], l[(k + 1) % n]);
                    if !unknown[v as usize] {
                        continue;
                    }
                    let (a, b) =
                        rsi_coefficients(rest[p as usize], rest[v as usize], rest[q as usize]);
                    // x: x_v − ½x_p − ½x_q − a(x_q − x_p) + b(y_q − y_p)
                    // y: y_v − ½y_p − ½y_q − a(y_q − y_p) − b(x_q − x_p)
                    for (c, o, sign) in [(0u8, 1u8, 1.0), (1, 0, -1.0)] {
                        for (vertex, coord, coeff) in [
                            (v, c, 1.0),
                            (p, c, a - 0.5),
                            (q, c, -0.5 - a),
                            (q, o, sign * b),
                            (p, o, -sign * b),
                        ] {
                            lap_entries.push((vertex, coord, coeff, var(vertex, coord)));
                        }
                        lap_start.push(lap_entries.len() as u32);
                    }
                }
            }
        }
        let edge_unknowns = edges
            .iter()
            .map(|&(i, j)| (unknown_of[i as usize], unknown_of[j as usize]))
            .collect();
        let mut nbr: Vec<Vec<u32>> = vec![Vec::new(); unknowns.len()];
        for &(i, j) in &edges {
            for (a, b) in [(i, j), (j, i)] {
                if unknown_of[a as usize] != u32::MAX {
                    nbr[unknown_of[a as usize] as usize].push(b);
                }
            }
        }
        let mut nbr_start = vec![0u32];
        let mut nbr_list = Vec::new();
        for l in nbr {
            nbr_list.extend(l);
            nbr_start.push(nbr_list.len() as u32);
        }
        let mut contour = Vec::new();
        for l in loops {
            let n = l.len();
            for k in 0..n {
                let u = unknown_of[l[k] as usize];
                if u != u32::MAX {
                    contour.push((u, l[(k + n - 1) % n], l[(k + 1) % n]));
                }
            }
        }
        let contour_nbrs = contour
            .iter()
            .map(|&(u, p, q)| (unknowns[u as usize], (p, q)))
            .collect();
        let loop_sign = if enclosed(loops, rest) < 0.0 {
            -1.0
        } else {
            1.0
        };
        let mut vtri: Vec<Vec<u32>> = vec![Vec::new(); unknowns.len()];
        for (k, t) in moving.iter().enumerate() {
            for &v in t {
                if unknown_of[v as usize] != u32::MAX {
                    vtri[unknown_of[v as usize] as usize].push(k as u32);
                }
            }
        }
        let mut vtri_start = vec![0u32];
        let mut vtri_list = Vec::new();
        for l in vtri {
            vtri_list.extend(l);
            vtri_start.push(vtri_list.len() as u32);
        }
        let mut solver = JointSolver {
            loops: loops.to_vec(),
            loop_sign,
            unknown_of,
            unknowns,
            edges,
            triangles,
            tri_vertices: moving,
            tri_sign,
            tri_floor,
            nbr_start,
            nbr_list,
            vtri_start,
            vtri_list,
            contour_nbrs,
            contour,
            lap_start,
            lap_entries,
            edge_unknowns,
            llt: None,
            field_llt: None,
            w_lap,
            w_edge,
            params,
        };
        solver.factorise()?;
        Ok(solver)
    }

    fn lap_rows(&self) -> impl Iterator<Item = &[(u32, u8, f64, u32)]> {
        self.lap_start
            .windows(2)
            .map(|w| &self.lap_entries[w[0] as usize..w[1] as usize])
    }

    fn factorise(&mut self) -> Result<(), DeformError> {
        let n = 2 * self.unknowns.len();
        if n == 0 {
            return Ok(());
        }
        let mut triplets = Vec::new();
        for i in 0..n {
            triplets.push(Triplet::new(i, i, ANCHOR));
        }
        // Lower triangle only: the factorisation reads that side.
        let mut add = |i: u32, j: u32, value: f64| {
            if i != u32::MAX && j != u32::MAX && i >= j {
                triplets.push(Triplet::new(i as usize, j as usize, value));
            }
        };
        for row in self.lap_rows() {
            for &(_, _, a1, i) in row {
                for &(_, _, a2, j) in row {
                    add(i, j, self.w_lap * a1 * a2);
                }
            }
        }
        let w = self.w_edge;
        for &(ui, uj) in &self.edge_unknowns {
            for c in 0..2 {
                let (i, j) = (
                    ui.saturating_mul(2).saturating_add(c),
                    uj.saturating_mul(2).saturating_add(c),
                );
                add(i, i, w);
                add(j, j, w);
                add(i.max(j), i.min(j), -w);
            }
        }
        self.llt = Some(cholesky(n, &triplets)?);
        let mut field = Vec::new();
        for (k, &v) in self.unknowns.iter().enumerate() {
            let nb = self.neighbours(v);
            field.push(Triplet::new(k, k, nb.len() as f64 + ANCHOR));
            for &u in nb {
                let j = self.unknown_of[u as usize];
                if j != u32::MAX && (j as usize) < k {
                    field.push(Triplet::new(k, j as usize, -1.0));
                }
            }
        }
        self.field_llt = Some(cholesky(self.unknowns.len(), &field)?);
        Ok(())
    }

    /// The vertices solved for, by mesh index.
    pub fn unknowns(&self) -> &[u32] {
        &self.unknowns
    }

    pub fn unknown_count(&self) -> usize {
        self.unknowns.len()
    }

    pub fn edges(&self) -> &[(u32, u32)] {
        &self.edges
    }

    /// The energy of `x` (all vertices) for the given edge targets (their lengths count).
    pub fn energy(&self, x: &[DVec2], targets: &[DVec2]) -> f64 {
        let mut e = 0.0;
        for row in self.lap_rows() {
            let s: f64 = row
                .iter()
                .map(|&(v, c, a, _)| a * x[v as usize][c as usize])
                .sum();
            e += self.w_lap * s * s;
        }
        for (k, &(i, j)) in self.edges.iter().enumerate() {
            let d = x[i as usize].distance(x[j as usize]) - targets[k].length();
            e += self.w_edge * d * d;
        }
        e
    }

    /// The unit direction of every edge: its triangles' best-fit rotations applied to its target.
    fn directions(
        &self,
        x: &[DVec2],
        targets: &[DVec2],
        units: &[DVec2],
        stage1: &[DVec2],
        out: &mut [DVec2],
    ) {
        out.fill(DVec2::ZERO);
        for tri in &self.triangles {
            let (mut dot, mut cross) = (0.0, 0.0);
            for &(k, sign) in tri {
                let (i, j) = self.edges[k as usize];
                let cur = (x[j as usize] - x[i as usize]) * sign;
                let want = targets[k as usize] * sign;
                dot += want.dot(cur);
                cross += want.perp_dot(cur);
            }
            let rot = DVec2::new(dot, cross).try_normalize().unwrap_or(DVec2::X);
            for &(k, _) in tri {
                out[k as usize] += rot.rotate(units[k as usize]);
            }
        }
        for (k, d) in out.iter_mut().enumerate() {
            let (i, j) = self.edges[k];
            // An edge with no triangle here (or cancelling fits) keeps its own direction.
            *d = d
                .try_normalize()
                .or_else(|| (x[j as usize] - x[i as usize]).try_normalize())
                .or_else(|| (stage1[j as usize] - stage1[i as usize]).try_normalize())
                .unwrap_or(DVec2::X);
        }
    }

    /// Solves from the Stage 1 positions `stage1` (all vertices) with one target edge vector per
    /// `edges()` entry, in rest orientation (running from the edge's first to its second vertex).
    /// `start` (all vertices; only the unknowns are read) is where the iterations begin, Stage 1
    /// if `None`. The result is never worse than Stage 1.
    /// `area` is what the silhouette should enclose (held when `keep_area` is set).
    pub fn solve(
        &self,
        stage1: &[DVec2],
        targets: &[DVec2],
        start: Option<&[DVec2]>,
        area: f64,
    ) -> Stage2Result {
        let energy_stage1 = self.energy(stage1, targets);
        let mut result = Stage2Result {
            positions: stage1.to_vec(),
            iterations: 0,
            converged: true,
            energy_stage1,
            energy: energy_stage1,
            unknowns: 0,
            joint_vertices: 0,
        };
        let Some(llt) = &self.llt else {
            return result;
        };
        let mut x = stage1.to_vec();
        if let Some(w) = start.filter(|w| w.len() == stage1.len()) {
            for &v in &self.unknowns {
                if w[v as usize].is_finite() {
                    x[v as usize] = w[v as usize];
                }
            }
        }
        let base = self.base(stage1);
        let goal = Goal {
            stage1,
            targets,
            base: &base,
            area,
        };
        // Candidates are ranked by inverted triangles, then energy; Stage 1 is the fallback.
        let mut best = (self.inverted(stage1), energy_stage1, stage1.to_vec());
        let start = x.clone();
        let mut keep_area = self.params.keep_area;
        for round in 0..=UNTANGLE_ROUNDS {
            let budget = self.params.max_iterations;
            let (iterations, converged, energy) =
                self.iterate(llt, &mut x, &goal, budget, keep_area);
            result.iterations += iterations;
            result.converged = converged;
            let inverted = self.inverted(&x);
            // Fewer inverted triangles always win, then lower energy: a fold-free result beats
            // a folded Stage 1 even at a higher energy.
            if energy.is_finite() && (inverted, energy) < (best.0, best.1) {
                best = (inverted, energy, x.clone());
            }
            if inverted == 0 || round == UNTANGLE_ROUNDS || !self.params.untangle {
                break;
            }
            if keep_area {
                // Holding the area can hold a fold that the free iterations undo: try those
                // from the same start first.
                keep_area = false;
                x.copy_from_slice(&start);
            } else {
                // A fold the iterations settled into: relax the vertices around the flipped
                // triangles towards their neighbours, then iterate again.
                self.untangle(&mut x);
            }
        }
        result.energy = best.1;
        result.positions = best.2;
        result
    }

    /// What the fixed vertices and the anchor put into the right-hand side: the same in every
    /// iteration.
    fn base(&self, stage1: &[DVec2]) -> Vec<f64> {
        let mut base = vec![0.0; 2 * self.unknowns.len()];
        for (k, &v) in self.unknowns.iter().enumerate() {
            base[2 * k] = ANCHOR * stage1[v as usize].x;
            base[2 * k + 1] = ANCHOR * stage1[v as usize].y;
        }
        for row in self.lap_rows() {
            let fixed: f64 = row
                .iter()
                .filter(|e| e.3 == u32::MAX)
                .map(|&(v, c, a, _)| a * stage1[v as usize][c as usize])
                .sum();
            for &(_, _, a, i) in row.iter().filter(|e| e.3 != u32::MAX) {
                base[i as usize] -= self.w_lap * a * fixed;
            }
        }
        for (&(i, j), &(ui, uj)) in self.edges.iter().zip(&self.edge_unknowns) {
            // Edge rows read x_i − x_j; a fixed end moves to the target side.
            if ui != u32::MAX && uj == u32::MAX {
                base[2 * ui as usize] += self.w_edge * stage1[j as usize].x;
                base[2 * ui as usize + 1] += self.w_edge * stage1[j as usize].y;
            }
            if uj != u32::MAX && ui == u32::MAX {
                base[2 * uj as usize] += self.w_edge * stage1[i as usize].x;
                base[2 * uj as usize + 1] += self.w_edge * stage1[i as usize].y;
            }
        }
        base
    }

    /// One global step: the unknowns that best fit edges of the target lengths along `dirs`,
    /// solved into `rhs` (interleaved x, y per unknown). False if the buffer is unusable.
    fn global_step(
        &self,
        llt: &faer::sparse::linalg::solvers::Llt<usize, f64>,
        base: &[f64],
        dirs: &[DVec2],
        lengths: &[f64],
        rhs: &mut Mat<f64>,
    ) -> bool {
        let Some(col) = rhs
            .col_mut(0)
            .try_as_col_major_mut()
            .map(|c| c.as_slice_mut())
        else {
            return false;
        };
        col.copy_from_slice(base);
        for (k, &(ui, uj)) in self.edge_unknowns.iter().enumerate() {
            // The row x_i − x_j wants −length·direction (the direction runs i → j).
            let want = dirs[k] * (-lengths[k] * self.w_edge);
            if ui != u32::MAX {
                col[2 * ui as usize] += want.x;
                col[2 * ui as usize + 1] += want.y;
            }
            if uj != u32::MAX {
                col[2 * uj as usize] -= want.x;
                col[2 * uj as usize + 1] -= want.y;
            }
        }
        llt.solve_in_place(rhs.as_mut());
        true
    }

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
        } = *goal;
        let n = 2 * self.unknowns.len();
        let mut rhs = Mat::<f64>::zeros(n, 1);
        let lengths: Vec<f64> = targets.iter().map(|t| t.length()).collect();
        let units: Vec<DVec2> = targets.iter().map(|t| t.normalize_or_zero()).collect();
        let mut dirs = vec![DVec2::ZERO; targets.len()];
        let mut energy = self.energy(x, targets);
        let mut step = vec![DVec2::ZERO; x.len()];
        let mut share = vec![1.0; x.len()];
        // The steps that keep triangles upright, and the area they keep, do not always lower the
        // energy, so the iterations stop once it has changed by less than the tolerance a few
        // times in a row (or nothing moves any more).
        let mut stalled = 0;
        let mut grad = Mat::<f64>::zeros(n, 1);
        let mut cache = AreaSolve {
            solved: Mat::<f64>::zeros(n, 1),
            age: 0,
        };
        let mut iterations = 0;
        while iterations < max_iterations {
            iterations += 1;
            self.directions(x, targets, &units, stage1, &mut dirs);
            if !self.global_step(llt, base, &dirs, &lengths, &mut rhs) {
                break;
            }
            if keep_area {
                self.keep_area(llt, x, area_target, &mut rhs, &mut grad, &mut cache);
            }
            for (k, &v) in self.unknowns.iter().enumerate() {
                step[v as usize] = DVec2::new(rhs[(2 * k, 0)], rhs[(2 * k + 1, 0)]) - x[v as usize];
            }
            // Go only as far as keeps every upright triangle upright: a start without folds
            // then never gains one.
            let moved = self.safe_move(x, &mut step, &mut share);
            let prev = energy;
            energy = self.energy(x, targets);
            if !energy.is_finite() {
                break;
            }
            if (energy - prev).abs() <= self.params.tolerance * prev {
                stalled += 1;
            } else {
                stalled = 0;
            }
            if stalled >= STALL || moved < MIN_MOVE {
                return (iterations, true, energy);
            }
        }
        (iterations, false, energy)
    }

    /// Moves the global step's solution `y` (in `rhs`) to the nearest point, in the system's own
    /// metric, where the enclosed area, linearised at `x`, is `target`: with g the area's
    /// gradient, y + λ·M⁻¹g for the λ that meets it. The matrix stays the factorised one; the
    /// price is one more pair of triangular solves every `AREA_REUSE` iterations.
    fn keep_area(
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

    /// Moves the unknowns of `x` by `step`, each vertex as far as keeps every triangle that is
    /// upright at `x` upright: the vertices of a triangle that would flip or nearly flip have
    /// their share of the step halved until none does (all shares at 0 is the old, valid state).
    /// Returns the longest move.
    fn safe_move(&self, x: &mut [DVec2], step: &mut [DVec2], share: &mut [f64]) -> f64 {
        for &v in &self.unknowns {
            share[v as usize] = 1.0;
        }
        let area = |t: &[u32; 3], p: &dyn Fn(u32) -> DVec2| {
            let [a, b, c] = t.map(p);
            (b - a).perp_dot(c - a)
        };
        // Checks triangle `k`; true if it would flip or nearly flip (shrinking to a fiftieth in
        // one step is as far as a triangle may go).
        let too_far = |k: usize, share: &[f64]| {
            let (t, sign) = (&self.tri_vertices[k], self.tri_sign[k]);
            let before = self.upright(k, x);
            // Below 1% of its rest area a triangle may not shrink further at all, so that
            // repeated squeezes cannot wear it down to nothing.
            let least = (0.02 * before).max(before.min(self.tri_floor[k]));
            before > 0.0
                && area(t, &|v| x[v as usize] + step[v as usize] * share[v as usize]) * sign < least
        };
        let mut bad: Vec<usize> = (0..self.tri_vertices.len())
            .filter(|&k| too_far(k, share))
            .collect();
        // Halving a dozen times, then zeroing: each round after that stops at least one more
        // vertex, so the loop ends, at worst with every vertex back where it was.
        let mut pass = 0;
        while !bad.is_empty() {
            pass += 1;
            // Cut the shares of the offending triangles' vertices, then check again only the
            // triangles around the vertices that changed.
            let mut changed: Vec<u32> = Vec::new();
            for &k in &bad {
                for &v in &self.tri_vertices[k] {
                    let s = &mut share[v as usize];
                    if *s > 0.0 && self.unknown_of[v as usize] != u32::MAX {
                        *s = if pass < 12 && *s > 1e-3 {
                            *s * 0.5
                        } else {
                            0.0
                        };
                        changed.push(v);
                    }
                }
            }
            changed.sort_unstable();
            changed.dedup();
            let mut around: Vec<usize> = changed
                .iter()
                .flat_map(|&v| self.triangles_of(v).iter().map(|&k| k as usize))
                .collect();
            around.sort_unstable();
            around.dedup();
            bad = around.into_iter().filter(|&k| too_far(k, share)).collect();
        }
        let mut moved = 0.0f64;
        for &v in &self.unknowns {
            let d = step[v as usize] * share[v as usize];
            moved = moved.max(d.length());
            x[v as usize] += d;
        }
        moved
    }

    /// Twice the area of moving triangle `k` at `x`, positive while it keeps its rest orientation.
    fn upright(&self, k: usize, x: &[DVec2]) -> f64 {
        doubled_area(&self.tri_vertices[k], x) * self.tri_sign[k]
    }

    /// Flipped triangles among those Stage 2 moves.
    pub fn inverted(&self, x: &[DVec2]) -> usize {
        (0..self.tri_vertices.len())
            .filter(|&k| self.upright(k, x) <= 0.0)
            .count()
    }

    fn untangle(&self, x: &mut [DVec2]) {
        let mut free: Vec<u32> = Vec::new();
        for (k, t) in self.tri_vertices.iter().enumerate() {
            if self.upright(k, x) <= 0.0 {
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

    /// The moving triangles around unknown vertex `v` (indices into `tri_vertices`).
    fn triangles_of(&self, v: u32) -> &[u32] {
        let u = self.unknown_of[v as usize];
        if u == u32::MAX {
            return &[];
        }
        &self.vtri_list
            [self.vtri_start[u as usize] as usize..self.vtri_start[u as usize + 1] as usize]
    }

    fn neighbours(&self, v: u32) -> &[u32] {
        let u = self.unknown_of[v as usize];
        if u == u32::MAX {
            return &[];
        }
        &self.nbr_list[self.nbr_start[u as usize] as usize..self.nbr_start[u as usize + 1] as usize]
    }
}
