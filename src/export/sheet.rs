//! A sprite sheet: every frame in a grid on one PNG, and its atlas in the TexturePacker "hash"
//! form that Phaser and PixiJS load as it is, with each frame's `duration` and the animation's
//! `frameTags` as Aseprite writes them.

use super::{same_size, ExportError};
use image::RgbaImage;
use serde_json::{json, Map, Value};

/// The sheet and its atlas (JSON text). `image` is the sheet's file name, as the atlas refers to
/// it; `frame_ms` each frame's duration.
pub fn sprite_sheet(
    frames: &[RgbaImage],
    image: &str,
    frame_ms: u32,
) -> Result<(RgbaImage, String), ExportError> {
    let (w, h) = same_size(frames)?;
    let n = frames.len() as u32;
    // Near square: as many columns as make the sheet about as wide as it is tall.
    let columns = ((f64::from(n) * f64::from(h) / f64::from(w)).sqrt().ceil() as u32).clamp(1, n);
    let rows = n.div_ceil(columns);
    let (sw, sh) = (columns * w, rows * h);
    if sw > super::MAX_SIDE * 4 || sh > super::MAX_SIDE * 4 {
        return Err(ExportError::BadSize(format!(
            "a {sw}×{sh} sheet is too large; export fewer or smaller frames"
        )));
    }
    let mut sheet = RgbaImage::new(sw, sh);
    let mut atlas = Map::new();
    for (k, f) in frames.iter().enumerate() {
        let k = k as u32;
        let (x, y) = ((k % columns) * w, (k / columns) * h);
        image::imageops::replace(&mut sheet, f, i64::from(x), i64::from(y));
        atlas.insert(
            frame_name(k),
            json!({
                "frame": {"x": x, "y": y, "w": w, "h": h},
                "rotated": false,
                "trimmed": false,
                "spriteSourceSize": {"x": 0, "y": 0, "w": w, "h": h},
                "sourceSize": {"w": w, "h": h},
                "duration": frame_ms,
            }),
        );
    }
    let doc = json!({
        "frames": Value::Object(atlas),
        "meta": {
            "app": "skelanim",
            "version": env!("CARGO_PKG_VERSION"),
            "image": image,
            "format": "RGBA8888",
            "size": {"w": sw, "h": sh},
            "scale": "1",
            "frameTags": [{"name": "animation", "from": 0, "to": n - 1, "direction": "forward"}],
        },
    });
    let text =
        serde_json::to_string_pretty(&doc).map_err(|e| ExportError::Encode(e.to_string()))?;
    Ok((sheet, text))
}

/// The name of frame `k` in atlases and archives.
pub fn frame_name(k: u32) -> String {
    format!("frame_{k:04}.png")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_atlas_matches_the_sheet_and_names_every_frame() {
        let frames: Vec<RgbaImage> = (0..7)
            .map(|k| RgbaImage::from_pixel(30, 20, image::Rgba([k * 30, 0, 0, 255])))
            .collect();
        let (sheet, text) = sprite_sheet(&frames, "walk.png", 83).unwrap();
        let atlas: Value = serde_json::from_str(&text).unwrap();
        let meta = &atlas["meta"];
        assert_eq!(meta["image"], "walk.png");
        assert_eq!(meta["size"]["w"], sheet.width());
        assert_eq!(meta["size"]["h"], sheet.height());
        assert_eq!(meta["frameTags"][0]["to"], 6);
        let list = atlas["frames"].as_object().unwrap();
        assert_eq!(list.len(), 7);
        for k in 0..7u32 {
            let f = &list[&frame_name(k)];
            let (x, y) = (
                f["frame"]["x"].as_u64().unwrap() as u32,
                f["frame"]["y"].as_u64().unwrap() as u32,
            );
            assert!(x + 30 <= sheet.width() && y + 20 <= sheet.height());
            assert_eq!(f["duration"], 83);
            assert_eq!(sheet.get_pixel(x + 5, y + 5)[0], k as u8 * 30);
        }
    }
}
