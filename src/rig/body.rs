//! §3.2 and §4.2 Where each limb leaves the body: a chain of bones from a hub (the chest, the
//! hips) may run first through the body the hub sits in (a collar, a hip bone) and then along the
//! limb; retargeting pairs the stretch inside the body with the source's stretch inside its body
//! and the limb with its limb, so a collar does not swing with an arm. The place is read off the
//! silhouette: along the chain, the shape's half-width across it (the body's there) falls as the
//! chain crosses the body and levels off at the limb's own half-width; the limb starts where it
//! has fallen to a little more than that.

use super::roles::{Role, Roles};
use super::Rig;
use crate::template::Model;
use glam::DVec2;
use std::collections::BTreeMap;

/// The limb starts where the half-width has fallen to this many times the limb's own…
const LIMB_SHARE: f64 = 1.5;
/// …plus this many pixels (so a limb one stroke thin is not cut inside its own stroke).
const LIMB_PX: f64 = 1.0;
/// A chain whose inner half is nowhere this many times as wide as the limb starts at its limb
/// (a blob's thick legs): it has no stretch inside a body.
const BODY_SHARE: f64 = 2.0;
/// Points sampled along a chain for its half-width.
const SAMPLES: usize = 256;

/// For each chain that starts inside a body, the index in its chain of the first joint past the
/// body: bones before it cross the body and move with it; bones from it on are the limb. Chains
/// not listed start at the limb (index 0).
pub type Exits = BTreeMap<Role, usize>;

/// What each chain of a rig is and where it leaves the body: what retargeting (§4.2) pairs.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Anatomy {
    pub roles: Roles,
    pub exits: Exits,
}

impl From<Roles> for Anatomy {
    /// Chains that all start at their limb.
    fn from(roles: Roles) -> Anatomy {
        Anatomy {
            roles,
            exits: Exits::new(),
        }
    }
}

impl Anatomy {
    /// The chains of a rig drawn like the sample's, with its exits known from its shape
    /// ([`exits_by_shape`]).
    pub fn by_shape(joints: &[[f32; 2]], bones: &[[usize; 2]]) -> Anatomy {
        let roles = super::roles::assign(joints, bones);
        let exits = exits_by_shape(&roles);
        Anatomy { roles, exits }
    }

    /// The index in its chain of the first joint of `role`'s limb (0: the chain's start).
    pub fn exit(&self, role: Role) -> usize {
        self.exits.get(&role).copied().unwrap_or(0)
    }
}

/// Where the limbs of `rig`, rigging the character `model`, leave its body.
pub fn exits_of(model: &Model, rig: &Rig) -> Exits {
    Outline::of(model).exits(&rig.joints, &rig.roles())
}

/// The silhouette's outline as segments, for distances to it.
pub struct Outline {
    segments: Vec<(DVec2, DVec2)>,
}

impl Outline {
    pub fn of(model: &Model) -> Outline {
        let v = |i: u32| {
            let p = model.vertices[i as usize];
            DVec2::new(f64::from(p[0]), f64::from(p[1]))
        };
        Outline {
            segments: model
                .boundary
                .iter()
                .flat_map(|l| (0..l.len()).map(move |k| (l[k], l[(k + 1) % l.len()])))
                .map(|(a, b)| (v(a), v(b)))
                .collect(),
        }
    }

    /// The distance from `p` to the outline: the half-width of the shape at a point of its
    /// curve skeleton.
    pub fn half_width(&self, p: DVec2) -> f64 {
        self.segments
            .iter()
            .map(|&(a, b)| crate::geom::segment_distance(p, a, b))
            .fold(f64::INFINITY, f64::min)
    }

    /// The shape's half-width across the direction `along` at `p`: half the span, through `p`
    /// and square to `along`, between the outline's nearest crossings on either side. Unlike the
    /// distance to the outline, a notch ahead (the crotch between two legs, the neck above the
    /// shoulders) does not count. Where a side has no crossing (a point outside the shape), the
    /// distance to the outline stands for it.
    pub fn width_across(&self, p: DVec2, along: DVec2) -> f64 {
        let n = along.normalize_or_zero().perp();
        if n == DVec2::ZERO {
            return self.half_width(p);
        }
        let nearest = |d: DVec2| {
            self.segments
                .iter()
                .filter_map(|&(a, b)| {
                    let e = b - a;
                    let denom = d.perp_dot(e);
                    if denom.abs() < 1e-12 {
                        return None;
                    }
                    let (t, u) = ((a - p).perp_dot(e) / denom, (a - p).perp_dot(d) / denom);
                    (t > 0.0 && (0.0..=1.0).contains(&u)).then_some(t)
                })
                .fold(f64::INFINITY, f64::min)
        };
        let span = nearest(n) + nearest(-n);
        if span.is_finite() {
            span / 2.0
        } else {
            self.half_width(p)
        }
    }

    /// How far along the polyline `line` (from a hub to a tip) the limb leaves the body, and
    /// how near a joint must be to that place to stand for it (a tenth of the chain, or twice the
    /// limb's half-width); `None` where the chain has no stretch inside a body wider than the limb.
    pub fn exit_along(&self, line: &[DVec2]) -> Option<(f64, f64)> {
        let total = super::autorig::arc_length(line);
        if line.len() < 2 || total.is_nan() || total <= 0.0 {
            return None;
        }
        let n = SAMPLES;
        let samples: Vec<(f64, f64)> = (0..=n)
            .map(|k| {
                let t = k as f64 / n as f64;
                let at = |t: f64| super::autorig::at_length(line, t.clamp(0.0, 1.0));
                let p = at(t).unwrap_or(line[0]);
                let step = 1.0 / n as f64;
                let along = match (at(t - step), at(t + step)) {
                    (Some(a), Some(b)) => b - a,
                    _ => line[line.len() - 1] - line[0],
                };
                (total * t, self.width_across(p, along))
            })
            .collect();
        // The limb's half-width: the median over the chain's outer half.
        let mut outer: Vec<f64> = samples
            .iter()
            .filter(|(s, _)| *s >= total * 0.5)
            .map(|&(_, r)| r)
            .collect();
        outer.sort_by(f64::total_cmp);
        let limb = outer[outer.len() / 2];
        // The body is where the inner half is widest (a hub in a narrow neck first widens into
        // the shoulders); the limb starts past it.
        let (peak, widest) =
            samples
                .iter()
                .enumerate()
                .take(n / 2 + 1)
                .fold(
                    (0, 0.0),
                    |best, (k, &(_, r))| if r > best.1 { (k, r) } else { best },
                );
        if widest < BODY_SHARE * limb {
            return None;
        }
        let at = LIMB_SHARE * limb + LIMB_PX;
        let s = samples[peak..].iter().find(|(_, r)| *r <= at)?.0;
        // An exit within the limb's width of either end is no stretch of body.
        (s > limb.max(LIMB_PX) && s < total - limb.max(LIMB_PX))
            .then_some((s, (total * 0.1).max(limb * 2.0)))
    }

    /// Where each of `roles`' chains leaves the body: the last joint before the tip that lies no
    /// further along the chain than that place (or near past it). A bone that starts well inside
    /// the body and reaches out along the limb is the limb's. The spine, which joins two hubs,
    /// has none.
    pub fn exits(&self, joints: &[[f32; 2]], roles: &Roles) -> Exits {
        let mut exits = Exits::new();
        for (role, chain) in roles {
            if *role == Role::Spine || chain.len() < 3 || chain.iter().any(|&j| j >= joints.len()) {
                continue;
            }
            let line: Vec<DVec2> = chain.iter().map(|&j| point(joints[j])).collect();
            let Some((s, near)) = self.exit_along(&line) else {
                continue;
            };
            let mut along = 0.0;
            let mut exit = 0;
            for k in 1..chain.len() - 1 {
                along += line[k - 1].distance(line[k]);
                if along <= s + near {
                    exit = k;
                }
            }
            if exit > 0 {
                exits.insert(*role, exit);
            }
        }
        exits
    }
}

fn point(p: [f32; 2]) -> DVec2 {
    DVec2::new(f64::from(p[0]), f64::from(p[1]))
}

/// Where the limbs of a rig drawn like the sample's leave its body, known from its shape rather
/// than a silhouette (the built-in motions' figures, a tracked skeleton): an arm or leg chain of
/// three bones or more starts with a collar or hip bone inside the body (the sample's neck to
/// shoulder, hips to hip joint), so the limb starts at its second joint.
pub fn exits_by_shape(roles: &Roles) -> Exits {
    roles
        .iter()
        .filter(|(role, chain)| {
            matches!(
                role,
                Role::ArmLeft | Role::ArmRight | Role::LegLeft | Role::LegRight
            ) && chain.len() >= 4
        })
        .map(|(role, _)| (*role, 1))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::segment_distance;
    use crate::template::{build_model, ModelParams};
    use image::{Rgba, RgbaImage};

    fn v(x: f64, y: f64) -> DVec2 {
        DVec2::new(x, y)
    }

    fn polygon(points: &[(f64, f64)]) -> Outline {
        let n = points.len();
        Outline {
            segments: (0..n)
                .map(|k| {
                    let (a, b) = (points[k], points[(k + 1) % n]);
                    (v(a.0, a.1), v(b.0, b.1))
                })
                .collect(),
        }
    }

    #[test]
    fn an_arm_leaves_a_wide_body_at_its_edge_and_a_thick_leg_has_no_body() {
        // A torso 80 px wide (x 60–140) with an arm 16 px thick out of its right side.
        let body = polygon(&[
            (60.0, 40.0),
            (140.0, 40.0),
            (140.0, 60.0),
            (240.0, 60.0),
            (240.0, 76.0),
            (140.0, 76.0),
            (140.0, 200.0),
            (60.0, 200.0),
        ]);
        let (s, near) = body
            .exit_along(&[v(100.0, 68.0), v(236.0, 68.0)])
            .expect("an exit");
        let x = 100.0 + s;
        assert!((125.0..=142.0).contains(&x), "the arm starts at x {x}");
        assert!((13.0..40.0).contains(&near), "{near}");
        // A bar as wide as its own middle line is long-wise: all limb, no body.
        let bar = polygon(&[(0.0, 0.0), (40.0, 0.0), (40.0, 220.0), (0.0, 220.0)]);
        assert_eq!(bar.exit_along(&[v(20.0, 20.0), v(20.0, 200.0)]), None);
    }

    #[test]
    fn a_collar_joint_at_the_bodys_edge_is_the_arms_exit_and_an_elbow_is_not() {
        // A child's figure: a wide torso (x 150–250), a head, thin arms straight out and legs
        // down (its left arm on the picture's right).
        let capsule = |p: DVec2, a: DVec2, b: DVec2, r: f64| segment_distance(p, a, b) < r;
        let img = RgbaImage::from_fn(400, 420, |x, y| {
            let p = v(f64::from(x) + 0.5, f64::from(y) + 0.5);
            let inside = (150.0..250.0).contains(&p.x) && (110.0..270.0).contains(&p.y)
                || p.distance(v(200.0, 70.0)) < 40.0
                || capsule(p, v(200.0, 130.0), v(40.0, 130.0), 9.0)
                || capsule(p, v(200.0, 130.0), v(360.0, 130.0), 9.0)
                || capsule(p, v(175.0, 260.0), v(165.0, 395.0), 11.0)
                || capsule(p, v(225.0, 260.0), v(235.0, 395.0), 11.0);
            if inside {
                Rgba([40, 40, 40, 255])
            } else {
                Rgba([255, 255, 255, 255])
            }
        });
        let outline = Outline::of(&build_model(&img, &ModelParams::default()).unwrap());
        // Chest 0, hips 1, head 2; each arm chest → `first` → hand, each leg hips → knee → foot.
        let rig = |first: f32| Rig {
            joints: vec![
                [200.0, 130.0],
                [200.0, 250.0],
                [200.0, 50.0],
                [200.0 + first, 130.0],
                [350.0, 130.0],
                [200.0 - first, 130.0],
                [50.0, 130.0],
                [170.0, 320.0],
                [166.0, 390.0],
                [230.0, 320.0],
                [234.0, 390.0],
            ],
            bones: vec![
                [0, 1],
                [0, 2],
                [0, 3],
                [3, 4],
                [0, 5],
                [5, 6],
                [1, 7],
                [7, 8],
                [1, 9],
                [9, 10],
            ],
            roles: None,
        };
        let collars = rig(50.0);
        let exits = outline.exits(&collars.joints, &collars.roles());
        assert_eq!(exits.get(&Role::ArmLeft), Some(&1), "{exits:?}");
        assert_eq!(exits.get(&Role::ArmRight), Some(&1), "{exits:?}");
        // Elbows 90 px out along the arm: the upper arm starts inside the body, but the elbow
        // is the limb's, so the arm has no stretch of its own inside the body.
        let elbows = rig(90.0);
        let exits = outline.exits(&elbows.joints, &elbows.roles());
        assert!(!exits.contains_key(&Role::ArmLeft) && !exits.contains_key(&Role::ArmRight));
    }
}
