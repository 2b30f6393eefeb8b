//! §4 Motion capture in the page: `Capture` holds an opened sequence (its frames, their
//! background masks and the first frame's curve skeleton as the guide for placing joints), and
//! `TrackJob` tracks it step by step inside a worker, so the page can show progress and cancel
//! between steps. Retargeting onto the character is `App::apply_motion`.

use super::js_err;
use crate::capture::background::{cut_out, plain_border, Background, BackgroundKind};
use crate::capture::frames::{decode_within, from_images_within, Frames};
use crate::capture::tracker::{Mode, TrackParams, Tracker};
use crate::capture::{Init, Track, TrackedFrame};
use crate::template::mask::{border_colour, key_out};
use crate::template::ModelParams;
use wasm_bindgen::prelude::*;

/// Most pixels of all frames the page takes (400 MB of RGBA): it holds the frames twice, once to
/// show them and once in the tracking worker.
const PAGE_MAX_PIXELS: u64 = 100_000_000;

/// A sequence from one file (an animated GIF, or a still) or several images, in order.
fn sequence(files: &js_sys::Array) -> Result<Frames, JsError> {
    let bytes: Vec<Vec<u8>> = files
        .iter()
        .map(|f| js_sys::Uint8Array::new(&f).to_vec())
        .collect();
    match bytes.as_slice() {
        [] => Err(JsError::new(
            "choose a GIF or some images to capture motion from",
        )),
        [one] => decode_within(one, PAGE_MAX_PIXELS).map_err(js_err),
        many => from_images_within(many, PAGE_MAX_PIXELS).map_err(js_err),
    }
}

fn parse<T: serde::de::DeserializeOwned>(text: &str, what: &str) -> Result<T, JsError> {
    serde_json::from_str(text).map_err(|e| JsError::new(&format!("{what}: {e}")))
}

#[wasm_bindgen]
pub struct Capture {
    frames: Frames,
    background: Background,
    tolerance: f32,
}

#[wasm_bindgen]
impl Capture {
    /// Opens the sequence in `files` (an array of byte arrays).
    #[wasm_bindgen(constructor)]
    pub fn new(files: js_sys::Array) -> Result<Capture, JsError> {
        let frames = sequence(&files)?;
        // A plain border is keyed out frame by frame (a still figure is not lost to the median);
        // a textured one gets the median.
        let kind = match frames.images.first() {
            Some(f) if plain_border(f) => BackgroundKind::Border,
            _ => BackgroundKind::Median,
        };
        let background = Background::new(&frames.images, kind);
        Ok(Capture {
            frames,
            background,
            tolerance: 48.0,
        })
    }

    pub fn frame_count(&self) -> u32 {
        self.frames.images.len() as u32
    }

    pub fn width(&self) -> u32 {
        self.frames.size().0
    }

    pub fn height(&self) -> u32 {
        self.frames.size().1
    }

    /// The frames a second the sequence plays at (from its mean delay).
    pub fn fps(&self) -> f32 {
        let d = &self.frames.delays_ms;
        let mean = d.iter().map(|&x| f64::from(x)).sum::<f64>() / d.len().max(1) as f64;
        if mean > 0.0 {
            (1000.0 / mean).clamp(1.0, 60.0) as f32
        } else {
            10.0
        }
    }

    /// Frame `i` as RGBA bytes, row by row.
    pub fn frame(&self, i: u32) -> Option<Vec<u8>> {
        self.frames
            .images
            .get(i as usize)
            .map(|f| f.as_raw().clone())
    }

    /// The background model ("median" or "border") and its tolerance (RGB distance).
    pub fn set_background(&mut self, kind: &str, tolerance: f32) -> Result<(), JsError> {
        let kind = match kind {
            "median" => BackgroundKind::Median,
            "border" => BackgroundKind::Border,
            other => return Err(JsError::new(&format!("no background model {other:?}"))),
        };
        if !(0.0..=441.0).contains(&tolerance) {
            return Err(JsError::new("the tolerance must be 0 to 441"));
        }
        if kind != self.background.kind() {
            self.background = Background::new(&self.frames.images, kind);
        }
        self.tolerance = tolerance;
        Ok(())
    }

    /// The background model in use: "median" or "border".
    pub fn background_kind(&self) -> String {
        match self.background.kind() {
            BackgroundKind::Median => "median".into(),
            BackgroundKind::Border => "border".into(),
        }
    }

    /// The box around frame `i`'s character, [x0, y0, x1, y1], told from the frame's border
    /// colour (what a rig is fitted into); the whole frame if nothing stands out.
    pub fn character_box(&self, i: u32) -> Vec<f32> {
        let Some(f) = self.frames.images.get(i as usize) else {
            return Vec::new();
        };
        let (w, h) = f.dimensions();
        let m = key_out(f, border_colour(f), self.tolerance);
        let (mut x0, mut y0, mut x1, mut y1) = (w, h, 0, 0);
        for (k, &v) in m.data.iter().enumerate() {
            if v != 0 {
                let (x, y) = (k as u32 % w, k as u32 / w);
                (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x), y1.max(y));
            }
        }
        if x1 <= x0 || y1 <= y0 {
            return vec![0.0, 0.0, w as f32 - 1.0, h as f32 - 1.0];
        }
        vec![x0 as f32, y0 as f32, x1 as f32, y1 as f32]
    }

    /// Frame `i`'s mask: 1 for the character's pixels, 0 for the background.
    pub fn mask(&self, i: u32) -> Option<Vec<u8>> {
        let f = self.frames.images.get(i as usize)?;
        Some(self.background.mask(f, self.tolerance).data)
    }

    /// The first frame's curve skeleton (its masked character through the template model), as
    /// polylines flattened to x, y pairs with NaN, NaN between them; empty if no character shows.
    pub fn guide(&self) -> Vec<f32> {
        let Some(first) = self.frames.images.first() else {
            return Vec::new();
        };
        let picture = cut_out(first, &self.background.mask(first, self.tolerance));
        let Ok(model) = crate::build_model(&picture, &ModelParams::default()) else {
            return Vec::new();
        };
        let mut out = Vec::new();
        for line in &model.skeleton.polylines {
            for p in line {
                out.extend([p[0], p[1]]);
            }
            out.extend([f32::NAN, f32::NAN]);
        }
        out
    }

    /// Checks init.json's text against the first frame (the rectangles inside it, the bones
    /// joining them): the message says what is wrong.
    pub fn check_init(&self, init: &str) -> Result<(), JsError> {
        let init: Init = parse(init, "the joint rectangles")?;
        let (w, h) = self.frames.size();
        init.validate(w, h).map_err(js_err)
    }
}

/// Tracking in steps: from the first frame with init.json's rectangles, or again from a corrected
/// frame (keeping the frames before it).
#[wasm_bindgen]
pub struct TrackJob {
    frames: Frames,
    tracker: Tracker,
    out: Vec<TrackedFrame>,
    /// The frame tracked from (the reference), and the next to track.
    start: usize,
    next: usize,
}

#[wasm_bindgen]
impl TrackJob {
    /// `from` is 0 for a fresh track; otherwise `track` (track.json) holds the frames before it
    /// and `joints` (x, y pairs) the corrected joints at `from`.
    #[wasm_bindgen(constructor)]
    pub fn new(
        files: js_sys::Array,
        init: &str,
        mode: &str,
        radius: u32,
        from: u32,
        joints: &[f32],
        track: &str,
    ) -> Result<TrackJob, JsError> {
        let frames = sequence(&files)?;
        let init: Init = parse(init, "the joint rectangles")?;
        let mode = match mode {
            "paper" => Mode::Paper,
            "robust" => Mode::Robust,
            "figure" => Mode::Figure,
            other => return Err(JsError::new(&format!("no tracking mode {other:?}"))),
        };
        let params = TrackParams {
            radius,
            mode,
            ..TrackParams::default()
        };
        let from = from as usize;
        let (tracker, out) = if from == 0 {
            crate::capture::tracker::enough_frames(frames.images.len()).map_err(js_err)?;
            let (w, h) = frames.size();
            init.validate(w, h).map_err(js_err)?;
            let t = Tracker::new(&frames.images, &init, params).map_err(js_err)?;
            let first = t.reference();
            (t, vec![first])
        } else {
            let before: Track = parse(track, "the track")?;
            if before.frames.len() < from {
                return Err(JsError::new(
                    "the track is shorter than the corrected frame",
                ));
            }
            let joints: Vec<[f32; 2]> = joints.chunks_exact(2).map(|c| [c[0], c[1]]).collect();
            let t =
                Tracker::resume(&frames.images, from, &init, &joints, params).map_err(js_err)?;
            let mut out = before.frames[..from].to_vec();
            out.push(t.reference());
            (t, out)
        };
        Ok(TrackJob {
            start: from,
            next: from + 1,
            frames,
            tracker,
            out,
        })
    }

    /// Tracks up to `count` more frames; returns the share done (1 when finished).
    pub fn step(&mut self, count: u32) -> f64 {
        let end = (self.next + count as usize).min(self.frames.images.len());
        while self.next < end {
            let f = self.tracker.step(&self.frames.images[self.next]);
            self.out.push(f);
            self.next += 1;
            if self.next == self.frames.images.len() {
                let from = self.start;
                self.tracker
                    .finish(&self.frames.images[from..], &mut self.out[from..]);
            }
        }
        self.out.len() as f64 / self.frames.images.len().max(1) as f64
    }

    /// The track so far as track.json.
    pub fn result(&self) -> Result<String, JsError> {
        serde_json::to_string(&Track {
            frames: self.out.clone(),
            backdrop: self.tracker.backdrop(),
        })
        .map_err(js_err)
    }
}
