//! §4.1 Tracking speed: 10 joints, 15×15 templates, r = 16, over 30 frames of 320×240, in both
//! modes. Run with `cargo bench --bench track`; frames a second = 30 / the time shown.

use criterion::{criterion_group, criterion_main, Criterion};
use glam::Vec2;
use image::{Rgba, RgbaImage};
use skelanim::capture::tracker::{track, Mode, TrackParams};
use skelanim::capture::{Init, Rect};
use std::hint::black_box;

/// Ten coloured discs circling their own centres on a textured background.
fn sequence() -> (Vec<RgbaImage>, Init) {
    let centre = |j: usize, t: usize| {
        let base = Vec2::new(40.0 + 28.0 * j as f32, 80.0 + 40.0 * (j % 3) as f32);
        base + Vec2::from_angle(t as f32 * 0.15 + j as f32) * 10.0
    };
    let frames = (0..30)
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
            Rect {
                x: c.x.round(),
                y: c.y.round(),
                w: 15.0,
                h: 15.0,
            }
        })
        .collect();
    let bones = (1..10).map(|j| [j - 1, j]).collect();
    (frames, Init { rects, bones })
}

fn tracking(c: &mut Criterion) {
    let (frames, init) = sequence();
    let mut group = c.benchmark_group("track");
    group.sample_size(10);
    for (name, mode) in [("paper", Mode::Paper), ("robust", Mode::Robust)] {
        group.bench_function(format!("{name}/10 joints/30 frames"), |b| {
            b.iter(|| track(black_box(&frames), &init, TrackParams { radius: 16, mode }))
        });
    }
    group.finish();
}

criterion_group!(benches, tracking);
criterion_main!(benches);
