//! §3.1 The picture at its working size: the mask, the silhouette, the mesh and the curve
//! skeleton of a big photo are found on a copy whose long side is at most [`WORK_SIDE`], and
//! the model is scaled back to the picture's own pixels, so a 48-megapixel phone photo costs
//! what a 2-megapixel one does. The texture is not touched: it keeps the picture's resolution.

use image::RgbaImage;
use std::borrow::Cow;

/// Long side of the working copy, in pixels: enough to hold a child's pencil line (about three
/// working pixels wide in a phone photo of an A4 sheet) and small enough for the page to build
/// the model in well under a second.
pub const WORK_SIDE: u32 = 1400;

/// The picture at its working size and the scale from picture to working pixels (1 when the
/// picture is small enough already, and then it is not copied).
pub fn working(img: &RgbaImage) -> (Cow<'_, RgbaImage>, f64) {
    working_at(img, WORK_SIDE)
}

/// The picture shrunk to a long side of at most `side` pixels, and the scale (as [`working`]).
pub fn working_at(img: &RgbaImage, side: u32) -> (Cow<'_, RgbaImage>, f64) {
    let (w, h) = img.dimensions();
    let long = w.max(h);
    if long <= side.max(1) {
        return (Cow::Borrowed(img), 1.0);
    }
    let s = f64::from(side.max(1)) / f64::from(long);
    let ww = ((f64::from(w) * s).round() as u32).max(1);
    let wh = ((f64::from(h) * s).round() as u32).max(1);
    // An area average: each working pixel is the mean of the picture pixels it covers, so a thin
    // dark line stays darker than the paper instead of falling between samples.
    let small = image::imageops::thumbnail(img, ww, wh);
    let scale = f64::from(ww) / f64::from(w);
    (Cow::Owned(small), scale)
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Rgba;

    #[test]
    fn small_pictures_are_used_as_they_are() {
        let img = RgbaImage::new(WORK_SIDE, 300);
        let (w, s) = working(&img);
        assert!(matches!(w, Cow::Borrowed(_)));
        assert_eq!(s, 1.0);
    }

    #[test]
    fn big_pictures_shrink_to_the_working_side_and_keep_thin_lines() {
        // 5600 × 4200 with a line 4 pixels wide: at a quarter of the size it is one pixel, and
        // an area average keeps it dark where point sampling could miss it.
        let img = RgbaImage::from_fn(5600, 4200, |x, _| {
            if (2000..2004).contains(&x) {
                Rgba([20, 20, 20, 255])
            } else {
                Rgba([240, 240, 240, 255])
            }
        });
        let (w, s) = working(&img);
        assert_eq!(w.dimensions(), (1400, 1050));
        assert!((s - 0.25).abs() < 1e-9);
        let darkest = (0..1400)
            .map(|x| w.get_pixel(x, 500)[0])
            .min()
            .unwrap_or(255);
        assert!(darkest < 140, "{darkest}");
    }
}
