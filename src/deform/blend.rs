//! §3.3.3 Stage 2's joint areas and where their iterations start. A joint area is the band of
//! each bone within a few half-widths (at most half the bone) of a joint it shares with another
//! bone, plus, as §3.2 has it, every vertex of a joint triangle. Stage 1 moves each side of a
//! joint rigidly with its own bone, which leaves crossed triangles on the inside of a bend; the
//! iterations instead start from a guess in which every band vertex turns about the joint by a
//! share of the angle between the two bones: none at the band's far edge, half the bend where the
//! vertex is as deep into one bone as into the other. A point at distance `c` from the bone line
//! then has a Jacobian of about `1 − c·bend / (2·band)`, so a band longer than `bend · c / 2`
//! (1.2 half-widths for 135°) gives a guess without folds, which the iterations only refine.

use super::stage1::carry;
use crate::geom::ray_segment;
use crate::rig::{BoneFrame, Rig};
use glam::DVec2;

/// The band around a wide joint (a torso where the arms meet) is capped at this many band lengths
/// from the joint, so a shoulder does not take in the whole chest.
const CAP: f64 = 2.0;
/// The two sides of a joint whose distances to the silhouette differ by more than this are not
/// the same limb's (see [`half_width`]).
const ACROSS: f64 = 3.0;

/// How wide a limb is at a joint, across bone `dir`, from the distances from the joint to the
/// silhouette along both perpendiculars: their mean (the limb's half-width, wherever across it
/// the joint was drawn), unless one is more than `ACROSS` times the other, when that ray has run on
/// into another part of the figure and the nearer one is the limb's (a robot's arm hanging
/// against its torso: 15 px to the arm's outer edge, 150 px through the torso). With the further
/// one the shoulder's band took in the torso's top, and to keep the joint area's area Stage 2
/// pulled it down into a V between the neck and the raised arms. The nearest silhouette point if
/// neither ray meets it (a joint outside the shape).
fn half_width(rest: &[DVec2], loops: &[Vec<u32>], centre: DVec2, dir: DVec2) -> f64 {
    let hit = |ray: DVec2| {
        let mut best = f64::INFINITY;
        for l in loops {
            for k in 0..l.len() {
                let (a, b) = (rest[l[k] as usize], rest[l[(k + 1) % l.len()] as usize]);
                if let Some(s) = ray_segment(centre, ray, a, b) {
                    best = best.min(s);
                }
            }
        }
        best
    };
    let (left, right) = (hit(dir.perp()), hit(-dir.perp()));
    match (left.is_finite(), right.is_finite()) {
        (true, true) if left.max(right) > ACROSS * left.min(right) => left.min(right),
        (true, true) => 0.5 * (left + right),
        (true, false) => left,
        (false, true) => right,
        (false, false) => loops
            .iter()
            .flatten()
            .map(|&v| rest[v as usize].distance(centre))
            .fold(f64::INFINITY, f64::min),
    }
}

/// A shared joint and, for each of its bones, how far the band reaches into that bone.
struct Band {
    joint: usize,
    centre: DVec2,
    bones: Vec<(u32, f64)>,
}

/// One joint-area vertex that turns with a neighbouring bone.
#[derive(Clone, Copy, Debug)]
struct Entry {
    vertex: u32,
    own: u32,
    other: u32,
    joint: u32,
    /// Share of the turn towards `other`: ½ at the joint, 0 at the band's far edge.
    weight: f64,
}

#[derive(Clone, Debug, Default)]
pub struct JointBlend {
    entries: Vec<Entry>,
}

impl JointBlend {
    /// Marks the band vertices in `area` and records how each of them turns. `radii[j]` is the
    /// band length at joint `j` in half-widths of the limb across each bone (see [`half_width`]);
    /// 0 gives that joint no band.
    pub fn new(
        rest: &[DVec2],
        region: &[u32],
        loops: &[Vec<u32>],
        rig: &Rig,
        rest_frames: &[BoneFrame],
        radii: &[f64],
        area: &mut [bool],
    ) -> Self {
        // For every shared joint: its position and, for each of its bones, the band length: the
        // given number of half-widths across that bone, but at most half the bone.
        let joints: Vec<Band> = rig
            .shared_joints()
            .into_iter()
            .map(|j| {
                let centre = rig.joint(j);
                let bones = (0..rig.bones.len())
                    .filter(|&b| rig.bones[b].contains(&j))
                    .filter_map(|b| {
                        let f = &rest_frames[b];
                        let radius = radii.get(j).copied().unwrap_or(0.0);
                        if radius <= 0.0 {
                            return None;
                        }
                        let reach =
                            (radius * half_width(rest, loops, centre, f.dir)).min(0.5 * f.length);
                        (reach.is_finite() && reach > 0.0).then_some((b as u32, reach))
                    })
                    .collect();
                Band {
                    joint: j,
                    centre,
                    bones,
                }
            })
            .collect();
        // How far `p` reaches into bone `b` from joint `j` (negative: past the joint).
        let depth_into = |b: u32, j: usize, centre: DVec2, p: DVec2| {
            let [a, c] = rig.bones[b as usize];
            let far = rig.joint(if a == j { c } else { a });
            (p - centre).dot((far - centre).normalize_or_zero())
        };
        let mut entries = Vec::new();
        for (v, (&p, &own)) in rest.iter().zip(region).enumerate() {
            // Over every shared joint of this vertex's bone and every other bone there, the share
            // of the turn towards that bone: ½ where the vertex is as deep into one bone as into
            // the other, falling to 0 a band length into its own. It depends only on where the
            // vertex is, not on which region it was given, so the two sides of a joint agree.
            let mut best: Option<Entry> = None;
            for Band {
                joint: j,
                centre,
                bones,
            } in &joints
            {
                let Some(&(_, mine_reach)) = bones.iter().find(|(b, _)| *b == own) else {
                    continue;
                };
                if p.distance(*centre) > CAP * mine_reach {
                    continue;
                }
                let mine = depth_into(own, *j, *centre, p) / mine_reach;
                for &(other, reach) in bones.iter().filter(|(b, _)| *b != own) {
                    let theirs = depth_into(other, *j, *centre, p) / reach;
                    let t = (0.5 * (mine - theirs)).clamp(-1.0, 1.0);
                    let weight = 0.5 * (1.0 - t);
                    if weight > 0.0 && best.is_none_or(|e| weight > e.weight) {
                        best = Some(Entry {
                            vertex: v as u32,
                            own,
                            other,
                            joint: *j as u32,
                            weight,
                        });
                    }
                }
            }
            if let Some(e) = best {
                area[v] = true;
                entries.push(e);
            }
            // Whatever lies within a band length of a joint is part of its joint area, whichever
            // bone it belongs to: a shoulder also bends the side of the chest below it.
            // A joint with no band (joint area 0: the paper's joint triangles only) adds nothing.
            let near = |band: &Band| {
                let reach = band.bones.iter().map(|b| b.1).reduce(f64::min);
                reach.is_some_and(|r| p.distance(band.centre) < r)
            };
            if joints.iter().any(near) {
                area[v] = true;
            }
        }
        JointBlend { entries }
    }

    /// The starting guess, written into `x` (which holds Stage 1): every band vertex turned about
    /// its posed joint by its share of the angle from its own bone's placement to the other
    /// bone's, its distance from the joint blended the same way. Only band vertices change.
    #[allow(clippy::too_many_arguments)]
    pub fn start_into(
        &self,
        rest: &[DVec2],
        stage1: &[DVec2],
        rest_frames: &[BoneFrame],
        frames: &[BoneFrame],
        joints: &[DVec2],
        preserve_area: bool,
        x: &mut [DVec2],
    ) {
        for e in &self.entries {
            let v = e.vertex as usize;
            let centre = joints[e.joint as usize];
            let mine = stage1[v] - centre;
            let theirs = carry(
                &rest_frames[e.other as usize],
                &frames[e.other as usize],
                rest[v],
                preserve_area,
            ) - centre;
            let turn = mine.perp_dot(theirs).atan2(mine.dot(theirs));
            let length = mine.length() + (theirs.length() - mine.length()) * e.weight;
            let dir = DVec2::from_angle(turn * e.weight)
                .rotate(mine.try_normalize().unwrap_or(frames[e.own as usize].dir));
            let p = centre + dir * length;
            if p.is_finite() {
                x[v] = p;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A closed outline through `points`, as the mesh's vertices and one loop.
    fn outline(points: &[[f64; 2]]) -> (Vec<DVec2>, Vec<Vec<u32>>) {
        let rest = points.iter().map(|&[x, y]| DVec2::new(x, y)).collect();
        (rest, vec![(0..points.len() as u32).collect()])
    }

    #[test]
    fn a_limb_is_as_wide_as_itself_wherever_the_joint_is_drawn_across_it() {
        // A limb 40 px wide along x; a joint 5 px off its middle.
        let (rest, loops) = outline(&[[0.0, 0.0], [200.0, 0.0], [200.0, 40.0], [0.0, 40.0]]);
        let w = half_width(&rest, &loops, DVec2::new(100.0, 15.0), DVec2::X);
        assert!((w - 20.0).abs() < 1e-9, "{w}");
    }

    #[test]
    fn an_arm_against_the_body_is_as_wide_as_the_arm() {
        // A body 100 px wide with an arm 30 px wide hanging against its left side (one outline),
        // the shoulder in the arm's middle: across the arm, 15 px to its outer edge and 115 px
        // through the body to the body's far side.
        let (rest, loops) = outline(&[
            [120.0, 105.0],
            [150.0, 105.0],
            [150.0, 100.0],
            [250.0, 100.0],
            [250.0, 300.0],
            [150.0, 300.0],
            [150.0, 260.0],
            [120.0, 260.0],
        ]);
        let w = half_width(&rest, &loops, DVec2::new(135.0, 150.0), DVec2::Y);
        assert!((w - 15.0).abs() < 1e-9, "{w}");
    }
}
