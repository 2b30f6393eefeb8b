//! §3.5 A sprite sheet: every frame in a grid on one PNG, with an atlas that engines read as it
//! is. Frames are keyed "0", "1", … — the names Phaser's Aseprite loader looks tags up by and
//! that its and PixiJS's atlas loaders take as they are; a top-level `animations` lists the frames
//! in playback order (PixiJS builds animations only from it); `meta.frameTags` carries the
//! timeline's direction as Aseprite writes it; `meta.grid` gives the plain grid (frame size,
//! margin, spacing, columns, rows) for engines that slice by grid. Each frame sits in a ring of
//! padding, filled with its own edge pixels (extruded) so filtering never bleeds in a neighbour.

use super::encode::{Encoder, Output, Plan};
use super::png_rows::PngRows;
use super::timing::{durations, Playback};
use super::{same_size, ExportError};
use image::RgbaImage;
use serde::{Deserialize, Serialize};
use serde_json::{json, Map, Value};

/// The sheet's own export options.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SheetOptions {
    /// Pixels around each frame.
    pub padding: u32,
    /// Fill the padding with the frame's edge pixels, else leave it transparent.
    pub extrude: bool,
    /// Round the sheet's sides up to powers of two (older GPUs and some engines need it).
    pub pow2: bool,
}

impl Default for SheetOptions {
    fn default() -> Self {
        SheetOptions {
            padding: 2,
            extrude: true,
            pow2: false,
        }
    }
}

/// Most padding around a frame.
pub const MAX_PADDING: u32 = 64;
/// Largest side of a sheet: the texture limit of most GPUs an engine will load it on.
pub const MAX_SHEET_SIDE: u32 = 16_384;

impl SheetOptions {
    pub fn validate(&self) -> Result<(), ExportError> {
        if self.padding > MAX_PADDING {
            return Err(ExportError::BadSize(format!(
                "a sheet's padding is 0 to {MAX_PADDING} pixels, got {}",
                self.padding
            )));
        }
        Ok(())
    }
}

/// Where the frames go on a sheet.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Layout {
    pub columns: u32,
    pub rows: u32,
    /// A frame's size.
    pub cell: (u32, u32),
    pub padding: u32,
    /// The sheet's size.
    pub size: (u32, u32),
}

impl Layout {
    /// `n` frames of `cell` pixels in a grid about as wide as it is tall.
    pub fn new(n: u32, cell: (u32, u32), options: &SheetOptions) -> Result<Layout, ExportError> {
        options.validate()?;
        let n = n.max(1);
        let p = options.padding;
        let (sx, sy) = (cell.0 + 2 * p, cell.1 + 2 * p);
        let columns =
            ((f64::from(n) * f64::from(sy) / f64::from(sx)).sqrt().ceil() as u32).clamp(1, n);
        let rows = n.div_ceil(columns);
        let (mut w, mut h) = (
            u64::from(columns) * u64::from(sx),
            u64::from(rows) * u64::from(sy),
        );
        if options.pow2 {
            w = w.next_power_of_two();
            h = h.next_power_of_two();
        }
        let max = u64::from(MAX_SHEET_SIDE);
        if w > max || h > max {
            return Err(ExportError::BadSize(format!(
                "a {w}×{h} sheet is larger than GPUs load ({MAX_SHEET_SIDE} pixels a side); export fewer or smaller frames"
            )));
        }
        Ok(Layout {
            columns,
            rows,
            cell,
            padding: p,
            size: (w as u32, h as u32),
        })
    }

    /// The top-left corner of frame `k` (inside its padding).
    pub fn origin(&self, k: u32) -> (u32, u32) {
        let (sx, sy) = (
            self.cell.0 + 2 * self.padding,
            self.cell.1 + 2 * self.padding,
        );
        (
            (k % self.columns) * sx + self.padding,
            (k / self.columns) * sy + self.padding,
        )
    }
}

/// The sheet's pixels: every frame at its place, its padding extruded if asked.
pub fn draw(frames: &[RgbaImage], layout: &Layout, extrude: bool) -> RgbaImage {
    let mut sheet = RgbaImage::new(layout.size.0, layout.size.1);
    for (k, f) in frames.iter().enumerate() {
        place(&mut sheet, f, k as u32, layout, extrude);
    }
    sheet
}

/// Frame `k` put at its place on `sheet`, its padding filled with its edge when `extrude`.
fn place(sheet: &mut RgbaImage, f: &RgbaImage, k: u32, layout: &Layout, extrude: bool) {
    let (w, h) = layout.cell;
    let p = i64::from(layout.padding);
    let (x, y) = layout.origin(k);
    image::imageops::replace(sheet, f, i64::from(x), i64::from(y));
    if !extrude || p == 0 {
        return;
    }
    let (x, y) = (i64::from(x), i64::from(y));
    for dy in -p..i64::from(h) + p {
        for dx in -p..i64::from(w) + p {
            let inside = (0..i64::from(w)).contains(&dx) && (0..i64::from(h)).contains(&dy);
            if inside {
                continue;
            }
            let sx = dx.clamp(0, i64::from(w) - 1) as u32;
            let sy = dy.clamp(0, i64::from(h) - 1) as u32;
            sheet.put_pixel((x + dx) as u32, (y + dy) as u32, *f.get_pixel(sx, sy));
        }
    }
}

/// The atlas of `layout` holding `n` frames, each `ms[k]` milliseconds, played as `playback`;
/// `image` is the sheet's file name.
pub fn atlas(layout: &Layout, n: u32, ms: &[u32], playback: Playback, image: &str) -> String {
    let (w, h) = layout.cell;
    let mut frames = Map::new();
    for k in 0..n {
        let (x, y) = layout.origin(k);
        frames.insert(
            k.to_string(),
            json!({
                "frame": {"x": x, "y": y, "w": w, "h": h},
                "rotated": false,
                "trimmed": false,
                "spriteSourceSize": {"x": 0, "y": 0, "w": w, "h": h},
                "sourceSize": {"w": w, "h": h},
                "duration": ms.get(k as usize).copied().unwrap_or(1),
            }),
        );
    }
    let order: Vec<String> = playback
        .sequence(n as usize)
        .iter()
        .map(ToString::to_string)
        .collect();
    let mut tag = json!({
        "name": "animation",
        "from": 0,
        "to": n.saturating_sub(1),
        "direction": if playback == Playback::Pingpong { "pingpong" } else { "forward" },
    });
    // Aseprite's own way to say a tag plays once.
    if playback == Playback::Once {
        tag["repeat"] = json!("1");
    }
    let doc = json!({
        "frames": Value::Object(frames),
        "animations": {"animation": order},
        "meta": {
            "app": "skelanim",
            "version": env!("CARGO_PKG_VERSION"),
            "image": image,
            "format": "RGBA8888",
            "size": {"w": layout.size.0, "h": layout.size.1},
            "scale": "1",
            "frameTags": [tag],
            "loop": playback.repeats(),
            "grid": {
                "frameWidth": w,
                "frameHeight": h,
                "margin": layout.padding,
                "spacing": 2 * layout.padding,
                "columns": layout.columns,
                "rows": layout.rows,
                "frames": n,
            },
        },
    });
    // A `Value` of plain maps and numbers always prints.
    serde_json::to_string_pretty(&doc).unwrap_or_default()
}

/// Frames put on the sheet per step: about 12 MB of pixels at 512².
const FRAMES_PER_STEP: usize = 12;

/// The sheet encoder of an export: lays the sheet out, puts the frames on it a few a step, then
/// writes its PNG in bands.
pub struct SheetEncoder {
    options: SheetOptions,
    playback: Playback,
    fps: f32,
    name: String,
    stage: Stage,
}

enum Stage {
    Start,
    /// The sheet being filled, the next frame to place, and the atlas.
    Placing(Layout, RgbaImage, usize, String),
    Writing(Box<PngRows>, String),
}

impl SheetEncoder {
    pub fn new(plan: &Plan) -> Self {
        SheetEncoder {
            options: plan.settings.sheet.clone(),
            playback: plan.playback,
            fps: plan.fps,
            name: plan.sheet_name.clone(),
            stage: Stage::Start,
        }
    }
}

impl Encoder for SheetEncoder {
    fn step(&mut self, frames: &[RgbaImage]) -> Result<bool, ExportError> {
        match &mut self.stage {
            Stage::Start => {
                let cell = same_size(frames)?;
                let n = frames.len() as u32;
                let layout = Layout::new(n, cell, &self.options)?;
                // At 1 ms a unit every rate up to 1,000 fps keeps each frame.
                let ms: Vec<u32> = durations(frames.len(), self.fps, 1000, 1)
                    .iter()
                    .map(|p| p.1)
                    .collect();
                let text = atlas(&layout, n, &ms, self.playback, &self.name);
                let sheet = RgbaImage::new(layout.size.0, layout.size.1);
                self.stage = Stage::Placing(layout, sheet, 0, text);
                Ok(false)
            }
            Stage::Placing(layout, sheet, next, text) => {
                let end = (*next + FRAMES_PER_STEP).min(frames.len());
                for (k, f) in frames.iter().enumerate().take(end).skip(*next) {
                    place(sheet, f, k as u32, layout, self.options.extrude);
                }
                *next = end;
                if end == frames.len() {
                    let sheet = std::mem::take(sheet);
                    let text = std::mem::take(text);
                    self.stage = Stage::Writing(Box::new(PngRows::new(sheet)?), text);
                }
                Ok(false)
            }
            Stage::Writing(rows, _) => rows.step(),
        }
    }

    fn progress(&self) -> f64 {
        match &self.stage {
            Stage::Start => 0.0,
            Stage::Placing(layout, _, next, _) => {
                0.3 * *next as f64 / f64::from((layout.columns * layout.rows).max(1))
            }
            Stage::Writing(rows, _) => 0.3 + 0.7 * rows.progress(),
        }
    }

    fn finish(self: Box<Self>) -> Result<Output, ExportError> {
        match self.stage {
            Stage::Writing(rows, atlas) => Ok(Output {
                file: rows.bytes().ok_or(ExportError::NoFrames)?,
                atlas: Some(atlas),
            }),
            _ => Err(ExportError::NoFrames),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::export::encode::{encode, Kind};

    fn plan(n: usize, playback: Playback, sheet: SheetOptions) -> Plan {
        Plan {
            count: n,
            fps: 12.0,
            playback,
            settings: crate::export::settings::ExportSettings {
                sheet,
                ..Default::default()
            },
            sheet_name: "walk.png".into(),
        }
    }

    #[test]
    fn the_atlas_matches_the_sheet_and_names_every_frame() {
        let frames: Vec<RgbaImage> = (0..7)
            .map(|k| RgbaImage::from_pixel(30, 20, image::Rgba([k * 30, 0, 0, 255])))
            .collect();
        let out = encode(
            Kind::Sheet,
            &plan(7, Playback::Pingpong, SheetOptions::default()),
            &frames,
        )
        .unwrap();
        let sheet = image::load_from_memory(&out.file).unwrap().to_rgba8();
        let atlas: Value = serde_json::from_str(&out.atlas.unwrap()).unwrap();
        let meta = &atlas["meta"];
        assert_eq!(meta["image"], "walk.png");
        assert_eq!(meta["size"]["w"], sheet.width());
        assert_eq!(meta["size"]["h"], sheet.height());
        assert_eq!(meta["frameTags"][0]["to"], 6);
        assert_eq!(meta["frameTags"][0]["direction"], "pingpong");
        assert_eq!(
            atlas["animations"]["animation"].as_array().unwrap().len(),
            12
        );
        let list = atlas["frames"].as_object().unwrap();
        assert_eq!(list.len(), 7);
        let mut total = 0;
        for k in 0..7u32 {
            let f = &list[&k.to_string()];
            let (x, y) = (
                f["frame"]["x"].as_u64().unwrap() as u32,
                f["frame"]["y"].as_u64().unwrap() as u32,
            );
            assert!(x >= 2 && y >= 2 && x + 32 <= sheet.width() && y + 22 <= sheet.height());
            total += f["duration"].as_u64().unwrap();
            assert_eq!(sheet.get_pixel(x + 5, y + 5)[0], k as u8 * 30);
            // The padding repeats the frame's edge.
            assert_eq!(sheet.get_pixel(x - 2, y - 1)[0], k as u8 * 30);
            assert_eq!(sheet.get_pixel(x + 31, y + 21)[0], k as u8 * 30);
        }
        // 7 frames at 12 fps: 583 ms in all, not 7 × 83.
        assert_eq!(total, 583);
    }

    #[test]
    fn padding_power_of_two_and_the_limit() {
        let frames = vec![RgbaImage::from_pixel(30, 20, image::Rgba([9, 9, 9, 255])); 5];
        let options = SheetOptions {
            padding: 0,
            extrude: false,
            pow2: true,
        };
        let layout = Layout::new(5, (30, 20), &options).unwrap();
        assert!(layout.size.0.is_power_of_two() && layout.size.1.is_power_of_two());
        let sheet = draw(&frames, &layout, false);
        assert_eq!(sheet.get_pixel(0, 0)[0], 9);
        assert_eq!(sheet.get_pixel(layout.size.0 - 1, layout.size.1 - 1)[3], 0);
        let huge = Layout::new(10_000, (512, 512), &SheetOptions::default());
        assert!(huge
            .unwrap_err()
            .to_string()
            .contains("larger than GPUs load"));
        let wide = SheetOptions {
            padding: 65,
            ..SheetOptions::default()
        };
        assert!(Layout::new(5, (30, 20), &wide).is_err());
    }
}
