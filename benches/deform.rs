//! §3.3 / Table 1: Stage 1 per pose, Stage 2 precompute / one iteration / to convergence, beside
//! the same energy solved over the whole mesh (the paper's comparison with [13]) with the skeleton
//! pinned as its handles and with nothing held, on three kinds of character at several mesh sizes:
//! the chunky sample (assets/sample_rig.json and sample_pose.json), whose short, thick limbs put
//! much of it near a joint; a slender four-bone limb bent at its three joints; and issue 8's
//! held-out arm, two bones of 330 px, 44 px thick, the elbow bent 90° (the mesh
//! `scripts/arap-compare.py` gives libigl's ARAP). Run with `cargo bench --bench deform`.
//!
//! The joint areas are compared with the whole mesh (pinned at the skeleton, and free) on the
//! same energy because that is the paper's claim against [13]; the four-bone limb is the hard
//! case, its bands reaching about bend/2 half-widths into each bone (see `blend`). The measured
//! ratios and what they come from are in BENCHMARKS.md ("Stage 2 against the whole mesh").

use criterion::{criterion_group, criterion_main, BenchmarkGroup, BenchmarkId, Criterion};
use skelanim::deform::{DeformParams, Deformer};
use skelanim::rig::{Pose, Rig};
use skelanim::sample::{arm, character, pose, rig, slender};
use skelanim::{build_model, Model, ModelParams};
use std::hint::black_box;

type Group<'a> = BenchmarkGroup<'a, criterion::measurement::WallTime>;

fn bench_one(group: &mut Group, kind: &str, model: &Model, rig: &Rig, pose: &Pose) {
    let label = format!("{kind}/{}v", model.vertices.len());
    // One bare local–global iteration: no fold relaxation rounds.
    let one = DeformParams {
        max_iterations: 1,
        untangle: false,
        ..Default::default()
    };
    // The joint areas; the whole mesh with the skeleton as handles (as [13] and ARAP are driven);
    // the whole mesh with nothing held.
    for name in ["joint", "whole_mesh", "whole_mesh_free"] {
        let whole = name != "joint";
        let make = |p: DeformParams| match name {
            "whole_mesh" => Deformer::whole_mesh(model, rig, p),
            "whole_mesh_free" => Deformer::whole_mesh_free(model, rig, p),
            _ => Deformer::new(model, rig, p),
        };
        let (Ok(d), Ok(d1)) = (make(DeformParams::default()), make(one)) else {
            continue;
        };
        let Ok(frames) = d.pose_frames(pose) else {
            continue;
        };
        let stage1 = d.stage1(&frames);
        // Solve once so the timed solves below reuse the pose's factorisation.
        let _ = d1.stage2(&frames, &stage1, None);
        let r = d.stage2(&frames, &stage1, None);
        eprintln!(
            "{name} {label}: {} unknowns ({:.1}% of the mesh; {} off the silhouette), {} boundary vertices, {} iterations, {} inverted (Stage 1: {})",
            r.unknowns,
            100.0 * r.unknowns as f64 / model.vertices.len() as f64,
            r.joint_vertices,
            model.stats.boundary_vertices,
            r.iterations,
            d.inverted_triangles(&r.positions),
            d.inverted_triangles(&stage1)
        );
        // Decomposition, needles and the factorised system for this pose's joint areas.
        group.bench_function(
            BenchmarkId::new(format!("{name}/precompute"), &label),
            |b| {
                b.iter(|| make(DeformParams::default()).and_then(|d| d.prepare(black_box(&frames))))
            },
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
            // While dragging: the pose one step on from a solved one (95% of the way from rest),
            // warm-started from that solution.
            let before = rig.interpolate(&rig.joints, &pose.joints, 0.95);
            if let Ok(prev) = d.pose_frames(&Pose::new(before)) {
                let solved = d.stage2(&prev, &d.stage1(&prev), None).positions;
                let warm = d.carried(&prev, &solved, &frames);
                group.bench_function(BenchmarkId::new("joint/warm", &label), |b| {
                    b.iter(|| d.stage2(black_box(&frames), &stage1, Some(&warm)))
                });
            }
        }
    }
}

fn deform(c: &mut Criterion) {
    let mut group = c.benchmark_group("deform");
    group.sample_size(10);
    // (picture side, density): about the paper's flower, then ~1k, ~5k and ~20k vertices.
    for (size, density) in [(256u32, 12.0f32), (512, 11.0), (512, 4.6), (1024, 4.6)] {
        let params = ModelParams {
            density,
            ..Default::default()
        };
        if let (Ok(model), Ok(rig), Ok(pose)) = (
            build_model(&character(size), &params),
            rig(size),
            pose(size),
        ) {
            bench_one(&mut group, "sample", &model, &rig, &pose);
        }
    }
    // The limbs, as (scale, density) giving ~1k, ~5k and ~20k vertices; the arm is issue 8's
    // held-out one bent 90°, meshed as `scripts/arap-compare.py` meshes it.
    type Limb = fn(f32) -> (image::RgbaImage, Rig, Pose);
    type Sizes = [(f32, f32); 3];
    let limbs: [(&str, Limb, Sizes); 2] = [
        ("slender", slender, [(1.0, 8.0), (1.0, 3.4), (2.0, 3.4)]),
        ("arm", arm, [(1.0, 6.5), (1.0, 3.0), (2.0, 3.0)]),
    ];
    for (kind, limb, sizes) in limbs {
        for (scale, density) in sizes {
            let (img, rig, pose) = limb(scale);
            let params = ModelParams {
                density,
                ..Default::default()
            };
            if let Ok(model) = build_model(&img, &params) {
                bench_one(&mut group, kind, &model, &rig, &pose);
            }
        }
    }
    group.finish();
}

criterion_group!(benches, deform);
criterion_main!(benches);
