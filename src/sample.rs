//! §3.1 The built-in template character: drawn in code from signed distance fields (a head,
//! a body, two two-segment arms and legs spread apart), antialiased, on a transparent background,
//! so the page opens with something to rig at any resolution and the benchmarks can scale it.
//! Also slender limbs with bent poses (four bones, and issue 8's two-bone arm), the benchmarks'
//! cases of small joint areas.

use crate::rig::{Pose, Rig};
use glam::Vec2;
use image::{Rgba, RgbaImage};

/// The sample's rig (head, spine, two-bone arms and legs) for the 512 px picture.
const RIG_JSON: &str = include_str!("../assets/sample_rig.json");
/// A pose of that rig: one elbow bent, the other raised, one shin stretched.
const POSE_JSON: &str = include_str!("../assets/sample_pose.json");

fn scaled(joints: &mut [[f32; 2]], size: u32) {
    let s = size.max(16) as f32 / 512.0;
    for j in joints {
        j[0] *= s;
        j[1] *= s;
    }
}

/// The rig of [`character`] drawn at `size` pixels.
pub fn rig(size: u32) -> Result<Rig, serde_json::Error> {
    let mut r: Rig = serde_json::from_str(RIG_JSON)?;
    scaled(&mut r.joints, size);
    Ok(r)
}

/// The demonstration pose of [`rig`] at `size` pixels.
pub fn pose(size: u32) -> Result<Pose, serde_json::Error> {
    let mut p: Pose = serde_json::from_str(POSE_JSON)?;
    scaled(&mut p.joints, size);
    Ok(p)
}

fn capsule(p: Vec2, a: Vec2, b: Vec2, r: f32) -> f32 {
    crate::geom::segment_distance_f32(p, a, b) - r
}

fn circle(p: Vec2, c: Vec2, r: f32) -> f32 {
    p.distance(c) - r
}

struct Part {
    sdf: fn(Vec2) -> f32,
    colour: [u8; 3],
}

fn v(x: f32, y: f32) -> Vec2 {
    Vec2::new(x, y)
}

// Body parts in unit coordinates (y down). Later parts are drawn over earlier ones.
const SKIN: [u8; 3] = [244, 204, 166];
const SHIRT: [u8; 3] = [66, 126, 206];
const TROUSERS: [u8; 3] = [72, 74, 104];
const SHOES: [u8; 3] = [128, 66, 36];
const HAIR: [u8; 3] = [92, 56, 30];
const INK: [u8; 3] = [38, 30, 34];

fn parts() -> Vec<Part> {
    vec![
        Part {
            sdf: |p| capsule(p, v(0.45, 0.62), v(0.40, 0.76), 0.045),
            colour: TROUSERS,
        },
        Part {
            sdf: |p| capsule(p, v(0.40, 0.76), v(0.37, 0.88), 0.04),
            colour: TROUSERS,
        },
        Part {
            sdf: |p| capsule(p, v(0.37, 0.91), v(0.30, 0.92), 0.032),
            colour: SHOES,
        },
        Part {
            sdf: |p| capsule(p, v(0.55, 0.62), v(0.60, 0.76), 0.045),
            colour: TROUSERS,
        },
        Part {
            sdf: |p| capsule(p, v(0.60, 0.76), v(0.63, 0.88), 0.04),
            colour: TROUSERS,
        },
        Part {
            sdf: |p| capsule(p, v(0.63, 0.91), v(0.70, 0.92), 0.032),
            colour: SHOES,
        },
        Part {
            sdf: |p| capsule(p, v(0.41, 0.37), v(0.29, 0.47), 0.04),
            colour: SHIRT,
        },
        Part {
            sdf: |p| capsule(p, v(0.29, 0.47), v(0.19, 0.57), 0.034),
            colour: SKIN,
        },
        Part {
            sdf: |p| circle(p, v(0.17, 0.59), 0.045),
            colour: SKIN,
        },
        Part {
            sdf: |p| capsule(p, v(0.59, 0.37), v(0.71, 0.47), 0.04),
            colour: SHIRT,
        },
        Part {
            sdf: |p| capsule(p, v(0.71, 0.47), v(0.81, 0.57), 0.034),
            colour: SKIN,
        },
        Part {
            sdf: |p| circle(p, v(0.83, 0.59), 0.045),
            colour: SKIN,
        },
        Part {
            sdf: |p| capsule(p, v(0.5, 0.25), v(0.5, 0.33), 0.035),
            colour: SKIN,
        },
        Part {
            sdf: |p| capsule(p, v(0.5, 0.40), v(0.5, 0.56), 0.1),
            colour: SHIRT,
        },
        Part {
            sdf: |p| circle(p, v(0.5, 0.17), 0.105),
            colour: SKIN,
        },
        Part {
            sdf: |p| {
                circle(p, v(0.5, 0.155), 0.108)
                    .max(p.y - 0.115)
                    .max(-circle(p, v(0.5, 0.20), 0.085))
            },
            colour: HAIR,
        },
    ]
}

// Face details are drawn in ink inside the head; they do not change the silhouette.
fn face(p: Vec2) -> f32 {
    let eyes = circle(p, v(0.46, 0.165), 0.012).min(circle(p, v(0.54, 0.165), 0.012));
    let mouth = circle(p, v(0.5, 0.19), 0.035).abs().max(0.207 - p.y) - 0.005;
    eyes.min(mouth)
}

/// The sample character on a `size`×`size` transparent canvas (straight, not premultiplied, alpha).
pub fn character(size: u32) -> RgbaImage {
    let size = size.max(16);
    let s = size as f32;
    let parts = parts();
    let outline = (2.5 / 512.0 * s).max(1.0);
    RgbaImage::from_fn(size, size, |x, y| {
        let p = v((x as f32 + 0.5) / s, (y as f32 + 0.5) / s);
        let mut union = f32::MAX;
        let mut colour = [0u8; 3];
        for part in &parts {
            let d = (part.sdf)(p) * s;
            union = union.min(d);
            if d < 0.5 {
                colour = part.colour;
            }
        }
        let alpha = (0.5 - union).clamp(0.0, 1.0);
        if alpha <= 0.0 {
            return Rgba([0, 0, 0, 0]);
        }
        let ink = (outline + 0.5 + union)
            .clamp(0.0, 1.0)
            .max((0.5 - face(p) * s).clamp(0.0, 1.0));
        let mix =
            |c: usize| (f32::from(colour[c]) * (1.0 - ink) + f32::from(INK[c]) * ink).round() as u8;
        Rgba([mix(0), mix(1), mix(2), (alpha * 255.0).round() as u8])
    })
}

/// A slender limb, a capsule 1000·s × 44·s px lying along y = 60·s on white, its rig (five joints
/// along the middle, four bones) and a pose bending the three inner joints by 90°, −60° and 120°.
pub fn slender(s: f32) -> (RgbaImage, Rig, Pose) {
    limb(s, 220.0, &[0.0, 90.0, -60.0, 120.0])
}

/// The arm of issue 8's held-out comparison (and `scripts/arap-compare.py`): a capsule 44·s px
/// thick from (60, 60)·s to (720, 60)·s, two bones of 330·s px, the elbow bent 90°.
pub fn arm(s: f32) -> (RgbaImage, Rig, Pose) {
    limb(s, 330.0, &[0.0, 90.0])
}

/// A capsule of half-width 22·s px along y = 60·s from x = 60·s, one bone of `bone`·s px per entry
/// of `turns`, on white; its rig along the middle and a pose turning each bone by its entry
/// (degrees) from the one before.
fn limb(s: f32, bone: f32, turns: &[f32]) -> (RgbaImage, Rig, Pose) {
    let s = s.clamp(0.1, 8.0);
    let length = bone * turns.len() as f32;
    let (a, b) = (v(60.0, 60.0) * s, v(60.0 + length, 60.0) * s);
    let img = RgbaImage::from_fn(((length + 120.0) * s) as u32, (120.0 * s) as u32, |x, y| {
        if capsule(v(x as f32 + 0.5, y as f32 + 0.5), a, b, 22.0 * s) < 0.0 {
            Rgba([200, 60, 60, 255])
        } else {
            Rgba([255, 255, 255, 255])
        }
    });
    let joints: Vec<[f32; 2]> = (0..=turns.len())
        .map(|k| [(60.0 + bone * k as f32) * s, 60.0 * s])
        .collect();
    let rig = Rig {
        joints: joints.clone(),
        bones: (0..turns.len()).map(|k| [k, k + 1]).collect(),
        roles: None,
    };
    let mut posed = vec![v(joints[0][0], joints[0][1])];
    let mut angle = 0.0f32;
    for (k, turn) in turns.iter().enumerate() {
        angle += turn.to_radians();
        posed.push(posed[k] + Vec2::from_angle(angle) * bone * s);
    }
    let pose = Pose::new(posed.iter().map(|p| [p.x, p.y]).collect());
    (img, rig, pose)
}

#[cfg(test)]
mod tests {
    #[test]
    fn sample_rig_and_pose_fit_together() {
        let r = super::rig(1024).unwrap();
        r.validate().unwrap();
        let p = super::pose(1024).unwrap();
        r.check_pose(&p.joints).unwrap();
        assert_eq!(r.joints[0], [512.0, 140.0]);
    }

    #[test]
    fn sample_has_transparent_border_and_a_body() {
        let img = super::character(256);
        assert_eq!(img.get_pixel(0, 0)[3], 0);
        assert_eq!(img.get_pixel(128, 128)[3], 255);
        let covered = img.pixels().filter(|p| p[3] > 128).count();
        assert!(
            covered > 256 * 256 / 10 && covered < 256 * 256 / 2,
            "{covered}"
        );
    }
}
