//! §4.2 Reading a long motion-capture take: a 10,000-frame BVH at 120 fps (the CMU library's
//! long takes) of a CMU-built skeleton, parsed, posed and seen flat at 24 fps, and its first
//! 30 s put on the sample character's rig. Issue 32's targets are 200 ms in wasm for the first
//! two and 1 s for the third; this is the native figure (the wasm one is in BENCHMARKS).

use criterion::{criterion_group, criterion_main, Criterion};
use skelanim::capture::bvh::motion::import;
use skelanim::capture::bvh::synthetic::{take, Act, Convention};
use skelanim::capture::bvh::view::{flatten, View};
use skelanim::capture::bvh::write::write;
use skelanim::capture::bvh::{parse, Choices};
use skelanim::capture::retarget::Follow;
use skelanim::rig::body::Exits;

fn bench(c: &mut Criterion) {
    let text = write(&take(Convention::Cmu, Act::Walk, 10_000, 120.0, false));
    let mut g = c.benchmark_group("bvh");
    g.sample_size(10);
    g.bench_function("parse 10,000 frames", |b| b.iter(|| parse(&text)));
    let bvh = parse(&text).expect("the written take reads back");
    g.bench_function("pose and flatten 10,000 frames", |b| {
        b.iter(|| flatten(&bvh, View::Auto))
    });
    g.bench_function("import 10,000 frames at 24 fps", |b| {
        b.iter(|| import(&bvh, "take", &Choices::default(), 24))
    });
    let rig = skelanim::sample::rig(512).expect("the sample rig reads");
    let thirty = Choices {
        end: Some(30.0),
        ..Choices::default()
    };
    g.bench_function("30 s onto the sample's rig", |b| {
        b.iter(|| {
            import(&bvh, "take", &thirty, 24)
                .and_then(|m| {
                    m.motion
                        .onto_any(&rig, &Exits::new(), Follow::Turns)
                        .map_err(|e| skelanim::capture::bvh::BvhError::Motion(e.to_string()))
                })
                .map(|r| r.keys.keys.len())
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
