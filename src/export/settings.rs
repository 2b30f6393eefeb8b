//! §3.5 What an export is asked to make, saved with the project so the next export (in the page
//! or from `skelanim animate`) makes the same file. Each format's own options live beside its
//! encoder (`gif::GifOptions`, `sheet::SheetOptions`); the page's Export panel reads and writes
//! every field by its name, so an option is added in its encoder's file and the panel's markup.

use super::{check_size, gif::GifOptions, sheet::SheetOptions, ExportError};
use serde::{Deserialize, Serialize};

/// The export settings of a document.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ExportSettings {
    /// Frame size in pixels (the character fitted inside, centred).
    pub width: u32,
    pub height: u32,
    /// Frames over transparency, else over `colour`.
    pub transparent: bool,
    /// The background as `#rrggbb`.
    pub colour: String,
    pub gif: GifOptions,
    pub sheet: SheetOptions,
    pub video: VideoOptions,
}

impl Default for ExportSettings {
    fn default() -> Self {
        ExportSettings {
            width: 512,
            height: 512,
            transparent: true,
            colour: "#ffffff".into(),
            gif: GifOptions::default(),
            sheet: SheetOptions::default(),
            video: VideoOptions::default(),
        }
    }
}

/// The page's video: the container it asks the browser's encoder for.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct VideoOptions {
    /// `webm` (VP9 or VP8) or `mp4` (H.264).
    pub format: VideoFormat,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum VideoFormat {
    #[default]
    Webm,
    Mp4,
}

impl ExportSettings {
    /// Checks every field; the first problem is the message.
    pub fn validate(&self) -> Result<(), ExportError> {
        check_size(self.width, self.height)?;
        self.background()?;
        self.gif.validate()?;
        self.sheet.validate()
    }

    /// The colour behind the frames, `None` for transparency.
    pub fn background(&self) -> Result<Option<[u8; 3]>, ExportError> {
        if self.transparent {
            return Ok(None);
        }
        parse_colour(&self.colour).map(Some)
    }
}

/// `#rrggbb` (the `#` optional) as bytes.
pub fn parse_colour(text: &str) -> Result<[u8; 3], ExportError> {
    let hex = text.strip_prefix('#').unwrap_or(text);
    let bad = || ExportError::BadSize(format!("a colour is written #rrggbb, got {text:?}"));
    if hex.len() != 6 || !hex.is_ascii() {
        return Err(bad());
    }
    let byte = |i: usize| u8::from_str_radix(&hex[i..i + 2], 16).map_err(|_| bad());
    Ok([byte(0)?, byte(2)?, byte(4)?])
}

/// `settings` with `key=value` pairs laid over it (`sheet.padding=4`, `gif.changed=false`):
/// the CLI's `--option`, which reaches every field the page's panel does.
pub fn with_options(
    settings: &ExportSettings,
    options: &[String],
) -> Result<ExportSettings, ExportError> {
    let bad = |m: String| ExportError::BadSize(m);
    let mut value = serde_json::to_value(settings).map_err(|e| bad(e.to_string()))?;
    for option in options {
        let (key, text) = option
            .split_once('=')
            .ok_or_else(|| bad(format!("an option is KEY=VALUE, got {option:?}")))?;
        let mut slot = &mut value;
        for part in key.split('.') {
            slot = slot
                .get_mut(part)
                .ok_or_else(|| bad(format!("there is no export option {key:?}")))?;
        }
        // A number or true/false as JSON, anything else as text.
        *slot = match serde_json::from_str::<serde_json::Value>(text) {
            Ok(v) if !v.is_string() && !v.is_object() && !v.is_array() => v,
            _ => serde_json::Value::String(text.to_string()),
        };
    }
    let out: ExportSettings =
        serde_json::from_value(value).map_err(|e| bad(format!("export options: {e}")))?;
    out.validate()?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn options_reach_every_field_and_bad_ones_are_named() {
        let s = with_options(
            &ExportSettings::default(),
            &[
                "sheet.padding=4".into(),
                "transparent=false".into(),
                "colour=#102030".into(),
                "video.format=mp4".into(),
            ],
        )
        .unwrap();
        assert_eq!(s.sheet.padding, 4);
        assert_eq!(s.background().unwrap(), Some([0x10, 0x20, 0x30]));
        assert_eq!(s.video.format, VideoFormat::Mp4);
        let err = |o: &str| {
            with_options(&ExportSettings::default(), &[o.to_string()])
                .unwrap_err()
                .to_string()
        };
        assert!(err("sheet.margin=3").contains("no export option"));
        assert!(err("width").contains("KEY=VALUE"));
        assert!(err("width=0").contains("1 to 4096"));
        assert!(with_options(
            &ExportSettings::default(),
            &["transparent=false".into(), "colour=#12345".into()]
        )
        .unwrap_err()
        .to_string()
        .contains("#rrggbb"));
        assert!(err("sheet.padding=-1").contains("export options"));
    }
}
