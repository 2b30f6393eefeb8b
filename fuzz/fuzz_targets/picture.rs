//! §3.1–3.2 on any bytes: a picture decoded (its size checked from the header first) and its
//! model built as the page's worker builds it — mask, silhouette, mesh, curve skeleton — ends in
//! a model or an error, never a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;
use skelanim::template::mask::decode_image;
use skelanim::template::{build_model_with, Extras};
use skelanim::ModelParams;

fuzz_target!(|bytes: &[u8]| {
    if let Ok(picture) = decode_image(bytes) {
        let _ = build_model_with(&picture, &ModelParams::default(), Extras::auto_density());
    }
});
