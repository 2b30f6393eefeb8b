//! §3.1–3.2 The template model built off the page's thread: `Modeller` lives in the page's
//! model worker, decodes a picture and builds its model there (a 12-megapixel photo takes about
//! a second), and hands both to the page's `App` (`open_built`, `offer_model`), which then only
//! has to enter them.

use super::{js_err, now_ms};
use crate::template::mask::decode_image;
use crate::template::{build_model_with, Extras, MaskStroke, Model, ModelParams};
use image::RgbaImage;
use wasm_bindgen::prelude::*;

/// The model as the page passes it between worker and document.
fn model_json(mut model: Model, t0: f64) -> Result<String, JsError> {
    model.stats.build_ms = now_ms() - t0;
    serde_json::to_string(&model).map_err(js_err)
}

#[wasm_bindgen]
#[derive(Default)]
pub struct Modeller {
    picture: Option<RgbaImage>,
}

#[wasm_bindgen]
impl Modeller {
    #[wasm_bindgen(constructor)]
    pub fn new() -> Modeller {
        Modeller::default()
    }

    /// Decodes a picture file and builds its model with the density its character's size asks
    /// for; keeps the picture for later builds. Returns the model as JSON.
    pub fn open(&mut self, bytes: &[u8]) -> Result<String, JsError> {
        let t0 = now_ms();
        let picture = decode_image(bytes).map_err(js_err)?;
        let model = build_model_with(&picture, &ModelParams::default(), Extras::auto_density())
            .map_err(js_err)?;
        self.picture = Some(picture);
        model_json(model, t0)
    }

    /// The picture's pixels (RGBA, row by row), to send to the page.
    pub fn rgba(&self) -> js_sys::Uint8Array {
        // Copied once, straight out of the wasm memory.
        self.picture.as_ref().map_or_else(
            || js_sys::Uint8Array::new_with_length(0),
            |p| p.as_raw().as_slice().into(),
        )
    }

    pub fn width(&self) -> u32 {
        self.picture.as_ref().map_or(0, |p| p.width())
    }

    pub fn height(&self) -> u32 {
        self.picture.as_ref().map_or(0, |p| p.height())
    }

    /// Takes the page's picture (RGBA, `width` × `height`) to build models of.
    pub fn set_picture(&mut self, rgba: Vec<u8>, width: u32, height: u32) -> Result<(), JsError> {
        let p = RgbaImage::from_raw(width, height, rgba)
            .ok_or_else(|| JsError::new("the picture's pixels do not fill its size"))?;
        self.picture = Some(p);
        Ok(())
    }

    /// The model of the picture held under `params` (a `ModelParams`) with the brush strokes
    /// (JSON, a list of `MaskStroke`), as JSON.
    pub fn build(&self, params: JsValue, strokes: &str) -> Result<String, JsError> {
        let t0 = now_ms();
        let picture = self
            .picture
            .as_ref()
            .ok_or_else(|| JsError::new("no picture to build a model of"))?;
        let params: ModelParams = serde_wasm_bindgen::from_value(params).map_err(js_err)?;
        let strokes: Vec<MaskStroke> = serde_json::from_str(strokes).map_err(js_err)?;
        let extras = Extras {
            strokes: &strokes,
            ..Extras::default()
        };
        model_json(
            build_model_with(picture, &params, extras).map_err(js_err)?,
            t0,
        )
    }
}
