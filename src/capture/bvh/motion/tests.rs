use super::*;
use crate::capture::bvh::parse;
use crate::capture::bvh::parts::End;
use crate::capture::bvh::synthetic::{take, Act, Convention};
use crate::capture::bvh::write::write;
use crate::capture::retarget::Follow;
use crate::rig::body::Exits;

fn read(c: Convention, act: Act, frames: usize, fps: f64, z_up: bool) -> Bvh {
    parse(&write(&take(c, act, frames, fps, z_up))).unwrap()
}

fn angle(frame: &[[f32; 2]], a: usize, b: usize) -> f64 {
    let v = DVec2::new(
        f64::from(frame[b][0] - frame[a][0]),
        f64::from(frame[b][1] - frame[a][1]),
    );
    v.to_angle().to_degrees()
}

#[test]
fn every_convention_gives_the_same_figure_by_name_and_by_shape() {
    for c in Convention::ALL {
        for z_up in [false, true] {
            let bvh = read(c, Act::Walk, 10, 30.0, z_up);
            let i = import(&bvh, "walk", &Choices::default(), 24).unwrap();
            let f = &i.figure;
            assert!(f.by_shape.is_empty(), "{c:?}: by shape {:?}", f.by_shape);
            let name = |e: End| bvh.joints[f.ends[&e]].name.clone();
            let base = |e: End| name(e).rsplit(':').next().unwrap().to_string();
            assert_eq!(base(End::LeftHand), "LeftHand", "{c:?}");
            assert_eq!(base(End::RightFoot), "RightFoot", "{c:?}");
            assert_eq!(base(End::Head), "Head", "{c:?}");
            let roles: Vec<Role> = f.roles.keys().copied().collect();
            assert_eq!(
                roles,
                vec![
                    Role::Head,
                    Role::Spine,
                    Role::ArmLeft,
                    Role::ArmRight,
                    Role::LegLeft,
                    Role::LegRight
                ],
                "{c:?}"
            );
            // The collar is inside the body; the limb starts at the shoulder. CMU's hip joint
            // sits on the hips and is left out, so every leg leaves the body at its thigh.
            let arm = &f.roles[&Role::ArmLeft];
            let shoulder = &bvh.joints[arm[f.exits[&Role::ArmLeft]]].name;
            assert!(
                shoulder.ends_with("LeftArm") || shoulder.ends_with("LeftUpArm"),
                "{c:?}: {shoulder}"
            );
            let leg = &f.roles[&Role::LegLeft];
            assert_eq!(leg.len(), 4, "{c:?}: {leg:?}");
            assert_eq!(f.exits[&Role::LegLeft], 1);

            // The same skeleton with every name taken away is read by its shape alike.
            let mut blank = bvh.clone();
            for (k, j) in blank.joints.iter_mut().enumerate() {
                j.name = format!("J{k}");
            }
            let b = import(&blank, "walk", &Choices::default(), 24).unwrap();
            assert_eq!(b.figure.roles, f.roles, "{c:?} z up {z_up}: by shape");
            assert_eq!(b.figure.exits, f.exits, "{c:?} z up {z_up}: by shape");
            assert_eq!(b.figure.by_shape.len(), 5);
        }
    }
}

#[test]
fn a_walk_is_seen_from_the_side_with_its_leg_swing_and_jacks_from_the_front() {
    for c in Convention::ALL {
        let walk = read(c, Act::Walk, 31, 30.0, c == Convention::Rokoko);
        let i = import(&walk, "walk", &Choices::default(), 30).unwrap();
        assert_eq!(i.view, View::Side, "{c:?}");
        let m = &i.motion;
        assert_eq!(m.frames.len(), 31);
        let leg = &m.parts.as_ref().unwrap().roles[&Role::LegLeft];
        let (hip, knee) = (leg[1], leg[2]);
        for (t, f) in m.frames.iter().enumerate() {
            // Facing right, y down: a thigh turned forward by θ points at 90° − θ.
            let theta = 25.0 * (std::f64::consts::TAU * t as f64 / 30.0).sin();
            let got = angle(&f.joints, hip, knee);
            assert!(
                (got - (90.0 - theta)).abs() < 0.01,
                "{c:?} frame {t}: {got}"
            );
        }
        let jacks = read(c, Act::Jacks, 31, 30.0, false);
        let j = import(&jacks, "jacks", &Choices::default(), 24).unwrap();
        assert_eq!(j.view, View::Front, "{c:?}");
        let arm = &j.motion.parts.as_ref().unwrap().roles[&Role::ArmLeft];
        let (shoulder, elbow) = (arm[arm.len() - 3], arm[arm.len() - 2]);
        // From the front the performer's left arm is on the viewer's right, hanging at first.
        let a0 = angle(&j.motion.frames[0].joints, shoulder, elbow);
        assert!((a0 - 80.0).abs() < 0.01, "{c:?}: {a0}");
        assert!(j.motion.frames[0].joints[elbow][0] > j.motion.frames[0].joints[arm[0]][0]);
    }
}

#[test]
fn a_take_is_resampled_trimmed_and_checked() {
    let bvh = read(Convention::Cmu, Act::Walk, 121, 120.0, false);
    let i = import(
        &bvh,
        "walk",
        &Choices {
            start: 0.25,
            end: Some(0.75),
            ..Choices::default()
        },
        24,
    )
    .unwrap();
    assert_eq!(i.motion.frames.len(), 13);
    assert!((i.seconds - 1.0).abs() < 1e-9);
    assert!((i.used.0 - 0.25).abs() < 1e-9 && (i.used.1 - 0.75).abs() < 1e-9);
    let bad = |o: Choices| import(&bvh, "walk", &o, 24).unwrap_err().to_string();
    assert!(import(&bvh, "walk", &Choices::default(), 0)
        .unwrap_err()
        .to_string()
        .contains("1 to 60"));
    assert!(bad(Choices {
        start: 0.9,
        end: Some(0.5),
        ..Choices::default()
    })
    .contains("before the end"));
    let mut mapping = Mapping::new();
    mapping.insert(End::Head, "Skull".into());
    assert!(bad(Choices {
        mapping,
        ..Choices::default()
    })
    .contains("no joint called \"Skull\""));
    // A skeleton of a spine alone has nothing to move a rig's limbs by.
    let spine = parse(
        "HIERARCHY\nROOT Hips\n{\nOFFSET 0 0 0\nCHANNELS 3 Xposition Yposition Zposition\n\
         JOINT Chest\n{\nOFFSET 0 10 0\nCHANNELS 3 Zrotation Xrotation Yrotation\nEnd Site\n{\nOFFSET 0 10 0\n}\n}\n}\n\
         MOTION\nFrames: 2\nFrame Time: 0.1\n0 0 0 0 0 0\n0 0 0 0 0 0\n",
    )
    .unwrap();
    let e = import(&spine, "spine", &Choices::default(), 24)
        .unwrap_err()
        .to_string();
    assert!(e.contains("no arm or leg"), "{e}");
}

#[test]
fn on_a_rig_the_standing_feet_stay_on_the_ground_and_do_not_slide() {
    let rig = crate::sample::rig(512).unwrap();
    let feet: Vec<usize> = [Role::LegLeft, Role::LegRight]
        .iter()
        .map(|r| *rig.roles()[r].last().unwrap())
        .collect();
    let ground = feet
        .iter()
        .map(|&f| rig.joints[f][1])
        .fold(f32::MIN, f32::max);
    for c in Convention::ALL {
        let bvh = read(c, Act::Walk, 61, 30.0, false);
        let i = import(
            &bvh,
            "walk",
            &Choices {
                travel: true,
                ..Choices::default()
            },
            30,
        )
        .unwrap();
        let standing = i.motion.ground.clone().unwrap().standing;
        let n = standing.iter().filter(|s| s[0] || s[1]).count();
        assert!(
            n > 30,
            "{c:?}: a walk stands on a foot most of the time ({n} of 61)"
        );
        let keys = i
            .motion
            .onto_any(&rig, &Exits::new(), Follow::Directions)
            .unwrap()
            .keys;
        assert_eq!(keys.keys.len(), 61);
        let mut travelled = 0.0f32;
        for t in 0..61 {
            for (s, &f) in feet.iter().enumerate() {
                if !standing[t][s] {
                    continue;
                }
                let p = keys.keys[t].joints[f];
                assert!(
                    p[1] <= ground + 0.5,
                    "{c:?} frame {t}: foot {s} at {}",
                    p[1]
                );
                if t > 0 && standing[t - 1][s] {
                    let q = keys.keys[t - 1].joints[f];
                    assert!((p[0] - q[0]).abs() < 0.5, "{c:?} frame {t}: foot {s} slid");
                }
            }
            travelled = keys.keys[t].joints[feet[0]][0] - keys.keys[0].joints[feet[0]][0];
        }
        // Two strides at 145 cm a second, the character's legs a fifth of its 512 px picture
        // long against the performer's 86 cm: it goes forward, to the right.
        assert!(travelled > 50.0, "{c:?}: travelled {travelled}");
    }
}

#[test]
fn ends_whose_chains_cannot_be_read_are_refused_not_a_panic() {
    // Found by the fuzzer: names give a hand and a foot, but neither hangs below the joints the
    // chains run from, so the figure has no chain at all.
    let text = include_str!("../../../../tests/fuzz-regressions/bvh-ends-without-chains.bvh");
    let bvh = parse(text).unwrap();
    let e = import(&bvh, "fuzz", &Choices::default(), 12)
        .unwrap_err()
        .to_string();
    assert!(e.contains("no arm or leg"), "{e}");
    // And a frame time of 4e130 s, whose frame count overflowed: refused as it is read.
    let text = include_str!("../../../../tests/fuzz-regressions/bvh-frame-time-huge.bvh");
    assert!(parse(text)
        .unwrap_err()
        .to_string()
        .contains("at most 10 s"));
}
