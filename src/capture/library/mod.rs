//! §4 A built-in motion library, captured by the project itself: each motion is a stick figure
//! (the sample character's skeleton, or a four-legged animal's) moved by a few sine curves
//! (`poses`), drawn frame by frame with a coloured disc on every joint over a textured background, tracked
//! by the default tracker from rectangles on its first frame, and stored as the tracked joints
//! (`assets/motions/*.json`, written by `cargo run --release --example motions`). A motion is
//! retargeted (§4.2) onto any rig: bone for bone onto one shaped like the sample's, chain by chain
//! (by role) onto any other.

mod poses;

use super::chains::ChainRetarget;
use super::retarget::{retarget_any, Follow};
use super::tracker::{track, TrackParams};
use super::{CaptureError, Init, Rect, Track, TrackedFrame};
use crate::rig::body::{Anatomy, Exits};
use crate::rig::{Keys, Rig};
use glam::Vec2;
use image::{Rgba, RgbaImage};
use serde::{Deserialize, Serialize};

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
    /// The performer's parts where its file names them (a BVH's joints, `bvh::parts`); else
    /// they are told from the rest pose's shape.
    #[serde(skip)]
    #[cfg_attr(test, ts(skip))]
    pub parts: Option<Anatomy>,
    /// Where the performer's feet stand on the ground, frame by frame, where the file says
    /// (`ground`): the retargeted feet are kept there.
    #[serde(skip)]
    #[cfg_attr(test, ts(skip))]
    pub ground: Option<super::ground::Ground>,
}

impl Motion {
    /// The motion on `target` (a rig shaped like the sample's), one key a frame. A cycle does not
    /// start at rest, so the figure's rest pose goes first: retargeting (formulas 7–8) then
    /// carries every frame's bones as they are turned and stretched from rest, and that first
    /// key (the target's own rest) is dropped.
    pub fn onto(&self, target: &Rig) -> Result<Keys, CaptureError> {
        self.onto_any(target, &Exits::new(), Follow::Turns)
            .map(|r| r.keys)
    }

    /// As [`Motion::onto`], for a rig of any shape (chain by chain, `chains`) whose limbs leave
    /// its body at `exits` (`rig::body`), with the rig's parts the motion has nothing for.
    pub fn onto_any(
        &self,
        target: &Rig,
        exits: &Exits,
        follow: Follow,
    ) -> Result<ChainRetarget, CaptureError> {
        let mut frames = Vec::with_capacity(self.frames.len() + 1);
        frames.push(TrackedFrame {
            joints: self.rest.clone(),
            confidence: vec![1.0; self.rest.len()],
        });
        frames.extend(self.frames.iter().cloned());
        // Parts the file names go as they are; others are told from the first frame's shape
        // (and a target of the same shape then takes the motion bone for bone).
        let source = self.parts.clone().unwrap_or_else(|| Anatomy {
            roles: Default::default(),
            exits: self.anatomy().exits,
        });
        let mut out = retarget_any(
            &Track {
                frames,
                backdrop: None,
            },
            (&self.bones, &source),
            target,
            exits,
            follow,
        )?;
        out.keys.keys.remove(0);
        for (t, k) in out.keys.keys.iter_mut().enumerate() {
            k.frame = t as i64;
        }
        if let Some(ground) = &self.ground {
            ground.plant(&mut out.keys, target);
        }
        Ok(out)
    }

    /// How far, at most, a bone of `target` strays in `keys` (this motion on it, one key a
    /// frame) from the turn of the motion's part it follows, in degrees (`chains::turn_error`).
    pub fn turn_error(&self, target: &Rig, exits: &Exits, keys: &Keys) -> Option<f64> {
        let target_parts = Anatomy {
            roles: target.roles(),
            exits: exits.clone(),
        };
        let source = self.anatomy();
        super::chains::turn_error(
            &self.rest,
            &self.frames,
            &source,
            target,
            &target_parts,
            keys,
        )
    }

    /// The performer's chains and where its limbs leave its body: the performer is drawn like
    /// the sample, its collar and hip bones inside the body.
    fn anatomy(&self) -> Anatomy {
        self.parts
            .clone()
            .unwrap_or_else(|| Anatomy::by_shape(&self.rest, &self.bones))
    }
}

/// The motions, humanoid ones first; `animal_walk` is performed by a four-legged animal.
pub const NAMES: [&str; 9] = [
    "walk",
    "run",
    "jump",
    "wave",
    "dance",
    "jacks",
    "zombie",
    "hop",
    "animal_walk",
];
const FPS: u32 = 24;
/// The figure is drawn at half the sample's 512 px, lowered on a taller canvas so a jump stays in
/// the picture.
const SCALE: f32 = 0.5;
const DROP: Vec2 = Vec2::new(0.0, 50.0);
const CANVAS: (u32, u32) = (256, 320);

/// The stored motion called `name`.
pub fn stored(name: &str) -> Result<Motion, CaptureError> {
    let text = match name {
        "walk" => include_str!("../../../assets/motions/walk.json"),
        "run" => include_str!("../../../assets/motions/run.json"),
        "jump" => include_str!("../../../assets/motions/jump.json"),
        "wave" => include_str!("../../../assets/motions/wave.json"),
        "dance" => include_str!("../../../assets/motions/dance.json"),
        "jacks" => include_str!("../../../assets/motions/jacks.json"),
        "zombie" => include_str!("../../../assets/motions/zombie.json"),
        "hop" => include_str!("../../../assets/motions/hop.json"),
        "animal_walk" => include_str!("../../../assets/motions/animal_walk.json"),
        _ => return Err(unknown(name)),
    };
    serde_json::from_str(text).map_err(|e| CaptureError::Retarget(format!("motion {name}: {e}")))
}

/// The joints of `rig` (the figure performing `name`) at phase `p`, at the drawing's scale.
fn joints_at(rig: &Rig, root: usize, name: &str, p: f32) -> Result<Vec<Vec2>, CaptureError> {
    let pose = poses::pose(name, p).ok_or_else(|| unknown(name))?;
    let rest: Vec<Vec2> = rig
        .joints
        .iter()
        .map(|j| Vec2::new(j[0], j[1]) * SCALE + DROP)
        .collect();
    let mut out = rest.clone();
    let mut angle = vec![0.0f32; rig.joints.len()];
    out[root] = rest[root] + pose.lift * SCALE;
    // From the root outwards, each joint turned by its bone's turn plus its parent's.
    let tree = crate::rig::tree::walk(rig.joints.len(), &rig.bones, [root]);
    for &j in &tree.order {
        let Some((parent, bone)) = tree.parent[j] else {
            continue;
        };
        let total = angle[parent] + pose.turn.get(bone).copied().unwrap_or(0.0);
        angle[j] = total;
        out[j] = out[parent] + Vec2::from_angle(total).rotate(rest[j] - rest[parent]);
    }
    Ok(out)
}

fn unknown(name: &str) -> CaptureError {
    CaptureError::Retarget(format!(
        "there is no motion called {name:?} (there are {})",
        NAMES.join(", ")
    ))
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
    let figure = poses::figure_of(name);
    let rig = figure.rig()?;
    let truth = (0..frames)
        .map(|t| joints_at(&rig, figure.root(), name, t as f32 / frames as f32))
        .collect::<Result<Vec<_>, _>>()?;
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
    // Stored at the figure's own scale (the sample's), so the root's displacement means the same on it.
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
            parts: None,
            ground: None,
        },
        truth,
    ))
}

/// The search radius for the library clips: a running foot moves up to about 15 px a frame.
const RADIUS: u32 = 24;

/// Frames of one whole cycle of each motion at 24 fps: a second; a second and a half for the jump
/// and the animal's walk; two for the dance and the zombie's shuffle.
pub fn frames_of(name: &str) -> usize {
    match name {
        "jump" | "animal_walk" => 36,
        "dance" | "zombie" => 48,
        _ => 24,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rig::roles::Role;

    #[test]
    fn the_motion_panel_offers_every_built_in_motion_one_click_away() {
        let page = include_str!("../../../index.html");
        for name in NAMES {
            assert!(
                page.contains(&format!("<option value=\"{name}\">")),
                "index.html has no option for {name}"
            );
        }
    }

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
        let rig = crate::rig::autorig::auto_rig_of(&model).unwrap();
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
    fn a_figures_motion_goes_onto_an_animal_and_the_animals_onto_a_figure() {
        // How far each of a chain's joints travels over the motion.
        let travel = |keys: &Keys, chain: &[usize]| {
            chain
                .iter()
                .map(|&j| {
                    let xs = keys.keys.iter().map(|k| k.joints[j][0]);
                    let ys = keys.keys.iter().map(|k| k.joints[j][1]);
                    let span = |v: Vec<f32>| {
                        v.iter().copied().fold(f32::MIN, f32::max)
                            - v.iter().copied().fold(f32::MAX, f32::min)
                    };
                    span(xs.collect()).max(span(ys.collect()))
                })
                .fold(0.0f32, f32::max)
        };
        let animal = poses::Figure::FourLegged.rig().unwrap();
        let walk = stored("walk")
            .unwrap()
            .onto_any(&animal, &Exits::new(), Follow::Turns)
            .unwrap();
        // The figure's legs drive the back legs, its arms the front legs; nothing drives a tail.
        assert_eq!(walk.unmatched, vec![Role::Tail]);
        let roles = animal.roles();
        for role in [
            Role::LegFrontLeft,
            Role::LegFrontRight,
            Role::LegBackLeft,
            Role::LegBackRight,
        ] {
            assert!(travel(&walk.keys, &roles[&role]) > 10.0, "{role:?}");
        }
        let figure = crate::sample::rig(512).unwrap();
        let trot = stored("animal_walk")
            .unwrap()
            .onto_any(&figure, &Exits::new(), Follow::Turns)
            .unwrap();
        assert!(trot.unmatched.is_empty(), "{:?}", trot.unmatched);
        let roles = figure.roles();
        for role in [Role::ArmLeft, Role::ArmRight, Role::LegLeft, Role::LegRight] {
            assert!(travel(&trot.keys, &roles[&role]) > 10.0, "{role:?}");
        }
        trot.keys.validate(&figure).unwrap();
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
