//! §4.2 Motion-capture takes made here, with their 3D motion known: a humanoid skeleton named
//! and built as Mixamo, the CMU library (as converted to BVH), Rokoko or Biovision build theirs
//! (their spines, collars, zero-length hip joints, fingers and toes, each in its own rotation
//! order), walking or doing jumping jacks, Y up facing +Z or turned Z up. For tests, the
//! benchmark and the fixtures the browser tests open (`cargo run --example bvh_takes`).

use super::parse::{Bvh, Channel, Joint};
use glam::{DQuat, DVec3, EulerRot};

/// A naming and building convention.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Convention {
    Mixamo,
    Cmu,
    Rokoko,
    Biovision,
}

impl Convention {
    pub const ALL: [Convention; 4] = [
        Convention::Mixamo,
        Convention::Cmu,
        Convention::Rokoko,
        Convention::Biovision,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Convention::Mixamo => "mixamo",
            Convention::Cmu => "cmu",
            Convention::Rokoko => "rokoko",
            Convention::Biovision => "biovision",
        }
    }

    fn order(self) -> EulerRot {
        match self {
            Convention::Mixamo | Convention::Biovision => EulerRot::ZXY,
            Convention::Cmu => EulerRot::ZYX,
            Convention::Rokoko => EulerRot::YXZ,
        }
    }

    fn channels(self) -> [Channel; 3] {
        use Channel::{Xrotation as X, Yrotation as Y, Zrotation as Z};
        match self.order() {
            EulerRot::ZXY => [Z, X, Y],
            EulerRot::ZYX => [Z, Y, X],
            _ => [Y, X, Z],
        }
    }
}

/// The motion a take performs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Act {
    /// Walking forward (+Z) at 1.2 m/s, a stride a second.
    Walk,
    /// Jumping jacks on the spot, one a second.
    Jacks,
}

/// What a joint does in the motion.
#[derive(Clone, Copy, PartialEq)]
enum Does {
    Still,
    Hip(f64),
    Knee(f64),
    Shoulder(f64),
    Elbow(f64),
}

struct Builder {
    joints: Vec<Joint>,
    does: Vec<Does>,
    convention: Convention,
    prefix: &'static str,
    first: usize,
}

impl Builder {
    fn add(&mut self, name: &str, parent: Option<usize>, offset: [f64; 3], does: Does) -> usize {
        let channels = if parent.is_none() {
            let mut c = vec![Channel::Xposition, Channel::Yposition, Channel::Zposition];
            c.extend(self.convention.channels());
            c
        } else {
            self.convention.channels().to_vec()
        };
        let first = self.first;
        self.first += channels.len();
        self.joints.push(Joint {
            name: format!("{}{name}", self.prefix),
            parent,
            offset: DVec3::from_array(offset),
            channels,
            first,
            end_site: false,
        });
        self.does.push(does);
        self.joints.len() - 1
    }

    fn end(&mut self, parent: usize, offset: [f64; 3]) {
        let name = format!("{}_end", self.joints[parent].name);
        self.joints.push(Joint {
            name,
            parent: Some(parent),
            offset: DVec3::from_array(offset),
            channels: Vec::new(),
            first: self.first,
            end_site: true,
        });
        self.does.push(Does::Still);
    }

    /// A chain of named joints under `parent`, each at its offset; the last's end site after.
    fn chain(&mut self, parent: usize, links: &[(&str, [f64; 3], Does)], end: [f64; 3]) -> usize {
        let mut p = parent;
        for (name, off, does) in links {
            p = self.add(name, Some(p), *off, *does);
        }
        self.end(p, end);
        p
    }
}

/// The skeleton of `convention`, in centimetres, Y up, facing +Z, in a T pose.
fn skeleton(convention: Convention) -> Builder {
    let mut b = Builder {
        joints: Vec::new(),
        does: Vec::new(),
        convention,
        prefix: if convention == Convention::Mixamo {
            "mixamorig:"
        } else {
            ""
        },
        first: 0,
    };
    let hips = b.add("Hips", None, [0.0, 0.0, 0.0], Does::Still);
    // The spine: its joints as each convention has them, 45 cm in all.
    let spine: &[&str] = match convention {
        Convention::Mixamo => &["Spine", "Spine1", "Spine2"],
        Convention::Cmu => &["LowerBack", "Spine", "Spine1"],
        Convention::Rokoko => &["Spine1", "Spine2", "Spine3", "Spine4"],
        Convention::Biovision => &["Chest"],
    };
    let mut chest = hips;
    for name in spine {
        chest = b.add(
            name,
            Some(chest),
            [0.0, 45.0 / spine.len() as f64, 0.0],
            Does::Still,
        );
    }
    let neck: &[(&str, [f64; 3], Does)] = match convention {
        Convention::Cmu => &[
            ("Neck", [0.0, 5.0, 0.0], Does::Still),
            ("Neck1", [0.0, 5.0, 0.0], Does::Still),
            ("Head", [0.0, 5.0, 0.0], Does::Still),
        ],
        _ => &[
            ("Neck", [0.0, 10.0, 0.0], Does::Still),
            ("Head", [0.0, 5.0, 0.0], Does::Still),
        ],
    };
    b.chain(chest, neck, [0.0, 20.0, 0.0]);
    for (side, s) in [("Left", 1.0), ("Right", -1.0)] {
        let (collar, upper, lower) = match convention {
            Convention::Biovision => ("Collar", "UpArm", "LowArm"),
            _ => ("Shoulder", "Arm", "ForeArm"),
        };
        let arm = [
            (format!("{side}{collar}"), [3.0 * s, 0.0, 0.0], Does::Still),
            (
                format!("{side}{upper}"),
                [14.0 * s, 0.0, 0.0],
                Does::Shoulder(s),
            ),
            (
                format!("{side}{lower}"),
                [28.0 * s, 0.0, 0.0],
                Does::Elbow(s),
            ),
            (format!("{side}Hand"), [26.0 * s, 0.0, 0.0], Does::Still),
        ];
        let links: Vec<(&str, [f64; 3], Does)> =
            arm.iter().map(|(n, o, d)| (n.as_str(), *o, *d)).collect();
        match convention {
            Convention::Biovision => {
                b.chain(chest, &links, [9.0 * s, 0.0, 0.0]);
            }
            _ => {
                let mut p = chest;
                for (name, off, does) in &links {
                    p = b.add(name, Some(p), *off, *does);
                }
                // Fingers, named as each convention names them.
                let fingers: [(String, f64); 2] = match convention {
                    Convention::Cmu => [
                        (format!("{side}FingerBase"), 0.0),
                        (format!("{}Thumb", &side[..1]), 3.0),
                    ],
                    _ => [
                        (format!("{side}HandIndex1"), 0.0),
                        (format!("{side}HandThumb1"), 3.0),
                    ],
                };
                for (name, z) in fingers {
                    let f1 = b.add(&name, Some(p), [4.0 * s, 0.0, z], Does::Still);
                    let f2 = b.add(
                        &format!("{name}_2"),
                        Some(f1),
                        [3.0 * s, 0.0, 0.0],
                        Does::Still,
                    );
                    b.end(f2, [2.0 * s, 0.0, 0.0]);
                }
            }
        }
        let mut top = hips;
        if convention == Convention::Cmu {
            top = b.add(
                &format!("{}HipJoint", &side[..1]),
                Some(hips),
                [0.0, 0.0, 0.0],
                Does::Still,
            );
        }
        let (thigh, shin) = match convention {
            Convention::Rokoko => ("Thigh", "Shin"),
            Convention::Biovision => ("UpLeg", "LowLeg"),
            _ => ("UpLeg", "Leg"),
        };
        let foot = b.chain(
            top,
            &[
                (
                    &format!("{side}{thigh}"),
                    [9.0 * s, -5.0, 0.0],
                    Does::Hip(s),
                ),
                (&format!("{side}{shin}"), [0.0, -43.0, 0.0], Does::Knee(s)),
                (&format!("{side}Foot"), [0.0, -43.0, 0.0], Does::Still),
            ],
            [0.0, -4.0, 12.0],
        );
        if convention != Convention::Biovision {
            // Toes past the foot's end site, as most exporters add them.
            let toe = b.add(
                &format!(
                    "{side}{}",
                    if convention == Convention::Rokoko {
                        "Toe"
                    } else {
                        "ToeBase"
                    }
                ),
                Some(foot),
                [0.0, -4.0, 12.0],
                Does::Still,
            );
            b.end(toe, [0.0, 0.0, 5.0]);
        }
    }
    b.depth_first();
    b
}

impl Builder {
    /// The joints renumbered in the order a file lists them (each joint's children, in the order
    /// they were added, before its next sibling), with their rows' columns after.
    fn depth_first(&mut self) {
        let n = self.joints.len();
        let mut kids = vec![Vec::new(); n];
        for (j, joint) in self.joints.iter().enumerate() {
            if let Some(p) = joint.parent {
                kids[p].push(j);
            }
        }
        let mut order = Vec::with_capacity(n);
        let mut stack: Vec<usize> = (0..n)
            .filter(|&j| self.joints[j].parent.is_none())
            .rev()
            .collect();
        while let Some(j) = stack.pop() {
            order.push(j);
            stack.extend(kids[j].iter().rev());
        }
        let mut new = vec![0; n];
        for (k, &j) in order.iter().enumerate() {
            new[j] = k;
        }
        let mut first = 0;
        let joints: Vec<Joint> = order
            .iter()
            .map(|&j| {
                let mut joint = self.joints[j].clone();
                joint.parent = joint.parent.map(|p| new[p]);
                joint.first = first;
                first += joint.channels.len();
                joint
            })
            .collect();
        self.does = order.iter().map(|&j| self.does[j]).collect();
        self.joints = joints;
    }
}

/// The leg from the hip joint to the ankle, the hips' height over the hip joints and the ankle's
/// over the ground, in centimetres: the hips stand 95 cm high at rest.
pub const LEG: f64 = 86.0;
const HIP_DROP: f64 = 5.0;
pub const ANKLE: f64 = 4.0;

/// Each joint's turn and the root's place at time `t` seconds.
fn posed(b: &Builder, act: Act, t: f64) -> (DVec3, Vec<DQuat>) {
    let phase = std::f64::consts::TAU * t;
    let deg = f64::to_radians;
    let turns = b
        .does
        .iter()
        .map(|d| match (*d, act) {
            (Does::Still, _) => DQuat::IDENTITY,
            (Does::Hip(s), Act::Walk) => DQuat::from_rotation_x(-deg(25.0) * (phase * s).sin()),
            // The knee bends only while its leg swings forward (its hip turning forward).
            (Does::Knee(s), Act::Walk) => {
                DQuat::from_rotation_x(deg(40.0) * (phase.cos() * s.signum()).max(0.0))
            }
            (Does::Shoulder(s), Act::Walk) => {
                DQuat::from_rotation_x(deg(20.0) * (phase * s).sin())
                    * DQuat::from_rotation_z(-s * deg(80.0))
            }
            (Does::Elbow(s), Act::Walk) => DQuat::from_rotation_y(-s * deg(15.0)),
            (Does::Hip(s), Act::Jacks) => {
                DQuat::from_rotation_z(s * deg(15.0) * (1.0 - phase.cos()))
            }
            (Does::Knee(_), Act::Jacks) => DQuat::IDENTITY,
            (Does::Shoulder(s), Act::Jacks) => {
                DQuat::from_rotation_z(-s * deg(80.0 - 70.0 * (1.0 - phase.cos())))
            }
            (Does::Elbow(_), Act::Jacks) => DQuat::IDENTITY,
        })
        .collect();
    // The hips ride on the straight leg standing on the ground (a compass gait): as high as
    // that leg reaches, and forward as far as it has pushed them, so the standing foot stays put.
    let reach = |turn: f64| ANKLE + HIP_DROP + LEG * turn.cos();
    let root = match act {
        Act::Walk => {
            let g = |p: f64| (deg(25.0) * p.sin()).sin();
            let quarter = std::f64::consts::FRAC_PI_2;
            let done = (phase / quarter).floor();
            let pushed = done * g(quarter) + (g(phase) - g(done * quarter)).abs();
            DVec3::new(0.0, reach(deg(25.0) * phase.sin()), LEG * pushed)
        }
        Act::Jacks => DVec3::new(
            0.0,
            reach(deg(15.0) * (1.0 - phase.cos())) + 6.0 * phase.sin().abs(),
            0.0,
        ),
    };
    (root, turns)
}

/// A take: `convention`'s skeleton performing `act` for `frames` frames at `fps`, Y up (or Z up,
/// as some exporters turn a file, when `z_up`).
pub fn take(convention: Convention, act: Act, frames: usize, fps: f64, z_up: bool) -> Bvh {
    let mut b = skeleton(convention);
    // Z up: the whole figure turned a quarter about X, so +Y goes to +Z and +Z to −Y.
    let turn = if z_up {
        DQuat::from_rotation_x(std::f64::consts::FRAC_PI_2)
    } else {
        DQuat::IDENTITY
    };
    if z_up {
        for j in &mut b.joints {
            j.offset = turn * j.offset;
        }
    }
    let order = convention.order();
    let rows = (0..frames)
        .map(|f| {
            let (root, turns) = posed(&b, act, f as f64 / fps);
            let mut row = Vec::with_capacity(b.first);
            for (j, joint) in b.joints.iter().enumerate() {
                if joint.end_site {
                    continue;
                }
                // A turn about the figure's own axes is, in the file's, conjugated by the turn.
                if joint.parent.is_none() {
                    let p = turn * root;
                    row.extend([p.x, p.y, p.z]);
                }
                let q = turn * turns[j] * turn.inverse();
                let (a, b2, c) = q.to_euler(order);
                row.extend([a.to_degrees(), b2.to_degrees(), c.to_degrees()]);
            }
            row
        })
        .collect();
    Bvh {
        joints: b.joints,
        frame_time: 1.0 / fps,
        frames: rows,
    }
}
