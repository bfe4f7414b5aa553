//! A small, valid glTF scene built in code, and the ways to serialise it (`.gltf` with
//! side files, or `.glb`) so that cases can break exactly one thing at a time.

use serde_json::{json, Value};

/// glTF component types (spec 3.6.2.2).
pub const FLOAT: u32 = 5126;
/// Unsigned short indices.
pub const UNSIGNED_SHORT: u32 = 5123;
/// Unsigned int indices.
pub const UNSIGNED_INT: u32 = 5125;
/// `bufferView.target` for vertex data.
pub const ARRAY_BUFFER: u32 = 34962;
/// `bufferView.target` for index data.
pub const ELEMENT_ARRAY_BUFFER: u32 = 34963;

/// A glTF document under construction: JSON, one binary buffer, and side files
/// (images, extra buffers) written next to it.
#[derive(Clone, Debug)]
pub struct Gltf {
    /// The JSON document; `buffers[0]` is [`Gltf::bin`] (its `uri` is filled in on output).
    pub json: Value,
    /// Contents of buffer 0.
    pub bin: Vec<u8>,
    /// Extra files written beside the main file: (relative name, bytes).
    pub side_files: Vec<(String, Vec<u8>)>,
}

impl Gltf {
    /// A textured quad (two triangles, u16 indices) facing a perspective camera at
    /// z = 3, with base colour texture `tex.png` (a 4x4 RGBA checkerboard).
    pub fn textured_quad() -> Self {
        let positions: [[f32; 3]; 4] =
            [[-1.0, -1.0, 0.0], [1.0, -1.0, 0.0], [1.0, 1.0, 0.0], [-1.0, 1.0, 0.0]];
        let normals = [[0.0f32, 0.0, 1.0]; 4];
        let uvs: [[f32; 2]; 4] = [[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]];
        let indices: [u16; 6] = [0, 1, 2, 0, 2, 3];

        let mut bin = Vec::new();
        let pos_off = push_f32s(&mut bin, positions.iter().flatten());
        let nrm_off = push_f32s(&mut bin, normals.iter().flatten());
        let uv_off = push_f32s(&mut bin, uvs.iter().flatten());
        let idx_off = bin.len();
        for i in indices {
            bin.extend_from_slice(&i.to_le_bytes());
        }
        pad4(&mut bin);

        let json = json!({
            "asset": {"version": "2.0", "generator": "satrender hostile-input corpus"},
            "scene": 0,
            "scenes": [{"nodes": [0, 1]}],
            "nodes": [
                {"mesh": 0, "name": "quad"},
                {"camera": 0, "translation": [0.0, 0.0, 3.0], "name": "cam"}
            ],
            "cameras": [{"type": "perspective", "perspective": {"yfov": 0.9, "znear": 0.1, "zfar": 100.0}}],
            "meshes": [{"name": "quad", "primitives": [{
                "attributes": {"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2},
                "indices": 3,
                "material": 0
            }]}],
            "materials": [{"name": "checker", "pbrMetallicRoughness": {
                "baseColorTexture": {"index": 0},
                "metallicFactor": 0.0,
                "roughnessFactor": 0.8
            }}],
            "textures": [{"source": 0, "sampler": 0}],
            "samplers": [{"wrapS": 10497, "wrapT": 10497}],
            "images": [{"uri": "tex.png"}],
            "buffers": [{"byteLength": bin.len()}],
            "bufferViews": [
                {"buffer": 0, "byteOffset": pos_off, "byteLength": 48, "target": ARRAY_BUFFER},
                {"buffer": 0, "byteOffset": nrm_off, "byteLength": 48, "target": ARRAY_BUFFER},
                {"buffer": 0, "byteOffset": uv_off, "byteLength": 32, "target": ARRAY_BUFFER},
                {"buffer": 0, "byteOffset": idx_off, "byteLength": 12, "target": ELEMENT_ARRAY_BUFFER}
            ],
            "accessors": [
                {"bufferView": 0, "componentType": FLOAT, "count": 4, "type": "VEC3",
                 "min": [-1.0, -1.0, 0.0], "max": [1.0, 1.0, 0.0]},
                {"bufferView": 1, "componentType": FLOAT, "count": 4, "type": "VEC3"},
                {"bufferView": 2, "componentType": FLOAT, "count": 4, "type": "VEC2"},
                {"bufferView": 3, "componentType": UNSIGNED_SHORT, "count": 6, "type": "SCALAR"}
            ]
        });
        Gltf { json, bin, side_files: vec![("tex.png".into(), super::png::checker_rgba(4, 4))] }
    }

    /// An untextured scene of one mesh with the given positions and u32 `indices`
    /// (non-indexed when `None`), seen by the same camera as [`Gltf::textured_quad`].
    pub fn triangles(positions: &[[f32; 3]], indices: Option<&[u32]>) -> Self {
        let mut bin = Vec::new();
        let pos_off = push_f32s(&mut bin, positions.iter().flatten());
        let mut views = vec![json!({"buffer": 0, "byteOffset": pos_off,
            "byteLength": positions.len() * 12, "target": ARRAY_BUFFER})];
        let mut accessors = vec![position_accessor(0, positions)];
        let mut primitive = json!({"attributes": {"POSITION": 0}, "material": 0});
        if let Some(idx) = indices {
            let off = bin.len();
            for i in idx {
                bin.extend_from_slice(&i.to_le_bytes());
            }
            views.push(json!({"buffer": 0, "byteOffset": off, "byteLength": idx.len() * 4,
                "target": ELEMENT_ARRAY_BUFFER}));
            accessors.push(json!({"bufferView": 1, "componentType": UNSIGNED_INT,
                "count": idx.len(), "type": "SCALAR"}));
            primitive["indices"] = json!(1);
        }
        pad4(&mut bin);
        let json = json!({
            "asset": {"version": "2.0"},
            "scene": 0,
            "scenes": [{"nodes": [0, 1]}],
            "nodes": [
                {"mesh": 0, "name": "geometry"},
                {"camera": 0, "translation": [0.0, 0.0, 3.0], "name": "cam"}
            ],
            "cameras": [{"type": "perspective", "perspective": {"yfov": 0.9, "znear": 0.1}}],
            "meshes": [{"name": "geometry", "primitives": [primitive]}],
            "materials": [{"pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.5, 0.2, 1.0]}}],
            "buffers": [{"byteLength": bin.len()}],
            "bufferViews": views,
            "accessors": accessors
        });
        Gltf { json, bin, side_files: Vec::new() }
    }

    /// Files of the separate-resources form: `stem.gltf`, `stem.bin` and the side
    /// files. The first entry is the file to open.
    pub fn gltf_files(&self, stem: &str) -> Vec<(String, Vec<u8>)> {
        let mut json = self.json.clone();
        let bin_name = format!("{stem}.bin");
        if json["buffers"][0].get("uri").is_none() {
            json["buffers"][0]["uri"] = json!(bin_name);
        }
        let mut files = vec![(format!("{stem}.gltf"), to_bytes(&json))];
        files.push((bin_name, self.bin.clone()));
        files.extend(self.side_files.iter().cloned());
        files
    }

    /// Files of the binary form: `stem.glb` (JSON + BIN chunk) and the side files.
    pub fn glb_files(&self, stem: &str) -> Vec<(String, Vec<u8>)> {
        let mut files = vec![(format!("{stem}.glb"), self.glb())];
        files.extend(self.side_files.iter().cloned());
        files
    }

    /// The `.glb` bytes: buffer 0 without a `uri` is the BIN chunk.
    pub fn glb(&self) -> Vec<u8> {
        glb(&to_bytes(&self.json), Some(&self.bin))
    }
}

/// The JSON as compact bytes.
pub fn to_bytes(json: &Value) -> Vec<u8> {
    serde_json::to_vec(json).unwrap_or_default()
}

/// A POSITION accessor with the min/max the spec requires.
pub fn position_accessor(view: usize, positions: &[[f32; 3]]) -> Value {
    let mut min = [f32::INFINITY; 3];
    let mut max = [f32::NEG_INFINITY; 3];
    for p in positions {
        for k in 0..3 {
            // NaN stays out of the bounds; JSON cannot carry it anyway.
            if p[k].is_finite() {
                min[k] = min[k].min(p[k]);
                max[k] = max[k].max(p[k]);
            }
        }
    }
    let fix = |v: [f32; 3]| v.map(|x| if x.is_finite() { x } else { 0.0 });
    json!({"bufferView": view, "componentType": FLOAT, "count": positions.len(),
        "type": "VEC3", "min": fix(min), "max": fix(max)})
}

/// Appends little-endian f32s, returns their byte offset.
pub fn push_f32s<'a>(bin: &mut Vec<u8>, values: impl IntoIterator<Item = &'a f32>) -> usize {
    let off = bin.len();
    for v in values {
        bin.extend_from_slice(&v.to_le_bytes());
    }
    off
}

/// Pads to a multiple of 4 bytes with zeros (glTF alignment).
pub fn pad4(bytes: &mut Vec<u8>) {
    while !bytes.len().is_multiple_of(4) {
        bytes.push(0);
    }
}

/// A GLB container (spec 4.4): 12-byte header, JSON chunk padded with spaces, optional
/// BIN chunk padded with zeros, every length exact.
pub fn glb(json: &[u8], bin: Option<&[u8]>) -> Vec<u8> {
    let mut j = json.to_vec();
    while !j.len().is_multiple_of(4) {
        j.push(b' ');
    }
    let mut chunks = chunk(GLB_JSON, &j);
    if let Some(b) = bin {
        let mut b = b.to_vec();
        pad4(&mut b);
        chunks.extend(chunk(GLB_BIN, &b));
    }
    let mut out = glb_header(GLB_MAGIC, 2, (12 + chunks.len()) as u32);
    out.extend(chunks);
    out
}

/// `glTF` in little-endian.
pub const GLB_MAGIC: u32 = 0x4654_6C67;
/// `JSON` chunk type.
pub const GLB_JSON: u32 = 0x4E4F_534A;
/// `BIN\0` chunk type.
pub const GLB_BIN: u32 = 0x004E_4942;

/// The 12-byte GLB header.
pub fn glb_header(magic: u32, version: u32, length: u32) -> Vec<u8> {
    let mut h = Vec::with_capacity(12);
    h.extend_from_slice(&magic.to_le_bytes());
    h.extend_from_slice(&version.to_le_bytes());
    h.extend_from_slice(&length.to_le_bytes());
    h
}

/// One chunk with its true length.
pub fn chunk(kind: u32, data: &[u8]) -> Vec<u8> {
    chunk_with_length(kind, data.len() as u32, data)
}

/// One chunk whose length field says `length`, whatever `data` holds.
pub fn chunk_with_length(kind: u32, length: u32, data: &[u8]) -> Vec<u8> {
    let mut c = Vec::with_capacity(8 + data.len());
    c.extend_from_slice(&length.to_le_bytes());
    c.extend_from_slice(&kind.to_le_bytes());
    c.extend_from_slice(data);
    c
}
