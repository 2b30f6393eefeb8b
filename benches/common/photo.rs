//! §3.1 A phone photo of a drawing on paper, made here so the benchmarks and the page's timing
//! script open the same picture: `cargo run --release --example phone_photo -- OUT.jpg`.

use image::{ImageEncoder, Rgb, RgbImage};

/// A 4000×3000 JPEG as a phone takes it on its side (EXIF orientation 6): a table around a sheet
/// of paper, lit unevenly, and a figure outlined in pencil on it.
pub fn phone_photo() -> Vec<u8> {
    let img = RgbImage::from_fn(4000, 3000, |x, y| {
        let (fx, fy) = (x as f32, y as f32);
        if !(400.0..3600.0).contains(&fx) || !(250.0..2750.0).contains(&fy) {
            return Rgb([95, 70, 45]);
        }
        let paper = 246.0 - 50.0 * (fx - 400.0) / 3200.0;
        // Head, body and four limbs lying along x (the photo is turned a quarter).
        let ring = |cx: f32, cy: f32, rx: f32, ry: f32| {
            let d = (((fx - cx) / rx).powi(2) + ((fy - cy) / ry).powi(2)).sqrt();
            (d - 1.0).abs() * rx.min(ry) < 5.0
        };
        let ink = ring(900.0, 1500.0, 260.0, 260.0)
            || ring(1700.0, 1500.0, 520.0, 330.0)
            || ring(1750.0, 900.0, 90.0, 420.0)
            || ring(1750.0, 2100.0, 90.0, 420.0)
            || ring(2700.0, 1250.0, 520.0, 100.0)
            || ring(2700.0, 1750.0, 520.0, 100.0);
        let v = if ink { paper * 0.4 } else { paper } as u8;
        Rgb([v, v, v.saturating_sub(6)])
    });
    let mut out = Vec::new();
    let mut enc = image::codecs::jpeg::JpegEncoder::new_with_quality(&mut out, 90);
    // A TIFF block with one tag: orientation (0x0112), a SHORT of value 6.
    let exif = b"MM\0\x2a\0\0\0\x08\0\x01\x01\x12\0\x03\0\0\0\x01\0\x06\0\0\0\0\0\0".to_vec();
    let _ = enc.set_exif_metadata(exif);
    let _ = enc.write_image(img.as_raw(), 4000, 3000, image::ExtendedColorType::Rgb8);
    out
}
