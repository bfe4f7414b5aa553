//! Buffers, buffer views and accessors that point where they must not, and index
//! values past the vertex count.

use super::gltf::Gltf;
use super::Case;
use serde_json::json;

fn quad_with(edit: impl FnOnce(&mut Gltf)) -> Gltf {
    let mut g = Gltf::textured_quad();
    edit(&mut g);
    g
}

/// The buffer/accessor cases.
pub fn cases() -> Vec<Case> {
    // Two triangles over four vertices, u32 indices, for the index cases.
    let quad = [[-1.0, -1.0, 0.0], [1.0, -1.0, 0.0], [1.0, 1.0, 0.0], [-1.0, 1.0, 0.0]];
    vec![
        Case::error(
            "missing_bin_file",
            "buffers[0].uri names a .bin that does not exist",
            {
                let mut f = Gltf::textured_quad().gltf_files("missing_bin");
                f.remove(1);
                f
            },
            &["no such file|not found|missing|cannot|could not|failed"],
        )
        .naming("missing_bin.bin"),
        Case::error(
            "bin_file_shorter_than_byte_length",
            "the .bin holds 20 bytes, buffers[0].byteLength says 140",
            {
                let mut f = Gltf::textured_quad().gltf_files("short_bin");
                f[1].1.truncate(20);
                f
            },
            &["buffer"],
        ),
        Case::error(
            "buffer_byte_length_absurd",
            "buffers[0].byteLength is 2^50 (must be refused, not allocated)",
            quad_with(|g| g.json["buffers"][0]["byteLength"] = json!(1u64 << 50))
                .gltf_files("huge_buffer"),
            &["buffer"],
        ),
        Case::error(
            "buffer_view_past_buffer",
            "bufferViews[0] spans bytes 64..1064 of a 140-byte buffer",
            quad_with(|g| {
                g.json["bufferViews"][0]["byteOffset"] = json!(64);
                g.json["bufferViews"][0]["byteLength"] = json!(1000);
            })
            .glb_files("view_past_buffer"),
            &["buffer|view|length|range|bounds"],
        ),
        Case::error(
            "accessor_offset_past_view",
            "accessors[0].byteOffset 4096 in a 48-byte view",
            quad_with(|g| g.json["accessors"][0]["byteOffset"] = json!(4096))
                .glb_files("accessor_offset"),
            &["accessor|offset|range|bounds|view"],
        ),
        Case::error(
            "accessor_count_past_view",
            "accessors[0].count 1000 VEC3 floats in a 48-byte view",
            quad_with(|g| g.json["accessors"][0]["count"] = json!(1000))
                .glb_files("accessor_count"),
            &["accessor|count|range|bounds|view|length"],
        ),
        Case::error(
            "accessor_count_2_pow_31",
            "an index accessor count of 2^31 over 12 bytes (no allocation from the count)",
            quad_with(|g| g.json["accessors"][3]["count"] = json!(1u64 << 31))
                .glb_files("accessor_count_huge"),
            &["accessor|count|range|bounds|view|length|too large|limit"],
        ),
        Case::error(
            "stride_smaller_than_element",
            "byteStride 4 for VEC3 float positions (elements overlap)",
            quad_with(|g| g.json["bufferViews"][0]["byteStride"] = json!(4))
                .glb_files("stride_small"),
            &["stride"],
        ),
        Case::error(
            "stride_not_multiple_of_4",
            "byteStride 13",
            quad_with(|g| g.json["bufferViews"][0]["byteStride"] = json!(13))
                .glb_files("stride_odd"),
            &["stride"],
        ),
        Case::error(
            "stride_past_view",
            "byteStride 252 (the maximum) so 4 elements need 768 bytes of a 48-byte view",
            quad_with(|g| g.json["bufferViews"][0]["byteStride"] = json!(252))
                .glb_files("stride_huge"),
            &["stride|accessor|range|bounds|view|length"],
        ),
        Case::error(
            "accessor_offset_misaligned",
            "accessors[0].byteOffset 1 (float data must be 4-byte aligned)",
            quad_with(|g| {
                g.json["bufferViews"][0]["byteLength"] = json!(52);
                g.json["accessors"][0]["byteOffset"] = json!(1);
            })
            .glb_files("misaligned"),
            &["align|offset|accessor"],
        )
        .tolerated(),
        Case::error(
            "accessor_index_missing",
            "POSITION refers to accessors[99]",
            quad_with(|g| {
                g.json["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = json!(99)
            })
            .glb_files("accessor_99"),
            &["accessor|index|range|invalid|bounds"],
        ),
        Case::error(
            "buffer_view_index_missing",
            "accessors[0].bufferView = 42",
            quad_with(|g| g.json["accessors"][0]["bufferView"] = json!(42)).glb_files("view_42"),
            &["view|index|range|invalid|bounds"],
        ),
        Case::error(
            "position_wrong_component_type",
            "POSITION stored as unsigned bytes without KHR_mesh_quantization",
            quad_with(|g| g.json["accessors"][0]["componentType"] = json!(5121))
                .glb_files("position_u8"),
            &["position|component|type|quantiz|accessor"],
        )
        .error_or_warning(),
        Case::error(
            "position_wrong_type",
            "POSITION accessor of type SCALAR",
            quad_with(|g| g.json["accessors"][0]["type"] = json!("SCALAR"))
                .glb_files("position_scalar"),
            &["position|type|vec3|accessor"],
        ),
        Case::error(
            "float_indices",
            "an index accessor of FLOAT components",
            quad_with(|g| {
                g.json["accessors"][3]["componentType"] = json!(5126);
                g.json["accessors"][3]["count"] = json!(3);
            })
            .glb_files("float_indices"),
            &["ind|component|type"],
        ),
        Case::error(
            "index_past_vertex_count",
            "triangle (0, 1, 7) over 4 vertices",
            Gltf::triangles(&quad, Some(&[0, 1, 2, 0, 1, 7])).glb_files("index_past"),
            &["index|indices|range|vertex|bounds"],
        ),
        Case::error(
            "index_u32_max",
            "index 0xFFFFFFFF (Embree would read 48 GiB past the vertex buffer)",
            Gltf::triangles(&quad, Some(&[0, 1, 2, 0, 2, u32::MAX])).glb_files("index_max"),
            &["index|indices|range|vertex|bounds"],
        ),
        Case::error(
            "sparse_indices_past_count",
            "a sparse POSITION accessor whose sparse indices point past its count",
            {
                let mut g = Gltf::textured_quad();
                let off = g.bin.len();
                // sparse indices (u16) 1 and 900, then two VEC3 values.
                g.bin.extend_from_slice(&1u16.to_le_bytes());
                g.bin.extend_from_slice(&900u16.to_le_bytes());
                for v in [0.5f32, 0.5, 0.0, 0.25, 0.25, 0.0] {
                    g.bin.extend_from_slice(&v.to_le_bytes());
                }
                g.json["buffers"][0]["byteLength"] = json!(g.bin.len());
                if let Some(v) = g.json["bufferViews"].as_array_mut() {
                    v.push(json!({"buffer": 0, "byteOffset": off, "byteLength": 4}));
                    v.push(json!({"buffer": 0, "byteOffset": off + 4, "byteLength": 24}));
                }
                g.json["accessors"][0]["sparse"] = json!({
                    "count": 2,
                    "indices": {"bufferView": 4, "componentType": 5123},
                    "values": {"bufferView": 5}
                });
                g.glb_files("sparse_past")
            },
            &["sparse|index|indices|range|bounds"],
        )
        .tolerated(),
        Case::error(
            "sparse_values_short",
            "a sparse accessor with 3 sparse indices but room for only 1 value \
             (gltf 1.4.1's SparseIter unwraps the missing values)",
            {
                let mut g = Gltf::textured_quad();
                let off = g.bin.len();
                for i in [0u16, 1, 2, 0] {
                    g.bin.extend_from_slice(&i.to_le_bytes());
                }
                for v in [0.5f32, 0.5, 0.0] {
                    g.bin.extend_from_slice(&v.to_le_bytes());
                }
                g.json["buffers"][0]["byteLength"] = json!(g.bin.len());
                if let Some(v) = g.json["bufferViews"].as_array_mut() {
                    v.push(json!({"buffer": 0, "byteOffset": off, "byteLength": 6}));
                    v.push(json!({"buffer": 0, "byteOffset": off + 8, "byteLength": 12}));
                }
                g.json["accessors"][0]["sparse"] = json!({
                    "count": 3,
                    "indices": {"bufferView": 4, "componentType": 5123},
                    "values": {"bufferView": 5}
                });
                g.glb_files("sparse_short")
            },
            &["sparse|accessor|range|bounds|length|short"],
        ),
        Case::error(
            "data_uri_bad_base64",
            "buffers[0].uri is a data: URI with invalid base64",
            quad_with(|g| {
                g.json["buffers"][0]["uri"] =
                    json!("data:application/octet-stream;base64,@@@not*base64!!");
            })
            .gltf_files("bad_base64"),
            &["base64|data|uri|invalid|decode"],
        ),
        Case::error(
            "buffer_uri_http",
            "buffers[0].uri is an http:// URL (no network access, ever)",
            quad_with(|g| g.json["buffers"][0]["uri"] = json!("http://192.0.2.1/scene.bin"))
                .gltf_files("http_uri"),
            &["scheme|http|uri|unsupported|url|remote"],
        ),
    ]
}
