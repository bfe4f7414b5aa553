//! Coordinates and triangles: NaN, infinities, huge and tiny values, zero-area and
//! duplicate triangles, bad primitive modes, hostile UVs and transforms.

use super::gltf::{push_f32s, Gltf};
use super::Case;
use serde_json::json;

const QUAD: [[f32; 3]; 4] =
    [[-1.0, -1.0, 0.0], [1.0, -1.0, 0.0], [1.0, 1.0, 0.0], [-1.0, 1.0, 0.0]];

/// The quad's vertices followed by `extra`, indexed as the quad's two triangles plus
/// one triangle per three extra vertices.
fn quad_plus(extra: &[[f32; 3]]) -> Gltf {
    let mut pos = QUAD.to_vec();
    pos.extend_from_slice(extra);
    let mut idx = vec![0, 1, 2, 0, 2, 3];
    idx.extend(4..pos.len() as u32);
    Gltf::triangles(&pos, Some(&idx))
}

/// The textured quad with its TEXCOORD_0 replaced by `uvs`.
fn quad_with_uvs(uvs: [[f32; 2]; 4]) -> Gltf {
    let mut g = Gltf::textured_quad();
    let off = push_f32s(&mut g.bin, uvs.iter().flatten());
    g.json["buffers"][0]["byteLength"] = json!(g.bin.len());
    g.json["bufferViews"][2]["byteOffset"] = json!(off);
    g
}

/// The geometry cases.
pub fn cases() -> Vec<Case> {
    let nan = f32::NAN;
    let inf = f32::INFINITY;
    let dropped = "drop|skip|ignor|remov|discard";
    vec![
        Case::warning(
            "nan_position",
            "one triangle of three has a NaN vertex: dropped and counted",
            quad_plus(&[[0.0, 0.0, 0.5], [nan, 0.0, 0.5], [0.0, 0.5, 0.5]]).glb_files("nan"),
            &["nan|non-finite|not finite|finite", dropped],
        ),
        Case::warning(
            "inf_position",
            "a triangle with +Inf and -Inf coordinates: dropped and counted",
            quad_plus(&[[inf, 0.0, 0.5], [0.0, -inf, 0.5], [0.0, 0.5, 0.5]]).glb_files("inf"),
            &["inf|non-finite|not finite|finite", dropped],
        ),
        Case::error(
            "all_positions_nan",
            "every vertex is NaN: nothing is left to render",
            Gltf::triangles(&[[nan; 3]; 6], Some(&[0, 1, 2, 3, 4, 5])).glb_files("all_nan"),
            &["nan|non-finite|not finite|finite|empty|no triangles|nothing"],
        )
        .error_or_warning(),
        Case::clean(
            "huge_coordinates",
            "a triangle spanning +-1e38 next to the quad (bounds overflow to infinity)",
            quad_plus(&[[-1e38, -1e38, -5.0], [1e38, -1e38, -5.0], [0.0, 1e38, -5.0]])
                .glb_files("huge"),
        ),
        Case::clean(
            "max_float_coordinates",
            "a triangle at +-f32::MAX (its edge vectors overflow)",
            quad_plus(&[[-f32::MAX, 0.0, -5.0], [f32::MAX, 0.0, -5.0], [0.0, f32::MAX, -5.0]])
                .glb_files("max_float"),
        )
        .tolerated(),
        Case::clean(
            "subnormal_triangle",
            "a triangle of size 1e-40 (subnormal coordinates)",
            quad_plus(&[[0.0, 0.0, 0.5], [1e-40, 0.0, 0.5], [0.0, 1e-40, 0.5]])
                .glb_files("subnormal"),
        )
        .tolerated(),
        Case::warning(
            "zero_area_triangles",
            "a repeated-vertex and a collinear triangle beside the quad: dropped and counted",
            quad_plus(&[
                [0.0, 0.0, 0.5],
                [0.0, 0.0, 0.5],
                [0.5, 0.5, 0.5],
                [0.0, 0.0, 0.5],
                [0.25, 0.25, 0.5],
                [0.5, 0.5, 0.5],
            ])
            .glb_files("zero_area"),
            &["degenerate|zero-area|zero area", dropped],
        ),
        Case::error(
            "only_degenerate_triangles",
            "every triangle has zero area",
            Gltf::triangles(
                &[[0.0; 3], [1.0, 1.0, 0.0], [2.0, 2.0, 0.0]],
                Some(&[0, 1, 2, 0, 0, 0]),
            )
            .glb_files("only_degenerate"),
            &["degenerate|zero-area|zero area|empty|no triangles|nothing"],
        )
        .error_or_warning(),
        Case::clean("duplicate_triangles", "the same triangle 10,000 times, both windings", {
            let mut idx = Vec::new();
            for k in 0..10_000u32 {
                idx.extend(if k % 2 == 0 { [0, 1, 2] } else { [0, 2, 1] });
            }
            Gltf::triangles(&QUAD[..3], Some(&idx)).glb_files("duplicates")
        }),
        Case::error(
            "non_indexed_count_not_multiple_of_3",
            "TRIANGLES without indices over 4 vertices",
            Gltf::triangles(&QUAD, None).glb_files("count4"),
            &["multiple|divisible|count|triangle|incomplete|leftover"],
        )
        .tolerated(),
        Case::error(
            "invalid_primitive_mode",
            "primitive mode 9 (modes are 0..=6)",
            {
                let mut g = Gltf::textured_quad();
                g.json["meshes"][0]["primitives"][0]["mode"] = json!(9);
                g.glb_files("mode9")
            },
            &["mode"],
        ),
        Case::clean(
            "strip_and_fan_too_short",
            "a TRIANGLE_STRIP and a TRIANGLE_FAN of two vertices each, beside the quad",
            {
                let mut g = Gltf::textured_quad();
                let short = json!({"attributes": {"POSITION": 0}, "indices": 4, "mode": 5});
                let fan = json!({"attributes": {"POSITION": 0}, "indices": 4, "mode": 6});
                if let Some(p) = g.json["meshes"][0]["primitives"].as_array_mut() {
                    p.push(short);
                    p.push(fan);
                }
                if let Some(a) = g.json["accessors"].as_array_mut() {
                    a.push(json!({"bufferView": 3, "componentType": 5123, "count": 2, "type": "SCALAR"}));
                }
                g.glb_files("short_strip")
            },
        ),
        Case::clean(
            "zero_scale_node",
            "the mesh node has scale [0, 0, 0]: every world-space triangle collapses",
            {
                let mut g = Gltf::textured_quad();
                g.json["nodes"][0]["scale"] = json!([0.0, 0.0, 0.0]);
                g.glb_files("zero_scale")
            },
        )
        .tolerating(&["degenerate|zero-area|zero area|empty|no triangles|nothing|scale"]),
        Case::warning(
            "transform_overflows_to_inf",
            "node scale 1e30 on coordinates up to 1e10: world positions overflow to infinity",
            {
                let mut g = quad_plus(&[[1e10, 0.0, 0.0], [0.0, 1e10, 0.0], [0.0, 0.0, 1e10]]);
                g.json["nodes"][0]["scale"] = json!([1e30, 1e30, 1e30]);
                g.glb_files("overflow")
            },
            &["inf|non-finite|not finite|finite|overflow"],
        )
        .error_or_warning(),
        Case::clean("singular_matrix", "a node matrix of all zeros but a 1 in the corner", {
            let mut g = Gltf::textured_quad();
            let mut m = [0.0f32; 16];
            m[15] = 1.0;
            g.json["nodes"][0]["matrix"] = json!(m);
            g.glb_files("singular")
        })
        .tolerating(&["degenerate|zero-area|zero area|empty|no triangles|nothing|matrix|singular"]),
        Case::clean(
            "texcoords_nan",
            "TEXCOORD_0 all NaN (footprints and texture lookups must stay finite)",
            quad_with_uvs([[nan, nan]; 4]).glb_files("uv_nan"),
        )
        .tolerated(),
        Case::clean(
            "texcoords_huge",
            "TEXCOORD_0 at +-1e30: REPEAT over 1e30 periods",
            quad_with_uvs([[-1e30, 1e30], [1e30, 1e30], [1e30, -1e30], [-1e30, -1e30]])
                .glb_files("uv_huge"),
        ),
        Case::clean(
            "texcoords_degenerate",
            "all four TEXCOORD_0 equal (zero UV Jacobian)",
            quad_with_uvs([[0.5, 0.5]; 4]).glb_files("uv_same"),
        ),
        Case::clean("normals_zero_and_nan", "NORMAL all zero-length", {
            let mut g = Gltf::textured_quad();
            let off = push_f32s(&mut g.bin, [0.0f32; 12].iter());
            g.json["buffers"][0]["byteLength"] = json!(g.bin.len());
            g.json["bufferViews"][1]["byteOffset"] = json!(off);
            g.glb_files("normals_zero")
        }),
        Case::clean(
            "absurd_material_factors",
            "base colour 1e30, emissive strength 1e38, negative alpha cutoff",
            {
                let mut g = Gltf::textured_quad();
                let m = &mut g.json["materials"][0];
                m["pbrMetallicRoughness"]["baseColorFactor"] = json!([1e30, 1e30, 1e30, 1.0]);
                m["emissiveFactor"] = json!([1.0, 1.0, 1.0]);
                m["extensions"] =
                    json!({"KHR_materials_emissive_strength": {"emissiveStrength": 1e38}});
                m["alphaMode"] = json!("MASK");
                m["alphaCutoff"] = json!(-1.0);
                g.json["extensionsUsed"] = json!(["KHR_materials_emissive_strength"]);
                g.glb_files("factors")
            },
        )
        .tolerated(),
        Case::error(
            "camera_zero_fov",
            "the scene camera has yfov 0 and aspectRatio 0",
            {
                let mut g = Gltf::textured_quad();
                g.json["cameras"][0]["perspective"]["yfov"] = json!(0.0);
                g.json["cameras"][0]["perspective"]["aspectRatio"] = json!(0.0);
                g.glb_files("camera_fov0")
            },
            &["camera|fov|aspect"],
        )
        .tolerated(),
        Case::clean(
            "light_degenerate_spot",
            "a spot light with zero cone angles and an intensity of 1e38",
            {
                let mut g = Gltf::textured_quad();
                g.json["extensionsUsed"] = json!(["KHR_lights_punctual"]);
                g.json["extensions"] = json!({"KHR_lights_punctual": {"lights": [{
                    "type": "spot", "intensity": 1e38,
                    "spot": {"innerConeAngle": 0.0, "outerConeAngle": 0.0}
                }]}});
                if let Some(n) = g.json["nodes"].as_array_mut() {
                    n.push(json!({"translation": [0.0, 0.0, 2.0],
                        "extensions": {"KHR_lights_punctual": {"light": 0}}}));
                }
                if let Some(n) = g.json["scenes"][0]["nodes"].as_array_mut() {
                    n.push(json!(2));
                }
                g.glb_files("spot0")
            },
        )
        .tolerated(),
    ]
}
