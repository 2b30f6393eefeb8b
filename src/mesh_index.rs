//! §3.2–3.4 Look-ups on the triangle mesh shared by the decomposition, Stage 2 and depth: tables
//! of compressed rows (a vertex's neighbours, the triangles around an unknown) and a uniform grid
//! of triangle bounding boxes (the triangles near a point, pairs of triangles that may overlap).

use glam::DVec2;

/// A test mesh: `nx` × `ny` points `spacing` apart, row by row, two triangles a cell.
#[cfg(test)]
pub(crate) fn grid(nx: u32, ny: u32, spacing: f64) -> (Vec<DVec2>, Vec<[u32; 3]>) {
    let id = |x: u32, y: u32| y * nx + x;
    let rest = (0..nx * ny)
        .map(|i| DVec2::new(f64::from(i % nx), f64::from(i / nx)) * spacing)
        .collect();
    let mut triangles = Vec::new();
    for y in 0..ny.saturating_sub(1) {
        for x in 0..nx.saturating_sub(1) {
            triangles.push([id(x, y), id(x + 1, y), id(x + 1, y + 1)]);
            triangles.push([id(x, y), id(x + 1, y + 1), id(x, y + 1)]);
        }
    }
    (rest, triangles)
}

/// Rows of `u32`s stored one after another: row `r` is `list[start[r]..start[r + 1]]`.
#[derive(Clone, Debug, Default)]
pub struct Rows {
    start: Vec<u32>,
    list: Vec<u32>,
}

impl Rows {
    /// `n` rows; each pair `(r, x)` puts `x` in row `r`, rows keeping the pairs' order.
    pub fn from_pairs(n: usize, pairs: &[(u32, u32)]) -> Rows {
        let mut start = vec![0u32; n + 1];
        for &(r, _) in pairs {
            start[r as usize + 1] += 1;
        }
        for i in 0..n {
            start[i + 1] += start[i];
        }
        let mut fill = start.clone();
        let mut list = vec![0u32; pairs.len()];
        for &(r, x) in pairs {
            list[fill[r as usize] as usize] = x;
            fill[r as usize] += 1;
        }
        Rows { start, list }
    }

    /// Each vertex's neighbours along the triangles' edges, in increasing order.
    pub fn adjacency(n: usize, triangles: &[[u32; 3]]) -> Rows {
        let mut pairs: Vec<(u32, u32)> = Vec::with_capacity(triangles.len() * 6);
        for t in triangles {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                pairs.push((a, b));
                pairs.push((b, a));
            }
        }
        pairs.sort_unstable();
        pairs.dedup();
        Rows::from_pairs(n, &pairs)
    }

    pub fn row(&self, r: usize) -> &[u32] {
        match (self.start.get(r), self.start.get(r + 1)) {
            (Some(&a), Some(&b)) => &self.list[a as usize..b as usize],
            _ => &[],
        }
    }

    /// Each undirected edge of a symmetric table (an adjacency) once, as (smaller, larger).
    pub fn edges(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        (0..self.start.len().saturating_sub(1))
            .flat_map(move |a| self.row(a).iter().map(move |&b| (a, b as usize)))
            .filter(|(a, b)| a < b)
    }
}

/// Marks the vertices of `n` that lie on any of `loops` (the silhouette's vertex loops).
pub fn on_loops(n: usize, loops: &[Vec<u32>]) -> Vec<bool> {
    let mut on = vec![false; n];
    for &v in loops.iter().flatten() {
        on[v as usize] = true;
    }
    on
}

/// Splits the marked vertices into the groups that mesh `edges` connect: one list of vertices per
/// group, each in increasing order, the groups ordered by their first vertex.
pub fn connected_groups(marked: &[bool], edges: &[(usize, usize)]) -> Vec<Vec<u32>> {
    // Union–find with path halving; each group is named by its root.
    let mut parent: Vec<usize> = (0..marked.len()).collect();
    let root = |parent: &mut Vec<usize>, mut a: usize| {
        while parent[a] != a {
            parent[a] = parent[parent[a]];
            a = parent[a];
        }
        a
    };
    for &(i, j) in edges {
        if marked.get(i) == Some(&true) && marked.get(j) == Some(&true) {
            let (a, b) = (root(&mut parent, i), root(&mut parent, j));
            parent[a.max(b)] = a.min(b);
        }
    }
    let mut group_of = vec![usize::MAX; marked.len()];
    let mut groups: Vec<Vec<u32>> = Vec::new();
    for v in (0..marked.len()).filter(|&v| marked[v]) {
        let r = root(&mut parent, v);
        if group_of[r] == usize::MAX {
            group_of[r] = groups.len();
            groups.push(Vec::new());
        }
        groups[group_of[r]].push(v as u32);
    }
    groups
}

/// Most cells a single triangle is entered in; one stretched further (a wild deformation) is
/// left out rather than filling memory.
const MAX_CELLS_PER_TRIANGLE: usize = 4096;

/// A uniform grid over the mesh, cells about twice the mean triangle size, each listing the
/// triangles whose bounding boxes reach it. Triangles with a vertex that is not finite are left
/// out.
pub struct TriangleGrid {
    origin: DVec2,
    cell: f64,
    cols: usize,
    rows: usize,
    cells: Vec<Vec<u32>>,
}

impl TriangleGrid {
    pub fn new(vertices: &[DVec2], triangles: &[[u32; 3]]) -> Self {
        let (mut lo, mut hi) = (DVec2::splat(f64::MAX), DVec2::splat(f64::MIN));
        for v in vertices.iter().filter(|v| v.is_finite()) {
            lo = lo.min(*v);
            hi = hi.max(*v);
        }
        if lo.x > hi.x {
            (lo, hi) = (DVec2::ZERO, DVec2::ONE);
        }
        let area = ((hi - lo).x * (hi - lo).y).max(1.0);
        let cell = (area / triangles.len().max(1) as f64).sqrt().max(1e-3) * 2.0;
        let cols = (((hi - lo).x / cell).ceil() as usize).clamp(1, 4096);
        let rows = (((hi - lo).y / cell).ceil() as usize).clamp(1, 4096);
        let mut grid = TriangleGrid {
            origin: lo,
            cell,
            cols,
            rows,
            cells: vec![Vec::new(); cols * rows],
        };
        for (t, tri) in triangles.iter().enumerate() {
            let ps = tri.map(|i| vertices[i as usize]);
            if !ps.iter().all(|p| p.is_finite()) {
                continue;
            }
            let (a, b) = (
                grid.clamped(ps[0].min(ps[1]).min(ps[2])),
                grid.clamped(ps[0].max(ps[1]).max(ps[2])),
            );
            if (b.0 - a.0 + 1) * (b.1 - a.1 + 1) > MAX_CELLS_PER_TRIANGLE {
                continue;
            }
            for y in a.1..=b.1 {
                for x in a.0..=b.0 {
                    grid.cells[y * cols + x].push(t as u32);
                }
            }
        }
        grid
    }

    /// The cell (column, row) holding `p`, clamped onto the grid.
    fn clamped(&self, p: DVec2) -> (usize, usize) {
        let q = (p - self.origin) / self.cell;
        (
            (q.x.max(0.0) as usize).min(self.cols - 1),
            (q.y.max(0.0) as usize).min(self.rows - 1),
        )
    }

    /// The cell holding `p` (clamped onto the grid): the same for every point of one cell.
    pub fn cell_of(&self, p: DVec2) -> usize {
        let (x, y) = self.clamped(p);
        y * self.cols + x
    }

    /// The triangles whose boxes reach the cell of `p`; none off the grid.
    pub fn candidates(&self, p: DVec2) -> &[u32] {
        let q = (p - self.origin) / self.cell;
        if !(q.x >= 0.0 && q.y >= 0.0 && q.x < self.cols as f64 && q.y < self.rows as f64) {
            return &[];
        }
        &self.cells[q.y as usize * self.cols + q.x as usize]
    }

    /// Every cell's triangles, with the cell's number.
    pub fn cells(&self) -> impl Iterator<Item = (usize, &[u32])> {
        self.cells
            .iter()
            .enumerate()
            .map(|(k, c)| (k, c.as_slice()))
    }

    /// The cell size: about twice the mean triangle's side.
    pub fn cell(&self) -> f64 {
        self.cell
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn groups_are_what_the_edges_join_among_the_marked_vertices() {
        // 0–1–2–3–4 in a row; 2 is not marked, so it splits the row in two, and 5 stands alone.
        let marked = [true, true, false, true, true, true];
        let edges = [(0, 1), (1, 2), (2, 3), (3, 4), (4, 9)];
        let groups = connected_groups(&marked, &edges);
        assert_eq!(groups, vec![vec![0, 1], vec![3, 4], vec![5]]);
    }

    #[test]
    fn rows_keep_the_order_of_their_pairs() {
        let r = Rows::from_pairs(3, &[(2, 7), (0, 5), (2, 1), (0, 9)]);
        assert_eq!(r.row(0), &[5, 9]);
        assert!(r.row(1).is_empty());
        assert_eq!(r.row(2), &[7, 1]);
        assert!(r.row(3).is_empty());
    }

    #[test]
    fn adjacency_lists_each_neighbour_once_and_each_edge_once() {
        let a = Rows::adjacency(4, &[[0, 1, 2], [0, 2, 3]]);
        assert_eq!(a.row(0), &[1, 2, 3]);
        assert_eq!(a.row(2), &[0, 1, 3]);
        let edges: Vec<(usize, usize)> = a.edges().collect();
        assert_eq!(edges, vec![(0, 1), (0, 2), (0, 3), (1, 2), (2, 3)]);
    }

    #[test]
    fn the_grid_finds_the_triangle_under_a_point_and_leaves_out_broken_ones() {
        let v = [
            DVec2::new(0.0, 0.0),
            DVec2::new(10.0, 0.0),
            DVec2::new(0.0, 10.0),
            DVec2::new(10.0, 10.0),
            DVec2::new(f64::NAN, 3.0),
        ];
        let g = TriangleGrid::new(&v, &[[0, 1, 2], [1, 3, 2], [0, 1, 4]]);
        assert!(g.candidates(DVec2::new(2.0, 2.0)).contains(&0));
        assert!(g.candidates(DVec2::new(9.0, 9.0)).contains(&1));
        assert!(g.cells().all(|(_, c)| !c.contains(&2)));
        assert!(g.candidates(DVec2::new(-5.0, 2.0)).is_empty());
        assert_eq!(g.cell_of(DVec2::new(-5.0, -5.0)), 0);
    }
}
