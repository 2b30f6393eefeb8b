//! §4.1 Synthetic sequences with known joints, for the tracker's benchmarks and timing page:
//! made here rather than stored, so every run measures the same motion.

use super::{Init, Rect};
use glam::Vec2;
use image::{Rgba, RgbaImage};

/// `n` frames of ten coloured discs (the joints of a chain of nine bones) circling their own
/// centres on a textured 320×240 background, and their rectangles (15×15) on the first frame.
pub fn ten_joints(n: usize) -> (Vec<RgbaImage>, Init) {
    let centre = |j: usize, t: usize| {
        let base = Vec2::new(40.0 + 28.0 * j as f32, 80.0 + 40.0 * (j % 3) as f32);
        base + Vec2::from_angle(t as f32 * 0.15 + j as f32) * 10.0
    };
    let frames = (0..n)
        .map(|t| {
            RgbaImage::from_fn(320, 240, |x, y| {
                let p = Vec2::new(x as f32, y as f32);
                for j in 0..10 {
                    if p.distance(centre(j, t)) < 6.0 {
                        return Rgba([(j * 25) as u8, 200 - (j * 15) as u8, 90, 255]);
                    }
                }
                let v = ((x * 7 + y * 13) % 40) as u8;
                Rgba([200 + v / 2, 200, 180 + v, 255])
            })
        })
        .collect();
    let rects = (0..10)
        .map(|j| {
            let c = centre(j, 0);
            Rect::square(c.x, c.y, 15.0)
        })
        .collect();
    let bones = (1..10).map(|j| [j - 1, j]).collect();
    (frames, Init { rects, bones })
}

/// A figure's 15 joints joined: pelvis 0, neck 1, head 2; one arm 3–5 and the other 6–8
/// (shoulder, elbow, hand); one leg 9–11 and the other 12–14 (hip, knee, ankle).
pub const FIGURE_BONES: [[usize; 2]; 14] = [
    [0, 1],
    [1, 2],
    [1, 3],
    [3, 4],
    [4, 5],
    [1, 6],
    [6, 7],
    [7, 8],
    [0, 9],
    [9, 10],
    [10, 11],
    [0, 12],
    [12, 13],
    [13, 14],
];

/// `n` frames of a 512×512 figure of 15 joints walking in profile (capsules over a textured
/// backdrop: body, head, two arms and two legs alike in colour), and 15×15 rectangles on its
/// first frame's joints: the figure tracker's benchmark.
pub fn walking_figure(n: usize) -> (Vec<RgbaImage>, Init) {
    let bones = FIGURE_BONES.to_vec();
    let joints = |t: usize| {
        let s = (t as f32 * 0.3).sin();
        let pelvis = Vec2::new(220.0 + 2.0 * t as f32, 250.0);
        let neck = pelvis - Vec2::new(0.0, 130.0);
        let dir = |a: f32| Vec2::new(a.sin(), a.cos());
        let limb = |root: Vec2, a: f32, bend: f32, l: f32| {
            let mid = root + dir(a) * l;
            [root, mid, mid + dir(a + bend) * l * 0.9]
        };
        let mut j = vec![pelvis, neck, neck - Vec2::new(0.0, 45.0)];
        j.extend(limb(neck + Vec2::new(4.0, 10.0), -0.5 * s, 0.4, 60.0));
        j.extend(limb(neck + Vec2::new(-4.0, 10.0), 0.5 * s, 0.4, 60.0));
        j.extend(limb(pelvis + Vec2::new(4.0, 0.0), 0.45 * s, -0.3, 80.0));
        j.extend(limb(pelvis + Vec2::new(-4.0, 0.0), -0.45 * s, -0.3, 80.0));
        j
    };
    // Back to front: the far limbs, the body and head, the near limbs; (bone, half-width).
    let drawn = [
        (11, 12.0),
        (12, 11.0),
        (13, 11.0),
        (5, 9.0),
        (6, 8.0),
        (7, 8.0),
        (0, 28.0),
        (1, 26.0),
        (8, 12.0),
        (9, 11.0),
        (10, 11.0),
        (2, 9.0),
        (3, 8.0),
        (4, 8.0),
    ];
    let frames = (0..n)
        .map(|t| {
            let j = joints(t);
            RgbaImage::from_fn(512, 512, |x, y| {
                let p = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
                let mut c = {
                    let v = ((x * 7 + y * 13) % 40) as u8;
                    [200 + v / 2, 210, 180 + v]
                };
                for &(b, r) in &drawn {
                    let [a, e] = bones[b];
                    if crate::geom::segment_distance_f32(p, j[a], j[e]) < r {
                        c = match b {
                            0 => [60, 90, 170],
                            1 => [230, 190, 160],
                            _ => [180, 60, 50],
                        };
                    }
                }
                Rgba([c[0], c[1], c[2], 255])
            })
        })
        .collect();
    let rects = joints(0)
        .iter()
        .map(|c| Rect::square(c.x, c.y, 15.0))
        .collect();
    (frames, Init { rects, bones })
}
