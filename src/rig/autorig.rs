//! §3.2 "Some end points of the curve skeleton branches can be used as skeletal joints directly":
//! a rig built in one click from the curve skeleton. Its endpoints and branch points become
//! joints, its polylines bones, and a polyline that bends (a knee, an elbow, a tail's curl) or runs
//! long is split where it bends most, or evenly, so every limb can turn in the middle. Inner
//! joints that fall within the body's half-width of each other (two branch points where one
//! limb meets a wide body) are one joint, so no bone lies wholly inside a junction.

use super::body::Outline;
use super::Rig;
use glam::DVec2;

use crate::template::skeleton::CurveSkeleton;
use crate::template::Model;

/// A polyline bends at a point further than this share of its chord from the chord…
const BEND_SHARE: f64 = 0.12;
/// …and at least this many pixels (so pixel noise is no bend).
const BEND_MIN_PX: f64 = 3.0;
/// No bone longer than this share of the skeleton's extent (the larger side of its box).
const LONG_SHARE: f64 = 0.3;
/// Joints closer than this many pixels are one joint.
const MERGE_PX: f64 = 1.5;

/// Builds a rig from the model's curve skeleton, with inner joints closer together than the
/// body's half-width at them merged; `None` if it has no polyline long enough for a bone.
pub fn auto_rig_of(model: &Model) -> Option<Rig> {
    let rig = auto_rig(&model.skeleton)?;
    let outline = Outline::of(model);
    Some(merge_close(rig, |p| outline.half_width(p)))
}

/// Merges, shortest first, every bone whose two ends are inner joints (not tips) lying within
/// `half_width` of each other: the joint with more bones stays where it is (both bones' count
/// alike: the middle). Tips are never merged, so no limb is lost.
fn merge_close(mut rig: Rig, half_width: impl Fn(DVec2) -> f64) -> Rig {
    loop {
        let n = rig.joints.len();
        let mut degree = vec![0usize; n];
        for &[a, b] in &rig.bones {
            degree[a] += 1;
            degree[b] += 1;
        }
        let mut joints: Vec<DVec2> = rig
            .joints
            .iter()
            .map(|p| DVec2::new(f64::from(p[0]), f64::from(p[1])))
            .collect();
        let close = rig
            .bones
            .iter()
            .filter(|&&[a, b]| degree[a] >= 2 && degree[b] >= 2)
            .map(|&[a, b]| (a, b, joints[a].distance(joints[b])))
            .filter(|&(a, b, d)| d < half_width(joints[a]).min(half_width(joints[b])))
            .min_by(|x, y| x.2.total_cmp(&y.2));
        let Some((a, b, _)) = close else {
            return rig;
        };
        let (keep, gone) = if degree[b] > degree[a] {
            (b, a)
        } else {
            (a, b)
        };
        if degree[a] == degree[b] {
            joints[keep] = (joints[a] + joints[b]) * 0.5;
        }
        let bones: Vec<[usize; 2]> = rig
            .bones
            .iter()
            .map(|&[x, y]| {
                [
                    if x == gone { keep } else { x },
                    if y == gone { keep } else { y },
                ]
            })
            .filter(|&[x, y]| x != y)
            .collect();
        rig = reorder(&joints, &bones);
    }
}

/// Builds a rig from the curve skeleton, or `None` if it has no polyline long enough for a bone.
/// The joint with the most bones nearest the middle comes first, so a drag of it moves the whole
/// figure and every other joint hangs from it.
pub fn auto_rig(skeleton: &CurveSkeleton) -> Option<Rig> {
    let lines: Vec<Vec<DVec2>> = skeleton
        .polylines
        .iter()
        .map(|l| {
            l.iter()
                .map(|p| DVec2::new(f64::from(p[0]), f64::from(p[1])))
                .collect()
        })
        .filter(|l: &Vec<DVec2>| l.len() >= 2)
        .collect();
    let (lo, hi) = lines.iter().flatten().fold(
        (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    );
    if !lo.is_finite() {
        return None;
    }
    let extent = (hi - lo).max_element().max(1.0);
    let longest = extent * LONG_SHARE;

    let mut joints: Vec<DVec2> = Vec::new();
    let joint_at = |p: DVec2, joints: &mut Vec<DVec2>| -> usize {
        match joints.iter().position(|q| q.distance(p) < MERGE_PX) {
            Some(i) => i,
            None => {
                joints.push(p);
                joints.len() - 1
            }
        }
    };
    let mut bones: Vec<[usize; 2]> = Vec::new();
    for line in &lines {
        let mut cut = vec![0, line.len() - 1];
        split_bends(line, 0, line.len() - 1, &mut cut);
        cut.sort_unstable();
        cut.dedup();
        // A closed ring starts and ends at one point: give it a middle so it is not one bone.
        let closed = line[0].distance(line[line.len() - 1]) < MERGE_PX;
        if closed && cut.len() < 3 {
            cut.insert(1, line.len() / 2);
        }
        let mut points: Vec<DVec2> = Vec::new();
        for w in cut.windows(2) {
            let a = line[w[0]];
            let pieces = (arc_length(&line[w[0]..=w[1]]) / longest).ceil().max(1.0) as usize;
            for k in 0..pieces {
                points.push(at_length(&line[w[0]..=w[1]], k as f64 / pieces as f64).unwrap_or(a));
            }
        }
        points.push(line[line.len() - 1]);
        let ids: Vec<usize> = points.iter().map(|&p| joint_at(p, &mut joints)).collect();
        for w in ids.windows(2) {
            if w[0] != w[1] {
                bones.push([w[0], w[1]]);
            }
        }
    }
    // Keep a forest: drop bones that repeat or close a cycle (a skeleton around a hole).
    let mut parent: Vec<usize> = (0..joints.len()).collect();
    fn root(parent: &mut [usize], mut a: usize) -> usize {
        while parent[a] != a {
            parent[a] = parent[parent[a]];
            a = parent[a];
        }
        a
    }
    bones.retain(|&[a, b]| {
        let (ra, rb) = (root(&mut parent, a), root(&mut parent, b));
        if ra == rb || joints[a].distance(joints[b]) < 1.0 {
            return false;
        }
        parent[ra] = rb;
        true
    });
    if bones.is_empty() {
        return None;
    }
    Some(reorder(&joints, &bones))
}

/// The rig with unused joints dropped and the most connected joint nearest the middle first.
fn reorder(joints: &[DVec2], bones: &[[usize; 2]]) -> Rig {
    let mut degree = vec![0usize; joints.len()];
    for &[a, b] in bones {
        degree[a] += 1;
        degree[b] += 1;
    }
    let used: Vec<usize> = (0..joints.len()).filter(|&j| degree[j] > 0).collect();
    let centre = used.iter().map(|&j| joints[j]).sum::<DVec2>() / used.len().max(1) as f64;
    let first = used.iter().copied().min_by(|&a, &b| {
        degree[b].cmp(&degree[a]).then(
            joints[a]
                .distance(centre)
                .total_cmp(&joints[b].distance(centre)),
        )
    });
    // Breadth first from the first joint, so joints near the middle come before the limbs' ends.
    let order = super::tree::walk(
        joints.len(),
        bones,
        first.into_iter().chain(used.iter().copied()),
    )
    .order;
    let mut index = vec![usize::MAX; joints.len()];
    for (k, &j) in order.iter().enumerate() {
        index[j] = k;
    }
    let mut new_bones: Vec<[usize; 2]> = bones
        .iter()
        .map(|&[a, b]| {
            let (a, b) = (index[a], index[b]);
            // Each bone runs away from the first joint.
            [a.min(b), a.max(b)]
        })
        .collect();
    new_bones.sort_unstable_by_key(|b| (b[1], b[0]));
    Rig {
        joints: order
            .iter()
            .map(|&j| [joints[j].x as f32, joints[j].y as f32])
            .collect(),
        bones: new_bones,
        roles: None,
    }
}

/// Douglas–Peucker on the index range: records the point of greatest bend wherever it bends.
fn split_bends(line: &[DVec2], i: usize, j: usize, cut: &mut Vec<usize>) {
    if j <= i + 1 {
        return;
    }
    let (a, b) = (line[i], line[j]);
    let chord = b - a;
    let len = chord.length();
    let (mut best, mut far) = (0, 0.0);
    for (k, p) in line.iter().enumerate().take(j).skip(i + 1) {
        let d = if len > 1e-9 {
            (*p - a).perp_dot(chord).abs() / len
        } else {
            p.distance(a)
        };
        if d > far {
            far = d;
            best = k;
        }
    }
    let arc = arc_length(&line[i..=j]);
    if far > BEND_MIN_PX && far > BEND_SHARE * arc.max(len) {
        cut.push(best);
        split_bends(line, i, best, cut);
        split_bends(line, best, j, cut);
    }
}

pub(crate) fn arc_length(line: &[DVec2]) -> f64 {
    line.windows(2).map(|w| w[0].distance(w[1])).sum()
}

/// The point at share `t` ∈ [0, 1] of the polyline's arc length.
pub(crate) fn at_length(line: &[DVec2], t: f64) -> Option<DVec2> {
    let total = arc_length(line);
    let first = *line.first()?;
    if total <= 0.0 {
        return Some(first);
    }
    let mut left = t.clamp(0.0, 1.0) * total;
    for w in line.windows(2) {
        let d = w[0].distance(w[1]);
        if left <= d && d > 0.0 {
            return Some(w[0].lerp(w[1], left / d));
        }
        left -= d;
    }
    line.last().copied()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::deform::{DeformParams, Deformer};
    use crate::geom::segment_distance;
    use crate::sample;
    use crate::template::mask::Mask;
    use crate::template::{build_model, Model, ModelParams};

    #[test]
    fn two_branch_points_closer_than_the_body_is_wide_are_one_joint_and_no_tip_is_lost() {
        // Shoulders (0) and hips (1) 8 px apart in a body 40 px wide: one hub with four limbs.
        let rig = Rig {
            joints: vec![
                [100.0, 100.0],
                [100.0, 108.0],
                [60.0, 60.0],
                [140.0, 60.0],
                [60.0, 160.0],
                [140.0, 160.0],
            ],
            bones: vec![[0, 1], [0, 2], [0, 3], [1, 4], [1, 5]],
            roles: None,
        };
        let merged = merge_close(rig.clone(), |_| 20.0);
        assert_eq!(merged.joints.len(), 5);
        assert_eq!(merged.bones.len(), 4);
        assert!(
            merged.joints.contains(&[100.0, 104.0]),
            "{:?}",
            merged.joints
        );
        for tip in [[60.0, 60.0], [140.0, 60.0], [60.0, 160.0], [140.0, 160.0]] {
            assert!(merged.joints.contains(&tip));
        }
        assert!(merged.validate().is_ok());
        // In a body thinner than the bone is long, nothing merges.
        let kept = merge_close(rig, |_| 5.0);
        assert_eq!((kept.joints.len(), kept.bones.len()), (6, 5));
    }
    use image::{Rgba, RgbaImage};

    fn picture(w: u32, h: u32, inside: impl Fn(f64, f64) -> bool) -> RgbaImage {
        RgbaImage::from_fn(w, h, |x, y| {
            if inside(f64::from(x) + 0.5, f64::from(y) + 0.5) {
                Rgba([40, 40, 40, 255])
            } else {
                Rgba([255, 255, 255, 255])
            }
        })
    }

    fn star() -> RgbaImage {
        picture(300, 300, |x, y| {
            let (dx, dy) = (x - 150.0, y - 150.0);
            dx.hypot(dy) < 70.0 + 50.0 * (5.0 * dy.atan2(dx)).cos()
        })
    }

    /// Four legs, a tail, a neck and a head on a long body, as a child would draw a dog.
    fn quadruped() -> RgbaImage {
        let capsule = |p: DVec2, a: DVec2, b: DVec2, r: f64| segment_distance(p, a, b) < r;
        picture(420, 300, |x, y| {
            let p = DVec2::new(x, y);
            let v = |x: f64, y: f64| DVec2::new(x, y);
            capsule(p, v(120.0, 130.0), v(290.0, 130.0), 34.0)
                || [125.0, 165.0, 250.0, 290.0]
                    .iter()
                    .any(|&lx| capsule(p, v(lx, 140.0), v(lx, 260.0), 11.0))
                || capsule(p, v(115.0, 125.0), v(40.0, 60.0), 9.0)
                || capsule(p, v(290.0, 120.0), v(335.0, 70.0), 14.0)
                || p.distance(v(350.0, 55.0)) < 26.0
        })
    }

    fn endpoints(rig: &Rig) -> usize {
        let mut degree = vec![0; rig.joints.len()];
        for &[a, b] in &rig.bones {
            degree[a] += 1;
            degree[b] += 1;
        }
        degree.iter().filter(|&&d| d == 1).count()
    }

    /// Every bone runs inside the character: its points are foreground pixels.
    fn inside(model: &Model, rig: &Rig, mask: &Mask) {
        for &[a, b] in &rig.bones {
            for k in 0..=10 {
                let p = rig.joint(a).lerp(rig.joint(b), f64::from(k) / 10.0);
                assert!(
                    mask.at(p.x.round() as i64, p.y.round() as i64)
                        || mask.at(p.x as i64, p.y as i64),
                    "bone {a}-{b} leaves the character at {p} ({}×{})",
                    model.width,
                    model.height
                );
            }
        }
    }

    /// The rig is valid, lies inside the shape, has `limbs` ends, and bending its first bone at
    /// every shared joint deforms without a fold.
    fn usable(img: &RgbaImage, limbs: usize) -> Rig {
        let model = build_model(img, &ModelParams::default()).unwrap();
        let rig = auto_rig(&model.skeleton).expect("a rig");
        rig.validate().unwrap();
        let mask = crate::template::mask::foreground(img, 48.0).unwrap().mask;
        inside(&model, &rig, &mask);
        assert_eq!(endpoints(&rig), limbs, "{rig:?}");
        let d = Deformer::new(&model, &rig, DeformParams::default()).unwrap();
        // Every limb end turned 20° about the joint it hangs from.
        let mut joints = rig.joints.clone();
        for &[a, b] in &rig.bones {
            let (pa, pb) = (rig.joint(a), rig.joint(b));
            let turned = pa + DVec2::from_angle(0.35).rotate(pb - pa);
            if rig.bones.iter().filter(|x| x.contains(&b)).count() == 1 {
                joints[b] = [turned.x as f32, turned.y as f32];
            }
        }
        let out = d.deform(&crate::rig::Pose::new(joints)).unwrap();
        assert_eq!(d.inverted_triangles(&out.positions), 0);
        rig
    }

    #[test]
    fn humanoid_star_and_quadruped_get_usable_rigs() {
        let human = usable(&sample::character(512), 5);
        // Arms and legs are split at elbows and knees: more bones than limbs.
        assert!(human.bones.len() >= 9, "{human:?}");
        let star = usable(&star(), 5);
        assert!(star.bones.len() >= 5);
        let dog = usable(&quadruped(), 6);
        assert!(dog.bones.len() >= 7);
    }

    #[test]
    fn the_first_joint_is_the_hub() {
        let model = build_model(&star(), &ModelParams::default()).unwrap();
        let rig = auto_rig(&model.skeleton).unwrap();
        assert!(
            rig.joint(0).distance(DVec2::new(150.0, 150.0)) < 25.0,
            "{rig:?}"
        );
        for &[a, b] in &rig.bones {
            assert!(a < b);
        }
    }

    #[test]
    fn bends_and_length_split_a_line() {
        let sk = CurveSkeleton {
            polylines: vec![vec![[0.0, 0.0], [50.0, 0.0], [50.0, 50.0]]],
            endpoints: vec![[0.0, 0.0], [50.0, 50.0]],
            branches: vec![],
        };
        let rig = auto_rig(&sk).unwrap();
        assert!(rig.joints.contains(&[50.0, 0.0]), "{rig:?}");
        let straight = CurveSkeleton {
            polylines: vec![vec![[0.0, 0.0], [100.0, 0.0]]],
            ..CurveSkeleton::default()
        };
        // One straight line is its own extent: split into ceil(1 / LONG_SHARE) pieces.
        assert_eq!(auto_rig(&straight).unwrap().bones.len(), 4);
        assert!(auto_rig(&CurveSkeleton::default()).is_none());
    }
}
