//! §4.2 The page's side of motion-capture files: a BVH opened (Open…, drag and drop) is kept in
//! the project and described for the Motion panel — its length, the plane it reads on, its
//! joints and which of them are the head, hands and feet — and put on the character with the
//! panel's choices.

use super::{js_err, App, Mode};
use crate::capture::bvh::{self, parts::End, Choices};
use serde::Serialize;
use std::collections::BTreeMap;
use wasm_bindgen::prelude::*;

/// What the Motion panel shows of a motion file.
#[derive(Serialize)]
struct Info {
    name: String,
    /// The take's length in seconds and its frames.
    seconds: f64,
    frames: usize,
    /// The joints (end sites left out), for the mapping.
    joints: Vec<String>,
    /// Each end's joint as found, and the ends found by the skeleton's shape.
    ends: BTreeMap<&'static str, String>,
    by_shape: Vec<&'static str>,
    /// The plane it reads on with the choices made (auto resolved).
    view: bvh::View,
    choices: Choices,
    /// What went wrong making it a motion with those choices.
    problem: Option<String>,
}

#[wasm_bindgen]
impl App {
    /// Keeps the BVH file `name` in the project and describes it (JSON, as `motion_info`).
    pub fn open_motion(&mut self, name: &str, bytes: &[u8]) -> Result<String, JsError> {
        let text = std::str::from_utf8(bytes)
            .map_err(|_| JsError::new("this BVH file is not text"))?
            .to_string();
        self.doc.add_motion(name, text).map_err(js_err)?;
        self.motion_info(name)
    }

    /// The motion file `name` described for the Motion panel (JSON).
    pub fn motion_info(&self, name: &str) -> Result<String, JsError> {
        let file = self
            .doc
            .motion_file(name)
            .ok_or_else(|| JsError::new(&format!("there is no motion file called {name:?}")))?;
        let parsed = bvh::parse(&file.bvh).map_err(js_err)?;
        let joints: Vec<String> = parsed
            .joints
            .iter()
            .filter(|j| !j.end_site)
            .map(|j| j.name.clone())
            .collect();
        let seconds = parsed.frames.len().saturating_sub(1) as f64 * parsed.frame_time;
        let made = self.doc.read_motion(name, &file.choices);
        let (ends, by_shape, view, problem) = match &made {
            Ok(i) => (
                i.figure
                    .ends
                    .iter()
                    .map(|(e, &j)| (e.name(), parsed.joints[j].name.clone()))
                    .collect(),
                i.figure.by_shape.iter().map(|e| e.name()).collect(),
                i.view,
                None,
            ),
            Err(e) => (
                BTreeMap::new(),
                Vec::new(),
                file.choices.view,
                Some(e.to_string()),
            ),
        };
        serde_json::to_string(&Info {
            name: name.to_string(),
            seconds,
            frames: parsed.frames.len(),
            joints,
            ends,
            by_shape,
            view,
            choices: file.choices.clone(),
            problem,
        })
        .map_err(js_err)
    }

    /// Puts the motion file `name` on the character with `choices` (JSON, `Choices`): one undo
    /// step. Returns what was made and the rig's parts it had nothing for, as JSON
    /// `{"summary": …, "resting": "arm_left, …"}`.
    pub fn apply_motion_file(&mut self, name: &str, choices: &str) -> Result<String, JsError> {
        let choices: Choices = serde_json::from_str(choices)
            .map_err(|e| JsError::new(&format!("the motion's choices: {e}")))?;
        if let Some(bad) = choices.mapping.keys().find(|e| !End::ALL.contains(e)) {
            return Err(JsError::new(&format!("{bad:?} is not an end of a figure")));
        }
        self.cancel_gesture();
        let applied = self.doc.apply_motion_file(name, choices).map_err(js_err)?;
        self.mode = Mode::Pose;
        self.after_edit();
        let resting: Vec<&str> = applied.unmatched.iter().map(|r| r.name()).collect();
        Ok(serde_json::json!({
            "summary": applied.imported.summary(),
            "resting": resting.join(", "),
        })
        .to_string())
    }
}
