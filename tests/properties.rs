//! Property tests over random rigs, poses and fine-tuning gestures on the sample character: the
//! deformer never panics, its output is always finite, and Stage 2 never ends worse than Stage 1
//! (fewer inverted triangles, or as many and no more energy).

use proptest::prelude::*;
use skelanim::deform::{DeformError, DeformParams, Deformer};
use skelanim::rig::{Edits, Pose, Rig, RigError, Tune};
use skelanim::sample::character;
use skelanim::{build_model, Model, ModelParams};
use std::sync::OnceLock;

fn model() -> &'static Model {
    static MODEL: OnceLock<Model> = OnceLock::new();
    MODEL.get_or_init(|| {
        build_model(
            &character(192),
            &ModelParams {
                density: 10.0,
                ..Default::default()
            },
        )
        .unwrap()
    })
}

/// A random tree: joint k+1 hangs off one of the joints before it.
fn rig_strategy() -> impl Strategy<Value = Rig> {
    (2usize..7).prop_flat_map(|n| {
        (
            prop::collection::vec((-40.0f32..232.0, -40.0f32..232.0), n),
            prop::collection::vec(any::<prop::sample::Index>(), n - 1),
        )
            .prop_map(|(joints, parents)| Rig {
                joints: joints.into_iter().map(|(x, y)| [x, y]).collect(),
                bones: parents
                    .iter()
                    .enumerate()
                    .map(|(k, p)| [p.index(k + 1), k + 1])
                    .collect(),
                roles: None,
            })
    })
}

/// Joint moves from gentle to wild: far away, onto another joint, or stretched 100×.
fn coordinate() -> impl Strategy<Value = f32> {
    prop_oneof![6 => -30.0f32..30.0, 1 => -5000.0f32..5000.0, 1 => Just(0.0)]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn random_rigs_and_poses_stay_finite_and_stage2_is_never_worse(
        rig in rig_strategy(),
        moves in prop::collection::vec((coordinate(), coordinate()), 7),
        collapse in any::<bool>(),
    ) {
        let m = model();
        // Invalid rigs (too-short bones) are refused with an error, which is fine; such a case
        // is rejected, not counted, so each of the cases checks a deformation.
        let Ok(d) = Deformer::new(m, &rig, DeformParams::default()) else {
            return Err(TestCaseError::reject("a refused rig"));
        };
        let mut joints: Vec<[f32; 2]> =
            rig.joints.iter().zip(&moves).map(|(j, (dx, dy))| [j[0] + dx, j[1] + dy]).collect();
        if collapse {
            // Put the first bone's second joint onto its first: a zero-length bone.
            let [a, b] = rig.bones[0];
            joints[b] = joints[a];
        }
        let out = match d.deform(&Pose::new(joints)) {
            // A joint flung further than two picture sides off the picture is refused (rejected,
            // not counted).
            Err(DeformError::Rig(RigError::OutsidePicture { .. })) => {
                return Err(TestCaseError::reject("a joint off the picture"))
            }
            r => r.unwrap(),
        };
        prop_assert!(out.stage1.iter().all(|p| p.is_finite()));
        prop_assert!(out.vertices().iter().all(|p| p.is_finite()));
        let s = &out.stage2;
        prop_assert!(s.energy.is_finite());
        // Never worse: fewer inverted triangles, or as many and no more energy.
        let (folds, folds1) = (d.inverted_triangles(out.vertices()), d.inverted_triangles(&out.stage1));
        prop_assert!(folds <= folds1);
        // Stage 2 counts its folds over the triangles it moved alone: no other can be folded.
        prop_assert_eq!(s.inverted, d.inverted_triangles(&s.positions));
        if folds == folds1 {
            prop_assert!(s.energy <= s.energy_stage1 * (1.0 + 1e-9) + 1e-9, "{} > {}", s.energy, s.energy_stage1);
        }
    }

    #[test]
    fn wrong_poses_are_errors_not_panics(n in 0usize..9, x in prop::num::f32::ANY) {
        let rig = Rig { joints: vec![[40.0, 40.0], [96.0, 100.0], [150.0, 150.0]], bones: vec![[0, 1], [1, 2]], roles: None,  };
        let d = Deformer::new(model(), &rig, DeformParams::default()).unwrap();
        let pose = Pose::new(vec![[x, 50.0]; n]);
        let r = d.deform(&pose);
        // The picture is 192 px; poses may reach two picture sides beyond it.
        if n != 3 || !x.is_finite() || !(-384.0..=576.0).contains(&x) {
            prop_assert!(r.is_err());
        } else {
            prop_assert!(r.unwrap().vertices().iter().all(|p| p.is_finite()));
        }
    }

    #[test]
    fn random_sketches_and_drags_stay_finite(
        curves in prop::collection::vec(
            prop::collection::vec((-300.0f32..500.0, -300.0f32..500.0), 2..12), 0..3),
        drags in prop::collection::vec(((-50.0f32..250.0, -50.0f32..250.0), (-1e4f32..1e4, -1e4f32..1e4)), 0..4),
        bend in -3.0f32..3.0,
    ) {
        let rig = Rig { joints: vec![[40.0, 40.0], [96.0, 100.0], [150.0, 150.0]], bones: vec![[0, 1], [1, 2]], roles: None,  };
        let d = Deformer::new(model(), &rig, DeformParams::default()).unwrap();
        let (c, s) = (bend.cos(), bend.sin());
        let (dx, dy) = (54.0, 50.0);
        let mut tune: Vec<Tune> = curves
            .into_iter()
            .map(|c| Tune::Curve(c.into_iter().map(|(x, y)| [x, y]).collect()))
            .collect();
        tune.extend(drags.into_iter().map(|(f, t)| Tune::Drag { from: [f.0, f.1], to: [t.0, t.1], radius: 0.0 }));
        let pose = Pose {
            joints: vec![[40.0, 40.0], [96.0, 100.0], [96.0 + dx * c - dy * s, 100.0 + dx * s + dy * c]],
            edits: Edits { depth: None, tune },
        };
        let out = d.deform(&pose).unwrap();
        prop_assert!(out.vertices().iter().all(|p| p.is_finite()));
        prop_assert_eq!(out.depth.len(), 2);
    }
}
