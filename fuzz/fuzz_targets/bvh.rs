//! A BVH file (§4.2) on any bytes: parsed, every frame posed by forward kinematics and seen from
//! the front, the side and the view it picks, ends in values or an error, never a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;
use skelanim::capture::bvh::view::{flatten, View};
use skelanim::capture::bvh::parse;

fuzz_target!(|bytes: &[u8]| {
    let Ok(text) = std::str::from_utf8(bytes) else {
        return;
    };
    if let Ok(b) = parse(text) {
        for view in [View::Front, View::Side, View::Auto] {
            let flat = flatten(&b, view);
            assert_eq!(flat.frames.len(), b.frames.len().max(1));
        }
    }
});
