//! Every WGSL file parses and validates with naga; needs no adapter, so a
//! broken shader fails here before any GPU test runs. Compute kernels must
//! have a compute entry point `main`; the renderer's shaders (`render_*.wgsl`)
//! must instead have a vertex and a fragment entry point.

use std::path::Path;

#[test]
fn every_wgsl_file_validates() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
    let mut checked = Vec::new();
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("wgsl") {
            continue;
        }
        let mut src = std::fs::read_to_string(&path).unwrap();
        // WGSL has no includes: a kernel that names a shared part with
        // "// Appends NAME.wgsl.inc" is compiled joined with it, so validate
        // exactly that.
        for line in src.clone().lines() {
            if let Some(part) = line
                .strip_prefix("// Appends ")
                .and_then(|r| r.split_whitespace().next())
            {
                src.push_str(
                    &std::fs::read_to_string(dir.join(part))
                        .unwrap_or_else(|e| panic!("{}: {part}: {e}", path.display())),
                );
            }
        }
        let module = naga::front::wgsl::parse_str(&src).unwrap_or_else(|e| {
            panic!(
                "{} does not parse:\n{}",
                path.display(),
                e.emit_to_string(&src)
            )
        });
        naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::empty(),
        )
        .validate(&module)
        .unwrap_or_else(|e| {
            panic!(
                "{} does not validate:\n{}",
                path.display(),
                e.emit_to_string(&src)
            )
        });
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let has = |stage: naga::ShaderStage| module.entry_points.iter().any(|ep| ep.stage == stage);
        if name.starts_with("render_") {
            assert!(
                has(naga::ShaderStage::Vertex) && has(naga::ShaderStage::Fragment),
                "{} is a render shader without both a vertex and a fragment entry point",
                path.display()
            );
        } else {
            assert!(
                module
                    .entry_points
                    .iter()
                    .any(|ep| ep.name == "main" && ep.stage == naga::ShaderStage::Compute),
                "{} has no compute entry point `main`",
                path.display()
            );
        }
        checked.push(name);
    }
    checked.sort();
    for k in [
        "interpolate.wgsl",
        "rhs.wgsl",
        "solve.wgsl",
        "spread.wgsl",
        "render_scene.wgsl",
    ] {
        assert!(
            checked.iter().any(|c| c == k),
            "{k} missing from {checked:?}"
        );
    }
}
