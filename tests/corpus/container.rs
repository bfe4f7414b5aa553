//! GLB framing (spec 4.4: header, chunk lengths and types) and the JSON document.

use super::gltf::{
    chunk, chunk_with_length, glb, glb_header, to_bytes, Gltf, GLB_BIN, GLB_JSON, GLB_MAGIC,
};
use super::{one, Case};
use serde_json::json;

/// The container cases.
pub fn cases() -> Vec<Case> {
    let base = Gltf::textured_quad();
    let good = base.glb();
    let json = to_bytes(&base.json);
    let side = base.side_files.clone();
    let with_side = |name: &str, bytes: Vec<u8>| {
        let mut f = one(name, bytes);
        f.extend(side.iter().cloned());
        f
    };
    let mut padded_json = json.clone();
    while !padded_json.len().is_multiple_of(4) {
        padded_json.push(b' ');
    }
    let total = |body: usize| (12 + body) as u32;

    let mut cases = vec![
        Case::clean(
            "baseline_glb",
            "control: the valid textured quad as .glb (the harness must pass it)",
            base.glb_files("baseline"),
        ),
        Case::clean(
            "baseline_gltf",
            "control: the valid textured quad as .gltf + .bin + .png",
            base.gltf_files("baseline"),
        ),
        Case::error(
            "empty_file",
            "a .glb of zero bytes",
            one("empty.glb", Vec::new()),
            &["empty|truncat|too short|unexpected end|eof|header|magic|expected value"],
        ),
        Case::error(
            "header_only_8_bytes",
            "a GLB cut inside its 12-byte header",
            one("short_header.glb", good[..8].to_vec()),
            &["truncat|too short|unexpected end|eof|header|fill whole buffer|read"],
        ),
        Case::error(
            "wrong_magic",
            "GLB header with magic 'glTX' instead of 'glTF'",
            with_side("wrong_magic.glb", {
                let mut b = good.clone();
                b[3] = b'X';
                b
            }),
            &["magic|not a glb|not glb|json|expected value|invalid"],
        ),
        Case::error(
            "glb_version_1",
            "GLB header version 1 (glTF 1.0 binary)",
            with_side("version1.glb", {
                let mut b = good.clone();
                b[4..8].copy_from_slice(&1u32.to_le_bytes());
                b
            }),
            &["version"],
        ),
        Case::error(
            "glb_version_3",
            "GLB header version 3 (from the future)",
            with_side("version3.glb", {
                let mut b = good.clone();
                b[4..8].copy_from_slice(&3u32.to_le_bytes());
                b
            }),
            &["version"],
        ),
        Case::error(
            "header_length_past_end",
            "GLB header length says 1 MiB, file is a few hundred bytes",
            with_side("long_header.glb", {
                let mut b = good.clone();
                b[8..12].copy_from_slice(&(1u32 << 20).to_le_bytes());
                b
            }),
            &["length|truncat|exceed|short|read"],
        ),
        Case::error(
            "json_chunk_length_past_end",
            "JSON chunk length larger than the file (oversized chunk)",
            with_side("json_chunk_oversized.glb", {
                let c = chunk_with_length(GLB_JSON, padded_json.len() as u32 + 4096, &padded_json);
                let mut b = glb_header(GLB_MAGIC, 2, total(c.len()));
                b.extend(c);
                b
            }),
            &["length|truncat|exceed|chunk"],
        ),
        Case::error(
            "json_chunk_length_4gib",
            "JSON chunk length 0xFFFFFFF0: must not be allocated up front",
            with_side("json_chunk_huge.glb", {
                let c = chunk_with_length(GLB_JSON, 0xFFFF_FFF0, &padded_json);
                let mut b = glb_header(GLB_MAGIC, 2, 0xFFFF_FFFF);
                b.extend(c);
                b
            }),
            &["length|truncat|exceed|chunk"],
        ),
        Case::error(
            "bin_chunk_length_past_end",
            "BIN chunk length larger than what follows it",
            with_side("bin_chunk_oversized.glb", {
                let mut body = chunk(GLB_JSON, &padded_json);
                body.extend(chunk_with_length(GLB_BIN, base.bin.len() as u32 * 4, &base.bin));
                let mut b = glb_header(GLB_MAGIC, 2, total(body.len()));
                b.extend(body);
                b
            }),
            &["length|truncat|exceed|chunk|bin"],
        ),
        Case::error(
            "bin_chunk_shorter_than_buffer",
            "BIN chunk holds half of what buffers[0].byteLength declares",
            with_side("bin_chunk_short.glb", {
                let half = &base.bin[..base.bin.len() / 2];
                glb(&padded_json, Some(half))
            }),
            &["buffer"],
        ),
        Case::error(
            "first_chunk_is_bin",
            "the first chunk is BIN instead of JSON",
            with_side("bin_first.glb", {
                let mut body = chunk(GLB_BIN, &base.bin);
                body.extend(chunk(GLB_JSON, &padded_json));
                let mut b = glb_header(GLB_MAGIC, 2, total(body.len()));
                b.extend(body);
                b
            }),
            &["chunk|json|expect"],
        ),
        Case::error(
            "glb_missing_bin_chunk",
            "buffer 0 has no uri but the GLB has no BIN chunk",
            with_side("no_bin.glb", glb(&padded_json, None)),
            &["bin|blob|buffer"],
        ),
        Case::error(
            "glb_truncated_in_bin",
            "a valid GLB cut in the middle of its BIN chunk",
            with_side("truncated_bin.glb", good[..good.len() - base.bin.len() / 2].to_vec()),
            &["truncat|length|exceed|short|chunk"],
        ),
        Case::error(
            "glb_truncated_in_json",
            "a valid GLB cut in the middle of its JSON chunk",
            with_side("truncated_json.glb", good[..20 + json.len() / 2].to_vec()),
            &["truncat|length|exceed|short|chunk"],
        ),
        Case::error(
            "glb_json_not_utf8",
            "the JSON chunk contains invalid UTF-8",
            with_side("json_latin1.glb", {
                let mut j = padded_json.clone();
                // Replace the generator string's first letter by a lone continuation byte.
                if let Some(p) = j.windows(8).position(|w| w == b"satrende") {
                    j[p] = 0xC0;
                }
                glb(&j, Some(&base.bin))
            }),
            &["utf|json|invalid|unicode"],
        ),
        Case::error(
            "bad_json_unterminated",
            "a .gltf whose JSON stops mid-object",
            {
                let mut f = base.gltf_files("unterminated");
                let half = f[0].1.len() / 2;
                f[0].1.truncate(half);
                f
            },
            &["json|eof|expected|parse|syntax"],
        ),
        Case::error(
            "bad_json_trailing_garbage",
            "a .gltf with text after the top-level object",
            {
                let mut f = base.gltf_files("trailing");
                f[0].1.extend_from_slice(b" }} garbage");
                f
            },
            &["json|trailing|expected|parse|syntax"],
        ),
        Case::error(
            "json_top_level_array",
            "valid JSON that is an array, not a glTF object",
            one("array.gltf", b"[1, 2, 3]".to_vec()),
            &["json|expected|invalid|struct|map|object"],
        ),
        Case::error(
            "json_missing_asset",
            "a document without the required `asset`",
            {
                let mut g = base.clone();
                g.json.as_object_mut().map(|o| o.remove("asset"));
                g.gltf_files("no_asset")
            },
            &["asset"],
        ),
        Case::error(
            "asset_version_1",
            "asset.version \"1.0\"",
            {
                let mut g = base.clone();
                g.json["asset"]["version"] = json!("1.0");
                g.gltf_files("asset_v1")
            },
            &["version"],
        ),
        Case::error(
            "json_wrong_types",
            "accessor count is a string and componentType a float",
            {
                let mut g = base.clone();
                g.json["accessors"][0]["count"] = json!("four");
                g.json["accessors"][0]["componentType"] = json!(5126.5);
                g.gltf_files("wrong_types")
            },
            &["json|invalid|expected|type"],
        ),
        Case::error(
            "json_nested_100k",
            "100,000 nested arrays in `extras` (recursion depth)",
            {
                let mut f = base.gltf_files("nested");
                let nested = format!("{}{}", "[".repeat(100_000), "]".repeat(100_000));
                let at = f[0].1.len() - 1;
                f[0].1.splice(at..at, format!(",\"extras\":{nested}").into_bytes());
                f
            },
            &["json|recursion|depth|nest|limit"],
        )
        .tolerated(),
    ];
    cases.push(Case::error(
        "json_duplicate_keys_and_nulls",
        "`meshes` is null and the node's mesh index is negative",
        {
            let mut g = base.clone();
            g.json["meshes"] = json!(null);
            g.json["nodes"][0]["mesh"] = json!(-1);
            g.gltf_files("nulls")
        },
        &["json|invalid|expected|mesh|index"],
    ));
    cases
}
