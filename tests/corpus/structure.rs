//! Document structure: required extensions, node graphs (cycles, shared children,
//! exponential instancing, very deep chains), scene references, non-UTF-8 URIs and
//! sheer size (a million empty primitives).

use super::gltf::{glb, to_bytes, Gltf};
use super::Case;
use serde_json::{json, Value};

fn quad_with(edit: impl FnOnce(&mut Value)) -> Gltf {
    let mut g = Gltf::textured_quad();
    edit(&mut g.json);
    g
}

/// `nodes` replaced by `nodes`, the scene's roots by `roots`; node 0's mesh is kept
/// wherever `mesh_node` says.
fn with_nodes(nodes: Vec<Value>, roots: Vec<usize>) -> Gltf {
    quad_with(|j| {
        j["nodes"] = Value::Array(nodes);
        j["scenes"][0]["nodes"] = json!(roots);
    })
}

const HIERARCHY: &str = "cycle|cyclic|loop|recurs|parent|hierarchy|tree|ancestor";

/// A GLB of the quad with `n` extra primitives made by `primitive(i)`, written as
/// text directly (serde_json values for a million primitives would cost far more
/// memory than the test needs).
fn many_primitives(n: usize, primitive: &str, edit: impl FnOnce(&mut Value)) -> Vec<u8> {
    let mut g = Gltf::textured_quad();
    edit(&mut g.json);
    let mut text = String::from_utf8(to_bytes(&g.json)).unwrap_or_default();
    let first = r#""primitives":["#;
    let at = text.find(first).map(|p| p + first.len()).unwrap_or(0);
    let mut extra = String::with_capacity(n * (primitive.len() + 1));
    for _ in 0..n {
        extra.push_str(primitive);
        extra.push(',');
    }
    text.insert_str(at, &extra);
    glb(text.as_bytes(), Some(&g.bin))
}

/// The structure cases.
pub fn cases() -> Vec<Case> {
    let camera_node = json!({"camera": 0, "translation": [0.0, 0.0, 3.0]});
    vec![
        Case::error(
            "required_extension_unknown",
            "extensionsRequired names an extension nobody implements",
            quad_with(|j| {
                j["extensionsUsed"] = json!(["EXT_satrender_bogus"]);
                j["extensionsRequired"] = json!(["EXT_satrender_bogus"]);
            })
            .glb_files("unknown_ext"),
            &["extension|unsupported|required"],
        )
        .naming("EXT_satrender_bogus"),
        Case::error(
            "required_draco",
            "KHR_draco_mesh_compression required, its bufferView holds plain data, not Draco",
            quad_with(|j| {
                j["extensionsUsed"] = json!(["KHR_draco_mesh_compression"]);
                j["extensionsRequired"] = json!(["KHR_draco_mesh_compression"]);
                j["meshes"][0]["primitives"][0]["extensions"] = json!({
                    "KHR_draco_mesh_compression": {"bufferView": 0, "attributes": {"POSITION": 0}}
                });
            })
            .glb_files("draco"),
            &["draco", "decode"],
        )
        .naming("KHR_draco_mesh_compression"),
        Case::clean(
            "required_basisu",
            "KHR_texture_basisu required, the texture has only a KTX2 source (a real ETC1S file)",
            {
                let mut g = quad_with(|j| {
                    j["extensionsUsed"] = json!(["KHR_texture_basisu"]);
                    j["extensionsRequired"] = json!(["KHR_texture_basisu"]);
                    j["textures"][0] = json!({"extensions": {"KHR_texture_basisu": {"source": 0}}});
                    j["images"][0] = json!({"uri": "tex.ktx2"});
                });
                g.side_files.push((
                    "tex.ktx2".into(),
                    include_bytes!("../data/ktx2/quad_etc1s.ktx2").to_vec(),
                ));
                g.glb_files("basisu")
            },
        ),
        Case::error(
            "required_not_a_string",
            "extensionsRequired holds a number",
            quad_with(|j| j["extensionsRequired"] = json!([42])).glb_files("ext_number"),
            &["extension|json|invalid|expected|string"],
        ),
        Case::error(
            "node_cycle",
            "node 0 -> node 2 -> node 0",
            with_nodes(
                vec![json!({"mesh": 0, "children": [2]}), camera_node.clone(), json!({"children": [0]})],
                vec![0, 1],
            )
            .glb_files("cycle"),
            &[HIERARCHY],
        ),
        Case::error(
            "node_self_child",
            "node 0 lists itself as its child",
            with_nodes(vec![json!({"mesh": 0, "children": [0]}), camera_node.clone()], vec![0, 1])
                .glb_files("self_child"),
            &[HIERARCHY],
        ),
        Case::error(
            "node_cycle_unreachable_root",
            "the scene's only root is inside a cycle of 3",
            with_nodes(
                vec![
                    json!({"mesh": 0, "children": [2]}),
                    camera_node.clone(),
                    json!({"children": [3]}),
                    json!({"children": [0]}),
                ],
                vec![0, 1],
            )
            .glb_files("cycle3"),
            &[HIERARCHY],
        ),
        Case::error(
            "node_two_parents",
            "node 2 is a child of both node 0 and node 3 (spec: disjoint trees)",
            with_nodes(
                vec![
                    json!({"children": [2]}),
                    camera_node.clone(),
                    json!({"mesh": 0}),
                    json!({"children": [2], "translation": [0.5, 0.0, 0.0]}),
                ],
                vec![0, 1, 3],
            )
            .glb_files("two_parents"),
            &[HIERARCHY],
        )
        .tolerated(),
        Case::error(
            "instancing_bomb_2_pow_40",
            "40 layers of two nodes, each parent of both nodes below: 2^40 instances of the quad",
            {
                let layers = 40;
                let mut nodes = vec![camera_node.clone()];
                for l in 0..layers {
                    let below = if l + 1 < layers {
                        json!([1 + 2 * (l + 1), 2 + 2 * (l + 1)])
                    } else {
                        json!([])
                    };
                    for _ in 0..2 {
                        let mut n = json!({"children": below});
                        if l + 1 == layers {
                            n = json!({"mesh": 0});
                        }
                        nodes.push(n);
                    }
                }
                with_nodes(nodes, vec![0, 1]).glb_files("instancing_bomb")
            },
            &["cycle|parent|hierarchy|tree|instance|limit|too many|triangles|exceed"],
        )
        .within(30),
        Case::clean(
            "deep_chain_100k",
            "a chain of 100,000 nodes with the quad at the bottom (valid: must not overflow the stack)",
            {
                let depth = 100_000;
                let mut nodes = vec![camera_node.clone()];
                for d in 0..depth {
                    nodes.push(if d + 1 < depth {
                        json!({"children": [d + 2]})
                    } else {
                        json!({"mesh": 0})
                    });
                }
                with_nodes(nodes, vec![0, 1]).glb_files("deep_chain")
            },
        )
        .within(60),
        Case::error(
            "scene_root_missing",
            "scenes[0].nodes lists node 77; there are 2",
            quad_with(|j| j["scenes"][0]["nodes"] = json!([0, 1, 77])).glb_files("root77"),
            &["node|index|range|invalid"],
        ),
        Case::error(
            "default_scene_missing",
            "`scene` is 5; there is one scene",
            quad_with(|j| j["scene"] = json!(5)).glb_files("scene5"),
            &["scene|index|range|invalid"],
        ),
        Case::error(
            "node_mesh_missing",
            "nodes[0].mesh is 9; there is one mesh",
            quad_with(|j| j["nodes"][0]["mesh"] = json!(9)).glb_files("mesh9"),
            &["mesh|index|range|invalid"],
        ),
        Case::error(
            "node_camera_missing",
            "nodes[1].camera is 4; there is one camera",
            quad_with(|j| j["nodes"][1]["camera"] = json!(4)).glb_files("camera4"),
            &["camera|index|range|invalid"],
        ),
        Case::error(
            "no_geometry",
            "a scene with a camera and nothing else",
            with_nodes(vec![json!({"camera": 0, "translation": [0.0, 0.0, 3.0]})], vec![0])
                .glb_files("empty_scene"),
            &["empty|no triangles|nothing|no mesh|no geometry|0 triangles"],
        )
        .tolerated(),
        Case::error(
            "buffer_uri_non_utf8_escape",
            "buffers[0].uri is %FF%FE.bin (the gltf importer panics on it)",
            quad_with(|j| j["buffers"][0]["uri"] = json!("%FF%FE.bin")).gltf_files("buffer_latin1"),
            &["utf|percent|escape|uri|invalid"],
        ),
        Case::error(
            "buffer_uri_truncated_escape",
            "buffers[0].uri ends in a lone % sign",
            quad_with(|j| j["buffers"][0]["uri"] = json!("scene.bin%")).gltf_files("buffer_pct"),
            &["percent|escape|uri|invalid|missing|not found|no such file"],
        ),
        Case::error(
            "buffer_uri_absolute_path",
            "buffers[0].uri is the absolute path /proc/self/cwd/abs_uri.bin (the real buffer, \
             reached through an absolute path: a scene must not read files outside its folder)",
            quad_with(|j| j["buffers"][0]["uri"] = json!("/proc/self/cwd/abs_uri.bin"))
                .gltf_files("abs_uri"),
            &["absolute|outside|not relative|not allowed|unsupported"],
        ),
        Case::error(
            "image_uri_absolute_path",
            "images[0].uri is /etc/passwd",
            {
                let mut g = Gltf::textured_quad();
                g.json["images"][0]["uri"] = json!("/etc/passwd");
                g.gltf_files("abs_image")
            },
            &["absolute|outside|not relative|not allowed|unsupported|decod|format"],
        )
        .error_or_warning(),
        Case::warning(
            "million_point_primitives",
            "1,000,000 POINTS primitives beside the quad: skipped with one warning, not a million",
            vec![(
                "million_points.glb".into(),
                many_primitives(1_000_000, r#"{"attributes":{"POSITION":0},"mode":0}"#, |_| ()),
            ), ("tex.png".into(), super::png::checker_rgba(4, 4))],
            &["point"],
        )
        .within(120),
        Case::clean(
            "million_empty_primitives",
            "1,000,000 TRIANGLES primitives with 2 indices each (no whole triangle)",
            vec![
                (
                    "million_empty.glb".into(),
                    many_primitives(
                        1_000_000,
                        r#"{"attributes":{"POSITION":0},"indices":4}"#,
                        |j| {
                            if let Some(a) = j["accessors"].as_array_mut() {
                                a.push(json!({"bufferView": 3, "componentType": 5123,
                                    "count": 2, "type": "SCALAR"}));
                            }
                        },
                    ),
                ),
                ("tex.png".into(), super::png::checker_rgba(4, 4)),
            ],
        )
        .tolerating(&["count|multiple|divisible|incomplete|empty|leftover"])
        .within(120),
    ]
}
