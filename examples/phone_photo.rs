//! §3.1 Writes the 12-megapixel phone photo of a drawing on paper that `benches/model.rs` opens,
//! for timing the page on the same picture (`scripts/open-bench.mjs`).
//!
//! `cargo run --release --example phone_photo -- OUT.jpg`

#[path = "../benches/common/photo.rs"]
mod photo;

fn main() -> std::process::ExitCode {
    let Some(out) = std::env::args().nth(1) else {
        eprintln!("usage: phone_photo OUT.jpg");
        return std::process::ExitCode::from(2);
    };
    match std::fs::write(&out, photo::phone_photo()) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("cannot write {out}: {e}");
            std::process::ExitCode::from(2)
        }
    }
}
