//! §4.1 Clips of figures drawn at random, with their true joints, for measuring the tracker on
//! footage it was not tuned on (issue 29). Each seed draws its own figure — proportions, limb
//! widths, colours (left and right alike in half the clips, clothes of one colour in some),
//! stripes, a backdrop (plain, textured or photo-like) — doing a walk, a run, kicks or jumping
//! jacks at 12–30 fps, drifting across the picture, its far limbs behind the body and its near
//! limbs in front (and in some clips the other way round halfway through).
//!
//! Two sets split by seed and fixed before any tuning: `tuning` (seeds 1–120; 1–20 at first,
//! then 1–60) and `heldout` (seeds 1001–1020), to be only measured. Two more of squats seen
//! from the front, the thighs and shins seen shortened as the knees come towards the camera
//! (added later, so the first sets' clips stay as they were): `fore` (seeds 2001–2020) and
//! `foreheld` (seeds 3001–3010), held out the same way.
//!
//! `cargo run --release --example clips [-- OUT_DIR]` writes, per clip, `NAME.gif`,
//! `NAME.init.json` (15 px squares on the first frame's joints, and the bones) and
//! `NAME.truth.json` (`{"frames": [{"joints": [[x, y], ...]}, ...], "half_widths": [{"bone":
//! [a, b], "half_width": w}, ...]}`, the half-widths as drawn), default `target/clips`;
//! `python3 scripts/track-clips.py` tracks them and prints the errors.

use glam::Vec2;
use image::codecs::gif::{GifEncoder, Repeat};
use image::{Delay, Frame, Rgba, RgbaImage};
use skelanim::geom::segment_distance_f32;
use std::path::{Path, PathBuf};

mod common;
use common::Rand;

fn chance(r: &mut Rand, p: f32) -> bool {
    r.next() < p
}

fn colour(r: &mut Rand) -> [f32; 3] {
    [
        r.range(20.0, 235.0),
        r.range(20.0, 235.0),
        r.range(20.0, 235.0),
    ]
}

/// The joints as `FIGURE_BONES` numbers them; the near arm 3–5, the far arm 6–8, the near leg
/// 9–11 and the far leg 12–14.
use skelanim::capture::synthetic::FIGURE_BONES as BONES;

#[derive(Clone, Copy)]
enum Motion {
    Walk,
    Run,
    Kicks,
    Jacks,
    /// Seen from the front, squatting with the knees coming towards the camera: the thighs
    /// and shins are seen shortened.
    Squats,
}

impl Motion {
    fn name(self) -> &'static str {
        match self {
            Motion::Walk => "walk",
            Motion::Run => "run",
            Motion::Kicks => "kicks",
            Motion::Jacks => "jacks",
            Motion::Squats => "squats",
        }
    }
}

/// A figure drawn at random: its sizes in pixels and its colours.
struct Figure {
    torso: f32,
    torso_width: f32,
    head: f32,
    neck: f32,
    shoulder: f32,
    hip: f32,
    upper_arm: f32,
    forearm: f32,
    thigh: f32,
    shin: f32,
    arm_width: f32,
    leg_width: f32,
    skin: [f32; 3],
    body: [f32; 3],
    /// Near arm, far arm, near leg, far leg.
    limbs: [[f32; 3]; 4],
    stripes: Option<f32>,
    alike: bool,
}

impl Figure {
    fn random(r: &mut Rand, size: f32) -> Figure {
        let torso = size * r.range(0.28, 0.36);
        let leg = size * r.range(0.40, 0.48);
        let arm = torso * r.range(1.0, 1.3);
        let skin = colour(r);
        let body = colour(r);
        let one_colour = chance(r, 0.2);
        let alike = one_colour || chance(r, 0.5);
        let arm_colour = if one_colour { body } else { colour(r) };
        let leg_colour = if one_colour { body } else { colour(r) };
        let limbs = if alike {
            [arm_colour, arm_colour, leg_colour, leg_colour]
        } else {
            [arm_colour, colour(r), leg_colour, colour(r)]
        };
        let thigh_share = r.range(0.45, 0.55);
        let upper_share = r.range(0.45, 0.55);
        Figure {
            torso,
            torso_width: torso * r.range(0.35, 0.6),
            head: size * r.range(0.06, 0.09),
            neck: size * r.range(0.02, 0.05),
            shoulder: torso * r.range(0.05, 0.3),
            hip: torso * r.range(0.05, 0.2),
            upper_arm: arm * upper_share,
            forearm: arm * (1.0 - upper_share),
            thigh: leg * thigh_share,
            shin: leg * (1.0 - thigh_share),
            arm_width: size * r.range(0.025, 0.045),
            leg_width: size * r.range(0.035, 0.06),
            skin,
            body,
            limbs,
            stripes: chance(r, 0.3).then(|| r.range(6.0, 14.0)),
            alike,
        }
    }

    /// The joints at phase `p` (turns of the cycle) of `motion`, the pelvis at `at`. Angles are
    /// from straight down, positive towards the figure's front (+x).
    fn joints(&self, motion: Motion, p: f32, at: Vec2, amp: f32) -> Vec<Vec2> {
        let tau = std::f32::consts::TAU;
        let s = (tau * p).sin();
        let c = (tau * p).cos();
        let dir = |a: f32| Vec2::new(a.sin(), a.cos());
        let deg = |d: f32| d.to_radians() * amp;
        // How far down a squat is, 0 standing to 1 at the bottom.
        let down = 0.5 - 0.5 * c;
        // (lean, near hip, near knee, far hip, far knee, near shoulder, near elbow, far shoulder,
        // far elbow, bob, hips spread, arms spread)
        let (lean, nh, nk, fh, fk, ns, ne, fs, fe, bob, spread) = match motion {
            Motion::Walk => (
                deg(4.0),
                deg(28.0) * s,
                -deg(30.0) * (0.5 - 0.5 * c).max(0.0),
                -deg(28.0) * s,
                -deg(30.0) * (0.5 + 0.5 * c).max(0.0),
                -deg(30.0) * s,
                deg(25.0),
                deg(30.0) * s,
                deg(25.0),
                3.0 * (2.0 * tau * p).cos(),
                0.0,
            ),
            Motion::Run => (
                deg(12.0),
                deg(45.0) * s,
                -deg(70.0) * (0.5 - 0.5 * c),
                -deg(45.0) * s,
                -deg(70.0) * (0.5 + 0.5 * c),
                -deg(50.0) * s,
                deg(80.0),
                deg(50.0) * s,
                deg(80.0),
                6.0 * (2.0 * tau * p).cos(),
                0.0,
            ),
            Motion::Kicks => {
                let kick = (s.max(0.0)).powi(2);
                (
                    -deg(8.0) * kick,
                    deg(85.0) * kick,
                    -deg(40.0) * (1.0 - kick) * s.max(0.0),
                    -deg(10.0) * kick,
                    0.0,
                    deg(70.0) * (1.0 - kick),
                    deg(60.0) * kick,
                    deg(80.0) * kick,
                    deg(10.0),
                    0.0,
                    0.0,
                )
            }
            Motion::Jacks => {
                let up = 0.5 - 0.5 * c;
                (
                    0.0,
                    deg(20.0) * up,
                    0.0,
                    -deg(20.0) * up,
                    0.0,
                    deg(160.0) * up,
                    deg(10.0),
                    -deg(160.0) * up,
                    -deg(10.0),
                    -8.0 * up,
                    1.0,
                )
            }
            Motion::Squats => (
                0.0,
                deg(30.0) * down,
                -deg(50.0) * down,
                -deg(30.0) * down,
                deg(50.0) * down,
                deg(70.0) * down,
                deg(15.0),
                -deg(70.0) * down,
                -deg(15.0),
                self.thigh * 0.45 * down,
                1.0,
            ),
        };
        // The shares of their lengths the thigh and shin are seen at: a squat's thighs come
        // towards the camera (seen up to half as long), its shins less.
        let (thigh, shin) = match motion {
            Motion::Squats => (
                self.thigh * (1.0 - 0.5 * down),
                self.shin * (1.0 - 0.3 * down),
            ),
            _ => (self.thigh, self.shin),
        };
        let pelvis = at + Vec2::new(0.0, bob);
        let up = -dir(lean);
        let neck = pelvis + up * self.torso;
        let head = neck + up * (self.neck + self.head);
        let across = Vec2::new(-up.y, up.x) * spread;
        // Seen from the side (no spread) the near shoulder and hip stand a little in front of
        // the far ones, never on them.
        let depth = |w: f32| Vec2::new((w * 0.3).max(4.0) * (1.0 - spread), 0.0);
        let near_shoulder =
            neck + across * self.shoulder - up * self.shoulder * 0.3 + depth(self.shoulder);
        let far_shoulder =
            neck - across * self.shoulder - up * self.shoulder * 0.3 - depth(self.shoulder);
        let near_hip = pelvis + across * self.hip + depth(self.hip);
        let far_hip = pelvis - across * self.hip - depth(self.hip);
        let limb = |root: Vec2, a: f32, bend: f32, first: f32, second: f32| {
            let mid = root + dir(a + lean) * first;
            (mid, mid + dir(a + bend + lean) * second)
        };
        let (ne_at, nh_at) = limb(near_shoulder, ns, ne, self.upper_arm, self.forearm);
        let (fe_at, fh_at) = limb(far_shoulder, fs, fe, self.upper_arm, self.forearm);
        let (nk_at, na_at) = limb(near_hip, nh, nk, thigh, shin);
        let (fk_at, fa_at) = limb(far_hip, fh, fk, thigh, shin);
        vec![
            pelvis,
            neck,
            head,
            near_shoulder,
            ne_at,
            nh_at,
            far_shoulder,
            fe_at,
            fh_at,
            near_hip,
            nk_at,
            na_at,
            far_hip,
            fk_at,
            fa_at,
        ]
    }
}

/// One layer of a frame: a capsule between two points, its half-width and colour.
#[derive(Clone)]
struct Layer {
    a: Vec2,
    b: Vec2,
    r: f32,
    colour: [f32; 3],
    stripes: Option<f32>,
}

/// The figure's layers at `joints`, back to front: the far limbs behind the body and the near
/// ones in front, unless `swapped`.
fn layers(f: &Figure, j: &[Vec2], swapped: bool) -> Vec<Layer> {
    let layer = |a: usize, b: usize, r: f32, colour: [f32; 3]| Layer {
        a: j[a],
        b: j[b],
        r,
        colour,
        stripes: f.stripes,
    };
    // A limb from joint k: its upper bone, and the lower a little thinner.
    let limb = |k: usize, width: f32, c: [f32; 3]| {
        vec![
            layer(k, k + 1, width, c),
            layer(k + 1, k + 2, width * 0.9, c),
        ]
    };
    let (arm, leg) = (f.arm_width, f.leg_width);
    let far: Vec<Layer> = [limb(6, arm, f.limbs[1]), limb(12, leg, f.limbs[3])].concat();
    let near: Vec<Layer> = [limb(9, leg, f.limbs[2]), limb(3, arm, f.limbs[0])].concat();
    let body = vec![
        Layer {
            a: j[0],
            b: j[1],
            r: f.torso_width * 0.5,
            colour: f.body,
            stripes: None,
        },
        Layer {
            a: j[2],
            b: j[2],
            r: f.head,
            colour: f.skin,
            stripes: None,
        },
    ];
    let (back, front) = if swapped { (near, far) } else { (far, near) };
    [back, body, front].concat()
}

#[derive(Clone, Copy)]
enum Backdrop {
    Plain([f32; 3]),
    Textured([f32; 3], f32),
    Photo([f32; 3], [f32; 3], [(f32, f32, f32); 4]),
}

impl Backdrop {
    fn random(r: &mut Rand, w: f32, h: f32) -> Backdrop {
        match (r.next() * 3.0) as u32 {
            0 => Backdrop::Plain(colour(r)),
            1 => Backdrop::Textured(colour(r), r.range(10.0, 40.0)),
            _ => Backdrop::Photo(
                colour(r),
                colour(r),
                [(); 4].map(|()| (r.range(0.0, w), r.range(0.0, h), r.range(20.0, 90.0))),
            ),
        }
    }

    fn at(&self, x: f32, y: f32, h: f32) -> [f32; 3] {
        match *self {
            Backdrop::Plain(c) => c,
            Backdrop::Textured(c, amount) => {
                let n = ((x * 12.9898 + y * 78.233).sin() * 43758.547).fract() - 0.5;
                c.map(|v| v + n * amount)
            }
            Backdrop::Photo(top, bottom, blobs) => {
                let t = y / h;
                let mut c = [0, 1, 2].map(|k| top[k] * (1.0 - t) + bottom[k] * t);
                for (bx, by, br) in blobs {
                    let d = ((x - bx).powi(2) + (y - by).powi(2)).sqrt();
                    if d < br {
                        c = c.map(|v| v * 0.8 + 40.0 * (1.0 - d / br));
                    }
                }
                c
            }
        }
    }
}

fn draw(layers: &[Layer], backdrop: &Backdrop, w: u32, h: u32) -> RgbaImage {
    RgbaImage::from_fn(w, h, |x, y| {
        let p = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
        let mut c = backdrop.at(p.x, p.y, h as f32);
        for l in layers {
            let d = segment_distance_f32(p, l.a, l.b);
            if d < l.r {
                // Shaded as a tube, and striped across the limb where the clothes are.
                let mut shade = 0.8 + 0.2 * (1.0 - d / l.r);
                if let Some(period) = l.stripes {
                    let along = (p - l.a).dot((l.b - l.a).normalize_or_zero());
                    if (along / period).rem_euclid(2.0) < 1.0 {
                        shade *= 0.75;
                    }
                }
                c = l.colour.map(|v| v * shade);
            }
        }
        let [r, g, b] = c.map(|v| v.clamp(0.0, 255.0) as u8);
        Rgba([r, g, b, 255])
    })
}

struct Clip {
    name: String,
    frames: Vec<RgbaImage>,
    joints: Vec<Vec<Vec2>>,
    fps: u32,
    /// Each drawn bone's half-width, by its joints (the head's radius on the neck's bone).
    widths: Vec<([usize; 2], f32)>,
}

/// Clip `seed` of `set`, doing `motion` where given (the draws are the same either way, so the
/// first sets' clips do not change).
fn clip(set: &str, seed: u64, motion: Option<Motion>) -> Clip {
    let mut r = Rand(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ 0x5DEE_CE66);
    for _ in 0..4 {
        r.next();
    }
    let (w, h) = (384u32, 384u32);
    let size = r.range(250.0, 330.0);
    let figure = Figure::random(&mut r, size);
    let drawn =
        [Motion::Walk, Motion::Run, Motion::Kicks, Motion::Jacks][(r.next() * 4.0) as usize % 4];
    let motion = motion.unwrap_or(drawn);
    let fps = [12, 15, 20, 24, 30][(r.next() * 5.0) as usize % 5];
    let cycle_s = r.range(0.8, 1.6);
    let amp = r.range(0.8, 1.2);
    let drift = r.range(-1.0, 1.0) * 24.0 / fps as f32;
    let swap_at = chance(&mut r, 0.25).then(|| r.range(10.0, 30.0) as usize);
    let backdrop = Backdrop::random(&mut r, w as f32, h as f32);
    let mirror = chance(&mut r, 0.5);
    let start = r.next();
    let n = 40;
    let base = Vec2::new(w as f32 * 0.5 - drift * n as f32 * 0.5, h as f32 * 0.55);
    let mut frames = Vec::with_capacity(n);
    let mut joints = Vec::with_capacity(n);
    for t in 0..n {
        let p = start + t as f32 / (fps as f32 * cycle_s);
        let mut j = figure.joints(motion, p, base + Vec2::new(drift * t as f32, 0.0), amp);
        if mirror {
            let cx = base.x + drift * t as f32;
            for q in &mut j {
                q.x = 2.0 * cx - q.x;
            }
        }
        let swapped = swap_at.is_some_and(|s| t >= s);
        frames.push(draw(&layers(&figure, &j, swapped), &backdrop, w, h));
        joints.push(j);
    }
    let name = format!(
        "{set}-{seed}-{}{}{}",
        motion.name(),
        if figure.alike { "-alike" } else { "" },
        if swap_at.is_some() { "-swap" } else { "" }
    );
    let (arm, leg) = (figure.arm_width, figure.leg_width);
    let widths = vec![
        ([1, 0], figure.torso_width * 0.5),
        ([1, 2], figure.head),
        ([3, 4], arm),
        ([4, 5], arm * 0.9),
        ([6, 7], arm),
        ([7, 8], arm * 0.9),
        ([9, 10], leg),
        ([10, 11], leg * 0.9),
        ([12, 13], leg),
        ([13, 14], leg * 0.9),
    ];
    Clip {
        name,
        frames,
        joints,
        fps,
        widths,
    }
}

fn write(dir: &Path, c: &Clip) -> std::io::Result<()> {
    let gif = std::fs::File::create(dir.join(format!("{}.gif", c.name)))?;
    let mut enc = GifEncoder::new_with_speed(std::io::BufWriter::new(gif), 10);
    enc.set_repeat(Repeat::Infinite)
        .map_err(std::io::Error::other)?;
    let delay = Delay::from_numer_denom_ms(1000, c.fps);
    for f in &c.frames {
        enc.encode_frame(Frame::from_parts(f.clone(), 0, 0, delay))
            .map_err(std::io::Error::other)?;
    }
    drop(enc);
    let point = |p: &Vec2| [p.x, p.y];
    let rects: Vec<serde_json::Value> = c.joints[0]
        .iter()
        .map(|p| serde_json::json!({"x": p.x.round(), "y": p.y.round(), "w": 15.0, "h": 15.0}))
        .collect();
    let init = serde_json::json!({"rects": rects, "bones": BONES});
    std::fs::write(dir.join(format!("{}.init.json", c.name)), init.to_string())?;
    let truth = serde_json::json!({
        "fps": c.fps,
        "half_widths": c.widths.iter().map(|(b, w)| serde_json::json!({"bone": b, "half_width": w})).collect::<Vec<_>>(),
        "frames": c.joints.iter().map(|j| serde_json::json!({
            "joints": j.iter().map(point).collect::<Vec<_>>()
        })).collect::<Vec<_>>()
    });
    std::fs::write(
        dir.join(format!("{}.truth.json", c.name)),
        truth.to_string(),
    )
}

fn main() -> std::io::Result<()> {
    let dir = PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "target/clips".into()),
    );
    std::fs::create_dir_all(&dir)?;
    let sets = [
        ("tuning", 1..=120u64, None),
        ("heldout", 1001..=1020, None),
        ("fore", 2001..=2020, Some(Motion::Squats)),
        ("foreheld", 3001..=3010, Some(Motion::Squats)),
    ];
    for (set, seeds, motion) in sets {
        for seed in seeds {
            let c = clip(set, seed, motion);
            write(&dir, &c)?;
            println!("{}", c.name);
        }
    }
    Ok(())
}
