//! The wasm timing page's measurements (§5's timing comparison, in the browser): the template
//! build and both deformation stages, timed with the page's clock.

use super::{js_err, now_ms};
use crate::template::ModelParams;
use wasm_bindgen::prelude::*;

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
    let picture = crate::sample::character(size.clamp(16, 4096));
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
    use crate::sample;
    #[derive(serde::Serialize)]
    struct Timing {
        vertices: usize,
        joint_vertices: usize,
        unknowns: usize,
        iterations: usize,
        precompute_ms: f64,
        stage1_ms: Vec<f64>,
        stage2_ms: Vec<f64>,
        /// Stage 2 while dragging: warm-started from the pose one step before (95% of the way
        /// from rest), carried onto this one, as the page does.
        warm_ms: Vec<f64>,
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
    let mut solved = (0, 0);
    for _ in 0..runs.clamp(1, 100) {
        let t0 = now_ms();
        let s1 = d.stage1(&frames);
        let t1 = now_ms();
        let r = d.stage2(&frames, &s1, None);
        stage1_ms.push(t1 - t0);
        stage2_ms.push(now_ms() - t1);
        iterations = r.iterations;
        solved = (r.unknowns, r.joint_vertices);
    }
    let mut warm_ms = Vec::new();
    let before = rig.interpolate(&rig.joints, &pose.joints, 0.95);
    if let Ok(prev) = d.pose_frames(&crate::rig::Pose::new(before)) {
        let solved = d.stage2(&prev, &d.stage1(&prev), None).positions;
        for _ in 0..runs.clamp(1, 100) {
            let t0 = now_ms();
            let s1 = d.stage1(&frames);
            let warm = d.carried(&prev, &solved, &frames);
            let _ = d.stage2(&frames, &s1, Some(&warm));
            warm_ms.push(now_ms() - t0);
        }
    }
    let t = Timing {
        vertices: model.vertices.len(),
        joint_vertices: solved.1,
        unknowns: solved.0,
        iterations,
        precompute_ms,
        stage1_ms,
        stage2_ms,
        warm_ms,
    };
    serde_wasm_bindgen::to_value(&t).map_err(js_err)
}

/// The wasm timing page's tracking measurement: 10 joints, 15×15 templates, r = 16, through a
/// synthetic `frames`-frame sequence, `runs` times, in `mode` ("paper" or "robust"; "figure":
/// a walking figure of 15 joints at 512 px, r = 24); the times
/// are per run (frames a second = (frames − 1) / time).
#[wasm_bindgen]
pub fn time_track(frames: u32, mode: &str, runs: u32) -> Result<JsValue, JsError> {
    use crate::capture::figure::Params as FigureParams;
    use crate::capture::tracker::{track, Mode, TrackParams};
    #[derive(serde::Serialize)]
    struct Timing {
        frames: usize,
        joints: usize,
        times_ms: Vec<f64>,
    }
    // "figure-frames": the figure mode without its whole-clip pass, timed beside it.
    let whole = if mode == "figure-frames" {
        0
    } else {
        FigureParams::default().whole
    };
    let mode = match mode {
        "paper" => Mode::Paper,
        "figure" | "figure-frames" => Mode::Figure,
        _ => Mode::Robust,
    };
    // The figure mode on a walking figure of 15 joints at 512 px, the joint modes on ten discs.
    let n = frames.clamp(2, 300) as usize;
    let (seq, init) = if mode == Mode::Figure {
        crate::capture::synthetic::walking_figure(n)
    } else {
        crate::capture::synthetic::ten_joints(n)
    };
    let mut times_ms = Vec::new();
    for _ in 0..runs.clamp(1, 50) {
        let t0 = now_ms();
        track(
            &seq,
            &init,
            TrackParams {
                radius: if mode == Mode::Figure { 24 } else { 16 },
                mode,
                figure: FigureParams {
                    whole,
                    ..FigureParams::default()
                },
                ..TrackParams::default()
            },
        )
        .map_err(js_err)?;
        times_ms.push(now_ms() - t0);
    }
    let t = Timing {
        frames: seq.len(),
        joints: init.rects.len(),
        times_ms,
    };
    serde_wasm_bindgen::to_value(&t).map_err(js_err)
}

/// The wasm timing page's motion-capture measurement (§4.2): a `frames`-frame take at 120 fps
/// (the CMU library's rate) parsed, then posed and seen flat at 24 fps, then its first 30 s put
/// on the sample character's timeline (made a motion, retargeted chain by chain, its feet kept on
/// the ground, and checked in as keys), each `runs` times, in milliseconds.
#[wasm_bindgen]
pub fn time_bvh(frames: u32, runs: u32) -> Result<JsValue, JsError> {
    use crate::capture::bvh::synthetic::{take, Act, Convention};
    use crate::capture::bvh::{self, Choices};
    #[derive(serde::Serialize)]
    struct Timing {
        frames: usize,
        joints: usize,
        bytes: usize,
        parse_ms: Vec<f64>,
        project_ms: Vec<f64>,
        apply_ms: Vec<f64>,
        keys: usize,
    }
    let text = bvh::write::write(&take(
        Convention::Cmu,
        Act::Walk,
        frames.clamp(2, 20_000) as usize,
        120.0,
        false,
    ));
    let mut doc = crate::doc::Document::sample(ModelParams::default()).map_err(js_err)?;
    doc.set_rig(Some(crate::sample::rig(512).map_err(js_err)?), "Rig")
        .map_err(js_err)?;
    doc.set_timeline(crate::doc::Timeline {
        fps: 24.0,
        ..doc.timeline()
    })
    .map_err(js_err)?;
    doc.add_motion("take.bvh", text.clone()).map_err(js_err)?;
    let mut t = Timing {
        frames: 0,
        joints: 0,
        bytes: text.len(),
        parse_ms: Vec::new(),
        project_ms: Vec::new(),
        apply_ms: Vec::new(),
        keys: 0,
    };
    for _ in 0..runs.clamp(1, 20) {
        let t0 = now_ms();
        let parsed = bvh::parse(&text).map_err(js_err)?;
        let t1 = now_ms();
        let made = bvh::motion::import(&parsed, "take", &Choices::default(), 24).map_err(js_err)?;
        let t2 = now_ms();
        let thirty = Choices {
            end: Some(30.0),
            ..Choices::default()
        };
        doc.apply_motion_file("take.bvh", thirty).map_err(js_err)?;
        let t3 = now_ms();
        t.parse_ms.push(t1 - t0);
        t.project_ms.push(t2 - t1);
        t.apply_ms.push(t3 - t2);
        t.frames = parsed.frames.len();
        t.joints = parsed.joints.len();
        t.keys = doc.keys().keys.len();
        drop(made);
    }
    serde_wasm_bindgen::to_value(&t).map_err(js_err)
}
