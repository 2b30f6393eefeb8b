//! Two-stage deformation on shapes made here: area under squash and stretch (Fig. 3), elbow bends
//! without inverted triangles, with less joint distortion than Stage 1 and close to the rest area
//! (§3.3), arms drawn against the body that rise without pulling it out of shape (§3.2),
//! in-betweens, fine tuning and overlaps (§3.4–3.5).

use glam::DVec2;
use image::{Rgba, RgbaImage};
use skelanim::deform::{DeformParams, Deformer};
use skelanim::rig::{Pose, Rig};
use skelanim::{build_model, Model, ModelParams};

fn model_of(w: u32, h: u32, inside: impl Fn(f32, f32) -> bool, density: f32) -> Model {
    let img = RgbaImage::from_fn(w, h, |x, y| {
        if inside(x as f32 + 0.5, y as f32 + 0.5) {
            Rgba([90, 40, 160, 255])
        } else {
            Rgba([255, 255, 255, 255])
        }
    });
    build_model(
        &img,
        &ModelParams {
            density,
            ..ModelParams::default()
        },
    )
    .unwrap()
}

/// A bottle: a wide body and a narrow neck, upright.
fn bottle() -> Model {
    model_of(
        200,
        400,
        |x, y| {
            let body = (x - 100.0).abs() < 60.0 && (150.0..380.0).contains(&y);
            let shoulder = ((x - 100.0).powi(2) + (y - 150.0).powi(2)).sqrt() < 60.0;
            let neck = (x - 100.0).abs() < 22.0 && (30.0..150.0).contains(&y);
            body || shoulder || neck
        },
        10.0,
    )
}

/// A straight arm, 56 px thick, lying along y = 100.
fn arm() -> (Model, Rig) {
    arm_of(28.0, 8.0)
}

/// A straight arm of half-width `half` lying along y = 100, meshed at `density`.
fn arm_of(half: f32, density: f32) -> (Model, Rig) {
    let m = model_of(
        480,
        200,
        |x, y| {
            let d = if x < 60.0 {
                ((x - 60.0).powi(2) + (y - 100.0).powi(2)).sqrt()
            } else if x > 420.0 {
                ((x - 420.0).powi(2) + (y - 100.0).powi(2)).sqrt()
            } else {
                (y - 100.0).abs()
            };
            d < half
        },
        density,
    );
    let rig = Rig {
        joints: vec![[60.0, 100.0], [240.0, 100.0], [420.0, 100.0]],
        bones: vec![[0, 1], [1, 2]],
        roles: None,
    };
    (m, rig)
}

fn bend(rig: &Rig, degrees: f64) -> Pose {
    let (c, tip) = (DVec2::new(240.0, 100.0), DVec2::new(420.0, 100.0));
    let a = degrees.to_radians();
    let d = tip - c;
    let r = DVec2::new(d.x * a.cos() - d.y * a.sin(), d.x * a.sin() + d.y * a.cos());
    let mut joints = rig.joints.clone();
    joints[2] = [(c.x + r.x) as f32, (c.y + r.y) as f32];
    Pose::new(joints)
}

#[test]
fn bottle_keeps_its_area_under_squash_and_stretch() {
    let m = bottle();
    // One bone from end to end, as in the paper's figure; and one that stops 60 px short of
    // the bottom and 50 px short of the top (issue 28: the caps past its ends lost 4.3% at 1.5×
    // and gained 13.6% at 0.6× when they scaled by the reciprocal all round).
    for (bottom, top) in [(381.0f32, 29.0f32), (320.0, 80.0)] {
        let rig = Rig {
            joints: vec![[100.0, bottom], [100.0, top]],
            bones: vec![[0, 1]],
            roles: None,
        };
        let d = Deformer::new(&m, &rig, DeformParams::default()).unwrap();
        let rest_area = d.area(d.rest());
        for s in [0.5, 0.6, 0.75, 1.25, 1.5, 2.0] {
            let tip = bottom - (bottom - top) * s;
            let pose = Pose::new(vec![[100.0, bottom], [100.0, tip]]);
            let out = d.deform(&pose).unwrap();
            let area = d.area(out.vertices());
            assert!(
                (area - rest_area).abs() / rest_area < 0.01,
                "bone {bottom}–{top}, stretch {s}: area {area} vs {rest_area}"
            );
            assert_eq!(d.inverted_triangles(out.vertices()), 0);
        }
    }
    let rig = Rig {
        joints: vec![[100.0, 381.0], [100.0, 29.0]],
        bones: vec![[0, 1]],
        roles: None,
    };
    let d = Deformer::new(&m, &rig, DeformParams::default()).unwrap();
    let rest_area = d.area(d.rest());
    // With area preservation off the bottle grows with its bone (the other half of Fig. 3).
    let grow = Deformer::new(
        &m,
        &rig,
        DeformParams {
            preserve_area: false,
            ..Default::default()
        },
    )
    .unwrap();
    let out = grow
        .deform(&Pose::new(vec![[100.0, 381.0], [100.0, -323.0]]))
        .unwrap();
    assert!(grow.area(out.vertices()) > 1.9 * rest_area);
}

#[test]
fn elbow_bends_leave_no_inverted_triangles_and_less_distortion() {
    // Thin, medium and thick arms at three mesh densities, bent both ways.
    for (half, density) in [(28.0, 8.0), (16.0, 5.0), (44.0, 6.0)] {
        let (m, rig) = arm_of(half, density);
        let d = Deformer::new(&m, &rig, DeformParams::default()).unwrap();
        assert!(d.joint_vertex_count() > 10);
        for degrees in [45.0, 90.0, -90.0, 120.0, -120.0, 135.0, -135.0] {
            let pose = bend(&rig, degrees);
            let out = d.deform(&pose).unwrap();
            let s2 = &out.stage2;
            let case = format!("half-width {half}, density {density}, {degrees}°");
            assert!(out.vertices().iter().all(|p| p.is_finite()), "{case}");
            assert_eq!(
                d.inverted_triangles(out.vertices()),
                0,
                "{case}: inverted after Stage 2 ({} in Stage 1)",
                d.inverted_triangles(&out.stage1)
            );
            assert!(
                s2.energy < s2.energy_stage1,
                "{case}: {} !< {}",
                s2.energy,
                s2.energy_stage1
            );
            assert!(s2.iterations >= 1, "{case}");
            // Stage 2 holds the enclosed area: the squeezed inside of the bend bulges out.
            let (area, rest) = (d.area(out.vertices()), d.area(d.rest()));
            assert!(
                (area - rest).abs() / rest < 0.01,
                "{case}: area {area} vs {rest}"
            );
        }
    }
}

#[test]
fn inbetweens_equal_the_keys_at_the_ends_and_move_between() {
    let (m, rig) = arm();
    let d = Deformer::new(&m, &rig, DeformParams::default()).unwrap();
    let (pa, pb) = (bend(&rig, 20.0), bend(&rig, 110.0));
    let solve = |p: &Pose| d.deform(p).unwrap().stage2.positions;
    let a = d.key_shape(&pa.joints, solve(&pa)).unwrap();
    let b = d.key_shape(&pb.joints, solve(&pb)).unwrap();
    let gap = |x: &[DVec2], y: &[DVec2]| {
        x.iter()
            .zip(y)
            .map(|(p, q)| p.distance(*q))
            .fold(0.0, f64::max)
    };
    // The formula itself, approached from inside the interval, lands on the keys.
    assert!(gap(&d.inbetween(&a, &b, 1e-9), &a.positions) < 1e-4);
    assert!(gap(&d.inbetween(&a, &b, 1.0 - 1e-9), &b.positions) < 1e-4);
    // Halfway, the arm is on average close to the arm solved at the 65° bend (the joint area
    // differs most: there the in-between blends displacements instead of solving).
    let mid = d.inbetween(&a, &b, 0.5);
    let halfway = solve(&bend(&rig, 65.0));
    let mean = mid
        .iter()
        .zip(&halfway)
        .map(|(p, q)| p.distance(*q))
        .sum::<f64>()
        / mid.len() as f64;
    assert!(mean < 3.0, "mean distance {mean}");
    assert!(mid.iter().all(|p| p.is_finite()));

    let keys = skelanim::rig::Keys {
        keys: vec![
            skelanim::rig::Key {
                frame: 0,
                joints: pa.joints.clone(),
                ..Default::default()
            },
            skelanim::rig::Key {
                frame: 6,
                joints: pb.joints.clone(),
                ..Default::default()
            },
        ],
    };
    let frames = d.animate(&keys, None).unwrap();
    assert_eq!(frames.len(), 7);
    assert!(gap(&frames[0].positions, &a.positions) < 1e-9);
    // The last key was warm-started from the first, so it may settle slightly differently
    // from a cold solve, but it is that pose.
    let cold = d.deform(&pb).unwrap().stage2.positions;
    let mean = frames[6]
        .positions
        .iter()
        .zip(&cold)
        .map(|(p, q)| p.distance(*q))
        .sum::<f64>()
        / cold.len() as f64;
    assert!(mean < 2.0, "mean distance {mean}");
    assert_eq!(d.inverted_triangles(&frames[6].positions), 0);
    assert_eq!(d.animate(&keys, Some(2)).unwrap().len(), 4);
}

#[test]
fn inbetweens_carry_fine_tuning_and_folded_limbs_overlap() {
    use skelanim::deform::depth;
    use skelanim::rig::{Edits, Key, Keys, Tune};
    let (m, rig) = arm();
    let d = Deformer::new(&m, &rig, DeformParams::default()).unwrap();
    // Both keys straight; the second drags the vertex nearest the wrist's tip 20 px to the right.
    let tip = DVec2::new(448.0, 100.0);
    let v = (0..d.rest().len())
        .min_by(|&a, &b| {
            d.rest()[a]
                .distance(tip)
                .total_cmp(&d.rest()[b].distance(tip))
        })
        .unwrap();
    let at = d.rest()[v];
    let keys = Keys {
        keys: vec![
            Key {
                frame: 0,
                joints: rig.joints.clone(),
                ..Default::default()
            },
            Key {
                frame: 4,
                joints: rig.joints.clone(),
                edits: Edits {
                    depth: Some(vec![5.0, 2.0]),
                    tune: vec![Tune::Drag {
                        from: [at.x as f32, at.y as f32],
                        to: [at.x as f32 + 20.0, at.y as f32],
                        radius: 0.0,
                    }],
                },
                ..Default::default()
            },
        ],
    };
    let frames = d.animate(&keys, None).unwrap();
    assert_eq!(frames.len(), 5);
    for (k, f) in frames.iter().enumerate() {
        let moved = f.positions[v] - at;
        assert!(
            (moved.x - 5.0 * k as f64).abs() < 1e-6 && moved.y.abs() < 1e-6,
            "frame {k}: {moved:?}"
        );
    }
    assert_eq!(frames[0].depth, depth::automatic(&rig));
    assert_eq!(frames[4].depth, vec![5.0, 2.0]);

    // Straight, nothing overlaps; folded almost flat, the forearm lies over the upper arm.
    let region = &d.decomposition().region;
    let straight = d.deform(&Pose::new(rig.joints.clone())).unwrap();
    assert!(depth::overlaps(straight.vertices(), d.triangles(), region).is_empty());
    let folded = d.deform(&bend(&rig, 170.0)).unwrap();
    let o = depth::overlaps(folded.vertices(), d.triangles(), region);
    assert!(
        o.iter().any(|(pair, n)| *pair == (0, 1) && *n > 10),
        "{o:?}"
    );
}

#[test]
fn the_sample_bends_at_elbows_and_knees_without_inverted_triangles() {
    use skelanim::sample::{character, rig};
    let m = build_model(
        &character(512),
        &ModelParams {
            density: 10.0,
            ..ModelParams::default()
        },
    )
    .unwrap();
    let r = rig(512).unwrap();
    let d = Deformer::new(&m, &r, DeformParams::default()).unwrap();
    // A fixed stream of poses: each forearm and shin turned up to 135° either way about its
    // elbow or knee and stretched 0.8–1.2×.
    let mut seed = 7u64;
    let mut random = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let limbs = [4usize, 7, 10, 13];
    let at = |j: usize| DVec2::new(f64::from(r.joints[j][0]), f64::from(r.joints[j][1]));
    for case in 0..60 {
        let mut joints = r.joints.clone();
        for &b in &limbs {
            let [elbow, hand] = r.bones[b];
            let turn = (random() * 2.0 - 1.0) * 135f64.to_radians();
            let stretch = 0.8 + 0.4 * random();
            let p = at(elbow) + DVec2::from_angle(turn).rotate(at(hand) - at(elbow)) * stretch;
            joints[hand] = [p.x as f32, p.y as f32];
        }
        let out = d.deform(&Pose::new(joints)).unwrap();
        assert_eq!(
            d.inverted_triangles(out.vertices()),
            0,
            "pose {case}: Stage 1 had {}",
            d.inverted_triangles(&out.stage1)
        );
        assert!(out.stage2.energy < out.stage2.energy_stage1, "pose {case}");
    }
}

/// The sample at the default density with its rig, deformed with the default joint areas and
/// with the paper's own (joint triangles only).
fn sample_two_ways() -> (Model, Rig, Deformer, Deformer) {
    use skelanim::sample::{character, rig};
    let m = build_model(&character(512), &ModelParams::default()).unwrap();
    let r = rig(512).unwrap();
    let bands = Deformer::new(&m, &r, DeformParams::default()).unwrap();
    let paper = Deformer::new(
        &m,
        &r,
        DeformParams {
            joint_area: 0.0,
            ..DeformParams::default()
        },
    )
    .unwrap();
    (m, r, bands, paper)
}

#[test]
fn the_papers_own_joint_area_is_selectable_and_smaller_than_the_bands() {
    use skelanim::sample::pose;
    let (m, _, bands, paper) = sample_two_ways();
    // Joint triangles only: fewer unknowns than the bands, but some, and not the whole mesh.
    assert!(paper.unknown_count() > 0);
    assert!(paper.unknown_count() < bands.unknown_count());
    assert!(
        paper.unknown_count() < m.vertices.len() / 2,
        "{}",
        paper.unknown_count()
    );
    // The paper's "joint vertices" leave the silhouette out.
    assert!(paper.joint_vertex_count() < paper.unknown_count());
    let out = paper.deform(&pose(512).unwrap()).unwrap();
    assert!(out.vertices().iter().all(|p| p.is_finite()));
}

#[test]
fn absurd_deformation_settings_are_refused() {
    let (m, r) = arm();
    for p in [
        DeformParams {
            w_laplacian: -1.0,
            ..DeformParams::default()
        },
        DeformParams {
            w_edge: f64::NAN,
            ..DeformParams::default()
        },
        DeformParams {
            w_laplacian: 0.0,
            w_edge: 0.0,
            ..DeformParams::default()
        },
        DeformParams {
            joint_area: -0.5,
            ..DeformParams::default()
        },
        DeformParams {
            joint_area: 1e9,
            ..DeformParams::default()
        },
        DeformParams {
            joint_area: f64::NAN,
            ..DeformParams::default()
        },
    ] {
        assert!(Deformer::new(&m, &r, p).is_err(), "{p:?}");
    }
    // A bone under a pixel long.
    let short = Rig {
        joints: vec![[100.0, 100.0], [100.6, 100.0]],
        bones: vec![[0, 1]],
        roles: None,
    };
    assert!(Deformer::new(&m, &short, DeformParams::default()).is_err());
}

#[test]
fn joint_areas_grow_only_where_joints_bend() {
    use skelanim::sample::pose;
    let (m, r, d, paper) = sample_two_ways();
    let solve = |p: &Pose| {
        let frames = d.pose_frames(p).unwrap();
        let s1 = d.stage1(&frames);
        let out = d.stage2(&frames, &s1, None);
        assert_eq!(d.inverted_triangles(&out.positions), 0);
        out.unknowns
    };
    // At rest no joint bends: only the paper's joint triangles are solved.
    let rest = solve(&Pose::new(r.joints.clone()));
    assert_eq!(rest, paper.unknown_count());
    // The sample pose bends both elbows: bands there, still a small share of the mesh (about a
    // quarter, most of it the joint triangles of the wide torso).
    let posed = solve(&pose(512).unwrap());
    assert!(posed > rest, "{posed} vs {rest}");
    assert!(
        (posed as f64) < 0.3 * m.vertices.len() as f64,
        "{posed} of {}",
        m.vertices.len()
    );
    assert!(posed < d.unknown_count());
}

#[test]
fn a_straight_joint_stays_put_while_another_bends() {
    // The slender limb bent 90° at its first joint only: the other two joints' areas are
    // solved too (their joint triangles), but each joint area holds its own area, so the bend's
    // squeeze is not made up by bulging the straight joints.
    let (img, rig, _) = skelanim::sample::slender(1.0);
    let m = build_model(
        &img,
        &ModelParams {
            density: 8.0,
            ..ModelParams::default()
        },
    )
    .unwrap();
    let d = Deformer::new(&m, &rig, DeformParams::default()).unwrap();
    let mut joints = rig.joints.clone();
    let elbow = DVec2::new(f64::from(joints[1][0]), f64::from(joints[1][1]));
    for j in joints.iter_mut().skip(2) {
        // Turn everything past joint 1 by 90° about it.
        let p = DVec2::new(f64::from(j[0]), f64::from(j[1])) - elbow;
        let q = elbow + p.perp();
        *j = [q.x as f32, q.y as f32];
    }
    let frames = d.pose_frames(&Pose::new(joints)).unwrap();
    let s1 = d.stage1(&frames);
    let out = d.stage2(&frames, &s1, None);
    assert_eq!(d.inverted_triangles(&out.positions), 0);
    let moved = |j: usize| {
        let c = frames[j - 1].origin + frames[j - 1].dir * frames[j - 1].length;
        out.positions
            .iter()
            .zip(&s1)
            .filter(|(_, s)| s.distance(c) < 40.0)
            .map(|(p, s)| p.distance(*s))
            .fold(0.0, f64::max)
    };
    assert!(moved(1) > 1.0, "the bent joint moved {}", moved(1));
    for j in [2, 3] {
        assert!(moved(j) < 0.01, "straight joint {j} moved {} px", moved(j));
    }
}

/// A figure drawn in one colour with its arms hanging from its shoulders against its body (each
/// arm's root overlapping the torso's side, the arm leaving it lower down), a neck and a head,
/// rigged neck-first with a clavicle to each shoulder.
fn arms_against_the_body() -> (Model, Rig) {
    let limb = |x: f32, y: f32, a: (f32, f32), b: (f32, f32)| {
        let (v, p) = ((b.0 - a.0, b.1 - a.1), (x - a.0, y - a.1));
        let u = ((p.0 * v.0 + p.1 * v.1) / (v.0 * v.0 + v.1 * v.1)).clamp(0.0, 1.0);
        (p.0 - u * v.0).hypot(p.1 - u * v.1) < 15.0
    };
    let m = model_of(
        600,
        330,
        |x, y| {
            let torso = (300.0..400.0).contains(&x) && (100.0..300.0).contains(&y);
            let neck = (340.0..360.0).contains(&x) && (70.0..101.0).contains(&y);
            let head = ((x - 350.0).powi(2) + (y - 40.0).powi(2)).sqrt() < 32.0;
            let arms = limb(x, y, (300.0, 118.0), (262.0, 285.0))
                || limb(x, y, (400.0, 118.0), (438.0, 285.0));
            torso || neck || head || arms
        },
        8.0,
    );
    let rig = Rig {
        joints: vec![
            [350.0, 12.0],
            [350.0, 90.0],
            [350.0, 290.0],
            [300.0, 118.0],
            [262.0, 285.0],
            [400.0, 118.0],
            [438.0, 285.0],
        ],
        bones: vec![[1, 0], [1, 2], [1, 3], [3, 4], [1, 5], [5, 6]],
        roles: None,
    };
    (m, rig)
}

#[test]
fn arms_drawn_against_the_body_rise_without_pulling_the_torso_out_of_shape() {
    let (m, rig) = arms_against_the_body();
    let d = Deformer::new(&m, &rig, DeformParams::default()).unwrap();
    // Both arms raised to the horizontal about their shoulders.
    let mut joints = rig.joints.clone();
    joints[4] = [129.0, 118.0];
    joints[6] = [571.0, 118.0];
    let frames = d.pose_frames(&Pose::new(joints)).unwrap();
    let stage1 = d.stage1(&frames);
    let r = d.stage2(&frames, &stage1, None);
    assert_eq!(d.inverted_triangles(&r.positions), 0);
    // Stage 1 leaves the torso below the shoulders where it was (the triangles between the arms'
    // inner sides and the torso stretch); Stage 2 bends the shoulders and leaves the torso's
    // sides there instead of pulling them out towards the arms (by 29 px when it held the
    // stretched edges to length; 4 px now).
    let moved = d
        .rest()
        .iter()
        .zip(stage1.iter().zip(&r.positions))
        .filter(|(p, _)| (300.0..400.0).contains(&p.x) && (160.0..300.0).contains(&p.y))
        .map(|(_, (a, b))| a.distance(*b))
        .fold(0.0, f64::max);
    assert!(moved < 8.0, "the torso's side moved {moved:.1} px");
}
