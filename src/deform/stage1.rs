//! §3.3.1–3.3.2 Stage 1, the variable-length needle model: each vertex keeps its coordinates in
//! its bone's frame (how far along the bone, how far out to the side); a posed bone carries them
//! along, and the needle length (the sideways distance) scales by the reciprocal of the bone's
//! stretch, so each region keeps its area under squash and stretch (Fig. 3). Past a bone's ends
//! (the top of a head, a hand, a foot) the needle starts at the end joint, keeps its angle to the
//! bone and its length scales by the same reciprocal, as the paper's needles do: a cap keeps its
//! shape, smaller when the bone stretches and larger when it squashes, rather than being drawn
//! out along the bone with it.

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
            .map(|(&b, &local)| {
                place(
                    &rest[b as usize],
                    &posed[b as usize],
                    local,
                    scale[b as usize],
                )
            })
            .collect()
    }
}

/// Where a needle at rest-frame coordinates `(along, across)` ends on the posed bone, with the
/// bone's `(along, across)` scales. Along the bone both coordinates scale (the rest length times
/// the stretch is the posed length, which keeps regions continuous); past an end the needle
/// pivots at that end and its whole length scales like the sideways ones.
fn place(
    rest: &BoneFrame,
    posed: &BoneFrame,
    (along, across): (f64, f64),
    (sa, sc): (f64, f64),
) -> DVec2 {
    if along > rest.length {
        let end = posed.point(rest.length * sa, 0.0);
        end + (posed.dir * (along - rest.length) + posed.dir.perp() * across) * sc
    } else if along < 0.0 {
        posed.origin + (posed.dir * along + posed.dir.perp() * across) * sc
    } else {
        posed.point(along * sa, across * sc)
    }
}

/// How a bone scales its needles' (along, across) coordinates.
fn scales(rest: &BoneFrame, posed: &BoneFrame, preserve_area: bool) -> (f64, f64) {
    let s = stretch(rest, posed);
    (s, if preserve_area { 1.0 / s } else { 1.0 })
}

/// Where the bone from `rest` to `posed` carries the rest point `p`, as if `p` hung on its needle.
pub fn carry(rest: &BoneFrame, posed: &BoneFrame, p: DVec2, preserve_area: bool) -> DVec2 {
    place(
        rest,
        posed,
        rest.local(p),
        scales(rest, posed, preserve_area),
    )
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
    fn caps_past_the_ends_keep_their_shape_and_scale_by_the_reciprocal() {
        let rest = [BoneFrame {
            origin: DVec2::ZERO,
            dir: DVec2::X,
            length: 10.0,
        }];
        // A semicircular cap of radius 2 past the far end, and one before the start.
        let cap: Vec<DVec2> = (0..=8)
            .map(|k| {
                let a = std::f64::consts::PI * (k as f64 / 8.0 - 0.5);
                DVec2::new(10.0 + 2.0 * a.cos(), 2.0 * a.sin())
            })
            .collect();
        let back: Vec<DVec2> = cap.iter().map(|p| DVec2::new(10.0 - p.x, p.y)).collect();
        let all: Vec<DVec2> = cap.iter().chain(&back).copied().collect();
        let n = Needles::new(&all, &vec![0; all.len()], &rest);
        for s in [0.5, 2.0] {
            let posed = [BoneFrame {
                origin: DVec2::new(1.0, 1.0),
                dir: DVec2::Y,
                length: 10.0 * s,
            }];
            let out = n.apply(&rest, &posed, true);
            let end = DVec2::new(1.0, 1.0 + 10.0 * s);
            for (k, p) in out[..cap.len()].iter().enumerate() {
                // Radius 2/s about the posed end, at the same angle to the bone.
                let d = *p - end;
                assert!(
                    (d.length() - 2.0 / s).abs() < 1e-9,
                    "stretch {s}, point {k}: {d}"
                );
                let rest_angle = (cap[k] - DVec2::new(10.0, 0.0)).to_angle();
                assert!(
                    (DVec2::X.angle_to(rest[0].dir) + DVec2::Y.angle_to(d) - rest_angle).abs()
                        < 1e-9
                );
            }
            for p in &out[cap.len()..] {
                assert!(((*p - posed[0].origin).length() - 2.0 / s).abs() < 1e-9);
            }
            // Without area preservation the caps keep their size.
            let same = n.apply(&rest, &posed, false);
            assert!(((same[4] - end).length() - 2.0).abs() < 1e-9);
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
