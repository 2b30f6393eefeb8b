//! The browser face of the tool (§3 user interface): one `#[wasm_bindgen]` handle that owns the
//! document and the renderer. Bytes come in as `&[u8]`, settings as serde structs, and every
//! fallible call returns a `JsError` whose message the page shows as it is.

use crate::doc::Document;
use crate::render::scene::{model_overlay, textured_mesh};
use crate::render::{Fit, Renderer, ViewOptions};
use crate::template::ModelParams;
use wasm_bindgen::prelude::*;
use web_sys::HtmlCanvasElement;

/// Margin around the fitted picture, in CSS pixels.
const MARGIN_CSS_PX: f32 = 12.0;

#[wasm_bindgen(start)]
pub fn start() {
    console_error_panic_hook::set_once();
}

fn now_ms() -> f64 {
    web_sys::window()
        .and_then(|w| w.performance())
        .map(|p| p.now())
        .unwrap_or_else(js_sys::Date::now)
}

fn js_err(e: impl std::fmt::Display) -> JsError {
    JsError::new(&e.to_string())
}

#[wasm_bindgen]
pub struct App {
    doc: Document,
    view: ViewOptions,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    renderer: Renderer,
    backend: String,
    dpr: f32,
    /// Geometry on the GPU is stale and must be uploaded before the next frame.
    dirty: bool,
}

#[wasm_bindgen]
impl App {
    /// Opens a renderer on `canvas` with `backend` ("webgpu" or "webgl") and the sample character.
    /// Fails if that backend has no adapter here; the page then tries WebGL2 on a fresh canvas.
    pub async fn create(canvas: HtmlCanvasElement, backend: String) -> Result<App, JsError> {
        let backends = match backend.as_str() {
            "webgpu" => wgpu::Backends::BROWSER_WEBGPU,
            "webgl" => wgpu::Backends::GL,
            other => return Err(JsError::new(&format!("unknown backend {other}"))),
        };
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
        desc.backends = backends;
        let instance = wgpu::Instance::new(desc);
        let (w, h) = (canvas.width().max(1), canvas.height().max(1));
        let surface = instance
            .create_surface(wgpu::SurfaceTarget::Canvas(canvas))
            .map_err(js_err)?;
        let adapter = instance
            .request_adapter(&wgpu::RequestAdapterOptions {
                compatible_surface: Some(&surface),
                ..Default::default()
            })
            .await
            .map_err(|e| JsError::new(&format!("no {backend} adapter: {e}")))?;
        let (device, queue) = adapter
            .request_device(&wgpu::DeviceDescriptor {
                label: Some("skelanim"),
                required_limits: adapter.limits(),
                ..Default::default()
            })
            .await
            .map_err(js_err)?;
        let caps = surface.get_capabilities(&adapter);
        let format = caps
            .formats
            .iter()
            .copied()
            .find(|f| !f.is_srgb())
            .or_else(|| caps.formats.first().copied())
            .ok_or_else(|| JsError::new("the canvas offers no texture format"))?;
        let alpha_mode = if caps.alpha_modes.contains(&wgpu::CompositeAlphaMode::Opaque) {
            wgpu::CompositeAlphaMode::Opaque
        } else {
            caps.alpha_modes
                .first()
                .copied()
                .unwrap_or(wgpu::CompositeAlphaMode::Auto)
        };
        let config = wgpu::SurfaceConfiguration {
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            format,
            color_space: Default::default(),
            width: w,
            height: h,
            present_mode: wgpu::PresentMode::Fifo,
            desired_maximum_frame_latency: 2,
            alpha_mode,
            view_formats: vec![],
        };
        surface.configure(&device, &config);
        let renderer = Renderer::new(device, queue, format);
        let t0 = now_ms();
        let mut doc = Document::sample(ModelParams::default()).map_err(js_err)?;
        doc.model_mut().stats.build_ms = now_ms() - t0;
        let mut app = App {
            doc,
            view: ViewOptions::default(),
            surface,
            config,
            renderer,
            backend: if backend == "webgpu" {
                "WebGPU".into()
            } else {
                "WebGL2".into()
            },
            dpr: 1.0,
            dirty: true,
        };
        app.upload_picture();
        Ok(app)
    }

    /// "WebGPU" or "WebGL2".
    #[wasm_bindgen(getter)]
    pub fn backend(&self) -> String {
        self.backend.clone()
    }

    /// Replaces the character with a picture; on error the current one stays.
    pub fn open_image(&mut self, bytes: &[u8]) -> Result<(), JsError> {
        self.timed(|doc| doc.open(bytes))?;
        self.upload_picture();
        Ok(())
    }

    /// Re-meshes at a new density (pixels between boundary samples).
    pub fn set_density(&mut self, density: f32) -> Result<(), JsError> {
        let params = ModelParams {
            density,
            ..self.doc.params()
        };
        self.timed(|doc| doc.set_params(params))?;
        self.dirty = true;
        Ok(())
    }

    /// Toggles for texture, wireframe, silhouette, skeleton and backdrop (a `ViewOptions` object).
    pub fn set_view(&mut self, view: JsValue) -> Result<(), JsError> {
        self.view = serde_wasm_bindgen::from_value(view).map_err(js_err)?;
        self.dirty = true;
        Ok(())
    }

    /// The model's statistics (vertex and triangle counts, build time, …).
    pub fn stats(&self) -> Result<JsValue, JsError> {
        serde_wasm_bindgen::to_value(&self.doc.model().stats).map_err(js_err)
    }

    /// The canvas was resized to `width`×`height` device pixels at `dpr` device pixels per CSS pixel.
    pub fn resize(&mut self, width: u32, height: u32, dpr: f32) {
        let max = self.renderer.device().limits().max_texture_dimension_2d;
        self.config.width = width.clamp(1, max);
        self.config.height = height.clamp(1, max);
        self.dpr = if dpr.is_finite() && dpr > 0.0 {
            dpr
        } else {
            1.0
        };
        self.surface.configure(self.renderer.device(), &self.config);
        self.dirty = true;
    }

    /// Draws one frame.
    pub fn render(&mut self) -> Result<(), JsError> {
        let fit = self.fit();
        if self.dirty {
            let model = self.doc.model();
            self.renderer.set_mesh(
                &textured_mesh(model),
                &model.triangles,
                [model.width, model.height],
            );
            self.renderer
                .set_overlay(&model_overlay(model, &self.view, &fit, self.dpr));
            self.dirty = false;
        }
        let frame = match self.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(t)
            | wgpu::CurrentSurfaceTexture::Suboptimal(t) => t,
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                self.surface.configure(self.renderer.device(), &self.config);
                return Ok(());
            }
            _ => return Ok(()),
        };
        let view = frame
            .texture
            .create_view(&wgpu::TextureViewDescriptor::default());
        self.renderer
            .render(&view, &fit, self.view.texture, self.view.backdrop);
        self.renderer.queue().present(frame);
        Ok(())
    }

    /// Runs a model rebuild and records its wall-clock time in the model's statistics.
    fn timed(
        &mut self,
        f: impl FnOnce(&mut Document) -> Result<(), crate::template::TemplateError>,
    ) -> Result<(), JsError> {
        let t0 = now_ms();
        f(&mut self.doc).map_err(js_err)?;
        self.doc.model_mut().stats.build_ms = now_ms() - t0;
        Ok(())
    }

    fn fit(&self) -> Fit {
        let m = self.doc.model();
        Fit::contain(
            [m.width, m.height],
            [self.config.width, self.config.height],
            MARGIN_CSS_PX * self.dpr,
        )
    }

    fn upload_picture(&mut self) {
        self.renderer.set_image(self.doc.picture());
        self.dirty = true;
    }
}

/// The wasm timing page's measurement: builds the sample character's model at `size`² pixels
/// `runs` times and reports each wall-clock time in milliseconds with the mesh size.
#[wasm_bindgen]
pub fn time_model_build(size: u32, density: f32, runs: u32) -> Result<JsValue, JsError> {
    #[derive(serde::Serialize)]
    struct Timing {
        size: u32,
        density: f32,
        times_ms: Vec<f64>,
        vertices: usize,
        triangles: usize,
    }
    let picture = crate::template::sample::character(size.clamp(16, 4096));
    let params = ModelParams {
        density,
        ..ModelParams::default()
    };
    let mut times_ms = Vec::new();
    let mut counts = (0, 0);
    for _ in 0..runs.clamp(1, 100) {
        let t0 = now_ms();
        let model = crate::template::build_model(&picture, &params).map_err(js_err)?;
        times_ms.push(now_ms() - t0);
        counts = (model.stats.vertices, model.stats.triangles);
    }
    let t = Timing {
        size,
        density,
        times_ms,
        vertices: counts.0,
        triangles: counts.1,
    };
    serde_wasm_bindgen::to_value(&t).map_err(js_err)
}

/// The wasm timing page's deformation measurement: Stage 1 per pose, Stage 2 precompute and solve
/// to convergence, in milliseconds, on the sample character at `size`² pixels, or, with
/// `slender`, on the slender limb scaled by `size` / 1000.
#[wasm_bindgen]
pub fn time_deform(size: u32, density: f32, runs: u32, slender: bool) -> Result<JsValue, JsError> {
    use crate::deform::{DeformParams, Deformer};
    use crate::template::sample;
    #[derive(serde::Serialize)]
    struct Timing {
        vertices: usize,
        joint_vertices: usize,
        iterations: usize,
        precompute_ms: f64,
        stage1_ms: Vec<f64>,
        stage2_ms: Vec<f64>,
    }
    let size = size.clamp(64, 4096);
    let (picture, rig, pose) = if slender {
        sample::slender(size as f32 / 1000.0)
    } else {
        (
            sample::character(size),
            sample::rig(size).map_err(js_err)?,
            sample::pose(size).map_err(js_err)?,
        )
    };
    let params = ModelParams {
        density,
        ..ModelParams::default()
    };
    let model = crate::template::build_model(&picture, &params).map_err(js_err)?;
    let t0 = now_ms();
    let d = Deformer::new(&model, &rig, DeformParams::default()).map_err(js_err)?;
    let precompute_ms = now_ms() - t0;
    let frames = d.pose_frames(&pose).map_err(js_err)?;
    let (mut stage1_ms, mut stage2_ms, mut iterations) = (Vec::new(), Vec::new(), 0);
    for _ in 0..runs.clamp(1, 100) {
        let t0 = now_ms();
        let s1 = d.stage1(&frames);
        let t1 = now_ms();
        let r = d.stage2(&frames, &s1, None);
        stage1_ms.push(t1 - t0);
        stage2_ms.push(now_ms() - t1);
        iterations = r.iterations;
    }
    let t = Timing {
        vertices: model.vertices.len(),
        joint_vertices: d.joint_vertex_count(),
        iterations,
        precompute_ms,
        stage1_ms,
        stage2_ms,
    };
    serde_wasm_bindgen::to_value(&t).map_err(js_err)
}
