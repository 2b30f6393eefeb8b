//! skelanim: sketch-based skeleton-driven 2D animation (Pan & Zhang). The core is plain Rust
//! data in, data out: `template` builds the model of §3.1–3.2 from a picture, `render` draws it
//! with wgpu for both the browser and the command line, and `web` is the only module that knows
//! about the browser.

pub mod capture;
pub mod deform;
pub mod doc;
pub mod export;
pub mod geom;
pub mod mesh_index;
pub mod render;
pub mod rig;
pub mod sample;
pub mod template;
#[cfg(target_arch = "wasm32")]
pub mod web;

pub use template::{build_model, Model, ModelParams, TemplateError};
