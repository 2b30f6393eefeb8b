//! §4 A built-in motion library, captured by the project itself: each motion (walk, run, jump,
//! wave) is a stick figure with the sample character's skeleton, moved by a few sine curves,
//! drawn frame by frame with a coloured disc on every joint over a textured background, tracked
//! by the default tracker from rectangles on its first frame, and stored as the tracked joints
//! (`assets/motions/*.json`, written by `cargo run --release --example motions`). A motion is
//! retargeted (§4.2) onto any rig: bone for bone onto one shaped like the sample's, chain by chain
//! (by role) onto any other.

use super::chains::ChainRetarget;
use super::retarget::retarget_any;
use super::tracker::{track, TrackParams};
use super::{CaptureError, Init, Rect, Track, TrackedFrame};
use crate::rig::{Keys, Rig};
use glam::Vec2;
use image::{Rgba, RgbaImage};
use serde::{Deserialize, Serialize};
use std::f32::consts::TAU;

/// A stored motion: its skeleton's bones, its rate and the tracked joints per frame.
#[cfg_attr(test, derive(ts_rs::TS), ts(export))]
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Motion {
    pub name: String,
    pub fps: u32,
    pub bones: Vec<[usize; 2]>,
    /// The figure's rest pose (the sample's rig), which every frame is measured against.
    pub rest: Vec<[f32; 2]>,
    pub frames: Vec<TrackedFrame>,
}

impl Motion {
    /// The motion on `target` (a rig shaped like the sample's), one key a frame. A cycle does not
    /// start at rest, so the figure's rest pose goes first: retargeting (formulas 7–8) then
    /// carries every frame's bones as they are turned and stretched from rest, and that first
    /// key (the target's own rest) is dropped.
    pub fn onto(&self, target: &Rig) -> Result<Keys, CaptureError> {
        self.onto_any(target).map(|r| r.keys)
    }

    /// As [`Motion::onto`], for a rig of any shape (chain by chain, `chains`), with the rig's
    /// parts the motion has nothing for.
    pub fn onto_any(&self, target: &Rig) -> Result<ChainRetarget, CaptureError> {
        let mut frames = Vec::with_capacity(self.frames.len() + 1);
        frames.push(TrackedFrame {
            joints: self.rest.clone(),
            confidence: vec![1.0; self.rest.len()],
        });
        frames.extend(self.frames.iter().cloned());
        let mut out = retarget_any(&Track { frames }, &self.bones, target)?;
        out.keys.keys.remove(0);
        for (t, k) in out.keys.keys.iter_mut().enumerate() {
            k.frame = t as i64;
        }
        Ok(out)
    }
}

pub const NAMES: [&str; 4] = ["walk", "run", "jump", "wave"];
const FPS: u32 = 24;
/// The figure is drawn at half the sample's 512 px, lowered on a taller canvas so a jump stays in
/// the picture.
const SCALE: f32 = 0.5;
const DROP: Vec2 = Vec2::new(0.0, 50.0);
const CANVAS: (u32, u32) = (256, 320);

/// The stored motion called `name`.
pub fn stored(name: &str) -> Result<Motion, CaptureError> {
    let text = match name {
        "walk" => include_str!("../../assets/motions/walk.json"),
        "run" => include_str!("../../assets/motions/run.json"),
        "jump" => include_str!("../../assets/motions/jump.json"),
        "wave" => include_str!("../../assets/motions/wave.json"),
        _ => {
            return Err(CaptureError::Retarget(format!(
                "there is no motion called {name:?} (there are {})",
                NAMES.join(", ")
            )))
        }
    };
    serde_json::from_str(text).map_err(|e| CaptureError::Retarget(format!("motion {name}: {e}")))
}

/// The sample's bones, by joint: 0 head, 1 neck, 2 pelvis, 3–5 left arm, 6–8 right arm, 9–11 left
/// leg, 12–14 right leg. Each motion turns bones (radians from rest, inherited down the limb) and
/// moves the pelvis, as a function of the phase `p` in 0..1.
struct Pose {
    turn: [f32; 14],
    lift: Vec2,
}

fn figure_pose(name: &str, p: f32) -> Pose {
    let s = (TAU * p).sin();
    let c = (TAU * p).cos();
    let mut turn = [0.0f32; 14];
    let mut lift = Vec2::ZERO;
    // Bone indices: 0 head, 1 spine, 2 L shoulder, 3 L upper arm, 4 L forearm, 5 R shoulder,
    // 6 R upper arm, 7 R forearm, 8 L hip, 9 L thigh, 10 L shin, 11 R hip, 12 R thigh, 13 R shin.
    match name {
        "walk" | "run" => {
            let (leg, knee, arm, elbow, bob) = if name == "run" {
                (0.45, 0.8, 0.5, 1.0, 10.0)
            } else {
                (0.25, 0.45, 0.3, 0.25, 4.0)
            };
            turn[9] = leg * s;
            turn[12] = -leg * s;
            // The knee bends while its leg swings forward.
            turn[10] = -knee * (0.5 + 0.5 * c).powi(2);
            turn[13] = knee * (0.5 - 0.5 * c).powi(2);
            turn[3] = -arm * s;
            turn[6] = arm * s;
            turn[4] = -elbow;
            turn[7] = elbow;
            lift = Vec2::new(0.0, -bob * (2.0 * TAU * p).cos().abs());
        }
        "jump" => {
            // Crouch, spring up with the arms swung up, land and crouch again.
            let air = (TAU * p - TAU * 0.25).sin().max(0.0).powi(2);
            let crouch = (1.0 - air) * (0.5 - 0.5 * c);
            turn[9] = 0.5 * crouch;
            turn[10] = -crouch;
            turn[12] = -0.5 * crouch;
            turn[13] = crouch;
            turn[3] = 1.6 * air;
            turn[6] = -1.6 * air;
            lift = Vec2::new(0.0, 40.0 * crouch - 90.0 * air);
        }
        _ => {
            // Wave: the right arm up, its forearm swinging.
            turn[6] = -2.0;
            turn[7] = -0.5 + 0.6 * s;
            turn[3] = 0.1 * s;
        }
    }
    Pose { turn, lift }
}

/// The joints of `rig` (the sample's) at phase `p` of motion `name`, at the drawing's scale.
fn joints_at(rig: &Rig, name: &str, p: f32) -> Vec<Vec2> {
    let pose = figure_pose(name, p);
    let rest: Vec<Vec2> = rig
        .joints
        .iter()
        .map(|j| Vec2::new(j[0], j[1]) * SCALE + DROP)
        .collect();
    let mut out = rest.clone();
    let mut angle = vec![0.0f32; rig.joints.len()];
    out[2] = rest[2] + pose.lift * SCALE;
    // From the pelvis outwards, each joint turned by its bone's turn plus its parent's.
    let tree = crate::rig::tree::walk(rig.joints.len(), &rig.bones, [2]);
    for &j in &tree.order {
        let Some((parent, bone)) = tree.parent[j] else {
            continue;
        };
        let total = angle[parent] + pose.turn.get(bone).copied().unwrap_or(0.0);
        angle[j] = total;
        out[j] = out[parent] + Vec2::from_angle(total).rotate(rest[j] - rest[parent]);
    }
    out
}

/// Fifteen clearly different joint colours: every pair at least 80 apart in RGB, and each at
/// least 100 from the background and the bars.
const COLOURS: [[u8; 3]; 15] = [
    [230, 25, 75],
    [60, 180, 75],
    [0, 90, 230],
    [255, 230, 0],
    [240, 50, 230],
    [70, 220, 240],
    [245, 120, 20],
    [120, 30, 180],
    [170, 255, 60],
    [0, 80, 0],
    [0, 110, 110],
    [150, 80, 0],
    [0, 0, 110],
    [110, 150, 0],
    [90, 0, 20],
];

fn colour(j: usize) -> [u8; 3] {
    COLOURS[j % COLOURS.len()]
}

/// One frame of the stick figure: bones as grey bars, joints as coloured discs ringed in black.
fn draw(rig: &Rig, joints: &[Vec2]) -> RgbaImage {
    RgbaImage::from_fn(CANVAS.0, CANVAS.1, |x, y| {
        let p = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
        for (j, c) in joints.iter().enumerate() {
            let d = p.distance(*c);
            if d < 4.5 {
                let [r, g, b] = colour(j);
                return Rgba([r, g, b, 255]);
            }
            if d < 6.0 {
                return Rgba([20, 20, 20, 255]);
            }
        }
        for &[a, b] in &rig.bones {
            if crate::geom::segment_distance_f32(p, joints[a], joints[b]) < 3.0 {
                return Rgba([120, 120, 130, 255]);
            }
        }
        let v = ((x / 8 + y / 8) % 2) as u8 * 16;
        Rgba([236 - v, 232 - v, 214, 255])
    })
}

/// Motion `name` made, drawn and tracked: the motion as stored, and the true joints per frame.
pub fn capture(name: &str, frames: usize) -> Result<(Motion, Vec<Vec<Vec2>>), CaptureError> {
    if frames == 0 {
        return Err(CaptureError::Track(
            "a motion needs at least one frame".into(),
        ));
    }
    let rig = crate::sample::rig(512).map_err(|e| CaptureError::Track(e.to_string()))?;
    let truth: Vec<Vec<Vec2>> = (0..frames)
        .map(|t| joints_at(&rig, name, t as f32 / frames as f32))
        .collect();
    let images: Vec<RgbaImage> = truth.iter().map(|j| draw(&rig, j)).collect();
    let init = Init {
        rects: truth[0]
            .iter()
            .map(|p| Rect::square(p.x, p.y, 15.0))
            .collect(),
        bones: rig.bones.clone(),
    };
    let tracked = track(
        &images,
        &init,
        TrackParams {
            radius: RADIUS,
            ..TrackParams::default()
        },
    )?;
    // Stored at the sample's own scale, so the root's displacement means the same on it.
    let frames = tracked
        .frames
        .into_iter()
        .map(|f| TrackedFrame {
            joints: f
                .joints
                .iter()
                .map(|p| {
                    let q = (Vec2::new(p[0], p[1]) - DROP) / SCALE;
                    [q.x, q.y]
                })
                .collect(),
            confidence: f.confidence,
        })
        .collect();
    let truth = truth
        .into_iter()
        .map(|f| f.into_iter().map(|p| (p - DROP) / SCALE).collect())
        .collect();
    Ok((
        Motion {
            name: name.to_string(),
            fps: FPS,
            bones: rig.bones,
            rest: rig.joints.clone(),
            frames,
        },
        truth,
    ))
}

/// The search radius for the library clips: a running foot moves up to about 15 px a frame.
const RADIUS: u32 = 24;

/// Frames of one whole cycle of each motion at 24 fps: a second, a second and a half for the jump.
pub fn frames_of(name: &str) -> usize {
    if name == "jump" {
        36
    } else {
        24
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rig::roles::Role;

    #[test]
    fn every_motion_is_tracked_within_the_target_and_stored_as_captured() {
        for name in NAMES {
            let (motion, truth) = capture(name, frames_of(name)).unwrap();
            // Errors in the drawing's pixels (the figure is drawn at half size).
            let mut e: Vec<f32> = motion
                .frames
                .iter()
                .zip(&truth)
                .flat_map(|(f, t)| {
                    f.joints
                        .iter()
                        .zip(t)
                        .map(|(j, g)| Vec2::new(j[0], j[1]).distance(*g) * SCALE)
                })
                .collect();
            e.sort_by(f32::total_cmp);
            let mean = e.iter().sum::<f32>() / e.len() as f32;
            let p95 = e[e.len() * 95 / 100];
            eprintln!("{name}: mean {mean:.2} px, 95th percentile {p95:.2} px");
            assert!(mean <= 3.0 && p95 <= 8.0, "{name}: mean {mean}, p95 {p95}");
            // The stored file is this capture (regenerate with the example if it is not).
            let kept = stored(name).unwrap();
            assert_eq!(kept.bones, motion.bones);
            assert_eq!(kept.frames.len(), motion.frames.len());
            for (a, b) in kept.frames.iter().zip(&motion.frames) {
                for (p, q) in a.joints.iter().zip(&b.joints) {
                    assert!((p[0] - q[0]).abs() < 0.01 && (p[1] - q[1]).abs() < 0.01);
                }
            }
        }
        assert!(stored("moonwalk").is_err());
    }

    #[test]
    fn the_joint_colours_are_far_apart() {
        for (a, p) in COLOURS.iter().enumerate() {
            for q in &COLOURS[a + 1..] {
                let d: f32 = (0..3)
                    .map(|c| (f32::from(p[c]) - f32::from(q[c])).powi(2))
                    .sum();
                assert!(d.sqrt() >= 80.0, "{p:?} {q:?}");
            }
            for bg in [[236u8, 232, 214], [220, 216, 214], [120, 120, 130]] {
                let d: f32 = (0..3)
                    .map(|c| (f32::from(p[c]) - f32::from(bg[c])).powi(2))
                    .sum();
                assert!(d.sqrt() >= 100.0, "{p:?} {bg:?}");
            }
        }
    }

    #[test]
    fn every_motion_goes_onto_an_automatic_rig_of_another_shape() {
        // The sample's own picture rigged in one click: not the hand rig's joints and bones.
        let img = crate::sample::character(512);
        let model = crate::template::build_model(&img, &Default::default()).unwrap();
        let rig = crate::rig::autorig::auto_rig(&model.skeleton).unwrap();
        let hand = crate::sample::rig(512).unwrap();
        assert_ne!(
            (rig.joints.len(), rig.bones.len()),
            (hand.joints.len(), hand.bones.len())
        );
        let roles = rig.roles();
        for role in [
            Role::Head,
            Role::ArmLeft,
            Role::ArmRight,
            Role::LegLeft,
            Role::LegRight,
        ] {
            assert!(roles.contains_key(&role), "{role:?} in {roles:?}");
        }
        for name in NAMES {
            let keys = stored(name).unwrap().onto(&rig).unwrap();
            keys.validate(&rig).unwrap();
            assert_eq!(keys.keys.len(), frames_of(name));
        }
    }

    #[test]
    fn a_stored_motion_goes_onto_the_sample_in_one_call() {
        let rig = crate::sample::rig(512).unwrap();
        let walk = stored("walk").unwrap();
        let keys = walk.onto(&rig).unwrap();
        assert_eq!(keys.keys.len(), frames_of("walk"));
        keys.validate(&rig).unwrap();
        // On the very skeleton it was captured from, every key is the tracked frame itself (a
        // cycle that does not start at rest is not shifted onto rest).
        for (k, f) in keys.keys.iter().zip(&walk.frames) {
            for (a, b) in k.joints.iter().zip(&f.joints) {
                assert!(
                    (a[0] - b[0]).abs() < 0.05 && (a[1] - b[1]).abs() < 0.05,
                    "{a:?} {b:?}"
                );
            }
        }
    }
}
