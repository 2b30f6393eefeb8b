//! §3.1–3.2 Building the template model: the foreground mask of the picture, its silhouette
//! polygons, the constrained Delaunay mesh inside them, and the curve skeleton whose endpoints
//! and branch points suggest where the joints go.

pub mod brush;
pub mod contour;
pub mod mask;
pub mod mesh;
pub(crate) mod model;
pub mod orient;
pub mod paper;
pub mod skeleton;
pub mod work;

pub use brush::MaskStroke;
pub use mask::MaskMode;
pub use model::{
    build_model, build_model_with, default_density, Extras, Model, ModelParams, ModelStats,
};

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
    #[error("this does not look like a drawing on paper: no light sheet with strokes on it was found (try Automatic or a colour key)")]
    NoPaper,
    #[error("the mask picture is {}×{} pixels but the picture is {}×{}: it must be the same size (white = character)", mask.0, mask.1, picture.0, picture.1)]
    MaskSize {
        mask: (u32, u32),
        picture: (u32, u32),
    },
    #[error("the density must be between {min} and {max} pixels, got {0}", min = model::MIN_DENSITY, max = model::MAX_DENSITY)]
    BadDensity(f32),
    #[error("the tolerance must be between 0 and 442, got {0}")]
    BadTolerance(f32),
    #[error("a mesh at {density} px would have about {triangles} triangles, over the limit of {max}: choose a density of {least:.0} px or more", max = model::MAX_TRIANGLES)]
    TooDense {
        density: f32,
        triangles: u64,
        least: f32,
    },
    #[error("cannot triangulate the silhouette: {0}")]
    Mesh(String),
}
