//! §3.3 / Table 1: Stage 1 per pose, Stage 2 precompute / one iteration / to convergence, on the
//! sample character rigged with assets/sample_rig.json at several mesh sizes, beside the
//! same energy solved over the whole mesh (the paper's comparison with [13]).
//! Run with `cargo bench --bench deform`.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use skelanim::deform::{DeformParams, Deformer};
use skelanim::template::sample::{character, pose, rig};
use skelanim::{build_model, ModelParams};
use std::hint::black_box;

fn deform(c: &mut Criterion) {
    let mut group = c.benchmark_group("deform");
    group.sample_size(10);
    // (picture side, density): about the paper's flower, then ~1k, ~5k and ~20k vertices.
    for (size, density) in [(256u32, 12.0f32), (512, 11.0), (512, 4.6), (1024, 4.6)] {
        let params = ModelParams {
            density,
            ..Default::default()
        };
        let (Ok(model), Ok(rig), Ok(pose)) = (
            build_model(&character(size), &params),
            rig(size),
            pose(size),
        ) else {
            continue;
        };
        let label = format!("{}v", model.vertices.len());
        // One bare local–global iteration: no fold relaxation rounds.
        let one = DeformParams {
            max_iterations: 1,
            untangle: false,
            ..Default::default()
        };
        for (name, whole) in [("joint", false), ("whole_mesh", true)] {
            let make = |p: DeformParams| {
                if whole {
                    Deformer::whole_mesh(&model, &rig, p)
                } else {
                    Deformer::new(&model, &rig, p)
                }
            };
            let (Ok(d), Ok(d1)) = (make(DeformParams::default()), make(one)) else {
                continue;
            };
            let Ok(frames) = d.pose_frames(&pose) else {
                continue;
            };
            let stage1 = d.stage1(&frames);
            let r = d.stage2(&frames, &stage1, None);
            eprintln!(
                "{name} {label}: {} unknowns, {} boundary vertices, {} iterations, {} inverted (Stage 1: {})",
                d.joint_vertex_count(),
                model.stats.boundary_vertices,
                r.iterations,
                d.inverted_triangles(&r.positions),
                d.inverted_triangles(&stage1)
            );
            group.bench_function(
                BenchmarkId::new(format!("{name}/precompute"), &label),
                |b| b.iter(|| make(DeformParams::default()).map(|d| d.joint_vertex_count())),
            );
            group.bench_function(BenchmarkId::new(format!("{name}/iteration"), &label), |b| {
                b.iter(|| d1.stage2(black_box(&frames), &stage1, None))
            });
            group.bench_function(BenchmarkId::new(format!("{name}/converged"), &label), |b| {
                b.iter(|| d.stage2(black_box(&frames), &stage1, None))
            });
            if !whole {
                group.bench_function(BenchmarkId::new("stage1", &label), |b| {
                    b.iter(|| d.stage1(black_box(&frames)))
                });
            }
        }
    }
    group.finish();
}

criterion_group!(benches, deform);
criterion_main!(benches);
