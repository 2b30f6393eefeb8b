//! §3.5 The animation as an animated PNG (APNG): full alpha, so soft edges stay soft where a
//! GIF's one-bit transparency shows them jagged, and every frame's delay exactly 1/fps (a
//! fraction, not a rounded count). It loops, plays there and back, or once, as the timeline does.

use super::encode::{Encoder, Output, Plan};
use super::png_rows::Shared;
use super::{same_size, ExportError};
use image::RgbaImage;

fn err(e: impl std::fmt::Display) -> ExportError {
    ExportError::Encode(e.to_string())
}

pub struct ApngEncoder {
    sequence: Vec<usize>,
    plays: u32,
    /// Each frame's delay in seconds, as numerator and denominator.
    delay: (u16, u16),
    writer: Option<png::Writer<Shared>>,
    out: Shared,
    next: usize,
}

/// 1/fps as a fraction of u16s: exact for rates given to a thousandth (23.976, 29.97).
pub fn delay_fraction(fps: f32) -> (u16, u16) {
    let den = (f64::from(fps) * 1000.0)
        .round()
        .clamp(1.0, f64::from(u16::MAX)) as u16;
    let g = gcd(1000, den);
    (1000 / g, den / g)
}

fn gcd(a: u16, b: u16) -> u16 {
    if b == 0 {
        a.max(1)
    } else {
        gcd(b, a % b)
    }
}

impl ApngEncoder {
    pub fn new(plan: &Plan) -> Self {
        ApngEncoder {
            sequence: plan.playback.sequence(plan.count),
            plays: if plan.playback.repeats() { 0 } else { 1 },
            delay: delay_fraction(plan.fps),
            writer: None,
            out: Shared::default(),
            next: 0,
        }
    }

    fn start(&mut self, frames: &[RgbaImage]) -> Result<(), ExportError> {
        let (w, h) = same_size(frames)?;
        let mut e = png::Encoder::new(self.out.clone(), w, h);
        e.set_color(png::ColorType::Rgba);
        e.set_depth(png::BitDepth::Eight);
        e.set_compression(png::Compression::Fast);
        e.set_filter(png::Filter::Up);
        let count = u32::try_from(self.sequence.len()).map_err(err)?;
        e.set_animated(count, self.plays).map_err(err)?;
        e.set_blend_op(png::BlendOp::Source).map_err(err)?;
        e.set_dispose_op(png::DisposeOp::None).map_err(err)?;
        self.writer = Some(e.write_header().map_err(err)?);
        Ok(())
    }
}

impl Encoder for ApngEncoder {
    fn step(&mut self, frames: &[RgbaImage]) -> Result<bool, ExportError> {
        if self.writer.is_none() {
            self.start(frames)?;
        }
        let (num, den) = self.delay;
        if let (Some(w), Some(&k)) = (&mut self.writer, self.sequence.get(self.next)) {
            let frame = frames.get(k).ok_or(ExportError::NoFrames)?;
            w.set_frame_delay(num, den).map_err(err)?;
            w.write_image_data(frame.as_raw()).map_err(err)?;
            self.next += 1;
        }
        Ok(self.next >= self.sequence.len())
    }

    fn progress(&self) -> f64 {
        self.next as f64 / self.sequence.len().max(1) as f64
    }

    fn finish(self: Box<Self>) -> Result<Output, ExportError> {
        let writer = self.writer.ok_or(ExportError::NoFrames)?;
        writer.finish().map_err(err)?;
        Ok(Output::file(self.out.0.borrow().clone()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::export::encode::{encode, Kind};
    use crate::export::timing::Playback;

    #[test]
    fn every_frame_with_its_alpha_and_an_exact_delay() {
        let frames: Vec<RgbaImage> = (0..4)
            .map(|k| RgbaImage::from_pixel(6, 4, image::Rgba([k * 60, 10, 20, 100 + k])))
            .collect();
        let plan = Plan {
            count: 4,
            fps: 12.0,
            playback: Playback::Pingpong,
            settings: Default::default(),
            sheet_name: String::new(),
        };
        let out = encode(Kind::Apng, &plan, &frames).unwrap();
        let decoder = png::Decoder::new(std::io::Cursor::new(&out.file));
        let mut reader = decoder.read_info().unwrap();
        let actl = reader.info().animation_control.unwrap();
        assert_eq!((actl.num_frames, actl.num_plays), (6, 0));
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let mut seen = Vec::new();
        for _ in 0..6 {
            reader.next_frame(&mut buf).unwrap();
            let fc = reader.info().frame_control.unwrap();
            assert_eq!((fc.delay_num, fc.delay_den), (1, 12));
            seen.push((buf[0], buf[3]));
        }
        let want: Vec<(u8, u8)> = [0u8, 1, 2, 3, 2, 1]
            .iter()
            .map(|&k| (k * 60, 100 + k))
            .collect();
        assert_eq!(seen, want);
        assert_eq!(delay_fraction(29.97), (100, 2997));
    }
}
