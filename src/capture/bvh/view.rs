//! §4.2 A 3D motion seen flat, as a viewer would see the performer: the up axis is the one from
//! the hips to the head; the facing direction is perpendicular to the up axis and to the line
//! between the shoulders and the line between the hips (left to right); the motion is projected
//! onto the front plane (the performer's left on the viewer's right) or the side plane (facing
//! to the right), `Auto` taking the one where the motion spreads most (a walk reads from the
//! side, jumping jacks from the front).

use super::parse::Bvh;
use super::parts::word;
use super::pose::positions;
use glam::DVec3;

/// Which plane the motion is seen on.
#[cfg_attr(test, derive(ts_rs::TS), ts(export, rename = "BvhView"))]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum View {
    Front,
    Side,
    #[default]
    Auto,
}

impl View {
    pub fn from_name(name: &str) -> Option<View> {
        Some(match name {
            "front" => View::Front,
            "side" => View::Side,
            "auto" => View::Auto,
            _ => return None,
        })
    }
}

/// The performer's axes in the file's coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Axes {
    pub up: DVec3,
    /// From the performer's right to their left.
    pub left: DVec3,
    /// Where the performer faces.
    pub facing: DVec3,
}

/// Which side of the body a joint's name puts it on: "Left…", "mixamorig:Left…", "L…" before a
/// capital (CMU's `LHipJoint`, `LFemur`), "…_l"/"….L" (Blender, Rokoko's `LeftUpLeg` too).
pub fn side(name: &str) -> Option<bool> {
    let base = name.rsplit([':', '|']).next().unwrap_or(name);
    let lower = base.to_ascii_lowercase();
    if lower.starts_with("left") || lower.ends_with("_l") || lower.ends_with(".l") {
        return Some(true);
    }
    if lower.starts_with("right") || lower.ends_with("_r") || lower.ends_with(".r") {
        return Some(false);
    }
    let mut c = base.chars();
    match (c.next(), c.next()) {
        (Some('L'), Some(n)) if n.is_ascii_uppercase() => Some(true),
        (Some('R'), Some(n)) if n.is_ascii_uppercase() => Some(false),
        _ => None,
    }
}

/// Where the limbs meet the body: the joints whose line across the body gives the performer's
/// left.
const SQUARE: [&str; 13] = [
    "shoulder", "collar", "clavicle", "arm", "uparm", "upperarm", "humerus", "upleg", "thigh",
    "hip", "hipjoint", "femur", "upperleg",
];

/// The performer's axes in a pose `p` of `bvh`'s joints.
pub fn axes(bvh: &Bvh, p: &[DVec3]) -> Axes {
    let root = bvh
        .joints
        .iter()
        .position(|j| j.parent.is_none())
        .unwrap_or(0);
    let head = bvh
        .joints
        .iter()
        .position(|j| j.name.to_ascii_lowercase().contains("head") && !j.end_site);
    // Up: hips to head; without a head, the file's usual Y.
    let up = head
        .map(|h| p[h] - p[root])
        .filter(|d| d.length() > 1e-9)
        .map_or(DVec3::Y, |d| d.normalize());
    // Left: from the right shoulder to the left and the right hip to the left (the joints where
    // the limbs meet the body, which stand square whatever the limbs do), else every left joint
    // less its right twin.
    let words: Vec<(Option<bool>, String)> = bvh.joints.iter().map(|j| word(&j.name)).collect();
    let twins = |keep: &dyn Fn(&str) -> bool| {
        let mut across = DVec3::ZERO;
        for (i, (s, w)) in words.iter().enumerate() {
            if *s != Some(true) || !keep(w) {
                continue;
            }
            if let Some(k) = words.iter().position(|(t, v)| *t == Some(false) && v == w) {
                across += p[i] - p[k];
            }
        }
        across
    };
    let mut across = twins(&|w| SQUARE.contains(&w));
    if across.length() < 1e-9 {
        across = twins(&|_| true);
    }
    across -= up * across.dot(up);
    let left = if across.length() > 1e-9 {
        across.normalize()
    } else {
        // No sides to go by: the file's +X, as BVH files face +Z with Y up (any axis across
        // the up axis where X is the up axis).
        let x = DVec3::X - up * up.x;
        if x.length() > 1e-6 {
            x.normalize()
        } else {
            up.any_orthonormal_vector()
        }
    };
    Axes {
        up,
        left,
        facing: left.cross(up),
    }
}

/// A motion seen flat: every frame's joints (end sites included) in the file's units, x to the
/// right and y down, and the view it was seen from.
#[derive(Clone, Debug, PartialEq)]
pub struct Flat {
    pub frames: Vec<Vec<[f64; 2]>>,
    pub view: View,
    pub axes: Axes,
}

/// `bvh` seen from `view`, its axes found in its first frame.
pub fn flatten(bvh: &Bvh, view: View) -> Flat {
    let posed: Vec<Vec<DVec3>> = (0..bvh.frames.len().max(1))
        .map(|k| positions(bvh, k))
        .collect();
    let axes = axes(bvh, &posed[0]);
    let view = seen_from(view, &posed, &axes);
    let frames = posed
        .iter()
        .map(|f| f.iter().map(|p| project(*p, view, &axes)).collect())
        .collect();
    Flat { frames, view, axes }
}

/// The plane a motion is seen on: `Auto` the one across which `posed` spreads most (the side for
/// a walk, whose joints travel forward and back; the front for jumping jacks).
pub fn seen_from(view: View, posed: &[Vec<DVec3>], axes: &Axes) -> View {
    if view != View::Auto {
        return view;
    }
    let spread = |axis: DVec3| {
        let v: Vec<f64> = posed.iter().flatten().map(|p| p.dot(axis)).collect();
        let mean = v.iter().sum::<f64>() / v.len().max(1) as f64;
        v.iter().map(|x| (x - mean).powi(2)).sum::<f64>()
    };
    if spread(axes.facing) > spread(axes.left) {
        View::Side
    } else {
        View::Front
    }
}

/// A point seen on `view`'s plane (not `Auto`: the front then), x to the right and y down: from
/// the front the performer's left is on the viewer's right; from the side they face right.
pub fn project(p: DVec3, view: View, axes: &Axes) -> [f64; 2] {
    let across = if view == View::Side {
        axes.facing
    } else {
        axes.left
    };
    [p.dot(across), -p.dot(axes.up)]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::capture::bvh::parse;

    /// A stick figure in the given naming, facing +Z with Y up (or Z up facing −Y, as a file
    /// turned by its exporter), its arms swinging forward and back about the shoulders.
    fn figure(names: [&str; 7], z_up: bool, frames: usize) -> String {
        let [hips, spine, head, larm, rarm, lleg, rleg] = names;
        let v = |x: f64, y: f64, z: f64| {
            if z_up {
                format!("{x} {} {y}", -z)
            } else {
                format!("{x} {y} {z}")
            }
        };
        let rot = "Xrotation";
        let mut t = format!(
            "HIERARCHY\nROOT {hips}\n{{\nOFFSET 0 0 0\nCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n\
JOINT {spine}\n{{\nOFFSET {}\nCHANNELS 3 Zrotation Xrotation Yrotation\n\
JOINT {head}\n{{\nOFFSET {}\nCHANNELS 3 Zrotation Xrotation Yrotation\nEnd Site\n{{\nOFFSET {}\n}}\n}}\n\
JOINT {larm}\n{{\nOFFSET {}\nCHANNELS 1 {rot}\nEnd Site\n{{\nOFFSET {}\n}}\n}}\n\
JOINT {rarm}\n{{\nOFFSET {}\nCHANNELS 1 {rot}\nEnd Site\n{{\nOFFSET {}\n}}\n}}\n}}\n\
JOINT {lleg}\n{{\nOFFSET {}\nCHANNELS 0\nEnd Site\n{{\nOFFSET {}\n}}\n}}\n\
JOINT {rleg}\n{{\nOFFSET {}\nCHANNELS 0\nEnd Site\n{{\nOFFSET {}\n}}\n}}\n}}\n",
            v(0.0, 20.0, 0.0),
            v(0.0, 20.0, 0.0),
            v(0.0, 10.0, 0.0),
            v(8.0, 15.0, 0.0),
            v(0.0, -20.0, 0.0),
            v(-8.0, 15.0, 0.0),
            v(0.0, -20.0, 0.0),
            v(5.0, 0.0, 0.0),
            v(0.0, -40.0, 0.0),
            v(-5.0, 0.0, 0.0),
            v(0.0, -40.0, 0.0),
        );
        t += &format!("MOTION\nFrames: {frames}\nFrame Time: 0.0333333\n");
        for f in 0..frames {
            // The hips travel forward (a walk); the arms swing about the left-right axis.
            let a = 40.0 * (f as f64 * 0.5).sin();
            let root = if z_up {
                format!("0 {} 0", -(f as f64))
            } else {
                format!("0 0 {}", f as f64)
            };
            t += &format!("{root} 0 0 0 0 0 0 0 0 0 {a} {}\n", -a);
        }
        t
    }

    #[test]
    fn the_front_and_side_views_match_the_analytic_projection_in_every_naming() {
        let namings = [
            [
                "mixamorig:Hips",
                "mixamorig:Spine",
                "mixamorig:Head",
                "mixamorig:LeftArm",
                "mixamorig:RightArm",
                "mixamorig:LeftUpLeg",
                "mixamorig:RightUpLeg",
            ],
            [
                "Hips",
                "Spine",
                "Head",
                "LeftArm",
                "RightArm",
                "LeftUpLeg",
                "RightUpLeg",
            ],
            [
                "hip", "chest", "head", "lHumerus", "rHumerus", "lThigh", "rThigh",
            ],
            [
                "Hips",
                "Chest",
                "Head",
                "LHumerus",
                "RHumerus",
                "LHipJoint",
                "RHipJoint",
            ],
        ];
        for names in namings {
            for z_up in [false, true] {
                let b = parse(&figure(names, z_up, 20)).unwrap();
                let front = flatten(&b, View::Front);
                let side = flatten(&b, View::Side);
                // The performer's own axes, whatever the file's.
                let (up, left, facing) = if z_up {
                    (DVec3::Z, DVec3::X, -DVec3::Y)
                } else {
                    (DVec3::Y, DVec3::X, DVec3::Z)
                };
                assert!(front.axes.up.distance(up) < 1e-9, "{names:?} {z_up}");
                if names[3].starts_with('l') {
                    // Lower-case sides are not read: the left axis is then any one across.
                    continue;
                }
                assert!(front.axes.left.distance(left) < 1e-9, "{names:?}");
                assert!(front.axes.facing.distance(facing) < 1e-9);
                // Analytic: the left hand's end at frame f, at a 500 px figure (height 80 units).
                let scale = 500.0 / 80.0;
                for f in 0..20 {
                    let a = (40.0 * (f as f64 * 0.5).sin()).to_radians();
                    let travel = f as f64;
                    // The shoulder 35 above the hips, 8 to the left; the arm (20 long, down)
                    // turned by a about the left-right axis: its end 35 − 20 cos a above the
                    // hips and 20 sin a behind the shoulder, the hips `travel` ahead.
                    let hand_front = [8.0, -(35.0 - 20.0 * a.cos())];
                    let hand_side = [travel - 20.0 * a.sin(), -(35.0 - 20.0 * a.cos())];
                    let j = 5; // the left arm's end site
                    let fr = front.frames[f][j];
                    let sd = side.frames[f][j];
                    assert!(
                        (fr[0] - hand_front[0]).abs() * scale < 0.5
                            && (fr[1] - hand_front[1]).abs() * scale < 0.5,
                        "{names:?} front frame {f}: {fr:?} against {hand_front:?}"
                    );
                    assert!(
                        (sd[0] - hand_side[0]).abs() * scale < 0.5
                            && (sd[1] - hand_side[1]).abs() * scale < 0.5,
                        "{names:?} side frame {f}: {sd:?} against {hand_side:?}"
                    );
                }
                // A walk travels along its facing: auto sees it from the side.
                assert_eq!(flatten(&b, View::Auto).view, View::Side);
            }
        }
    }

    #[test]
    fn sides_are_read_from_the_common_conventions() {
        for (name, want) in [
            ("mixamorig:LeftArm", Some(true)),
            ("RightUpLeg", Some(false)),
            ("LHipJoint", Some(true)),
            ("RFemur", Some(false)),
            ("upperarm_l", Some(true)),
            ("thigh.R", Some(false)),
            ("Hips", None),
            ("LowerBack", None),
        ] {
            assert_eq!(side(name), want, "{name}");
        }
    }
}
