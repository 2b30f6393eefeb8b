//! Drawing the template model (§3.1–3.2 figures): the textured mesh plus wireframe, silhouette,
//! curve skeleton and joint suggestions. `scene` turns a model into vertex data with no GPU at
//! all; `gpu` draws that with wgpu for the page and the CLI alike; `offscreen` renders to an image
//! natively for `--png`.

pub mod gpu;
#[cfg(not(target_arch = "wasm32"))]
pub mod offscreen;
pub mod readback;
pub mod scene;

pub use gpu::{RenderError, Renderer};
pub use scene::{Fit, ViewOptions};

/// The WGSL source, compiled into the binary.
pub const DRAW_WGSL: &str = include_str!("../../shaders/draw.wgsl");
