//! Plane geometry shared by §3.2–3.4: which side of a triangle a point is on, where a ray
//! meets a segment (a needle meeting a sketched curve, a limb's width measured across a bone), and
//! how far a point is from a segment (the limbs of the figures §4's motions are drawn as).

use glam::{DVec2, Vec2};

/// The distance from `p` to segment `a b` (a segment of no length is its end point).
pub fn segment_distance(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    let ab = b - a;
    let u = ((p - a).dot(ab) / ab.length_squared().max(1e-12)).clamp(0.0, 1.0);
    p.distance(a + ab * u)
}

/// [`segment_distance`] in single precision, for pictures drawn pixel by pixel.
pub fn segment_distance_f32(p: Vec2, a: Vec2, b: Vec2) -> f32 {
    let ab = b - a;
    let u = ((p - a).dot(ab) / ab.length_squared().max(1e-6)).clamp(0.0, 1.0);
    p.distance(a + ab * u)
}

/// Whether `p` lies in triangle `a b c` (either orientation; the edges count as inside).
pub fn in_triangle(p: DVec2, a: DVec2, b: DVec2, c: DVec2) -> bool {
    let d1 = (b - a).perp_dot(p - a);
    let d2 = (c - b).perp_dot(p - b);
    let d3 = (a - c).perp_dot(p - c);
    (d1 >= 0.0 && d2 >= 0.0 && d3 >= 0.0) || (d1 <= 0.0 && d2 <= 0.0 && d3 <= 0.0)
}

/// How far along the ray `origin + s·dir` (s > 0) it meets segment `a b`, if it does; a ray
/// parallel to the segment never does.
pub fn ray_segment(origin: DVec2, dir: DVec2, a: DVec2, b: DVec2) -> Option<f64> {
    let e = b - a;
    let denom = dir.perp_dot(e);
    if denom.abs() < 1e-12 {
        return None;
    }
    let s = (a - origin).perp_dot(e) / denom;
    let u = (a - origin).perp_dot(dir) / denom;
    (s > 0.0 && (0.0..=1.0).contains(&u)).then_some(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn points_and_rays() {
        let (a, b, c) = (DVec2::ZERO, DVec2::new(4.0, 0.0), DVec2::new(0.0, 4.0));
        assert!(in_triangle(DVec2::new(1.0, 1.0), a, b, c));
        assert!(in_triangle(DVec2::new(1.0, 1.0), a, c, b));
        assert!(!in_triangle(DVec2::new(3.0, 3.0), a, b, c));
        let hit = ray_segment(
            DVec2::ZERO,
            DVec2::Y,
            DVec2::new(-5.0, 3.0),
            DVec2::new(5.0, 3.0),
        );
        assert!((hit.unwrap_or(0.0) - 3.0).abs() < 1e-12);
        assert_eq!(
            ray_segment(
                DVec2::ZERO,
                -DVec2::Y,
                DVec2::new(-5.0, 3.0),
                DVec2::new(5.0, 3.0)
            ),
            None
        );
        assert_eq!(
            ray_segment(
                DVec2::ZERO,
                DVec2::X,
                DVec2::new(-5.0, 3.0),
                DVec2::new(5.0, 3.0)
            ),
            None
        );
    }
}
