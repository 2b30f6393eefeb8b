//! Every WGSL file in shaders/ parses and validates with naga, the compiler wgpu itself uses.

#[test]
fn all_shaders_validate() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
    let mut checked = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("wgsl") {
            continue;
        }
        let src = std::fs::read_to_string(&path).unwrap();
        let module = naga::front::wgsl::parse_str(&src)
            .unwrap_or_else(|e| panic!("{}: {}", path.display(), e.emit_to_string(&src)));
        naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::empty(),
        )
        .validate(&module)
        .unwrap_or_else(|e| panic!("{}: {e:?}", path.display()));
        if path.file_name().and_then(|n| n.to_str()) == Some("draw.wgsl") {
            // The renderer's pipelines name these entry points.
            let names: Vec<&str> = module
                .entry_points
                .iter()
                .map(|e| e.name.as_str())
                .collect();
            for want in ["vs_mesh", "fs_mesh", "vs_flat", "fs_flat"] {
                assert!(names.contains(&want), "draw.wgsl lacks {want}: {names:?}");
            }
        }
        checked += 1;
    }
    assert!(checked >= 1, "no shaders found in {}", dir.display());
}
