//! §4 The figures the built-in motions are performed by, and how each motion turns their bones:
//! a standing figure with the sample's skeleton for the humanoid motions, a four-legged animal
//! seen from the side (facing right) for the animal's walk. Each pose is a few sine curves of
//! the phase `p` in 0..1 (one cycle), so every motion loops.

use crate::capture::CaptureError;
use crate::rig::Rig;
use glam::Vec2;
use std::f32::consts::TAU;

/// Which figure performs a motion.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Figure {
    /// The sample's rig: joints 0 head, 1 neck, 2 pelvis, 3–5 and 6–8 the arms (viewer's left
    /// first), 9–11 and 12–14 the legs.
    Standing,
    /// Joints 0 hips, 1 shoulders, 2 neck, 3 head, 4–5 and 6–7 the back legs (far one first),
    /// 8–9 and 10–11 the front legs (far one first), 12–13 the tail.
    FourLegged,
}

impl Figure {
    /// The figure's rest pose, on the sample's 512 px scale.
    pub fn rig(self) -> Result<Rig, CaptureError> {
        match self {
            Figure::Standing => {
                crate::sample::rig(512).map_err(|e| CaptureError::Track(e.to_string()))
            }
            Figure::FourLegged => Ok(Rig {
                // The far legs stand a little higher, as they would be seen, so their feet
                // never sit on the near legs' feet.
                joints: vec![
                    [170.0, 250.0],
                    [330.0, 250.0],
                    [380.0, 190.0],
                    [420.0, 150.0],
                    [150.0, 315.0],
                    [140.0, 380.0],
                    [195.0, 330.0],
                    [190.0, 400.0],
                    [310.0, 315.0],
                    [305.0, 380.0],
                    [350.0, 330.0],
                    [345.0, 400.0],
                    [120.0, 220.0],
                    [80.0, 235.0],
                ],
                bones: vec![
                    [0, 1],
                    [1, 2],
                    [2, 3],
                    [0, 4],
                    [4, 5],
                    [0, 6],
                    [6, 7],
                    [1, 8],
                    [8, 9],
                    [1, 10],
                    [10, 11],
                    [0, 12],
                    [12, 13],
                ],
                roles: None,
            }),
        }
    }

    /// The joint everything hangs from: the pelvis, or the animal's hips.
    pub fn root(self) -> usize {
        match self {
            Figure::Standing => 2,
            Figure::FourLegged => 0,
        }
    }
}

/// A pose: each bone's turn (radians from rest, inherited down the limb; positive turns the
/// picture's +x towards +y) and the root's move from rest.
pub struct Pose {
    pub turn: Vec<f32>,
    pub lift: Vec2,
}

/// The motion `name` at phase `p`; `None` for a name no figure performs.
pub fn pose(name: &str, p: f32) -> Option<Pose> {
    let standing = |f: fn(f32, &mut [f32; 14]) -> Vec2| {
        let mut turn = [0.0f32; 14];
        let lift = f(p, &mut turn);
        Pose {
            turn: turn.to_vec(),
            lift,
        }
    };
    Some(match name {
        "walk" => standing(|p, t| stride(p, t, [0.25, 0.45, 0.3, 0.25, 4.0])),
        "run" => standing(|p, t| stride(p, t, [0.45, 0.8, 0.5, 1.0, 10.0])),
        "jump" => standing(jump),
        "wave" => standing(wave),
        "dance" => standing(dance),
        "jacks" => standing(jacks),
        "zombie" => standing(zombie),
        "hop" => standing(hop),
        "animal_walk" => animal_walk(p),
        _ => return None,
    })
}

// Standing bones: 0 head, 1 spine, 2 and 5 the shoulders, 3–4 the viewer's left upper arm and
// forearm, 6–7 the right's, 8 and 11 the hips, 9–10 the left thigh and shin, 12–13 the right's.
// An arm or leg on the viewer's left swings outward with a positive turn, one on the right with
// a negative one.

/// Walk and run: legs and arms swing in opposition, the knee bending as its leg comes forward,
/// the body bobbing twice a cycle. `k` = leg, knee, arm and elbow swing, bob in pixels.
fn stride(p: f32, t: &mut [f32; 14], k: [f32; 5]) -> Vec2 {
    let [leg, knee, arm, elbow, bob] = k;
    let (s, c) = (TAU * p).sin_cos();
    t[9] = leg * s;
    t[12] = -leg * s;
    t[10] = -knee * (0.5 + 0.5 * c).powi(2);
    t[13] = knee * (0.5 - 0.5 * c).powi(2);
    t[3] = -arm * s;
    t[6] = arm * s;
    t[4] = -elbow;
    t[7] = elbow;
    Vec2::new(0.0, -bob * (2.0 * TAU * p).cos().abs())
}

/// Crouch, spring up with the arms swung up, land and crouch again.
fn jump(p: f32, t: &mut [f32; 14]) -> Vec2 {
    let c = (TAU * p).cos();
    let air = (TAU * p - TAU * 0.25).sin().max(0.0).powi(2);
    let crouch = (1.0 - air) * (0.5 - 0.5 * c);
    t[9] = 0.5 * crouch;
    t[10] = -crouch;
    t[12] = -0.5 * crouch;
    t[13] = crouch;
    t[3] = 1.6 * air;
    t[6] = -1.6 * air;
    Vec2::new(0.0, 40.0 * crouch - 90.0 * air)
}

/// The right arm up, its forearm swinging.
fn wave(p: f32, t: &mut [f32; 14]) -> Vec2 {
    let s = (TAU * p).sin();
    t[6] = -2.0;
    t[7] = -0.5 + 0.6 * s;
    t[3] = 0.1 * s;
    Vec2::ZERO
}

/// Hips swaying side to side, the body leaning against them, the arms raised in turn with
/// bent elbows, the knees dipping on every beat.
fn dance(p: f32, t: &mut [f32; 14]) -> Vec2 {
    let s = (TAU * p).sin();
    let up = 0.5 + 0.5 * s;
    let dip = (2.0 * TAU * p).sin().abs();
    t[1] = 0.12 * s;
    t[0] = -0.15 * s;
    t[3] = 0.3 + 1.2 * up;
    t[4] = 0.5 * up;
    t[6] = -0.3 - 1.2 * (1.0 - up);
    t[7] = -0.5 * (1.0 - up);
    t[9] = 0.15 * dip;
    t[10] = -0.3 * dip;
    t[12] = -0.15 * dip;
    t[13] = 0.3 * dip;
    Vec2::new(-24.0 * s, 12.0 * dip)
}

/// Jumping jacks: arms from the sides to over the head while the legs spread, a small jump on
/// each change, and back.
fn jacks(p: f32, t: &mut [f32; 14]) -> Vec2 {
    let open = 0.5 - 0.5 * (TAU * p).cos();
    t[3] = 2.0 * open;
    t[4] = 0.2 * open;
    t[6] = -2.0 * open;
    t[7] = -0.2 * open;
    t[9] = 0.35 * open;
    t[12] = -0.35 * open;
    Vec2::new(0.0, -30.0 * (TAU * p).sin().abs())
}

/// A zombie's shuffle: arms held out stiff, the head hanging to one side, one leg dragged,
/// the body rocking.
fn zombie(p: f32, t: &mut [f32; 14]) -> Vec2 {
    let (s, c) = (TAU * p).sin_cos();
    t[0] = 0.35 + 0.08 * s;
    t[1] = 0.08 * s;
    t[3] = 0.75 + 0.1 * s;
    t[4] = -0.35;
    t[6] = -0.75 + 0.1 * s;
    t[7] = 0.35;
    t[9] = 0.18 * s;
    t[10] = -0.3 * (0.5 + 0.5 * c).powi(2);
    t[12] = -0.08 * s;
    Vec2::new(10.0 * s, -3.0 * (2.0 * TAU * p).cos().abs())
}

/// Hopping on the viewer's right leg twice a cycle, the left leg tucked up, the arms out for
/// balance and flapping on each hop.
fn hop(p: f32, t: &mut [f32; 14]) -> Vec2 {
    let w = (2.0 * TAU * p).sin();
    let air = w.max(0.0);
    let crouch = (-w).max(0.0);
    t[9] = 0.55;
    t[10] = -1.7;
    t[12] = -0.3 * crouch;
    t[13] = 0.6 * crouch;
    t[3] = 0.9 + 0.35 * air;
    t[6] = -0.9 - 0.35 * air;
    Vec2::new(0.0, 18.0 * crouch - 45.0 * air)
}

// Four-legged bones: 0 back, 1 neck, 2 head, 3–4 far back leg, 5–6 near back leg, 7–8 far
// front leg, 9–10 near front leg, 11–12 tail. Facing right, a negative turn swings a leg
// forward.

/// A walk in the lateral sequence (far back, far front, near back, near front a quarter cycle
/// apart), each lower leg folding back as its leg comes forward, the head nodding and the tail
/// swinging.
fn animal_walk(p: f32) -> Pose {
    let mut turn = vec![0.0f32; 13];
    for (leg, phase) in [(3usize, 0.0f32), (7, 0.25), (5, 0.5), (9, 0.75)] {
        let (s, c) = (TAU * (p + phase)).sin_cos();
        turn[leg] = -0.35 * s;
        // The lower leg folds while the leg swings forward (its angle is growing forward).
        turn[leg + 1] = 0.7 * (0.5 + 0.5 * c).powi(2);
    }
    let s2 = (2.0 * TAU * p).sin();
    turn[1] = 0.08 * s2;
    turn[2] = -0.1 * s2;
    turn[11] = 0.25 * (TAU * p).sin();
    turn[12] = 0.3 * (TAU * p).sin();
    Pose {
        turn,
        lift: Vec2::new(0.0, -4.0 * (2.0 * TAU * p).cos().abs()),
    }
}

/// Which figure performs `name`.
pub fn figure_of(name: &str) -> Figure {
    if name == "animal_walk" {
        Figure::FourLegged
    } else {
        Figure::Standing
    }
}
