//! Every shader in `shaders/` parses and validates with naga, the WGSL
//! front end wgpu uses, so a broken shader fails on machines without a GPU.

use std::fs;
use std::path::Path;

fn validate(path: &Path) -> Result<(), String> {
    let source = fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let name = path.display().to_string();
    let module = naga::front::wgsl::parse_str(&source)
        .map_err(|e| e.emit_to_string_with_path(&source, &name))?;
    let mut validator = naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::empty(),
    );
    validator
        .validate(&module)
        .map_err(|e| e.emit_to_string_with_path(&source, &name))?;
    if module.entry_points.is_empty() {
        return Err(format!("{}: no entry point", path.display()));
    }
    Ok(())
}

#[test]
fn every_shader_validates_with_naga() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
    let mut shaders: Vec<_> = fs::read_dir(&dir)
        .expect("shaders/ exists")
        .map(|e| e.expect("readable entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "wgsl"))
        .collect();
    shaders.sort();
    assert!(
        shaders.len() >= 2,
        "expected cwt.wgsl and maps.wgsl, found {shaders:?}"
    );
    let failures: Vec<String> = shaders.iter().filter_map(|p| validate(p).err()).collect();
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
