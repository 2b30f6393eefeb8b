//! A BVH file (§4.2) on any bytes: parsed, every frame posed by forward kinematics and seen from
//! the front, the side and the view it picks, then made a motion (its figure found by name or
//! shape, resampled, seen flat) and put on the sample's rig with its feet on the ground; each
//! step ends in values or an error, never a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;
use skelanim::capture::bvh::motion::import;
use skelanim::capture::bvh::view::{flatten, View};
use skelanim::capture::bvh::{parse, Choices};
use skelanim::capture::retarget::Follow;
use skelanim::rig::body::Exits;

fuzz_target!(|bytes: &[u8]| {
    let Ok(text) = std::str::from_utf8(bytes) else {
        return;
    };
    let Ok(b) = parse(text) else {
        return;
    };
    // Long tables are the benchmark's business; the fuzzer looks for shapes that break.
    if b.frames.len() > 2_000 {
        return;
    }
    for view in [View::Front, View::Side, View::Auto] {
        let flat = flatten(&b, view);
        assert_eq!(flat.frames.len(), b.frames.len().max(1));
    }
    let Ok(rig) = skelanim::sample::rig(512) else {
        return;
    };
    for (view, travel, follow) in [
        (View::Auto, false, Follow::Directions),
        (View::Side, true, Follow::Turns),
    ] {
        let choices = Choices {
            view,
            travel,
            follow,
            ..Choices::default()
        };
        if let Ok(m) = import(&b, "fuzz", &choices, 12) {
            let _ = m.motion.onto_any(&rig, &Exits::new(), follow);
        }
    }
});
