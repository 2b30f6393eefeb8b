//! §4.1 The figure tracker on drawn figures whose true joints are known.

use super::*;
use crate::capture::tracker::tests::{errors, squares};
use crate::capture::tracker::{track, Mode, TrackParams};
use crate::capture::Track;
use crate::geom::segment_distance_f32;

/// A capsule from `a` to `b`, `r` wide each side, of `colour`, shaded across like a tube.
struct Capsule {
    a: Vec2,
    b: Vec2,
    r: f32,
    colour: [f32; 3],
}

/// The capsules drawn back to front over a backdrop.
fn draw(w: u32, h: u32, backdrop: [u8; 3], capsules: &[Capsule]) -> RgbaImage {
    RgbaImage::from_fn(w, h, |x, y| {
        let p = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
        let mut c = backdrop.map(f32::from);
        for k in capsules {
            let d = segment_distance_f32(p, k.a, k.b);
            if d < k.r {
                let shade = 0.8 + 0.2 * (1.0 - d / k.r);
                c = k.colour.map(|v| v * shade);
            }
        }
        let [r, g, b] = c.map(|v| v.clamp(0.0, 255.0) as u8);
        image::Rgba([r, g, b, 255])
    })
}

fn figure_mode() -> TrackParams {
    TrackParams {
        mode: Mode::Figure,
        ..TrackParams::default()
    }
}

fn mean(track: &Track, truth: &[Vec<Vec2>]) -> f32 {
    let e = errors(track, truth);
    e.iter().sum::<f32>() / e.len().max(1) as f32
}

fn worst(track: &Track, truth: &[Vec<Vec2>]) -> f32 {
    errors(track, truth).into_iter().fold(0.0, f32::max)
}

/// A red body `body` wide each side and a blue two-bone arm, drawn at `joints` (neck, pelvis,
/// elbow, hand) over a pale backdrop, the arm `behind` the body or in front of it.
fn body_and_arm(joints: &[Vec2], body: f32, behind: bool) -> RgbaImage {
    let [neck, pelvis, elbow, hand] = [joints[0], joints[1], joints[2], joints[3]];
    let torso = Capsule {
        a: neck,
        b: pelvis,
        r: body,
        colour: [200.0, 60.0, 60.0],
    };
    let arm = |a, b, r| Capsule {
        a,
        b,
        r,
        colour: [60.0, 60.0, 210.0],
    };
    let caps = if behind {
        [arm(neck, elbow, 6.0), arm(elbow, hand, 5.0), torso]
    } else {
        [torso, arm(neck, elbow, 6.0), arm(elbow, hand, 5.0)]
    };
    draw(220, 200, [230, 230, 200], &caps)
}

/// A body and a two-bone arm swinging in front of it, `turn` radians a frame.
fn swinging(n: usize, turn: f32) -> (Vec<RgbaImage>, Vec<Vec<Vec2>>) {
    let mut frames = Vec::new();
    let mut truth = Vec::new();
    for t in 0..n {
        let neck = Vec2::new(100.0 + t as f32, 50.0);
        let pelvis = neck + Vec2::new(0.0, 70.0);
        let a = 0.3 + turn * t as f32;
        let elbow = neck + Vec2::new(a.sin(), a.cos()) * 40.0;
        let hand = elbow + Vec2::new((a * 1.5).sin(), (a * 1.5).cos()) * 35.0;
        let joints = vec![neck, pelvis, elbow, hand];
        frames.push(body_and_arm(&joints, 16.0, false));
        truth.push(joints);
    }
    (frames, truth)
}

#[test]
fn a_swinging_arm_in_front_of_a_body_is_followed_within_a_pixel_or_two() {
    let (frames, truth) = swinging(20, 0.12);
    let init = squares(&truth[0], &[[0, 1], [0, 2], [2, 3]]);
    let t = track(&frames, &init, figure_mode()).unwrap();
    let e = worst(&t, &truth);
    assert!(e < 2.5, "worst error {e}");
}

/// A body and two legs alike in colour, seen from the side, swinging past each other (the near
/// leg in front), the figure drifting: `n` frames and the true joints (neck, pelvis, then each
/// leg's hip, knee and ankle).
fn scissors(n: usize) -> (Vec<RgbaImage>, Vec<Vec<Vec2>>) {
    let mut frames = Vec::new();
    let mut truth = Vec::new();
    let leg = [70.0, 140.0, 60.0];
    for t in 0..n {
        let neck = Vec2::new(90.0 + 1.5 * t as f32, 40.0);
        let pelvis = neck + Vec2::new(0.0, 80.0);
        let swing = 0.5 * (t as f32 * 0.35).sin();
        let mut joints = vec![neck, pelvis];
        let mut caps = vec![Capsule {
            a: neck,
            b: pelvis,
            r: 18.0,
            colour: [200.0, 120.0, 40.0],
        }];
        let mut legs = Vec::new();
        for side in [1.0f32, -1.0] {
            let hip = pelvis + Vec2::new(3.0 * side, 0.0);
            let a = swing * side;
            let knee = hip + Vec2::new(a.sin(), a.cos()) * 45.0;
            let b = a - 0.3 * (1.0 - side * (t as f32 * 0.35).cos()).max(0.0);
            let ankle = knee + Vec2::new(b.sin(), b.cos()) * 40.0;
            joints.extend([hip, knee, ankle]);
            legs.push([
                Capsule {
                    a: hip,
                    b: knee,
                    r: 8.0,
                    colour: leg,
                },
                Capsule {
                    a: knee,
                    b: ankle,
                    r: 7.0,
                    colour: leg,
                },
            ]);
        }
        // The far leg behind the body, the near one in front.
        let [near, far] = [legs.remove(0), legs.remove(0)];
        let mut drawn: Vec<Capsule> = far.into_iter().collect();
        drawn.append(&mut caps);
        drawn.extend(near);
        frames.push(draw(240, 230, [235, 235, 245], &drawn));
        truth.push(joints);
    }
    (frames, truth)
}

const LEG_BONES: [[usize; 2]; 7] = [[0, 1], [1, 2], [2, 3], [3, 4], [1, 5], [5, 6], [6, 7]];

#[test]
fn two_alike_legs_that_cross_keep_their_sides() {
    let (frames, truth) = scissors(30);
    let init = squares(&truth[0], &LEG_BONES);
    let t = track(&frames, &init, figure_mode()).unwrap();
    for (f, (got, want)) in t.frames.iter().zip(&truth).enumerate() {
        let at = |j: usize| Vec2::new(got.joints[j][0], got.joints[j][1]);
        // Apart, each ankle and knee is nearer its own place than the other leg's.
        for (a, b) in [(3, 6), (4, 7)] {
            if want[a].distance(want[b]) > 12.0 {
                assert!(
                    at(a).distance(want[a]) < at(a).distance(want[b]),
                    "frame {f}: joint {a} on the other leg"
                );
                assert!(
                    at(b).distance(want[b]) < at(b).distance(want[a]),
                    "frame {f}: joint {b} on the other leg"
                );
            }
        }
    }
    // Where the legs cross, the knee behind is hidden and rides on its prediction.
    let (m, e) = (mean(&t, &truth), worst(&t, &truth));
    assert!(m < 3.0 && e < 12.0, "mean error {m}, worst {e}");
}

#[test]
fn where_two_alike_legs_overlap_their_joints_are_unsure() {
    let (frames, truth) = scissors(30);
    let init = squares(&truth[0], &LEG_BONES);
    let t = track(&frames, &init, figure_mode()).unwrap();
    let mut crossed = 0;
    for (got, want) in t.frames.iter().zip(&truth).skip(1) {
        if want[4].distance(want[7]) < 4.0 {
            crossed += 1;
            assert!(
                got.confidence[4] <= 0.35 && got.confidence[7] <= 0.35,
                "{:?}",
                got.confidence
            );
        }
    }
    assert!(crossed > 0);
}

/// A body and a two-bone arm hung from its neck: the arm out to the left, swung in behind the
/// body to its far side, held there hidden for some frames, and swung back out to the left in
/// two frames (the other way from where it was moving when it went out of sight).
fn hidden_and_back(n: usize) -> (Vec<RgbaImage>, Vec<Vec<Vec2>>) {
    let mut frames = Vec::new();
    let mut truth = Vec::new();
    for t in 0..n {
        let neck = Vec2::new(110.0, 50.0);
        let pelvis = neck + Vec2::new(0.0, 80.0);
        // Radians from straight down, towards +x: out at −1.3, behind the body within ±0.35.
        let tt = t as f32;
        let a = match t {
            0..=5 => -1.3 + 1.55 * tt / 6.0,
            6..=11 => 0.25,
            12 => -0.6,
            _ => -1.3,
        };
        let elbow = neck + Vec2::new(a.sin(), a.cos()) * 40.0;
        let hand = elbow + Vec2::new(a.sin(), a.cos()) * 32.0;
        let joints = vec![neck, pelvis, elbow, hand];
        frames.push(body_and_arm(&joints, 30.0, true));
        truth.push(joints);
    }
    (frames, truth)
}

#[test]
fn an_arm_hidden_behind_the_body_is_found_again_where_it_comes_out() {
    let (frames, truth) = hidden_and_back(24);
    let init = squares(&truth[0], &[[0, 1], [0, 2], [2, 3]]);
    let t = track(&frames, &init, figure_mode()).unwrap();
    // Once out again (frame 14 on), the arm is where it shows.
    for (f, (got, want)) in t.frames.iter().zip(&truth).enumerate().skip(14) {
        for j in [2, 3] {
            let e = Vec2::new(got.joints[j][0], got.joints[j][1]).distance(want[j]);
            assert!(e < 4.0, "frame {f}: joint {j} {e:.1} px off");
        }
    }
}

/// A body and a two-bone arm hung from its neck, behind the body with only its hand showing
/// past the body's edge, swung out to the other side in one frame at frame `out` (faster than
/// any limb is sought from where it was) and held there.
fn swung_out_from_behind(n: usize, out: usize) -> (Vec<RgbaImage>, Vec<Vec<Vec2>>) {
    let mut frames = Vec::new();
    let mut truth = Vec::new();
    for t in 0..n {
        let neck = Vec2::new(110.0 + t as f32, 50.0);
        let pelvis = neck + Vec2::new(0.0, 80.0);
        // Radians from straight down, towards +x.
        let a: f32 = if t < out { 0.45 } else { -1.35 };
        let elbow = neck + Vec2::new(a.sin(), a.cos()) * 40.0;
        let hand = elbow + Vec2::new((a * 1.2).sin(), (a * 1.2).cos()) * 34.0;
        let joints = vec![neck, pelvis, elbow, hand];
        frames.push(body_and_arm(&joints, 24.0, true));
        truth.push(joints);
    }
    (frames, truth)
}

#[test]
fn an_arm_left_behind_the_body_is_sought_again_where_its_pixels_are_unexplained() {
    let (frames, truth) = swung_out_from_behind(10, 3);
    let init = squares(&truth[0], &[[0, 1], [0, 2], [2, 3]]);
    let hand = |params: TrackParams| {
        let t = track(&frames, &init, params).unwrap();
        (4..10)
            .map(|f| {
                Vec2::new(t.frames[f].joints[3][0], t.frames[f].joints[3][1]).distance(truth[f][3])
            })
            .fold(0.0, f32::max)
    };
    let found = hand(figure_mode());
    assert!(found < 4.0, "the hand {found:.1} px off once out");
    // Without the second look (and the whole-clip pass) it stays behind the body, where it
    // costs nothing.
    let mut params = figure_mode();
    params.figure.recover = 0.0;
    params.figure.whole = 0;
    let left = hand(params);
    assert!(left > 20.0, "without it the hand is {left:.1} px off");
}

#[test]
fn the_whole_clip_pass_finds_an_arm_where_it_shows_that_the_frame_by_frame_fit_left_behind() {
    let (frames, truth) = swung_out_from_behind(10, 3);
    let init = squares(&truth[0], &[[0, 1], [0, 2], [2, 3]]);
    let hand = |whole: usize| {
        let mut params = figure_mode();
        // The second look off: frame by frame the hand is left behind the body.
        params.figure.recover = 0.0;
        params.figure.whole = whole;
        let t = track(&frames, &init, params).unwrap();
        (4..10)
            .map(|f| {
                Vec2::new(t.frames[f].joints[3][0], t.frames[f].joints[3][1]).distance(truth[f][3])
            })
            .fold(0.0, f32::max)
    };
    let left = hand(0);
    assert!(left > 20.0, "frame by frame the hand is {left:.1} px off");
    let found = hand(48);
    assert!(
        found < 4.0,
        "over the whole clip the hand is {found:.1} px off once out"
    );
}

#[test]
fn a_still_backdrop_is_taken_from_the_frames_and_a_plain_one_from_the_border() {
    let (mut frames, truth) = swinging(12, 0.1);
    let init = squares(&truth[0], &[[0, 1], [0, 2], [2, 3]]);
    let joints: Vec<[f32; 2]> = init.rects.iter().map(|r| [r.x, r.y]).collect();
    let plain = FigureTracker::new(&frames[0], &init, &joints, Params::default(), &frames).unwrap();
    assert_eq!(plain.backdrop(), BackdropSeen::Plain);
    // The same figure over a still, textured backdrop.
    for f in &mut frames {
        for (x, y, p) in f.enumerate_pixels_mut() {
            if p.0[..3] == [230, 230, 200] {
                let v = ((x * 7 + y * 13) % 40) as u8;
                p.0 = [150 + v, 180 - v, 120 + v / 2, 255];
            }
        }
    }
    let one = FigureTracker::new(&frames[0], &init, &joints, Params::default(), &frames[..1]);
    assert_eq!(one.unwrap().backdrop(), BackdropSeen::Unknown);
    let still = FigureTracker::new(&frames[0], &init, &joints, Params::default(), &frames);
    assert_eq!(still.unwrap().backdrop(), BackdropSeen::Still);
    let t = track(&frames, &init, figure_mode()).unwrap();
    let e = worst(&t, &truth);
    assert!(e < 4.0, "worst error {e}");
}

#[test]
fn settings_are_set_by_name_and_bad_ones_refused() {
    let mut p = Params::default();
    p.set("pull=0.25").unwrap();
    assert_eq!(p.pull, 0.25);
    p.set(" sweeps = 3 ").unwrap();
    assert_eq!(p.sweeps, 3);
    for bad in ["pull", "pull=x", "nothing=1", "pull=NaN", "pull=-1"] {
        assert!(p.set(bad).is_err(), "{bad}");
    }
    // Settings at odds with each other still track.
    for odd in ["narrowest=20", "widest=1", "cap=0", "spacing=0", "sweeps=0"] {
        p.set(odd).unwrap();
    }
    let (frames, truth) = swinging(4, 0.1);
    let init = squares(&truth[0], &[[0, 1], [0, 2], [2, 3]]);
    let params = TrackParams {
        figure: p,
        ..figure_mode()
    };
    assert_eq!(track(&frames, &init, params).unwrap().frames.len(), 4);
}
/// A clip written by `examples/clips.rs` at `base` (its path without `.gif`): its frames, its
/// init rectangles and its truth, and the figure tracker started on the rectangles' centres.
fn generated_clip(
    base: &str,
) -> (
    Vec<RgbaImage>,
    serde_json::Value,
    Result<FigureTracker, crate::capture::CaptureError>,
) {
    let frames =
        crate::capture::frames::decode(&std::fs::read(format!("{base}.gif")).unwrap()).unwrap();
    let init: Init =
        serde_json::from_str(&std::fs::read_to_string(format!("{base}.init.json")).unwrap())
            .unwrap();
    let truth: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(format!("{base}.truth.json")).unwrap())
            .unwrap();
    let joints: Vec<[f32; 2]> = init.rects.iter().map(|r| [r.x, r.y]).collect();
    let tracker = FigureTracker::new(
        &frames.images[0],
        &init,
        &joints,
        Params::default(),
        &frames.images,
    );
    (frames.images, truth, tracker)
}

/// A diagnostic, not a check: the figure cut from a generated clip, then each frame's cost as
/// tracked against its cost at the true joints, and each joint's error.
/// `CLIP=DIR/NAME UPTO=10 cargo test --release --lib trace_a_clip -- --ignored --nocapture`
/// (the clips from `cargo run --release --example clips -- DIR`).
#[test]
#[ignore]
fn trace_a_clip() {
    let base = std::env::var("CLIP").unwrap();
    let (images, truth, tracker) = generated_clip(&base);
    let tpose = |f: usize| -> Vec<Vec2> {
        truth["frames"][f]["joints"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| Vec2::new(p[0].as_f64().unwrap() as f32, p[1].as_f64().unwrap() as f32))
            .collect()
    };
    let mut t = tracker.unwrap();
    let f = &t.figure;
    eprintln!(
        "body {} depth {:?} unseen {:?} backdrop {:?} torso hw {:.1}",
        f.body,
        f.depth,
        f.unseen,
        t.backdrop(),
        f.layers[0].half_width
    );
    for (k, l) in f.layers.iter().enumerate() {
        let w: f32 = l.samples.iter().map(|s| s.weight.max(0.0)).sum();
        eprintln!(
            "layer {k} {}->{} chain {} hw {:.1} n {} w {:.1} fixed {:?}",
            l.from,
            l.to,
            l.chain,
            l.half_width,
            l.samples.len(),
            w,
            f.fixed[l.to]
        );
    }
    let upto: usize = std::env::var("UPTO").map_or(5, |v| v.parse().unwrap());
    for (n, img) in images.iter().enumerate().take(upto + 1).skip(1) {
        let out = t.step(img);
        let pose: Vec<Vec2> = out.joints.iter().map(|p| Vec2::new(p[0], p[1])).collect();
        let truth = tpose(n);
        let total = |t: &mut FigureTracker, pose: &[Vec2]| {
            t.draw_others(
                img,
                pose,
                &[],
                (0, 0, img.width() as i32, img.height() as i32),
            );
            t.canvas.cost.iter().sum::<f32>()
        };
        let a = total(&mut t, &pose);
        let b = total(&mut t, &truth);
        let e: Vec<String> = pose
            .iter()
            .zip(&truth)
            .map(|(p, q)| format!("{:.0}", p.distance(*q)))
            .collect();
        eprintln!(
            "frame {n}: tracked {a:.3e} truth {b:.3e} errors {}",
            e.join(" ")
        );
    }
}

/// A diagnostic, not a check: each bone's half-width as the figure tracker reads it in the first
/// frame against the generator's, over every clip in `DIR`, by kind of bone.
/// `DIR=... cargo test --release --lib widths_against_the_generator -- --ignored --nocapture`
#[test]
#[ignore]
fn widths_against_the_generator() {
    let dir = std::env::var("DIR").unwrap();
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| {
            let n = e.unwrap().file_name().into_string().unwrap();
            n.strip_suffix(".gif").map(String::from)
        })
        .collect();
    names.sort();
    let mut err = std::collections::BTreeMap::<String, (f32, usize, usize)>::new();
    for name in names {
        let (_, truth, tracker) = generated_clip(&format!("{dir}/{name}"));
        let Ok(t) = tracker else { continue };
        let f = &t.figure;
        let mut line = format!(
            "{name:30} body {} unseen {:?}",
            f.body,
            f.unseen.iter().map(|&u| u as u8).collect::<Vec<_>>()
        );
        for w in truth["half_widths"].as_array().unwrap() {
            let a = w["bone"][0].as_u64().unwrap() as usize;
            let b = w["bone"][1].as_u64().unwrap() as usize;
            let hw = w["half_width"].as_f64().unwrap() as f32;
            let Some(l) = f.layers.iter().find(|l| l.from == a && l.to == b) else {
                continue;
            };
            let kind = match b {
                0 => "torso",
                2 => "head",
                4 | 7 => "upperarm",
                5 | 8 => "forearm",
                10 | 13 => "thigh",
                _ => "shin",
            };
            let e = l.half_width - hw;
            let entry = err.entry(kind.into()).or_default();
            entry.0 += e.abs();
            entry.1 += 1;
            entry.2 += usize::from(e.abs() > 3.0);
            line += &format!(" {b}:{e:+.0}");
        }
        eprintln!("{line}");
    }
    for (k, (s, n, bad)) in err {
        eprintln!(
            "{k:10} mean |err| {:.2} off by >3px {bad}/{n}",
            s / n as f32
        );
    }
}
