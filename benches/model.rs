//! §3.1–3.2 template-model build time (issue target: ≤ 150 ms for a 1024² picture in wasm; this is
//! the native side of that measurement). Run with `cargo bench --bench model`.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use skelanim::sample::character;
use skelanim::template::contour::silhouette;
use skelanim::template::mask::foreground;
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

criterion_group!(benches, model_build);
criterion_main!(benches);
