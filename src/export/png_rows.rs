//! A PNG written a band of rows at a time (for a sprite sheet of many frames, whose one-shot
//! encoding would hold the page for half a second), with the fast filter and compression that
//! suit flat-coloured drawings.

use super::ExportError;
use image::RgbaImage;
use std::cell::RefCell;
use std::io::Write;
use std::rc::Rc;

/// Rows encoded per step: about 4 MB of a 4096-pixel-wide sheet.
const ROWS_PER_STEP: u32 = 256;

/// The growing file, shared with the stream that writes it.
#[derive(Clone, Default)]
pub(super) struct Shared(pub(super) Rc<RefCell<Vec<u8>>>);

impl Write for Shared {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.borrow_mut().extend_from_slice(buf);
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

pub struct PngRows {
    image: RgbaImage,
    stream: Option<png::StreamWriter<'static, Shared>>,
    out: Shared,
    row: u32,
}

fn err(e: impl std::fmt::Display) -> ExportError {
    ExportError::Encode(e.to_string())
}

impl PngRows {
    pub fn new(image: RgbaImage) -> Result<Self, ExportError> {
        let out = Shared::default();
        let mut encoder = png::Encoder::new(out.clone(), image.width(), image.height());
        encoder.set_color(png::ColorType::Rgba);
        encoder.set_depth(png::BitDepth::Eight);
        encoder.set_compression(png::Compression::Fast);
        encoder.set_filter(png::Filter::Up);
        let stream = encoder
            .write_header()
            .map_err(err)?
            .into_stream_writer()
            .map_err(err)?;
        Ok(PngRows {
            image,
            stream: Some(stream),
            out,
            row: 0,
        })
    }

    /// Encodes the next band of rows; true once the whole image is in.
    pub fn step(&mut self) -> Result<bool, ExportError> {
        let (w, h) = self.image.dimensions();
        let Some(stream) = &mut self.stream else {
            return Ok(true);
        };
        let end = (self.row + ROWS_PER_STEP).min(h);
        let row_bytes = 4 * w as usize;
        let band = &self.image.as_raw()[self.row as usize * row_bytes..end as usize * row_bytes];
        stream.write_all(band).map_err(err)?;
        self.row = end;
        if end == h {
            if let Some(s) = self.stream.take() {
                s.finish().map_err(err)?;
            }
            return Ok(true);
        }
        Ok(false)
    }

    /// How much is encoded, 0 to 1.
    pub fn progress(&self) -> f64 {
        f64::from(self.row) / f64::from(self.image.height().max(1))
    }

    /// The file, once `step` has returned true.
    pub fn bytes(&self) -> Option<Vec<u8>> {
        self.stream.is_none().then(|| self.out.0.borrow().clone())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_png_written_in_bands_decodes_to_the_same_pixels() {
        let img = RgbaImage::from_fn(37, 600, |x, y| {
            image::Rgba([x as u8 * 6, (y % 256) as u8, 40, 200])
        });
        let mut w = PngRows::new(img.clone()).unwrap();
        let mut steps = 0;
        while !w.step().unwrap() {
            steps += 1;
        }
        assert_eq!(steps, 2);
        let back = image::load_from_memory(&w.bytes().unwrap())
            .unwrap()
            .to_rgba8();
        assert_eq!(back, img);
    }
}
