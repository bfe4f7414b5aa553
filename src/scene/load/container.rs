//! The file container: binary `.glb` (glTF 2.0 spec section 4.4) or plain JSON, and
//! the JSON document itself with its version and required extensions checked.

use super::error::{Diag, SceneError};
use super::extensions::SUPPORTED;
use gltf::json::Root;

/// `glTF` in ASCII, the first four bytes of every `.glb`.
const GLB_MAGIC: [u8; 4] = *b"glTF";
/// Chunk type of the JSON chunk (`JSON` in ASCII, little-endian).
const CHUNK_JSON: u32 = 0x4E4F_534A;
/// Chunk type of the binary chunk (`BIN\0` in ASCII, little-endian).
const CHUNK_BIN: u32 = 0x004E_4942;

/// The two parts of a glTF asset before any resource is resolved.
pub(crate) struct Container<'a> {
    /// The JSON text.
    pub json: &'a [u8],
    /// The GLB `BIN` chunk, when the file is a `.glb` that has one.
    pub bin: Option<&'a [u8]>,
}

fn read_u32(bytes: &[u8], at: usize) -> Option<u32> {
    let end = at.checked_add(4)?;
    let b: [u8; 4] = bytes.get(at..end)?.try_into().ok()?;
    Some(u32::from_le_bytes(b))
}

/// Splits `bytes` into JSON and BIN. `expect_glb` is set when the file name ends in
/// `.glb`, so a wrong magic number is reported as such rather than as bad JSON.
pub(crate) fn split<'a>(
    bytes: &'a [u8],
    expect_glb: bool,
    diag: &Diag,
) -> Result<Container<'a>, SceneError> {
    if bytes.starts_with(&GLB_MAGIC) {
        return split_glb(bytes, diag);
    }
    if expect_glb {
        let shown: Vec<String> = bytes.iter().take(4).map(|b| format!("{b:02x}")).collect();
        return Err(diag.invalid(format!(
            "not a GLB file: the first bytes are [{}], expected the magic 'glTF' (67 6c 54 46)",
            shown.join(" ")
        )));
    }
    // A UTF-8 byte order mark is not allowed by the spec but common; skip it.
    let json = bytes.strip_prefix(&[0xEF, 0xBB, 0xBF][..]).unwrap_or(bytes);
    Ok(Container { json, bin: None })
}

fn split_glb<'a>(bytes: &'a [u8], diag: &Diag) -> Result<Container<'a>, SceneError> {
    let truncated = |what: &str| {
        diag.invalid(format!("truncated GLB: {what} (the file has {} bytes)", bytes.len()))
    };
    let version = read_u32(bytes, 4).ok_or_else(|| truncated("the 12-byte header is cut off"))?;
    let length = read_u32(bytes, 8).ok_or_else(|| truncated("the 12-byte header is cut off"))?;
    if version != 2 {
        return Err(diag.invalid(format!("GLB version {version} is not supported (only 2)")));
    }
    let length = length as usize;
    if length > bytes.len() {
        return Err(truncated(&format!("the header declares {length} bytes")));
    }
    let body = &bytes[..length];
    let mut at = 12usize;
    let mut json = None;
    let mut bin = None;
    let mut chunk_index = 0usize;
    while at < body.len() {
        let chunk_len = read_u32(body, at)
            .ok_or_else(|| truncated(&format!("chunk {chunk_index} header is cut off")))?
            as usize;
        let chunk_type = read_u32(body, at + 4)
            .ok_or_else(|| truncated(&format!("chunk {chunk_index} header is cut off")))?;
        let start = at + 8;
        let end = start.checked_add(chunk_len).filter(|&e| e <= body.len()).ok_or_else(|| {
            truncated(&format!(
                "chunk {chunk_index} declares {chunk_len} bytes but only {} remain",
                body.len().saturating_sub(start)
            ))
        })?;
        let data = &body[start..end];
        match (chunk_index, chunk_type) {
            (0, CHUNK_JSON) => json = Some(data),
            (0, other) => {
                return Err(diag.invalid(format!(
                    "the first GLB chunk must be JSON, found chunk type 0x{other:08x}"
                )))
            }
            (1, CHUNK_BIN) => bin = Some(data),
            // Spec 4.4.3: unknown chunks are ignored.
            _ => {}
        }
        chunk_index += 1;
        // Chunks are 4-byte aligned; a final chunk may omit its padding in broken files.
        at = end.checked_add(3).map(|e| e & !3).unwrap_or(usize::MAX);
    }
    let json = json.ok_or_else(|| diag.invalid("GLB has no JSON chunk"))?;
    Ok(Container { json, bin })
}

/// Parses the glTF JSON into the `gltf` crate's document model (without the crate's
/// validation, which panics on some bad indices; the loader checks every reference
/// itself) and checks the version and required extensions.
pub(crate) fn parse_json(json: &[u8], diag: &Diag) -> Result<Root, SceneError> {
    let root: Root = serde_json::from_slice(json).map_err(|e| match e.classify() {
        serde_json::error::Category::Data => {
            diag.invalid(format!("JSON does not follow the glTF schema: {e}"))
        }
        _ => diag.invalid(format!("bad JSON: {e}")),
    })?;
    let version = root.asset.version.as_str();
    if version.split('.').next() != Some("2") {
        return Err(diag.json(
            "asset.version",
            format!("version '{version}' is not supported (only glTF 2.x)"),
        ));
    }
    check_required_extensions(&root, diag)?;
    Ok(root)
}

fn check_required_extensions(root: &Root, diag: &Diag) -> Result<(), SceneError> {
    for ext in &root.extensions_required {
        if SUPPORTED.iter().any(|(name, _)| name == ext) {
            continue;
        }
        let advice = if ext == "EXT_meshopt_compression" {
            "; meshopt-compressed buffers cannot be decoded: re-export the model without \
             meshopt compression (for example gltfpack without -c)"
                .to_owned()
        } else {
            String::new()
        };
        return Err(SceneError::UnsupportedExtension {
            file: diag.file.clone(),
            extension: ext.clone(),
            advice,
        });
    }
    Ok(())
}

/// Whether the file declares `name` in `extensionsUsed`.
pub(crate) fn uses_extension(root: &Root, name: &str) -> bool {
    root.extensions_used.iter().any(|e| e == name)
}
