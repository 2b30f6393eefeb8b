//! §3 The user's document: the template picture and its mesh settings, the rig, the current pose
//! with its §3.4 edits, and the deformation settings. Every edit is a command on an undo stack (a
//! whole drag or stroke is one command); each command records the state before it, so undo and
//! redo swap whole states and rebuild what derives from them (the model, the deformer, the shape)
//! from scratch. A command that fails leaves the document as it was, so a bad file or gesture
//! never costs the user's work.

use crate::deform::{depth, DeformError, DeformParams, Deformer};
use crate::rig::{posing, Pose, Rig, RigError, Tune};
use crate::sample;
use crate::template::mask::decode_image;
use crate::template::{build_model, Model, ModelParams, TemplateError};
use glam::DVec2;
use image::RgbaImage;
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
    params: ModelParams,
    /// The rig as far as the user has built it: joints may still lack bones.
    rig: Option<Rig>,
    /// `None` is the rest pose.
    pose: Option<Pose>,
    deform: DeformParams,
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
}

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
    pub posed: bool,
    pub refined: bool,
    /// Area of the shape over the rest area (1 is kept).
    pub area_ratio: f64,
    pub inverted_triangles: usize,
    /// Triangles that overlap another part.
    pub overlaps: usize,
    pub stage2_iterations: usize,
    pub preserve_area: bool,
    /// The vertices Stage 2 solved for in the shape on screen.
    pub unknowns: usize,
}

impl Document {
    pub fn from_picture(picture: RgbaImage, params: ModelParams) -> Result<Self, TemplateError> {
        let model = build_model(&picture, &params)?;
        let shape = rest_shape(&model);
        Ok(Document {
            state: State {
                picture: Arc::new(picture),
                params,
                rig: None,
                pose: None,
                deform: DeformParams::default(),
            },
            model,
            deformer: None,
            rig_problem: None,
            committed: shape.clone(),
            shape,
            undo: Vec::new(),
            redo: Vec::new(),
            revision: 0,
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
    /// go with it (undo brings them back).
    pub fn open(&mut self, bytes: &[u8]) -> Result<(), DocError> {
        let picture = decode_image(bytes)?;
        let mut s = self.state.clone();
        s.picture = Arc::new(picture);
        s.rig = None;
        s.pose = None;
        self.command("Open picture", s)
    }

    /// Re-meshes with new settings (density, background); the rig and pose stay.
    pub fn set_params(&mut self, params: ModelParams) -> Result<(), DocError> {
        let mut s = self.state.clone();
        s.params = params;
        self.command("Change the mesh", s)
    }

    /// Sets the rig (`None` removes it). A rig still being built may have joints and no bones;
    /// anything else wrong with it (bad indices, cycles, joints off the picture) is refused. The
    /// pose goes back to rest: a pose belongs to the rig it was made for.
    pub fn set_rig(&mut self, rig: Option<Rig>, label: &'static str) -> Result<(), DocError> {
        if let Some(r) = &rig {
            match r.validate() {
                Ok(()) | Err(RigError::NoBones) => {}
                Err(e) => return Err(e.into()),
            }
            r.check_fits(self.model.width, self.model.height)?;
        }
        let mut s = self.state.clone();
        s.rig = rig;
        s.pose = None;
        self.command(label, s)
    }

    /// Sets the pose (joints and edits); `None` is the rest pose.
    pub fn set_pose(&mut self, pose: Option<Pose>, label: &'static str) -> Result<(), DocError> {
        if let Some(p) = &pose {
            let d = self.deformer()?;
            d.check_joints(&p.joints)?;
            p.edits.validate(d.rig())?;
        }
        let mut s = self.state.clone();
        s.pose = pose;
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

    /// The committed pose, if the character is posed.
    pub fn pose(&self) -> Option<&Pose> {
        self.state.pose.as_ref()
    }

    /// The committed pose, or the rest pose of the rig.
    pub fn pose_or_rest(&self) -> Result<Pose, DocError> {
        match (&self.state.pose, &self.state.rig) {
            (Some(p), _) => Ok(p.clone()),
            (None, Some(r)) => Ok(Pose::new(r.joints.clone())),
            (None, None) => Err(DocError::NoRig("there is no rig".into())),
        }
    }

    pub fn shape(&self) -> &Shape {
        &self.shape
    }

    /// The depth of every region for the committed pose (the automatic order by default).
    pub fn depth(&self) -> Option<Vec<f32>> {
        let d = self.deformer.as_ref()?;
        let edits = self
            .state
            .pose
            .as_ref()
            .map(|p| p.edits.clone())
            .unwrap_or_default();
        Some(d.depth_for(&edits))
    }

    pub fn revision(&self) -> u64 {
        self.revision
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
            posed: self.state.pose.is_some(),
            refined: self.shape.refined,
            area_ratio,
            inverted_triangles: inverted,
            overlaps: self.shape.overlapping.len(),
            stage2_iterations: self.shape.stage2_iterations,
            preserve_area: self.state.deform.preserve_area,
            unknowns: self.shape.unknowns,
        }
    }

    // ---- internals ----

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
        let remesh =
            !Arc::ptr_eq(&next.picture, &self.state.picture) || next.params != self.state.params;
        let model = if remesh {
            Some(build_model(&next.picture, &next.params)?)
        } else {
            None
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
        if let (Some(d), Some(p)) = (&deformer, &next.pose) {
            if let Err(e) = d
                .check_joints(&p.joints)
                .and_then(|()| p.edits.validate(d.rig()))
            {
                if !rebuild {
                    self.deformer = deformer;
                    self.rig_problem = problem;
                }
                return Err(e.into());
            }
        }
        if let Some(m) = model {
            self.model = m;
        }
        self.deformer = deformer;
        self.rig_problem = problem;
        self.state = next;
        self.committed = self.committed_shape();
        self.shape = self.committed.clone();
        Ok(())
    }

    /// Both stages and the edits for the committed pose (the rest mesh without one).
    fn committed_shape(&self) -> Shape {
        let (Some(d), Some(pose)) = (&self.deformer, &self.state.pose) else {
            return rest_shape(&self.model);
        };
        match d.deform(pose) {
            Ok(out) => {
                let pairs = depth::overlapping_triangles(
                    &out.positions,
                    d.triangles(),
                    &d.decomposition().region,
                );
                let mut overlapping: Vec<u32> = pairs.iter().flat_map(|&(s, t)| [s, t]).collect();
                overlapping.sort_unstable();
                overlapping.dedup();
                Shape {
                    positions: out.positions,
                    refined: true,
                    stage2_iterations: out.stage2.iterations,
                    unknowns: out.stage2.unknowns,
                    overlapping,
                    joints: pose.joints.clone(),
                }
            }
            // The pose was checked on the way in; a failure here leaves the rest shape.
            Err(_) => rest_shape(&self.model),
        }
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
}
