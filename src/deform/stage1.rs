//! §3.3.1–3.3.2 Stage 1, the variable-length needle model: each vertex keeps its coordinates in
//! its bone's frame (how far along the bone, how far out to the side); a posed bone carries them
//! along, and the needle length (the sideways distance) scales by the reciprocal of the bone's
//! stretch, so each region keeps its area under squash and stretch (Fig. 3: "the area enclosed
//! by the boundary can be maintained"). Past a bone's ends (the top of a head, a hand, a foot)
//! the same holds: a cap follows the bone's stretch along it and its reciprocal across it, so
//! the whole silhouette keeps its area however far it reaches past the bone — the paper's
//! literal reading (the cap's whole needle scaled by the reciprocal) would scale a cap's area by
//! 1/s² and the character's by up to that.

use crate::rig::BoneFrame;
use glam::DVec2;

/// Stretch is clamped to this range so a collapsed or wildly stretched bone stays finite.
pub const MIN_STRETCH: f64 = 1e-2;
pub const MAX_STRETCH: f64 = 1e2;

/// How much a posed bone is stretched relative to its rest length.
pub fn stretch(rest: &BoneFrame, posed: &BoneFrame) -> f64 {
    (posed.length / rest.length).clamp(MIN_STRETCH, MAX_STRETCH)
}

/// Every vertex's needle: its bone, and its (along, across) coordinates in the rest bone frame.
#[derive(Clone, Debug)]
pub struct Needles {
    bone: Vec<u32>,
    local: Vec<(f64, f64)>,
}

impl Needles {
    pub fn new(rest: &[DVec2], region: &[u32], rest_frames: &[BoneFrame]) -> Self {
        let local = rest
            .iter()
            .zip(region)
            .map(|(p, &b)| rest_frames[b as usize].local(*p))
            .collect();
        Needles {
            bone: region.to_vec(),
            local,
        }
    }

    /// Stage 1 positions for posed bone frames. With `preserve_area` off the needles keep their
    /// length and the character grows or shrinks with its bones (the squash-and-stretch demo).
    pub fn apply(
        &self,
        rest: &[BoneFrame],
        posed: &[BoneFrame],
        preserve_area: bool,
    ) -> Vec<DVec2> {
        let scale: Vec<(f64, f64)> = rest
            .iter()
            .zip(posed)
            .map(|(r, p)| scales(r, p, preserve_area))
            .collect();
        self.bone
            .iter()
            .zip(&self.local)
            .map(|(&b, &local)| place(&posed[b as usize], local, scale[b as usize]))
            .collect()
    }
}

/// Where a needle at rest-frame coordinates `(along, across)` ends on the posed bone, with the
/// bone's `(along, across)` scales: a map of determinant `sa·sc` (1 with area preservation),
/// the same along the bone and past its ends, so regions stay continuous at the end joints.
fn place(posed: &BoneFrame, (along, across): (f64, f64), (sa, sc): (f64, f64)) -> DVec2 {
    posed.point(along * sa, across * sc)
}

/// How a bone scales its needles' (along, across) coordinates.
fn scales(rest: &BoneFrame, posed: &BoneFrame, preserve_area: bool) -> (f64, f64) {
    let s = stretch(rest, posed);
    (s, if preserve_area { 1.0 / s } else { 1.0 })
}

/// Where the bone from `rest` to `posed` carries the rest point `p`, as if `p` hung on its needle.
pub fn carry(rest: &BoneFrame, posed: &BoneFrame, p: DVec2, preserve_area: bool) -> DVec2 {
    place(posed, rest.local(p), scales(rest, posed, preserve_area))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stretching_a_bone_preserves_area_exactly_within_its_region() {
        let rest = [BoneFrame {
            origin: DVec2::ZERO,
            dir: DVec2::X,
            length: 10.0,
        }];
        let square = [
            DVec2::new(0.0, -2.0),
            DVec2::new(10.0, -2.0),
            DVec2::new(10.0, 2.0),
            DVec2::new(0.0, 2.0),
        ];
        let n = Needles::new(&square, &[0; 4], &rest);
        let posed = [BoneFrame {
            origin: DVec2::new(5.0, 5.0),
            dir: DVec2::Y,
            length: 20.0,
        }];
        let out = n.apply(&rest, &posed, true);
        let area = |p: &[DVec2]| {
            (0..p.len())
                .map(|i| p[i].perp_dot(p[(i + 1) % p.len()]))
                .sum::<f64>()
                .abs()
                * 0.5
        };
        assert!((area(&out) - 40.0).abs() < 1e-9);
        assert!(
            (out[1] - DVec2::new(5.0 + 1.0, 25.0)).length() < 1e-9,
            "{:?}",
            out[1]
        );
        let grown = n.apply(&rest, &posed, false);
        assert!((area(&grown) - 80.0).abs() < 1e-9);
    }

    #[test]
    fn a_bottle_whose_bone_stops_short_of_its_ends_keeps_its_area() {
        // Issue 28's bottle: one bone from 20 to 80 inside a body 0..100 long, 30 wide, with a
        // round cap at each end, squashed and stretched 0.5×–2×.
        let rest = [BoneFrame {
            origin: DVec2::new(20.0, 0.0),
            dir: DVec2::X,
            length: 60.0,
        }];
        let outline: Vec<DVec2> = (0..64)
            .map(|k| {
                let a = std::f64::consts::TAU * k as f64 / 64.0;
                let (c, s) = (a.cos(), a.sin());
                // A stadium: straight sides, caps of radius 15 past x = 15 and 85.
                let x = if c >= 0.0 {
                    85.0 + 15.0 * c
                } else {
                    15.0 + 15.0 * c
                };
                DVec2::new(x, 15.0 * s)
            })
            .collect();
        let area = |p: &[DVec2]| {
            (0..p.len())
                .map(|i| p[i].perp_dot(p[(i + 1) % p.len()]))
                .sum::<f64>()
                .abs()
                * 0.5
        };
        let n = Needles::new(&outline, &vec![0; outline.len()], &rest);
        let a0 = area(&outline);
        for s in [0.5, 0.6, 1.5, 2.0] {
            let posed = [BoneFrame {
                origin: DVec2::new(3.0, 7.0),
                dir: DVec2::from_angle(0.7),
                length: 60.0 * s,
            }];
            let kept = n.apply(&rest, &posed, true);
            assert!((area(&kept) / a0 - 1.0).abs() < 1e-9, "stretch {s}");
            // Without area preservation the area follows the stretch.
            let grown = n.apply(&rest, &posed, false);
            assert!((area(&grown) / a0 - s).abs() < 1e-9, "stretch {s}");
        }
    }

    #[test]
    fn collapsed_and_huge_bones_stay_finite() {
        let rest = [BoneFrame {
            origin: DVec2::ZERO,
            dir: DVec2::X,
            length: 10.0,
        }];
        let n = Needles::new(&[DVec2::new(3.0, 4.0)], &[0], &rest);
        for length in [0.0, 1e-12, 1e9] {
            let posed = [BoneFrame {
                origin: DVec2::ZERO,
                dir: DVec2::X,
                length,
            }];
            assert!(n.apply(&rest, &posed, true)[0].is_finite());
        }
    }
}
