//! Every shader in `shaders/` parses and validates with naga, the WGSL
//! front end wgpu uses, so a broken shader fails on machines without a GPU.

use std::fs;
use std::path::Path;

fn validate(path: &Path) -> Result<(), String> {
    let source = fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    validate_source(&source, &path.display().to_string())
}

fn validate_source(source: &str, name: &str) -> Result<(), String> {
    let module = naga::front::wgsl::parse_str(source)
        .map_err(|e| e.emit_to_string_with_path(source, name))?;
    let mut validator = naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::empty(),
    );
    validator
        .validate(&module)
        .map_err(|e| e.emit_to_string_with_path(source, name))?;
    if module.entry_points.is_empty() {
        return Err(format!("{name}: no entry point"));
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
        shaders.len() >= 3,
        "expected cwt.wgsl, fft.wgsl and maps.wgsl, found {shaders:?}"
    );
    let failures: Vec<String> = shaders.iter().filter_map(|p| validate(p).err()).collect();
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// `shaders/fft.wgsl` is instantiated per FFT size (its TEMPLATE constants
/// replaced by `driveby::cwt::gpu::fft::shader_source`): every size the
/// device plan may use validates, including the odd-log2 ones with a
/// radix-2 stage.
#[test]
fn every_fft_instance_validates_with_naga() {
    use driveby::cwt::gpu::fft::{shader_source, FFT_CAP, FFT_MIN};
    let mut m = FFT_MIN;
    let mut failures = Vec::new();
    while m <= FFT_CAP {
        let src = shader_source(m).expect("a valid size");
        if let Err(e) = validate_source(&src, &format!("shaders/fft.wgsl (M = {m})")) {
            failures.push(e);
        }
        m *= 2;
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
