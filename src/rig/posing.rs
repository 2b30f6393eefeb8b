//! §3 "To produce a new key-frame, the user only needs to sketch the skeleton": the two gestures
//! that pose a rig. A dragged joint takes the part of the figure that hangs from it along, so only
//! the bone it hangs by turns and stretches; a sketched stroke re-poses a chain of bones (from the
//! joint it starts on to the next branch point or end), its joints spaced along the stroke in
//! proportion to their rest lengths, so a longer stroke stretches the chain and a shorter one
//! squashes it.

use super::skeleton::to_dvec;
use super::Rig;
use glam::DVec2;

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum GestureError {
    #[error("the stroke is too short: draw a line from a joint along the limb")]
    TooShort,
    #[error("start the stroke on a joint (it began {0:.0} px from the nearest one)")]
    NoJoint(f64),
    #[error("the gesture has a point that is not a finite number")]
    NotFinite,
    #[error("the pose has {got} joints but the rig has {want}")]
    JointCount { got: usize, want: usize },
    #[error("there is no joint {0}")]
    NoSuchJoint(usize),
    #[error("the stroke has {0} points; at most {MAX_STROKE_POINTS} are taken")]
    TooManyPoints(usize),
}

/// Most points one sketched stroke may have (a minute of drawing at 300 points a second).
pub const MAX_STROKE_POINTS: usize = 20_000;

/// Strokes shorter than this (pixels) are clicks, not strokes.
const MIN_STROKE_PX: f64 = 2.0;

/// Bones at each joint, as (bone, other joint).
fn incidence(rig: &Rig) -> Vec<Vec<(usize, usize)>> {
    let mut at = vec![Vec::new(); rig.joints.len()];
    for (b, &[i, j]) in rig.bones.iter().enumerate() {
        at[i].push((b, j));
        at[j].push((b, i));
    }
    at
}

/// The joint the figure hangs from: the one with the most bones, nearest the middle of the rest
/// skeleton (for an auto rig, joint 0).
pub fn hub(rig: &Rig) -> usize {
    let at = incidence(rig);
    let n = rig.joints.len().max(1) as f64;
    let centre = (0..rig.joints.len()).map(|j| rig.joint(j)).sum::<DVec2>() / n;
    (0..rig.joints.len())
        .min_by(|&a, &b| {
            at[b].len().cmp(&at[a].len()).then(
                rig.joint(a)
                    .distance(centre)
                    .total_cmp(&rig.joint(b).distance(centre)),
            )
        })
        .unwrap_or(0)
}

/// The joints reached from `j` without passing `from`: the part of the figure beyond `j`.
fn beyond(at: &[Vec<(usize, usize)>], j: usize, from: Option<usize>) -> Vec<usize> {
    let mut seen = vec![false; at.len()];
    seen[j] = true;
    if let Some(f) = from {
        seen[f] = true;
    }
    let mut out = vec![j];
    let mut stack = vec![j];
    while let Some(k) = stack.pop() {
        for &(_, o) in &at[k] {
            if !seen[o] {
                seen[o] = true;
                out.push(o);
                stack.push(o);
            }
        }
    }
    out
}

/// The joint next to `j` on the way to the hub (its parent), if any.
fn parent(rig: &Rig, at: &[Vec<(usize, usize)>], j: usize) -> Option<usize> {
    let h = hub(rig);
    if j == h {
        return None;
    }
    // Breadth first from the hub until `j` is reached.
    let mut prev = vec![usize::MAX; at.len()];
    prev[h] = h;
    let mut queue = std::collections::VecDeque::from([h]);
    while let Some(k) = queue.pop_front() {
        for &(_, o) in &at[k] {
            if prev[o] == usize::MAX {
                prev[o] = k;
                queue.push_back(o);
            }
        }
    }
    (prev[j] != usize::MAX).then_some(prev[j])
}

fn check(rig: &Rig, joints: &[[f32; 2]]) -> Result<(), GestureError> {
    if joints.len() != rig.joints.len() {
        return Err(GestureError::JointCount {
            got: joints.len(),
            want: rig.joints.len(),
        });
    }
    if joints.iter().flatten().any(|v| !v.is_finite()) {
        return Err(GestureError::NotFinite);
    }
    Ok(())
}

/// Joint `j` dragged to `to`: it and everything that hangs from it move together, so the bone to
/// its parent turns and stretches. With `keep_length` that bone keeps its current length and only
/// turns. The hub (or a joint no bone reaches) moves the whole figure it belongs to.
pub fn drag_joint(
    rig: &Rig,
    joints: &[[f32; 2]],
    j: usize,
    to: [f32; 2],
    keep_length: bool,
) -> Result<Vec<[f32; 2]>, GestureError> {
    check(rig, joints)?;
    if j >= joints.len() {
        return Err(GestureError::NoSuchJoint(j));
    }
    if !(to[0].is_finite() && to[1].is_finite()) {
        return Err(GestureError::NotFinite);
    }
    let at = incidence(rig);
    let p = parent(rig, &at, j);
    let mut target = to_dvec(to);
    if let (true, Some(p)) = (keep_length, p) {
        let (pp, pj) = (to_dvec(joints[p]), to_dvec(joints[j]));
        let length = pj.distance(pp);
        if let Some(dir) = (target - pp).try_normalize() {
            target = pp + dir * length;
        } else {
            target = pj;
        }
    }
    let offset = target - to_dvec(joints[j]);
    let mut out = joints.to_vec();
    for k in beyond(&at, j, p) {
        let q = to_dvec(joints[k]) + offset;
        out[k] = [q.x as f32, q.y as f32];
    }
    Ok(out)
}

/// The stroke's starting direction: towards the point a fifth of the way along it (at most 40 px).
fn lead(stroke: &[DVec2], length: f64) -> DVec2 {
    let reach = (0.2 * length).min(40.0);
    let start = stroke[0];
    stroke
        .iter()
        .find(|p| p.distance(start) >= reach)
        .or(stroke.last())
        .map(|p| *p - start)
        .unwrap_or(DVec2::X)
}

/// The chain a stroke starting at joint `j` heading `dir` re-poses: `j`, then along the bone that
/// points most nearly along `dir` — among the bones that lead away from the hub, so a stroke from
/// a shoulder draws the arm, not the neck — through joints with two bones, to the next branch
/// point or end.
pub fn chain_from(rig: &Rig, joints: &[[f32; 2]], j: usize, dir: DVec2) -> Vec<usize> {
    let at = incidence(rig);
    let here = to_dvec(joints[j]);
    let up = parent(rig, &at, j);
    let outward: Vec<&(usize, usize)> = at[j].iter().filter(|(_, o)| Some(*o) != up).collect();
    let candidates = if outward.is_empty() {
        at[j].iter().collect()
    } else {
        outward
    };
    let first = candidates.into_iter().max_by(|a, b| {
        let along = |o: usize| (to_dvec(joints[o]) - here).normalize_or_zero().dot(dir);
        along(a.1).total_cmp(&along(b.1))
    });
    let Some(&(mut bone, mut next)) = first else {
        return vec![j];
    };
    let mut chain = vec![j, next];
    while at[next].len() == 2 && chain.len() <= rig.joints.len() {
        let Some(&(b, o)) = at[next].iter().find(|(b, _)| *b != bone) else {
            break;
        };
        bone = b;
        next = o;
        chain.push(next);
    }
    chain
}

/// A stroke re-poses the chain that starts at the joint nearest its first point (within
/// `snap` pixels). The chain's first joint stays; the others are placed along the stroke at arc
/// lengths in proportion to the chain's rest bone lengths, so the stroke's length sets the
/// chain's. What hangs from the chain's last joint moves with it when it is the smaller part.
pub fn fit_stroke(
    rig: &Rig,
    joints: &[[f32; 2]],
    stroke: &[[f32; 2]],
    snap: f64,
) -> Result<Vec<[f32; 2]>, GestureError> {
    check(rig, joints)?;
    if stroke.len() > MAX_STROKE_POINTS {
        return Err(GestureError::TooManyPoints(stroke.len()));
    }
    if stroke.iter().flatten().any(|v| !v.is_finite()) {
        return Err(GestureError::NotFinite);
    }
    let pts: Vec<DVec2> = stroke.iter().map(|&p| to_dvec(p)).collect();
    let length = super::autorig::arc_length(&pts);
    if pts.len() < 2 || length < MIN_STROKE_PX {
        return Err(GestureError::TooShort);
    }
    let start = pts[0];
    let (j, d) = (0..joints.len())
        .map(|k| (k, to_dvec(joints[k]).distance(start)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .ok_or(GestureError::NoJoint(f64::INFINITY))?;
    if d > snap {
        return Err(GestureError::NoJoint(d));
    }
    let chain = chain_from(rig, joints, j, lead(&pts, length));
    if chain.len() < 2 {
        return Err(GestureError::NoJoint(d));
    }
    let rest: Vec<f64> = chain
        .windows(2)
        .map(|w| rig.joint(w[0]).distance(rig.joint(w[1])))
        .collect();
    let total: f64 = rest.iter().sum();
    // Anchor the stroke on the first joint so the figure stays connected there.
    let shift = to_dvec(joints[j]) - start;
    let mut out = joints.to_vec();
    let mut acc = 0.0;
    for (k, &l) in rest.iter().enumerate() {
        acc += l;
        let share = if total > 0.0 {
            acc / total
        } else {
            (k + 1) as f64 / rest.len() as f64
        };
        let p = super::autorig::at_length(&pts, share).unwrap_or(start) + shift;
        out[chain[k + 1]] = [p.x as f32, p.y as f32];
    }
    // Carry what hangs from the chain's end, if it is the smaller side: the bigger part of the
    // figure stays where it is (a stroke from a hand to the shoulder re-poses the arm, not the body).
    let at = incidence(rig);
    let end = chain[chain.len() - 1];
    let far = beyond(&at, end, Some(chain[chain.len() - 2]));
    let near = beyond(&at, j, Some(chain[1]));
    if far.len() <= near.len() {
        let offset = to_dvec(out[end]) - to_dvec(joints[end]);
        for &k in far.iter().filter(|&&k| !chain.contains(&k)) {
            let q = to_dvec(joints[k]) + offset;
            out[k] = [q.x as f32, q.y as f32];
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A pelvis (0, the hub) and a chest (1), each a branch: arms 1–2–3 and 1–6–7, legs 0–4–5
    /// and 0–8–9.
    fn figure() -> Rig {
        Rig {
            joints: vec![
                [100.0, 100.0],
                [100.0, 50.0],
                [140.0, 50.0],
                [180.0, 50.0],
                [100.0, 150.0],
                [100.0, 200.0],
                [60.0, 50.0],
                [20.0, 50.0],
                [130.0, 150.0],
                [130.0, 200.0],
            ],
            bones: vec![
                [0, 1],
                [1, 2],
                [2, 3],
                [0, 4],
                [4, 5],
                [1, 6],
                [6, 7],
                [0, 8],
                [8, 9],
            ],
            roles: None,
        }
    }

    fn p(j: [f32; 2]) -> DVec2 {
        to_dvec(j)
    }

    #[test]
    fn a_stroke_past_the_point_limit_is_refused() {
        let rig = figure();
        let long: Vec<[f32; 2]> = (0..=MAX_STROKE_POINTS)
            .map(|i| [180.0 + (i % 40) as f32, 50.0])
            .collect();
        assert_eq!(
            fit_stroke(&rig, &rig.joints, &long, 10.0),
            Err(GestureError::TooManyPoints(MAX_STROKE_POINTS + 1))
        );
    }

    #[test]
    fn a_stroke_places_the_chain_by_rest_lengths() {
        let r = figure();
        // From the pelvis (the hub), straight up: the spine (0 → 1) stretches to the stroke's
        // length and the arms, hanging from the chest, come along.
        let stroke: Vec<[f32; 2]> = (0..=160).map(|k| [100.0, 100.0 - k as f32]).collect();
        let out = fit_stroke(&r, &r.joints, &stroke, 10.0).unwrap();
        assert_eq!(out[0], r.joints[0]);
        assert!(
            (p(out[1]) - DVec2::new(100.0, -60.0)).length() < 1e-3,
            "{out:?}"
        );
        assert!((p(out[3]) - DVec2::new(180.0, -60.0)).length() < 1e-3);
        assert!((p(out[7]) - DVec2::new(20.0, -60.0)).length() < 1e-3);
        assert_eq!(out[5], r.joints[5]);

        // From the chest heading right: the arm, not the spine back to the hub.
        let stroke: Vec<[f32; 2]> = (0..=100)
            .map(|k| [100.0 + k as f32, 50.0 + k as f32])
            .collect();
        let out = fit_stroke(&r, &r.joints, &stroke, 10.0).unwrap();
        assert_eq!(out[0], r.joints[0]);
        assert!(out[3][1] > 100.0, "{out:?}");

        // From the hand, a stroke up of the arm's length bends the arm; nothing else moves.
        let stroke: Vec<[f32; 2]> = (0..=40)
            .map(|k| [180.0 + k as f32, 50.0 - 2.0 * k as f32])
            .collect();
        let out = fit_stroke(&r, &r.joints, &stroke, 10.0).unwrap();
        let total = 40f64.hypot(80.0);
        assert_eq!(out[3], r.joints[3]);
        let elbow = p(out[2]) - p(r.joints[3]);
        assert!((elbow.length() - total / 2.0).abs() < 1e-3, "{elbow}");
        // The chain ended at the shoulder, whose far side holds the hub: the body stays.
        for k in [0, 4, 5, 6, 7] {
            assert_eq!(out[k], r.joints[k]);
        }
    }

    #[test]
    fn a_stroke_that_doubles_back_stays_on_the_stroke() {
        let r = figure();
        let mut stroke: Vec<[f32; 2]> = (0..=40).map(|k| [100.0 + 2.0 * k as f32, 50.0]).collect();
        stroke.extend((0..=40).map(|k| [180.0 - 2.0 * k as f32, 52.0]));
        let out = fit_stroke(&r, &r.joints, &stroke, 10.0).unwrap();
        for k in [2, 3] {
            assert!(
                out[k][0].is_finite() && (out[k][1] - 51.0).abs() < 1.5,
                "{out:?}"
            );
        }
        // The arm's rest length is 80 and the stroke 160: its hand is back at the shoulder.
        assert!((p(out[3]) - p(out[1])).length() < 3.0);
    }

    #[test]
    fn degenerate_strokes_say_why() {
        let r = figure();
        assert_eq!(
            fit_stroke(&r, &r.joints, &[[100.0, 50.0]], 10.0),
            Err(GestureError::TooShort)
        );
        assert_eq!(
            fit_stroke(&r, &r.joints, &[[100.0, 50.0], [100.5, 50.5]], 10.0),
            Err(GestureError::TooShort)
        );
        assert!(matches!(
            fit_stroke(&r, &r.joints, &[[400.0, 400.0], [500.0, 500.0]], 10.0),
            Err(GestureError::NoJoint(_))
        ));
        assert_eq!(
            fit_stroke(&r, &r.joints, &[[100.0, 50.0], [f32::NAN, 0.0]], 10.0),
            Err(GestureError::NotFinite)
        );
    }

    #[test]
    fn dragging_a_joint_takes_what_hangs_from_it() {
        let r = figure();
        let h = hub(&r);
        assert_eq!(h, 0);
        let out = drag_joint(&r, &r.joints, 2, [140.0, 90.0], false).unwrap();
        assert_eq!(out[2], [140.0, 90.0]);
        assert_eq!(out[3], [180.0, 90.0]);
        assert_eq!(out[1], r.joints[1]);
        // Shift: the upper arm keeps its 40 px and only turns.
        let out = drag_joint(&r, &r.joints, 2, [100.0, 150.0], true).unwrap();
        assert!(((p(out[2]) - p(out[1])).length() - 40.0).abs() < 1e-4);
        assert!(
            (p(out[2]) - DVec2::new(100.0, 90.0)).length() < 1e-4,
            "{out:?}"
        );
        // The hub carries everything.
        let out = drag_joint(&r, &r.joints, h, [0.0, 0.0], false).unwrap();
        let d = p(r.joints[h]);
        for (o, j) in out.iter().zip(&r.joints) {
            assert!((p(*o) - (p(*j) - d)).length() < 1e-4);
        }
        // Dropping a joint onto its parent collapses a bone: allowed, the deformer keeps its rest
        // direction, and the numbers stay finite.
        let out = drag_joint(&r, &r.joints, 3, [140.0, 50.0], false).unwrap();
        assert!(out.iter().flatten().all(|v| v.is_finite()));
        assert_eq!(
            drag_joint(&r, &r.joints, 99, [0.0, 0.0], false),
            Err(GestureError::NoSuchJoint(99))
        );
    }
}
