//! §3.3 / Table 1: Stage 1 per pose, Stage 2 precompute / one iteration / to convergence, beside
//! the same energy solved over the whole mesh (the paper's comparison with [13]) with the skeleton
//! pinned as its handles and with nothing held, on three kinds of character at several mesh sizes:
//! the chunky sample (assets/sample_rig.json and sample_pose.json), whose short, thick limbs put
//! much of it near a joint; a slender four-bone limb bent at its three joints; and issue 8's
//! held-out arm, two bones of 330 px, 44 px thick, the elbow bent 90° (the mesh
//! `scripts/arap-compare.py` gives libigl's ARAP). Run with `cargo bench --bench deform`.
//!
//! At about 5k vertices, Stage 2 to convergence over the joint areas against the whole mesh
//! pinned, side by side in one run (`-- --warm-up-time 1 --measurement-time 3
//! "converged/(arm/5514|slender/5739|sample/4666)"`, 2026-12-21, a machine about 2× slower than
//! the runs below): the sample 1.11 against 18.2 ms (16.4×), the arm 0.83 against 12.2 ms
//! (14.7×, 356 of 5514 vertices unknowns, 6 iterations each), the slender limb 1.54 against
//! 11.1 ms (7.2×).
//!
//! The four-bone limb is the hard case: three joints on 880 px of limb, one bent 120°, and a band
//! must reach about bend/2 half-widths into each bone for the turning start to be fold-free (see
//! `blend`), so 15.7% of the mesh is unknown. Earlier runs (`-- --warm-up-time 0.5
//! --measurement-time 1.5`): the sample 0.42 against 8.29 ms (19.8×), the slender limb 0.77
//! against 6.07 ms (7.9×). On the slender limb both take 7
//! iterations and one iteration costs less per unknown over the joint areas (0.13 against
//! 0.15 µs), so the ratio is about the share of unknowns (900 of 5739, against 5241): bands
//! narrower than the bend asks for cost more iterations than they save unknowns (728 unknowns, 9
//! iterations, no faster), and what speeds the iterations (over-relaxing the global step) speeds
//! the whole mesh more. Counted per joint area (209, 419 and 272 unknowns, 5, 5 and 7 iterations)
//! the joint areas do 5044 unknown-iterations against the whole mesh's 36 687 (7.3×); a band rule
//! a hair narrower (`BAND_PER_RADIAN` 0.59: the 120° joint at 1.25 half-widths, 351 unknowns)
//! takes 6 iterations there and does 5055. Under `perf` the two triangular solves are 39% of the
//! joint areas' time and 50% of the whole mesh's, so even if every other part of an iteration
//! took no time the ratio would reach only about 10× (7.8 × 0.50 / 0.39).
//!
//! The ratio compares time on one energy function, not one result: the whole mesh spreads a bend
//! along the whole limb and settles lower (2026-12-21: the four-bone limb 530 against the joint
//! areas' 883, the sample at 4.7k 220 against 391, the arm 165 against 284).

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
