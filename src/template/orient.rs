//! §3.1 A photo stands as it was taken: its EXIF orientation applied to the decoded picture.
//!
//! The quarter turns copy the picture in square tiles, so both the rows read and the rows written
//! stay in cache; a pixel-by-pixel turn of a 12-megapixel photo jumps a whole row between writes.

use image::metadata::Orientation;
use image::{DynamicImage, RgbaImage};

/// Side of the square tiles a quarter turn copies at a time.
const TILE: usize = 32;

/// The decoded picture as RGBA, turned and flipped as `o` says (the same result as `image`'s
/// `apply_orientation` then `to_rgba8`). An RGB photo that needs a quarter turn is turned and
/// given its alpha in the same pass.
pub fn orient(img: DynamicImage, o: Orientation) -> RgbaImage {
    use Orientation::*;
    let (w, h) = (img.width() as usize, img.height() as usize);
    let transposing = matches!(o, Rotate90 | Rotate270 | Rotate90FlipH | Rotate270FlipH);
    let (src, channels) = match img {
        DynamicImage::ImageRgb8(rgb) if transposing => (rgb.into_raw(), 3),
        other => (other.into_rgba8().into_raw(), 4),
    };
    // For the transposing cases, the source pixel of destination pixel (x, y); the destination is
    // h wide and w high.
    let source: fn(usize, usize, usize, usize) -> (usize, usize) = match o {
        NoTransforms => return rgba(w, h, src),
        Rotate180 => {
            let mut img = rgba(w, h, src);
            image::imageops::rotate180_in_place(&mut img);
            return img;
        }
        FlipHorizontal => {
            let mut img = rgba(w, h, src);
            image::imageops::flip_horizontal_in_place(&mut img);
            return img;
        }
        FlipVertical => {
            let mut img = rgba(w, h, src);
            image::imageops::flip_vertical_in_place(&mut img);
            return img;
        }
        Rotate90 => |x, y, _w, h| (y, h - 1 - x),
        Rotate270 => |x, y, w, _h| (w - 1 - y, x),
        Rotate90FlipH => |x, y, _w, _h| (y, x),
        Rotate270FlipH => |x, y, w, h| (w - 1 - y, h - 1 - x),
    };
    let (dw, dh) = (h, w);
    let mut dst = vec![255u8; dw * dh * 4];
    for ty in (0..dh).step_by(TILE) {
        for tx in (0..dw).step_by(TILE) {
            for y in ty..(ty + TILE).min(dh) {
                for x in tx..(tx + TILE).min(dw) {
                    let (sx, sy) = source(x, y, w, h);
                    let (d, s) = (4 * (y * dw + x), channels * (sy * w + sx));
                    dst[d..d + channels].copy_from_slice(&src[s..s + channels]);
                }
            }
        }
    }
    rgba(dw, dh, dst)
}

/// An RGBA picture of `w` × `h` from its bytes (which the callers size exactly).
fn rgba(w: usize, h: usize, bytes: Vec<u8>) -> RgbaImage {
    RgbaImage::from_raw(w as u32, h as u32, bytes).unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Rgba;

    #[test]
    fn every_orientation_matches_the_image_crates() {
        use Orientation::*;
        // Odd sizes and more than one tile, so edges and tile seams are both crossed.
        let img = RgbaImage::from_fn(77, 45, |x, y| {
            Rgba([x as u8, y as u8, (x * 3 + y * 7) as u8, 255])
        });
        let rgb = DynamicImage::ImageRgba8(img.clone()).to_rgb8();
        for o in [
            NoTransforms,
            Rotate90,
            Rotate180,
            Rotate270,
            FlipHorizontal,
            FlipVertical,
            Rotate90FlipH,
            Rotate270FlipH,
        ] {
            let mut theirs = DynamicImage::ImageRgba8(img.clone());
            theirs.apply_orientation(o);
            let theirs = theirs.to_rgba8();
            assert_eq!(
                orient(DynamicImage::ImageRgba8(img.clone()), o),
                theirs,
                "{o:?}"
            );
            assert_eq!(
                orient(DynamicImage::ImageRgb8(rgb.clone()), o),
                theirs,
                "{o:?} from RGB"
            );
        }
    }
}
