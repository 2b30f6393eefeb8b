//! §4.1 Tracking speed: 10 joints, 15×15 templates, r = 16, over 30 frames of 320×240, in both
//! modes. Run with `cargo bench --bench track`; frames a second = 30 / the time shown.

use criterion::{criterion_group, criterion_main, Criterion};
use skelanim::capture::tracker::{track, Mode, TrackParams};
use std::hint::black_box;

fn tracking(c: &mut Criterion) {
    let (frames, init) = skelanim::capture::synthetic::ten_joints(30);
    let mut group = c.benchmark_group("track");
    group.sample_size(10);
    for (name, mode) in [("paper", Mode::Paper), ("robust", Mode::Robust)] {
        group.bench_function(format!("{name}/10 joints/30 frames"), |b| {
            b.iter(|| {
                track(
                    black_box(&frames),
                    &init,
                    TrackParams {
                        radius: 16,
                        mode,
                        ..TrackParams::default()
                    },
                )
            })
        });
    }
    let (frames, init) = skelanim::capture::synthetic::walking_figure(30);
    group.bench_function("figure/15 joints at 512 px/30 frames", |b| {
        b.iter(|| {
            track(
                black_box(&frames),
                &init,
                TrackParams {
                    mode: Mode::Figure,
                    ..TrackParams::default()
                },
            )
        })
    });
    group.finish();
}

criterion_group!(benches, tracking);
criterion_main!(benches);
