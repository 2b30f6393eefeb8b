//! §4.1 The paper's and the robust mode on drawn limbs and figures whose true joints are known.

use super::search::nearest_likeness;
use super::template::Template;
use super::*;
use crate::capture::{pixels, Rect};
use crate::geom::segment_distance_f32 as segment_distance;
use glam::Vec2;

#[test]
fn the_colour_cost_is_the_weighted_mean_squared_difference_inside_at_edges_and_sparse() {
    // A busy picture with alpha that varies (the fourth lane must not count).
    let img = RgbaImage::from_fn(40, 30, |x, y| {
        image::Rgba([
            (x * 37 % 251) as u8,
            (y * 53 % 241) as u8,
            ((x * y) % 199) as u8,
            (x * 11 % 256) as u8,
        ])
    });
    let other = RgbaImage::from_fn(40, 30, |x, y| {
        image::Rgba([(x * 7) as u8, (y * 5) as u8, 90, 255])
    });
    // Written out: every `stride`-th pixel of the rectangle, the edge repeated outside.
    let expected = |t: &Template, centre: (i32, i32), stride: usize| {
        let (hw, hh) = t.half;
        let (mut sum, mut count) = (0.0f64, 0usize);
        for dy in (-hh..=hh).step_by(stride) {
            for dx in (-hw..=hw).step_by(stride) {
                let k = ((dy + hh) * (2 * hw + 1) + dx + hw) as usize;
                let p = pixels::at(&img, centre.0 + dx, centre.1 + dy);
                let w = f64::from(t.weight[k]);
                sum += (0..3)
                    .map(|c| w * f64::from(p[c] - t.rgb[k][c]).powi(2))
                    .sum::<f64>();
                count += 1;
            }
        }
        sum / (3.0 * count as f64)
    };
    for (half, stride) in [((3, 2), 1), ((12, 11), 2)] {
        let plain = Template::cut(&other, (20, 15), half, 10);
        let weighted = Template::cut_turned(&other, Vec2::new(20.0, 15.0), half, 0.3, 10);
        for t in [&plain, &weighted] {
            for centre in [(20, 15), (1, 2), (38, 28), (-3, 15), (20, 40)] {
                let got = f64::from(t.distance(&img, centre, f32::INFINITY));
                let want = expected(t, centre, stride);
                assert!(
                    (got - want).abs() <= 1e-4 * want,
                    "{got} {want} at {centre:?}"
                );
                // Past a limit it gives up; under it, it does not.
                assert_eq!(t.distance(&img, centre, (want * 0.5) as f32), f32::INFINITY);
                assert!(t.distance(&img, centre, (want * 1.01) as f32).is_finite());
            }
        }
    }
}

/// A two-bone arm on a striped background swinging over `n` frames: a red shoulder, a green
/// elbow and a blue hand, each a disc of radius 7 with a dark ring, joined by grey bars. Returns
/// the frames and the true joint positions.
pub(crate) fn swinging_arm(n: usize) -> (Vec<RgbaImage>, Vec<[Vec2; 3]>) {
    let (w, h) = (200u32, 160u32);
    let mut frames = Vec::new();
    let mut truth = Vec::new();
    for t in 0..n {
        let s = t as f32 / n as f32;
        let shoulder = Vec2::new(60.0 + 20.0 * s, 80.0);
        let a1 = -0.6 + 1.2 * s;
        let elbow = shoulder + Vec2::from_angle(a1) * 55.0;
        let hand = elbow + Vec2::from_angle(a1 + 0.9 - 1.4 * s) * 45.0;
        let joints = [shoulder, elbow, hand];
        let colours = [[220u8, 40, 40], [40, 200, 60], [40, 60, 220]];
        let img = RgbaImage::from_fn(w, h, |x, y| {
            let p = Vec2::new(x as f32, y as f32);
            for (k, c) in joints.iter().enumerate() {
                let d = p.distance(*c);
                if d < 5.0 {
                    let [r, g, b] = colours[k];
                    return image::Rgba([r, g, b, 255]);
                }
                if d < 7.0 {
                    return image::Rgba([30, 30, 30, 255]);
                }
            }
            for (a, b) in [(shoulder, elbow), (elbow, hand)] {
                if segment_distance(p, a, b) < 4.0 {
                    return image::Rgba([150, 150, 150, 255]);
                }
            }
            let stripe = if (x / 10 + y / 10) % 2 == 0 { 235 } else { 215 };
            image::Rgba([stripe, stripe, 200, 255])
        });
        frames.push(img);
        truth.push(joints);
    }
    (frames, truth)
}

pub(crate) fn arm_init(truth: &[Vec2; 3]) -> Init {
    squares(truth, &[[0, 1], [1, 2]])
}

/// 15 px squares on `joints`, joined by `bones`.
pub(crate) fn squares(joints: &[Vec2], bones: &[[usize; 2]]) -> Init {
    Init {
        rects: joints
            .iter()
            .map(|p| Rect::square(p.x, p.y, 15.0))
            .collect(),
        bones: bones.to_vec(),
    }
}

/// The robust mode at `radius`.
fn robust(radius: u32) -> TrackParams {
    TrackParams {
        radius,
        mode: Mode::Robust,
        ..TrackParams::default()
    }
}

/// Every joint's error at every frame, against each frame's true joints.
pub(crate) fn errors<T: AsRef<[Vec2]>>(track: &Track, truth: &[T]) -> Vec<f32> {
    track
        .frames
        .iter()
        .zip(truth)
        .flat_map(|(f, t)| {
            f.joints
                .iter()
                .zip(t.as_ref())
                .map(|(j, g)| Vec2::new(j[0], j[1]).distance(*g))
        })
        .collect()
}

/// The robust mode's hidden cost, as it is by default.
const HIDDEN: f32 = 0.08;

#[test]
fn the_wider_look_takes_the_nearest_likeness_not_the_best_far_off() {
    // The robot's run: its head's top edge, slightly redrawn, matches at 0.003 six pixels
    // from the prediction; the like edge of its visor matches better, 0.0015, 46 px away.
    let predicted = Vec2::new(100.0, 50.0);
    let near = (106, 50);
    let visor = (100, 96);
    let cost = |near_cost: f32| {
        move |c: (i32, i32), _bound: f32| match c {
            c if c == near => near_cost,
            c if c == visor => 0.0015,
            _ => 1.0,
        }
    };
    let found = nearest_likeness(HIDDEN, predicted, 48, 0.004, None, cost(0.003));
    assert_eq!(found, Some((0.003, near)));
    // Without a near likeness the far one is the joint (a sudden move), and nothing under
    // the limit is no find at all (the joint is hidden).
    assert_eq!(
        nearest_likeness(HIDDEN, predicted, 48, 0.004, None, cost(0.02)),
        Some((0.0015, visor))
    );
    assert_eq!(
        nearest_likeness(HIDDEN, predicted, 48, 0.001, None, cost(0.02)),
        None
    );
    // Nothing past the wider disc is looked at.
    assert_eq!(
        nearest_likeness(HIDDEN, predicted, 40, 0.004, None, cost(0.02)),
        None
    );
    // The first look's match, 1.5 times worse than usual beside the prediction, stands
    // against the better one 46 px off, whose pull is worth more than the difference; one
    // as good 10 px off beats it.
    let first = Some((0.02, (101, 50)));
    assert_eq!(
        nearest_likeness(HIDDEN, predicted, 48, 0.03, first, cost(1.0)),
        None
    );
    let close = |c: (i32, i32), _bound: f32| if c == (100, 60) { 0.0015 } else { 1.0 };
    assert_eq!(
        nearest_likeness(HIDDEN, predicted, 48, 0.03, first, close),
        Some((0.0015, (100, 60)))
    );
}

#[test]
fn the_wider_look_does_not_swing_a_bone_past_its_strips_sweep() {
    // A root (red) and a child (green), joined by a grey bar 40 px long. From frame 1 the
    // child's colours change (a poor match where it is) and a like part (the child as it
    // was, a stub of bar on its left) stands 40 px above the root: 57 px from the child,
    // inside the wider look, on the bone's length but 90° round from it.
    let (root, child, like) = (
        Vec2::new(60.0, 100.0),
        Vec2::new(100.0, 100.0),
        Vec2::new(60.0, 60.0),
    );
    let frame = |changed: bool| {
        RgbaImage::from_fn(180, 160, |x, y| {
            let p = Vec2::new(x as f32, y as f32);
            let disc = |c: Vec2, colour: [u8; 3]| {
                let d = p.distance(c);
                (d < 5.0)
                    .then_some(colour)
                    .or((d < 7.0).then_some([30, 30, 30]))
            };
            let bar =
                |a: Vec2, b: Vec2| p.y >= a.y - 3.0 && p.y <= a.y + 3.0 && p.x >= a.x && p.x <= b.x;
            let green = if changed {
                [200, 200, 60]
            } else {
                [40, 200, 60]
            };
            let c = disc(root, [220, 40, 40])
                .or(disc(child, green))
                .or(changed.then(|| disc(like, [40, 200, 60])).flatten())
                .or(
                    (bar(root, child) || (changed && bar(like - Vec2::new(20.0, 0.0), like)))
                        .then_some([130, 130, 130]),
                )
                .unwrap_or([240, 232, 216]);
            image::Rgba([c[0], c[1], c[2], 255])
        })
    };
    let frames = [frame(false), frame(true), frame(true)];
    let t = track(&frames, &squares(&[root, child], &[[0, 1]]), robust(32)).unwrap();
    for f in &t.frames[1..] {
        let found = Vec2::new(f.joints[1][0], f.joints[1][1]);
        assert!(found.distance(child) < 3.0, "the child went to {found}");
    }
}

#[test]
fn a_joint_nothing_places_moves_with_its_parent_on_a_falling_figure() {
    // A red disc atop a wide plain blue band, and a joint 40 px down inside the band: its
    // strip and its rectangle are plain (it fits anywhere up and down the band), so only its
    // parent and its bone place it. The figure falls 6 px a frame.
    let fall = 6.0;
    let frame = |t: usize| {
        let top = Vec2::new(80.0, 30.0 + fall * t as f32);
        RgbaImage::from_fn(160, 260, |x, y| {
            let p = Vec2::new(x as f32, y as f32);
            let d = p.distance(top);
            let c = if d < 5.0 {
                [220, 40, 40]
            } else if d < 7.0 {
                [30, 30, 30]
            } else if (p.x - top.x).abs() < 34.0 && p.y > top.y && p.y < top.y + 140.0 {
                [60, 90, 200]
            } else {
                [240, 232, 216]
            };
            image::Rgba([c[0], c[1], c[2], 255])
        })
    };
    let frames: Vec<RgbaImage> = (0..12).map(frame).collect();
    let init = squares(&[Vec2::new(80.0, 30.0), Vec2::new(80.0, 70.0)], &[[0, 1]]);
    let t = track(&frames, &init, robust(24)).unwrap();
    for (k, f) in t.frames.iter().enumerate() {
        let truth = Vec2::new(80.0, 70.0 + fall * k as f32);
        let found = Vec2::new(f.joints[1][0], f.joints[1][1]);
        assert!(
            found.distance(truth) < 2.0,
            "frame {k}: {found}, not {truth}"
        );
    }
}

/// A neck (red) with a body below it ending in a hip (blue) and a round head above it (skin,
/// outlined, with a dark crown at its top, the joint), standing still; and where a head that
/// left the top of the picture came back: its bone tilted by 0.6 rad and a fifth short, 30 px
/// from the crown, past the search radius and the strip's sweep.
struct Standing {
    neck: Vec2,
    head: Vec2,
    hip: Vec2,
    crown: Vec2,
    lost: Vec2,
}

impl Standing {
    fn new() -> Self {
        let neck = Vec2::new(100.0, 120.0);
        Standing {
            neck,
            head: neck - Vec2::new(0.0, 28.0),
            hip: neck + Vec2::new(0.0, 60.0),
            crown: neck - Vec2::new(0.0, 50.0),
            lost: neck + Vec2::from_angle(-std::f32::consts::FRAC_PI_2 - 0.6) * 40.0,
        }
    }

    /// The colour at `p`, with the head or (`whole` false) without it.
    fn colour(&self, p: Vec2, whole: bool) -> [u8; 3] {
        let h = p.distance(self.head);
        if whole && h < 20.0 && p.y < self.head.y - 12.0 {
            [90, 60, 30]
        } else if whole && h < 20.0 {
            [245, 205, 170]
        } else if whole && h < 22.0 {
            [30, 30, 30]
        } else if p.distance(self.neck) < 6.0 {
            [220, 40, 40]
        } else if p.distance(self.hip) < 6.0 {
            [40, 60, 220]
        } else if (p.x - 100.0).abs() < 5.0 && p.y > self.head.y && p.y < self.hip.y {
            [120, 120, 120]
        } else {
            [240, 232, 216]
        }
    }

    /// The whole figure, or the head out of the picture with the crown's look where the
    /// lost bone ends (as a visor's edge looked like the head's top).
    fn image(&self, whole: bool) -> RgbaImage {
        RgbaImage::from_fn(200, 220, |x, y| {
            let p = Vec2::new(x as f32, y as f32);
            let d = p - self.lost;
            let c = if !whole && d.x.abs() <= 9.0 && d.y.abs() <= 9.0 {
                self.colour(self.crown + d, true)
            } else {
                self.colour(p, whole)
            };
            image::Rgba([c[0], c[1], c[2], 255])
        })
    }

    /// A tracker that has followed the standing figure for three frames.
    fn tracked(&self) -> JointTracker {
        let img = self.image(true);
        let init = squares(&[self.neck, self.crown, self.hip], &[[0, 1], [0, 2]]);
        let joints: Vec<[f32; 2]> = init.rects.iter().map(|q| [q.x, q.y]).collect();
        let mut tracker = JointTracker::resume(&img, &init, &joints, robust(24)).unwrap();
        for _ in 0..3 {
            tracker.step(&img);
        }
        tracker
    }

    /// Puts the head's bone where it was lost.
    fn lose(&self, tracker: &mut JointTracker) {
        tracker.joints[1].history = vec![self.lost; 3];
        tracker.joints[1].last_rel = self.lost - self.neck;
        tracker.joints[1].last.0 = self.lost;
    }
}

#[test]
fn a_bone_that_has_lost_its_angle_and_length_is_found_again_by_its_strip() {
    let figure = Standing::new();
    let mut tracker = figure.tracked();
    figure.lose(&mut tracker);
    let f = tracker.step(&figure.image(true));
    let found = Vec2::new(f.joints[1][0], f.joints[1][1]);
    let crown = figure.crown;
    assert!(found.distance(crown) < 2.0, "{found}, not {crown}");
}

#[test]
fn a_strip_lost_for_several_frames_is_still_sought_when_its_limb_is_back() {
    // While the head is out of the picture the joint is matched at the crown's look where
    // the lost bone ends (and, once that fits far worse than the crown did, held there at
    // its bone's predicted length, which draws back towards the first length: up to 5 px
    // out), while its strip fits nowhere; then the whole head is back.
    let figure = Standing::new();
    let (whole, gone) = (figure.image(true), figure.image(false));
    let mut tracker = figure.tracked();
    figure.lose(&mut tracker);
    let usual = tracker.joints[1].strip_typical;
    for _ in 0..8 {
        let f = tracker.step(&gone);
        let at = Vec2::new(f.joints[1][0], f.joints[1][1]);
        assert!(
            at.distance(figure.lost) < 6.0,
            "{at}: the joint left the lost bone's end"
        );
    }
    // Its strip's usual fit is still the limb's, so the strip is sought all round as soon
    // as the head is back, and the joint found there.
    assert!(
        tracker.joints[1].strip_typical < 2.0 * usual,
        "{} from {usual}",
        tracker.joints[1].strip_typical
    );
    let f = tracker.step(&whole);
    let found = Vec2::new(f.joints[1][0], f.joints[1][1]);
    let crown = figure.crown;
    assert!(found.distance(crown) < 6.0, "{found}, not {crown}");
}

#[test]
fn both_modes_follow_a_swinging_arm_and_robust_is_within_a_pixel_or_two() {
    let (frames, truth) = swinging_arm(30);
    let init = arm_init(&truth[0]);
    for mode in [Mode::Paper, Mode::Robust] {
        let t = track(
            &frames,
            &init,
            TrackParams {
                radius: 16,
                mode,
                ..TrackParams::default()
            },
        )
        .unwrap();
        assert_eq!(t.frames.len(), 30);
        let e = errors(&t, &truth);
        let mean = e.iter().sum::<f32>() / e.len() as f32;
        let worst = e.iter().copied().fold(0.0, f32::max);
        if mode == Mode::Robust {
            assert!(
                mean < 1.5 && worst < 4.0,
                "{mode:?}: mean {mean}, worst {worst}"
            );
            let least = t
                .frames
                .iter()
                .flat_map(|f| f.confidence.iter().copied())
                .fold(1.0f32, f32::min);
            eprintln!("robust: mean {mean} worst {worst} least confidence {least}");
            assert!(least > 0.2, "{least}");
        } else {
            eprintln!("paper: mean {mean} worst {worst}");
            assert!(mean < 4.0, "{mode:?}: mean {mean}, worst {worst}");
        }
    }
}

/// A plain arm (one grey, outlined, no marks at its joints) over a plain backdrop, its upper
/// arm swinging up at 12° a frame for 8 frames and back down, the forearm bending as it goes:
/// the elbow moves 12 px a frame and turns back at 24 px from where constant motion puts it,
/// the hand up to 20 px a frame.
fn plain_arm_turning_back() -> (Vec<RgbaImage>, Vec<[Vec2; 3]>) {
    let shoulder = Vec2::new(70.0, 130.0);
    let mut frames = Vec::new();
    let mut truth = Vec::new();
    for t in 0..17 {
        let up = 8.0 - (t as f32 - 8.0).abs();
        let a1 = -0.3 - up * 12f32.to_radians();
        let elbow = shoulder + Vec2::from_angle(a1) * 60.0;
        let hand = elbow + Vec2::from_angle(a1 + 0.6 - up * 0.05) * 50.0;
        let img = RgbaImage::from_fn(220, 200, |x, y| {
            let p = Vec2::new(x as f32, y as f32);
            let d = [(shoulder, elbow), (elbow, hand)]
                .iter()
                .map(|&(a, b)| segment_distance(p, a, b))
                .fold(f32::INFINITY, f32::min);
            if d < 7.0 {
                image::Rgba([150, 150, 150, 255])
            } else if d < 9.0 {
                image::Rgba([40, 40, 40, 255])
            } else {
                image::Rgba([240, 236, 225, 255])
            }
        });
        frames.push(img);
        truth.push([shoulder, elbow, hand]);
    }
    (frames, truth)
}

#[test]
fn robust_mode_follows_a_plain_arm_that_swings_fast_and_turns_back() {
    let (frames, truth) = plain_arm_turning_back();
    let init = arm_init(&truth[0]);
    let t = track(&frames, &init, TrackParams::default()).unwrap();
    let mut e = errors(&t, &truth);
    e.sort_by(f32::total_cmp);
    let mean = e.iter().sum::<f32>() / e.len() as f32;
    let p95 = e[e.len() * 95 / 100];
    eprintln!("plain arm turning back: mean {mean:.2} px, p95 {p95:.2} px");
    assert!(mean <= 3.0 && p95 <= 8.0, "mean {mean}, p95 {p95}");
}

/// A figure standing still over a plain backdrop: a blue shirt from the neck down to the
/// pelvis, dark shorts below it with the hip inside them (a short bone from the pelvis that
/// no strip can read, its square at the shirt's hem), a thigh on to the knee; from frame 4 to
/// 16 a skin-coloured hand rests over the hip's square, covering its outer half. Joints: neck,
/// pelvis, hip, knee.
fn hand_over_the_hip() -> (Vec<RgbaImage>, [Vec2; 4]) {
    let (neck, pelvis) = (Vec2::new(100.0, 40.0), Vec2::new(100.0, 130.0));
    let hip = pelvis + Vec2::new(-14.0, 6.0);
    let knee = hip + Vec2::new(-6.0, 60.0);
    let frames = (0..20)
        .map(|t| {
            RgbaImage::from_fn(200, 220, |x, y| {
                let p = Vec2::new(x as f32, y as f32);
                let hand = (4..=16).contains(&t) && p.distance(hip + Vec2::new(-8.0, 0.0)) < 9.0;
                let body = (p.x - 100.0).abs() < 30.0 && (neck.y..hip.y + 10.0).contains(&p.y);
                let thigh = segment_distance(p, hip, knee) < 10.0;
                let c = if hand {
                    [245, 205, 170]
                } else if body && p.y < pelvis.y {
                    [70, 120, 210]
                } else if body || thigh {
                    [60, 60, 90]
                } else {
                    [240, 232, 216]
                };
                image::Rgba([c[0], c[1], c[2], 255])
            })
        })
        .collect();
    (frames, [neck, pelvis, hip, knee])
}

#[test]
fn a_hip_partly_covered_by_a_hand_keeps_its_place_by_its_parent() {
    // What shows of the hip's square under the hand fits best off the hip; with nothing but
    // its template to place it, the hip is kept where its bone from the pelvis puts it.
    let (frames, truth) = hand_over_the_hip();
    let init = squares(&truth, &[[0, 1], [1, 2], [2, 3]]);
    let t = track(&frames, &init, TrackParams::default()).unwrap();
    let worst = t
        .frames
        .iter()
        .map(|f| Vec2::new(f.joints[2][0], f.joints[2][1]).distance(truth[2]))
        .fold(0.0, f32::max);
    assert!(worst < 2.0, "the hip strayed {worst} px");
}

/// A leg over a plain backdrop: a plain grey thigh from the hip down to the knee, a plain blue
/// shin, outlined, turning a little, and a plain brown shoe past its end; over 12 frames the
/// shin is seen shortened from 60 px to 40 and back (a squat seen from the front), the shoe
/// unchanged. Joints: hip, knee, ankle.
fn shortening_shin() -> (Vec<RgbaImage>, Vec<[Vec2; 3]>) {
    let hip = Vec2::new(100.0, 30.0);
    let knee = hip + Vec2::new(0.0, 60.0);
    let mut frames = Vec::new();
    let mut truth = Vec::new();
    for t in 0..13 {
        let shin = 60.0 - 20.0 * (1.0 - (t as f32 - 6.0).abs() / 6.0);
        let dir = Vec2::from_angle(std::f32::consts::FRAC_PI_2 + 0.02 * t as f32);
        let ankle = knee + dir * shin;
        frames.push(RgbaImage::from_fn(200, 200, |x, y| {
            let p = Vec2::new(x as f32, y as f32);
            let (thigh, leg, shoe) = (
                segment_distance(p, hip, knee),
                segment_distance(p, knee, ankle),
                segment_distance(p, ankle, ankle + dir * 14.0 + dir.perp() * 10.0),
            );
            let c = if shoe < 9.0 {
                [120, 70, 40]
            } else if leg < 8.0 {
                [60, 70, 140]
            } else if thigh < 9.0 {
                [130, 130, 130]
            } else if shoe < 10.0 || leg < 9.0 || thigh < 10.0 {
                [20, 20, 20]
            } else {
                [240, 232, 216]
            };
            image::Rgba([c[0], c[1], c[2], 255])
        }));
        truth.push([hip, knee, ankle]);
    }
    (frames, truth)
}

#[test]
fn robust_mode_follows_a_shin_seen_shortened_into_its_shoe() {
    // The ankle's square is half shin, half shoe: it fits all over the plain shoe, and the
    // strip of plain shin lines up at any length, so only how the limb ends tells where the
    // ankle is (the bone kept its length before, and the ankle went 8 px down the shoe).
    let (frames, truth) = shortening_shin();
    let init = arm_init(&truth[0]);
    let t = track(&frames, &init, TrackParams::default()).unwrap();
    let worst = t
        .frames
        .iter()
        .zip(&truth)
        .map(|(f, g)| Vec2::new(f.joints[2][0], f.joints[2][1]).distance(g[2]))
        .fold(0.0, f32::max);
    assert!(worst < 3.0, "the ankle strayed {worst} px");
}

#[test]
fn robust_mode_follows_the_arm_through_a_zoom() {
    // The camera closes in: every frame of the swinging arm magnified about (100, 80), from
    // 1× to 1.4×, so the discs, bars and bones all grow.
    let (base, truth) = swinging_arm(30);
    let centre = Vec2::new(100.0, 80.0);
    let zoom = |t: usize| 1.0 + 0.4 * t as f32 / 29.0;
    let frames: Vec<RgbaImage> = base
        .iter()
        .enumerate()
        .map(|(t, img)| {
            RgbaImage::from_fn(img.width(), img.height(), |x, y| {
                let p = centre + (Vec2::new(x as f32, y as f32) - centre) / zoom(t);
                let (px, py) = (p.x.round() as i32, p.y.round() as i32);
                *img.get_pixel(
                    px.clamp(0, img.width() as i32 - 1) as u32,
                    py.clamp(0, img.height() as i32 - 1) as u32,
                )
            })
        })
        .collect();
    let truth: Vec<[Vec2; 3]> = truth
        .iter()
        .enumerate()
        .map(|(t, j)| j.map(|p| centre + (p - centre) * zoom(t)))
        .collect();
    let init = arm_init(&truth[0]);
    let t = track(&frames, &init, TrackParams::default()).unwrap();
    let mut e = errors(&t, &truth);
    e.sort_by(f32::total_cmp);
    let mean = e.iter().sum::<f32>() / e.len() as f32;
    let p95 = e[e.len() * 95 / 100];
    eprintln!("zoom: mean {mean} p95 {p95}");
    assert!(mean <= 3.0 && p95 <= 8.0, "mean {mean}, p95 {p95}");
}

#[test]
fn a_correction_becomes_the_reference_and_tracking_recovers_from_it() {
    // The arm jumps 30 px left at frame 15, beyond even the second look (twice the radius).
    let (mut frames, mut truth) = swinging_arm(30);
    for t in 15..30 {
        let old = frames[t].clone();
        frames[t] = RgbaImage::from_fn(old.width(), old.height(), |x, y| {
            *old.get_pixel((x + 30).min(old.width() - 1), y)
        });
        for p in &mut truth[t] {
            p.x -= 30.0;
        }
    }
    let init = arm_init(&truth[0]);
    let params = TrackParams {
        radius: 12,
        ..TrackParams::default()
    };
    let lost = track(&frames, &init, params).unwrap();
    let after = |t: &Track| {
        let e = errors(
            &Track {
                frames: t.frames[16..].to_vec(),
                backdrop: None,
            },
            &truth[16..],
        );
        e.iter().sum::<f32>() / e.len() as f32
    };
    assert!(after(&lost) > 10.0, "{}", after(&lost));
    let fixed: Vec<[f32; 2]> = truth[15].iter().map(|p| [p.x, p.y]).collect();
    let mended = track_from(&frames, &init, &lost, 15, &fixed, params).unwrap();
    assert_eq!(mended.frames.len(), 30);
    assert_eq!(mended.frames[..15], lost.frames[..15]);
    assert_eq!(mended.frames[15].joints, fixed);
    assert!(after(&mended) < 2.0, "{}", after(&mended));
    // A correction outside the picture or past the end is refused.
    assert!(track_from(&frames, &init, &lost, 30, &fixed, params).is_err());
    let outside = vec![[-5.0, 3.0]; 3];
    assert!(track_from(&frames, &init, &lost, 4, &outside, params).is_err());
    let mut broken = init.clone();
    broken.bones.push([1, 7]);
    assert!(track_from(&frames, &broken, &lost, 4, &fixed, params).is_err());
}

#[test]
fn bad_rectangles_radii_and_frames_are_refused() {
    let (frames, truth) = swinging_arm(3);
    let mut init = arm_init(&truth[0]);
    assert!(track(
        &frames,
        &init,
        TrackParams {
            radius: 0,
            mode: Mode::Paper,
            ..TrackParams::default()
        }
    )
    .is_err());
    init.rects[0].x = -40.0;
    assert!(track(&frames, &init, TrackParams::default()).is_err());
    let mut init = arm_init(&truth[0]);
    init.bones.push([0, 9]);
    assert!(track(&frames, &init, TrackParams::default()).is_err());
    let mut init = arm_init(&truth[0]);
    init.rects[1] = init.rects[0];
    assert!(track(&frames, &init, TrackParams::default()).is_err());
    assert!(track(&[], &arm_init(&truth[0]), TrackParams::default()).is_err());
    // Found by fuzz/ (track): resuming from a correction with a rectangle 7e12 pixels tall grew
    // its template past i32 in every mode; it is refused like a bad first rectangle.
    let mut init = arm_init(&truth[0]);
    init.rects[0].h = 7.0e12;
    let joints: Vec<[f32; 2]> = truth[1].iter().map(|p| [p.x, p.y]).collect();
    for mode in [Mode::Paper, Mode::Robust, Mode::Figure] {
        let params = TrackParams {
            mode,
            ..TrackParams::default()
        };
        let Err(e) = Tracker::resume(&frames, 1, &init, &joints, params) else {
            panic!("a 7e12-pixel rectangle was taken ({mode:?})")
        };
        assert!(e.to_string().contains("sides of 3 to"), "{e}");
    }
}
