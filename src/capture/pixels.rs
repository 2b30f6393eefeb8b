//! §4.1 Reading a frame's colours for the tracker's templates: at a whole pixel (clamped to the
//! picture, so a template reaching past the edge repeats it) or between pixels.

use glam::Vec2;
use image::RgbaImage;

/// The RGB colour at pixel `(x, y)`, the nearest edge pixel outside the picture.
pub(crate) fn at(img: &RgbaImage, x: i32, y: i32) -> [f32; 3] {
    let x = x.clamp(0, img.width() as i32 - 1) as u32;
    let y = y.clamp(0, img.height() as i32 - 1) as u32;
    let p = img.get_pixel(x, y).0;
    [f32::from(p[0]), f32::from(p[1]), f32::from(p[2])]
}

/// The RGB colour at `q`, bilinear between the four pixels around it.
pub(crate) fn between(img: &RgbaImage, q: Vec2) -> [f32; 3] {
    let (x0, y0) = (q.x.floor(), q.y.floor());
    let (fx, fy) = (q.x - x0, q.y - y0);
    let (x0, y0) = (x0 as i32, y0 as i32);
    let [a, b, c, d] = [
        at(img, x0, y0),
        at(img, x0 + 1, y0),
        at(img, x0, y0 + 1),
        at(img, x0 + 1, y0 + 1),
    ];
    [0, 1, 2].map(|k| {
        (a[k] * (1.0 - fx) + b[k] * fx) * (1.0 - fy) + (c[k] * (1.0 - fx) + d[k] * fx) * fy
    })
}

/// How much `colours` spread about their mean: the RMS over the three channels, each colour
/// weighted by `weight` (all alike where it is empty). A plain patch spreads little.
pub(crate) fn spread(colours: &[[f32; 3]], weight: &[f32]) -> f32 {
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
