//! §4.1 on arbitrary rectangles, bones and frames: a short clip whose frames are drawn from the
//! input, tracked from any joint rectangles (off the picture, zero-sized, NaN, repeated, bones
//! that form cycles) in each mode, and resumed from any corrected joints, ends in a track or an
//! error, never a panic.
#![no_main]
use arbitrary::Arbitrary;
use image::{Rgba, RgbaImage};
use libfuzzer_sys::fuzz_target;
use skelanim::capture::tracker::{Mode, TrackParams, Tracker};
use skelanim::capture::{Init, Rect};

#[derive(Arbitrary, Debug)]
struct Input {
    mode: u8,
    radius: u8,
    rects: Vec<(f32, f32, f32, f32)>,
    bones: Vec<(u8, u8)>,
    /// Discs drawn on each frame: centre, radius, colour.
    frames: Vec<Vec<(u8, u8, u8, [u8; 3])>>,
    resume: Option<(u8, Vec<(f32, f32)>)>,
}

const SIDE: u32 = 48;

fn frame(discs: &[(u8, u8, u8, [u8; 3])]) -> RgbaImage {
    let mut img = RgbaImage::from_pixel(SIDE, SIDE, Rgba([230, 230, 230, 255]));
    for &(cx, cy, r, c) in discs.iter().take(8) {
        let (cx, cy, r) = (i32::from(cx % 48), i32::from(cy % 48), i32::from(r % 16));
        for y in (cy - r).max(0)..(cy + r + 1).min(SIDE as i32) {
            for x in (cx - r).max(0)..(cx + r + 1).min(SIDE as i32) {
                if (x - cx).pow(2) + (y - cy).pow(2) <= r * r {
                    img.put_pixel(x as u32, y as u32, Rgba([c[0], c[1], c[2], 255]));
                }
            }
        }
    }
    img
}

fuzz_target!(|input: Input| {
    let frames: Vec<RgbaImage> = input.frames.iter().take(6).map(|d| frame(d)).collect();
    let init = Init {
        rects: input
            .rects
            .iter()
            .take(16)
            .map(|&(x, y, w, h)| Rect { x, y, w, h })
            .collect(),
        bones: input
            .bones
            .iter()
            .take(20)
            .map(|&(a, b)| [usize::from(a % 20), usize::from(b % 20)])
            .collect(),
    };
    let params = TrackParams {
        radius: u32::from(input.radius % 40),
        mode: match input.mode % 3 {
            0 => Mode::Paper,
            1 => Mode::Robust,
            _ => Mode::Figure,
        },
        ..TrackParams::default()
    };
    let tracker = match &input.resume {
        Some((from, joints)) => {
            let joints: Vec<[f32; 2]> = joints.iter().map(|&(x, y)| [x, y]).collect();
            Tracker::resume(&frames, usize::from(*from % 6), &init, &joints, params)
        }
        None => Tracker::new(&frames, &init, params),
    };
    if let Ok(mut t) = tracker {
        for f in frames.iter().skip(1) {
            let _ = t.step(f);
        }
    }
});
