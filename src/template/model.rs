//! §3.1–3.2 The template-model pipeline: picture → mask → silhouette → CDT mesh → curve skeleton.

use super::brush::{paint, MaskStroke};
use super::contour::{signed_area, silhouette};
use super::mask::{largest_piece, raw_foreground, Mask, MaskMode, MaskSource};
use super::mesh::{min_angle_deg, triangle_area, triangulate};
use super::skeleton::{curve_skeleton, CurveSkeleton};
use super::work::working;
use super::TemplateError;
use glam::DVec2;
use image::RgbaImage;
use serde::{Deserialize, Serialize};

pub const MIN_DENSITY: f32 = 2.0;
pub const MAX_DENSITY: f32 = 200.0;

/// What the user controls when building the template.
#[cfg_attr(test, derive(ts_rs::TS), ts(export))]
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
#[serde(default)]
pub struct ModelParams {
    /// Pixels between boundary samples; interior triangles are of about the same size.
    pub density: f32,
    /// RGB distance within which a pixel counts as background (pictures without alpha).
    pub tolerance: f32,
    /// Alpha, a keyed colour, or the automatic choice between them.
    pub mask: MaskMode,
}

impl Default for ModelParams {
    fn default() -> Self {
        ModelParams {
            density: 12.0,
            tolerance: 48.0,
            mask: MaskMode::Auto,
        }
    }
}

impl ModelParams {
    pub fn validate(&self) -> Result<(), TemplateError> {
        if !(MIN_DENSITY..=MAX_DENSITY).contains(&self.density) {
            return Err(TemplateError::BadDensity(self.density));
        }
        if !(0.0..=442.0).contains(&self.tolerance) {
            return Err(TemplateError::BadTolerance(self.tolerance));
        }
        Ok(())
    }
}

#[cfg_attr(test, derive(ts_rs::TS), ts(export))]
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ModelStats {
    pub vertices: usize,
    pub triangles: usize,
    pub boundary_loops: usize,
    pub boundary_vertices: usize,
    /// Foreground pixels of the kept piece.
    pub mask_pixels: usize,
    /// Area covered by the triangles, in square pixels.
    pub mesh_area: f64,
    /// Foreground pieces found before the largest was kept, and the pixels dropped with the rest.
    pub components: usize,
    pub dropped_pixels: usize,
    /// "alpha", "keyed", "paper" (a drawing on paper) or "given" (a mask picture).
    pub mask_source: String,
    /// The colour keyed out, when the background was keyed.
    #[serde(default)]
    pub key_colour: Option<[u8; 3]>,
    pub min_angle_deg: f64,
    /// Share of triangles whose every angle is at least 20°.
    pub angle_ok_fraction: f64,
    pub refinement_complete: bool,
    pub density: f32,
    /// Working pixels per picture pixel: below 1 when a big picture was analysed smaller.
    #[serde(default = "one")]
    pub work_scale: f64,
    /// Wall-clock build time, filled in by the caller (the core has no clock on the web).
    #[serde(default)]
    pub build_ms: f64,
}

fn one() -> f64 {
    1.0
}

/// The template model: the mesh the character is drawn with and the curve skeleton it is rigged on.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Model {
    pub width: u32,
    pub height: u32,
    pub vertices: Vec<[f32; 2]>,
    pub triangles: Vec<[u32; 3]>,
    pub boundary: Vec<Vec<u32>>,
    pub skeleton: CurveSkeleton,
    pub stats: ModelStats,
}

/// Most triangles a model may have: a mesh this size still poses at an interactive rate.
pub const MAX_TRIANGLES: u64 = 200_000;
/// Vertices a default mesh aims at, whatever the picture's resolution (see [`default_density`]).
const DEFAULT_VERTICES: f64 = 3000.0;

/// The density a newly opened picture starts at: 12 px (the sample's), or coarser for a big
/// character, so a default mesh has a few thousand vertices whatever the picture's resolution.
/// `foreground_pixels` is the character's area in picture pixels.
pub fn default_density(foreground_pixels: f64) -> f32 {
    let base = ModelParams::default().density;
    // A mesh refined to triangles of area ≤ density²/2 has about area / (0.5·density²)
    // vertices: half as many vertices as triangles, each triangle about half the cap.
    let d = (foreground_pixels / (0.5 * DEFAULT_VERTICES)).sqrt() as f32;
    if d.is_finite() {
        d.clamp(base, MAX_DENSITY).round()
    } else {
        base
    }
}

/// The template model of `img`, analysed at its working size (see [`working`]) and given back in
/// the picture's own pixels; `params.density` is in picture pixels too.
pub fn build_model(img: &RgbaImage, params: &ModelParams) -> Result<Model, TemplateError> {
    build_model_with(img, params, Extras::default())
}

/// The character as a mask picture says (white, or light, is the character), at the working
/// size, in all its pieces: what the user brought instead of the automatic mask.
fn given_mask(given: &RgbaImage, picture: (u32, u32)) -> Result<Mask, TemplateError> {
    if given.dimensions() != picture {
        return Err(TemplateError::MaskSize {
            mask: given.dimensions(),
            picture,
        });
    }
    let (small, _) = working(given);
    Ok(Mask {
        width: small.width() as usize,
        height: small.height() as usize,
        data: small
            .pixels()
            .map(|p| {
                let light = u16::from(p[0]) + u16::from(p[1]) + u16::from(p[2]) >= 3 * 128;
                u8::from(light && p[3] >= 128)
            })
            .collect(),
    })
}

/// What a model is built from besides the picture and its settings.
#[derive(Clone, Copy, Debug, Default)]
pub struct Extras<'a> {
    /// A mask picture of the picture's size (white = character) instead of the automatic
    /// background.
    pub given: Option<&'a RgbaImage>,
    /// Brush strokes painted over the mask, in order (see [`super::brush`]).
    pub strokes: &'a [MaskStroke],
    /// The density follows the character's size ([`default_density`]) instead of
    /// `params.density`; the one chosen is in the model's stats.
    pub auto_density: bool,
}

impl Extras<'static> {
    /// What a newly opened picture is built with: its density follows its character's size.
    pub fn auto_density() -> Self {
        Extras {
            auto_density: true,
            ..Extras::default()
        }
    }
}

/// As [`build_model`], with a mask picture, brush strokes or the automatic density.
pub fn build_model_with(
    img: &RgbaImage,
    params: &ModelParams,
    extras: Extras,
) -> Result<Model, TemplateError> {
    params.validate()?;
    // A given mask is shrunk on its own; the picture is then not needed at the working size.
    let (mut raw, source) = match extras.given {
        Some(m) => (given_mask(m, img.dimensions())?, MaskSource::Given),
        None => raw_foreground(&working(img).0, params.mask, params.tolerance)?,
    };
    let s = raw.width as f64 / f64::from(img.width().max(1));
    paint(&mut raw, extras.strokes, s);
    let report = largest_piece(&raw, source)?;
    let chosen = if extras.auto_density {
        default_density(report.mask.count() as f64 / (s * s))
    } else {
        params.density
    };
    let density = f64::from(chosen) * s;
    let triangles = (report.mask.count() as f64 / (0.433 * density * density)) as u64;
    if triangles > MAX_TRIANGLES {
        let least = (report.mask.count() as f64 / (0.433 * MAX_TRIANGLES as f64)).sqrt() / s;
        return Err(TemplateError::TooDense {
            density: chosen,
            triangles,
            least: least.ceil() as f32,
        });
    }
    let loops = silhouette(&report.mask, density);
    if loops.is_empty() || signed_area(&loops[0]) < density * density * 0.25 {
        return Err(TemplateError::Mesh(
            "the character is smaller than one triangle at this density".into(),
        ));
    }
    // An equilateral triangle of side `density` has area ≈ 0.433·density².
    let mesh = triangulate(&loops, 0.5 * density * density)?;
    let skeleton = curve_skeleton(&report.mask).scaled(1.0 / s as f32);

    let mut min_angle = 180.0f64;
    let mut ok = 0usize;
    let mut area = 0.0;
    for t in &mesh.triangles {
        let [a, b, c] = t.map(|i| mesh.vertices[i as usize]);
        let m = min_angle_deg(a, b, c);
        min_angle = min_angle.min(m);
        ok += usize::from(m >= 20.0);
        area += triangle_area(a, b, c).abs();
    }
    // Areas back in picture pixels.
    let square = 1.0 / (s * s);
    let stats = ModelStats {
        vertices: mesh.vertices.len(),
        triangles: mesh.triangles.len(),
        boundary_loops: mesh.boundary.len(),
        boundary_vertices: mesh.boundary.iter().map(Vec::len).sum(),
        mask_pixels: (report.mask.count() as f64 * square).round() as usize,
        mesh_area: area * square,
        components: report.components,
        dropped_pixels: (report.dropped_pixels as f64 * square).round() as usize,
        mask_source: report.source.name().into(),
        key_colour: match report.source {
            MaskSource::Keyed { colour } => Some(colour),
            _ => None,
        },
        min_angle_deg: min_angle,
        angle_ok_fraction: ok as f64 / mesh.triangles.len().max(1) as f64,
        refinement_complete: mesh.refinement_complete,
        density: chosen,
        work_scale: s,
        build_ms: 0.0,
    };
    Ok(Model {
        width: img.width(),
        height: img.height(),
        vertices: mesh
            .vertices
            .iter()
            .map(|v: &DVec2| [(v.x / s) as f32, (v.y / s) as f32])
            .collect(),
        triangles: mesh.triangles,
        boundary: mesh.boundary,
        skeleton,
        stats,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sample_character_builds_a_sound_model() {
        let img = crate::sample::character(512);
        let m = build_model(&img, &ModelParams::default()).unwrap();
        let s = &m.stats;
        assert_eq!(s.mask_source, "alpha");
        assert_eq!(s.boundary_loops, 1);
        assert!(
            (s.mesh_area - s.mask_pixels as f64).abs() / (s.mask_pixels as f64) < 0.03,
            "{s:?}"
        );
        assert!(s.angle_ok_fraction >= 0.99, "{s:?}");
        // Head, two hands, two feet at least.
        assert!(
            m.skeleton.endpoints.len() >= 5,
            "{:?}",
            m.skeleton.endpoints
        );
        assert!(!m.skeleton.branches.is_empty());
    }

    #[test]
    fn bad_parameters_are_refused() {
        let img = crate::sample::character(128);
        for d in [0.0, -1.0, f32::NAN, f32::INFINITY, 1000.0] {
            let p = ModelParams {
                density: d,
                ..Default::default()
            };
            assert!(matches!(
                build_model(&img, &p),
                Err(TemplateError::BadDensity(_))
            ));
        }
        let p = ModelParams {
            tolerance: f32::NAN,
            ..Default::default()
        };
        assert!(build_model(&img, &p).is_err());
    }
}
