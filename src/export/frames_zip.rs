//! PNG frames in one zip: each frame a PNG named as in the sprite sheet's atlas, stored without
//! compression (the PNGs are compressed already, so deflating them again only costs time).

use super::encode::{Encoder, Output};
use super::ExportError;
use image::RgbaImage;
use std::io::{Cursor, Write};
use zip::write::SimpleFileOptions;

fn err(e: impl std::fmt::Display) -> ExportError {
    ExportError::Encode(e.to_string())
}

pub struct FramesZip {
    zip: zip::ZipWriter<Cursor<Vec<u8>>>,
    count: u32,
    /// Frames to add, once the export has told it (`Encoder::step`).
    total: usize,
}

impl Default for FramesZip {
    fn default() -> Self {
        FramesZip {
            zip: zip::ZipWriter::new(Cursor::new(Vec::new())),
            count: 0,
            total: 0,
        }
    }
}

impl FramesZip {
    /// Adds the next frame.
    pub fn add(&mut self, frame: &RgbaImage) -> Result<(), ExportError> {
        let mut png = Vec::new();
        let encoder = image::codecs::png::PngEncoder::new_with_quality(
            &mut png,
            image::codecs::png::CompressionType::Fast,
            image::codecs::png::FilterType::Up,
        );
        frame.write_with_encoder(encoder).map_err(err)?;
        let options =
            SimpleFileOptions::default().compression_method(zip::CompressionMethod::Stored);
        self.zip
            .start_file(frame_name(self.count), options)
            .map_err(err)?;
        self.zip.write_all(&png).map_err(err)?;
        self.count += 1;
        Ok(())
    }

    pub fn finish(self) -> Result<Vec<u8>, ExportError> {
        Ok(self.zip.finish().map_err(err)?.into_inner())
    }
}

impl Encoder for FramesZip {
    fn step(&mut self, frames: &[RgbaImage]) -> Result<bool, ExportError> {
        self.total = frames.len();
        if let Some(f) = frames.get(self.count as usize) {
            self.add(f)?;
        }
        Ok(self.count as usize >= frames.len())
    }

    fn progress(&self) -> f64 {
        f64::from(self.count) / self.total.max(1) as f64
    }

    fn finish(self: Box<Self>) -> Result<Output, ExportError> {
        Ok(Output::file((*self).finish()?))
    }
}

/// The name of frame `k` in the zip.
pub fn frame_name(k: u32) -> String {
    format!("frame_{k:04}.png")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_frame_is_a_stored_png_in_order() {
        let mut z = FramesZip::default();
        for k in 0..3u8 {
            z.add(&RgbaImage::from_pixel(
                8,
                6,
                image::Rgba([k * 50, 0, 0, 255]),
            ))
            .unwrap();
        }
        let bytes = z.finish().unwrap();
        let mut archive = zip::ZipArchive::new(Cursor::new(bytes)).unwrap();
        assert_eq!(archive.len(), 3);
        for k in 0..3u8 {
            let mut f = archive.by_name(&frame_name(u32::from(k))).unwrap();
            assert_eq!(f.compression(), zip::CompressionMethod::Stored);
            let mut png = Vec::new();
            std::io::Read::read_to_end(&mut f, &mut png).unwrap();
            let img = image::load_from_memory(&png).unwrap().to_rgba8();
            assert_eq!(img.get_pixel(2, 2)[0], k * 50);
        }
    }
}
