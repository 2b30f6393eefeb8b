//! §3 The user's document: the template picture and its model. Every change is built aside and
//! swapped in only when it succeeded, so a bad file or setting never costs the current character.

use crate::template::mask::decode_image;
use crate::template::{build_model, sample, Model, ModelParams, TemplateError};
use image::RgbaImage;

pub struct Document {
    picture: RgbaImage,
    params: ModelParams,
    model: Model,
}

/// Side of the built-in sample picture.
pub const SAMPLE_SIZE: u32 = 512;

impl Document {
    pub fn from_picture(picture: RgbaImage, params: ModelParams) -> Result<Self, TemplateError> {
        let model = build_model(&picture, &params)?;
        Ok(Document {
            picture,
            params,
            model,
        })
    }

    /// The built-in character.
    pub fn sample(params: ModelParams) -> Result<Self, TemplateError> {
        Self::from_picture(sample::character(SAMPLE_SIZE), params)
    }

    /// Replaces the picture with the decoded bytes; on any error the document is unchanged.
    pub fn open(&mut self, bytes: &[u8]) -> Result<(), TemplateError> {
        *self = Self::from_picture(decode_image(bytes)?, self.params)?;
        Ok(())
    }

    /// Rebuilds the model with new parameters; on any error the document is unchanged.
    pub fn set_params(&mut self, params: ModelParams) -> Result<(), TemplateError> {
        let model = build_model(&self.picture, &params)?;
        self.params = params;
        self.model = model;
        Ok(())
    }

    pub fn picture(&self) -> &RgbaImage {
        &self.picture
    }

    pub fn params(&self) -> ModelParams {
        self.params
    }

    pub fn model(&self) -> &Model {
        &self.model
    }

    pub fn model_mut(&mut self) -> &mut Model {
        &mut self.model
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn failures_keep_the_current_character() {
        let mut d = Document::sample(ModelParams::default()).unwrap();
        let before = d.model().clone();
        assert!(d.open(b"not an image").is_err());
        assert!(d
            .open(&[0x89, b'P', b'N', b'G', 13, 10, 26, 10, 0, 0])
            .is_err());
        let bad = ModelParams {
            density: f32::NAN,
            ..d.params()
        };
        assert!(d.set_params(bad).is_err());
        assert_eq!(d.model(), &before);
        assert_eq!(d.params(), ModelParams::default());
    }

    #[test]
    fn opening_a_picture_replaces_the_model() {
        let mut d = Document::sample(ModelParams::default()).unwrap();
        let img = image::RgbaImage::from_fn(100, 80, |x, y| {
            if (20..80).contains(&x) && (20..60).contains(&y) {
                image::Rgba([200, 0, 0, 255])
            } else {
                image::Rgba([255, 255, 255, 255])
            }
        });
        let mut png = Vec::new();
        img.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
            .unwrap();
        d.open(&png).unwrap();
        assert_eq!((d.model().width, d.model().height), (100, 80));
        assert_eq!(d.model().stats.mask_source, "keyed");
    }
}
