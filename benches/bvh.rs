//! §4.2 Reading a long motion-capture take: a 10,000-frame BVH of a 31-joint skeleton (the CMU
//! library's hierarchy size, 96 channels a frame), parsed, posed and seen flat. Issue 32's target
//! is 200 ms in wasm for the whole; this is the native figure (the wasm one is in BENCHMARKS).

use criterion::{criterion_group, criterion_main, Criterion};
use glam::DVec3;
use skelanim::capture::bvh::view::{flatten, View};
use skelanim::capture::bvh::write::write;
use skelanim::capture::bvh::{parse, Bvh, Channel, Joint};

/// A skeleton of 31 joints (a spine of 6, two arms and two legs of 6, a head of 1) and `frames`
/// frames of smooth turns.
fn take(frames: usize) -> Bvh {
    let mut joints = Vec::new();
    let mut first = 0;
    let mut add = |name: String, parent: Option<usize>, offset: DVec3, root: bool| {
        let channels = if root {
            vec![
                Channel::Xposition,
                Channel::Yposition,
                Channel::Zposition,
                Channel::Zrotation,
                Channel::Yrotation,
                Channel::Xrotation,
            ]
        } else {
            vec![Channel::Zrotation, Channel::Yrotation, Channel::Xrotation]
        };
        let j = Joint {
            name,
            parent,
            offset,
            first,
            channels,
            end_site: false,
        };
        first += j.channels.len();
        joints.push(j);
        joints.len() - 1
    };
    let root = add("Hips".into(), None, DVec3::ZERO, true);
    let mut spine = root;
    for k in 0..5 {
        spine = add(
            format!("Spine{k}"),
            Some(spine),
            DVec3::new(0.0, 6.0, 0.0),
            false,
        );
    }
    add("Head".into(), Some(spine), DVec3::new(0.0, 8.0, 0.0), false);
    for (side, x) in [("Left", 1.0), ("Right", -1.0)] {
        let mut arm = spine;
        let mut leg = root;
        for k in 0..6 {
            arm = add(
                format!("{side}Arm{k}"),
                Some(arm),
                DVec3::new(4.0 * x, -1.0, 0.0),
                false,
            );
            leg = add(
                format!("{side}Leg{k}"),
                Some(leg),
                DVec3::new(x, -7.0, 0.0),
                false,
            );
        }
    }
    let channels = first;
    let rows = (0..frames)
        .map(|f| {
            (0..channels)
                .map(|c| 30.0 * ((f as f64) * 0.05 + c as f64).sin())
                .collect()
        })
        .collect();
    Bvh {
        joints,
        frame_time: 1.0 / 120.0,
        frames: rows,
    }
}

fn bench(c: &mut Criterion) {
    let text = write(&take(10_000));
    let mut g = c.benchmark_group("bvh");
    g.sample_size(10);
    g.bench_function("parse 10,000 frames", |b| b.iter(|| parse(&text)));
    let bvh = parse(&text).expect("the written take reads back");
    g.bench_function("pose and flatten 10,000 frames", |b| {
        b.iter(|| flatten(&bvh, View::Auto))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
