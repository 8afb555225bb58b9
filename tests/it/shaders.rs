//! Every shader parses and validates with naga, checked on exactly the
//! source the library compiles (each kernel's `Shader`, as
//! `ibrod::fluid::gpu::registry` lists them): the generated declarations,
//! the file and its appended parts. Needs no adapter, so a
//! broken shader fails here before any GPU test runs. Beyond validity, the
//! Rust side and the WGSL must agree on every binding (name, index, access)
//! and on the layout of every struct the host writes into a buffer.

use ibrod::fluid::gpu::registry::{self, SHADERS};
use ibrod::fluid::gpu::shaders::{Access, Shader};
use std::collections::BTreeSet;
use std::path::Path;

fn parse(what: &str, src: &str) -> naga::Module {
    let module = naga::front::wgsl::parse_str(src)
        .unwrap_or_else(|e| panic!("{what} does not parse:\n{}", e.emit_to_string(src)));
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::empty(),
    )
    .validate(&module)
    .unwrap_or_else(|e| panic!("{what} does not validate:\n{}", e.emit_to_string(src)));
    module
}

fn shaders_dir() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders")
}

/// Names in `shaders/` ending in `suffix`.
fn files_ending(suffix: &str) -> BTreeSet<String> {
    std::fs::read_dir(shaders_dir())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(suffix))
        .collect()
}

/// (binding, name, access) of every resource naga reflects from the
/// module's globals, in binding order.
fn reflected(s: &Shader, module: &naga::Module) -> Vec<(u32, String, Access)> {
    let mut out = Vec::new();
    for (_, g) in module.global_variables.iter() {
        let Some(b) = &g.binding else { continue };
        assert_eq!(b.group, 0, "{}: only group 0 is bound", s.file);
        let access = match g.space {
            naga::AddressSpace::Uniform => Access::Uniform,
            naga::AddressSpace::Storage { access }
                if access.contains(naga::StorageAccess::STORE) =>
            {
                Access::ReadWrite
            }
            naga::AddressSpace::Storage { .. } => Access::Read,
            other => panic!("{}: binding {} in {other:?}", s.file, b.binding),
        };
        let name = g.name.clone().expect("bound globals are named");
        out.push((b.binding, name, access));
    }
    out.sort_by_key(|s| s.0);
    out
}

#[test]
fn every_compute_shader_validates_as_the_library_assembles_it() {
    for s in SHADERS {
        let src = registry::source(s.name).unwrap();
        let module = parse(s.file, &src);
        for ep in s.entry_points {
            assert!(
                module
                    .entry_points
                    .iter()
                    .any(|e| e.name == *ep && e.stage == naga::ShaderStage::Compute),
                "{} has no compute entry point `{ep}`",
                s.file
            );
        }
    }
}

#[test]
fn rust_bindings_match_the_wgsl_globals() {
    for s in SHADERS {
        let module = parse(s.file, &s.source());
        let mut declared: Vec<(u32, String, Access)> = s
            .bindings
            .iter()
            .map(|b| (b.binding, b.name.to_string(), b.access))
            .collect();
        declared.sort_by_key(|s| s.0);
        assert_eq!(
            reflected(s, &module),
            declared,
            "{}: the WGSL bindings (left) differ from the Rust binding type (right)",
            s.file
        );
    }
}

#[test]
fn split_sources_validate_and_bind_every_chunk() {
    use ibrod::fluid::gpu::split::Split;
    let mut split_kernels = 0;
    for s in SHADERS.iter().filter(|s| !s.grid.is_empty()) {
        for parts in [2u32, 4] {
            let split = Split { n: 32, parts };
            let src = s.source_split(split);
            let module = parse(&format!("{} in {parts} parts", s.file), &src);
            // Chunk 0 keeps every named slot; chunk c of grid var v is v_c at
            // the index the bind group puts it, with the slot's access.
            let mut want: Vec<(u32, String, Access)> = s
                .bindings
                .iter()
                .map(|b| (b.binding, b.name.to_string(), b.access))
                .collect();
            for (vi, v) in s.grid.iter().enumerate() {
                let access = s.bindings.iter().find(|b| b.name == v.name).unwrap().access;
                for c in 1..parts {
                    want.push((
                        s.chunk_binding(vi, c, parts),
                        format!("{}_{c}", v.name),
                        access,
                    ));
                }
            }
            want.sort_by_key(|w| w.0);
            assert_eq!(reflected(s, &module), want, "{} in {parts} parts", s.file);
        }
        // Unsplit, the source is the one `source()` gives.
        assert_eq!(s.source_split(Split::whole(32)), s.source());
        split_kernels += 1;
    }
    // Every kernel that touches the grid on the Stockham path.
    assert_eq!(split_kernels, 9);
}

#[test]
fn generated_structs_have_the_rust_layout() {
    let mut checked = BTreeSet::new();
    for s in SHADERS {
        let module = parse(s.file, &s.source());
        for l in s.structs {
            let (span, members) = module
                .types
                .iter()
                .find_map(|(_, t)| match &t.inner {
                    naga::TypeInner::Struct { members, span }
                        if t.name.as_deref() == Some(l.wgsl) =>
                    {
                        Some((*span, members))
                    }
                    _ => None,
                })
                .unwrap_or_else(|| panic!("{}: struct {} not found", s.file, l.wgsl));
            let got: Vec<(String, usize)> = members
                .iter()
                .map(|m| (m.name.clone().unwrap(), m.offset as usize))
                .collect();
            let want: Vec<(String, usize)> = l
                .fields
                .iter()
                .map(|f| (f.name.to_string(), f.offset))
                .collect();
            assert_eq!(
                got, want,
                "{}: struct {} members and WGSL offsets (left) differ from Rust's (right)",
                s.file, l.wgsl
            );
            if let Some(size) = l.size {
                assert_eq!(
                    span as usize, size,
                    "{}: struct {} is {span} bytes in WGSL, {size} in Rust",
                    s.file, l.wgsl
                );
            }
            checked.insert(l.wgsl);
        }
    }
    // The structs the issue names, at least, are among those checked.
    for name in ["RodHeader", "Point", "Rod", "Params"] {
        assert!(checked.contains(name), "{name} not checked: {checked:?}");
    }
}

#[test]
fn every_file_in_shaders_is_registered_or_rendered() {
    // A kernel missing from the registry would never be validated here,
    // yet the library, which compiles each kernel's own `Shader`, would
    // still run it.
    let registered: BTreeSet<String> = SHADERS.iter().map(|s| s.file.to_string()).collect();
    let compute: BTreeSet<String> = files_ending(".wgsl")
        .into_iter()
        .filter(|n| !n.starts_with("render_"))
        .collect();
    assert_eq!(compute, registered, "shaders/*.wgsl vs the registry");
    let parts: BTreeSet<String> = SHADERS
        .iter()
        .flat_map(|s| s.parts.iter().map(|(n, _)| n.to_string()))
        .collect();
    assert_eq!(
        files_ending(".wgsl.inc"),
        parts,
        "shaders/*.wgsl.inc vs the parts the registry appends"
    );
    for k in ["interpolate", "rhs", "solve", "spread", "reduce"] {
        assert!(registry::source(k).is_ok(), "{k} missing");
    }
    let err = registry::source("nonesuch").unwrap_err().to_string();
    assert!(err.contains("nonesuch") && err.contains("spread"), "{err}");
}

#[test]
fn render_shaders_validate() {
    // The renderer's shaders have no parts: validated from the file, which
    // src/render includes as it is.
    let render: Vec<String> = files_ending(".wgsl")
        .into_iter()
        .filter(|n| n.starts_with("render_"))
        .collect();
    assert!(
        render.iter().any(|n| n == "render_scene.wgsl"),
        "{render:?}"
    );
    for name in render {
        let src = std::fs::read_to_string(shaders_dir().join(&name)).unwrap();
        let module = parse(&name, &src);
        let has = |stage: naga::ShaderStage| module.entry_points.iter().any(|ep| ep.stage == stage);
        assert!(
            has(naga::ShaderStage::Vertex) && has(naga::ShaderStage::Fragment),
            "{name} is a render shader without both a vertex and a fragment entry point"
        );
    }
}
