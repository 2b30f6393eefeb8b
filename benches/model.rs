//! §3.1–3.2 template-model build time (issue target: ≤ 150 ms for a 1024² picture in wasm; this is
//! the native side of that measurement), and opening a 12-megapixel phone photo of a drawing on
//! paper, turned by its EXIF orientation (target: open → model ≤ 1 s natively). Run with
//! `cargo bench --bench model`.

use criterion::{criterion_group, criterion_main, BatchSize, BenchmarkId, Criterion};

#[path = "common/photo.rs"]
mod photo;
use photo::phone_photo;
use skelanim::doc::Document;
use skelanim::sample::character;
use skelanim::template::contour::silhouette;
use skelanim::template::mask::{decode_image, foreground};
use skelanim::template::mesh::triangulate;
use skelanim::template::skeleton::curve_skeleton;
use skelanim::{build_model, ModelParams};
use std::hint::black_box;

fn model_build(c: &mut Criterion) {
    let params = ModelParams::default();
    let mut group = c.benchmark_group("model_build");
    group.sample_size(20);
    for size in [512u32, 1024] {
        let img = character(size);
        group.bench_with_input(BenchmarkId::new("whole", size), &img, |b, img| {
            b.iter(|| build_model(black_box(img), &params))
        });
        let mask = foreground(&img, params.tolerance).map(|r| r.mask);
        let Ok(mask) = mask else { continue };
        let density = f64::from(params.density);
        group.bench_with_input(BenchmarkId::new("mask", size), &img, |b, img| {
            b.iter(|| foreground(black_box(img), params.tolerance))
        });
        group.bench_with_input(BenchmarkId::new("silhouette", size), &mask, |b, m| {
            b.iter(|| silhouette(black_box(m), density))
        });
        let loops = silhouette(&mask, density);
        group.bench_with_input(BenchmarkId::new("mesh", size), &loops, |b, l| {
            b.iter(|| triangulate(black_box(l), 0.5 * density * density))
        });
        group.bench_with_input(BenchmarkId::new("skeleton", size), &mask, |b, m| {
            b.iter(|| curve_skeleton(black_box(m)))
        });
    }
    group.finish();
}

fn open_photo(c: &mut Criterion) {
    let photo = phone_photo();
    // What is timed is the real thing: the photo stands upright and is read as ink on paper.
    let mut d = Document::sample(ModelParams::default()).expect("the sample builds");
    d.open(&photo).expect("the photo opens");
    assert_eq!(d.picture().dimensions(), (3000, 4000));
    assert_eq!(d.model().stats.mask_source, "paper");
    let mut group = c.benchmark_group("open_photo_12mp");
    group.sample_size(10);
    group.bench_function("decode", |b| b.iter(|| decode_image(black_box(&photo))));
    // A fresh document each time: every open is an undo step holding its picture.
    group.bench_function("open_to_model", |b| {
        b.iter_batched(
            || Document::sample(ModelParams::default()),
            |doc| doc.map(|mut d| d.open(black_box(&photo)).map(|()| d.model().stats.vertices)),
            BatchSize::PerIteration,
        )
    });
    group.finish();
}

criterion_group!(benches, model_build, open_photo);
criterion_main!(benches);
