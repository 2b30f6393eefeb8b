//! §3.3.3 Stage 2's linear system: the RSI Laplacian rows of the joint-area silhouette (their two
//! coefficients from the rest shape), the edge rows, the normal matrix they make (factorised once
//! per joint area), the energy, each edge's fitted direction, and one global solve.

use super::*;
use crate::mesh_index::Rows;

pub(super) fn rsi_coefficients(prev: DVec2, v: DVec2, next: DVec2) -> (f64, f64) {
    // δ = v − (prev+next)/2 = a·t + b·perp(t) with t = next − prev: invariant to rotation and scale.
    let t = next - prev;
    let len2 = t.length_squared().max(1e-12);
    let d = v - (prev + next) * 0.5;
    (d.dot(t) / len2, d.dot(t.perp()) / len2)
}

/// The sparse Cholesky factor of the symmetric matrix whose lower triangle is `triplets`.
pub(super) fn cholesky(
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
        let tri_sign: Vec<f64> = rest_area.iter().map(|a| a.signum()).collect();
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
        let (lap_start, lap_entries) = if w_lap > 0.0 {
            laplacian_rows(loops, rest, unknown, &unknown_of)
        } else {
            (vec![0], Vec::new())
        };
        let edge_unknowns = edges
            .iter()
            .map(|&(i, j)| (unknown_of[i as usize], unknown_of[j as usize]))
            .collect();
        let mut pairs = Vec::with_capacity(2 * edges.len());
        for &(i, j) in &edges {
            for (a, b) in [(i, j), (j, i)] {
                if unknown_of[a as usize] != u32::MAX {
                    pairs.push((unknown_of[a as usize], b));
                }
            }
        }
        let nbr = Rows::from_pairs(unknowns.len(), &pairs);
        let mut contour_nbrs = HashMap::new();
        for l in loops {
            let n = l.len();
            for k in 0..n {
                if unknown[l[k] as usize] {
                    contour_nbrs.insert(l[k], (l[(k + n - 1) % n], l[(k + 1) % n]));
                }
            }
        }
        let mut pairs = Vec::with_capacity(3 * moving.len());
        for (k, t) in moving.iter().enumerate() {
            for &v in t {
                if unknown_of[v as usize] != u32::MAX {
                    pairs.push((unknown_of[v as usize], k as u32));
                }
            }
        }
        let vtri = Rows::from_pairs(unknowns.len(), &pairs);
        let tri_unknowns = moving
            .iter()
            .map(|t| t.map(|v| unknown_of[v as usize]))
            .collect();
        // The area held is that of the triangles all of whose edges are held to length: one that
        // joins two parts that only touch stretches as they part, and holding it would squeeze
        // the rest of the joint area to make up for it.
        let (held, held_sign): (Vec<[u32; 3]>, Vec<f64>) = moving
            .iter()
            .zip(&tri_sign)
            .filter(|(t, _)| {
                (0..3).all(|k| {
                    let (a, b) = (t[k], t[(k + 1) % 3]);
                    let moves = unknown[a as usize] || unknown[b as usize];
                    !moves || edge_index.contains_key(&(a, b)) || edge_index.contains_key(&(b, a))
                })
            })
            .map(|(t, &s)| (*t, s))
            .unzip();
        let rim = JointSolver::rim_of(&held, &held_sign, &unknown_of);
        let mut solver = JointSolver {
            unknown_of,
            unknowns,
            edges,
            triangles,
            tri_vertices: moving,
            tri_unknowns,
            tri_sign,
            tri_floor,
            rim,
            held,
            nbr,
            vtri,
            contour_nbrs,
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

    pub(super) fn lap_rows(&self) -> impl Iterator<Item = &[(u32, u8, f64, u32)]> {
        self.lap_start
            .windows(2)
            .map(|w| &self.lap_entries[w[0] as usize..w[1] as usize])
    }

    pub(super) fn factorise(&mut self) -> Result<(), DeformError> {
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

    /// The unit direction of every edge. While some moving triangle is crossed (`upright` false):
    /// its triangles' best-fit rotations applied to its target, which always describe upright
    /// triangles. Once none is: the edge's own direction, for which the global step minimises a
    /// function that touches the edge term from above at `x` (as stress majorisation does), so
    /// the energy falls faster — and the flip-safe step keeps the mesh upright from there.
    pub(super) fn directions(
        &self,
        x: &[DVec2],
        targets: &[DVec2],
        units: &[DVec2],
        stage1: &[DVec2],
        upright: bool,
        out: &mut [DVec2],
    ) {
        if upright {
            for (k, d) in out.iter_mut().enumerate() {
                let (i, j) = self.edges[k];
                *d = (x[j as usize] - x[i as usize])
                    .try_normalize()
                    .unwrap_or(units[k]);
            }
            return;
        }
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

    /// What the fixed vertices and the anchor put into the right-hand side: the same in every
    /// iteration.
    pub(super) fn base(&self, stage1: &[DVec2]) -> Vec<f64> {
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
    pub(super) fn global_step(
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

    pub(super) fn neighbours(&self, v: u32) -> &[u32] {
        match self.unknown_of[v as usize] {
            u32::MAX => &[],
            u => self.nbr.row(u as usize),
        }
    }
}

/// The rows of the silhouette's rotation-invariant Laplacian (§3.3.3), two per moving
/// contour vertex: each a run of (vertex, coordinate, coefficient, unknown or `u32::MAX` when
/// fixed) in `entries`, from `start[r]` to `start[r + 1]`.
#[allow(clippy::type_complexity)]
fn laplacian_rows(
    loops: &[Vec<u32>],
    rest: &[DVec2],
    unknown: &[bool],
    unknown_of: &[u32],
) -> (Vec<u32>, Vec<(u32, u8, f64, u32)>) {
    let var = |v: u32, c: u8| match unknown_of[v as usize] {
        u32::MAX => u32::MAX,
        u => 2 * u + u32::from(c),
    };
    let mut lap_start = vec![0u32];
    let mut lap_entries = Vec::new();
    for l in loops {
        let n = l.len();
        for k in 0..n {
            let (p, v, q) = (l[(k + n - 1) % n], l[k], l[(k + 1) % n]);
            if !unknown[v as usize] {
                continue;
            }
            let (a, b) = rsi_coefficients(rest[p as usize], rest[v as usize], rest[q as usize]);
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
    (lap_start, lap_entries)
}
