//! Scene loading: the Khronos sample models and malformed files built here.

use glam::{Mat4, Quat, Vec2, Vec3, Vec4};
use satrender::scene::{self, load_from_slice, AlphaMode, LoadOptions, Scene, SceneError};
use satrender::texture::{ColorSpace, Texels, WrapMode};
use serde_json::{json, Value};
use std::path::PathBuf;

// ---------------------------------------------------------------------------------
// Sample models

mod common;

fn models() -> PathBuf {
    common::models("DamagedHelmet")
}

fn load_model(rel: &str, options: &LoadOptions) -> Result<Scene, SceneError> {
    scene::load(&models().join(rel), options)
}

#[test]
fn damaged_helmet_glb_counts() {
    let s = load_model("DamagedHelmet/glTF-Binary/DamagedHelmet.glb", &LoadOptions::default())
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.triangle_count(), 15_452);
    assert_eq!(s.materials.len(), 1);
    assert_eq!(s.textures.len(), 5);
    for t in &s.textures {
        assert_eq!((t.image.width, t.image.height), (2048, 2048), "{}", t.name);
    }
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    let m = &s.materials[0];
    // Base colour and emissive are sRGB and decoded to 16-bit linear; the others stay 8-bit.
    let tex =
        |r: &Option<scene::TextureRef>| &s.textures[r.as_ref().map(|r| r.texture).unwrap_or(99)];
    assert_eq!(tex(&m.base_color_texture).source_color_space, ColorSpace::Srgb);
    assert!(matches!(tex(&m.base_color_texture).image.texels, Texels::U16(_)));
    assert_eq!(tex(&m.emissive_texture).source_color_space, ColorSpace::Srgb);
    for r in [&m.normal_texture, &m.occlusion_texture, &m.metallic_roughness_texture] {
        assert_eq!(tex(r).source_color_space, ColorSpace::Linear);
        assert!(matches!(tex(r).image.texels, Texels::U8(_)));
    }
    let mesh = &s.meshes[0];
    assert!(mesh.tangents.is_some(), "normal-mapped mesh without TANGENT gets generated tangents");
    assert!(mesh.texcoords[0].is_some());
    assert_eq!(mesh.normals.len(), mesh.positions.len());
    // The file has no camera: none is made up (camera::choose makes the default view).
    assert!(s.cameras.is_empty());
    // Bounds: the accessor min/max rotated by the node's +90 degree X rotation.
    assert!(
        (s.bounds.min - Vec3::new(-0.94746, -0.90099, -1.18716)).abs().max_element() < 1e-4,
        "{:?}",
        s.bounds
    );
    assert!(
        (s.bounds.max - Vec3::new(0.94250, 0.90097, 0.81285)).abs().max_element() < 1e-4,
        "{:?}",
        s.bounds
    );
    satrender::accel::validate_meshes(&s.triangle_meshes()).unwrap_or_else(|e| panic!("{e}"));
}

#[test]
fn damaged_helmet_gltf_matches_glb() {
    let opts = LoadOptions::default();
    let a = load_model("DamagedHelmet/glTF-Binary/DamagedHelmet.glb", &opts)
        .unwrap_or_else(|e| panic!("{e}"));
    let b = load_model("DamagedHelmet/glTF/DamagedHelmet.gltf", &opts)
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(a.meshes.len(), b.meshes.len());
    for (ma, mb) in a.meshes.iter().zip(&b.meshes) {
        assert_eq!(ma.positions, mb.positions);
        assert_eq!(ma.indices, mb.indices);
        assert_eq!(ma.normals, mb.normals);
        assert_eq!(ma.texcoords, mb.texcoords);
        assert_eq!(ma.tangents, mb.tangents);
    }
    assert_eq!(a.textures.len(), b.textures.len());
    let (ma, mb) = (&a.materials[0], &b.materials[0]);
    for (ra, rb) in [
        (&ma.base_color_texture, &mb.base_color_texture),
        (&ma.metallic_roughness_texture, &mb.metallic_roughness_texture),
        (&ma.normal_texture, &mb.normal_texture),
        (&ma.occlusion_texture, &mb.occlusion_texture),
        (&ma.emissive_texture, &mb.emissive_texture),
    ] {
        let (ta, tb) = (
            &a.textures[ra.as_ref().map_or(99, |r| r.texture)],
            &b.textures[rb.as_ref().map_or(99, |r| r.texture)],
        );
        assert!(ta.image == tb.image, "texel data of {} differs", tb.name);
        assert_eq!(ta.source_color_space, tb.source_color_space);
    }
    assert_eq!(a.bounds, b.bounds);
}

#[test]
fn flight_helmet_warns_about_three_missing_leather_images() {
    let s = load_model("FlightHelmet/glTF/FlightHelmet.gltf", &LoadOptions::default())
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.warnings.len(), 3, "{:#?}", s.warnings);
    for part in [
        "LeatherPartsMat_BaseColor",
        "LeatherPartsMat_Normal",
        "LeatherPartsMat_OcclusionRoughMetal",
    ] {
        assert_eq!(
            s.warnings.iter().filter(|w| w.contains(part)).count(),
            1,
            "{part}: {:#?}",
            s.warnings
        );
    }
    assert_eq!(s.triangle_count(), 94_722);
    assert_eq!(s.materials.len(), 6);
    // The leather material lost its textures and keeps its factors.
    let leather = s
        .materials
        .iter()
        .find(|m| m.name == "LeatherPartsMat")
        .unwrap_or_else(|| panic!("no leather"));
    assert!(leather.base_color_texture.is_none() && leather.normal_texture.is_none());
    assert!(leather.occlusion_texture.is_none() && leather.metallic_roughness_texture.is_none());
    // The file's sampler asks for mip-mapped minification.
    assert!(s.textures.iter().any(|t| t.sampler.min_filter.is_some()));

    let strict = LoadOptions { strict: true, ..LoadOptions::default() };
    match load_model("FlightHelmet/glTF/FlightHelmet.gltf", &strict) {
        Err(e @ SceneError::Strict { .. }) => {
            assert!(e.to_string().contains("LeatherPartsMat"), "{e}")
        }
        other => panic!("expected a strict-mode error, got {:?}", other.map(|s| s.warnings)),
    }
}

#[test]
fn boombox_draco_decodes_to_the_declared_bounds() {
    let s = load_model("BoomBox/glTF-Draco/BoomBox.gltf", &LoadOptions::default())
        .unwrap_or_else(|e| panic!("{e}"));
    // indices accessor: count 18108 = 6036 triangles; 3575 vertices.
    assert_eq!(s.triangle_count(), 6036);
    assert!(s.meshes[0].positions.len() <= 3575);
    // (The shared copy lacks its occlusion-roughness-metallic PNG: that warning only.)
    assert!(s.warnings.iter().all(|w| w.contains("is missing")), "{:?}", s.warnings);
    let ext = &s.extensions[0];
    assert_eq!(
        (ext.name.as_str(), ext.support),
        ("KHR_draco_mesh_compression", scene::ExtensionSupport::Supported)
    );
    // POSITION's min/max as the exporter wrote them (from the uncompressed data),
    // under the node's rotation [0, 1, 0, 0] (180 degrees about +Y: x, z negated).
    // Draco quantises positions (about 1e-6 over this 2 cm box).
    let (min, max) = (
        Vec3::new(-0.009926145, -0.009781475, -0.01008609),
        Vec3::new(0.009930999, 0.009780322, 0.01008609),
    );
    assert!((s.bounds.min - min).abs().max_element() < 2e-5, "{:?}", s.bounds);
    assert!((s.bounds.max - max).abs().max_element() < 2e-5, "{:?}", s.bounds);
    // Decoded normals and tangents are unit vectors (the file's are).
    let m = &s.meshes[0];
    assert!(m.normals.iter().all(|n| (n.length() - 1.0).abs() < 1e-3));
    let t = m.tangents.as_ref().unwrap_or_else(|| panic!("TANGENT decoded"));
    assert!(t.iter().all(|t| (t.truncate().length() - 1.0).abs() < 1e-3 && t.w.abs() == 1.0));
    assert!(m.texcoords[0].as_ref().is_some_and(|uv| uv.len() == m.positions.len()));
}

#[test]
fn draco_data_that_disagrees_with_its_accessors_is_refused_by_name() {
    let dir = models().join("BoomBox/glTF-Draco");
    let text = std::fs::read_to_string(dir.join("BoomBox.gltf")).unwrap_or_else(|e| panic!("{e}"));
    let doc: Value = serde_json::from_str(&text).unwrap_or_else(|e| panic!("{e}"));
    let load = |doc: &Value| {
        let bytes = serde_json::to_vec(doc).unwrap_or_default();
        load_from_slice(&bytes, "boom.gltf", Some(&dir), &LoadOptions::default())
    };
    // POSITION's accessor declares one vertex fewer than the Draco data holds.
    let mut short = doc.clone();
    short["accessors"][4]["count"] = json!(3574);
    let err = error_of(load(&short));
    assert_mentions(&err, &["boom.gltf", "accessors[4].count", "3575"]);
    // The indices as UNSIGNED_BYTE: the decoded indices do not fit.
    let mut narrow = doc.clone();
    narrow["accessors"][0]["componentType"] = json!(5121);
    let err = error_of(load(&narrow));
    assert_mentions(&err, &["accessors[0].componentType", "does not fit"]);
    // A Draco attribute id the data does not have.
    let mut wrong_id = doc;
    wrong_id["meshes"][0]["primitives"][0]["extensions"]["KHR_draco_mesh_compression"]
        ["attributes"]["NORMAL"] = json!(9);
    let err = error_of(load(&wrong_id));
    assert_mentions(&err, &["KHR_draco_mesh_compression.attributes.NORMAL", "id 9"]);
}

// ---------------------------------------------------------------------------------
// A tiny glTF writer for files built by the tests

/// Accumulates a binary buffer and the JSON that describes it.
struct Builder {
    bin: Vec<u8>,
    views: Vec<Value>,
    accessors: Vec<Value>,
}

impl Builder {
    fn new() -> Self {
        Self { bin: Vec::new(), views: Vec::new(), accessors: Vec::new() }
    }

    fn view(&mut self, bytes: &[u8], stride: Option<usize>) -> usize {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let mut v = json!({"buffer": 0, "byteOffset": self.bin.len(), "byteLength": bytes.len()});
        if let Some(s) = stride {
            v["byteStride"] = json!(s);
        }
        self.bin.extend_from_slice(bytes);
        self.views.push(v);
        self.views.len() - 1
    }

    fn accessor(&mut self, a: Value) -> usize {
        self.accessors.push(a);
        self.accessors.len() - 1
    }

    fn floats(&mut self, data: &[f32], ty: &str) -> usize {
        let bytes: Vec<u8> = data.iter().flat_map(|f| f.to_le_bytes()).collect();
        let n = match ty {
            "VEC2" => 2,
            "VEC3" => 3,
            "VEC4" => 4,
            _ => 1,
        };
        let view = self.view(&bytes, None);
        let mut a =
            json!({"bufferView": view, "componentType": 5126, "count": data.len() / n, "type": ty});
        if ty == "VEC3" {
            let col = |c: usize| data.iter().skip(c).step_by(3).copied().filter(|v| v.is_finite());
            a["min"] = json!((0..3).map(|c| col(c).fold(f32::MAX, f32::min)).collect::<Vec<_>>());
            a["max"] = json!((0..3).map(|c| col(c).fold(f32::MIN, f32::max)).collect::<Vec<_>>());
        }
        self.accessor(a)
    }

    fn indices_u16(&mut self, data: &[u16]) -> usize {
        let bytes: Vec<u8> = data.iter().flat_map(|f| f.to_le_bytes()).collect();
        let view = self.view(&bytes, None);
        self.accessor(json!({"bufferView": view, "componentType": 5123, "count": data.len(), "type": "SCALAR"}))
    }

    /// The document with `rest` merged in (buffers, views and accessors filled).
    fn document(&self, rest: Value) -> Value {
        let mut doc = json!({
            "asset": {"version": "2.0"},
            "buffers": [{"byteLength": self.bin.len()}],
            "bufferViews": self.views,
            "accessors": self.accessors,
        });
        if let (Some(d), Value::Object(r)) = (doc.as_object_mut(), rest) {
            for (k, v) in r {
                d.insert(k, v);
            }
        }
        doc
    }

    fn glb(&self, rest: Value) -> Vec<u8> {
        glb(&self.document(rest), &self.bin)
    }
}

fn glb(doc: &Value, bin: &[u8]) -> Vec<u8> {
    let mut json = serde_json::to_vec(doc).unwrap_or_default();
    while !json.len().is_multiple_of(4) {
        json.push(b' ');
    }
    let mut bin = bin.to_vec();
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let total = 12 + 8 + json.len() + if bin.is_empty() { 0 } else { 8 + bin.len() };
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json);
    if !bin.is_empty() {
        out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
        out.extend_from_slice(b"BIN\0");
        out.extend_from_slice(&bin);
    }
    out
}

/// One mesh node whose single primitive has `attributes` (+ optional indices, mode).
fn one_primitive(attributes: Value, indices: Option<usize>, mode: Option<u32>) -> Value {
    let mut prim = json!({"attributes": attributes});
    if let Some(i) = indices {
        prim["indices"] = json!(i);
    }
    if let Some(m) = mode {
        prim["mode"] = json!(m);
    }
    json!({
        "meshes": [{"primitives": [prim]}],
        "nodes": [{"mesh": 0}],
        "scenes": [{"nodes": [0]}],
        "scene": 0,
    })
}

const QUAD: [f32; 12] = [0., 0., 0., 1., 0., 0., 1., 1., 0., 0., 1., 0.];

fn load_glb(bytes: &[u8]) -> Result<Scene, SceneError> {
    load_from_slice(bytes, "test.glb", None, &LoadOptions::default())
}

fn error_of(r: Result<Scene, SceneError>) -> String {
    match r {
        Ok(s) => panic!(
            "expected an error, loaded {} triangles with warnings {:?}",
            s.triangle_count(),
            s.warnings
        ),
        Err(e) => e.to_string(),
    }
}

fn assert_mentions(message: &str, parts: &[&str]) {
    for p in parts {
        assert!(message.contains(p), "message lacks '{p}': {message}");
    }
}

/// A valid two-triangle quad as GLB.
fn quad_glb() -> Vec<u8> {
    let mut b = Builder::new();
    let pos = b.floats(&QUAD, "VEC3");
    let idx = b.indices_u16(&[0, 1, 2, 0, 2, 3]);
    b.glb(one_primitive(json!({"POSITION": pos}), Some(idx), None))
}

// ---------------------------------------------------------------------------------
// Malformed files

#[test]
fn valid_quad_loads() {
    let s = load_glb(&quad_glb()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.triangle_count(), 2);
    assert_eq!(s.meshes[0].indices, vec![[0, 1, 2], [0, 2, 3]]);
    // No material: the default one is appended.
    assert_eq!(s.materials.len(), 1);
    assert_eq!(s.materials[0].name, "default");
    assert_eq!(s.materials[0].metallic_factor, 1.0);
    // Generated normals face +Z (counter-clockwise seen from +Z).
    assert!(s.meshes[0].normals.iter().all(|n| (*n - Vec3::Z).length() < 1e-6));
    assert!(s.warnings.is_empty());
}

#[test]
fn truncated_glb() {
    let bytes = quad_glb();
    for cut in [5, 11, 30, bytes.len() - 3] {
        let err = error_of(load_glb(&bytes[..cut]));
        assert_mentions(&err, &["test.glb", "truncated GLB"]);
    }
}

#[test]
fn wrong_magic() {
    let mut bytes = quad_glb();
    bytes[3] = b'X';
    assert_mentions(&error_of(load_glb(&bytes)), &["not a GLB file", "magic"]);
}

#[test]
fn wrong_glb_version() {
    let mut bytes = quad_glb();
    bytes[4] = 1;
    assert_mentions(&error_of(load_glb(&bytes)), &["GLB version 1"]);
}

#[test]
fn bad_json() {
    let r = load_from_slice(
        b"{\"asset\": {\"version\": \"2.0\"},, }",
        "bad.gltf",
        None,
        &LoadOptions::default(),
    );
    assert_mentions(&error_of(r), &["bad.gltf", "bad JSON", "line 1"]);
    let r = load_from_slice(
        b"{\"asset\": {\"version\": 2}}",
        "schema.gltf",
        None,
        &LoadOptions::default(),
    );
    assert_mentions(&error_of(r), &["schema.gltf", "glTF schema"]);
    let r = load_from_slice(
        b"{\"asset\": {\"version\": \"1.0\"}}",
        "old.gltf",
        None,
        &LoadOptions::default(),
    );
    assert_mentions(&error_of(r), &["asset.version", "1.0"]);
}

#[test]
fn index_past_vertex_count() {
    let mut b = Builder::new();
    let pos = b.floats(&QUAD[..9], "VEC3");
    let idx = b.indices_u16(&[0, 1, 7]);
    let err = error_of(load_glb(&b.glb(one_primitive(json!({"POSITION": pos}), Some(idx), None))));
    assert_mentions(&err, &["meshes[0].primitives[0].indices", "index 7", "vertex count 3"]);
}

#[test]
fn nan_position_drops_its_triangle() {
    let mut b = Builder::new();
    let mut p = QUAD.to_vec();
    p.extend_from_slice(&[f32::NAN, 0.0, 0.0]);
    let pos = b.floats(&p, "VEC3");
    let idx = b.indices_u16(&[0, 1, 2, 0, 2, 3, 0, 1, 4]);
    let s = load_glb(&b.glb(one_primitive(json!({"POSITION": pos}), Some(idx), None)))
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.triangle_count(), 2);
    assert_eq!(s.warnings.len(), 1, "{:?}", s.warnings);
    assert_mentions(&s.warnings[0], &["dropped 1 triangles", "NaN"]);
    // The unused NaN vertex is gone, so accelerators accept the mesh.
    assert_eq!(s.meshes[0].positions.len(), 4);
    satrender::accel::validate_meshes(&s.triangle_meshes()).unwrap_or_else(|e| panic!("{e}"));
}

#[test]
fn degenerate_triangles_are_dropped_and_counted() {
    let mut b = Builder::new();
    let pos = b.floats(&QUAD, "VEC3");
    let idx = b.indices_u16(&[0, 1, 2, 0, 0, 1, 0, 1, 1, 0, 2, 3]);
    let s = load_glb(&b.glb(one_primitive(json!({"POSITION": pos}), Some(idx), None)))
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.meshes[0].indices, vec![[0, 1, 2], [0, 2, 3]]);
    assert_eq!(s.warnings.len(), 1);
    assert_mentions(&s.warnings[0], &["dropped 2 degenerate"]);
    let strict = LoadOptions { strict: true, ..LoadOptions::default() };
    let r = load_from_slice(
        &b.glb(one_primitive(json!({"POSITION": pos}), Some(idx), None)),
        "t.glb",
        None,
        &strict,
    );
    assert_mentions(&error_of(r), &["degenerate", "strict"]);
}

#[test]
fn bad_accessor_stride() {
    let mut b = Builder::new();
    let bytes: Vec<u8> = QUAD.iter().flat_map(|f| f.to_le_bytes()).collect();
    let view = b.view(&bytes, Some(8));
    let pos = b.accessor(json!({"bufferView": view, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]}));
    let err = error_of(load_glb(&b.glb(one_primitive(json!({"POSITION": pos}), None, None))));
    assert_mentions(&err, &["bufferViews[0].byteStride", "byteStride 8", "12 bytes per element"]);
}

#[test]
fn interleaved_stride_is_honoured() {
    // Positions interleaved with one padding float: stride 16.
    let mut data = Vec::new();
    for v in QUAD.chunks(3) {
        data.extend_from_slice(v);
        data.push(-7.0);
    }
    let mut b = Builder::new();
    let bytes: Vec<u8> = data.iter().flat_map(|f| f.to_le_bytes()).collect();
    let view = b.view(&bytes, Some(16));
    let pos = b.accessor(json!({"bufferView": view, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]}));
    let s = load_glb(&b.glb(one_primitive(json!({"POSITION": pos}), None, Some(6))))
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.meshes[0].positions[2], Vec3::new(1.0, 1.0, 0.0));
}

#[test]
fn accessor_past_its_buffer_view() {
    let mut b = Builder::new();
    let pos = b.floats(&QUAD, "VEC3");
    b.accessors[pos]["count"] = json!(5);
    let err = error_of(load_glb(&b.glb(one_primitive(json!({"POSITION": pos}), None, None))));
    assert_mentions(&err, &["accessors[0]", "5 elements", "48 bytes of the buffer view"]);
}

#[test]
fn buffer_view_past_its_buffer() {
    let mut b = Builder::new();
    let pos = b.floats(&QUAD, "VEC3");
    b.views[0]["byteLength"] = json!(4000);
    let err = error_of(load_glb(&b.glb(one_primitive(json!({"POSITION": pos}), None, None))));
    assert_mentions(&err, &["bufferViews[0]", "runs past the end of buffer 0"]);
}

#[test]
fn missing_accessor_reference() {
    let mut b = Builder::new();
    b.floats(&QUAD, "VEC3");
    let err = error_of(load_glb(&b.glb(one_primitive(json!({"POSITION": 9}), None, None))));
    assert_mentions(
        &err,
        &["meshes[0].primitives[0].attributes.POSITION", "accessor 9 does not exist"],
    );
}

#[test]
fn non_utf8_percent_escape() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let doc = json!({"asset": {"version": "2.0"}, "buffers": [{"byteLength": 4, "uri": "bad%FF%FE.bin"}]});
    let r = load_from_slice(
        &serde_json::to_vec(&doc).unwrap_or_default(),
        "esc.gltf",
        Some(dir.path()),
        &LoadOptions::default(),
    );
    assert_mentions(&error_of(r), &["esc.gltf", "buffers[0].uri", "UTF-8"]);
}

#[test]
fn missing_buffer_file_and_chunk() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let doc =
        json!({"asset": {"version": "2.0"}, "buffers": [{"byteLength": 4, "uri": "gone.bin"}]});
    let path = dir.path().join("scene.gltf");
    std::fs::write(&path, serde_json::to_vec(&doc).unwrap_or_default())
        .unwrap_or_else(|e| panic!("{e}"));
    match scene::load(&path, &LoadOptions::default()) {
        Err(e @ SceneError::Io { .. }) => {
            assert_mentions(&e.to_string(), &["buffers[0]", "gone.bin"])
        }
        other => panic!("expected an I/O error, got {:?}", other.map(|s| s.warnings)),
    }
    // A .glb whose buffer 0 has no BIN chunk.
    let doc = json!({"asset": {"version": "2.0"}, "buffers": [{"byteLength": 4}]});
    assert_mentions(&error_of(load_glb(&glb(&doc, &[]))), &["buffers[0]", "missing buffer"]);
}

#[test]
fn unknown_required_extension() {
    let doc = json!({"asset": {"version": "2.0"}, "extensionsUsed": ["EXT_made_up"], "extensionsRequired": ["EXT_made_up"]});
    match load_glb(&glb(&doc, &[])) {
        Err(SceneError::UnsupportedExtension { extension, .. }) => {
            assert_eq!(extension, "EXT_made_up")
        }
        other => panic!("expected UnsupportedExtension, got {:?}", other.map(|s| s.warnings)),
    }
    // Only used, not required: loads.
    let doc = json!({"asset": {"version": "2.0"}, "extensionsUsed": ["EXT_made_up"]});
    assert!(load_glb(&glb(&doc, &[])).is_ok());
}

#[test]
fn draco_extension_over_data_that_is_not_draco_is_an_error_naming_it() {
    let mut b = Builder::new();
    let pos = b.floats(&QUAD, "VEC3");
    let mut rest = one_primitive(json!({"POSITION": pos}), None, Some(6));
    rest["meshes"][0]["primitives"][0]["extensions"] =
        json!({"KHR_draco_mesh_compression": {"bufferView": 0, "attributes": {"POSITION": 0}}});
    rest["extensionsUsed"] = json!(["KHR_draco_mesh_compression"]);
    // bufferView 0 holds the plain positions, not a Draco stream.
    let err = error_of(load_glb(&b.glb(rest)));
    assert_mentions(
        &err,
        &["test.glb", "meshes[0].primitives[0].extensions.KHR_draco_mesh_compression", "decoded"],
    );
}

/// A PNG with the given header dimensions (IHDR patched, CRC recomputed).
fn png_declaring(width: u32, height: u32) -> Vec<u8> {
    let mut png = Vec::new();
    let img = image::RgbImage::from_pixel(1, 1, image::Rgb([1, 2, 3]));
    img.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .unwrap_or_else(|e| panic!("{e}"));
    png[16..20].copy_from_slice(&width.to_be_bytes());
    png[20..24].copy_from_slice(&height.to_be_bytes());
    let crc = crc32(&png[12..29]);
    png[29..33].copy_from_slice(&crc.to_be_bytes());
    png
}

fn crc32(data: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in data {
        crc ^= u32::from(b);
        for _ in 0..8 {
            crc = if crc & 1 != 0 { (crc >> 1) ^ 0xEDB8_8320 } else { crc >> 1 };
        }
    }
    !crc
}

/// A quad with TEXCOORD_0 and a material whose base colour is `image` (embedded).
fn textured_quad(image: &[u8], extra_material: Value) -> Vec<u8> {
    let (b, rest) = textured_quad_parts(image, extra_material);
    b.glb(rest)
}

/// [`textured_quad`]'s buffer and JSON, for tests that change the JSON further.
fn textured_quad_parts(image: &[u8], extra_material: Value) -> (Builder, Value) {
    let mut b = Builder::new();
    let pos = b.floats(&QUAD, "VEC3");
    let uv = b.floats(&[0., 1., 1., 1., 1., 0., 0., 0.], "VEC2");
    let img_view = b.view(image, None);
    let mut rest = one_primitive(json!({"POSITION": pos, "TEXCOORD_0": uv}), None, Some(6));
    rest["meshes"][0]["primitives"][0]["material"] = json!(0);
    let mut material = json!({"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}});
    if let (Some(m), Value::Object(extra)) = (material.as_object_mut(), extra_material) {
        m.extend(extra);
    }
    rest["materials"] = json!([material]);
    rest["textures"] = json!([{"source": 0, "sampler": 0}]);
    rest["samplers"] = json!([{"wrapS": 33071, "wrapT": 33648, "magFilter": 9728}]);
    rest["images"] = json!([{"bufferView": img_view, "mimeType": "image/png", "name": "tex"}]);
    (b, rest)
}

#[test]
fn huge_declared_image_is_refused_before_decoding() {
    let err = match load_glb(&textured_quad(&png_declaring(60_000, 60_000), json!({}))) {
        Err(e @ SceneError::TooLarge { .. }) => e.to_string(),
        other => panic!("expected TooLarge, got {:?}", other.map(|s| s.warnings)),
    };
    assert_mentions(&err, &["images[0] 'tex'", "60000x60000", "limit"]);
}

#[test]
fn ktx2_that_is_not_basis_data_names_the_image() {
    let ktx2 =
        [0xAB, b'K', b'T', b'X', b' ', b'2', b'0', 0xBB, b'\r', b'\n', 0x1A, b'\n', 0, 0, 0, 0];
    let err = error_of(load_glb(&textured_quad(&ktx2, json!({}))));
    assert_mentions(&err, &["images[0] 'tex'", "KTX2", "Basis Universal"]);
}

#[test]
fn basisu_texture_is_transcoded_from_its_ktx2_source() {
    // An 8x8 UASTC KTX2 of four 4x4 quadrants (tests/data/ktx2/README.md); the
    // texture's KHR_texture_basisu source is image 1, `source` a PNG fallback.
    let ktx2 = include_bytes!("data/ktx2/quad_uastc_zstd.ktx2");
    let (b, mut rest) = textured_quad_parts(ktx2, json!({}));
    let mut ktx_image = rest["images"][0].clone();
    ktx_image["mimeType"] = json!("image/ktx2");
    ktx_image["name"] = json!("quad");
    rest["extensionsUsed"] = json!(["KHR_texture_basisu"]);
    rest["textures"] = json!([{"source": 0, "extensions": {"KHR_texture_basisu": {"source": 1}}}]);
    rest["images"] = json!([{"uri": "fallback-that-is-never-read.png"}, ktx_image]);
    let s = load_glb(&b.glb(rest)).unwrap_or_else(|e| panic!("{e}"));
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    let t = &s.textures[0];
    assert_eq!(
        (t.name.as_str(), t.image.width, t.image.height, t.image.channels),
        ("quad", 8, 8, 3)
    );
    // sRGB 255 -> 65535, 0 -> 0 (base colour is an sRGB slot); UASTC stores these
    // solid blocks exactly.
    let Texels::U16(texels) = &t.image.texels else { panic!("sRGB texels are 16-bit") };
    let at = |x: usize, y: usize| &texels[(y * 8 + x) * 3..(y * 8 + x) * 3 + 3];
    assert_eq!(at(0, 0), [65535, 0, 0]);
    assert_eq!(at(7, 0), [0, 65535, 0]);
    assert_eq!(at(0, 7), [0, 0, 65535]);
    assert_eq!(at(4, 4), [65535, 65535, 65535]);
}

#[test]
fn texture_decoding_sampler_and_transform() {
    // 2x1 RGBA: an sRGB mid grey with half alpha, and white.
    let img = image::RgbaImage::from_raw(2, 1, vec![128, 128, 128, 128, 255, 255, 255, 255])
        .unwrap_or_default();
    let mut png = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .unwrap_or_else(|e| panic!("{e}"));
    let ext = json!({
        "normalTexture": {"index": 0, "scale": 0.5, "texCoord": 0,
            "extensions": {"KHR_texture_transform": {"offset": [0.5, 0.25], "rotation": std::f32::consts::FRAC_PI_2, "scale": [2.0, 3.0], "texCoord": 1}}},
        "alphaMode": "MASK", "alphaCutoff": 0.3, "doubleSided": true,
        "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 4.0}},
    });
    let s = load_glb(&textured_quad(&png, ext)).unwrap_or_else(|e| panic!("{e}"));
    // One image in two colour spaces: decoded twice, two textures.
    assert_eq!(s.textures.len(), 2);
    let m = &s.materials[0];
    let base = &s.textures[m.base_color_texture.as_ref().map_or(99, |r| r.texture)];
    assert_eq!(base.source_color_space, ColorSpace::Srgb);
    // sRGB 128 -> linear 0.21586 -> 14146; alpha stays linear: 128 * 257.
    assert_eq!(
        base.image.texels,
        Texels::U16(vec![14146, 14146, 14146, 128 * 257, 65535, 65535, 65535, 65535].into())
    );
    assert_eq!(
        (base.sampler.wrap_s, base.sampler.wrap_t),
        (WrapMode::ClampToEdge, WrapMode::MirroredRepeat)
    );
    let normal = m.normal_texture.as_ref().unwrap_or_else(|| panic!("normal texture"));
    assert_eq!(
        s.textures[normal.texture].image.texels,
        Texels::U8(vec![128, 128, 128, 128, 255, 255, 255, 255].into())
    );
    assert_eq!(normal.tex_coord, 1, "KHR_texture_transform.texCoord overrides");
    // uv' = T * R * S * uv: (1, 0) scaled to (2, 0), rotated by 90 degrees (counter-
    // clockwise in UV per the spec's matrix) to (0, -2), offset to (0.5, -1.75).
    let p = normal.transform.apply(Vec2::new(1.0, 0.0));
    assert!((p - Vec2::new(0.5, -1.75)).length() < 1e-5, "{p}");
    assert_eq!(m.normal_scale, 0.5);
    assert_eq!((m.alpha_mode, m.alpha_cutoff, m.double_sided), (AlphaMode::Mask, 0.3, true));
    assert_eq!(m.emissive_strength, 4.0);
}

#[test]
fn missing_image_file_is_a_warning_with_fallback() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let mut b = Builder::new();
    let pos = b.floats(&QUAD, "VEC3");
    let mut rest = one_primitive(json!({"POSITION": pos}), None, Some(6));
    rest["meshes"][0]["primitives"][0]["material"] = json!(0);
    rest["materials"] = json!([{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}, "baseColorFactor": [0.5, 0.25, 1, 1]}}]);
    rest["textures"] = json!([{"source": 0}]);
    rest["images"] = json!([{"uri": "no%20such.png"}]);
    let mut doc = b.document(rest);
    doc["buffers"][0]["uri"] = json!("data.bin");
    std::fs::write(dir.path().join("data.bin"), &b.bin).unwrap_or_else(|e| panic!("{e}"));
    let path = dir.path().join("m.gltf");
    std::fs::write(&path, serde_json::to_vec(&doc).unwrap_or_default())
        .unwrap_or_else(|e| panic!("{e}"));
    let s = scene::load(&path, &LoadOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.warnings.len(), 1);
    assert_mentions(&s.warnings[0], &["no such.png", "missing"]);
    assert!(s.materials[0].base_color_texture.is_none());
    assert_eq!(s.materials[0].base_color_factor, Vec4::new(0.5, 0.25, 1.0, 1.0));
    assert!(s.textures.is_empty());
    let strict = LoadOptions { strict: true, ..LoadOptions::default() };
    assert!(matches!(scene::load(&path, &strict), Err(SceneError::Strict { .. })));
}

#[test]
fn data_uri_buffers_load() {
    use base64::Engine;
    let mut b = Builder::new();
    let pos = b.floats(&QUAD, "VEC3");
    let mut doc = b.document(one_primitive(json!({"POSITION": pos}), None, Some(6)));
    let data = base64::engine::general_purpose::STANDARD.encode(&b.bin);
    doc["buffers"][0]["uri"] = json!(format!("data:application/octet-stream;base64,{data}"));
    let s = load_from_slice(
        &serde_json::to_vec(&doc).unwrap_or_default(),
        "d.gltf",
        None,
        &LoadOptions::default(),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.triangle_count(), 2);
}

#[test]
fn size_limit_applies_to_buffers() {
    let opts = LoadOptions { max_bytes: 16, ..LoadOptions::default() };
    match load_from_slice(&quad_glb(), "big.glb", None, &opts) {
        Err(SceneError::TooLarge { what, limit, .. }) => {
            assert_eq!((what.as_str(), limit), ("buffers[0]", 16))
        }
        other => panic!("expected TooLarge, got {:?}", other.map(|s| s.warnings)),
    }
}

#[test]
fn node_cycle_is_an_error() {
    let mut b = Builder::new();
    let pos = b.floats(&QUAD, "VEC3");
    let mut rest = one_primitive(json!({"POSITION": pos}), None, Some(6));
    rest["nodes"] = json!([{"mesh": 0, "children": [1]}, {"children": [0]}]);
    assert_mentions(&error_of(load_glb(&b.glb(rest))), &["nodes[1].children[0]", "reached twice"]);
}

#[test]
fn disallowed_attribute_type() {
    let mut b = Builder::new();
    let bytes: Vec<u8> = (0..12u32).flat_map(|v| v.to_le_bytes()).collect();
    let view = b.view(&bytes, None);
    let pos = b.accessor(json!({"bufferView": view, "componentType": 5125, "count": 4, "type": "VEC3", "min": [0,0,0], "max": [1,1,1]}));
    let err = error_of(load_glb(&b.glb(one_primitive(json!({"POSITION": pos}), None, None))));
    assert_mentions(&err, &["accessors[0]", "POSITION cannot use componentType UNSIGNED_INT"]);
}

/// Encodes `values` as `ct` little-endian components.
fn encode(values: &[i64], ct: u32) -> Vec<u8> {
    values
        .iter()
        .flat_map(|&v| match ct {
            5120 => (v as i8).to_le_bytes().to_vec(),
            5121 => (v as u8).to_le_bytes().to_vec(),
            5122 => (v as i16).to_le_bytes().to_vec(),
            _ => (v as u16).to_le_bytes().to_vec(),
        })
        .collect()
}

/// Decoded value per the spec's normalisation table.
fn expected(v: i64, ct: u32, normalized: bool) -> f32 {
    if !normalized {
        return v as f32;
    }
    match ct {
        5120 => (v as f32 / 127.0).max(-1.0),
        5121 => v as f32 / 255.0,
        5122 => (v as f32 / 32767.0).max(-1.0),
        _ => v as f32 / 65535.0,
    }
}

/// A quad whose `semantic` attribute is `values` in `ct`, padded to a 4-byte stride
/// as KHR_mesh_quantization requires for vertex attributes.
fn quantized_scene(
    semantic: &str,
    ty: &str,
    comps: usize,
    values: &[i64],
    ct: u32,
    normalized: bool,
) -> Vec<u8> {
    let mut b = Builder::new();
    let csize = if ct <= 5121 { 1 } else { 2 };
    let elem = comps * csize;
    let stride = elem.div_ceil(4) * 4;
    let mut bytes = Vec::new();
    for chunk in values.chunks(comps) {
        let mut e = encode(chunk, ct);
        e.resize(stride, 0);
        bytes.extend(e);
    }
    let view = b.view(&bytes, Some(stride));
    let q = b.accessor(json!({"bufferView": view, "componentType": ct, "count": 4, "type": ty, "normalized": normalized,
        "min": [0, 0, 0], "max": [1, 1, 1]}));
    let mut attributes = json!({semantic: q});
    if semantic != "POSITION" {
        attributes["POSITION"] = json!(b.floats(&QUAD, "VEC3"));
    }
    let mut rest = one_primitive(attributes, None, Some(6));
    rest["extensionsUsed"] = json!(["KHR_mesh_quantization"]);
    rest["extensionsRequired"] = json!(["KHR_mesh_quantization"]);
    b.glb(rest)
}

#[test]
fn quantized_attributes_of_every_allowed_type() {
    const BYTE: u32 = 5120;
    const UBYTE: u32 = 5121;
    const SHORT: u32 = 5122;
    const USHORT: u32 = 5123;
    // (semantic, type, components, componentType, normalized): the
    // KHR_mesh_quantization table.
    let cases: &[(&str, &str, usize, u32, bool)] = &[
        ("POSITION", "VEC3", 3, BYTE, false),
        ("POSITION", "VEC3", 3, BYTE, true),
        ("POSITION", "VEC3", 3, UBYTE, false),
        ("POSITION", "VEC3", 3, UBYTE, true),
        ("POSITION", "VEC3", 3, SHORT, false),
        ("POSITION", "VEC3", 3, SHORT, true),
        ("POSITION", "VEC3", 3, USHORT, false),
        ("POSITION", "VEC3", 3, USHORT, true),
        ("NORMAL", "VEC3", 3, BYTE, true),
        ("NORMAL", "VEC3", 3, SHORT, true),
        ("TANGENT", "VEC4", 4, BYTE, true),
        ("TANGENT", "VEC4", 4, SHORT, true),
        ("TEXCOORD_0", "VEC2", 2, BYTE, false),
        ("TEXCOORD_0", "VEC2", 2, BYTE, true),
        ("TEXCOORD_0", "VEC2", 2, UBYTE, false),
        ("TEXCOORD_0", "VEC2", 2, UBYTE, true),
        ("TEXCOORD_0", "VEC2", 2, SHORT, false),
        ("TEXCOORD_0", "VEC2", 2, SHORT, true),
        ("TEXCOORD_0", "VEC2", 2, USHORT, false),
        ("TEXCOORD_0", "VEC2", 2, USHORT, true),
    ];
    for &(semantic, ty, comps, ct, normalized) in cases {
        let signed = ct == BYTE || ct == SHORT;
        let max: i64 = match ct {
            BYTE => 127,
            UBYTE => 255,
            SHORT => 32767,
            _ => 65535,
        };
        // Values chosen to span the range; normals/tangents are axis-aligned unit vectors
        // (so they survive renormalisation) with w = +-1.
        let values: Vec<i64> = match semantic {
            "POSITION" => {
                vec![0, 0, 0, max, 0, 0, max, max, 0, 0, max, if signed { -max } else { 1 }]
            }
            "NORMAL" => vec![0, 0, max, 0, 0, max, 0, 0, max, 0, 0, max],
            "TANGENT" => vec![max, 0, 0, max, max, 0, 0, -max, max, 0, 0, max, max, 0, 0, -max],
            _ => vec![0, max, max, max, max, 0, if signed { -max } else { 0 }, 3],
        };
        let what = format!("{semantic} {ty} ct {ct} normalized {normalized}");
        let s = load_glb(&quantized_scene(semantic, ty, comps, &values, ct, normalized))
            .unwrap_or_else(|e| panic!("{what}: {e}"));
        assert!(s.warnings.is_empty(), "{what}: {:?}", s.warnings);
        let mesh = &s.meshes[0];
        let want: Vec<f32> = values.iter().map(|&v| expected(v, ct, normalized)).collect();
        match semantic {
            "POSITION" => {
                let got: Vec<f32> = mesh.positions.iter().flat_map(|p| p.to_array()).collect();
                assert_eq!(got, want, "{what}");
            }
            "NORMAL" => {
                assert!(mesh.normals.iter().all(|n| *n == Vec3::Z), "{what}: {:?}", mesh.normals)
            }
            "TANGENT" => {
                let t = mesh.tangents.as_ref().unwrap_or_else(|| panic!("{what}: no tangents"));
                let got: Vec<f32> = t.iter().flat_map(|t| t.to_array()).collect();
                assert_eq!(got, want, "{what}");
            }
            _ => {
                let uv = mesh.texcoords[0].as_ref().unwrap_or_else(|| panic!("{what}: no uv"));
                let got: Vec<f32> = uv.iter().flat_map(|t| t.to_array()).collect();
                assert_eq!(got, want, "{what}");
            }
        }
    }
}

#[test]
fn quantized_normal_must_be_normalized() {
    let bytes =
        quantized_scene("NORMAL", "VEC3", 3, &[0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1], 5120, false);
    assert_mentions(&error_of(load_glb(&bytes)), &["NORMAL cannot use componentType BYTE"]);
}

#[test]
fn sparse_accessor_substitutes_values() {
    let mut b = Builder::new();
    let base = b.floats(&QUAD, "VEC3");
    let idx_view = b.view(&encode(&[1, 3], 5123), None);
    let vals: Vec<u8> =
        [5.0f32, 0.0, 0.0, 0.0, 6.0, 0.0].iter().flat_map(|f| f.to_le_bytes()).collect();
    let val_view = b.view(&vals, None);
    b.accessors[base]["sparse"] = json!({
        "count": 2,
        "indices": {"bufferView": idx_view, "componentType": 5123},
        "values": {"bufferView": val_view},
    });
    let s = load_glb(&b.glb(one_primitive(json!({"POSITION": base}), None, Some(6))))
        .unwrap_or_else(|e| panic!("{e}"));
    let p = &s.meshes[0].positions;
    assert_eq!(
        p,
        &vec![Vec3::ZERO, Vec3::new(5., 0., 0.), Vec3::new(1., 1., 0.), Vec3::new(0., 6., 0.)]
    );
    // A sparse index past the count is an error.
    let mut b2 = Builder::new();
    let base = b2.floats(&QUAD, "VEC3");
    let idx_view = b2.view(&encode(&[9], 5123), None);
    let val_view = b2.view(&vals[..12], None);
    b2.accessors[base]["sparse"] = json!({"count": 1, "indices": {"bufferView": idx_view, "componentType": 5123}, "values": {"bufferView": val_view}});
    let err = error_of(load_glb(&b2.glb(one_primitive(json!({"POSITION": base}), None, Some(6)))));
    assert_mentions(&err, &["accessors[0].sparse.indices", "sparse index 9"]);
}

// ---------------------------------------------------------------------------------
// Values: hierarchy, topology, cameras, lights

#[test]
fn node_hierarchy_trs_and_matrix() {
    let mut b = Builder::new();
    let pos = b.floats(&QUAD[..9], "VEC3");
    let mut rest = one_primitive(json!({"POSITION": pos}), None, None);
    let q = Quat::from_rotation_z(std::f32::consts::FRAC_PI_2);
    let child =
        Mat4::from_translation(Vec3::new(0.0, 0.0, 5.0)) * Mat4::from_scale(Vec3::splat(2.0));
    rest["nodes"] = json!([
        {"translation": [10.0, 0.0, 0.0], "rotation": q.to_array(), "children": [1]},
        {"matrix": child.to_cols_array(), "mesh": 0},
    ]);
    let s = load_glb(&b.glb(rest)).unwrap_or_else(|e| panic!("{e}"));
    let world = Mat4::from_rotation_translation(q, Vec3::new(10.0, 0.0, 0.0)) * child;
    let p = &s.meshes[0].positions;
    for (i, v) in QUAD[..9].chunks(3).enumerate() {
        let want = world.transform_point3(Vec3::from_slice(v));
        assert!((p[i] - want).length() < 1e-5, "vertex {i}: {} vs {want}", p[i]);
    }
    // (1,0,0) -> scaled (2,0,0), +z 5, rotated 90 degrees about Z -> (0,2,5), +x 10.
    assert!((p[1] - Vec3::new(10.0, 2.0, 5.0)).length() < 1e-5);
}

#[test]
fn negative_determinant_flips_winding() {
    let mut b = Builder::new();
    let pos = b.floats(&QUAD[..9], "VEC3");
    let nrm = b.floats(&[0., 0., 1., 0., 0., 1., 0., 0., 1.], "VEC3");
    let mut rest = one_primitive(json!({"POSITION": pos, "NORMAL": nrm}), None, None);
    rest["nodes"][0]["scale"] = json!([-1.0, 1.0, 1.0]);
    let s = load_glb(&b.glb(rest)).unwrap_or_else(|e| panic!("{e}"));
    let m = &s.meshes[0];
    assert_eq!(m.indices, vec![[0, 2, 1]]);
    let [a, b2, c] = m.indices[0].map(|i| m.positions[i as usize]);
    let geometric = (b2 - a).cross(c - a).normalize();
    assert!((geometric - Vec3::Z).length() < 1e-6, "{geometric}");
    // Mirroring in X leaves a +Z normal +Z, consistent with the corrected winding.
    assert!(m.normals.iter().all(|n| (*n - Vec3::Z).length() < 1e-6));
}

#[test]
fn strips_and_fans_and_skipped_lines() {
    for (mode, want) in [(5u32, vec![[0, 1, 3], [3, 1, 2]]), (6u32, vec![[1, 2, 0], [2, 3, 0]])] {
        let mut b = Builder::new();
        let pos = b.floats(&QUAD, "VEC3");
        // Strip order 0,1,3,2 makes the quad; fan order 0,1,2,3 too.
        let order: &[u16] = if mode == 5 { &[0, 1, 3, 2] } else { &[0, 1, 2, 3] };
        let idx = b.indices_u16(order);
        let s = load_glb(&b.glb(one_primitive(json!({"POSITION": pos}), Some(idx), Some(mode))))
            .unwrap_or_else(|e| panic!("{e}"));
        let got: Vec<[u32; 3]> = s.meshes[0].indices.clone();
        assert_eq!(got, want, "mode {mode}");
        // Every output triangle faces +Z.
        for t in &got {
            let [a, b, c] = t.map(|i| s.meshes[0].positions[i as usize]);
            assert!((b - a).cross(c - a).z > 0.0, "mode {mode}: {t:?}");
        }
    }
    // Lines are skipped with one warning.
    let mut b = Builder::new();
    let pos = b.floats(&QUAD, "VEC3");
    let s = load_glb(&b.glb(one_primitive(json!({"POSITION": pos}), None, Some(1))))
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.triangle_count(), 0);
    assert_eq!(s.warnings.len(), 1);
    assert_mentions(&s.warnings[0], &["skipped 1 point or line"]);
}

#[test]
fn cameras_lights_and_scene_selection() {
    let mut b = Builder::new();
    let pos = b.floats(&QUAD, "VEC3");
    let mut rest = one_primitive(json!({"POSITION": pos}), None, Some(6));
    rest["cameras"] = json!([
        {"type": "perspective", "name": "persp", "perspective": {"yfov": 0.8, "znear": 0.1, "zfar": 100.0, "aspectRatio": 1.5}},
        {"type": "orthographic", "name": "ortho", "orthographic": {"xmag": 2.0, "ymag": 1.0, "znear": 0.0, "zfar": 10.0}},
    ]);
    rest["extensionsUsed"] = json!(["KHR_lights_punctual"]);
    rest["extensions"] = json!({"KHR_lights_punctual": {"lights": [
        {"type": "spot", "name": "spot", "color": [1.0, 0.5, 0.25], "intensity": 20.0, "range": 9.0,
         "spot": {"innerConeAngle": 0.2, "outerConeAngle": 0.6}},
        {"type": "directional", "intensity": 3.0},
    ]}});
    let down = Quat::from_rotation_x(-std::f32::consts::FRAC_PI_2);
    rest["nodes"] = json!([
        {"mesh": 0},
        {"camera": 0, "translation": [0.0, 1.0, 4.0], "scale": [3.0, 3.0, 3.0]},
        {"camera": 1},
        {"translation": [0.0, 5.0, 0.0], "rotation": down.to_array(), "extensions": {"KHR_lights_punctual": {"light": 0}}},
        {"extensions": {"KHR_lights_punctual": {"light": 1}}},
    ]);
    rest["scenes"] =
        json!([{"name": "all", "nodes": [0, 1, 2, 3, 4]}, {"name": "mesh only", "nodes": [0]}]);
    let bytes = b.glb(rest);
    let s = load_glb(&bytes).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.cameras.len(), 2);
    let c = s.camera(Some("persp")).unwrap_or_else(|| panic!("camera by name"));
    assert_eq!(
        c.projection,
        scene::Projection::Perspective {
            yfov: 0.8,
            aspect_ratio: Some(1.5),
            znear: 0.1,
            zfar: Some(100.0)
        }
    );
    assert!(
        c.camera_to_world.abs_diff_eq(Mat4::from_translation(Vec3::new(0.0, 1.0, 4.0)), 1e-6),
        "scale removed"
    );
    assert_eq!(s.camera(Some("1")).map(|c| c.name.as_str()), Some("ortho"));
    assert_eq!(s.lights.len(), 2);
    let spot = &s.lights[0];
    assert_eq!(spot.kind, scene::LightKind::Spot { inner_cone_angle: 0.2, outer_cone_angle: 0.6 });
    assert_eq!(
        (spot.intensity, spot.range, spot.color),
        (20.0, Some(9.0), Vec3::new(1.0, 0.5, 0.25))
    );
    assert!((spot.position - Vec3::new(0.0, 5.0, 0.0)).length() < 1e-6);
    assert!((spot.direction - -Vec3::Y).length() < 1e-6, "points down: {}", spot.direction);
    assert_eq!(s.lights[1].kind, scene::LightKind::Directional);
    assert!((s.lights[1].direction - -Vec3::Z).length() < 1e-6);

    let only = LoadOptions { scene: Some("mesh only".into()), ..LoadOptions::default() };
    let s = load_from_slice(&bytes, "t.glb", None, &only).unwrap_or_else(|e| panic!("{e}"));
    assert!(s.lights.is_empty());
    assert!(s.cameras.is_empty(), "no camera in that scene, and none made up");
    let missing = LoadOptions { scene: Some("nope".into()), ..LoadOptions::default() };
    assert_mentions(
        &error_of(load_from_slice(&bytes, "t.glb", None, &missing)),
        &["no scene", "'mesh only'"],
    );
}

#[test]
fn garbage_never_panics() {
    // Every prefix and a few byte flips of a valid file either load or fail cleanly.
    let bytes = textured_quad(&png_declaring(1, 1), json!({}));
    for cut in (0..bytes.len()).step_by(7) {
        let _ = load_glb(&bytes[..cut]);
    }
    for i in (0..bytes.len()).step_by(3) {
        for flip in [0x01u8, 0x80, 0xFF] {
            let mut b = bytes.clone();
            b[i] ^= flip;
            let _ = load_glb(&b);
        }
    }
}

#[test]
fn material_index_past_the_materials_is_an_error() {
    // Two primitives: the first without material (a default is appended at index 1),
    // the second naming material 1, which the file does not have.
    let mut b = Builder::new();
    let pos = b.floats(&QUAD, "VEC3");
    let mut rest = one_primitive(json!({"POSITION": pos}), None, Some(6));
    rest["meshes"][0]["primitives"] = json!([
        {"attributes": {"POSITION": pos}, "mode": 6},
        {"attributes": {"POSITION": pos}, "mode": 6, "material": 1},
    ]);
    rest["materials"] = json!([{"name": "only"}]);
    assert_mentions(
        &error_of(load_glb(&b.glb(rest))),
        &["meshes[0].primitives[1].material", "material 1 does not exist"],
    );
}

#[test]
fn huge_declared_count_fails_without_allocating() {
    let mut b = Builder::new();
    let pos = b.floats(&QUAD, "VEC3");
    b.accessors[pos]["count"] = json!(80_000_000u64);
    let err = error_of(load_glb(&b.glb(one_primitive(json!({"POSITION": pos}), None, None))));
    assert_mentions(&err, &["accessors[0]", "80000000 elements"]);
    b.accessors[pos]["count"] = json!(u64::MAX / 2);
    assert!(matches!(
        load_glb(&b.glb(one_primitive(json!({"POSITION": pos}), None, None))),
        Err(SceneError::TooLarge { .. } | SceneError::TooManyTriangles { .. })
    ));
}

/// JSON pointers of every number in `v`.
fn number_pointers(v: &Value, at: String, out: &mut Vec<String>) {
    match v {
        Value::Number(_) => out.push(at),
        Value::Array(a) => {
            a.iter().enumerate().for_each(|(i, x)| number_pointers(x, format!("{at}/{i}"), out))
        }
        Value::Object(o) => {
            o.iter().for_each(|(k, x)| number_pointers(x, format!("{at}/{k}"), out))
        }
        _ => {}
    }
}

#[test]
fn every_number_replaced_by_a_hostile_value_never_panics() {
    let img = image::RgbaImage::from_pixel(2, 2, image::Rgba([9, 9, 9, 9]));
    let mut png = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .unwrap_or_else(|e| panic!("{e}"));
    let mut b = Builder::new();
    let pos = b.floats(&QUAD, "VEC3");
    let uv = b.floats(&[0., 1., 1., 1., 1., 0., 0., 0.], "VEC2");
    let idx = b.indices_u16(&[0, 1, 2, 0, 2, 3]);
    let img_view = b.view(&png, None);
    let mut rest = one_primitive(json!({"POSITION": pos, "TEXCOORD_0": uv}), Some(idx), None);
    rest["meshes"][0]["primitives"][0]["material"] = json!(0);
    rest["materials"] = json!([{"normalTexture": {"index": 0, "scale": 1.0}, "pbrMetallicRoughness": {"baseColorTexture": {"index": 0, "texCoord": 0}}}]);
    rest["textures"] = json!([{"source": 0, "sampler": 0}]);
    rest["samplers"] = json!([{"wrapS": 33071, "wrapT": 10497}]);
    rest["images"] = json!([{"bufferView": img_view}]);
    rest["cameras"] = json!([{"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.1}}]);
    rest["nodes"] = json!([{"mesh": 0, "children": [1], "translation": [1, 2, 3]}, {"camera": 0}]);
    let doc = b.document(rest);
    let mut pointers = Vec::new();
    number_pointers(&doc, String::new(), &mut pointers);
    assert!(pointers.len() > 40, "{}", pointers.len());
    let hostile = [
        json!(-1),
        json!(0),
        json!(3),
        json!(4_294_967_295u64),
        json!(1e300),
        json!(18_446_744_073_709_551_615u64),
    ];
    let mut loaded = 0;
    for p in &pointers {
        for h in &hostile {
            let mut d = doc.clone();
            if let Some(slot) = d.pointer_mut(p) {
                *slot = h.clone();
            }
            loaded += usize::from(load_glb(&glb(&d, &b.bin)).is_ok());
        }
    }
    assert!(loaded > 0, "some replacements are harmless");
}

#[test]
fn quantized_attribute_without_the_extension_is_refused() {
    let mut b = Builder::new();
    let view = b.view(&encode(&[0, 0, 0, 0, 1, 0, 0, 0, 1, 1, 0, 0, 0, 1, 0, 0], 5121), Some(4));
    let pos = b.accessor(json!({"bufferView": view, "componentType": 5121, "count": 4, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]}));
    let err = error_of(load_glb(&b.glb(one_primitive(json!({"POSITION": pos}), None, Some(6)))));
    assert_mentions(
        &err,
        &["meshes[0].primitives[0].attributes.POSITION", "KHR_mesh_quantization", "extensionsUsed"],
    );
}

#[test]
fn index_widths_and_vertex_colours() {
    for (ct, bytes) in [
        (5121u32, vec![0u8, 1, 2, 0, 2, 3]),
        (5125u32, [0u32, 1, 2, 0, 2, 3].iter().flat_map(|v| v.to_le_bytes()).collect()),
    ] {
        let mut b = Builder::new();
        let pos = b.floats(&QUAD, "VEC3");
        let iview = b.view(&bytes, None);
        let idx = b.accessor(
            json!({"bufferView": iview, "componentType": ct, "count": 6, "type": "SCALAR"}),
        );
        // COLOR_0 as normalized unsigned bytes, RGB (alpha becomes 1), padded to 4 bytes.
        let cview = b.view(&[255, 0, 51, 0, 0, 255, 0, 0, 0, 0, 255, 0, 255, 255, 255, 0], Some(4));
        let col = b.accessor(json!({"bufferView": cview, "componentType": 5121, "normalized": true, "count": 4, "type": "VEC3"}));
        let s = load_glb(&b.glb(one_primitive(
            json!({"POSITION": pos, "COLOR_0": col}),
            Some(idx),
            None,
        )))
        .unwrap_or_else(|e| panic!("ct {ct}: {e}"));
        assert_eq!(s.meshes[0].indices, vec![[0, 1, 2], [0, 2, 3]], "ct {ct}");
        let c = s.meshes[0].colors.as_ref().unwrap_or_else(|| panic!("colours"));
        assert_eq!(c[0], Vec4::new(1.0, 0.0, 0.2, 1.0));
        assert_eq!(c[3], Vec4::ONE);
    }
}

#[test]
fn sixteen_bit_png_in_srgb_and_linear_slots() {
    let img = image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::from_raw(2, 1, vec![0, 40000])
        .unwrap_or_default();
    let mut png = Vec::new();
    image::DynamicImage::ImageLuma16(img)
        .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .unwrap_or_else(|e| panic!("{e}"));
    let s = load_glb(&textured_quad(&png, json!({"occlusionTexture": {"index": 0}})))
        .unwrap_or_else(|e| panic!("{e}"));
    let m = &s.materials[0];
    let base = &s.textures[m.base_color_texture.as_ref().map_or(99, |r| r.texture)];
    let occl = &s.textures[m.occlusion_texture.as_ref().map_or(99, |r| r.texture)];
    assert_eq!((base.image.channels, occl.image.channels), (1, 1));
    assert_eq!(occl.image.texels, Texels::U16(vec![0, 40000].into()));
    // sRGB EOTF of 40000/65535 = 0.61036 -> ((0.61036 + 0.055) / 1.055)^2.4 = 0.33077 -> 21677.
    let want = (((40000.0f64 / 65535.0 + 0.055) / 1.055).powf(2.4) * 65535.0).round() as u16;
    assert_eq!(base.image.texels, Texels::U16(vec![0, want].into()));
    assert_eq!(want, 21677);
}

#[test]
fn large_images_decode_to_the_same_texels_as_small_ones() {
    // 1100 x 1000 RGB: 3.3 MB at 8 bits and 6.6 MB at 16, both past the size at which
    // decoded texels go to mapped pages; values from a hash so rows cannot be confused.
    let (w, h) = (1100u32, 1000u32);
    let value = |k: u32| k.wrapping_mul(2_654_435_761) >> 7;
    let eight: Vec<u8> = (0..w * h * 3).map(|k| value(k) as u8).collect();
    let sixteen: Vec<u16> = (0..w * h * 3).map(|k| value(k) as u16).collect();
    let encode = |img: image::DynamicImage| {
        let mut png = Vec::new();
        img.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
            .unwrap_or_else(|e| panic!("{e}"));
        png
    };
    let png8 = encode(image::DynamicImage::ImageRgb8(
        image::RgbImage::from_raw(w, h, eight.clone()).unwrap_or_default(),
    ));
    let png16 = encode(image::DynamicImage::ImageRgb16(
        image::ImageBuffer::from_raw(w, h, sixteen.clone()).unwrap_or_default(),
    ));
    for (png, want) in [(png8, Texels::U8(eight.into())), (png16, Texels::U16(sixteen.into()))] {
        let s = load_glb(&textured_quad(&png, json!({"occlusionTexture": {"index": 0}})))
            .unwrap_or_else(|e| panic!("{e}"));
        let m = &s.materials[0];
        let occl = &s.textures[m.occlusion_texture.as_ref().map_or(99, |r| r.texture)];
        assert_eq!((occl.image.width, occl.image.height, occl.image.channels), (w, h, 3));
        assert!(occl.image.texels == want, "texels differ from the encoded image");
    }
}
