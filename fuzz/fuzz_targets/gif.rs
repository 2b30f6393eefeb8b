//! §4.1 on any bytes: an animated GIF's frames decoded, within a pixel budget, end in frames or
//! an error, never a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|bytes: &[u8]| {
    let _ = skelanim::capture::frames::decode_within(bytes, 4_000_000);
});
