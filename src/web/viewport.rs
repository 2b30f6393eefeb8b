//! The page's drawing surface: a canvas with a wgpu device (WebGPU or WebGL2) and the renderer.
//! It is made apart from the document, so a lost device is replaced by a new viewport while the
//! document stays where it is. Loss is noticed from the device's lost callback and from errors
//! wgpu could not report to anyone (which it would otherwise turn into a panic).

use crate::render::Renderer;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use wasm_bindgen::prelude::*;
use web_sys::HtmlCanvasElement;

#[wasm_bindgen]
pub struct Viewport {
    pub(super) surface: wgpu::Surface<'static>,
    pub(super) config: wgpu::SurfaceConfiguration,
    pub(super) renderer: Renderer,
    backend: String,
    lost: Arc<AtomicBool>,
    why: Arc<Mutex<String>>,
}

#[wasm_bindgen]
impl Viewport {
    /// Opens `backend` ("webgpu" or "webgl") on `canvas`. Fails if that backend has no adapter
    /// (or, for WebGL2, is not in this build: the `webgl` feature); the page then tries WebGL2 on a
    /// fresh canvas, in the package that has it.
    pub async fn create(canvas: HtmlCanvasElement, backend: String) -> Result<Viewport, JsError> {
        let backends = match backend.as_str() {
            "webgpu" => wgpu::Backends::BROWSER_WEBGPU,
            "webgl" if cfg!(feature = "webgl") => wgpu::Backends::GL,
            "webgl" => return Err(JsError::new("this build draws with WebGPU only")),
            other => return Err(JsError::new(&format!("unknown backend {other}"))),
        };
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
        desc.backends = backends;
        let instance = wgpu::Instance::new(desc);
        let (w, h) = (canvas.width().max(1), canvas.height().max(1));
        let surface = instance
            .create_surface(wgpu::SurfaceTarget::Canvas(canvas))
            .map_err(super::js_err)?;
        let adapter = instance
            .request_adapter(&wgpu::RequestAdapterOptions {
                compatible_surface: Some(&surface),
                ..Default::default()
            })
            .await
            .map_err(|e| JsError::new(&format!("no {backend} adapter: {e}")))?;
        // The defaults ask for nothing beyond what every adapter offers; asking for the adapter's
        // own limits gains nothing here and ties the device to one particular adapter.
        let (device, queue) = adapter
            .request_device(&wgpu::DeviceDescriptor {
                label: Some("skelanim"),
                required_limits: wgpu::Limits::downlevel_webgl2_defaults()
                    .using_resolution(adapter.limits()),
                ..Default::default()
            })
            .await
            .map_err(super::js_err)?;
        let lost = Arc::new(AtomicBool::new(false));
        let why = Arc::new(Mutex::new(String::new()));
        {
            let (lost, why) = (lost.clone(), why.clone());
            device.set_device_lost_callback(move |reason, message| {
                lost.store(true, Ordering::SeqCst);
                if let Ok(mut w) = why.lock() {
                    *w = format!("{reason:?}: {message}");
                }
            });
        }
        {
            // An error no scope caught: wgpu's default is to panic. Treat it as a lost device;
            // the page recreates the viewport and the document is untouched.
            let (lost, why) = (lost.clone(), why.clone());
            device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
                lost.store(true, Ordering::SeqCst);
                if let Ok(mut w) = why.lock() {
                    *w = e.to_string();
                }
            }));
        }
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
        Ok(Viewport {
            surface,
            config,
            renderer,
            backend: if backend == "webgpu" {
                "WebGPU".into()
            } else {
                "WebGL2".into()
            },
            lost,
            why,
        })
    }

    /// "WebGPU" or "WebGL2".
    #[wasm_bindgen(getter)]
    pub fn backend(&self) -> String {
        self.backend.clone()
    }
}

impl Viewport {
    pub(super) fn is_lost(&self) -> bool {
        self.lost.load(Ordering::SeqCst)
    }

    pub(super) fn lost_reason(&self) -> String {
        self.why.lock().map(|w| w.clone()).unwrap_or_default()
    }

    pub(super) fn resize(&mut self, width: u32, height: u32) {
        let max = self.renderer.device().limits().max_texture_dimension_2d;
        self.config.width = width.clamp(1, max);
        self.config.height = height.clamp(1, max);
        if !self.is_lost() {
            self.surface.configure(self.renderer.device(), &self.config);
        }
    }
}
