//! §4.2 Motion-capture files kept in the document: opened once, saved with the project (not an
//! undo step: undo is for the animation), each with the user's choices for it, and put on the
//! character at the timeline's rate as one undo step.

use super::{DocError, Document};
use crate::capture::bvh::{self, Choices, MotionFile};
use crate::rig::body::exits_of;
use crate::rig::roles::Role;

/// Most motion-capture files a project keeps.
pub const MAX_MOTIONS: usize = 16;

/// Checks a project's motion files: each reads, and there are not too many.
pub(super) fn check(motions: &[MotionFile]) -> Result<(), DocError> {
    if motions.len() > MAX_MOTIONS {
        return Err(DocError::Json(format!(
            "the project has {} motion files, more than {MAX_MOTIONS}",
            motions.len()
        )));
    }
    for m in motions {
        bvh::parse(&m.bvh)
            .map_err(|e| DocError::Json(format!("the project's motion {:?}: {e}", m.name)))?;
    }
    Ok(())
}

/// The joints' names, which say which skeleton a file is of.
fn skeleton(b: &bvh::Bvh) -> Vec<&str> {
    b.joints
        .iter()
        .filter(|j| !j.end_site)
        .map(|j| j.name.as_str())
        .collect()
}

/// What putting a motion on the character did.
pub struct Applied {
    pub imported: bvh::Imported,
    /// The rig's parts the motion has nothing for (they stay at rest).
    pub unmatched: Vec<Role>,
}

impl Document {
    pub fn motions(&self) -> &[MotionFile] {
        &self.motions
    }

    pub fn motion_file(&self, name: &str) -> Option<&MotionFile> {
        self.motions.iter().find(|m| m.name == name)
    }

    /// Keeps a motion-capture file called `name` (one of that name is replaced); the choices of
    /// another file of the same skeleton, if there is one, are its first ones (a mapping made for
    /// one Mixamo download serves the next).
    pub fn add_motion(&mut self, name: &str, text: String) -> Result<&MotionFile, DocError> {
        let parsed = bvh::parse(&text).map_err(|e| DocError::Json(e.to_string()))?;
        let kept = self.motions.iter().position(|m| m.name == name);
        if kept.is_none() && self.motions.len() >= MAX_MOTIONS {
            return Err(DocError::Json(format!(
                "the project keeps at most {MAX_MOTIONS} motion files"
            )));
        }
        let names = skeleton(&parsed);
        let choices = self
            .motions
            .iter()
            .find(|m| {
                bvh::parse(&m.bvh).is_ok_and(|b| skeleton(&b) == names)
                    && !m.choices.mapping.is_empty()
            })
            .map(|m| Choices {
                mapping: m.choices.mapping.clone(),
                ..Choices::default()
            })
            .unwrap_or_default();
        let file = MotionFile {
            name: name.to_string(),
            bvh: text,
            choices,
        };
        let at = match kept {
            Some(k) => {
                self.motions[k] = file;
                k
            }
            None => {
                self.motions.push(file);
                self.motions.len() - 1
            }
        };
        self.revision += 1;
        Ok(&self.motions[at])
    }

    /// The motion file `name` made a motion with `choices` at the timeline's rate (nothing put
    /// on the character).
    pub fn read_motion(&self, name: &str, choices: &Choices) -> Result<bvh::Imported, DocError> {
        let file = self
            .motion_file(name)
            .ok_or_else(|| DocError::Json(format!("there is no motion file called {name:?}")))?;
        let parsed = bvh::parse(&file.bvh).map_err(|e| DocError::Json(e.to_string()))?;
        let fps = self.state.timeline.fps.round().clamp(1.0, 60.0) as u32;
        bvh::motion::import(&parsed, name, choices, fps).map_err(|e| DocError::Json(e.to_string()))
    }

    /// Puts the motion file `name` on the character with `choices` (kept with the file for next
    /// time): one undo step.
    pub fn apply_motion_file(&mut self, name: &str, choices: Choices) -> Result<Applied, DocError> {
        let follow = choices.follow;
        let imported = self.read_motion(name, &choices)?;
        let rig = self.rig().ok_or_else(|| {
            DocError::NoRig("rig the character before putting a motion on it".into())
        })?;
        let exits = exits_of(self.model(), rig);
        let moved = imported
            .motion
            .onto_any(rig, &exits, follow)
            .map_err(|e| DocError::Json(e.to_string()))?;
        self.apply_motion(moved.keys, imported.motion.fps as f32)?;
        if let Some(file) = self.motions.iter_mut().find(|m| m.name == name) {
            if file.choices != choices {
                file.choices = choices;
                self.revision += 1;
            }
        }
        Ok(Applied {
            imported,
            unmatched: moved.unmatched,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::capture::bvh::synthetic::{take, Act, Convention};
    use crate::capture::bvh::write::write;
    use crate::doc::Project;
    use crate::sample;
    use crate::template::ModelParams;

    #[test]
    fn a_motion_file_is_kept_in_the_project_with_its_choices_and_put_on_the_rig() {
        let mut d = Document::sample(ModelParams::default()).unwrap();
        d.set_rig(Some(sample::rig(512).unwrap()), "Rig").unwrap();
        let text = write(&take(Convention::Mixamo, Act::Walk, 31, 30.0, false));
        d.add_motion("walk.bvh", text.clone()).unwrap();
        let choices = Choices {
            travel: true,
            ..Choices::default()
        };
        let applied = d.apply_motion_file("walk.bvh", choices.clone()).unwrap();
        assert_eq!(applied.imported.view, bvh::View::Side);
        // The take's second at the timeline's rate, and the timeline just as long.
        let fps = d.timeline().fps as usize;
        assert_eq!(d.keys().keys.len(), fps + 1);
        assert_eq!(d.timeline().length as usize, fps + 1);
        assert_eq!(d.summary().motions, vec!["walk.bvh".to_string()]);
        // Saved and opened back: the file and its choices are there; undo takes the keys away
        // and leaves the file.
        let project = serde_json::to_string(&d.project(false)).unwrap();
        let back = Document::restore(Project::parse(project.as_bytes()).unwrap(), None).unwrap();
        assert_eq!(back.motions(), d.motions());
        assert_eq!(back.motion_file("walk.bvh").unwrap().choices, choices);
        d.undo().unwrap();
        assert!(d.keys().keys.len() < fps + 1);
        assert_eq!(d.motions().len(), 1);
        // A broken file is refused and nothing changes.
        let before = d.revision();
        assert!(d.add_motion("bad.bvh", "HIERARCHY\nROOT".into()).is_err());
        assert_eq!(d.revision(), before);
        assert_eq!(d.motions().len(), 1);
    }

    #[test]
    fn a_mapping_made_for_one_file_serves_the_next_of_the_same_skeleton() {
        let mut d = Document::sample(ModelParams::default()).unwrap();
        let walk = write(&take(Convention::Cmu, Act::Walk, 5, 30.0, false));
        let jacks = write(&take(Convention::Cmu, Act::Jacks, 5, 30.0, false));
        d.add_motion("walk.bvh", walk).unwrap();
        d.motions[0]
            .choices
            .mapping
            .insert(bvh::parts::End::Head, "Neck1".into());
        let next = d.add_motion("jacks.bvh", jacks).unwrap();
        assert_eq!(
            next.choices
                .mapping
                .get(&bvh::parts::End::Head)
                .map(String::as_str),
            Some("Neck1")
        );
        let other = write(&take(Convention::Mixamo, Act::Walk, 5, 30.0, false));
        assert!(d
            .add_motion("m.bvh", other)
            .unwrap()
            .choices
            .mapping
            .is_empty());
    }
}
