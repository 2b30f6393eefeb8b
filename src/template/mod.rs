//! §3.1–3.2 Building the template model: the foreground mask of the picture, its silhouette
//! polygons, the constrained Delaunay mesh inside them, and the curve skeleton whose endpoints
//! and branch points suggest where the joints go.

pub mod contour;
pub mod mask;
pub mod mesh;
mod model;
pub mod skeleton;

pub use mask::MaskMode;
pub use model::{build_model, Model, ModelParams, ModelStats};

/// Everything that can go wrong turning a picture into a template model.
#[derive(Debug, thiserror::Error)]
pub enum TemplateError {
    #[error("cannot read the image: {0}")]
    Decode(String),
    #[error(
        "the image is {width}×{height} pixels, over the limit of {max_side} pixels a side and {mp} megapixels",
        max_side = mask::MAX_SIDE,
        mp = mask::MAX_PIXELS / 1_000_000
    )]
    TooLarge { width: u32, height: u32 },
    #[error("no character found: the picture needs a transparent background or a plain background colour around the character")]
    NoForeground,
    #[error("the density must be between {min} and {max} pixels, got {0}", min = model::MIN_DENSITY, max = model::MAX_DENSITY)]
    BadDensity(f32),
    #[error("the tolerance must be between 0 and 442, got {0}")]
    BadTolerance(f32),
    #[error("cannot triangulate the silhouette: {0}")]
    Mesh(String),
}
