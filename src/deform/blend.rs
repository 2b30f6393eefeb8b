//! §3.3.3 Stage 2's joint areas and where their iterations start. A joint area is the band of
//! each bone within a few half-widths of a joint it shares with another bone (plus, as §3.2 has
//! it, every vertex of a joint triangle). Stage 1 moves each side of a joint rigidly with its own
//! bone, which leaves crossed triangles on the inside of a bend; the iterations instead start from
//! a fold-free guess in which every joint-area vertex turns about the joint by a share of the
//! angle between the two bones, growing linearly from its own bone's angle at the band's far edge
//! to half the bend at the joint. With the band at least `bend · half-width / 2` long on each side
//! that guess never folds, and the local–global iterations only have to refine it.

use super::stage1::carry;
use crate::rig::{BoneFrame, Rig};
use glam::DVec2;

/// The band around a wide joint (a torso where the arms meet) is capped at this many band lengths
/// from the joint, so a shoulder does not take in the whole chest.
const CAP: f64 = 2.0;

/// How far the silhouette is from a joint: the nearest contour point, and the nearest one on the
/// opposite side, whichever is further, so a joint drawn off the limb's middle still gets a band
/// long enough for the wider side.
fn half_width(contour: &[DVec2], centre: DVec2) -> f64 {
    let nearest = |keep: &dyn Fn(DVec2) -> bool| {
        contour
            .iter()
            .filter(|p| keep(**p - centre))
            .map(|p| p.distance(centre))
            .fold(f64::INFINITY, f64::min)
    };
    let Some(first) = contour
        .iter()
        .min_by(|a, b| a.distance(centre).total_cmp(&b.distance(centre)))
    else {
        return f64::INFINITY;
    };
    let towards = *first - centre;
    let near = towards.length();
    let far = nearest(&|d| d.dot(towards) < 0.0);
    if far.is_finite() {
        near.max(far)
    } else {
        near
    }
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
    /// Marks the band vertices in `area` and records how each of them turns. `radius` is the band
    /// length in half-widths (the distance from the joint to the silhouette).
    pub fn new(
        rest: &[DVec2],
        region: &[u32],
        silhouette: &[bool],
        rig: &Rig,
        radius: f64,
        area: &mut [bool],
    ) -> Self {
        let contour: Vec<DVec2> = rest
            .iter()
            .zip(silhouette)
            .filter(|(_, &s)| s)
            .map(|(p, _)| *p)
            .collect();
        // For every shared joint: its position, band length, and bones.
        let joints: Vec<(usize, DVec2, f64, Vec<u32>)> = rig
            .shared_joints()
            .into_iter()
            .filter_map(|j| {
                let centre = rig.joint(j);
                let half_width = half_width(&contour, centre);
                let reach = radius * half_width;
                let bones = (0..rig.bones.len())
                    .filter(|&b| rig.bones[b].contains(&j))
                    .map(|b| b as u32)
                    .collect();
                (reach.is_finite() && reach > 0.0).then_some((j, centre, reach, bones))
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
            for (j, centre, reach, bones) in &joints {
                if !bones.contains(&own) || p.distance(*centre) > CAP * reach {
                    continue;
                }
                let mine = depth_into(own, *j, *centre, p);
                for &other in bones.iter().filter(|&&b| b != own) {
                    let theirs = depth_into(other, *j, *centre, p);
                    let t = ((mine - theirs) / (2.0 * reach)).clamp(-1.0, 1.0);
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
            if joints
                .iter()
                .any(|(_, c, reach, _)| p.distance(*c) < *reach)
            {
                area[v] = true;
            }
        }
        JointBlend { entries }
    }

    /// The starting guess: `stage1` with every band vertex turned about its posed joint by its
    /// share of the angle from its own bone's placement to the other bone's, its distance from the
    /// joint blended the same way.
    pub fn start(
        &self,
        rest: &[DVec2],
        stage1: &[DVec2],
        rest_frames: &[BoneFrame],
        frames: &[BoneFrame],
        joints: &[DVec2],
        preserve_area: bool,
    ) -> Vec<DVec2> {
        let mut x = stage1.to_vec();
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
            let turn = mine.angle_to(theirs);
            let length = mine.length() + (theirs.length() - mine.length()) * e.weight;
            let dir = DVec2::from_angle(turn * e.weight)
                .rotate(mine.try_normalize().unwrap_or(frames[e.own as usize].dir));
            let p = centre + dir * length;
            if p.is_finite() {
                x[v] = p;
            }
        }
        x
    }
}
