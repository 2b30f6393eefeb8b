//! §3 The whole document as one file: the picture (the bytes it was opened from, base64), the
//! mesh settings, the rig, the §3.5 keys and timeline, and the deformation settings, under a
//! format name and a version so that a file from a newer skelanim, or one that is not a project
//! at all, is told apart from a broken one. The page also keeps the document in IndexedDB in
//! this form (the picture stored apart, once per picture).

use super::{DocError, Document, State, Timeline};
use crate::deform::DeformParams;
use crate::export::settings::ExportSettings;
use crate::rig::{Key, Rig};
use crate::sample;
use crate::template::mask::decode_image;
use crate::template::{MaskStroke, ModelParams};
use base64::Engine as _;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// What a project file says it is.
pub const FORMAT: &str = "skelanim-project";
/// The newest version this build writes and reads; a newer one may have changed any field's
/// meaning, so it is refused.
pub const VERSION: u32 = 1;
/// Additions within a version: a project of a newer minor version only has fields this build
/// does not know, which it opens and keeps as they were. 1 added the timeline's playback and
/// the export settings.
pub const MINOR: u32 = 1;

/// A saved document. `picture` is absent for the built-in sample (and in the page's autosave,
/// which stores the picture's bytes apart).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Project {
    pub format: String,
    pub version: u32,
    #[serde(default)]
    pub minor: u32,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub picture: Option<String>,
    /// The picture is the built-in sample (drawn again on opening rather than stored).
    #[serde(default)]
    pub sample: bool,
    #[serde(default)]
    pub params: ModelParams,
    /// Brush strokes painted over the mask by hand, in order.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub mask_strokes: Vec<MaskStroke>,
    #[serde(default)]
    pub rig: Option<Rig>,
    #[serde(default)]
    pub keys: Vec<Key>,
    #[serde(default)]
    pub deform: DeformParams,
    #[serde(default)]
    pub timeline: Timeline,
    #[serde(default)]
    pub frame: i64,
    #[serde(default)]
    pub export: ExportSettings,
    /// Motion-capture files opened into the project, each with the user's choices for it.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub motions: Vec<crate::capture::bvh::MotionFile>,
    /// Whatever else the file holds (written by a newer skelanim), kept to be written back.
    #[serde(flatten)]
    pub unknown: serde_json::Map<String, serde_json::Value>,
}

impl Project {
    /// Reads a project from JSON, telling "not a project", "from a newer version" and "broken"
    /// apart in its message.
    pub fn parse(bytes: &[u8]) -> Result<Project, DocError> {
        let value: serde_json::Value = serde_json::from_slice(bytes)
            .map_err(|e| DocError::Json(format!("the project file is broken: {e}")))?;
        if value.get("format").and_then(|f| f.as_str()) != Some(FORMAT) {
            return Err(DocError::Json("this is not a skelanim project".into()));
        }
        match value.get("version").and_then(|v| v.as_u64()) {
            Some(v) if v > u64::from(VERSION) => {
                return Err(DocError::Json(format!(
                    "this project was saved by a newer skelanim (format version {v}); this one reads up to version {VERSION}"
                )))
            }
            Some(_) => {}
            None => return Err(DocError::Json("the project file has no version".into())),
        }
        serde_json::from_value(value)
            .map_err(|e| DocError::Json(format!("the project file is broken: {e}")))
    }

    /// What the user should be told on opening it, if anything: a project from a newer minor
    /// version opens, and keeps what this version does not know.
    pub fn note(&self) -> Option<String> {
        (self.version == VERSION && self.minor > MINOR || !self.unknown.is_empty()).then(|| {
            "This project was saved by a newer skelanim: it opens here, and what this version does not know is kept as it was.".to_string()
        })
    }

    pub fn is_project(value: &serde_json::Value) -> bool {
        value.get("format").and_then(|f| f.as_str()) == Some(FORMAT)
    }
}

impl Document {
    /// The document as a project; with `embed`, the picture's bytes go into the file.
    pub fn project(&self, embed: bool) -> Project {
        let s = &self.state;
        Project {
            format: FORMAT.into(),
            version: VERSION,
            picture: match (&s.source, embed) {
                (Some(bytes), true) => {
                    Some(base64::engine::general_purpose::STANDARD.encode(bytes.as_ref()))
                }
                _ => None,
            },
            sample: s.source.is_none(),
            params: s.params,
            mask_strokes: s.strokes.to_vec(),
            rig: s.rig.clone(),
            keys: s.keys.clone(),
            deform: s.deform,
            timeline: s.timeline,
            frame: self.frame,
            minor: MINOR.max(self.minor),
            export: self.export.clone(),
            motions: self.motions.clone(),
            unknown: self.unknown.clone(),
        }
    }

    /// What to tell the user about the project last opened (see `Project::note`).
    pub fn project_note(&self) -> Option<&str> {
        self.note.as_deref()
    }

    /// The bytes the picture was opened from (`None` for the built-in sample).
    pub fn picture_source(&self) -> Option<&[u8]> {
        self.state.source.as_deref()
    }

    /// Opens a project as one undo step. Its picture comes from the file, else from `picture`
    /// (the page's autosave keeps it apart), else the sample if the project says so. Everything
    /// is checked before anything changes: a bad project leaves the document as it was.
    pub fn open_project(
        &mut self,
        project: Project,
        picture: Option<&[u8]>,
    ) -> Result<(), DocError> {
        let note = project.note();
        let bytes: Option<Arc<[u8]>> = match (&project.picture, picture) {
            (Some(b64), _) => Some(
                base64::engine::general_purpose::STANDARD
                    .decode(b64)
                    .map_err(|e| DocError::Json(format!("the project's picture is broken: {e}")))?
                    .into(),
            ),
            (None, Some(b)) => Some(b.into()),
            (None, None) if project.sample => None,
            (None, None) => {
                return Err(DocError::Json(
                    "the project has no picture (its file bytes are missing)".into(),
                ))
            }
        };
        let image = match &bytes {
            Some(b) => decode_image(b)?,
            None => sample::character(super::SAMPLE_SIZE),
        };
        project.timeline.validate()?;
        crate::template::brush::check_count(project.mask_strokes.len())
            .map_err(|e| DocError::Json(format!("the project's mask: {e}")))?;
        for stroke in &project.mask_strokes {
            stroke
                .check()
                .map_err(|e| DocError::Json(format!("the project's mask: {e}")))?;
        }
        let state = State {
            picture: Arc::new(image),
            source: bytes,
            params: project.params,
            strokes: Arc::new(project.mask_strokes),
            rig: project.rig,
            keys: project.keys,
            deform: project.deform,
            timeline: project.timeline,
        };
        if let Some(r) = &state.rig {
            r.validate().or_else(|e| match e {
                crate::rig::RigError::NoBones => Ok(()),
                e => Err(e),
            })?;
            crate::rig::Keys {
                keys: state.keys.clone(),
            }
            .validate(r)
            .or_else(|e| match e {
                crate::rig::RigError::NoKeys => Ok(()),
                e => Err(e),
            })?;
        } else if !state.keys.is_empty() {
            return Err(DocError::Json("the project has keys but no rig".into()));
        }
        if let Some(last) = state.keys.last() {
            if last.frame >= i64::from(state.timeline.length) {
                return Err(DocError::Json(format!(
                    "a key sits at frame {}, past the timeline's {} frames",
                    last.frame, state.timeline.length
                )));
            }
        }
        project
            .export
            .validate()
            .map_err(|e| DocError::Json(format!("the project's export settings: {e}")))?;
        super::motions::check(&project.motions)?;
        let frame = self.frame;
        self.frame = project.frame.clamp(0, i64::from(state.timeline.length) - 1);
        let r = self.command("Open a project", state);
        match r {
            Ok(()) => {
                self.note = note;
                self.export = project.export;
                self.motions = project.motions;
                self.unknown = project.unknown;
                self.minor = project.minor;
            }
            Err(_) => self.frame = frame,
        }
        r
    }

    /// A document restored from a project with its undo history empty (the page's autosave on
    /// reload).
    pub fn restore(project: Project, picture: Option<&[u8]>) -> Result<Document, DocError> {
        let mut d = Document::sample(ModelParams::default())?;
        d.open_project(project, picture)?;
        d.undo.clear();
        d.revision = 0;
        Ok(d)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rig::posing;

    fn png(img: &image::RgbaImage) -> Vec<u8> {
        let mut out = Vec::new();
        img.write_to(&mut std::io::Cursor::new(&mut out), image::ImageFormat::Png)
            .unwrap();
        out
    }

    #[test]
    fn a_project_saves_and_opens_back_the_same_document() {
        let mut d = Document::from_picture(sample::character(256), ModelParams::default()).unwrap();
        d.open(&png(&sample::character(300))).unwrap();
        d.set_rig(Some(sample::rig(300).unwrap()), "Rig").unwrap();
        let rig = d.rig().cloned().unwrap();
        d.go_to(5).unwrap();
        let raised = posing::drag_joint(&rig, &rig.joints, 5, [60.0, 150.0], false).unwrap();
        d.set_joints(raised, "Move a joint").unwrap();
        let text = serde_json::to_vec(&d.project(true)).unwrap();
        let back = Document::restore(Project::parse(&text).unwrap(), None).unwrap();
        assert_eq!(back.state, d.state);
        assert_eq!(back.frame(), 5);
        assert_eq!(back.shape().positions, d.shape().positions);
        assert!(back.summary().undo.is_none());
        // The autosave's form: the picture apart.
        let bare = serde_json::to_vec(&d.project(false)).unwrap();
        let source = d.picture_source().unwrap().to_vec();
        let back = Document::restore(Project::parse(&bare).unwrap(), Some(&source)).unwrap();
        assert_eq!(back.keys(), d.keys());
        assert!(Document::restore(Project::parse(&bare).unwrap(), None).is_err());
        // The sample needs no picture at all.
        let s = Document::sample(ModelParams::default()).unwrap();
        let text = serde_json::to_vec(&s.project(true)).unwrap();
        assert!(Document::restore(Project::parse(&text).unwrap(), None).is_ok());
    }

    #[test]
    fn a_newer_minor_version_opens_with_a_note_and_keeps_what_it_does_not_know() {
        let mut d = Document::sample(ModelParams::default()).unwrap();
        d.set_timeline(Timeline {
            playback: crate::export::timing::Playback::Pingpong,
            ..Timeline::default()
        })
        .unwrap();
        let mut settings = d.export_settings().clone();
        settings.sheet.padding = 7;
        d.set_export_settings(settings).unwrap();
        let mut value = serde_json::to_value(d.project(true)).unwrap();
        value["minor"] = serde_json::json!(MINOR + 3);
        value["layers"] = serde_json::json!([{"name": "hat", "opacity": 0.5}]);
        let text = serde_json::to_vec(&value).unwrap();
        let project = Project::parse(&text).unwrap();
        assert!(project.note().unwrap().contains("newer skelanim"));
        let back = Document::restore(project, None).unwrap();
        assert!(back.project_note().is_some());
        assert_eq!(
            back.timeline().playback,
            crate::export::timing::Playback::Pingpong
        );
        assert_eq!(back.export_settings().sheet.padding, 7);
        // Saved again, the unknown field and the newer minor version are still there.
        let again = serde_json::to_value(back.project(true)).unwrap();
        assert_eq!(again["layers"], value["layers"]);
        assert_eq!(again["minor"], MINOR + 3);
        // This version's own files carry no note.
        let own = Project::parse(&serde_json::to_vec(&d.project(true)).unwrap()).unwrap();
        assert!(own.note().is_none());
        // Bad export settings in a project are refused like any other broken field.
        value["export"]["width"] = serde_json::json!(0);
        let bad = Project::parse(&serde_json::to_vec(&value).unwrap()).unwrap();
        assert!(d
            .open_project(bad, None)
            .unwrap_err()
            .to_string()
            .contains("export settings"));
    }

    #[test]
    fn newer_broken_and_foreign_files_are_told_apart_and_change_nothing() {
        let mut d = Document::sample(ModelParams::default()).unwrap();
        let good = serde_json::to_string(&d.project(true)).unwrap();
        let newer = good.replace("\"version\":1", "\"version\":7");
        let message = |bytes: &[u8]| match Project::parse(bytes) {
            Err(e) => e.to_string(),
            Ok(_) => String::new(),
        };
        assert!(message(newer.as_bytes()).contains("newer skelanim"));
        assert!(message(&good.as_bytes()[..good.len() / 2]).contains("broken"));
        assert!(message(br#"{"joints": []}"#).contains("not a skelanim project"));
        let wrong_rig = good.replace("\"bones\":[[0,1]", "\"bones\":[[0,99]");
        assert_ne!(wrong_rig, good);
        let before = d.state.clone();
        let p = Project::parse(wrong_rig.as_bytes()).unwrap();
        assert!(d.open_project(p, None).is_err());
        assert_eq!(d.state, before);
    }
}
