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
