//! §4.2 A BVH frame posed in 3D by forward kinematics: each joint's local transform is its
//! offset plus its position channels, turned by its rotation channels applied in the order the
//! file lists them (R = R₁·R₂·R₃, angles in degrees), and the world transform is the parent's
//! times the local one; an end site sits at its offset in its parent's frame.

use super::parse::{Bvh, Channel};
use glam::{DMat3, DVec3};

/// Every joint's place (end sites included) in frame `k` of `bvh`; the rest pose (offsets only)
/// when `k` is past the motion.
pub fn positions(bvh: &Bvh, k: usize) -> Vec<DVec3> {
    posed(bvh, k, true)
}

/// The rest pose (every joint unturned) placed and turned as the root is in frame `k`: the
/// performer's own rest, standing where and facing the way they do in that frame.
pub fn rest_at(bvh: &Bvh, k: usize) -> Vec<DVec3> {
    posed(bvh, k, false)
}

/// Frame `k` posed, every joint's rotations applied or (`turned` false) only the root's.
fn posed(bvh: &Bvh, k: usize, turned: bool) -> Vec<DVec3> {
    let row = bvh.frames.get(k).map_or(&[][..], Vec::as_slice);
    let mut place = vec![DVec3::ZERO; bvh.joints.len()];
    let mut turn = vec![DMat3::IDENTITY; bvh.joints.len()];
    for (j, joint) in bvh.joints.iter().enumerate() {
        let mut t = joint.offset;
        let mut r = DMat3::IDENTITY;
        for (i, c) in joint.channels.iter().enumerate() {
            let v = row.get(joint.first + i).copied().unwrap_or(0.0);
            let a = v.to_radians();
            match c {
                Channel::Xposition => t.x += v,
                Channel::Yposition => t.y += v,
                Channel::Zposition => t.z += v,
                _ if !turned && joint.parent.is_some() => {}
                Channel::Xrotation => r *= DMat3::from_rotation_x(a),
                Channel::Yrotation => r *= DMat3::from_rotation_y(a),
                Channel::Zrotation => r *= DMat3::from_rotation_z(a),
            }
        }
        // Parents come before their children in the file, so theirs are known.
        match joint.parent {
            Some(p) => {
                place[j] = place[p] + turn[p] * t;
                turn[j] = turn[p] * r;
            }
            None => {
                place[j] = t;
                turn[j] = r;
            }
        }
    }
    place
}

/// The rest pose: every joint at its offsets, no channel applied.
pub fn rest(bvh: &Bvh) -> Vec<DVec3> {
    positions(bvh, usize::MAX)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::capture::bvh::parse;
    use glam::{DQuat, EulerRot};

    /// A chain of `n` bones each `len` long along +Y, every joint with rotation channels in
    /// `order` (e.g. "ZXY"), the root also with positions; `frames` gives each joint's rotation.
    fn chain(order: &str, len: f64, frames: &[Vec<DQuat>], root: &[DVec3]) -> String {
        let n = frames[0].len();
        let rot = |o: &str| {
            o.chars()
                .map(|c| format!("{c}rotation"))
                .collect::<Vec<_>>()
                .join(" ")
        };
        let mut text = String::from("HIERARCHY\n");
        for j in 0..n {
            let kind = if j == 0 { "ROOT" } else { "JOINT" };
            let off = if j == 0 { 0.0 } else { len };
            let ch = if j == 0 {
                format!("6 Xposition Yposition Zposition {}", rot(order))
            } else {
                format!("3 {}", rot(order))
            };
            text += &format!("{kind} J{j}\n{{\nOFFSET 0 {off} 0\nCHANNELS {ch}\n");
        }
        text += &format!("End Site\n{{\nOFFSET 0 {len} 0\n}}\n");
        text += &"}\n".repeat(n);
        text += &format!("MOTION\nFrames: {}\nFrame Time: 0.04\n", frames.len());
        let euler = match order {
            "ZXY" => EulerRot::ZXY,
            "XYZ" => EulerRot::XYZ,
            "YXZ" => EulerRot::YXZ,
            "ZYX" => EulerRot::ZYX,
            _ => unreachable!(),
        };
        for (f, qs) in frames.iter().enumerate() {
            let mut row = vec![root[f].x, root[f].y, root[f].z];
            for q in qs {
                let (a, b, c) = q.to_euler(euler);
                row.extend([a.to_degrees(), b.to_degrees(), c.to_degrees()]);
            }
            text += &row
                .iter()
                .map(|v| format!("{v:.9}"))
                .collect::<Vec<_>>()
                .join(" ");
            text += "\n";
        }
        text
    }

    #[test]
    fn forward_kinematics_matches_the_rotations_it_was_written_from_in_every_order() {
        let frames: Vec<Vec<DQuat>> = (0..5)
            .map(|f| {
                let t = f as f64 * 0.37;
                vec![
                    DQuat::from_rotation_y(t) * DQuat::from_rotation_x(0.2 * t),
                    DQuat::from_rotation_z(0.9 - t) * DQuat::from_rotation_y(t),
                    DQuat::from_rotation_x(1.3 * t + 0.1),
                ]
            })
            .collect();
        let root: Vec<DVec3> = (0..5).map(|f| DVec3::new(f as f64, 2.0, -3.0)).collect();
        for order in ["ZXY", "XYZ", "YXZ", "ZYX"] {
            let b = parse(&chain(order, 10.0, &frames, &root)).unwrap();
            for (f, qs) in frames.iter().enumerate() {
                let got = positions(&b, f);
                // The same chain composed from the quaternions directly.
                let mut q = DQuat::IDENTITY;
                let mut p = root[f];
                let mut want = Vec::new();
                for (j, r) in qs.iter().enumerate() {
                    if j > 0 {
                        p += q * DVec3::new(0.0, 10.0, 0.0);
                    }
                    want.push(p);
                    q *= *r;
                }
                want.push(p + q * DVec3::new(0.0, 10.0, 0.0));
                for (g, w) in got.iter().zip(&want) {
                    assert!(g.distance(*w) < 1e-6, "{order} frame {f}: {g} against {w}");
                }
            }
        }
    }
}
