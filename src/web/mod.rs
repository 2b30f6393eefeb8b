//! The browser face of the tool (§3, the interactive system): one `#[wasm_bindgen]` handle, `App`,
//! that owns the document and, apart from it, the viewport it draws into. Bytes come in as
//! `&[u8]`, points as flat `f32` arrays in image pixels, settings and summaries as the serde types
//! of the core, and every fallible call returns a `JsError` whose message the page shows as it is.
//! A lost GPU device costs only the viewport: the page makes a new one and attaches it.

mod capture;
mod modeller;
mod motions;
mod panic;
#[cfg(feature = "bench")]
mod timing;
mod viewport;

pub use capture::{Capture, TrackJob};
pub use modeller::Modeller;
pub use panic::{on_panic, panicked};
#[cfg(feature = "bench")]
pub use timing::{time_bvh, time_deform, time_model_build, time_track};
pub use viewport::Viewport;

use crate::capture::retarget::Follow;
use crate::deform::depth;
use crate::doc::{DocError, Document, Playback, Project, Timeline, Timings, PROJECT_FORMAT};
use crate::export::encode::{Kind, Plan};
use crate::export::job::ExportJob;
use crate::export::settings::ExportSettings;
use crate::render::scene::{overlay, textured, underlay, OnionSkin, Scene, TexVertex};
use crate::render::{Fit, ViewOptions};
use crate::rig::body::exits_of;
use crate::rig::{autorig, build, posing, roles, Ease, Keys, Pose, Rig, Tune};
use crate::template::{MaskMode, MaskStroke, Model, ModelParams};
use wasm_bindgen::prelude::*;

/// Most onion skins each side of the current frame.
const MAX_ONION: u32 = 5;

/// Bytes of a new picture sent to the GPU each frame: a 12-megapixel photo goes in about twelve
/// frames, none of them held up long.
const PICTURE_BYTES_PER_FRAME: usize = 4 << 20;

/// Margin around the fitted picture, in CSS pixels.
const MARGIN_CSS_PX: f32 = 12.0;
/// Stage 2 runs while dragging when the last refinement took at most this long (ms): well inside
/// a 60 Hz frame together with Stage 1, the upload and the draw.
const LIVE_STAGE2_MS: f64 = 8.0;

#[wasm_bindgen(start)]
pub fn start() {
    panic::install();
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

fn follow_of(name: &str) -> Result<Follow, JsError> {
    Follow::from_name(name)
        .ok_or_else(|| JsError::new(&format!("bones follow turns or directions, not {name}")))
}

fn to_js<T: serde::Serialize>(v: &T) -> Result<JsValue, JsError> {
    serde_wasm_bindgen::to_value(v).map_err(js_err)
}

/// A flat `[x0, y0, x1, y1, …]` array as points, refusing odd lengths.
fn points(flat: &[f32]) -> Result<Vec<[f32; 2]>, JsError> {
    if !flat.len().is_multiple_of(2) {
        return Err(JsError::new(
            "a list of points needs an even number of coordinates",
        ));
    }
    Ok(flat.chunks_exact(2).map(|c| [c[0], c[1]]).collect())
}

#[derive(Clone, Copy, PartialEq)]
enum Mode {
    /// The rest pose, with the rig being built.
    Rig,
    Pose,
}

#[wasm_bindgen]
pub struct App {
    doc: Document,
    gpu: Option<Viewport>,
    view: ViewOptions,
    mode: Mode,
    /// Zoom about the view's centre and pan in device pixels.
    zoom: f32,
    pan: [f32; 2],
    size: [u32; 2],
    dpr: f32,
    /// A rig gesture not yet committed (a joint being moved).
    draft_rig: Option<Rig>,
    /// Posed joints shown while a gesture goes on, and the joints it started from.
    preview: Option<Vec<[f32; 2]>>,
    base: Option<Vec<[f32; 2]>>,
    selected: Option<usize>,
    picture_dirty: bool,
    triangles_dirty: bool,
    vertices_dirty: bool,
    overlay_dirty: bool,
    vertex_data: Vec<TexVertex>,
    timings: Timings,
    /// Onion skins drawn on each side of the current frame (0 is off), and the ones made for
    /// the document revision and frame they were made at.
    onion_count: u32,
    onion: Option<(u64, i64, Vec<OnionSkin>)>,
    /// An export on its way.
    export: Option<ExportJob>,
}

#[wasm_bindgen]
impl App {
    /// The document with the built-in sample character, rigged; no viewport yet.
    #[wasm_bindgen(constructor)]
    pub fn new() -> Result<App, JsError> {
        let t0 = now_ms();
        let mut doc = Document::sample(ModelParams::default()).map_err(js_err)?;
        doc.model_mut().stats.build_ms = now_ms() - t0;
        Ok(App {
            doc,
            gpu: None,
            view: ViewOptions::default(),
            mode: Mode::Pose,
            zoom: 1.0,
            pan: [0.0, 0.0],
            size: [1, 1],
            dpr: 1.0,
            draft_rig: None,
            preview: None,
            base: None,
            selected: None,
            picture_dirty: true,
            triangles_dirty: true,
            vertices_dirty: true,
            overlay_dirty: true,
            vertex_data: Vec::new(),
            timings: Timings::default(),
            onion_count: 0,
            onion: None,
            export: None,
        })
    }

    // ---- the viewport ----

    /// Draws into `viewport` from now on (a new one after a lost device); everything is uploaded
    /// again on the next frame.
    pub fn attach(&mut self, mut viewport: Viewport) {
        viewport.resize(self.size[0], self.size[1]);
        self.gpu = Some(viewport);
        self.picture_dirty = true;
        self.touch_all();
    }

    /// Lets go of the viewport (its device is lost); the document stays.
    pub fn detach(&mut self) {
        self.gpu = None;
    }

    /// The renderer in use, or "" without one.
    pub fn backend(&self) -> String {
        self.gpu.as_ref().map(|g| g.backend()).unwrap_or_default()
    }

    /// Why the viewport's device was lost, or `None` while it works.
    pub fn device_lost(&self) -> Option<String> {
        self.gpu
            .as_ref()
            .filter(|g| g.is_lost())
            .map(|g| g.lost_reason())
    }

    /// The canvas is `width`×`height` device pixels at `dpr` device pixels per CSS pixel.
    pub fn resize(&mut self, width: u32, height: u32, dpr: f32) {
        self.size = [width.max(1), height.max(1)];
        self.dpr = if dpr.is_finite() && dpr > 0.0 {
            dpr
        } else {
            1.0
        };
        if let Some(g) = &mut self.gpu {
            g.resize(self.size[0], self.size[1]);
        }
        self.overlay_dirty = true;
    }

    /// Zoom (1 fits the picture) about the view's centre, then a pan in device pixels.
    pub fn set_camera(&mut self, zoom: f32, pan_x: f32, pan_y: f32) {
        if zoom.is_finite() && pan_x.is_finite() && pan_y.is_finite() {
            self.zoom = zoom.clamp(0.1, 64.0);
            self.pan = [pan_x, pan_y];
            self.overlay_dirty = true;
        }
    }

    /// A point on the canvas (device pixels) in image pixels.
    pub fn to_image(&self, x: f32, y: f32) -> Vec<f32> {
        self.fit().to_image([x, y]).to_vec()
    }

    /// Image pixels per device pixel (to turn an on-screen radius into image pixels).
    pub fn image_px_per_device_px(&self) -> f32 {
        1.0 / self.fit().scale.max(1e-6)
    }

    /// Draws one frame, uploading only what changed. Fails if the device was lost. True while a
    /// new picture is still on its way to the GPU (a band of it each frame): draw again.
    pub fn render(&mut self) -> Result<bool, JsError> {
        if let Some(why) = self.device_lost() {
            return Err(JsError::new(&format!(
                "the graphics device was lost ({why})"
            )));
        }
        let fit = self.fit();
        let t0 = now_ms();
        self.upload(&fit);
        let t1 = now_ms();
        let Some(g) = &mut self.gpu else {
            return Ok(false);
        };
        let more = !g.renderer.upload_image(PICTURE_BYTES_PER_FRAME);
        if self.vertices_dirty || self.triangles_dirty || self.overlay_dirty {
            self.timings.upload_ms = t1 - t0;
        }
        self.vertices_dirty = false;
        self.triangles_dirty = false;
        self.overlay_dirty = false;
        let frame = match g.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(t)
            | wgpu::CurrentSurfaceTexture::Suboptimal(t) => t,
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                g.surface.configure(g.renderer.device(), &g.config);
                return Ok(more);
            }
            _ => return Ok(more),
        };
        let view = frame
            .texture
            .create_view(&wgpu::TextureViewDescriptor::default());
        g.renderer
            .render(&view, &fit, self.view.texture, self.view.backdrop);
        g.renderer.queue().present(frame);
        Ok(more)
    }

    // ---- files ----

    /// What to tell the user about the project last opened or restored: one from a newer
    /// minor version opens, keeping what this version does not know.
    pub fn project_note(&self) -> Option<String> {
        self.doc.project_note().map(str::to_string)
    }

    /// Opens a file by its content: a picture, a rig.json or a pose.json. Returns "picture",
    /// "rig" or "pose"; on error nothing changes.
    pub fn open_file(&mut self, bytes: &[u8]) -> Result<String, JsError> {
        let first = bytes.iter().find(|b| !b.is_ascii_whitespace());
        if first != Some(&b'{') {
            let t0 = now_ms();
            self.doc.open(bytes).map_err(js_err)?;
            self.new_deformer();
            self.built_since(t0);
            self.mode = Mode::Rig;
            self.picture_dirty = true;
            self.after_edit();
            return Ok("picture".into());
        }
        let head = &bytes[..bytes.len().min(200)];
        if head
            .windows(PROJECT_FORMAT.len())
            .any(|w| w == PROJECT_FORMAT.as_bytes())
        {
            // A project, even a truncated one, is read as one: its message says what is wrong.
            Project::parse(bytes).map_err(js_err)?;
        }
        let value: serde_json::Value = serde_json::from_slice(bytes)
            .map_err(|e| JsError::new(&format!("not valid JSON: {e}")))?;
        if Project::is_project(&value) || value.get("format").is_some() {
            let project = Project::parse(bytes).map_err(js_err)?;
            self.cancel_gesture();
            self.new_deformer();
            self.doc.open_project(project, None).map_err(js_err)?;
            self.picture_dirty = true;
            self.mode = Mode::Pose;
            self.after_edit();
            return Ok("project".into());
        }
        if value.get("bones").is_some() {
            let rig: Rig = serde_json::from_value(value)
                .map_err(|e| JsError::new(&format!("not a rig file: {e}")))?;
            rig.validate().map_err(js_err)?;
            self.doc.set_rig(Some(rig), "Open a rig").map_err(js_err)?;
            self.new_deformer();
            self.mode = Mode::Pose;
            self.after_edit();
            Ok("rig".into())
        } else if value.get("keys").is_some() {
            let keys: Keys = serde_json::from_value(value)
                .map_err(|e| JsError::new(&format!("not a keys file: {e}")))?;
            self.doc.set_keys(keys).map_err(js_err)?;
            self.mode = Mode::Pose;
            self.after_edit();
            Ok("keys".into())
        } else if value.get("joints").is_some() {
            let pose: Pose = serde_json::from_value(value)
                .map_err(|e| JsError::new(&format!("not a pose file: {e}")))?;
            self.doc
                .set_pose(Some(pose), "Open a pose")
                .map_err(js_err)?;
            self.mode = Mode::Pose;
            self.after_edit();
            Ok("pose".into())
        } else {
            Err(JsError::new(
                "this JSON is neither a rig (joints and bones) nor a pose (joints)",
            ))
        }
    }

    /// Opens a picture decoded and modelled by the page's model worker (`Modeller::open`):
    /// `source` the file's bytes (kept for saving), `rgba` its pixels, `model` its model (JSON).
    pub fn open_built(
        &mut self,
        source: &[u8],
        rgba: Vec<u8>,
        width: u32,
        height: u32,
        model: &str,
    ) -> Result<(), JsError> {
        let picture = image::RgbaImage::from_raw(width, height, rgba)
            .ok_or_else(|| JsError::new("the picture's pixels do not fill its size"))?;
        let model: Model = serde_json::from_str(model).map_err(js_err)?;
        self.doc
            .open_built(picture, source.into(), model)
            .map_err(js_err)?;
        self.new_deformer();
        self.mode = Mode::Rig;
        self.picture_dirty = true;
        self.after_edit();
        Ok(())
    }

    /// Takes a model the worker built (`Modeller::build`) for the picture `serial` named, under
    /// `params` and the brush strokes (JSON), for the command that asks for it next.
    pub fn offer_model(
        &mut self,
        serial: u32,
        params: JsValue,
        strokes: &str,
        model: &str,
    ) -> Result<(), JsError> {
        let params: ModelParams = serde_wasm_bindgen::from_value(params).map_err(js_err)?;
        let strokes: Vec<MaskStroke> = serde_json::from_str(strokes).map_err(js_err)?;
        let model: Model = serde_json::from_str(model).map_err(js_err)?;
        self.doc
            .offer_model(u64::from(serial), params, strokes, model)
            .map_err(js_err)
    }

    /// The brush strokes painted over the mask, as JSON (a list of `MaskStroke`).
    pub fn mask_strokes(&self) -> Result<String, JsError> {
        serde_json::to_string(self.doc.mask_strokes()).map_err(js_err)
    }

    /// Adds to the mask (`add`) or erases from it along `stroke` (flat image points) with a
    /// brush of `radius` image pixels, and re-meshes: one undo step.
    pub fn paint_mask(&mut self, add: bool, radius: f32, stroke: &[f32]) -> Result<(), JsError> {
        let stroke = MaskStroke {
            add,
            radius,
            points: points(stroke)?,
        };
        self.remesh(|d| d.paint_mask(stroke))
    }

    /// The picture's pixels (RGBA, row by row) and its size, to give the model worker.
    pub fn picture_rgba(&self) -> js_sys::Uint8Array {
        // Copied once, straight out of the wasm memory.
        self.doc.picture().as_raw().as_slice().into()
    }

    pub fn picture_width(&self) -> u32 {
        self.doc.picture().width()
    }

    pub fn picture_height(&self) -> u32 {
        self.doc.picture().height()
    }

    // ---- §3.5 export ----

    /// Starts exporting every frame of the timeline as `kind` ("gif", "apng", "sheet",
    /// "frames" or "pixels") with `settings` (`ExportSettings`; the page's video asks for
    /// "pixels" at even sides over a colour). Then call `export_step` until it returns 1 and take
    /// `export_file`.
    pub fn export_begin(&mut self, kind: &str, settings: JsValue) -> Result<(), JsError> {
        let kind = Kind::parse(kind).map_err(js_err)?;
        let settings: ExportSettings = serde_wasm_bindgen::from_value(settings).map_err(js_err)?;
        let Some(g) = &self.gpu else {
            return Err(JsError::new(
                "the renderer is restarting; try again in a moment",
            ));
        };
        let device = g.renderer.device().clone();
        let queue = g.renderer.queue().clone();
        let timeline = self.doc.timeline();
        let plan = Plan {
            count: timeline.length as usize,
            fps: timeline.fps,
            playback: timeline.playback,
            settings,
            sheet_name: "sheet.png".into(),
        };
        self.export = None;
        let m = self.doc.model();
        self.export = Some(
            ExportJob::new(device, queue, m, self.doc.picture_shared(), kind, &plan)
                .map_err(js_err)?,
        );
        Ok(())
    }

    /// The document's export settings (`ExportSettings`), as saved with the project.
    pub fn export_settings(&self) -> Result<JsValue, JsError> {
        to_js(self.doc.export_settings())
    }

    /// Keeps the Export panel's settings with the document (checked first).
    pub fn set_export_settings(&mut self, settings: JsValue) -> Result<(), JsError> {
        let settings: ExportSettings = serde_wasm_bindgen::from_value(settings).map_err(js_err)?;
        self.doc.set_export_settings(settings).map_err(js_err)
    }

    /// The timeline's frames in the order one play shows them (a ping-pong there and back).
    pub fn play_order(&self) -> Vec<u32> {
        let t = self.doc.timeline();
        t.playback
            .sequence(t.length as usize)
            .into_iter()
            .map(|k| k as u32)
            .collect()
    }

    /// One piece of the export's work; how far it is, 0 to 1.
    pub fn export_step(&mut self) -> Result<f64, JsError> {
        let Some(e) = &mut self.export else {
            return Err(JsError::new("no export is running"));
        };
        match e.step(&self.doc, false) {
            Ok(p) => Ok(p),
            Err(err) => {
                self.export = None;
                Err(js_err(err))
            }
        }
    }

    /// The exported file once `export_step` has reached 1.
    pub fn export_file(&self) -> Option<Vec<u8>> {
        self.export
            .as_ref()
            .and_then(|e| e.result())
            .map(|r| r.file.clone())
    }

    /// A sprite sheet's atlas (JSON).
    pub fn export_atlas(&self) -> Option<String> {
        self.export
            .as_ref()
            .and_then(|e| e.result())
            .and_then(|r| r.atlas.clone())
    }

    /// Frame `k` of a finished "pixels" export, as RGBA bytes.
    pub fn export_frame(&self, k: u32) -> Option<Vec<u8>> {
        self.export
            .as_ref()
            .and_then(|e| e.frame(k as usize))
            .map(|img| img.as_raw().clone())
    }

    /// Drops the export (finished or cancelled).
    pub fn export_end(&mut self) {
        self.export = None;
    }

    // ---- the project: a file, and the page's autosave ----

    /// The whole document as one project file, the picture embedded.
    pub fn project_file(&self) -> Result<String, JsError> {
        serde_json::to_string(&self.doc.project(true)).map_err(js_err)
    }

    /// The document without its picture, for the autosave (which stores the picture apart,
    /// once per `picture_serial`).
    pub fn project_state(&self) -> Result<String, JsError> {
        serde_json::to_string(&self.doc.project(false)).map_err(js_err)
    }

    /// The bytes the picture was opened from (none for the built-in sample).
    pub fn picture_file(&self) -> Option<Vec<u8>> {
        self.doc.picture_source().map(<[u8]>::to_vec)
    }

    pub fn picture_serial(&self) -> u32 {
        self.doc.picture_serial() as u32
    }

    /// Replaces the document with an autosaved one (on reload). On failure the document stays.
    pub fn restore(&mut self, state: &str, picture: Option<Vec<u8>>) -> Result<(), JsError> {
        let project = Project::parse(state.as_bytes()).map_err(js_err)?;
        let t0 = now_ms();
        let mut doc = Document::restore(project, picture.as_deref()).map_err(js_err)?;
        doc.model_mut().stats.build_ms = now_ms() - t0;
        self.cancel_gesture();
        self.new_deformer();
        self.doc = doc;
        self.picture_dirty = true;
        self.mode = Mode::Pose;
        self.after_edit();
        Ok(())
    }

    /// Starts again from the built-in sample (undo brings the work before back).
    pub fn open_sample(&mut self) -> Result<(), JsError> {
        self.cancel_gesture();
        self.new_deformer();
        self.doc.open_sample().map_err(js_err)?;
        self.picture_dirty = true;
        self.mode = Mode::Pose;
        self.after_edit();
        Ok(())
    }

    // ---- §4.2 motion onto the character ----

    /// Retargets a tracked motion (track.json, with the bones joining its joints as JSON pairs)
    /// onto the character's rig, as one key a frame at `fps`, its bones following the motion's
    /// `follow` ("turns" or "directions"): one undo step.
    pub fn apply_motion(
        &mut self,
        track: &str,
        bones: &str,
        fps: f32,
        follow: &str,
    ) -> Result<(), JsError> {
        let follow = follow_of(follow)?;
        let track: crate::capture::Track =
            serde_json::from_str(track).map_err(|e| js_err(format!("the track: {e}")))?;
        let bones: Vec<[usize; 2]> =
            serde_json::from_str(bones).map_err(|e| js_err(format!("the bones: {e}")))?;
        self.put_motion(&track, &bones, fps, follow)
    }

    /// Puts the built-in motion `name` on the character, its bones following the motion's
    /// `follow` ("turns" or "directions"); returns the names of the rig's parts the motion had
    /// nothing for (they stay at rest), comma-separated.
    pub fn apply_library_motion(&mut self, name: &str, follow: &str) -> Result<String, JsError> {
        let follow = follow_of(follow)?;
        let motion = crate::capture::library::stored(name).map_err(js_err)?;
        let rig = self
            .doc
            .rig()
            .ok_or_else(|| JsError::new("rig the character before putting a motion on it"))?;
        let exits = exits_of(self.doc.model(), rig);
        let moved = motion.onto_any(rig, &exits, follow).map_err(js_err)?;
        let unmatched: Vec<&str> = moved.unmatched.iter().map(|r| r.name()).collect();
        self.put_keys(moved.keys, motion.fps as f32)?;
        Ok(unmatched.join(", "))
    }

    /// The keys as keys.json.
    pub fn keys_json(&self) -> Result<String, JsError> {
        serde_json::to_string(&self.doc.keys()).map_err(js_err)
    }

    // ---- §3.5 the timeline ----

    /// Shows a frame: its key, or the in-between there (no undo step).
    pub fn go_to(&mut self, frame: i32) -> Result<(), JsError> {
        self.cancel_gesture();
        self.doc.go_to(i64::from(frame)).map_err(js_err)?;
        self.after_edit();
        Ok(())
    }

    /// Makes the pose on screen a key at the current frame.
    pub fn set_key(&mut self) -> Result<(), JsError> {
        self.cancel_gesture();
        self.doc.set_key().map_err(js_err)?;
        self.after_edit();
        Ok(())
    }

    pub fn delete_key(&mut self, frame: i32) -> Result<(), JsError> {
        self.cancel_gesture();
        self.doc.delete_key(i64::from(frame)).map_err(js_err)?;
        self.after_edit();
        Ok(())
    }

    /// Moves the key at `from` to `to` (copies it with `copy`), replacing any key there.
    pub fn move_key(&mut self, from: i32, to: i32, copy: bool) -> Result<(), JsError> {
        self.cancel_gesture();
        self.doc
            .move_key(i64::from(from), i64::from(to), copy)
            .map_err(js_err)?;
        self.after_edit();
        Ok(())
    }

    /// How the in-betweens after the key at `frame` are timed.
    pub fn set_ease(&mut self, frame: i32, ease: JsValue) -> Result<(), JsError> {
        let ease: Ease = serde_wasm_bindgen::from_value(ease).map_err(js_err)?;
        self.doc.set_ease(i64::from(frame), ease).map_err(js_err)?;
        self.after_edit();
        Ok(())
    }

    /// The frame rate, length and playback ("loop", "pingpong" or "once").
    pub fn set_timeline(
        &mut self,
        fps: f32,
        length: u32,
        playback: JsValue,
    ) -> Result<(), JsError> {
        let playback: Playback = serde_wasm_bindgen::from_value(playback).map_err(js_err)?;
        self.doc
            .set_timeline(Timeline {
                fps,
                length,
                playback,
            })
            .map_err(js_err)?;
        self.after_edit();
        Ok(())
    }

    /// Onion skins: the outlines of `count` frames each side of the current one (0 hides them).
    pub fn set_onion(&mut self, count: u32) {
        self.onion_count = count.min(MAX_ONION);
        self.onion = None;
        self.overlay_dirty = true;
    }

    /// The box around the character's mesh at rest, [x0, y0, x1, y1] in picture pixels: its
    /// rig sits inside it as a captured figure's joints sit inside the figure's box.
    pub fn character_box(&self) -> Vec<f32> {
        let v = &self.doc.model().vertices;
        if v.is_empty() {
            return Vec::new();
        }
        let (mut lo, mut hi) = ([f32::INFINITY; 2], [f32::NEG_INFINITY; 2]);
        for p in v {
            for k in 0..2 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        vec![lo[0], lo[1], hi[0], hi[1]]
    }

    /// The rig as rig.json.
    pub fn rig_json(&self) -> Result<String, JsError> {
        let rig = self
            .doc
            .rig()
            .ok_or_else(|| JsError::new("there is no rig to save"))?;
        serde_json::to_string(rig).map_err(js_err)
    }

    /// The current pose (rest if none) as pose.json.
    pub fn pose_json(&self) -> Result<String, JsError> {
        let pose = self.doc.pose_or_rest().map_err(js_err)?;
        serde_json::to_string(&pose).map_err(js_err)
    }

    // ---- settings ----

    /// The mesh settings (`ModelParams`).
    pub fn params(&self) -> Result<JsValue, JsError> {
        to_js(&self.doc.params())
    }

    pub fn set_density(&mut self, density: f32) -> Result<(), JsError> {
        let params = ModelParams {
            density,
            ..self.doc.params()
        };
        self.remesh(|d| d.set_params(params))
    }

    pub fn set_tolerance(&mut self, tolerance: f32) -> Result<(), JsError> {
        let params = ModelParams {
            tolerance,
            ..self.doc.params()
        };
        self.remesh(|d| d.set_params(params))
    }

    /// How the background is found: a `MaskMode` object.
    pub fn set_mask(&mut self, mode: JsValue) -> Result<(), JsError> {
        let mask: MaskMode = serde_wasm_bindgen::from_value(mode).map_err(js_err)?;
        let params = ModelParams {
            mask,
            ..self.doc.params()
        };
        self.remesh(|d| d.set_params(params))
    }

    /// The picture's colour at an image point (the eyedropper), or `None` off the picture.
    pub fn colour_at(&self, x: f32, y: f32) -> Option<Vec<u8>> {
        let p = self.doc.picture();
        if !(x >= 0.0 && y >= 0.0 && x < p.width() as f32 && y < p.height() as f32) {
            return None;
        }
        let px = p.get_pixel(x as u32, y as u32);
        Some(vec![px[0], px[1], px[2]])
    }

    /// What is drawn: a `ViewOptions` object.
    pub fn set_view(&mut self, view: JsValue) -> Result<(), JsError> {
        self.view = serde_wasm_bindgen::from_value(view).map_err(js_err)?;
        self.touch_all();
        Ok(())
    }

    /// Area preservation (paper Fig. 3) on or off.
    pub fn set_preserve_area(&mut self, on: bool) -> Result<(), JsError> {
        let p = crate::deform::DeformParams {
            preserve_area: on,
            ..self.doc.deform_params()
        };
        self.doc.set_deform_params(p).map_err(js_err)?;
        self.after_edit();
        Ok(())
    }

    /// "rig" (build the rig on the rest pose) or "pose".
    pub fn set_mode(&mut self, mode: &str) {
        self.mode = if mode == "rig" { Mode::Rig } else { Mode::Pose };
        self.cancel_gesture();
        self.touch_all();
    }

    // ---- reading ----

    /// The document's `Summary` (undo labels, rig, area, overlaps, …).
    pub fn summary(&self) -> Result<JsValue, JsError> {
        to_js(&self.doc.summary())
    }

    /// The mesh's `ModelStats`.
    pub fn stats(&self) -> Result<JsValue, JsError> {
        to_js(&self.doc.model().stats)
    }

    /// How long the last preview, refinement and upload took (`Timings`).
    pub fn timings(&self) -> Result<JsValue, JsError> {
        to_js(&self.timings)
    }

    pub fn revision(&self) -> u32 {
        self.doc.revision() as u32
    }

    /// The joints shown now (posed, or at rest while rigging), flat.
    pub fn joints(&self) -> Vec<f32> {
        self.shown_joints().into_iter().flatten().collect()
    }

    /// The joint drawn nearest an image point within `radius` image pixels, or -1.
    pub fn joint_at(&self, x: f32, y: f32, radius: f32) -> i32 {
        build::joint_at(&self.shown_joints(), [x, y], radius).map_or(-1, |j| j as i32)
    }

    /// The bone nearest an image point within `radius`, or -1 (rig mode).
    pub fn bone_at(&self, x: f32, y: f32, radius: f32) -> i32 {
        self.doc
            .rig()
            .and_then(|r| build::bone_at(r, [x, y], radius))
            .map_or(-1, |b| b as i32)
    }

    /// Every chain of the rig with its role and where to write it (rig mode: the rest pose).
    pub fn parts(&self) -> Result<JsValue, JsError> {
        let parts = self.doc.rig().map_or_else(Vec::new, |r| {
            roles::parts(&r.roles(), &self.shown_joints(), &r.bones)
        });
        to_js(&parts)
    }

    /// The chain of the bone nearest an image point within `radius`, as a part, or null.
    pub fn chain_at(&self, x: f32, y: f32, radius: f32) -> Result<JsValue, JsError> {
        let Some(rig) = self.doc.rig() else {
            return Ok(JsValue::NULL);
        };
        let Some(chain) = build::bone_at(rig, [x, y], radius)
            .and_then(|b| roles::chain_of_bone(rig.joints.len(), &rig.bones, b))
        else {
            return Ok(JsValue::NULL);
        };
        let part = roles::parts(&rig.roles(), &self.shown_joints(), &rig.bones)
            .into_iter()
            .find(|p| p.joints == chain);
        to_js(&part)
    }

    /// Gives a chain of bones a role (its name in rig.json) or, with "", none: one undo step.
    /// The rig's roles are its own from then on, saved with it.
    pub fn set_chain_role(&mut self, joints: Vec<u32>, role: &str) -> Result<(), JsError> {
        let rig = self.rig_or_empty();
        let chain: Vec<usize> = joints.into_iter().map(|j| j as usize).collect();
        let role = match role {
            "" => None,
            name => Some(
                roles::Role::from_name(name)
                    .ok_or_else(|| JsError::new(&format!("there is no part called {name}")))?,
            ),
        };
        let named = roles::with_role(&rig.roles(), &rig.joints, &rig.bones, &chain, role);
        let rig = Rig {
            roles: Some(named),
            ..rig
        };
        self.commit_rig(rig, "Name a part")
    }

    /// Panics on purpose, so the browser tests can check that a panic leaves a working page
    /// with a banner: only in the build the tests use (the `faults` feature).
    #[cfg(feature = "faults")]
    pub fn panic_for_test(&self) {
        panic!("a panic asked for by the test hook");
    }

    /// The selected joint, or -1.
    pub fn selected(&self) -> i32 {
        self.selected.map_or(-1, |j| j as i32)
    }

    pub fn select(&mut self, joint: i32) {
        self.selected = usize::try_from(joint).ok();
        self.overlay_dirty = true;
    }

    // ---- undo ----

    pub fn undo(&mut self) -> Result<bool, JsError> {
        self.history(Document::undo)
    }

    pub fn redo(&mut self) -> Result<bool, JsError> {
        self.history(Document::redo)
    }

    // ---- rigging ----

    /// Builds a rig from the curve skeleton in one step.
    pub fn auto_rig(&mut self) -> Result<(), JsError> {
        let rig = autorig::auto_rig_of(self.doc.model()).ok_or_else(|| {
            JsError::new("the curve skeleton is too small for a rig: place the joints by hand")
        })?;
        self.commit_rig(rig, "Auto rig")?;
        self.mode = Mode::Pose;
        Ok(())
    }

    pub fn clear_rig(&mut self) -> Result<(), JsError> {
        self.doc.set_rig(None, "Clear the rig").map_err(js_err)?;
        self.mode = Mode::Rig;
        self.after_edit();
        Ok(())
    }

    /// A new joint at an image point, snapped to a suggested joint or a mesh vertex within
    /// `snap` image pixels; returns its index.
    pub fn add_joint(&mut self, x: f32, y: f32, snap: f32) -> Result<u32, JsError> {
        let p = build::snap(self.doc.model(), [x, y], snap);
        let (rig, j) = build::add_joint(&self.rig_or_empty(), p);
        self.commit_rig(rig, "Place a joint")?;
        Ok(j as u32)
    }

    /// Shows rest joint `j` at an image point while it is dragged (commit with `commit_rig_drag`).
    pub fn drag_rest_joint(&mut self, j: u32, x: f32, y: f32, snap: f32) {
        let p = build::snap(self.doc.model(), [x, y], snap);
        self.draft_rig = Some(build::move_joint(&self.rig_or_empty(), j as usize, p));
        self.overlay_dirty = true;
    }

    pub fn commit_rig_drag(&mut self) -> Result<(), JsError> {
        let Some(rig) = self.draft_rig.take() else {
            return Ok(());
        };
        let r = self.commit_rig(rig, "Move a joint");
        self.overlay_dirty = true;
        r
    }

    pub fn add_bone(&mut self, a: u32, b: u32) -> Result<(), JsError> {
        let rig = build::add_bone(&self.rig_or_empty(), a as usize, b as usize).map_err(js_err)?;
        self.commit_rig(rig, "Add a bone")
    }

    /// A bone between the joints at two image points, placing a joint (snapped) at either end
    /// that has none within `radius`: one undo step.
    pub fn connect(
        &mut self,
        ax: f32,
        ay: f32,
        bx: f32,
        by: f32,
        radius: f32,
    ) -> Result<(), JsError> {
        let mut rig = self.rig_or_empty();
        let end = |p: [f32; 2], rig: &mut Rig| match build::joint_at(&rig.joints, p, radius) {
            Some(j) => j,
            None => {
                let (r, j) = build::add_joint(rig, build::snap(self.doc.model(), p, radius));
                *rig = r;
                j
            }
        };
        let a = end([ax, ay], &mut rig);
        let b = end([bx, by], &mut rig);
        if a == b {
            return Err(JsError::new(
                "both ends are the same joint: drag to another joint",
            ));
        }
        let rig = build::add_bone(&rig, a, b).map_err(js_err)?;
        self.commit_rig(rig, "Add a bone")
    }

    pub fn delete_joint(&mut self, j: u32) -> Result<(), JsError> {
        let rig = build::delete_joint(&self.rig_or_empty(), j as usize);
        self.selected = None;
        self.commit_rig(rig, "Delete a joint")
    }

    pub fn delete_bone(&mut self, b: u32) -> Result<(), JsError> {
        let rig = build::delete_bone(&self.rig_or_empty(), b as usize);
        self.commit_rig(rig, "Delete a bone")
    }

    // ---- posing ----

    /// Starts a pose gesture from the committed joints.
    pub fn begin_pose(&mut self) -> Result<(), JsError> {
        let pose = self.doc.pose_or_rest().map_err(js_err)?;
        self.base = Some(pose.joints);
        Ok(())
    }

    /// Joint `j` dragged to an image point (what hangs from it comes along; `keep_length` keeps
    /// its bone's length): previewed, not committed.
    pub fn drag_joint(&mut self, j: u32, x: f32, y: f32, keep_length: bool) -> Result<(), JsError> {
        let (Some(rig), Some(base)) = (self.doc.rig(), &self.base) else {
            return Err(JsError::new("no pose gesture is under way"));
        };
        let joints =
            posing::drag_joint(rig, base, j as usize, [x, y], keep_length).map_err(js_err)?;
        self.show_preview(joints)
    }

    /// A stroke in progress (flat image points): the chain it re-poses, previewed.
    pub fn sketch_preview(&mut self, stroke: &[f32], snap: f32) -> Result<(), JsError> {
        let (Some(rig), Some(base)) = (self.doc.rig(), &self.base) else {
            return Err(JsError::new("no pose gesture is under way"));
        };
        let joints =
            posing::fit_stroke(rig, base, &points(stroke)?, f64::from(snap)).map_err(js_err)?;
        self.show_preview(joints)
    }

    /// Commits the previewed joints as one undo step and refines them with Stage 2.
    pub fn commit_pose(&mut self, label: &str) -> Result<(), JsError> {
        self.base = None;
        let Some(joints) = self.preview.take() else {
            self.cancel_gesture();
            return Ok(());
        };
        let label = if label == "sketch" {
            "Sketch a limb"
        } else {
            "Move a joint"
        };
        let t0 = now_ms();
        let r = self.doc.set_joints(joints, label);
        self.timings.refine_ms = now_ms() - t0;
        self.timings.live_stage2 = self.timings.refine_ms <= LIVE_STAGE2_MS;
        if r.is_err() {
            self.doc.cancel_preview();
        }
        self.after_edit();
        r.map_err(js_err)
    }

    /// Abandons a gesture: the committed shape comes back.
    pub fn cancel_gesture(&mut self) {
        self.base = None;
        self.preview = None;
        self.draft_rig = None;
        self.doc.cancel_preview();
        self.touch_all();
    }

    pub fn reset_pose(&mut self) -> Result<(), JsError> {
        self.cancel_gesture();
        self.doc.set_pose(None, "Reset the pose").map_err(js_err)?;
        self.after_edit();
        Ok(())
    }

    // ---- §3.4 depth and fine tuning ----

    /// The part drawn on top at an image point comes in front of the others.
    pub fn bring_to_front(&mut self, x: f32, y: f32) -> Result<(), JsError> {
        self.doc.bring_to_front([x, y]).map_err(js_err)?;
        self.after_edit();
        Ok(())
    }

    /// A point drag with a falloff `radius` (image pixels), previewed (`commit` false) or
    /// committed as one undo step.
    pub fn tune_drag(
        &mut self,
        from_x: f32,
        from_y: f32,
        to_x: f32,
        to_y: f32,
        radius: f32,
        commit: bool,
    ) -> Result<(), JsError> {
        let tune = Tune::Drag {
            from: [from_x, from_y],
            to: [to_x, to_y],
            radius: radius.max(0.0),
        };
        self.tune(tune, commit)
    }

    /// A sketch curve for the silhouette (flat image points), previewed or committed.
    pub fn tune_curve(&mut self, curve: &[f32], commit: bool) -> Result<(), JsError> {
        let curve = points(curve)?;
        if curve.len() < 2 {
            return Err(JsError::new("draw the curve along the outline you want"));
        }
        self.tune(Tune::Curve(curve), commit)
    }
}

impl App {
    fn fit(&self) -> Fit {
        let m = self.doc.model();
        let f = Fit::contain([m.width, m.height], self.size, MARGIN_CSS_PX * self.dpr);
        let c = [self.size[0] as f32 * 0.5, self.size[1] as f32 * 0.5];
        Fit {
            scale: f.scale * self.zoom,
            offset: [
                c[0] + (f.offset[0] - c[0]) * self.zoom + self.pan[0],
                c[1] + (f.offset[1] - c[1]) * self.zoom + self.pan[1],
            ],
            target: f.target,
        }
    }

    /// Undo or redo: the picture may change too, so everything is uploaded again.
    fn history(
        &mut self,
        step: fn(&mut Document) -> Result<bool, DocError>,
    ) -> Result<bool, JsError> {
        self.cancel_gesture();
        let done = step(&mut self.doc).map_err(js_err)?;
        self.picture_dirty = true;
        self.after_edit();
        Ok(done)
    }

    /// The rig or mesh changed: Stage 2 is not live until a refinement has been timed on it.
    fn put_motion(
        &mut self,
        track: &crate::capture::Track,
        bones: &[[usize; 2]],
        fps: f32,
        follow: Follow,
    ) -> Result<(), JsError> {
        let rig = self
            .doc
            .rig()
            .ok_or_else(|| JsError::new("rig the character before putting a motion on it"))?;
        let exits = exits_of(self.doc.model(), rig);
        let keys = crate::capture::retarget::retarget(track, bones, rig, &exits, follow)
            .map_err(js_err)?;
        self.put_keys(keys, fps)
    }

    fn put_keys(&mut self, keys: Keys, fps: f32) -> Result<(), JsError> {
        self.cancel_gesture();
        self.doc.apply_motion(keys, fps).map_err(js_err)?;
        self.mode = Mode::Pose;
        self.after_edit();
        Ok(())
    }

    fn new_deformer(&mut self) {
        self.timings.live_stage2 = false;
    }

    fn touch_all(&mut self) {
        self.triangles_dirty = true;
        self.vertices_dirty = true;
        self.overlay_dirty = true;
    }

    fn after_edit(&mut self) {
        self.preview = None;
        self.touch_all();
    }

    /// A model built here since `t0` is stamped with its build time; one built by the worker,
    /// or kept from before, already has its own.
    fn built_since(&mut self, t0: f64) {
        let stats = &mut self.doc.model_mut().stats;
        if stats.build_ms == 0.0 {
            stats.build_ms = now_ms() - t0;
        }
    }

    /// A change that re-meshes (settings, brush strokes), timed.
    fn remesh(
        &mut self,
        change: impl FnOnce(&mut Document) -> Result<(), DocError>,
    ) -> Result<(), JsError> {
        self.new_deformer();
        let t0 = now_ms();
        change(&mut self.doc).map_err(js_err)?;
        self.built_since(t0);
        self.after_edit();
        Ok(())
    }

    fn rig_or_empty(&self) -> Rig {
        self.doc.rig().cloned().unwrap_or(Rig {
            joints: Vec::new(),
            bones: Vec::new(),
            roles: None,
        })
    }

    fn commit_rig(&mut self, rig: Rig, label: &'static str) -> Result<(), JsError> {
        self.new_deformer();
        self.draft_rig = None;
        self.doc.set_rig(Some(rig), label).map_err(js_err)?;
        self.after_edit();
        Ok(())
    }

    fn tune(&mut self, tune: Tune, commit: bool) -> Result<(), JsError> {
        let r = if commit {
            self.doc.add_tune(tune)
        } else {
            self.doc.preview_tune(&tune)
        };
        self.after_edit();
        r.map_err(|e: DocError| js_err(e))
    }

    fn show_preview(&mut self, joints: Vec<[f32; 2]>) -> Result<(), JsError> {
        let t0 = now_ms();
        self.doc
            .preview(&joints, self.timings.live_stage2)
            .map_err(js_err)?;
        self.timings.preview_ms = now_ms() - t0;
        // A live Stage 2 that turns out slow for this drag (a warm start can take longer than a
        // cold one) goes back to Stage 1 previews until the next refinement is timed.
        if self.timings.live_stage2 && self.timings.preview_ms > 2.0 * LIVE_STAGE2_MS {
            self.timings.live_stage2 = false;
        }
        self.preview = Some(joints);
        self.vertices_dirty = true;
        self.overlay_dirty = true;
        Ok(())
    }

    fn shown_joints(&self) -> Vec<[f32; 2]> {
        if self.mode == Mode::Rig {
            return self
                .draft_rig
                .as_ref()
                .or(self.doc.rig())
                .map(|r| r.joints.clone())
                .unwrap_or_default();
        }
        if let Some(p) = &self.preview {
            return p.clone();
        }
        self.doc
            .pose_or_rest()
            .map(|p| p.joints)
            .unwrap_or_default()
    }

    /// Makes the onion skins for the current frame again if the document or the frame changed:
    /// the frames `1..=count` before and after, fainter further away.
    fn refresh_onion(&mut self) {
        let (revision, frame) = (self.doc.revision(), self.doc.frame());
        let fresh = matches!(&self.onion, Some((r, f, _)) if *r == revision && *f == frame);
        if !fresh {
            let length = i64::from(self.doc.timeline().length);
            let mut skins = Vec::new();
            if self.doc.deformer().is_ok() && self.doc.key_count() > 0 {
                for k in 1..=i64::from(self.onion_count) {
                    for (f, before) in [(frame - k, true), (frame + k, false)] {
                        if (0..length).contains(&f) {
                            let shape = self.doc.shape_at(f);
                            skins.push(OnionSkin {
                                positions: shape
                                    .positions
                                    .iter()
                                    .map(|p| [p.x as f32, p.y as f32])
                                    .collect(),
                                before,
                                strength: 1.0 - (k - 1) as f32 / (self.onion_count as f32 + 1.0),
                            });
                        }
                    }
                }
            }
            self.onion = Some((revision, frame, skins));
        }
    }

    /// Builds and uploads what changed since the last frame.
    fn upload(&mut self, fit: &Fit) {
        let joints = self.shown_joints();
        if self.overlay_dirty && self.onion_count > 0 {
            self.refresh_onion();
        }
        let onion = self.onion.as_ref().map_or(&[][..], |o| o.2.as_slice());
        let Some(g) = &mut self.gpu else {
            return;
        };
        if self.picture_dirty {
            g.renderer.begin_image(self.doc.picture_shared());
            let m = self.doc.model();
            g.renderer.set_mesh(
                &textured(&m.vertices, &m.vertices, [m.width, m.height]),
                &m.triangles,
                [m.width, m.height],
            );
            self.picture_dirty = false;
        }
        let model = self.doc.model();
        let rest_mode = self.mode == Mode::Rig;
        let shape = self.doc.shape();
        let positions: Vec<[f32; 2]> = if rest_mode || shape.positions.len() != model.vertices.len()
        {
            model.vertices.clone()
        } else {
            shape
                .positions
                .iter()
                .map(|p| [p.x as f32, p.y as f32])
                .collect()
        };
        let deformer = self.doc.deformer().ok();
        if self.triangles_dirty {
            let order = match (deformer, self.doc.depth(), rest_mode) {
                (Some(d), Some(depth), false) => {
                    depth::draw_order(&model.triangles, &d.decomposition().region, &depth)
                }
                _ => model.triangles.clone(),
            };
            g.renderer.set_triangles(&order);
        }
        if self.vertices_dirty {
            let (w, h) = (model.width.max(1) as f32, model.height.max(1) as f32);
            self.vertex_data.clear();
            self.vertex_data
                .extend(
                    positions
                        .iter()
                        .zip(&model.vertices)
                        .map(|(&pos, r)| TexVertex {
                            pos,
                            uv: [r[0] / w, r[1] / h],
                        }),
                );
            g.renderer.set_vertices(&self.vertex_data);
        }
        if self.overlay_dirty {
            let rig = if rest_mode {
                self.draft_rig.as_ref().or(self.doc.rig())
            } else {
                self.doc.rig()
            };
            let scene = Scene {
                model,
                positions: &positions,
                rig,
                joints: Some(&joints),
                region: deformer.map(|d| d.decomposition().region.as_slice()),
                overlapping: if rest_mode { &[] } else { &shape.overlapping },
                selected: self.selected,
                posed: !rest_mode && (!shape.joints.is_empty() || self.preview.is_some()),
                onion: if rest_mode { &[] } else { onion },
            };
            let verts = overlay(&scene, &self.view, fit, self.dpr);
            g.renderer.set_overlay(&verts);
            g.renderer.set_underlay(&underlay(&scene, fit, self.dpr));
        }
    }
}
