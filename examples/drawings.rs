//! §3.1 Photos and scans of drawings on paper, made here with their true masks, and how well the
//! automatic background finds each character (intersection over union with the true mask).
//!
//! Two sets drawn by two different hands, so the paper reading is judged on pictures it was not
//! tuned on: `tuned` (pencil and marker outlines of round-limbed figures, seeds 1–6) was looked at
//! while the thresholds were set; `heldout` (felt-tip figures with stick limbs, crayon fills,
//! animals, harder light, seeds 101–106) was made apart and only measured. Each set has phone
//! photos (a table around the sheet, light falling off, a shadow, an EXIF rotation) and scans.
//! Two sets of animals drawn at random (`other_animal`): `animals` (seeds 201, 203) showed the
//! sheet found as its hull and strokes closed along a scan's edge were needed, and was looked at
//! while fixing that; `animals-apart` (seeds 205–209) was made after the fix and only measured.
//!
//! `cargo run --release --example drawings [-- OUT_DIR]` writes the pictures and masks (default
//! `target/drawings`) and prints the IoU table.

use glam::Vec2;
use image::{ImageEncoder, Rgb, RgbImage, Rgba, RgbaImage};
use skelanim::geom::segment_distance_f32;
use skelanim::template::mask::{decode_image, foreground_with, Mask};
use skelanim::template::work::working;
use skelanim::template::MaskMode;
use std::path::{Path, PathBuf};

mod common;
use common::Rand;

/// One part of a figure: a disc, or a capsule (a limb with round ends).
#[derive(Clone, Copy)]
enum Part {
    Disc(Vec2, f32),
    Capsule(Vec2, Vec2, f32),
}

impl Part {
    fn sdf(&self, p: Vec2) -> f32 {
        match *self {
            Part::Disc(c, r) => p.distance(c) - r,
            Part::Capsule(a, b, r) => segment_distance_f32(p, a, b) - r,
        }
    }
}

/// A character as drawn: outlined parts (their union's outline is the stroke), stick limbs (one
/// stroke each) and a fill colour, in unit coordinates of the sheet (0..1 across, 0..1.4 down).
struct Figure {
    parts: Vec<Part>,
    sticks: Vec<(Vec2, Vec2)>,
    fill: Option<[u8; 3]>,
}

fn v(x: f32, y: f32) -> Vec2 {
    Vec2::new(x, y)
}

/// Round-limbed humanoid: head, body and capsule arms and legs, spread by `spread`.
fn humanoid(r: &mut Rand, sticks: bool) -> Figure {
    let s = r.range(0.8, 1.15);
    let cx = r.range(0.45, 0.55);
    let head = Part::Disc(v(cx, 0.33), 0.09 * s);
    let body = Part::Capsule(v(cx, 0.5), v(cx, 0.78), 0.1 * s);
    let arm = r.range(0.1, 0.25);
    let leg = r.range(0.05, 0.15);
    let limbs = [
        (v(cx - 0.08, 0.52), v(cx - 0.3, 0.52 + arm)),
        (
            v(cx + 0.08, 0.52),
            v(cx + 0.3, 0.52 + arm * r.range(-1.0, 1.0)),
        ),
        (v(cx - 0.05, 0.85), v(cx - 0.05 - leg, 1.15)),
        (v(cx + 0.05, 0.85), v(cx + 0.05 + leg, 1.15)),
    ];
    let mut parts = vec![head, body];
    let mut st = Vec::new();
    for (a, b) in limbs {
        if sticks {
            st.push((a, b));
        } else {
            parts.push(Part::Capsule(a, b, 0.035 * s));
        }
    }
    if sticks {
        // A neck stroke joins the head to the body.
        st.push((v(cx, 0.33 + 0.09 * s), v(cx, 0.42)));
    }
    Figure {
        parts,
        sticks: st,
        fill: None,
    }
}

/// A four-legged animal seen from the side: a long body, a head, four legs and a tail.
fn animal(r: &mut Rand) -> Figure {
    let y = r.range(0.6, 0.7);
    let parts = vec![
        Part::Capsule(v(0.3, y), v(0.7, y), 0.1),
        Part::Disc(v(0.8, y - 0.15), 0.08),
        Part::Capsule(v(0.72, y - 0.05), v(0.78, y - 0.12), 0.05),
        Part::Capsule(v(0.32, y + 0.05), v(0.3, y + 0.35), 0.035),
        Part::Capsule(v(0.42, y + 0.05), v(0.44, y + 0.35), 0.035),
        Part::Capsule(v(0.6, y + 0.05), v(0.58, y + 0.35), 0.035),
        Part::Capsule(v(0.68, y + 0.05), v(0.71, y + 0.35), 0.035),
        Part::Capsule(
            v(0.22, y - 0.03),
            v(0.1, y - 0.15 + r.range(0.0, 0.1)),
            0.02,
        ),
    ];
    Figure {
        parts,
        sticks: Vec::new(),
        fill: None,
    }
}

/// Another animal, for the animals' set: proportions drawn at random — a short or long body,
/// legs short (a cat) to long (a horse), a neck up to a big or small head, a tail up or down.
fn other_animal(r: &mut Rand) -> Figure {
    let y = r.range(0.5, 0.6);
    let (back, front) = (r.range(0.22, 0.32), r.range(0.62, 0.75));
    let body = r.range(0.07, 0.11);
    let leg = r.range(0.2, 0.34);
    let head = v(front + r.range(0.08, 0.14), y - r.range(0.12, 0.22));
    let mut parts = vec![
        Part::Capsule(v(back, y), v(front, y), body),
        Part::Disc(head, r.range(0.06, 0.09)),
        Part::Capsule(v(front - 0.02, y - 0.03), head, 0.04),
        Part::Capsule(
            v(back - 0.05, y - 0.02),
            v(back - r.range(0.1, 0.18), y - r.range(-0.1, 0.2)),
            0.022,
        ),
    ];
    for x in [back + 0.01, back + 0.1, front - 0.1, front - 0.01] {
        let foot = v(x + r.range(-0.03, 0.03), y + body * 0.5 + leg);
        parts.push(Part::Capsule(v(x, y + body * 0.5), foot, 0.032));
    }
    Figure {
        parts,
        sticks: Vec::new(),
        fill: None,
    }
}

/// How the drawing was made and photographed.
struct Shot {
    name: String,
    figure: Figure,
    /// Stroke width and darkness (0 black … 1 paper).
    stroke: f32,
    ink: f32,
    /// Gaps left in the outline: each an angle around the figure's centre (radians) and a length
    /// in strokes.
    gaps: Vec<(f32, f32)>,
    /// A photo (table, uneven light, shadow, sheet turned) or a scan (white all round).
    photo: bool,
    /// Light across the sheet, from full to this share; a shadow's strength.
    falloff: f32,
    shadow: f32,
    /// EXIF orientation written into the JPEG (1 upright, 6 turned a quarter).
    orientation: u16,
    size: (u32, u32),
}

fn union_sdf(f: &Figure, p: Vec2) -> f32 {
    f.parts.iter().map(|q| q.sdf(p)).fold(f32::MAX, f32::min)
}

/// The picture as the camera saw it (upright) and the true mask of the character.
fn render(shot: &Shot, seed: u64) -> (RgbImage, Mask) {
    let mut r = Rand(seed);
    let (w, h) = shot.size;
    let (wf, hf) = (w as f32, h as f32);
    // The sheet: a rectangle of aspect 1:1.4 filling most of the picture, turned a little.
    let turn: f32 = if shot.photo {
        r.range(-0.06, 0.06)
    } else {
        0.0
    };
    let sheet_h = if shot.photo {
        hf * r.range(0.78, 0.9)
    } else {
        hf * 1.2
    };
    let sheet_w = sheet_h / 1.4;
    let centre = v(wf * r.range(0.47, 0.53), hf * r.range(0.48, 0.52));
    let (sin, cos) = turn.sin_cos();
    // Picture pixel → sheet units (0..1 across, 0..1.4 down).
    let to_sheet = |p: Vec2| {
        let d = p - centre;
        let q = v(d.x * cos + d.y * sin, -d.x * sin + d.y * cos);
        v(q.x / sheet_w + 0.5, q.y / sheet_w + 0.7)
    };
    let unit = 1.0 / sheet_w;
    let stroke = shot.stroke * unit;
    let fig = &shot.figure;
    let gap_centre = v(0.5, 0.7);
    let gaps: Vec<(Vec2, f32)> = shot
        .gaps
        .iter()
        .map(|&(a, len)| {
            // The gap sits where a ray from the centre at angle `a` leaves the figure.
            let dir = Vec2::from_angle(a);
            let mut t = 0.0;
            while t < 1.0 && union_sdf(fig, gap_centre + dir * t) < 0.0 {
                t += 0.002;
            }
            (gap_centre + dir * t, len * stroke * 0.5)
        })
        .collect();
    let table = [
        r.range(70.0, 130.0),
        r.range(50.0, 90.0),
        r.range(30.0, 60.0),
    ];
    let shadow_at = v(r.range(0.0, 1.0), r.range(0.0, 1.4));
    let fill = fig.fill;
    let mut img = RgbImage::new(w, h);
    let mut truth = Mask::new(w as usize, h as usize);
    for y in 0..h {
        for x in 0..w {
            let p = to_sheet(v(x as f32 + 0.5, y as f32 + 0.5));
            let noise = (r.next() - 0.5) * 10.0;
            let on_sheet = (0.0..1.0).contains(&p.x) && (0.0..1.4).contains(&p.y);
            if !on_sheet {
                let grain = ((p.y * 90.0).sin() * 12.0) + noise;
                img.put_pixel(
                    x,
                    y,
                    Rgb(table.map(|c| (c + grain).clamp(0.0, 255.0) as u8)),
                );
                continue;
            }
            let light = 1.0
                - (1.0 - shot.falloff) * (p.x * 0.7 + p.y * 0.2)
                - shot.shadow * (-(p - shadow_at).length_squared() / 0.08).exp();
            let paper = [246.0, 243.0, 233.0].map(|c: f32| c * light);
            let d = union_sdf(fig, p);
            let stick = fig
                .sticks
                .iter()
                .map(|&(a, b)| segment_distance_f32(p, a, b))
                .fold(f32::MAX, f32::min);
            let in_gap = gaps.iter().any(|&(g, rad)| p.distance(g) < rad);
            let outline = d.abs() < stroke * 0.5 && !in_gap;
            let line = outline || stick < stroke * 0.5;
            if d < stroke * 0.5 || stick < stroke * 0.5 {
                truth.data[(y * w + x) as usize] = 1;
            }
            let mut c = paper;
            if let (Some(f), true) = (fill, d < 0.0) {
                // Crayon: the colour laid on in strokes, some paper showing through.
                let hatch = ((p.x + p.y) * 300.0).sin() > -0.6;
                if hatch {
                    c = [0, 1, 2].map(|k| paper[k] * 0.35 + f32::from(f[k]) * 0.65 * light);
                }
            }
            if line {
                c = paper.map(|v| v * shot.ink);
            }
            img.put_pixel(x, y, Rgb(c.map(|v| (v + noise).clamp(0.0, 255.0) as u8)));
        }
    }
    (img, truth)
}

/// A TIFF block holding one EXIF orientation tag, for the JPEG's APP1 segment.
fn exif_orientation(o: u16) -> Vec<u8> {
    let mut b = b"MM\0\x2a\0\0\0\x08".to_vec();
    b.extend_from_slice(&1u16.to_be_bytes());
    b.extend_from_slice(&0x0112u16.to_be_bytes());
    b.extend_from_slice(&3u16.to_be_bytes());
    b.extend_from_slice(&1u32.to_be_bytes());
    b.extend_from_slice(&o.to_be_bytes());
    b.extend_from_slice(&[0, 0, 0, 0, 0, 0]);
    b
}

/// The photo as a camera stores it: pixels turned against the orientation its EXIF gives.
fn jpeg(img: &RgbImage, orientation: u16) -> Result<Vec<u8>, Box<dyn std::error::Error>> {
    let stored = match orientation {
        // 6: the viewer turns the stored pixels a quarter clockwise, so they are stored turned
        // a quarter anticlockwise.
        6 => image::imageops::rotate270(img),
        8 => image::imageops::rotate90(img),
        3 => image::imageops::rotate180(img),
        _ => img.clone(),
    };
    let mut out = Vec::new();
    let mut enc = image::codecs::jpeg::JpegEncoder::new_with_quality(&mut out, 88);
    if orientation != 1 {
        enc.set_exif_metadata(exif_orientation(orientation))?;
    }
    enc.write_image(
        stored.as_raw(),
        stored.width(),
        stored.height(),
        image::ExtendedColorType::Rgb8,
    )?;
    Ok(out)
}

fn shots(set: &str) -> Vec<(Shot, u64)> {
    let seeds: Vec<u64> = match set {
        "tuned" => (1..=6).collect(),
        "animals" => vec![201, 203],
        "animals-apart" => (205..=209).collect(),
        "heldout-2" => (301..=306).collect(),
        _ => (101..=106).collect(),
    };
    seeds
        .into_iter()
        .map(|seed| {
            let mut r = Rand(seed * 7919);
            let k = seed % 6;
            let heldout = set != "tuned";
            let figure = if set.starts_with("animals") {
                other_animal(&mut r)
            } else if heldout && k == 4 {
                animal(&mut r)
            } else {
                let mut f = humanoid(&mut r, heldout && k % 2 == 1);
                if heldout && k % 3 == 0 {
                    f.fill = Some([220, 60, 40]);
                }
                if !heldout && k == 2 {
                    f.fill = Some([60, 120, 220]);
                }
                f
            };
            let photo = k != 5;
            let shot = Shot {
                name: format!("{set}-{seed}-{}", if photo { "photo" } else { "scan" }),
                figure,
                stroke: if heldout {
                    r.range(4.0, 9.0)
                } else {
                    r.range(3.0, 6.0)
                },
                ink: if heldout {
                    r.range(0.15, 0.35)
                } else {
                    r.range(0.3, 0.6)
                },
                gaps: (0..(k % 3))
                    .map(|_| (r.range(0.0, std::f32::consts::TAU), r.range(0.8, 1.6)))
                    .collect(),
                photo,
                falloff: if photo { r.range(0.6, 0.85) } else { 0.97 },
                shadow: if photo {
                    r.range(0.05, if heldout { 0.3 } else { 0.2 })
                } else {
                    0.0
                },
                orientation: if photo && seed % 2 == 0 { 6 } else { 1 },
                size: if photo { (2400, 1800) } else { (1700, 2200) },
            };
            (shot, seed)
        })
        .collect()
}

fn iou(a: &Mask, b: &Mask) -> f64 {
    let (mut both, mut any) = (0usize, 0usize);
    for (x, y) in a.data.iter().zip(&b.data) {
        both += usize::from(*x != 0 && *y != 0);
        any += usize::from(*x != 0 || *y != 0);
    }
    both as f64 / any.max(1) as f64
}

/// The true mask at the working size the analysis used, for a like-for-like comparison.
fn at_working_size(m: &Mask) -> Mask {
    let img = RgbaImage::from_fn(m.width as u32, m.height as u32, |x, y| {
        let on = m.data[y as usize * m.width + x as usize] != 0;
        Rgba(if on { [255; 4] } else { [0, 0, 0, 255] })
    });
    let (small, _) = working(&img);
    Mask {
        width: small.width() as usize,
        height: small.height() as usize,
        data: small.pixels().map(|p| u8::from(p[0] >= 128)).collect(),
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out: PathBuf = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("target/drawings"));
    std::fs::create_dir_all(&out)?;
    println!("| set | picture | mode | IoU |\n|---|---|---|---|");
    for set in ["tuned", "heldout", "heldout-2", "animals", "animals-apart"] {
        let mut sum = 0.0;
        let mut worst: f64 = 1.0;
        let list = shots(set);
        for (shot, seed) in &list {
            let (img, truth) = render(shot, *seed);
            let bytes = jpeg(&img, shot.orientation)?;
            std::fs::write(out.join(format!("{}.jpg", shot.name)), &bytes)?;
            let truth_png = RgbaImage::from_fn(truth.width as u32, truth.height as u32, |x, y| {
                let on = truth.data[y as usize * truth.width + x as usize] != 0;
                Rgba(if on { [255; 4] } else { [0, 0, 0, 255] })
            });
            truth_png.save(out.join(format!("{}.mask.png", shot.name)))?;
            // As the page and the CLI read it: EXIF turned, analysed at the working size.
            let picture = decode_image(&bytes)?;
            let (work, _) = working(&picture);
            let found = foreground_with(&work, MaskMode::Auto, 48.0);
            let (mode, score) = match found {
                Ok(r) => {
                    let mode = r.source.name();
                    let found =
                        RgbaImage::from_fn(r.mask.width as u32, r.mask.height as u32, |x, y| {
                            let on = r.mask.data[y as usize * r.mask.width + x as usize] != 0;
                            Rgba(if on { [255; 4] } else { [0, 0, 0, 255] })
                        });
                    found.save(out.join(format!("{}.found.png", shot.name)))?;
                    (mode, iou(&r.mask, &at_working_size(&truth)))
                }
                Err(_) => ("none", 0.0),
            };
            sum += score;
            worst = worst.min(score);
            println!("| {set} | {} | {mode} | {score:.3} |", shot.name);
        }
        println!(
            "| {set} | mean of {} | | {:.3} (worst {worst:.3}) |",
            list.len(),
            sum / list.len() as f64
        );
    }
    Ok(())
}
