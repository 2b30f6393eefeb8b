//! §3.3 on arbitrary rigs and poses: a rig of any joints and bones (NaN, far off, cycles,
//! repeats) set on the sample, then posed to any joints with Stage 1 and Stage 2, ends in a
//! deformed shape or an error, never a panic.
#![no_main]
use arbitrary::Arbitrary;
use libfuzzer_sys::fuzz_target;
use skelanim::doc::Document;
use skelanim::rig::Rig;
use skelanim::ModelParams;
use std::cell::RefCell;

thread_local! {
    /// The sample, built once: each input's rig is undone after it.
    static DOC: RefCell<Option<Document>> = RefCell::new(Document::sample(ModelParams::default()).ok());
}

#[derive(Arbitrary, Debug)]
struct Input {
    /// A rig of its own, or the sample's.
    rig: Option<(Vec<(f32, f32)>, Vec<(u8, u8)>)>,
    pose: Vec<(f32, f32)>,
    /// Small moves of the rest joints (the likely case) or the raw `pose`.
    nudge: bool,
    stage2: bool,
}

fuzz_target!(|input: Input| {
    DOC.with(|d| {
        if let Some(doc) = d.borrow_mut().as_mut() {
            deform(doc, input);
        }
    });
});

fn deform(doc: &mut Document, input: Input) {
    let own = input.rig.is_some();
    if let Some((joints, bones)) = input.rig {
        let rig = Rig {
            joints: joints.iter().map(|&(x, y)| [x, y]).collect(),
            bones: bones.iter().map(|&(a, b)| [a as usize, b as usize]).collect(),
            roles: None,
        };
        if doc.set_rig(Some(rig), "fuzz").is_err() {
            return;
        }
    }
    let Some(rest) = doc.rig().map(|r| r.joints.clone()) else {
        return;
    };
    let joints: Vec<[f32; 2]> = if input.nudge {
        rest.iter()
            .zip(input.pose.iter().cycle())
            .map(|(p, d)| [p[0] + d.0.clamp(-200.0, 200.0), p[1] + d.1.clamp(-200.0, 200.0)])
            .collect()
    } else {
        input.pose.iter().map(|&(x, y)| [x, y]).collect()
    };
    let _ = doc.preview(&joints, input.stage2);
    doc.cancel_preview();
    if own {
        let _ = doc.undo();
    }
}
