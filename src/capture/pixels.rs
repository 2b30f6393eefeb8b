//! §4.1 Reading a frame's colours for the tracker's templates: at a whole pixel (clamped to the
//! picture, so a template reaching past the edge repeats it) or between pixels.

use glam::Vec2;
use image::RgbaImage;

/// The RGB colour at pixel `(x, y)`, the nearest edge pixel outside the picture.
pub(crate) fn at(img: &RgbaImage, x: i32, y: i32) -> [f32; 3] {
    let x = x.clamp(0, img.width() as i32 - 1) as usize;
    let y = y.clamp(0, img.height() as i32 - 1) as usize;
    rgb(img.as_raw(), (y * img.width() as usize + x) * 4)
}

fn rgb(raw: &[u8], i: usize) -> [f32; 3] {
    [
        f32::from(raw[i]),
        f32::from(raw[i + 1]),
        f32::from(raw[i + 2]),
    ]
}

/// The whole number at or below `v` (for `v` within `i32`'s range; what `f32::floor` gives, but
/// without a library call on targets without a rounding instruction: the tracker's strips and
/// turned templates read a few hundred thousand of these a frame).
fn floor(v: f32) -> i32 {
    let t = v as i32;
    if (t as f32) > v {
        t.saturating_sub(1)
    } else {
        t
    }
}

/// The RGB colour at `q`, bilinear between the four pixels around it.
pub(crate) fn between(img: &RgbaImage, q: Vec2) -> [f32; 3] {
    let (x0, y0) = (floor(q.x), floor(q.y));
    let (fx, fy) = (q.x - x0 as f32, q.y - y0 as f32);
    let (w, h) = (img.width() as i32, img.height() as i32);
    let [a, b, c, d] = if x0 >= 0 && y0 >= 0 && x0 < w - 1 && y0 < h - 1 {
        // All four inside: read them straight from the buffer.
        let raw = img.as_raw();
        let i = (y0 as usize * w as usize + x0 as usize) * 4;
        let below = i + w as usize * 4;
        [
            rgb(raw, i),
            rgb(raw, i + 4),
            rgb(raw, below),
            rgb(raw, below + 4),
        ]
    } else {
        [
            at(img, x0, y0),
            at(img, x0.saturating_add(1), y0),
            at(img, x0, y0.saturating_add(1)),
            at(img, x0.saturating_add(1), y0.saturating_add(1)),
        ]
    };
    let blend = |k: usize| {
        (a[k] * (1.0 - fx) + b[k] * fx) * (1.0 - fy) + (c[k] * (1.0 - fx) + d[k] * fx) * fy
    };
    // Written out rather than `[0, 1, 2].map`, which was not inlined here: a call per read, and
    // the tracker reads a few hundred thousand of these a frame.
    [blend(0), blend(1), blend(2)]
}

/// How much `colours` spread about their mean: the RMS over the first three channels, each
/// colour weighted by `weight` (all alike where it is empty). A plain patch spreads little.
pub(crate) fn spread<const N: usize>(colours: &[[f32; N]], weight: &[f32]) -> f32 {
    let w = |k: usize| weight.get(k).copied().unwrap_or(1.0);
    let total: f32 = (0..colours.len()).map(w).sum();
    if total <= 0.0 {
        return 0.0;
    }
    let mut mean = [0.0f32; 3];
    for (k, c) in colours.iter().enumerate() {
        for (m, v) in mean.iter_mut().zip(c) {
            *m += w(k) * v / total;
        }
    }
    let var: f32 = colours
        .iter()
        .enumerate()
        .map(|(k, c)| w(k) * (0..3).map(|i| (c[i] - mean[i]).powi(2)).sum::<f32>())
        .sum();
    (var / (3.0 * total)).sqrt()
}

/// The sub-pixel offset of a minimum `z` between its neighbours `m` and `p` (a parabola's vertex).
pub(crate) fn parabola(m: Option<f32>, z: f32, p: Option<f32>) -> f32 {
    match (m, p) {
        (Some(m), Some(p)) if m + p - 2.0 * z > 1e-9 => {
            (0.5 * (m - p) / (m + p - 2.0 * z)).clamp(-0.5, 0.5)
        }
        _ => 0.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn between_blends_the_four_pixels_around_and_repeats_the_edge_outside() {
        let img = RgbaImage::from_fn(7, 5, |x, y| {
            image::Rgba([(x * 30) as u8, (y * 50) as u8, (x * y * 7) as u8, 255])
        });
        // The blend written out with the library's floor and clamped reads, at points inside,
        // on the last row and column, outside on every side, and on whole pixels.
        let clamped = |x: f32, y: f32| {
            let p = img
                .get_pixel(x.clamp(0.0, 6.0) as u32, y.clamp(0.0, 4.0) as u32)
                .0;
            [f32::from(p[0]), f32::from(p[1]), f32::from(p[2])]
        };
        for (x, y) in [
            (2.25, 1.5),
            (5.9, 3.99),
            (6.0, 4.0),
            (6.5, 2.0),
            (-0.75, 1.25),
            (3.0, -2.5),
            (-3.2, 7.7),
            (0.0, 0.0),
            (4.0, 2.0),
        ] {
            let (x0, y0) = (f32::floor(x), f32::floor(y));
            let (fx, fy) = (x - x0, y - y0);
            let [a, b, c, d] = [
                clamped(x0, y0),
                clamped(x0 + 1.0, y0),
                clamped(x0, y0 + 1.0),
                clamped(x0 + 1.0, y0 + 1.0),
            ];
            let want = [0, 1, 2].map(|k| {
                (a[k] * (1.0 - fx) + b[k] * fx) * (1.0 - fy) + (c[k] * (1.0 - fx) + d[k] * fx) * fy
            });
            let got = between(&img, Vec2::new(x, y));
            for k in 0..3 {
                assert!(
                    (got[k] - want[k]).abs() < 1e-3,
                    "({x}, {y}): {got:?} {want:?}"
                );
            }
        }
        // Far off the picture and NaN: the edge and NaN, never a panic.
        assert!(between(&img, Vec2::new(3e9, -3e9))
            .iter()
            .all(|v| v.is_finite()));
        assert!(between(&img, Vec2::NAN).iter().all(|v| v.is_nan()));
    }
}
