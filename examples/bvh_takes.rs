//! §4.2 Writes the BVH takes the browser and command-line tests open: a walk and jumping jacks
//! in the Mixamo, CMU and Rokoko conventions (`capture::bvh::synthetic`), two seconds at 30 fps.
//! `cargo run --example bvh_takes [DIR]` (default `tests/fixtures/bvh`).

use skelanim::capture::bvh::synthetic::{take, Act, Convention};
use skelanim::capture::bvh::write::write;
use std::path::PathBuf;

fn main() -> std::io::Result<()> {
    let dir = std::env::args()
        .nth(1)
        .map_or_else(|| PathBuf::from("tests/fixtures/bvh"), PathBuf::from);
    std::fs::create_dir_all(&dir)?;
    for c in [Convention::Mixamo, Convention::Cmu, Convention::Rokoko] {
        for (act, name) in [(Act::Walk, "walk"), (Act::Jacks, "jacks")] {
            // The Rokoko takes are turned Z up, as some exporters write them.
            let bvh = take(c, act, 61, 30.0, c == Convention::Rokoko);
            let path = dir.join(format!("{}_{name}.bvh", c.name()));
            std::fs::write(&path, write(&bvh))?;
            println!("{}", path.display());
        }
    }
    Ok(())
}
