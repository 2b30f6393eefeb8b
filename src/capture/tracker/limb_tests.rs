//! §4.1 The limb strips and ends on drawn parts whose angles and lengths are known.

use super::*;

fn limb_cut(img: &RgbaImage, parent: Vec2, joint: Vec2, across: f32) -> Option<Limb> {
    Limb::cut(img, parent, joint, across, LimbParams::default())
}

fn tip_cut(img: &RgbaImage, parent: Vec2, joint: Vec2, across: f32) -> Option<Tip> {
    Tip::cut(img, parent, joint, across, LimbParams::default())
}

/// A part `half` px either side of the line from `start` along `dir` for `length` px,
/// coloured by `fill` at each distance along it, on white.
fn part(
    start: Vec2,
    dir: Vec2,
    (length, half): (f32, f32),
    fill: impl Fn(f32) -> [u8; 3],
) -> RgbaImage {
    RgbaImage::from_fn(140, 140, |x, y| {
        let d = Vec2::new(x as f32, y as f32) - start;
        let (along, across) = (d.dot(dir), d.perp_dot(dir).abs());
        if (0.0..=length).contains(&along) && across <= half {
            let [r, g, b] = fill(along);
            image::Rgba([r, g, b, 255])
        } else {
            image::Rgba([255, 255, 255, 255])
        }
    })
}

/// A grey bar 12 px wide from (50, 60) at `angle`, 60 px long, on white.
fn bar(angle: f32) -> RgbaImage {
    part(
        Vec2::new(50.0, 60.0),
        Vec2::from_angle(angle),
        (60.0, 6.0),
        |_| [90, 90, 90],
    )
}

#[test]
fn finds_the_angle_of_a_plain_bar_that_turned_back() {
    let parent = Vec2::new(50.0, 60.0);
    let limb = limb_cut(
        &bar(0.2),
        parent,
        parent + Vec2::from_angle(0.2) * 55.0,
        10.0,
    )
    .expect("a long bone");
    // The bar turned back by 0.35 rad while the prediction went on by 0.2: the truth is
    // 0.55 rad (30 px at the joint) from the predicted angle, inside the span.
    let (found, _) = limb.best_angle(&bar(-0.15), parent, 0.4, 55.0, 0.7, 1.0 / 65025.0);
    assert!((found + 0.15).abs() < 0.03, "found {found}");
}

/// A grey box 40 px wide and 80 px tall standing on (70, 120) and turned by `angle` from
/// upright, with a dark band across it (a visor), on white.
fn head(angle: f32) -> RgbaImage {
    let up = Vec2::from_angle(-std::f32::consts::FRAC_PI_2 + angle);
    part(Vec2::new(70.0, 120.0), up, (80.0, 20.0), |along| {
        if (50.0..=60.0).contains(&along) {
            [30, 30, 60]
        } else {
            [150, 150, 150]
        }
    })
}

#[test]
fn a_strip_inside_a_wide_part_widens_past_its_outline_and_finds_its_turn() {
    let parent = Vec2::new(70.0, 120.0);
    let top = parent + Vec2::new(0.0, -78.0);
    // Cut ±7 px wide, the strip is not plain (it crosses the band) but lies inside the box.
    assert!(!Limb::cut_at(&head(0.0), parent, top, 7.0, LimbParams::default()).edges_off_middle());
    let limb = limb_cut(&head(0.0), parent, top, 7.0).expect("a long bone");
    assert!(limb.edges_off_middle());
    let widest = limb.at.iter().map(|a| a.1.abs()).fold(0.0, f32::max);
    assert!(widest > 20.0, "{widest}");
    // Turned by 0.12 rad (9 px at the top), from a prediction of no turn.
    let upright = -std::f32::consts::FRAC_PI_2;
    let (found, _) = limb.best_angle(&head(0.12), parent, upright, 78.0, 0.4, 1.0 / 65025.0);
    assert!(
        (found - upright - 0.12).abs() < 0.03,
        "found {}",
        found - upright
    );
}

#[test]
fn refuses_bones_too_short_or_strips_too_thin() {
    let img = bar(0.0);
    let p = Vec2::new(50.0, 60.0);
    assert!(limb_cut(&img, p, p + Vec2::new(4.0, 0.0), 10.0).is_none());
    assert!(limb_cut(&img, p, p + Vec2::new(40.0, 0.0), f32::NAN).is_none());
    assert!(limb_cut(&img, p, p + Vec2::new(40.0, 0.0), 0.0).is_none());
}

#[test]
fn a_short_bone_inside_a_part_whose_strip_meets_one_outline_gets_no_strip() {
    // A hip 30 px into a wide orange torso, near its bottom edge with a purple leg below: the
    // strip, widened to half the bone's length, takes in the edge and the leg on one side
    // only, so what it lines up by is the leg's, not the bone's.
    let img = RgbaImage::from_fn(200, 200, |_, y| match y {
        0..=111 => image::Rgba([230, 130, 40, 255]),
        112..=114 => image::Rgba([30, 30, 40, 255]),
        _ => image::Rgba([120, 70, 160, 255]),
    });
    let (pelvis, hip) = (Vec2::new(100.0, 98.0), Vec2::new(72.0, 106.0));
    assert!(limb_cut(&img, pelvis, hip, 6.0).is_none());
    // The same bone along a limb with its outline on both sides does get one.
    let limb = RgbaImage::from_fn(200, 200, |_, y| match y {
        95..=109 => image::Rgba([230, 130, 40, 255]),
        92..=94 | 110..=112 => image::Rgba([30, 30, 40, 255]),
        _ => image::Rgba([255, 255, 255, 255]),
    });
    let (a, b) = (Vec2::new(100.0, 102.0), Vec2::new(70.0, 102.0));
    assert!(limb_cut(&limb, a, b, 6.0).is_some());
}

/// A blue shin 12 px wide from (20, 60) along x, `shin` px long, into a brown shoe 30 px
/// long, on white.
fn leg(shin: f32) -> RgbaImage {
    part(
        Vec2::new(20.0, 60.0),
        Vec2::X,
        (shin + 30.0, 6.0),
        |along| {
            if along < shin {
                [60, 70, 120]
            } else {
                [120, 70, 40]
            }
        },
    )
}

#[test]
fn a_limb_end_finds_the_bone_shortened_where_its_colour_gives_way() {
    let parent = Vec2::new(20.0, 60.0);
    let tip = tip_cut(&leg(70.0), parent, parent + Vec2::new(70.0, 0.0), 3.0)
        .expect("the shin gives way to the shoe");
    // Seen end on, the shin is 58 px long; predicted at 66, the end is found where it is.
    let (length, fit, there) = tip.best_length(&leg(58.0), parent, Vec2::X, 66.0, 1.0 / 65025.0);
    assert!((length - 58.0).abs() < 1.0, "length {length}");
    assert!(fit < 0.2 * there, "{fit} vs {there}");
    // A plain bar has no end to read a length from.
    let start = Vec2::new(50.0, 60.0);
    assert!(tip_cut(&bar(0.0), start, start + Vec2::new(40.0, 0.0), 3.0).is_none());
}

/// An outlined blue shin from the knee at (60, 20) at `angle`, `shin` px long, into a brown
/// shoe that reaches out 24 px to the left of its end, on cream.
fn shin_into_shoe(angle: f32, shin: f32) -> RgbaImage {
    let knee = Vec2::new(60.0, 20.0);
    let dir = Vec2::from_angle(angle);
    let ankle = knee + dir * shin;
    RgbaImage::from_fn(140, 140, |x, y| {
        let p = Vec2::new(x as f32, y as f32);
        let d = p - knee;
        let (along, across) = (d.dot(dir), d.perp_dot(dir).abs());
        let in_shoe =
            (p.y - ankle.y - 6.0).abs() <= 9.0 && (ankle.x - 24.0..=ankle.x + 9.0).contains(&p.x);
        let c = if in_shoe {
            [120, 70, 40]
        } else if (0.0..=shin).contains(&along) && across <= 6.0 {
            [60, 70, 140]
        } else if (0.0..=shin).contains(&along) && across <= 8.0 {
            [20, 20, 20]
        } else {
            [240, 232, 216]
        };
        image::Rgba([c[0], c[1], c[2], 255])
    })
}

#[test]
fn a_shin_seen_shortened_is_laid_by_its_strip_and_end_together() {
    use std::f32::consts::FRAC_PI_2;
    let knee = Vec2::new(60.0, 20.0);
    let w_a = 1.0 / 65025.0;
    let rest = shin_into_shoe(FRAC_PI_2 + 0.15, 70.0);
    let ankle = knee + Vec2::from_angle(FRAC_PI_2 + 0.15) * 70.0;
    let limb = limb_cut(&rest, knee, ankle, 6.0).expect("an outlined shin");
    let tip = tip_cut(&rest, knee, ankle, 3.0).expect("the shin gives way to the shoe");
    // Seen end on the shin is 50 px long and has turned back to upright; predicted as it was.
    let now = shin_into_shoe(FRAC_PI_2, 50.0);
    let predicted = (FRAC_PI_2 + 0.15, 64.0, 0.4);
    let laid = lay_leaf(&limb, &tip, &now, knee, predicted, (35.0, 90.0), w_a, 1.0)
        .expect("some pair fits");
    assert!(
        (laid.angle - FRAC_PI_2).abs() < 0.04,
        "angle {}",
        laid.angle
    );
    assert!((laid.length - 50.0).abs() <= 2.0, "length {}", laid.length);
    // Nothing fits below a limit of no cost at all.
    assert!(lay_leaf(&limb, &tip, &now, knee, predicted, (35.0, 90.0), w_a, 0.0).is_none());
}
