//! §4.2 A BVH take made a motion for any rig: its figure's joints (`parts`) posed in 3D,
//! resampled to the timeline's rate between a start and an end, seen flat (`view`), and handed
//! to the chain retargeting (formulas 7–8, `chains`) as a tracked motion is — with its parts
//! named by the file rather than guessed from a flat picture (from the side the left and right
//! limbs overlap), and the frames where each foot stands on the ground (`ground`).

use super::parse::Bvh;
use super::parts::{Figure, Mapping};
use super::pose::{positions, rest, rest_at};
use super::view::{axes, project, seen_from, View};
use super::BvhError;
use crate::capture::ground::Ground;
use crate::capture::library::Motion;
use crate::capture::retarget::Follow;
use crate::capture::TrackedFrame;
use crate::rig::body::Anatomy;
use crate::rig::roles::Role;
use glam::{DVec2, DVec3};

/// A motion-capture file kept in a project: its text, so it can be seen again from another
/// side or trimmed otherwise, and the user's choices for it.
#[cfg_attr(test, derive(ts_rs::TS), ts(export))]
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MotionFile {
    pub name: String,
    pub bvh: String,
    #[serde(flatten)]
    pub choices: Choices,
}

/// What the user chose for a motion-capture file (the page's Motion panel, the CLI's flags).
#[cfg_attr(test, derive(ts_rs::TS), ts(export))]
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct Choices {
    pub view: View,
    /// Keep the performer's travel (else the motion stays on the spot).
    pub travel: bool,
    /// The stretch of the take used, in seconds from its start (`end` past the take: to its end).
    pub start: f64,
    #[cfg_attr(test, ts(optional))]
    pub end: Option<f64>,
    #[cfg_attr(test, ts(as = "std::collections::BTreeMap<String, String>"))]
    /// The user's names for ends the file's names do not give.
    pub mapping: Mapping,
    /// What each bone takes from the motion: by default its directions, since a take's rest
    /// (a T pose) is seldom the pose a character was drawn in.
    #[serde(default = "directions")]
    pub follow: Follow,
}

fn directions() -> Follow {
    Follow::Directions
}

impl Default for Choices {
    fn default() -> Self {
        Choices {
            view: View::default(),
            travel: false,
            start: 0.0,
            end: None,
            mapping: Mapping::new(),
            follow: Follow::Directions,
        }
    }
}

/// A take made a motion, with what was found on the way.
#[derive(Clone, Debug)]
pub struct Imported {
    pub motion: Motion,
    /// The plane it is seen on (`Auto` resolved).
    pub view: View,
    pub figure: Figure,
    /// The take's whole length and the stretch used, in seconds.
    pub seconds: f64,
    pub used: (f64, f64),
}

/// A bone seen flat is kept to at least this share of its length in 3D: a shin pointing at the
/// viewer would otherwise shrink to a point, and the drawing's with it.
const SHORTEST_SEEN: f64 = 0.5;
/// A foot stands where it is this close over the lowest any foot comes in the take, and moves
/// this slowly along the ground, both in leg lengths (a second, for the speed).
const STANDING_HEIGHT: f64 = 0.05;
const STANDING_SPEED: f64 = 0.5;

/// `bvh` (its name `name`) as a motion at `fps` frames a second, as `options` say.
pub fn import(bvh: &Bvh, name: &str, options: &Choices, fps: u32) -> Result<Imported, BvhError> {
    if bvh.frames.is_empty() {
        return Err(BvhError::Motion("the file has no frames".into()));
    }
    if !(1..=60).contains(&fps) {
        return Err(BvhError::Limit(format!(
            "a motion's rate must be 1 to 60 frames a second, got {fps}"
        )));
    }
    let rate = fps;
    let dt = bvh.frame_time;
    let seconds = (bvh.frames.len() - 1) as f64 * dt;
    let end = options.end.unwrap_or(seconds).min(seconds);
    let start = options.start.max(0.0);
    if !(start.is_finite() && end.is_finite()) || start > end {
        return Err(BvhError::Motion(format!(
            "the start ({start:.2} s) must come before the end ({end:.2} s) of the {seconds:.2} s take"
        )));
    }
    let fps = f64::from(rate);
    let span = ((end - start) * fps + 1e-9).floor();
    if span + 1.0 > crate::rig::MAX_FRAMES as f64 {
        return Err(BvhError::Limit(format!(
            "{:.0} s at {} frames a second is {} frames, more than a timeline holds ({}): trim the take",
            end - start,
            rate,
            span + 1.0,
            crate::rig::MAX_FRAMES
        )));
    }
    let count = span as usize + 1;
    // The take's frames the stretch needs, posed once each.
    let first = (start / dt).floor() as usize;
    let last = ((end / dt).ceil() as usize).min(bvh.frames.len() - 1);
    let posed: Vec<Vec<DVec3>> = (first..=last).map(|k| positions(bvh, k)).collect();
    let at = |t: f64| -> Vec<DVec3> {
        let s = (t / dt - first as f64).clamp(0.0, (posed.len() - 1) as f64);
        let k = (s.floor() as usize).min(posed.len() - 1);
        let k1 = (k + 1).min(posed.len() - 1);
        let w = s - k as f64;
        posed[k]
            .iter()
            .zip(&posed[k1])
            .map(|(a, b)| a.lerp(*b, w))
            .collect()
    };
    let frames3: Vec<Vec<DVec3>> = (0..count).map(|i| at(start + i as f64 / fps)).collect();
    let axes = axes(bvh, &frames3[0]);
    let figure = Figure::of(bvh, &options.mapping, axes.up, axes.left)?;
    let view = seen_from(options.view, &frames3, &axes);

    // The figure's joints, numbered in the order of their chains, and its bones.
    let mut index: Vec<Option<usize>> = vec![None; bvh.joints.len()];
    let mut joints: Vec<usize> = Vec::new();
    for chain in figure.roles.values() {
        for &j in chain {
            if index[j].is_none() {
                index[j] = Some(joints.len());
                joints.push(j);
            }
        }
    }
    let local = |j: usize| index[j].unwrap_or(0);
    let mut bones: Vec<[usize; 2]> = Vec::new();
    for chain in figure.roles.values() {
        for w in chain.windows(2) {
            let b = [local(w[0]), local(w[1])];
            if !bones.contains(&b) {
                bones.push(b);
            }
        }
    }
    let roles = figure
        .roles
        .iter()
        .map(|(r, c)| (*r, c.iter().map(|&j| local(j)).collect()))
        .collect();
    let rest3 = rest(bvh);
    let length: Vec<f64> = bones
        .iter()
        .map(|&[a, b]| rest3[joints[a]].distance(rest3[joints[b]]))
        .collect();
    // Laid out from the hips (the spine's first joint), else from the first bone.
    let root = figure
        .roles
        .get(&Role::Spine)
        .and_then(|c| c.first())
        .map_or_else(|| bones.first().map_or(0, |b| b[0]), |&j| local(j));
    let tree = crate::rig::tree::walk(joints.len(), &bones, [root]);

    let standing = standing(&figure, &frames3, axes.up, fps);

    let seen = Seen {
        joints: &joints,
        bones: &bones,
        length: &length,
        root,
        tree: &tree,
    };
    let flat = seen.frames(&frames3, view, &axes, options.travel);
    // The performer's own rest (formula 7's increments count from it), standing as in the
    // first frame used.
    let rest_seen: Vec<DVec2> = rest_at(bvh, first)
        .into_iter()
        .map(|p| DVec2::from(project(p, view, &axes)))
        .collect();
    let rest_flat = seen.rest(&rest_seen, &flat[0]);
    let motion = Motion {
        name: name.to_string(),
        fps: rate,
        bones,
        rest: rest_flat,
        frames: flat
            .into_iter()
            .map(|joints| TrackedFrame {
                confidence: vec![1.0; joints.len()],
                joints,
            })
            .collect(),
        parts: Some(Anatomy {
            roles,
            exits: figure.exits.clone(),
        }),
        ground: Some(Ground {
            standing,
            travel: options.travel,
        }),
    };
    Ok(Imported {
        motion,
        view,
        figure,
        seconds,
        used: (start, start + (count - 1) as f64 / fps),
    })
}

/// The figure's joints (the file's, in the motion's order), its bones and their lengths in 3D,
/// the joint it is laid out from and its tree from there.
struct Seen<'a> {
    joints: &'a [usize],
    bones: &'a [[usize; 2]],
    length: &'a [f64],
    root: usize,
    tree: &'a crate::rig::tree::JointTree,
}

impl Seen<'_> {
    /// Every frame seen on `view`'s plane, each bone at least SHORTEST_SEEN of its length (a
    /// bone pointing at the viewer keeps the direction it had), laid out again from the root;
    /// on the spot unless `travel`.
    fn frames(
        &self,
        frames3: &[Vec<DVec3>],
        view: View,
        axes: &super::view::Axes,
        travel: bool,
    ) -> Vec<Vec<[f32; 2]>> {
        let (joints, bones, root) = (self.joints, self.bones, self.root);
        let mut previous: Vec<DVec2> = vec![DVec2::new(0.0, 1.0); bones.len()];
        let root0 = DVec2::from(project(frames3[0][joints[root]], view, axes));
        let zero = vec![[0.0; 2]; joints.len()];
        frames3
            .iter()
            .map(|f| {
                let p: Vec<DVec2> = joints
                    .iter()
                    .map(|&j| DVec2::from(project(f[j], view, axes)))
                    .collect();
                let mut vector = vec![DVec2::ZERO; bones.len()];
                for (b, &[i, k]) in bones.iter().enumerate() {
                    let v = p[k] - p[i];
                    let shortest = SHORTEST_SEEN * self.length[b];
                    let dir = v.try_normalize().unwrap_or(previous[b]);
                    previous[b] = dir;
                    vector[b] = if v.length() < shortest {
                        dir * shortest
                    } else {
                        v
                    };
                }
                let mut root_at = p[root];
                if !travel {
                    // On the spot: the hips keep their height and leave their travel behind.
                    root_at.x = root0.x;
                }
                crate::capture::chains::lay_out(self.tree, bones, &zero, root, root_at, |m| {
                    vector[m]
                })
            })
            .collect()
    }

    /// The rest the motion's turns count from: each bone as the performer's rest pose shows it
    /// (`rest`, the file's joints seen flat), or, where that pose points it at the viewer (a
    /// T pose's arm seen from the side), as the first frame shows it; never shorter than
    /// SHORTEST_SEEN of its length, as the frames.
    fn rest(&self, rest: &[DVec2], first: &[[f32; 2]]) -> Vec<[f32; 2]> {
        let at = |j: usize| DVec2::new(f64::from(first[j][0]), f64::from(first[j][1]));
        crate::capture::chains::lay_out(
            self.tree,
            self.bones,
            first,
            self.root,
            at(self.root),
            |m| {
                let [a, b] = self.bones[m];
                let shortest = SHORTEST_SEEN * self.length[m];
                let own = rest[self.joints[b]] - rest[self.joints[a]];
                let v = if own.length() >= shortest {
                    own
                } else {
                    at(b) - at(a)
                };
                v.try_normalize().unwrap_or(DVec2::Y) * v.length().max(shortest)
            },
        )
    }
}

/// A BVH file's bytes made a motion called `name`.
pub fn open(bytes: &[u8], name: &str, options: &Choices, fps: u32) -> Result<Imported, BvhError> {
    let text = std::str::from_utf8(bytes).map_err(|e| BvhError::Syntax {
        line: 1 + bytes[..e.valid_up_to()]
            .iter()
            .filter(|&&b| b == b'\n')
            .count(),
        what: "this is not a text file".into(),
    })?;
    import(&super::parse(text)?, name, options, fps)
}

impl Choices {
    /// The mapping's entries given as `END=JOINT` (`left_hand=mixamorig:LeftHand`).
    pub fn map(&mut self, entries: &[String]) -> Result<(), BvhError> {
        for e in entries {
            let (end, joint) = e.split_once('=').unwrap_or((e, ""));
            let end = super::parts::End::from_name(end.trim()).ok_or_else(|| {
                BvhError::Parts(format!(
                    "{e:?}: say END=JOINT, END one of {}",
                    super::parts::End::ALL.map(|e| e.name()).join(", ")
                ))
            })?;
            if joint.trim().is_empty() {
                return Err(BvhError::Parts(format!(
                    "{e:?}: name the joint after the ="
                )));
            }
            self.mapping.insert(end, joint.trim().to_string());
        }
        Ok(())
    }
}

impl Imported {
    /// What was made, in a few words: "2.0 s of the take seen from the side, 49 frames (the
    /// head told by the skeleton's shape)".
    pub fn summary(&self) -> String {
        let view = if self.view == View::Side {
            "side"
        } else {
            "front"
        };
        let shaped: Vec<String> = self
            .figure
            .by_shape
            .iter()
            .map(|e| e.name().replace('_', " "))
            .collect();
        format!(
            "{:.1} s of the {:.1} s take seen from the {view}, {} frames{}",
            self.used.1 - self.used.0,
            self.seconds,
            self.motion.frames.len(),
            if shaped.is_empty() {
                String::new()
            } else {
                format!(" (told by the skeleton's shape: {})", shaped.join(", "))
            }
        )
    }
}

/// Frame by frame, whether each foot (left, right) stands: near the lowest any foot comes in the
/// take and slow along the ground.
fn standing(figure: &Figure, frames: &[Vec<DVec3>], up: DVec3, fps: f64) -> Vec<[bool; 2]> {
    let foot = |role: Role| figure.roles.get(&role).and_then(|c| c.last().copied());
    let feet = [foot(Role::LegLeft), foot(Role::LegRight)];
    let leg = [Role::LegLeft, Role::LegRight]
        .iter()
        .filter_map(|r| figure.roles.get(r))
        .map(|c| {
            c.windows(2)
                .map(|w| frames[0][w[0]].distance(frames[0][w[1]]))
                .sum::<f64>()
        })
        .fold(0.0, f64::max);
    let ground = frames
        .iter()
        .flat_map(|f| feet.iter().flatten().map(|&j| f[j].dot(up)))
        .fold(f64::INFINITY, f64::min);
    (0..frames.len())
        .map(|t| {
            let mut s = [false; 2];
            for (k, j) in feet.iter().enumerate() {
                let Some(j) = *j else { continue };
                let h = frames[t][j].dot(up) - ground;
                let (a, b) = (t.saturating_sub(1), (t + 1).min(frames.len() - 1));
                let d = frames[b][j] - frames[a][j];
                let along = (d - up * d.dot(up)).length() * fps / (b - a).max(1) as f64;
                s[k] = leg > 0.0 && h < STANDING_HEIGHT * leg && along < STANDING_SPEED * leg;
            }
            s
        })
        .collect()
}

#[cfg(test)]
mod tests;
