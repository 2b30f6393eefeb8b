//! §4 Writes the built-in motion library (`assets/motions/*.json`): each motion drawn as a stick
//! figure with the sample's skeleton, tracked by the default tracker, and stored as tracked.
//! Run with `cargo run --release --example motions`.

use skelanim::capture::library::{capture, frames_of, NAMES};
use std::path::Path;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/motions");
    std::fs::create_dir_all(&dir)?;
    for name in NAMES {
        let (motion, _) = capture(name, frames_of(name))?;
        // Two decimals: far below a pixel, and a small file.
        let mut value = serde_json::to_value(&motion)?;
        round(&mut value);
        std::fs::write(
            dir.join(format!("{name}.json")),
            serde_json::to_string(&value)?,
        )?;
        println!("{name}: {} frames", motion.frames.len());
    }
    Ok(())
}

fn round(v: &mut serde_json::Value) {
    match v {
        serde_json::Value::Number(n) if n.is_f64() => {
            if let Some(x) = n.as_f64() {
                *v = serde_json::json!((x * 100.0).round() / 100.0);
            }
        }
        serde_json::Value::Array(a) => a.iter_mut().for_each(round),
        serde_json::Value::Object(o) => o.values_mut().for_each(round),
        _ => {}
    }
}
