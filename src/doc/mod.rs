//! §3 The user's document: the template picture and its mesh settings, the rig, the §3.5 keys
//! (each a pose with its §3.4 edits) and timeline, and the deformation settings. Every edit is a
//! command on an undo stack (a whole drag or stroke is one command); each command records the
//! state before it, so undo and redo swap whole states and rebuild what derives from them (the
//! model, the deformer, the shape) from scratch. A command that fails leaves the document as it
//! was, so a bad file or gesture never costs the user's work.

mod motions;
mod project;
mod timeline;

pub use project::{Project, FORMAT as PROJECT_FORMAT, VERSION as PROJECT_VERSION};
use timeline::{Around, SolvedKey};
pub use timeline::{Playback, Timeline, FPS_RANGE};

use crate::deform::{depth, DeformError, DeformParams, Deformer};
use crate::export::settings::ExportSettings;
use crate::rig::{posing, Key, Pose, Rig, RigError, Tune};
use crate::sample;
use crate::template::mask::decode_image;
use crate::template::{build_model_with, Extras, MaskStroke, Model, ModelParams, TemplateError};
use glam::DVec2;
use image::RgbaImage;
use std::cell::RefCell;
use std::sync::Arc;

#[derive(Debug, thiserror::Error)]
pub enum DocError {
    #[error(transparent)]
    Template(#[from] TemplateError),
    #[error(transparent)]
    Deform(#[from] DeformError),
    #[error(transparent)]
    Rig(#[from] RigError),
    #[error(transparent)]
    Gesture(#[from] posing::GestureError),
    #[error("make a rig first: {0}")]
    NoRig(String),
    #[error("{0}")]
    Json(String),
}

/// Most steps kept for undo.
const UNDO_LIMIT: usize = 200;

/// What one undo step restores.
#[derive(Clone, Debug, PartialEq)]
struct State {
    picture: Arc<RgbaImage>,
    /// The bytes the picture was opened from, kept for saving the project (`None` for the
    /// built-in sample, which is drawn again instead).
    source: Option<Arc<[u8]>>,
    params: ModelParams,
    /// Brush strokes painted over the mask by hand, in order.
    strokes: Arc<Vec<MaskStroke>>,
    /// The rig as far as the user has built it: joints may still lack bones.
    rig: Option<Rig>,
    /// The key poses, in frame order (one frame each). The pose being edited is the key at the
    /// current frame; a frame without one shows the in-between of the keys around it.
    keys: Vec<Key>,
    deform: DeformParams,
    timeline: Timeline,
}

/// The shape on screen: the posed mesh, whether Stage 2 has refined it, and its measures.
#[derive(Clone, Debug, Default)]
pub struct Shape {
    pub positions: Vec<DVec2>,
    pub refined: bool,
    pub stage2_iterations: usize,
    /// The vertices Stage 2 solved for in this shape (0 when it did not run).
    pub unknowns: usize,
    /// Triangles of different regions that overlap (after refinement only; §3.4).
    pub overlapping: Vec<u32>,
    /// The joints the shape is posed at (empty for the rest mesh), to carry it onto the next
    /// pose as a warm start.
    pub joints: Vec<[f32; 2]>,
}

pub struct Document {
    state: State,
    model: Model,
    deformer: Option<Deformer>,
    /// Why there is no deformer although there is a rig (no bones yet, …).
    rig_problem: Option<String>,
    /// The shape of the committed state, kept so previews and cancels need no solve.
    committed: Shape,
    /// The shape on screen: the committed one, or a preview while a gesture goes on.
    shape: Shape,
    undo: Vec<(&'static str, State)>,
    redo: Vec<(&'static str, State)>,
    revision: u64,
    /// The frame on screen: where poses are edited and keys set. Not part of an undo step.
    frame: i64,
    /// Counts the pictures entered, so a saver can tell when the picture's bytes changed.
    picture_serial: u64,
    /// Keys solved (both stages and their edits) under the current deformer, for in-betweens.
    solved: RefCell<Vec<SolvedKey>>,
    /// Models of recent states and models built elsewhere (the page's worker), so undo and a
    /// model offered ahead of its command need no build.
    models: Vec<(ModelKey, Model)>,
    /// How the animation is exported: saved with the project, not an undo step.
    export: ExportSettings,
    /// Motion-capture files opened into the project (§4.2): saved with it, not an undo step.
    motions: Vec<crate::capture::bvh::MotionFile>,
    /// Fields of the opened project this version does not know, written back as they were.
    unknown: serde_json::Map<String, serde_json::Value>,
    /// The minor version of the opened project (`project::MINOR` or newer).
    minor: u32,
    /// What the user should be told about the project last opened.
    note: Option<String>,
}

/// What a model is built from: the picture (by identity), its settings and the brush strokes.
#[derive(Clone, Debug)]
struct ModelKey {
    picture: Arc<RgbaImage>,
    params: ModelParams,
    strokes: Arc<Vec<MaskStroke>>,
}

impl ModelKey {
    fn of(s: &State) -> Self {
        ModelKey {
            picture: s.picture.clone(),
            params: s.params,
            strokes: s.strokes.clone(),
        }
    }

    fn same(&self, other: &ModelKey) -> bool {
        Arc::ptr_eq(&self.picture, &other.picture)
            && self.params == other.params
            && (Arc::ptr_eq(&self.strokes, &other.strokes) || self.strokes == other.strokes)
    }
}

/// Models kept besides the current one.
const MODELS_KEPT: usize = 4;

/// Side of the built-in sample picture.
pub const SAMPLE_SIZE: u32 = 512;

/// How long the page's last edits took (measured by the page's clock; the core has none), for
/// the status line and the timing script.
#[derive(Clone, Copy, Debug, Default, serde::Serialize)]
#[cfg_attr(test, derive(ts_rs::TS), ts(export))]
pub struct Timings {
    /// Stage 1 (and Stage 2 when live) of the last preview.
    pub preview_ms: f64,
    /// From release to the refined shape: Stage 2, fine tuning and the overlap check.
    pub refine_ms: f64,
    /// Building vertex data and uploading it in the last frame.
    pub upload_ms: f64,
    /// Stage 2 runs during drags (the last refinement fitted in the frame budget).
    pub live_stage2: bool,
}

/// A summary of the document for the page: what can be undone, what the rig and shape are like.
#[cfg_attr(test, derive(ts_rs::TS), ts(export))]
#[derive(Clone, Debug, serde::Serialize)]
pub struct Summary {
    pub revision: u32,
    pub undo: Option<String>,
    pub redo: Option<String>,
    pub joints: usize,
    pub bones: usize,
    /// The rig can deform the character.
    pub rigged: bool,
    pub rig_problem: Option<String>,
    /// There are keys (the character is posed somewhere on the timeline).
    pub posed: bool,
    /// The frame on screen, whether a key sits there, the frames of every key and how the
    /// segment after each is timed.
    #[cfg_attr(test, ts(type = "number"))]
    pub frame: i64,
    pub keyed: bool,
    #[cfg_attr(test, ts(type = "number[]"))]
    pub keys: Vec<i64>,
    pub eases: Vec<crate::rig::Ease>,
    pub timeline: Timeline,
    pub refined: bool,
    /// Area of the shape over the rest area (1 is kept).
    pub area_ratio: f64,
    pub inverted_triangles: usize,
    /// The motion-capture files opened into the project, by name.
    pub motions: Vec<String>,
    /// Triangles that overlap another part.
    pub overlaps: usize,
    pub stage2_iterations: usize,
    pub preserve_area: bool,
    /// The vertices Stage 2 solved for in the shape on screen.
    pub unknowns: usize,
}

impl Document {
    pub fn from_picture(picture: RgbaImage, params: ModelParams) -> Result<Self, TemplateError> {
        let model = build_model_with(&picture, &params, Extras::default())?;
        let shape = rest_shape(&model);
        Ok(Document {
            state: State {
                picture: Arc::new(picture),
                source: None,
                params,
                strokes: Arc::default(),
                rig: None,
                keys: Vec::new(),
                deform: DeformParams::default(),
                timeline: Timeline::default(),
            },
            model,
            deformer: None,
            rig_problem: None,
            committed: shape.clone(),
            shape,
            undo: Vec::new(),
            redo: Vec::new(),
            revision: 0,
            frame: 0,
            picture_serial: 0,
            solved: RefCell::new(Vec::new()),
            models: Vec::new(),
            export: ExportSettings::default(),
            motions: Vec::new(),
            unknown: serde_json::Map::new(),
            minor: 0,
            note: None,
        })
    }

    /// The built-in character, rigged (its rig is in `assets/`).
    pub fn sample(params: ModelParams) -> Result<Self, DocError> {
        let mut d = Self::from_picture(sample::character(SAMPLE_SIZE), params)?;
        let rig = sample::rig(SAMPLE_SIZE).map_err(|e| DocError::Json(e.to_string()))?;
        let mut state = d.state.clone();
        state.rig = Some(rig);
        d.enter(state)?;
        Ok(d)
    }

    // ---- commands (each one undo step) ----

    /// Replaces the picture with the decoded bytes; the rig and pose are for the old picture and
    /// go with it (undo brings them back). The density follows the new character's size.
    pub fn open(&mut self, bytes: &[u8]) -> Result<(), DocError> {
        let picture = decode_image(bytes)?;
        let model = build_model_with(&picture, &ModelParams::default(), Extras::auto_density())?;
        self.open_built(picture, bytes.into(), model)
    }

    /// [`Document::open`] for a picture decoded and modelled elsewhere (the page's worker, with
    /// [`build_model_with`] and [`Extras::auto_density`]): `source` the file's bytes, `model` its
    /// model.
    pub fn open_built(
        &mut self,
        picture: RgbaImage,
        source: Arc<[u8]>,
        model: Model,
    ) -> Result<(), DocError> {
        if (model.width, model.height) != picture.dimensions() {
            return Err(DocError::Json("the model is not of this picture".into()));
        }
        let mut s = self.state.clone();
        // A new picture has its own background, no brush strokes, and the density chosen for it.
        s.params = ModelParams {
            density: model.stats.density,
            ..ModelParams::default()
        };
        s.picture = Arc::new(picture);
        s.source = Some(source);
        s.strokes = Arc::default();
        s.rig = None;
        s.keys.clear();
        self.keep_model(ModelKey::of(&s), model);
        self.command("Open picture", s)
    }

    /// Starts again from the built-in sample character and its rig (one undo step, so the work
    /// before it comes back with undo).
    pub fn open_sample(&mut self) -> Result<(), DocError> {
        let rig = sample::rig(SAMPLE_SIZE).map_err(|e| DocError::Json(e.to_string()))?;
        let mut s = self.state.clone();
        s.picture = Arc::new(sample::character(SAMPLE_SIZE));
        s.source = None;
        s.params = ModelParams::default();
        s.strokes = Arc::default();
        s.rig = Some(rig);
        s.keys.clear();
        s.timeline = Timeline::default();
        let frame = std::mem::replace(&mut self.frame, 0);
        let r = self.command("Open the sample", s);
        if r.is_err() {
            self.frame = frame;
        }
        r
    }

    /// Re-meshes with new settings (density, background); the rig and pose stay.
    pub fn set_params(&mut self, params: ModelParams) -> Result<(), DocError> {
        let mut s = self.state.clone();
        s.params = params;
        self.command("Change the mesh", s)
    }

    /// Paints a brush stroke over the mask (adding to the character or erasing from it) and
    /// re-meshes: one undo step. The rig and pose stay.
    pub fn paint_mask(&mut self, stroke: MaskStroke) -> Result<(), DocError> {
        stroke.check().map_err(DocError::Json)?;
        crate::template::brush::check_count(self.state.strokes.len() + 1)
            .map_err(DocError::Json)?;
        let label = if stroke.add {
            "Add to the mask"
        } else {
            "Erase from the mask"
        };
        let mut s = self.state.clone();
        s.strokes = Arc::new(s.strokes.iter().cloned().chain([stroke]).collect());
        self.command(label, s)
    }

    /// The brush strokes painted over the mask, in order.
    pub fn mask_strokes(&self) -> &[MaskStroke] {
        &self.state.strokes
    }

    /// Takes a model built elsewhere (the page's worker) for the picture on screen — the one
    /// [`Document::picture_serial`] named when the build was asked for — with these settings
    /// and strokes, so the command that asks for it needs no build. A model for another picture
    /// is refused.
    pub fn offer_model(
        &mut self,
        picture_serial: u64,
        params: ModelParams,
        strokes: Vec<MaskStroke>,
        model: Model,
    ) -> Result<(), DocError> {
        if picture_serial != self.picture_serial
            || (model.width, model.height) != self.state.picture.dimensions()
        {
            return Err(DocError::Json(
                "the model was built for another picture".into(),
            ));
        }
        let key = ModelKey {
            picture: self.state.picture.clone(),
            params,
            strokes: Arc::new(strokes),
        };
        self.keep_model(key, model);
        Ok(())
    }

    /// Sets the rig (`None` removes it). A rig still being built may have joints and no bones;
    /// anything else wrong with it (bad indices, cycles, joints off the picture) is refused. Unless
    /// the bones stay as they were, the keys go (undo brings them back): a pose belongs to the
    /// skeleton it was made for.
    pub fn set_rig(&mut self, rig: Option<Rig>, label: &'static str) -> Result<(), DocError> {
        if let Some(r) = &rig {
            match r.validate() {
                Ok(()) | Err(RigError::NoBones) => {}
                Err(e) => return Err(e.into()),
            }
            r.check_fits(self.model.width, self.model.height)?;
        }
        let mut s = self.state.clone();
        // Keys survive a change that keeps the bones (a rest joint moved); any other change
        // makes them poses of another skeleton.
        let same_bones = match (&s.rig, &rig) {
            (Some(a), Some(b)) => a.bones == b.bones && a.joints.len() == b.joints.len(),
            _ => false,
        };
        if !same_bones {
            s.keys.clear();
        }
        s.rig = rig;
        self.command(label, s)
    }

    /// Sets the pose (joints and edits) at the current frame, making it a key there; `None`
    /// removes the key (the frame then shows the in-between, or the rest pose without keys).
    pub fn set_pose(&mut self, pose: Option<Pose>, label: &'static str) -> Result<(), DocError> {
        if let Some(p) = &pose {
            let d = self.deformer()?;
            d.check_joints(&p.joints)?;
            p.edits.validate(d.rig())?;
        }
        let mut s = self.state.clone();
        let at = s.keys.iter().position(|k| k.frame == self.frame);
        match (pose, at) {
            (Some(p), Some(i)) => {
                s.keys[i].joints = p.joints;
                s.keys[i].edits = p.edits;
            }
            (Some(p), None) => {
                let i = s.keys.partition_point(|k| k.frame < self.frame);
                s.keys.insert(
                    i,
                    Key {
                        frame: self.frame,
                        joints: p.joints,
                        edits: p.edits,
                        ..Default::default()
                    },
                );
            }
            (None, Some(i)) => {
                s.keys.remove(i);
            }
            (None, None) => return Ok(()),
        }
        self.command(label, s)
    }

    /// Moves the posed joints, keeping the pose's edits.
    pub fn set_joints(
        &mut self,
        joints: Vec<[f32; 2]>,
        label: &'static str,
    ) -> Result<(), DocError> {
        let mut pose = self.pose_or_rest()?;
        pose.joints = joints;
        self.set_pose(Some(pose), label)
    }

    pub fn set_deform_params(&mut self, params: DeformParams) -> Result<(), DocError> {
        let mut s = self.state.clone();
        s.deform = params;
        self.command(
            if params.preserve_area {
                "Keep the area"
            } else {
                "Let the area change"
            },
            s,
        )
    }

    /// §3.4 The region drawn on top at `point` comes in front of every other.
    pub fn bring_to_front(&mut self, point: [f32; 2]) -> Result<(), DocError> {
        let d = self.deformer()?;
        let mut pose = self.pose_or_rest()?;
        let mut depth = d.depth_for(&pose.edits);
        let region = &d.decomposition().region;
        let Some(r) = depth::pick(
            &self.shape.positions,
            d.triangles(),
            region,
            &depth,
            DVec2::new(f64::from(point[0]), f64::from(point[1])),
        ) else {
            return Ok(());
        };
        depth::to_front(&mut depth, r);
        pose.edits.depth = Some(depth);
        self.set_pose(Some(pose), "Bring to front")
    }

    /// §3.4 A fine-tuning gesture (sketch curve or drag) added to the pose.
    pub fn add_tune(&mut self, tune: Tune) -> Result<(), DocError> {
        let mut pose = self.pose_or_rest()?;
        let label = match tune {
            Tune::Curve(_) => "Reshape the outline",
            Tune::Drag { .. } => "Drag a point",
        };
        pose.edits.tune.push(tune);
        self.set_pose(Some(pose), label)
    }

    pub fn undo(&mut self) -> Result<bool, DocError> {
        self.step(false)
    }

    pub fn redo(&mut self) -> Result<bool, DocError> {
        self.step(true)
    }

    /// One step back (or forward with `forward`): the state at the top of that stack comes in and
    /// the current one goes on the other; if it cannot be entered, both stacks stay as they were.
    fn step(&mut self, forward: bool) -> Result<bool, DocError> {
        let popped = if forward {
            self.redo.pop()
        } else {
            self.undo.pop()
        };
        let Some((label, state)) = popped else {
            return Ok(false);
        };
        let now = self.state.clone();
        let entered = self.enter(state.clone());
        let (back, other) = if forward {
            (&mut self.redo, &mut self.undo)
        } else {
            (&mut self.undo, &mut self.redo)
        };
        match entered {
            Ok(()) => {
                other.push((label, now));
                self.revision += 1;
                Ok(true)
            }
            Err(e) => {
                back.push((label, state));
                Err(e)
            }
        }
    }

    // ---- previews (no undo step: what the pointer shows before it is let go) ----

    /// Shows the character at `joints` without committing them: Stage 1 only, or with
    /// `stage2` both stages warm-started from the shape on screen. The pose's edits are left
    /// out until the joints are committed.
    pub fn preview(&mut self, joints: &[[f32; 2]], stage2: bool) -> Result<(), DocError> {
        let d = self.deformer()?;
        let pose = Pose::new(joints.to_vec());
        let frames = d.pose_frames(&pose)?;
        let stage1 = d.stage1(&frames);
        let (positions, iterations, unknowns) = if stage2 {
            let last = &self.shape;
            let warm =
                (last.positions.len() == stage1.len() && !last.joints.is_empty()).then(|| {
                    let before = d.rig().pose_frames(&last.joints);
                    d.carried(&before, &last.positions, &frames)
                });
            let r = d.stage2(&frames, &stage1, warm.as_deref());
            (r.positions, r.iterations, r.unknowns)
        } else {
            (stage1, 0, 0)
        };
        self.shape = Shape {
            positions,
            refined: stage2,
            stage2_iterations: iterations,
            unknowns,
            overlapping: Vec::new(),
            joints: joints.to_vec(),
        };
        Ok(())
    }

    /// Shows a fine-tuning gesture on the committed shape without committing it.
    pub fn preview_tune(&mut self, tune: &Tune) -> Result<(), DocError> {
        let d = self.deformer()?;
        let pose = self.pose_or_rest()?;
        let frames = d.pose_frames(&pose)?;
        let mut shape = self.committed.clone();
        d.tune(&frames, &mut shape.positions, std::slice::from_ref(tune));
        shape.overlapping.clear();
        self.shape = shape;
        Ok(())
    }

    /// Puts the committed shape back on screen (a gesture was abandoned).
    pub fn cancel_preview(&mut self) {
        self.shape = self.committed.clone();
    }

    // ---- reading ----

    pub fn picture(&self) -> &RgbaImage {
        &self.state.picture
    }

    /// The picture, shared (the renderer sends it to the GPU over several frames).
    pub fn picture_shared(&self) -> Arc<RgbaImage> {
        self.state.picture.clone()
    }

    pub fn params(&self) -> ModelParams {
        self.state.params
    }

    pub fn deform_params(&self) -> DeformParams {
        self.state.deform
    }

    pub fn model(&self) -> &Model {
        &self.model
    }

    pub fn model_mut(&mut self) -> &mut Model {
        &mut self.model
    }

    pub fn rig(&self) -> Option<&Rig> {
        self.state.rig.as_ref()
    }

    /// The deformer for the rig, or why there is none.
    pub fn deformer(&self) -> Result<&Deformer, DocError> {
        self.deformer.as_ref().ok_or_else(|| {
            DocError::NoRig(
                self.rig_problem
                    .clone()
                    .unwrap_or_else(|| "place joints and join them with bones".into()),
            )
        })
    }

    /// The pose of the key at the current frame, if there is one.
    pub fn pose(&self) -> Option<Pose> {
        self.key_here().map(|k| Pose {
            joints: k.joints.clone(),
            edits: k.edits.clone(),
        })
    }

    /// The pose at the current frame: its key's, else the in-between joints of the keys around
    /// it (no edits of its own), else the rest pose of the rig.
    pub fn pose_or_rest(&self) -> Result<Pose, DocError> {
        if let Some(p) = self.pose() {
            return Ok(p);
        }
        let Some(r) = &self.state.rig else {
            return Err(DocError::NoRig("there is no rig".into()));
        };
        Ok(Pose::new(match self.around() {
            Around::None => r.joints.clone(),
            Around::Hold(k) => self.state.keys[k].joints.clone(),
            Around::Between(a, b, t) => {
                r.interpolate(&self.state.keys[a].joints, &self.state.keys[b].joints, t)
            }
        }))
    }

    pub fn shape(&self) -> &Shape {
        &self.shape
    }

    /// The depth of every region at the current frame: its key's, or that of the key the
    /// in-between starts from (the automatic order by default).
    pub fn depth(&self) -> Option<Vec<f32>> {
        self.depth_at(self.frame)
    }

    /// The depth of every region at any frame (as `depth` is for the current one).
    pub fn depth_at(&self, frame: i64) -> Option<Vec<f32>> {
        let d = self.deformer.as_ref()?;
        let key = match timeline::around(&self.state.keys, frame) {
            Around::None => None,
            Around::Hold(k) | Around::Between(k, _, _) => Some(k),
        };
        let edits = key
            .map(|k| self.state.keys[k].edits.clone())
            .unwrap_or_default();
        Some(d.depth_for(&edits))
    }

    pub fn revision(&self) -> u64 {
        self.revision
    }

    pub fn export_settings(&self) -> &ExportSettings {
        &self.export
    }

    /// New export settings, checked first; saved with the project (a change the autosave sees),
    /// but not an undo step: undo is for the animation.
    pub fn set_export_settings(&mut self, settings: ExportSettings) -> Result<(), DocError> {
        settings
            .validate()
            .map_err(|e| DocError::Json(format!("export settings: {e}")))?;
        if settings != self.export {
            self.export = settings;
            self.revision += 1;
        }
        Ok(())
    }

    /// Changes whenever another picture comes in (opened, or brought back by undo).
    pub fn picture_serial(&self) -> u64 {
        self.picture_serial
    }

    pub fn summary(&self) -> Summary {
        let rig = self.state.rig.as_ref();
        let (area_ratio, inverted) = match &self.deformer {
            Some(d) if d.rest().len() == self.shape.positions.len() => (
                d.area(&self.shape.positions) / d.area(d.rest()).max(1e-12),
                d.inverted_triangles(&self.shape.positions),
            ),
            _ => (1.0, 0),
        };
        Summary {
            revision: self.revision as u32,
            undo: self.undo.last().map(|u| u.0.to_string()),
            redo: self.redo.last().map(|r| r.0.to_string()),
            joints: rig.map_or(0, |r| r.joints.len()),
            bones: rig.map_or(0, |r| r.bones.len()),
            rigged: self.deformer.is_some(),
            rig_problem: self.rig_problem.clone(),
            posed: !self.state.keys.is_empty(),
            frame: self.frame,
            keyed: self.key_here().is_some(),
            keys: self.state.keys.iter().map(|k| k.frame).collect(),
            eases: self.state.keys.iter().map(|k| k.ease).collect(),
            timeline: self.state.timeline,
            refined: self.shape.refined,
            area_ratio,
            inverted_triangles: inverted,
            motions: self.motions.iter().map(|m| m.name.clone()).collect(),
            overlaps: self.shape.overlapping.len(),
            stage2_iterations: self.shape.stage2_iterations,
            preserve_area: self.state.deform.preserve_area,
            unknowns: self.shape.unknowns,
        }
    }

    // ---- internals ----

    /// Keeps `model` as the one for `key`, dropping the oldest beyond [`MODELS_KEPT`].
    fn keep_model(&mut self, key: ModelKey, model: Model) {
        self.models.retain(|(k, _)| !k.same(&key));
        self.models.push((key, model));
        if self.models.len() > MODELS_KEPT {
            self.models.remove(0);
        }
    }

    /// Enters `next` as a new undo step named `label`.
    fn command(&mut self, label: &'static str, next: State) -> Result<(), DocError> {
        if next == self.state {
            return Ok(());
        }
        let before = self.state.clone();
        self.enter(next)?;
        self.undo.push((label, before));
        if self.undo.len() > UNDO_LIMIT {
            self.undo.remove(0);
        }
        self.redo.clear();
        self.revision += 1;
        Ok(())
    }

    /// Makes `next` the state and rebuilds what derives from it; on failure nothing changes.
    fn enter(&mut self, next: State) -> Result<(), DocError> {
        let wanted = ModelKey::of(&next);
        let remesh = !ModelKey::of(&self.state).same(&wanted);
        let model = if !remesh {
            None
        } else if let Some(i) = self.models.iter().position(|(k, _)| k.same(&wanted)) {
            Some(self.models[i].1.clone())
        } else {
            let extras = Extras {
                strokes: &next.strokes,
                ..Extras::default()
            };
            Some(build_model_with(&next.picture, &next.params, extras)?)
        };
        let model_ref = model.as_ref().unwrap_or(&self.model);
        let rebuild = remesh || next.rig != self.state.rig || next.deform != self.state.deform;
        let (deformer, problem) = if rebuild {
            match &next.rig {
                None => (None, None),
                Some(r) => match r.validate() {
                    Err(RigError::NoBones) => (None, Some("join the joints with bones".into())),
                    Err(e) => return Err(e.into()),
                    Ok(()) => (Some(Deformer::new(model_ref, r, next.deform)?), None),
                },
            }
        } else {
            (self.deformer.take(), self.rig_problem.take())
        };
        if let Some(d) = &deformer {
            if let Err(e) = next.keys.iter().enumerate().try_for_each(|(k, p)| {
                d.check_joints(&p.joints)
                    .and_then(|()| p.edits.validate(d.rig()))
                    .map_err(|e| RigError::Key(k, Box::new(e)))
            }) {
                if !rebuild {
                    self.deformer = deformer;
                    self.rig_problem = problem;
                }
                return Err(e.into());
            }
        }
        if let Some(m) = model {
            let old = std::mem::replace(&mut self.model, m);
            self.keep_model(ModelKey::of(&self.state), old);
        }
        if rebuild {
            self.solved.borrow_mut().clear();
        }
        if !Arc::ptr_eq(&next.picture, &self.state.picture) {
            self.picture_serial += 1;
        }
        self.deformer = deformer;
        self.rig_problem = problem;
        self.state = next;
        self.committed = self.committed_shape();
        self.shape = self.committed.clone();
        Ok(())
    }
}

fn rest_shape(model: &Model) -> Shape {
    Shape {
        positions: model
            .vertices
            .iter()
            .map(|p| DVec2::new(f64::from(p[0]), f64::from(p[1])))
            .collect(),
        refined: true,
        ..Shape::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn png(img: &RgbaImage) -> Vec<u8> {
        let mut out = Vec::new();
        img.write_to(&mut std::io::Cursor::new(&mut out), image::ImageFormat::Png)
            .unwrap();
        out
    }

    #[test]
    fn a_mask_past_the_stroke_limit_refuses_the_next_stroke_and_keeps_the_rest() {
        let mut d = Document::sample(ModelParams::default()).unwrap();
        let dot = MaskStroke {
            add: true,
            radius: 3.0,
            points: vec![[5.0, 5.0]],
        };
        let mut s = d.state.clone();
        s.strokes = Arc::new(vec![dot.clone(); crate::template::brush::MAX_STROKES]);
        d.state = s;
        let err = d.paint_mask(dot).unwrap_err().to_string();
        assert!(err.contains("at most"), "{err}");
        assert_eq!(d.mask_strokes().len(), crate::template::brush::MAX_STROKES);
    }

    #[test]
    fn failures_keep_the_current_character() {
        let mut d = Document::sample(ModelParams::default()).unwrap();
        let before = d.model().clone();
        let rig = d.rig().cloned();
        assert!(d.open(b"not an image").is_err());
        assert!(d
            .open(&[0x89, b'P', b'N', b'G', 13, 10, 26, 10, 0, 0])
            .is_err());
        let bad = ModelParams {
            density: f32::NAN,
            ..d.params()
        };
        assert!(d.set_params(bad).is_err());
        assert_eq!(d.model(), &before);
        assert_eq!(d.params(), ModelParams::default());
        assert_eq!(d.rig().cloned(), rig);
        // A pose far off the picture, or with the wrong joint count, is refused.
        let mut far = d.pose_or_rest().unwrap().joints;
        far[3] = [1e30, -1e30];
        assert!(d.set_joints(far, "Pose").is_err());
        assert!(d.set_joints(vec![[1.0, 1.0]], "Pose").is_err());
        assert!(d.pose().is_none());
        assert_eq!(d.revision(), 0);
    }

    #[test]
    fn opening_a_picture_replaces_the_model_and_undo_brings_the_rig_back() {
        let mut d = Document::sample(ModelParams::default()).unwrap();
        let img = RgbaImage::from_fn(100, 80, |x, y| {
            if (20..80).contains(&x) && (20..60).contains(&y) {
                image::Rgba([200, 0, 0, 255])
            } else {
                image::Rgba([255, 255, 255, 255])
            }
        });
        d.open(&png(&img)).unwrap();
        assert_eq!((d.model().width, d.model().height), (100, 80));
        assert_eq!(d.model().stats.mask_source, "keyed");
        assert!(d.rig().is_none());
        assert!(d.undo().unwrap());
        assert_eq!(d.model().width, SAMPLE_SIZE);
        assert!(d.summary().rigged);
        assert!(d.redo().unwrap());
        assert_eq!(d.model().width, 100);
        assert!(!d.redo().unwrap());
    }

    #[test]
    fn a_pose_is_one_step_previews_are_none_and_undo_restores_the_shape() {
        let mut d = Document::sample(ModelParams::default()).unwrap();
        let rest = d.shape().positions.clone();
        let rig = d.rig().cloned().unwrap();
        // Drag the right hand (joint 5) up, previewing along the way.
        let mut joints = rig.joints.clone();
        for k in 1..=5 {
            joints =
                posing::drag_joint(&rig, &rig.joints, 5, [90.0, 300.0 - 20.0 * k as f32], false)
                    .unwrap();
            d.preview(&joints, false).unwrap();
            assert!(!d.summary().refined);
        }
        assert_eq!(d.revision(), 0);
        d.set_joints(joints, "Move a joint").unwrap();
        let posed = d.shape().positions.clone();
        assert!(d.summary().refined);
        assert_ne!(posed, rest);
        assert_eq!(d.summary().undo.as_deref(), Some("Move a joint"));
        assert!(d.undo().unwrap());
        assert_eq!(d.shape().positions, rest);
        assert!(d.redo().unwrap());
        assert_eq!(d.shape().positions, posed);
        // Area is kept within 2% while a bone stretches, and is not without preservation.
        let mut long = d.pose_or_rest().unwrap().joints;
        long[5] = [40.0, 360.0];
        d.set_joints(long, "Move a joint").unwrap();
        let kept = d.summary().area_ratio;
        assert!((kept - 1.0).abs() < 0.02, "{kept}");
        let p = DeformParams {
            preserve_area: false,
            ..d.deform_params()
        };
        d.set_deform_params(p).unwrap();
        assert!(
            d.summary().area_ratio - 1.0 > 0.02,
            "{}",
            d.summary().area_ratio
        );
    }

    #[test]
    fn a_rig_can_be_built_joint_by_joint() {
        let mut d = Document::from_picture(sample::character(256), ModelParams::default()).unwrap();
        let mut rig = Rig {
            joints: vec![[128.0, 60.0]],
            bones: vec![],
            roles: None,
        };
        d.set_rig(Some(rig.clone()), "Place a joint").unwrap();
        assert!(!d.summary().rigged);
        assert!(d.deformer().is_err());
        rig.joints.push([128.0, 140.0]);
        rig.bones.push([0, 1]);
        d.set_rig(Some(rig.clone()), "Add a bone").unwrap();
        assert!(d.summary().rigged);
        // A cycle or a joint off the picture is refused and the rig stays.
        let mut bad = rig.clone();
        bad.joints[1] = [1e30, 0.0];
        assert!(d.set_rig(Some(bad), "Move a joint").is_err());
        assert_eq!(d.rig(), Some(&rig));
        assert_eq!(d.revision(), 2);
        // Depth: a click brings a region to the front.
        let before = d.depth().unwrap();
        d.bring_to_front([128.0, 70.0]).unwrap();
        assert_ne!(d.depth().unwrap(), before);
    }

    /// Two discs apart on white: the big one is the character; a brush stroke joining them
    /// brings the small one in.
    fn two_discs() -> RgbaImage {
        RgbaImage::from_fn(300, 200, |x, y| {
            let d = |cx: f32, cy: f32| ((x as f32 - cx).powi(2) + (y as f32 - cy).powi(2)).sqrt();
            if d(100.0, 100.0) < 60.0 || d(230.0, 100.0) < 30.0 {
                image::Rgba([40, 90, 200, 255])
            } else {
                image::Rgba([255, 255, 255, 255])
            }
        })
    }

    #[test]
    fn a_brush_stroke_is_one_undo_step_saved_with_the_project() {
        let mut d = Document::sample(ModelParams::default()).unwrap();
        d.open(&png(&two_discs())).unwrap();
        let alone = d.model().stats.mask_pixels;
        let bridge = MaskStroke {
            add: true,
            radius: 12.0,
            points: vec![[150.0, 100.0], [210.0, 100.0]],
        };
        d.paint_mask(bridge.clone()).unwrap();
        let joined = d.model().stats.mask_pixels;
        // The small disc (about 2,800 px) and the bridge come in.
        assert!(joined > alone + 2500, "{alone} → {joined}");
        assert_eq!(d.summary().undo.as_deref(), Some("Add to the mask"));
        // Undo brings the model back from those kept, as it was.
        let with_bridge = d.model().clone();
        d.undo().unwrap();
        assert_eq!(d.model().stats.mask_pixels, alone);
        d.redo().unwrap();
        assert_eq!(d.model(), &with_bridge);
        // The stroke is part of the project.
        let text = serde_json::to_vec(&d.project(true)).unwrap();
        let back = Document::restore(Project::parse(&text).unwrap(), None).unwrap();
        assert_eq!(back.mask_strokes(), &[bridge][..]);
        assert_eq!(back.model().stats.mask_pixels, joined);
        // A stroke that is not one changes nothing.
        let bad = MaskStroke {
            add: false,
            radius: f32::NAN,
            points: vec![[1.0, 1.0]],
        };
        assert!(d.paint_mask(bad).is_err());
        assert_eq!(d.model(), &with_bridge);
    }

    #[test]
    fn a_model_built_elsewhere_is_taken_only_for_the_picture_on_screen() {
        let mut d = Document::sample(ModelParams::default()).unwrap();
        let picture = two_discs();
        let model =
            build_model_with(&picture, &ModelParams::default(), Extras::auto_density()).unwrap();
        d.open_built(picture.clone(), png(&picture).into(), model.clone())
            .unwrap();
        assert_eq!(d.model(), &model);
        assert_eq!(d.params().density, model.stats.density);
        // A model offered for the settings asked next is the one entered.
        let params = ModelParams {
            density: 20.0,
            ..d.params()
        };
        let mut offered = build_model_with(&picture, &params, Extras::default()).unwrap();
        offered.stats.build_ms = 123.0;
        let serial = d.picture_serial();
        d.offer_model(serial, params, Vec::new(), offered.clone())
            .unwrap();
        d.set_params(params).unwrap();
        assert_eq!(d.model(), &offered);
        // One for a picture no longer on screen is refused.
        d.open_sample().unwrap();
        assert!(d.offer_model(serial, params, Vec::new(), offered).is_err());
        // A model of another size is not the picture's.
        let other = build_model_with(
            &sample::character(128),
            &ModelParams::default(),
            Extras::default(),
        )
        .unwrap();
        assert!(d
            .open_built(picture.clone(), png(&picture).into(), other)
            .is_err());
    }
}
