//! GLSL 4.50: the WGSL module through naga's GLSL backend, functions only.

use crate::ExportError;
use naga::back::glsl;

/// The entry point naga needs to write a module; dropped from the output.
const ENTRY: &str = "tress_glsl_entry";

/// GLSL 4.50 functions (no `#version`, no `main`) equivalent to the WGSL module `wgsl`: with
/// `#version 450` in front and a `main` of the caller's after, it compiles as any stage.
pub fn generate(wgsl: &str) -> Result<String, ExportError> {
    let src = format!("{wgsl}\n@compute @workgroup_size(1)\nfn {ENTRY}() {{}}\n");
    let module = naga::front::wgsl::parse_str(&src)
        .map_err(|e| ExportError::Internal(e.emit_to_string(&src)))?;
    let info = naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::all(),
    )
    .validate(&module)
    .map_err(|e| ExportError::Internal(e.emit_to_string(&src)))?;
    let options = glsl::Options {
        version: glsl::Version::Desktop(450),
        writer_flags: glsl::WriterFlags::INCLUDE_UNUSED_ITEMS,
        binding_map: Default::default(),
        zero_initialize_workgroup_memory: false,
    };
    let pipeline = glsl::PipelineOptions {
        shader_stage: naga::ShaderStage::Compute,
        entry_point: ENTRY.to_string(),
        multiview: None,
    };
    let mut out = String::new();
    glsl::Writer::new(
        &mut out,
        &module,
        &info,
        &options,
        &pipeline,
        naga::proc::BoundsCheckPolicies::default(),
    )
    .and_then(|mut w| w.write())
    .map_err(|e| ExportError::Internal(format!("naga's GLSL backend: {e}")))?;
    let mut lines = Vec::new();
    let mut in_main = false;
    for line in out.lines() {
        if line.starts_with("#version") || line.starts_with("layout(local_size") {
            continue;
        }
        if line.starts_with("void main(") {
            in_main = true;
        }
        if !in_main {
            lines.push(line);
        } else if line == "}" {
            in_main = false;
        }
    }
    let header = "// tress material — written by `tress export --format glsl` (GLSL 4.50, functions only).\n\
                  // Put `#version 450` before this file; call tress_single / tress_multiple from your\n\
                  // own main (see docs/export.md).\n";
    Ok(format!("{header}{}\n", lines.join("\n").trim()))
}
