//! §3.1 Triangulation: a constrained Delaunay triangulation of the silhouette polygons (spade),
//! refined so that triangles are well shaped and no larger than the sampling density allows.

use super::TemplateError;
use glam::DVec2;
use spade::handles::FixedFaceHandle;
use spade::{
    AngleLimit, ConstrainedDelaunayTriangulation, Point2, RefinementParameters, Triangulation,
};
use std::collections::{HashMap, HashSet};

/// Smallest angle the refinement aims for. A little above the promised 20° so that the few
/// triangles spade leaves near input corners still clear 20° almost everywhere.
const ANGLE_LIMIT_DEG: f64 = 25.0;
/// Refinement stops adding points here, so a tiny density on a huge image cannot hang the page.
pub const MAX_STEINER_POINTS: usize = 150_000;

/// A triangle mesh in image pixels. Triangles are counter-clockwise in spade's y-up sense,
/// which is clockwise on screen; every triangle has the same orientation.
#[derive(Clone, Debug, Default)]
pub struct Mesh {
    pub vertices: Vec<DVec2>,
    pub triangles: Vec<[u32; 3]>,
    /// Closed boundary loops as vertex indices, recovered from the final mesh (refinement splits
    /// boundary edges): the outer loop first.
    pub boundary: Vec<Vec<u32>>,
    /// False if refinement hit [`MAX_STEINER_POINTS`] before meeting the quality targets.
    pub refinement_complete: bool,
}

/// Triangulates the loops (outer first, holes after) with triangles of area at most `max_area`.
pub fn triangulate(loops: &[Vec<DVec2>], max_area: f64) -> Result<Mesh, TemplateError> {
    let mut points = Vec::new();
    let mut edges = Vec::new();
    for l in loops {
        let base = points.len();
        let n = l.len();
        for (i, p) in l.iter().enumerate() {
            points.push(Point2::new(p.x, p.y));
            edges.push([base + i, base + (i + 1) % n]);
        }
    }
    if points.len() < 3 {
        return Err(TemplateError::Mesh(
            "the silhouette is too small to triangulate".into(),
        ));
    }
    let mut conflicts = 0usize;
    let mut cdt: ConstrainedDelaunayTriangulation<Point2<f64>> =
        ConstrainedDelaunayTriangulation::try_bulk_load_cdt(points, edges, |_| conflicts += 1)
            .map_err(|e| TemplateError::Mesh(format!("{e:?}")))?;
    if conflicts > 0 {
        return Err(TemplateError::Mesh(format!(
            "{conflicts} silhouette edges cross each other"
        )));
    }
    let params = RefinementParameters::<f64>::new()
        .exclude_outer_faces(true)
        .with_angle_limit(AngleLimit::from_deg(ANGLE_LIMIT_DEG))
        .with_max_allowed_area(max_area)
        .with_max_additional_vertices(MAX_STEINER_POINTS);
    let result = cdt.refine(params);
    let excluded: HashSet<FixedFaceHandle<spade::handles::InnerTag>> =
        result.excluded_faces.into_iter().collect();

    let mut remap: HashMap<usize, u32> = HashMap::new();
    let mut vertices = Vec::new();
    let mut triangles = Vec::new();
    for face in cdt.inner_faces() {
        if excluded.contains(&face.fix()) {
            continue;
        }
        let mut tri = [0u32; 3];
        for (k, v) in face.vertices().iter().enumerate() {
            let id = *remap.entry(v.fix().index()).or_insert_with(|| {
                let p = v.position();
                vertices.push(DVec2::new(p.x, p.y));
                (vertices.len() - 1) as u32
            });
            tri[k] = id;
        }
        triangles.push(tri);
    }
    if triangles.is_empty() {
        return Err(TemplateError::Mesh(
            "the silhouette encloses no area".into(),
        ));
    }
    let boundary = boundary_loops(&vertices, &triangles);
    Ok(Mesh {
        vertices,
        triangles,
        boundary,
        refinement_complete: result.refinement_complete,
    })
}

/// Chains the edges used by exactly one triangle into loops; the loop of largest area comes first.
pub fn boundary_loops(vertices: &[DVec2], triangles: &[[u32; 3]]) -> Vec<Vec<u32>> {
    let mut directed: HashSet<(u32, u32)> = HashSet::with_capacity(triangles.len() * 3);
    for t in triangles {
        for k in 0..3 {
            directed.insert((t[k], t[(k + 1) % 3]));
        }
    }
    let mut next: HashMap<u32, u32> = HashMap::new();
    for &(a, b) in &directed {
        if !directed.contains(&(b, a)) {
            next.insert(a, b);
        }
    }
    let mut starts: Vec<u32> = next.keys().copied().collect();
    starts.sort_unstable();
    let mut loops = Vec::new();
    for s in starts {
        let mut cur = s;
        let mut l = Vec::new();
        while let Some(n) = next.remove(&cur) {
            l.push(cur);
            cur = n;
        }
        if !l.is_empty() {
            loops.push(l);
        }
    }
    let area = |l: &Vec<u32>| {
        let p: Vec<DVec2> = l.iter().map(|&i| vertices[i as usize]).collect();
        super::contour::signed_area(&p).abs()
    };
    loops.sort_by(|a, b| area(b).total_cmp(&area(a)));
    loops
}

/// Smallest interior angle of a triangle, in degrees.
pub fn min_angle_deg(a: DVec2, b: DVec2, c: DVec2) -> f64 {
    let ang = |p: DVec2, q: DVec2, r: DVec2| (q - p).angle_to(r - p).abs().to_degrees();
    ang(a, b, c).min(ang(b, c, a)).min(ang(c, a, b))
}

pub fn triangle_area(a: DVec2, b: DVec2, c: DVec2) -> f64 {
    0.5 * (b - a).perp_dot(c - a)
}

/// Even–odd point-in-polygon over all loops (holes included).
pub fn inside_loops(p: DVec2, loops: &[Vec<DVec2>]) -> bool {
    let mut inside = false;
    for l in loops {
        let n = l.len();
        for i in 0..n {
            let (a, b) = (l[i], l[(i + 1) % n]);
            if (a.y > p.y) != (b.y > p.y) && p.x < a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x) {
                inside = !inside;
            }
        }
    }
    inside
}

#[cfg(test)]
mod tests {
    use super::super::contour::{resample_closed, signed_area};
    use super::*;

    fn check_covers(loops: &[Vec<DVec2>], max_area: f64) -> Mesh {
        let m = triangulate(loops, max_area).unwrap();
        let poly_area: f64 = loops.iter().map(|l| signed_area(l)).sum();
        let areas: Vec<f64> = m
            .triangles
            .iter()
            .map(|t| {
                triangle_area(
                    m.vertices[t[0] as usize],
                    m.vertices[t[1] as usize],
                    m.vertices[t[2] as usize],
                )
            })
            .collect();
        // One orientation for all triangles.
        assert!(areas.iter().all(|a| a.signum() == areas[0].signum()));
        let total: f64 = areas.iter().map(|a| a.abs()).sum();
        assert!(
            (total - poly_area).abs() / poly_area < 1e-9,
            "{total} vs {poly_area}"
        );
        for t in &m.triangles {
            let c =
                (m.vertices[t[0] as usize] + m.vertices[t[1] as usize] + m.vertices[t[2] as usize])
                    / 3.0;
            assert!(inside_loops(c, loops), "centroid {c} outside");
            assert!(areas.iter().all(|a| a.abs() <= max_area * 1.0001));
        }
        m
    }

    #[test]
    fn square_with_hole_is_covered_exactly_with_good_angles() {
        let sq = |x0: f64, y0: f64, s: f64| {
            vec![
                DVec2::new(x0, y0),
                DVec2::new(x0 + s, y0),
                DVec2::new(x0 + s, y0 + s),
                DVec2::new(x0, y0 + s),
            ]
        };
        let outer = resample_closed(&sq(0.0, 0.0, 100.0), 10.0);
        let mut hole = resample_closed(&sq(30.0, 30.0, 40.0), 10.0);
        hole.reverse();
        let m = check_covers(&[outer, hole], 60.0);
        assert_eq!(m.boundary.len(), 2);
        let worst = m
            .triangles
            .iter()
            .map(|t| {
                min_angle_deg(
                    m.vertices[t[0] as usize],
                    m.vertices[t[1] as usize],
                    m.vertices[t[2] as usize],
                )
            })
            .fold(180.0, f64::min);
        assert!(worst >= 20.0, "worst angle {worst}");
    }

    #[test]
    fn l_shape_is_covered() {
        let l = vec![
            DVec2::new(0.0, 0.0),
            DVec2::new(20.0, 0.0),
            DVec2::new(20.0, 60.0),
            DVec2::new(60.0, 60.0),
            DVec2::new(60.0, 80.0),
            DVec2::new(0.0, 80.0),
        ];
        let l = resample_closed(&l, 8.0);
        let m = check_covers(&[l], 40.0);
        assert_eq!(m.boundary.len(), 1);
    }

    #[test]
    fn crossing_loops_are_an_error_not_a_panic() {
        let bow = vec![
            DVec2::new(0.0, 0.0),
            DVec2::new(10.0, 10.0),
            DVec2::new(10.0, 0.0),
            DVec2::new(0.0, 10.0),
        ];
        assert!(triangulate(&[bow], 10.0).is_err());
    }
}
