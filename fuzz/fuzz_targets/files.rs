//! Every file the page and the CLI read, on any bytes: a project (opened into a document), a
//! rig, a pose, keys, joint rectangles and a track (put on the sample's rig, §4.2), each parsed
//! and checked, end in a value or an error, never a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;
use skelanim::capture::retarget::{retarget, Follow};
use skelanim::capture::{Init, Track};
use skelanim::doc::{Document, Project};
use skelanim::rig::body::exits_of;
use skelanim::rig::{Keys, Pose, Rig};
use skelanim::ModelParams;
use std::cell::RefCell;

thread_local! {
    /// The sample, built once: a motion put on it is undone after each input.
    static DOC: RefCell<Option<Document>> = RefCell::new(Document::sample(ModelParams::default()).ok());
}

fuzz_target!(|bytes: &[u8]| {
    if let Ok(project) = Project::parse(bytes) {
        if let Ok(mut doc) = Document::sample(ModelParams::default()) {
            let _ = doc.open_project(project, None);
        }
    }
    let rig = serde_json::from_slice::<Rig>(bytes).ok();
    if let Some(rig) = &rig {
        let _ = rig.validate();
    }
    let sample_rig = DOC.with(|d| d.borrow().as_ref().and_then(|d| d.rig().cloned()));
    if let (Ok(pose), Some(rig)) = (serde_json::from_slice::<Pose>(bytes), &sample_rig) {
        let _ = pose.edits.validate(rig);
    }
    if let (Ok(keys), Some(rig)) = (serde_json::from_slice::<Keys>(bytes), &rig) {
        let _ = keys.validate(rig);
    }
    if let Ok(init) = serde_json::from_slice::<Init>(bytes) {
        let _ = init.validate(64, 64);
    }
    if let Ok(track) = serde_json::from_slice::<Track>(bytes) {
        DOC.with(|d| {
            let mut d = d.borrow_mut();
            let Some(doc) = d.as_mut() else { return };
            let Some(rig) = doc.rig().cloned() else { return };
            let exits = exits_of(doc.model(), &rig);
            if let Ok(keys) = retarget(&track, &rig.bones, &rig, &exits, Follow::Turns) {
                if doc.apply_motion(keys, 12.0).is_ok() {
                    let _ = doc.undo();
                }
            }
        });
    }
});
